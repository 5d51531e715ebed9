"""correlation: integrated times, correlation-aware errors, blocking, equilibration checks.

Synthetic data: every mode ``k`` is a complex Ornstein-Uhlenbeck process ``h_k(t)`` with
relaxation time ``tau_k`` and ``<|h_k|^2> = var_k``, advanced with the exact discrete update
``h <- h e^{-dt/tau} + sqrt(var (1 - e^{-2 dt/tau})) xi`` (``xi`` complex normal,
``E|xi|^2 = 1``) from the stationary law (or from ``h = 0``).  The series analysed is
``x_k = |h_k|^2``, whose autocorrelation is exactly ``r^j`` with ``r = e^{-2 dt/tau_k}``, so the
exact integrated time is ``tau_int = dt (1/2 + r / (1 - r))`` and the exact standard error of
the mean of ``M`` frames is ``var_k sqrt(2 tau_int / (M dt))`` (up to ``O(tau / M)``).
"""

import numpy as np
import pytest
from scipy import stats
from scipy.signal import lfilter

from interfacelab.analysis.correlation import (
    CorrelatedMean,
    Equilibration,
    IntegratedTime,
    blocking_error,
    check_equilibration,
    correlated_mean,
    frame_means,
    integrated_time,
)
from interfacelab.errors import InputError

N_MODES = 16
K = np.arange(1, N_MODES + 1)


# ----------------------------------------------------------------------------------------
# synthetic Ornstein-Uhlenbeck modes (also used by tests/physics/test_correlation_coverage.py)


def ou_hk2(rng, tau, var, m, dt=1.0, replicas=1, zero_start=False):
    """``|h_k|^2`` of complex OU modes: array (M, replicas, K).

    ``tau`` (K,) relaxation times of ``h_k`` and ``var`` (K,) ``<|h_k|^2>``; each of the
    ``replicas`` is an independent interface.  Stationary start, or ``h_k(0) = 0``.
    """
    tau = np.asarray(tau, dtype=float)
    var = np.broadcast_to(np.asarray(var, dtype=float), tau.shape)
    out = np.empty((m, replicas, tau.size))
    for k in range(tau.size):
        a = np.exp(-dt / tau[k])
        xi = rng.standard_normal((m, replicas)) + 1j * rng.standard_normal((m, replicas))
        xi /= np.sqrt(2.0)
        u = np.sqrt(var[k] * (1.0 - a * a)) * xi
        u[0] = 0.0 if zero_start else np.sqrt(var[k]) * xi[0]
        h = lfilter([1.0], [1.0, -a], u, axis=0)  # h_t = a h_{t-1} + u_t, h_0 = u_0
        out[:, :, k] = h.real**2 + h.imag**2
    return out


def exact_tau_int(tau, dt=1.0):
    """Exact discrete integrated time of ``|h|^2`` of an OU mode with relaxation time tau."""
    r = np.exp(-2.0 * dt / np.asarray(tau, dtype=float))
    return dt * (0.5 + r / (1.0 - r))


def tau_for(tau_int, dt=1.0):
    """OU relaxation time whose ``|h|^2`` has the exact integrated time ``tau_int`` (> dt/2)."""
    s = np.asarray(tau_int, dtype=float) / dt
    return -2.0 * dt / np.log((s - 0.5) / (s + 0.5))


def law_taus(law):
    """16 modes, ``tau_k = tau_1 / k^law`` (law 2: Brownian q^2 relaxation, 1: MD-like),
    ``tau_int / dt`` from 50 (k = 1) down to ~0.5 (law 2) or ~3 (law 1)."""
    return tau_for(50.0) / K**law


def series(seed, tau, var, m, dt=1.0, **kw):
    return ou_hk2(np.random.default_rng(seed), tau, var, m, dt, **kw)[:, 0]


# ----------------------------------------------------------------------------------------
# integrated_time


def _table(title, exact, est, extra=None):
    head = "  k   exact    estimate   rel.err" + ("   tau_err" if extra is not None else "")
    lines = [title, head]
    for i, (a, b) in enumerate(zip(exact, est, strict=True)):
        row = f"{i + 1:3d} {a:8.3f} {b:10.3f} {b / a - 1:+9.3f}"
        if extra is not None:
            row += f" {extra[i]:9.3f}"
        lines.append(row)
    print("\n".join(lines))


@pytest.mark.parametrize("law", [2, 1])
def test_tau_int_within_20_percent_of_exact(law):
    # Sokal's error of tau_int is tau sqrt(2 (2W + 1) / M) ~ tau sqrt(20 tau / (M dt)): a 20 %
    # tolerance at 3 sigma needs M ~ 4500 tau_int / dt, so for tau_int = 50 dt M = 2^18 frames
    # (M = 20000 gives 22 % one-sigma scatter there; see the next test).
    m = 2**18
    tau = law_taus(law)
    x = series(10 + law, tau, 1.0 / K**2, m)
    it = integrated_time(x, 1.0)
    exact = exact_tau_int(tau)
    _table(f"tau_int, law q^{law}, M = {m}", exact, it.tau_int, it.tau_err)
    assert exact.max() == pytest.approx(50.0)
    sel = m >= 200 * exact
    assert np.all(sel)
    rel = it.tau_int / exact - 1
    assert np.all(np.abs(rel[sel]) < 0.2), rel
    assert np.all(it.reliable)
    assert np.all(it.window >= 5 * it.tau_int)  # the windowing condition, c = 5
    assert np.all(it.tau_int >= 0.5)


@pytest.mark.parametrize("law", [2, 1])
def test_tau_int_20000_frames_within_its_error(law):
    m = 20000
    tau = law_taus(law)
    x = series(20 + law, tau, 1.0 / K**2, m)
    it = integrated_time(x, 1.0)
    exact = exact_tau_int(tau)
    _table(f"tau_int, law q^{law}, M = {m}", exact, it.tau_int, it.tau_err)
    assert np.all(np.abs(it.tau_int - exact) < 4 * it.tau_err)
    np.testing.assert_allclose(it.tau_err, it.tau_int * np.sqrt(2 * (2 * it.window + 1) / m))
    fast = exact <= 2.0  # relative error <= 4.5 %: here 20 % is a 4-sigma bound
    assert np.all(np.abs(it.tau_int[fast] / exact[fast] - 1) < 0.2)


def test_tau_int_scales_with_dt_and_reliability():
    tau = tau_for(np.array([1.0, 5.0, 400.0]))
    x = series(3, tau, 1.0, 4000)
    a = integrated_time(x, 1.0)
    b = integrated_time(x, 0.25)
    np.testing.assert_allclose(b.tau_int, 0.25 * a.tau_int)
    np.testing.assert_array_equal(a.window, b.window)
    assert a.reliable.tolist() == [True, True, False]  # 4000 frames < 50 tau_int / dt
    assert isinstance(a, IntegratedTime)
    with pytest.raises(ValueError):
        a.tau_int[0] = 1.0  # read-only


def test_tau_int_window_c():
    x = series(4, tau_for(np.array([10.0])), 1.0, 20000)
    w3 = integrated_time(x, 1.0, c=3.0)
    w8 = integrated_time(x, 1.0, c=8.0)
    assert w3.window[0] < w8.window[0]
    assert w3.window[0] >= 3 * w3.tau_int[0] and w8.window[0] >= 8 * w8.tau_int[0]


def test_white_noise_and_constant_columns():
    rng = np.random.default_rng(5)
    m = 20000
    x = np.column_stack([rng.normal(size=(m, 4)), rng.exponential(size=(m, 4)), np.full(m, 3.3)])
    it = integrated_time(x, 2.0)
    np.testing.assert_allclose(it.tau_int[:8], 1.0, rtol=0.1)  # dt / 2
    assert it.tau_int[8] == 1.0 and it.window[8] == 0 and it.tau_err[8] == 0.0
    cm = correlated_mean(x, 2.0)
    np.testing.assert_allclose(cm.n_eff[:8], m, rtol=0.1)
    np.testing.assert_allclose(cm.err[:8], cm.err_naive[:8], rtol=0.1)
    assert cm.err[8] == 0.0 and cm.err_naive[8] == 0.0 and cm.mean[8] == pytest.approx(3.3)
    assert cm.n_eff[8] == m


def test_anticorrelated_noise_floors_tau_at_half_dt():
    e = np.random.default_rng(6).normal(size=(20001, 1))
    x = e[1:] - e[:-1]  # rho(1) = -1/2: the sum gives ~0, floored at dt / 2
    it = integrated_time(x, 1.0)
    assert it.tau_int[0] == 0.5


# ----------------------------------------------------------------------------------------
# correlated_mean and blocking_error


def test_correlated_mean_fields_and_formula():
    tau = tau_for(np.array([0.6, 3.0, 10.0, 20.0]))
    x = series(7, tau, [1.0, 0.5, 0.25, 0.1], 20000, dt=0.5)
    cm = correlated_mean(x, 0.5)
    it = integrated_time(x, 0.5)
    assert isinstance(cm, CorrelatedMean) and cm.n_frames == 20000 and cm.dt == 0.5
    np.testing.assert_array_equal(cm.tau_int, it.tau_int)
    var = x.var(axis=0, ddof=1)
    np.testing.assert_allclose(cm.mean, x.mean(axis=0))
    np.testing.assert_allclose(cm.err, np.sqrt(var * 2 * it.tau_int / (20000 * 0.5)))
    np.testing.assert_allclose(cm.err_naive, np.sqrt(var / 20000))
    np.testing.assert_allclose(cm.n_eff, 20000 * 0.5 / (2 * it.tau_int))


@pytest.mark.parametrize("law", [2, 1])
def test_err_exceeds_naive_and_matches_exact(law):
    m = 20000
    tau = law_taus(law)
    var = 1.0 / K**2
    x = series(30 + law, tau, var, m)
    cm = correlated_mean(x, 1.0)
    exact = exact_tau_int(tau)
    slow = exact >= 2.0
    assert np.all(cm.err[slow] > 1.3 * cm.err_naive[slow])
    # the exact standard error of the mean: std(|h|^2) = var, times sqrt(2 tau_int / M)
    truth = var * np.sqrt(2 * exact / m)
    rel = cm.err / truth - 1  # one-sigma scatter ~ sqrt(5 tau_int / (M dt)): 8 % at 25 dt
    assert np.all(np.abs(rel) < 0.5) and np.all(np.abs(rel[exact <= 10]) < 0.25), rel


@pytest.mark.parametrize("law", [2, 1])
def test_blocking_agrees_with_correlated_error(law):
    m = 20000
    tau = law_taus(law)
    x = series(40 + law, tau, 1.0 / K**2, m)
    cm = correlated_mean(x, 1.0)
    be = blocking_error(x)
    exact = exact_tau_int(tau)
    sel = exact <= 20.0
    _table(f"blocking vs correlated_mean.err, law q^{law}", cm.err, be)
    ratio = be[sel] / cm.err[sel]
    assert np.all(np.abs(ratio - 1) < 0.25), ratio
    assert np.all(be[exact >= 2] > 1.3 * cm.err_naive[exact >= 2])


def test_blocking_white_noise_and_short_series():
    rng = np.random.default_rng(8)
    x = rng.normal(size=(4096, 3))
    np.testing.assert_allclose(blocking_error(x), x.std(axis=0, ddof=1) / 64, rtol=0.1)
    few = rng.normal(size=(10, 2))  # fewer than 32 frames: level 0 only
    np.testing.assert_allclose(blocking_error(few), few.std(axis=0, ddof=1) / np.sqrt(10))
    assert blocking_error(np.ones((100, 1)))[0] == 0.0


# ----------------------------------------------------------------------------------------
# coverage of the 95 % interval (fast version; tests/physics has the long one)


def test_coverage_fast():
    m, seeds = 2000, 200  # >= 40 seeds, as required; 800 intervals
    ti = np.array([1.0, 2.5, 5.0, 10.0])
    tau = tau_for(ti)
    var = np.array([1.0, 0.5, 0.25, 0.125])
    cover = np.zeros((seeds, 4), dtype=bool)
    naive = np.zeros((seeds, 4), dtype=bool)
    for s in range(seeds):
        cm = correlated_mean(series(1000 + s, tau, var, m), 1.0)
        cover[s] = np.abs(cm.mean - var) <= 1.96 * cm.err
        naive[s] = np.abs(cm.mean - var) <= 1.96 * cm.err_naive
    print("\ntau_int/dt", ti, "coverage", cover.mean(0), "naive", naive.mean(0))
    assert 0.90 <= cover.mean() <= 0.99
    assert np.all(cover.mean(axis=0) >= 0.85)
    assert np.all(naive.mean(axis=0)[ti >= 2.5] < 0.85)


# ----------------------------------------------------------------------------------------
# check_equilibration


def _stationary(seed=50, m=4000, dt=0.5):
    tau = tau_for(np.geomspace(0.6, 20.0, 8), dt)
    return series(seed, tau, 1.0 / np.arange(1, 9) ** 2, m, dt=dt)


def test_stationary_series_is_equilibrated():
    x = _stationary()
    times = 10.0 + 0.5 * np.arange(x.shape[0])
    eq = check_equilibration(x, times)
    assert isinstance(eq, Equilibration)
    assert eq.verdicts == ("ok",) * 8 and eq.equilibrated
    assert eq.stationary_from == times[0] == 10.0
    assert eq.t_obs == pytest.approx(0.5 * x.shape[0])
    assert eq.z_crit == pytest.approx(stats.norm.isf(0.05 / 16))
    assert np.all(eq.z_drift < eq.z_crit) and eq.modes_checked.all()


def test_far_from_equilibrium_start_drifts():
    # h_k(0) = 0: the slow modes (tau = 40, 20 frames; |h|^2 relaxes as e^{-2t/tau}) grow for
    # several tau.  A transient that short is hidden in the noise of one interface (the drift
    # statistic grows as sqrt(interfaces * tau / T) / 2), so 2000 interfaces a frame, averaged
    # with frame_means, make it stand out.
    m, r = 400, 2000
    tau = np.array([40.0, 20.0, 1.0])
    var = np.array([1.0, 0.25, 0.1])
    rows = ou_hk2(np.random.default_rng(60), tau, var, m, replicas=r, zero_start=True)
    frames, x = frame_means(rows.reshape(m * r, 3), np.repeat(np.arange(m), r))
    np.testing.assert_array_equal(frames, np.arange(m))
    times = np.arange(m, dtype=float)
    eq = check_equilibration(x, times)
    print("\nfar from equilibrium:", eq.verdicts, eq.z_drift.round(2), eq.stationary_from)
    assert eq.verdicts[:2] == ("drift", "drift")
    assert not eq.equilibrated
    assert eq.stationary_from is None or eq.stationary_from > times[0]
    # the same run without its first 30 % (3 relaxation times of the slowest h) is fine
    late = check_equilibration(x[120:], times[120:])
    assert late.equilibrated and late.stationary_from == 120.0


def test_too_short_series():
    # slowest mode: window M dt = 3 tau_int.  Its tau_int estimated from so short a window is
    # biased low (and <= M dt / (2 c) whenever the windowing condition is met), so at the
    # default short_factor = 10 = 2 c it is usually not flagged (see check_equilibration's
    # Notes); a conservative short_factor flags it, while the well resolved modes stay "ok".
    m, runs = 300, 20
    tau = tau_for(np.array([100.0, 1.0, 0.6]))
    short50 = short10 = 0
    for seed in range(runs):
        x = series(70 + seed, tau, 1.0, m)
        eq = check_equilibration(x, np.arange(m, dtype=float), short_factor=50)
        assert "short" not in eq.verdicts[1:]  # T = 300 and 500 tau_int
        short50 += eq.verdicts[0] == "short" and not eq.equilibrated
        short10 += check_equilibration(x, np.arange(m, dtype=float)).verdicts[0] == "short"
    print(f"\nT = 3 tau_int: short in {short50} / {runs} runs (short_factor 50), {short10} (10)")
    assert short50 >= runs - 3  # ~3 % of such windows give tau_int ~ T / 60


def test_short_verdict_from_tau_int():
    x = _stationary(m=2000)
    eq = check_equilibration(x, np.arange(2000.0) * 0.5, short_factor=100)
    tau = integrated_time(x, 0.5).tau_int
    expect = tuple("short" if 1000.0 < 100 * t else "ok" for t in tau)
    assert eq.verdicts == expect and "short" in expect and not eq.equilibrated


def test_modes_mask_and_parameters():
    x = _stationary(m=2000)
    t = np.arange(2000.0)
    mask = np.array([True, False] * 4)
    eq = check_equilibration(x, t, modes=mask, alpha=0.01)
    assert eq.verdicts[1::2] == ("-",) * 4 and set(eq.verdicts[::2]) <= {"ok", "drift", "short"}
    assert eq.z_crit == pytest.approx(stats.norm.isf(0.01 / 8))
    np.testing.assert_array_equal(eq.modes_checked, mask)
    assert eq.z_drift.shape == (8,) and np.all(np.isfinite(eq.z_drift))
    # a step in an unchecked mode does not matter; in a checked one it is a drift
    y = x.copy()
    y[1000:, 1] += 10.0
    assert check_equilibration(y, t, modes=mask).verdicts[1] == "-"
    y[1000:, 0] += 0.5  # mode 0: near-white, std 1; z ~ 10
    eq = check_equilibration(y, t, modes=mask)
    assert eq.verdicts[0] == "drift" and not eq.equilibrated
    # a step at 35 % of the window: stationary from the start f = 0.4 on
    z = x.copy()
    z[:700] += 1.0
    eq = check_equilibration(z, t)
    assert eq.stationary_from in (t[800], t[1000])  # f = 0.4, or 0.5 after a false alarm
    assert check_equilibration(z, t, starts=(0.0, 0.1)).stationary_from is None


def test_nearly_equal_spacing_is_accepted_and_constant_series():
    rng = np.random.default_rng(9)
    t = np.arange(500.0) + rng.uniform(-0.004, 0.004, 500)
    eq = check_equilibration(np.ones((500, 2)), t)
    assert eq.equilibrated and eq.verdicts == ("ok", "ok") and np.all(eq.z_drift == 0)


# ----------------------------------------------------------------------------------------
# frame_means


def test_frame_means_two_rows_per_frame():
    rng = np.random.default_rng(11)
    per_frame = rng.normal(size=(5, 2, 3))  # 5 frames, 2 interfaces, 3 modes
    values = per_frame.reshape(10, 3)
    frame = np.repeat([4, 0, 9, 2, 7], 2)
    order = rng.permutation(10)
    frames, means = frame_means(values[order], frame[order])
    np.testing.assert_array_equal(frames, [0, 2, 4, 7, 9])
    expect = per_frame.mean(axis=1)[[1, 3, 0, 4, 2]]
    np.testing.assert_allclose(means, expect, rtol=1e-14)
    assert frames.dtype == np.int64 and means.shape == (5, 3)
    f2, m2 = frame_means(values, frame.astype(float))  # integral floats are fine
    np.testing.assert_array_equal(f2, frames)


# ----------------------------------------------------------------------------------------
# errors


def test_input_errors():
    x = np.random.default_rng(12).normal(size=(100, 3))
    t = np.arange(100.0)
    with pytest.raises(InputError, match=r"at least 4 frames.*M = 3"):
        integrated_time(x[:3], 1.0)
    with pytest.raises(InputError, match=r"at least 4 frames"):
        correlated_mean(x[:2], 1.0)
    with pytest.raises(InputError, match=r"at least 4 frames"):
        blocking_error(x[:1])
    with pytest.raises(InputError, match=r"at least 8 frames"):
        check_equilibration(x[:7], t[:7])
    with pytest.raises(InputError, match=r"`series` must have shape \(M, K\).*\(100,\)"):
        integrated_time(x[:, 0], 1.0)
    with pytest.raises(InputError, match=r"`series` must have shape \(M, K\)"):
        correlated_mean(x[:, :, None], 1.0)
    with pytest.raises(InputError, match=r"`series` must be a real array"):
        integrated_time([["a", "b"]] * 5, 1.0)
    for bad in (0.0, -1.0, np.nan, np.inf, "x"):
        with pytest.raises(InputError, match=r"`dt` must be"):
            integrated_time(x, bad)
    with pytest.raises(InputError, match=r"`c` must be"):
        correlated_mean(x, 1.0, c=0)
    y = x.copy()
    y[17, 2] = np.nan
    with pytest.raises(InputError, match=r"`series` must be finite; got nan at frame 17, mode 2"):
        integrated_time(y, 1.0)
    with pytest.raises(InputError, match=r"must be finite"):
        blocking_error(y)
    with pytest.raises(InputError, match=r"must be finite"):
        check_equilibration(y, t)
    with pytest.raises(InputError, match=r"`times` must have shape \(100,\)"):
        check_equilibration(x, t[:-1])
    with pytest.raises(InputError, match=r"`times` must be strictly increasing"):
        check_equilibration(x, t[::-1])
    uneven = t.copy()
    uneven[50:] += 0.5
    with pytest.raises(InputError, match=r"frames are not equally spaced"):
        check_equilibration(x, uneven)
    with pytest.raises(InputError, match=r"`times` must be finite"):
        check_equilibration(x, np.where(t == 5, np.nan, t))
    with pytest.raises(InputError, match=r"`modes` must be a boolean mask of shape \(3,\)"):
        check_equilibration(x, t, modes=[True, False])
    with pytest.raises(InputError, match=r"`modes` must be a boolean mask"):
        check_equilibration(x, t, modes=[1, 0, 1])
    with pytest.raises(InputError, match=r"`modes` selects no mode"):
        check_equilibration(x, t, modes=[False] * 3)
    with pytest.raises(InputError, match=r"`alpha` must be in \(0, 1\)"):
        check_equilibration(x, t, alpha=1.5)
    with pytest.raises(InputError, match=r"`short_factor` must be"):
        check_equilibration(x, t, short_factor=-1)
    with pytest.raises(InputError, match=r"`starts` must be"):
        check_equilibration(x, t, starts=(0.0, 1.0))
    with pytest.raises(InputError, match=r"`values` must have shape \(R, K\)"):
        frame_means(np.ones(4), np.arange(4))
    with pytest.raises(InputError, match=r"`frame` must have shape \(4,\)"):
        frame_means(np.ones((4, 2)), np.arange(3))
    with pytest.raises(InputError, match=r"`frame` must hold integer"):
        frame_means(np.ones((4, 2)), [0, 0.5, 1, 1])
    with pytest.raises(InputError, match=r"`values` must be finite; row 2 \(frame 1\)"):
        frame_means([[1.0], [2.0], [np.nan], [4.0]], [0, 0, 1, 1])

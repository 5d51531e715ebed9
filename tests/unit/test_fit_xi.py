"""fit_xi, fit_power_law, equilibration_time: exact answers, coverage on model data, failures."""

import json
import math

import numpy as np
import pytest
from scipy import integrate, stats

from interfacelab.analysis.fit_xi import (
    FLAT,
    UNRESOLVED,
    PowerLawFit,
    XiFit,
    equilibration_time,
    fit_power_law,
    fit_xi,
)
from interfacelab.errors import InputError

L = 100.0
Q = 2 * np.pi * np.arange(1, 51) / L
A_TRUE = 0.45
N_FRAMES = 50  # frames averaged per window: y_k ~ model_k Gamma(50, 1/50)
T = np.geomspace(100, 20000, 15)
B_TRUE, ALPHA_TRUE = 0.8, 0.4


def _model(xi, a=A_TRUE, q=Q):
    return a / (q**2 + xi**-2.0)


def _window(rng, xi, q=Q, n=N_FRAMES):
    m = _model(xi, q=q)
    return m * rng.gamma(n, 1.0 / n, q.size), m / np.sqrt(n)


def _coverage_theory(dof, confidence=0.95):
    """Exact coverage of +- t sqrt(max(1, chi2_red)) sigma for a linear model, Gaussian noise."""
    tq = stats.t.ppf(0.5 + confidence / 2, dof)

    def f(w):
        return (2 * stats.norm.cdf(tq * math.sqrt(max(1.0, w / dof))) - 1) * stats.chi2.pdf(w, dof)

    return integrate.quad(f, 0, np.inf, limit=200)[0]


# ---------------------------------------------------------------- fit_xi


@pytest.mark.parametrize("xi", [3.0, 10.0, 30.0])
def test_exact_model_data_recovers_a_and_xi(xi):
    y = _model(xi)
    fit = fit_xi(Q, y, y / np.sqrt(N_FRAMES))
    assert isinstance(fit, XiFit) and fit.success
    assert fit.A == pytest.approx(A_TRUE, rel=1e-6)
    assert fit.xi == pytest.approx(xi, rel=1e-6)
    assert fit.n_modes == 50 and fit.chi2_reduced < 1e-12
    assert fit.A_ci[0] < A_TRUE < fit.A_ci[1] and fit.xi_ci[0] < xi < fit.xi_ci[1]
    # With 14 % errors per mode xi = 30 (u = 0.28 q_min^2) is found but not bounded above.
    assert fit.message == ("ok" if xi < 20 else UNRESOLVED)
    assert (fit.xi_ci[1] == math.inf) == (xi > 20)
    assert fit.cov.shape == (2, 2) and not fit.cov.flags.writeable
    # chi2 = 0 < 1: the error bars are used unscaled, so the width is the error-bar width.
    s = stats.t.ppf(0.975, 48) * fit.A_err / fit.A
    assert fit.A_ci[1] - fit.A_ci[0] == pytest.approx(2 * fit.A * np.sinh(s))


def _profile_chi2(u, y, e):
    """chi^2 of the best A at fixed u = xi^-2 (A by weighted linear least squares)."""
    f = 1 / (Q**2 + u)
    a = np.sum(f * y / e**2) / np.sum(f * f / e**2)
    return np.sum(((y - a * f) / e) ** 2)


def test_xi_interval_is_the_profile_interval_of_u():
    rng = np.random.default_rng(7)
    y, e = _window(rng, 10.0)
    fit = fit_xi(Q, y, e, confidence=0.9)
    assert fit.message == "ok"
    chi2_min = fit.chi2_reduced * 48
    assert _profile_chi2(fit.xi**-2, y, e) == pytest.approx(chi2_min, rel=1e-9)
    crit = stats.t.ppf(0.95, 48) ** 2 * max(1.0, fit.chi2_reduced)
    for end in fit.xi_ci:
        assert _profile_chi2(end**-2.0, y, e) - chi2_min == pytest.approx(crit, rel=1e-6)
    # A: interval symmetric in ln A from the scaled covariance.
    s = stats.t.ppf(0.95, 48) * fit.A_err / fit.A
    assert fit.A_ci == pytest.approx((fit.A * np.exp(-s), fit.A * np.exp(s)), rel=1e-12)
    # cov: (J^T W J)^-1 in (A, u), scaled, and xi_err = sigma_u |dxi/du| = sigma_u xi^3 / 2.
    cov_au = np.linalg.inv(_jtj(fit.A, fit.xi**-2, e)) * max(1.0, fit.chi2_reduced)
    assert fit.A_err == pytest.approx(math.sqrt(cov_au[0, 0]), rel=1e-6)
    assert 2 * fit.xi_err / fit.xi**3 == pytest.approx(math.sqrt(cov_au[1, 1]), rel=1e-6)


def _jtj(a, u, e):
    j = np.column_stack((1 / (Q**2 + u), -a / (Q**2 + u) ** 2)) / e[:, None]
    return j.T @ j


def test_flat_spectrum_bounds_xi_from_above_only():
    # xi = 0.1 << 1/q_max = 0.32: a nearly flat spectrum.  With 10 % errors the data exclude
    # A/q^2 and bound xi; with 50 % errors they cannot tell it from a flat one (lower end 0),
    # and a Wald interval on u would have wrongly reached u = 0 (xi = inf) as well.
    y = _model(0.1)
    fit = fit_xi(Q, y, 0.1 * y)
    assert fit.success and fit.message == "ok"
    assert fit.xi == pytest.approx(0.1, rel=1e-6) and 0 < fit.xi_ci[0] < 0.1 < fit.xi_ci[1]
    loose = fit_xi(Q, y, 0.5 * y)
    assert loose.success and loose.xi == pytest.approx(0.1, rel=1e-6)
    assert loose.xi_ci[0] == 0.0 and 0.1 < loose.xi_ci[1] < 1 / Q[-1]
    assert loose.message.startswith(FLAT) and UNRESOLVED not in loose.message
    # A best fit that is flat (or rising with q) leaves A and xi degenerate: failure.
    for yy in (np.ones(50), Q):
        bad = fit_xi(Q, yy, 0.1 * yy)
        assert not bad.success and "flat over the range" in bad.message and math.isnan(bad.xi)


def test_q_range_is_inclusive_and_selects_modes():
    y = _model(5.0)
    fit = fit_xi(Q, y, 0.1 * y, q_range=(Q[2], Q[11]))
    assert fit.n_modes == 10 and fit.xi == pytest.approx(5.0, rel=1e-6)
    assert fit_xi(Q, y, 0.1 * y, q_range=(0.0, np.inf)).n_modes == 50


@pytest.mark.parametrize("xi", [3.0, 10.0, 30.0])
def test_intervals_cover_truth_on_noisy_model_spectra(xi):
    # Must-show: fit_xi recovers xi from synthetic spectra generated from the model with noise,
    # within its CIs.  Measured (seeds 0..299): A 96.3/96.7/96.7 %, xi 94.3/95.7/96.7 % for
    # xi = 3/10/30 (1000 other seeds: xi 95.7/96.1/96.5 %); the t-with-max(1, chi2) interval at
    # 48 dof has exact coverage 96.2 % in the linear Gaussian case.  xi = 30 is unresolved
    # (interval open to inf) in 53 % of these seeds.
    n_seeds = 300
    cover_a = cover_xi = unresolved = 0
    for seed in range(n_seeds):
        y, e = _window(np.random.default_rng(seed), xi)
        fit = fit_xi(Q, y, e)
        assert fit.success
        cover_a += fit.A_ci[0] <= A_TRUE <= fit.A_ci[1]
        cover_xi += fit.xi_ci[0] <= xi <= fit.xi_ci[1]
        unresolved += UNRESOLVED in fit.message
    assert 0.90 <= cover_a / n_seeds <= 0.99
    assert 0.90 <= cover_xi / n_seeds <= 0.99
    if xi < 20:
        assert unresolved == 0
    else:
        assert unresolved > n_seeds / 4


def test_unresolved_xi_reports_message_and_open_interval():
    # xi = 1000 >> 1/q_min = 15.9 with L = 100: A / (q^2 + 1e-6) is CWT-like on these modes.
    y = _model(1000.0)
    exact = fit_xi(Q, y, y / np.sqrt(N_FRAMES))
    assert exact.success and UNRESOLVED in exact.message
    assert exact.xi_ci[1] == math.inf and exact.xi_ci[0] > 1 / Q[0]
    assert exact.A == pytest.approx(A_TRUE, rel=1e-6)

    yn, e = _window(np.random.default_rng(3), 1000.0)
    noisy = fit_xi(Q, yn, e)
    assert noisy.success and UNRESOLVED in noisy.message
    assert noisy.xi_ci[1] == math.inf and noisy.xi_ci[0] > 1 / Q[0]
    assert noisy.A_ci[0] <= A_TRUE <= noisy.A_ci[1]
    if noisy.xi == math.inf:  # best fit on the bound u = 0
        assert noisy.cov[1, 1] == math.inf and noisy.xi_err == math.inf
    d = json.loads(json.dumps(noisy.to_dict(), allow_nan=False))
    assert d["xi_ci"][1] is None and d["success"] is True


def test_too_few_modes_and_dropped_modes():
    y = _model(5.0)
    fit = fit_xi(Q, y, 0.1 * y, q_range=(Q[0], Q[1]))
    assert not fit.success and "2 usable mode(s)" in fit.message and "at least 3" in fit.message
    assert math.isnan(fit.A) and fit.n_modes == 2
    y2 = y.copy()
    y2[[0, 5]] = np.nan
    e2 = 0.1 * y
    e2[7] = 0.0
    fit = fit_xi(Q, y2, e2)
    assert fit.success and fit.n_modes == 47
    assert "3 modes with non-finite or non-positive y or y_err dropped" in fit.message
    assert fit.xi == pytest.approx(5.0, rel=1e-6)


@pytest.mark.parametrize(
    "kwargs, needle",
    [
        ({"y": np.ones(3)}, "`y` must have the length of `q`"),
        ({"y_err": np.ones((50, 1))}, "`y_err` must be 1-D"),
        ({"q_range": (2.0, 1.0)}, "`q_range`"),
        ({"q_range": (-1.0, 1.0)}, "`q_range`"),
        ({"q_range": 3.0}, "`q_range`"),
        ({"confidence": 1.0}, "`confidence`"),
    ],
)
def test_fit_xi_bad_input(kwargs, needle):
    args = {"q": Q, "y": _model(5.0), "y_err": 0.1 * _model(5.0)}
    args.update(kwargs)
    q, y, e = args.pop("q"), args.pop("y"), args.pop("y_err")
    with pytest.raises(InputError, match=needle.replace("(", r"\(")):
        fit_xi(q, y, e, **args)


# ---------------------------------------------------------------- fit_power_law


def test_power_law_exact():
    xi = B_TRUE * T**ALPHA_TRUE
    fit = fit_power_law(T, xi, 0.05 * xi)
    assert isinstance(fit, PowerLawFit) and fit.success and fit.message == "ok"
    assert fit.B == pytest.approx(B_TRUE, rel=1e-10)
    assert fit.alpha == pytest.approx(ALPHA_TRUE, rel=1e-10)
    assert fit.n_points == 15 and fit.chi2_reduced < 1e-20
    assert fit.B_ci[0] < B_TRUE < fit.B_ci[1] and fit.alpha_ci[0] < ALPHA_TRUE < fit.alpha_ci[1]
    assert np.allclose(fit.predict(T), xi, rtol=1e-10)
    # cov is of (ln B, alpha): the ordinary weighted-line formula with sigma = 0.05.
    x = np.column_stack((np.ones(15), np.log(T)))
    assert np.allclose(fit.cov, np.linalg.inv(x.T @ x) * 0.05**2, rtol=1e-8)
    json.dumps(fit.to_dict(), allow_nan=False)


def test_power_law_intervals_cover_truth():
    # Measured (seeds 0..399): B 98.0 %, alpha 97.75 %; exact coverage of the interval at
    # 13 dof in the linear Gaussian case is 97.6 % (max(1, chi2) inflation).
    xi0 = B_TRUE * T**ALPHA_TRUE
    n_seeds = 400
    cover_b = cover_alpha = 0
    for seed in range(n_seeds):
        rng = np.random.default_rng(seed)
        xi = xi0 * (1 + 0.05 * rng.standard_normal(T.size))
        fit = fit_power_law(T, xi, 0.05 * xi)
        cover_b += fit.B_ci[0] <= B_TRUE <= fit.B_ci[1]
        cover_alpha += fit.alpha_ci[0] <= ALPHA_TRUE <= fit.alpha_ci[1]
    theory = _coverage_theory(13)
    sd = math.sqrt(theory * (1 - theory) / n_seeds)
    for c in (cover_b / n_seeds, cover_alpha / n_seeds):
        assert 0.90 <= c <= 0.99 and abs(c - theory) < 4 * sd


def test_power_law_t_range_and_dropped_points():
    xi = B_TRUE * T**ALPHA_TRUE
    err = 0.05 * xi
    xi2, err2 = xi.copy(), err.copy()
    xi2[3] = np.inf  # an unresolved window
    err2[5] = np.inf
    err2[6] = np.nan
    fit = fit_power_law(T, xi2, err2, t_range=(T[1], T[12]))
    assert fit.success and fit.n_points == 12 - 3
    assert "1 points with non-finite (unresolved) or non-positive xi dropped" in fit.message
    assert "2 points with non-finite or non-positive xi_err dropped" in fit.message
    assert fit.alpha == pytest.approx(ALPHA_TRUE, rel=1e-10)
    few = fit_power_law(T[:2], xi[:2], err[:2])
    assert not few.success and "at least 3" in few.message and math.isnan(few.alpha)
    with pytest.raises(InputError, match="`xi_err` must have the length of `t`"):
        fit_power_law(T, xi, err[:3])


def test_end_to_end_windows_to_alpha():
    # Windows of noisy model spectra with xi(t) = B t^alpha (xi = 5 ... 42 against
    # 1/q_min = 15.9), each fitted with fit_xi; fit_power_law on the fitted xi(t) recovers alpha
    # within its interval.  Measured over seeds 0..49: 47/50 (94 %); points of windows whose
    # best fit is xi = inf are dropped (8 of 50 seeds drop one).
    n_seeds = 50
    covered = 0
    for seed in range(n_seeds):
        rng = np.random.default_rng(1000 + seed)
        fits = [fit_xi(Q, *_window(rng, B_TRUE * t**ALPHA_TRUE)) for t in T]
        xi = [f.xi for f in fits]
        err = [f.xi_err for f in fits]
        pl = fit_power_law(T, xi, err)
        assert pl.success and pl.n_points >= 12
        covered += pl.alpha_ci[0] <= ALPHA_TRUE <= pl.alpha_ci[1]
    assert covered >= 0.85 * n_seeds


# ---------------------------------------------------------------- equilibration_time


def test_equilibration_time_exact():
    xi = B_TRUE * T**ALPHA_TRUE
    fit = fit_power_law(T, xi, 0.05 * xi)
    t_eq, ci = equilibration_time(fit, L)
    assert t_eq == pytest.approx((L / (2 * np.pi * B_TRUE)) ** (1 / ALPHA_TRUE), rel=1e-10)
    assert ci[0] < t_eq < ci[1]
    t3, _ = equilibration_time(fit, L, factor=3.0)
    assert t3 == pytest.approx((3 * L / (2 * np.pi * B_TRUE)) ** (1 / ALPHA_TRUE), rel=1e-10)
    assert fit.predict(t3) == pytest.approx(3 * L / (2 * np.pi), rel=1e-10)
    # Delta method in log space by hand.
    g = np.array([-1 / ALPHA_TRUE, -math.log(t_eq) / ALPHA_TRUE])
    half = stats.t.ppf(0.975, 13) * math.sqrt(g @ fit.cov @ g)
    assert ci[0] == pytest.approx(t_eq * math.exp(-half), rel=1e-8)
    assert ci[1] == pytest.approx(t_eq * math.exp(half), rel=1e-8)


def test_equilibration_time_interval_covers():
    xi0 = B_TRUE * T**ALPHA_TRUE
    t_true = (L / (2 * np.pi * B_TRUE)) ** (1 / ALPHA_TRUE)
    n_seeds = 200  # measured: 98.5 %
    covered = 0
    for seed in range(n_seeds):
        xi = xi0 * (1 + 0.05 * np.random.default_rng(seed).standard_normal(T.size))
        _, ci = equilibration_time(fit_power_law(T, xi, 0.05 * xi), L)
        covered += ci[0] <= t_true <= ci[1]
    assert 0.90 <= covered / n_seeds <= 0.995


def test_equilibration_time_bad_input():
    xi = B_TRUE * T**ALPHA_TRUE
    fit = fit_power_law(T, xi, 0.05 * xi)
    with pytest.raises(InputError, match="`length`"):
        equilibration_time(fit, -1.0)
    with pytest.raises(InputError, match="`factor`"):
        equilibration_time(fit, L, factor=0.0)
    with pytest.raises(InputError, match="did not succeed"):
        equilibration_time(fit_power_law(T[:2], xi[:2], xi[:2]), L)
    shrinking = fit_power_law(T, 1 / xi, 0.05 / xi)
    with pytest.raises(InputError, match="`fit.alpha` must be > 0"):
        equilibration_time(shrinking, L)
    with pytest.raises(InputError, match="`fit` must be a PowerLawFit"):
        equilibration_time(object(), L)

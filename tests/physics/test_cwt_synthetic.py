"""Synthetic capillary-wave interfaces through compute_spectrum + average_spectrum + fit_cwt.

Each interface is a periodic profile of n = L points whose Fourier modes are drawn with
``<|h_k|^2> = kT / (gamma L q^2)`` (paper eq. 4): complex Gaussian for 0 < k < n/2 and,
for even n, a real Gaussian Nyquist mode of the same mean square.  The points are handed over
unwrapped (a random whole number of grid steps past y = 0), so the periodic wrap and sort are
exercised; they lie on the resampling grid, so PCHIP reproduces them exactly and the spectrum is
exactly the drawn one.
"""

import numpy as np
import pytest
from scipy import stats

from interfacelab.analysis.fit_cwt import fit_cwt
from interfacelab.analysis.spectrum import average_spectrum, compute_spectrum, parseval_w2

KT = 0.01


def cwt_mean_hk2(L, n, gamma, kt=KT):
    q = 2 * np.pi * np.arange(1, n // 2 + 1) / L
    return q, kt / (gamma * L * q**2)


def synthetic_interfaces(rng, L, gamma, n_lines, n=None, kt=KT):
    """``(points, offsets, periods)`` of ``n_lines`` CWT interfaces of period ``L``."""
    n = int(L) if n is None else n
    _, s = cwt_mean_hk2(L, n, gamma, kt)
    c = np.zeros((n_lines, n // 2 + 1), dtype=complex)
    c[:, 1:] = np.sqrt(s / 2) * (
        rng.standard_normal((n_lines, n // 2)) + 1j * rng.standard_normal((n_lines, n // 2))
    )
    if n % 2 == 0:  # the Nyquist coefficient of a real profile is real: all variance in one part
        c[:, -1] = np.sqrt(s[-1]) * rng.standard_normal(n_lines)
    h = np.fft.irfft(n * c, n, axis=1)  # so that FFT(h)_k / n = c_k
    shift = rng.integers(0, 3 * n, n_lines)
    j = np.arange(n)
    y = ((j[None, :] + shift[:, None]) * L / n).ravel()
    pts = np.column_stack([y, h.ravel()])
    offsets = np.arange(n_lines + 1, dtype=np.int64) * n
    return pts, offsets, np.full(n_lines, float(L))


def spectrum_fit(rng, L, gamma, n_frames=25, n_interfaces=2, **kw):
    pts, offs, per = synthetic_interfaces(rng, L, gamma, n_frames * n_interfaces)
    sp = compute_spectrum(pts, offs, per)
    mean, err = average_spectrum(sp.hk2)
    return sp, fit_cwt(sp.q, mean, err, sp.length, kt=KT, gamma0=gamma, **kw)


def test_synthetic_modes_have_cwt_statistics():
    rng = np.random.default_rng(0)
    L, gamma, m = 32, 0.1, 20000
    pts, offs, per = synthetic_interfaces(rng, L, gamma, m)
    sp = compute_spectrum(pts, offs, per)
    _, s = cwt_mean_hk2(L, L, gamma)
    ratio = sp.hk2 / s
    mean = ratio.mean(axis=0)
    np.testing.assert_allclose(mean, 1.0, atol=4 * np.sqrt(2 / m))
    rel_var = ratio.var(axis=0)
    np.testing.assert_allclose(rel_var[:-1], 1.0, atol=0.15)  # exponential: variance = mean^2
    assert rel_var[-1] == pytest.approx(2.0, abs=0.3)  # Nyquist: chi^2_1, variance = 2 mean^2
    # Parseval and CWT width (paper eq. 6)
    np.testing.assert_allclose(sp.w2, parseval_w2(sp.hk2, sp.n_points), rtol=1e-12)
    w2_exact = 2 * s[:-1].sum() + s[-1]
    assert sp.w2.mean() == pytest.approx(w2_exact, rel=4 * np.sqrt(2 / m))
    # kT L / (12 gamma) is the n -> infinity limit; the modes above n/2 are missing here
    assert w2_exact == pytest.approx(KT * L / (12 * gamma) * (1 - 12 / (np.pi**2 * L)), rel=0.005)


@pytest.mark.parametrize("L", [32, 64, 100])
@pytest.mark.parametrize("gamma", [0.01, 0.1, 1.0])
def test_recovers_kt_over_gamma(L, gamma):
    # 20 fixed seeds per case, 25 frames x 2 interfaces each.  A 95% interval misses by chance
    # one time in 20, so demand at least 16 hits of 20 (a miss count of 5 or more has
    # probability < 1% at the measured coverage); the coverage itself is measured below.
    truth = KT / gamma
    hits, estimates, a_values = 0, [], []
    for i in range(20):
        rng = np.random.default_rng(np.random.SeedSequence([7, L, int(gamma * 1000), i]))
        sp, fit = spectrum_fit(rng, L, gamma)
        assert sp.n_points == L and sp.periodic and sp.n_reordered == 0
        assert fit.success and fit.n_modes == int(np.sum(sp.q**2 < 5))
        lo, hi = fit.kt_over_gamma_eff_ci
        hits += lo < truth < hi
        estimates.append(fit.kt_over_gamma_eff)
        a_values.append(fit.A)  # gamma0 = gamma: CWT holds, A = 1
        assert fit.A == pytest.approx(gamma / KT * fit.kt_over_gamma_eff)
    assert hits >= 16
    assert np.median(estimates) == pytest.approx(truth, rel=0.05)
    assert np.median(a_values) == pytest.approx(1.0, rel=0.05)


def _coverage(configs, n_seeds, n_frames, confidence=0.95):
    hits = {True: 0, False: 0}
    ratios = []
    total = 0
    for L, gamma in configs:
        for i in range(n_seeds):
            rng = np.random.default_rng(np.random.SeedSequence([n_frames, L, int(gamma * 1000), i]))
            pts, offs, per = synthetic_interfaces(rng, L, gamma, 2 * n_frames)
            sp = compute_spectrum(pts, offs, per)
            mean, err = average_spectrum(sp.hk2)
            truth = KT / gamma
            for weighted in (True, False):
                fit = fit_cwt(sp.q, mean, err, sp.length, weighted=weighted, confidence=confidence)
                lo, hi = fit.kt_over_gamma_eff_ci
                hits[weighted] += lo < truth < hi
                if weighted:
                    ratios.append(fit.kt_over_gamma_eff / truth)
            total += 1
    return hits[True] / total, hits[False] / total, np.asarray(ratios)


@pytest.mark.parametrize("L", [32, 64, 100])
def test_ci_coverage_weighted(L, record_property):
    weighted, unweighted, ratios = _coverage([(L, 0.1)], n_seeds=300, n_frames=25)
    record_property("coverage_weighted", weighted)
    record_property("coverage_unweighted", unweighted)
    print(f"L={L}: 95% CI coverage weighted {weighted:.3f}, unweighted {unweighted:.3f}")
    assert 0.90 <= weighted <= 0.99
    assert 0.0 <= unweighted <= 1.0  # reported only: expected to be poor
    assert abs(ratios.mean() - 1) < 4 * ratios.std() / np.sqrt(ratios.size)  # unbiased


@pytest.mark.physics
@pytest.mark.parametrize("n_frames", [10, 20, 50])
def test_ci_coverage_all_cases(n_frames, capsys):
    configs = [(L, g) for L in (32, 64, 100) for g in (0.01, 0.1, 1.0)]
    weighted, unweighted, ratios = _coverage(configs, n_seeds=1000, n_frames=n_frames)
    n = len(configs) * 1000
    with capsys.disabled():
        print(
            f"\n{n_frames} frames x 2 interfaces, {n} fits: 95% CI coverage weighted "
            f"{weighted:.3f}, unweighted {unweighted:.3f}; mean B/truth {ratios.mean():.4f}"
        )
    assert 0.90 <= weighted <= 0.99
    assert 0.0 <= unweighted <= 1.0
    assert abs(ratios.mean() - 1) < 4 * ratios.std() / np.sqrt(ratios.size)


@pytest.mark.physics
def test_own_error_weights_bias_low_model_weights_do_not(capsys):
    # weights 1/hk2_err^2 from each mode's own sample favour modes that came out low
    L, gamma, n_frames, n_seeds = 64, 0.1, 20, 600
    truth = KT / gamma
    ours, naive = [], []
    for i in range(n_seeds):
        rng = np.random.default_rng(np.random.SeedSequence([99, i]))
        pts, offs, per = synthetic_interfaces(rng, L, gamma, 2 * n_frames)
        sp = compute_spectrum(pts, offs, per)
        mean, err = average_spectrum(sp.hk2)
        ours.append(fit_cwt(sp.q, mean, err, sp.length).kt_over_gamma_eff / truth)
        sel = sp.q**2 < 5
        x, y, sig = 1 / sp.q[sel] ** 2, L * mean[sel], L * err[sel]
        w = 1 / sig**2
        naive.append(np.sum(w * x * y) / np.sum(w * x * x) / truth)
    ours, naive = np.asarray(ours), np.asarray(naive)
    se = ours.std() / np.sqrt(n_seeds)
    with capsys.disabled():
        print(
            f"\nmean B/truth: model-proportional weights {ours.mean():.4f}, "
            f"own-error weights {naive.mean():.4f}"
        )
    assert abs(ours.mean() - 1) < 4 * se
    assert naive.mean() < 1 - 10 * se
    t = stats.ttest_rel(ours, naive)
    assert t.pvalue < 1e-6

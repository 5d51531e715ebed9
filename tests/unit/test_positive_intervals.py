"""Intervals of positive quantities stay positive and cover: kT/gamma_eff of fit_cwt on
spectra of 3-8 modes with large relative errors, A of fit_xi, gamma_eff of fit_bridge, B1 and
B2 of fit_sharpening."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from interfacelab.analysis._least_squares import positive_interval
from interfacelab.analysis.fit_bridge import fit_bridge
from interfacelab.analysis.fit_cwt import fit_cwt
from interfacelab.analysis.fit_sharpening import fit_sharpening
from interfacelab.analysis.fit_xi import fit_xi
from interfacelab.models.bridge import simulate_bridge

B_TRUE = 0.3
LENGTH = 64.0


def _spectrum(rng, n_modes, n_frames):
    """hk2 of the first ``n_modes`` modes, each the mean of ``n_frames`` exponential samples
    (|h_k|^2 of a complex Gaussian mode) of mean B / (L q^2); err = std / sqrt(M)."""
    q = 2 * np.pi * np.arange(1, n_modes + 1) / LENGTH
    samples = rng.exponential(1.0, (n_frames, n_modes)) * B_TRUE / (LENGTH * q**2)
    return q, samples.mean(axis=0), samples.std(axis=0, ddof=1) / math.sqrt(n_frames)


def _cwt_coverage(seeds, frames=None):
    """Coverage of the 95% interval and the smallest lower bound / B, over ``seeds``; modes
    drawn from 3..8 and frames from 20..200 (or fixed) per seed."""
    inside, lowest, wald_negative = 0, math.inf, 0
    for seed in seeds:
        rng = np.random.default_rng(seed)
        k = int(rng.integers(3, 9))
        m = int(rng.integers(20, 201)) if frames is None else frames
        q, hk2, err = _spectrum(rng, k, m)
        fit = fit_cwt(q, hk2, err, LENGTH, q2_max=1e9)
        assert fit.success and fit.n_modes == k
        lo, hi = fit.kt_over_gamma_eff_ci
        inside += lo <= B_TRUE <= hi
        lowest = min(lowest, lo / B_TRUE)
        half = stats.t.ppf(0.975, k - 1) * fit.kt_over_gamma_eff_err
        wald_negative += fit.kt_over_gamma_eff - half <= 0
    return inside / len(seeds), lowest, wald_negative


def test_positive_interval_is_symmetric_in_the_logarithm():
    lo, hi = positive_interval(2.0, 0.5, 1.96)
    assert lo == pytest.approx(2.0 * math.exp(-0.49)) and hi == pytest.approx(2.0 * math.exp(0.49))
    assert math.log(hi / 2.0) == pytest.approx(math.log(2.0 / lo))
    # a relative error of 80%: the Wald interval 2 -+ 3.14 would cross 0
    lo, hi = positive_interval(2.0, 1.6, 1.96)
    assert 0 < lo < 2.0 < hi
    # small relative errors: the Wald interval to first order
    lo, hi = positive_interval(2.0, 1e-4, 1.96)
    assert (lo, hi) == pytest.approx((2.0 - 1.96e-4, 2.0 + 1.96e-4), rel=1e-8)
    assert positive_interval(2.0, math.inf, 1.96) == (0.0, math.inf)
    assert all(math.isnan(v) for v in positive_interval(-1.0, 0.1, 1.96))


def test_cwt_interval_coverage_on_few_modes():
    # Measured: seeds 0..299 (frames 20..200) 0.957, lowest lower bound 0.52 B; seeds
    # 300..599 with 20 frames 0.947, lowest 0.17 B, and there the symmetric interval
    # B -+ t se would have reached below 0 in 8 fits.  4000 seeds in the physics test.
    coverage, lowest, _ = _cwt_coverage(range(300))
    assert 0.93 <= coverage <= 0.99
    assert lowest > 0
    coverage20, lowest20, wald_negative = _cwt_coverage(range(300, 600), frames=20)
    assert 0.93 <= coverage20 <= 0.99 and lowest20 > 0
    assert wald_negative >= 1  # the old symmetric interval crossed 0 on some of these


def test_cwt_interval_that_crossed_zero_stays_positive():
    # 3 modes from 5 frames: relative errors of ~45% per mode; the symmetric interval of this
    # seed would be [-0.015, 0.517] (B = 0.251); in ln B it is [0.087, 0.725].
    rng = np.random.default_rng(1)
    q, hk2, err = _spectrum(rng, 3, 5)
    fit = fit_cwt(q, hk2, err, LENGTH, q2_max=1e9, kt=0.01, gamma0=0.02)
    half = stats.t.ppf(0.975, 2) * fit.kt_over_gamma_eff_err
    assert fit.kt_over_gamma_eff - half < 0
    lo, hi = fit.kt_over_gamma_eff_ci
    assert (lo, hi) == pytest.approx((0.0868, 0.7251), abs=1e-4)
    assert 0 < lo < fit.kt_over_gamma_eff < hi
    assert fit.A_ci[0] > 0 and fit.A_ci == pytest.approx((2 * lo, 2 * hi))


@pytest.mark.physics
def test_cwt_interval_coverage_many_seeds(capsys):
    # Measured (seeds 10000..13999): frames 20..200 0.9635 (lowest lower bound 0.22 B; the
    # symmetric interval below 0 in 3 fits), 20 frames 0.9567 (0.11 B; 105 fits), 50 frames
    # 0.9530 (0.26 B; 6 fits).
    res = {}
    for frames in (None, 20, 50):
        res[frames] = _cwt_coverage(range(10_000, 14_000), frames=frames)
    with capsys.disabled():
        for frames, (c, lo, neg) in res.items():
            print(f"\nframes {frames or '20..200'}: coverage {c:.4f}, lowest lo/B {lo:.3f}, "
                  f"Wald interval below 0 in {neg} of 4000")
    for c, lo, _ in res.values():
        assert 0.935 <= c <= 0.975 and lo > 0


def test_xi_amplitude_interval_positive_with_large_errors():
    # 8 modes with 60% errors (xi = 10, L = 100): the symmetric interval A -+ t sigma_A
    # reaches below 0 in 5 of these 30 windows; the interval in ln A never does.
    q = 2 * np.pi * np.arange(1, 9) / 100
    rng = np.random.default_rng(3)
    wald_negative = 0
    for _ in range(30):
        y = 0.45 / (q**2 + 10.0**-2) * rng.gamma(3.0, 1 / 3, q.size)
        fit = fit_xi(q, y, 0.6 * y)
        assert fit.success
        assert 0 < fit.A_ci[0] < fit.A < fit.A_ci[1]
        wald_negative += fit.A - stats.t.ppf(0.975, 6) * fit.A_err <= 0
    assert wald_negative == 5


def test_bridge_interval_positive_and_finite_for_few_samples():
    # Measured (seeds 0..299, L = 16, harmonic): coverage 0.977 / 0.920 / 0.927 for 3 / 5 / 10
    # samples (the old t interval on <Var>: 0.867 / 0.907 for 5 / 10 samples).
    inside = 0
    for seed in range(60):
        h = simulate_bridge("harmonic", kt=0.01, gamma=0.02, length=16, samples=5, seed=seed)
        fit = fit_bridge(h, kt=0.01, potential="harmonic", gamma=0.02)
        lo, hi = fit.gamma_eff_ci
        assert 0 < lo < fit.gamma_eff < hi < math.inf
        inside += lo <= fit.prediction <= hi
    assert inside >= 50


def test_sharpening_intervals_positive_with_large_errors():
    x = np.geomspace(4, 2560, 5)
    a_true = 1 / (0.093**2 * x + 1.565)
    rng = np.random.default_rng(8)
    for _ in range(100):
        a = a_true * (1 + 0.3 * rng.standard_normal(x.size)).clip(0.2)
        fit = fit_sharpening(x, a, 0.3 * a_true)
        assert fit.success
        if fit.B1 > 0:
            assert 0 < fit.B1_ci[0] < fit.B1 < fit.B1_ci[1]
        if fit.B2 > 0:
            assert 0 < fit.B2_ci[0] < fit.B2 < fit.B2_ci[1]

"""Exact equilibrium predictions of the bridge model (interfacelab.analysis.bridge_theory)."""

import itertools
import math

import numpy as np
import pytest

from interfacelab.analysis.bridge_theory import (
    predict_gamma_eff,
    predict_gamma_eff_paper,
    predict_variance_profile,
    slope_variance,
)
from interfacelab.errors import InputError

# the paper's grid (Fig. 2): kT and gamma in GRID, c in CUSPS
GRID = (0.005, 0.01, 0.02, 0.04)
CUSPS = (0.004, 0.008, 0.016, 0.032)
PAPER_GRID = list(itertools.product(GRID, GRID, CUSPS))


def _a(kt, gamma, cusp):
    return cusp / math.sqrt(gamma * kt)


def test_harmonic_and_cusp_exact():
    for method in ("quad", "closed"):
        assert slope_variance("harmonic", kt=0.03, gamma=0.02, method=method) == pytest.approx(
            1.5, rel=1e-12
        )
        assert slope_variance("cusp", kt=0.03, cusp=0.02, method=method) == pytest.approx(
            2 * 1.5**2, rel=1e-12
        )
    assert predict_gamma_eff("harmonic", kt=0.03, gamma=0.02) == pytest.approx(0.04, rel=1e-14)
    assert predict_gamma_eff("cusp", kt=0.03, cusp=0.02) == pytest.approx(0.02**2 / 0.03, rel=1e-14)


@pytest.mark.parametrize(("kt", "gamma", "cusp"), PAPER_GRID)
def test_quad_and_closed_agree_on_paper_grid(kt, gamma, cusp):
    q = slope_variance("combined", kt=kt, gamma=gamma, cusp=cusp, method="quad")
    c = slope_variance("combined", kt=kt, gamma=gamma, cusp=cusp, method="closed")
    assert q == pytest.approx(c, rel=1e-10)


@pytest.mark.parametrize("a", [1e-8, 1e-3, 0.1, 0.25, 1.0, 3.0, 9.9, 10.1, 30.0, 1e3, 1e6, 1e12])
def test_quad_and_closed_agree_over_reduced_cusp(a):
    kt, gamma = 0.02, 0.01
    cusp = a * math.sqrt(gamma * kt)
    q = slope_variance("combined", kt=kt, gamma=gamma, cusp=cusp, method="quad")
    c = slope_variance("combined", kt=kt, gamma=gamma, cusp=cusp, method="closed")
    assert q == pytest.approx(c, rel=1e-10)
    # Var(s) lies between the pure-cusp and pure-harmonic values, and decreases with c
    assert c <= min(kt / gamma, 2 * (kt / cusp) ** 2)


def test_closed_form_continuous_at_series_switch():
    # below a = 10 the erfcx expression, above it the asymptotic series
    kt, gamma = 0.02, 0.01

    def var(a):
        return slope_variance(
            "combined", kt=kt, gamma=gamma, cusp=a * math.sqrt(gamma * kt), method="closed"
        )

    assert var(10.0 - 1e-12) == pytest.approx(var(10.0 + 1e-12), rel=1e-11)


@pytest.mark.parametrize("method", ["quad", "closed"])
def test_limits(method):
    kt, gamma, cusp = 0.02, 0.01, 0.016
    # c -> 0: harmonic kT / gamma (first correction -sqrt(2/pi) a)
    small_c = slope_variance("combined", kt=kt, gamma=gamma, cusp=1e-10, method=method)
    assert small_c == pytest.approx(kt / gamma, rel=1e-8)
    # gamma -> 0: cusp 2 kT^2 / c^2 (first correction ~ -5 / a^2)
    small_g = slope_variance("combined", kt=kt, gamma=1e-14, cusp=cusp, method=method)
    assert small_g == pytest.approx(2 * kt**2 / cusp**2, rel=1e-8)
    assert predict_gamma_eff("combined", kt=kt, gamma=gamma, cusp=1e-10) == pytest.approx(
        2 * gamma, rel=1e-8
    )
    assert predict_gamma_eff("combined", kt=kt, gamma=1e-14, cusp=cusp) == pytest.approx(
        cusp**2 / kt, rel=1e-8
    )


def test_exact_exceeds_paper_on_grid():
    """docs/bridge.md: c^2/kT + 2 gamma is 6-40 % below the exact value on the paper's grid."""
    excess = {
        (kt, g, c): predict_gamma_eff("combined", kt=kt, gamma=g, cusp=c)
        / predict_gamma_eff_paper("combined", kt=kt, gamma=g, cusp=c)
        - 1.0
        for kt, g, c in PAPER_GRID
    }
    assert len(excess) == 64
    lo = min(excess, key=excess.get)
    hi = max(excess, key=excess.get)
    # exact / paper = 2 / ((a^2 + 2) g(a)) depends on a = c / sqrt(gamma kT) only
    assert excess[lo] == pytest.approx(0.06418, abs=5e-5)
    assert _a(*lo) == pytest.approx(6.4)  # (kT, gamma, c) = (0.005, 0.005, 0.032): near pure cusp
    assert excess[hi] == pytest.approx(0.40380, abs=5e-5)
    assert _a(*hi) == pytest.approx(0.032 / math.sqrt(0.02 * 0.04))  # a = 1.131, 4 grid points
    assert all(0.06 < v < 0.41 for v in excess.values())
    for key, value in excess.items():
        kt, g, c = key
        a = _a(kt, g, c)
        same_a = predict_gamma_eff("combined", kt=1.0, gamma=1.0, cusp=a) / (a * a + 2.0) - 1.0
        assert value == pytest.approx(same_a, rel=1e-9)


def test_paper_prediction_values():
    assert predict_gamma_eff_paper("harmonic", kt=0.01, gamma=0.02) == pytest.approx(0.04)
    assert predict_gamma_eff_paper("cusp", kt=0.01, cusp=0.02) == pytest.approx(0.04)
    assert predict_gamma_eff_paper("combined", kt=0.01, gamma=0.02, cusp=0.02) == pytest.approx(
        0.08
    )


def test_finite_length_factor_and_profile():
    kt, gamma, cusp, length = 0.01, 0.02, 0.016, 7
    var = slope_variance("combined", kt=kt, gamma=gamma, cusp=cusp, method="closed")
    assert predict_gamma_eff("combined", kt=kt, gamma=gamma, cusp=cusp, length=length) == (
        pytest.approx(2 * kt / var * 49 / 48, rel=1e-14)
    )
    profile = predict_variance_profile("combined", kt=kt, gamma=gamma, cusp=cusp, length=length)
    assert profile.shape == (length,) and profile[0] == 0.0
    np.testing.assert_allclose(profile, var * np.arange(7) * (7 - np.arange(7)) / 7, rtol=1e-14)
    # gamma_eff = kT L / (3 <Var>) over the stored points recovers the finite-L prediction
    assert kt * length / (3 * profile.mean()) == pytest.approx(
        predict_gamma_eff("combined", kt=kt, gamma=gamma, cusp=cusp, length=length), rel=1e-13
    )


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (
            lambda: slope_variance("x", kt=1.0),
            r"`potential` must be one of harmonic, cusp, combined; got 'x'",
        ),
        (lambda: slope_variance(None, kt=1.0), r"`potential` must be one of .*; got None"),
        (
            lambda: slope_variance("harmonic", kt=-1.0, gamma=1.0),
            r"`kt` must be finite and > 0; got -1.0",
        ),
        (lambda: slope_variance("harmonic", kt=1.0), r"`gamma` must be finite and > 0; got 0.0"),
        (lambda: slope_variance("cusp", kt=1.0, cusp=math.inf), r"`cusp` must be finite and > 0"),
        (
            lambda: slope_variance("harmonic", kt=1.0, gamma=1.0, method="mc"),
            r"`method` must be one of quad, closed",
        ),
        (
            lambda: predict_gamma_eff("harmonic", kt=1.0, gamma=1.0, length=1),
            r"`length` must be an integer >= 2; got 1",
        ),
        (
            lambda: predict_gamma_eff_paper("combined", kt=1.0, gamma=1.0),
            r"`cusp` must be finite and > 0",
        ),
    ],
)
def test_errors(call, match):
    with pytest.raises(InputError, match=match):
        call()

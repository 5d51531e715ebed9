"""Physics of the Brownian-bridge model: simulated gamma_eff against the exact predictions.

Unmarked tests (fast suite) run a subset; ``pytest -m physics`` runs the paper's whole
grid (kT, gamma in {0.005, 0.01, 0.02, 0.04}, c in {0.004, 0.008, 0.016, 0.032}).

Statistics: the relative standard error of <Var> is ~0.9 / sqrt(S) (for a Gaussian
bridge (6 / sqrt 45) / sqrt(S)), so S = 1e5 samples give ~0.3 %, far inside the 2-3 %
tolerances.  Per case the 99.9 % interval must cover the exact prediction; over the
whole grid, the 95 % interval must cover it at the nominal rate and the z-scores must
have unit variance (a check that the interval is calibrated).
"""

import itertools
import math

import numpy as np
import pytest
from scipy import stats

from interfacelab.analysis.bridge_theory import predict_variance_profile
from interfacelab.analysis.fit_bridge import fit_bridge
from interfacelab.models.bridge import simulate_bridge

GRID = (0.005, 0.01, 0.02, 0.04)
CUSPS = (0.004, 0.008, 0.016, 0.032)
LENGTH = 64
SAMPLES = 100_000
TOLERANCE = {"harmonic": 0.02, "cusp": 0.03, "combined": 0.03}


def _params(potential, gamma, cusp):
    return {
        "harmonic": {"gamma": gamma},
        "cusp": {"cusp": cusp},
        "combined": {"gamma": gamma, "cusp": cusp},
    }[potential]


def _grid_cases():
    cases = [("harmonic", kt, {"gamma": g}) for kt, g in itertools.product(GRID, GRID)]
    cases += [("cusp", kt, {"cusp": c}) for kt, c in itertools.product(GRID, CUSPS)]
    cases += [
        ("combined", kt, {"gamma": g, "cusp": c})
        for kt, g, c in itertools.product(GRID, GRID, CUSPS)
    ]
    return cases


ALL_CASES = _grid_cases()  # 16 + 16 + 64
FAST_CASES = [
    ("harmonic", 0.005, {"gamma": 0.04}),
    ("cusp", 0.04, {"cusp": 0.004}),
    ("combined", 0.005, {"gamma": 0.005, "cusp": 0.032}),  # a = 6.4 (Robert)
    ("combined", 0.04, {"gamma": 0.02, "cusp": 0.032}),  # a = 1.13, largest excess over paper
    ("combined", 0.005, {"gamma": 0.01, "cusp": 0.016}),  # a = 2.26
    ("combined", 0.04, {"gamma": 0.04, "cusp": 0.004}),  # a = 0.10 (half-normal rejection)
    ("combined", 0.02, {"gamma": 0.04, "cusp": 0.008}),  # a = 0.28, near the sampler switch
    ("combined", 0.005, {"gamma": 0.04, "cusp": 0.008}),  # a = 0.57
]


def _profile_z_against_theory(h, potential, kt, params):
    """Pointwise z of the across-sample variance against Var(s) y (L - y) / L, y >= 1."""
    n = h.shape[0]
    d = h - h.mean(axis=0)
    var = d.var(axis=0, ddof=1)
    m4 = (d**4).mean(axis=0)
    se = np.sqrt((m4 - var**2 * (n - 3) / (n - 1)) / n)
    expected = predict_variance_profile(potential, kt=kt, length=h.shape[1], **params)
    return (var[1:] - expected[1:]) / se[1:]


def _run_case(index, potential, kt, params, samples=SAMPLES, length=LENGTH):
    h = simulate_bridge(
        potential, kt=kt, length=length, samples=samples, seed=1000 + index, **params
    )
    fit = fit_bridge(h, kt=kt, potential=potential, **params)
    rel = fit.gamma_eff / fit.prediction - 1.0
    # z of <Var> against its exact value (the interval is symmetric in <Var>)
    v_exact = kt * length / (3.0 * fit.prediction)
    z = (fit.variance_mean - v_exact) / fit.variance_mean_err
    return h, fit, rel, z


def _check_case(index, potential, kt, params):
    h, fit, rel, z = _run_case(index, potential, kt, params)
    label = f"{potential} kT={kt} {params}: gamma_eff/exact - 1 = {rel:+.4f}, z = {z:+.2f}"
    assert abs(rel) < TOLERANCE[potential], label
    # the 99.9 % interval covers the exact value (|z| < 3.29); the 95 % one is counted below
    assert abs(z) < stats.norm.ppf(0.9995), label
    # the profile follows Var(s) y (L - y) / L: against the fitted scale and the exact one
    assert fit.profile_max_abs_z < 5.0, label
    assert fit.profile_chi2 / fit.profile_dof < 3.0, label
    assert np.abs(_profile_z_against_theory(h, potential, kt, params)).max() < 5.5, label
    if potential == "harmonic":
        assert fit.prediction == pytest.approx(2 * params["gamma"] * LENGTH**2 / (LENGTH**2 - 1))
    if potential == "cusp":
        assert fit.prediction == pytest.approx(
            params["cusp"] ** 2 / kt * LENGTH**2 / (LENGTH**2 - 1)
        )
    return fit, z


@pytest.mark.parametrize(("potential", "kt", "params"), FAST_CASES)
def test_exact_method_subset(potential, kt, params):
    index = ALL_CASES.index((potential, kt, params))
    _check_case(index, potential, kt, params)


@pytest.mark.physics
def test_exact_method_whole_grid():
    zs = []
    covered = 0
    for index, (potential, kt, params) in enumerate(ALL_CASES):
        fit, z = _check_case(index, potential, kt, params)
        zs.append(z)
        covered += fit.gamma_eff_ci[0] < fit.prediction < fit.gamma_eff_ci[1]
        if potential == "combined":
            # the simulation confirms that c^2/kT + 2 gamma underestimates gamma_eff
            assert fit.gamma_eff / fit.prediction_paper - 1.0 > 0.03
    zs = np.array(zs)
    n = zs.size
    assert n == 96
    # 95 % intervals: expected 91.2 of 96 covered, sd 2.1
    assert covered >= 85, covered
    # calibration: sum z^2 ~ chi^2_96 (mean 96, sd 13.9)
    assert 0.6 < np.mean(zs**2) < 1.5, np.mean(zs**2)
    assert abs(zs.mean()) < 4.0 / math.sqrt(n)


# ----------------------------------------------------------------------------- Langevin


LANGEVIN_CASES = [
    ("harmonic", 0.01, {"gamma": 0.02}),
    ("cusp", 0.01, {"cusp": 0.016}),
    ("combined", 0.01, {"gamma": 0.02, "cusp": 0.016}),
]


def _langevin_ratio(potential, kt, params, *, samples, length, relax, seed, inner_dt=0.05):
    h = simulate_bridge(
        potential,
        kt=kt,
        length=length,
        samples=samples,
        method="langevin",
        relax=relax,
        inner_dt=inner_dt,
        seed=seed,
        **params,
    )
    fit = fit_bridge(h, kt=kt, potential=potential, **params)
    ratio = fit.gamma_eff / fit.prediction
    return ratio, ratio * fit.variance_mean_err / fit.variance_mean


@pytest.mark.parametrize(("potential", "kt", "params"), LANGEVIN_CASES)
def test_langevin_relaxed_agrees_with_exact(potential, kt, params):
    ratio, err = _langevin_ratio(potential, kt, params, samples=3000, length=16, relax=8.0, seed=7)
    assert abs(ratio - 1.0) < 4.0 * err, (ratio, err)
    assert err < 0.025


def test_langevin_mala_is_exact_at_large_inner_step():
    """At inner_dt = 0.5 tau_s plain Euler would inflate Var(s) by 33 % (harmonic);
    the Metropolis step keeps the stationary law exact."""
    for potential, kt, params in LANGEVIN_CASES:
        ratio, err = _langevin_ratio(
            potential, kt, params, samples=3000, length=16, relax=8.0, inner_dt=0.5, seed=12
        )
        assert abs(ratio - 1.0) < 4.0 * err, (potential, ratio, err)


def test_langevin_short_relaxation_lowers_gamma_eff():
    kt, params = 0.01, {"gamma": 0.02, "cusp": 0.016}
    ratios = [
        _langevin_ratio("combined", kt, params, samples=2000, length=16, relax=r, seed=8)[0]
        for r in (0.25, 1.0, 8.0)
    ]
    assert ratios[0] < 0.4 < ratios[1] < 0.8 < ratios[2]


@pytest.mark.physics
@pytest.mark.parametrize(("potential", "kt", "params"), LANGEVIN_CASES)
def test_langevin_relaxed_agrees_with_exact_precisely(potential, kt, params):
    ratio, err = _langevin_ratio(
        potential, kt, params, samples=20_000, length=64, relax=8.0, seed=9
    )
    assert abs(ratio - 1.0) < 4.0 * err, (ratio, err)
    assert err < 0.007


def _ar1_ratio(rho, length):
    """Exact gamma_eff / exact-method value for AR(1) slopes (OU relaxed by a time T,
    rho = exp(-T / tau)), started from s = 0 and pushed through the bridge transition."""
    k = np.arange(length)
    var = 1.0 - rho ** (2 * (k + 1))
    i, j = np.meshgrid(k, k, indexing="ij")
    cov = rho ** np.abs(i - j) * var[np.minimum(i, j)]
    a = np.zeros((length, length))  # h_y = sum_k a[y, k] s_k
    for y in range(length - 1):
        b = (length - y - 1) / (length - y)
        a[y + 1] = b * a[y]
        a[y + 1, y] += math.sqrt(b)
    profile = np.einsum("yk,kl,yl->y", a, cov, a)
    return ((length**2 - 1) / (6.0 * length)) / profile.mean()


@pytest.mark.physics
@pytest.mark.parametrize("relax", [1.0, 2.0])
def test_langevin_harmonic_bias_matches_ar1_theory(relax):
    """Harmonic slopes are an OU process: successive slopes have correlation exp(-relax)
    in the continuous-time limit, which fixes the bias of gamma_eff exactly."""
    ratio, err = _langevin_ratio(
        "harmonic",
        0.01,
        {"gamma": 0.02},
        samples=8000,
        length=64,
        relax=relax,
        inner_dt=0.01,
        seed=10,
    )
    expected = _ar1_ratio(math.exp(-relax), 64)
    assert abs(ratio - expected) < 4.0 * err, (ratio, expected, err)

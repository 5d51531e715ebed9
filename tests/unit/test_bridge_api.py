"""Public API of the bridge model and of fit_bridge: shapes, reproducibility, errors."""

import json
import math

import numba
import numpy as np
import pytest
from scipy import stats

from interfacelab.analysis.fit_bridge import BridgeFit, fit_bridge
from interfacelab.errors import InputError
from interfacelab.models.bridge import (
    METHODS,
    POTENTIALS,
    ROBERT_FROM_A,
    simulate_bridge,
    slope_relaxation_time,
)
from tests import naive_bridge as nb

KT = 0.01
PARAMS = {
    "harmonic": {"gamma": 0.02},
    "cusp": {"cusp": 0.016},
    "combined": {"gamma": 0.02, "cusp": 0.016},
}
# combined with a = c / sqrt(gamma kT) below the Robert switch: half-normal rejection
SMALL_A = {"gamma": 0.04, "cusp": 0.002}
CASES = [(p, PARAMS[p]) for p in POTENTIALS] + [("combined", SMALL_A)]
CASE_IDS = ["harmonic", "cusp", "combined-robert", "combined-halfnormal"]
FAST_LANGEVIN = {"relax": 0.5, "inner_dt": 0.1}


def _sim(potential, params, method="exact", **kw):
    extra = FAST_LANGEVIN if method == "langevin" else {}
    return simulate_bridge(potential, kt=KT, method=method, **params, **extra, **kw)


def test_cases_cover_both_branches_of_the_combined_law():
    assert SMALL_A["cusp"] / math.sqrt(SMALL_A["gamma"] * KT) < ROBERT_FROM_A
    assert PARAMS["combined"]["cusp"] / math.sqrt(PARAMS["combined"]["gamma"] * KT) > ROBERT_FROM_A


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize(("potential", "params"), CASES, ids=CASE_IDS)
def test_shape_pinning_reproducibility(potential, params, method):
    h = _sim(potential, params, method, length=17, samples=9, seed=3)
    assert h.shape == (9, 17) and h.dtype == np.float64
    assert np.all(h[:, 0] == 0.0)
    assert np.isfinite(h).all() and h[:, 1:].std() > 0
    np.testing.assert_array_equal(h, _sim(potential, params, method, length=17, samples=9, seed=3))
    assert not np.array_equal(h, _sim(potential, params, method, length=17, samples=9, seed=4))


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize(("potential", "params"), CASES, ids=CASE_IDS)
def test_chunking_identity(potential, params, method):
    whole = _sim(potential, params, method, length=12, samples=10, seed=11)
    head = _sim(potential, params, method, length=12, samples=4, seed=11, first_sample=0)
    tail = _sim(potential, params, method, length=12, samples=6, seed=11, first_sample=4)
    np.testing.assert_array_equal(whole, np.concatenate([head, tail]))
    one = _sim(potential, params, method, length=12, samples=1, seed=11, first_sample=7)
    np.testing.assert_array_equal(one[0], whole[7])


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 numba threads")
@pytest.mark.parametrize("method", METHODS)
def test_thread_count_independence(method):
    before = numba.get_num_threads()
    try:
        out = {}
        for n_threads in (1, 2):
            numba.set_num_threads(n_threads)
            out[n_threads] = [_sim(p, q, method, length=24, samples=37, seed=5) for p, q in CASES]
    finally:
        numba.set_num_threads(before)
    for a, b in zip(out[1], out[2], strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(("potential", "params"), CASES, ids=CASE_IDS)
def test_exact_kernel_matches_naive_reference(potential, params):
    kw = {"length": 30, "samples": 6, "seed": 21, "first_sample": 2}
    got = simulate_bridge(potential, kt=KT, **params, **kw)
    np.testing.assert_array_equal(got, nb.bridge_exact(potential, kt=KT, **params, **kw))


@pytest.mark.parametrize(("potential", "params"), CASES, ids=CASE_IDS)
def test_langevin_kernel_matches_naive_reference(potential, params):
    kw = {"length": 10, "samples": 3, "seed": 21, "first_sample": 5, **FAST_LANGEVIN}
    got = simulate_bridge(potential, kt=KT, method="langevin", **params, **kw)
    ref, end = nb.bridge_langevin(potential, kt=KT, **params, return_end=True, **kw)
    np.testing.assert_array_equal(got, ref)
    assert np.all(end == 0.0)  # the discrete bridge transition lands on h(L) = 0


def test_slope_relaxation_time():
    assert slope_relaxation_time("harmonic", kt=KT, gamma=0.02) == pytest.approx(1 / 0.02)
    assert slope_relaxation_time("cusp", kt=KT, cusp=0.016) == pytest.approx(2 * KT / 0.016**2)
    tau = slope_relaxation_time("combined", kt=KT, gamma=0.02, cusp=0.016)
    assert 0 < tau < min(1 / 0.02, 2 * KT / 0.016**2)


# ----------------------------------------------------------------------------- errors


@pytest.mark.parametrize(
    ("kwargs", "option", "match"),
    [
        (
            {"potential": "x"},
            "potential",
            r"`potential` must be one of harmonic, cusp, combined; got 'x'",
        ),
        ({"kt": -1.0}, "kt", r"`kt` must be finite and > 0; got -1.0"),
        ({"kt": math.nan}, "kt", r"`kt` must be finite and > 0"),
        ({"length": 1}, "length", r"`length` must be an integer >= 2; got 1"),
        ({"length": 8.0}, "length", r"`length` must be an integer >= 2; got 8.0"),
        ({"length": True}, "length", r"`length` must be an integer >= 2; got True"),
        ({"samples": 0}, "samples", r"`samples` must be an integer >= 1; got 0"),
        ({"method": "euler"}, "method", r"`method` must be one of exact, langevin; got 'euler'"),
        ({"seed": -1}, "seed", r"`seed` must be an integer in \[0, 18446744073709551615\]; got -1"),
        ({"first_sample": -3}, "first_sample", r"`first_sample` must be an integer in \[0, "),
        ({"relax": 0.0}, "relax", r"`relax` must be finite and > 0; got 0.0"),
        ({"inner_dt": -0.1}, "inner_dt", r"`inner_dt` must be finite and > 0; got -0.1"),
        ({"gamma": 0.0}, "gamma", r"`gamma` must be finite and > 0; got 0.0"),
        ({"cusp": 0.1}, "cusp", r"`cusp` must be 0 for the harmonic potential"),
        ({"potential": "cusp", "gamma": 0.0}, "cusp", r"`cusp` must be finite and > 0; got 0.0"),
        ({"potential": "cusp", "cusp": 0.1}, "gamma", r"`gamma` must be 0 for the cusp potential"),
        ({"potential": "combined", "cusp": 0.0}, "cusp", r"`cusp` must be finite and > 0"),
        ({"potential": "combined", "gamma": 0.0, "cusp": 0.1}, "gamma", r"`gamma` must be finite"),
    ],
)
def test_simulate_errors(kwargs, option, match):
    args = {
        "potential": "harmonic",
        "kt": KT,
        "gamma": 0.02,
        "cusp": 0.0,
        "length": 8,
        "samples": 2,
    }
    args.update(kwargs)
    potential = args.pop("potential")
    with pytest.raises(InputError, match=match) as info:
        simulate_bridge(potential, **args)
    assert info.value.option == option


def test_inner_dt_too_small():
    with pytest.raises(InputError, match=r"`inner_dt` must be >= relax / 10000000") as info:
        simulate_bridge(
            "harmonic", kt=KT, gamma=0.02, length=4, samples=1, method="langevin", inner_dt=1e-9
        )
    assert info.value.option == "inner_dt"


def test_numpy_integers_accepted():
    h = simulate_bridge(
        "harmonic",
        kt=KT,
        gamma=0.02,
        length=np.int32(8),
        samples=np.int64(3),
        seed=np.uint64(2**64 - 1),
    )
    assert h.shape == (3, 8)


# ----------------------------------------------------------------------------- fit_bridge


def test_fit_exact_answer_on_constructed_samples():
    # two samples +-f(y): hbar = 0, ddof=1 variance 2 f(y)^2
    length = 8
    y = np.arange(length)
    f = np.sqrt(y * (length - y) / length)
    fit = fit_bridge(np.stack([f, -f]), kt=0.5)
    profile = 2 * f**2
    np.testing.assert_allclose(fit.variance_profile, profile, rtol=1e-14)
    assert fit.variance_mean == pytest.approx(profile.mean(), rel=1e-14)
    assert fit.gamma_eff == pytest.approx(0.5 * length / (3 * profile.mean()), rel=1e-14)
    # the profile has the bridge shape exactly
    np.testing.assert_allclose(fit.profile_expected, profile, rtol=1e-12, atol=1e-15)
    assert fit.profile_max_rel_dev == pytest.approx(0.0, abs=1e-12)
    assert fit.slope_variance == pytest.approx(2.0, rel=1e-12)
    assert fit.prediction is None and fit.prediction_paper is None


def test_fit_to_dict_is_json_ready():
    h = simulate_bridge("combined", kt=KT, gamma=0.02, cusp=0.016, length=16, samples=500, seed=1)
    fit = fit_bridge(h, kt=KT, potential="combined", gamma=0.02, cusp=0.016)
    assert isinstance(fit, BridgeFit)
    d = fit.to_dict()
    for key in (
        "gamma_eff",
        "gamma_eff_ci",
        "variance_mean",
        "variance_mean_err",
        "prediction",
        "prediction_paper",
        "n_samples",
        "length",
        "kt",
        "profile_max_rel_dev",
        "profile_chi2",
    ):
        assert key in d
    text = json.dumps(d, allow_nan=False)
    assert json.loads(text) == d
    assert all(type(v) in (int, float, str, list, type(None)) for v in d.values())
    assert all(type(v) is float for v in d["gamma_eff_ci"])
    lo, hi = d["gamma_eff_ci"]
    assert lo < d["gamma_eff"] < hi
    assert d["n_samples"] == 500 and d["length"] == 16
    assert d["prediction_paper"] == pytest.approx(0.016**2 / KT + 2 * 0.02)
    assert fit.variance_profile.shape == (16,) and not fit.variance_profile.flags.writeable
    with pytest.raises(AttributeError):
        fit.gamma_eff = 1.0


def test_fit_few_samples_interval_stays_positive_and_finite():
    rng = np.random.default_rng(0)
    h = np.zeros((3, 6))
    h[:, 1:] = rng.normal(size=(3, 5))
    fit = fit_bridge(h, kt=1.0, confidence=0.999)
    lo, hi = fit.gamma_eff_ci
    # t interval on ln <Var>: symmetric in ln gamma_eff, never 0 or inf
    assert 0 < lo < fit.gamma_eff < hi < math.inf and fit.message == "ok"
    assert math.log(hi / fit.gamma_eff) == pytest.approx(math.log(fit.gamma_eff / lo))
    s = stats.t.ppf(0.9995, 2) * fit.variance_mean_err / fit.variance_mean
    assert hi == pytest.approx(fit.gamma_eff * math.exp(s), rel=1e-12)
    two = fit_bridge(h[:2], kt=1.0)
    assert two.gamma_eff_ci == (0.0, math.inf) and "needs >= 3" in two.message
    assert two.variance_mean_err == math.inf and math.isfinite(two.gamma_eff)


def test_fit_error_is_jackknife():
    rng = np.random.default_rng(1)
    h = rng.normal(size=(7, 5)) * np.arange(5)
    fit = fit_bridge(h, kt=1.0)
    loo = np.array([np.delete(h, i, axis=0).var(axis=0, ddof=1).mean() for i in range(7)])
    jack = math.sqrt(6 / 7 * np.sum((loo - loo.mean()) ** 2))
    assert fit.variance_mean_err == pytest.approx(jack, rel=1e-12)


@pytest.mark.parametrize(
    ("h", "kwargs", "match"),
    [
        (np.zeros(5), {}, r"`h` must be a 2-D array"),
        (np.zeros((1, 5)), {}, r"`h` must have >= 2 samples and length >= 2; got shape \(1, 5\)"),
        (np.zeros((3, 1)), {}, r"`h` must have >= 2 samples"),
        (np.array([["a", "b"], ["c", "d"]]), {}, r"`h` must be a real numeric array"),
        (np.full((3, 4), np.nan), {}, r"`h` must be finite"),
        (np.zeros((3, 4)), {}, r"`h` has zero variance"),
        (np.ones((3, 4)) * [[0], [1], [2]], {"kt": 0.0}, r"`kt` must be finite and > 0"),
        (
            np.ones((3, 4)) * [[0], [1], [2]],
            {"confidence": 1.0},
            r"`confidence` must be in \(0, 1\)",
        ),
        (np.ones((3, 4)) * [[0], [1], [2]], {"potential": "x"}, r"`potential` must be one of"),
        (
            np.ones((3, 4)) * [[0], [1], [2]],
            {"potential": "cusp"},
            r"`cusp` must be finite and > 0",
        ),
    ],
)
def test_fit_errors(h, kwargs, match):
    args = {"kt": 1.0, **kwargs}
    with pytest.raises(InputError, match=match):
        fit_bridge(h, **args)

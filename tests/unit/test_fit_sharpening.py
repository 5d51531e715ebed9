"""fit_sharpening: exact answers, coverage on noisy model data, the B1 = 0 bound, bad input."""

import json
import math

import numpy as np
import pytest
from scipy import integrate, stats

from interfacelab.analysis.fit_sharpening import SharpeningFit, fit_sharpening
from interfacelab.errors import InputError

B1, B2 = 0.093, 1.565  # paper, inset of Fig. 5
X = np.geomspace(4, 2560, 8)  # gamma0 / kT
A = 1 / (B1**2 * X + B2)


def _coverage_theory(dof, confidence=0.95):
    """Exact coverage of +- t sqrt(max(1, chi2_red)) sigma for a linear model, Gaussian noise."""
    tq = stats.t.ppf(0.5 + confidence / 2, dof)

    def f(w):
        return (2 * stats.norm.cdf(tq * math.sqrt(max(1.0, w / dof))) - 1) * stats.chi2.pdf(w, dof)

    return integrate.quad(f, 0, np.inf, limit=200)[0]


def test_exact_data_recovers_b1_b2():
    fit = fit_sharpening(X, A, 0.05 * A)
    assert isinstance(fit, SharpeningFit) and fit.success and fit.message == "ok"
    assert fit.B1 == pytest.approx(B1, rel=1e-6) and fit.B2 == pytest.approx(B2, rel=1e-6)
    assert fit.n_points == 8 and fit.chi2_reduced < 1e-12
    assert fit.B1_ci[0] < B1 < fit.B1_ci[1] and fit.B2_ci[0] < B2 < fit.B2_ci[1]
    assert np.allclose(fit.predict(X), A, rtol=1e-9)
    assert fit.predict(0.0) == pytest.approx(1 / B2, rel=1e-6)
    assert fit.cov.shape == (2, 2) and not fit.cov.flags.writeable
    # Unscaled (chi2 < 1) covariance equals (J^T W J)^-1 in (B1, B2) directly.
    m2 = A**2
    j = np.column_stack((-2 * B1 * X * m2, -m2)) / (0.05 * A)[:, None]
    assert np.allclose(fit.cov, np.linalg.inv(j.T @ j), rtol=1e-5)
    tq = stats.t.ppf(0.975, 6)
    s2 = tq * math.sqrt(fit.cov[1, 1]) / fit.B2  # intervals symmetric in the logarithm
    assert fit.B2_ci == pytest.approx((fit.B2 * math.exp(-s2), fit.B2 * math.exp(s2)))
    s1 = tq * math.sqrt(fit.cov[0, 0]) / fit.B1
    assert fit.B1_ci == pytest.approx((fit.B1 * math.exp(-s1), fit.B1 * math.exp(s1)))
    d = json.loads(json.dumps(fit.to_dict(), allow_nan=False))
    assert d["B1"] == pytest.approx(B1) and d["n_points"] == 8 and d["success"] is True


def test_intervals_cover_truth_with_5_percent_noise():
    # Measured (seeds 0..399): B1 99.0 %, B2 97.75 % (4000 seeds: 98.9 %, 99.1 %).  With 8
    # points (6 dof) the prescribed interval, t quantile times sqrt(max(1, chi2_reduced)), is
    # conservative: its exact coverage in the linear Gaussian case is 98.96 %.
    n_seeds = 400
    cover1 = cover2 = 0
    for seed in range(n_seeds):
        rng = np.random.default_rng(seed)
        a = A * (1 + 0.05 * rng.standard_normal(X.size))
        fit = fit_sharpening(X, a, 0.05 * A)
        assert fit.success
        cover1 += fit.B1_ci[0] <= B1 <= fit.B1_ci[1]
        cover2 += fit.B2_ci[0] <= B2 <= fit.B2_ci[1]
    theory = _coverage_theory(6)
    sd = math.sqrt(theory * (1 - theory) / n_seeds)
    for c in (cover1 / n_seeds, cover2 / n_seeds):
        assert 0.90 <= c <= 0.995 and abs(c - theory) < 4 * sd


def test_start_is_the_linear_fit_of_inverse_a():
    # 1/A = B1^2 x + B2 is linear: on exact data the weighted line is already the answer, and on
    # noisy data the nonlinear fit stays close to it.
    rng = np.random.default_rng(11)
    a = A * (1 + 0.05 * rng.standard_normal(X.size))
    fit = fit_sharpening(X, a, 0.05 * a)
    w = (a**2 / (0.05 * a)) ** 2
    b, c = np.polyfit(X, 1 / a, 1, w=np.sqrt(w))
    assert fit.B1 == pytest.approx(math.sqrt(b), rel=0.05)
    assert fit.B2 == pytest.approx(c, rel=0.05)


def test_b1_at_bound_when_a_is_flat():
    fit = fit_sharpening(X, np.full(8, 0.5), np.full(8, 0.01))
    assert fit.success and fit.B1 == 0.0 and fit.B2 == pytest.approx(2.0, rel=1e-12)
    assert "B1 = 0 at its bound" in fit.message
    assert fit.B1_ci[0] == 0.0 and 0 < fit.B1_ci[1] < 0.05
    assert fit.cov[0, 0] == math.inf and math.isnan(fit.cov[0, 1])
    d = json.loads(json.dumps(fit.to_dict(), allow_nan=False))
    assert d["cov"][0] == [None, None]


def test_too_few_points_or_equal_x_fail_softly():
    fit = fit_sharpening(X[:2], A[:2], 0.05 * A[:2])
    assert not fit.success and "2 point(s); at least 3" in fit.message
    assert math.isnan(fit.B1) and fit.n_points == 2
    flat = fit_sharpening(np.full(4, 10.0), A[:4], 0.05 * A[:4])
    assert not flat.success and "all x are equal" in flat.message


@pytest.mark.parametrize(
    "args, needle",
    [
        ((X, -A, 0.05 * A), "`A` must be finite and > 0"),
        ((X, A, 0.0 * A), "`A_err` must be finite and > 0"),
        ((-X, A, 0.05 * A), "`x` must be finite and > 0"),
        ((X, np.where(X > 100, np.nan, A), 0.05 * A), "`A` must be finite and > 0"),
        ((X, A[:5], 0.05 * A), "`A` must have the length of `x` (8)"),
        ((X, A, 0.05 * A[:3]), "`A_err` must have the length of `x` (8)"),
        ((X.reshape(2, 4), A, A), "`x` must be 1-D"),
        ((X, A, "abc"), "`A_err` must be a real 1-D array"),
    ],
)
def test_bad_input_raises(args, needle):
    with pytest.raises(InputError, match=needle.replace("(", r"\(").replace(")", r"\)")):
        fit_sharpening(*args)


def test_bad_confidence_raises():
    with pytest.raises(InputError, match="`confidence` must be in"):
        fit_sharpening(X, A, 0.05 * A, confidence=0.0)

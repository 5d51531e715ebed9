"""fit_cwt: exact answers, the two estimators' formulas, failures and the JSON form."""

import json

import numpy as np
import pytest
from scipy import stats
from scipy.optimize import curve_fit

from interfacelab.analysis.fit_cwt import CWTFit, fit_cwt
from interfacelab.errors import InputError

L = 32.0
Q = 2 * np.pi * np.arange(1, 17) / L


def _noisy(seed, b=0.1, rel=0.1):
    rng = np.random.default_rng(seed)
    hk2 = b / (L * Q**2) * rng.gamma(1 / rel**2, rel**2, Q.size)
    err = hk2 * rel * rng.uniform(0.7, 1.3, Q.size)
    return hk2, err


def test_exact_data_exact_answer_and_a():
    hk2 = 0.25 / (L * Q**2)
    fit = fit_cwt(Q, hk2, 0.1 * hk2, L, kt=0.01, gamma0=0.02)
    assert fit.success and fit.message == "ok"
    assert fit.kt_over_gamma_eff == pytest.approx(0.25, rel=1e-14)
    lo, hi = fit.kt_over_gamma_eff_ci
    assert lo <= 0.25 <= hi and hi - lo < 1e-12
    assert fit.A == pytest.approx(0.5, rel=1e-14)  # (gamma0 / kT) * B
    assert fit.A_ci[0] == pytest.approx(2 * lo) and fit.A_ci[1] == pytest.approx(2 * hi)
    assert fit.n_modes == int(np.sum(Q**2 < 5)) == 11
    assert fit.q2_max == 5.0 and fit.weighted


def test_a_only_with_kt_and_gamma0():
    hk2, err = _noisy(0)
    assert fit_cwt(Q, hk2, err, L, kt=0.01).A is None
    assert fit_cwt(Q, hk2, err, L, gamma0=0.01).A_ci is None


def test_weighted_estimate_is_relative_error_weighted_mean():
    hk2, err = _noisy(1)
    fit = fit_cwt(Q, hk2, err, L, q2_max=3.0)
    sel = Q**2 < 3.0
    b_k = L * hk2[sel] * Q[sel] ** 2  # each mode's estimate of B
    w = (hk2[sel] / err[sel]) ** 2  # 1 / relative error^2
    b = np.sum(w * b_k) / np.sum(w)
    assert fit.kt_over_gamma_eff == pytest.approx(b, rel=1e-12)
    # sandwich variance with the HC3 leverage correction (leverage = each mode's weight share),
    # interval symmetric in ln B with Student t, K - 1 degrees of freedom
    k = sel.sum()
    lev = w / np.sum(w)
    var = np.sum(w**2 * (b_k - b) ** 2 / (1 - lev) ** 2) / np.sum(w) ** 2
    assert fit.kt_over_gamma_eff_err == pytest.approx(np.sqrt(var), rel=1e-10)
    s = stats.t.ppf(0.975, k - 1) * np.sqrt(var) / b
    assert fit.kt_over_gamma_eff_ci == pytest.approx((b * np.exp(-s), b * np.exp(s)), rel=1e-10)
    assert np.allclose(fit.mode_share, lev, rtol=1e-10)
    chi2 = np.sum(w * (b_k - b) ** 2) / b**2 / (k - 1)
    assert fit.chi2_reduced == pytest.approx(chi2, rel=1e-10)
    assert 1 <= fit.iterations <= 3


def test_weighted_fit_ignores_overall_error_scale():
    hk2, err = _noisy(2)
    a = fit_cwt(Q, hk2, err, L)
    b = fit_cwt(Q, hk2, 10 * err, L)
    assert a.kt_over_gamma_eff == pytest.approx(b.kt_over_gamma_eff, rel=1e-12)
    assert a.kt_over_gamma_eff_ci == pytest.approx(b.kt_over_gamma_eff_ci, rel=1e-12)
    assert b.chi2_reduced == pytest.approx(a.chi2_reduced / 100, rel=1e-10)


def test_unweighted_matches_ols_and_curve_fit():
    hk2, err = _noisy(3, rel=0.3)
    fit = fit_cwt(Q, hk2, err, L, weighted=False, confidence=0.9)
    sel = Q**2 < 5
    x, y = 1 / Q[sel] ** 2, L * hk2[sel]
    popt, pcov = curve_fit(lambda xx, b: b * xx, x, y, p0=[0.1])  # residual-scaled, like MATLAB fit
    assert fit.kt_over_gamma_eff == pytest.approx(popt[0], rel=1e-8)
    assert fit.kt_over_gamma_eff_err == pytest.approx(np.sqrt(pcov[0, 0]), rel=1e-6)
    # MATLAB's standard error, the interval taken symmetric in ln B
    s = stats.t.ppf(0.95, sel.sum() - 1) * np.sqrt(pcov[0, 0]) / popt[0]
    assert fit.kt_over_gamma_eff_ci == pytest.approx(
        (popt[0] * np.exp(-s), popt[0] * np.exp(s)), rel=1e-6
    )
    assert not fit.weighted and fit.iterations == 1 and fit.success


def test_single_sample_uses_equal_relative_errors():
    hk2, _ = _noisy(4)
    fit = fit_cwt(Q, hk2, np.full(Q.size, np.nan), L)
    assert fit.success and "equal relative errors" in fit.message
    sel = Q**2 < 5
    assert fit.kt_over_gamma_eff == pytest.approx(np.mean(L * hk2[sel] * Q[sel] ** 2), rel=1e-12)
    assert fit_cwt(Q, hk2, None, L).kt_over_gamma_eff == fit.kt_over_gamma_eff


def test_bad_modes_dropped_with_message():
    hk2, err = _noisy(5)
    hk2 = hk2.copy()
    hk2[2] = np.nan
    err = err.copy()
    err[4] = 0.0
    fit = fit_cwt(Q, hk2, err, L)
    assert fit.success and fit.n_modes == 9
    assert "1 modes with hk2 <= 0 or NaN dropped" in fit.message
    assert "1 modes without a usable hk2_err dropped" in fit.message


@pytest.mark.parametrize(
    ("kwargs", "hk2", "match"),
    [
        ({"q2_max": 0.01}, None, "no modes with q"),
        ({}, np.full(Q.size, np.nan), "0 usable mode"),
        ({"q2_max": 0.1}, None, "1 usable mode"),
    ],
)
def test_failed_fit_says_why(kwargs, hk2, match):
    h, err = _noisy(6)
    fit = fit_cwt(Q, h if hk2 is None else hk2, err, L, kt=0.01, gamma0=0.01, **kwargs)
    assert not fit.success
    assert match in fit.message
    assert np.isnan(fit.kt_over_gamma_eff)
    d = fit.to_dict()
    assert d["kt_over_gamma_eff"] is None and d["A"] is None and d["A_ci"] == [None, None]
    json.dumps(d, allow_nan=False)


def test_to_dict_is_json_ready():
    hk2, err = _noisy(7)
    fit = fit_cwt(Q, hk2, err, L, kt=0.01, gamma0=0.005)
    d = fit.to_dict()
    for key in (
        "kt_over_gamma_eff",
        "kt_over_gamma_eff_ci",
        "A",
        "A_ci",
        "q2_max",
        "n_modes",
        "weighted",
        "chi2_reduced",
        "iterations",
        "success",
        "message",
    ):
        assert key in d
    assert isinstance(d["kt_over_gamma_eff_ci"], list) and len(d["kt_over_gamma_eff_ci"]) == 2
    assert type(d["n_modes"]) is int and type(d["weighted"]) is bool
    assert type(d["kt_over_gamma_eff"]) is float
    assert json.loads(json.dumps(d, allow_nan=False)) == d
    assert isinstance(fit, CWTFit)
    assert fit_cwt(Q, hk2, err, L).to_dict()["A"] is None


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        ((Q, np.ones(3), None, L), {}, "length of `q`"),
        ((Q, np.ones(Q.size), None, -1.0), {}, "`length` must be finite and > 0"),
        ((Q, np.ones(Q.size), None, L), {"confidence": 1.5}, r"`confidence` must be in \(0, 1\)"),
        ((Q, np.ones(Q.size), None, L), {"kt": -1, "gamma0": 1.0}, "`kt` must be finite"),
        ((Q, np.ones(Q.size), None, L), {"q2_max": 0}, "`q2_max` must be finite and > 0"),
        ((Q[:, None], np.ones(Q.size), None, L), {}, "`q` must be 1-D"),
    ],
)
def test_input_errors(args, kwargs, match):
    with pytest.raises(InputError, match=match):
        fit_cwt(*args, **kwargs)


def test_plot_spectrum_writes_png(tmp_path):
    from interfacelab.plot import plot_spectrum

    hk2, err = _noisy(8)
    fit = fit_cwt(Q, hk2, err, L, kt=0.01, gamma0=0.02)
    out = plot_spectrum(
        tmp_path / "a.png", Q, hk2, err, L, fit=fit, kt=0.01, gamma0=0.02, title="t"
    )
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    plot_spectrum(tmp_path / "b.png", Q, hk2, None, L)  # no errors, no fit, not rescaled
    assert (tmp_path / "b.png").stat().st_size > 1000
    with pytest.raises(InputError, match="equal length"):
        plot_spectrum(tmp_path / "c.png", Q, hk2[:3], None, L)


def test_plot_module_does_not_import_matplotlib():
    import subprocess
    import sys

    code = "import sys, interfacelab.plot; print('matplotlib' in sys.modules)"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stdout.strip() == "False"


def test_inadequate_model_is_flagged():
    # a lattice random walk: L <|h_k|^2> = Var(s) / (4 sin^2(q/2)), not Var(s) / q^2
    q = 2 * np.pi * np.arange(1, 33) / 64
    hk2 = 0.5 / (64 * 4 * np.sin(q / 2) ** 2)
    fit = fit_cwt(q, hk2, hk2 / np.sqrt(4000) * (1 + 0.01 * np.cos(7 * q)), 64.0)
    assert fit.success and fit.chi2_reduced > 10
    assert "chi2_reduced" in fit.message and "deviate from B/q^2" in fit.message
    sel = q**2 < 5
    assert fit.kt_over_gamma_eff == pytest.approx(
        0.5 * np.mean((q[sel] / 2) ** 2 / np.sin(q[sel] / 2) ** 2), rel=1e-3
    )

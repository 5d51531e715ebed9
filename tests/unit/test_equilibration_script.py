"""The analysis functions of benchmarks/equilibration_times.py on synthetic series whose
integrated autocorrelation time and relaxation time are known exactly."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import lfilter

from interfacelab.analysis.correlation import integrated_time
from tests.scripts import load_script


@pytest.fixture(scope="module")
def et():
    return load_script("benchmarks/equilibration_times.py")


def ar1(n_rep: int, n: int, phi: float, seed: int) -> np.ndarray:
    """Stationary AR(1) rows x_t = phi x_{t-1} + e_t: tau_int = (1 + phi) / (2 (1 - phi))."""
    rng = np.random.default_rng(seed)
    e = rng.normal(size=(n_rep, n))
    e[:, 0] /= math.sqrt(1 - phi * phi)  # start in the stationary distribution
    return lfilter([1.0], [1.0, -phi], e, axis=1)


def test_pooled_tau_int_of_ar1(et):
    phi, dt = 0.9, 2.0
    exact = dt * (1 + phi) / (2 * (1 - phi))  # 19.0
    res = et.pooled_integrated_time(ar1(8, 5000, phi, seed=1), dt, n_boot=100)
    assert res["tau_int"] == pytest.approx(exact, rel=0.15)
    assert abs(res["tau_int"] - exact) < 4 * res["err"]
    assert res["reliable"] and res["n_replicates"] == 8
    assert res["ci_boot"][0] < res["tau_int"] < res["ci_boot"][1]
    # pooled over replicates agrees with the package's estimator on one long series
    one = integrated_time(ar1(1, 40000, phi, seed=2).T, dt).tau_int[0]
    assert one == pytest.approx(exact, rel=0.15)


def test_relaxation_and_tau_int_of_ou_mode(et):
    # |h|^2 of a complex OU mode from h = 0: <|h|^2> = P (1 - exp(-t / (tau_h / 2))) and, in
    # equilibrium, tau_int(|h|^2) = dt (1 + a^2) / (2 (1 - a^2)) ~ tau_h / 2
    dt, tau_h, plateau = 1.0, 20.0, 0.3
    a2 = math.exp(-2 * dt / tau_h)
    exact_int = dt * (1 + a2) / (2 * (1 - a2))  # 10.008
    x = et.ou_series(64, 300, tau_h, dt, plateau=plateau, seed=3)
    t = np.arange(300) * dt
    rel = et.relaxation_time(t, x, t_plateau=100.0, n_boot=100)
    assert rel["success"]
    assert rel["tau_eq"] == pytest.approx(tau_h / 2, rel=0.15)
    assert rel["tau_eq_ci"][0] < tau_h / 2 < rel["tau_eq_ci"][1]
    assert rel["plateau"] == pytest.approx(plateau, rel=0.12)  # 4 % statistical error
    assert abs(rel["m0"]) < 0.05 * plateau and rel["contrast"] > 0.9
    assert rel["t_cross"] == pytest.approx(tau_h / 2, rel=0.25)
    tint = et.pooled_integrated_time(x[:, 60:], dt, n_boot=100)
    assert tint["tau_int"] == pytest.approx(exact_int, rel=0.2)


def test_crossing_time_of_exact_exponential(et):
    t = np.linspace(0, 100, 2001)
    y = 2.0 - 1.5 * np.exp(-t / 7.0)
    assert et._crossing_time(t, y, 0.5, 2.0) == pytest.approx(7.0, rel=0.01)


def test_power_law_fit_recovers_exponent(et):
    L = np.array([10.0, 14.0, 20.0, 28.0])
    rng = np.random.default_rng(4)
    tau = 3.0 * L**2.5 * np.exp(rng.normal(0, 0.05, L.size))
    fit = et.power_law_fit(L, tau, 0.05 * tau)
    assert fit["success"] and fit["dof"] == 2
    assert fit["z_ci"][0] < 2.5 < fit["z_ci"][1]
    assert fit["z"] == pytest.approx(2.5, abs=0.2)
    pred, s = et.power_law_predict(fit, 40.0)
    assert pred == pytest.approx(3.0 * 40.0**2.5, rel=0.2) and 0 < s < 0.2
    assert not et.power_law_fit([10.0], [1.0], [0.1])["success"]


def test_unweighted_power_law_fit_takes_its_errors_from_the_scatter(et):
    """Without errors: ordinary least squares in log-log, the covariance from the residuals
    and a Student t interval (paper_scale.py's extrapolation of tau_int to the paper's L)."""
    from scipy.stats import t as student_t

    L = np.array([20.0, 20.0, 28.0, 28.0, 40.0, 40.0])
    rng = np.random.default_rng(7)
    tau = 2.0 * L**2.6 * np.exp(rng.normal(0, 0.2, L.size))
    fit = et.power_law_fit(L, tau)
    x, y = np.log(L), np.log(tau)
    z, log_a = np.polyfit(x, y, 1)
    resid = y - (log_a + z * x)
    se = np.sqrt(resid @ resid / 4 / np.sum((x - x.mean()) ** 2))
    q = student_t.ppf(0.975, 4)
    assert fit["success"] and fit["dof"] == 4 and fit["quantile"] == pytest.approx(q)
    assert fit["z"] == pytest.approx(z) and fit["log_a"] == pytest.approx(log_a)
    assert fit["z_ci"] == pytest.approx([z - q * se, z + q * se])
    # the same scatter with errors said to be 10x larger: the weighted fit keeps them
    weighted = et.power_law_fit(L, tau, 2.0 * tau)
    assert weighted["z_err"] > 3 * fit["z_err"]
    assert not et.power_law_fit([20.0, 28.0], [1.0, 2.0])["success"]  # no scatter to use

"""Coverage of correlation-aware confidence intervals on simulated interface modes.

For many seeds, every mode ``k`` is a complex Ornstein-Uhlenbeck process (exact update,
stationary start; see ``tests/unit/test_correlation.py``) and the series ``|h_k|^2`` is reduced
to ``mean +- 1.96 err`` with :func:`correlated_mean`.  The interval must cover the true
``<|h_k|^2> = var_k`` about 95 % of the time, mode by mode; the naive ``std / sqrt(M)`` interval
must under-cover the slow modes.  Run with ``pytest -m physics -s`` to see the tables.
"""

import numpy as np
import pytest

from interfacelab.analysis.correlation import (
    blocking_error,
    check_equilibration,
    correlated_mean,
    integrated_time,
)
from tests.unit.test_correlation import exact_tau_int, ou_hk2, tau_for

SEEDS = 1000
TAU_INT = np.geomspace(1.0, 20.0, 8)  # exact tau_int / dt of the 8 modes
VAR = 1.0 / np.arange(1, 9) ** 2


def _coverage(m, tau_int, seeds, seed0):
    tau = tau_for(tau_int)
    k = tau_int.size
    var = VAR[:k]
    cover, naive, block = (np.zeros((seeds, k), dtype=bool) for _ in range(3))
    tau_ratio = np.zeros((seeds, k))
    err_ratio = np.zeros((seeds, k))
    truth_err = var * np.sqrt(2 * exact_tau_int(tau) / m)
    for s in range(seeds):
        x = ou_hk2(np.random.default_rng(seed0 + s), tau, var, m)[:, 0]
        cm = correlated_mean(x, 1.0)
        miss = np.abs(cm.mean - var)
        cover[s] = miss <= 1.96 * cm.err
        naive[s] = miss <= 1.96 * cm.err_naive
        block[s] = miss <= 1.96 * blocking_error(x)
        tau_ratio[s] = cm.tau_int / exact_tau_int(tau)
        err_ratio[s] = cm.err / truth_err
    print(f"\n95 % interval coverage, M = {m} frames, {seeds} seeds")
    print(" tau_int/dt  M/tau  coverage  naive  blocking  <tau/exact>  <err/exact err>")
    for i in range(k):
        print(
            f"{tau_int[i]:10.2f} {m / tau_int[i]:6.0f} {cover[:, i].mean():9.3f} "
            f"{naive[:, i].mean():6.3f} {block[:, i].mean():9.3f} "
            f"{tau_ratio[:, i].mean():12.3f} {err_ratio[:, i].mean():15.3f}"
        )
    print(f"    pooled        {cover.mean():9.3f} {naive.mean():6.3f} {block.mean():9.3f}")
    return cover, naive, block


@pytest.mark.physics
@pytest.mark.parametrize(
    ("m", "tau_int"),
    [(5000, TAU_INT), (2000, TAU_INT[TAU_INT <= 10.0])],
    ids=["M5000_tau1-20", "M2000_tau1-10"],
)
def test_correlation_aware_interval_covers(m, tau_int):
    cover, naive, _ = _coverage(m, tau_int, SEEDS, 10_000 * m)
    assert 0.90 <= cover.mean() <= 0.99
    assert np.all((cover.mean(axis=0) >= 0.90) & (cover.mean(axis=0) <= 0.99))
    slow = tau_int >= 2.0
    assert np.all(naive.mean(axis=0)[slow] < 0.85)
    assert naive.mean() < 0.8


@pytest.mark.physics
def test_drift_false_alarm_rate_on_stationary_series():
    # documented: about 1.7 alpha when the slowest mode has M / (tau_int / dt) ~ 100, nearer
    # alpha for longer windows
    rates = {}
    for m in (4000, 40000):
        tau = tau_for(np.geomspace(0.6, 20.0, 8), 0.5)
        runs, alarms = (400 if m == 4000 else 100), 0
        for s in range(runs):
            x = ou_hk2(np.random.default_rng(7_000_000 + m + s), tau, VAR, m, 0.5)[:, 0]
            eq = check_equilibration(x, 0.5 * np.arange(m))
            alarms += not eq.equilibrated
        rates[m] = alarms / runs
    print(f"\nfamily-wise false alarms at alpha = 0.05 (8 modes, tau_int up to 40 frames): {rates}")
    assert rates[4000] <= 0.15
    assert rates[40000] <= 0.10


@pytest.mark.physics
def test_drift_detects_relaxation_from_flat_start():
    m, r, runs = 400, 2000, 40
    tau = np.array([40.0, 20.0, 1.0])
    var = np.array([1.0, 0.25, 0.1])
    hits = np.zeros(3)
    late_ok = 0
    for s in range(runs):
        rows = ou_hk2(
            np.random.default_rng(9_000_000 + s), tau, var, m, replicas=r, zero_start=True
        )
        x = rows.mean(axis=1)
        t = np.arange(m, dtype=float)
        eq = check_equilibration(x, t)
        hits += np.array([v == "drift" for v in eq.verdicts])
        late_ok += check_equilibration(x[120:], t[120:]).equilibrated
        assert integrated_time(x, 1.0).tau_int[0] < m / 10  # not "short"
    print(
        f"\nflat start: drift detected per mode {hits / runs}; equilibrated after 30 %: "
        f"{late_ok / runs}"
    )
    assert np.all(hits[:2] == runs)
    assert late_ok / runs >= 0.7  # the rest: false alarms (~9 %) or "short" (T = 14 tau_int)

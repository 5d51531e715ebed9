"""HMC is exact: its averages equal Brownian dynamics extrapolated to dt -> 0.

On a small sheet (L = 6, kT = 0.02, gamma0 = 0.05, where the time-step bias of
Euler-Maruyama is large) the mean energy per cell, the variance of the cell areas and the
interface modes <|h_k|^2> of HMC at its tuned step (~0.06) agree within errors with
Brownian dynamics at dt = 0.005 ... 0.03 extrapolated to dt = 0 (weighted quadratic fit),
while Brownian dynamics at HMC's step is biased by more than 3 sigma.  About 15 minutes
per convention on one core.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import interfacelab as il
from interfacelab.models.voronoi_dynamics import VoronoiSimulation, random_positions, strip_types

pytestmark = pytest.mark.physics

L, N, KT, GAMMA0 = 6.0, 36, 0.02, 0.05
BD_DTS = (0.005, 0.01, 0.02, 0.03)
TIME = 6000.0  # tau of sampling per run, after BURN
BURN = 1500.0  # > 10 relaxation times of the k = 1 mode under Brownian dynamics at L = 6


def _batch(x, nb=20):
    b = np.asarray(x)[: len(x) // nb * nb].reshape(nb, -1).mean(axis=1)
    return float(b.mean()), float(b.std(ddof=1) / math.sqrt(nb))


def _observables(dynamics, dt, convention, tmp_path, seed):
    """(<U>/N, <var A>, <|h_1|^2>, <|h_2|^2>) each as (mean, standard error), and dt used."""
    pos = random_positions(N, L, seed)
    sim = VoronoiSimulation(
        pos, strip_types(pos, L), L, dt=0.01, kt=KT, gamma0=GAMMA0, dynamics=dynamics,
        tension_convention=convention, seed=seed,
    )  # fmt: skip
    sim.relax(500)
    if dynamics == "hmc":
        sim.tune(4000)
    else:
        sim.dt = dt
    stride = sim.hmc_length if dynamics == "hmc" else 1
    every = max(stride, int(round(1.0 / sim.dt)) // stride * stride)  # about 1 tau
    sim.run(int(BURN / sim.dt) // every * every)
    e, va = [], []
    for _ in range(int(TIME / (every * sim.dt))):
        sim.run(every)
        e.append(sim.potential_energy / N)
        va.append(float(np.var(sim.model.areas)))
    return _batch(e), _batch(va), sim.dt


def _modes(dynamics, dt, convention, tmp_path, seed):
    """<|h_k|^2> of k = 1, 2 with their errors, through simulate -> extract -> spectrum."""
    kw = dict(
        length=L, kt=KT, gamma0=GAMMA0, dynamics=dynamics, tension_convention=convention,
        seed=seed, relax_steps=500 if dynamics != "hmc" else 4000,
    )  # fmt: skip
    # frames every ~5 tau (the k = 1 mode relaxes in ~100 tau here): the extraction, not
    # the simulation, is most of the cost
    if dynamics == "hmc":
        kw.update(dt=0.02, steps=int(TIME / 0.05) // 100 * 100, save_every=100)
    else:
        kw.update(dt=dt, steps=int(round(TIME / dt)), save_every=int(round(5.0 / dt)))
    run = il.simulate_voronoi(output=tmp_path / f"{dynamics}-{dt}-{convention}.h5", **kw)
    ifc = il.extract(run)
    spec = il.spectrum(ifc, t_min=BURN)
    return [(float(spec.hk2[k]), float(spec.hk2_err[k])) for k in (0, 1)]


def _extrapolate(dts, values):
    """Weighted quadratic fit value(dt) = a + b dt + c dt^2: (a, standard error of a)."""
    x = np.asarray(dts)
    y = np.array([v[0] for v in values])
    s = np.array([v[1] for v in values])
    a = np.vander(x, 3, increasing=True) / s[:, None]
    cov = np.linalg.inv(a.T @ a)
    coef = cov @ (a.T @ (y / s))
    return float(coef[0]), float(math.sqrt(cov[0, 0]))


@pytest.mark.parametrize("convention", ["single", "cellgpu"])
def test_hmc_equals_brownian_extrapolated_to_zero_step(convention, tmp_path):
    bd = [_observables("brownian", dt, convention, tmp_path, 1) for dt in BD_DTS]
    e_h, va_h, dt_h = _observables("hmc", None, convention, tmp_path, 1)
    assert dt_h > 0.045
    print(f"\n[{convention}] HMC dt = {dt_h:.4f}")
    for k, name, hmc_value in ((0, "U/N", e_h), (1, "var A", va_h)):
        zero = _extrapolate(BD_DTS, [b[k] for b in bd])
        z = (hmc_value[0] - zero[0]) / math.hypot(hmc_value[1], zero[1])
        print(f"{name}: BD {[b[k] for b in bd]} -> dt=0 {zero}; HMC {hmc_value}; z = {z:.2f}")
        assert abs(z) < 3.0, (k, hmc_value, zero)
    # Brownian dynamics at HMC's step is biased by > 3 sigma
    e_big, va_big, _ = _observables("brownian", dt_h, convention, tmp_path, 1)
    z_bias = (e_big[0] - e_h[0]) / math.hypot(e_big[1], e_h[1])
    print(f"BD at dt = {dt_h:.4f}: U/N {e_big}, var A {va_big}; bias {z_bias:.1f} sigma")
    assert z_bias > 3.0
    # the interface modes
    bd_modes = [_modes("brownian", dt, convention, tmp_path, 2) for dt in BD_DTS]
    hmc_modes = _modes("hmc", None, convention, tmp_path, 2)
    for k in (0, 1):
        zero = _extrapolate(BD_DTS, [m[k] for m in bd_modes])
        z = (hmc_modes[k][0] - zero[0]) / math.hypot(hmc_modes[k][1], zero[1])
        print(
            f"|h_{k + 1}|^2: BD {[m[k] for m in bd_modes]} -> {zero}; HMC {hmc_modes[k]}; z {z:.2f}"
        )
        assert abs(z) < 3.0, (k, hmc_modes[k], zero)

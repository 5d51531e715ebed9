"""Generalised hybrid Monte Carlo (interfacelab.models.hmc): exact at any step.

The long must-show comparison with Brownian dynamics extrapolated to dt -> 0 (energy,
area variance and interface modes) is ``tests/physics/test_hmc_exact.py``; these are the
fast checks of the same properties.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from interfacelab.models.hmc import metropolis_probability
from interfacelab.models.vertex_dynamics import VertexSimulation
from interfacelab.models.vertex_network import vertex_network_from_points
from interfacelab.models.voronoi_dynamics import VoronoiSimulation, random_positions, strip_types

L, N = 6.0, 36
KT, GAMMA0 = 0.02, 0.05


def voronoi(dynamics="hmc", dt=0.02, convention="single", seed=3, **kw):
    pos = random_positions(N, L, 1)
    sim = VoronoiSimulation(
        pos, strip_types(pos, L), L, dt=dt, kt=KT, gamma0=GAMMA0, dynamics=dynamics,
        tension_convention=convention, seed=seed, **kw,
    )  # fmt: skip
    sim.relax(500)
    return sim


def vertex(dt=0.02, seed=3, **kw):
    pos = random_positions(N, L, 1)
    sim = VertexSimulation(
        vertex_network_from_points(pos, L), strip_types(pos, L), dt=dt, kt=KT,
        gamma0=GAMMA0, dynamics="hmc", seed=seed, **kw,
    )  # fmt: skip
    sim.relax(500)
    return sim


def mean_energy(sim, n_samples, every, burn):
    """<U>/N with a batch-means standard error (20 batches)."""
    sim.run(burn)
    e = np.empty(n_samples)
    for i in range(n_samples):
        sim.run(every)
        e[i] = sim.potential_energy / sim.n_cells
    batches = e.reshape(20, -1).mean(axis=1)
    return e.mean(), batches.std(ddof=1) / math.sqrt(20)


def test_metropolis_probability():
    assert metropolis_probability(-1.0, 0.1) == 1.0
    assert metropolis_probability(0.1, 0.1) == pytest.approx(math.exp(-1.0))
    assert metropolis_probability(math.inf, 0.1) == 0.0
    assert metropolis_probability(math.nan, 0.1) == 0.0


@pytest.mark.parametrize("convention", ["single", "cellgpu"])
def test_verlet_trajectory_is_reversible_through_flips(convention):
    """K Verlet steps, reversed velocities, K steps: back at the start, flips and all."""
    sim = voronoi("hmc", dt=0.05, convention=convention, hmc_length=40)
    sim.velocities[...] = np.random.default_rng(0).normal(0.0, math.sqrt(KT), (N, 2))
    x0 = sim.positions.copy()
    flips0 = sim.n_flips
    for _ in range(40):
        sim._md_step()
    assert sim.n_flips > flips0  # the trajectory changed the topology
    sim.velocities *= -1.0
    for _ in range(40):
        sim._md_step()
    d = (sim.positions - x0 + 0.5 * L) % L - 0.5 * L
    assert np.abs(d).max() < 1e-9


def test_rejected_trajectory_restores_the_start():
    sim = voronoi("hmc", dt=0.02)
    x0, tri0, e0 = sim.positions.copy(), sim.delaunay.triangles.copy(), sim.energy
    sim.dt = 5.0  # every trajectory blows up and is rejected
    sim.run(10)
    assert sim.n_accepted == 0 and sim.n_trajectories == 1
    assert np.array_equal(sim.positions, x0)
    assert np.array_equal(sim.delaunay.triangles, tri0)
    assert sim.energy == e0


def test_tuning_reaches_the_target_acceptance():
    sim = voronoi("hmc", dt=0.01, hmc_acceptance=0.8)
    tune = sim.tune(3000)
    assert tune["dt"] > 3 * tune["dt_start"]
    sim.run(3000)
    assert 0.7 < sim.acceptance < 0.9
    assert sim.step == 3000 and sim.time == pytest.approx(3000 * sim.dt)


@pytest.mark.parametrize("convention", ["single", "cellgpu"])
def test_hmc_energy_does_not_depend_on_the_step(convention):
    """<U>/N at dt = 0.02 and at the tuned step (~0.06) agree; Brownian dynamics at the
    tuned step is biased by many standard errors (measured: 25 sigma for single)."""
    small = voronoi("hmc", dt=0.02, convention=convention)
    e_small, s_small = mean_energy(small, 1000, 20, 2000)
    big = voronoi("hmc", dt=0.02, convention=convention)
    big.tune(4000)
    assert big.dt > 0.045
    e_big, s_big = mean_energy(big, 1000, 20, 2000)
    z = (e_big - e_small) / math.hypot(s_small, s_big)
    print(convention, e_small, s_small, e_big, s_big, big.dt, big.acceptance)
    assert abs(z) < 3.5, (e_small, s_small, e_big, s_big)
    bd = voronoi("brownian", dt=big.dt, convention=convention)
    e_bd, s_bd = mean_energy(bd, 1000, 20, 2000)
    print("bd", e_bd, s_bd, (e_bd - e_big) / math.hypot(s_bd, s_big))
    assert (e_bd - e_big) / math.hypot(s_bd, s_big) > 5.0, (e_bd, s_bd, e_big, s_big)


def test_vertex_hmc_energy_does_not_depend_on_the_step():
    small = vertex(dt=0.02)
    e_small, s_small = mean_energy(small, 1000, 20, 2000)
    big = vertex(dt=0.02)
    big.tune(4000)
    e_big, s_big = mean_energy(big, 1000, 20, 2000)
    print("vertex", e_small, s_small, e_big, s_big, big.dt, big.acceptance, big.n_t1)
    assert big.dt > 0.04
    assert abs(e_big - e_small) / math.hypot(s_small, s_big) < 3.5


def test_vertex_topology_is_fixed_inside_a_trajectory():
    sim = vertex(dt=0.02, hmc_length=20)
    sim.dt = 0.05
    loops = sim.network.cell_vertices.copy()
    sim.t1_length = 0.45  # every short edge would T1 at once under Brownian dynamics
    sim._hold_topology = True
    for _ in range(20):
        sim._after_move()
    assert np.array_equal(sim.network.cell_vertices, loops)
    sim._between_trajectories(12345)
    assert sim.n_t1 > 0


def _accept_sequence(sim, n):
    flags = np.empty(n, dtype=bool)
    for i in range(n):
        before = sim.n_accepted
        sim.run(sim.hmc_length)
        flags[i] = sim.n_accepted > before
    return flags


def _mean_run(flags, value):
    """Mean length of the runs of ``value`` in a boolean sequence."""
    runs, n = [], 0
    for f in flags:
        if f == value:
            n += 1
        elif n:
            runs.append(n)
            n = 0
    if n:
        runs.append(n)
    return float(np.mean(runs))


def test_persistent_uniform_samples_the_same_energy_and_groups_rejections():
    """Neal's persistent uniform (hmc_persistence > 0) leaves <U>/N unchanged and makes the
    rejections come in runs (two in a row cancel their velocity reversals)."""
    fresh = voronoi("hmc", dt=0.02, hmc_persistence=0.0)
    fresh.tune(4000)
    dt = fresh.dt
    e0, s0 = mean_energy(fresh, 1000, 20, 2000)
    kept = voronoi("hmc", dt=dt, hmc_persistence=0.05)
    e1, s1 = mean_energy(kept, 1000, 20, 2000)
    print("persistent", e0, s0, e1, s1, dt, fresh.acceptance, kept.acceptance)
    assert abs(e1 - e0) / math.hypot(s0, s1) < 3.5, (e0, s0, e1, s1)
    assert -1.0 <= kept.accept_v < 1.0
    # rejections at a larger step: runs of rejections are longer than independent ones
    for sim in (fresh, kept):
        sim.dt = 2.0 * dt
    a_fresh, a_kept = _accept_sequence(fresh, 1000), _accept_sequence(kept, 1000)
    runs = _mean_run(a_fresh, False), _mean_run(a_kept, False)
    print("runs", a_fresh.mean(), a_kept.mean(), runs)
    assert 0.2 < a_fresh.mean() < 0.9 and abs(a_kept.mean() - a_fresh.mean()) < 0.15
    # measured: mean runs of 1.2-1.3 (independent) against 1.6-1.7 (delta = 0.005-0.05)
    assert runs[1] > 1.15 * runs[0]


def test_persistent_uniform_is_part_of_the_checkpointed_state():
    sim = voronoi("hmc", dt=0.03, hmc_persistence=0.05)
    sim.run(200)
    state = sim.hmc_state
    assert state.shape == (4,) and state[3] == sim.accept_v
    again = voronoi("hmc", dt=0.03, hmc_persistence=0.05, hmc_state=state)
    assert again.accept_v == sim.accept_v and again.n_trajectories == sim.n_trajectories

"""Time evolution of the Voronoi model: descent at kT = 0, reproducibility, the maintained
triangulation, MD energy conservation and the thermostat."""

from __future__ import annotations

import numpy as np
import pytest

from interfacelab.models.triangulation import build_periodic_delaunay, neighbour_sets
from interfacelab.models.voronoi_dynamics import VoronoiSimulation, random_positions, strip_types


def make_sim(length=8.0, seed=1, **kw):
    n = int(round(length**2))
    box = float(np.sqrt(n))
    pos = random_positions(n, box, seed)
    kw.setdefault("dt", 0.01)
    kw.setdefault("kt", 0.005)
    kw.setdefault("gamma0", 0.2)
    return VoronoiSimulation(pos, strip_types(pos, box), box, seed=seed, **kw)


@pytest.mark.parametrize("convention", ["single", "cellgpu"])
def test_energy_never_increases_at_zero_temperature(convention):
    sim = make_sim(kt=0.0, dt=0.002, tension_convention=convention)
    energies = [sim.potential_energy]
    for _ in range(300):
        sim.run(1)
        energies.append(sim.potential_energy)
    e = np.array(energies)
    assert np.all(np.diff(e) <= 1e-12 * np.abs(e[:-1]))
    assert e[-1] < 0.9 * e[0]  # it really relaxed (a random start is far from a minimum)
    assert sim.n_flips > 0  # ... through topological changes


def test_same_seed_same_trajectory_bitwise():
    a, b = make_sim(seed=4), make_sim(seed=4)
    a.run(200)
    b.run(200)
    np.testing.assert_array_equal(a.positions, b.positions)
    c = make_sim(seed=5)
    c.run(200)
    assert not np.array_equal(a.positions, c.positions)


def test_thread_count_does_not_change_the_trajectory():
    import numba

    runs = []
    for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
        numba.set_num_threads(threads)
        sim = make_sim(seed=7)
        sim.run(150)
        runs.append(sim.positions.copy())
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    np.testing.assert_array_equal(runs[0], runs[1])


def test_continuing_from_a_state_is_bitwise_identical():
    whole = make_sim(seed=3)
    whole.run(300)
    first = make_sim(seed=3)
    first.run(120)
    cont = VoronoiSimulation(
        first.positions,
        first.types,
        first.box,
        dt=0.01,
        kt=0.005,
        gamma0=0.2,
        seed=3,
        step=first.step,
        time=first.time,
        triangles=first.delaunay.triangles,
        tri_nbr=first.delaunay.tri_nbr,
    )
    cont.run(180)
    np.testing.assert_array_equal(whole.positions, cont.positions)


def test_maintained_triangulation_equals_a_fresh_one_after_10k_steps():
    """Issue 3: 10^4 Brownian steps at kT = 0.005, gamma0 = 0.02, L = 20."""
    sim = make_sim(length=20.0, seed=11, kt=0.005, gamma0=0.02)
    for _ in range(10):
        sim.run(1000)
        tri, _ = build_periodic_delaunay(sim.positions, sim.box)
        assert neighbour_sets(sim.delaunay.triangles, sim.n_cells) == neighbour_sets(
            tri, sim.n_cells
        )
    assert sim.step == 10_000
    assert sim.n_rebuilds == 0
    assert sim.n_flips > 0


def test_md_without_thermostat_conserves_energy():
    sim = make_sim(dynamics="md", thermostat="none", dt=0.005, kt=0.005, gamma0=0.02)
    sim.relax(1000, dt=0.01)  # a Poisson start has tiny cells, too stiff for this dt
    e0 = sim.extended_energy
    flips0 = sim.n_flips
    drift = []
    for _ in range(20):
        sim.run(100)
        drift.append(sim.extended_energy - e0)
    scale = sim.kinetic_energy
    assert np.max(np.abs(drift)) < 2e-3 * scale
    assert sim.n_flips > flips0  # through topological changes
    momentum = sim.velocities.sum(axis=0)
    np.testing.assert_allclose(momentum, 0.0, atol=1e-9)


def test_nose_hoover_holds_the_temperature():
    kt = 0.005
    sim = make_sim(length=10.0, dynamics="md", dt=0.01, kt=kt, gamma0=0.02, thermostat_tau=1.0)
    sim.relax(1000)
    sim.run(2000)
    temps = []
    h0 = sim.extended_energy
    for _ in range(40):
        sim.run(100)
        temps.append(sim.kinetic_energy / sim.n_cells)  # K / N = kT for 2 dof per cell
    assert np.mean(temps) == pytest.approx(kt, rel=0.1)
    assert abs(sim.extended_energy - h0) < 0.05 * sim.kinetic_energy

"""Time evolution of the vertex model: topology after T1s, descent at kT = 0, reproducibility."""

from __future__ import annotations

import numpy as np
import pytest

from interfacelab.models.t1 import check_topology
from interfacelab.models.vertex_dynamics import VertexSimulation
from interfacelab.models.vertex_network import vertex_network_from_points
from interfacelab.models.voronoi_dynamics import random_positions, strip_types


def make_sim(length=10.0, seed=1, **kw):
    n = int(round(length**2))
    box = float(np.sqrt(n))
    pos = random_positions(n, box, seed)
    net = vertex_network_from_points(pos, box)
    kw.setdefault("dt", 0.01)
    kw.setdefault("kt", 0.005)
    kw.setdefault("gamma0", 0.02)
    return VertexSimulation(net, strip_types(pos, box), seed=seed, **kw)


def run_checking_topology(sim, steps):
    for _ in range(steps):
        before = sim.n_t1
        sim.run(1)
        if sim.n_t1 != before:  # after every step that made a T1
            check_topology(sim.network)
    return sim


def test_topology_valid_after_every_t1():
    sim = run_checking_topology(make_sim(seed=2), 3000)
    assert sim.n_t1 > 50
    check_topology(sim.network)
    assert sim.model.areas.sum() == pytest.approx(sim.box**2, rel=1e-12)


@pytest.mark.physics
def test_topology_valid_after_every_t1_long_run():
    """Issue 4: 10^5 steps at kT = 0.005."""
    sim = run_checking_topology(make_sim(length=12.0, seed=3), 100_000)
    assert sim.n_t1 > 1000


def test_energy_never_increases_at_zero_temperature_between_t1s():
    sim = make_sim(kt=0.0, dt=0.002, gamma0=0.2, seed=4)
    windows = 0
    for _ in range(400):
        e_before, t1_before = sim.energy, sim.n_t1
        sim.run(1)
        if sim.n_t1 == t1_before:
            windows += 1
            assert sim.energy <= e_before * (1 + 1e-12)
    assert windows > 300
    assert sim.energy < 0.5 * make_sim(kt=0.0, gamma0=0.2, seed=4).energy


def test_seeded_runs_are_bitwise_reproducible_and_thread_independent():
    import numba

    runs = []
    for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS), 1):
        numba.set_num_threads(threads)
        sim = make_sim(seed=5)
        sim.run(300)
        runs.append((sim.vertices.copy(), sim.network.cell_vertices.copy(), sim.n_t1))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    for other in runs[1:]:
        np.testing.assert_array_equal(runs[0][0], other[0])
        np.testing.assert_array_equal(runs[0][1], other[1])
        assert runs[0][2] == other[2]


def test_continuing_from_a_state_is_identical():
    whole = make_sim(seed=6)
    whole.run(400)
    first = make_sim(seed=6)
    first.run(150)
    cont = VertexSimulation(
        first.network,
        first.types,
        dt=0.01,
        kt=0.005,
        gamma0=0.02,
        seed=6,
        step=first.step,
        time=first.time,
        n_t1=first.n_t1,
    )
    cont.run(250)
    np.testing.assert_array_equal(whole.vertices, cont.vertices)
    assert whole.n_t1 == cont.n_t1


def test_md_without_thermostat_conserves_energy_between_t1s():
    """A T1 resets an edge's length, so it changes the energy; between T1s NVE conserves it."""
    sim = make_sim(dynamics="md", thermostat="none", dt=0.005, seed=7)
    sim.relax(500, dt=0.01)
    drift, free_steps = 0.0, 0
    for _ in range(1000):
        h0, t1 = sim.extended_energy, sim.n_t1
        sim.run(1)
        if sim.n_t1 == t1:
            drift += sim.extended_energy - h0
            free_steps += 1
    assert free_steps > 900
    assert abs(drift) < 1e-3 * sim.kinetic_energy

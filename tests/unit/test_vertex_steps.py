"""The vertex model's compiled Brownian driver gives the Python loop's steps bit for bit.

:meth:`VertexSimulation.run` under Brownian dynamics runs many steps per compiled call
(:mod:`interfacelab.models._vertex_steps`) and returns to Python where a step needs it:
a wild move, a cell that outgrows ``cell_vertices``, an energy above the bound.  Each
case is compared here with the one-step-at-a-time loop
(:meth:`ParticleDynamics._run_brownian`), including the T1 scan that passes over the
vertices whose edges cannot have become short.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from interfacelab.models import _t1_kernels as tk
from interfacelab.models import vertex_dynamics
from interfacelab.models.stability import SimulationError
from interfacelab.models.vertex_dynamics import VertexSimulation
from interfacelab.models.vertex_network import vertex_network_from_points
from interfacelab.models.voronoi_dynamics import ParticleDynamics, random_positions, strip_types

FIELDS = ("vertices", "vertex_vertices", "vertex_cells", "cell_vertices", "cell_counts")


def _sim(n, seed, **kw):
    box = math.sqrt(n)
    pos = random_positions(n, box, seed)
    settings = dict(dt=0.01, kt=0.005, p0=4.0, gamma0=0.2, seed=seed, dynamics="brownian")
    settings.update(kw)
    return VertexSimulation(vertex_network_from_points(pos, box), strip_types(pos, box), **settings)


def _narrow(sim):
    """No spare slot: the first T1 that grows a largest cell must widen cell_vertices."""
    width = int(sim.network.cell_counts.max())
    sim.network.cell_vertices = np.ascontiguousarray(sim.network.cell_vertices[:, :width])


def _shrink_an_edge_that_widens(sim):
    """Make the next step's T1s widen ``cell_vertices``: shorten an edge whose T1 adds a
    side to a cell that has no spare slot (the same edge for the same state)."""
    net = sim.network
    width = net.cell_vertices.shape[1]
    for a in range(sim.n_vertices):
        for ja in range(3):
            b = net.vertex_vertices[a, ja]
            jb = int(np.flatnonzero(net.vertex_vertices[b] == a)[0])
            gaining = (net.vertex_cells[a, ja], net.vertex_cells[b, jb])
            if max(net.cell_counts[c] for c in gaining) < width:
                continue
            trial = copy.deepcopy(sim)
            _pull_together(trial, a, b)
            trial.run(1)
            if trial.network.cell_vertices.shape[1] > width:
                _pull_together(sim, a, b)
                return
    pytest.fail("no edge whose T1 widens cell_vertices")


def _pull_together(sim, a, b):
    net = sim.network
    d = net.vertices[b] - net.vertices[a]
    d -= net.box * np.round(d / net.box)
    net.vertices[b] = (net.vertices[a] + 0.2 * sim.t1_length * d / np.linalg.norm(d)) % net.box
    sim._compute_forces()


def _python_loop(sim, n_steps):
    """The reference: one _brownian_step at a time, as run() did before the driver."""
    sim._in_step = 1
    try:
        ParticleDynamics._run_brownian(sim, n_steps)
    finally:
        sim._in_step = 0


def _assert_same(a, b):
    for f in FIELDS:
        assert np.array_equal(getattr(a.network, f), getattr(b.network, f)), f
    assert np.array_equal(a.forces, b.forces)
    assert (a.step, a.time, a.n_t1, a.energy) == (b.step, b.time, b.n_t1, b.energy)
    assert (a.e_quad, a.l_het, a._wild) == (b.e_quad, b.l_het, b._wild)


@pytest.mark.parametrize("seed", [3, 4])
def test_compiled_steps_match_the_python_loop(monkeypatch, seed):
    """2000 steps at N = 300 with hundreds of T1s, cells widened on the way, and calls of
    7 steps each (so chunk ends fall everywhere): the same bits as the Python loop."""
    a = _sim(300, seed, t1_length=0.1)
    b = _sim(300, seed, t1_length=0.1)
    a.run(300)  # past the Poisson start's many-sided cells
    _python_loop(b, 300)
    _assert_same(a, b)
    for s in (a, b):
        _narrow(s)
    width = a.network.cell_vertices.shape[1]
    _shrink_an_edge_that_widens(a)
    _shrink_an_edge_that_widens(b)
    monkeypatch.setattr(vertex_dynamics, "FUSED_VERTEX_STEPS", 7 * a.n_vertices)
    a.run(1000)
    a.run(700)
    _python_loop(b, 1700)
    _assert_same(a, b)
    assert a.n_t1 > 300
    assert a.network.cell_vertices.shape[1] > width  # the widening path was taken


def test_wild_moves_are_checked_as_in_the_python_loop():
    """With the per-step displacement limit set low, about one move in three is wild:
    each is checked in Python (a streak count, no error), the rest run compiled."""
    a = _sim(200, 5)
    b = _sim(200, 5)
    probe = _sim(200, 5)
    d2 = []
    for _ in range(60):
        probe.run(1)
        d2.append(probe._move_stats[1])
    limit = float(np.quantile(d2, 0.65))
    for s in (a, b):
        s._move_stats[3] = limit
    walls = []
    for _ in range(30):
        a.run(10)
        _python_loop(b, 10)
        _assert_same(a, b)
        walls.append(a._wild)
    assert max(walls) > 0  # wild steps were met and counted


def test_energy_above_the_bound_stops_at_the_same_step():
    """An energy bound below the run's energy: both drivers raise at the same step with
    the same message, and the state they leave is the same."""
    a = _sim(200, 6)
    b = _sim(200, 6)
    a.run(50)
    _python_loop(b, 50)
    e = a.e_quad
    errors = []
    for s, run in ((a, a.run), (b, lambda k: _python_loop(b, k))):
        s._e_limit = 0.5 * e
        with pytest.raises(SimulationError) as info:
            run(100)
        errors.append((str(info.value), info.value.step, info.value.last_good_step))
    assert errors[0] == errors[1]
    assert "above the bound" in errors[0][0]
    _assert_same(a, b)


def test_the_bounded_t1_scan_finds_the_same_edges():
    """After moves of at most r, the scan that passes over every vertex whose shortest
    edge was >= t1 + 2 r finds the same short edges, in the same order, as the full scan,
    while it looks at a fraction of the vertices."""
    rng = np.random.default_rng(11)
    sim = _sim(900, 11)
    sim.run(100)
    net = sim.network
    l_min = sim.model.shortest_edges.copy()
    for r, t1 in ((0.02, 0.05), (0.05, 0.1), (0.01, 0.3)):
        v = net.vertices.copy()
        kick = rng.normal(size=v.shape)
        kick *= r * rng.uniform(size=(v.shape[0], 1)) / np.linalg.norm(kick, axis=1)[:, None]
        moved = (v + kick) % net.box
        full = tk._find_short_edges(moved, net.vertex_vertices, net.box, t1, l_min, math.inf)
        skip_at = t1 + 2.0 * r + 1e-9 * net.box
        bounded = tk._find_short_edges(moved, net.vertex_vertices, net.box, t1, l_min, skip_at)
        assert len(full[0]) > 5
        assert np.array_equal(full[0], bounded[0]) and np.array_equal(full[1], bounded[1])
        assert np.mean(l_min < skip_at) < 0.6


def test_shortest_edges_are_the_shortest_edge_of_each_vertex():
    sim = _sim(200, 7)
    sim.run(20)
    net = sim.network
    d = net.vertices[:, None, :] - net.vertices[net.vertex_vertices]
    d -= net.box * np.round(d / net.box)
    np.testing.assert_allclose(
        sim.model.shortest_edges, np.sqrt((d * d).sum(-1)).min(1), rtol=1e-12, atol=0.0
    )

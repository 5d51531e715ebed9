"""The reversible T1 move of the vertex model's HMC (``_t1_kernels._t1_metropolis``).

What makes it a valid Metropolis move, each tested: its energy change is the change of
paper eq. 1 computed from scratch; turned twice, an edge gives back the same network (two
vertex labels exchanged); what forbids the move forbids its reverse; and the distribution
HMC samples with it does not depend on the size of the proposal region (``t1_length``),
as it must for an exact chain and does not for the T1 rule of Brownian dynamics.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from interfacelab.models import _t1_kernels as tk
from interfacelab.models.t1 import check_topology, widen_cell_vertices
from interfacelab.models.vertex import VertexForces
from interfacelab.models.vertex_dynamics import VertexSimulation
from interfacelab.models.vertex_network import vertex_network_from_points
from interfacelab.models.voronoi_dynamics import random_positions, strip_types

KA, A0, P0, GAMMA0 = 1.0, 1.0, 3.9, 0.3


def _network(n=100, seed=2):
    box = math.sqrt(n)
    pos = random_positions(n, box, seed)
    sim = VertexSimulation(
        vertex_network_from_points(pos, box), strip_types(pos, box), dt=0.01, kt=0.0,
        p0=P0, gamma0=GAMMA0, seed=seed,
    )  # fmt: skip
    sim.relax(300)
    return sim.network, sim.types


def _energy(net, types):
    f = VertexForces(net.n_vertices, net.n_cells, types, net.box, ka=KA, a0=A0, p0=P0,
                     gamma0=GAMMA0)  # fmt: skip
    e_quad, l_het = f.compute(
        net.vertices, net.cell_vertices, net.cell_counts, net.vertex_vertices, net.vertex_cells
    )
    return e_quad + GAMMA0 * l_het


def _shorten(net, a, b, length):
    """Move a and b symmetrically about their midpoint to ``length`` apart."""
    d = net.vertices[b] - net.vertices[a]
    d -= net.box * np.round(d / net.box)
    mid = net.vertices[a] + 0.5 * d
    u = d / np.linalg.norm(d)
    net.vertices[a] = (mid - 0.5 * length * u) % net.box
    net.vertices[b] = (mid + 0.5 * length * u) % net.box


def _turn(net, types, a, b):
    """The move on (a, b), keeping the edge's length: (done, dE predicted)."""
    labels = np.empty(10, dtype=np.int64)
    pa, pb = np.empty(2), np.empty(2)
    d = net.vertices[b] - net.vertices[a]
    d -= net.box * np.round(d / net.box)
    ell = float(np.linalg.norm(d))
    args = (net.vertices, net.vertex_vertices, net.vertex_cells, net.cell_counts, net.box)
    if not tk._t1_geometry(*args, a, b, ell, labels, pa, pb):
        return False, None
    args = (net.vertices, net.cell_vertices, net.cell_counts)
    de = tk._t1_energy_change(*args, types, net.box, KA, A0, P0, GAMMA0, a, b, labels, pa, pb)
    assert math.isfinite(de) == tk._t1_keeps_areas(*args, net.box, a, b, labels, pa, pb)
    if not math.isfinite(de):
        return False, None
    if max(net.cell_counts[labels[2]], net.cell_counts[labels[5]]) + 1 > net.cell_vertices.shape[1]:
        widen_cell_vertices(net)
    tk._t1_commit(net.vertices, net.vertex_vertices, net.vertex_cells, net.cell_vertices,
                  net.cell_counts, a, b, labels, pa, pb)  # fmt: skip
    return True, de


def _polygons(net):
    """Each cell as the set of its corner positions (rounded): the network without labels."""
    out = []
    for c in range(net.n_cells):
        pts = net.vertices[net.cell_loop(c)]
        out.append(sorted(map(tuple, np.round(pts, 9))))
    return out


def _edges(net, rng, k):
    """k distinct edges (a < b) picked at random."""
    a = rng.permutation(net.n_vertices)[:k]
    return [(int(v), int(net.vertex_vertices[v, rng.integers(3)])) for v in a]


def test_energy_change_is_that_of_paper_eq_1():
    net0, types = _network()
    rng = np.random.default_rng(4)
    checked = het = 0
    for a, b in _edges(net0, rng, 60):
        net = copy.deepcopy(net0)
        _shorten(net, a, b, 0.03)
        e0 = _energy(net, types)
        done, de = _turn(net, types, a, b)
        if not done:
            continue
        check_topology(net)
        assert de == pytest.approx(_energy(net, types) - e0, rel=1e-9, abs=1e-11)
        checked += 1
        cells = set(net.vertex_cells[a]) | set(net.vertex_cells[b])
        het += len({int(types[c]) for c in cells}) > 1
    assert checked >= 40 and het >= 3  # heterotypic neighbourhoods included


def test_turning_twice_gives_back_the_network():
    """+90 degrees twice = the edge's ends exchanged: the same cells, the same energy."""
    net0, types = _network(seed=5)
    rng = np.random.default_rng(5)
    n = 0
    for a, b in _edges(net0, rng, 30):
        net = copy.deepcopy(net0)
        _shorten(net, a, b, 0.04)
        before, e0 = _polygons(net), _energy(net, types)
        done, de1 = _turn(net, types, a, b)
        if not done:
            continue
        again, de2 = _turn(net, types, a, b)  # the reverse move is always allowed
        assert again
        check_topology(net)
        assert _polygons(net) == before
        assert _energy(net, types) == pytest.approx(e0, rel=1e-12)
        assert de1 + de2 == pytest.approx(0.0, abs=1e-12)
        # the ends exchanged places (and labels)
        n += 1
    assert n >= 20


def _hmc(t1_length, seed, n=36):
    box = math.sqrt(n)
    pos = random_positions(n, box, 7)
    sim = VertexSimulation(
        vertex_network_from_points(pos, box), strip_types(pos, box), dt=0.05, kt=0.02,
        p0=3.9, gamma0=0.1, dynamics="hmc", hmc_length=10, hmc_friction=0.5,
        t1_length=t1_length, seed=seed,
    )  # fmt: skip
    sim.relax(300)
    return sim


def _threshold_rule(sim, stream):
    """Brownian dynamics' T1 rule between trajectories (a short edge becomes one of
    1.5 t1_length), in place of the reversible move: what HMC did before."""
    if sim._apply_t1():
        sim._compute_forces()


def _mean_energy(sim, n_traj, every=5):
    e = []
    for _ in range(n_traj // every):
        sim.run(every * sim.hmc_length)
        e.append(sim.energy / sim.n_cells)
    return float(np.mean(e))


def test_the_sampled_distribution_does_not_depend_on_the_proposal_region():
    """From the same equilibrated networks (8 seeds, N = 36, kT = 0.02), HMC with
    reversible T1s proposed on edges shorter than 0.05 and than 0.3 (3x the T1s) gives
    the same <E>/N; the threshold rule of Brownian dynamics at 0.15 does not."""
    runs = {"exact 0.05": [], "exact 0.3": [], "threshold 0.15": []}
    t1 = {k: 0 for k in runs}
    for seed in range(8):
        start = _hmc(0.3, 10 + seed)
        start.run(1500 * start.hmc_length)  # topology and shapes equilibrated
        for key in runs:
            sim = copy.deepcopy(start)
            sim.t1_length = float(key.split()[1])
            if key.startswith("threshold"):
                sim._between_trajectories = _threshold_rule.__get__(sim)
            n0 = sim.n_t1
            runs[key].append(_mean_energy(sim, 3000))
            t1[key] += sim.n_t1 - n0
    ref = np.array(runs["exact 0.3"])
    d_exact = np.array(runs["exact 0.05"]) - ref
    d_rule = np.array(runs["threshold 0.15"]) - ref
    err = d_exact.std(ddof=1) / math.sqrt(len(d_exact))
    print({k: (np.mean(v), t1[k]) for k, v in runs.items()}, d_exact.mean(), err)
    assert t1["exact 0.05"] > 500 and t1["exact 0.3"] > 2 * t1["exact 0.05"]
    assert abs(d_exact.mean()) < 4.0 * err
    assert d_rule.mean() > 10 * err and d_rule.mean() > 0.05 * ref.mean()

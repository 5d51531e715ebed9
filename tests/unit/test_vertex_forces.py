"""Vertex model energy and forces: a slow NumPy reference, finite differences, cellGPU's
reference numbers, bitwise reproducibility across threads, topology and input errors."""

from pathlib import Path

import numba
import numpy as np
import pytest

from interfacelab.errors import InputError
from interfacelab.models.vertex import (
    PARALLEL_MIN_CELLS,
    VertexEvaluation,
    VertexForces,
    evaluate,
    network_from_cells,
)
from interfacelab.models.vertex_network import vertex_network_from_points

L = 10.0
SHARED = Path(__file__).resolve().parents[2].parent / "shared"
CELLGPU = SHARED / "reference" / "cellgpu"


# ------------------------------------------------------------------ slow NumPy reference


def _mi(d, box):
    return d - box * np.round(d / box)


def naive_vertex_model(vertices, loops, types, box, ka=1.0, a0=1.0, p0=4.0, gamma0=0.0):
    """(E_quad, L_het, forces, areas, perimeters), one cell and one edge at a time.

    Each cell's loop is unwrapped by minimum-image steps; area by the shoelace formula,
    perimeter by the edge lengths; dA/dh_m = (1/2) R(h_{m+1} - h_{m-1}) with
    R(x, y) = (y, -x), dP/dh_m = u(h_m - h_{m-1}) + u(h_m - h_{m+1}); the heterotypic edges
    are found by which two cells share them, each edge once.
    """
    h = np.asarray(vertices, dtype=float)
    forces = np.zeros_like(h)
    areas, perims = [], []
    e_quad = 0.0
    edge_cells = {}
    for c, loop in enumerate(loops):
        loop = [int(v) for v in loop]
        k = len(loop)
        r = [np.zeros(2)]
        for m in range(1, k):
            r.append(r[-1] + _mi(h[loop[m]] - h[loop[m - 1]], box))
        r = np.array(r)
        rn = np.roll(r, -1, axis=0)
        area = 0.5 * np.sum(r[:, 0] * rn[:, 1] - r[:, 1] * rn[:, 0])
        steps = [_mi(h[loop[(m + 1) % k]] - h[loop[m]], box) for m in range(k)]
        per = sum(np.linalg.norm(s) for s in steps)
        areas.append(area)
        perims.append(per)
        e_quad += ka * (area - a0) ** 2 + (per - p0) ** 2
        for m in range(k):
            step_in = steps[m - 1]  # h_m - h_prev
            step_out = steps[m]  # h_next - h_m
            d_area = 0.5 * np.array([(step_out + step_in)[1], -(step_out + step_in)[0]])
            d_per = step_in / np.linalg.norm(step_in) - step_out / np.linalg.norm(step_out)
            forces[loop[m]] -= 2 * ka * (area - a0) * d_area + 2 * (per - p0) * d_per
            key = (min(loop[m], loop[(m + 1) % k]), max(loop[m], loop[(m + 1) % k]))
            edge_cells.setdefault(key, []).append(c)
    l_het = 0.0
    for (v, w), cs in edge_cells.items():
        assert len(cs) == 2, "every edge borders two cells"
        if types[cs[0]] != types[cs[1]]:
            d = _mi(h[v] - h[w], box)
            length = np.linalg.norm(d)
            l_het += length
            forces[v] -= gamma0 * d / length
            forces[w] += gamma0 * d / length
    return e_quad, l_het, forces, np.array(areas), np.array(perims)


# ------------------------------------------------------------------ configurations


def _seeds(name, seed=0):
    rng = np.random.default_rng(seed)
    if name == "uniform":
        return rng.uniform(0, L, (100, 2))
    g = np.arange(10) + 0.5
    pos = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    return (pos + rng.uniform(-0.35, 0.35, pos.shape)) % L


def _network(name, seed=0):
    pos = _seeds(name, seed)
    types = (pos[:, 0] >= L / 2).astype(np.int64)  # x < L/2 -> type 0, by seed position
    return vertex_network_from_points(pos, L), types


def _loops(net):
    return [net.cell_loop(c) for c in range(net.n_cells)]


def _model(net, types, **kw):
    m = VertexForces(net.n_vertices, net.n_cells, types, net.box, **kw)
    e = m.compute(
        net.vertices, net.cell_vertices, net.cell_counts, net.vertex_vertices, net.vertex_cells
    )
    return m, e


CONFIGS = [("uniform", 1), ("uniform", 7), ("jittered", 3)]


@pytest.mark.parametrize("gamma0", [0.0, 0.2])
@pytest.mark.parametrize(("name", "seed"), CONFIGS)
def test_kernel_matches_numpy_reference(name, seed, gamma0):
    net, types = _network(name, seed)
    params = dict(ka=1.3, a0=0.9, p0=3.7, gamma0=gamma0)
    m, (e_quad, l_het) = _model(net, types, **params)
    ref = naive_vertex_model(net.vertices, _loops(net), types, L, **params)
    assert e_quad == pytest.approx(ref[0], rel=1e-12)
    assert l_het == pytest.approx(ref[1], rel=1e-12)
    scale = np.abs(ref[2]).max()
    np.testing.assert_allclose(m.forces, ref[2], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(m.areas, ref[3], rtol=0, atol=1e-12)
    np.testing.assert_allclose(m.perimeters, ref[4], rtol=0, atol=1e-12)


def _fd_forces(net, types, gamma0, step):
    m = VertexForces(net.n_vertices, net.n_cells, types, L, gamma0=gamma0)
    topo = (net.cell_vertices, net.cell_counts, net.vertex_vertices, net.vertex_cells)
    h = net.vertices.copy()

    def energy():
        e_quad, l_het = m.compute(h, *topo)
        return e_quad + gamma0 * l_het

    fd = np.zeros_like(h)
    for v in range(h.shape[0]):
        for a in range(2):
            x = h[v, a]
            h[v, a] = x + step
            ep = energy()
            h[v, a] = x - step
            em = energy()
            h[v, a] = x
            fd[v, a] = -(ep - em) / (2 * step)
    return fd


@pytest.mark.parametrize("gamma0", [0.0, 0.2])
@pytest.mark.parametrize(("name", "seed"), CONFIGS)
def test_forces_are_minus_gradient(name, seed, gamma0):
    net, types = _network(name, seed)
    m, _ = _model(net, types, gamma0=gamma0)
    fd = _fd_forces(net, types, gamma0, 1e-6)
    err = np.abs(m.forces - fd).max() / np.abs(m.forces).max()
    assert err < 1e-6, err


@pytest.mark.parametrize("gamma0", [0.0, 0.2])
@pytest.mark.parametrize(("name", "seed"), CONFIGS)
def test_area_sum_and_force_balance(name, seed, gamma0):
    net, types = _network(name, seed)
    m, _ = _model(net, types, gamma0=gamma0)
    assert m.areas.sum() == pytest.approx(L * L, abs=1e-10)
    assert (m.areas > 0).all()
    np.testing.assert_allclose(m.forces.sum(axis=0), 0.0, atol=1e-11 * np.abs(m.forces).max())


# ------------------------------------------------------------------ cellGPU reference


def _cellgpu(name):
    if not SHARED.is_dir():
        pytest.skip("../shared is not present (reference data live outside the repository)")
    return np.load(CELLGPU / f"vertex_strips_N100_L10_{name}.npz")


@pytest.mark.parametrize("name", ["uniform", "jittered"])
def test_against_cellgpu(name):
    d = _cellgpu(name)
    box = float(d["box_L"])
    params = dict(ka=float(d["kA"]), a0=float(d["a0"]), p0=float(d["p0"]))
    assert float(d["kP"]) == 1.0
    gamma0 = float(d["gamma0"])
    h = np.ascontiguousarray(d["vertex_positions"], dtype=np.float64)
    topo = tuple(
        np.ascontiguousarray(d[k], dtype=np.int64)
        for k in ("cell_vertices", "cell_vertex_num", "vertex_neighbors", "vertex_cell_neighbors")
    )
    types = d["cell_types"]
    for g, ref_forces in ((gamma0, d["forces_cellgpu"]), (0.0, d["forces_cellgpu_gamma0"])):
        m = VertexForces(h.shape[0], types.shape[0], types, box, gamma0=g, **params)
        e_quad, l_het = m.compute(h, *topo)
        np.testing.assert_allclose(m.areas, d["area"], rtol=0, atol=1e-10)
        np.testing.assert_allclose(m.perimeters, d["perimeter"], rtol=0, atol=1e-10)
        np.testing.assert_allclose(m.forces, ref_forces, rtol=0, atol=1e-8)
        assert e_quad == pytest.approx(float(d["E_quad"]), abs=1e-10)
        assert l_het == pytest.approx(float(d["L_het"]), abs=1e-10)
    ev = evaluate(h, d["cell_vertices"], types, box, gamma0=gamma0, **params)
    assert ev.energy == pytest.approx(float(d["E_total"]), abs=1e-10)
    np.testing.assert_allclose(ev.forces, d["forces_cellgpu"], rtol=0, atol=1e-8)
    np.testing.assert_allclose(ev.areas, d["area"], rtol=0, atol=1e-10)


@pytest.mark.parametrize("name", ["uniform", "jittered"])
def test_topology_builder_on_cellgpu_network(name):
    d = _cellgpu(name)
    vv, vc = network_from_cells(d["cell_vertices"], d["cell_vertex_num"], 200)
    _assert_same_up_to_rotation(vv, vc, d["vertex_neighbors"], d["vertex_cell_neighbors"])


# ------------------------------------------------------------------ reproducibility


def test_threads_and_serial_bitwise_identical():
    net, types = _network("uniform", 1)
    results = []
    before = numba.get_num_threads()
    try:
        for parallel, threads in [(True, 1), (True, 2), (False, 1), (None, 2)]:
            numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
            m, e = _model(net, types, gamma0=0.2, parallel=parallel)
            results.append((e, m.forces.copy(), m.areas.copy(), m.perimeters.copy()))
    finally:
        numba.set_num_threads(before)
    first = results[0]
    for other in results[1:]:
        assert other[0] == first[0]
        for a, b in zip(first[1:], other[1:], strict=True):
            np.testing.assert_array_equal(a, b)


def test_parallel_default():
    assert not VertexForces(200, 100, np.zeros(100, int), L).parallel
    n = PARALLEL_MIN_CELLS
    assert VertexForces(2 * n, n, np.zeros(n, int), np.sqrt(n)).parallel


# ------------------------------------------------------------------ topology and evaluate


def _assert_same_up_to_rotation(vv, vc, vv_ref, vc_ref):
    for v in range(vv.shape[0]):
        shift = int(np.flatnonzero(vc_ref[v] == vc[v, 0])[0])
        np.testing.assert_array_equal(np.roll(vc_ref[v], -shift), vc[v])
        np.testing.assert_array_equal(np.roll(vv_ref[v], -shift), vv[v])


@pytest.mark.parametrize(("name", "seed"), CONFIGS)
def test_topology_builder_matches_network(name, seed):
    net, _ = _network(name, seed)
    vv, vc = network_from_cells(net.cell_vertices, net.cell_counts, net.n_vertices)
    _assert_same_up_to_rotation(vv, vc, net.vertex_vertices, net.vertex_cells)


def test_evaluate_loops_and_padded_agree():
    net, types = _network("jittered", 3)
    ev = evaluate(net.vertices, _loops(net), types, L, gamma0=0.2)
    ev2 = evaluate(net.vertices, net.cell_vertices, types, L, gamma0=0.2)
    m, (e_quad, l_het) = _model(net, types, gamma0=0.2)
    assert isinstance(ev, VertexEvaluation)
    # evaluate rebuilds the links (rotated per vertex): same numbers up to summation order
    assert ev.energy == ev2.energy == ev.energy_quad + 0.2 * ev.line_length
    assert ev.energy_quad == pytest.approx(e_quad, rel=1e-13)
    assert ev.line_length == pytest.approx(l_het, rel=1e-13)
    np.testing.assert_array_equal(ev.forces, ev2.forces)
    np.testing.assert_allclose(ev.forces, m.forces, rtol=0, atol=1e-13 * np.abs(m.forces).max())
    np.testing.assert_array_equal(ev.perimeters, m.perimeters)
    with pytest.raises(AttributeError):
        ev.energy = 0.0


def test_evaluate_translation_invariance():
    net, types = _network("uniform", 7)
    ev = evaluate(net.vertices, _loops(net), types, L, gamma0=0.2)
    moved = evaluate(net.vertices + np.array([13.7, -21.2]), _loops(net), types, L, gamma0=0.2)
    assert moved.energy == pytest.approx(ev.energy, rel=1e-12)
    scale = np.abs(ev.forces).max()
    np.testing.assert_allclose(moved.forces, ev.forces, rtol=0, atol=1e-11 * scale)


def _bad_calls(net, types, loops):
    h = net.vertices
    yield "vertices", (h[:, :1], loops, types, L), {}
    yield "vertices", (np.where(np.arange(h.size).reshape(h.shape) == 3, np.nan, h),), {}
    yield "cells", (h, loops[:-1] + [loops[-1][:2]], types, L), {}
    yield "cells", (h, loops[:-1] + [np.append(loops[-1][:-1], h.shape[0])], types, L), {}
    yield "cells", (h, [lp[::-1] for lp in loops], types, L), {}
    yield "cells", (h, loops[1:], types[1:], L), {}
    yield "cells", (h, 3, types, L), {}
    yield "types", (h, loops, types[:-1], L), {}
    yield "types", (h, loops, types.astype(float), L), {}
    yield "box", (h, loops, types, -1.0), {}
    yield "a0", (h, loops, types, L), {"a0": 0.0}
    yield "ka", (h, loops, types, L), {"ka": -1.0}
    yield "p0", (h, loops, types, L), {"p0": float("nan")}
    yield "gamma0", (h, loops, types, L), {"gamma0": float("inf")}


def test_evaluate_input_errors():
    net, types = _network("jittered", 3)
    loops = _loops(net)
    for option, args, kw in _bad_calls(net, types, loops):
        if len(args) == 1:
            args = (args[0], loops, types, L)
        with pytest.raises(InputError) as info:
            evaluate(*args, **kw)
        assert info.value.option == option, (option, str(info.value))
        assert f"`{option}`" in str(info.value)


def test_vertex_forces_input_errors():
    with pytest.raises(InputError, match="n_vertices"):
        VertexForces(2, 100, np.zeros(100, int), L)
    with pytest.raises(InputError, match="n_cells"):
        VertexForces(200, True, np.zeros(100, int), L)
    with pytest.raises(InputError, match="types"):
        VertexForces(200, 100, np.zeros(99, int), L)
    with pytest.raises(InputError, match="gamma0"):
        VertexForces(200, 100, np.zeros(100, int), L, gamma0="x")

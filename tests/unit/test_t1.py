"""T1 transitions of the vertex network (interfacelab.models.t1)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from interfacelab.models.t1 import T1_LENGTH_FACTOR, apply_t1, cell_areas, check_topology
from interfacelab.models.vertex_network import VertexNetwork, vertex_network_from_points

T1 = 0.05


def _copy(net: VertexNetwork) -> VertexNetwork:
    return dataclasses.replace(
        net, **{f.name: np.copy(getattr(net, f.name)) for f in dataclasses.fields(net)[:-1]}
    )


def _min_image(d, box):
    return d - box * np.round(d / box)


def _edge_lengths(net):
    a = np.repeat(np.arange(net.n_vertices), 3)
    b = net.vertex_vertices.ravel()
    keep = a < b
    a, b = a[keep], b[keep]
    d = _min_image(net.vertices[b] - net.vertices[a], net.box)
    return a, b, np.hypot(d[:, 0], d[:, 1])


def _clean_network(seed: int, n: int) -> VertexNetwork:
    """Voronoi network of random points with every edge >= T1 (short ones T1'd away)."""
    rng = np.random.default_rng(seed)
    box = math.sqrt(n)
    net = vertex_network_from_points(rng.uniform(0.0, box, (n, 2)), box)
    for _ in range(50):
        if apply_t1(net, T1) == 0 and _edge_lengths(net)[2].min() >= T1:
            break
        check_topology(net)
    check_topology(net)
    return net


def _labels(net, a, b):
    """(A, B, P, Q) of the edge (a, b), as in the kernel's docstring."""
    ja = int(np.flatnonzero(net.vertex_vertices[a] == b)[0])
    jb = int(np.flatnonzero(net.vertex_vertices[b] == a)[0])
    vc = net.vertex_cells
    return int(vc[a, ja]), int(vc[b, jb]), int(vc[a, (ja + 1) % 3]), int(vc[a, (ja + 2) % 3])


def _shrink(net, a, b, length):
    """Move a and b toward their midpoint so the edge has ``length``."""
    box = net.box
    d = _min_image(net.vertices[b] - net.vertices[a], box)
    mid = net.vertices[a] + 0.5 * d
    u = d / np.hypot(*d)
    net.vertices[a] = (mid - 0.5 * length * u) % box
    net.vertices[b] = (mid + 0.5 * length * u) % box


def _only_short_edge(net, a, b):
    ea, eb, ell = _edge_lengths(net)
    short = ell < T1
    return short.sum() == 1 and {int(ea[short][0]), int(eb[short][0])} == {a, b}


def _pick_edges(net, want, rng):
    """Edges (a, b) whose T1 is allowed (P, Q >= 4 sides, four cells distinct) and that,
    shrunk to T1 / 5, are the only short edge."""
    ea, eb, _ = _edge_lengths(net)
    found = []
    for e in rng.permutation(ea.size):
        a, b = int(ea[e]), int(eb[e])
        cells = _labels(net, a, b)
        if len(set(cells)) < 4 or min(net.cell_counts[list(cells[2:])]) < 4:
            continue
        trial = _copy(net)
        _shrink(trial, a, b, 0.2 * T1)
        if _only_short_edge(trial, a, b):
            found.append((a, b))
            if len(found) == want:
                break
    return found


def _cells_sharing(net, c, d):
    """True when some vertex touches both cells c and d (then they share an edge)."""
    vc = net.vertex_cells
    return bool(np.any((vc == c).any(axis=1) & (vc == d).any(axis=1)))


# --- the slow, readable reference: pure Python on lists -------------------------------


def _as_lists(net):
    return {
        "pos": [tuple(map(float, p)) for p in net.vertices],
        "loops": [list(map(int, net.cell_loop(c))) for c in range(net.n_cells)],
    }


def _reference_t1(state, a, b, new_length, box):
    """T1 of the edge (a, b) from the cell loops alone; returns positions, loops, and the
    vertex_cells / vertex_vertices rows rebuilt from the loops."""
    pos = list(state["pos"])
    loops = [list(loop) for loop in state["loops"]]

    def cells_of(v):
        return {c for c, loop in enumerate(loops) if v in loop}

    def succ(c, v):
        loop = loops[c]
        return loop[(loop.index(v) + 1) % len(loop)]

    def pred(c, v):
        loop = loops[c]
        return loop[loop.index(v) - 1]

    shared = cells_of(a) & cells_of(b)
    (cell_a,) = cells_of(a) - shared
    (cell_b,) = cells_of(b) - shared
    # P is the shared cell whose counter-clockwise loop runs b -> a; Q runs a -> b.
    (cell_p,) = [c for c in shared if succ(c, b) == a]
    (cell_q,) = [c for c in shared if succ(c, a) == b]

    dx = _min_image(pos[b][0] - pos[a][0], box)
    dy = _min_image(pos[b][1] - pos[a][1], box)
    ell = math.hypot(dx, dy)
    mx, my = pos[a][0] + dx / 2, pos[a][1] + dy / 2
    ux, uy = -dy / ell, dx / ell  # the edge turned by +90 degrees
    h = new_length / 2
    pos[a] = ((mx - h * ux) % box, (my - h * uy) % box)
    pos[b] = ((mx + h * ux) % box, (my + h * uy) % box)

    loops[cell_p].remove(b)
    loops[cell_q].remove(a)
    loops[cell_a].insert(loops[cell_a].index(a) + 1, b)
    loops[cell_b].insert(loops[cell_b].index(b) + 1, a)

    vertex_cells, vertex_vertices = [], []
    for v in range(len(pos)):
        c0 = min(cells_of(v))
        # Counter-clockwise around v, the cell after c is across the edge v -> pred_c(v).
        c1 = next(d for d in cells_of(v) - {c0} if pred(c0, v) in loops[d])
        (c2,) = cells_of(v) - {c0, c1}
        row = [c0, c1, c2]
        vertex_cells.append(row)
        # vertex_vertices[v, j] is across cells j+1, j+2: the successor of v in cell j+2.
        vertex_vertices.append([succ(row[(j + 2) % 3], v) for j in range(3)])
    return {"pos": pos, "loops": loops, "vc": vertex_cells, "vv": vertex_vertices}


def _canonical_rows(vc, vv):
    """Rotate each (vertex_cells, vertex_vertices) row pair so its smallest cell is first."""
    out = []
    for cells, nbrs in zip(np.asarray(vc).tolist(), np.asarray(vv).tolist(), strict=True):
        k = cells.index(min(cells))
        out.append((cells[k:] + cells[:k], nbrs[k:] + nbrs[:k]))
    return out


def _canonical_loop(loop):
    loop = list(loop)
    k = loop.index(min(loop))
    return loop[k:] + loop[:k]


# --- tests ----------------------------------------------------------------------------


def test_fresh_network_passes_check():
    rng = np.random.default_rng(0)
    net = vertex_network_from_points(rng.uniform(0.0, 12.0, (144, 2)), 12.0)
    check_topology(net)
    assert cell_areas(net).sum() == pytest.approx(144.0, rel=1e-12)


def test_check_topology_names_broken_invariants():
    base = _clean_network(1, 100)
    net = _copy(base)
    net.vertex_vertices[0, 0], net.vertex_vertices[0, 1] = (
        net.vertex_vertices[0, 1],
        net.vertex_vertices[0, 0],
    )
    with pytest.raises(AssertionError, match="disagree|not symmetric"):
        check_topology(net)
    net = _copy(base)
    loop = net.cell_loop(3).copy()
    net.cell_vertices[3, : loop.size] = loop[::-1]
    with pytest.raises(AssertionError, match="cell 3: loop"):
        check_topology(net)
    net = _copy(base)
    net.vertices[5, 0] = base.box
    with pytest.raises(AssertionError, match=r"outside \[0, box\)"):
        check_topology(net)


@pytest.mark.parametrize(("seed", "n"), [(2, 100), (3, 250), (4, 400)])
def test_single_t1_rotates_and_reconnects(seed, n):
    net = _clean_network(seed, n)
    rng = np.random.default_rng(seed)
    edges = _pick_edges(net, 3, rng)
    assert len(edges) == 3
    for a, b in edges:
        cell_a, cell_b, cell_p, cell_q = _labels(net, a, b)
        before = net.cell_counts.copy()
        d_old = _min_image(net.vertices[b] - net.vertices[a], net.box)
        mid_old = net.vertices[a] + 0.5 * d_old
        assert _cells_sharing(net, cell_p, cell_q) and not _cells_sharing(net, cell_a, cell_b)
        _shrink(net, a, b, 0.2 * T1)
        assert apply_t1(net, T1) == 1
        check_topology(net)
        # The two former side cells no longer share an edge, the two end cells now do.
        assert set(net.vertex_cells[a]) == {cell_a, cell_b, cell_p}
        assert set(net.vertex_cells[b]) == {cell_a, cell_b, cell_q}
        assert not _cells_sharing(net, cell_p, cell_q)
        assert _cells_sharing(net, cell_a, cell_b)
        change = net.cell_counts - before
        assert change[[cell_p, cell_q, cell_a, cell_b]].tolist() == [-1, -1, 1, 1]
        assert np.count_nonzero(change) == 4
        # Rotated by 90 degrees about the same midpoint, new length 1.5 * T1.
        d_new = _min_image(net.vertices[b] - net.vertices[a], net.box)
        assert np.hypot(*d_new) == pytest.approx(T1_LENGTH_FACTOR * T1, rel=1e-9)
        assert np.dot(d_new, d_old) == pytest.approx(0.0, abs=1e-12)
        assert d_old[0] * d_new[1] - d_old[1] * d_new[0] > 0.0  # turned counter-clockwise
        mid_new = net.vertices[a] + 0.5 * d_new
        assert np.allclose(_min_image(mid_new - mid_old, net.box), 0.0, atol=1e-12)


def test_t1_refused_for_triangle_cell():
    net = _clean_network(5, 200)
    rng = np.random.default_rng(5)
    # Make a triangle: T1 an edge of a 4-sided cell that it shares (as P or Q).
    for a, b in _pick_edges(net, 200, rng):
        cell_a, cell_b, cell_p, cell_q = _labels(net, a, b)
        if net.cell_counts[cell_p] == 4 or net.cell_counts[cell_q] == 4:
            break
    else:
        pytest.fail("no 4-sided cell to make a triangle from")
    tri = cell_p if net.cell_counts[cell_p] == 4 else cell_q
    _shrink(net, a, b, 0.2 * T1)
    assert apply_t1(net, T1) == 1
    check_topology(net)
    assert net.cell_counts[tri] == 3
    # Now shrink an edge of the triangle: its T1 would leave 2 sides, so it is refused.
    loop = net.cell_loop(tri)
    for m in range(3):
        u, w = int(loop[m]), int(loop[(m + 1) % 3])
        trial = _copy(net)
        _shrink(trial, u, w, 0.2 * T1)
        if _only_short_edge(trial, u, w):
            break
    else:
        pytest.fail("no edge of the triangle can be shrunk alone")
    before = _copy(trial)
    assert apply_t1(trial, T1) == 0
    check_topology(trial)
    for f in ("vertices", "vertex_vertices", "vertex_cells", "cell_vertices", "cell_counts"):
        assert np.array_equal(getattr(trial, f), getattr(before, f)), f


def test_cell_vertices_widened_when_full():
    net = _clean_network(6, 200)
    rng = np.random.default_rng(6)
    width = int(net.cell_counts.max())
    net.cell_vertices = np.ascontiguousarray(net.cell_vertices[:, :width])
    for a, b in _pick_edges(net, 500, rng):
        cell_a, cell_b, _, _ = _labels(net, a, b)
        if max(net.cell_counts[cell_a], net.cell_counts[cell_b]) == width:
            break
    else:
        pytest.fail("no edge next to a largest cell")
    _shrink(net, a, b, 0.2 * T1)
    assert apply_t1(net, T1) == 1
    check_topology(net)
    assert net.cell_vertices.shape[1] > width
    assert net.cell_counts.max() == width + 1


@pytest.mark.parametrize(("seed", "n"), [(7, 100), (8, 300)])
def test_kernel_matches_reference(seed, n):
    net = _clean_network(seed, n)
    rng = np.random.default_rng(seed)
    edges = _pick_edges(net, 2, rng)
    assert len(edges) == 2
    for a, b in edges:
        _shrink(net, a, b, 0.2 * T1)
        ref = _reference_t1(_as_lists(net), a, b, T1_LENGTH_FACTOR * T1, net.box)
        assert apply_t1(net, T1) == 1
        assert np.allclose(net.vertices, np.array(ref["pos"]), rtol=0.0, atol=1e-12)
        assert [_canonical_loop(net.cell_loop(c)) for c in range(net.n_cells)] == [
            _canonical_loop(loop) for loop in ref["loops"]
        ]
        assert _canonical_rows(net.vertex_cells, net.vertex_vertices) == _canonical_rows(
            ref["vc"], ref["vv"]
        )


def _jiggle(net, rng, sigma):
    """Gaussian kicks; a vertex of a cell that the kick would turn inside out stays put."""
    old = net.vertices
    new = (old + rng.normal(0.0, sigma, old.shape)) % net.box
    for _ in range(20):
        bad = np.flatnonzero(cell_areas(dataclasses.replace(net, vertices=new)) <= 0.0)
        if bad.size == 0:
            break
        vs = net.cell_vertices[bad]
        vs = vs[vs >= 0]
        new[vs] = old[vs]
    new[new >= net.box] -= net.box
    net.vertices[:] = new


def test_jiggling_keeps_invariants():
    rng = np.random.default_rng(9)
    n = 100
    box = math.sqrt(n)
    net = vertex_network_from_points(rng.uniform(0.0, box, (n, 2)), box)
    n_t1 = 0
    for _ in range(2000):
        _jiggle(net, rng, 0.02)
        n_t1 += apply_t1(net, 0.1)
        check_topology(net, rtol=1e-9)
        assert abs(cell_areas(net).sum() - box * box) <= 1e-9
    assert n_t1 > 100

"""The initial vertex network: the Voronoi tessellation of seed points."""

from __future__ import annotations

import numpy as np
import pytest

from interfacelab.models.vertex_network import vertex_network_from_points


def shoelace(net, c):
    v = net.vertices[net.cell_loop(c)]
    d = v - v[0]
    d -= net.box * np.round(d / net.box)
    x, y = d[:, 0], d[:, 1]
    return 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)


def test_random_points_give_a_valid_three_fold_network(rng):
    pos = rng.uniform(0, 12, (144, 2))
    net = vertex_network_from_points(pos, 12.0)
    assert net.n_vertices == 2 * net.n_cells
    assert net.cell_counts.sum() == 3 * net.n_vertices  # every vertex in 3 cells
    areas = np.array([shoelace(net, c) for c in range(net.n_cells)])
    assert np.all(areas > 0)  # counter-clockwise loops
    assert areas.sum() == pytest.approx(144.0, rel=1e-12)
    # Links are symmetric, and linked vertices share exactly two cells.
    for v in range(net.n_vertices):
        for j in range(3):
            u = net.vertex_vertices[v, j]
            assert v in net.vertex_vertices[u]
            shared = set(net.vertex_cells[v]) & set(net.vertex_cells[u])
            assert shared == {net.vertex_cells[v, (j + 1) % 3], net.vertex_cells[v, (j + 2) % 3]}
    # Consecutive vertices of a loop are linked.
    for c in range(net.n_cells):
        loop = net.cell_loop(c)
        for a, b in zip(loop, np.roll(loop, -1), strict=True):
            assert b in net.vertex_vertices[a]


def test_matches_cellgpu_vertex_reference(shared_dir):
    d = np.load(shared_dir / "reference/cellgpu/vertex_strips_N100_L10_uniform.npz")
    net = vertex_network_from_points(d["cell_seed_positions"], float(d["box_L"]))
    areas = np.array([shoelace(net, c) for c in range(net.n_cells)])
    np.testing.assert_allclose(areas, d["area"], atol=1e-12)

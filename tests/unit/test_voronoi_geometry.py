"""Voronoi model geometry and API: exact answers, the scipy reference, reproducibility, errors."""

import math

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from interfacelab.errors import InputError, InterfacelabError
from interfacelab.models.triangulation import build_periodic_delaunay, neighbours_from_triangles
from interfacelab.models.voronoi import (
    PARALLEL_MIN_CELLS,
    TENSION_CONVENTIONS,
    VoronoiEvaluation,
    VoronoiForces,
    evaluate,
)
from tests import naive_voronoi as nv

L = 10.0


def _config(name, seed=0):
    """(positions, types) of N = 100 cells in a box of side 10, strip-typed."""
    if name == "uniform":
        pos = np.random.default_rng(seed).uniform(0, L, (100, 2))
    elif name == "jittered":
        pos = nv.jittered_lattice(10, 0.35, seed)
    elif name == "near-four-fold":
        pos = nv.jittered_lattice(10, 1e-3, seed)
    else:
        raise ValueError(name)
    return pos, nv.strip_types(pos, L)


CONFIGS = ["uniform", "jittered", "near-four-fold"]


def _model(pos, types, box=L, **kw):
    tri, nbr = build_periodic_delaunay(pos, box)
    m = VoronoiForces(len(pos), types, box, **kw)
    e_quad, l_het = m.compute(pos, tri, nbr)
    return m, tri, nbr, e_quad, l_het


@pytest.mark.parametrize("gamma0", [0.0, 0.3])
def test_square_lattice_exact(gamma0):
    # Every Voronoi vertex is four-fold: each cell has two zero-length edges.  (scipy's
    # Delaunay of the exact lattice is ambiguous, so the triangulation is built by hand.)
    side = 8
    pos = nv.jittered_lattice(side, 0.0, 0)
    types = nv.strip_types(pos, side)
    tri = nv.square_lattice_triangulation(side)
    m = VoronoiForces(side * side, types, float(side), gamma0=gamma0)
    e_quad, l_het = m.compute(pos, tri, neighbours_from_triangles(tri))
    assert m.n_degenerate == 0
    np.testing.assert_allclose(m.areas, 1.0, atol=1e-13)
    np.testing.assert_allclose(m.perimeters, 4.0, atol=1e-13)
    assert e_quad == pytest.approx(0.0, abs=1e-24)
    assert l_het == pytest.approx(2.0 * side, abs=1e-12)  # two straight interfaces
    assert np.isfinite(m.forces).all()
    _, _, lengths = m.voronoi_edges()
    assert np.sum(np.abs(lengths) < 1e-12) == side * side  # the diagonals
    if gamma0 == 0.0:
        np.testing.assert_allclose(m.forces, 0.0, atol=1e-13)
    else:
        # the interface cells feel tension normal to the interface, by symmetry
        np.testing.assert_allclose(m.forces.sum(axis=0), 0.0, atol=1e-12)


def test_evaluate_square_lattice():
    g = np.arange(6) + 0.5
    pos = (
        np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
        + 1e-7 * np.arange(72).reshape(36, 2) / 72
    )
    ev = evaluate(pos, np.zeros(36, dtype=int), 6.0)
    assert isinstance(ev, VoronoiEvaluation)
    np.testing.assert_allclose(ev.areas, 1.0, atol=1e-6)
    np.testing.assert_allclose(ev.perimeters, 4.0, atol=1e-6)
    assert ev.energy == ev.energy_quad == ev.energy_double
    assert ev.line_length == 0.0


@pytest.mark.parametrize("name", CONFIGS)
@pytest.mark.parametrize("convention", TENSION_CONVENTIONS)
def test_sum_rules(name, convention):
    pos, types = _config(name, seed=5)
    ev = evaluate(pos, types, L, gamma0=0.2, tension_convention=convention)
    assert ev.tension_convention == convention
    assert ev.forces.shape == (100, 2) and ev.areas.shape == (100,)
    assert ev.perimeters.shape == (100,)
    assert abs(ev.areas.sum() - L * L) < 1e-10
    assert np.all(ev.areas > 0)
    scale = np.abs(ev.forces).max()
    assert np.abs(ev.forces.sum(axis=0)).max() < 1e-12 * 100 * scale
    e_quad = np.sum((ev.areas - 1.0) ** 2 + (ev.perimeters - 4.0) ** 2)
    assert ev.energy_quad == pytest.approx(e_quad, rel=1e-13)
    assert ev.energy == pytest.approx(ev.energy_quad + 0.2 * ev.line_length, rel=1e-14)
    assert ev.energy_double == pytest.approx(ev.energy_quad + 0.4 * ev.line_length, rel=1e-14)


@pytest.mark.parametrize("name", CONFIGS)
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_shapes_match_scipy_voronoi(name, seed):
    pos, types = _config(name, seed)
    areas, perims, l_het = nv.voronoi_shapes(pos, types, L)
    ev = evaluate(pos, types, L, gamma0=0.2)
    np.testing.assert_allclose(ev.areas, areas, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ev.perimeters, perims, rtol=0, atol=1e-12)
    assert ev.line_length == pytest.approx(l_het, abs=1e-12)
    e, e_quad, _ = nv.voronoi_energy(pos, types, L, gamma0=0.2)
    assert ev.energy_quad == pytest.approx(e_quad, abs=1e-11)
    assert ev.energy == pytest.approx(e, abs=1e-11)


@pytest.mark.parametrize("name", CONFIGS)
@pytest.mark.parametrize(
    ("gamma0", "convention"), [(0.0, "single"), (0.2, "single"), (0.2, "cellgpu")]
)
def test_forces_match_ring_reference(name, gamma0, convention):
    pos, types = _config(name, seed=7)
    params = {"ka": 1.3, "a0": 0.9, "p0": 3.7}
    m, tri, _, _, _ = _model(pos, types, gamma0=gamma0, tension_convention=convention, **params)
    gamma_force = gamma0 * (2.0 if convention == "cellgpu" else 1.0)
    assert m.gamma_force == gamma_force
    f, areas, perims = nv.ring_forces(pos, types, L, tri, gamma_force=gamma_force, **params)
    np.testing.assert_allclose(m.areas, areas, atol=1e-12)
    np.testing.assert_allclose(m.perimeters, perims, atol=1e-12)
    tol = 1e-12 if name != "near-four-fold" else 1e-9  # the reference's unit vectors there
    assert np.abs(m.forces - f).max() <= tol * np.abs(f).max()


@pytest.mark.parametrize("n_side", [10, 40])
def test_threads_and_serial_bitwise_identical(n_side):
    box = float(n_side)
    pos = nv.jittered_lattice(n_side, 0.3, 11)
    types = nv.strip_types(pos, box)
    tri, nbr = build_periodic_delaunay(pos, box)
    results = []
    before = numba.get_num_threads()
    try:
        for parallel, threads in [(True, 1), (True, 2), (False, 1), (None, 2)]:
            numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
            m = VoronoiForces(len(pos), types, box, gamma0=0.2, parallel=parallel)
            e = m.compute(pos, tri, nbr)
            results.append((e, m.forces.copy(), m.areas.copy(), m.perimeters.copy()))
    finally:
        numba.set_num_threads(before)
    first = results[0]
    for other in results[1:]:
        assert other[0] == first[0]
        for a, b in zip(first[1:], other[1:], strict=True):
            np.testing.assert_array_equal(a, b)


def test_parallel_default():
    assert not VoronoiForces(100, np.zeros(100, int), L).parallel
    n = PARALLEL_MIN_CELLS
    assert VoronoiForces(n, np.zeros(n, int), math.sqrt(n)).parallel
    assert VoronoiForces(100, np.zeros(100, int), L, parallel=True).parallel


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    shift=st.tuples(st.floats(-30, 30), st.floats(-30, 30)),
    jitter=st.sampled_from([0.0, 1e-6, 0.2, 0.5]),
)
def test_translation_invariance(seed, shift, jitter):
    pos = nv.jittered_lattice(10, jitter, seed) if jitter else _config("uniform", seed)[0]
    types = nv.strip_types(pos, L)
    ev = evaluate(pos, types, L, gamma0=0.2)
    moved = evaluate(pos + np.array(shift), types, L, gamma0=0.2)
    assert moved.energy == pytest.approx(ev.energy, rel=1e-10, abs=1e-10)
    assert moved.line_length == pytest.approx(ev.line_length, rel=1e-10, abs=1e-10)
    np.testing.assert_allclose(moved.areas, ev.areas, atol=1e-10)
    np.testing.assert_allclose(moved.perimeters, ev.perimeters, atol=1e-10)
    scale = max(1.0, np.abs(ev.forces).max())
    if jitter != 1e-6:  # (near-four-fold: the triangulation may pick the other diagonal)
        np.testing.assert_allclose(moved.forces, ev.forces, atol=1e-8 * scale)


def test_positions_are_wrapped():
    pos, types = _config("jittered", 3)
    ev = evaluate(pos, types, L, gamma0=0.1)
    shifted = pos + L * np.random.default_rng(0).integers(-3, 4, pos.shape)
    ev2 = evaluate(shifted, types, L, gamma0=0.1)
    np.testing.assert_allclose(ev2.areas, ev.areas, atol=1e-12)
    np.testing.assert_allclose(ev2.forces, ev.forces, atol=1e-10)


def test_nearly_square_lattice_finite_and_exact():
    # four-fold vertices broken at 1e-9: Voronoi edges of length ~1e-9, no clamping needed
    pos = nv.jittered_lattice(10, 1e-9, 4)
    ev = evaluate(pos, np.zeros(100, int), L)
    assert np.isfinite(ev.forces).all()
    np.testing.assert_allclose(ev.areas, 1.0, atol=1e-8)
    np.testing.assert_allclose(ev.perimeters, 4.0, atol=1e-8)
    assert np.abs(ev.forces).max() < 1e-6


def test_workspace_vertices_and_edges():
    pos, types = _config("uniform", 9)
    m, tri, nbr, e_quad, l_het = _model(pos, types, gamma0=0.2)
    h = m.voronoi_vertices()
    assert h.shape == (200, 2) and np.all((h >= 0) & (h < L))
    # each vertex is equidistant from its three cells (minimum image)
    d = nv._mi(h[:, None, :] - pos[tri], L)
    r = np.hypot(d[..., 0], d[..., 1])
    np.testing.assert_allclose(r, r[:, :1].repeat(3, axis=1), rtol=1e-10)
    cells, tris, lengths = m.voronoi_edges()
    assert cells.shape == (300, 2) and tris.shape == (300, 2) and lengths.shape == (300,)
    assert np.all(tris[:, 0] < tris[:, 1])
    assert np.all(lengths >= -1e-12)  # a Delaunay triangulation
    ends = nv._mi(h[tris[:, 0]] - h[tris[:, 1]], L)
    np.testing.assert_allclose(lengths, np.hypot(*ends.T), atol=1e-10)
    assert lengths.sum() == pytest.approx(0.5 * m.perimeters.sum(), rel=1e-13)
    pairs = {tuple(sorted(p)) for p in cells.tolist()}
    assert len(pairs) == 300
    het_cells, _, het_lengths = m.heterotypic_edges()
    assert np.all(types[het_cells[:, 0]] != types[het_cells[:, 1]])
    assert het_lengths.sum() == pytest.approx(l_het, rel=1e-13)
    # the energy-only path agrees with compute
    forces = m.forces.copy()
    assert m.energy(pos, tri) == (e_quad, l_het)
    np.testing.assert_array_equal(m.forces, forces)
    with pytest.raises(InterfacelabError, match="compute"):
        m.voronoi_vertices()


def test_compute_reuses_arrays():
    pos, types = _config("jittered", 1)
    m, tri, nbr, _, _ = _model(pos, types)
    ids = (id(m.forces), id(m.areas), id(m.perimeters))
    f = m.forces.copy()
    m.compute(pos, tri, nbr)
    assert (id(m.forces), id(m.areas), id(m.perimeters)) == ids
    np.testing.assert_array_equal(m.forces, f)


def test_degenerate_triangle_counted():
    pos, types = _config("jittered", 2)
    tri, nbr = build_periodic_delaunay(pos, L)
    m = VoronoiForces(100, types, L)
    m.compute(pos, tri, nbr)
    assert m.n_degenerate == 0
    bad = pos.copy()
    i0, i1, i2 = tri[0]
    bad[i2] = 0.5 * (bad[i0] + bad[i1])  # corner 2 on the opposite edge: collinear
    m.compute(bad, tri, nbr)
    assert m.n_degenerate >= 1


def test_too_few_cells_rejected():
    pos, types = _config("jittered", 0)
    with pytest.raises(InputError, match="too small"):
        evaluate(pos[:8], types[:8], L)


def test_duplicate_points_rejected():
    pos, types = _config("jittered", 2)
    pos[1] = pos[0]
    with pytest.raises(InputError):
        evaluate(pos, types, L)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"positions": "abc"}, "`positions`"),
        ({"positions": np.zeros(10)}, "`positions` must be a 2-D"),
        ({"positions": np.zeros((100, 3))}, r"`positions` must have shape \(N, 2\)"),
        ({"positions": np.full((100, 2), np.nan)}, "`positions` must be finite"),
        ({"types": np.zeros((100, 1), int)}, "`types` must be a 1-D"),
        ({"types": np.zeros(99, int)}, r"`types` must have shape \(100,\)"),
        ({"types": np.zeros(100)}, "`types` must be integers"),
        ({"box": -1.0}, "`box`"),
        ({"box": "x"}, "`box` must be a number"),
        ({"ka": -1.0}, "`ka`"),
        ({"a0": 0.0}, "`a0`"),
        ({"p0": float("nan")}, "`p0`"),
        ({"gamma0": float("inf")}, "`gamma0` must be finite"),
        ({"tension_convention": "double"}, "`tension_convention` must be one of single, cellgpu"),
    ],
)
def test_evaluate_errors(kwargs, match):
    pos, types = _config("jittered", 0)
    args = {"positions": pos, "types": types, "box": L} | kwargs
    positions, types, box = args.pop("positions"), args.pop("types"), args.pop("box")
    with pytest.raises(InputError, match=match):
        evaluate(positions, types, box, **args)


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        ((2, np.zeros(2, int), L), {}, "`n_cells`"),
        ((100.0, np.zeros(100, int), L), {}, "`n_cells`"),
        ((100, np.zeros(50, int), L), {}, "`types`"),
        ((100, np.zeros(100, int), 0.0), {}, "`box`"),
        ((100, np.zeros(100, int), L), {"tension_convention": "x"}, "`tension_convention`"),
    ],
)
def test_workspace_errors(args, kwargs, match):
    with pytest.raises(InputError, match=match):
        VoronoiForces(*args, **kwargs)

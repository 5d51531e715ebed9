"""Kept-Delaunay triangulation on the torus: kernels against slow references, invariants.

The references below are deliberately plain: the in-circle predicate as the exact sign of
the 4 x 4 lifted determinant in rational arithmetic, a flip that rewrites two triangles
and recomputes every neighbour link from scratch, and an empty-circumcircle check of
every triangle against every point.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from numba import njit

from interfacelab.errors import InputError
from interfacelab.models import _delaunay_kernels as _k
from interfacelab.models.delaunay import DelaunayState
from interfacelab.models.triangulation import (
    build_periodic_delaunay,
    neighbour_sets,
    neighbours_from_triangles,
)

# build_periodic_delaunay's default band of periodic images (3 spacings) is too narrow
# for the largest empty circles of Poisson-like points (about 1 build in 200 at N = 400
# fails); the reference builds use a wider band.


# ----------------------------------------------------------------------------- references


def min_image(d: np.ndarray, box: float) -> np.ndarray:
    return d - box * np.round(d / box)


def incircle_exact(a, b, c, d) -> Fraction:
    """det [[x, y, x^2 + y^2, 1]] of points a, b, c, d, exactly; > 0 iff d is inside the
    circle through the counter-clockwise a, b, c."""
    rows = [[Fraction(x), Fraction(y), Fraction(x) ** 2 + Fraction(y) ** 2, Fraction(1)]
            for x, y in (a, b, c, d)]  # fmt: skip

    def det(m):
        if len(m) == 1:
            return m[0][0]
        return sum(
            (-1) ** col * m[0][col] * det([row[:col] + row[col + 1 :] for row in m[1:]])
            for col in range(len(m))
        )

    return det(rows)


def ref_incircle(positions, box, i, j, k, m) -> Fraction:
    """Exact in-circle determinant on the minimum-image displacements from point i."""
    d = [min_image(positions[v] - positions[i], box) for v in (j, k, m)]
    return incircle_exact((0.0, 0.0), d[0], d[1], d[2])


def ref_flip(triangles: np.ndarray, t: int, j: int, u: int) -> np.ndarray:
    """Flip the edge of t opposite its corner j (shared with u): t = (p, q, s), u = (p, s, r)."""
    tri = triangles.copy()
    p, q, r = (int(triangles[t, (j + i) % 3]) for i in range(3))
    (s,) = set(triangles[u].tolist()) - {q, r}
    tri[t] = (p, q, s)
    tri[u] = (p, s, r)
    return tri


def orientations(positions, box, triangles) -> np.ndarray:
    p = positions[triangles]
    a = min_image(p[:, 1] - p[:, 0], box)
    b = min_image(p[:, 2] - p[:, 0], box)
    return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]


def ref_empty_circumcircles(positions, box, triangles, rel_tol=1e-8) -> int:
    """Number of (triangle, point) pairs with the point strictly inside the circumcircle."""
    p0 = positions[triangles[:, 0]]
    a = min_image(positions[triangles[:, 1]] - p0, box)
    b = min_image(positions[triangles[:, 2]] - p0, box)
    dd = 2.0 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    la = (a**2).sum(1)
    lb = (b**2).sum(1)
    centre = np.stack(
        [(b[:, 1] * la - a[:, 1] * lb) / dd, (a[:, 0] * lb - b[:, 0] * la) / dd], axis=1
    )
    r2 = (centre**2).sum(1)
    centre = centre + p0
    d = min_image(positions[None, :, :] - centre[:, None, :], box)
    inside = (d**2).sum(2) < r2[:, None] * (1.0 - rel_tol)
    inside[np.arange(len(triangles))[:, None], triangles] = False
    return int(inside.sum())


def reference_build(positions, box):
    """A fresh build (its image band starts at 5 spacings and widens on failure)."""
    return build_periodic_delaunay(positions, box)


def assert_valid_triangulation(positions, box, triangles, tri_nbr):
    """CCW, T = 2N, symmetric links that share the right edge, V - E + F = 0."""
    n = positions.shape[0]
    t = triangles.shape[0]
    assert triangles.shape == (2 * n, 3) and tri_nbr.shape == (2 * n, 3)
    assert triangles.dtype == np.int64 and tri_nbr.dtype == np.int64
    assert np.all(orientations(positions, box, triangles) > 0)
    for tt in range(t):
        for j in range(3):
            u = tri_nbr[tt, j]
            q, r = triangles[tt, (j + 1) % 3], triangles[tt, (j + 2) % 3]
            back = [
                k
                for k in range(3)
                if tri_nbr[u, k] == tt
                and triangles[u, (k + 1) % 3] == r
                and triangles[u, (k + 2) % 3] == q
            ]
            assert len(back) == 1, (tt, j, u)
    np.testing.assert_array_equal(tri_nbr, neighbours_from_triangles(triangles))
    edges = {
        tuple(sorted(e))
        for tri in triangles.tolist()
        for e in zip(tri, tri[1:] + tri[:1], strict=True)
    }
    assert n - len(edges) + t == 0
    assert np.all(np.bincount(triangles.ravel(), minlength=n) >= 3)


def assert_same_as_fresh_build(positions, box, triangles):
    ref, _ = reference_build(positions, box)
    n = positions.shape[0]
    assert neighbour_sets(triangles, n) == neighbour_sets(ref, n)


def square_lattice(n: int, spacing: float = 1.0) -> np.ndarray:
    g = np.arange(n) * spacing
    x, y = np.meshgrid(g, g, indexing="ij")
    return np.column_stack([x.ravel(), y.ravel()])


def lattice_triangulation(n: int, rng) -> np.ndarray:
    """Triangles of the n x n periodic square lattice, each square cut by a random diagonal."""
    tri = []
    for i in range(n):
        for j in range(n):
            a = i * n + j
            b = ((i + 1) % n) * n + j
            c = ((i + 1) % n) * n + (j + 1) % n
            d = i * n + (j + 1) % n
            if rng.random() < 0.5:
                tri += [(a, b, c), (a, c, d)]
            else:
                tri += [(a, b, d), (b, c, d)]
    return np.array(tri, dtype=np.int64)


def sheared_lattice(rng, n=20, amplitude=1.2) -> np.ndarray:
    """A square lattice, slightly jittered (no ties), sheared by a smooth periodic field."""
    pos = square_lattice(n) + 0.5 + 0.05 * rng.uniform(-1, 1, (n * n, 2))
    pos[:, 0] += amplitude * np.sin(2 * np.pi * pos[:, 1] / n)
    return pos


def poisson_state(n=400, box=20.0, seed=0):
    rng = np.random.default_rng(seed)
    pos = rng.random((n, 2)) * box
    tri, nbr = reference_build(pos, box)
    return rng, pos, DelaunayState(pos, box, tri, nbr)


def brownian_run(state, pos, box, rng, steps, sigma, check_every):
    n = pos.shape[0]
    for step in range(1, steps + 1):
        pos += sigma * rng.standard_normal(pos.shape)
        pos %= box
        state.repair(pos)
        if step % check_every == 0:
            assert state.is_delaunay(pos)
            assert_valid_triangulation(pos, box, state.triangles, state.tri_nbr)
            assert_same_as_fresh_build(pos, box, state.triangles)
    return state.n_flips / steps / n * 1000.0


# ----------------------------------------------------------------------------- predicates


def test_incircle_sign_convention():
    pos = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.5, 0.5], [1.0, 1.0], [2.0, 2.0]])
    inside, tol = _k._incircle(pos, 100.0, 0, 1, 2, 3)
    assert inside == pytest.approx(0.5) and tol > 0
    cocircular, tol = _k._incircle(pos, 100.0, 0, 1, 2, 4)
    assert abs(cocircular) <= tol
    outside, _ = _k._incircle(pos, 100.0, 0, 1, 2, 5)
    assert outside < 0


def test_incircle_matches_exact_reference():
    rng = np.random.default_rng(7)
    box = 10.0
    for _ in range(300):
        base = rng.random(2) * box
        a, b = rng.normal(size=(2, 2))
        if a[0] * b[1] - a[1] * b[0] < 0:
            a, b = b, a
        c = rng.normal(size=2) * 1.5
        pos = np.array([base, base + a, base + b, base + c]) % box  # some wrap the box
        got, tol = _k._incircle(pos, box, 0, 1, 2, 3)
        exact = ref_incircle(pos, box, 0, 1, 2, 3)
        la, lb, lc = ((min_image(pos[i] - pos[0], box) ** 2).sum() for i in (1, 2, 3))
        assert abs(got - float(exact)) <= 1e-13 * (la * lb + lb * lc + lc * la)
        if abs(float(exact)) > tol:
            assert np.sign(got) == np.sign(float(exact))
        assert tol == pytest.approx(_k.INCIRCLE_TOL * (la * lb + lb * lc + lc * la))


def test_flip_matches_reference():
    rng = np.random.default_rng(3)
    box = 10.0
    pos = rng.random((100, 2)) * box
    tri, nbr = reference_build(pos, box)
    n_done = 0
    for t in rng.permutation(tri.shape[0])[:40]:
        j = int(rng.integers(3))
        u = int(nbr[t, j])
        k = _k._opposite(tri, nbr, t, j, u)
        assert k >= 0 and tri[u, k] not in tri[t]
        p, q, r, s = tri[t, j], tri[t, (j + 1) % 3], tri[t, (j + 2) % 3], tri[u, k]
        new = ref_flip(tri, t, j, u)
        if np.any(orientations(pos, box, new[[t, u]]) <= 0):
            continue  # non-convex quad: not flippable
        tri_k, nbr_k = tri.copy(), nbr.copy()
        assert _k._flip(tri_k, nbr_k, t, j, u, k) == _k.STATUS_OK
        np.testing.assert_array_equal(tri_k, new)
        np.testing.assert_array_equal(nbr_k, neighbours_from_triangles(new))
        assert {p, q, r, s} == set(tri_k[t]) | set(tri_k[u])
        assert_valid_triangulation(pos, box, tri_k, nbr_k)
        tri, nbr = tri_k, nbr_k
        n_done += 1
    assert n_done > 10


# ----------------------------------------------------------------------------- construction


def test_initial_build_is_valid_delaunay():
    rng = np.random.default_rng(1)
    pos = rng.random((200, 2)) * 14.0
    state = DelaunayState(pos, 14.0)
    assert_valid_triangulation(pos, 14.0, state.triangles, state.tri_nbr)
    assert state.is_delaunay(pos)
    assert ref_empty_circumcircles(pos, 14.0, state.triangles) == 0
    assert (state.n_flips, state.n_rebuilds, state.last_status) == (0, 0, 0)
    assert state.check(pos) == {"inverted": 0, "failing": 0, "broken": 0}


def test_triangles_without_neighbours_are_completed():
    rng = np.random.default_rng(2)
    pos = rng.random((150, 2)) * 12.0
    tri, nbr = reference_build(pos, 12.0)
    state = DelaunayState(pos, 12.0, tri.astype(np.int32))
    np.testing.assert_array_equal(state.tri_nbr, nbr)
    assert state.triangles is not tri  # owned copy


def test_repair_starts_from_a_non_delaunay_triangulation():
    """Lawson from far away: the triangulation of a lattice, on points sheared smoothly."""
    box = 20.0
    rng = np.random.default_rng(4)
    tri = lattice_triangulation(20, rng)
    shear = sheared_lattice(rng) % box
    assert np.all(orientations(shear, box, tri) > 0)  # still a valid triangulation
    state = DelaunayState(shear, box, tri, max_halvings=0)
    assert not state.is_delaunay(shear)
    flips = state.repair(shear)
    assert flips > 50 and state.n_rebuilds == 0
    assert_valid_triangulation(shear, box, state.triangles, state.tri_nbr)
    assert_same_as_fresh_build(shear, box, state.triangles)
    assert state.repair(shear) == 0


# ----------------------------------------------------------------------------- dynamics


def test_brownian_moves_keep_delaunay():
    """2000 steps of sigma = sqrt(2 kT dt) = 0.01 at unit density (N = 400, L = 20)."""
    rng, pos, state = poisson_state(seed=11)
    rate = brownian_run(state, pos, 20.0, rng, steps=2000, sigma=0.01, check_every=500)
    assert state.n_rebuilds == 0
    assert 1.0 < rate < 200.0  # flips per step per 1000 cells (free points: ~40)
    assert state.n_replays > 0  # jumps across an edge happen and are fixed by replay


def test_large_moves_end_delaunay():
    rng, pos, state = poisson_state(seed=5)
    for _ in range(25):
        pos += 0.3 * rng.standard_normal(pos.shape)
        pos %= 20.0
        state.repair(pos)
        assert state.is_delaunay(pos)
        assert_valid_triangulation(pos, 20.0, state.triangles, state.tri_nbr)
        assert_same_as_fresh_build(pos, 20.0, state.triangles)
    # Points jump across edges every step, and the replays always recover.
    assert state.n_rebuilds == 0 and state.n_replays == 25 and state.n_flips > 0
    assert not state._in_stack.any() and not state._scratch[5].any()  # flags cleared


def test_large_moves_without_replay_rebuild():
    rng, pos, state = poisson_state(seed=6)
    state.max_halvings = 0
    triangles, tri_nbr = state.triangles, state.tri_nbr
    for _ in range(5):
        pos += 0.3 * rng.standard_normal(pos.shape)
        pos %= 20.0
        state.repair(pos)
        assert state.last_status == _k.STATUS_INVERTED
        assert_same_as_fresh_build(pos, 20.0, state.triangles)
    assert state.n_rebuilds == 5 and state.n_replays == 0
    assert state.triangles is triangles and state.tri_nbr is tri_nbr  # updated in place


def test_jump_across_an_edge_is_fixed_by_replay():
    rng, pos, state = poisson_state(seed=8)
    # Move corner 0 of a triangle just past the opposite edge.
    t = 0
    p, q, r = state.triangles[t]
    dq = min_image(pos[q] - pos[p], 20.0)
    dr = min_image(pos[r] - pos[p], 20.0)
    new = pos.copy()
    new[p] = (pos[p] + 0.5 * (dq + dr) * 1.05) % 20.0
    assert orientations(new, 20.0, state.triangles[[t]])[0] < 0
    state.repair(new)
    assert state.n_rebuilds == 0 and state.n_replays == 1 and state.n_flips > 0
    assert state.is_delaunay(new)
    assert_same_as_fresh_build(new, 20.0, state.triangles)


# ----------------------------------------------------------------------------- degenerate input


def test_exact_square_lattice():
    box = 20.0
    lat = square_lattice(20)
    state = DelaunayState(lat, box)  # scipy alone cannot: ties are broken by a tiny jitter
    assert_valid_triangulation(lat, box, state.triangles, state.tri_nbr)
    for _ in range(3):
        assert state.repair(lat) == 0
    assert state.is_delaunay(lat) and state.n_rebuilds == 0
    assert ref_empty_circumcircles(lat, box, state.triangles) == 0
    # Any choice of diagonals is Delaunay on the exact lattice: nothing to flip.
    tri = lattice_triangulation(20, np.random.default_rng(0))
    other = DelaunayState(lat, box, tri)
    assert other.repair(lat) == 0 and other.is_delaunay(lat)
    assert_valid_triangulation(lat, box, other.triangles, other.tri_nbr)


@pytest.mark.parametrize("jitter", [1e-9, 1e-6])
def test_jittered_square_lattice_terminates(jitter):
    box = 20.0
    lat = square_lattice(20)
    rng = np.random.default_rng(9)
    state = DelaunayState(lat, box, lattice_triangulation(20, rng))
    for _ in range(50):
        pos = (lat + jitter * rng.standard_normal(lat.shape)) % box
        flips = state.repair(pos)
        assert state.last_status == _k.STATUS_OK and flips <= 400
        assert state.is_delaunay(pos)
        assert ref_empty_circumcircles(pos, box, state.triangles) == 0
    assert_valid_triangulation(pos, box, state.triangles, state.tri_nbr)
    assert state.n_rebuilds == 0
    if jitter == 1e-6:  # ties resolved: the unique Delaunay triangulation
        assert_same_as_fresh_build(pos, box, state.triangles)


def test_brownian_moves_on_a_square_lattice():
    """Points tethered to an exact square lattice: four-fold vertices flip and flip back."""
    box = 20.0
    lat = square_lattice(20)
    rng = np.random.default_rng(10)
    state = DelaunayState(lat, box)
    pos = lat.copy()
    for step in range(1, 501):
        disp = min_image(pos - lat, box)
        pos += -0.2 * disp + 0.01 * rng.standard_normal(pos.shape)
        pos %= box
        state.repair(pos)
        if step % 100 == 0:
            assert state.is_delaunay(pos)
            assert_same_as_fresh_build(pos, box, state.triangles)
    assert state.n_rebuilds == 0 and state.n_flips > 1000


# ----------------------------------------------------------------------------- kernels


def test_kernel_status_inverted_changes_nothing():
    rng, pos, state = poisson_state(seed=12)
    new = pos.copy()
    p, q, r = state.triangles[5]
    mid = 0.5 * (min_image(pos[q] - pos[p], 20.0) + min_image(pos[r] - pos[p], 20.0))
    new[p] = (pos[p] + 1.2 * mid) % 20.0
    tri, nbr = state.triangles.copy(), state.tri_nbr.copy()
    stack, in_stack = _k._scratch(400, tri.shape[0])[:2]
    flips, status = _k._repair(new, 20.0, tri, nbr, stack, in_stack)  # default max_flips
    assert (flips, status) == (0, _k.STATUS_INVERTED)
    np.testing.assert_array_equal(tri, state.triangles)
    np.testing.assert_array_equal(nbr, state.tri_nbr)
    assert not in_stack.any()


def test_kernel_flip_cap():
    box = 20.0
    shear = sheared_lattice(np.random.default_rng(4))
    tri = lattice_triangulation(20, np.random.default_rng(4))
    nbr = neighbours_from_triangles(tri)
    stack, in_stack = _k._scratch(400, tri.shape[0])[:2]
    flips, status = _k._repair(shear % box, box, tri, nbr, stack, in_stack, 3)
    assert (flips, status) == (3, _k.STATUS_MAX_FLIPS)
    assert not in_stack.any()
    assert_valid_triangulation(shear % box, box, tri, nbr)  # still a triangulation
    state = DelaunayState(shear, box, lattice_triangulation(20, np.random.default_rng(4)))
    state.max_flips = 3
    state.repair(shear)
    assert state.last_status == _k.STATUS_MAX_FLIPS and state.n_rebuilds == 1
    assert state.is_delaunay(shear)


def test_kernel_skips_non_convex_quad():
    """A failing edge whose quad is not convex is not flipped, and is reported."""
    rng, pos, state = poisson_state(seed=16)
    tri, nbr = state.triangles.copy(), state.tri_nbr.copy()
    t, j = 7, 0
    u = nbr[t, j]
    k = _k._opposite(tri, nbr, t, j, u)
    new = pos.copy()
    p0 = pos[tri[t, 0]]
    corners = p0 + min_image(pos[tri[t]] - p0, 20.0)
    new[tri[u, k]] = corners.mean(axis=0) % 20.0  # s inside t: u inverted
    assert _k._incircle(new, 20.0, *tri[t], tri[u, k])[0] > 0
    stack, in_stack = _k._scratch(400, tri.shape[0])[:2]
    stack[0] = 3 * t + j
    in_stack[3 * t + j] = 1
    no_track = np.empty(0, dtype=np.int64)
    flips, skipped, status = _k._process(new, 20.0, tri, nbr, stack, in_stack, 1, 10, no_track)
    assert (flips, skipped, status) == (0, 1, _k.STATUS_OK)
    stack[0] = 3 * t + j
    in_stack[3 * t + j] = 1
    assert _k._lawson(new, 20.0, tri, nbr, stack, in_stack, 1, 10, no_track) == (
        0,
        _k.STATUS_NONCONVEX,
    )
    np.testing.assert_array_equal(tri, state.triangles)
    assert not in_stack.any()


def test_kernel_check_counts():
    rng, pos, state = poisson_state(seed=13)
    assert _k._check(pos, 20.0, state.triangles, state.tri_nbr) == (0, 0, 0)
    assert _k._count_broken_links(state.triangles, state.tri_nbr, 400) == 0
    nbr = state.tri_nbr.copy()
    nbr[0, 0], nbr[0, 1] = nbr[0, 1], nbr[0, 0]
    assert _k._count_broken_links(state.triangles, nbr, 400) > 0
    assert _k._check(pos, 20.0, state.triangles, nbr)[2] > 0
    bad = state.triangles.copy()
    bad[0, 1], bad[0, 2] = bad[0, 2], bad[0, 1]
    assert _k._check(pos, 20.0, bad, state.tri_nbr)[0] == 1


def test_repair_path_updates_previous_positions():
    rng, pos, state = poisson_state(seed=14)
    new = (pos + 0.01 * rng.standard_normal(pos.shape)) % 20.0
    state.repair(new)
    np.testing.assert_array_equal(state._previous, new)


@njit
def _drive(moves, previous, box, triangles, tri_nbr, scratch, n_steps):
    stack, in_stack, work, vert_tri, moved, moved_flag = scratch
    n_replayed = 0
    n_failed = 0
    for i in range(n_steps):
        _, status, steps = _k._repair_path(
            previous, moves[i], box, triangles, tri_nbr, stack, in_stack, work, vert_tri,
            moved, moved_flag, 4000, 20,
        )  # fmt: skip
        n_failed += status != 0
        n_replayed += steps > 0
    return n_replayed, n_failed


def test_repair_allocates_nothing():
    """The Numba runtime allocates nothing per step, replays included."""
    nrt = pytest.importorskip("numba.core.runtime._nrt_python")
    from numba.core.runtime import rtsys

    rng, pos, state = poisson_state(seed=15)
    moves = (pos[None] + np.cumsum(0.01 * rng.standard_normal((300, 400, 2)), axis=0)) % 20.0
    args = (20.0, state.triangles, state.tri_nbr, state._scratch)
    _drive(moves, pos.copy(), 20.0, state.triangles.copy(), state.tri_nbr.copy(), args[3], 1)
    was_enabled = nrt.memsys_stats_enabled()
    nrt.memsys_enable_stats()
    try:
        counts = []
        for n_steps in (1, 300):  # the second run goes on from moves[0]
            before = rtsys.get_allocation_stats().alloc
            n_replayed, n_failed = _drive(moves, state._previous, *args, n_steps)
            counts.append(rtsys.get_allocation_stats().alloc - before)
    finally:
        if not was_enabled:
            nrt.memsys_disable_stats()
    assert n_replayed > 10 and n_failed == 0
    assert counts[0] == counts[1]  # only the arguments of the call itself


# ----------------------------------------------------------------------------- errors


def test_errors():
    rng = np.random.default_rng(0)
    pos = rng.random((100, 2)) * 10.0
    with pytest.raises(InputError, match=r"`positions` must have shape \(N, 2\); got \(100, 3\)"):
        DelaunayState(np.zeros((100, 3)), 10.0)
    with pytest.raises(InputError, match="`positions` must be finite"):
        DelaunayState(np.full((100, 2), np.nan), 10.0)
    with pytest.raises(InputError, match="`box` must be finite and > 0"):
        DelaunayState(pos, -1.0)
    with pytest.raises(InputError, match="too small for a periodic triangulation"):
        DelaunayState(pos[:8], 10.0)
    tri, nbr = reference_build(pos, 10.0)
    with pytest.raises(InputError, match=r"`triangles` must have shape \(200, 3\)"):
        DelaunayState(pos, 10.0, tri[:10])
    with pytest.raises(InputError, match="`triangles` must be an integer array"):
        DelaunayState(pos, 10.0, tri.astype(float))
    with pytest.raises(InputError, match=r"`triangles` must hold cell indices in \[0, 100\)"):
        DelaunayState(pos, 10.0, tri + 1)
    with pytest.raises(InputError, match="`tri_nbr` given without `triangles`"):
        DelaunayState(pos, 10.0, tri_nbr=nbr)
    with pytest.raises(InputError, match="`tri_nbr` does not match `triangles`"):
        DelaunayState(pos, 10.0, tri, nbr[::-1])
    with pytest.raises(InputError, match="`max_flips` must be a non-negative integer"):
        DelaunayState(pos, 10.0, max_flips=-1)
    with pytest.raises(InputError, match=r"`max_halvings` must be an integer in \[0, 50\]"):
        DelaunayState(pos, 10.0, max_halvings=1.5)
    state = DelaunayState(pos, 10.0, tri, nbr)
    with pytest.raises(InputError, match=r"`positions` must have shape \(100, 2\); got \(99, 2\)"):
        state.repair(pos[:99])
    assert state.repair(pos.tolist()) == 0  # converted

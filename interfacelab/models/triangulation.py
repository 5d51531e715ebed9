"""Periodic Delaunay triangulations of cell centres, built from scratch.

The Voronoi model keeps its triangulation across steps and repairs it by edge flips
(:mod:`interfacelab.models._delaunay_kernels`); this module builds one from scratch, for
the initial state, for rebuilds when repair cannot recover, and as the reference that
tests compare a maintained triangulation with.

Storage (flat int64 arrays, shared by all Voronoi code):

``triangles`` (T, 3)
    Cell indices of each triangle, counter-clockwise when the corners are placed by
    minimum-image displacements from corner 0.  On the torus T = 2 N.
``tri_nbr`` (T, 3)
    ``tri_nbr[t, j]`` is the triangle across the edge opposite corner ``j`` of ``t``,
    i.e. across the edge ``(triangles[t, (j+1) % 3], triangles[t, (j+2) % 3])``.

Displacements are taken by the minimum image, valid while every triangle is much
smaller than half the box (boxes of side >= 6 mean cell spacings).
"""

from __future__ import annotations

import numpy as np

from interfacelab.errors import InputError

#: Widths of the band of periodic images around the box, in mean cell spacings, tried in
#: turn: the first almost always suffices; a large empty circle near the boundary (about one
#: random configuration in 200 at N = 400 for a 3-spacing band) needs a wider one.
IMAGE_BANDS = (5.0, 10.0, float("inf"))


def build_periodic_delaunay(positions: np.ndarray, box: float) -> tuple[np.ndarray, np.ndarray]:
    """Delaunay triangulation of points in a periodic square box.

    Parameters
    ----------
    positions : (N, 2) float64 ndarray
        Points in [0, box).
    box : float
        Side of the square box.

    Returns
    -------
    triangles : (2N, 3) int64 ndarray
        Counter-clockwise triangles of cell indices.
    tri_nbr : (2N, 3) int64 ndarray
        Neighbour triangle opposite each corner.

    Raises
    ------
    InputError
        If the box is too small for a triangulation by minimum image, or the result is
        not a valid triangulation of the torus (e.g. coincident points).
    """
    pos = np.ascontiguousarray(positions, dtype=np.float64) % box
    n = pos.shape[0]
    spacing = box / np.sqrt(max(n, 1))
    if box < 4.0 * spacing or n < 9:
        raise InputError(
            f"box of side {box:g} with {n} points is too small for a periodic triangulation "
            "by minimum image (need at least 4 mean spacings per side)"
        )
    for k, width in enumerate(IMAGE_BANDS):
        try:
            return _build(pos, box, min(width * spacing, box))
        except InputError:
            if k == len(IMAGE_BANDS) - 1:
                raise
    raise AssertionError("unreachable")


def _build(pos: np.ndarray, box: float, band: float) -> tuple[np.ndarray, np.ndarray]:
    from scipy.spatial import Delaunay

    n = pos.shape[0]
    shifts = np.array([(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1)], dtype=np.float64)
    images = [pos]
    index = [np.arange(n)]
    for sx, sy in shifts:
        if sx == 0 and sy == 0:
            continue
        shifted = pos + box * np.array([sx, sy])
        keep = np.all((shifted > -band) & (shifted < box + band), axis=1)
        images.append(shifted[keep])
        index.append(np.flatnonzero(keep))
    pts = np.concatenate(images)
    orig = np.concatenate(index)
    primary = np.zeros(pts.shape[0], dtype=bool)
    primary[:n] = True
    simplices = Delaunay(pts).simplices
    # Each torus triangle appears once per periodic copy; keep the copy whose corner of
    # smallest cell index is the primary image.
    corners = orig[simplices]
    lowest = np.argmin(corners, axis=1)
    keep = primary[simplices[np.arange(simplices.shape[0]), lowest]]
    simp = simplices[keep]
    tri = orig[simp].astype(np.int64)
    p = pts[simp]
    cross = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 1, 1] - p[:, 0, 1]) * (
        p[:, 2, 0] - p[:, 0, 0]
    )
    flip = cross < 0
    tri[flip] = tri[flip][:, [0, 2, 1]]
    # Triangles in the order of their lowest cell index: neighbouring cells then share cache
    # lines and threads, which the force kernel's parallel speed-up depends on.
    tri = tri[np.argsort(tri.min(axis=1), kind="stable")]
    if tri.shape[0] != 2 * n:
        raise InputError(
            f"periodic triangulation of {n} points has {tri.shape[0]} triangles, not {2 * n} "
            "(coincident points, or a box too small)"
        )
    return tri, neighbours_from_triangles(tri)


def neighbours_from_triangles(triangles: np.ndarray) -> np.ndarray:
    """(T, 3) neighbour triangles opposite each corner, from directed edges.

    Raises
    ------
    InputError
        If an edge is not shared by exactly two triangles with opposite directions.
    """
    t = triangles.shape[0]
    n = int(triangles.max()) + 1
    a = triangles[:, [1, 2, 0]].ravel()  # edge opposite corner j starts at corner j+1
    b = triangles[:, [2, 0, 1]].ravel()
    key = a * n + b
    rev = b * n + a
    order = np.argsort(key, kind="stable")
    sorted_keys = key[order]
    if np.any(sorted_keys[1:] == sorted_keys[:-1]):
        raise InputError("triangulation has a repeated directed edge (box too small?)")
    pos = np.searchsorted(sorted_keys, rev)
    pos = np.minimum(pos, sorted_keys.size - 1)
    if not np.all(sorted_keys[pos] == rev):
        raise InputError("triangulation is not closed: an edge has no twin")
    return (order[pos] // 3).astype(np.int64).reshape(t, 3)


def neighbour_sets(triangles: np.ndarray, n: int) -> list[set[int]]:
    """Delaunay neighbours of each cell, as sets (for comparing triangulations)."""
    out: list[set[int]] = [set() for _ in range(n)]
    for a, b, c in triangles.tolist():
        out[a].update((b, c))
        out[b].update((a, c))
        out[c].update((a, b))
    return out

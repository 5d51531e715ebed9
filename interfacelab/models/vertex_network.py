"""The vertex-model network: vertices, their links, and each cell's vertex loop.

The initial network of a vertex model is the Voronoi tessellation of seed points: each
Delaunay triangle's circumcentre becomes a 3-fold vertex (notes/models.md).  Storage (flat
arrays, shared by all vertex-model code):

``vertices`` (V, 2) float64
    Vertex positions in [0, box); V = 2N on the torus.
``vertex_vertices`` (V, 3) int64
    The three vertices joined to each vertex.  ``vertex_vertices[v, j]`` is across the
    edge that separates cells ``vertex_cells[v, (j+1) % 3]`` and ``vertex_cells[v, (j+2) % 3]``.
``vertex_cells`` (V, 3) int64
    The three cells meeting at each vertex, counter-clockwise around it.
``cell_vertices`` (N, K) int64
    Each cell's vertices counter-clockwise, padded with -1 (K = the largest cell).
``cell_counts`` (N,) int64
    Number of vertices of each cell.

Displacements are taken by the minimum image (valid for boxes of >= ~4 cell spacings).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class VertexNetwork:
    """A 3-fold vertex network on the torus (see the module docstring)."""

    vertices: np.ndarray
    vertex_vertices: np.ndarray
    vertex_cells: np.ndarray
    cell_vertices: np.ndarray
    cell_counts: np.ndarray
    box: float

    @property
    def n_cells(self) -> int:
        return int(self.cell_counts.shape[0])

    @property
    def n_vertices(self) -> int:
        return int(self.vertices.shape[0])

    def cell_loop(self, c: int) -> np.ndarray:
        """Vertex indices of cell ``c``, counter-clockwise."""
        return self.cell_vertices[c, : self.cell_counts[c]]


def _min_image(d: np.ndarray, box: float) -> np.ndarray:
    return d - box * np.round(d / box)


def vertex_network_from_points(positions: np.ndarray, box: float) -> VertexNetwork:
    """The Voronoi tessellation of ``positions`` as a vertex network.

    Vertex ``t`` is the circumcentre of Delaunay triangle ``t`` (so V = 2N); its cells are
    the triangle's corners, its neighbours the triangles across its edges.

    Parameters
    ----------
    positions : (N, 2) float64 ndarray
        Seed points in [0, box).
    box : float
        Side of the periodic square box.
    """
    from interfacelab.models.triangulation import build_periodic_delaunay

    pos = np.asarray(positions, dtype=np.float64) % box
    tri, nbr = build_periodic_delaunay(pos, box)
    r0 = pos[tri[:, 0]]
    a = _min_image(pos[tri[:, 1]] - r0, box)
    b = _min_image(pos[tri[:, 2]] - r0, box)
    d = 2.0 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    a2 = (a * a).sum(1)
    b2 = (b * b).sum(1)
    centre = np.column_stack([(b[:, 1] * a2 - a[:, 1] * b2) / d, (a[:, 0] * b2 - b[:, 0] * a2) / d])
    vertices = (r0 + centre) % box
    n = pos.shape[0]
    # Cell loops: around cell c, the next triangle counter-clockwise after t (where c is
    # corner k) is the one across the edge opposite corner k + 1.
    counts = np.bincount(tri.ravel(), minlength=n)
    kmax = int(counts.max())
    cell_vertices = np.full((n, kmax), -1, dtype=np.int64)
    first = np.full(n, -1, dtype=np.int64)
    first_corner = np.zeros(n, dtype=np.int64)
    for t in range(tri.shape[0]):  # one pass to find a starting triangle per cell
        for k in range(3):
            c = tri[t, k]
            if first[c] < 0:
                first[c] = t
                first_corner[c] = k
    for c in range(n):
        t, k = int(first[c]), int(first_corner[c])
        for m in range(counts[c]):
            cell_vertices[c, m] = t
            u = int(nbr[t, (k + 1) % 3])
            k = int(np.flatnonzero(tri[u] == c)[0])
            t = u
        if t != first[c]:
            raise AssertionError(f"cell {c}: its vertex loop does not close")
    return VertexNetwork(
        vertices=vertices,
        vertex_vertices=nbr.copy(),
        vertex_cells=tri.copy(),
        cell_vertices=cell_vertices,
        cell_counts=counts.astype(np.int64),
        box=float(box),
    )

"""Vertex model: energy and forces on the vertices of a 3-fold network in a periodic box.

Paper eq. 1, with the vertices of the cell polygons as the degrees of freedom:

    E = sum_c [kA (a_c - a0)^2 + (p_c - p0)^2] + gamma0 sum_{heterotypic edges} l_ij,

each heterotypic edge counted once (as cellGPU's vertex model;
docs/vertex.md).  Forces are -grad E on the vertices.

Two entry points:

:func:`evaluate`
    One configuration, validated, the network topology built from the cells' vertex
    loops; returns a frozen :class:`VertexEvaluation`.
:class:`VertexForces`
    Preallocated work arrays for the time stepper: ``compute(vertices, cell_vertices,
    cell_counts, vertex_vertices, vertex_cells)`` on a maintained network (storage of
    :mod:`interfacelab.models.vertex_network`), no allocation per call.

The kernels (:mod:`interfacelab.models._vertex_kernels`) compute each cell and each
vertex on its own (gather, no scatter) and sum the totals in index order, so results are
identical bit for bit serially, in parallel, and with any number of Numba threads.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from interfacelab.errors import InputError
from interfacelab.models import _vertex_kernels as _k
from interfacelab.models.cells import check_cell_types
from interfacelab.parameters import VERTEX
from interfacelab.validation import require_integer, require_positive

__all__ = [
    "N_CHUNKS",
    "PARALLEL_MIN_CELLS",
    "VertexEvaluation",
    "VertexForces",
    "evaluate",
    "network_from_cells",
]

#: Number of ranges the cells and vertices are split into for the parallel kernels (the
#: results do not depend on it).
N_CHUNKS = 4

#: Below this many cells :class:`VertexForces` runs serially by default.
PARALLEL_MIN_CELLS = 1000


@dataclass(frozen=True)
class VertexEvaluation:
    """Energy, forces and cell shapes of one vertex-model configuration.

    Attributes
    ----------
    energy : float
        E = E_quad + gamma0 L_het (paper eq. 1, each heterotypic edge once).
    energy_quad : float
        E_quad = sum_c kA (a_c - a0)^2 + (p_c - p0)^2.
    line_length : float
        L_het, total length of heterotypic edges, each edge once.
    forces : (V, 2) ndarray of float64
        -grad E on the vertices.
    areas, perimeters : (N,) ndarray of float64
        Cell areas and perimeters.
    """

    energy: float
    energy_quad: float
    line_length: float
    forces: np.ndarray
    areas: np.ndarray
    perimeters: np.ndarray


# ---------------------------------------------------------------------------- validation


def _check_parameters(box, ka, a0, p0, gamma0):
    box = require_positive("box", box)
    ka, a0, p0, gamma0 = (
        VERTEX[name].check(value)
        for name, value in (("ka", ka), ("a0", a0), ("p0", p0), ("gamma0", gamma0))
    )
    return box, ka, a0, p0, gamma0


def _check_vertices(vertices) -> np.ndarray:
    try:
        arr = np.asarray(vertices, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(
            "`vertices` must be a (V, 2) array of numbers", option="vertices"
        ) from None
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InputError(f"`vertices` must have shape (V, 2); got {arr.shape}", option="vertices")
    if arr.shape[0] < 6:
        raise InputError(
            f"`vertices` must hold at least 6 vertices; got {arr.shape[0]}", option="vertices"
        )
    if not np.isfinite(arr).all():
        raise InputError("`vertices` must be finite; got NaN or inf", option="vertices")
    return arr


def _as_int_row(row, c: int) -> np.ndarray:
    arr = np.asarray(row)
    if arr.ndim != 1:
        raise InputError(f"`cells`[{c}] must be a 1-D array of vertex indices", option="cells")
    if arr.size and not np.issubdtype(arr.dtype, np.integer):
        if not np.issubdtype(arr.dtype, np.floating) or not np.all(arr == np.round(arr)):
            raise InputError(
                f"`cells`[{c}] must hold integer vertex indices; got dtype {arr.dtype}",
                option="cells",
            )
    return arr.astype(np.int64)


def _check_cells(cells, n_vertices: int) -> tuple[np.ndarray, np.ndarray]:
    """(cell_vertices padded with -1, cell_counts) from a sequence of loops or a padded
    (N, k) array; each loop has >= 3 distinct vertices in [0, V)."""
    if isinstance(cells, np.ndarray) and cells.ndim == 2:
        rows = [_as_int_row(r, c) for c, r in enumerate(cells)]
        loops = []
        for c, r in enumerate(rows):
            pad = r < 0
            k = int(np.argmax(pad)) if pad.any() else r.size
            if (r[k:] != -1).any():
                raise InputError(
                    f"`cells`[{c}]: padding must be -1 and only at the end of the row",
                    option="cells",
                )
            loops.append(r[:k])
    else:
        try:
            seq = list(cells)
        except TypeError:
            raise InputError(
                "`cells` must be a sequence of vertex-index arrays or an (N, k) array",
                option="cells",
            ) from None
        loops = [_as_int_row(r, c) for c, r in enumerate(seq)]
    n = len(loops)
    if n < 3:
        raise InputError(f"`cells` must hold at least 3 cells; got {n}", option="cells")
    counts = np.array([lp.size for lp in loops], dtype=np.int64)
    for c, lp in enumerate(loops):
        if lp.size < 3:
            raise InputError(
                f"`cells`[{c}] must have at least 3 vertices; got {lp.size}", option="cells"
            )
        if lp.min() < 0 or lp.max() >= n_vertices:
            raise InputError(
                f"`cells`[{c}] has a vertex index outside [0, {n_vertices})", option="cells"
            )
        if np.unique(lp).size != lp.size:
            raise InputError(f"`cells`[{c}] repeats a vertex", option="cells")
    cell_vertices = np.full((n, int(counts.max())), -1, dtype=np.int64)
    for c, lp in enumerate(loops):
        cell_vertices[c, : lp.size] = lp
    return cell_vertices, counts


def network_from_cells(
    cell_vertices: np.ndarray, cell_counts: np.ndarray, n_vertices: int
) -> tuple[np.ndarray, np.ndarray]:
    """Vertex links and vertex cells of a 3-fold network, from the cells' CCW loops.

    Parameters
    ----------
    cell_vertices : (N, K) ndarray of int64
        Each cell's vertices counter-clockwise, padded with -1.
    cell_counts : (N,) ndarray of int64
        Number of vertices of each cell.
    n_vertices : int
        V; every vertex must belong to exactly three cells.

    Returns
    -------
    vertex_vertices, vertex_cells : (V, 3) ndarray of int64
        In the convention of :mod:`interfacelab.models.vertex_network`: cells
        counter-clockwise around each vertex, and ``vertex_vertices[v, j]`` across the edge
        between ``vertex_cells[v, (j+1) % 3]`` and ``vertex_cells[v, (j+2) % 3]``.  In the
        loop of cell ``vertex_cells[v, k]``, the vertex after v is
        ``vertex_vertices[v, (k+1) % 3]`` and the one before it ``vertex_vertices[v, (k+2) % 3]``.

    Raises
    ------
    InputError
        (naming ``cells``) when a vertex is not in exactly three cells or the loops do not
        fit together into a 3-fold network.
    """
    n, kmax = cell_vertices.shape
    m = np.arange(kmax)
    valid = m[None, :] < cell_counts[:, None]
    cnt = cell_counts[:, None]
    nxt = np.take_along_axis(cell_vertices, np.where(valid, (m + 1) % cnt, 0), axis=1)
    prv = np.take_along_axis(cell_vertices, np.where(valid, (m - 1) % cnt, 0), axis=1)
    cell = np.broadcast_to(np.arange(n)[:, None], (n, kmax))
    v = cell_vertices[valid]
    nxt, prv, cell = nxt[valid], prv[valid], cell[valid]
    per_vertex = np.bincount(v, minlength=n_vertices)
    if (per_vertex != 3).any():
        bad = int(np.flatnonzero(per_vertex != 3)[0])
        raise InputError(
            f"`cells`: vertex {bad} belongs to {per_vertex[bad]} cells; every vertex must "
            "belong to exactly 3",
            option="cells",
        )
    order = np.argsort(v, kind="stable").reshape(n_vertices, 3)
    r0, r1, r2 = order[:, 0], order[:, 1], order[:, 2]
    # the cell after c_0 counter-clockwise around v is the one whose next is c_0's prev
    swap = nxt[r1] != prv[r0]
    r1, r2 = np.where(swap, r2, r1), np.where(swap, r1, r2)
    ok = (nxt[r1] == prv[r0]) & (nxt[r2] == prv[r1]) & (nxt[r0] == prv[r2])
    if not ok.all():
        bad = int(np.flatnonzero(~ok)[0])
        raise InputError(
            f"`cells`: the loops around vertex {bad} do not fit together (each loop must be "
            "counter-clockwise and consecutive vertices joined by an edge)",
            option="cells",
        )
    vertex_cells = np.ascontiguousarray(np.column_stack([cell[r0], cell[r1], cell[r2]]))
    vertex_vertices = np.ascontiguousarray(np.column_stack([nxt[r2], nxt[r0], prv[r0]]))
    return vertex_vertices.astype(np.int64), vertex_cells.astype(np.int64)


# ---------------------------------------------------------------------------- public API


class VertexForces:
    """Preallocated work arrays for the vertex-model energy and forces.

    Parameters
    ----------
    n_vertices : int
        Number of vertices V (2 N for a 3-fold network on the torus).
    n_cells : int
        Number of cells N.
    types : (N,) array of int
        Cell types; an edge is heterotypic when the types of its two cells differ.
    box : float
        Side of the periodic square box.
    ka, a0, p0, gamma0 : float, optional
        Parameters of paper eq. 1.
    parallel : bool, optional
        Run the kernels on Numba's threads (default: from :data:`PARALLEL_MIN_CELLS`
        cells on, and only while Numba has more than one thread).  Results are the same
        bit for bit either way.

    Attributes
    ----------
    forces : (V, 2) ndarray of float64
        -grad E on the vertices after :meth:`compute`.
    areas, perimeters : (N,) ndarray of float64
        Cell areas and perimeters after :meth:`compute`.

    Notes
    -----
    :meth:`compute` does not check its inputs: ``vertices`` (V, 2) float64 C-contiguous
    (displacements below 1.5 box are taken by minimum image), the int64 C-contiguous
    topology arrays in the storage of :mod:`interfacelab.models.vertex_network`.
    """

    def __init__(
        self,
        n_vertices: int,
        n_cells: int,
        types,
        box: float,
        *,
        ka: float = 1.0,
        a0: float = 1.0,
        p0: float = 4.0,
        gamma0: float = 0.0,
        parallel: bool | None = None,
    ):
        nv = require_integer("n_vertices", n_vertices, 3)
        n = require_integer("n_cells", n_cells, 3)
        box, ka, a0, p0, gamma0 = _check_parameters(box, ka, a0, p0, gamma0)
        self.n_vertices = nv
        self.n_cells = n
        self.types = check_cell_types(types, n).copy()
        self.box = box
        self.ka = ka
        self.a0 = a0
        self.p0 = p0
        self.gamma0 = gamma0
        self.parallel = bool(n >= PARALLEL_MIN_CELLS if parallel is None else parallel)
        self.forces = np.zeros((nv, 2))
        self.areas = np.zeros(n)
        self.perimeters = np.zeros(n)
        self._coef = np.zeros((n, 2))
        self._e_cell = np.zeros(n)
        self._l_vert = np.zeros(nv)
        #: (V,) the length of each vertex's shortest edge at the last :meth:`compute`.
        self.shortest_edges = np.zeros(nv)
        self._scalars = np.zeros(2)

    def compute(
        self,
        vertices: np.ndarray,
        cell_vertices: np.ndarray,
        cell_counts: np.ndarray,
        vertex_vertices: np.ndarray,
        vertex_cells: np.ndarray,
    ) -> tuple[float, float]:
        """Fill :attr:`forces`, :attr:`areas` and :attr:`perimeters`.

        Returns
        -------
        energy_quad : float
            sum_c kA (a_c - a0)^2 + (p_c - p0)^2.
        line_length : float
            L_het, each heterotypic edge once.  The energy of paper eq. 1 is
            ``energy_quad + gamma0 * line_length``.
        """
        s = self._scalars
        _k._vertex_compute(
            self.parallel and numba.get_num_threads() > 1,  # one thread: the serial path
            N_CHUNKS,
            vertices,
            self.box,
            cell_vertices,
            cell_counts,
            vertex_vertices,
            vertex_cells,
            self.types,
            self.ka,
            self.a0,
            self.p0,
            self.gamma0,
            self.areas,
            self.perimeters,
            self._coef,
            self._e_cell,
            self._l_vert,
            self.shortest_edges,
            self.forces,
            s,
        )
        return float(s[0]), float(s[1])


def evaluate(
    vertices,
    cells,
    types,
    box: float,
    *,
    ka: float = 1.0,
    a0: float = 1.0,
    p0: float = 4.0,
    gamma0: float = 0.0,
) -> VertexEvaluation:
    """Energy (paper eq. 1), forces, areas and perimeters of one vertex configuration.

    Parameters
    ----------
    vertices : (V, 2) array_like of float
        Vertex positions; wrapped into [0, box).
    cells : sequence of int arrays, or (N, k) int array padded with -1
        Each cell's vertex indices, counter-clockwise.  Every vertex must belong to
        exactly three cells (a 3-fold network); consecutive vertices of a loop are joined.
    types : (N,) array_like of int
        Cell types.
    box : float
        Side of the periodic square box (edges and cells much smaller than box / 2).
    ka, a0, p0 : float, optional
        Area stiffness kA >= 0, preferred area > 0, preferred perimeter >= 0.
    gamma0 : float, optional
        Line tension per unit length of heterotypic edge (each edge once).

    Returns
    -------
    VertexEvaluation
        ``energy``, ``energy_quad``, ``line_length``, ``forces`` (V, 2), ``areas`` (N,),
        ``perimeters`` (N,).

    Raises
    ------
    InputError
        For a bad argument (naming it), a vertex not in exactly three cells, loops that do
        not fit together, or a cell of non-positive area (a clockwise loop).

    Examples
    --------
    >>> import numpy as np
    >>> from interfacelab.models.vertex_network import vertex_network_from_points
    >>> g = np.arange(6) + 0.5
    >>> pts = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    >>> pts = pts + np.random.default_rng(0).uniform(-0.2, 0.2, pts.shape)
    >>> net = vertex_network_from_points(pts, 6.0)
    >>> types = (pts[:, 0] >= 3.0).astype(int)
    >>> ev = evaluate(net.vertices, net.cell_vertices, types, 6.0, gamma0=0.1)
    >>> ev.forces.shape, round(float(ev.areas.sum()), 10)
    ((72, 2), 36.0)
    """
    box, ka, a0, p0, gamma0 = _check_parameters(box, ka, a0, p0, gamma0)
    h = _check_vertices(vertices)
    cell_vertices, cell_counts = _check_cells(cells, h.shape[0])
    n = cell_counts.shape[0]
    typ = check_cell_types(types, n)
    vertex_vertices, vertex_cells = network_from_cells(cell_vertices, cell_counts, h.shape[0])
    h = np.mod(h, box)
    h[h >= box] = 0.0  # -tiny % box rounds to box
    h = np.ascontiguousarray(h)
    model = VertexForces(h.shape[0], n, typ, box, ka=ka, a0=a0, p0=p0, gamma0=gamma0)
    e_quad, l_het = model.compute(h, cell_vertices, cell_counts, vertex_vertices, vertex_cells)
    if not (model.areas > 0).all():
        bad = int(np.flatnonzero(~(model.areas > 0))[0])
        raise InputError(
            f"`cells`[{bad}] has area {model.areas[bad]:.3g} <= 0: loops must be "
            "counter-clockwise (and the box large enough for minimum-image edges)",
            option="cells",
        )
    return VertexEvaluation(
        energy=e_quad + gamma0 * l_het,
        energy_quad=e_quad,
        line_length=l_het,
        forces=model.forces,
        areas=model.areas,
        perimeters=model.perimeters,
    )

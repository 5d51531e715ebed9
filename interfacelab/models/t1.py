"""T1 transitions of the vertex network, and a check of its topology.

A T1 (notes/models.md, "T1 transitions") removes an edge shorter than a threshold and
puts a new one, turned by 90 degrees, in its place: the two cells that shared the edge
lose a side and the two cells at its ends gain one.  The kernels live in
:mod:`interfacelab.models._t1_kernels`; the rules are:

* **New length** ``T1_LENGTH_FACTOR * t1_length`` (= 1.5 x the threshold), so the new
  edge is not short again at once whatever the old length was (cellGPU doubles the old
  length, which for a nearly vanished edge stays below the threshold).
* **Order** shortest edge first (ties by the lower vertex index, then its slot), at most
  one T1 per vertex per call of :func:`apply_t1`; the edges next to a done T1 wait for
  the next call.
* **Refusals** a T1 that would leave a cell with fewer than 3 sides (a shared cell that is
  a triangle), or whose four cells are not distinct, is skipped and left as it is.
"""

from __future__ import annotations

import math

import numpy as np

from interfacelab.models._t1_kernels import STATUS_WIDEN, _apply_t1s
from interfacelab.models.vertex_network import VertexNetwork

__all__ = ["T1_LENGTH_FACTOR", "apply_t1", "cell_areas", "check_topology"]

#: Length of a rotated edge, in units of the threshold ``t1_length``.
T1_LENGTH_FACTOR = 1.5


def _check_storage(network: VertexNetwork) -> None:
    for name, ndim, dtype in (
        ("vertices", 2, np.float64),
        ("vertex_vertices", 2, np.int64),
        ("vertex_cells", 2, np.int64),
        ("cell_vertices", 2, np.int64),
        ("cell_counts", 1, np.int64),
    ):
        arr = getattr(network, name)
        if not isinstance(arr, np.ndarray) or arr.ndim != ndim or arr.dtype != dtype:
            got = f"{arr.ndim}-d {arr.dtype}" if isinstance(arr, np.ndarray) else type(arr).__name__
            raise ValueError(
                f"`network.{name}` must be a {ndim}-d {np.dtype(dtype)} array; got {got}"
            )
        if not arr.flags.c_contiguous or not arr.flags.writeable:
            raise ValueError(f"`network.{name}` must be C-contiguous and writeable")


def apply_t1(
    network: VertexNetwork,
    t1_length: float,
    *,
    touched: np.ndarray | None = None,
) -> int:
    """Do the T1 transitions of every edge shorter than ``t1_length``, in place.

    Parameters
    ----------
    network : VertexNetwork
        Changed in place: ``vertices`` (the two ends of each rotated edge),
        ``vertex_vertices``, ``vertex_cells``, ``cell_counts``, and ``cell_vertices``
        (replaced by a wider array when a cell outgrows it).
    t1_length : float
        Threshold edge length (same units as ``network.box``), > 0.  Each rotated edge
        gets the length ``T1_LENGTH_FACTOR * t1_length``.
    touched : (V,) bool ndarray, optional
        The vertices already moved by a T1 in this step, which take part in no other
        (read and updated; all False if None).  A compiled driver that stopped in the
        middle of a step's T1s to widen ``cell_vertices`` passes its own to finish them.

    Returns
    -------
    int
        Number of T1 transitions done.
    """
    t1_length = float(t1_length)
    if not np.isfinite(t1_length) or t1_length <= 0.0:
        raise ValueError(f"`t1_length` must be finite and > 0; got {t1_length}")
    if T1_LENGTH_FACTOR * t1_length >= 0.5 * network.box:
        raise ValueError(
            f"`t1_length` must be < box / {2 * T1_LENGTH_FACTOR}; got {t1_length} "
            f"for box {network.box}"
        )
    _check_storage(network)
    if touched is None:
        touched = np.zeros(network.n_vertices, dtype=np.bool_)
    no_bound = np.empty(0, dtype=np.float64)  # scan every vertex
    n_total = 0
    while True:
        n_done, status = _apply_t1s(
            network.vertices,
            network.vertex_vertices,
            network.vertex_cells,
            network.cell_vertices,
            network.cell_counts,
            float(network.box),
            t1_length,
            T1_LENGTH_FACTOR * t1_length,
            touched,
            no_bound,
            math.inf,
        )
        n_total += int(n_done)
        if status != STATUS_WIDEN:
            return n_total
        widen_cell_vertices(network)


def widen_cell_vertices(network: VertexNetwork, extra: int = 2) -> None:
    """Give ``network.cell_vertices`` ``extra`` more columns (padded with -1), for a cell
    that a T1 makes larger than the array allows."""
    n, k = network.cell_vertices.shape
    wider = np.full((n, k + extra), -1, dtype=np.int64)
    wider[:, :k] = network.cell_vertices
    network.cell_vertices = wider


def cell_areas(network: VertexNetwork) -> np.ndarray:
    """Signed area of each cell (shoelace, minimum image from the loop's first vertex).

    Returns
    -------
    (N,) float64 ndarray
        Positive for a counter-clockwise loop; they sum to ``box**2``.
    """
    box = float(network.box)
    pos = network.vertices
    cv = network.cell_vertices
    counts = network.cell_counts
    m = np.arange(cv.shape[1])[None, :]
    valid = m < counts[:, None]
    cur = np.where(valid, cv, 0)
    nxt = np.where(valid, np.take_along_axis(cv, (m + 1) % counts[:, None], axis=1), 0)
    r0 = pos[cv[:, 0]][:, None, :]
    p = pos[cur] - r0
    p -= box * np.round(p / box)
    q = pos[nxt] - r0
    q -= box * np.round(q / box)
    return 0.5 * np.sum((p[..., 0] * q[..., 1] - p[..., 1] * q[..., 0]) * valid, axis=1)


def check_topology(network: VertexNetwork, *, rtol: float = 1e-9) -> None:
    """Check the invariants of a vertex network; raise AssertionError naming the first broken.

    Checked: shapes; vertices in [0, box); every vertex 3-fold with three distinct
    neighbours and three distinct cells; symmetric links whose two cells agree from both
    ends (``vertex_vertices[v, j]`` across cells ``vertex_cells[v, j+1]`` and
    ``vertex_cells[v, j+2]``); V - E + F = 0 with E = 3V/2, F = N; each cell loop (>= 3
    vertices, padded with -1) consistent with ``vertex_cells`` and ``vertex_vertices``;
    each loop counter-clockwise (positive :func:`cell_areas`); sum of cell areas = box^2
    to ``rtol`` (relative).
    """
    box = float(network.box)
    pos = network.vertices
    vv = network.vertex_vertices
    vc = network.vertex_cells
    cv = network.cell_vertices
    counts = network.cell_counts
    n_v = pos.shape[0]
    n_c = counts.shape[0]
    if pos.shape != (n_v, 2) or vv.shape != (n_v, 3) or vc.shape != (n_v, 3):
        raise AssertionError(
            f"shapes: vertices {pos.shape}, vertex_vertices {vv.shape}, "
            f"vertex_cells {vc.shape}; expected (V, 2), (V, 3), (V, 3)"
        )
    if cv.ndim != 2 or cv.shape[0] != n_c:
        raise AssertionError(f"cell_vertices has shape {cv.shape}; expected ({n_c}, K)")
    if not (np.all(pos >= 0.0) and np.all(pos < box)):
        raise AssertionError("vertices outside [0, box)")
    if np.any((vv < 0) | (vv >= n_v)) or np.any((vc < 0) | (vc >= n_c)):
        raise AssertionError("vertex_vertices or vertex_cells index out of range")
    for name, arr in (("vertex_vertices", vv), ("vertex_cells", vc)):
        s = np.sort(arr, axis=1)
        bad = np.flatnonzero((s[:, 0] == s[:, 1]) | (s[:, 1] == s[:, 2]))
        if bad.size:
            raise AssertionError(f"vertex {bad[0]} is not 3-fold: {name} = {arr[bad[0]]}")
    if np.any(vv == np.arange(n_v)[:, None]):
        raise AssertionError("a vertex is linked to itself")
    # Symmetric links, with the same two cells seen from both ends.
    v_idx = np.repeat(np.arange(n_v), 3)
    j_idx = np.tile(np.arange(3), n_v)
    u = vv[v_idx, j_idx]
    back = vv[u] == v_idx[:, None]
    bad = np.flatnonzero(back.sum(axis=1) != 1)
    if bad.size:
        v, w = v_idx[bad[0]], u[bad[0]]
        raise AssertionError(f"link {v} -> {w} is not symmetric: vertex_vertices[{w}] = {vv[w]}")
    k = np.argmax(back, axis=1)
    bad = np.flatnonzero(
        (vc[v_idx, (j_idx + 1) % 3] != vc[u, (k + 2) % 3])
        | (vc[v_idx, (j_idx + 2) % 3] != vc[u, (k + 1) % 3])
    )
    if bad.size:
        v, w = v_idx[bad[0]], u[bad[0]]
        raise AssertionError(f"edge {v}-{w}: cells {vc[v]} at {v} and {vc[w]} at {w} disagree")
    n_e = 3 * n_v // 2
    if 3 * n_v != 2 * n_e or n_v - n_e + n_c != 0:
        raise AssertionError(f"Euler: V - E + F = {n_v} - {n_e} + {n_c} != 0 on the torus")
    if np.any(counts < 3) or np.any(counts > cv.shape[1]):
        raise AssertionError(
            f"cell_counts must lie in [3, K={cv.shape[1]}]; got {counts.min()}..{counts.max()}"
        )
    if int(counts.sum()) != 3 * n_v:
        raise AssertionError(f"sum of cell_counts {int(counts.sum())} != 3V = {3 * n_v}")
    m = np.arange(cv.shape[1])[None, :]
    valid = m < counts[:, None]
    bad = np.flatnonzero(np.any(~valid & (cv != -1), axis=1))
    if bad.size:
        raise AssertionError(f"cell {bad[0]}: padding is not -1: {cv[bad[0]]}")
    if np.any(valid & ((cv < 0) | (cv >= n_v))):
        raise AssertionError("cell_vertices index out of range")
    srt = np.sort(np.where(valid, cv, -1 - m), axis=1)
    bad = np.flatnonzero(np.any(srt[:, 1:] == srt[:, :-1], axis=1))
    if bad.size:
        raise AssertionError(f"cell {bad[0]}: loop {network.cell_loop(bad[0])} repeats a vertex")
    # Each loop vertex has the cell once in vertex_cells, and the loop follows the links.
    c_idx, m_idx = np.nonzero(valid)
    u = cv[c_idx, m_idx]
    has = vc[u] == c_idx[:, None]
    bad = np.flatnonzero(has.sum(axis=1) != 1)
    if bad.size:
        c, w = c_idx[bad[0]], u[bad[0]]
        raise AssertionError(f"cell {c}: its vertex {w} has vertex_cells {vc[w]}")
    slot = np.argmax(has, axis=1)
    expected = vv[u, (slot + 1) % 3]
    following = cv[c_idx, (m_idx + 1) % counts[c_idx]]
    bad = np.flatnonzero(following != expected)
    if bad.size:
        c, w = c_idx[bad[0]], u[bad[0]]
        raise AssertionError(
            f"cell {c}: loop {network.cell_loop(c)} goes {w} -> {following[bad[0]]}, "
            f"links say {w} -> {expected[bad[0]]}"
        )
    area = cell_areas(network)
    bad = np.flatnonzero(~(area > 0.0))
    if bad.size:
        c = bad[0]
        raise AssertionError(
            f"cell {c}: loop {network.cell_loop(c)} is not counter-clockwise (area {area[c]})"
        )
    total = float(area.sum())
    if abs(total - box * box) > rtol * box * box:
        raise AssertionError(f"sum of cell areas {total!r} != box^2 = {box * box!r}")

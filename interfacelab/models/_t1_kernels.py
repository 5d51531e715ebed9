"""Numba kernels of T1 transitions on the vertex-network storage.

Plain functions on float64 / int64 arrays, no validation and no I/O; the public wrapper
:func:`interfacelab.models.t1.apply_t1` checks inputs and owns the arrays.  The storage is
that of :mod:`interfacelab.models.vertex_network`.

Labels of one T1 on the edge (a, b), with ``vertex_vertices[a, ja] == b`` and
``vertex_vertices[b, jb] == a``:

* ``A = vertex_cells[a, ja]``, ``P = vertex_cells[a, ja+1]``, ``Q = vertex_cells[a, ja+2]``
  (counter-clockwise around a), so the edge separates P and Q, and around b the cells are
  ``B = vertex_cells[b, jb]``, then Q, then P;
* the other neighbours are ``x_qa = vertex_vertices[a, ja+1]`` (across Q|A),
  ``x_ap = vertex_vertices[a, ja+2]`` (across A|P), ``y_pb = vertex_vertices[b, jb+1]``
  (across P|B) and ``y_bq = vertex_vertices[b, jb+2]`` (across B|Q).

The edge is turned by +90 degrees about its midpoint, so a moves to P's side and b to Q's
side.  Afterwards a has cells (A, P, B) and neighbours (y_pb, b, x_ap); b has cells
(A, B, Q) and neighbours (y_bq, x_qa, a); x_qa's link to a becomes a link to b and y_pb's
link to b a link to a.  In the loops (counter-clockwise, so P's loop reads ``b, a`` and Q's
``a, b``): P loses b, Q loses a, A gains b right after a, B gains a right after b.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from interfacelab.models._rng import _uniform_co

#: Kernel status: every short edge was treated (done or refused).
STATUS_DONE = 0
#: Kernel status: a cell would outgrow ``cell_vertices``; widen it and call again.
STATUS_WIDEN = 1


@njit(cache=True)
def _min_image(d, box):
    return d - box * math.floor(d / box + 0.5)


@njit(cache=True, inline="always")
def _link2(vertices, b, box, xa, ya):
    """Squared minimum-image distance from (xa, ya) to vertex b, branch-free.

    For coordinates in [0, box), min(|d|, box - |d|) is bit for bit the magnitude of the
    conditionally shifted difference of :func:`_short_edges_serial` (d - box and box - d
    round to the same magnitude), so this squared length equals the one tested there.
    """
    dx = abs(vertices[b, 0] - xa)
    dy = abs(vertices[b, 1] - ya)
    dx = min(dx, box - dx)
    dy = min(dy, box - dy)
    return dx * dx + dy * dy


@njit(cache=True, inline="always")
def _shortest_link2(vertices, vertex_vertices, box, a, xa, ya):
    """Smallest squared length of vertex a's three edges (:func:`_link2`)."""
    q0 = _link2(vertices, vertex_vertices[a, 0], box, xa, ya)
    q1 = _link2(vertices, vertex_vertices[a, 1], box, xa, ya)
    q2 = _link2(vertices, vertex_vertices[a, 2], box, xa, ya)
    return min(q0, min(q1, q2))


@njit(cache=True)
def _short_edges_serial(vertices, vertex_vertices, box, t1_length, l_min, skip_at):
    """Edges (a < b) shorter than ``t1_length`` in (a, slot) order, and their lengths.

    One pass over the vertices that keeps only the (rare) short edges, in arrays that grow
    by doubling.  Each vertex is first tested branch-free on its shortest edge
    (:func:`_shortest_link2`), so the edge loop with its unpredictable ``b <= a`` runs
    only at vertices that have a short edge (2.8x faster at N = 10^4).  There, the
    minimum image by one conditional shift per coordinate (edges are far shorter than
    half the box), and y only when x alone is short enough.  The lengths are
    ``sqrt(dx^2 + dy^2)`` of the minimum-image difference, in the (a, slot) order of
    the loops, so the result does not depend on the number of threads.
    """
    half = 0.5 * box
    limit2 = t1_length * t1_length
    bounded = skip_at < math.inf
    cap = 16
    ea = np.empty(cap, dtype=np.int64)
    eb = np.empty(cap, dtype=np.int64)
    ell = np.empty(cap, dtype=np.float64)
    m = 0
    for a in range(vertices.shape[0]):
        xa = vertices[a, 0]
        ya = vertices[a, 1]
        if bounded and l_min[a] >= skip_at:
            continue  # no edge of a can have become short (see _find_short_edges)
        if _shortest_link2(vertices, vertex_vertices, box, a, xa, ya) >= limit2:
            continue  # the common case: one well-predicted branch per vertex
        for j in range(3):
            b = vertex_vertices[a, j]
            if b <= a:
                continue
            dx = vertices[b, 0] - xa
            if dx > half:
                dx -= box
            elif dx < -half:
                dx += box
            if dx * dx >= limit2:
                continue
            dy = vertices[b, 1] - ya
            if dy > half:
                dy -= box
            elif dy < -half:
                dy += box
            d2 = dx * dx + dy * dy
            if d2 >= limit2:
                continue
            if m == cap:
                cap *= 2
                ea2 = np.empty(cap, dtype=np.int64)
                eb2 = np.empty(cap, dtype=np.int64)
                ell2 = np.empty(cap, dtype=np.float64)
                ea2[:m] = ea[:m]
                eb2[:m] = eb[:m]
                ell2[:m] = ell[:m]
                ea = ea2
                eb = eb2
                ell = ell2
            ea[m] = a
            eb[m] = b
            ell[m] = math.sqrt(d2)
            m += 1
    return ea[:m], eb[:m], ell[:m]


@njit(cache=True)
def _find_short_edges(vertices, vertex_vertices, box, t1_length, l_min, skip_at):
    """Edges (a < b) shorter than ``t1_length``, shortest first (stable in (a, slot)).

    ``l_min`` (V,) and ``skip_at`` let the scan pass over the vertices that cannot have a
    short edge: where every vertex moved by at most ``r`` since ``l_min[v]`` was the
    length of v's shortest edge, an edge of a is now no shorter than l_min[a] - 2 r, so
    vertex a is passed over when l_min[a] >= skip_at = t1_length + 2 r (+ a margin for
    rounding).  ``skip_at = inf`` scans every vertex (``l_min`` is then not read).  The
    edges found, and their order, are the same either way.  The scan is serial
    (:func:`_short_edges_serial`): at a few ns per vertex it costs less than a parallel
    region's start and barrier, which stall whenever another process holds a core.

    Returns
    -------
    ea, eb : (M,) int64 ndarray
        The edges' end vertices in processing order.
    """
    ea, eb, ell = _short_edges_serial(vertices, vertex_vertices, box, t1_length, l_min, skip_at)
    order = np.argsort(ell, kind="mergesort")
    return ea[order], eb[order]


@njit(cache=True)
def _slot(row, value):
    for j in range(row.shape[0]):
        if row[j] == value:
            return j
    return -1


@njit(cache=True)
def _loop_index(cell_vertices, cell_counts, c, v):
    for m in range(cell_counts[c]):
        if cell_vertices[c, m] == v:
            return m
    return -1


@njit(cache=True)
def _loop_remove(cell_vertices, cell_counts, c, v):
    n = cell_counts[c]
    m = _loop_index(cell_vertices, cell_counts, c, v)
    for k in range(m, n - 1):
        cell_vertices[c, k] = cell_vertices[c, k + 1]
    cell_vertices[c, n - 1] = -1
    cell_counts[c] = n - 1


@njit(cache=True)
def _loop_insert_after(cell_vertices, cell_counts, c, after, v):
    n = cell_counts[c]
    m = _loop_index(cell_vertices, cell_counts, c, after)
    for k in range(n, m + 1, -1):
        cell_vertices[c, k] = cell_vertices[c, k - 1]
    cell_vertices[c, m + 1] = v
    cell_counts[c] = n + 1


@njit(cache=True)
def _area_after(vertices, cell_vertices, cell_counts, c, box, skip, after, ins, a, pa, b, pb):
    """Signed area of cell ``c`` after a T1: its loop without ``skip`` (-1: none), with
    ``ins`` right after ``after`` (-1: none), and a, b at the positions ``pa``, ``pb``
    (:func:`_shape_after`)."""
    return _shape_after(vertices, cell_vertices, cell_counts, c, box, skip, after, ins, a, pa,
                        b, pb)[0]  # fmt: skip


@njit(cache=True)
def _apply_t1s(
    vertices,
    vertex_vertices,
    vertex_cells,
    cell_vertices,
    cell_counts,
    box,
    t1_length,
    new_length,
    touched,
    l_min,
    skip_at,
):
    """Do the T1 transitions of all edges shorter than ``t1_length``, in place.

    Edges are taken shortest first (ties by (a, slot)); an edge with an end in ``touched``
    is skipped, and both ends of each done T1 are marked, so a vertex takes part in at
    most one T1 per (wrapper) call.  A T1 is refused when P or Q has 3 sides, when the
    four cells A, B, P, Q are not distinct, or when one of them would get a signed area
    <= 0 (turned inside out by the new vertex positions).

    Parameters
    ----------
    vertices : (V, 2) float64 ndarray
    vertex_vertices, vertex_cells : (V, 3) int64 ndarray
    cell_vertices : (N, K) int64 ndarray
    cell_counts : (N,) int64 ndarray
    box, t1_length, new_length : float
        Box side, threshold, and the length given to each rotated edge.
    touched : (V,) bool ndarray
        Vertices already moved in this call (read and updated).
    l_min : (V,) float64 ndarray, skip_at : float
        The vertices passed over by the scan (:func:`_find_short_edges`; ``skip_at =
        inf``: none).

    Returns
    -------
    n_done : int
        T1s done in this kernel call.
    status : int
        ``STATUS_DONE``, or ``STATUS_WIDEN`` when cell A or B would need more than K
        slots (nothing of that T1 has been changed; widen and call again).
    """
    ea, eb = _find_short_edges(vertices, vertex_vertices, box, t1_length, l_min, skip_at)
    width = cell_vertices.shape[1]
    n_done = 0
    labels = np.empty(10, dtype=np.int64)
    pa = np.empty(2)
    pb = np.empty(2)
    for e in range(ea.shape[0]):
        a = ea[e]
        b = eb[e]
        if touched[a] or touched[b]:
            continue
        if not _t1_geometry(vertices, vertex_vertices, vertex_cells, cell_counts, box, a, b,
                            new_length, labels, pa, pb):  # fmt: skip
            continue
        if not _t1_keeps_areas(vertices, cell_vertices, cell_counts, box, a, b, labels, pa, pb):
            continue
        cell_a, cell_b = labels[2], labels[5]
        if cell_counts[cell_a] + 1 > width or cell_counts[cell_b] + 1 > width:
            return n_done, STATUS_WIDEN
        _t1_commit(vertices, vertex_vertices, vertex_cells, cell_vertices, cell_counts, a, b,
                   labels, pa, pb)  # fmt: skip
        touched[a] = True
        touched[b] = True
        n_done += 1
    return n_done, STATUS_DONE


@njit(cache=True)
def _t1_labels(vertex_vertices, vertex_cells, cell_counts, a, b, labels):
    """The labels of the T1 on edge (a, b) (module docstring) into ``labels`` (10,):
    ja, jb, A, P, Q, B, x_qa, x_ap, y_pb, y_bq.  False when the T1 is not allowed by the
    topology: the four cells not distinct, or P or Q with 3 sides."""
    ja = _slot(vertex_vertices[a], b)
    jb = _slot(vertex_vertices[b], a)
    cell_a = vertex_cells[a, ja]
    cell_p = vertex_cells[a, (ja + 1) % 3]
    cell_q = vertex_cells[a, (ja + 2) % 3]
    cell_b = vertex_cells[b, jb]
    if (
        cell_a == cell_b
        or cell_a == cell_p
        or cell_a == cell_q
        or cell_b == cell_p
        or cell_b == cell_q
        or cell_p == cell_q
    ):
        return False
    if cell_counts[cell_p] <= 3 or cell_counts[cell_q] <= 3:
        return False
    labels[0] = ja
    labels[1] = jb
    labels[2] = cell_a
    labels[3] = cell_p
    labels[4] = cell_q
    labels[5] = cell_b
    labels[6] = vertex_vertices[a, (ja + 1) % 3]
    labels[7] = vertex_vertices[a, (ja + 2) % 3]
    labels[8] = vertex_vertices[b, (jb + 1) % 3]
    labels[9] = vertex_vertices[b, (jb + 2) % 3]
    return True


@njit(cache=True)
def _t1_positions(vertices, box, a, b, labels, new_length, pa, pb):
    """New positions ``pa``, ``pb`` (wrapped into [0, box)) of the T1 on (a, b): the edge
    turned by +90 degrees about its midpoint and given the length ``new_length``; False
    when its direction is undefined (coincident ends and a degenerate neighbourhood)."""
    x_qa, x_ap, y_pb, y_bq = labels[6], labels[7], labels[8], labels[9]
    dx = _min_image(vertices[b, 0] - vertices[a, 0], box)
    dy = _min_image(vertices[b, 1] - vertices[a, 1], box)
    ell = math.sqrt(dx * dx + dy * dy)
    mx = vertices[a, 0] + 0.5 * dx
    my = vertices[a, 1] + 0.5 * dy
    if ell > 1e-12 * box:
        ux = -dy / ell
        uy = dx / ell
    else:
        # Coincident ends: point from P's side (x_ap, y_pb) to Q's side (x_qa, y_bq).
        ux = 0.0
        uy = 0.0
        for i in range(4):
            k = (x_qa, y_bq, x_ap, y_pb)[i]
            sign = 1.0 if i < 2 else -1.0
            ux += sign * _min_image(vertices[k, 0] - mx, box)
            uy += sign * _min_image(vertices[k, 1] - my, box)
        norm = math.sqrt(ux * ux + uy * uy)
        if norm == 0.0:
            return False
        ux /= norm
        uy /= norm
    half = 0.5 * new_length
    pa[0] = (mx - half * ux) % box
    pa[1] = (my - half * uy) % box
    pb[0] = (mx + half * ux) % box
    pb[1] = (my + half * uy) % box
    for k in range(2):  # (x % box) can round up to box itself
        if pa[k] >= box:
            pa[k] -= box
        if pb[k] >= box:
            pb[k] -= box
    return True


@njit(cache=True)
def _t1_geometry(vertices, vertex_vertices, vertex_cells, cell_counts, box, a, b, new_length,
                 labels, pa, pb):  # fmt: skip
    """:func:`_t1_labels` then :func:`_t1_positions`: False when the topology forbids the
    T1 on (a, b) or its direction is undefined."""
    if not _t1_labels(vertex_vertices, vertex_cells, cell_counts, a, b, labels):
        return False
    return _t1_positions(vertices, box, a, b, labels, new_length, pa, pb)


@njit(cache=True)
def _t1_keeps_areas(vertices, cell_vertices, cell_counts, box, a, b, labels, pa, pb):
    """Whether all four cells keep a signed area > 0 after the T1 (none turned inside
    out by the new vertex positions)."""
    cell_a, cell_p, cell_q, cell_b = labels[2], labels[3], labels[4], labels[5]
    args = (vertices, cell_vertices, cell_counts)
    return not (
        _area_after(*args, cell_p, box, b, -1, -1, a, pa, b, pb) <= 0.0
        or _area_after(*args, cell_q, box, a, -1, -1, a, pa, b, pb) <= 0.0
        or _area_after(*args, cell_a, box, -1, a, b, a, pa, b, pb) <= 0.0
        or _area_after(*args, cell_b, box, -1, b, a, a, pa, b, pb) <= 0.0
    )


@njit(cache=True)
def _t1_commit(
    vertices, vertex_vertices, vertex_cells, cell_vertices, cell_counts, a, b, labels, pa, pb
):
    """Do the T1 on (a, b): move a, b to pa, pb and reconnect (module docstring); the
    caller has checked that cells A and B have a free slot."""
    cell_a, cell_p, cell_q, cell_b = labels[2], labels[3], labels[4], labels[5]
    x_qa, x_ap, y_pb, y_bq = labels[6], labels[7], labels[8], labels[9]
    vertices[a, 0] = pa[0]
    vertices[a, 1] = pa[1]
    vertices[b, 0] = pb[0]
    vertices[b, 1] = pb[1]

    # Links and cells of a and b.
    vertex_cells[a, 0] = cell_a
    vertex_cells[a, 1] = cell_p
    vertex_cells[a, 2] = cell_b
    vertex_vertices[a, 0] = y_pb
    vertex_vertices[a, 1] = b
    vertex_vertices[a, 2] = x_ap
    vertex_cells[b, 0] = cell_a
    vertex_cells[b, 1] = cell_b
    vertex_cells[b, 2] = cell_q
    vertex_vertices[b, 0] = y_bq
    vertex_vertices[b, 1] = x_qa
    vertex_vertices[b, 2] = a
    vertex_vertices[x_qa, _slot(vertex_vertices[x_qa], a)] = b
    vertex_vertices[y_pb, _slot(vertex_vertices[y_pb], b)] = a

    # Cell loops.
    _loop_remove(cell_vertices, cell_counts, cell_p, b)
    _loop_remove(cell_vertices, cell_counts, cell_q, a)
    _loop_insert_after(cell_vertices, cell_counts, cell_a, a, b)
    _loop_insert_after(cell_vertices, cell_counts, cell_b, b, a)


# ------------------------------------------------------------ reversible T1 (Monte Carlo)


@njit(cache=True)
def _shape_after(vertices, cell_vertices, cell_counts, c, box, skip, after, ins, a, pa, b, pb):
    """(area, perimeter) of cell ``c`` after a T1: its loop without ``skip`` (-1: none),
    with ``ins`` right after ``after`` (-1: none), and a, b at the positions ``pa``, ``pb``
    (all -1: the cell as it is)."""
    area = 0.0
    per = 0.0
    x0 = 0.0
    y0 = 0.0
    px = 0.0
    py = 0.0
    first = True
    n = cell_counts[c]
    for m in range(n):
        v = cell_vertices[c, m]
        if v == skip:
            continue
        for w in (v, ins):
            if w == ins and v != after:
                continue
            if w == a:
                wx, wy = pa[0], pa[1]
            elif w == b:
                wx, wy = pb[0], pb[1]
            else:
                wx, wy = vertices[w, 0], vertices[w, 1]
            if first:
                x0 = wx
                y0 = wy
                first = False
                continue
            qx = _min_image(wx - x0, box)
            qy = _min_image(wy - y0, box)
            area += px * qy - qx * py
            per += math.sqrt((qx - px) ** 2 + (qy - py) ** 2)
            px = qx
            py = qy
    per += math.sqrt(px * px + py * py)  # the closing edge, back to the first vertex
    return 0.5 * area, per


@njit(cache=True)
def _dist(vertices, v, x, y, box):
    """Minimum-image distance from vertex v to the point (x, y)."""
    dx = _min_image(vertices[v, 0] - x, box)
    dy = _min_image(vertices[v, 1] - y, box)
    return math.sqrt(dx * dx + dy * dy)


@njit(cache=True)
def _t1_energy_change(vertices, cell_vertices, cell_counts, types, box, ka, a0, p0, gamma0,
                      a, b, labels, pa, pb):  # fmt: skip
    """E(after) - E(before) of the T1 on (a, b) with new positions pa, pb (paper eq. 1);
    +inf when one of the four cells would get a signed area <= 0 (the refusal of
    :func:`_t1_keeps_areas`, from the same shapes).

    Only cells A, B, P, Q change shape, and only the five edges at a and b change length
    or the cells they separate: (a, b) separates P|Q before and A|B after, and the four
    outer edges keep their cells (Q|A, A|P, P|B, B|Q) while x_qa moves from a to b and
    y_pb from b to a.
    """
    cell_a, cell_p, cell_q, cell_b = labels[2], labels[3], labels[4], labels[5]
    x_qa, x_ap, y_pb, y_bq = labels[6], labels[7], labels[8], labels[9]
    args = (vertices, cell_vertices, cell_counts)
    d_quad = 0.0
    for k in range(4):
        c = (cell_a, cell_p, cell_q, cell_b)[k]
        skip = (-1, b, a, -1)[k]
        after = (a, -1, -1, b)[k]
        ins = (b, -1, -1, a)[k]
        ar0, pe0 = _shape_after(*args, c, box, -1, -1, -1, -1, pa, -1, pb)
        ar1, pe1 = _shape_after(*args, c, box, skip, after, ins, a, pa, b, pb)
        if ar1 <= 0.0:
            return math.inf
        d_quad += ka * ((ar1 - a0) ** 2 - (ar0 - a0) ** 2) + (pe1 - p0) ** 2 - (pe0 - p0) ** 2
    if gamma0 == 0.0:
        return d_quad
    ta, tp, tq, tb = types[cell_a], types[cell_p], types[cell_q], types[cell_b]
    xa, ya, xb, yb = vertices[a, 0], vertices[a, 1], vertices[b, 0], vertices[b, 1]
    ell = _dist(vertices, b, xa, ya, box)
    d_line = ell * ((ta != tb) - (tp != tq))
    if tq != ta:
        d_line += _dist(vertices, x_qa, pb[0], pb[1], box) - _dist(vertices, x_qa, xa, ya, box)
    if ta != tp:
        d_line += _dist(vertices, x_ap, pa[0], pa[1], box) - _dist(vertices, x_ap, xa, ya, box)
    if tp != tb:
        d_line += _dist(vertices, y_pb, pa[0], pa[1], box) - _dist(vertices, y_pb, xb, yb, box)
    if tb != tq:
        d_line += _dist(vertices, y_bq, pb[0], pb[1], box) - _dist(vertices, y_bq, xb, yb, box)
    return d_quad + gamma0 * d_line


@njit(cache=True)
def _t1_metropolis(
    n_attempts,
    first,
    vertices,
    vertex_vertices,
    vertex_cells,
    cell_vertices,
    cell_counts,
    types,
    box,
    ka,
    a0,
    p0,
    gamma0,
    kt,
    t1_length,
    state,
    pending,
    out,
):
    """Attempts ``first`` .. ``n_attempts - 1`` of the reversible T1 move, in place.

    Each attempt draws two uniforms from the xoshiro256** ``state``: the first picks one
    of the 3 V half-edges (a, j), so each of the 3 V / 2 edges {a, b} with probability
    2 / (3 V); the second decides.  An edge shorter than ``t1_length`` is turned by +90
    degrees about its midpoint *keeping its length* (:func:`_t1_positions`) and the move
    is accepted with probability min(1, exp(-dE / kT)); a longer edge, or a T1 that the
    topology or the areas forbid (:func:`_t1_labels`, :func:`_t1_keeps_areas`), is no
    move.  Detailed balance for exp(-E / kT) over networks (docs/vertex.md): the same
    edge, still as short, is proposed with the same probability from the new network, and
    turning it again gives back the old network with a and b exchanged (a rotation by 180
    degrees), which is the same network up to the labels of two vertices; the map moves
    two vertices rigidly (Jacobian 1); what forbids the move forbids its reverse.

    ``pending`` (3,) float64: when ``pending[0]`` is 1 the first attempt uses the draws
    ``pending[1:]`` instead of new ones (set on return when cell A or B needs a wider
    ``cell_vertices``; the caller widens it and calls again from ``out[1]``).

    ``out`` (3,) int64 on return: T1s done, the next attempt, status (STATUS_DONE or
    STATUS_WIDEN).
    """
    nv = vertices.shape[0]
    width = cell_vertices.shape[1]
    labels = np.empty(10, dtype=np.int64)
    pa = np.empty(2)
    pb = np.empty(2)
    n_done = 0
    for attempt in range(first, n_attempts):
        if pending[0] == 1.0:
            u_pick = pending[1]
            u_test = pending[2]
            pending[0] = 0.0
        else:
            u_pick = _uniform_co(state)
            u_test = _uniform_co(state)
        h = min(int(u_pick * 3 * nv), 3 * nv - 1)
        a = h // 3
        b = vertex_vertices[a, h % 3]
        ell = _dist(vertices, b, vertices[a, 0], vertices[a, 1], box)
        if not ell < t1_length or ell <= 1e-12 * box:
            continue
        if not _t1_geometry(vertices, vertex_vertices, vertex_cells, cell_counts, box, a, b,
                            ell, labels, pa, pb):  # fmt: skip
            continue
        # +inf (never accepted) where a cell would be turned inside out
        de = _t1_energy_change(vertices, cell_vertices, cell_counts, types, box, ka, a0, p0,
                               gamma0, a, b, labels, pa, pb)  # fmt: skip
        if not (de <= 0.0 or u_test < math.exp(-de / kt)):
            continue
        if cell_counts[labels[2]] + 1 > width or cell_counts[labels[5]] + 1 > width:
            pending[0] = 1.0
            pending[1] = u_pick
            pending[2] = u_test
            out[0] = n_done
            out[1] = attempt
            out[2] = STATUS_WIDEN
            return
        _t1_commit(vertices, vertex_vertices, vertex_cells, cell_vertices, cell_counts, a, b,
                   labels, pa, pb)  # fmt: skip
        n_done += 1
    out[0] = n_done
    out[1] = n_attempts
    out[2] = STATUS_DONE

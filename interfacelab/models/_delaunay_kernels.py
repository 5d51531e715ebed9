"""Numba kernels that keep a periodic Delaunay triangulation Delaunay (no validation, no I/O).

Storage is that of :mod:`interfacelab.models.triangulation`: ``triangles`` (T, 3) int64
counter-clockwise cell indices, ``tri_nbr`` (T, 3) int64 with ``tri_nbr[t, j]`` the
triangle across the edge ``(triangles[t, j+1], triangles[t, j+2])`` (indices mod 3)
opposite corner ``j``.  Positions are (N, 2) float64; all displacements are minimum
images in the square box of side ``box``, valid while every quad of two triangles is
much smaller than half the box.

Edges are addressed as ``e = 3 t + j`` (the edge of ``t`` opposite its corner ``j``).
:func:`_repair` is Lawson's algorithm: one scan tests every edge once with the in-circle
predicate and pushes the failing ones on ``stack``; each popped edge that still fails is
flipped when its quad is convex, and the four outer edges of the quad are pushed.
``in_stack`` (3 T,) uint8 marks the edges on the stack so that none is pushed twice;
it is all zero again whenever a kernel returns.

Predicates, with a, b the displacements of two corners from the third (o) of a
counter-clockwise triangle and c that of a fourth point:

* orientation ``a x b``; a triangle is inverted or degenerate when
  ``a x b <= ORIENT_TOL (|a|^2 + |b|^2)``;
* in-circle ``D = -det[[a_x, a_y, |a|^2], [b_x, b_y, |b|^2], [c_x, c_y, |c|^2]]``, > 0 when
  c is strictly inside the circumcircle of (o, a, b) (the 4 x 4 lifted determinant with
  o at the origin); an edge fails only when ``D > INCIRCLE_TOL (|a|^2 |b|^2 + |b|^2 |c|^2
  + |c|^2 |a|^2)``, so that (near-)cocircular quads, e.g. the squares of an exact square
  lattice, are left alone instead of flipped back and forth by round-off.

:func:`_repair_path` wraps it for a time step: when a point jumped across an edge (an
inverted triangle, which flips cannot undo), the few points concerned are put back and
replayed from their previous positions in fractions of the step, with local Lawson
passes, so that the flips happen in the order of a continuous motion.

Status codes returned by the kernels are the ``STATUS_*`` constants below.
"""

import numpy as np
from numba import njit, prange

#: Relative tolerance of the in-circle test (see the module docstring).
INCIRCLE_TOL = 1e-11
#: Relative tolerance below which a triangle counts as inverted or degenerate.
ORIENT_TOL = 1e-12

STATUS_OK = 0
#: A triangle has non-positive (or degenerate) orientation: the points moved too far.
STATUS_INVERTED = 1
#: A non-Delaunay edge remains whose quad is not convex, so it cannot be flipped.
STATUS_NONCONVEX = 2
#: ``tri_nbr`` does not match ``triangles`` (or the torus is too small for minimum image).
STATUS_CORRUPT = 3
#: More flips than ``max_flips`` were needed.
STATUS_MAX_FLIPS = 4


@njit(cache=True, inline="always")
def _next(j):
    return j + 1 if j < 2 else 0


@njit(cache=True, inline="always")
def _wrap(d, box, inv_box):
    """Minimum image of a coordinate difference."""
    return d - box * np.rint(d * inv_box)


@njit(cache=True, inline="always")
def _incircle_rel(ax, ay, bx, by, cx, cy):
    """In-circle determinant D and its tolerance for c against the triangle (0, a, b).

    D > 0 when c lies inside the circumcircle of the counter-clockwise triangle with
    corners 0, a and b (all displacements from the same origin corner).
    """
    la = ax * ax + ay * ay
    lb = bx * bx + by * by
    lc = cx * cx + cy * cy
    det = -(la * (bx * cy - by * cx) - lb * (ax * cy - ay * cx) + lc * (ax * by - ay * bx))
    return det, INCIRCLE_TOL * (la * lb + lb * lc + lc * la)


@njit(cache=True)
def _incircle(positions, box, i, j, k, m):
    """In-circle determinant of point ``m`` against the CCW triangle (i, j, k), and its tolerance.

    Minimum-image displacements from ``i``; D > tolerance means ``m`` is inside.
    """
    inv_box = 1.0 / box
    x0 = positions[i, 0]
    y0 = positions[i, 1]
    ax = _wrap(positions[j, 0] - x0, box, inv_box)
    ay = _wrap(positions[j, 1] - y0, box, inv_box)
    bx = _wrap(positions[k, 0] - x0, box, inv_box)
    by = _wrap(positions[k, 1] - y0, box, inv_box)
    cx = _wrap(positions[m, 0] - x0, box, inv_box)
    cy = _wrap(positions[m, 1] - y0, box, inv_box)
    return _incircle_rel(ax, ay, bx, by, cx, cy)


@njit(cache=True, inline="always")
def _opposite(triangles, tri_nbr, t, j, u):
    """Corner k of ``u`` off the edge it shares with ``t`` (opposite t's corner j); -1 if none."""
    j1 = _next(j)
    q = triangles[t, j1]
    r = triangles[t, _next(j1)]
    for k in range(3):
        k1 = _next(k)
        if tri_nbr[u, k] == t and triangles[u, k1] == r and triangles[u, _next(k1)] == q:
            return k
    return -1


@njit(cache=True, inline="always")
def _slot(triangles, tri_nbr, a, t, v0, v1):
    """Slot m of triangle ``a`` that links to ``t`` across its edge (v0, v1); -1 if none."""
    for m in range(3):
        m1 = _next(m)
        if tri_nbr[a, m] == t and triangles[a, m1] == v0 and triangles[a, _next(m1)] == v1:
            return m
    return -1


@njit(cache=True)
def _flip(triangles, tri_nbr, t, j, u, k):
    """Flip the edge shared by ``t`` (opposite its corner j) and ``u`` (opposite its corner k).

    With t = (p, q, r) from corner j and u = (s, r, q) from corner k, the quad p, q, s, r
    becomes t = (p, q, s) and u = (p, s, r), both counter-clockwise when the quad is convex.
    The outer neighbours keep their triangles except those across (r, p), which now see
    ``u``, and across (q, s), which now see ``t``.  Returns a status code (0 or
    ``STATUS_CORRUPT``, in which case nothing was changed).
    """
    j1 = _next(j)
    j2 = _next(j1)
    k1 = _next(k)
    k2 = _next(k1)
    p = triangles[t, j]
    q = triangles[t, j1]
    r = triangles[t, j2]
    s = triangles[u, k]
    nb_rp = tri_nbr[t, j1]
    nb_pq = tri_nbr[t, j2]
    nb_qs = tri_nbr[u, k1]
    nb_sr = tri_nbr[u, k2]
    m_rp = _slot(triangles, tri_nbr, nb_rp, t, p, r)
    m_qs = _slot(triangles, tri_nbr, nb_qs, u, s, q)
    if m_rp < 0 or m_qs < 0:
        return STATUS_CORRUPT
    triangles[t, 0] = p
    triangles[t, 1] = q
    triangles[t, 2] = s
    tri_nbr[t, 0] = nb_qs
    tri_nbr[t, 1] = u
    tri_nbr[t, 2] = nb_pq
    triangles[u, 0] = p
    triangles[u, 1] = s
    triangles[u, 2] = r
    tri_nbr[u, 0] = nb_sr
    tri_nbr[u, 1] = nb_rp
    tri_nbr[u, 2] = t
    tri_nbr[nb_rp, m_rp] = u
    tri_nbr[nb_qs, m_qs] = t
    return STATUS_OK


@njit(cache=True, inline="always")
def _push(stack, in_stack, top, e):
    if in_stack[e] == 0:
        in_stack[e] = 1
        stack[top] = e
        top += 1
    return top


@njit(cache=True, inline="always")
def _drain(stack, in_stack, top):
    for i in range(top):
        in_stack[stack[i]] = 0


@njit(cache=True, parallel=True)
def _scan_flags(positions, box, triangles, tri_nbr, flags):
    """Parallel part of :func:`_scan`: test every triangle and edge, write flags only.

    ``flags[3 t] = 2`` marks an inverted or degenerate triangle ``t``; otherwise
    ``flags[3 t + j] = 1`` marks its edge ``j`` as failing the in-circle test (each edge
    tested once, from its lower-numbered triangle).  Each triangle writes only its own
    three entries, so the result does not depend on the number of threads.
    """
    inv_box = 1.0 / box
    for t in prange(triangles.shape[0]):
        i0 = triangles[t, 0]
        x0 = positions[i0, 0]
        y0 = positions[i0, 1]
        i1 = triangles[t, 1]
        i2 = triangles[t, 2]
        ax = _wrap(positions[i1, 0] - x0, box, inv_box)
        ay = _wrap(positions[i1, 1] - y0, box, inv_box)
        bx = _wrap(positions[i2, 0] - x0, box, inv_box)
        by = _wrap(positions[i2, 1] - y0, box, inv_box)
        if ax * by - ay * bx <= ORIENT_TOL * (ax * ax + ay * ay + bx * bx + by * by):
            flags[3 * t] = 2
            continue
        corner_sum = i0 + i1 + i2
        for j in range(3):
            u = tri_nbr[t, j]
            if u <= t:
                continue  # each edge once, from its lower-numbered triangle
            # Corner of u off the shared edge (links are checked when the edge is popped).
            s = triangles[u, 0] + triangles[u, 1] + triangles[u, 2] - (corner_sum - triangles[t, j])
            cx = _wrap(positions[s, 0] - x0, box, inv_box)
            cy = _wrap(positions[s, 1] - y0, box, inv_box)
            det, tol = _incircle_rel(ax, ay, bx, by, cx, cy)
            if det > tol:
                flags[3 * t + j] = 1


@njit(cache=True)
def _scan(positions, box, triangles, tri_nbr, stack, in_stack, moved, moved_flag):
    """Check every triangle's orientation and every edge once; push the failing edges.

    With an empty ``moved``, stops at the first inverted or degenerate triangle, clears
    ``in_stack`` and returns ``(0, 0, STATUS_INVERTED)``.  Otherwise the corners of every
    inverted triangle are appended to ``moved`` (flagged in ``moved_flag``) and the scan
    goes on, skipping the edges of inverted triangles.

    The tests run in parallel (:func:`_scan_flags`, flags kept in ``in_stack``, which is
    all zero on entry); the pushes then follow in triangle order, serially, so the stack
    is the same as a serial scan's.

    Returns ``(top, n_moved, status)``.  ``tri_nbr`` must be consistent with
    ``triangles`` (as it is after any of these kernels).
    """
    collect = moved.shape[0] > 0
    _scan_flags(positions, box, triangles, tri_nbr, in_stack)
    top = 0
    n_moved = 0
    for t in range(triangles.shape[0]):
        e = 3 * t
        if in_stack[e] == 2:
            in_stack[e] = 0
            if not collect:
                in_stack[:] = 0
                return 0, 0, STATUS_INVERTED
            for c in range(3):
                v = triangles[t, c]
                if moved_flag[v] == 0:
                    moved_flag[v] = 1
                    moved[n_moved] = v
                    n_moved += 1
            continue
        for j in range(3):
            if in_stack[e + j]:
                stack[top] = e + j  # in_stack[e + j] stays 1: the edge is on the stack
                top += 1
    return top, n_moved, STATUS_OK


@njit(cache=True)
def _process(positions, box, triangles, tri_nbr, stack, in_stack, top, max_flips, vert_tri):
    """Lawson's loop on the edges of ``stack[:top]``.

    ``vert_tri`` (N,) int64, one triangle incident on each point, is kept valid through
    the flips unless it is empty.  Returns ``(n_flips, n_skipped, status)``;
    ``n_skipped`` counts failing edges left unflipped because their quad was not convex.
    The stack is empty on return.
    """
    inv_box = 1.0 / box
    track = vert_tri.shape[0] > 0
    n_flips = 0
    n_skipped = 0
    while top > 0:
        top -= 1
        e = stack[top]
        in_stack[e] = 0
        t = e // 3
        j = e - 3 * t
        u = tri_nbr[t, j]
        k = _opposite(triangles, tri_nbr, t, j, u)
        if k < 0:
            _drain(stack, in_stack, top)
            return n_flips, n_skipped, STATUS_CORRUPT
        j1 = _next(j)
        p = triangles[t, j]
        q = triangles[t, j1]
        r = triangles[t, _next(j1)]
        s = triangles[u, k]
        if s == p:  # the two triangles meet twice: torus too small
            _drain(stack, in_stack, top)
            return n_flips, n_skipped, STATUS_CORRUPT
        x0 = positions[p, 0]
        y0 = positions[p, 1]
        qx = _wrap(positions[q, 0] - x0, box, inv_box)
        qy = _wrap(positions[q, 1] - y0, box, inv_box)
        rx = _wrap(positions[r, 0] - x0, box, inv_box)
        ry = _wrap(positions[r, 1] - y0, box, inv_box)
        sx = _wrap(positions[s, 0] - x0, box, inv_box)
        sy = _wrap(positions[s, 1] - y0, box, inv_box)
        det, tol = _incircle_rel(qx, qy, rx, ry, sx, sy)
        if det <= tol:
            continue
        # Convex quad p, q, s, r: the new triangles (p, q, s), (p, s, r) and the old ones
        # (p, q, r), (s, r, q) all positive (the old ones are, unless called out of turn).
        lq = qx * qx + qy * qy
        lr = rx * rx + ry * ry
        ls = sx * sx + sy * sy
        if (
            qx * sy - qy * sx <= ORIENT_TOL * (lq + ls)
            or sx * ry - sy * rx <= ORIENT_TOL * (ls + lr)
            or qx * ry - qy * rx <= ORIENT_TOL * (lq + lr)
            or (sx - qx) * (ry - qy) - (sy - qy) * (rx - qx) <= 0.0
        ):
            n_skipped += 1
            continue
        if n_flips >= max_flips:
            _drain(stack, in_stack, top)
            return n_flips, n_skipped, STATUS_MAX_FLIPS
        status = _flip(triangles, tri_nbr, t, j, u, k)
        if status != STATUS_OK:
            _drain(stack, in_stack, top)
            return n_flips, n_skipped, status
        n_flips += 1
        if track:
            vert_tri[p] = t
            vert_tri[q] = t
            vert_tri[s] = t
            vert_tri[r] = u
        # Now t = (p, q, s), u = (p, s, r): outer edges (q, s), (p, q), (s, r), (r, p).
        top = _push(stack, in_stack, top, 3 * t)
        top = _push(stack, in_stack, top, 3 * t + 2)
        top = _push(stack, in_stack, top, 3 * u)
        top = _push(stack, in_stack, top, 3 * u + 1)
    return n_flips, n_skipped, STATUS_OK


@njit(cache=True)
def _lawson(positions, box, triangles, tri_nbr, stack, in_stack, top, max_flips, vert_tri):
    """Flip until Delaunay, from a stack that holds every edge that may fail.

    Failing edges skipped for a non-convex quad are found again by a full rescan after
    the other flips.  Returns ``(n_flips, status)``; the stack is empty on return.
    """
    n_flips = 0
    while top > 0:
        flips, skipped, status = _process(
            positions, box, triangles, tri_nbr, stack, in_stack, top, max_flips - n_flips, vert_tri
        )
        n_flips += flips
        if status != STATUS_OK:
            return n_flips, status
        if skipped == 0:
            # Every edge changed since the stack was filled was tested after its last change.
            return n_flips, STATUS_OK
        if flips == 0:
            return n_flips, STATUS_NONCONVEX
        top, _, status = _scan(
            positions, box, triangles, tri_nbr, stack, in_stack, stack[:0], in_stack[:0]
        )
        if status != STATUS_OK:
            return n_flips, status
    return n_flips, STATUS_OK


@njit(cache=True)
def _repair(positions, box, triangles, tri_nbr, stack, in_stack, max_flips=-1):
    """Restore the Delaunay property in place after the points moved (Lawson's algorithm).

    Parameters
    ----------
    positions : (N, 2) float64 ndarray
    box : float
    triangles, tri_nbr : (T, 3) int64 ndarray
        Modified in place.
    stack : (3 T,) int64 ndarray
        Scratch.
    in_stack : (3 T,) uint8 ndarray
        Scratch, all zero on entry and on return.
    max_flips : int, optional
        Cap on the flips of this call; negative (default) means 10 N.

    Returns
    -------
    n_flips : int
        Flips done (also when the status is not OK).
    status : int
        ``STATUS_OK``, or the reason a rebuild is needed.  ``STATUS_INVERTED`` comes
        before any flip, so the triangulation is then unchanged; after any other non-OK
        status it is still a consistent triangulation of the torus, but not Delaunay.
    """
    cap = max_flips if max_flips >= 0 else 10 * positions.shape[0]
    top, _, status = _scan(
        positions, box, triangles, tri_nbr, stack, in_stack, stack[:0], in_stack[:0]
    )
    if status != STATUS_OK:
        return 0, status
    return _lawson(positions, box, triangles, tri_nbr, stack, in_stack, top, cap, stack[:0])


@njit(cache=True, inline="always")
def _corner_of(triangles, t, v):
    if triangles[t, 0] == v:
        return 0
    if triangles[t, 1] == v:
        return 1
    if triangles[t, 2] == v:
        return 2
    return -1


@njit(cache=True)
def _star_inverted(positions, box, triangles, tri_nbr, vert_tri, v):
    """First inverted or degenerate triangle around point v; -1 if none, -2 if the walk fails."""
    inv_box = 1.0 / box
    t0 = vert_tri[v]
    t = t0
    for _ in range(triangles.shape[0]):
        c = _corner_of(triangles, t, v)
        if c < 0:
            return -2
        i0 = triangles[t, 0]
        i1 = triangles[t, 1]
        i2 = triangles[t, 2]
        ax = _wrap(positions[i1, 0] - positions[i0, 0], box, inv_box)
        ay = _wrap(positions[i1, 1] - positions[i0, 1], box, inv_box)
        bx = _wrap(positions[i2, 0] - positions[i0, 0], box, inv_box)
        by = _wrap(positions[i2, 1] - positions[i0, 1], box, inv_box)
        if ax * by - ay * bx <= ORIENT_TOL * (ax * ax + ay * ay + bx * bx + by * by):
            return t
        t = tri_nbr[t, _next(_next(c))]  # across the edge (v, next corner)
        if t == t0:
            return -1
    return -2


@njit(cache=True)
def _push_star(triangles, tri_nbr, vert_tri, v, stack, in_stack, top):
    """Push the three edges of every triangle around point v (every quad that contains v)."""
    t0 = vert_tri[v]
    t = t0
    for _ in range(triangles.shape[0]):
        c = _corner_of(triangles, t, v)
        if c < 0:
            return top
        for j in range(3):
            top = _push(stack, in_stack, top, 3 * t + j)
        t = tri_nbr[t, _next(_next(c))]
        if t == t0:
            break
    return top


@njit(cache=True, inline="always")
def _copy_rows(src, dst):
    """dst[:, :] = src for (N, 2) arrays, without the aliasing copy of slice assignment."""
    for i in range(src.shape[0]):
        dst[i, 0] = src[i, 0]
        dst[i, 1] = src[i, 1]


@njit(cache=True, inline="always")
def _clear_moved(moved, moved_flag, n_moved):
    for i in range(n_moved):
        moved_flag[moved[i]] = 0


@njit(cache=True)
def _repair_path(
    previous,
    positions,
    box,
    triangles,
    tri_nbr,
    stack,
    in_stack,
    work,
    vert_tri,
    moved,
    moved_flag,
    max_flips,
    max_halvings,
):
    """Repair after a move from ``previous`` (triangulation Delaunay there) to ``positions``.

    The common path is :func:`_repair`.  When triangles are inverted (a point jumped
    across an edge before the flip that a continuous motion would have made first), the
    points at their corners, and any more needed so that no triangle is inverted, are
    put back at their previous positions (the set ``moved``); the triangulation is made
    Delaunay for these positions, and the moved points are then replayed along their
    minimum-image displacements in fractions of the step, halving the fraction after an
    attempt that inverts a triangle around them (at most ``max_halvings`` times in a row)
    and doubling it after a success, with a local Lawson pass (the edges around the moved
    points) after each fraction.  Only the triangles around the moved points are tested
    for inversion during the replay, since only they change.

    Parameters
    ----------
    previous : (N, 2) float64 ndarray
        Positions for which the triangulation is Delaunay; overwritten with ``positions``
        on success.
    positions : (N, 2) float64 ndarray
    box : float
    triangles, tri_nbr, stack, in_stack
        As for :func:`_repair`.
    work : (N, 2) float64 ndarray
        Scratch for the intermediate positions.
    vert_tri, moved : (N,) int64 ndarray
        Scratch.
    moved_flag : (N,) uint8 ndarray
        Scratch, all zero on entry and on return.
    max_flips : int
        Cap on the flips of each Lawson pass.
    max_halvings : int
        Smallest fraction of the step tried is 2 ** -max_halvings; 0 gives up at once.

    Returns
    -------
    n_flips : int
        Flips done, over all fractions.
    status : int
        ``STATUS_OK``, or the status of the attempt that failed (then the triangulation
        is a consistent triangulation of the torus, not necessarily Delaunay).
    n_steps : int
        Number of fractions replayed (0 when the direct repair succeeded).
    """
    inv_box = 1.0 / box
    top, n_moved, status = _scan(
        positions, box, triangles, tri_nbr, stack, in_stack, moved, moved_flag
    )
    if n_moved == 0:
        n_flips, status = _lawson(
            positions, box, triangles, tri_nbr, stack, in_stack, top, max_flips, stack[:0]
        )
        if status == STATUS_OK:
            _copy_rows(positions, previous)
        return n_flips, status, 0
    if max_halvings <= 0:
        _drain(stack, in_stack, top)
        _clear_moved(moved, moved_flag, n_moved)
        return 0, STATUS_INVERTED, 0

    # Put the corners of inverted triangles back, and more until nothing is inverted.
    for t in range(triangles.shape[0]):
        for c in range(3):
            vert_tri[triangles[t, c]] = t
    _copy_rows(positions, work)
    for i in range(n_moved):
        v = moved[i]
        work[v, 0] = previous[v, 0]
        work[v, 1] = previous[v, 1]
    i = 0
    while i < n_moved:
        v = moved[i]
        while True:
            t = _star_inverted(work, box, triangles, tri_nbr, vert_tri, v)
            if t == -1:
                break
            added = 0
            if t >= 0:
                for c in range(3):
                    w = triangles[t, c]
                    if moved_flag[w] == 0:
                        moved_flag[w] = 1
                        moved[n_moved] = w
                        n_moved += 1
                        work[w, 0] = previous[w, 0]
                        work[w, 1] = previous[w, 1]
                        added += 1
            if added == 0:  # inverted at the previous positions, or a broken walk
                _drain(stack, in_stack, top)
                _clear_moved(moved, moved_flag, n_moved)
                return 0, STATUS_INVERTED if t >= 0 else STATUS_CORRUPT, 0
        i += 1

    # Delaunay for ``work``: edges failing away from the moved points are on the stack
    # already (same geometry as in the scan); add every edge around them.
    for i in range(n_moved):
        top = _push_star(triangles, tri_nbr, vert_tri, moved[i], stack, in_stack, top)
    n_flips, status = _lawson(
        work, box, triangles, tri_nbr, stack, in_stack, top, max_flips, vert_tri
    )
    if status != STATUS_OK:
        _clear_moved(moved, moved_flag, n_moved)
        return n_flips, status, 0

    # Replay the moved points.
    min_step = 0.5**max_halvings
    done = 0.0
    step = 0.5
    n_steps = 0
    while done < 1.0:
        target = done + step
        last = target > 1.0 - 1e-9
        for i in range(n_moved):
            v = moved[i]
            for c in range(2):
                if last:
                    work[v, c] = positions[v, c]
                else:
                    d = _wrap(positions[v, c] - previous[v, c], box, inv_box)
                    work[v, c] = previous[v, c] + target * d
        n_steps += 1
        bad = -1
        for i in range(n_moved):
            bad = _star_inverted(work, box, triangles, tri_nbr, vert_tri, moved[i])
            if bad != -1:
                break
        if bad != -1:
            if bad == -2 or step <= min_step:
                _clear_moved(moved, moved_flag, n_moved)
                return n_flips, STATUS_CORRUPT if bad == -2 else STATUS_INVERTED, n_steps
            step *= 0.5
            for i in range(n_moved):  # back to the positions reached so far
                v = moved[i]
                for c in range(2):
                    d = _wrap(positions[v, c] - previous[v, c], box, inv_box)
                    work[v, c] = previous[v, c] + done * d
            continue
        top = 0
        for i in range(n_moved):
            top = _push_star(triangles, tri_nbr, vert_tri, moved[i], stack, in_stack, top)
        flips, status = _lawson(
            work, box, triangles, tri_nbr, stack, in_stack, top, max_flips, vert_tri
        )
        n_flips += flips
        if status != STATUS_OK:
            _clear_moved(moved, moved_flag, n_moved)
            return n_flips, status, n_steps
        done = 1.0 if last else target
        step = min(2.0 * step, 1.0)
    _clear_moved(moved, moved_flag, n_moved)
    _copy_rows(positions, previous)
    return n_flips, STATUS_OK, n_steps


@njit(cache=True)
def _check(positions, box, triangles, tri_nbr):
    """Full check: (n_inverted triangles, n_failing edges, n_broken links).

    Every edge is tested from both sides; a failing edge counts once per side.
    """
    inv_box = 1.0 / box
    n_inverted = 0
    n_failing = 0
    n_broken = 0
    n_tri = triangles.shape[0]
    for t in range(n_tri):
        i0 = triangles[t, 0]
        x0 = positions[i0, 0]
        y0 = positions[i0, 1]
        i1 = triangles[t, 1]
        i2 = triangles[t, 2]
        ax = _wrap(positions[i1, 0] - x0, box, inv_box)
        ay = _wrap(positions[i1, 1] - y0, box, inv_box)
        bx = _wrap(positions[i2, 0] - x0, box, inv_box)
        by = _wrap(positions[i2, 1] - y0, box, inv_box)
        if ax * by - ay * bx <= ORIENT_TOL * (ax * ax + ay * ay + bx * bx + by * by):
            n_inverted += 1
        for j in range(3):
            u = tri_nbr[t, j]
            if u < 0 or u >= n_tri or u == t:
                n_broken += 1
                continue
            k = _opposite(triangles, tri_nbr, t, j, u)
            if k < 0:
                n_broken += 1
                continue
            s = triangles[u, k]
            cx = _wrap(positions[s, 0] - x0, box, inv_box)
            cy = _wrap(positions[s, 1] - y0, box, inv_box)
            det, tol = _incircle_rel(ax, ay, bx, by, cx, cy)
            if det > tol:
                n_failing += 1
    return n_inverted, n_failing, n_broken


@njit(cache=True)
def _count_broken_links(triangles, tri_nbr, n_points):
    """Number of (triangle, corner) slots whose index or neighbour link is invalid."""
    n_tri = triangles.shape[0]
    n_broken = 0
    for t in range(n_tri):
        for j in range(3):
            v = triangles[t, j]
            u = tri_nbr[t, j]
            if v < 0 or v >= n_points or u < 0 or u >= n_tri or u == t:
                n_broken += 1
            elif _opposite(triangles, tri_nbr, t, j, u) < 0:
                n_broken += 1
    return n_broken


def _scratch(n_points, n_triangles):
    """Scratch arrays for :func:`_repair_path` (allocated once, by the caller).

    Returns ``stack, in_stack, work, vert_tri, moved, moved_flag``; the first two are
    those of :func:`_repair`.
    """
    return (
        np.empty(3 * n_triangles, dtype=np.int64),
        np.zeros(3 * n_triangles, dtype=np.uint8),
        np.empty((n_points, 2), dtype=np.float64),
        np.empty(n_points, dtype=np.int64),
        np.empty(n_points, dtype=np.int64),
        np.zeros(n_points, dtype=np.uint8),
    )

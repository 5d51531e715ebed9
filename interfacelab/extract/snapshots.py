"""Interfaces from Voronoi snapshots: heterotypic Voronoi edges walked into loops.

A cell's shape is its Voronoi cell; the interface is the set of *heterotypic* Voronoi edges,
between cells of different type.  The Voronoi edge dual to the Delaunay edge ``(a, b)``
joins the circumcentres of the two Delaunay triangles that share ``(a, b)``, so the edges are
walked on the triangles: triangle index = Voronoi vertex.

Rules (fixed; the tests rely on them)
-------------------------------------
Orientation
    Every heterotypic edge is directed so that the type-0 cell lies on its left.  With two
    cell types a Delaunay triangle has either no heterotypic edge or exactly two, one in and
    one out, so the directed edges split into disjoint closed loops and the walk never has a
    choice to make.
Four-fold vertices
    Four cells on a common circle (a four-fold Voronoi vertex, types A A B B around it) are
    split by the triangulation into two triangles whose circumcentres coincide; the
    heterotypic edge between them has length ~0 and is kept as an edge of the loop (these are
    the "short edges" of paper Fig. 5 inset).  When the types alternate around the vertex
    (A B A B) the diagonal that the triangulation chose (a zero-length homotypic edge)
    decides which type is connected through the vertex; the heterotypic loops then pass the
    vertex twice, through two different triangles, and never share a node.  Either way the
    walk is determined by the triangulation alone; no angle rule is needed.
Classification
    Each loop is unwrapped step by step (minimum image) and its winding numbers
    ``(w_x, w_y)`` are the net displacement over L.  ``(0, 0)``: an *island* (a closed loop
    around a pocket of one type inside the other), ignored and counted, with the type it
    encloses (from the sign of its area).  ``(0, +-1)``: an interface.  Anything else (a
    loop winding around x, or not exactly one loop of each sign) means the frame is not in
    the strip geometry and is reported as not traceable.
Labelling
    Interface 0 is the loop with ``w_y = -1``: type 0 lies on its +x side (the left edge of
    the type-0 strip; near x = 0 = L when type 0 starts at x < L/2).  Interface 1 has
    ``w_y = +1``: type 0 on its -x side (near x = L/2).  The label is topological, so it
    never swaps between frames however far the strip drifts.  Both are stored walking in
    +y (interface 0 is reversed).
Single-valued profile (``profile="first-crossing"``, default)
    A vertex ``j`` is kept iff its unwrapped ``y_j`` exceeds every ``y`` of the ``m`` loop
    vertices before it (the loop of ``m`` vertices continued periodically): the
    profile is ``x`` where the interface *first reaches* each height walking in +y.  This is
    independent of where the loop starts, periodic, and strictly increasing in ``y``.
    Vertices within ``1e-9 L`` of the running maximum are merged (dropped).  A *fold*
    (overhang) is a maximal run of dropped vertices; its depth is how far ``y`` falls below
    the running maximum, and runs deeper than ``fold_tol`` (default 0.05 cell, the paper's
    short-edge scale) are counted in ``n_folds``: shallower ones are sub-cell noise, such as
    a nearly horizontal edge tilted slightly back, and are only seen in ``max_fold_depth``.
    ``profile="sort"`` instead keeps every vertex, sorted by wrapped ``y`` (equal ``y``
    merged by averaging ``x``), which mixes the branches of a fold.
Storage
    Profiles are stored as ``(y, x)`` with ``y`` strictly increasing in ``[0, L)`` (period
    L); ``x`` is continuous (unwrapped), shifted by a multiple of L so that the profile's mean
    ``x`` (averaged over ``y``) lies in ``[-L/2, L/2)`` for interface 0 and in ``[0, L)`` for
    interface 1.  :func:`extract_voronoi_frames` then shifts later frames by multiples of L
    so that each interface's mean ``x`` moves continuously in time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from interfacelab.data import InterfaceData, offsets_from_counts
from interfacelab.errors import InputError
from interfacelab.validation import require_positive

__all__ = [
    "PROFILE_RULES",
    "TraceError",
    "VoronoiInterfaces",
    "extract_voronoi_frames",
    "trace_voronoi_interfaces",
]

PROFILE_RULES = ("first-crossing", "sort")
ON_ERROR = ("report", "raise")

#: Vertices this close (times L) above the running maximum of y are merged, not kept.
_MERGE_REL = 1e-9


class TraceError(InputError):
    """A frame whose heterotypic edges do not form the two interfaces of the strip geometry."""


@dataclass(frozen=True)
class VoronoiInterfaces:
    """The two interfaces of one Voronoi snapshot (see the module docstring for the rules).

    Attributes
    ----------
    polylines : list of (m, 2) float64 ndarray
        Per interface, the single-valued profile ``(y, x)``: Voronoi vertices with ``y``
        strictly increasing in ``[0, L)``, ``x`` unwrapped; a periodic interface of period L.
    interface_index : (2,) int64 ndarray
        ``[0, 1]``: interface 0 has type 0 on its +x side (near x = 0 = L in the initial
        strips), interface 1 has type 0 on its -x side (near x = L/2).
    short_edge_fraction : (2,) float64 ndarray
        Fraction of the interface's heterotypic edges shorter than ``short_edge``.
    n_folds : (2,) int64 ndarray
        Overhangs deeper than ``fold_tol``: runs of vertices where the loop ran backwards in y
        and that the profile dropped.
    edge_lengths : list of (n_edges,) float64 ndarray
        Per interface, the lengths of all its heterotypic edges, in walking order (+y).
    loops : list of (n_edges, 2) float64 ndarray
        Per interface, every vertex of the loop ``(y, x)`` in walking order, unwrapped (y
        rises by L over the loop, which closes on its first vertex shifted by ``(L, 0)``),
        with the same x shift as the profile.  For overlays and fold inspection.
    max_fold_depth : (2,) float64 ndarray
        Depth of the deepest backward run of each interface (0 if none).
    n_dropped : (2,) int64 ndarray
        Loop vertices not in the profile (``profile="first-crossing"``).
    mean_x : (2,) float64 ndarray
        Mean of the profile's x over y (periodic trapezoid rule), in the stored x convention.
    n_islands : int
        Closed heterotypic loops that do not wind around the box (ignored).
    island_types : (n_islands,) int64 ndarray
        The type of the cells each island loop encloses.
    box : float
        Side L of the box (the period of the polylines).
    """

    polylines: list[np.ndarray]
    interface_index: np.ndarray
    short_edge_fraction: np.ndarray
    n_folds: np.ndarray
    edge_lengths: list[np.ndarray]
    loops: list[np.ndarray]
    max_fold_depth: np.ndarray
    n_dropped: np.ndarray
    mean_x: np.ndarray
    n_islands: int
    island_types: np.ndarray
    box: float


# ---------------------------------------------------------------------------- validation


def _check_box(box) -> float:
    return require_positive("box", box)


def _check_types(types, n: int, *, name: str = "types", shape=None) -> np.ndarray:
    t = np.asarray(types)
    want = (n,) if shape is None else shape
    if t.ndim == 0 or t.shape not in ((n,), want):
        raise InputError(f"`{name}` must have shape {want}; got {t.shape}", option=name)
    if t.dtype == np.bool_ or not (
        np.issubdtype(t.dtype, np.integer)
        or (np.issubdtype(t.dtype, np.floating) and np.all(t == np.round(t)))
    ):
        raise InputError(f"`{name}` must hold integer cell types; got dtype {t.dtype}", option=name)
    t = t.astype(np.int64)
    bad = (t != 0) & (t != 1)
    if bad.any():
        raise InputError(
            f"`{name}` must hold cell types 0 and 1; got {int(t[bad].flat[0])}", option=name
        )
    return t


def _check_positions(positions, ndim: int) -> np.ndarray:
    shape = "(N, 2)" if ndim == 2 else "(F, N, 2)"
    try:
        p = np.asarray(positions, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"`positions` must be a real array of shape {shape}") from None
    if p.ndim != ndim or p.shape[-1] != 2:
        raise InputError(f"`positions` must have shape {shape}; got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise InputError("`positions` must be finite; got NaN or infinite coordinates")
    return p


def _check_triangulation(triangles, tri_nbr, n: int) -> tuple[np.ndarray, np.ndarray]:
    if (triangles is None) != (tri_nbr is None):
        raise InputError("`triangles` and `tri_nbr` must be given together")
    tri = np.asarray(triangles)
    nbr = np.asarray(tri_nbr)
    for name, a in (("triangles", tri), ("tri_nbr", nbr)):
        if a.shape != (2 * n, 3):
            raise InputError(f"`{name}` must have shape ({2 * n}, 3); got {a.shape}")
        if not np.issubdtype(a.dtype, np.integer):
            raise InputError(f"`{name}` must be integers; got dtype {a.dtype}")
    if tri.min() < 0 or tri.max() >= n or nbr.min() < 0 or nbr.max() >= 2 * n:
        raise InputError("`triangles` / `tri_nbr` hold indices out of range")
    return tri.astype(np.int64), nbr.astype(np.int64)


# ---------------------------------------------------------------------------- geometry


def _min_image(d: np.ndarray, box: float) -> np.ndarray:
    return d - box * np.round(d / box)


def _circumcentres(pos: np.ndarray, tri: np.ndarray, box: float) -> np.ndarray:
    """(T, 2) circumcentres (x, y) in [0, box) of triangles ``tri`` (minimum image)."""
    p0 = pos[tri[:, 0]]
    d1 = _min_image(pos[tri[:, 1]] - p0, box)
    d2 = _min_image(pos[tri[:, 2]] - p0, box)
    n1 = np.einsum("ij,ij->i", d1, d1)
    n2 = np.einsum("ij,ij->i", d2, d2)
    den = 2.0 * (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        cx = (d2[:, 1] * n1 - d1[:, 1] * n2) / den
        cy = (d1[:, 0] * n2 - d2[:, 0] * n1) / den
    c = p0 + np.column_stack([cx, cy])
    if not np.all(np.isfinite(c)):
        raise TraceError("a Delaunay triangle on the interface is degenerate (collinear cells)")
    return np.mod(c, box)


def _successors(tri: np.ndarray, nbr: np.ndarray, types: np.ndarray) -> np.ndarray:
    """(T,) next triangle along the directed heterotypic Voronoi edges (type 0 on the left).

    In the counter-clockwise triangle ``t`` the edge ``a -> b`` opposite corner ``j`` has ``t``
    on its left; the Voronoi edge from the neighbour ``u`` across it to ``t`` therefore has
    ``a`` on its left.  Keeping the half-edges with ``a`` of type 0 and ``b`` of type 1 gives
    each heterotypic Voronoi edge once, directed ``u -> t``.
    """
    a = tri[:, [1, 2, 0]]
    b = tri[:, [2, 0, 1]]
    t_idx, j_idx = np.nonzero((types[a] == 0) & (types[b] == 1))
    u = nbr[t_idx, j_idx]
    nxt = np.full(tri.shape[0], -1, dtype=np.int64)
    nxt[u] = t_idx
    if np.count_nonzero(nxt >= 0) != u.size:
        raise TraceError(
            "the triangulation is not valid: a triangle has two outgoing heterotypic edges"
        )
    return nxt


def _loops(nxt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    from interfacelab.extract import _snapshot_kernels as _k

    order, starts, status = _k._walk_loops(nxt)
    if status != _k.WALK_OK:
        raise TraceError(
            "the heterotypic edges do not close into loops (at triangle "
            f"{-status - 1}): the triangulation is not valid"
        )
    return order, starts


# ---------------------------------------------------------------------------- profiles


def _fold_runs(y: np.ndarray, running_max: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """Depth of every maximal (cyclic) run of dropped vertices."""
    if keep.all():
        return np.zeros(0)
    r = int(np.argmax(keep))  # a kept vertex exists: the first maximum of y
    dropped = ~np.roll(keep, -r)
    depth = np.roll(running_max - y, -r)
    start = dropped.copy()
    start[1:] &= ~dropped[:-1]
    run = np.cumsum(start) - 1
    out = np.zeros(int(start.sum()))
    np.maximum.at(out, run[dropped], depth[dropped])
    return out


def _single_valued(x: np.ndarray, y: np.ndarray, box: float, rule: str):
    """Profile ``(y, x)`` sorted in [0, box) from an unwrapped loop walked in +y.

    Returns ``(y_profile, x_profile, fold_depths, n_dropped)``.
    """
    m = y.size
    eps = _MERGE_REL * box
    running = np.maximum.accumulate(np.concatenate([y - box, y]))[m - 1 : 2 * m - 1]
    keep = y > running + eps
    depths = _fold_runs(y, running, keep)
    if rule == "first-crossing":
        yp, xp = y[keep], x[keep]
        n_dropped = int(m - yp.size)
        yw = np.mod(yp, box)
        yw[yw >= box] -= box
        i0 = int(np.argmin(yw))
        yw, xw = np.roll(yw, -i0), np.roll(xp, -i0)
    else:
        n_dropped = 0
        yw = np.mod(y, box)
        yw[yw >= box] -= box
        order = np.argsort(yw, kind="stable")
        yw, xw = yw[order], x[order]
        new = np.ones(m, dtype=bool)
        new[1:] = np.diff(yw) > eps
        group = np.cumsum(new) - 1
        counts = np.bincount(group)
        xw = np.bincount(group, weights=xw) / counts
        yw = yw[new]
    if yw.size > 1 and not np.all(np.diff(yw) > 0):
        raise TraceError("the interface profile is not strictly increasing in y (internal)")
    return yw, xw, depths, n_dropped


def _profile_mean(yw: np.ndarray, xw: np.ndarray, box: float) -> float:
    """Mean of x(y) over one period, trapezoid rule with the periodic closing segment."""
    dy = np.diff(np.append(yw, yw[0] + box))
    xn = np.append(xw[1:], xw[0])
    return float(np.sum(0.5 * (xw + xn) * dy) / box)


# ---------------------------------------------------------------------------- tracing


def _trace(
    pos, types, box, tri, nbr, short_edge, fold_tol, profile, vertex_xy=None
) -> VoronoiInterfaces:
    nxt = _successors(tri, nbr, types)
    if not np.any(nxt >= 0):
        raise TraceError("there are no heterotypic edges (only one cell type is present)")
    order, starts = _loops(nxt)
    n_loops = starts.size - 1
    sizes = np.diff(starts)
    # Loop vertices: circumcentres of the Delaunay triangles (Voronoi model), or the
    # vertices themselves (vertex model: ``tri``/``nbr`` are vertex_cells/vertex_vertices).
    c = _circumcentres(pos, tri[order], box) if vertex_xy is None else vertex_xy[order]
    nextpos = np.arange(1, order.size + 1)
    nextpos[starts[1:] - 1] = starts[:-1]
    steps = _min_image(c[nextpos] - c, box)
    total = np.add.reduceat(steps, starts[:-1], axis=0)
    wind = np.rint(total / box).astype(np.int64)
    wx, wy = wind[:, 0], wind[:, 1]

    bad = ~((wx == 0) & (np.abs(wy) <= 1))
    if bad.any():
        i = int(np.argmax(bad))
        raise TraceError(
            f"a heterotypic loop winds {wx[i]} time(s) around x and {wy[i]} around y; "
            "the strip geometry needs interfaces that run along y"
        )
    winding = np.flatnonzero(wy != 0)
    if winding.size != 2 or wy[winding].sum() != 0:
        raise TraceError(
            f"found {winding.size} heterotypic loop(s) winding around y (windings "
            f"{wy[winding].tolist()}); the strip geometry needs exactly two, of opposite sense"
        )

    # Unwrapped vertices of every loop (each loop starts from its first vertex in the box).
    excl = np.cumsum(steps, axis=0) - steps
    loop_of = np.repeat(np.arange(n_loops), sizes)
    u = c[starts[:-1]][loop_of] + excl - excl[starts[:-1]][loop_of]

    island = np.flatnonzero(wy == 0)
    if island.size:
        un = u + steps
        cross = u[:, 0] * un[:, 1] - un[:, 0] * u[:, 1]
        area = 0.5 * np.add.reduceat(cross, starts[:-1])[island]
        island_types = np.where(area > 0, 0, 1).astype(np.int64)  # type 0 on the left: CCW
    else:
        island_types = np.zeros(0, dtype=np.int64)

    polylines, lengths, loops = [], [], []
    sef = np.empty(2)
    n_folds = np.empty(2, dtype=np.int64)
    depth_max = np.empty(2)
    n_dropped = np.empty(2, dtype=np.int64)
    mean_x = np.empty(2)
    for k, li in enumerate((winding[wy[winding] < 0][0], winding[wy[winding] > 0][0])):
        seg = u[starts[li] : starts[li + 1]]
        if k == 0:
            seg = seg[::-1]  # walk interface 0 in +y as well
        x, y = seg[:, 0].copy(), seg[:, 1].copy()
        closed = np.vstack([seg, seg[:1] + np.array([0.0, box])])
        edge = np.hypot(*np.diff(closed, axis=0).T)
        yw, xw, depths, dropped = _single_valued(x, y, box, profile)
        if yw.size < 4:
            raise TraceError(
                f"interface {k} has only {yw.size} distinct point(s) in its profile; "
                "at least 4 are needed"
            )
        mean = _profile_mean(yw, xw, box)
        shift = box * np.floor((mean + (0.5 * box if k == 0 else 0.0)) / box)
        polylines.append(np.column_stack([yw, xw - shift]))
        loops.append(np.column_stack([y, x - shift]))
        lengths.append(edge)
        sef[k] = np.count_nonzero(edge < short_edge) / edge.size
        n_folds[k] = np.count_nonzero(depths > fold_tol)
        depth_max[k] = depths.max() if depths.size else 0.0
        n_dropped[k] = dropped
        mean_x[k] = mean - shift
    return VoronoiInterfaces(
        polylines=polylines,
        interface_index=np.array([0, 1], dtype=np.int64),
        short_edge_fraction=sef,
        n_folds=n_folds,
        edge_lengths=lengths,
        loops=loops,
        max_fold_depth=depth_max,
        n_dropped=n_dropped,
        mean_x=mean_x,
        n_islands=int(island.size),
        island_types=island_types,
        box=float(box),
    )


def _check_options(short_edge, fold_tol, profile) -> tuple[float, float]:
    short_edge = require_positive("short_edge", short_edge, strict=False)
    fold_tol = require_positive("fold_tol", fold_tol, strict=False)
    if profile not in PROFILE_RULES:
        raise InputError(
            f"`profile` must be one of {', '.join(PROFILE_RULES)}; got {profile!r}",
            option="profile",
        )
    return short_edge, fold_tol


def trace_voronoi_interfaces(
    positions,
    types,
    box: float,
    *,
    triangles=None,
    tri_nbr=None,
    short_edge: float = 0.05,
    fold_tol: float = 0.05,
    profile: str = "first-crossing",
) -> VoronoiInterfaces:
    """Trace the two interfaces of one periodic Voronoi snapshot in the strip geometry.

    Parameters
    ----------
    positions : (N, 2) array_like of float64
        Cell centres ``(x, y)`` [cell units]; wrapped into ``[0, box)``.
    types : (N,) array_like of int
        Cell types, 0 or 1.
    box : float
        Side L of the periodic square box.
    triangles, tri_nbr : (2N, 3) array_like of int64, optional
        A periodic Delaunay triangulation of ``positions`` (counter-clockwise triangles and
        neighbours opposite each corner, as from
        :func:`interfacelab.models.triangulation.build_periodic_delaunay`); built if omitted.
    short_edge : float
        Edges shorter than this count as short (paper Fig. 5 inset uses 0.05).
    fold_tol : float
        Backward runs of the loop deeper (in y) than this count as folds [cell units]; 0
        counts every backward step.
    profile : {"first-crossing", "sort"}
        How the single-valued profile is made from a loop that folds back (module docstring).

    Returns
    -------
    VoronoiInterfaces

    Raises
    ------
    InputError
        Bad arguments.  :class:`TraceError` (an :class:`InputError`) when the snapshot is not
        in the strip geometry: one cell type only, a loop winding around x, or not exactly
        two loops winding around y.

    Examples
    --------
    >>> import numpy as np
    >>> L = 8
    >>> g = np.arange(L) + 0.5
    >>> pos = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    >>> pos += np.random.default_rng(0).uniform(-1e-6, 1e-6, pos.shape)
    >>> res = trace_voronoi_interfaces(pos, (pos[:, 0] >= L / 2).astype(int), L)
    >>> [round(float(p[:, 1].mean()), 3) for p in res.polylines]
    [0.0, 4.0]
    >>> res.short_edge_fraction.tolist()  # a four-fold vertex after every unit edge
    [0.5, 0.5]
    """
    pos = _check_positions(positions, 2)
    n = pos.shape[0]
    t = _check_types(types, n)
    box = _check_box(box)
    short_edge, fold_tol = _check_options(short_edge, fold_tol, profile)
    pos = np.mod(pos, box)
    if triangles is None and tri_nbr is None:
        from interfacelab.models.triangulation import build_periodic_delaunay

        tri, nbr = build_periodic_delaunay(pos, box)
    else:
        tri, nbr = _check_triangulation(triangles, tri_nbr, n)
    return _trace(pos, t, box, tri, nbr, short_edge, fold_tol, profile)


# ---------------------------------------------------------------------------- many frames


def extract_voronoi_frames(
    positions,
    types,
    box: float,
    time,
    *,
    frame_label=None,
    short_edge: float = 0.05,
    fold_tol: float = 0.05,
    profile: str = "first-crossing",
    width: bool = True,
    bins: int | None = None,
    on_error: str = "report",
    time_units: str = "tau",
    progress=None,
    networks=None,
) -> tuple[InterfaceData, dict]:
    """Interfaces of every frame of a Voronoi simulation, as :class:`InterfaceData`.

    Parameters
    ----------
    positions : (F, N, 2) array_like of float64
        Cell centres of each frame [cell units].
    types : (N,) or (F, N) array_like of int
        Cell types, 0 or 1 (fixed, or per frame).
    box : float
        Side L of the box; every polyline gets period L.
    time : (F,) array_like of float64
        Time of each frame [``time_units``].
    frame_label : (F,) array_like of int, optional
        Frame numbers as the source numbers them; default ``0 .. F - 1``.
    short_edge, fold_tol, profile
        As in :func:`trace_voronoi_interfaces`.
    width : bool
        Also fit the erf width of each interface in each frame
        (:func:`interfacelab.analysis.width.erf_width`, reference centres = the profiles'
        mean x).
    bins : int, optional
        Bins across the box for the width's density profile (default ``round(L)``).
    on_error : {"report", "raise"}
        A frame that cannot be traced (not in the strip geometry, or no valid triangulation)
        is left out and listed in the diagnostics (``"report"``), or raises (``"raise"``).
    time_units : str
        Unit of ``time``.
    networks : callable, optional
        ``networks(f) -> (vertex_cells, vertex_vertices, vertices)`` for frame ``f`` of a
        vertex-model run: the interface is then traced on that network (its vertices are
        the loop points) and ``positions`` are the cell centres used for the width.
    progress : object with ``advance(n)``, optional
        E.g. :class:`interfacelab.progress.Progress`; advanced by one per frame.

    Returns
    -------
    data : InterfaceData
        Two polylines per traced frame (interfaces 0 and 1, see the module docstring),
        ``source="snapshot"``, ``units="cell"``, orientation ``"y"``, period L.  Frames that
        could not be traced are not in it.  Later frames are shifted in x by multiples of L
        so that each interface's mean position is continuous in time.
    diagnostics : dict
        One row per frame of ``data`` (``data.n_frames`` rows, aligned with ``data.time``):
        ``"frame_label"`` (F,), ``"short_edge_fraction"`` (F, 2), ``"n_folds"`` (F, 2) int,
        ``"max_fold_depth"`` (F, 2), ``"n_dropped"`` (F, 2) int, ``"n_islands"`` (F,) int,
        ``"mean_x"`` (F, 2), ``"width"``, ``"width_err"`` and ``"width_center"`` (F, 2)
        (NaN where ``width`` is False or the fit failed; ``"width_err"`` also NaN where
        the width is below the bin resolution); and for the frames left out
        ``"failed_frames"`` (k,) int labels with ``"failure_reasons"`` (list of str).

    Raises
    ------
    InputError
        Bad arguments; with ``on_error="raise"`` a frame that cannot be traced (the message
        names its label); and in any case when no frame at all can be traced.
    """
    from interfacelab.models.triangulation import build_periodic_delaunay

    pos = _check_positions(positions, 3)
    n_frames, n = pos.shape[0], pos.shape[1]
    box = _check_box(box)
    t_all = np.asarray(types)
    if t_all.ndim == 2:
        t_all = _check_types(t_all, n, shape=(n_frames, n))
    else:
        t_all = _check_types(t_all, n, shape=(n_frames, n))[None, :]
    try:
        tm = np.asarray(time, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("`time` must be a real array of shape (F,)") from None
    if tm.shape != (n_frames,):
        raise InputError(f"`time` must have shape ({n_frames},); got {tm.shape}")
    if frame_label is None:
        labels = np.arange(n_frames, dtype=np.int64)
    else:
        labels = np.asarray(frame_label)
        if labels.shape != (n_frames,) or not np.issubdtype(labels.dtype, np.integer):
            raise InputError(
                f"`frame_label` must be integers of shape ({n_frames},); "
                f"got {labels.dtype} of shape {labels.shape}"
            )
        labels = labels.astype(np.int64)
    short_edge, fold_tol = _check_options(short_edge, fold_tol, profile)
    if on_error not in ON_ERROR:
        raise InputError(f"`on_error` must be one of {', '.join(ON_ERROR)}; got {on_error!r}")
    if width:
        from interfacelab.analysis.width import erf_width

    kept, results, failed, reasons = [], [], [], []
    prev_mean = None
    for f in range(n_frames):
        types_f = t_all[f if t_all.shape[0] > 1 else 0]
        p = np.mod(pos[f], box)
        try:
            if networks is None:
                tri, nbr = build_periodic_delaunay(p, box)
                vxy = None
            else:
                tri, nbr, vxy = networks(f)
            res = _trace(p, types_f, box, tri, nbr, short_edge, fold_tol, profile, vxy)
        except InputError as exc:
            if on_error == "raise":
                raise InputError(f"frame {labels[f]}: {exc}") from None
            failed.append(int(labels[f]))
            reasons.append(str(exc))
        else:
            if prev_mean is not None:
                shift = box * np.round((res.mean_x - prev_mean) / box)
                if np.any(shift != 0):
                    res = _shift_x(res, shift)
            prev_mean = res.mean_x
            w = np.full((3, 2), np.nan)
            if width:
                fit = erf_width(p[:, 0], types_f, box, center=res.mean_x, bins=bins)
                w[:] = fit.width, fit.width_err, fit.center
                w[1, [bool(m) for m in fit.message]] = np.nan  # unresolved / no covariance
            kept.append(f)
            results.append((res, w))
        if progress is not None:
            progress.advance(1)
    if not kept:
        raise InputError(
            f"no frame could be traced ({n_frames} frame(s)); frame {failed[0]}: {reasons[0]}"
        )
    kept_idx = np.asarray(kept, dtype=np.int64)
    n_kept = kept_idx.size
    polys = [pl for res, _ in results for pl in res.polylines]
    data = InterfaceData(
        points=np.concatenate(polys),
        offsets=offsets_from_counts([pl.shape[0] for pl in polys]),
        frame=np.repeat(np.arange(n_kept, dtype=np.int64), 2),
        interface=np.tile(np.array([0, 1], dtype=np.int64), n_kept),
        period=np.full(2 * n_kept, box),
        time=tm[kept_idx].copy(),
        frame_label=labels[kept_idx].copy(),
        orientation="y",
        units="cell",
        time_units=str(time_units),
        source="snapshot",
        extra={
            "profile": profile,
            "short_edge": float(short_edge),
            "fold_tol": float(fold_tol),
            "interface_labels": "0: type 0 on the +x side; 1: type 0 on the -x side",
            "n_failed_frames": len(failed),
        },
    )

    def stack(name, dtype=np.float64):
        return np.array([getattr(res, name) for res, _ in results], dtype=dtype)

    widths = np.array([w for _, w in results])
    diagnostics = {
        "frame_label": labels[kept_idx].copy(),
        "short_edge_fraction": stack("short_edge_fraction"),
        "n_folds": stack("n_folds", np.int64),
        "max_fold_depth": stack("max_fold_depth"),
        "n_dropped": stack("n_dropped", np.int64),
        "n_islands": stack("n_islands", np.int64),
        "mean_x": stack("mean_x"),
        "width": widths[:, 0],
        "width_err": widths[:, 1],
        "width_center": widths[:, 2],
        "failed_frames": np.asarray(failed, dtype=np.int64),
        "failure_reasons": reasons,
    }
    return data, diagnostics


def _shift_x(res: VoronoiInterfaces, shift: np.ndarray) -> VoronoiInterfaces:
    """``res`` with interface k moved by ``-shift[k]`` in x."""
    from dataclasses import replace

    move = [np.array([0.0, s]) for s in shift]
    return replace(
        res,
        polylines=[pl - d for pl, d in zip(res.polylines, move, strict=True)],
        loops=[lp - d for lp, d in zip(res.loops, move, strict=True)],
        mean_x=res.mean_x - shift,
    )


def cell_centres(vertices, cell_vertices, cell_counts, box: float) -> np.ndarray:
    """(N, 2) vertex averages of each cell's loop (minimum image from its first vertex)."""
    v = np.asarray(vertices, dtype=np.float64)
    cv = np.asarray(cell_vertices)
    counts = np.asarray(cell_counts)
    k = cv.shape[1]
    valid = np.arange(k)[None, :] < counts[:, None]
    idx = np.where(valid, cv, cv[:, :1])
    first = v[cv[:, 0]]
    d = _min_image(v[idx] - first[:, None, :], box)
    d[~valid] = 0.0
    return np.mod(first + d.sum(axis=1) / counts[:, None], box)


def extract_vertex_frames(
    vertices, cell_vertices, cell_counts, types, box: float, time, *, where=None, **kwargs
) -> tuple[InterfaceData, dict]:
    """Interfaces of every frame of a vertex-model simulation (same rules as
    :func:`extract_voronoi_frames`, one shared tracer).

    Parameters
    ----------
    vertices : (F, V, 2) float64 array_like
    cell_vertices : (F, N, K) int array_like
        Each cell's vertex loop per frame, counter-clockwise, padded with -1.
    cell_counts : (F, N) int array_like
    types, box, time, **kwargs
        As for :func:`extract_voronoi_frames`.
    where : str, optional
        The file read, named in the messages of :func:`check_vertex_topology`.
    """
    from interfacelab.models.vertex import network_from_cells

    verts = np.asarray(vertices, dtype=np.float64)
    cvs = np.asarray(cell_vertices, dtype=np.int64)
    counts = np.asarray(cell_counts, dtype=np.int64)
    check_vertex_topology(
        cvs,
        counts,
        verts.shape[1] if verts.ndim == 3 else -1,
        where=where,
        frame_label=kwargs.get("frame_label"),
    )
    centres = np.stack(
        [cell_centres(verts[f], cvs[f], counts[f], box) for f in range(verts.shape[0])]
    )

    def networks(f):
        vv, vc = network_from_cells(cvs[f], counts[f], verts.shape[1])
        return vc, vv, np.mod(verts[f], box)

    return extract_voronoi_frames(centres, types, box, time, networks=networks, **kwargs)


def check_vertex_topology(
    cell_vertices, cell_counts, n_vertices: int, *, where=None, frame_label=None
) -> None:
    """Check the cell-vertex index arrays of a vertex-model file before they are used.

    Parameters
    ----------
    cell_vertices : (F, N, K) ndarray of int64
        Each cell's vertex loop per frame, padded with -1.
    cell_counts : (F, N) ndarray of int64
        Vertices per loop, 3..K.
    n_vertices : int
        V: the loops' indices must lie in 0..V-1.
    where : str, optional
        The file, to start the messages with.
    frame_label : (F,) array_like of int, optional
        Frame numbers to name in the messages (default 0..F-1).

    Raises
    ------
    InputError
        Naming ``snapshots/cell_vertices`` or ``snapshots/cell_counts``, the first frame and
        cell that is wrong, and how (damaged vertex topology).  Loops whose indices are in
        range but do not fit together are found per frame by the tracer, which lists such a
        frame as missing.
    """
    cv, cc = cell_vertices, cell_counts
    at = f"{where}: " if where else ""

    def label(f: int) -> int:
        return int(frame_label[f]) if frame_label is not None else f

    if cv.ndim != 3 or n_vertices < 0:
        raise InputError(
            f"{at}snapshots/cell_vertices must have shape (frames, cells, K); got {cv.shape}"
        )
    if cc.shape != cv.shape[:2]:
        raise InputError(
            f"{at}snapshots/cell_counts must have shape {cv.shape[:2]} (frames, cells); "
            f"got {cc.shape}"
        )
    k = cv.shape[2]
    bad = (cc < 3) | (cc > k)
    if bad.any():
        f, c = (int(i) for i in np.argwhere(bad)[0])
        raise InputError(
            f"{at}snapshots/cell_counts: frame {label(f)}, cell {c} has {int(cc[f, c])} "
            f"vertices; a loop needs 3..{k} (damaged vertex topology)"
        )
    used = np.arange(k)[None, None, :] < cc[:, :, None]
    bad = used & ((cv < 0) | (cv >= n_vertices))
    if bad.any():
        f, c, j = (int(i) for i in np.argwhere(bad)[0])
        raise InputError(
            f"{at}snapshots/cell_vertices: frame {label(f)}, cell {c} names vertex "
            f"{int(cv[f, c, j])}, outside 0..{n_vertices - 1} (damaged vertex topology)"
        )

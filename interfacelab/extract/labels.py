"""Interfaces from segmented tissue: label images (Cellpose, StarDist, CellProfiler, ilastik).

A label image gives every pixel the number of its cell (0 = background).  Each cell is
assigned to population A or B from a *type signal*: the mean over the cell of a second
image (a dye channel, a mask), split at a threshold (given, or Otsu's over the cells'
means), or a 1/0 map made from a table ``label,type``.  The interface is the boundary
between A cells and B cells, traced along the cells' own edges:

- *Classes and field.*  Small gaps of background between cells (up to
  ``2 * GAP_PX`` pixels wide, as segmentations leave them) are closed by growing the labels
  (:func:`skimage.segmentation.expand_labels`).  Class A is the union of A cells, class B
  that of B cells; the boundary field is ``A / (A + B)`` of the two indicators smoothed by
  ``sigma`` (1 px), whose 0.5 level runs through the midpoints of the pixel edges between A
  and B cells.  The line is traced, oriented and made single-valued exactly as in the
  other image modes (:mod:`interfacelab.extract.boundary`: the same band, overhang rule and
  units).
- *Junctions and edges.*  A junction is a pixel corner where three or more labels meet
  (background and the frame's border count as labels there); neighbouring corners with the
  same labels are one junction, at their mean position.  The edge between two cells that
  touch runs between the two junctions where both meet; its length is the chord between
  them, as for the straight edges of simulated tessellations.  Where four labels meet at
  one pixel corner an edge shorter than a pixel is hidden between two opposite cells: it
  is counted with length 0 between the pair that the Delaunay criterion on the cells'
  centroids picks (so a four-fold vertex counts as in simulations, where the triangulation
  gives it a zero-length edge).  An *interface edge* is one
  between an A and a B cell whose two ends are junctions of cells only (not the background,
  not the frame's border).
- *Short edges.*  The short-edge fraction is the fraction of interface edges shorter than
  :data:`SHORT_EDGE` cell lengths, the cell length being ``sqrt`` of the mean cell area (of
  the cells that do not touch the frame's border): the definition and threshold used for
  simulations (:mod:`interfacelab.extract.snapshots`).
- *Vertex multiplicity.*  Junctions joined by an edge shorter than the short-edge threshold
  are one vertex; its multiplicity is the number of cells around it.  The vertices on the
  interface (with A and B cells around them, and no background or border) are counted as 3-,
  4- and >= 5-fold.

Everything per pixel is vectorised numpy; no loop runs over cells or pixels.  Nothing is
tracked across frames.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from interfacelab.errors import InputError
from interfacelab.extract.segment import CLASS_A, CLASS_B, EMPTY, MIN_SEPARABILITY, Segmentation

__all__ = [
    "GAP_PX",
    "SHORT_EDGE",
    "CellStats",
    "LabelSegmentation",
    "cell_edges_image",
    "cell_summary",
    "cell_types_from_signal",
    "label_cell_size",
    "label_cell_stats",
    "looks_like_labels",
    "segment_labels",
]

#: Short edges: shorter than this many cell lengths (sqrt of the mean cell area), the
#: threshold of simulations (:func:`interfacelab.extract.snapshots.trace_voronoi_interfaces`).
SHORT_EDGE = 0.05
#: Background gaps between cells up to twice this many pixels wide are closed.
GAP_PX = 1
#: Fewer cells than this cannot define a cell length or a threshold between populations.
MIN_CELLS = 4


@dataclass(frozen=True)
class CellStats:
    """Cells, edges and vertices of one label image.

    Attributes
    ----------
    n_cells : int
        Distinct nonzero labels.
    mean_area : float
        Mean area of the cells that do not touch the frame's border (of all cells if every
        cell does), px^2.
    cell_size : float
        ``sqrt(mean_area)``, px: the cell length.
    short_edge : float
        Threshold of a short edge, px (``SHORT_EDGE * cell_size``).
    n_interface_edges : int
        Interface edges measured (A|B edges between two junctions of cells).
    short_edge_fraction : float
        Fraction of them shorter than ``short_edge`` (NaN if there are none).
    junctions : (3,) int64 ndarray
        Vertices on the interface that are 3-, 4- and >= 5-fold.
    interface_edge_lengths : (n_interface_edges,) float64 ndarray
        Their lengths, px.
    n_a, n_b : int
        Cells of populations A and B.
    """

    n_cells: int
    mean_area: float
    cell_size: float
    short_edge: float
    n_interface_edges: int
    short_edge_fraction: float
    junctions: np.ndarray
    interface_edge_lengths: np.ndarray
    n_a: int = 0
    n_b: int = 0


@dataclass(frozen=True)
class LabelSegmentation(Segmentation):
    """A :class:`~interfacelab.extract.segment.Segmentation` of a label image, with its
    cells (None where the frame has too few cells to measure)."""

    cells: CellStats | None = None


# ---------------------------------------------------------------------------- checks


def _check_labels(labels) -> np.ndarray:
    a = np.asarray(labels)
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[:, :, 0]
    if a.ndim != 2:
        raise InputError(f"a label image must be (H, W); got shape {a.shape}", option="labels")
    if a.dtype == np.bool_ or not (
        np.issubdtype(a.dtype, np.integer)
        or (np.issubdtype(a.dtype, np.floating) and np.all(a == np.round(a)))
    ):
        raise InputError(
            f"a label image must hold integer labels; got dtype {a.dtype}", option="labels"
        )
    if a.size and a.min() < 0:
        raise InputError("a label image must hold labels >= 0 (0 = background)", option="labels")
    return a.astype(np.int64)


def looks_like_labels(frame: np.ndarray) -> bool:
    """Whether a one-channel integer frame is a label image rather than an intensity image.

    True when the frame holds at least 8 distinct nonzero values and at least half of its
    nonzero pixels have the same value as all four neighbours (cells are regions of one
    value; in a fluorescence image noise makes neighbours differ).
    """
    a = np.asarray(frame)
    if a.ndim == 3:
        if a.shape[2] != 1:
            return False
        a = a[:, :, 0]
    if a.ndim != 2 or not np.issubdtype(a.dtype, np.integer) or min(a.shape) < 3:
        return False
    inner = a[1:-1, 1:-1]
    nz = inner != 0
    if np.count_nonzero(nz) < 64:
        return False
    same = (
        (inner == a[:-2, 1:-1]) & (inner == a[2:, 1:-1]) & (inner == a[1:-1, :-2])
        & (inner == a[1:-1, 2:])
    )  # fmt: skip
    if np.count_nonzero(same & nz) < 0.5 * np.count_nonzero(nz):
        return False
    return np.unique(inner[nz]).size >= 8


def cell_edges_image(labels) -> np.ndarray:
    """(H, W) uint8 picture of a label image for overlays: 255 on the pixels whose label
    differs from a 4-neighbour's (the cells' outlines), 60 inside cells, 0 on background."""
    a = np.asarray(labels)
    edge = np.zeros(a.shape, dtype=bool)
    dx = a[:, 1:] != a[:, :-1]
    dy = a[1:, :] != a[:-1, :]
    edge[:, 1:] |= dx
    edge[:, :-1] |= dx
    edge[1:, :] |= dy
    edge[:-1, :] |= dy
    return np.where(edge, 255, np.where(a != 0, 60, 0)).astype(np.uint8)


# ---------------------------------------------------------------------------- types


def _otsu_split(values: np.ndarray) -> tuple[float, float]:
    """(threshold, separability) of Otsu's split of ``values``, the threshold moved to
    the midpoint of the two classes' medians (Otsu's criterion is flat between two narrow
    peaks, and its first maximum lies at the edge of the lower one)."""
    from skimage.filters import threshold_otsu

    if values.size < 2 or float(values.max()) <= float(values.min()):
        return float(values.max()) if values.size else 0.0, 0.0
    t = float(threshold_otsu(values))
    lo, hi = values[values <= t], values[values > t]
    if lo.size and hi.size:
        t = 0.5 * (float(np.median(lo)) + float(np.median(hi)))
    below = values <= t
    w = float(below.mean())
    var = float(values.var())
    if w in (0.0, 1.0) or var <= 0:
        return t, 0.0
    d = float(values[below].mean() - values[~below].mean())
    return t, w * (1.0 - w) * d * d / var


def cell_types_from_signal(
    cells: np.ndarray, signal: np.ndarray, n_cells: int, threshold: float | None = None
) -> tuple[np.ndarray, float, float]:
    """Each cell's population from the mean of ``signal`` over it.

    Parameters
    ----------
    cells : (H, W) int64 ndarray
        Compact cell numbers 1..n_cells (0 = background).
    signal : (H, W) float ndarray
        The type signal (a dye, a mask, or 1 for A and 0 for B).
    n_cells : int
    threshold : float, optional
        Cells whose mean is above it are A.  None: Otsu's split of the cells' means, at the
        midpoint of the two classes' medians.

    Returns
    -------
    is_a : (n_cells + 1,) bool ndarray
        By cell number (entry 0, the background, is False).
    threshold : float
        The threshold used.
    separability : float
        Between-class over total variance of the cells' means at the threshold (1 for a
        given threshold that splits them, 0 if it does not).
    """
    area = np.bincount(cells.ravel(), minlength=n_cells + 1).astype(np.float64)
    total = np.bincount(cells.ravel(), weights=signal.ravel().astype(np.float64),
                        minlength=n_cells + 1)  # fmt: skip
    mean = total[1:] / np.maximum(area[1:], 1.0)
    if threshold is None:
        t, sep = _otsu_split(mean)
    else:
        t = float(threshold)
        up = mean > t
        sep = 1.0 if (up.any() and not up.all()) else 0.0
    is_a = np.zeros(n_cells + 1, dtype=bool)
    is_a[1:] = mean > t
    return is_a, t, sep


# ---------------------------------------------------------------------------- segmentation


def _compact(labels: np.ndarray) -> tuple[np.ndarray, int]:
    """Labels renumbered 1..n (0 stays background) and n."""
    ids, inv = np.unique(labels, return_inverse=True)
    inv = inv.reshape(labels.shape).astype(np.int64)
    if ids.size and ids[0] == 0:
        return inv, int(ids.size - 1)
    return inv + 1, int(ids.size)


def _smooth(img: np.ndarray, sigma: float) -> np.ndarray:
    import cv2

    return cv2.GaussianBlur(img, (0, 0), sigmaX=sigma, sigmaY=sigma, borderType=cv2.BORDER_REFLECT)


def _touching(classes: np.ndarray) -> bool:
    """Whether an A pixel and a B pixel share a pixel edge."""
    h = classes[:, :-1] * classes[:, 1:]
    v = classes[:-1, :] * classes[1:, :]
    return bool((h == CLASS_A * CLASS_B).any() or (v == CLASS_A * CLASS_B).any())


def segment_labels(
    labels,
    signal,
    *,
    threshold: float | None = None,
    sigma: float = 1.0,
    short_edge: float = SHORT_EDGE,
) -> LabelSegmentation:
    """Classes, boundary field and cell statistics of one label image.

    Parameters
    ----------
    labels : (H, W) array_like of int
        Cell labels, 0 = background (any integer values; a cell may be split by the frame).
    signal : (H, W) array_like of float
        The type signal: each cell's mean over its pixels is split at ``threshold``.
    threshold : float, optional
        Means above it are population A.  None: Otsu's threshold over the cells' means,
        refused as one population when their separability is below
        :data:`~interfacelab.extract.segment.MIN_SEPARABILITY`.
    sigma : float
        Smoothing of the class indicators for the boundary field, px.
    short_edge : float
        Short-edge threshold in cell lengths (:data:`SHORT_EDGE`).

    Returns
    -------
    LabelSegmentation
        ``classes`` (0 background, 1 A, 2 B), ``field`` (``A / (A + B)``), ``pair`` (1, 2),
        ``signals`` (the two smoothed indicators), ``thresholds`` (the threshold of the
        cells' means), ``missing`` (why there is no interface: one population, or the two
        do not touch) and ``cells`` (:class:`CellStats`).

    Raises
    ------
    InputError
        ``labels`` not a 2-D image of integers >= 0, or ``signal`` of another shape.
    """
    lab = _check_labels(labels)
    sig = np.asarray(signal, dtype=np.float64)
    if sig.ndim == 3 and sig.shape[2] == 1:
        sig = sig[:, :, 0]
    if sig.shape != lab.shape:
        raise InputError(
            f"the types image must have the label image's shape {lab.shape}; got {sig.shape}",
            option="types",
        )
    cells, n = _compact(lab)
    auto = threshold is None
    if n < MIN_CELLS:
        return _failed(cells, f"only {n} cell(s) in the label image; at least {MIN_CELLS} needed",
                       sigma, threshold)  # fmt: skip
    is_a, t, sep = cell_types_from_signal(cells, sig, n, threshold)
    n_a = int(np.count_nonzero(is_a[1:]))
    n_b = n - n_a
    missing = None
    if n_a == 0 or n_b == 0:
        who = "A" if n_b == 0 else "B"
        missing = f"one population only: all {n} cells are of population {who}"
    elif auto and sep < MIN_SEPARABILITY:
        missing = (
            f"one population only: the cells' mean type signal does not split in two "
            f"(separability {sep:.2f} < {MIN_SEPARABILITY} over {n} cells)"
        )
    grown = cells
    if (cells == 0).any():
        from skimage.segmentation import expand_labels

        grown = expand_labels(cells, distance=GAP_PX)
    cls_of = np.where(is_a, CLASS_A, CLASS_B).astype(np.uint8)
    cls_of[0] = EMPTY
    classes = cls_of[grown]
    if missing is None and not _touching(classes):
        missing = "the two populations do not touch: no A cell shares an edge with a B cell"
    a = _smooth((classes == CLASS_A).astype(np.float32), sigma)
    b = _smooth((classes == CLASS_B).astype(np.float32), sigma)
    field = (a / (a + b + np.float32(1e-6))).astype(np.float32)
    fractions = np.bincount(classes.ravel(), minlength=3)[:3] / classes.size
    stats = label_cell_stats(cells, grown, is_a, n, short_edge=short_edge)
    return LabelSegmentation(
        classes=classes,
        field=field,
        pair=(CLASS_A, CLASS_B),
        thresholds=(float(t),),
        levels=((0.0, 1.0),),
        fractions=fractions.astype(np.float64),
        separability=(float(sep),),
        automatic=auto,
        signals=(a, b),
        suggested=(float(t),),
        missing=missing,
        sigma=float(sigma),
        cells=stats,
    )


def _failed(cells, reason, sigma, threshold) -> LabelSegmentation:
    classes = np.zeros(cells.shape, dtype=np.uint8)
    z = np.zeros(cells.shape, dtype=np.float32)
    return LabelSegmentation(
        classes=classes, field=z, pair=(CLASS_A, CLASS_B),
        thresholds=(float("nan") if threshold is None else float(threshold),),
        levels=((0.0, 1.0),), fractions=np.array([1.0, 0.0, 0.0]), automatic=threshold is None,
        signals=(z, z), suggested=(float("nan"),), missing=reason, sigma=float(sigma),
    )  # fmt: skip


# ---------------------------------------------------------------------------- junctions


def _corner_blocks(grown: np.ndarray, border: int) -> tuple[np.ndarray, ...]:
    """The four labels around every pixel corner ((H+1, W+1) each; ``border`` outside)."""
    p = np.pad(grown, 1, constant_values=border)
    return p[:-1, :-1], p[:-1, 1:], p[1:, :-1], p[1:, 1:]


def _junctions(grown: np.ndarray, border: int):
    """Junction corners merged into junctions.

    Returns
    -------
    sets : (J, 4) int64 ndarray
        Each junction's labels, ascending, padded with -1.
    pos : (J, 2) float64 ndarray
        (row, col) of each junction in pixel-centre coordinates.
    pairs : (P, 3) int64 ndarray
        ``(junction, a, b)`` with ``a < b``: labels that share a pixel edge ending there.
    quads : (Q, 5) int64 ndarray
        ``(junction, top-left, top-right, bottom-right, bottom-left)`` labels of the
        corners where four labels meet (one row per such junction), in cyclic order.
    """
    from scipy import ndimage

    tl, tr, bl, br = _corner_blocks(grown, border)
    n_distinct = 1 + (tr != tl) + ((bl != tl) & (bl != tr)) + ((br != tl) & (br != tr) & (br != bl))
    corner = n_distinct >= 3
    rows, cols = np.nonzero(corner)
    if rows.size == 0:
        return (np.zeros((0, 4), np.int64), np.zeros((0, 2)), np.zeros((0, 3), np.int64),
                np.zeros((0, 5), np.int64))  # fmt: skip
    quad = np.stack([tl[corner], tr[corner], bl[corner], br[corner]], axis=1)
    # the distinct labels of each corner, ascending, then -1
    srt = np.sort(quad, axis=1)
    dup = np.zeros(srt.shape, dtype=bool)
    dup[:, 1:] = srt[:, 1:] == srt[:, :-1]
    big = np.iinfo(np.int64).max
    sets = np.sort(np.where(dup, big, srt), axis=1)
    sets[sets == big] = -1
    clusters, _ = ndimage.label(corner, structure=np.ones((3, 3), dtype=bool))
    key = np.column_stack([clusters[rows, cols], sets])
    uniq, jid = np.unique(key, axis=0, return_inverse=True)
    jid = jid.ravel()
    n_j = uniq.shape[0]
    cnt = np.bincount(jid, minlength=n_j).astype(np.float64)
    pos = np.column_stack(
        [
            np.bincount(jid, weights=rows - 0.5, minlength=n_j) / cnt,
            np.bincount(jid, weights=cols - 0.5, minlength=n_j) / cnt,
        ]
    )
    # labels adjacent across a pixel edge that ends at the corner
    pair_list = []
    for u, v in ((0, 1), (2, 3), (0, 2), (1, 3)):
        a, b = quad[:, u], quad[:, v]
        ok = a != b
        pair_list.append(np.column_stack([jid[ok], np.minimum(a, b)[ok], np.maximum(a, b)[ok]]))
    pairs = np.unique(np.concatenate(pair_list), axis=0)
    four = n_distinct[corner] == 4
    _, first = np.unique(jid[four], return_index=True)
    q = quad[four][first]
    quads = np.column_stack([jid[four][first], q[:, 0], q[:, 1], q[:, 3], q[:, 2]])
    return uniq[:, 1:], pos, pairs, quads


def _diagonals(quads: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """The pair of opposite cells that shares the unresolved edge at each four-label corner.

    A four-fold corner of pixels hides an edge shorter than a pixel between one of its two
    pairs of opposite cells.  The pair is the Delaunay diagonal of the four cells'
    centroids (the tessellation of centres that the cells approximate): ``(b, c)`` if
    ``c`` lies inside the circle through ``a, b, d`` in cyclic order ``a, b, d, c``,
    else ``(a, d)``.

    Parameters
    ----------
    quads : (Q, 5) int64 ndarray
        From :func:`_junctions`.
    centres : (n_cells + 2, 2) float64 ndarray
        Centroids by label.

    Returns
    -------
    (Q, 2) int64 ndarray
        The two labels of each hidden edge.
    """
    p0, p1, p2, p3 = (centres[quads[:, k]] for k in (1, 2, 3, 4))
    rows = [np.column_stack([p - p3, ((p - p3) ** 2).sum(axis=1)]) for p in (p0, p1, p2)]
    incircle = np.linalg.det(np.stack(rows, axis=1))
    d1, d2 = p1 - p0, p2 - p0
    orient = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    inside = incircle * orient > 0
    return np.where(inside[:, None], quads[:, [2, 4]], quads[:, [1, 3]])


def label_cell_stats(
    cells: np.ndarray,
    grown: np.ndarray,
    is_a: np.ndarray,
    n_cells: int,
    *,
    short_edge: float = SHORT_EDGE,
) -> CellStats:
    """Cell sizes, interface edges and vertex multiplicities of one label image.

    Parameters
    ----------
    cells : (H, W) int64 ndarray
        Compact cell numbers 1..n_cells (0 = background), as segmented: the areas.
    grown : (H, W) int64 ndarray
        The same with small background gaps closed: the topology.
    is_a : (n_cells + 1,) bool ndarray
        Population A by cell number.
    n_cells : int
    short_edge : float
        Short-edge threshold in cell lengths.

    Returns
    -------
    CellStats
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    area = np.bincount(cells.ravel(), minlength=n_cells + 1)[1:].astype(np.float64)
    edge_cells = np.unique(np.concatenate([cells[0], cells[-1], cells[:, 0], cells[:, -1]]))
    inner = np.ones(n_cells + 1, dtype=bool)
    inner[edge_cells] = False
    inner = inner[1:] & (area > 0)
    mean_area = float(area[inner].mean() if inner.any() else area[area > 0].mean())
    cell_size = float(np.sqrt(mean_area))
    thr = short_edge * cell_size
    border = n_cells + 1
    sets, pos, pairs, quads = _junctions(grown, border)
    outside = ((sets == 0) | (sets == border)).any(axis=1)
    # edges: pairs of cells with exactly two junction ends
    cellpair = (pairs[:, 1] > 0) & (pairs[:, 2] < border)
    pr = pairs[cellpair]
    key = pr[:, 1] * (border + 1) + pr[:, 2]
    order = np.argsort(key, kind="stable")
    pr, key = pr[order], key[order]
    _, start, count = np.unique(key, return_index=True, return_counts=True)
    two = count == 2
    j0 = pr[start[two], 0]
    j1 = pr[start[two] + 1, 0]
    a_lab = pr[start[two], 1]
    b_lab = pr[start[two], 2]
    length = np.hypot(*(pos[j0] - pos[j1]).T)
    if quads.shape[0]:  # the sub-pixel edge hidden in each four-label corner: length 0
        rr, cc = np.indices(grown.shape)
        cnt = np.maximum(np.bincount(grown.ravel(), minlength=border + 1), 1)
        centres = np.column_stack(
            [
                np.bincount(grown.ravel(), weights=cc.ravel(), minlength=border + 1) / cnt,
                np.bincount(grown.ravel(), weights=rr.ravel(), minlength=border + 1) / cnt,
            ]
        )
        diag = np.sort(_diagonals(quads, centres), axis=1)
        j0 = np.concatenate([j0, quads[:, 0]])
        j1 = np.concatenate([j1, quads[:, 0]])
        a_lab = np.concatenate([a_lab, diag[:, 0]])
        b_lab = np.concatenate([b_lab, diag[:, 1]])
        length = np.concatenate([length, np.zeros(quads.shape[0])])
    closed = ~outside[j0] & ~outside[j1]
    hetero = is_a[a_lab] != is_a[b_lab]
    iface = hetero & closed
    lengths = length[iface]
    n_edges = int(lengths.size)
    sef = float(np.count_nonzero(lengths < thr) / n_edges) if n_edges else float("nan")
    # vertices: junctions joined by short edges; multiplicity = cells around
    n_j = sets.shape[0]
    short = length < thr
    graph = coo_matrix((np.ones(int(short.sum())), (j0[short], j1[short])), shape=(n_j, n_j))
    _, comp = connected_components(graph, directed=False)
    members = np.column_stack([np.repeat(comp, 4), sets.ravel()])
    members = members[members[:, 1] >= 0]
    members = np.unique(members, axis=0)
    vid = members[:, 0]
    lab = members[:, 1]
    is_cell = (lab > 0) & (lab < border)
    n_v = int(comp.max()) + 1 if comp.size else 0
    mult = np.bincount(vid[is_cell], minlength=n_v)
    bad = np.bincount(vid[~is_cell], minlength=n_v) > 0
    has_a = np.bincount(vid[is_cell], weights=is_a[lab[is_cell]], minlength=n_v) > 0
    has_b = np.bincount(vid[is_cell], weights=~is_a[lab[is_cell]], minlength=n_v) > 0
    on = has_a & has_b & ~bad
    m = mult[on]
    junctions = np.array(
        [np.count_nonzero(m == 3), np.count_nonzero(m == 4), np.count_nonzero(m >= 5)],
        dtype=np.int64,
    )
    n_a = int(np.count_nonzero(is_a[1:]))
    return CellStats(
        n_cells=int(n_cells),
        mean_area=mean_area,
        cell_size=cell_size,
        short_edge=float(thr),
        n_interface_edges=n_edges,
        short_edge_fraction=sef,
        junctions=junctions,
        interface_edge_lengths=lengths,
        n_a=n_a,
        n_b=int(n_cells - n_a),
    )


# ---------------------------------------------------------------------------- movies


def label_cell_size(frames, where: str = "the label images") -> float:
    """The cell length of a movie of label images, px: ``sqrt`` of the mean over its frames
    of each frame's mean cell area (:attr:`CellStats.mean_area`).

    Parameters
    ----------
    frames : iterable of (label, (H, W[, 1]) ndarray or None)
        E.g. a :class:`~interfacelab.io.frames.FrameSource` (read once more).
    where : str
        The input's name, for errors.

    Raises
    ------
    InputError
        When no frame holds a cell.
    """
    areas = []
    for _, frame in frames:
        if frame is None:
            continue
        cells, n = _compact(_check_labels(frame))
        if n == 0:
            continue
        area = np.bincount(cells.ravel(), minlength=n + 1)[1:].astype(np.float64)
        edge = np.unique(np.concatenate([cells[0], cells[-1], cells[:, 0], cells[:, -1]]))
        inner = np.ones(n + 1, dtype=bool)
        inner[edge] = False
        inner = inner[1:] & (area > 0)
        areas.append(float(area[inner].mean() if inner.any() else area[area > 0].mean()))
    if not areas:
        raise InputError(f"{where}: no cell in any frame (every label is 0)")
    return float(np.sqrt(np.mean(areas)))


def cell_summary(frame_data: dict) -> dict:
    """The cells of a labels-mode extraction for the ``--json`` result (key ``cells``).

    Pools the frames' interface edges: ``short_edge_fraction`` is short edges over all
    interface edges, with its binomial standard error ``short_edge_fraction_err``;
    ``junctions`` sums the 3-, 4- and >= 5-fold vertices; per-frame lists are kept.
    """
    n_edges = np.asarray(frame_data["n_interface_edges"], dtype=np.int64)
    frac = np.asarray(frame_data["short_edge_fraction"], dtype=np.float64)
    short = np.where(n_edges > 0, np.rint(np.nan_to_num(frac) * n_edges), 0.0)
    total = int(n_edges.sum())
    p = float(short.sum() / total) if total else float("nan")
    err = float(np.sqrt(p * (1 - p) / total)) if total else float("nan")
    size = np.asarray(frame_data["cell_size"], dtype=np.float64)
    ok = np.isfinite(size)
    junctions = [int(np.sum(frame_data[k])) for k in ("junctions_3", "junctions_4",
                                                        "junctions_5plus")]  # fmt: skip
    return {
        "n_cells": [int(v) for v in frame_data["n_cells"]],
        "n_cells_mean": float(np.mean(frame_data["n_cells"])),
        "mean_cell_area": [
            None if not np.isfinite(v) else float(v) for v in frame_data["mean_cell_area"]
        ],  # fmt: skip
        "cell_size_px": float(np.median(size[ok])) if ok.any() else None,
        "short_edge": SHORT_EDGE,
        "n_interface_edges": total,
        "short_edge_fraction": p if total else None,
        "short_edge_fraction_err": err if total else None,
        "short_edge_fraction_per_frame": [
            None if not np.isfinite(v) else float(v) for v in frac
        ],  # fmt: skip
        "junctions": junctions,
    }

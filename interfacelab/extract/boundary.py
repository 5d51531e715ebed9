"""Sub-pixel tracing of the boundary between two segmented classes, and its profile h.

Tracing
    The boundary is the 0.5 level of the segmentation's boundary field
    (:class:`~interfacelab.extract.segment.Segmentation`), found by marching squares
    (:func:`skimage.measure.find_contours`, which interpolates linearly between pixel
    centres) only inside the *band*: pixels within ``band`` pixels of both classes of the
    pair, and at least ``2 sigma`` from the frame's edge (where the smoothing, which
    reflects the image at its border, would bend the line).  The band keeps the contour
    on the cleaned class boundary (noise far from it cannot create spurious pieces) and
    ends it where the two classes stop touching (the end of a contact line, a triple
    point with empty substrate, the image border).  The
    interface is the longest piece; with ``n_interfaces > 1`` the longest few (a scratch
    assay has two fronts), each at least ``min_fraction`` of the longest.
Orientation
    ``axis="y"``: the interface runs along the image rows (a roughly vertical line),
    ``h = x(y)``; ``axis="x"``: it runs along the columns, ``h = y(x)``; ``"auto"``: the
    principal axis of the traced points (the eigenvector of their covariance with the
    larger eigenvalue).
Overhangs
    A profile must be single-valued.  The piece is walked in the direction of increasing
    along-coordinate ``s`` (reversed if it ends lower than it starts) and a point is kept
    iff its ``s`` exceeds that of every point before it: the profile is the height where
    the interface *first reaches* each ``s`` (the rule used for simulated interfaces too,
    :mod:`interfacelab.extract.snapshots`).  An *overhang* is a maximal run of dropped
    points; runs whose depth (how far ``s`` falls back below its running maximum) exceeds
    ``fold_tol`` pixels are counted and reported per frame, shallower ones are sub-pixel
    jitter of the contour.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from interfacelab.errors import InputError

__all__ = [
    "AXES",
    "Profile",
    "TraceParams",
    "arc_length",
    "boundary_band",
    "choose_axis",
    "single_valued_profile",
    "trace_boundaries",
]

AXES = ("auto", "x", "y")


@dataclass(frozen=True)
class TraceParams:
    """How to trace and orient the boundary.

    Parameters
    ----------
    axis : {"auto", "x", "y"}
        Direction the interface runs along (see the module docstring).
    n_interfaces : int
        Longest boundary pieces kept per frame.
    min_length : float
        Pieces shorter than this (pixels of arc length) are not interfaces.
    min_fraction : float
        With several interfaces, each must be at least this fraction of the longest.
    band : float or None
        Half-width of the band in pixels; None: ``2 sigma + 3``.
    fold_tol : float
        Overhangs deeper than this (pixels) are counted.
    """

    axis: str = "auto"
    n_interfaces: int = 1
    min_length: float = 20.0
    min_fraction: float = 0.25
    band: float | None = None
    fold_tol: float = 1.0

    def __post_init__(self):
        if self.axis not in AXES:
            raise InputError(f"--axis must be one of {', '.join(AXES)}; got {self.axis!r}")
        if int(self.n_interfaces) < 1:
            raise InputError(
                f"--interfaces must be >= 1; got {self.n_interfaces!r}", option="interfaces"
            )
        if not (self.min_length >= 0):
            raise InputError(f"--min-length must be >= 0; got {self.min_length!r}")
        if self.band is not None and not (self.band > 0):
            raise InputError(f"--band must be > 0 pixels; got {self.band!r}", option="band")

    def band_px(self, sigma: float) -> float:
        return float(self.band) if self.band is not None else 2.0 * float(sigma) + 3.0


@dataclass(frozen=True)
class Profile:
    """A single-valued interface profile in pixels.

    Attributes
    ----------
    along, height : (m,) float64 ndarray
        Along-coordinate (strictly increasing) and height, pixels.
    n_overhangs : int
        Overhangs deeper than ``fold_tol`` that were removed.
    max_depth : float
        Deepest overhang (pixels), 0 if none.
    length : float
        Arc length of the traced piece (pixels), overhangs included.
    """

    along: np.ndarray
    height: np.ndarray
    n_overhangs: int
    max_depth: float
    length: float


def boundary_band(classes: np.ndarray, pair: tuple[int, int], radius: float) -> np.ndarray:
    """(H, W) bool: pixels within ``radius`` of both classes of ``pair``."""
    import cv2

    r = max(1, int(np.ceil(radius)))
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
    a = cv2.dilate((classes == pair[0]).view(np.uint8), kernel)
    b = cv2.dilate((classes == pair[1]).view(np.uint8), kernel)
    return (a & b).view(bool)


def arc_length(points: np.ndarray) -> float:
    """Length of the polyline ``points`` ((m, 2))."""
    if points.shape[0] < 2:
        return 0.0
    return float(np.hypot(*np.diff(points, axis=0).T).sum())


def trace_boundaries(seg, params: TraceParams, sigma: float) -> list[np.ndarray]:
    """Boundary pieces of one segmented frame, longest first.

    Parameters
    ----------
    seg : Segmentation
    params : TraceParams
    sigma : float
        Smoothing scale of the segmentation (sets the default band).

    Returns
    -------
    list of (m, 2) float64 ndarray
        ``(row, col)`` pixel coordinates of each piece kept (at most
        ``params.n_interfaces``), ordered along the piece.
    """
    from skimage.measure import find_contours

    band = boundary_band(seg.classes, seg.pair, params.band_px(sigma))
    edge = int(np.ceil(2.0 * sigma))  # the smoothing reflects at the border: unreliable
    if edge > 0:
        band[:edge] = band[-edge:] = False
        band[:, :edge] = band[:, -edge:] = False
    if not band.any():
        return []
    pieces = find_contours(seg.field, 0.5, mask=band)
    lengths = np.array([arc_length(p) for p in pieces])
    order = np.argsort(-lengths, kind="stable")
    kept: list[np.ndarray] = []
    for i in order[: int(params.n_interfaces)]:
        if lengths[i] < params.min_length or pieces[i].shape[0] < 4:
            break
        if kept and lengths[i] < params.min_fraction * lengths[order[0]]:
            break
        kept.append(np.asarray(pieces[i], dtype=np.float64))
    return kept


def choose_axis(pieces: list[np.ndarray]) -> str:
    """``"y"`` if the points of ``pieces`` spread more along rows than columns, else ``"x"``.

    Uses the principal axis of the pooled ``(row, col)`` points.
    """
    pts = np.concatenate(pieces)
    cov = np.cov(pts.T)
    w, v = np.linalg.eigh(cov)
    main = v[:, int(np.argmax(w))]
    return "y" if abs(main[0]) >= abs(main[1]) else "x"


def single_valued_profile(piece: np.ndarray, axis: str, fold_tol: float = 1.0) -> Profile:
    """Single-valued profile of a traced piece by the first-crossing rule.

    Parameters
    ----------
    piece : (m, 2) float ndarray
        ``(row, col)`` points in order along the boundary.
    axis : {"x", "y"}
        ``"y"``: along = row, height = col; ``"x"``: along = col, height = row.
    fold_tol : float
        Overhangs deeper than this (pixels) are counted.

    Returns
    -------
    Profile
    """
    if axis == "y":
        s, h = piece[:, 0], piece[:, 1]
    else:
        s, h = piece[:, 1], piece[:, 0]
    if s[-1] < s[0]:
        s, h = s[::-1], h[::-1]
    eps = 1e-9 * max(1.0, float(np.abs(s).max()))
    running = np.maximum.accumulate(s)
    keep = np.ones(s.size, dtype=bool)
    keep[1:] = s[1:] > running[:-1] + eps
    depth = running - s
    dropped = ~keep
    starts = dropped.copy()
    starts[1:] &= keep[:-1]
    runs = np.cumsum(starts) - 1
    n_runs = int(starts.sum())
    max_depth = 0.0
    n_over = 0
    if n_runs:
        deepest = np.zeros(n_runs)
        np.maximum.at(deepest, runs[dropped], depth[dropped])
        n_over = int(np.count_nonzero(deepest > fold_tol))
        max_depth = float(deepest.max())
    return Profile(
        along=np.ascontiguousarray(s[keep], dtype=np.float64),
        height=np.ascontiguousarray(h[keep], dtype=np.float64),
        n_overhangs=n_over,
        max_depth=max_depth,
        length=arc_length(piece),
    )

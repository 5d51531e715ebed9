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
    point with empty substrate, the image border).  With ``n_interfaces = N`` the N
    longest pieces are kept (a scratch assay has two fronts), each at least
    ``min_fraction`` of the longest; with ``n_interfaces = "auto"`` every piece that
    *spans the field*: whose extent along its own axis covers at least ``span_fraction``
    of the traced field along that axis (the longest piece alone if none does).
Orientation
    ``axis="y"``: the interface runs along the image rows (a roughly vertical line),
    ``h = x(y)``; ``axis="x"``: it runs along the columns, ``h = y(x)``.  Each piece has
    its own axis (:func:`piece_axis`): the one whose single-valued profile keeps more of
    the piece (the arc fraction kept times the fraction of the piece's extent spanned),
    the principal axis of its points on a tie.  Pooling the points of several pieces
    would be wrong: two vertical fronts far apart spread more across than along.
Overhangs
    A profile must be single-valued.  The piece is walked in the direction of increasing
    along-coordinate ``s`` (reversed if it ends lower than it starts) and a point is kept
    iff its ``s`` exceeds that of every point before it: the profile is the height where
    the interface *first reaches* each ``s`` (the rule used for simulated interfaces too,
    :mod:`interfacelab.extract.snapshots`).  An *overhang* is a maximal run of dropped
    points; runs whose depth (how far ``s`` falls back below its running maximum) exceeds
    ``fold_tol`` pixels are counted and reported per frame, shallower ones are sub-pixel
    jitter of the contour.  Each profile also says how much of its piece it represents:
    the arc-length fraction dropped and the fraction of the piece's extent it spans.
Edge width
    :func:`edge_width` measures the blur of a map (a smoothed signal, or the boundary
    field) across the stored line: the map is sampled along the normals of the profile,
    the median over points of those cuts is fitted by an error function, and its standard
    deviation is the Gaussian-equivalent width (pixels) that attenuates the traced line's
    short waves.
Gap width
    :func:`gap_width` is the area between two fronts over their common span.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from interfacelab.choices import AXES
from interfacelab.errors import InputError

__all__ = [
    "Profile",
    "TraceParams",
    "arc_length",
    "boundary_band",
    "choose_axis",
    "edge_width",
    "gap_width",
    "piece_axis",
    "profile_rows_cols",
    "single_valued_profile",
    "trace_boundaries",
]


#: ``n_interfaces`` value that keeps every piece spanning the field.
AUTO = "auto"


@dataclass(frozen=True)
class TraceParams:
    """How to trace and orient the boundary.

    Parameters
    ----------
    axis : {"auto", "x", "y"}
        Direction the interface runs along (see the module docstring).
    n_interfaces : int or "auto"
        Longest boundary pieces kept per frame, or ``"auto"``: the pieces that span the
        field (see the module docstring).
    min_length : float
        Pieces shorter than this (pixels of arc length) are not interfaces.
    min_fraction : float
        With several interfaces, each must be at least this fraction of the longest.
    band : float or None
        Half-width of the band in pixels; None: ``2 sigma + 3``.
    fold_tol : float
        Overhangs deeper than this (pixels) are counted.
    span_fraction : float
        ``"auto"``: a piece spans the field when its extent along its own axis is at
        least this fraction of the traced field's size along that axis.
    """

    axis: str = "auto"
    n_interfaces: int | str = 1
    min_length: float = 20.0
    min_fraction: float = 0.25
    band: float | None = None
    fold_tol: float = 1.0
    span_fraction: float = 0.5

    def __post_init__(self):
        if self.axis not in AXES:
            raise InputError(f"--axis must be one of {', '.join(AXES)}; got {self.axis!r}")
        n = self.n_interfaces
        if isinstance(n, str):
            if n != AUTO:
                raise InputError(
                    f"--interfaces must be 'auto' or an integer >= 1; got {n!r}",
                    option="interfaces",
                )
        elif isinstance(n, bool) or int(n) != n or int(n) < 1:
            raise InputError(
                f"--interfaces must be >= 1 (or 'auto'); got {n!r}", option="interfaces"
            )
        else:
            object.__setattr__(self, "n_interfaces", int(n))
        if not (self.min_length >= 0):
            raise InputError(f"--min-length must be >= 0; got {self.min_length!r}")
        if self.band is not None and not (self.band > 0):
            raise InputError(f"--band must be > 0 pixels; got {self.band!r}", option="band")
        if not (0.0 < self.span_fraction <= 1.0):
            raise InputError(f"span_fraction must be in (0, 1]; got {self.span_fraction!r}")

    @property
    def auto(self) -> bool:
        """Whether the number of interfaces is chosen per frame (``"auto"``)."""
        return self.n_interfaces == AUTO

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
    extent : float
        Extent of the traced piece along the axis (max - min of its along-coordinate),
        pixels.
    dropped_fraction : float
        Fraction of the piece's arc length whose points the overhang rule dropped.
    """

    along: np.ndarray
    height: np.ndarray
    n_overhangs: int
    max_depth: float
    length: float
    extent: float = math.nan
    dropped_fraction: float = 0.0

    @property
    def span(self) -> float:
        """Extent of the profile along the axis (pixels)."""
        return float(self.along[-1] - self.along[0]) if self.along.size else 0.0

    @property
    def coverage(self) -> float:
        """Fraction of the piece's extent along the axis that the profile spans."""
        if not (self.extent > 0):
            return 1.0
        return min(1.0, self.span / self.extent)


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
        ``params.n_interfaces``, or those spanning the field with ``"auto"``), ordered
        along the piece.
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
    candidates = [
        np.asarray(pieces[i], dtype=np.float64)
        for i in order
        if lengths[i] >= params.min_length and pieces[i].shape[0] >= 4
    ]
    if not candidates:
        return []
    if params.auto:
        height, width = seg.classes.shape
        field_size = {"y": max(1.0, height - 1.0 - 2 * edge), "x": max(1.0, width - 1.0 - 2 * edge)}
        spanning = []
        for p in candidates:
            ax = piece_axis(p)
            col = 0 if ax == "y" else 1
            extent = float(p[:, col].max() - p[:, col].min())
            if extent >= params.span_fraction * field_size[ax]:
                spanning.append(p)
        return spanning or candidates[:1]
    longest = arc_length(candidates[0])
    kept = [candidates[0]]
    for p in candidates[1 : int(params.n_interfaces)]:
        if arc_length(p) < params.min_fraction * longest:
            break
        kept.append(p)
    return kept


def _principal_axis(pts: np.ndarray) -> str:
    cov = np.cov(pts.T)
    w, v = np.linalg.eigh(cov)
    main = v[:, int(np.argmax(w))]
    return "y" if abs(main[0]) >= abs(main[1]) else "x"


def piece_axis(piece: np.ndarray, fold_tol: float = 1.0) -> str:
    """The axis along which one traced piece is best represented by a single-valued profile.

    Parameters
    ----------
    piece : (m, 2) float ndarray
        ``(row, col)`` points in order along the boundary.
    fold_tol : float
        Passed to :func:`single_valued_profile`.

    Returns
    -------
    {"x", "y"}
        The axis whose profile keeps the larger share of the piece, scored as the arc
        fraction kept times the fraction of the piece's extent spanned; the principal
        axis of the points when the two scores are within 1 %.
    """
    scores = {}
    for ax in ("y", "x"):
        p = single_valued_profile(piece, ax, fold_tol)
        scores[ax] = (1.0 - p.dropped_fraction) * p.coverage
    if abs(scores["y"] - scores["x"]) <= 0.01 * max(scores.values()):
        return _principal_axis(piece)
    return "y" if scores["y"] > scores["x"] else "x"


def choose_axis(pieces: list[np.ndarray], axes: list[str] | None = None) -> str:
    """One axis for several pieces: each piece's own :func:`piece_axis`, weighted by length.

    The axis of the arc-length majority of ``pieces`` (never the principal axis of their
    pooled points: two vertical fronts 1500 px apart spread more across than along).
    ``axes``: the pieces' own axes when already known.
    """
    if axes is None:
        axes = [piece_axis(p) for p in pieces]
    weight = {"x": 0.0, "y": 0.0}
    for p, a in zip(pieces, axes, strict=True):
        weight[a] += arc_length(p)
    return "y" if weight["y"] >= weight["x"] else "x"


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
    # arc length carried by each point: half of each adjacent segment
    seg = np.hypot(np.diff(s), np.diff(h))
    w = np.zeros(s.size)
    w[:-1] += 0.5 * seg
    w[1:] += 0.5 * seg
    total = float(w.sum())
    dropped_fraction = float(w[dropped].sum()) / total if total > 0 else 0.0
    return Profile(
        along=np.ascontiguousarray(s[keep], dtype=np.float64),
        height=np.ascontiguousarray(h[keep], dtype=np.float64),
        n_overhangs=n_over,
        max_depth=max_depth,
        length=total,
        extent=float(s.max() - s.min()) if s.size else 0.0,
        dropped_fraction=dropped_fraction,
    )


def profile_rows_cols(profile: Profile, axis: str) -> np.ndarray:
    """(m, 2) ``(row, col)`` pixel coordinates of a profile (for drawing and sampling)."""
    if axis == "y":
        return np.column_stack([profile.along, profile.height])
    return np.column_stack([profile.height, profile.along])


# ----------------------------------------------------------------------------- edge width


def _normals(line: np.ndarray, half: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals ((m, 2), (row, col)) of a polyline from chords over +-``half`` points,
    and a mask of the points where the chord is long enough to define one."""
    m = line.shape[0]
    i = np.arange(m)
    a = line[np.clip(i + half, 0, m - 1)]
    b = line[np.clip(i - half, 0, m - 1)]
    t = a - b
    norm = np.hypot(t[:, 0], t[:, 1])
    ok = norm > 0.5 * half
    safe = np.where(ok, norm, 1.0)
    n = np.column_stack([t[:, 1] / safe, -t[:, 0] / safe])
    return n, ok


def _erf_cut(d, a, b, d0, s):
    from scipy.special import ndtr

    return a + b * ndtr((d - d0) / s)


def _erf_cut_jac(d, a, b, d0, s):
    from scipy.special import ndtr

    u = (d - d0) / s
    phi = np.exp(-0.5 * u * u) / math.sqrt(2.0 * math.pi)
    return np.column_stack([np.ones_like(d), ndtr(u), -b * phi / s, -b * phi * u / s])


def edge_width(
    field: np.ndarray,
    lines: list[np.ndarray],
    *,
    radius: float,
    step: float = 0.5,
    max_points: int = 500,
) -> float:
    """Gaussian-equivalent blur width of a map (a smoothed signal, a boundary field) across
    traced lines.

    The map is sampled (bicubic interpolation: a bilinear one would add about 1/6 px^2 to
    the variance) along the normal of every line point at offsets
    ``-radius ... radius``; each line's cuts are oriented so that the field rises along
    them; the median over all points at each offset is fitted by
    ``a + b Phi((d - d0) / s)`` (Phi the unit normal CDF).  For a step edge blurred by a
    Gaussian of standard deviation ``s`` (optics and smoothing together) this returns
    ``s``; the traced line's modes of wavenumber q are attenuated by about
    ``exp(-q^2 s^2 / 2)``.

    Parameters
    ----------
    field : (H, W) float ndarray
        A map that steps across the lines (levels on either side arbitrary).
    lines : list of (m, 2) float ndarray
        ``(row, col)`` pixel coordinates of the stored profiles.
    radius : float
        Half-length of the cuts, pixels (at least 3 widths for an unbiased fit).
    step : float
        Spacing of the samples along a cut, pixels.
    max_points : int
        About this many line points (evenly chosen) are used at most.

    Returns
    -------
    float
        The width ``s`` in pixels, NaN where it cannot be measured (no usable cut, no
        rise, or a fit that does not converge inside the cuts).
    """
    import cv2
    from scipy.optimize import curve_fit

    fld = np.ascontiguousarray(field, dtype=np.float32)
    height, width = fld.shape
    d = np.arange(-radius, radius + 0.5 * step, step)
    cuts = []
    total = sum(int(ln.shape[0]) for ln in lines)
    if total == 0 or d.size < 8:
        return math.nan
    stride = max(1, total // max_points)
    for line in lines:
        line = np.asarray(line, dtype=np.float64)
        if line.shape[0] < 8:
            continue
        normal, ok = _normals(line, half=3)
        pts, normal = line[ok][::stride], normal[ok][::stride]
        if pts.shape[0] == 0:
            continue
        rr = pts[:, :1] + d[None, :] * normal[:, :1]
        cc = pts[:, 1:] + d[None, :] * normal[:, 1:]
        inside = ((rr >= 0) & (rr <= height - 1) & (cc >= 0) & (cc <= width - 1)).all(axis=1)
        if not inside.any():
            continue
        vals = cv2.remap(
            fld,
            cc[inside].astype(np.float32),
            rr[inside].astype(np.float32),
            cv2.INTER_CUBIC,
            borderMode=cv2.BORDER_REPLICATE,
        )
        half = d.size // 2
        rise = float(vals[:, half + 1 :].mean() - vals[:, :half].mean())
        cuts.append(vals if rise >= 0 else vals[:, ::-1])
    if not cuts:
        return math.nan
    prof = np.median(np.concatenate(cuts), axis=0).astype(np.float64)
    lo, hi = float(np.median(prof[: d.size // 4])), float(np.median(prof[-(d.size // 4) :]))
    if not hi > lo:
        return math.nan
    # start: the 16-84 % rise over two, centred where the profile crosses its middle
    frac = (prof - lo) / (hi - lo)
    s0 = max(0.3, 0.5 * step * np.count_nonzero((frac > 0.16) & (frac < 0.84)))
    d0 = float(d[int(np.argmin(np.abs(frac - 0.5)))])
    try:
        popt, _ = curve_fit(
            _erf_cut, d, prof, p0=(lo, hi - lo, d0, s0), jac=_erf_cut_jac, method="lm"
        )
    except (RuntimeError, ValueError):
        return math.nan
    s = abs(float(popt[3]))
    if not (np.isfinite(s) and popt[1] * popt[3] > 0 and abs(popt[2]) < radius):
        return math.nan
    if not (0.05 < s < radius / 2.0):  # the cuts did not reach the plateaus
        return math.nan
    return s


# ----------------------------------------------------------------------------- gap width


def gap_width(p0: Profile, p1: Profile, *, classes: np.ndarray | None = None, axis: str = "y"):
    """Mean distance between two fronts: the area between them over their common span.

    Parameters
    ----------
    p0, p1 : Profile
        Two profiles along the same axis (pixels).
    classes : (H, W) uint8 ndarray, optional
        Class map (sheet mode: 0 substrate); when given, the width is reported only if
        the mid-line between the fronts lies mostly (> 50 %) on substrate, i.e. the fronts
        bound a gap rather than a strip of tissue.
    axis : {"x", "y"}
        The profiles' axis (needed with ``classes``).

    Returns
    -------
    float
        Pixels; NaN where the fronts share no span or do not bound a gap.
    """
    lo = max(float(p0.along[0]), float(p1.along[0]))
    hi = min(float(p0.along[-1]), float(p1.along[-1]))
    if not hi - lo >= 1.0:
        return math.nan
    s = np.linspace(lo, hi, max(2, int(math.ceil(hi - lo)) + 1))
    h0 = np.interp(s, p0.along, p0.height)
    h1 = np.interp(s, p1.along, p1.height)
    if classes is not None:
        mid = np.rint(0.5 * (h0 + h1)).astype(np.int64)
        si = np.rint(s).astype(np.int64)
        r, c = (si, mid) if axis == "y" else (mid, si)
        ok = (r >= 0) & (r < classes.shape[0]) & (c >= 0) & (c < classes.shape[1])
        if not ok.any() or np.mean(classes[r[ok], c[ok]] == 0) <= 0.5:
            return math.nan
    area = float(np.trapezoid(np.abs(h1 - h0), s))
    return area / (hi - lo)

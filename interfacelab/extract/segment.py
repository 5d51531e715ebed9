"""Segmentation of microscopy frames into the two classes whose boundary is the interface.

Four modes (``--mode``), each producing a class map and a continuous *boundary field*
whose 0.5 level is the boundary between the two classes, with sub-pixel accuracy:

``two-channel``
    Population A is fluorescent in one channel, B in another (two dyes, two reporters).
    Each pixel is A, B or empty.  Use it whenever both populations are labelled: it is
    the most accurate mode, and the only one that separates the A|B contact line from the
    fronts of each population against empty substrate.
``one-label``
    One population is labelled, the other is confluent unlabelled tissue filling the rest
    of the field (or of the ``--roi``).  Each pixel is A (labelled) or B.
``sheet``
    A cell sheet against empty substrate in phase contrast or bright field.  Tissue is
    textured, substrate is flat, so the classifier is the local contrast
    ``c = s / m`` (local standard deviation over local mean under a Gaussian of width
    ``sigma``), as PHANTAST does for confluent cultures (Jaccard et al. 2014,
    doi:10.1002/bit.25115).  Each pixel is tissue or substrate.
``mask``
    Binary masks made elsewhere (ImageJ, MATLAB, Cellpose...): one mask (tissue against
    empty, like ``sheet``) or two (channels or files A and B, like ``two-channel``).
    Nonzero is tissue (any of 0/1, 0/255, 0/65535, bool; 1-bit TIFFs with
    PhotometricInterpretation MinIsWhite are read as displayed, so their white is tissue);
    ``invert`` makes zero the tissue.

Boundary field and sub-pixel level
    ``two-channel``: the fraction ``A / (A + B)`` of the two dyes, each rescaled by its
    background and by the *local* brightness of its own population near the boundary (a
    normalised convolution of the dye over the pixels well inside its population, out of
    reach of the other population's blurred light, over a window of ``LEVEL_WINDOW``
    pixels).  Where neighbouring cells differ in brightness (cell-scale texture), a global
    rescaling would move the 0.5 level towards the dimmer cell; the local one keeps it on
    the edge.  A common illumination factor cancels in the ratio.
    ``one-label``: the smoothed label rescaled so that the medians of its two classes are
    0 and 1.  ``sheet``: the squared contrast (the local variance of two textures is
    linear in the fraction of the window on each), rescaled by the substrate median and
    by the local tissue level near the edge (a normalised convolution over the tissue
    well inside the sheet), so a sheet whose texture varies across the field (uneven
    halos, dense and sparse regions) is cut at the middle of its *own* step.
    ``mask``: the mask smoothed by a Gaussian of ``sigma`` (1 px), whose 0.5 level runs
    through the midpoints of the pixel edges between tissue and empty (two masks: the
    fraction ``A / (A + B)`` of the smoothed masks).

Sheet scale
    Sparse sheets (cells that do not touch, as in scratch assays) read as a continuous
    tissue only when the contrast is averaged over about the spacing of their cells.
    Unless ``sigma`` is given, sheet mode picks that *tissue scale* per frame: the squared
    contrast at the fine scale (:data:`DEFAULT_SIGMA`, 4 px) is further smoothed at each
    scale of :data:`SHEET_SCALES` (times the fine scale, up to a 24th of the frame), and
    the scale at which tissue and substrate are most distinct -- the largest separability
    of the logarithm of the smoothed contrast -- is used.  The logarithm makes the
    classes comparable whatever fraction of the frame each covers and however much the
    texture of the tissue varies.  :attr:`Segmentation.sigma` is the total scale used.

Thresholds
    Automatic (Otsu or triangle on a subsample of the smoothed channel; sheet mode: Otsu
    of the log contrast) unless given.  In two-channel mode each dye's threshold decides
    where its population is; in the one-channel modes the automatic threshold only splits
    the histogram into the two classes, whose levels set the 0.5 level at which pixels
    are classified and the line is traced, while a manual threshold is that level itself.

Sieve
    In every mode each class is cleaned: connected islands smaller than ``min_area``
    pixels are merged into their surroundings (stray cells in a gap are removed, holes in
    a sheet are filled).

Absent classes
    An automatic threshold always splits a histogram, even one of pure noise.  A class is
    reported absent (:attr:`Segmentation.missing`, a complete sentence) when the split's
    separability (Otsu's between-class over total variance) is below
    :data:`MIN_SEPARABILITY`, when (sheet) the tissue's contrast is less than
    :data:`MIN_SHEET_RATIO` times the substrate's, or when the sieve leaves no pixel of it.
    The frame's :class:`Segmentation` is returned all the same, with the smoothed signals
    and a suggested threshold for each, so that a diagnostic overlay can be drawn.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from interfacelab.choices import SEGMENTATION_MODES, THRESHOLD_METHODS
from interfacelab.errors import InputError

__all__ = [
    "DEFAULT_SIGMA",
    "Segmentation",
    "SegmentationParams",
    "segment_frame",
]


#: Default smoothing scale (pixels) of each mode (sheet: the fine scale of the contrast,
#: to which an automatic tissue scale is added unless ``sigma`` is given).
DEFAULT_SIGMA = {"two-channel": 1.0, "one-label": 1.0, "sheet": 4.0, "mask": 1.0, "labels": 1.0}
#: ``sigma`` must be smaller than this fraction of the frame's smaller side.
MAX_SIGMA_FRACTION = 0.25

#: Class numbers in :attr:`Segmentation.classes`.
EMPTY, CLASS_A, CLASS_B = 0, 1, 2

#: Pixels of the subsample used for automatic thresholds (about 256 x 256).
_THRESHOLD_SAMPLE = 65536

#: Below this separability (between-class over total variance at the threshold, Otsu's
#: criterion) an automatic threshold has split a unimodal histogram: the class is absent.
#: Gaussian noise split at its mean gives 2/pi = 0.637; real fluorescence 0.84-0.95; the
#: log contrast of real sheets 0.82-0.89 at the scale chosen (measured on real frames,
#: docs/images.md).
MIN_SEPARABILITY = 0.68

#: Sheet mode: the tissue's median squared contrast must exceed the substrate's by this
#: factor (tissue's local standard deviation 1.5 times the substrate's), else the split
#: is between two textures of one class (all tissue, or all substrate with noise).
MIN_SHEET_RATIO = 2.25

#: Extra smoothing scales tried in sheet mode, in units of the fine scale (0: none).
SHEET_SCALES = (0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0)

#: Two-channel: the local level of each dye near the boundary is read this many sigma
#: (and twice, three times as many) into its population along the normal.
_NORMAL_DEPTH = 1.5

#: Sheet: window (Gaussian standard deviation, in units of the total scale) of the local
#: tissue level; wide enough to average many cells, narrow next to uneven halos.
_SHEET_WINDOW = 8.0


@dataclass(frozen=True)
class SegmentationParams:
    """How to segment frames.

    Parameters
    ----------
    mode : {"two-channel", "one-label", "sheet", "mask"}
        See the module docstring.
    sigma : float, optional
        Smoothing scale in pixels: the Gaussian applied to each channel (two-channel,
        one-label, mask) or the window of the local mean and standard deviation (sheet).
        None: :data:`DEFAULT_SIGMA` of the mode (1 px for fluorescence, where the optics
        already blur, and for masks; 4 px for sheets, about a third of a cell diameter at
        common magnifications, plus the automatic tissue scale, see the module docstring).
        A given sigma in sheet mode is used alone (no automatic tissue scale).
    threshold : tuple of float, optional
        Manual thresholds in the units of the smoothed signal: one per channel for
        two-channel (A, B), one for one-label (intensity) and sheet (local contrast
        ``s/m``, PHANTAST's epsilon).  None: automatic.  Not used in mask mode.
    threshold_method : {"otsu", "triangle"}
        Automatic threshold.  Triangle suits a small bright class on a large dark
        background; Otsu two classes of comparable size.
    min_area : float, optional
        Islands and holes smaller than this (pixels) are removed.  None: 0.2 % of the
        frame area, at least 64 pixels.
    footprint : bool
        two-channel only: a third channel (phase contrast or bright field) gives the
        tissue footprint, by local contrast as in sheet mode, and the dyes only say which
        population each tissue pixel belongs to (the larger rescaled dye).  Use it when a
        dye is dim or uneven, so the fluorescence alone misses the edge of a tissue (the
        Cohen lab's collision experiments segment this way).
    tissue_scale : float, optional
        sheet only: the extra smoothing of the contrast (pixels) instead of the one chosen
        per frame, e.g. the :attr:`Segmentation.sigma` chosen on a movie's first frame
        (``hypot(sigma, tissue_scale)`` is the total scale), so that every frame of a
        movie is measured at one scale.  0: none.
    populations : {1, 2}
        mask only: one mask (tissue against empty) or two (A and B, channels 0 and 1).
    invert : bool
        mask only: zero (black) is tissue instead of nonzero.
    auto_scale : bool, optional
        sheet only: choose the tissue scale per frame.  None: when neither ``sigma`` nor
        ``tissue_scale`` is given (then ``sigma`` is set to the fine scale, 4 px).
    """

    mode: str = "two-channel"
    sigma: float | None = None
    threshold: tuple[float, ...] | None = None
    threshold_method: str = "otsu"
    min_area: float | None = None
    footprint: bool = False
    tissue_scale: float | None = None
    populations: int = 1
    invert: bool = False
    auto_scale: bool | None = None

    def __post_init__(self):
        if self.mode not in SEGMENTATION_MODES:
            raise InputError(
                f"--mode must be one of {', '.join(SEGMENTATION_MODES)}; got {self.mode!r}"
            )
        if self.tissue_scale is not None and not (
            self.mode == "sheet" and np.isfinite(self.tissue_scale) and self.tissue_scale >= 0
        ):
            raise InputError(
                f"a tissue scale is for sheet mode and must be >= 0 pixels; got "
                f"{self.tissue_scale!r} in {self.mode} mode",
                option="sigma",
            )
        if self.auto_scale is None:  # decided once, so dataclasses.replace keeps it
            auto = self.mode == "sheet" and self.sigma is None and self.tissue_scale is None
            object.__setattr__(self, "auto_scale", auto)
        elif self.auto_scale and self.mode != "sheet":
            raise InputError("an automatic tissue scale is for sheet mode", option="sigma")
        if self.sigma is None:
            object.__setattr__(self, "sigma", DEFAULT_SIGMA[self.mode])
        if not (np.isfinite(self.sigma) and self.sigma > 0):
            raise InputError(f"--sigma must be > 0 pixels; got {self.sigma!r}", option="sigma")
        if self.threshold_method not in THRESHOLD_METHODS:
            raise InputError(
                f"--threshold-method must be one of {', '.join(THRESHOLD_METHODS)}; "
                f"got {self.threshold_method!r}",
                option="threshold_method",
            )
        if self.footprint and self.mode != "two-channel":
            raise InputError("a footprint channel is for two-channel mode", option="channels")
        if self.populations not in (1, 2):
            raise InputError(
                f"a mask input has 1 or 2 populations; got {self.populations!r}",
                option="channels",
            )
        if self.threshold is not None:
            if self.mode == "mask":
                raise InputError(
                    "--threshold is not used in mask mode (nonzero is tissue)",
                    option="threshold",
                )
            need = self.n_channels
            if len(self.threshold) != need:
                raise InputError(
                    f"--threshold takes {need} value(s) in {self.mode} mode; "
                    f"got {len(self.threshold)}",
                    option="threshold",
                )
            if not all(np.isfinite(t) for t in self.threshold):
                raise InputError("--threshold values must be finite", option="threshold")
        if self.min_area is not None and not (self.min_area >= 0):
            raise InputError(f"--min-area must be >= 0; got {self.min_area!r}", option="min_area")

    @property
    def n_channels(self) -> int:
        """Channels the mode reads (sheet reads one, or the mean of RGB)."""
        if self.mode == "two-channel":
            return 3 if self.footprint else 2
        if self.mode == "mask":
            return int(self.populations)
        return 1

    def check_frame(self, height: int, width: int, where: str) -> None:
        """Check the smoothing scale against the analysed frames (``height x width`` px;
        ``where`` names them, e.g. "the frames of movie.tif").

        ``sigma`` must be below :data:`MAX_SIGMA_FRACTION` of the smaller side: a wider
        Gaussian (two-channel mode reads local levels over 4 sigma) smooths the whole
        field into one level, and its cost grows with sigma (an 8 sigma wide kernel).

        Raises
        ------
        InputError
            Naming ``--sigma``, the limit and the frame size.
        """
        limit = MAX_SIGMA_FRACTION * min(height, width)
        if not self.sigma < limit:
            raise InputError(
                f"--sigma must be < {limit:g} pixels (a quarter of the smaller side of "
                f"{where}: {width} x {height} px); got {self.sigma:g}",
                option="sigma",
            )

    def sieve_area(self, shape: tuple[int, int]) -> float:
        if self.min_area is not None:
            return float(self.min_area)
        return max(64.0, 0.002 * shape[0] * shape[1])


@dataclass(frozen=True)
class Segmentation:
    """One segmented frame (also a frame where a class is missing).

    Attributes
    ----------
    classes : (H, W) uint8 ndarray
        0 empty, 1 class A, 2 class B.  Sheet and one-population mask: 1 tissue,
        0 substrate (no class B); one-label: 1 labelled, 2 unlabelled (no empty).
    field : (H, W) float32 ndarray
        Boundary field: about 1 in the first class of the pair, 0 in the second; the
        interface is its 0.5 level.
    pair : (int, int)
        The two classes whose boundary is the interface: (1, 2), or (1, 0) in sheet mode
        and for one mask.
    thresholds : tuple of float
        Thresholds used, one per signal, in the units of the smoothed signal (sheet: the
        local contrast ``s/m``; mask: 0.5 of the smoothed mask).
    levels : tuple of (float, float)
        Per signal, the medians (background, foreground) that rescale it to [0, 1]
        (globally; two-channel and sheet then rescale by local levels near the boundary).
    fractions : (3,) float ndarray
        Area fractions of classes 0, 1, 2 after the sieve.
    separability : tuple of float
        Per signal, between-class over total variance of the subsample at its threshold
        (sheet: of the log contrast at the automatic threshold, with both classes
        weighted equally, so that a narrow gap or a small colony is not penalised).
    automatic : bool
        Whether the thresholds were automatic (only then is a low separability a verdict).
    signals : tuple of (H, W) float32 ndarray
        The smoothed maps that were thresholded, one per signal, in the units of
        ``thresholds`` (two-channel: each smoothed dye, and the footprint contrast;
        one-label: the smoothed label; sheet: the local contrast ``s/m`` at
        :attr:`sigma`; mask: each smoothed mask, 0 to 1).
    suggested : tuple of float
        Per signal, the threshold that the automatic method finds on that signal (sheet:
        the Otsu threshold of its logarithm, the valley between substrate and tissue),
        in the units of ``thresholds``: what a user could pass as ``--threshold``.
    missing : str or None
        Why no boundary can exist in this frame (a class is absent), as one complete
        sentence; None when both classes of the pair are present.
    sigma : float
        Total smoothing scale used (pixels); in sheet mode with an automatic tissue scale,
        the fine scale and the tissue scale combined in quadrature.
    """

    classes: np.ndarray
    field: np.ndarray
    pair: tuple[int, int]
    thresholds: tuple[float, ...]
    levels: tuple[tuple[float, float], ...]
    fractions: np.ndarray
    separability: tuple[float, ...] = ()
    automatic: bool = True
    signals: tuple[np.ndarray, ...] = ()
    suggested: tuple[float, ...] = ()
    missing: str | None = None
    sigma: float = 1.0


# ----------------------------------------------------------------------------- helpers


def _smooth(img: np.ndarray, sigma: float) -> np.ndarray:
    import cv2

    if sigma <= 0:
        return img
    return cv2.GaussianBlur(img, (0, 0), sigmaX=sigma, sigmaY=sigma, borderType=cv2.BORDER_REFLECT)


def _subsample(img: np.ndarray) -> np.ndarray:
    step = max(1, int(np.sqrt(img.size / _THRESHOLD_SAMPLE)))
    return np.ascontiguousarray(img[step // 2 :: step, step // 2 :: step]).ravel()


def _auto_threshold(sample: np.ndarray, method: str) -> float:
    from skimage.filters import threshold_otsu, threshold_triangle

    if sample.size == 0 or float(sample.max()) <= float(sample.min()):
        return float(sample.max()) if sample.size else 0.0
    if method == "triangle":
        return float(threshold_triangle(sample))
    return float(threshold_otsu(sample))


def _valley(sample: np.ndarray, t: float) -> float:
    """Move a threshold ``t`` to the least populated level between the two classes' medians.

    Otsu's threshold maximises the between-class variance, which for a textured population
    (cells 50% dimmer to 50% brighter than the mean) lies at the dim end of that population:
    its dimmest cells fall below it and read as empty.  The valley of the histogram (the
    middle of the lowest run of a lightly smoothed histogram) is where the two classes are
    least confused whatever their spread.
    """
    lo_s, hi_s = sample[sample <= t], sample[sample > t]
    if lo_s.size == 0 or hi_s.size == 0:
        return t
    m0, m1 = float(np.median(lo_s)), float(np.median(hi_s))
    if not m1 > m0:
        return t
    counts, edges = np.histogram(sample, bins=64, range=(m0, m1))
    kernel = np.array([1.0, 2.0, 3.0, 2.0, 1.0])
    smooth = np.convolve(counts.astype(np.float64), kernel / kernel.sum(), mode="same")
    low = np.flatnonzero(smooth <= smooth.min() * (1.0 + 1e-9) + 1e-12)
    j = int(low[low.size // 2])  # the middle of the lowest run
    return float(0.5 * (edges[j] + edges[j + 1]))


def _separability(sample: np.ndarray, t: float) -> float:
    """Between-class over total variance of ``sample`` split at ``t`` (Otsu 1979)."""
    var = float(sample.var())
    if var <= 0:
        return 0.0
    below = sample <= t
    w = float(below.mean())
    if w in (0.0, 1.0):
        return 0.0
    d = float(sample[below].mean()) - float(sample[~below].mean())
    return w * (1.0 - w) * d * d / var


def _levels(sample: np.ndarray, t: float) -> tuple[float, float]:
    """Medians of the subsample below and above ``t`` (background, foreground)."""
    lo = sample[sample <= t]
    hi = sample[sample > t]
    lo_m = float(np.median(lo)) if lo.size else t
    hi_m = float(np.median(hi)) if hi.size else t
    if hi_m <= lo_m:
        hi_m = lo_m + max(abs(lo_m), 1.0) * 1e-6
    return lo_m, hi_m


def _rescale(img: np.ndarray, lo: float, hi: float) -> np.ndarray:
    out = img - np.float32(lo)
    out *= np.float32(1.0 / (hi - lo))
    return out


def _sieve(classes: np.ndarray, cls: int, value: int, min_area: float, field=None) -> None:
    """Merge the connected islands of class ``cls`` smaller than ``min_area`` pixels.

    They become class ``value`` (or, for ``value = -1``, the brighter population by
    ``field``); ``classes`` is changed in place.
    """
    import cv2

    from interfacelab.extract._segment_kernels import _merge_small

    mask = (classes == cls).view(np.uint8)
    n, lab = cv2.connectedComponents(mask, connectivity=8, ltype=cv2.CV_32S)
    if n > 1:
        f = field if field is not None else np.zeros((1, 1), np.float32)
        _merge_small(classes, lab, n, float(min_area), value, f)


def _block_mean(img: np.ndarray, f: int) -> np.ndarray:
    """Means over ``f x f`` blocks (edge blocks padded by reflection)."""
    import cv2

    h, w = img.shape
    nh, nw = -(-h // f), -(-w // f)
    if (nh * f, nw * f) != (h, w):
        img = cv2.copyMakeBorder(img, 0, nh * f - h, 0, nw * f - w, cv2.BORDER_REFLECT)
    return cv2.resize(img, (nw, nh), interpolation=cv2.INTER_AREA)


def _upsample(grid: np.ndarray, f: int, shape: tuple[int, int]) -> np.ndarray:
    """Bilinear interpolation of a block map back to pixels (block centres at b f + (f-1)/2)."""
    import cv2

    if f == 1:
        return grid[: shape[0], : shape[1]]
    nh, nw = grid.shape
    up = cv2.resize(grid, (nw * f, nh * f), interpolation=cv2.INTER_LINEAR)
    return np.ascontiguousarray(up[: shape[0], : shape[1]])


def _normalised(total: np.ndarray, count: np.ndarray, sigma: float, prior: float) -> np.ndarray:
    """Normalised convolution ``G*total / G*count``, tending to ``prior`` where count is 0."""
    k = np.float32(0.5)  # weight of the prior, in pixels
    s = _smooth(total, sigma)
    n = _smooth(count, sigma)
    return ((s + k * np.float32(prior)) / (n + k)).astype(np.float32)


def _absent(pair: tuple[int, int], fractions: np.ndarray) -> str | None:
    names = {
        0: "empty substrate" if pair == (1, 0) else "empty",
        1: "tissue" if pair == (1, 0) else "population A",
        2: "population B",
    }
    for c in pair:
        if fractions[c] == 0.0:
            return f"no {names[c]} found: the sieve left no pixel of it"
    return None


# ----------------------------------------------------------------------------- modes


def _gray(frame: np.ndarray) -> np.ndarray:
    if frame.shape[2] >= 3:
        return frame[:, :, :3].astype(np.float32).mean(axis=2)
    return frame[:, :, 0].astype(np.float32)


def _local_variance(gray: np.ndarray, sigma: float) -> np.ndarray:
    """Squared local contrast ``(s / m)**2`` under a Gaussian of width ``sigma``."""
    mean = _smooth(gray, sigma)
    sq = _smooth(gray * gray, sigma)
    var = sq - mean * mean
    np.maximum(var, 0.0, out=var)
    floor = np.float32(1e-6) * max(float(mean.max()), 1.0)
    m = np.maximum(mean, floor)
    var /= m * m
    return var.astype(np.float32, copy=False)


def _local_contrast(gray: np.ndarray, sigma: float) -> np.ndarray:
    """Local standard deviation over local mean under a Gaussian of width ``sigma``."""
    return np.sqrt(_local_variance(gray, sigma))


def segment_frame(frame: np.ndarray, params: SegmentationParams) -> Segmentation:
    """Classify the pixels of one frame and compute its boundary field.

    Parameters
    ----------
    frame : (H, W, C) or (H, W) ndarray
        One frame, any numeric or bool dtype; channel 0 (and 1 for two-channel or two
        masks, 2 for a footprint) as selected by ``--channels``.  Sheet mode uses channel
        0, or the mean of the first three.
    params : SegmentationParams

    Returns
    -------
    Segmentation
        Also for a frame where a class is absent: then :attr:`Segmentation.missing`
        says why, and the signals and suggested thresholds are there for a diagnostic.

    Raises
    ------
    InputError
        A frame of the wrong shape, or with fewer channels than the mode reads.
    """
    frame = np.asarray(frame)
    if frame.ndim == 2:
        frame = frame[:, :, None]
    if frame.ndim != 3:
        raise InputError(f"a frame must be (H, W) or (H, W, C); got shape {frame.shape}")
    if params.mode == "two-channel" and frame.shape[2] < 2:
        raise InputError(
            "two-channel mode needs two channels (one per population); this input has "
            f"{frame.shape[2]}: give two files, one per channel, or use --mode one-label",
            option="mode",
        )
    if params.footprint and frame.shape[2] < 3:
        raise InputError(
            f"a footprint needs a third channel; this input has {frame.shape[2]}",
            option="channels",
        )
    if params.mode == "mask":
        if frame.shape[2] < params.populations:
            raise InputError(
                f"two populations need two masks (files or channels); this input has "
                f"{frame.shape[2]}",
                option="channels",
            )
        return _segment_mask(frame, params)
    if params.mode == "sheet":
        return _segment_sheet(frame, params)
    return _segment_fluorescence(frame, params)


# ----------------------------------------------------------------------------- fluorescence


def _thresholds(signals, params):
    thresholds, suggested, levels, separability = [], [], [], []
    for i, s in enumerate(signals):
        sample = _subsample(s)
        auto = _auto_threshold(sample, params.threshold_method)
        if params.mode == "two-channel" and params.threshold_method == "otsu" and i < 2:
            auto = _valley(sample, auto)
        t = float(params.threshold[i]) if params.threshold is not None else auto
        lo, hi = _levels(sample, t)
        thresholds.append(t)
        suggested.append(auto)
        levels.append((lo, hi))
        separability.append(_separability(sample, t))
    return thresholds, suggested, levels, separability


def _not_bimodal(params: SegmentationParams, separability, pair) -> str | None:
    if params.threshold is not None:
        return None
    for i, eta in enumerate(separability):
        if eta < MIN_SEPARABILITY:
            what = ("population A", "population B", "tissue footprint")[i]
            if pair == (1, 0):
                what = "tissue"
            return (
                f"no {what} found: signal {i} is not bimodal, "
                f"separability {eta:.2f} < {MIN_SEPARABILITY}"
            )
    return None


def _local_field_two(sa, sb, g, levels, sigma: float) -> np.ndarray:
    """``A / (A + B)`` with each dye rescaled by its own population's brightness nearby.

    ``g`` is the globally rescaled ratio; near the boundary each dye's level is read a few
    pixels into its population along the normal (see :func:`_ratio_normal`).
    """
    from interfacelab.extract._segment_kernels import _ratio_normal

    (alo, ahi), (blo, bhi) = levels
    field = g.copy()
    depth = _NORMAL_DEPTH * max(float(sigma), 1.0)
    _ratio_normal(sa, sb, float(alo), float(ahi), float(blo), float(bhi), g, depth, field)
    return field


def _segment_fluorescence(frame: np.ndarray, params: SegmentationParams) -> Segmentation:
    sigma = params.sigma
    if params.mode == "two-channel":
        signals = [_smooth(frame[:, :, c].astype(np.float32), sigma) for c in (0, 1)]
        if params.footprint:
            signals.append(_local_contrast(frame[:, :, 2].astype(np.float32), sigma))
    else:
        signals = [_smooth(frame[:, :, 0].astype(np.float32), sigma)]
    thresholds, suggested, levels, separability = _thresholds(signals, params)
    min_area = params.sieve_area(frame.shape[:2])
    classes = np.zeros(frame.shape[:2], dtype=np.uint8)
    if params.mode == "two-channel":
        from interfacelab.extract._segment_kernels import _classify_two

        field = np.empty(frame.shape[:2], dtype=np.float32)
        (alo, ahi), (blo, bhi) = levels[:2]
        _classify_two(*signals[:2], *thresholds[:2], alo, ahi, blo, bhi, classes, field)
        if params.footprint:
            tissue = np.full(classes.shape, CLASS_B, dtype=np.uint8)
            tissue[signals[2] > thresholds[2]] = CLASS_A
            _sieve(tissue, CLASS_A, CLASS_B, min_area)
            _sieve(tissue, CLASS_B, CLASS_A, min_area)
            inside = tissue == CLASS_A
            # identity from the dyes smoothed over a few cells' worth of pixels, so a dim
            # rim of one tissue goes with the bright tissue next to it
            wide = np.empty_like(field)
            _classify_two(
                _smooth(signals[0], 4 * sigma),
                _smooth(signals[1], 4 * sigma),
                *thresholds[:2],
                alo,
                ahi,
                blo,
                bhi,
                np.empty_like(classes),
                wide,
            )
            a_wins = wide > 0.5
            classes[:] = EMPTY
            classes[inside & a_wins] = CLASS_A
            classes[inside & ~a_wins] = CLASS_B
            _sieve(classes, CLASS_A, CLASS_B, min_area)
            _sieve(classes, CLASS_B, CLASS_A, min_area)
        else:
            field = _local_field_two(signals[0], signals[1], field, levels[:2], sigma)
            _sieve(classes, CLASS_A, EMPTY, min_area)
            _sieve(classes, CLASS_B, EMPTY, min_area)
            _sieve(classes, EMPTY, -1, min_area, field)
        pair = (CLASS_A, CLASS_B)
    else:
        lo, hi = levels[0]
        t = thresholds[0]
        if params.threshold is not None:  # a manual threshold is the level itself
            hi = max(2.0 * t - lo, lo + max(abs(lo), 1.0) * 1e-6)
            levels[0] = (lo, hi)
        field = _rescale(signals[0], lo, hi)
        # pixels are classified at the field's 0.5 level, where the line is traced, so
        # the class boundary and the sub-pixel line agree
        classes[:] = CLASS_B
        classes[field > 0.5] = CLASS_A
        _sieve(classes, CLASS_A, CLASS_B, min_area)
        _sieve(classes, CLASS_B, CLASS_A, min_area)
        pair = (CLASS_A, CLASS_B)
    fractions = np.bincount(classes.ravel(), minlength=3)[:3] / classes.size
    missing = _absent(pair, fractions) or _not_bimodal(params, separability, pair)
    return Segmentation(
        classes=classes,
        field=field,
        pair=pair,
        thresholds=tuple(thresholds),
        levels=tuple(levels),
        fractions=fractions.astype(np.float64),
        separability=tuple(separability),
        automatic=params.threshold is None,
        signals=tuple(np.asarray(s, dtype=np.float32) for s in signals),
        suggested=tuple(suggested),
        missing=missing,
        sigma=float(sigma),
    )


# ----------------------------------------------------------------------------- sheet


def _balanced_separability(x: np.ndarray, t: float) -> float:
    """Otsu's separability of ``x`` split at ``t`` as if both classes were equally large.

    ``d**2 / (d**2 + 4 v)``, ``d`` the difference of the class means and ``v`` the mean of
    the class variances: equal to Otsu's criterion for a split into halves (2/pi for a
    Gaussian split at its mean), but not shrunk when one class is small (a narrow gap in
    a sheet covering 95 % of the frame).
    """
    below = x <= t
    if below.all() or not below.any():
        return 0.0
    a, b = x[below], x[~below]
    d = float(b.mean()) - float(a.mean())
    v = 0.5 * (float(a.var()) + float(b.var()))
    return d * d / (d * d + 4.0 * v) if d * d + v > 0 else 0.0


def _log_split(sample: np.ndarray) -> tuple[float, float]:
    """Otsu threshold of ``log(sample)`` (back in linear units) and its balanced separability."""
    floor = max(float(np.median(sample)) * 1e-4, 1e-12)
    x = np.log(np.maximum(sample, floor))
    t = _auto_threshold(x, "otsu")
    return float(np.exp(t)), _balanced_separability(x, t)


def _choose_tissue_scale(v: np.ndarray, sigma: float) -> float:
    """Extra smoothing (px) at which the log contrast separates best (see module doc)."""
    h, w = v.shape
    # on a grid of at most ~256 blocks a side, sampled at ~16k points: a choice, not a map
    f = max(1, int(round(sigma / 2.0)), -(-max(h, w) // 256))
    coarse = _block_mean(v, f) if f > 1 else v
    step = max(1, int(np.sqrt(coarse.size / 16384)))
    best, best_eta = 0.0, -1.0
    for k in SHEET_SCALES:
        extra = k * sigma
        if extra > min(h, w) / 24.0:
            break
        sample = _smooth(coarse, extra / f)[step // 2 :: step, step // 2 :: step].ravel()
        _, eta = _log_split(sample)
        if eta > best_eta + 1e-3:
            best, best_eta = extra, eta
    return best


def _smooth_large(v: np.ndarray, extra: float) -> np.ndarray:
    """``v`` smoothed by a Gaussian of ``extra`` px; on a coarse grid when ``extra`` is large."""
    if extra <= 0:
        return v
    f = max(1, int(extra // 2))  # the result is smooth over sigma_t > extra: a coarse grid
    if f == 1:
        return _smooth(v, extra)
    coarse = _block_mean(v, f)
    # the block mean already smooths by about sqrt((f**2 - 1) / 12) px
    rest = np.sqrt(max(extra**2 - (f * f - 1) / 12.0, 0.25))
    return _upsample(_smooth(coarse, rest / f), f, v.shape)


def _local_field_sheet(e, tissue, lo, hi, sigma_t: float) -> np.ndarray:
    """``(e - lo) / (L - lo)`` with L the tissue's local level well inside the sheet.

    L is the mean of ``e`` over the tissue more than ``2 sigma_t`` inside the sheet, in a
    Gaussian window of ``_SHEET_WINDOW sigma_t``, times the ratio of the tissue's median
    ``hi`` to its mean (the squared contrast is skewed: its mean lies above its median),
    and at least a fifth of the way from ``lo`` to ``hi``.
    """
    import cv2

    from interfacelab.extract._segment_kernels import _accumulate_one

    h, w = e.shape
    f = max(2, int(sigma_t))  # the level varies on scales of 3 sigma_t and more
    nb = (-(-h // f), -(-w // f))
    total, count = np.zeros(nb, np.float32), np.zeros(nb, np.float32)
    _accumulate_one(e, tissue, f, total, count)
    full = (count >= 0.5 * f * f).astype(np.uint8)
    deep = cv2.distanceTransform(full, cv2.DIST_L2, 3) > 2.0 * sigma_t / f
    total *= deep
    count *= deep
    n_deep = float(count.sum())
    if n_deep > 0:  # local means, scaled so that a uniform sheet gets its median, hi
        total *= np.float32(hi * n_deep / max(float(total.sum()), 1e-30))
    level = _normalised(total, count, _SHEET_WINDOW * sigma_t / f, hi)
    np.maximum(level, np.float32(lo + 0.2 * (hi - lo)), out=level)
    level -= np.float32(lo)
    field = e - np.float32(lo)
    field /= _upsample(level, f, (h, w))
    return field


def _segment_sheet(frame: np.ndarray, params: SegmentationParams) -> Segmentation:
    sigma = params.sigma
    v = _local_variance(_gray(frame), sigma)
    if params.auto_scale:
        extra = _choose_tissue_scale(v, sigma)
    else:
        extra = float(params.tissue_scale or 0.0)
    e = _smooth_large(v, extra)
    sigma_t = float(np.hypot(sigma, extra))
    sample = _subsample(e)
    t_auto, eta = _log_split(sample)
    lo, hi = _levels(sample, t_auto)
    min_area = params.sieve_area(frame.shape[:2])
    classes = np.zeros(frame.shape[:2], dtype=np.uint8)
    if params.threshold is not None:  # a manual threshold (contrast) is the level itself
        t = float(params.threshold[0]) ** 2
        lo_m, _ = _levels(sample, t)
        hi_m = max(2.0 * t - lo_m, lo_m + max(abs(lo_m), 1e-12) * 1e-6)
        field = _rescale(e, lo_m, hi_m)
        levels, threshold = (lo_m, hi_m), t
    else:
        field = _local_field_sheet(e, e > t_auto, lo, hi, sigma_t)
        levels, threshold = (lo, hi), t_auto
    classes[field > 0.5] = CLASS_A
    _sieve(classes, CLASS_A, EMPTY, min_area)
    _sieve(classes, EMPTY, CLASS_A, min_area)
    pair = (CLASS_A, EMPTY)
    fractions = np.bincount(classes.ravel(), minlength=3)[:3] / classes.size
    missing = _absent(pair, fractions)
    if missing is None and params.threshold is None:
        if eta < MIN_SEPARABILITY:
            missing = (
                "no tissue found: the local contrast is not bimodal at any scale, "
                f"separability {eta:.2f} < {MIN_SEPARABILITY}"
            )
        elif hi < MIN_SHEET_RATIO * lo:
            missing = (
                "no tissue found: the textured class is only "
                f"{np.sqrt(hi / max(lo, 1e-30)):.2f} times as contrasted as the flat one, "
                f"less than the {np.sqrt(MIN_SHEET_RATIO):.2f} that tells tissue from substrate"
            )
    return Segmentation(
        classes=classes,
        field=field,
        pair=pair,
        thresholds=(float(np.sqrt(threshold)),),
        levels=((float(np.sqrt(levels[0])), float(np.sqrt(max(levels[1], 0.0)))),),
        fractions=fractions.astype(np.float64),
        separability=(eta,),
        automatic=params.threshold is None,
        signals=(np.sqrt(e).astype(np.float32),),
        suggested=(float(np.sqrt(t_auto)),),
        missing=missing,
        sigma=sigma_t,
    )


# ----------------------------------------------------------------------------- masks


def _binary(plane: np.ndarray, invert: bool) -> np.ndarray:
    """Tissue pixels of one mask plane: above half its maximum (nonzero for 0/1 masks)."""
    if plane.dtype == np.bool_:
        m = plane
    else:
        p = plane.astype(np.float32)
        top = float(p.max()) if p.size else 0.0
        m = p > 0.5 * top if top > 0 else np.zeros(p.shape, dtype=bool)
    return ~m if invert else m


def _segment_mask(frame: np.ndarray, params: SegmentationParams) -> Segmentation:
    sigma = params.sigma
    masks = [_binary(frame[:, :, c], params.invert) for c in range(params.populations)]
    signals = [_smooth(m.astype(np.float32), sigma) for m in masks]
    classes = np.zeros(frame.shape[:2], dtype=np.uint8)
    min_area = params.sieve_area(frame.shape[:2])
    if params.populations == 1:
        field = signals[0]
        classes[masks[0]] = CLASS_A
        _sieve(classes, CLASS_A, EMPTY, min_area)
        _sieve(classes, EMPTY, CLASS_A, min_area)
        pair = (CLASS_A, EMPTY)
    else:
        a, b = signals
        field = (a / (a + b + np.float32(1e-6))).astype(np.float32)
        ma, mb = masks
        classes[ma] = CLASS_A
        classes[mb] = CLASS_B
        both = ma & mb
        classes[both & (field <= 0.5)] = CLASS_B
        classes[both & (field > 0.5)] = CLASS_A
        _sieve(classes, CLASS_A, EMPTY, min_area)
        _sieve(classes, CLASS_B, EMPTY, min_area)
        _sieve(classes, EMPTY, -1, min_area, field)
        pair = (CLASS_A, CLASS_B)
    fractions = np.bincount(classes.ravel(), minlength=3)[:3] / classes.size
    n = len(signals)
    return Segmentation(
        classes=classes,
        field=field,
        pair=pair,
        thresholds=(0.5,) * n,
        levels=((0.0, 1.0),) * n,
        fractions=fractions.astype(np.float64),
        separability=(1.0,) * n,
        automatic=False,
        signals=tuple(np.asarray(s, dtype=np.float32) for s in signals),
        suggested=(0.5,) * n,
        missing=_absent(pair, fractions),
        sigma=float(sigma),
    )

"""Segmentation of microscopy frames into the two classes whose boundary is the interface.

Three modes (``--mode``), each producing a class map and a continuous *boundary field*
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

In every mode each class is cleaned by a *sieve*: connected islands smaller than
``min_area`` pixels are merged into their surroundings (stray cells in a gap are removed,
holes in a sheet are filled).

Thresholds are automatic (Otsu or triangle, on a subsample of the smoothed channel or
contrast image) unless given.  In two-channel mode each dye's threshold decides where its
population is; in the one-channel modes the automatic threshold only splits the histogram
into the two classes, whose medians set the level (midway) at which pixels are classified
and the line is traced, while a manual threshold is that level itself.

The boundary field is the smoothed signal rescaled so that the median of each class is 0
and 1 (``two-channel``: the fraction
``A / (A + B)`` of the two rescaled dyes, which cancels uneven illumination; ``sheet``: the
squared contrast, since the local variance of two textures is linear in the fraction of
the window on each); its 0.5 level lies midway between the classes, which for a blurred
step edge is the edge itself.

An automatic threshold always splits a histogram, even one of pure noise.  A class is
reported absent when the split's separability (Otsu's between-class over total variance)
is below :data:`MIN_SEPARABILITY`, as well as when the sieve leaves no pixel of it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from interfacelab.errors import InputError

__all__ = [
    "DEFAULT_SIGMA",
    "MODES",
    "THRESHOLD_METHODS",
    "Segmentation",
    "SegmentationParams",
    "segment_frame",
]

MODES = ("two-channel", "one-label", "sheet")

#: Default smoothing scale (pixels) of each mode.
DEFAULT_SIGMA = {"two-channel": 1.0, "one-label": 1.0, "sheet": 4.0}
THRESHOLD_METHODS = ("otsu", "triangle")

#: Class numbers in :attr:`Segmentation.classes`.
EMPTY, CLASS_A, CLASS_B = 0, 1, 2

#: Pixels of the subsample used for automatic thresholds (about 256 x 256).
_THRESHOLD_SAMPLE = 65536

#: Below this separability (between-class over total variance at the threshold, Otsu's
#: criterion) an automatic threshold has split a unimodal histogram: the class is absent.
#: Gaussian noise split at its mean gives 2/pi = 0.637; real fluorescence 0.84-0.95 and
#: local-contrast images of sheets 0.70-0.79 (measured on ../shared/data/real).
MIN_SEPARABILITY = 0.68


@dataclass(frozen=True)
class SegmentationParams:
    """How to segment frames.

    Parameters
    ----------
    mode : {"two-channel", "one-label", "sheet"}
        See the module docstring.
    sigma : float, optional
        Smoothing scale in pixels: the Gaussian applied to each channel (two-channel,
        one-label) or the window of the local mean and standard deviation (sheet).
        None: :data:`DEFAULT_SIGMA` of the mode (1 px for fluorescence, where the optics
        already blur; 4 px for sheets, about a third of a cell diameter at common
        magnifications: on synthetic phase contrast with 12 px cells it traces the edge to
        1.5 px RMS, against 2.2 px at PHANTAST's 1.4-2).  Sparse sheets, whose cells do not
        touch, need about a cell diameter.
    threshold : tuple of float, optional
        Manual thresholds in the units of the smoothed signal: one per channel for
        two-channel (A, B), one for one-label (intensity) and sheet (local contrast
        ``s/m``, PHANTAST's epsilon).  None: automatic.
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
    """

    mode: str = "two-channel"
    sigma: float | None = None
    threshold: tuple[float, ...] | None = None
    threshold_method: str = "otsu"
    min_area: float | None = None
    footprint: bool = False

    def __post_init__(self):
        if self.mode not in MODES:
            raise InputError(f"--mode must be one of {', '.join(MODES)}; got {self.mode!r}")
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
        if self.threshold is not None:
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
        return 1

    def sieve_area(self, shape: tuple[int, int]) -> float:
        if self.min_area is not None:
            return float(self.min_area)
        return max(64.0, 0.002 * shape[0] * shape[1])


@dataclass(frozen=True)
class Segmentation:
    """One segmented frame.

    Attributes
    ----------
    classes : (H, W) uint8 ndarray
        0 empty, 1 class A, 2 class B.  Sheet mode: 1 tissue, 0 substrate (no class B);
        one-label: 1 labelled, 2 unlabelled (no empty).
    field : (H, W) float32 ndarray
        Boundary field: about 1 in the first class of the pair, 0 in the second; the
        interface is its 0.5 level.
    pair : (int, int)
        The two classes whose boundary is the interface: (1, 2), or (1, 0) in sheet mode.
    thresholds : tuple of float
        Thresholds used, in the units of the smoothed signal.
    levels : tuple of (float, float)
        Per signal, the medians (background, foreground) that rescale it to [0, 1].
    fractions : (3,) float ndarray
        Area fractions of classes 0, 1, 2 after the sieve.
    separability : tuple of float
        Per signal, between-class over total variance of the subsample at its threshold.
    automatic : bool
        Whether the thresholds were automatic (only then is a low separability a verdict).
    """

    classes: np.ndarray
    field: np.ndarray
    pair: tuple[int, int]
    thresholds: tuple[float, ...]
    levels: tuple[tuple[float, float], ...]
    fractions: np.ndarray
    separability: tuple[float, ...] = ()
    automatic: bool = True

    @property
    def missing(self) -> str | None:
        """Why no boundary can exist in this frame (a class is absent), else None."""
        a, b = self.pair
        names = {
            0: "empty substrate" if self.pair == (1, 0) else "empty",
            1: "tissue" if self.pair == (1, 0) else "population A",
            2: "population B",
        }
        for c in (a, b):
            if self.fractions[c] == 0.0:
                return f"no {names[c]} found"
        if self.automatic:
            for i, eta in enumerate(self.separability):
                if eta < MIN_SEPARABILITY:
                    what = ("population A", "population B", "tissue footprint")[i]
                    if self.pair == (1, 0):
                        what = "tissue"
                    return (
                        f"no {what} found: signal {i} is not bimodal "
                        f"(separability {eta:.2f} < {MIN_SEPARABILITY})"
                    )
        return None


# ----------------------------------------------------------------------------- helpers


def _smooth(img: np.ndarray, sigma: float) -> np.ndarray:
    import cv2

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


# ----------------------------------------------------------------------------- modes


def _gray(frame: np.ndarray) -> np.ndarray:
    if frame.shape[2] >= 3:
        return frame[:, :, :3].astype(np.float32).mean(axis=2)
    return frame[:, :, 0].astype(np.float32)


def _signal(frame: np.ndarray, params: SegmentationParams) -> list[np.ndarray]:
    """Smoothed signals that the thresholds act on (one per class-defining channel)."""
    sigma = params.sigma
    if params.mode == "two-channel":
        dyes = [_smooth(frame[:, :, c].astype(np.float32), sigma) for c in (0, 1)]
        if params.footprint:
            dyes.append(_local_contrast(frame[:, :, 2].astype(np.float32), sigma))
        return dyes
    if params.mode == "one-label":
        return [_smooth(frame[:, :, 0].astype(np.float32), sigma)]
    return [_local_contrast(_gray(frame), sigma)]


def _local_contrast(gray: np.ndarray, sigma: float) -> np.ndarray:
    """Local standard deviation over local mean under a Gaussian of width ``sigma``."""
    mean = _smooth(gray, sigma)
    sq = _smooth(gray * gray, sigma)
    var = sq - mean * mean
    np.maximum(var, 0.0, out=var)
    contrast = np.sqrt(var) / np.maximum(mean, np.float32(1e-6) * max(float(mean.max()), 1.0))
    return contrast.astype(np.float32, copy=False)


def segment_frame(frame: np.ndarray, params: SegmentationParams) -> Segmentation:
    """Classify the pixels of one frame and compute its boundary field.

    Parameters
    ----------
    frame : (H, W, C) ndarray
        One frame, any numeric dtype; channel 0 (and 1 for two-channel) as selected by
        ``--channels``.  Sheet mode uses channel 0, or the mean of the first three.
    params : SegmentationParams

    Returns
    -------
    Segmentation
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
    signals = _signal(frame, params)
    thresholds, levels, separability = [], [], []
    for i, s in enumerate(signals):
        sample = _subsample(s)
        if params.threshold is not None:
            t = float(params.threshold[i])
        else:
            t = _auto_threshold(sample, params.threshold_method)
        lo, hi = _levels(sample, t)
        thresholds.append(t)
        levels.append((lo, hi))
        separability.append(_separability(sample, t))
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
                _smooth(signals[0], 4 * params.sigma),
                _smooth(signals[1], 4 * params.sigma),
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
            _sieve(classes, CLASS_A, EMPTY, min_area)
            _sieve(classes, CLASS_B, EMPTY, min_area)
            _sieve(classes, EMPTY, -1, min_area, field)
        pair = (CLASS_A, CLASS_B)
    else:
        other = CLASS_B if params.mode == "one-label" else EMPTY
        lo, hi = levels[0]
        t = thresholds[0]
        if params.mode == "sheet":
            # the local *variance* is linear in the fraction of the window over tissue, so
            # its mid level lies on the edge; the standard deviation's would lie outside it
            value, lo, hi, t = signals[0] * signals[0], lo * lo, hi * hi, t * t
        else:
            value = signals[0]
        if params.threshold is not None:  # a manual threshold is the level itself
            hi = max(2.0 * t - lo, lo + max(abs(lo), 1.0) * 1e-6)
            levels[0] = (levels[0][0], float(np.sqrt(hi)) if params.mode == "sheet" else hi)
        field = _rescale(value, lo, hi)
        # pixels are classified at the field's 0.5 level, where the line is traced, so
        # the class boundary and the sub-pixel line agree
        classes[:] = other
        classes[field > 0.5] = CLASS_A
        _sieve(classes, CLASS_A, other, min_area)
        _sieve(classes, other, CLASS_A, min_area)
        pair = (CLASS_A, other)
    fractions = np.bincount(classes.ravel(), minlength=3)[:3] / classes.size
    return Segmentation(
        classes=classes,
        field=field,
        pair=pair,
        thresholds=tuple(thresholds),
        levels=tuple(levels),
        fractions=fractions.astype(np.float64),
        separability=tuple(separability),
        automatic=params.threshold is None,
    )

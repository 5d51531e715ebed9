"""Naive baseline for the ``interfacelab extract`` benchmark: what a user would write in skimage.

Full-resolution, pixel-level segmentation with scikit-image (plus one scipy.ndimage distance
transform), no sub-pixel refinement:

* :func:`naive_extract` (two-channel frames) -- ``threshold_otsu`` on each channel gives masks
  A and B; binary opening and closing with ``disk(2)``, ``remove_small_objects`` and
  ``remove_small_holes``; ``find_contours`` of the float mask of A at level 0.5; the
  longest contour, keeping its points within 2 px of mask B.
* :func:`naive_extract_sheet` (phase-contrast / bright-field sheet frames) -- local standard
  deviation from Gaussians (sigma 2) of the image and of its square, ``threshold_otsu``,
  the same morphology, ``find_contours`` of the tissue mask, the longest contour.

Both return the traced boundary as an ``(m, 2)`` array of ``(row, col)`` points in the
skimage convention (pixel centres at integer coordinates, origin at the top-left pixel).

:func:`main` renders 1024 x 1024 frames with ``tests/synthetic_images.py`` (known interface
``col = h(row)``), times the naive functions (median of 5) and prints frames/s and the RMS
error of the traced column against h over the rows the contour covers.

    python benchmarks/naive_extract_skimage.py [--size 1024] [--repeats 5] [--seed 0]
"""

from __future__ import annotations

import argparse
import inspect
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from scipy import ndimage
from skimage import filters, measure, morphology

if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

__all__ = ["contour_rms_error", "naive_extract", "naive_extract_sheet"]

#: Objects and holes up to this many pixels are removed.
SMALL_PX = 500
FOOTPRINT = morphology.disk(2)

# scikit-image 0.26 renamed the size arguments (and deprecated binary_opening/closing).
_NEW_SIZE_API = "max_size" in inspect.signature(morphology.remove_small_objects).parameters
_opening = getattr(morphology, "opening" if _NEW_SIZE_API else "binary_opening")
_closing = getattr(morphology, "closing" if _NEW_SIZE_API else "binary_closing")


def _clean(mask: np.ndarray) -> np.ndarray:
    """Opening, closing (disk(2)), then drop small objects and fill small holes."""
    mask = _closing(_opening(mask, FOOTPRINT), FOOTPRINT)
    if _NEW_SIZE_API:
        mask = morphology.remove_small_objects(mask, max_size=SMALL_PX)
        return morphology.remove_small_holes(mask, max_size=SMALL_PX)
    mask = morphology.remove_small_objects(mask, min_size=SMALL_PX + 1)
    return morphology.remove_small_holes(mask, area_threshold=SMALL_PX + 1)


def _longest_contour(mask: np.ndarray) -> np.ndarray:
    contours = measure.find_contours(mask.astype(np.float64), 0.5)
    if not contours:
        return np.empty((0, 2))
    return max(contours, key=len)


def naive_extract(frame2ch: np.ndarray) -> np.ndarray:
    """Trace the A | B boundary of a two-channel frame the naive way.

    Parameters
    ----------
    frame2ch : numpy.ndarray
        ``(H, W, 2)`` frame: channel 0 = dye of A, channel 1 = dye of B.

    Returns
    -------
    numpy.ndarray
        ``(m, 2)`` float64 ``(row, col)`` points of the longest contour of mask A that lie
        within 2 px of mask B.
    """
    a = frame2ch[..., 0].astype(np.float64)
    b = frame2ch[..., 1].astype(np.float64)
    mask_a = _clean(a > filters.threshold_otsu(a))
    mask_b = _clean(b > filters.threshold_otsu(b))
    contour = _longest_contour(mask_a)
    if contour.size == 0:
        return contour
    dist_b = ndimage.distance_transform_edt(~mask_b)
    idx = np.rint(contour).astype(np.intp)
    return contour[dist_b[idx[:, 0], idx[:, 1]] <= 2.0]


def naive_extract_sheet(frame: np.ndarray, sigma: float = 2.0) -> np.ndarray:
    """Trace the edge of a cell sheet (textured) against empty substrate (flat), naively.

    Parameters
    ----------
    frame : numpy.ndarray
        ``(H, W)`` phase-contrast or bright-field frame.
    sigma : float, optional
        Gaussian window of the local standard deviation.

    Returns
    -------
    numpy.ndarray
        ``(m, 2)`` float64 ``(row, col)`` points of the longest contour of the tissue mask.
    """
    img = frame.astype(np.float64)
    mean = filters.gaussian(img, sigma=sigma)
    mean_sq = filters.gaussian(img * img, sigma=sigma)
    local_std = np.sqrt(np.clip(mean_sq - mean * mean, 0.0, None))
    tissue = _clean(local_std > filters.threshold_otsu(local_std))
    return _longest_contour(tissue)


def contour_rms_error(points: np.ndarray, h: np.ndarray) -> tuple[float, float, float, int]:
    """RMS, mean and max |col - h(row)| of a traced boundary, over the rows it covers.

    The contour's col is averaged per distinct row coordinate and interpolated linearly to
    the integer rows that have a contour point within 1 row (gaps where points were
    dropped are not bridged; they show up as fewer rows covered).

    Returns
    -------
    tuple
        ``(rms_px, mean_px, max_abs_px, n_rows_covered)`` (mean = bias, + = into B);
        NaNs and 0 if nothing is covered.
    """
    if len(points) < 2:
        return float("nan"), float("nan"), float("nan"), 0
    rows, inv = np.unique(points[:, 0], return_inverse=True)
    cols = np.bincount(inv, weights=points[:, 1]) / np.bincount(inv)
    y = np.arange(h.size)
    j = np.clip(np.searchsorted(rows, y), 1, rows.size - 1)
    gap = np.minimum(np.abs(rows[j - 1] - y), np.abs(rows[j] - y))
    y = y[gap <= 1.0]
    if y.size == 0:
        return float("nan"), float("nan"), float("nan"), 0
    err = np.interp(y, rows, cols) - h[y]
    rms, bias = float(np.sqrt(np.mean(err**2))), float(err.mean())
    return rms, bias, float(np.abs(err).max()), int(y.size)


def _median_time(fn, frame, repeats: int) -> tuple[float, np.ndarray]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn(frame)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main() -> None:
    from tests import synthetic_images as si

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=1024, help="frame is size x size")
    ap.add_argument("--repeats", type=int, default=5, help="timing runs (median)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    n = args.size
    rw = si.random_walk_interface(n, x0=n / 2, amplitude_px=n / 50, corr_px=8.0, seed=args.seed)
    vor = si.voronoi_interface(n, x0=n / 2, cell_px=12.0, seed=args.seed + 1)
    cases = [
        ("two-channel", "random walk", naive_extract, rw,
         si.render_two_channel(rw, n, seed=args.seed + 10)),
        ("two-channel", "random walk, JPEG q75", naive_extract, rw,
         si.render_two_channel(rw, n, seed=args.seed + 10, jpeg_quality=75)),
        ("two-channel", "Voronoi", naive_extract, vor,
         si.render_two_channel(vor, n, seed=args.seed + 11)),
        ("sheet", "random walk (phase contrast)", naive_extract_sheet, rw,
         si.render_phase_contrast(rw, n, seed=args.seed + 12)),
    ]  # fmt: skip
    print(f"naive scikit-image extraction, {n} x {n} frames, median of {args.repeats} runs")
    for name, h in (("random walk", rw), ("Voronoi", vor)):
        print(
            f"  {name} interface: RMS amplitude {np.std(h):.1f} px, "
            f"RMS slope {np.std(np.diff(h)):.2f}, max |slope| {np.abs(np.diff(h)).max():.2f}"
        )
    header = (
        f"{'mode':<12} {'interface':<30} {'time [ms]':>9} {'frames/s':>9} "
        f"{'RMS [px]':>9} {'bias [px]':>9} {'max [px]':>9} {'rows':>6}"
    )
    print(header)
    print("-" * len(header))
    for mode, label, fn, h, frame in cases:
        t, pts = _median_time(fn, frame, args.repeats)
        rms, bias, worst, covered = contour_rms_error(pts, h)
        print(
            f"{mode:<12} {label:<30} {1e3 * t:>9.1f} {1.0 / t:>9.2f} "
            f"{rms:>9.3f} {bias:>+9.3f} {worst:>9.2f} {covered:>6d}"
        )


if __name__ == "__main__":
    main()

"""Slow, readable reference for ``interfacelab.analysis.spectrum``.

One polyline at a time: sort (and wrap and pad, if periodic) with numpy, interpolate with
``scipy.interpolate.PchipInterpolator`` (the same shape-preserving slopes and end-point rule as
MATLAB's ``pchip``), detrend, and ``numpy.fft``.  The batched Numba kernel must agree with this to
rounding; the benchmark times it as the baseline.
"""

import numpy as np
from scipy.interpolate import PchipInterpolator


def sort_and_merge(y, x):
    """Sort by y; average x over points with equal y."""
    order = np.argsort(y, kind="stable")
    y, x = y[order], x[order]
    uy, inverse, counts = np.unique(y, return_inverse=True, return_counts=True)
    ux = np.bincount(inverse, weights=x) / counts
    return uy, ux


def resample_one(y, x, period, yq):
    """PCHIP of one polyline at ``yq``; ``period`` None (open) or the period."""
    y = np.asarray(y, dtype=float)
    x = np.asarray(x, dtype=float)
    if period is not None:
        y = np.mod(y, period)
        y[y >= period] -= period
    y, x = sort_and_merge(y, x)
    if period is not None:
        y = np.concatenate([y[-2:] - period, y, y[:2] + period])
        x = np.concatenate([x[-2:], x, x[:2]])
    return PchipInterpolator(y, x, extrapolate=False)(yq)


def naive_spectrum(points, offsets, periods, n_points=None, detrend=None, span=None):
    """Return ``(q, hk2, w2, samples, y_grid, length)`` computed one polyline at a time."""
    points = np.asarray(points, dtype=float)
    offsets = np.asarray(offsets)
    periods = np.asarray(periods, dtype=float)
    lines = [points[offsets[i] : offsets[i + 1]] for i in range(len(offsets) - 1)]
    periodic = not np.isnan(periods[0])
    if periodic:
        length = float(periods[0])
        lo = 0.0
    else:
        if span is None:
            lo = max(line[:, 0].min() for line in lines)
            hi = min(line[:, 0].max() for line in lines)
        else:
            lo, hi = span
        length = hi - lo
    n = int(round(length)) if n_points is None else int(n_points)
    if detrend is None:
        detrend = "none" if periodic else "chord"
    j = np.arange(n)
    if periodic:
        yq = j * length / n
    elif detrend == "chord":
        yq = lo + j * length / n  # the chord-subtracted profile is one period
    else:
        yq = lo + (j + 0.5) * length / n
    samples = np.empty((len(lines), n))
    hk2 = np.empty((len(lines), n // 2))
    w2 = np.empty(len(lines))
    for i, line in enumerate(lines):
        s = resample_one(line[:, 0], line[:, 1], length if periodic else None, yq)
        samples[i] = s
        h = s - s.mean()
        if detrend == "chord" and not periodic:
            ends = resample_one(line[:, 0], line[:, 1], None, np.array([lo, hi]))
            h = s - (ends[0] + (ends[1] - ends[0]) * (yq - lo) / length)
            h = h - h.mean()
        if detrend == "linear":
            coef = np.polyfit(yq, h, 1)
            h = h - np.polyval(coef, yq)
            h = h - h.mean()
        f = np.fft.fft(h) / n
        hk2[i] = np.abs(f[1 : n // 2 + 1]) ** 2
        w2[i] = np.mean(h**2)
    q = 2 * np.pi * np.arange(1, n // 2 + 1) / length
    return q, hk2, w2, samples, yq, length

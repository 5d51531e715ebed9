"""Numba kernels for shape-preserving piecewise cubic Hermite interpolation (PCHIP).

Plain functions on float64 / int64 arrays, no validation and no I/O: the public wrappers in
:mod:`interfacelab.analysis.spectrum` check their inputs.  The slopes follow SLATEC ``DPCHIM``
(Fritsch & Butland's harmonic mean with Brodlie's weights, and the non-centred three-point end
formula made shape-preserving), which is what Octave's ``interp1(..., 'pchip')`` calls, and which
is the same rule as MATLAB's ``pchip``.  The Hermite cubic on each interval is evaluated in the
coefficient form and Horner order of Octave's ``pchip.m`` + ``ppval.m``, so that results agree
with Octave to rounding.

The batched kernel works on ragged polylines stored as concatenated ``(y, x)`` points plus
offsets; ``prange`` runs over contiguous chunks of polylines, each chunk with its own small scratch
arrays (two padding points in front, the wrapped, sorted, de-duplicated points, two behind), so no
array of the size of the input is allocated besides the output.

Readable reference: ``tests/naive_spectrum.py`` (scipy ``PchipInterpolator``).
"""

import math

import numba
import numpy as np

# Status codes written by ``_resample_batch`` (one per polyline).
STATUS_OK = 0
STATUS_TOO_FEW_DISTINCT = 1  # fewer than 2 distinct y after merging duplicates
STATUS_ZERO_INTERVAL = 2  # two padded periodic points coincide after rounding

# Bit flags written by ``_resample_batch`` (one per polyline).
FLAG_UNSORTED = 1  # the raw y were not strictly increasing
FLAG_MERGED = 2  # points with equal (wrapped) y were merged


@numba.njit(cache=True)
def _pchst(a, b):
    """sign(a) * sign(b) with sign(0) = 0, as SLATEC ``DPCHST``."""
    if a == 0.0 or b == 0.0:
        return 0.0
    if (a > 0.0) == (b > 0.0):
        return 1.0
    return -1.0


@numba.njit(cache=True)
def _pchip_slopes(y, x, d, lo, hi):
    """Write PCHIP derivatives of the points ``(y[lo:hi], x[lo:hi])`` into ``d[lo:hi]``.

    ``y`` strictly increasing on ``lo:hi`` and ``hi - lo >= 2``.  SLATEC ``DPCHIM``.
    """
    n = hi - lo
    h1 = y[lo + 1] - y[lo]
    del1 = (x[lo + 1] - x[lo]) / h1
    if n == 2:
        d[lo] = del1
        d[lo + 1] = del1
        return
    h2 = y[lo + 2] - y[lo + 1]
    del2 = (x[lo + 2] - x[lo + 1]) / h2
    # First point: non-centred three-point formula, made shape-preserving.
    hsum = h1 + h2
    w1 = (h1 + hsum) / hsum
    w2 = -h1 / hsum
    d0 = w1 * del1 + w2 * del2
    if _pchst(d0, del1) <= 0.0:
        d0 = 0.0
    elif _pchst(del1, del2) < 0.0:
        dmax = 3.0 * del1
        if abs(d0) > abs(dmax):
            d0 = dmax
    d[lo] = d0
    # Interior points: Brodlie's weighted harmonic mean where the data are strictly monotone.
    for i in range(lo + 1, hi - 1):
        if i > lo + 1:
            h1 = h2
            h2 = y[i + 1] - y[i]
            hsum = h1 + h2
            del1 = del2
            del2 = (x[i + 1] - x[i]) / h2
        di = 0.0
        if _pchst(del1, del2) > 0.0:
            hsumt3 = hsum + hsum + hsum
            w1 = (hsum + h1) / hsumt3
            w2 = (hsum + h2) / hsumt3
            dmax = max(abs(del1), abs(del2))
            dmin = min(abs(del1), abs(del2))
            di = dmin / (w1 * (del1 / dmax) + w2 * (del2 / dmax))
        d[i] = di
    # Last point: same rule, mirrored.
    w1 = -h2 / hsum
    w2 = (h2 + hsum) / hsum
    dn = w1 * del1 + w2 * del2
    if _pchst(dn, del2) <= 0.0:
        dn = 0.0
    elif _pchst(del1, del2) < 0.0:
        dmax = 3.0 * del2
        if abs(dn) > abs(dmax):
            dn = dmax
    d[hi - 1] = dn


@numba.njit(cache=True)
def _hermite_eval(y, x, d, lo, hi, yq, out, j0):
    """Evaluate the Hermite cubic through ``(y, x, d)[lo:hi]`` at ``yq`` into ``out[j0:]``.

    Queries below ``y[lo]`` use the first interval and above ``y[hi-1]`` the last (Octave
    ``lookup(..., "lr")``); the caller masks extrapolated values if it must.  Sorted queries are
    located by a forward walk, others by bisection.
    """
    k = lo
    last = hi - 2  # index of the last interval's left point
    for j in range(yq.shape[0]):
        t = yq[j]
        if t < y[k]:
            # Query went backwards: bisect in [lo, k].
            a = lo
            b = k
            while b - a > 1:
                c = (a + b) // 2
                if y[c] <= t:
                    a = c
                else:
                    b = c
            k = a
        while k < last and y[k + 1] <= t:
            k += 1
        h = y[k + 1] - y[k]
        delta = (x[k + 1] - x[k]) / h
        del1 = (d[k] - delta) / h
        del2 = (d[k + 1] - delta) / h
        c3 = del1 + del2
        c2 = -c3 - del1
        c3 = c3 / h
        s = t - y[k]
        out[j0 + j] = ((c3 * s + c2) * s + d[k]) * s + x[k]


@numba.njit(cache=True)
def _pchip_single(y, x, yq, out):
    """PCHIP of one sorted curve (``y`` strictly increasing, ``len(y) >= 2``) at ``yq``."""
    d = np.empty_like(y)
    _pchip_slopes(y, x, d, 0, y.shape[0])
    _hermite_eval(y, x, d, 0, y.shape[0], yq, out, 0)


@numba.njit(cache=True)
def _prepare_polyline(pts, s, m, periodic, period, wy, wx, tmp):
    """Copy polyline points ``pts[s:s+m]`` into ``wy[2:], wx[2:]``; wrap, sort and merge equal y.

    ``tmp`` is scratch of the same size.  A polyline that is sorted except for one wrap-around
    (an unwrapped periodic interface starting anywhere) is rotated rather than sorted.
    Returns ``(m_unique, flags)``.
    """
    b = 2
    flags = 0
    n_desc = 0
    r = 0
    for j in range(m):
        yy = pts[s + j, 0]
        if j > 0 and yy <= pts[s + j - 1, 0]:
            flags |= FLAG_UNSORTED
        if periodic and not (0.0 <= yy < period):
            yy = yy - period * math.floor(yy / period)
            if yy >= period:
                yy -= period
            if yy < 0.0:
                yy = 0.0
        wy[b + j] = yy
        wx[b + j] = pts[s + j, 1]
        if j > 0 and yy <= wy[b + j - 1]:
            n_desc += 1
            r = j
    if n_desc == 0:
        return m, flags
    if n_desc == 1 and wy[b + m - 1] < wy[b]:
        # two increasing runs, the second entirely below the first: rotate left by r
        for j in range(m):
            tmp[j] = wy[b + j]
        for j in range(m):
            wy[b + j] = tmp[(j + r) % m]
        for j in range(m):
            tmp[j] = wx[b + j]
        for j in range(m):
            wx[b + j] = tmp[(j + r) % m]
        return m, flags
    order = np.argsort(wy[b : b + m], kind="mergesort")
    for j in range(m):
        tmp[j] = wy[b + j]
    for j in range(m):
        wy[b + j] = tmp[order[j]]
    for j in range(m):
        tmp[j] = wx[b + j]
    for j in range(m):
        wx[b + j] = tmp[order[j]]
    # Merge runs of equal y by averaging x.
    w = b
    j = b
    end = b + m
    while j < end:
        yy = wy[j]
        acc = wx[j]
        c = 1
        j += 1
        while j < end and wy[j] == yy:
            acc += wx[j]
            c += 1
            j += 1
        wy[w] = yy
        wx[w] = acc / c
        w += 1
    if w - b < m:
        flags |= FLAG_MERGED
    return w - b, flags


@numba.njit(cache=True)
def _resample_one(pts, offsets, i, periodic, period, yq, wy, wx, wd, out, status, flags):
    """Resample polyline ``i`` into ``out[i]`` using the scratch arrays ``wy, wx, wd``."""
    s = offsets[i]
    m = offsets[i + 1] - s
    b = 2
    mu, fl = _prepare_polyline(pts, s, m, periodic, period, wy, wx, wd)
    flags[i] = fl
    if mu < 2:
        status[i] = STATUS_TOO_FEW_DISTINCT
        out[i, :] = np.nan
        return
    if periodic:
        wy[b - 2] = wy[b + mu - 2] - period
        wx[b - 2] = wx[b + mu - 2]
        wy[b - 1] = wy[b + mu - 1] - period
        wx[b - 1] = wx[b + mu - 1]
        wy[b + mu] = wy[b] + period
        wx[b + mu] = wx[b]
        wy[b + mu + 1] = wy[b + 1] + period
        wx[b + mu + 1] = wx[b + 1]
        lo = b - 2
        hi = b + mu + 2
        # shifting by the period can round two padding points onto each other
        if not (wy[lo + 1] > wy[lo] and wy[hi - 1] > wy[hi - 2]):
            status[i] = STATUS_ZERO_INTERVAL
            out[i, :] = np.nan
            return
    else:
        lo = b
        hi = b + mu
    _pchip_slopes(wy, wx, wd, lo, hi)
    _hermite_eval(wy, wx, wd, lo, hi, yq, out[i], 0)
    status[i] = STATUS_OK


@numba.njit(cache=True, parallel=True)
def _resample_batch(pts, offsets, periodic, period, yq, max_m, n_chunks, out, status, flags):
    """Resample every polyline onto the common grid ``yq`` with PCHIP (parallel over chunks).

    Parameters
    ----------
    pts : (P, 2) float64
        Concatenated ``(y, x)`` points; polyline ``i`` is rows ``offsets[i]:offsets[i+1]``.
    offsets : (M+1,) int64
    periodic : bool
        If true, every polyline is wrapped into ``[0, period)`` and padded with two points from
        each end shifted by ``-period`` / ``+period``, so the interpolant is periodic on the grid.
    period : float
        Common period (ignored when not periodic).
    yq : (n,) float64
        Query grid, inside ``[0, period)`` or inside every polyline's y range.
    max_m : int
        Largest number of points in a polyline (sizes the per-chunk scratch arrays).
    n_chunks : int
        Number of contiguous chunks of polylines handed to the threads.
    out : (M, n) float64
        Samples (written).
    status : (M,) int64
        ``STATUS_*`` per polyline (written).
    flags : (M,) int64
        ``FLAG_*`` bits per polyline (written).
    """
    n_lines = offsets.shape[0] - 1
    for c in numba.prange(n_chunks):
        wy = np.empty(max_m + 4)
        wx = np.empty(max_m + 4)
        wd = np.empty(max_m + 4)
        for i in range(c * n_lines // n_chunks, (c + 1) * n_lines // n_chunks):
            _resample_one(pts, offsets, i, periodic, period, yq, wy, wx, wd, out, status, flags)


@numba.njit(cache=True)
def _resample_serial(pts, offsets, periodic, period, yq, max_m, out, status, flags):
    """Serial twin of ``_resample_batch`` for small batches (no thread-pool start-up)."""
    wy = np.empty(max_m + 4)
    wx = np.empty(max_m + 4)
    wd = np.empty(max_m + 4)
    for i in range(offsets.shape[0] - 1):
        _resample_one(pts, offsets, i, periodic, period, yq, wy, wx, wd, out, status, flags)


@numba.njit(cache=True)
def _y_range_one(pts, offsets, i, ymin, ymax, first_bad):
    """Min and max of y of polyline ``i``, and its first point with a non-finite coordinate."""
    lo = np.inf
    hi = -np.inf
    bad = -1
    for j in range(offsets[i], offsets[i + 1]):
        yy = pts[j, 0]
        if bad < 0 and not (math.isfinite(yy) and math.isfinite(pts[j, 1])):
            bad = j
        lo = min(lo, yy)
        hi = max(hi, yy)
    ymin[i] = lo
    ymax[i] = hi
    first_bad[i] = bad


@numba.njit(cache=True, parallel=True)
def _y_ranges(pts, offsets, ymin, ymax, first_bad):
    """Per polyline: min and max of y, and the first point with a non-finite coordinate (or -1)."""
    for i in numba.prange(offsets.shape[0] - 1):
        _y_range_one(pts, offsets, i, ymin, ymax, first_bad)


@numba.njit(cache=True)
def _y_ranges_serial(pts, offsets, ymin, ymax, first_bad):
    """Serial twin of ``_y_ranges``."""
    for i in range(offsets.shape[0] - 1):
        _y_range_one(pts, offsets, i, ymin, ymax, first_bad)

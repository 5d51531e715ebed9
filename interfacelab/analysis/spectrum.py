"""Interfacial fluctuation spectra: PCHIP resampling of polylines, detrending, FFT.

Each interface is a polyline of ``(y, x)`` points, the interface running along ``y`` and
fluctuating in ``x``.  It is interpolated with shape-preserving piecewise cubic Hermite
interpolation (PCHIP, as MATLAB / Octave ``interp1(y, x, yq, 'pchip')``) onto ``n`` evenly
spaced points, its mean (and, for open interfaces, the chord through its two end points) is
removed, and its discrete Fourier transform gives ``|h_k|^2 = |FFT(h)_k / n|^2`` for
``k = 1 .. n // 2`` and ``q = 2 pi k / L``.  See ``docs/spectrum.md`` for the method and its
conventions.

References
----------
Yue, Packard, Sussman, "Scale-dependent sharpening of interfacial fluctuations in shape-based
models of dense cellular sheets", eqs. 3 and 4.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from interfacelab.analysis import _pchip_kernels as _k
from interfacelab.choices import DETRENDS
from interfacelab.errors import InputError
from interfacelab.limits import check_memory

__all__ = [
    "OpenWindow",
    "Spectrum",
    "WindowCoverage",
    "average_spectrum",
    "choose_open_window",
    "compute_spectrum",
    "parseval_w2",
    "pchip_interpolate",
    "polyline_extent",
    "resample_interfaces",
    "window_coverage",
]


# Below this many polylines the serial kernel is used: starting the thread pool costs more than
# it saves, and OpenMP worker threads that spin after a parallel region slow down the numpy work
# that follows on a machine with few cores.
_SERIAL_BELOW = 512

#: Largest number of samples per interface ``n`` (``--points``): 2**20, far beyond the
#: resolution of any traced or simulated line.
MAX_POINTS = 2**20
#: Peak memory per interface and sample point of :func:`compute_spectrum` and of the
#: statistics and the file written after it (bytes; measured 40 B on 1000 interfaces of
#: 20000 points: the samples, their FFT, |h_k|^2 and its per-mode statistics).
MEMORY_PER_POINT = 48


@dataclass(frozen=True)
class Spectrum:
    """Per-polyline fluctuation spectra of a set of interfaces (arrays are read-only).

    Attributes
    ----------
    q : (K,) ndarray of float64
        Wavevectors ``2 pi k / L`` for ``k = 1 .. n // 2`` [1 / length].
    hk2 : (M, K) ndarray of float64
        ``|h_k|^2 = |FFT(h)_k / n|^2`` of every polyline, one-sided, not doubled [length^2].
    w2 : (M,) ndarray of float64
        ``mean(h^2)`` of every resampled profile after mean removal (and detrending) [length^2];
        equals ``parseval_w2(hk2, n_points)`` (paper eq. 3).
    length : float
        ``L`` used for ``q``: the common period, or the span of the window of open interfaces.
    n_points : int
        Number of samples ``n`` per interface.
    periodic : bool
        Whether the interfaces were interpolated periodically.
    detrend : str
        ``"none"``, ``"chord"`` (open interfaces' default: the straight line through the
        profile at the two ends of the window is subtracted) or ``"linear"`` (least-squares
        line; biased high for open segments, kept to reproduce old results).
    span : tuple of float or None
        Open interfaces: the window ``(y_lo, y_hi)`` that was sampled; ``None`` if periodic.
    n_reordered : int
        Polylines whose points were not strictly increasing in y and were sorted (points with
        equal y merged by averaging x).
    extent : (M, 2) ndarray of float64
        Each polyline's own y range ``(min y, max y)`` [length]; for open interfaces, what the
        common window ``span`` leaves out of each one is ``extent[:, 1] - extent[:, 0] -
        length``.
    """

    q: np.ndarray
    hk2: np.ndarray
    w2: np.ndarray
    length: float
    n_points: int
    periodic: bool
    detrend: str
    span: tuple[float, float] | None
    n_reordered: int
    extent: np.ndarray | None = None


# ----------------------------------------------------------------------------------------
# validation helpers


def _as_points(points) -> np.ndarray:
    try:
        p = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("`points` must be a real array of shape (P, 2)") from None
    if p.ndim != 2 or p.shape[1] != 2:
        raise InputError(
            f"`points` must have shape (P, 2) with columns (y, x); got shape {p.shape}"
        )
    return np.ascontiguousarray(p)


def _as_offsets(offsets, n_points_total: int) -> np.ndarray:
    o = np.asarray(offsets)
    if o.ndim != 1 or o.shape[0] < 2:
        raise InputError(
            f"`offsets` must be a 1-D array of length M + 1 >= 2; got shape {o.shape}",
        )
    integral = np.issubdtype(o.dtype, np.integer) or (
        np.issubdtype(o.dtype, np.floating) and np.all(np.isfinite(o)) and np.all(o == np.round(o))
    )
    if not integral:
        raise InputError(f"`offsets` must be integers; got dtype {o.dtype}")
    o = np.ascontiguousarray(o, dtype=np.int64)
    if o[0] != 0 or o[-1] != n_points_total:
        raise InputError(
            f"`offsets` must start at 0 and end at the number of points {n_points_total}; "
            f"got {o[0]} .. {o[-1]}",
        )
    counts = np.diff(o)
    if np.any(counts < 0):
        i = int(np.argmax(counts < 0))
        raise InputError(
            f"`offsets` must be non-decreasing; got offsets[{i + 1}] < offsets[{i}]",
        )
    if np.any(counts < 4):
        i = int(np.argmax(counts < 4))
        raise InputError(f"polyline {i} has {int(counts[i])} points; at least 4 are needed")
    return o


def _scan(p: np.ndarray, o: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-polyline y range; raise if a coordinate is not finite."""
    n_lines = o.shape[0] - 1
    ymin = np.empty(n_lines)
    ymax = np.empty(n_lines)
    first_bad = np.empty(n_lines, dtype=np.int64)
    scan = _k._y_ranges_serial if n_lines < _SERIAL_BELOW else _k._y_ranges
    scan(p, o, ymin, ymax, first_bad)
    bad = first_bad >= 0
    if np.any(bad):
        i = int(np.argmax(bad))
        j = int(first_bad[i])
        raise InputError(
            f"polyline {i} has a non-finite coordinate (point {j - int(o[i])}: "
            f"y={p[j, 0]!r}, x={p[j, 1]!r})"
        )
    return ymin, ymax


def _common_period(periods, n_lines: int) -> float | None:
    """The common period, or None when all polylines are open."""
    try:
        per = np.asarray(periods, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("`periods` must be a real array of shape (M,)") from None
    if per.ndim == 0:
        per = np.full(n_lines, float(per))
    if per.shape != (n_lines,):
        raise InputError(
            f"`periods` must have shape ({n_lines},), one per polyline; got {per.shape}",
        )
    isnan = np.isnan(per)
    if np.all(isnan):
        return None
    if np.any(isnan):
        i_open = int(np.argmax(isnan))
        i_per = int(np.argmax(~isnan))
        raise InputError(
            "interfaces must be all periodic or all open; got polyline "
            f"{i_per} periodic (period {per[i_per]!r}) and polyline {i_open} open (NaN)",
        )
    bad = ~(np.isfinite(per) & (per > 0))
    if np.any(bad):
        i = int(np.argmax(bad))
        raise InputError(
            f"`periods` must be finite and > 0 (or NaN for open); got {per[i]!r} for polyline {i}",
        )
    p0 = float(per[0])
    diff = np.abs(per - p0) > 1e-12 * p0
    if np.any(diff):
        i = int(np.argmax(diff))
        raise InputError(
            f"periodic interfaces must share one period; polyline 0 has {p0!r} and "
            f"polyline {i} has {per[i]!r}",
        )
    return p0


def _check_n_points(n_points, length: float) -> int:
    if n_points is None:
        n = int(np.floor(length + 0.5))  # round half up, as MATLAB's round (not Python's)
    else:
        try:
            integral = not isinstance(n_points, bool) and float(n_points).is_integer()
        except (TypeError, ValueError, OverflowError):
            integral = False
        if not integral:
            raise InputError(
                f"`n_points` must be an integer >= 4; got {n_points!r}", option="points"
            )
        n = int(n_points)
    if n < 4:
        what = f"round(L) = {n} for L = {length!r}" if n_points is None else f"{n_points!r}"
        raise InputError(f"`n_points` must be an integer >= 4; got {what}", option="points")
    return n


def _check_detrend(detrend, periodic: bool) -> str:
    if detrend is None:
        return "none" if periodic else "chord"
    if detrend not in DETRENDS:
        raise InputError(
            f"`detrend` must be 'none', 'chord' or 'linear'; got {detrend!r}", option="detrend"
        )
    return str(detrend)


def _open_window(ymin: np.ndarray, ymax: np.ndarray, span) -> tuple[float, float]:
    if span is None:
        i_lo = int(np.argmax(ymin))
        i_hi = int(np.argmin(ymax))
        lo, hi = float(ymin[i_lo]), float(ymax[i_hi])
        if not hi > lo:
            raise InputError(
                f"the polylines do not overlap in y (empty window): polyline {i_lo} starts at "
                f"y={lo!r} and polyline {i_hi} ends at y={hi!r}"
            )
        return lo, hi
    try:
        lo, hi = (float(v) for v in span)
    except (TypeError, ValueError):
        raise InputError(
            f"`span` must be a pair (y_lo, y_hi); got {span!r}", option="span"
        ) from None
    if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
        raise InputError(
            f"`span` must be finite with y_lo < y_hi (empty window); got {span!r}", option="span"
        )
    bad = (ymin > lo) | (ymax < hi)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise InputError(
            f"polyline {i} covers y in [{ymin[i]!r}, {ymax[i]!r}], which does not contain "
            f"the window `span` = ({lo!r}, {hi!r})",
            option="span",
        )
    return lo, hi


# ----------------------------------------------------------------------------------------
# kernels behind a thin layer


def _sample_polylines(
    p: np.ndarray, o: np.ndarray, period: float | None, yq: np.ndarray
) -> tuple[np.ndarray, int]:
    """Run the batched kernel on validated arrays; return (samples (M, n), n_reordered)."""
    n_lines = o.shape[0] - 1
    periodic = period is not None
    per = float(period) if periodic else 0.0
    yq = np.ascontiguousarray(yq, dtype=np.float64)
    max_m = int(np.max(np.diff(o)))
    out = np.empty((n_lines, yq.shape[0]))
    status = np.empty(n_lines, dtype=np.int64)
    flags = np.empty(n_lines, dtype=np.int64)
    if n_lines < _SERIAL_BELOW:
        _k._resample_serial(p, o, periodic, per, yq, max_m, out, status, flags)
    else:
        # many small chunks handed out dynamically, so a thread slowed down by other load on its
        # core does not hold up the others
        n_chunks = min(n_lines, 64 * numba.get_num_threads())
        with numba.parallel_chunksize(1):
            _k._resample_batch(p, o, periodic, per, yq, max_m, n_chunks, out, status, flags)
    if np.any(status != _k.STATUS_OK):
        i = int(np.argmax(status != _k.STATUS_OK))
        if status[i] == _k.STATUS_TOO_FEW_DISTINCT:
            what = "fewer than 2 distinct y values" + (" after wrapping" if periodic else "")
        else:
            what = "points that coincide in y after wrapping into one period"
        raise InputError(f"polyline {i} has {what}")
    return out, int(np.count_nonzero(flags))


def _grid(periodic: bool, lo: float, length: float, n: int) -> np.ndarray:
    j = np.arange(n, dtype=np.float64)
    if periodic:
        return j * length / n
    return lo + (j + 0.5) * length / n


def _validate(points, offsets, periods, n_points, span, extent=None):
    p = _as_points(points)
    o = _as_offsets(offsets, p.shape[0])
    ymin, ymax = _scan(p, o)
    if extent is not None:
        extent.append(np.column_stack([ymin, ymax]))
    period = _common_period(periods, o.shape[0] - 1)
    if period is not None:
        if span is not None:
            raise InputError(
                "`span` applies to open interfaces only; got periodic ones", option="span"
            )
        lo, length, window = 0.0, period, None
    else:
        lo, hi = _open_window(ymin, ymax, span)
        length, window = hi - lo, (lo, hi)
    n = _check_n_points(n_points, length)
    _check_size(n, o.shape[0] - 1, n_points is None)
    return p, o, period, lo, length, window, n


def _check_size(n: int, n_lines: int, default: bool) -> None:
    """``n`` samples per line within :data:`MAX_POINTS` and the memory of ``n_lines`` lines."""
    shown = str(n) if n < 10**12 else f"{float(n):.3g}"
    what = f"n = round(L) = {shown} (the default; give --points)" if default else f"--points {n}"
    if n > MAX_POINTS:
        raise InputError(f"--points must be <= {MAX_POINTS} (2^20); got {what}", option="points")
    check_memory(
        float(n) * n_lines * MEMORY_PER_POINT, f"{what} for {n_lines} interfaces", "points"
    )


# ----------------------------------------------------------------------------------------
# public API


def resample_interfaces(
    points, offsets, periods, *, n_points: int | None = None, span=None
) -> tuple[np.ndarray, np.ndarray, float]:
    """Interpolate every polyline x(y) with PCHIP onto one common, evenly spaced grid.

    Parameters
    ----------
    points : (P, 2) array_like of float64
        Concatenated points, columns ``(y, x)`` [length].
    offsets : (M + 1,) array_like of int64
        Polyline ``i`` is ``points[offsets[i]:offsets[i + 1]]`` (at least 4 points each).
    periods : (M,) array_like of float64
        Period of each polyline along y, ``NaN`` for an open one.  All periodic with one common
        period, or all open.
    n_points : int, optional
        Number of samples ``n`` (>= 4).  Default ``round(L)``, halves rounded up as MATLAB does.
    span : (float, float), optional
        Open interfaces only: the window ``(y_lo, y_hi)`` to sample, which every polyline must
        cover.  Default: the intersection of the polylines' y ranges.

    Returns
    -------
    samples : (M, n) ndarray of float64
        x of every polyline at the grid points (no mean removed) [length].
    y_grid : (n,) ndarray of float64
        Periodic: ``j L / n``, ``j = 0 .. n - 1``; open: midpoints ``y_lo + (j + 1/2) L / n``.
    length : float
        ``L``: the common period, or ``y_hi - y_lo``.

    Raises
    ------
    InputError
        Fewer than 4 points in a polyline, non-finite coordinates, mixed or unequal periods,
        an empty window; the message names the polyline.

    Notes
    -----
    Points need not be sorted: each polyline is sorted by y (periodic ones after wrapping into
    ``[0, L)``) and points with equal y are merged by averaging x.  Periodic polylines are padded
    with two points from each end shifted by ``-L`` / ``+L``, so the interpolant is periodic on the
    grid and no end-point rule applies.  Open ones use the SLATEC/MATLAB end-point rule.

    Examples
    --------
    >>> import numpy as np
    >>> y = np.arange(8.0)
    >>> pts = np.column_stack([y, np.sin(2 * np.pi * y / 8)])
    >>> s, yg, L = resample_interfaces(pts, [0, 8], [8.0])
    >>> bool(np.allclose(s[0], pts[:, 1])), L
    (True, 8.0)
    """
    p, o, period, lo, length, _, n = _validate(points, offsets, periods, n_points, span)
    yq = _grid(period is not None, lo, length, n)
    samples, _ = _sample_polylines(p, o, period, yq)
    return samples, yq, float(length)


def compute_spectrum(
    points, offsets, periods, *, n_points: int | None = None, detrend: str | None = None, span=None
) -> Spectrum:
    """Fluctuation spectrum ``|h_k|^2`` of every polyline (paper eqs. 3, 4).

    Parameters
    ----------
    points : (P, 2) array_like of float64
        Concatenated points, columns ``(y, x)`` [length].
    offsets : (M + 1,) array_like of int64
        Polyline ``i`` is ``points[offsets[i]:offsets[i + 1]]`` (at least 4 points each).
    periods : (M,) array_like of float64
        Period of each polyline, ``NaN`` for an open one; all periodic with one common period,
        or all open.
    n_points : int, optional
        Number of samples ``n`` (>= 4).  Default ``round(L)``.
    detrend : {"none", "chord", "linear"}, optional
        Removed before the FFT.  Default ``"none"`` for periodic interfaces and ``"chord"`` for
        open ones: the line through the profile's values at the two ends of the window,
        ``h(y_lo)`` and ``h(y_hi)``, is subtracted, so the periodic extension seen by the DFT
        is continuous and the expected spectrum of a capillary-wave segment is exactly the
        CWT spectrum of period ``L`` (docs/spectrum.md).  ``"linear"`` subtracts the
        least-squares line instead; it leaves the ends apart and biases open spectra high
        (``L <|h_k|^2> q^2`` by about +20% at large k for capillary waves).  On periodic
        interfaces ``"chord"`` equals ``"none"`` (the ends coincide).
    span : (float, float), optional
        Open interfaces only: window ``(y_lo, y_hi)``; default the intersection of y ranges.

    Returns
    -------
    Spectrum
        ``q`` (K,), ``hk2`` (M, K), ``w2`` (M,) with ``K = n // 2``, and the method used.

    Raises
    ------
    InputError
        See :func:`resample_interfaces`; also a bad ``detrend``.

    Examples
    --------
    >>> import numpy as np
    >>> L, n = 16.0, 16
    >>> y = np.arange(n) * L / n
    >>> pts = np.column_stack([y, 0.5 * np.cos(2 * np.pi * 2 * y / L)])
    >>> sp = compute_spectrum(pts, [0, n], [L])
    >>> round(float(sp.hk2[0, 1]), 12), round(float(sp.w2[0]), 12)  # |h_2|^2 = (0.5/2)^2
    (0.0625, 0.125)
    """
    ext: list = []
    p, o, period, lo, length, window, n = _validate(
        points, offsets, periods, n_points, span, extent=ext
    )
    periodic = period is not None
    detrend = _check_detrend(detrend, periodic)
    if detrend == "chord" and not periodic:
        # The chord-subtracted profile vanishes at both ends: it is one period of a continuous
        # periodic function, sampled as periodic ones are, at y_lo + j L / n (the sample at
        # y_hi would repeat the one at y_lo).  Points traced on a grid of the same spacing
        # are then sampled at their nodes, without interpolation.
        yq = _grid(True, lo, length, n) + lo
        h_all, n_reordered = _sample_polylines(p, o, period, np.append(yq, window[1]))
        h_lo, h_hi = h_all[:, 0].copy(), h_all[:, n].copy()
        h = np.ascontiguousarray(h_all[:, :n])
        _subtract_chord(h, yq, h_lo, h_hi, lo, length)
    else:
        yq = _grid(periodic, lo, length, n)
        h, n_reordered = _sample_polylines(p, o, period, yq)
        _remove_trend(h, yq, detrend)
    f = np.fft.rfft(h, axis=1)[:, 1 : n // 2 + 1]
    hk2 = f.real**2
    hk2 += f.imag**2
    hk2 /= float(n) * n  # |FFT(h)_k / n|^2
    w2 = np.einsum("ij,ij->i", h, h) / n
    q = 2.0 * np.pi * np.arange(1, n // 2 + 1) / length
    extent = ext[0]
    for a in (q, hk2, w2, extent):
        a.setflags(write=False)
    return Spectrum(
        q=q,
        hk2=hk2,
        w2=w2,
        length=float(length),
        n_points=n,
        periodic=periodic,
        detrend=detrend,
        span=window,
        n_reordered=n_reordered,
        extent=extent,
    )


def _subtract_chord(
    h: np.ndarray, yq: np.ndarray, h_lo: np.ndarray, h_hi: np.ndarray, lo: float, length: float
) -> None:
    """In place: subtract from every row the chord through ``(lo, h_lo)`` and ``(lo + L, h_hi)``,
    then the row mean.

    The residual vanishes at both ends of the window, so its periodic extension of period ``L``
    is continuous: no jump leaks power into the modes (the bridge convention).
    """
    t = (yq - lo) / length
    h -= h_lo[:, None]
    h -= (h_hi - h_lo)[:, None] * t[None, :]
    h -= h.mean(axis=1, keepdims=True)


def _remove_trend(h: np.ndarray, yq: np.ndarray, detrend: str) -> None:
    """In place: subtract the row means and, for ``"linear"``, the least-squares line in ``yq``.

    ``"chord"`` on periodic rows is the mean alone (their ends coincide).
    """
    h -= h.mean(axis=1, keepdims=True)
    if detrend == "linear":
        t = yq - yq.mean()
        slope = (h @ t) / (t @ t)
        h -= slope[:, None] * t[None, :]
        h -= h.mean(axis=1, keepdims=True)


def polyline_extent(points, offsets) -> np.ndarray:
    """Each polyline's y range, ``(M, 2)`` rows ``(min y, max y)`` [length].

    Raises
    ------
    InputError
        As :func:`compute_spectrum` for bad points, offsets or non-finite coordinates.
    """
    p = _as_points(points)
    o = _as_offsets(offsets, p.shape[0])
    ymin, ymax = _scan(p, o)
    return np.column_stack([ymin, ymax])


def average_spectrum(hk2) -> tuple[np.ndarray, np.ndarray]:
    """Mean of ``|h_k|^2`` over polylines (rows) and its standard error.

    Parameters
    ----------
    hk2 : (M, K) array_like of float64
        Per-polyline spectra, e.g. ``Spectrum.hk2`` stacked over frames.

    Returns
    -------
    mean : (K,) ndarray of float64
    err : (K,) ndarray of float64
        ``std(ddof=1) / sqrt(M)``, the standard error for independent rows; NaN when ``M == 1``.
    """
    try:
        a = np.asarray(hk2, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("`hk2` must be a real array of shape (M, K)") from None
    if a.ndim != 2 or a.shape[0] < 1 or a.shape[1] < 1:
        raise InputError(f"`hk2` must have shape (M, K) with M, K >= 1; got {a.shape}")
    m = a.shape[0]
    mean = a.mean(axis=0)
    if m == 1:
        return mean, np.full(a.shape[1], np.nan)
    return mean, a.std(axis=0, ddof=1) / np.sqrt(m)


def parseval_w2(hk2_one_sided, n_points: int) -> np.ndarray:
    """Width ``w^2`` from one-sided ``|h_k|^2`` by Parseval (paper eq. 3).

    ``w^2 = 2 sum_{1 <= k < n/2} |h_k|^2 + |h_{n/2}|^2`` (the Nyquist term once, for even n;
    ``h_0 = 0`` after mean removal).

    Parameters
    ----------
    hk2_one_sided : (..., K) array_like of float64
        ``|h_k|^2`` for ``k = 1 .. n // 2`` (``K = n // 2``).
    n_points : int
        Number of samples ``n`` the spectrum came from.

    Returns
    -------
    (...,) ndarray of float64
    """
    a = np.asarray(hk2_one_sided, dtype=np.float64)
    n = int(n_points)
    if a.ndim < 1 or a.shape[-1] != n // 2:
        raise InputError(
            f"`hk2_one_sided` must have last dimension n // 2 = {n // 2}; got shape {a.shape}",
        )
    w = 2.0 * a.sum(axis=-1)
    if n % 2 == 0:
        w -= a[..., -1]
    return w


def pchip_interpolate(y, x, yq) -> np.ndarray:
    """PCHIP of one curve: Octave / MATLAB ``interp1(y, x, yq, 'pchip')``.

    Parameters
    ----------
    y : (m,) array_like of float64
        Abscissae, distinct (sorted here if they are not), ``m >= 2``.
    x : (m,) array_like of float64
        Values at ``y``.
    yq : array_like of float64
        Query points.

    Returns
    -------
    ndarray of float64, shape of ``yq``
        Interpolated values; NaN outside ``[min(y), max(y)]`` (interp1's default).

    Notes
    -----
    Slopes are SLATEC ``DPCHIM``'s (Octave's ``pchip``; the same rule as MATLAB's): weighted
    harmonic means of neighbouring secants where the data are strictly monotone, zero at
    extrema and flat segments, and at the two ends the non-centred three-point formula set to
    zero if its sign differs from the first secant's and clipped to 3 times that secant if the
    data change direction.  With two points the interpolant is linear.
    """
    try:
        yy = np.asarray(y, dtype=np.float64)
        xx = np.asarray(x, dtype=np.float64)
        qq = np.asarray(yq, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("`y`, `x` and `yq` must be real arrays") from None
    if yy.ndim != 1 or xx.shape != yy.shape or yy.shape[0] < 2:
        raise InputError(
            f"`y` and `x` must be 1-D of equal length >= 2; got shapes {yy.shape} and {xx.shape}"
        )
    if not (np.all(np.isfinite(yy)) and np.all(np.isfinite(xx))):
        raise InputError("`y` and `x` must be finite")
    if np.any(np.diff(yy) <= 0):
        order = np.argsort(yy, kind="stable")
        yy, xx = yy[order], xx[order]
        if np.any(np.diff(yy) == 0):
            i = int(np.argmax(np.diff(yy) == 0))
            raise InputError(f"`y` must be distinct; got y = {yy[i]!r} twice")
    flat = np.ascontiguousarray(qq.ravel())
    out = np.empty(flat.shape[0])
    _k._pchip_single(np.ascontiguousarray(yy), np.ascontiguousarray(xx), flat, out)
    outside = ~((flat >= yy[0]) & (flat <= yy[-1]))
    out[outside] = np.nan
    return out.reshape(qq.shape)


@dataclass(frozen=True)
class WindowCoverage:
    """How much of each open interface the common window keeps (see :func:`window_coverage`).

    Attributes
    ----------
    kept : (F,) ndarray of float64
        Per frame, the smallest fraction ``L / (max y - min y)`` over its polylines: 1 when the
        window is the frame's whole span [dimensionless].
    frame_span : (F,) ndarray of float64
        Per frame, the longest own span of its polylines [length].
    suggested_t_min : float or None
        A first time from which the frames share a window at least 25% longer and keep more
        data in all (frames times window length), or None.
    suggested_length : float or None
        The window length those frames share [length].
    warning : str or None
        One line saying what was dropped and why, when a frame loses more than 10% of its span.
    """

    kept: np.ndarray
    frame_span: np.ndarray
    suggested_t_min: float | None
    suggested_length: float | None
    warning: str | None


def window_coverage(
    extent, frame, length: float, *, frame_labels=None, times=None, units: str = ""
) -> WindowCoverage:
    """Report what the common window of open interfaces cuts from each frame.

    Open interfaces are all sampled over one window, the intersection of their y ranges, so
    that every row has the same ``q = 2 pi k / L``.  A contact line that grows through a movie
    is then cut, in every frame, to the first frame's span.  This says so, with numbers.

    Parameters
    ----------
    extent : (M, 2) array_like of float64
        ``Spectrum.extent``: each polyline's own ``(min y, max y)`` [length].
    frame : (M,) array_like of int
        Frame index of each polyline (``0 .. F - 1``).
    length : float
        The common window's length ``L`` [length].
    frame_labels : (F,) array_like of int, optional
        Frame labels for the message (default the indices).
    times : (F,) array_like of float64, optional
        Frame times; with them a ``--t-min`` that keeps more data is suggested.
    units : str
        Length units, for the message.

    Returns
    -------
    WindowCoverage
    """
    ext = np.asarray(extent, dtype=np.float64).reshape(-1, 2)
    fr = np.asarray(frame, dtype=np.int64)
    n_frames = int(fr.max()) + 1 if fr.size else 0
    if frame_labels is not None:
        n_frames = max(n_frames, len(frame_labels))
    own = ext[:, 1] - ext[:, 0]
    kept = np.ones(n_frames)
    span = np.zeros(n_frames)
    np.minimum.at(kept, fr, np.minimum(1.0, length / np.maximum(own, 1e-300)))
    np.maximum.at(span, fr, own)
    present = np.zeros(n_frames, dtype=bool)
    present[fr] = True
    kept[~present] = np.nan
    span[~present] = np.nan
    labels = np.arange(n_frames) if frame_labels is None else np.asarray(frame_labels)
    cut = present & (kept < 0.9)
    sug_t = sug_len = None
    if times is not None and cut.any():
        t = np.asarray(times, dtype=np.float64)[fr]  # per polyline
        best = length * fr.size
        for t0 in np.unique(t):
            sel = t >= t0
            lo, hi = float(ext[sel, 0].max()), float(ext[sel, 1].min())
            if hi - lo >= 1.25 * length and (hi - lo) * np.count_nonzero(sel) > best:
                best = (hi - lo) * np.count_nonzero(sel)
                sug_t, sug_len = float(t0), hi - lo
    warning = None
    if cut.any():
        worst = int(np.nanargmin(kept))
        u = f" {units}" if units else ""
        warning = (
            f"open interfaces are all cut to one common window of L = {length:.4g}{u} (the "
            f"intersection of their y ranges, so that every frame has the same q = 2 pi k / L): "
            f"{int(cut.sum())} of {int(present.sum())} frames lose more than 10% of their own "
            f"span, frame {labels[worst]} keeps {100 * kept[worst]:.0f}% of its "
            f"{span[worst]:.4g}{u}"
        )
        if sug_t is not None:
            warning += (
                f"; frames from t = {sug_t:g} on share a window of {sug_len:.4g}{u} "
                f"(--t-min {sug_t:g})"
            )
    return WindowCoverage(
        kept=kept,
        frame_span=span,
        suggested_t_min=sug_t,
        suggested_length=sug_len,
        warning=warning,
    )


@dataclass(frozen=True)
class OpenWindow:
    """The window chosen for open interfaces by :func:`choose_open_window`.

    Attributes
    ----------
    span : (float, float) or None
        ``(y_lo, y_hi)`` to sample; None when no frame has a polyline.
    keep : (F,) ndarray of bool
        Frames whose polylines all cover ``span`` (the frames used).
    common_length : float
        Length of the intersection of every frame's y range (0 when they do not overlap).
    """

    span: tuple[float, float] | None
    keep: np.ndarray
    common_length: float


def choose_open_window(
    extent, frame, n_frames: int, *, min_kept: float = 0.75, min_gain: float = 1.25
) -> OpenWindow:
    """Window for the spectrum of open interfaces: the common one, unless a few frames cut it.

    The window every frame covers is the intersection of all polylines' y ranges.  One frame
    whose traced line is broken (a dim cell, debris) then cuts every other frame to its
    piece.  Among the windows ``[a, b]`` that some frames cover, the one that keeps the most
    data (frames kept times ``b - a``) is taken instead when it keeps at least ``min_kept`` of
    the frames with polylines and is at least ``min_gain`` times longer than the common window
    (or the common window is empty); the frames that do not cover it are left out, and the
    caller says so.  For a contact line that grows through a movie the rule leaves out at most
    a quarter of the frames (the shortest); the longer ones are still cut, and
    :func:`window_coverage` says by how much and suggests a ``--t-min``.

    Parameters
    ----------
    extent : (M, 2) array_like of float64
        Each polyline's ``(min y, max y)`` [length].
    frame : (M,) array_like of int
        Frame index of each polyline, ``0 .. n_frames - 1``.
    n_frames : int
    min_kept, min_gain : float
        The rule above.

    Returns
    -------
    OpenWindow
    """
    ext = np.asarray(extent, dtype=np.float64).reshape(-1, 2)
    fr = np.asarray(frame, dtype=np.int64)
    lo_f = np.full(n_frames, -np.inf)
    hi_f = np.full(n_frames, np.inf)
    np.maximum.at(lo_f, fr, ext[:, 0])
    np.minimum.at(hi_f, fr, ext[:, 1])
    present = np.zeros(n_frames, dtype=bool)
    present[fr] = True
    n_present = int(present.sum())
    if n_present == 0:
        return OpenWindow(span=None, keep=present, common_length=0.0)
    lo_p, hi_p = lo_f[present], hi_f[present]
    common = (float(lo_p.max()), float(hi_p.min()))
    common_len = max(0.0, common[1] - common[0])
    best_score, best = common_len * n_present, None
    candidates = np.unique(lo_p)
    if candidates.size > 256:  # quantiles are enough to find the window
        candidates = np.unique(np.quantile(lo_p, np.linspace(0.0, 1.0, 256)))
    need = int(np.ceil(min_kept * n_present))
    for a in candidates:
        his = np.sort(hi_p[lo_p <= a])[::-1]  # the j-th largest end: j frames cover [a, it]
        score = np.arange(1, his.size + 1) * (his - a)
        score[np.arange(1, his.size + 1) < need] = -np.inf
        j = int(np.argmax(score))
        if score[j] > best_score and his[j] - a >= min_gain * common_len:
            best_score, best = float(score[j]), (float(a), float(his[j]))
    if best is None:
        return OpenWindow(span=common if common_len > 0 else None, keep=present,
                          common_length=common_len)
    keep = present & (lo_f <= best[0]) & (hi_f >= best[1])
    return OpenWindow(span=best, keep=keep, common_length=common_len)

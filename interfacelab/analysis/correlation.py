"""Correlation-aware errors and equilibration diagnostics for time series of mode amplitudes.

The frames of a spectrum file are a time series (a simulation saved every ``dt``, a movie).
Low-q modes relax slowly (overdamped dynamics: rate ``~ q^2``), so successive values of
``|h_k|^2`` are correlated and the naive standard error ``std / sqrt(M)`` of their mean is too
small.  This module estimates the integrated autocorrelation time of every mode and from it a
standard error that accounts for the correlation, a blocking cross-check, and tests of whether
the observation window is long enough and stationary.

Conventions
-----------
``series`` is an ``(M, K)`` array: ``M`` equally spaced frames (rows, oldest first) of ``K``
modes (columns), typically the per-frame average of ``|h_k|^2`` over a frame's interfaces
(:func:`frame_means`).  Every function works on all columns at once.

The integrated autocorrelation time is reported in *time* units,

    ``tau_int = dt (1/2 + sum_{j >= 1} rho(j))``,

so that ``Var(mean of M frames) ~= Var(x) 2 tau_int / (M dt)`` and uncorrelated frames give
``tau_int = dt / 2``.  For a process with ``rho(t) = exp(-|t| / tau_exp)`` and ``dt << tau_exp``,
``tau_int ~= tau_exp``.

References
----------
A. D. Sokal, "Monte Carlo methods in statistical mechanics: foundations and new algorithms"
(Cargese lectures, 1996), sec. 3 (automatic windowing, error of ``tau_int``).
H. Flyvbjerg and H. G. Petersen, J. Chem. Phys. 91, 461 (1989) (blocking).
M. Jonsson, Phys. Rev. E 98, 043304 (2018) (automatic choice of the blocking level).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from interfacelab.errors import InputError
from interfacelab.validation import require_positive

__all__ = [
    "CorrelatedMean",
    "Equilibration",
    "IntegratedTime",
    "blocking_error",
    "check_equilibration",
    "correlated_mean",
    "frame_means",
    "integrated_time",
]

_MIN_FRAMES = 4  # integrated_time / correlated_mean
_MIN_HALVES = 2 * _MIN_FRAMES  # drift test: two halves of at least 4 frames
_MIN_BLOCKS = 16  # blocking levels used
_SPACING_RTOL = 0.01  # frames count as equally spaced within 1 % of the median spacing
_BLOCK_LEVEL = 0.99  # confidence level of the blocking decorrelation test


# ----------------------------------------------------------------------------------------
# results


@dataclass(frozen=True)
class IntegratedTime:
    """Result of :func:`integrated_time` (arrays are read-only).

    Attributes
    ----------
    tau_int : (K,) ndarray of float64
        Integrated autocorrelation time ``dt (1/2 + sum_{j=1..W} rho(j))`` [time], at least
        ``dt / 2`` (the value for uncorrelated frames).
    window : (K,) ndarray of int64
        Summation window ``W`` [lags] (0 for a constant series).
    tau_err : (K,) ndarray of float64
        Approximate standard error of ``tau_int``, ``tau_int sqrt(2 (2 W + 1) / M)`` (Sokal)
        [time].
    reliable : (K,) ndarray of bool
        ``M >= 50 tau_int / dt`` (Sokal's rule of thumb for a trustworthy estimate) and a
        window satisfying the windowing condition was found.
    """

    tau_int: np.ndarray
    window: np.ndarray
    tau_err: np.ndarray
    reliable: np.ndarray


@dataclass(frozen=True)
class CorrelatedMean:
    """Result of :func:`correlated_mean` (arrays are read-only).

    Attributes
    ----------
    mean : (K,) ndarray of float64
        Mean of each column over the frames.
    err : (K,) ndarray of float64
        Correlation-aware standard error ``sqrt(var 2 tau_int / (M dt))``, ``var`` the sample
        variance (``ddof=1``) of the column.
    err_naive : (K,) ndarray of float64
        ``std(ddof=1) / sqrt(M)``, correct only for uncorrelated frames.
    tau_int : (K,) ndarray of float64
        Integrated autocorrelation time [time], see :class:`IntegratedTime`.
    n_eff : (K,) ndarray of float64
        Effective number of independent frames ``M dt / (2 tau_int)`` (``M`` when uncorrelated).
    n_frames : int
        ``M``.
    dt : float
        Frame spacing [time].
    """

    mean: np.ndarray
    err: np.ndarray
    err_naive: np.ndarray
    tau_int: np.ndarray
    n_eff: np.ndarray
    n_frames: int
    dt: float


@dataclass(frozen=True)
class Equilibration:
    """Result of :func:`check_equilibration` (arrays are read-only).

    Attributes
    ----------
    verdicts : tuple of str, length K
        Per mode: ``"ok"``; ``"short"`` when the window ``T = M dt < short_factor tau_int``
        (fewer than ``short_factor / 2`` independent samples; takes precedence over a drift,
        because the drift test is not trustworthy then); ``"drift"`` when the two halves of
        the window disagree, ``z_drift > z_crit``; ``"-"`` for a mode not checked.
    z_drift : (K,) ndarray of float64
        ``|m1 - m2| / sqrt(e1^2 + e2^2)``: means and correlation-aware errors of the first and
        second halves of the window (computed for every mode, checked or not; see
        :func:`check_equilibration` for the errors).
    z_crit : float
        Family-wise threshold ``norm.isf(alpha / (2 K))``, Bonferroni over the ``K`` checked
        modes.
    t_obs : float
        ``T = M dt`` [time].
    equilibrated : bool
        Every checked mode is ``"ok"``.
    stationary_from : float or None
        Earliest tested start time from which no checked mode drifts (see
        :func:`check_equilibration`); None if no tested start passes.
    modes_checked : (K,) ndarray of bool
        Which modes entered the verdicts.
    """

    verdicts: tuple[str, ...]
    z_drift: np.ndarray
    z_crit: float
    t_obs: float
    equilibrated: bool
    stationary_from: float | None
    modes_checked: np.ndarray


# ----------------------------------------------------------------------------------------
# validation helpers


def _as_series(series, min_frames: int = _MIN_FRAMES) -> np.ndarray:
    try:
        x = np.asarray(series, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("`series` must be a real array of shape (M, K)") from None
    if x.ndim != 2 or x.shape[1] < 1:
        raise InputError(f"`series` must have shape (M, K) with K >= 1; got shape {x.shape}")
    if x.shape[0] < min_frames:
        raise InputError(
            f"`series` needs at least {min_frames} frames (rows); got M = {x.shape[0]}"
        )
    if not np.all(np.isfinite(x)):
        i, k = np.argwhere(~np.isfinite(x))[0]
        raise InputError(f"`series` must be finite; got {float(x[i, k])!r} at frame {i}, mode {k}")
    return x


def _freeze(*arrays: np.ndarray) -> None:
    for a in arrays:
        a.setflags(write=False)


# ----------------------------------------------------------------------------------------
# public API


def frame_means(values, frame) -> tuple[np.ndarray, np.ndarray]:
    """Average per-polyline rows over the interfaces of each frame.

    Parameters
    ----------
    values : (R, K) array_like of float64
        One row per polyline, e.g. ``|h_k|^2`` of every interface of every frame.
    frame : (R,) array_like of int
        Frame index of each row (any order, gaps allowed).

    Returns
    -------
    frames : (F,) ndarray of int64
        The distinct frame indices, sorted.
    means : (F, K) ndarray of float64
        ``means[i]`` is the mean of the rows with ``frame == frames[i]``.

    Raises
    ------
    InputError
        Bad shapes, non-integer frame indices, non-finite values.

    Examples
    --------
    >>> frames, means = frame_means([[1.0], [3.0], [5.0]], [7, 7, 2])
    >>> frames.tolist(), means.ravel().tolist()
    ([2, 7], [5.0, 2.0])
    """
    try:
        v = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("`values` must be a real array of shape (R, K)") from None
    if v.ndim != 2 or v.shape[0] < 1 or v.shape[1] < 1:
        raise InputError(f"`values` must have shape (R, K) with R, K >= 1; got shape {v.shape}")
    f = np.asarray(frame)
    if f.shape != (v.shape[0],):
        raise InputError(
            f"`frame` must have shape ({v.shape[0]},), one per row of `values`; got {f.shape}"
        )
    integral = np.issubdtype(f.dtype, np.integer) or (
        np.issubdtype(f.dtype, np.floating) and np.all(np.isfinite(f)) and np.all(f == np.round(f))
    )
    if not integral:
        raise InputError(f"`frame` must hold integer frame indices; got dtype {f.dtype}")
    if not np.all(np.isfinite(v)):
        i = int(np.argmax(~np.all(np.isfinite(v), axis=1)))
        raise InputError(f"`values` must be finite; row {i} (frame {int(f[i])}) is not")
    f = f.astype(np.int64)
    frames, inverse, counts = np.unique(f, return_inverse=True, return_counts=True)
    order = np.argsort(inverse, kind="stable")
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    means = np.add.reduceat(v[order], starts, axis=0) / counts[:, None]
    return frames, means


def _constant_columns(x: np.ndarray) -> np.ndarray:
    """(K,) mask of the columns that are constant up to rounding."""
    return np.ptp(x, axis=0) <= 8 * np.finfo(np.float64).eps * np.max(np.abs(x), axis=0)


def _autocorrelation(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Normalised autocorrelation of every column (biased estimator, mean removed, via FFT).

    Returns ``rho`` of shape (K, M) (one row per column of ``x``, lags ``0 .. M - 1``), with
    the rows of constant columns set to 0, and the (K,) mask of the constant columns.
    """
    m = x.shape[0]
    d = np.ascontiguousarray(x.T)  # (K, M): the FFT runs along contiguous memory
    constant = _constant_columns(x)
    d -= d.mean(axis=1, keepdims=True)
    d[constant] = 0.0
    n_fft = 1 << int(2 * m - 1).bit_length()  # zero padding: no wrap-around
    f = np.fft.rfft(d, n=n_fft, axis=1)
    acov = np.fft.irfft(f.real**2 + f.imag**2, n=n_fft, axis=1)[:, :m]
    c0 = acov[:, 0].copy()
    c0[constant] = 1.0
    rho = acov / c0[:, None]
    rho[constant] = 0.0
    return rho, constant


def _integrated(x: np.ndarray, dt: float, c: float) -> IntegratedTime:
    """Sokal's windowed estimator on a validated (M, K) array."""
    m, k = x.shape
    rho, constant = _autocorrelation(x)
    # tau(W) / dt = 1/2 + sum_{j=1..W} rho(j) for W = 1 .. W_max; lags beyond M / 2 are noise
    w_max = max(1, m // 2)
    lags = np.arange(1, w_max + 1)
    tau_w = 0.5 + np.cumsum(rho[:, 1 : w_max + 1], axis=1)  # (K, W_max)
    ok = lags >= c * tau_w
    found = ok.any(axis=1)
    first = np.argmax(ok, axis=1)
    # no window within M / 2: the series is too short to resolve its correlation; take the
    # largest partial sum (a conservative value) and mark the estimate unreliable
    best = np.argmax(tau_w, axis=1)
    idx = np.where(found, first, best)
    tau = tau_w[np.arange(k), idx]
    window = lags[idx].astype(np.int64)
    tau = np.maximum(tau, 0.5)
    window[constant] = 0
    tau[constant] = 0.5
    tau_int = dt * tau
    tau_err = tau_int * np.sqrt(2.0 * (2.0 * window + 1.0) / m)
    tau_err[constant] = 0.0
    reliable = (m >= 50.0 * tau) & (found | constant)
    _freeze(tau_int, window, tau_err, reliable)
    return IntegratedTime(tau_int=tau_int, window=window, tau_err=tau_err, reliable=reliable)


def integrated_time(series, dt: float, *, c: float = 5.0) -> IntegratedTime:
    """Integrated autocorrelation time of every column, by Sokal's automatic windowing.

    Parameters
    ----------
    series : (M, K) array_like of float64
        ``M >= 4`` equally spaced frames (rows) of ``K`` modes (columns).
    dt : float
        Frame spacing (> 0) [time].
    c : float, optional
        Windowing constant (> 0), default 5: the window ``W`` is the smallest lag with
        ``W >= c tau(W) / dt``.

    Returns
    -------
    IntegratedTime
        ``tau_int``, ``window``, ``tau_err``, ``reliable``, each (K,).

    Raises
    ------
    InputError
        ``series`` not 2-D, fewer than 4 frames, or not finite; ``dt`` or ``c`` not > 0.

    Notes
    -----
    The normalised autocorrelation ``rho(j) = C(j) / C(0)`` uses the biased estimator
    ``C(j) = (1/M) sum_t (x_t - xbar)(x_{t+j} - xbar)``, computed by FFT with zero padding to
    at least ``2M - 1`` points.  With ``tau(W) = dt (1/2 + sum_{j=1..W} rho(j))`` the window is
    the smallest ``W`` in ``1 .. M // 2`` with ``W >= c tau(W) / dt``, which balances the
    truncation bias (``~ exp(-W / tau)``) against the statistical error
    (``~ tau sqrt(2 (2W + 1) / M)``).  If no lag up to ``M // 2`` satisfies the condition (the
    series is not much longer than its correlation time) the largest ``tau(W)`` in that range
    is returned and ``reliable`` is False.  The result is floored at ``dt / 2``, the value for
    uncorrelated frames (the estimator can dip below it for anticorrelated noise).  A constant
    column gives ``tau_int = dt / 2``, ``window = 0`` and ``tau_err = 0``.

    The estimate is biased low by roughly ``(2W + 1) / M`` relative (mean removal); keep
    ``M >= 50 tau_int / dt`` (better 1000) for a trustworthy value.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.random.default_rng(0).normal(size=(4000, 2))
    >>> it = integrated_time(x, 0.1)
    >>> bool(np.all(np.abs(it.tau_int / 0.1 - 0.5) < 0.1)), it.reliable.tolist()
    (True, [True, True])
    """
    x = _as_series(series)
    dt = require_positive("dt", dt)
    c = require_positive("c", c)
    return _integrated(x, dt, c)


def _correlated(x: np.ndarray, dt: float, c: float) -> CorrelatedMean:
    m = x.shape[0]
    it = _integrated(x, dt, c)
    mean = x.mean(axis=0)
    var = x.var(axis=0, ddof=1)
    var[_constant_columns(x)] = 0.0
    err = np.sqrt(var * 2.0 * it.tau_int / (m * dt))
    err_naive = np.sqrt(var / m)
    n_eff = m * dt / (2.0 * it.tau_int)
    _freeze(mean, err, err_naive, n_eff)
    return CorrelatedMean(
        mean=mean,
        err=err,
        err_naive=err_naive,
        tau_int=it.tau_int,
        n_eff=n_eff,
        n_frames=int(m),
        dt=float(dt),
    )


def correlated_mean(series, dt: float, *, c: float = 5.0) -> CorrelatedMean:
    """Mean of every column with a standard error that accounts for frame-to-frame correlation.

    Parameters
    ----------
    series : (M, K) array_like of float64
        ``M >= 4`` equally spaced frames (rows) of ``K`` modes (columns).
    dt : float
        Frame spacing (> 0) [time].
    c : float, optional
        Windowing constant of :func:`integrated_time`, default 5.

    Returns
    -------
    CorrelatedMean
        ``err = sqrt(var 2 tau_int / (M dt))`` with ``var`` the sample variance (``ddof=1``)
        and ``tau_int`` from :func:`integrated_time`; ``err_naive = std(ddof=1) / sqrt(M)``;
        ``n_eff = M dt / (2 tau_int)``.

    Raises
    ------
    InputError
        As :func:`integrated_time`.

    Notes
    -----
    ``err`` is a large-``M`` result: ``tau_int`` is estimated from the same data, biased low by
    about ``(2W + 1) / M`` and scattered by ``tau_err``.  On ``|h|^2`` of Ornstein-Uhlenbeck
    modes the 95 % interval ``mean +- 1.96 err`` covered the true mean 92-95 % of the time for
    ``M / (tau_int / dt)`` from 250 to 5000, and about 90 % at 100 (the naive interval: 22 % at
    ``tau_int = 20 dt``); see ``tests/physics/test_correlation_coverage.py``.  Compare with
    :func:`blocking_error`.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.random.default_rng(1).normal(size=(4000, 1))
    >>> cm = correlated_mean(x, 1.0)
    >>> bool(abs(cm.err[0] / cm.err_naive[0] - 1) < 0.1), cm.n_frames
    (True, 4000)
    """
    x = _as_series(series)
    dt = require_positive("dt", dt)
    c = require_positive("c", c)
    return _correlated(x, dt, c)


def blocking_error(series) -> np.ndarray:
    """Flyvbjerg-Petersen blocking estimate of the standard error of the mean of every column.

    Parameters
    ----------
    series : (M, K) array_like of float64
        ``M >= 4`` equally spaced frames (rows) of ``K`` modes (columns).

    Returns
    -------
    (K,) ndarray of float64
        Standard error of the mean of each column (units of ``series``).

    Raises
    ------
    InputError
        ``series`` not 2-D, fewer than 4 frames, or not finite.

    Notes
    -----
    Neighbouring frames are averaged in pairs repeatedly (an odd last frame is dropped), giving
    levels ``l = 0, 1, ...`` with ``n_l`` blocks of ``2^l`` frames; only levels with at least
    16 blocks are used (and always level 0).  At each level ``e_l = sqrt(s_l^2 / n_l)`` with
    ``s_l^2`` the sample variance (``ddof=1``) of the block means; ``e_l`` grows with ``l``
    until the blocks are longer than the correlation time and then levels off.  The plateau is
    found with Jonsson's test: the first level ``j`` at which the block means look
    uncorrelated from there on, ``sum_{l >= j} n_l r_l^2 < chi2_{0.99}(j + 1)`` with ``r_l``
    the lag-1 autocorrelation of the block means.  The ``j + 1`` degrees of freedom are those
    of Jonsson's reference code; the asymptotic ``(number of levels summed)`` of the paper lets
    one clearly correlated level hide among many uncorrelated ones and stop too early.  If no
    level passes (too few frames for the correlation time) the last level is used.

    Blocking stops where the remaining correlation of the block means is too small to detect,
    so it is biased low by a few percent: on ``|h|^2`` of an Ornstein-Uhlenbeck mode with
    ``M = 20000`` frames, by about 3 % for ``tau_int / dt <= 5``, 7 % near 20 and 18 % at 50.
    A cross-check of :attr:`CorrelatedMean.err`.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.random.default_rng(2).normal(size=(4096, 1))
    >>> bool(abs(blocking_error(x)[0] * np.sqrt(4096) - 1) < 0.1)
    True
    """
    from scipy.stats import chi2

    x = _as_series(series)
    errs, stat = [], []
    level = x
    while True:
        n = level.shape[0]
        mu = level.mean(axis=0)
        d = level - mu
        s2 = np.einsum("ij,ij->j", d, d) / n  # biased variance
        gamma = np.einsum("ij,ij->j", d[:-1], d[1:]) / n
        with np.errstate(invalid="ignore", divide="ignore"):
            r = np.where(s2 > 0, gamma / np.where(s2 > 0, s2, 1.0), 0.0)
        errs.append(np.sqrt(s2 * n / (n - 1) / n))
        stat.append(n * r**2)
        if n // 2 < _MIN_BLOCKS:
            break
        h = 2 * (n // 2)
        level = 0.5 * (level[0:h:2] + level[1:h:2])
    errs_a = np.array(errs)  # (L, K)
    tail = np.cumsum(np.array(stat)[::-1], axis=0)[::-1]  # sum over l >= j
    n_levels = errs_a.shape[0]
    dof = np.arange(1, n_levels + 1)  # as Jonsson's reference code, see Notes
    passed = tail < chi2.ppf(_BLOCK_LEVEL, dof)[:, None]
    j = np.where(passed.any(axis=0), np.argmax(passed, axis=0), n_levels - 1)
    return errs_a[j, np.arange(x.shape[1])]


def _drift_z(x: np.ndarray, dt: float, c: float, tau: np.ndarray | None = None) -> np.ndarray:
    """``|m1 - m2| / sqrt(e1^2 + e2^2)`` of the two halves of every column (M >= 8).

    ``e_i = sqrt(var 2 tau_int / (M_i dt))`` with ``var`` the sample variance of the second
    half and ``tau_int`` that of the whole window (see :func:`check_equilibration`).
    """
    h = x.shape[0] // 2
    first, second = x[:h], x[h:]
    if tau is None:
        tau = _integrated(x, dt, c).tau_int
    var = second.var(axis=0, ddof=1)
    var[_constant_columns(second)] = 0.0
    scale = var * 2.0 * tau / dt
    diff = np.abs(first.mean(axis=0) - second.mean(axis=0))
    s = np.sqrt(scale / first.shape[0] + scale / second.shape[0])
    z = np.zeros_like(diff)
    pos = s > 0
    z[pos] = diff[pos] / s[pos]
    z[~pos & (diff > 0)] = np.inf
    z[_constant_columns(x)] = 0.0
    return z


def _check_times(times, m: int) -> float:
    try:
        t = np.asarray(times, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("`times` must be a real array of shape (M,)") from None
    if t.shape != (m,):
        raise InputError(
            f"`times` must have shape ({m},), one per frame of `series`; got {t.shape}"
        )
    if not np.all(np.isfinite(t)):
        raise InputError("`times` must be finite")
    steps = np.diff(t)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        raise InputError(
            f"`times` must be strictly increasing; got times[{i + 1}] = {t[i + 1]!r} after "
            f"times[{i}] = {t[i]!r}"
        )
    dt = float(np.median(steps))
    dev = np.abs(steps - dt)
    if np.any(dev > _SPACING_RTOL * dt):
        i = int(np.argmax(dev))
        raise InputError(
            f"`times`: frames are not equally spaced (median spacing {dt:g}, but "
            f"times[{i + 1}] - times[{i}] = {steps[i]:g}; tolerance 1 %)"
        )
    return dt


def check_equilibration(
    series,
    times,
    *,
    modes=None,
    short_factor: float = 10.0,
    alpha: float = 0.05,
    c: float = 5.0,
    starts=(0.0, 0.1, 0.2, 0.3, 0.4, 0.5),
) -> Equilibration:
    """Judge, mode by mode, whether a time series is long enough and stationary.

    Parameters
    ----------
    series : (M, K) array_like of float64
        Per-frame values (e.g. :func:`frame_means` of ``|h_k|^2``), ``M >= 8``.
    times : (M,) array_like of float64
        Frame times, strictly increasing and equally spaced within 1 % of the median spacing,
        which is taken as ``dt`` [time].
    modes : (K,) array_like of bool, optional
        Modes to judge (default all); the others get verdict ``"-"`` and are left out of
        ``equilibrated``, ``stationary_from`` and the Bonferroni count.
    short_factor : float, optional
        A mode is ``"short"`` when ``M dt < short_factor tau_int`` (default 10: fewer than 5
        independent samples).
    alpha : float, optional
        Family-wise false-alarm rate of the drift test over the checked modes, in (0, 1);
        default 0.05.
    c : float, optional
        Windowing constant of :func:`integrated_time`, default 5.
    starts : sequence of float, optional
        Fractions ``f`` in ``[0, 1)`` of the time span tried as start of the stationary part.

    Returns
    -------
    Equilibration

    Raises
    ------
    InputError
        Bad shapes, fewer than 8 frames, non-finite values, times not increasing or not
        equally spaced, a ``modes`` mask selecting no mode, bad parameter values.

    Notes
    -----
    ``tau_int`` (:func:`integrated_time` with ``dt`` and ``c``) comes from the whole window.

    Drift test: the window is split into halves of ``M1 = M // 2`` and ``M2 = M - M1`` frames
    and ``z = |m1 - m2| / sqrt(e1^2 + e2^2)`` is compared with ``z_crit = norm.isf(alpha /
    (2 K))``.  The errors ``e_i = sqrt(var 2 tau_int / (M_i dt))`` use the sample variance
    ``var`` of the *second* half and ``tau_int`` of the whole window, the same for both halves
    (under stationarity both halves share them).  Each half's own variance is not used: a
    relaxation from the initial state inflates the first half's variance by about the square
    of its own deficit, which would keep ``z`` near 1 however large the transient is.  A mode
    that is both short and drifting is reported ``"short"``.  On stationary data with
    ``M / (tau_int / dt) ~ 100`` the errors are somewhat underestimated and the family-wise
    false-alarm rate is nearer ``1.7 alpha`` than ``alpha``; it approaches ``alpha`` for longer
    windows.

    Limits of ``"short"``: ``tau_int`` estimated from a window only a few ``tau_int`` long is
    biased low, and whenever the windowing condition is met ``tau_int <= (M // 2) dt / c``,
    i.e. ``T >= 2 c tau_int``.  With the defaults (``short_factor = 2 c = 10``) a mode is
    therefore reported short only when no window up to ``M // 2`` lags was found, and a
    stationary window just 3 - 5 ``tau_int`` long is usually *not* flagged.  Raise
    ``short_factor`` (e.g. 50) for a conservative check; compare with runs of other lengths.

    ``stationary_from``: for each ``f`` in ``starts`` (ascending), the frames with
    ``time < times[0] + f (times[-1] - times[0])`` are discarded and the drift test (same
    ``z_crit``) is applied to the rest; the first ``f`` with no drifting checked mode gives the
    first kept time.  None if none passes or fewer than 8 frames remain.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.random.default_rng(3).exponential(size=(2000, 3))
    >>> eq = check_equilibration(x, np.arange(2000.0))
    >>> eq.verdicts, eq.equilibrated, eq.stationary_from
    (('ok', 'ok', 'ok'), True, 0.0)
    """
    from scipy.stats import norm

    x = _as_series(series, _MIN_HALVES)
    m, k = x.shape
    dt = _check_times(times, m)
    t = np.asarray(times, dtype=np.float64)
    short_factor = require_positive("short_factor", short_factor)
    c = require_positive("c", c)
    try:
        alpha = float(alpha)
    except (TypeError, ValueError):
        raise InputError(f"`alpha` must be a number; got {alpha!r}", option="alpha") from None
    if not 0.0 < alpha < 1.0:
        raise InputError(f"`alpha` must be in (0, 1); got {alpha!r}", option="alpha")
    if modes is None:
        checked = np.ones(k, dtype=bool)
    else:
        checked = np.asarray(modes)
        if checked.shape != (k,) or checked.dtype != np.bool_:
            raise InputError(
                f"`modes` must be a boolean mask of shape ({k},); got {checked.dtype} "
                f"{checked.shape}"
            )
        checked = checked.copy()
        if not checked.any():
            raise InputError("`modes` selects no mode; at least one must be checked")
    try:
        fracs = np.sort(np.asarray(starts, dtype=np.float64).ravel())
    except (TypeError, ValueError):
        raise InputError("`starts` must be a sequence of fractions in [0, 1)") from None
    if fracs.size == 0 or not np.all((fracs >= 0) & (fracs < 1)):
        raise InputError(f"`starts` must be non-empty fractions in [0, 1); got {starts!r}")

    n_checked = int(np.count_nonzero(checked))
    z_crit = float(norm.isf(alpha / (2 * n_checked)))
    t_obs = m * dt
    tau = _integrated(x, dt, c).tau_int
    z = _drift_z(x, dt, c, tau)
    verdicts = []
    for i in range(k):
        if not checked[i]:
            verdicts.append("-")
        elif t_obs < short_factor * tau[i]:
            verdicts.append("short")
        elif z[i] > z_crit:
            verdicts.append("drift")
        else:
            verdicts.append("ok")
    equilibrated = all(v == "ok" for v, ch in zip(verdicts, checked, strict=True) if ch)

    stationary_from = None
    span = t[-1] - t[0]
    for f in fracs:
        keep = t >= t[0] + f * span
        if np.count_nonzero(keep) < _MIN_HALVES:
            break
        zf = z if not np.any(~keep) else _drift_z(x[keep], dt, c)
        if not np.any(zf[checked] > z_crit):
            stationary_from = float(t[keep][0])
            break
    _freeze(z, checked)
    return Equilibration(
        verdicts=tuple(verdicts),
        z_drift=z,
        z_crit=z_crit,
        t_obs=float(t_obs),
        equilibrated=bool(equilibrated),
        stationary_from=stationary_from,
        modes_checked=checked,
    )

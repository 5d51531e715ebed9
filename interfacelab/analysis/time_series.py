"""Spectra as time series: correlation-aware means, equilibration verdicts, time windows.

A spectrum file holds ``|h_k|^2`` for every interface of every frame.  The frames of a
simulation or a movie are a time series, and the slow low-q modes are correlated over many
frames (paper Fig. 4: under Brownian dynamics a mode relaxes at a rate ~ q^2).  This module
turns the rows into per-frame values and summarises them with the tools of
:mod:`interfacelab.analysis.correlation`:

* :func:`spectrum_statistics`: the mean spectrum with errors that account for the
  correlation between frames (``err = sqrt(Var 2 tau_int / (M dt))``), ``tau_int`` and
  ``n_eff`` per mode, and the equilibration verdict of every mode;
* :func:`time_windows`: mean spectra over consecutive time windows (paper Fig. 4a), the
  input of ``fit xi``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from interfacelab.errors import InputError

__all__ = ["MIN_FRAMES", "SpectrumStatistics", "Windows", "spectrum_statistics", "time_windows"]

#: Fewest frames for which correlation times are estimated; below, frames are independent.
MIN_FRAMES = 8

#: A mode is "short" when the run lasts fewer than this many integrated correlation times:
#: below about 50, the estimate of tau_int itself (and so the error bar) is biased low
#: (Sokal 1997, "Monte Carlo methods in statistical mechanics", sec. 3).
SHORT_FACTOR = 50.0


@dataclass(frozen=True)
class SpectrumStatistics:
    """Mean spectrum with correlation-aware errors and equilibration verdicts.

    Attributes
    ----------
    mean, err, err_naive : (K,) float64 ndarray
        Mean over the rows, its correlation-aware standard error, and the naive one
        (standard deviation of the rows over sqrt(rows)).
    tau_int, n_eff : (K,) float64 ndarray
        Integrated autocorrelation time of each mode's per-frame ``|h_k|^2`` [time units]
        and the effective number of independent frames; NaN when not estimated.
    drift_z : (K,) float64 ndarray
        Drift statistic between the two halves of the run (NaN when not estimated).
    verdicts : tuple of str
        Per mode: ``"ok"``, ``"short"`` (window shorter than a few correlation times),
        ``"drift"`` (the halves disagree), ``"-"`` (not judged).
    equilibrated : bool or None
        Every judged mode ``"ok"``; None when not estimated (too few frames).
    stationary_from : float or None
        Earliest time from which the run looks stationary.
    correlated : bool
        Whether the errors account for correlation (else: independent frames assumed).
    notes : list of str
    """

    mean: np.ndarray
    err: np.ndarray
    err_naive: np.ndarray
    tau_int: np.ndarray
    n_eff: np.ndarray
    drift_z: np.ndarray
    verdicts: tuple
    equilibrated: bool | None
    stationary_from: float | None
    correlated: bool
    n_frames: int
    dt: float | None
    z_crit: float | None = None
    notes: list = field(default_factory=list)

    def warnings(self, q: np.ndarray, *, limit: int = 6) -> list[str]:
        """One line per kind of problem, naming the first modes concerned."""
        out = []
        for kind, what in (
            ("short", f"the run is shorter than {SHORT_FACTOR:g} correlation times"),
            ("drift", "the first and second halves of the run disagree (not stationary)"),
        ):
            idx = [i for i, v in enumerate(self.verdicts) if v == kind]
            if idx:
                shown = ", ".join(f"k={i + 1} (q={q[i]:.3g})" for i in idx[:limit])
                more = f" and {len(idx) - limit} more" if len(idx) > limit else ""
                out.append(f"{len(idx)} mode(s) {kind}: {what}: {shown}{more}")
        if self.equilibrated is False:
            if self.stationary_from is not None:
                out.append(
                    f"the run looks stationary from t = {self.stationary_from:.6g}; "
                    "try --t-min with that time"
                )
            else:
                out.append("no tested start time makes the run look stationary")
        return out + list(self.notes)


def _equally_spaced(times: np.ndarray) -> float | None:
    if times.size < 2:
        return None
    d = np.diff(times)
    dt = float(np.median(d))
    if not dt > 0 or np.max(np.abs(d - dt)) > 0.01 * dt:
        return None
    return dt


def spectrum_statistics(hk2, frame, frame_time, *, modes=None) -> SpectrumStatistics:
    """Mean spectrum, correlation-aware errors and equilibration of a run.

    Parameters
    ----------
    hk2 : (R, K) array_like of float64
        ``|h_k|^2`` of every row (interface of a frame).
    frame : (R,) array_like of int
        Frame index of each row.
    frame_time : (F,) array_like of float64
        Time of each frame index.
    modes : (K,) array_like of bool, optional
        Modes to judge for equilibration (default all).

    Returns
    -------
    SpectrumStatistics
        With fewer than :data:`MIN_FRAMES` frames with rows, or frames not equally spaced
        in time, errors assume independent frames and ``correlated`` is False (a note says
        why).
    """
    from interfacelab.analysis.correlation import (
        check_equilibration,
        correlated_mean,
        frame_means,
    )
    from interfacelab.analysis.spectrum import average_spectrum

    hk2 = np.asarray(hk2, dtype=np.float64)
    frame = np.asarray(frame, dtype=np.int64)
    frame_time = np.asarray(frame_time, dtype=np.float64)
    mean, err_naive = average_spectrum(hk2)
    k = hk2.shape[1]
    nan = np.full(k, np.nan)
    frames, series = frame_means(hk2, frame)
    times = frame_time[frames]
    order = np.argsort(times, kind="stable")
    times, series = times[order], series[order]
    dt = _equally_spaced(times)
    notes = []
    if frames.size < MIN_FRAMES or dt is None:
        why = (
            f"only {frames.size} frame(s)"
            if frames.size < MIN_FRAMES
            else "frames not equally spaced in time"
        )
        if frames.size > 1:
            notes.append(f"{why}: errors assume independent frames")
        return SpectrumStatistics(
            mean=mean,
            err=err_naive,
            err_naive=err_naive,
            tau_int=nan,
            n_eff=nan,
            drift_z=nan,
            verdicts=("-",) * k,
            equilibrated=None,
            stationary_from=None,
            correlated=False,
            n_frames=int(frames.size),
            dt=dt,
            notes=notes,
        )
    cm = correlated_mean(series, dt)
    # the frame means of rows: scale the per-frame error to the mean over all rows
    ratio = np.ones(k)
    np.divide(cm.err, cm.err_naive, out=ratio, where=cm.err_naive > 0)
    err = err_naive * ratio
    eq = check_equilibration(series, times, modes=modes, short_factor=SHORT_FACTOR)
    return SpectrumStatistics(
        mean=mean,
        err=err,
        err_naive=err_naive,
        tau_int=np.asarray(cm.tau_int, dtype=np.float64),
        n_eff=np.asarray(cm.n_eff, dtype=np.float64),
        drift_z=np.asarray(eq.z_drift, dtype=np.float64),
        verdicts=tuple(eq.verdicts),
        equilibrated=bool(eq.equilibrated),
        stationary_from=eq.stationary_from,
        correlated=True,
        n_frames=int(frames.size),
        dt=dt,
        z_crit=float(eq.z_crit),
        notes=notes,
    )


@dataclass(frozen=True)
class Windows:
    """Mean spectra over consecutive time windows.

    Attributes
    ----------
    start, end, time : (W,) float64 ndarray
        Window bounds ``[start, end)`` and the mean frame time in each.
    frames : (W,) int64 ndarray
        Frames in each window.
    hk2, hk2_err : (W, K) float64 ndarray
        Mean ``|h_k|^2`` over the rows of each window and its standard error (rows
        independent within a window: a window should be short against the drift it
        resolves, and its frames few correlation times apart).
    """

    start: np.ndarray
    end: np.ndarray
    time: np.ndarray
    frames: np.ndarray
    hk2: np.ndarray
    hk2_err: np.ndarray


def _inefficiency(hk2, frame, frame_time) -> np.ndarray:
    """(K,) factor ``sqrt(2 tau_int / dt)`` by which correlated frames widen the naive error
    (1 where it cannot be estimated)."""
    from interfacelab.analysis.correlation import correlated_mean, frame_means

    k = hk2.shape[1]
    frames, series = frame_means(hk2, frame)
    dt = _equally_spaced(frame_time[frames])
    if frames.size < MIN_FRAMES or dt is None:
        return np.ones(k)
    cm = correlated_mean(series, dt)
    ratio = np.ones(k)
    np.divide(cm.err, cm.err_naive, out=ratio, where=cm.err_naive > 0)
    return ratio


def time_windows(hk2, row_time, width: float, *, t0: float | None = None) -> Windows:
    """Split the rows into windows ``[t0 + i width, t0 + (i + 1) width)`` of time.

    Parameters
    ----------
    hk2 : (R, K) array_like of float64
    row_time : (R,) array_like of float64
        Time of each row's frame.
    width : float
        Window width [time units], > 0.
    t0 : float, optional
        Start of the first window; default the first time.

    Returns
    -------
    Windows
        Only windows that hold rows.

    Raises
    ------
    InputError
        A non-positive width, or fewer than two windows with rows.
    """
    from interfacelab.analysis.spectrum import average_spectrum

    hk2 = np.asarray(hk2, dtype=np.float64)
    t = np.asarray(row_time, dtype=np.float64)
    if not (np.isfinite(width) and width > 0):
        raise InputError(f"--window must be > 0; got {width!r}", option="window")
    start0 = float(t.min()) if t0 is None else float(t0)
    idx = np.floor((t - start0) / width).astype(np.int64)
    keep = idx >= 0
    uniq = np.unique(idx[keep])
    if uniq.size < 2:
        span = float(t.max() - t.min())
        raise InputError(
            f"--window {width:g} gives {uniq.size} window(s): the frames span {span:g} time "
            "units; give a smaller width (at least two windows are needed)",
            option="window",
        )
    k = hk2.shape[1]
    w = uniq.size
    mean = np.empty((w, k))
    err = np.empty((w, k))
    time = np.empty(w)
    frames = np.empty(w, dtype=np.int64)
    for j, i in enumerate(uniq):
        rows = keep & (idx == i)
        mean[j], err[j] = average_spectrum(hk2[rows])
        times_j, frame_j = np.unique(t[rows], return_inverse=True)
        err[j] *= _inefficiency(hk2[rows], frame_j, times_j)
        time[j] = float(t[rows].mean())
        frames[j] = int(times_j.size)
    start = start0 + uniq * width
    return Windows(
        start=start.astype(np.float64),
        end=(start + width).astype(np.float64),
        time=time,
        frames=frames,
        hk2=mean,
        hk2_err=err,
    )

"""Use case of ``interfacelab spectrum``: the interfacial spectrum of every interface
of an interfaces file, its mean with correlation-aware errors, and its figure."""

from __future__ import annotations

import math
import os

import numpy as np

from interfacelab.analysis.fit_cwt import default_fit_range
from interfacelab.analysis.mean_spectrum import (
    none_nan,
    open_window_for,
    select_t_min,
    spectrum_of,
)
from interfacelab.analysis.spectrum import window_coverage
from interfacelab.analysis.time_series import spectrum_statistics, time_windows
from interfacelab.choices import SPAN_MODES
from interfacelab.errors import InputError
from interfacelab.io.atomic import check_output
from interfacelab.io.hdf5 import SpectrumData, make_provenance, read_interfaces, write_spectrum
from interfacelab.io.spectrum_statistics import encode_statistics
from interfacelab.plot import plot_spectrum, plot_windows, unit_text


def _mean_err(values: np.ndarray) -> tuple[float, float]:
    v = np.asarray(values, dtype=np.float64)
    m = float(v.mean())
    e = float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else float("nan")
    return m, e


def island_warnings(data, name: str) -> list[str]:
    """A warning when frames of cells hold islands (``frame_data["n_islands"]``).

    An island (a closed heterotypic loop around cells cut off from their strip) is not an
    interface and is not in the spectrum; one that a start made and that never dissolves
    (at high gamma0/kT) changes the interface near it all the same (docs/voronoi.md,
    "Starts without islands"), so the spectrum says so, and ``fit cwt`` repeats it.
    """
    islands = data.frame_data.get("n_islands")
    if islands is None:
        return []
    islands = np.asarray(islands)
    held = int((islands > 0).sum())
    if not held:
        return []
    return [
        f"{name}: {held} of {islands.size} frames hold islands (cells cut off from their "
        f"strip, up to {int(islands.max())} per frame); they are not interfaces and not in "
        "the spectrum, but one that lasts from the first frame is a defect of the start "
        "and changes the interface near it"
    ]


def spectrum_file(
    input,
    output,
    *,
    n_points: int | None = None,
    t_min: float | None = None,
    detrend: str | None = None,
    window: float | None = None,
    plot: str | os.PathLike | None = None,
    force: bool = False,
    command_line: str | None = None,
    span_mode: str = "auto",
    input_name: str | None = None,
) -> dict:
    """Spectra of every interface of an interfaces file (``interfacelab spectrum``).

    Open interfaces are sampled over one window that every frame used covers:
    ``span_mode="auto"`` leaves out a few frames whose lines are much shorter rather than
    cut every frame to them (:func:`interfacelab.analysis.spectrum.choose_open_window`),
    ``"common"`` keeps every frame; either way what is cut or left out is reported.

    The mean spectrum's errors account for the correlation between frames
    (:func:`interfacelab.analysis.time_series.spectrum_statistics`), and every mode gets an
    equilibration verdict; with ``window``, mean spectra over time windows are stored too.
    ``input_name`` is what the file and the messages call the input (default its path; the
    API names an input it holds in memory so).
    """

    check_output(output, force=force)
    if plot is not None:
        check_output(plot, force=force, option="plot")
    if n_points is not None and int(n_points) < 4:
        raise InputError(f"--points must be >= 4; got {n_points}", option="points")
    if window is not None and not (math.isfinite(window) and window > 0):
        raise InputError(f"--window must be > 0; got {window!r}", option="window")
    if span_mode not in SPAN_MODES:
        raise InputError(
            f"--span must be one of {', '.join(SPAN_MODES)}; got {span_mode!r}", option="span"
        )
    name = str(input) if input_name is None else input_name
    data, meta = read_interfaces(input)
    data = select_t_min(data, t_min, name)
    data, open_span, span_warnings, left_out = open_window_for(data, span_mode, name)
    span_warnings += island_warnings(data, name)
    spec, mean, err = spectrum_of(data, n_points=n_points, detrend=detrend, span=open_span)
    span_kept = None
    if not spec.periodic:
        cover = window_coverage(
            spec.extent,
            data.frame,
            spec.length,
            frame_labels=data.frame_label,
            times=data.time,
            units=data.units,
        )
        span_kept = none_nan(cover.kept)
        if cover.warning:
            span_warnings.append(cover.warning)
    row_time = data.time[data.frame]
    windows = None
    if window is not None:
        if np.unique(row_time).size < 2:
            raise InputError(
                f"{name}: every frame has the same time ({row_time[0]:g}); --window needs a "
                "run with a time axis",
                option="window",
            )
        windows = time_windows(spec.hk2, row_time, window)
    stats = spectrum_statistics(spec.hk2, data.frame, data.time)
    w2_mean, w2_err = _mean_err(spec.w2)
    attrs = {
        "n_points": spec.n_points,
        "length": spec.length,
        "periodic": spec.periodic,
        "detrend": spec.detrend,
        "units": data.units,
        "time_units": data.time_units,
        "method": "pchip+fft",
        "normalisation": "|FFT(h)_k / n|^2, k = 1..n//2, not doubled; w2 = mean(h^2)",
        "n_interfaces": int(spec.hk2.shape[0]),
        "n_frames": data.n_frames,
        "t_min": float("nan") if t_min is None else float(t_min),
        "w2_mean": w2_mean,
        "w2_err": w2_err,
        "n_reordered": int(spec.n_reordered),
        "source": data.source,
        "input": name,
    }
    stat_attrs, extra = encode_statistics(stats, windows)
    attrs.update(stat_attrs)
    sef = data.frame_data.get("short_edge_fraction")
    if sef is not None and np.isfinite(np.asarray(sef, dtype=np.float64)).any():
        attrs["short_edge_fraction"] = float(np.nanmean(sef))
    if window is not None:
        attrs["window"] = float(window)
    if spec.span is not None:
        attrs["span"] = [float(spec.span[0]), float(spec.span[1])]
    if span_warnings:
        attrs["warnings"] = list(span_warnings)  # read back by fit cwt and printed there
    if left_out:
        attrs["frames_left_out"] = [int(v) for v in left_out]
    out = SpectrumData(
        q=spec.q,
        hk2=spec.hk2,
        w2=spec.w2,
        frame=data.frame_label[data.frame],
        interface=data.interface,
        time=row_time,
        hk2_mean=mean,
        hk2_err=stats.err,
        attrs=attrs,
        extra=extra,
    )
    write_spectrum(
        output,
        out,
        provenance=make_provenance(command_line, inputs=[name]),
        parameters=meta.parameters,
        force=force,
    )
    if plot is not None:
        if windows is not None:
            plot_windows(
                plot,
                spec.q,
                windows,
                spec.length,
                kt=meta.parameters.get("kt"),
                gamma0=meta.parameters.get("gamma0"),
                time_units=data.time_units,
                title=f"spectra in time windows of {window:g} {data.time_units}".rstrip(),
                units=data.units,
            )
        else:
            plot_mean_spectrum(
                plot,
                spec.q,
                mean,
                stats.err,
                spec.length,
                meta.parameters,
                None,
                data.units,
                n_points=spec.n_points,
            )
    res = {
        "output": str(output),
        "q": spec.q.tolist(),
        "hk2": mean.tolist(),
        "hk2_err": none_nan(stats.err),
        "hk2_err_naive": none_nan(stats.err_naive),
        "errors": attrs["errors"],
        "tau_int": none_nan(stats.tau_int),
        "n_eff": none_nan(stats.n_eff),
        "verdicts": list(stats.verdicts),
        "equilibrated": stats.equilibrated,
        "stationary_from": stats.stationary_from,
        "warnings": stats.warnings(spec.q) + span_warnings,
        "span": None if spec.span is None else [float(spec.span[0]), float(spec.span[1])],
        "span_kept": span_kept,
        "span_rule": span_mode,
        "frames_left_out": left_out,
        "w2": w2_mean,
        "w2_err": w2_err if np.isfinite(w2_err) else None,
        "n_interfaces": int(spec.hk2.shape[0]),
        "n_frames": data.n_frames,
        "n_points": spec.n_points,
        "length": spec.length,
        "detrend": spec.detrend,
        "periodic": spec.periodic,
        "units": data.units,
        "time_units": data.time_units,
        "plot": None if plot is None else str(plot),
    }
    if windows is not None:
        res["windows"] = {
            "start": windows.start.tolist(),
            "end": windows.end.tolist(),
            "time": windows.time.tolist(),
            "frames": windows.frames.tolist(),
        }
    return res


def plot_mean_spectrum(
    path, q, mean, err, length, params, fit, units, summary=None, n_points=None
) -> None:
    """The spectrum's figure; with ``fit`` (and its JSON dictionary ``summary``) a fit plot,
    titled with the fitted value and carrying the fit's verdicts, else the spectrum with the
    default fit window of ``fit cwt`` shaded."""

    u = unit_text(units)
    window = None
    if fit is None and np.size(q):
        rng = default_fit_range(units, params, length=length, n_points=n_points)
        window = rng.q_range(float(np.min(q)))
    plot_spectrum(
        path,
        q,
        mean,
        err,
        length,
        fit=fit,
        kt=params.get("kt"),
        gamma0=params.get("gamma0"),
        title=None if fit is not None else f"interfacial spectrum, L = {length:.5g} {u}".rstrip(),
        units=units,
        summary=summary,
        q_range=window,
        default_range=True,
    )

"""Use cases: one function per command, joining files to the library.

The CLI (``interfacelab.cli``) parses options and calls these; notebooks can call
them too.  Each returns the JSON-ready dictionary the command prints with
``--json``.  Outputs are checked before any work starts, so a refused output
costs nothing, and written atomically, so a failure leaves none.
"""

from __future__ import annotations

import contextlib
import math
import os
import time
from pathlib import Path

import numpy as np

from interfacelab.data import InterfaceData, interfaces_from_profiles
from interfacelab.errors import InputError
from interfacelab.fit_input import (
    SPAN_MODES,
    FitInput,
    load_spectrum_for_fit,
    none_nan,
    open_window_for,
    select_t_min,
    spectrum_of,
)
from interfacelab.io.atomic import check_output

# --------------------------------------------------------------------------- simulate


def simulate_bridge_file(
    output,
    *,
    potential: str,
    kt: float,
    gamma: float = 0.0,
    cusp: float = 0.0,
    length: int,
    samples: int,
    method: str = "exact",
    seed: int = 0,
    relax: float = 8.0,
    inner_dt: float = 0.05,
    force: bool = False,
    progress: bool | None = None,
    command_line: str | None = None,
) -> dict:
    """Simulate Brownian bridges (``interfacelab simulate bridge``) and write an interfaces file.

    Each sample is one frame holding one periodic interface h(y), y = 0..L-1, of
    period L (h(0) = h(L) = 0).  See :func:`interfacelab.models.bridge.simulate_bridge`.
    """
    from interfacelab.io.hdf5 import make_provenance, write_interfaces
    from interfacelab.models.bridge import check_bridge_size, simulate_bridge
    from interfacelab.progress import Progress

    check_output(output, force=force)
    seed, samples, length = check_bridge_size(seed, samples, length, output)
    kwargs = dict(
        kt=kt,
        gamma=gamma,
        cusp=cusp,
        length=length,
        method=method,
        seed=seed,
        relax=relax,
        inner_dt=inner_dt,
    )
    # Validate every parameter before any work (a zero-sample call does no work).
    simulate_bridge(potential, samples=1, **kwargs)
    steps_per_chunk = 2_000_000 if method == "exact" else 100_000
    chunk = max(1, min(int(samples), steps_per_chunk // max(int(length), 1)))
    h = np.empty((samples, length))  # filled chunk by chunk: no second copy
    t0 = time.perf_counter()
    with Progress(samples, "simulate bridge", "samples", enabled=progress) as bar:
        for first in range(0, samples, chunk):
            n = min(chunk, samples - first)
            h[first : first + n] = simulate_bridge(
                potential, samples=n, first_sample=first, **kwargs
            )
            bar.advance(n)
    wall = time.perf_counter() - t0
    data = interfaces_from_profiles(h, period=float(length))
    del h
    params = {
        "model": "bridge",
        "potential": potential,
        "kt": float(kt),
        "gamma": float(gamma),
        "cusp": float(cusp),
        "length": int(length),
        "samples": int(samples),
        "method": method,
    }
    if method == "langevin":
        params.update(relax=float(relax), inner_dt=float(inner_dt))
    write_interfaces(
        output,
        data,
        provenance=make_provenance(command_line, seed=seed),
        parameters=params,
        force=force,
    )
    steps = int(samples) * int(length)
    return {
        "output": str(output),
        "frames": int(samples),
        "samples": int(samples),
        "length": int(length),
        "potential": potential,
        "method": method,
        "seed": int(seed),
        "wall_seconds": wall,
        "steps_per_second": steps / wall if wall > 0 else None,
    }


# --------------------------------------------------------------------------- extract


def extract_points_files(
    inputs,
    output,
    *,
    period: float | None = None,
    units: str = "px",
    kt: float | None = None,
    gamma0: float | None = None,
    force: bool = False,
    command_line: str | None = None,
) -> dict:
    """Interfaces from traced-point files (``interfacelab extract points.csv``).

    Several inputs are joined frame by frame in the order given; a frame number
    that appears in two inputs is an error.
    """
    from interfacelab.errors import require_positive
    from interfacelab.extract.points import interfaces_from_points
    from interfacelab.io.hdf5 import make_provenance, write_interfaces
    from interfacelab.io.points import POINT_SUFFIXES, read_points

    check_output(output, force=force)
    params: dict = {"source": "points"}
    if period is not None:
        params["period"] = require_positive("period", period)
    if kt is not None:
        params["kt"] = require_positive("kt", kt)
    if gamma0 is not None:
        params["gamma0"] = require_positive("gamma0", gamma0)
    parts = []
    for path in inputs:
        p = Path(path)
        if p.suffix.lower() not in POINT_SUFFIXES:
            raise InputError(
                f"{p}: cannot extract from {p.suffix or 'a file without extension'!r} here; "
                "this version reads traced points (.csv, .npy, .npz)"
            )
        cols = read_points(p)
        parts.append(interfaces_from_points(cols, period=period, units=units, where=str(p)))
    data = parts[0] if len(parts) == 1 else _join_frames(parts, [str(p) for p in inputs])
    write_interfaces(
        output,
        data,
        provenance=make_provenance(command_line, inputs=inputs),
        parameters=params,
        force=force,
    )
    return {
        "output": str(output),
        "frames": data.n_frames,
        "interfaces": data.n_polylines,
        "points": data.n_points,
        "units": data.units,
        "periodic": period is not None,
        "period": period,
    }


def _image_scale(pixel_size, cell_size, units, meta_pixel_size, where):
    """(units, output units per pixel, pixel size in µm or None) for image extraction."""
    from interfacelab.errors import require_positive

    px = require_positive("pixel_size", pixel_size) if pixel_size is not None else None
    if px is None and meta_pixel_size is not None:
        px = float(meta_pixel_size)
    if cell_size is not None:
        cs = require_positive("cell_size", cell_size)
        if units not in (None, "cell"):
            raise InputError(f"--cell-size gives units cell, not {units}", option="units")
        return "cell", (px if px is not None else 1.0) / cs, px
    if units == "cell":
        raise InputError("--units cell needs --cell-size", option="units")
    if units == "um" or (units is None and px is not None):
        if px is None:
            raise InputError(
                f"--units um needs --pixel-size: {where} has no pixel size in its metadata",
                option="units",
            )
        return "um", px, px
    return "px", 1.0, px


def extract_images_file(
    inputs,
    output,
    *,
    mode: str | None = None,
    channels: list[int] | None = None,
    channel_files: bool | None = None,
    frames: str | None = None,
    axis: str = "auto",
    roi: str | None = None,
    sigma: float | None = None,
    threshold: list[float] | None = None,
    threshold_method: str = "otsu",
    min_area: float | None = None,
    n_interfaces: int | str | None = None,
    pixel_size: float | None = None,
    cell_size: float | None = None,
    units: str | None = None,
    overlay=None,
    kt: float | None = None,
    gamma0: float | None = None,
    psf: float | None = None,
    mask_invert: bool = False,
    gap_plot=None,
    force: bool = False,
    command_line: str | None = None,
    progress: bool | None = None,
) -> dict:
    """Interfaces from microscopy frames (``interfacelab extract movie.mp4 --mode ...``).

    See :mod:`interfacelab.extract.segment` for the modes, :mod:`interfacelab.extract.boundary`
    for tracing and the overhang rule, :mod:`interfacelab.io.frames` for the readers.
    ``n_interfaces`` None means ``"auto"`` (the fronts that span the field) in sheet mode
    and 1 otherwise.  ``psf`` (pixels) is recorded as the parameter ``psf_px``; the edge
    width measured from the frames as ``edge_width_px``.  ``gap_plot`` (PNG): the gap
    width between two sheet fronts against time.  If no frame has an interface the command
    fails, but the overlay (with each frame's diagnostic) is still written.
    """
    from contextlib import ExitStack
    from dataclasses import replace

    from interfacelab.errors import require_positive
    from interfacelab.extract.boundary import TraceParams
    from interfacelab.extract.images import (
        check_interface_count,
        extract_image_frames,
        parse_roi,
    )
    from interfacelab.extract.segment import SegmentationParams
    from interfacelab.io.frames import open_frames
    from interfacelab.io.hdf5 import make_provenance, write_interfaces
    from interfacelab.progress import Progress

    check_output(output, force=force)

    def seg_params_for(mode_: str, n_channels: int = 1) -> SegmentationParams:
        return SegmentationParams(
            mode=mode_,
            sigma=sigma,
            threshold=tuple(threshold) if threshold else None,
            threshold_method=threshold_method,
            min_area=min_area,
            footprint=mode_ == "two-channel" and channels is not None and len(channels) == 3,
            populations=2 if mode_ == "mask" and n_channels >= 2 else 1,
            invert=bool(mask_invert),
        )

    if mode is not None:
        seg_params_for(mode)  # option errors before any file is opened
    if kt is not None:
        kt = require_positive("kt", kt)
    if gamma0 is not None:
        gamma0 = require_positive("gamma0", gamma0)
    if pixel_size is not None:
        require_positive("pixel_size", pixel_size)
    if cell_size is not None:
        require_positive("cell_size", cell_size)
    if psf is not None:
        psf = require_positive("psf", psf)
    trace_params = TraceParams(axis=axis, n_interfaces=n_interfaces or 1)
    region = parse_roi(roi)
    if gap_plot is not None:
        if Path(gap_plot).suffix.lower() != ".png":
            raise InputError(f"{gap_plot}: --gap-plot must end in .png", option="gap_plot")
        check_output(gap_plot, force=force, option="gap_plot")
    if overlay is not None:
        from interfacelab.io.overlay import OVERLAY_SUFFIXES

        if Path(overlay).suffix.lower() not in OVERLAY_SUFFIXES:
            raise InputError(f"{overlay}: --overlay must end in .png or .mp4", option="overlay")
        check_output(overlay, force=force, option="overlay")
    where = str(inputs[0]) if len(inputs) == 1 else f"{inputs[0]} ... ({len(inputs)} files)"
    sel = parse_frames(frames)
    t0 = time.perf_counter()
    with ExitStack() as stack:
        source = stack.enter_context(
            open_frames(inputs, frames=sel, channels=channels, channel_files=channel_files)
        )
        if mode is None and source.dtype == np.bool_:
            mode = "mask"  # 1-bit images: masks made elsewhere
        if mode is None and channels is not None and len(channels) in (2, 3):
            mode = "two-channel"  # A,B (and a footprint channel)
        if mode is None:
            if source.n_channels > 2:
                raise InputError(
                    f"{where} has {source.n_channels} channels: give --mode (two-channel, "
                    "one-label, sheet or mask), and --channels for two-channel",
                    option="mode",
                )
            mode = "two-channel" if source.n_channels == 2 else "sheet"
        if mode == "mask" and source.n_channels > 2:
            raise InputError(
                f"{where} has {source.n_channels} channels: mask mode reads one mask or two "
                "(populations A and B); pick them with --channels",
                option="channels",
            )
        seg_params = seg_params_for(mode, source.n_channels)
        if n_interfaces is None:  # the fronts that span the field, in sheet mode
            one_class = mode == "sheet" or (mode == "mask" and seg_params.populations == 1)
            trace_params = replace(trace_params, n_interfaces="auto" if one_class else 1)
        need = seg_params.n_channels
        if source.n_channels < need:
            raise InputError(
                f"{where}: {mode} mode needs {need} channels (one per population); the input "
                f"has {source.n_channels}. Give one file per channel, pick planes with "
                "--channels, or use --mode one-label",
                option="channels",
            )
        if channels is None and mode == "two-channel" and source.n_channels > 2:
            raise InputError(
                f"{where} has {source.n_channels} channels: say which two hold populations "
                "A and B with --channels A,B",
                option="channels",
            )
        if region is not None:
            region.check(source.height, source.width, where)
        rows, cols = (source.height, source.width) if region is None else region.shape
        if sigma is not None:  # a given --sigma against the field it smooths
            seg_params.check_frame(
                rows, cols, f"the frames of {where}" if region is None else f"the --roi in {where}"
            )
        check_interface_count(trace_params.n_interfaces, rows, cols, source.n_frames, where)
        out_units, scale, px_um = _image_scale(
            pixel_size, cell_size, units, source.pixel_size, where
        )
        writer = None
        if overlay is not None:
            from interfacelab.io.atomic import remove_stale_temporaries
            from interfacelab.io.overlay import OverlayWriter

            remove_stale_temporaries(overlay)  # an MP4 of a killed run (.STEM.tmp-PID.mp4)
            writer = stack.enter_context(
                OverlayWriter(overlay, n_frames=source.n_frames, force=force)
            )
        with Progress(source.n_frames, "extract", "frames", enabled=progress) as bar:
            result = extract_image_frames(
                source,
                seg_params,
                trace_params,
                roi=region,
                scale=scale,
                units=out_units,
                progress=bar,
                overlay=writer,
            )
        data = result.data
        if data.n_polylines == 0:
            first = result.missing[0] if result.missing else 0
            reason = result.reasons.get(first, "no interface")
            shown = ""
            if writer is not None:
                writer.close()  # the diagnostic overlay is what the user needs now
                shown = f"; diagnostic overlay: {overlay}"
            raise InputError(
                f"{where}: no interface found in any of the {data.n_frames} frame(s) "
                f"(frame {first}: {reason}){shown}"
            )
        scales = data.frame_data["sigma"][data.frame_data["found"]]
        scales = scales[np.isfinite(scales)]
        sigma_used = float(np.median(scales)) if scales.size else float(seg_params.sigma)
        params: dict = {
            "source": "images",
            "mode": mode,
            "sigma_px": sigma_used,
            "threshold_method": threshold_method,
            "axis": result.axis,
            "px_per_unit": 1.0 / scale,
            "edge_width_px": float(result.edge_width_px),
            "interfaces": str(trace_params.n_interfaces),
        }
        if psf is not None:
            params["psf_px"] = float(psf)
        if threshold:
            params["threshold"] = [float(t) for t in threshold]
        if px_um is not None:
            params["pixel_size_um"] = float(px_um)
        if cell_size is not None:
            params["cell_size"] = float(cell_size)
        if region is not None:
            params["roi"] = [region.x0, region.y0, region.x1, region.y1]
        if source.frame_interval is not None:
            params["frame_interval_s"] = float(source.frame_interval)
        if kt is not None:
            params["kt"] = kt
        if gamma0 is not None:
            params["gamma0"] = gamma0
        write_interfaces(
            output,
            data,
            provenance=make_provenance(command_line, inputs=inputs),
            parameters=params,
            force=force,
        )
    lengths = data.frame_data["length"]
    overhangs = data.frame_data["n_overhangs"]
    found = data.frame_data["found"]
    gaps = data.frame_data["gap_width"]
    if gap_plot is not None:
        from interfacelab.plot import plot_gap_width

        plot_gap_width(
            gap_plot,
            data.time,
            gaps,
            units=data.units,
            time_units=data.time_units,
            title=f"gap between the two fronts, {Path(inputs[0]).name}"
            + (f" ... ({len(inputs)} files)" if len(inputs) > 1 else ""),
        )
    return {
        "output": str(output),
        "frames": data.n_frames,
        "interfaces": data.n_polylines,
        "points": data.n_points,
        "units": data.units,
        "px_per_unit": 1.0 / scale,
        "pixel_size_um": px_um,
        "mode": mode,
        "axis": result.axis,
        "periodic": False,
        "mean_length": float(np.nanmean(lengths)) if np.isfinite(lengths).any() else None,
        "overhangs": [int(v) for v in overhangs],
        "overhangs_total": int(overhangs.sum()),
        "missing_frames": result.missing,
        "frames_found": int(found.sum()),
        "time_units": data.time_units,
        "warnings": result.warnings,
        "overlay": str(overlay) if overlay is not None else None,
        "n_interfaces": str(trace_params.n_interfaces),
        "coverage": data.frame_data["coverage"],
        "dropped_fraction": data.frame_data["dropped_fraction"],
        "edge_width": data.frame_data["edge_width"],
        "edge_width_px": result.edge_width_px,
        "sigma_px": sigma_used,
        "psf_px": psf,
        "gap_width": gaps,
        "gap_width_units": data.units,
        "gap_plot": str(gap_plot) if gap_plot is not None else None,
        "wall_seconds": time.perf_counter() - t0,
    }


def _join_frames(parts: list[InterfaceData], names: list[str]) -> InterfaceData:
    from dataclasses import replace

    labels = np.concatenate([d.frame_label for d in parts])
    uniq, counts = np.unique(labels, return_counts=True)
    if np.any(counts > 1):
        dup = int(uniq[np.argmax(counts > 1)])
        raise InputError(f"frame {dup} appears in more than one input ({', '.join(names)})")
    frame_base = np.cumsum([0] + [d.n_frames for d in parts[:-1]])
    point_base = np.cumsum([0] + [d.n_points for d in parts[:-1]])
    tails = zip(parts[1:], point_base[1:], strict=True)
    offsets = [parts[0].offsets] + [d.offsets[1:] + b for d, b in tails]
    joined = replace(
        parts[0],
        points=np.concatenate([d.points for d in parts]),
        offsets=np.concatenate(offsets),
        frame=np.concatenate([d.frame + b for d, b in zip(parts, frame_base, strict=True)]),
        interface=np.concatenate([d.interface for d in parts]),
        period=np.concatenate([d.period for d in parts]),
        time=np.concatenate([d.time for d in parts]),
        frame_label=labels,
    )
    units = {d.units for d in parts}
    if len(units) > 1:
        raise InputError(f"inputs have different units ({', '.join(sorted(units))})")
    return joined


# --------------------------------------------------------------------------- spectrum


def _mean_err(values: np.ndarray) -> tuple[float, float]:
    v = np.asarray(values, dtype=np.float64)
    m = float(v.mean())
    e = float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else float("nan")
    return m, e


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
) -> dict:
    """Spectra of every interface of an interfaces file (``interfacelab spectrum``).

    Open interfaces are sampled over one window that every frame used covers:
    ``span_mode="auto"`` leaves out a few frames whose lines are much shorter rather than
    cut every frame to them (:func:`interfacelab.analysis.spectrum.choose_open_window`),
    ``"common"`` keeps every frame; either way what is cut or left out is reported.

    The mean spectrum's errors account for the correlation between frames
    (:func:`interfacelab.analysis.time_series.spectrum_statistics`), and every mode gets an
    equilibration verdict; with ``window``, mean spectra over time windows are stored too.
    """
    from interfacelab.analysis.time_series import spectrum_statistics, time_windows
    from interfacelab.io.hdf5 import SpectrumData, make_provenance, read_interfaces, write_spectrum

    check_output(output, force=force)
    if plot is not None:
        check_output(plot, force=force, option="plot")
    if n_points is not None and int(n_points) < 4:
        raise InputError(f"--points must be >= 4; got {n_points}", option="points")
    if window is not None and not (math.isfinite(window) and window > 0):
        raise InputError(f"--window must be > 0; got {window!r}", option="window")
    if span_mode not in SPAN_MODES:
        raise InputError(f"--span must be one of {', '.join(SPAN_MODES)}; got {span_mode!r}",
                         option="span")
    data, meta = read_interfaces(input)
    data = select_t_min(data, t_min, str(input))
    data, open_span, span_warnings, left_out = open_window_for(data, span_mode, str(input))
    spec, mean, err = spectrum_of(data, n_points=n_points, detrend=detrend, span=open_span)
    span_kept = None
    if not spec.periodic:
        from interfacelab.analysis.spectrum import window_coverage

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
                f"{input}: every frame has the same time ({row_time[0]:g}); --window needs a "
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
        "input": str(input),
        "errors": "correlated" if stats.correlated else "independent",
        "verdicts": list(stats.verdicts),
    }
    if stats.correlated:
        attrs.update(
            frame_interval=float(stats.dt),
            equilibrated=bool(stats.equilibrated),
            stationary_from=(
                float("nan") if stats.stationary_from is None else float(stats.stationary_from)
            ),
            drift_z_crit=float(stats.z_crit),
        )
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
    extra = {"hk2_err_naive": stats.err_naive}
    if stats.correlated:
        extra.update(tau_int=stats.tau_int, n_eff=stats.n_eff, drift_z=stats.drift_z)
    if windows is not None:
        extra.update(
            window_start=windows.start,
            window_end=windows.end,
            window_time=windows.time,
            window_frames=windows.frames,
            window_hk2=windows.hk2,
            window_hk2_err=windows.hk2_err,
        )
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
        provenance=make_provenance(command_line, inputs=[input]),
        parameters=meta.parameters,
        force=force,
    )
    if plot is not None:
        if windows is not None:
            from interfacelab.plot import plot_windows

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
            _plot(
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


def _plot(path, q, mean, err, length, params, fit, units, summary=None, n_points=None) -> None:
    """The spectrum's figure; with ``fit`` (and its JSON dictionary ``summary``) a fit plot,
    titled with the fitted value and carrying the fit's verdicts, else the spectrum with the
    default fit window of ``fit cwt`` shaded."""
    from interfacelab.analysis.fit_cwt import default_fit_range
    from interfacelab.plot import plot_spectrum, unit_text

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


# --------------------------------------------------------------------------- fits


def parse_q_range(spec: str | None) -> tuple[float, float] | None:
    """``QMIN,QMAX`` as a pair of floats, ``0 <= QMIN < QMAX``."""
    if spec is None:
        return None
    try:
        lo, hi = (float(v) for v in spec.split(","))
    except ValueError:
        raise InputError(f"--q-range must be QMIN,QMAX; got {spec!r}", option="q_range") from None
    if not (0 <= lo < hi and math.isfinite(hi * hi)):
        raise InputError(
            f"--q-range needs 0 <= QMIN < QMAX (and QMAX^2 finite); got {spec!r}",
            option="q_range",
        )
    return lo, hi


def _fit_one(
    fi: FitInput, where, *, q2_max, q_range, weighted, naive, kt, gamma0, fit_range=None
):
    """CWT fit of one input; ``q2_max``/``q_range`` None: the file's default window
    (:func:`~interfacelab.analysis.fit_cwt.default_fit_range`), or ``fit_range`` when given."""
    from interfacelab.analysis.fit_cwt import DOMINANT_SHARE, choose_fit_range, fit_cwt

    rng = fit_range or choose_fit_range(
        fi.units,
        fi.params,
        length=fi.length,
        n_points=fi.attrs.get("n_points"),
        q2_max=q2_max,
        q_range=q_range,
    )
    err = fi.err_naive if naive else fi.err
    fit = fit_cwt(
        fi.q,
        fi.mean,
        err,
        fi.length,
        q2_max=rng.q2_max,
        weighted=weighted,
        kt=kt,
        gamma0=gamma0,
        q_min=rng.q_min,
    )
    if not fit.success:
        lam_min = rng.wavelength_range(2 * np.pi / fi.length)[0]
        short = (
            f"; the span L = {fi.length:.4g} {fi.units} holds fewer than 2 wavelengths of "
            f"{lam_min:.4g} {fi.units} (give --q-range to fit shorter waves anyway)"
            if 2 * lam_min > fi.length
            else ""
        )
        raise InputError(
            f"{where}: CWT fit failed: {fit.message}{short} (window: {rng.rule})",
            option="q_range" if q_range is not None else "q2_max",
        )
    in_fit = np.isin(fi.q, fit.mode_q)
    judged = [v for v, m in zip(fi.verdicts, in_fit, strict=True) if m and v != "-"]
    equilibrated = None if not judged else all(v == "ok" for v in judged)
    warnings = []
    for kind in ("short", "drift"):
        bad = [
            float(q) for q, v, m in zip(fi.q, fi.verdicts, in_fit, strict=True) if m and v == kind
        ]
        if bad:
            what = (
                "shorter than 50 correlation times"
                if kind == "short"
                else "first and second halves of the run disagree"
            )
            shown = ", ".join(f"{q:.3g}" for q in bad[:6])
            warnings.append(f"{len(bad)} fitted mode(s) {kind} ({what}): q = {shown}")
    if equilibrated is False:
        warnings.append(
            "not equilibrated in the fit range"
            + (
                f"; stationary from t = {fi.stationary_from:.6g} (use --t-min)"
                if fi.stationary_from is not None
                else ""
            )
        )
    if equilibrated is None:
        warnings.append("equilibration not judged (too few or unequally spaced frames)")
    for d in fit.dominant_modes():
        if d["share"] > DOMINANT_SHARE:
            warnings.insert(
                0,
                f"one mode dominates: q = {d['q']:.4g} holds {100 * d['share']:.0f}% of the "
                "fit's information, so kT/gamma_eff rests mostly on it",
            )
    warnings += list(fit.notes)
    in_range = [v for v, m in zip(fi.verdicts, in_fit, strict=True) if m]
    counts = {v: in_range.count(v) for v in dict.fromkeys(in_range)}
    q_lowest = float(np.min(fi.q[np.isfinite(fi.q) & (fi.q > 0)]))
    out = fit.to_dict()
    out.update(
        input=str(where),
        length=float(fi.length),
        n_interfaces=int(fi.n_rows),
        kt=kt,
        gamma0=gamma0,
        spectrum_computed=fi.computed,
        errors="naive" if naive else fi.errors,
        equilibrated=equilibrated,
        stationary_from=fi.stationary_from,
        mode_verdicts=[
            {"q": float(q), "verdict": v}
            for q, v, m in zip(fi.q, fi.verdicts, in_fit, strict=True)
            if m
        ],
        verdict_counts=counts,
        units=fi.units,
        warnings=list(fi.notes) + warnings,
        q_range=[float(v) for v in rng.q_range(q_lowest)],
        wavelength_range=[float(v) for v in rng.wavelength_range(q_lowest)],
        range_rule=rng.rule,
    )
    return fit, out


def fit_cwt_file(
    input,
    *,
    q2_max: float | None = None,
    q_range: str | tuple | None = None,
    weighted: bool = True,
    naive_errors: bool = False,
    kt: float | None = None,
    gamma0: float | None = None,
    t_min: float | None = None,
    plot=None,
    force: bool = False,
) -> dict:
    """Capillary-wave fit of one or several spectra (``interfacelab fit cwt``), paper eq.
    equ:CWTspectrum.

    With several inputs each is fitted, and the rescaled spectra ``gamma0 L |h_k|^2 / kT``
    (or ``L |h_k|^2`` when gamma0/kT are unknown) are pooled into one joint fit, whose keys
    are the top level of the result; ``--plot`` then draws their collapse (paper Fig.
    large_scale).

    Without ``q2_max`` and ``q_range`` each file is fitted over its default window
    (:func:`~interfacelab.analysis.fit_cwt.default_fit_range`: ``q^2 < 5`` in cell units,
    for images wavelengths from the resolution limit up to the span); the result reports it
    (``q2_max``, ``q_range``, ``wavelength_range``, ``range_rule``).
    """
    from interfacelab.errors import require_positive

    inputs = list(input) if isinstance(input, (list, tuple)) else [input]
    if plot is not None:
        check_output(plot, force=force, option="plot")
    q2_max = require_positive("q2_max", q2_max) if q2_max is not None else None
    qr = parse_q_range(q_range) if isinstance(q_range, str) or q_range is None else q_range
    kt = require_positive("kt", kt) if kt is not None else None
    gamma0 = require_positive("gamma0", gamma0) if gamma0 is not None else None
    names, loaded = _expand_fit_inputs(inputs, t_min)
    fits, results = [], []
    for p, fi in zip(names, loaded, strict=True):
        k_i = kt if kt is not None else fi.params.get("kt")
        g_i = gamma0 if gamma0 is not None else fi.params.get("gamma0")
        fit, out = _fit_one(
            fi,
            p,
            q2_max=q2_max,
            q_range=qr,
            weighted=weighted,
            naive=naive_errors,
            kt=k_i,
            gamma0=g_i,
        )
        fits.append(fit)
        results.append(out)
    if len(loaded) == 1:
        fi, res = loaded[0], results[0]
        if plot is not None:
            _plot(
                plot,
                fi.q,
                fi.mean,
                fi.err_naive if naive_errors else fi.err,
                fi.length,
                {"kt": res["kt"], "gamma0": res["gamma0"]},
                fits[0],
                fi.units,
                summary=res,
            )
        res["plot"] = None if plot is None else str(plot)
        return res
    return _joint_cwt(names, loaded, results, q2_max, qr, weighted, naive_errors, plot)


def json_key(value) -> str:
    import json

    return json.dumps(value, sort_keys=True)


def _expand_fit_inputs(inputs, t_min) -> tuple[list[str], list[FitInput]]:
    """Spectrum files as they are; a sweep folder as one replicate-averaged input per grid
    point (:mod:`interfacelab.sweep.aggregate`)."""
    from interfacelab.sweep.aggregate import group_fit_input, is_sweep_folder, sweep_groups

    names, loaded = [], []
    for p in inputs:
        if Path(p).is_dir():
            if not is_sweep_folder(p):
                raise InputError(f"{p}: a folder, but not a sweep folder (no manifest.json)")
            for g in sweep_groups(p):
                names.append(g.label)
                loaded.append(group_fit_input(g, t_min=t_min))
        else:
            names.append(str(p))
            loaded.append(load_spectrum_for_fit(p, t_min=t_min))
    return names, loaded


def _joint_cwt(inputs, loaded, results, q2_max, qr, weighted, naive, plot) -> dict:
    from interfacelab.plot import unit_text  # matplotlib itself is imported only to draw

    rescale = all(r["kt"] is not None and r["gamma0"] is not None for r in results)
    units = {fi.units for fi in loaded}
    if not rescale and len(units) > 1:
        raise InputError(
            "fit cwt: the files have different units (" + ", ".join(sorted(units)) + ") and "
            "no kT and gamma0 to rescale them; give files of one kind"
        )
    if not rescale:
        physical = ("kt", "gamma", "cusp", "potential", "gamma0", "tension_convention")
        differ = [k for k in physical if len({json_key(fi.params.get(k)) for fi in loaded}) > 1]
        if differ:
            nan = None
            return {
                "kt_over_gamma_eff": nan,
                "kt_over_gamma_eff_ci": nan,
                "A": nan,
                "A_ci": nan,
                "q2_max": results[0]["q2_max"],
                "q_range": results[0]["q_range"],
                "wavelength_range": results[0]["wavelength_range"],
                "range_rule": results[0]["range_rule"],
                "n_modes": 0,
                "n_interfaces": sum(r["n_interfaces"] for r in results),
                "weighted": results[0]["weighted"],
                "rescaled": False,
                "joint": False,
                "dominant_modes": [],
                "equilibrated": None,
                "files": results,
                "warnings": [
                    "no joint fit: the inputs differ in "
                    + ", ".join(differ)
                    + " and have no kT and gamma0 to rescale their spectra onto one curve"
                ],
                "plot": None,
            }
    pooled_q, pooled_y, pooled_e, curves = [], [], [], []
    for p, fi, r in zip(inputs, loaded, results, strict=True):
        factor = fi.length * (r["gamma0"] / r["kt"] if rescale else 1.0)
        err = fi.err_naive if naive else fi.err
        pooled_q.append(fi.q)
        pooled_y.append(factor * fi.mean)
        pooled_e.append(factor * err)
        unit = f" {unit_text(fi.units)}".rstrip()
        label = p if "=" in str(p) else f"{Path(p).stem} (L = {fi.length:.4g}{unit})"
        curves.append((label, fi.q, factor * fi.mean, factor * err))
    q = np.concatenate(pooled_q)
    y = np.concatenate(pooled_y)
    e = np.concatenate(pooled_e)
    pooled = FitInput(
        q=q,
        mean=y,
        err=e,
        err_naive=e,
        length=1.0,
        n_rows=sum(fi.n_rows for fi in loaded),
        params={},
        units="",
        computed=False,
        errors=results[0]["errors"],
        verdicts=tuple(v for fi in loaded for v in fi.verdicts),
        equilibrated=None,
        stationary_from=None,
        tau_int=np.concatenate([fi.tau_int for fi in loaded]),
    )
    joint_range = None
    if q2_max is None and qr is None:
        from interfacelab.analysis.fit_cwt import FitRange

        narrow = min(results, key=lambda r: r["q2_max"])
        joint_range = FitRange(
            0.0,
            narrow["q2_max"],
            f"joint: the narrowest default window of the files, that of {narrow['input']} "
            f"({narrow['range_rule']})",
        )
    fit, joint = _fit_one(
        pooled,
        "the pooled spectra",
        q2_max=q2_max,
        q_range=qr,
        weighted=weighted,
        naive=False,
        kt=None,
        gamma0=None,
        fit_range=joint_range,
    )
    joint.pop("input")
    joint.pop("kt")
    joint.pop("gamma0")
    joint["length"] = None
    if rescale:
        joint["A"], joint["A_ci"] = joint["kt_over_gamma_eff"], joint["kt_over_gamma_eff_ci"]
    joint["rescaled"] = rescale
    joint["joint"] = True
    joint["equilibrated"] = (
        None
        if any(r["equilibrated"] is None for r in results)
        else all(r["equilibrated"] for r in results)
    )
    joint["files"] = results
    if plot is not None:
        from interfacelab.plot import plot_collapse

        plot_collapse(
            plot,
            curves,
            fit=fit,
            q_window=qr if qr is not None else tuple(joint["q_range"]),
            units=next(iter(units)) if len(units) == 1 else None,
            rescaled=rescale,
        )
    joint["plot"] = None if plot is None else str(plot)
    return joint


def bridge_profiles(data: InterfaceData, params: dict, where: str) -> np.ndarray:
    """(S, L) profiles of a ``simulate bridge`` file."""
    if data.source != "bridge" or params.get("model") != "bridge":
        raise InputError(
            f"{where}: not a Brownian-bridge simulation (source {data.source!r}); "
            "fit bridge reads the output of `interfacelab simulate bridge`"
        )
    length = int(params["length"])
    if np.any(data.counts != length):
        raise InputError(f"{where}: every bridge must have {length} points")
    return data.points[:, 1].reshape(-1, length)


def fit_bridge_file(input) -> dict:
    """gamma_eff of Brownian-bridge samples (``interfacelab fit bridge``), paper appendix."""
    from interfacelab.analysis.fit_bridge import fit_bridge
    from interfacelab.io.hdf5 import read_interfaces

    data, meta = read_interfaces(input)
    p = meta.parameters
    h = bridge_profiles(data, p, str(input))
    fit = fit_bridge(
        h,
        kt=p["kt"],
        potential=p["potential"],
        gamma=p.get("gamma", 0.0),
        cusp=p.get("cusp", 0.0),
    )
    out = fit.to_dict()
    out.update(
        input=str(input),
        potential=p["potential"],
        method=p.get("method"),
        warnings=[] if fit.message == "ok" else [fit.message],
    )
    return out


# --------------------------------------------------------------------------- export / info


def export_file(input, output, *, force: bool = False) -> dict:
    """Interfaces, or the mean spectrum, of a file as CSV (``interfacelab export``)."""
    from interfacelab.extract.points import points_from_interfaces
    from interfacelab.io.hdf5 import read_interfaces, read_meta, read_spectrum
    from interfacelab.io.points import write_points_csv, write_spectrum_csv

    check_output(output, force=force)
    meta = read_meta(input)
    if "interfaces" in meta.groups:
        data, _ = read_interfaces(input)
        write_points_csv(output, points_from_interfaces(data), force=force)
        return {"output": str(output), "kind": "interfaces", "rows": data.n_points}
    if "spectrum" in meta.groups:
        s = read_spectrum(input)
        write_spectrum_csv(output, s.q, s.hk2_mean, s.hk2_err, force=force)
        return {"output": str(output), "kind": "spectrum", "rows": int(s.q.size)}
    raise InputError(f"{input}: has neither /interfaces nor /spectrum; nothing to export")


def info_file(input) -> dict:
    """Summary of any interfacelab file (``interfacelab info``)."""
    from interfacelab.io.hdf5 import summarize

    return summarize(input)


# --------------------------------------------------------------------------- voronoi


#: Memory a simulated cell needs, bounded generously (bytes; positions, velocities,
#: triangulation or vertex network, neighbour lists and work arrays).
CELL_BYTES = 2048

#: Parameters that must agree between a run and its ``--resume``.
_RESUME_KEYS = (
    "length",
    "n_cells",
    "kt",
    "gamma0",
    "dt",
    "ka",
    "a0",
    "p0",
    "dynamics",
    "tension_convention",
    "thermostat",
    "thermostat_tau",
    "seed",
    "save_every",
)


@contextlib.contextmanager
def _setup_interrupted(output, resume: bool):
    """Ctrl-C or SIGTERM while a run is being set up: one clean line, nothing left."""
    from interfacelab.io.trajectory import TrajectoryWriter

    try:
        yield
    except KeyboardInterrupt:
        writer = TrajectoryWriter.open_for(output)  # opened, but not yet handed back
        if writer is not None:
            writer.close()
        if resume:
            raise InputError(f"interrupted; {output} was left as it was") from None
        if writer is not None:
            Path(output).unlink(missing_ok=True)
        raise InputError("interrupted before the first frame; no output was written") from None


def _open_for_resume(output, params: dict):
    """Open an interrupted run for ``--resume``; refuse one made with other parameters.

    Returns ``(writer, checkpoint)``; the caller closes the writer.
    """
    from interfacelab.io.trajectory import TrajectoryWriter

    if not Path(output).exists():
        raise InputError(f"{output}: no such file to --resume", option="resume")
    writer, ck, old = TrajectoryWriter.resume(output)
    for key in (*_RESUME_KEYS, "t1_length", "model"):
        if key in old and key in params and old[key] != params[key]:
            writer.close()
            raise InputError(
                f"{output}: --{key.replace('_', '-')} {params[key]} differs from the run "
                f"being resumed ({old[key]})",
                option=key,
            )
    if int(params["steps"]) < ck.step:
        writer.close()
        raise InputError(
            f"{output}: the run is already at step {ck.step}, beyond --steps {params['steps']}; "
            f"pass --steps > {ck.step} to extend it",
            option="steps",
        )
    return writer, ck


def _voronoi_parameters(
    *,
    length,
    kt,
    gamma0,
    dt,
    steps,
    save_every,
    seed,
    dynamics,
    p0,
    ka,
    a0,
    tension_convention,
    thermostat,
    thermostat_tau,
    relax_steps,
) -> dict:
    from interfacelab.errors import require_positive
    from interfacelab.limits import MAX_STEPS, check_memory, require_count, require_seed
    from interfacelab.models.voronoi import TENSION_CONVENTIONS
    from interfacelab.models.voronoi_dynamics import DYNAMICS, THERMOSTATS

    length = require_positive("length", length)
    if length > 1e5:
        raise InputError(f"--length must be <= 100000; got {length:g}", option="length")
    n_cells = int(round(length * length))
    if n_cells < 16:
        raise InputError(
            f"--length must be >= 4 (N = round(L^2) >= 16 cells); got {length:g}", option="length"
        )
    check_memory(n_cells * CELL_BYTES, f"--length {length:g} ({n_cells} cells)", "length")
    seed = require_seed(seed)
    steps = require_count("steps", steps, low=0, high=MAX_STEPS)
    save_every = require_count("save_every", save_every, low=1, high=MAX_STEPS)
    relax_steps = require_count("relax_steps", relax_steps, low=0, high=MAX_STEPS)
    for name, value in (("kt", kt), ("gamma0", gamma0)):
        require_positive(name, value, strict=False)
    for name, value in (("dt", dt), ("p0", p0), ("ka", ka), ("a0", a0)):
        require_positive(name, value)
    for name, value, allowed in (
        ("dynamics", dynamics, DYNAMICS),
        ("tension_convention", tension_convention, TENSION_CONVENTIONS),
        ("thermostat", thermostat, THERMOSTATS),
    ):
        if value not in allowed:
            raise InputError(
                f"--{name.replace('_', '-')} must be one of {', '.join(allowed)}; got {value!r}",
                option=name,
            )
    if dynamics == "md" and thermostat == "nose-hoover":
        require_positive("thermostat_tau", thermostat_tau)
    return {
        "model": "voronoi",
        "length": float(length),
        "n_cells": n_cells,
        "box": float(np.sqrt(n_cells)),
        "kt": float(kt),
        "gamma0": float(gamma0),
        "dt": float(dt),
        "steps": int(steps),
        "save_every": int(save_every),
        "seed": int(seed),
        "dynamics": dynamics,
        "p0": float(p0),
        "ka": float(ka),
        "a0": float(a0),
        "tension_convention": tension_convention,
        "thermostat": thermostat if dynamics == "md" else "none",
        "thermostat_tau": float(thermostat_tau),
        "relax_steps": int(relax_steps),
    }


def simulate_voronoi_file(
    output,
    *,
    length: float,
    kt: float,
    gamma0: float,
    dt: float = 0.01,
    steps: int,
    save_every: int,
    seed: int = 0,
    dynamics: str = "brownian",
    p0: float = 4.0,
    ka: float = 1.0,
    a0: float = 1.0,
    tension_convention: str = "single",
    thermostat: str = "nose-hoover",
    thermostat_tau: float = 1.0,
    relax_steps: int = 0,
    resume: bool = False,
    force: bool = False,
    progress: bool | None = None,
    command_line: str | None = None,
    on_warning=None,
) -> dict:
    """Run the periodic Voronoi model (``interfacelab simulate voronoi``), streaming frames.

    N = round(L^2) cells of unit preferred area in a periodic box of side sqrt(N), two
    types in strips of width L/2 (type 0 for x < L/2), seeded uniform random initial
    positions, optional zero-temperature relaxation (``relax_steps``).  A frame (and a
    checkpoint) is written at step 0 and every ``save_every`` steps; ``steps`` is the
    total number of steps of the run, so ``resume`` continues an interrupted run (or
    extends a finished one) up to ``steps``.
    """

    from interfacelab.io.hdf5 import make_provenance
    from interfacelab.io.trajectory import TrajectoryWriter
    from interfacelab.models.voronoi_dynamics import (
        VoronoiSimulation,
        random_positions,
        strip_types,
    )

    params = _voronoi_parameters(
        length=length,
        kt=kt,
        gamma0=gamma0,
        dt=dt,
        steps=steps,
        save_every=save_every,
        seed=seed,
        dynamics=dynamics,
        p0=p0,
        ka=ka,
        a0=a0,
        tension_convention=tension_convention,
        thermostat=thermostat,
        thermostat_tau=thermostat_tau,
        relax_steps=relax_steps,
    )
    box = params["box"]
    sim_kw = dict(
        dt=params["dt"],
        kt=params["kt"],
        ka=params["ka"],
        a0=params["a0"],
        p0=params["p0"],
        gamma0=params["gamma0"],
        tension_convention=tension_convention,
        dynamics=dynamics,
        thermostat=params["thermostat"],
        thermostat_tau=params["thermostat_tau"],
        seed=params["seed"],
    )
    resumed_from = None
    with _setup_interrupted(output, resume):
        if resume:
            writer, ck = _open_for_resume(output, params)
            try:
                types = writer.g["types"][...]
                sim = VoronoiSimulation(
                    ck.arrays["positions"],
                    types,
                    box,
                    velocities=ck.arrays["velocities"],
                    step=ck.step,
                    time=ck.time,
                    xi=ck.xi,
                    eta=ck.eta,
                    triangles=ck.arrays["triangles"],
                    tri_nbr=ck.arrays["tri_nbr"],
                    n_flips=ck.n_flips,
                    n_rebuilds=ck.n_rebuilds,
                    **sim_kw,
                )
                writer.f["parameters"].attrs["steps"] = int(steps)
            except BaseException:
                writer.close()
                raise
            resumed_from = ck.step
        else:
            check_output(output, force=force)
            positions = random_positions(params["n_cells"], box, params["seed"])
            types = strip_types(positions, box)
            sim = VoronoiSimulation(positions, types, box, **sim_kw)
            if relax_steps:
                sim.relax(relax_steps)
            attrs = {
                "model": "voronoi",
                "units": "cell",
                "time_units": "tau",
                "dynamics": dynamics,
                "tension_convention": tension_convention,
            }
            n, t = sim.n_cells, sim.delaunay.triangles.shape[0]
            writer = TrajectoryWriter.create(
                output,
                types=types,
                box=box,
                frame_arrays={"positions": ((n, 2), np.float64)},
                checkpoint_arrays={
                    "positions": ((n, 2), np.float64),
                    "velocities": ((n, 2), np.float64),
                    "triangles": ((t, 3), np.int64),
                    "tri_nbr": ((t, 3), np.int64),
                },
                attrs=attrs,
                parameters=params,
                provenance=make_provenance(command_line, seed=params["seed"]),
                force=force,
            )
    res = _stream_run(
        sim,
        writer,
        steps=int(steps),
        save_every=int(save_every),
        progress=progress,
        output=output,
        resumed_from=resumed_from,
        label="simulate voronoi",
        on_warning=on_warning,
        warnings=_dt_warnings("voronoi", params, tension_convention),
        frame=lambda: {"positions": sim.positions},
        checkpoint=lambda: {
            "positions": sim.positions,
            "velocities": sim.velocities,
            "triangles": sim.delaunay.triangles,
            "tri_nbr": sim.delaunay.tri_nbr,
        },
        series=lambda: {
            "energy_double": sim.energy_double,
            "n_flips": sim.n_flips,
            "n_rebuilds": sim.n_rebuilds,
        },
    )
    res.update(
        n_cells=sim.n_cells,
        box=box,
        flips=sim.n_flips,
        rebuilds=sim.n_rebuilds,
        tension_convention=tension_convention,
        dynamics=dynamics,
    )
    return res


def _dt_warnings(model: str, params: dict, tension_convention: str) -> list[str]:
    """A warning when ``--dt`` is large for the stiffness of the model (models.stability)."""
    from interfacelab.models.stability import dt_warning

    w = dt_warning(
        model,
        params["dt"],
        ka=params["ka"],
        gamma0=params["gamma0"],
        kt=params["kt"],
        p0=params["p0"],
        dynamics=params["dynamics"],
        tension_convention=tension_convention,
    )
    return [w] if w else []


def _frames_ahead(start: int, steps: int, save_every: int, first: bool) -> int:
    """Frames a run from step ``start`` to ``steps`` writes (one every ``save_every`` steps
    and one at the end; ``first``: also one at ``start``)."""
    if steps <= start:
        return int(first)
    n = steps // save_every - start // save_every
    if steps % save_every:
        n += 1
    return int(n) + int(first)


def _space_warning(writer, frames: int) -> str | None:
    """A warning when the disk (or the file-size limit) cannot hold the frames to come."""
    from interfacelab.limits import DISK_MARGIN, free_space, human_bytes

    # what the writer's check before each frame keeps free counts as needed
    need = frames * writer.frame_bytes_estimate + DISK_MARGIN + (16 << 10)
    have = free_space(writer.path)
    if need <= have:
        return None
    return (
        f"{writer.path}: the run's {frames} frames need about {human_bytes(need)}, but only "
        f"{human_bytes(have)} can be written there; it will stop when the disk is full, "
        "keeping every frame written (raise --save-every to write fewer frames)"
    )


def _stream_run(
    sim,
    writer,
    *,
    steps,
    save_every,
    progress,
    output,
    resumed_from,
    label,
    frame,
    checkpoint,
    series,
    warnings=(),
    on_warning=None,
) -> dict:
    """Advance ``sim`` to ``steps``, saving a frame and a checkpoint every ``save_every``.

    Ctrl-C and SIGTERM stop cleanly between frames (a signal that arrives while a frame
    and its checkpoint are written is held until both are complete, so every per-frame
    dataset has the same length); a blow-up or a full disk stops with a message, keeping
    every frame written before.  ``frame``, ``checkpoint`` and ``series`` return the
    model's arrays and extra per-frame scalars.  ``warnings`` (and one about disk space,
    if the frames to come may not fit) are passed to ``on_warning`` as the run starts and
    returned.  Returns the common part of the JSON summary.
    """
    from interfacelab.errors import DiskFullError
    from interfacelab.io.trajectory import Checkpoint
    from interfacelab.models.delaunay import TriangulationError
    from interfacelab.models.voronoi_dynamics import SimulationError
    from interfacelab.progress import Progress
    from interfacelab.signals import StopSignals

    def save() -> None:
        writer.append_frame(
            frame(),
            {
                "time": sim.time,
                "step": sim.step,
                "energy": sim.energy,
                "energy_quad": sim.e_quad,
                "line_length": sim.l_het,
                "kinetic": sim.kinetic_energy,
                **series(),
            },
        )
        extra = series()
        writer.write_checkpoint(
            Checkpoint(
                arrays=checkpoint(),
                time=sim.time,
                xi=sim.xi,
                eta=sim.eta,
                step=sim.step,
                n_frames=writer.n_frames,
                n_flips=int(extra.get("n_flips", 0)),
                n_rebuilds=int(extra.get("n_rebuilds", 0)),
                n_t1=int(extra.get("n_t1", 0)),
            )
        )

    warnings = list(warnings)
    start_step = sim.step
    t0 = time.perf_counter()
    status = "done"
    message = None
    last_good = None
    with StopSignals() as stop:
        try:
            if resumed_from is not None and sim.step >= steps:
                warnings.append(
                    f"{output}: the run is already at step {sim.step} = --steps; nothing to "
                    "run (pass a larger --steps to extend it)"
                )
            ahead = _frames_ahead(sim.step, steps, save_every, resumed_from is None)
            space = _space_warning(writer, ahead)
            if space:
                warnings.append(space)
            if on_warning is not None:
                for w in warnings:
                    on_warning(w)
            writer.start()
            if resumed_from is None:
                with stop.deferred():
                    save()
            total = max(steps - sim.step, 0)
            with Progress(total, label, "steps", enabled=progress) as bar:
                while sim.step < steps:
                    n = min(save_every - sim.step % save_every, steps - sim.step)
                    sim.run(n)
                    bar.advance(n)
                    stop.check()
                    if sim.step % save_every == 0 or sim.step == steps:
                        with stop.deferred():
                            save()
        except KeyboardInterrupt:
            status = "interrupted"
        except DiskFullError as e:
            status = "disk full"
            message = str(e)
        except (SimulationError, TriangulationError, InputError) as e:  # a blow-up
            status = "failed"
            message = str(e) if isinstance(e, SimulationError) else f"step {sim.step}: {e}"
            last_good = getattr(e, "last_good_step", None)
        finally:
            writer.close()
            frames = writer.committed
    wall = time.perf_counter() - t0
    done = sim.step - start_step
    if status != "done" and frames == 0 and resumed_from is None:
        Path(output).unlink(missing_ok=True)
    if status == "interrupted" and frames == 0 and resumed_from is None:
        raise InputError("interrupted before the first frame; no output was written")
    if status == "interrupted":
        raise InputError(
            f"interrupted at step {sim.step}; {frames} frames kept in {output}; "
            "continue with the same command and --resume"
        )
    if status == "disk full":
        if frames == 0 and resumed_from is None:
            message = message.split("; 0 frames kept")[0] + "; no output was written"
        raise DiskFullError(message)
    if status == "failed":
        saved = (sim.step // save_every) * save_every  # the last frame saved before the stop
        if last_good is not None and frames and saved > last_good:
            raise InputError(
                f"{message}; {frames} frames kept in {output}, of which those after step "
                f"{last_good} already show the blow-up (extract --frames leaves them out)"
            )
        raise InputError(f"{message}; {frames} frames up to the last good one kept in {output}")
    return {
        "output": str(output),
        "frames": int(frames),
        "steps": int(sim.step),
        "steps_run": int(done),
        "resumed_from": resumed_from,
        "wall_seconds": wall,
        "cell_steps_per_second": done * sim.n_cells / wall if wall > 0 and done else None,
        "energy": sim.energy,
        "warnings": warnings,
    }


def extract_snapshot_file(
    input,
    output,
    *,
    frames: str | None = None,
    force: bool = False,
    command_line: str | None = None,
    progress: bool | None = None,
) -> dict:
    """Interfaces from the frames of a Voronoi simulation (``interfacelab extract sim.h5``)."""
    from dataclasses import replace

    from interfacelab.extract.snapshots import extract_vertex_frames, extract_voronoi_frames
    from interfacelab.io.hdf5 import make_provenance, write_interfaces
    from interfacelab.io.trajectory import read_snapshots

    check_output(output, force=force)
    snaps = read_snapshots(input, frames=parse_frames(frames))
    if snaps.positions.shape[0] == 0:
        raise InputError(f"{input}: no frames selected")
    model = snaps.model
    if model not in ("voronoi", "vertex"):
        raise InputError(f"{input}: snapshots of model {model!r}; expected voronoi or vertex")
    from interfacelab.progress import Progress

    with Progress(snaps.positions.shape[0], "extract", "frames", enabled=progress) as bar:
        if model == "vertex":
            data, diag = extract_vertex_frames(
                snaps.positions,
                snaps.arrays["cell_vertices"],
                snaps.arrays["cell_counts"],
                snaps.types,
                snaps.box,
                snaps.series["time"],
                frame_label=snaps.index,
                progress=bar,
                where=str(input),
            )
        else:
            data, diag = extract_voronoi_frames(
                snaps.positions,
                snaps.types,
                snaps.box,
                snaps.series["time"],
                frame_label=snaps.index,
                progress=bar,
            )
    per_frame = {
        k: np.asarray(v)
        for k, v in diag.items()
        if np.ndim(v) >= 1 and np.shape(v)[0] == data.n_frames
    }
    data = replace(data, frame_data=per_frame, time_units="tau")
    params = dict(snaps.parameters)
    params["source"] = "snapshot"
    write_interfaces(
        output,
        data,
        provenance=make_provenance(command_line, inputs=[input]),
        parameters=params,
        force=force,
    )
    sef = np.asarray(diag.get("short_edge_fraction", np.nan))
    return {
        "output": str(output),
        "frames": data.n_frames,
        "interfaces": data.n_polylines,
        "points": data.n_points,
        "units": data.units,
        "periodic": True,
        "period": float(snaps.box),
        "short_edge_fraction_mean": float(np.nanmean(sef)) if sef.size else None,
        "missing_frames": [int(x) for x in np.atleast_1d(diag.get("failed_frames", []))],
        "warnings": list(snaps.warnings),
    }


def parse_frames(spec: str | None) -> slice | None:
    """``START:STOP:STEP`` (Python slice syntax, any part optional) as a slice."""
    if spec is None:
        return None
    parts = spec.split(":")
    if len(parts) > 3:
        raise InputError(f"--frames must be START:STOP:STEP; got {spec!r}", option="frames")
    try:
        vals = [int(p) if p.strip() else None for p in parts]
    except ValueError:
        raise InputError(
            f"--frames must be START:STOP:STEP of integers; got {spec!r}", option="frames"
        ) from None
    if len(vals) == 1:
        return slice(vals[0], vals[0] + 1 if vals[0] is not None else None)
    if len(vals) == 3 and vals[2] is not None and vals[2] <= 0:
        raise InputError(f"--frames STEP must be > 0; got {spec!r}", option="frames")
    return slice(*vals)


# --------------------------------------------------------------------------- vertex

#: Width of the stored cell-vertex loops of vertex-model frames (cells of more sides stop
#: the run with a message; at p0 = 4 cells have 3-12 sides).
VERTEX_LOOP_WIDTH = 24


def _padded_loops(cell_vertices: np.ndarray, width: int) -> np.ndarray:
    n, k = cell_vertices.shape
    if k == width:
        return cell_vertices
    out = np.full((n, width), -1, dtype=np.int64)
    m = min(k, width)
    out[:, :m] = cell_vertices[:, :m]
    return out


def simulate_vertex_file(
    output,
    *,
    length: float,
    kt: float,
    gamma0: float,
    dt: float = 0.01,
    steps: int,
    save_every: int,
    seed: int = 0,
    dynamics: str = "brownian",
    p0: float = 4.0,
    ka: float = 1.0,
    a0: float = 1.0,
    t1_length: float = 0.01,
    thermostat: str = "nose-hoover",
    thermostat_tau: float = 1.0,
    relax_steps: int = 0,
    resume: bool = False,
    force: bool = False,
    progress: bool | None = None,
    command_line: str | None = None,
    on_warning=None,
) -> dict:
    """Run the periodic vertex model (``interfacelab simulate vertex``), streaming frames.

    The initial network is the Voronoi tessellation of the same seeded random points as
    ``simulate voronoi`` uses, in the same two-strip geometry; gamma0 acts once on every
    heterotypic edge (as cellGPU's vertex model); edges shorter than ``t1_length`` undergo
    T1 transitions between steps.  Frames store the vertices and the cell-vertex loops.
    """
    from interfacelab.errors import require_positive
    from interfacelab.io.hdf5 import make_provenance
    from interfacelab.io.trajectory import TrajectoryWriter
    from interfacelab.models.vertex_dynamics import VertexSimulation
    from interfacelab.models.vertex_network import VertexNetwork, vertex_network_from_points
    from interfacelab.models.voronoi_dynamics import SimulationError, random_positions
    from interfacelab.models.voronoi_dynamics import strip_types as _strip_types

    params = _voronoi_parameters(
        length=length,
        kt=kt,
        gamma0=gamma0,
        dt=dt,
        steps=steps,
        save_every=save_every,
        seed=seed,
        dynamics=dynamics,
        p0=p0,
        ka=ka,
        a0=a0,
        tension_convention="single",
        thermostat=thermostat,
        thermostat_tau=thermostat_tau,
        relax_steps=relax_steps,
    )
    params["model"] = "vertex"
    del params["tension_convention"]
    params["t1_length"] = require_positive("t1_length", t1_length)
    if params["t1_length"] >= 0.5:
        raise InputError(f"--t1-length must be < 0.5; got {t1_length:g}", option="t1_length")
    box = params["box"]
    sim_kw = dict(
        dt=params["dt"],
        kt=params["kt"],
        ka=params["ka"],
        a0=params["a0"],
        p0=params["p0"],
        gamma0=params["gamma0"],
        t1_length=params["t1_length"],
        dynamics=dynamics,
        thermostat=params["thermostat"],
        thermostat_tau=params["thermostat_tau"],
        seed=params["seed"],
    )
    width = VERTEX_LOOP_WIDTH
    resumed_from = None
    with _setup_interrupted(output, resume):
        if resume:
            writer, ck = _open_for_resume(output, params)
            try:
                a = ck.arrays
                net = VertexNetwork(
                    vertices=a["vertices"],
                    vertex_vertices=a["vertex_vertices"],
                    vertex_cells=a["vertex_cells"],
                    cell_vertices=a["cell_vertices"],
                    cell_counts=a["cell_counts"],
                    box=box,
                )
                sim = VertexSimulation(
                    net,
                    writer.g["types"][...],
                    velocities=a["velocities"],
                    step=ck.step,
                    time=ck.time,
                    xi=ck.xi,
                    eta=ck.eta,
                    n_t1=ck.n_t1,
                    **sim_kw,
                )
                writer.f["parameters"].attrs["steps"] = int(steps)
            except BaseException:
                writer.close()
                raise
            resumed_from = ck.step
        else:
            check_output(output, force=force)
            positions = random_positions(params["n_cells"], box, params["seed"])
            types = _strip_types(positions, box)
            sim = VertexSimulation(vertex_network_from_points(positions, box), types, **sim_kw)
            if relax_steps:
                sim.relax(relax_steps)
            n, v = sim.n_cells, sim.n_vertices
            writer = TrajectoryWriter.create(
                output,
                types=types,
                box=box,
                frame_arrays={
                    "vertices": ((v, 2), np.float64),
                    "cell_vertices": ((n, width), np.int64),
                    "cell_counts": ((n,), np.int64),
                },
                checkpoint_arrays={
                    "vertices": ((v, 2), np.float64),
                    "velocities": ((v, 2), np.float64),
                    "vertex_vertices": ((v, 3), np.int64),
                    "vertex_cells": ((v, 3), np.int64),
                    "cell_vertices": ((n, width), np.int64),
                    "cell_counts": ((n,), np.int64),
                },
                attrs={
                    "model": "vertex",
                    "units": "cell",
                    "time_units": "tau",
                    "dynamics": dynamics,
                    "tension_convention": "single",
                },
                parameters=params,
                provenance=make_provenance(command_line, seed=params["seed"]),
                force=force,
            )

    def loops() -> np.ndarray:
        if int(sim.network.cell_counts.max()) > width:
            raise SimulationError(f"a cell has more than {width} sides at step {sim.step}")
        return _padded_loops(sim.network.cell_vertices, width)

    res = _stream_run(
        sim,
        writer,
        steps=int(steps),
        save_every=int(save_every),
        progress=progress,
        output=output,
        resumed_from=resumed_from,
        label="simulate vertex",
        on_warning=on_warning,
        warnings=_dt_warnings("vertex", params, "single"),
        frame=lambda: {
            "vertices": sim.vertices,
            "cell_vertices": loops(),
            "cell_counts": sim.network.cell_counts,
        },
        checkpoint=lambda: {
            "vertices": sim.vertices,
            "velocities": sim.velocities,
            "vertex_vertices": sim.network.vertex_vertices,
            "vertex_cells": sim.network.vertex_cells,
            "cell_vertices": loops(),
            "cell_counts": sim.network.cell_counts,
        },
        series=lambda: {"energy_double": sim.energy, "n_t1": sim.n_t1},
    )
    res.update(
        n_cells=sim.n_cells, n_vertices=sim.n_vertices, box=box, t1=sim.n_t1, dynamics=dynamics
    )
    return res


# --------------------------------------------------------------------------- fit xi


def _rescale_factor(params: dict, kt=None, gamma0=None):
    kt = kt if kt is not None else params.get("kt")
    gamma0 = gamma0 if gamma0 is not None else params.get("gamma0")
    if kt is not None and gamma0 is not None:
        return float(gamma0) / float(kt), kt, gamma0
    return 1.0, kt, gamma0


def fit_xi_file(
    input,
    *,
    q_range: str | None = None,
    t_range: str | None = None,
    kt: float | None = None,
    gamma0: float | None = None,
    plot=None,
    force: bool = False,
) -> dict:
    """The approach to equilibrium (``interfacelab fit xi``), paper eq. equ:fitxi, Fig. 4.

    Each time window's rescaled spectrum ``gamma0 L <|h_k|^2> / kT`` (``L <|h_k|^2>`` when
    gamma0/kT are unknown) is fitted with ``A / (q^2 + xi^-2)``; then ``xi(t) = B t^alpha`` over
    ``t_range``, and the time at which ``xi`` reaches ``L / 2 pi``.
    """
    from interfacelab.analysis.fit_xi import equilibration_time, fit_power_law, fit_xi
    from interfacelab.analysis.time_series import Windows
    from interfacelab.errors import require_positive
    from interfacelab.io.hdf5 import read_meta, read_spectrum

    if plot is not None:
        check_output(plot, force=force, option="plot")
    qr = parse_q_range(q_range)
    tr = _parse_range(t_range, "t_range")
    if kt is not None:
        require_positive("kt", kt)
    if gamma0 is not None:
        require_positive("gamma0", gamma0)
    meta = read_meta(input)
    if "spectrum" not in meta.groups:
        raise InputError(f"{input}: not a spectrum file; run interfacelab spectrum --window W")
    s = read_spectrum(input)
    if "window_hk2" not in s.extra:
        raise InputError(
            f"{input}: has no time windows; run interfacelab spectrum --window W on its "
            "interfaces (a file whose frames have a time axis)"
        )
    win = Windows(
        start=s.extra["window_start"],
        end=s.extra["window_end"],
        time=s.extra["window_time"],
        frames=s.extra["window_frames"],
        hk2=s.extra["window_hk2"],
        hk2_err=s.extra["window_hk2_err"],
    )
    if win.time.size < 2:
        raise InputError(f"{input}: has {win.time.size} time window; fit xi needs at least 2")
    factor, kt, gamma0 = _rescale_factor(meta.parameters, kt, gamma0)
    scale = factor * s.length
    units = s.attrs.get("units", "")
    if qr is not None:
        rule = f"--q-range {qr[0]:g},{qr[1]:g} given"
    elif units == "cell" and "sigma_px" not in meta.parameters:
        rule = "cell units: every mode (the paper's Fig. 4)"
    else:  # images: stop at the resolution limit, as fit cwt does
        from interfacelab.analysis.fit_cwt import default_fit_range

        rng = default_fit_range(
            units, meta.parameters, length=s.length, n_points=s.attrs.get("n_points")
        )
        qr = rng.q_range(float(s.q[0]))
        rule = rng.rule
    fits = [
        fit_xi(s.q, scale * win.hk2[j], scale * win.hk2_err[j], q_range=qr)
        for j in range(win.time.size)
    ]
    ok = np.array([f.success and np.isfinite(f.xi_ci[1]) for f in fits])
    xi = np.array([f.xi for f in fits])
    xi_err = np.array(
        [(f.xi_ci[1] - f.xi_ci[0]) / (2 * 1.959963984540054) if f.success else np.nan for f in fits]
    )
    t = np.asarray(win.time, dtype=np.float64)
    use = ok & (t > 0)
    if tr is not None:
        use &= (t >= tr[0]) & (t <= tr[1])
    power = None
    t_eq = t_eq_ci = None
    notes = []
    if int(use.sum()) >= 3:
        power = fit_power_law(t[use], xi[use], xi_err[use])
        if power.success:
            t_eq, t_eq_ci = equilibration_time(power, s.length)
        else:
            notes.append(f"power law not fitted: {power.message}")
    else:
        notes.append(
            f"{int(use.sum())} window(s) with a resolved xi (at t > 0"
            + (" in --t-range" if tr is not None else "")
            + "); the power law needs at least 3"
        )
    if plot is not None:
        from interfacelab.plot import plot_xi

        plot_xi(
            plot,
            s.q,
            win,
            fits,
            power,
            s.length,
            kt=kt,
            gamma0=gamma0,
            time_units=s.attrs.get("time_units", ""),
            units=s.attrs.get("units"),
            q_range=qr,
        )
    return {
        "input": str(input),
        "length": s.length,
        "rescaled": factor != 1.0,
        "windows": [
            {
                "time": float(t[j]),
                "start": float(win.start[j]),
                "end": float(win.end[j]),
                "frames": int(win.frames[j]),
                **fits[j].to_dict(),
            }
            for j in range(t.size)
        ],
        "B": None if power is None or not power.success else power.B,
        "B_ci": None if power is None or not power.success else list(power.B_ci),
        "alpha": None if power is None or not power.success else power.alpha,
        "alpha_ci": None if power is None or not power.success else list(power.alpha_ci),
        "power_law": None if power is None else power.to_dict(),
        "t_equilibrium": t_eq,
        "t_equilibrium_ci": None if t_eq_ci is None else list(t_eq_ci),
        "xi_target": s.length / (2 * np.pi),
        "q_range": None if qr is None else [float(qr[0]), float(qr[1])],
        "range_rule": rule,
        "time_units": s.attrs.get("time_units", ""),
        "warnings": notes
        + [
            f"window t = {t[j]:.6g}: {f.message}"
            for j, f in enumerate(fits)
            if f.message != "ok"
        ],
        "plot": None if plot is None else str(plot),
    }


def _parse_range(spec: str | None, option: str) -> tuple[float, float] | None:
    if spec is None:
        return None
    try:
        lo, hi = (float(v) for v in spec.split(","))
    except ValueError:
        raise InputError(
            f"--{option.replace('_', '-')} must be MIN,MAX; got {spec!r}", option=option
        ) from None
    if not lo < hi:
        raise InputError(
            f"--{option.replace('_', '-')} needs MIN < MAX; got {spec!r}", option=option
        )
    return lo, hi


# --------------------------------------------------------------------------- fit sharpening

#: Default q window of ``fit sharpening``: about single-cell wavelengths (2 to 3 cells), our
#: reading of the dotted box of the paper's Fig. varyinggamma (the paper gives no numbers).
SHARPENING_Q_RANGE = (2.0, 3.1)


def fit_sharpening_file(
    inputs,
    *,
    q_range: str | None = None,
    naive_errors: bool = False,
    t_min: float | None = None,
    plot=None,
    force: bool = False,
) -> dict:
    """The sharpening factor against gamma0/kT (``interfacelab fit sharpening``), paper eq.
    brownianBridgeSharpeningFactorReduced: ``A = 1 / (B1^2 gamma0/kT + B2)``.

    For each spectrum file, ``A = gamma0 / gamma_eff`` from the CWT fit in the q window; then
    the model with 95 % CIs.
    """
    from interfacelab.analysis.fit_sharpening import fit_sharpening

    if plot is not None:
        check_output(plot, force=force, option="plot")
    qr = parse_q_range(q_range) if q_range is not None else SHARPENING_Q_RANGE
    inputs, loaded = _expand_fit_inputs(inputs, t_min)
    if len(inputs) < 3:
        raise InputError(
            f"fit sharpening needs spectra at 3 or more values of gamma0/kT; got {len(inputs)} "
            "file(s) or grid point(s)"
        )
    units = {fi.units for fi in loaded}
    if len(units) > 1:
        raise InputError(
            "fit sharpening: the files have different units (" + ", ".join(sorted(units)) + ")"
        )
    rows = []
    for p, fi in zip(inputs, loaded, strict=True):
        kt, gamma0 = fi.params.get("kt"), fi.params.get("gamma0")
        if kt is None or gamma0 is None:
            raise InputError(
                f"{p}: has no kT and gamma0 in /parameters; A = gamma0/gamma_eff needs both"
            )
        fit, out = _fit_one(
            fi,
            p,
            q2_max=5.0,
            q_range=qr,
            weighted=True,
            naive=naive_errors,
            kt=kt,
            gamma0=gamma0,
        )
        a_err = fit.kt_over_gamma_eff_err * float(gamma0) / float(kt)
        sef = fi.attrs.get("short_edge_fraction")
        rows.append(
            {
                "input": str(p),
                "gamma0_over_kt": float(gamma0) / float(kt),
                "A": out["A"],
                "A_ci": out["A_ci"],
                "A_err": a_err,
                "n_modes": out["n_modes"],
                "equilibrated": out["equilibrated"],
                "short_edge_fraction": None if sef is None else float(sef),
                "warnings": out["warnings"],
            }
        )
    x = np.array([r["gamma0_over_kt"] for r in rows])
    if np.unique(x).size < 3:
        raise InputError("fit sharpening needs at least 3 distinct values of gamma0/kT")
    a = np.array([r["A"] for r in rows])
    e = np.array([r["A_err"] for r in rows])
    fit = fit_sharpening(x, a, e)
    if plot is not None:
        from interfacelab.plot import plot_sharpening

        sef = [
            np.nan if r["short_edge_fraction"] is None else r["short_edge_fraction"] for r in rows
        ]
        plot_sharpening(
            plot, x, a, e, fit, short_edges=sef, units=next(iter(units)), q_range=qr
        )
    res = fit.to_dict()
    res.update(
        q_range=[float(qr[0]), float(qr[1])],
        warnings=([] if fit.message == "ok" else [fit.message])
        + [f"{r['input']}: {w}" for r in rows for w in r["warnings"]],
        files=rows,
        plot=None if plot is None else str(plot),
    )
    return res

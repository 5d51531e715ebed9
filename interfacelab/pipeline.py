"""Use cases: one function per command, joining files to the library.

The CLI (``interfacelab.cli``) parses options and calls these; notebooks can call
them too.  Each returns the JSON-ready dictionary the command prints with
``--json``.  Outputs are checked before any work starts, so a refused output
costs nothing, and written atomically, so a failure leaves none.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path

import numpy as np

from interfacelab.data import InterfaceData, interfaces_from_profiles
from interfacelab.errors import InputError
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
    from interfacelab.models.bridge import simulate_bridge
    from interfacelab.progress import Progress

    check_output(output, force=force)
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
    parts = []
    t0 = time.perf_counter()
    with Progress(samples, "simulate bridge", "samples", enabled=progress) as bar:
        for first in range(0, samples, chunk):
            n = min(chunk, samples - first)
            parts.append(simulate_bridge(potential, samples=n, first_sample=first, **kwargs))
            bar.advance(n)
    wall = time.perf_counter() - t0
    h = np.concatenate(parts, axis=0)
    data = interfaces_from_profiles(h, period=float(length))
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
    n_interfaces: int = 1,
    pixel_size: float | None = None,
    cell_size: float | None = None,
    units: str | None = None,
    overlay=None,
    kt: float | None = None,
    gamma0: float | None = None,
    force: bool = False,
    command_line: str | None = None,
    progress: bool | None = None,
) -> dict:
    """Interfaces from microscopy frames (``interfacelab extract movie.mp4 --mode ...``).

    See :mod:`interfacelab.extract.segment` for the modes, :mod:`interfacelab.extract.boundary`
    for tracing and the overhang rule, :mod:`interfacelab.io.frames` for the readers.
    """
    from contextlib import ExitStack

    from interfacelab.errors import require_positive
    from interfacelab.extract.boundary import TraceParams
    from interfacelab.extract.images import extract_image_frames, parse_roi
    from interfacelab.extract.segment import SegmentationParams
    from interfacelab.io.frames import open_frames
    from interfacelab.io.hdf5 import make_provenance, write_interfaces
    from interfacelab.progress import Progress

    check_output(output, force=force)

    def seg_params_for(mode_: str) -> SegmentationParams:
        return SegmentationParams(
            mode=mode_,
            sigma=sigma,
            threshold=tuple(threshold) if threshold else None,
            threshold_method=threshold_method,
            min_area=min_area,
            footprint=mode_ == "two-channel" and channels is not None and len(channels) == 3,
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
    trace_params = TraceParams(axis=axis, n_interfaces=n_interfaces)
    region = parse_roi(roi)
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
        if mode is None and channels is not None and len(channels) in (2, 3):
            mode = "two-channel"  # A,B (and a footprint channel)
        if mode is None:
            if source.n_channels > 2:
                raise InputError(
                    f"{where} has {source.n_channels} channels: give --mode (two-channel, "
                    "one-label or sheet), and --channels for two-channel",
                    option="mode",
                )
            mode = "two-channel" if source.n_channels == 2 else "sheet"
        seg_params = seg_params_for(mode)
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
        out_units, scale, px_um = _image_scale(
            pixel_size, cell_size, units, source.pixel_size, where
        )
        writer = None
        if overlay is not None:
            from interfacelab.io.overlay import OverlayWriter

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
            first = result.warnings[0] if result.warnings else "no interface"
            reason = first.split("no interface (", 1)[-1].rstrip(")")
            raise InputError(
                f"{where}: no interface found in any of the {data.n_frames} frame(s) "
                f"(frame {result.missing[0] if result.missing else 0}: {reason})"
            )
        params: dict = {
            "source": "images",
            "mode": mode,
            "sigma_px": float(seg_params.sigma),
            "threshold_method": threshold_method,
            "axis": result.axis,
            "px_per_unit": 1.0 / scale,
        }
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


def _spectrum_of(data: InterfaceData, *, n_points=None, detrend=None):
    from interfacelab.analysis.spectrum import average_spectrum, compute_spectrum

    spec = compute_spectrum(
        data.points, data.offsets, data.period, n_points=n_points, detrend=detrend
    )
    mean, err = average_spectrum(spec.hk2)
    return spec, mean, err


def _select_t_min(data: InterfaceData, t_min: float | None, where: str) -> InterfaceData:
    if t_min is None:
        return data
    keep = data.time >= t_min
    if not keep.any():
        raise InputError(
            f"--t-min {t_min:g} leaves no frames of {where} "
            f"(times run from {data.time.min():g} to {data.time.max():g})",
            option="t_min",
        )
    return data.select_frames(keep)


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
    plot: str | os.PathLike | None = None,
    force: bool = False,
    command_line: str | None = None,
) -> dict:
    """Spectra of every interface of an interfaces file (``interfacelab spectrum``)."""
    from interfacelab.io.hdf5 import SpectrumData, make_provenance, read_interfaces, write_spectrum

    check_output(output, force=force)
    if plot is not None:
        check_output(plot, force=force, option="plot")
    if n_points is not None and int(n_points) < 4:
        raise InputError(f"--points must be >= 4; got {n_points}", option="points")
    data, meta = read_interfaces(input)
    data = _select_t_min(data, t_min, str(input))
    spec, mean, err = _spectrum_of(data, n_points=n_points, detrend=detrend)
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
    }
    if spec.span is not None:
        attrs["span"] = [float(spec.span[0]), float(spec.span[1])]
    out = SpectrumData(
        q=spec.q,
        hk2=spec.hk2,
        w2=spec.w2,
        frame=data.frame_label[data.frame],
        interface=data.interface,
        time=data.time[data.frame],
        hk2_mean=mean,
        hk2_err=err,
        attrs=attrs,
    )
    write_spectrum(
        output,
        out,
        provenance=make_provenance(command_line, inputs=[input]),
        parameters=meta.parameters,
        force=force,
    )
    if plot is not None:
        _plot(plot, spec.q, mean, err, spec.length, meta.parameters, None, data.units)
    return {
        "output": str(output),
        "q": spec.q.tolist(),
        "hk2": mean.tolist(),
        "hk2_err": [None if not np.isfinite(e) else float(e) for e in err],
        "w2": w2_mean,
        "w2_err": w2_err if np.isfinite(w2_err) else None,
        "n_interfaces": int(spec.hk2.shape[0]),
        "n_frames": data.n_frames,
        "n_points": spec.n_points,
        "length": spec.length,
        "detrend": spec.detrend,
        "periodic": spec.periodic,
        "units": data.units,
        "plot": None if plot is None else str(plot),
    }


def _plot(path, q, mean, err, length, params, fit, units) -> None:
    from interfacelab.plot import plot_spectrum

    kt = params.get("kt")
    gamma0 = params.get("gamma0")
    plot_spectrum(
        path,
        q,
        mean,
        err,
        length,
        fit=fit,
        kt=kt,
        gamma0=gamma0,
        title=f"interfacial spectrum, L = {length:g} {units}",
    )


# --------------------------------------------------------------------------- fits


def load_spectrum_for_fit(input, *, t_min: float | None = None):
    """The mean spectrum of a spectrum file, or of an interfaces file computed on the fly.

    Returns ``(q, hk2_mean, hk2_err, length, n_interfaces, parameters, units, computed)``.
    """
    from interfacelab.io.hdf5 import read_interfaces, read_meta, read_spectrum

    meta = read_meta(input)
    if "spectrum" in meta.groups:
        s = read_spectrum(input)
        rows = np.ones(s.hk2.shape[0], dtype=bool) if t_min is None else s.time >= t_min
        if t_min is not None:
            if not rows.any():
                raise InputError(f"--t-min {t_min:g} leaves no spectrum rows of {input}")
            from interfacelab.analysis.spectrum import average_spectrum

            mean, err = average_spectrum(s.hk2[rows])
        else:
            mean, err = s.hk2_mean, s.hk2_err
        return (
            s.q,
            mean,
            err,
            s.length,
            int(rows.sum()),
            meta.parameters,
            s.attrs.get("units", ""),
            False,
        )
    if "interfaces" in meta.groups:
        data, _ = read_interfaces(input)
        data = _select_t_min(data, t_min, str(input))
        spec, mean, err = _spectrum_of(data)
        return (
            spec.q,
            mean,
            err,
            spec.length,
            spec.hk2.shape[0],
            meta.parameters,
            data.units,
            True,
        )
    raise InputError(f"{input}: has neither /spectrum nor /interfaces; nothing to fit")


def fit_cwt_file(
    input,
    *,
    q2_max: float = 5.0,
    weighted: bool = True,
    kt: float | None = None,
    gamma0: float | None = None,
    t_min: float | None = None,
    plot=None,
    force: bool = False,
) -> dict:
    """Capillary-wave fit of a spectrum (``interfacelab fit cwt``), paper eq. equ:CWTspectrum."""
    from interfacelab.analysis.fit_cwt import fit_cwt
    from interfacelab.errors import require_positive

    if plot is not None:
        check_output(plot, force=force, option="plot")
    q2_max = require_positive("q2_max", q2_max)
    q, mean, err, length, n_if, params, units, computed = load_spectrum_for_fit(input, t_min=t_min)
    kt = require_positive("kt", kt) if kt is not None else params.get("kt")
    gamma0 = require_positive("gamma0", gamma0) if gamma0 is not None else params.get("gamma0")
    fit = fit_cwt(q, mean, err, length, q2_max=q2_max, weighted=weighted, kt=kt, gamma0=gamma0)
    if not fit.success:
        raise InputError(f"{input}: CWT fit failed: {fit.message}")
    if plot is not None:
        _plot(plot, q, mean, err, length, {"kt": kt, "gamma0": gamma0}, fit, units)
    out = fit.to_dict()
    out.update(
        input=str(input),
        length=float(length),
        n_interfaces=int(n_if),
        kt=kt,
        gamma0=gamma0,
        spectrum_computed=computed,
        plot=None if plot is None else str(plot),
    )
    return out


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
    out.update(input=str(input), potential=p["potential"], method=p.get("method"))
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
    from interfacelab.models.voronoi import TENSION_CONVENTIONS
    from interfacelab.models.voronoi_dynamics import DYNAMICS, THERMOSTATS

    length = require_positive("length", length)
    n_cells = int(round(length * length))
    if n_cells < 16:
        raise InputError(
            f"--length must be >= 4 (N = round(L^2) >= 16 cells); got {length:g}", option="length"
        )
    for name, value in (("kt", kt), ("gamma0", gamma0)):
        require_positive(name, value, strict=False)
    for name, value in (("dt", dt), ("p0", p0), ("ka", ka), ("a0", a0)):
        require_positive(name, value)
    if int(steps) < 0:
        raise InputError(f"--steps must be >= 0; got {steps}", option="steps")
    if int(save_every) < 1:
        raise InputError(f"--save-every must be >= 1; got {save_every}", option="save_every")
    if int(relax_steps) < 0:
        raise InputError(f"--relax-steps must be >= 0; got {relax_steps}", option="relax_steps")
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
) -> dict:
    """Advance ``sim`` to ``steps``, saving a frame and a checkpoint every ``save_every``.

    Ctrl-C and SIGTERM stop cleanly (every frame written is kept); a blow-up stops with a
    message.  ``frame``, ``checkpoint`` and ``series`` return the model's arrays and extra
    per-frame scalars.  Returns the common part of the JSON summary.
    """
    import signal

    from interfacelab.io.trajectory import Checkpoint
    from interfacelab.models.delaunay import TriangulationError
    from interfacelab.models.voronoi_dynamics import SimulationError
    from interfacelab.progress import Progress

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

    def on_term(signum, frame_):  # SIGTERM stops like Ctrl-C
        raise KeyboardInterrupt

    old_handler = signal.signal(signal.SIGTERM, on_term)
    start_step = sim.step
    t0 = time.perf_counter()
    status = "done"
    message = None
    try:
        if resumed_from is None:
            save()
        total = max(steps - sim.step, 0)
        with Progress(total, label, "steps", enabled=progress) as bar:
            while sim.step < steps:
                n = min(save_every - sim.step % save_every, steps - sim.step)
                sim.run(n)
                bar.advance(n)
                if sim.step % save_every == 0 or sim.step == steps:
                    save()
    except KeyboardInterrupt:
        status = "interrupted"
    except (SimulationError, TriangulationError, InputError) as e:  # a rebuild that failed
        status = "failed"
        message = str(e) if isinstance(e, SimulationError) else f"step {sim.step}: {e}"
    finally:
        signal.signal(signal.SIGTERM, old_handler)
        frames = writer.n_frames
        writer.close()
    wall = time.perf_counter() - t0
    done = sim.step - start_step
    if status == "interrupted" and frames == 0 and resumed_from is None:
        Path(output).unlink(missing_ok=True)
        raise InputError("interrupted before the first frame; no output was written")
    if status == "interrupted":
        raise InputError(
            f"interrupted at step {sim.step}; {frames} frames kept in {output}; "
            "continue with the same command and --resume"
        )
    if status == "failed":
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

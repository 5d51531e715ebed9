"""Use cases of ``interfacelab extract``: interfaces from traced points, microscopy
frames and simulation snapshots, written as one interfaces file."""

from __future__ import annotations

import time
from contextlib import ExitStack
from dataclasses import replace
from pathlib import Path

import numpy as np

from interfacelab.choices import AXES
from interfacelab.data import InterfaceData, join_frames
from interfacelab.errors import InputError
from interfacelab.extract.boundary import TraceParams
from interfacelab.extract.image_input import (
    check_channels,
    check_types_option,
    choose_mode,
    default_interfaces,
    image_scale,
    segmentation_params,
)
from interfacelab.extract.images import (
    as_roi,
    check_interface_count,
    extract_image_frames,
)
from interfacelab.extract.labels import SHORT_EDGE, cell_summary, label_cell_size
from interfacelab.extract.points import interfaces_from_points
from interfacelab.extract.segment import SegmentationParams
from interfacelab.extract.snapshots import extract_vertex_frames, extract_voronoi_frames
from interfacelab.io.atomic import check_output, remove_stale_temporaries
from interfacelab.io.cell_types import TABLE_THRESHOLD, with_cell_types
from interfacelab.io.frames import is_frame_input, is_label_array, open_frames
from interfacelab.io.hdf5 import make_provenance, write_interfaces
from interfacelab.io.overlay import OVERLAY_SUFFIXES, OverlayWriter
from interfacelab.io.points import POINT_SUFFIXES, read_traced_points
from interfacelab.io.trajectory import read_snapshots
from interfacelab.plot import plot_gap_width
from interfacelab.progress import Progress
from interfacelab.validation import require_positive

#: File suffixes of interfacelab simulation files.
SIMULATION_SUFFIXES = (".h5", ".hdf5")
#: File suffixes of HOOMD-blue GSD trajectories.
GSD_SUFFIXES = (".gsd",)
#: File suffixes of cellGPU's NetCDF trajectories.
CELLGPU_SUFFIXES = (".nc",)
#: The input kinds that take ``types`` (label images: each cell's population; GSD: the two
#: particle types).
TYPED_KINDS = ("images", "gsd")


def input_kind(inputs) -> str:
    """What ``extract`` reads from ``inputs``: ``"images"``, ``"simulation"``, ``"gsd"``
    (a HOOMD-blue GSD trajectory, ``.gsd``), ``"cellgpu"`` (a cellGPU Voronoi-model NetCDF
    file, ``.nc``) or ``"points"``.

    Microscopy frames (videos, TIFF, images, globs; :func:`interfacelab.io.frames.is_frame_input`)
    cannot be mixed with other inputs; a simulation file comes alone.
    """
    images = [is_frame_input(p) or is_label_array(p) for p in inputs]
    if any(images):
        if not all(images):
            bad = inputs[images.index(False)]
            raise InputError(f"{bad}: cannot mix microscopy frames with other inputs")
        return "images"
    if any(Path(p).suffix.lower() in SIMULATION_SUFFIXES for p in inputs):
        if len(inputs) != 1:
            raise InputError("extract takes one simulation file at a time")
        return "simulation"
    if any(Path(p).suffix.lower() in GSD_SUFFIXES for p in inputs):
        if len(inputs) != 1:
            raise InputError("extract takes one GSD trajectory at a time")
        return "gsd"
    if any(Path(p).suffix.lower() in CELLGPU_SUFFIXES for p in inputs):
        if len(inputs) != 1:
            raise InputError("extract takes one cellGPU trajectory at a time")
        return "cellgpu"
    return "points"


def extract_files(
    inputs,
    output,
    *,
    period: float | None = None,
    units: str | None = None,
    kt: float | None = None,
    gamma0: float | None = None,
    frames: slice | None = None,
    force: bool = False,
    command_line: str | None = None,
    progress: bool | None = None,
    input_name: str | None = None,
    types=None,
    **image_options,
) -> dict:
    """Interfaces from whatever ``inputs`` hold (``interfacelab extract``): microscopy frames
    (:func:`extract_images_file`, which takes ``image_options``), a simulation file
    (:func:`extract_snapshot_file`) or traced points (:func:`extract_points_files`).
    ``image_options`` are ignored for the other inputs, as the command ignores them, but
    ``axis``, which traced points take too (:func:`extract_points_files`, as ``frames``).
    ``input_name`` names a simulation input in the file and messages (default its path).
    ``types``: for label images the populations of the cells (a path), for GSD the two
    particle types.

    Returns
    -------
    dict
        The command's ``--json`` result.
    """
    inputs = list(inputs)
    kind = input_kind(inputs)
    common = dict(force=force, command_line=command_line)
    if types is not None and kind not in TYPED_KINDS:
        raise InputError(
            "--types is for label images (--mode labels) and GSD trajectories", option="types"
        )
    if kind == "images":
        if period is not None:
            raise InputError("--period is for traced points; images are open", option="period")
        if types is not None:
            image_options["types"] = types
        return extract_images_file(
            inputs, output, frames=frames, units=units, kt=kt, gamma0=gamma0,
            progress=progress, **image_options, **common,
        )  # fmt: skip
    if kind == "simulation":
        if period is not None:
            raise InputError(
                "--period is for traced points; a simulation file knows its box", option="period"
            )
        return extract_snapshot_file(
            inputs[0], output, frames=frames, progress=progress, input_name=input_name, **common
        )
    if kind == "gsd":
        if period is not None:
            raise InputError(
                "--period is for traced points; a GSD trajectory knows its box", option="period"
            )
        return extract_gsd_file(
            inputs[0], output, types=types, frames=frames, kt=kt, gamma0=gamma0,
            progress=progress, **common,
        )  # fmt: skip
    if kind == "cellgpu":
        if period is not None:
            raise InputError(
                "--period is for traced points; a cellGPU trajectory knows its box",
                option="period",
            )
        return extract_cellgpu_file(
            inputs[0], output, frames=frames, kt=kt, gamma0=gamma0, progress=progress, **common
        )
    return extract_points_files(
        inputs,
        output,
        period=period,
        units=units or "px",
        kt=kt,
        gamma0=gamma0,
        frames=frames,
        axis=image_options.get("axis", "auto"),
        **common,
    )


def extract_points_files(
    inputs,
    output,
    *,
    period: float | None = None,
    units: str = "px",
    kt: float | None = None,
    gamma0: float | None = None,
    frames: slice | None = None,
    axis: str = "auto",
    force: bool = False,
    command_line: str | None = None,
) -> dict:
    """Interfaces from traced-point files (``interfacelab extract points.csv``).

    Several inputs are joined frame by frame in the order given; a frame number
    that appears in two inputs is an error. Fiji XY files (one interface each,
    :mod:`interfacelab.io.points`) are frames in the order given, numbered 0, 1, ... or by
    ``frames`` (START:STOP:STEP: the k-th XY file is frame START + k STEP); ImageJ ROIs
    carry their frames (:mod:`interfacelab.io.imagej`) and are in pixels. XY files and
    ROIs are in image coordinates: ``axis`` ``"auto"`` makes the interface run along the
    image axis over which their polylines extend more (``"x"`` for a horizontal
    boundary: the file's orientation is then ``"x"`` and its points (x, y)); tables keep
    their ``y``, ``x`` columns as (along, height) unless ``axis="x"`` is given.
    """

    check_output(output, force=force)
    params: dict = {"source": "points"}
    if period is not None:
        params["period"] = require_positive("period", period)
    if kt is not None:
        params["kt"] = require_positive("kt", kt)
    if gamma0 is not None:
        params["gamma0"] = require_positive("gamma0", gamma0)
    if axis not in AXES:
        raise InputError(f"--axis must be one of {', '.join(AXES)}; got {axis!r}", option="axis")
    read = []
    for path in inputs:
        p = Path(path)
        if p.suffix.lower() not in POINT_SUFFIXES:
            raise InputError(
                f"{p}: cannot extract from {p.suffix or 'a file without extension'!r} here; "
                "this version reads traced points (.csv, .txt, .npy, .npz) and ImageJ ROIs "
                "(.roi, .zip)"
            )
        traced = read_traced_points(p)
        if traced.layout == "imagej" and units != "px":
            raise InputError(
                f"{p}: ImageJ ROI coordinates are pixels; --units {units} would mislabel "
                "them (leave --units out)",
                option="units",
            )
        read.append((p, traced))
    labels = _xy_frame_labels(read, frames)
    orientation = _traced_orientation(read, axis)
    parts = []
    for p, traced in read:
        cols = dict(traced.columns)
        if traced.layout == "xy":
            cols["frame"] = np.full(cols["x"].size, float(labels.pop(0)))
        if orientation == "x":
            cols["y"], cols["x"] = cols["x"], cols["y"]  # (along, height) = (x, y)
        d = interfaces_from_points(cols, period=period, units=units, where=str(p))
        parts.append(replace(d, orientation=orientation))
    data = parts[0] if len(parts) == 1 else join_frames(parts, [str(p) for p in inputs])
    if any(t.image_coordinates for _, t in read):
        params["axis"] = orientation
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
        "axis": orientation,
    }


def _xy_frame_labels(read, frames: slice | None) -> list[int]:
    """The frame numbers of the Fiji XY files among ``read`` ((path, TracedPoints) pairs),
    in order: 0, 1, ... or START + k STEP of ``frames``."""
    n = sum(t.layout == "xy" for _, t in read)
    if frames is None:
        return list(range(n))
    if n == 0:
        raise InputError(
            "--frames numbers Fiji XY files (one frame each); ROI sets and "
            "frame,interface,y,x tables carry their own frame numbers",
            option="frames",
        )
    start, step = frames.start or 0, frames.step or 1
    if start < 0 or step < 1:
        raise InputError(
            "--frames for XY files must be START:STOP:STEP with START >= 0 and STEP >= 1",
            option="frames",
        )
    if frames.stop is not None:
        count = len(range(start, frames.stop, step))
        if count != n:
            raise InputError(
                f"--frames {start}:{frames.stop}:{step} numbers {count} frame(s), "
                f"but {n} XY file(s) were given",
                option="frames",
            )
    return [start + k * step for k in range(n)]


def _traced_orientation(read, axis: str) -> str:
    """The orientation of traced inputs: ``axis``, or for ``"auto"`` the image axis over
    which the polylines of XY files and ROIs extend more in total ("y" on a tie, and for
    tables alone)."""
    if axis != "auto":
        return axis
    extent = np.zeros(2)  # along y (rows), along x (columns)
    for _, t in read:
        if t.image_coordinates:
            c = t.columns
            key = c["frame"] * (c["interface"].max() + 1) + c["interface"]
            for k in np.unique(key):
                sel = key == k
                extent += [np.ptp(c["y"][sel]), np.ptp(c["x"][sel])]
    orientation = "x" if extent[1] > extent[0] else "y"
    if orientation == "x":
        table = next((p for p, t in read if not t.image_coordinates), None)
        if table is not None:
            raise InputError(
                f"{table}: a frame,interface,y,x table cannot be joined with ImageJ ROIs or "
                "XY files traced along x (a horizontal interface); extract them separately"
            )
    return orientation


def extract_images_file(
    inputs,
    output,
    *,
    mode: str | None = None,
    channels: list[int] | None = None,
    channel_files: bool | None = None,
    frames: slice | None = None,
    axis: str = "auto",
    roi: tuple[int, int, int, int] | None = None,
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
    types=None,
) -> dict:
    """Interfaces from microscopy frames (``interfacelab extract movie.mp4 --mode ...``).

    See :mod:`interfacelab.extract.segment` for the modes, :mod:`interfacelab.extract.boundary`
    for tracing and the overhang rule, :mod:`interfacelab.io.frames` for the readers.
    ``n_interfaces`` None means ``"auto"`` (the fronts that span the field) in sheet mode
    and 1 otherwise.  ``psf`` (pixels) is recorded as the parameter ``psf_px``; the edge
    width measured from the frames as ``edge_width_px``.  ``gap_plot`` (PNG): the gap
    width between two sheet fronts against time.  If no frame has an interface the command
    fails, but the overlay (with each frame's diagnostic) is still written.  ``types``
    (label images, ``mode="labels"``): each cell's population, a table ``label,type`` or
    an image (:mod:`interfacelab.io.cell_types`); ``units="cell"`` then needs no
    ``cell_size`` (the square root of the mean cell area is used).
    """

    check_output(output, force=force)

    def seg_params_for(mode_: str, n_channels: int = 1) -> SegmentationParams:
        return segmentation_params(
            mode_,
            n_channels,
            sigma=sigma,
            threshold=threshold,
            threshold_method=threshold_method,
            min_area=min_area,
            channels=channels,
            mask_invert=mask_invert,
        )

    if mode is not None:
        seg_params_for(mode)  # option errors before any file is opened
        check_types_option(mode, types)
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
    region = as_roi(roi)
    if gap_plot is not None:
        if Path(gap_plot).suffix.lower() != ".png":
            raise InputError(f"{gap_plot}: --gap-plot must end in .png", option="gap_plot")
        check_output(gap_plot, force=force, option="gap_plot")
    if overlay is not None:
        if Path(overlay).suffix.lower() not in OVERLAY_SUFFIXES:
            raise InputError(f"{overlay}: --overlay must end in .png or .mp4", option="overlay")
        check_output(overlay, force=force, option="overlay")
    where = str(inputs[0]) if len(inputs) == 1 else f"{inputs[0]} ... ({len(inputs)} files)"
    sel = frames
    t0 = time.perf_counter()
    with ExitStack() as stack:
        source = stack.enter_context(
            open_frames(inputs, frames=sel, channels=channels, channel_files=channel_files)
        )
        mode = choose_mode(source, mode, channels, where)
        check_types_option(mode, types, where)
        seg_params = seg_params_for(mode, source.n_channels)
        check_channels(source, mode, seg_params, channels, where)
        if mode == "labels":
            if units == "cell" and cell_size is None:  # sqrt of the mean cell area
                px_known = pixel_size if pixel_size is not None else source.pixel_size
                cell_size = label_cell_size(source, where) * (px_known or 1.0)
            source = stack.enter_context(with_cell_types(source, types, frames=sel, where=where))
            if source.table is not None:
                if threshold:
                    raise InputError(
                        f"--threshold is for a types image; {types} names each cell's type",
                        option="threshold",
                    )
                seg_params = replace(seg_params, threshold=(TABLE_THRESHOLD,))
        if n_interfaces is None:
            trace_params = replace(trace_params, n_interfaces=default_interfaces(mode, seg_params))
        if region is not None:
            region.check(source.height, source.width, where)
        rows, cols = (source.height, source.width) if region is None else region.shape
        if sigma is not None:  # a given --sigma against the field it smooths
            seg_params.check_frame(
                rows, cols, f"the frames of {where}" if region is None else f"the --roi in {where}"
            )
        check_interface_count(trace_params.n_interfaces, rows, cols, source.n_frames, where)
        out_units, scale, px_um = image_scale(
            pixel_size, cell_size, units, source.pixel_size, where
        )
        writer = None
        if overlay is not None:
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
        if mode == "labels":
            params["types"] = str(types)
            params["short_edge"] = SHORT_EDGE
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
        "cells": cell_summary(data.frame_data) if mode == "labels" else None,
        "wall_seconds": time.perf_counter() - t0,
    }


def extract_snapshot_file(
    input,
    output,
    *,
    frames: slice | None = None,
    force: bool = False,
    command_line: str | None = None,
    progress: bool | None = None,
    input_name: str | None = None,
) -> dict:
    """Interfaces from the frames of a Voronoi simulation (``interfacelab extract sim.h5``)."""

    check_output(output, force=force)
    name = str(input) if input_name is None else input_name
    snaps = read_snapshots(input, frames=frames)
    if snaps.positions.shape[0] == 0:
        raise InputError(f"{name}: no frames selected")
    model = snaps.model
    if model not in ("voronoi", "vertex"):
        raise InputError(f"{name}: snapshots of model {model!r}; expected voronoi or vertex")

    network = None
    if model == "vertex":
        network = {k: snaps.arrays[k] for k in ("cell_vertices", "cell_counts")}
        network["vertices"] = snaps.positions
    data, diag = _trace_cells(
        snaps.positions, snaps.types, snaps.box, snaps.series["time"], snaps.index, "tau",
        network, progress, name,
    )  # fmt: skip
    params = dict(snaps.parameters)
    params["source"] = "snapshot"
    write_interfaces(
        output,
        data,
        provenance=make_provenance(command_line, inputs=[name]),
        parameters=params,
        force=force,
    )
    return {
        "output": str(output),
        **_cell_counts(data, snaps.box),
        **_cell_diagnostics(diag),
        "warnings": list(snaps.warnings),
    }


def extract_gsd_file(
    input,
    output,
    *,
    types=None,
    frames: slice | None = None,
    kt: float | None = None,
    gamma0: float | None = None,
    force: bool = False,
    command_line: str | None = None,
    progress: bool | None = None,
) -> dict:
    """Interfaces from the frames of a HOOMD-blue GSD trajectory (``interfacelab extract
    traj.gsd --types A,B``); see docs/gsd.md.

    The particles of the two chosen types (``types``: typeids or names, default ``(0, 1)``)
    are the cells of types 0 and 1; each frame's periodic Voronoi tessellation is built with
    interfacelab's Delaunay code and traced exactly as a Voronoi simulation file
    (:func:`extract_snapshot_file`).  A file that interfacelab exported from a vertex run
    is traced on its stored network.  Positions are shifted from GSD's centred box into
    ``[0, L)``; lengths are rescaled to cell units (``sqrt(box area / N)``) unless the
    mean area per particle is already 1.
    """
    from interfacelab.io.gsd_files import read_gsd

    check_output(output, force=force)
    kt, gamma0 = _recorded(kt, gamma0)
    g = read_gsd(input, types=(0, 1) if types is None else types, frames=frames)
    return _extract_cell_frames(g, input, output, "gsd", kt, gamma0, force, command_line, progress)


def extract_cellgpu_file(
    input,
    output,
    *,
    frames: slice | None = None,
    kt: float | None = None,
    gamma0: float | None = None,
    force: bool = False,
    command_line: str | None = None,
    progress: bool | None = None,
) -> dict:
    """Interfaces from the records of a cellGPU Voronoi-model NetCDF trajectory
    (``interfacelab extract run.nc``; :mod:`interfacelab.io.cellgpu_files`, docs/gsd.md).

    cellGPU's cell types 0 and 1 are the two populations; each record is tessellated and
    traced as :func:`extract_gsd_file` does, with the same rescaling to cell units.
    """
    from interfacelab.io.cellgpu_files import read_cellgpu

    check_output(output, force=force)
    kt, gamma0 = _recorded(kt, gamma0)
    g = read_cellgpu(input, frames=frames)
    return _extract_cell_frames(
        g, input, output, "cellgpu", kt, gamma0, force, command_line, progress
    )


def _recorded(kt, gamma0):
    """``kt`` and ``gamma0`` checked (``None`` stays ``None``)."""
    return (
        None if kt is None else require_positive("kt", kt),
        None if gamma0 is None else require_positive("gamma0", gamma0),
    )


def _extract_cell_frames(g, input, output, source, kt, gamma0, force, command_line, progress):
    """The interfaces of cell frames read from another simulator's file (``g``:
    :class:`interfacelab.io.gsd_files.GsdFrames`), written to ``output``; the ``--json``."""
    name = str(input)
    data, diag = _trace_cells(
        g.positions, g.types, g.box, g.time, g.index, g.time_units, g.network, progress, name
    )
    params = dict(g.parameters)
    if source == "gsd":
        params.update(gsd_types=list(g.type_names), gsd_length_per_cell=float(g.scale))
    else:
        params["length_per_cell"] = float(g.scale)
    params["source"] = source
    if kt is not None:
        params["kt"] = kt
    if gamma0 is not None:
        params["gamma0"] = gamma0
    write_interfaces(
        output,
        data,
        provenance=make_provenance(command_line, inputs=[name]),
        parameters=params,
        force=force,
    )
    return {
        "output": str(output),
        "format": source,
        **_cell_counts(data, g.box),
        "types": list(g.type_names),
        "type_ids": [int(t) for t in g.type_ids],
        "length_per_cell": float(g.scale),
        "time_units": g.time_units,
        "network": g.network is not None,
        **_cell_diagnostics(diag),
        "warnings": list(g.warnings),
    }


def _trace_cells(positions, types, box, time, index, time_units, network, progress, where):
    """The interfaces of cell frames (Voronoi centres, or a vertex ``network`` of
    ``vertices``, ``cell_vertices``, ``cell_counts``) with their per-frame diagnostics as
    ``frame_data``; returns ``(data, diagnostics)``."""
    with Progress(positions.shape[0], "extract", "frames", enabled=progress) as bar:
        if network is not None:
            data, diag = extract_vertex_frames(
                network["vertices"],
                network["cell_vertices"],
                network["cell_counts"],
                types,
                box,
                time,
                frame_label=index,
                time_units=time_units,
                progress=bar,
                where=where,
            )
        else:
            data, diag = extract_voronoi_frames(
                positions, types, box, time, frame_label=index, time_units=time_units,
                progress=bar,
            )  # fmt: skip
    per_frame = {
        k: np.asarray(v)
        for k, v in diag.items()
        if np.ndim(v) >= 1 and np.shape(v)[0] == data.n_frames
    }
    return replace(data, frame_data=per_frame, time_units=time_units), diag


def _cell_counts(data: InterfaceData, box: float) -> dict:
    """The ``--json`` counts of periodic interfaces traced from cell frames."""
    return {
        "frames": data.n_frames,
        "interfaces": data.n_polylines,
        "points": data.n_points,
        "units": data.units,
        "periodic": True,
        "period": float(box),
    }


def _cell_diagnostics(diag: dict) -> dict:
    """The ``--json`` short-edge fraction, islands and failed frames of cell frames.

    ``frames_with_islands`` and ``islands_max``: frames holding islands (closed
    heterotypic loops around cells cut off from their strip, which are not interfaces and
    not in the spectrum, though their perimeter is in L_het), and the most in one frame.
    """
    sef = np.asarray(diag.get("short_edge_fraction", np.nan))
    islands = np.asarray(diag.get("n_islands", np.zeros(0)), dtype=np.int64)
    return {
        "short_edge_fraction_mean": float(np.nanmean(sef)) if sef.size else None,
        "frames_with_islands": int((islands > 0).sum()),
        "islands_max": int(islands.max()) if islands.size else 0,
        "missing_frames": [int(x) for x in np.atleast_1d(diag.get("failed_frames", []))],
    }

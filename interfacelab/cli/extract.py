"""``interfacelab extract`` and ``interfacelab export``."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from interfacelab.choices import AXES, SEGMENTATION_MODES, THRESHOLD_METHODS, UNITS
from interfacelab.cli._common import FORCE_HELP, JSON_HELP, command_line, emit, fmt, warn


def _choices(name: str, values) -> type[StrEnum]:
    """A typer choice type of ``values`` (declared in :mod:`interfacelab.choices`)."""
    return StrEnum(name, {v: v for v in values})


Units = _choices("Units", UNITS)
Mode = _choices("Mode", ("auto", *SEGMENTATION_MODES))
Axis = _choices("Axis", AXES)
ThresholdMethod = _choices("ThresholdMethod", THRESHOLD_METHODS)

IMAGES = "Microscopy frames"


def _numbers(spec: str | None, option: str, kind=float) -> list | None:
    from interfacelab.errors import InputError

    if spec is None:
        return None
    try:
        return [kind(v) for v in spec.split(",")]
    except ValueError:
        what = "integers" if kind is int else "numbers"
        raise InputError(
            f"--{option} must be comma-separated {what}; got {spec!r}", option=option
        ) from None


def _particle_types(spec: str) -> tuple:
    """``--types A,B`` of a GSD file: typeids (integers) or type names."""
    names = tuple(v.strip() for v in spec.split(","))
    return tuple(int(v) if v.lstrip("-").isdigit() else v for v in names)


def _interfaces(spec: str | None) -> int | str | None:
    """``--interfaces``: ``auto`` or a positive integer (None: the mode's default)."""
    from interfacelab.errors import InputError

    if spec is None or spec.strip().lower() == "auto":
        return None if spec is None else "auto"
    try:
        n = int(spec)
    except ValueError:
        n = 0
    if n < 1:
        raise InputError(
            f"--interfaces must be 'auto' or an integer >= 1; got {spec!r}", option="interfaces"
        )
    return n


def extract(
    inputs: Annotated[
        list[Path],
        typer.Argument(
            metavar="INPUT...",
            help="A simulation file (.h5); a HOOMD-blue GSD trajectory (.gsd); a cellGPU "
            "Voronoi-model NetCDF file (.nc); traced points "
            "(CSV with header frame,interface,y,x[,time], .npy, .npz; ImageJ ROIs .roi, RoiSet "
            ".zip; Fiji XY files with X,Y columns, one frame each, in order or numbered by "
            "--frames); or microscopy frames: "
            "a video, a TIFF stack, images (a sequence, or a glob in quotes), or one stack "
            "per channel.",
        ),
    ],
    output: Annotated[Path, typer.Option("-o", "--output", help="Output interfaces file (.h5).")],
    period: Annotated[
        float | None,
        typer.Option(help="Interfaces are periodic along y with this period L (else open)."),
    ] = None,
    units: Annotated[
        Units | None,
        typer.Option(
            help="Length unit of y and x (points: default px; images: px, or um when a pixel "
            "size is known, cell with --cell-size)."
        ),
    ] = None,
    kt: Annotated[float | None, typer.Option("--kt", help="Record kT (for fit cwt's A).")] = None,
    gamma0: Annotated[
        float | None, typer.Option(help="Record the microscopic tension gamma0 (for A).")
    ] = None,
    frames: Annotated[
        str | None,
        typer.Option(help="Frames START:STOP:STEP of a simulation or movie (default all)."),
    ] = None,
    mode: Annotated[
        Mode,
        typer.Option(
            help="Images: two-channel (A and B in two channels), one-label (A labelled, B "
            "unlabelled tissue), sheet (tissue vs empty substrate, phase contrast / bright "
            "field), mask (binary masks, nonzero = tissue: one mask, or two for A and B), "
            "labels (a label image of cells, 0 = background, with --types); auto: mask for "
            "1-bit images, labels for integer label images, two-channel for two channels, "
            "sheet for one.",
            rich_help_panel=IMAGES,
        ),
    ] = Mode["auto"],
    channels: Annotated[
        str | None,
        typer.Option(
            metavar="A[,B[,T]]",
            help="Images: 0-based channel planes holding population A (and B; and T, a "
            "phase-contrast footprint of the tissue, in two-channel mode).",
            rich_help_panel=IMAGES,
        ),
    ] = None,
    channel_files: Annotated[
        bool | None,
        typer.Option(
            "--channel-files/--sequence",
            help="Images: each input is one channel / the inputs are successive frames "
            "(default: stacks are channels, single images are frames).",
            rich_help_panel=IMAGES,
        ),
    ] = None,
    axis: Annotated[
        Axis,
        typer.Option(
            help="Images: the interface runs along y (vertical) or x; auto: the axis along "
            "which the first traced frame's contours are single-valued (by length).",
            rich_help_panel=IMAGES,
        ),
    ] = Axis["auto"],
    roi: Annotated[
        str | None,
        typer.Option(
            metavar="X0,Y0,X1,Y1",
            help="Images: analyse only this rectangle (pixels, end exclusive).",
            rich_help_panel=IMAGES,
        ),
    ] = None,
    sigma: Annotated[
        float | None,
        typer.Option(
            help="Images: smoothing scale in pixels (Gaussian; in sheet mode the window of "
            "the local contrast). Default 1 (fluorescence), 4 (sheet); about a cell "
            "diameter for sparse sheets.",
            rich_help_panel=IMAGES,
        ),
    ] = None,
    threshold: Annotated[
        str | None,
        typer.Option(
            metavar="T[,T2]",
            help="Images: manual threshold(s) of the smoothed signal (two-channel: A,B; "
            "sheet: local contrast s/m). Default automatic.",
            rich_help_panel=IMAGES,
        ),
    ] = None,
    threshold_method: Annotated[
        ThresholdMethod,
        typer.Option(help="Images: automatic threshold.", rich_help_panel=IMAGES),
    ] = ThresholdMethod["otsu"],
    min_area: Annotated[
        float | None,
        typer.Option(
            help="Images: islands and holes smaller than this (pixels) are removed "
            "(default 0.2% of the frame, at least 64).",
            rich_help_panel=IMAGES,
        ),
    ] = None,
    interfaces: Annotated[
        str | None,
        typer.Option(
            metavar="auto|N",
            help="Images: interfaces per frame: N longest boundaries, or auto: every "
            "front that spans the field (default auto in sheet mode, 1 otherwise).",
            rich_help_panel=IMAGES,
        ),
    ] = None,
    pixel_size: Annotated[
        float | None,
        typer.Option(
            help="Images: pixel size in um (overrides the file's metadata).",
            rich_help_panel=IMAGES,
        ),
    ] = None,
    cell_size: Annotated[
        float | None,
        typer.Option(
            help="Images: output in cell lengths, sqrt of the mean cell area, given in um "
            "(or in px when no pixel size is known).",
            rich_help_panel=IMAGES,
        ),
    ] = None,
    overlay: Annotated[
        Path | None,
        typer.Option(
            metavar="PNG|MP4",
            help="Images: draw the stored profiles (strong), the traced contours (faint) "
            "and the classes over the frames; failed frames show their signal map and "
            "histogram with the threshold. Written also when every frame fails.",
            rich_help_panel=IMAGES,
        ),
    ] = None,
    psf: Annotated[
        float | None,
        typer.Option(
            metavar="PX",
            help="Images: the optics' PSF (Gaussian sigma, pixels), if known; recorded for "
            "fit cwt's default range (the edge width is measured from the frames anyway).",
            rich_help_panel=IMAGES,
        ),
    ] = None,
    mask_invert: Annotated[
        bool,
        typer.Option(
            "--mask-invert",
            help="Images, mask mode: zero is the tissue (masks are read with nonzero as "
            "tissue; 1-bit MinIsWhite TIFFs as displayed).",
            rich_help_panel=IMAGES,
        ),
    ] = False,
    gap_plot: Annotated[
        Path | None,
        typer.Option(
            metavar="PNG",
            help="Images, sheet mode: plot the gap width between two fronts against time.",
            rich_help_panel=IMAGES,
        ),
    ] = None,
    types: Annotated[
        str | None,
        typer.Option(
            metavar="TYPES",
            help="Label images (--mode labels): each cell's population, from a second image "
            "(its mean intensity per cell, thresholded) or a CSV label,type. GSD trajectories: "
            "the two particle types A,B, by typeid or name (default 0,1).",
        ),
    ] = None,
    progress: Annotated[
        bool | None, typer.Option("--progress/--no-progress", help="Progress bar on stderr.")
    ] = None,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Interface polylines from simulation snapshots, microscopy frames or traced points.

    From a Voronoi or vertex simulation: the heterotypic edges joined into the two periodic
    interfaces of each frame, with the short-edge fraction and the erf width per frame; a
    GSD (--types A,B) or cellGPU trajectory is tessellated and traced the same way.
    From microscopy frames: segmentation (--mode), the sub-pixel boundary between the two
    classes, made single-valued; frames without an interface are listed as missing.
    From traced points: one polyline per (frame, interface).
    """
    from interfacelab.cli.parsing import parse_frames, parse_roi
    from interfacelab.workflows.extract import extract_files, input_kind

    kind = input_kind(inputs)
    if types is None:
        typed = None
    elif kind == "gsd":
        typed = _particle_types(types)
    else:
        typed = Path(types)
    res = extract_files(
        inputs,
        output,
        period=period,
        units=units.value if units is not None else None,
        kt=kt,
        gamma0=gamma0,
        frames=parse_frames(frames),
        force=force,
        command_line=command_line(),
        progress=progress,
        types=typed,
        **(
            dict(
                mode=None if mode == "auto" else mode.value,
                channels=_numbers(channels, "channels", int),
                channel_files=channel_files,
                axis=axis.value,
                roi=parse_roi(roi),
                sigma=sigma,
                threshold=_numbers(threshold, "threshold"),
                threshold_method=threshold_method.value,
                min_area=min_area,
                n_interfaces=_interfaces(interfaces),
                pixel_size=pixel_size,
                cell_size=cell_size,
                overlay=overlay,
                psf=psf,
                mask_invert=mask_invert,
                gap_plot=gap_plot,
            )
            if kind == "images"
            else {"axis": axis.value}  # traced points: ROIs and XY files run along x or y
        ),
    )
    if kind == "images":
        _report_images(res, as_json)
    elif kind == "simulation":
        emit(
            res,
            as_json,
            [
                f"wrote {res['output']}: {res['frames']} frames, {res['interfaces']} interfaces "
                f"(periodic, L = {res['period']:g}), {res['points']} points in cell; "
                f"short-edge fraction {fmt(res['short_edge_fraction_mean'], 3)}",
                *_island_lines(res),
            ],
        )
        warn(res["warnings"], as_json)
    elif kind in ("gsd", "cellgpu"):
        _report_gsd(res, as_json)
    else:
        shape = f"periodic, L = {period:g}" if period is not None else "open"
        emit(
            res,
            as_json,
            [
                f"wrote {res['output']}: {res['frames']} frames, {res['interfaces']} "
                f"interfaces ({shape}), {res['points']} points in {res['units']}"
            ],
        )


def _island_lines(res: dict) -> list[str]:
    """The line on islands of cell frames (none when no frame holds one)."""
    if not res.get("frames_with_islands"):
        return []
    return [
        f"islands (cells cut off from their strip: not interfaces, not in the spectrum, "
        f"their perimeter in L_het): in {res['frames_with_islands']} of {res['frames']} "
        f"frames, up to {res['islands_max']} per frame"
    ]


def _report_gsd(res: dict, as_json: bool) -> None:
    """The lines ``extract`` prints for a GSD or cellGPU trajectory."""
    a, b = res["types"]
    ia, ib = res["type_ids"]
    gsd = res["format"] == "gsd"
    lines = [
        f"wrote {res['output']}: {res['frames']} frames, {res['interfaces']} interfaces "
        f"(periodic, L = {res['period']:g}), {res['points']} points in cell; "
        f"short-edge fraction {fmt(res['short_edge_fraction_mean'], 3)}"
        + (f"; cells of type {ia} ({a}) = 0, {ib} ({b}) = 1" if gsd else "")
        + ("; traced on the file's vertex network" if res["network"] else "")
    ]
    lines += _island_lines(res)
    if res["length_per_cell"] != 1.0:
        lines.append(
            f"lengths in cell units: 1 cell = {fmt(res['length_per_cell'], 6)} "
            f"{'GSD' if gsd else 'cellGPU'} length units (sqrt(box area / N))"
        )
    if res["time_units"] == "step":
        lines.append("time: the GSD step (the file records no time)")
    if res["missing_frames"]:
        shown = ", ".join(str(m) for m in res["missing_frames"][:10])
        lines.append(f"missing frames (not traceable): {shown}")
    emit(res, as_json, lines)
    warn(res["warnings"], as_json)


def _report_images(res: dict, as_json: bool) -> None:
    """The lines ``extract`` prints for microscopy frames."""
    missing = res["missing_frames"]
    lines = [
        f"wrote {res['output']}: {res['frames_found']} of {res['frames']} frames with an "
        f"interface ({res['mode']}, along {res['axis']}), {res['interfaces']} interfaces, "
        f"{res['points']} points in {res['units']} ({fmt(res['px_per_unit'], 4)} px per unit); "
        f"mean length {fmt(res['mean_length'], 4)} {res['units']}, "
        f"{res['overhangs_total']} overhangs"
    ]
    lines.append(
        f"edge width {fmt(res['edge_width_px'], 3)} px (median over frames; smoothing "
        f"sigma {fmt(res['sigma_px'], 3)} px"
        + (f", PSF {fmt(res['psf_px'], 3)} px)" if res["psf_px"] is not None else ")")
    )
    if res.get("cells") is not None:
        c = res["cells"]
        lines.append(
            f"cells: {fmt(c['n_cells_mean'], 4)} per frame, cell length "
            f"{fmt(c['cell_size_px'], 4)} px (sqrt of the mean area); interface edges "
            f"{c['n_interface_edges']}, short-edge fraction {fmt(c['short_edge_fraction'], 3)} "
            f"(< {c['short_edge']:g} cell); interface vertices 3/4/>=5-fold: "
            + "/".join(str(v) for v in c["junctions"])
        )
    gaps = [float(g) for g in res["gap_width"]]
    measured = [g for g in gaps if g == g]  # not NaN
    if measured:
        shown = ", ".join(fmt(g, 4) for g in gaps[:12]) + (" ..." if len(gaps) > 12 else "")
        lines.append(f"gap width ({res['gap_width_units']}) per frame: {shown}")
        if len(gaps) > 12:
            lines.append(
                f"gap width: first {fmt(measured[0], 4)}, last {fmt(measured[-1], 4)}, "
                f"min {fmt(min(measured), 4)}, max {fmt(max(measured), 4)}"
            )
    if missing:
        shown = ", ".join(str(m) for m in missing[:10]) + (" ..." if len(missing) > 10 else "")
        lines.append(f"missing frames (no interface): {shown}")
    if res["gap_plot"]:
        lines.append(f"gap plot: {res['gap_plot']}")
    if res["overlay"]:
        lines.append(f"overlay: {res['overlay']}")
    emit(res, as_json, lines)
    warn(res["warnings"], as_json)


def export(
    input: Annotated[
        Path,
        typer.Argument(
            metavar="IN.h5", help="Interfaces or spectrum file (or a simulation file, for .gsd)."
        ),
    ],
    output: Annotated[
        Path,
        typer.Option(
            "-o",
            "--output",
            help="Output CSV file; .zip / .roi: the interfaces as an ImageJ ROI set / one "
            "ROI; .gsd: a simulation's snapshots as GSD.",
        ),
    ],
    px_per_unit: Annotated[
        float | None,
        typer.Option(
            help="ROI outputs: pixels per unit of the file (default: 1 for px, else the "
            "file's px_per_unit); needed for files in cell or um without a pixel scale."
        ),
    ] = None,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Write interfaces (frame,interface,time,y,x) or the mean spectrum (q,hk2,hk2_err) as CSV.

    With -o rois.zip (or one.roi): the interfaces as ImageJ segmented-line ROIs, one per
    frame and interface on its stack position, in pixels, for Fiji and napari.

    With -o traj.gsd: the snapshots of a Voronoi or vertex simulation as a HOOMD-blue GSD
    trajectory (cells as particles with type and area), for OVITO, freud and HOOMD tools.
    """
    from interfacelab.workflows.files import export_file

    res = export_file(input, output, px_per_unit=px_per_unit, force=force)
    if res["kind"] == "rois":
        line = (
            f"wrote {res['output']}: {res['rois']} ImageJ ROIs (segmented lines) on "
            f"{res['frames']} frames, {res['points']} points "
            f"({fmt(res['px_per_unit'], 6)} px per {res['units']})"
        )
    elif res["kind"] == "gsd":
        line = (
            f"wrote {res['output']}: {res['frames']} frames of {res['particles']} cells "
            f"({res['model']} snapshots as GSD)"
        )
    else:
        line = f"wrote {res['output']}: {res['rows']} rows ({res['kind']})"
    emit(res, as_json, [line])

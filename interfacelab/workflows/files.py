"""Use cases of ``interfacelab export`` and ``interfacelab info``."""

from __future__ import annotations

from pathlib import Path

from interfacelab.errors import InputError
from interfacelab.extract.points import points_from_interfaces
from interfacelab.io.atomic import check_output
from interfacelab.io.hdf5 import read_interfaces, read_meta, read_spectrum, summarize
from interfacelab.io.imagej import ROI_SUFFIXES, write_rois
from interfacelab.io.points import write_points_csv, write_spectrum_csv
from interfacelab.validation import require_positive


def export_file(input, output, *, px_per_unit: float | None = None, force: bool = False) -> dict:
    """Interfaces, or the mean spectrum, of a file as CSV (``interfacelab export``); with an
    output ending in ``.zip`` or ``.roi``, the interfaces as ImageJ ROIs
    (:func:`export_rois`); with ``.gsd``, the snapshots as GSD (:func:`export_gsd_file`)."""

    check_output(output, force=force)
    suffix = Path(output).suffix.lower()
    if suffix in ROI_SUFFIXES:
        return export_rois(input, output, px_per_unit=px_per_unit, force=force)
    if px_per_unit is not None:
        raise InputError(
            "--px-per-unit is for ImageJ ROI outputs (.zip, .roi)", option="px_per_unit"
        )
    if suffix == ".gsd":
        return export_gsd_file(input, output, force=force)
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


def roi_scale(meta, units: str, where) -> float:
    """Pixels per unit of an interfaces file: 1 for px, else its ``px_per_unit`` parameter
    (images), else ``1 / pixel_size_um`` for um.

    Raises
    ------
    InputError
        When the file has no pixel scale (a simulation in cell units, points in um).
    """
    par = meta.parameters
    if units == "px":
        return 1.0
    if "px_per_unit" in par:
        return float(par["px_per_unit"])
    if units == "um" and "pixel_size_um" in par:
        return 1.0 / float(par["pixel_size_um"])
    raise InputError(
        f"{where}: interfaces in {units} with no pixel scale (no /parameters/px_per_unit); "
        "give --px-per-unit to write ImageJ ROIs",
        option="px_per_unit",
    )


def export_rois(input, output, *, px_per_unit: float | None = None, force: bool = False) -> dict:
    """The interfaces of ``input`` as an ImageJ ROI set (``.zip``) or one ROI (``.roi``).

    One segmented-line ROI per frame and interface, named ``f<frame>-i<interface>``, on
    stack position frame + 1, in pixels: the file's units times ``px_per_unit`` (default
    :func:`roi_scale`). See :mod:`interfacelab.io.imagej` for the coordinates.

    Returns
    -------
    dict
        ``output``, ``kind`` ("rois"), ``rois``, ``frames``, ``points``, ``px_per_unit``,
        ``units`` (of the input), ``orientation``, ``max_round_off_px``.
    """
    check_output(output, force=force)
    if px_per_unit is not None:
        px_per_unit = require_positive("px_per_unit", px_per_unit)
    meta = read_meta(input)
    if "interfaces" not in meta.groups:
        raise InputError(f"{input}: has no /interfaces; ImageJ ROIs are written from interfaces")
    data, _ = read_interfaces(input)
    scale = px_per_unit if px_per_unit is not None else roi_scale(meta, data.units, input)
    res = write_rois(output, data, px_per_unit=scale, force=force)
    return {
        "output": str(output),
        "kind": "rois",
        **res,
        "px_per_unit": scale,
        "units": data.units,
        "orientation": data.orientation,
    }


def export_gsd_file(input, output, *, force: bool = False) -> dict:
    """The snapshots of a Voronoi or vertex simulation file as a HOOMD-blue GSD trajectory
    (``interfacelab export SIM.h5 -o traj.gsd``; the layout is in docs/gsd.md).

    Cells are particles (types ``A`` = 0 and ``B`` = 1) at their centres (vertex model: the
    vertex average of each loop), with their areas; a vertex run also logs its network.
    """
    import numpy as np

    from interfacelab.extract.snapshots import cell_centres
    from interfacelab.io.gsd_files import write_gsd
    from interfacelab.io.trajectory import read_snapshots

    meta = read_meta(input)
    if "snapshots" not in meta.groups:
        raise InputError(
            f"{input}: has no /snapshots; GSD export writes the frames of a Voronoi or "
            "vertex simulation file"
        )
    snaps = read_snapshots(input)
    model = snaps.model
    if model not in ("voronoi", "vertex"):
        raise InputError(f"{input}: snapshots of model {model!r}; expected voronoi or vertex")
    n_frames = snaps.positions.shape[0]
    if n_frames == 0:
        raise InputError(f"{input}: has no frames to export")
    box = float(snaps.box)
    types = np.asarray(snaps.types, dtype=np.int64)
    steps = snaps.series.get("step", np.arange(n_frames, dtype=np.int64))
    areas, network = [], None
    if model == "vertex":
        from interfacelab.models.vertex import evaluate

        cv = np.asarray(snaps.arrays["cell_vertices"], dtype=np.int64)
        cc = np.asarray(snaps.arrays["cell_counts"], dtype=np.int64)
        centres = np.stack(
            [cell_centres(snaps.positions[f], cv[f], cc[f], box) for f in range(n_frames)]
        )
        for f in range(n_frames):
            areas.append(evaluate(snaps.positions[f], cv[f], types, box).areas)
        network = {"vertices": snaps.positions, "cell_vertices": cv, "cell_counts": cc}
    else:
        from interfacelab.models.voronoi import evaluate

        centres = snaps.positions
        for f in range(n_frames):
            areas.append(evaluate(snaps.positions[f], types, box).areas)
    write_gsd(
        output,
        centres,
        types,
        box,
        steps,
        time=snaps.series["time"],
        areas=np.stack(areas),
        network=network,
        parameters=snaps.parameters,
        force=force,
    )
    return {
        "output": str(output),
        "kind": "gsd",
        "rows": n_frames,
        "frames": n_frames,
        "particles": int(centres.shape[1]),
        "model": model,
    }


def info_file(input) -> dict:
    """Summary of any interfacelab file (``interfacelab info``)."""

    return summarize(input)

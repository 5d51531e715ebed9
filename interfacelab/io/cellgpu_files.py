"""cellGPU's Voronoi-model NetCDF trajectories (``SPVDatabaseNetCDF``), read with SciPy.

cellGPU writes its states with the legacy netCDF C++ interface, whose files are netCDF-3
classic: :class:`scipy.io.netcdf_file` reads them.  A Voronoi-model file has the
dimensions ``rec`` (unlimited: one record per saved state), ``Nv`` (cells), ``dof``
(2 Nv), ``boxdim`` (4) and ``unit`` (1), and the variables

``pos`` (rec, dof) float64
    Cell centres, interleaved ``x0, y0, x1, y1, ...``, in cellGPU's box ``[0, L)``.
``type`` (rec, Nv) int
    Cell types; cells with an external force are stored with 5 subtracted.
``BoxMatrix`` (rec, 4) float64
    ``x11, x12, x21, x22``; a square untilted box has ``x11 = x22 = L``, ``x12 = x21 = 0``.
``time`` (rec, unit) float64
    The state's time.
``means0``, ``director``, optionally ``externalForce``
    Not used here.

Vertex-model files (``AVMDatabaseNetCDF``: ``Vneighs``, ``VertexCellNeighbors``) hold the
network as neighbour lists, not as cell loops, and are refused.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from interfacelab.errors import InputError
from interfacelab.io.gsd_files import UNIT_AREA_RTOL, GsdFrames

#: Variables a cellGPU Voronoi-model file must hold.
REQUIRED = ("pos", "type", "BoxMatrix", "time")


def read_cellgpu(path, *, frames: slice | None = None) -> GsdFrames:
    """Read (a slice of) the records of a cellGPU Voronoi-model NetCDF file.

    Parameters
    ----------
    path : path-like
        A ``.nc`` file written by cellGPU's ``SPVDatabaseNetCDF``.
    frames : slice, optional
        Records to read (default all).

    Returns
    -------
    GsdFrames
        Positions in ``[0, L)`` (cell units; rescaled by ``sqrt(box area / N)`` when the mean
        cell area is not 1), cell types 0 and 1 (cellGPU's types, the external-force offset
        of 5 removed), the box, ``step`` = the record number, ``time`` from ``time``
        (``time_units`` "tau"), type names ``("0", "1")``.

    Raises
    ------
    InputError
        One line: not a netCDF-3 file, a vertex-model file, a variable missing or of the
        wrong shape, a box that is not square and untilted or that changes, cell types
        other than 0 and 1, one type only.
    """
    from scipy.io import netcdf_file

    p = Path(path)
    if not p.exists():
        raise InputError(f"{p}: no such file")
    if not p.is_file():
        raise InputError(f"{p}: not a file")
    try:
        nc = netcdf_file(str(p), "r", mmap=False)
    except (TypeError, ValueError, OSError) as exc:
        raise InputError(
            f"{p}: not a netCDF-3 file ({str(exc).splitlines()[0] if str(exc) else 'unreadable'}); "
            "extract reads cellGPU's Voronoi-model NetCDF trajectories"
        ) from None
    with nc:
        names = set(nc.variables)
        if {"Vneighs", "VertexCellNeighbors"} & names:
            raise InputError(
                f"{p}: a cellGPU vertex-model file (Vneighs, VertexCellNeighbors); extract "
                "reads cellGPU's Voronoi-model files only"
            )
        missing = [v for v in REQUIRED if v not in names]
        if missing:
            raise InputError(
                f"{p}: variable {missing[0]!r} is missing; not a cellGPU Voronoi-model file "
                f"(expected {', '.join(REQUIRED)})"
            )
        pos = np.array(nc.variables["pos"][:], dtype=np.float64)
        typ = np.array(nc.variables["type"][:])
        boxm = np.array(nc.variables["BoxMatrix"][:], dtype=np.float64)
        tm = np.array(nc.variables["time"][:], dtype=np.float64)
    n_all = pos.shape[0] if pos.ndim == 2 else 0
    if n_all == 0:
        raise InputError(f"{p}: has no records")
    n = typ.shape[1] if typ.ndim == 2 else -1
    if typ.shape != (n_all, n) or pos.shape != (n_all, 2 * n):
        raise InputError(
            f"{p}: pos must have shape (rec, 2 Nv) and type (rec, Nv); got {pos.shape} and "
            f"{typ.shape}"
        )
    if boxm.shape != (n_all, 4) or tm.reshape(n_all, -1).shape[1] != 1:
        raise InputError(f"{p}: BoxMatrix must have shape (rec, 4) and time (rec, 1)")
    idx = np.arange(n_all, dtype=np.int64)[frames if frames is not None else slice(None)]
    if idx.size == 0:
        raise InputError(f"{p}: no frames selected (the file has {n_all})")
    b = boxm[idx]
    if np.any(b[:, 1] != 0) or np.any(b[:, 2] != 0):
        raise InputError(
            f"{p}: a tilted box (BoxMatrix x12 = {b[0, 1]:g}, x21 = {b[0, 2]:g}); extract "
            "reads square boxes without tilt"
        )
    if np.any(b[:, 0] != b[:, 3]):
        raise InputError(
            f"{p}: a rectangular box (x11 = {b[0, 0]:g}, x22 = {b[0, 3]:g}); extract reads "
            "square boxes"
        )
    if np.any(b[:, 0] != b[0, 0]):
        raise InputError(f"{p}: the box changes between records; extract needs a fixed box")
    box = float(b[0, 0])
    if not (math.isfinite(box) and box > 0):
        raise InputError(f"{p}: a box of side {box:g}; it must be finite and > 0")
    positions = pos[idx].reshape(idx.size, n, 2)
    if not np.all(np.isfinite(positions)):
        raise InputError(f"{p}: pos contains NaN or infinite values")
    types = typ[idx].astype(np.int64)
    types = np.where(types < 0, types + 5, types)  # cellGPU's external-force offset
    bad = (types != 0) & (types != 1)
    if bad.any():
        raise InputError(
            f"{p}: cell type {int(types[bad][0])} found; extract reads two cell types, 0 and 1"
        )
    for k in (0, 1):
        if not np.any(types == k):
            raise InputError(f"{p}: no cell of type {k} in the records read; need two types")
    scale = 1.0
    area = box * box / n
    if abs(area - 1.0) > UNIT_AREA_RTOL:
        scale = math.sqrt(area)
        positions = positions / scale
    return GsdFrames(
        positions=positions,
        types=types,
        box=box / scale,
        scale=scale,
        step=idx.copy(),
        time=tm.reshape(n_all)[idx].copy(),
        time_units="tau",
        index=idx,
        type_names=("0", "1"),
        type_ids=(0, 1),
        network=None,
        parameters={},
        exact_positions=True,
    )

"""The interfacelab HDF5 format, version 2: names, shapes, dtypes and dimensions in one place.

``docs/format.md`` documents the same layout for people; the readers in
:mod:`interfacelab.io.hdf5` validate files against the tables below.  A dataset
entry is ``name: (dtype kind, shape)`` where the shape uses the symbols
``P`` (points), ``M`` (polylines), ``F`` (frames), ``K`` (modes), ``R``
(spectrum rows, one per polyline used) and ``W`` (time windows).

Version 2 adds HDF5 dimension scales (netCDF-4 dimensions) to every dataset, named by
the ``*_DIMS`` tables below, and stores lists of strings (spectrum verdicts,
warnings) as string datasets instead of JSON text in attributes.  Version 1 files
(no dimension scales, JSON lists) are still read.
"""

FORMAT_NAME = "interfacelab"
FORMAT_VERSION = 2

#: Root attributes every file carries.
ROOT_ATTRS = ("format", "format_version", "created", "software_version")

#: Corners stored per cell in vertex snapshots (``cell_vertices``, padded with -1); a run in
#: which a cell gets more sides stops with an error (at p0 = 4 cells have 3-12 sides).
VERTEX_LOOP_WIDTH = 24

#: Required datasets of ``/interfaces``.
INTERFACES_DATASETS = {
    "points": ("f", ("P", 2)),
    "offsets": ("i", ("M+1",)),
    "frame": ("i", ("M",)),
    "interface": ("i", ("M",)),
    "period": ("f", ("M",)),
    "time": ("f", ("F",)),
    "frame_label": ("i", ("F",)),
}
INTERFACES_ATTRS = ("orientation", "units", "time_units", "source")

#: Required datasets of ``/spectrum``.
SPECTRUM_DATASETS = {
    "q": ("f", ("K",)),
    "hk2": ("f", ("R", "K")),
    "w2": ("f", ("R",)),
    "frame": ("i", ("R",)),
    "interface": ("i", ("R",)),
    "time": ("f", ("R",)),
    "hk2_mean": ("f", ("K",)),
    "hk2_err": ("f", ("K",)),
}
#: Optional datasets of ``/spectrum`` (correlation-aware errors, equilibration, time windows);
#: checked against the required ones when present.
SPECTRUM_OPTIONAL = {
    "hk2_err_naive": ("f", ("K",)),
    "tau_int": ("f", ("K",)),
    "n_eff": ("f", ("K",)),
    "drift_z": ("f", ("K",)),
    "window_start": ("f", ("W",)),
    "window_end": ("f", ("W",)),
    "window_time": ("f", ("W",)),
    "window_frames": ("i", ("W",)),
    "window_hk2": ("f", ("W", "K")),
    "window_hk2_err": ("f", ("W", "K")),
}
SPECTRUM_ATTRS = (
    "n_points",
    "length",
    "periodic",
    "detrend",
    "units",
    "method",
    "normalisation",
    "n_interfaces",
    "t_min",
    "w2_mean",
    "w2_err",
)

NORMALISATION = "|FFT(h)_k / n|^2, k = 1..n//2, not doubled; w2 = mean(h^2)"


# --------------------------------------------------------------------------- dimensions (v2)

#: Dimension names of the datasets of ``/interfaces`` (and of ``/interfaces/frame_data``,
#: whose arrays run along ``frame_label``); ``frame_label`` is the frames' dimension
#: scale (a coordinate variable), the others are dimensions without a variable.
INTERFACES_DIMS = {
    "points": ("point", "yx"),
    "offsets": ("polyline_edge",),
    "frame": ("polyline",),
    "interface": ("polyline",),
    "period": ("polyline",),
    "time": ("frame_label",),
    "frame_label": ("frame_label",),
}
#: Dimensions of the per-frame arrays of ``/interfaces/frame_data``: frames, then (for
#: arrays not listed here) the interface number within the frame: the diagnostics of
#: simulations and images have one column per interface.  Further axes, and a second axis
#: whose length differs, are ``<name>_<axis>``.
FRAME_DATA_DIMS = {
    "threshold": ("frame_label", "signal"),
    "class_fraction": ("frame_label", "class"),
}
FRAME_DATA_DEFAULT_DIMS = ("frame_label", "interface_number")
#: Variables listed as coordinates (attribute ``coordinates``) of the data along a dimension.
INTERFACES_COORDS = {"frame_label": ("time",), "polyline": ("frame", "interface")}

#: Dimension names of the datasets of ``/spectrum``.
SPECTRUM_DIMS = {
    "q": ("mode",),
    "hk2": ("row", "mode"),
    "w2": ("row",),
    "frame": ("row",),
    "interface": ("row",),
    "time": ("row",),
    "hk2_mean": ("mode",),
    "hk2_err": ("mode",),
    "hk2_err_naive": ("mode",),
    "tau_int": ("mode",),
    "n_eff": ("mode",),
    "drift_z": ("mode",),
    "window_start": ("window",),
    "window_end": ("window",),
    "window_time": ("window",),
    "window_frames": ("window",),
    "window_hk2": ("window", "mode"),
    "window_hk2_err": ("window", "mode"),
}
SPECTRUM_COORDS = {
    "mode": ("q",),
    "row": ("frame", "interface", "time"),
    "window": ("window_start", "window_end", "window_time"),
}

#: Dimension of a list-of-strings attribute stored as a string dataset (default
#: ``<name>_item``); ``verdicts`` has one entry per mode.
TEXT_LIST_DIMS = {"verdicts": "mode", "warnings": "warning"}

#: Dimension names of the datasets of ``/snapshots``; every per-frame series runs along
#: ``frame``.  Arrays not listed get ``frame`` and ``<name>_<axis>``.
SNAPSHOT_DIMS = {
    "positions": ("frame", "cell", "xy"),
    "vertices": ("frame", "vertex", "xy"),
    "cell_vertices": ("frame", "cell", "corner"),
    "cell_counts": ("frame", "cell"),
    "types": ("cell",),
}
SNAPSHOT_COORDS = {"frame": ("time", "step"), "cell": ("types",)}

#: Dimension names of the checkpointed arrays (``/checkpoint/slot0``, ``slot1``; the
#: scales live in ``/checkpoint``); ``velocities`` takes the dimensions of the positions
#: (``positions`` or ``vertices``) beside it.
CHECKPOINT_DIMS = {
    "positions": ("cell", "xy"),
    "vertices": ("vertex", "xy"),
    "triangles": ("triangle", "triangle_corner"),
    "tri_nbr": ("triangle", "triangle_corner"),
    "vertex_vertices": ("vertex", "vertex_neighbour"),
    "vertex_cells": ("vertex", "vertex_neighbour"),
    "cell_vertices": ("cell", "corner"),
    "cell_counts": ("cell",),
    "scalars": ("scalar",),
    "counters": ("counter",),
    "slot_step": ("slot",),
}

#: Dimensions whose scale holds labels (a string coordinate variable); the label lists of
#: ``scalar`` and ``counter`` are the checkpoint's ``CHECKPOINT_SCALARS`` and
#: ``CHECKPOINT_COUNTERS``.
AXIS_LABELS = {"xy": ("x", "y"), "yx": ("y", "x"), "class": ("empty", "A", "B")}

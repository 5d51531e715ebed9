"""The interfacelab HDF5 format, version 1: names, shapes and dtypes in one place.

``docs/format.md`` documents the same layout for people; the readers in
:mod:`interfacelab.io.hdf5` validate files against the tables below.  A dataset
entry is ``name: (dtype kind, shape)`` where the shape uses the symbols
``P`` (points), ``M`` (polylines), ``F`` (frames), ``K`` (modes) and ``R``
(spectrum rows, one per polyline used).
"""

FORMAT_NAME = "interfacelab"
FORMAT_VERSION = 1

#: Root attributes every file carries.
ROOT_ATTRS = ("format", "format_version", "created", "software_version")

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

"""Read, write and validate interfacelab HDF5 files (format version 2; version 1 is read).

Every reader checks the file before it returns anything and raises
:class:`~interfacelab.errors.InputError` with a message that names the file, the
dataset and what is wrong.  Every writer writes to a temporary file and renames
it into place (:mod:`interfacelab.io.atomic`), so no half-written file is left.

Every dataset written carries HDF5 dimension scales named as in
:mod:`interfacelab.io.schema` (``*_DIMS``), so netCDF-4 readers (h5netcdf, xarray)
see named dimensions and coordinates; a list of strings given as an attribute is
stored as a string dataset of that name (:func:`write_attrs`, :func:`read_attrs`).

Layout (see ``docs/format.md``)::

    /                 attrs format="interfacelab", format_version=2, created, software_version
    /provenance       attrs command_line, package_version, created, seed, inputs, ...
    /parameters       attrs: model and analysis parameters (kt, gamma0, potential, ...)
    /interfaces       ragged polylines: points, offsets, frame, interface, period, time, ...
    /spectrum         per-polyline |h_k|^2 and w^2, means and errors
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from interfacelab._version import __version__
from interfacelab.data import ORIENTATIONS, InterfaceData
from interfacelab.errors import InputError
from interfacelab.io import schema
from interfacelab.io.atomic import atomic_path

# --------------------------------------------------------------------------- helpers


def now_iso() -> str:
    """Current UTC time, ISO 8601 with seconds."""
    return _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat()


def make_provenance(command_line: str | None = None, *, seed: int | None = None, inputs=()) -> dict:
    """Provenance attributes for a new file."""
    import platform
    import sys

    prov = {
        "command_line": command_line if command_line is not None else " ".join(sys.argv),
        "package_version": __version__,
        "created": now_iso(),
        "python_version": platform.python_version(),
        "numpy_version": np.__version__,
        "inputs": json.dumps([str(p) for p in inputs]),
    }
    if seed is not None:
        prov["seed"] = int(seed)
    return prov


def _to_attr(value: Any) -> Any:
    if isinstance(value, (bool, np.bool_)):
        return np.bool_(value)
    if isinstance(value, (int, np.integer)):
        return np.int64(value)
    if isinstance(value, (float, np.floating)):
        return np.float64(value)
    if isinstance(value, str):
        return value
    if isinstance(value, (list, tuple)):
        items = list(value)
        numeric = all(
            isinstance(v, (int, float, np.integer, np.floating))
            and not isinstance(v, (bool, np.bool_))
            for v in items
        )
        if items and numeric:  # numbers as an array attribute: read back as a list
            ints = all(isinstance(v, (int, np.integer)) for v in items)
            return np.asarray(items, dtype=np.int64 if ints else np.float64)
        return json.dumps(items)
    raise TypeError(f"cannot store attribute of type {type(value).__name__}")


def from_attr(value: Any) -> Any:
    """An HDF5 attribute value as a Python value (str, bool, int, float, list)."""
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def _is_text_list(value: Any) -> bool:
    return isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value)


def write_attrs(obj, attrs: dict) -> None:
    """Write ``attrs`` (None values skipped) as attributes of group or dataset ``obj``.

    A list of strings given for a group is stored as a string dataset of that name along
    its own dimension (``schema.TEXT_LIST_DIMS``), which netCDF readers show as a
    variable; other lists of numbers become array attributes.  :func:`read_attrs` gives
    both back as lists.
    """
    import h5py

    for key, value in attrs.items():
        if value is None:
            continue
        if _is_text_list(value) and isinstance(obj, h5py.Group) and key not in obj:
            _write_text_list(obj, key, [str(v) for v in value])
        else:
            obj.attrs[key] = _to_attr(value)


def _write_text_list(group, key: str, items: list[str]) -> None:
    import h5py

    ds = group.create_dataset(
        key, shape=(len(items),), dtype=h5py.string_dtype(), data=items if items else None
    )
    dim = schema.TEXT_LIST_DIMS.get(key, f"{key}_item")
    scale = group.get(dim)
    if scale is not None and (scale.shape[0] != len(items) or not scale.is_scale):
        dim = f"{key}_item"
    attach_dimensions(ds, (dim,), group)


def _json_text_list(value: Any) -> Any:
    """A list of strings that version 1 stored as JSON text, decoded; else ``value``."""
    if not (isinstance(value, str) and value.startswith("[") and value.endswith("]")):
        return value
    try:
        items = json.loads(value)
    except ValueError:
        return value
    return items if isinstance(items, list) and _is_text_list(items) else value


def read_attrs(obj) -> dict:
    """The attributes of group or dataset ``obj`` as Python values, lists of strings
    included (string datasets of a group that are not dimension scales; JSON text in a
    version 1 file)."""
    import h5py

    out = {k: from_attr(v) for k, v in obj.attrs.items()}
    if not isinstance(obj, h5py.Group):
        return out
    out.pop("coordinates", None)  # written by set_coordinates
    version = from_attr(obj.file.attrs.get("format_version"))
    if isinstance(version, int) and version < 2 and obj.name != "/provenance":
        # version 1 stored lists of strings as JSON text (`inputs` of /provenance is
        # JSON text in every version)
        out = {k: _json_text_list(v) for k, v in out.items()}
    for key, ds in obj.items():
        if (
            isinstance(ds, h5py.Dataset)
            and ds.ndim == 1
            and h5py.check_string_dtype(ds.dtype) is not None
            and not ds.is_scale
        ):
            out[key] = [v.decode("utf-8") if isinstance(v, bytes) else str(v) for v in ds[...]]
    return out


# --------------------------------------------------------------------------- dimensions

#: ``NAME`` of a netCDF-4 dimension that has no variable (how netCDF-C and h5netcdf
#: tell a bare dimension from a coordinate variable).
NOT_A_VARIABLE = "This is a netCDF dimension but not a netCDF variable."


def dimension(group, name: str, size: int, *, resizable: bool = False, labels=None):
    """The dimension scale ``name`` of ``group``, created when missing.

    A new one holds ``labels`` (a string coordinate variable) when given, else nothing
    (a bare netCDF dimension: no storage is allocated).  A resizable one can grow, for
    datasets that grow along it.

    Raises
    ------
    ValueError
        If ``group`` holds ``name`` with another length, or as a dataset that is not a
        dimension scale.
    """
    import h5py

    if name in group:
        ds = group[name]
        if not isinstance(ds, h5py.Dataset) or not ds.is_scale or ds.shape[0] != size:
            raise ValueError(f"{group.name}/{name} is not a dimension of length {size}")
        return ds
    if labels is not None:
        ds = group.create_dataset(name, data=list(labels), dtype=h5py.string_dtype())
        ds.make_scale(name)
        return ds
    kw = {"maxshape": (None,), "chunks": (1024,)} if resizable else {}
    ds = group.create_dataset(name, shape=(size,), dtype=np.float32, **kw)
    ds.make_scale(f"{NOT_A_VARIABLE}{size:10d}")
    return ds


def attach_dimensions(ds, dims, scales=None) -> None:
    """Attach the dimension scales named ``dims`` (one per axis) to dataset ``ds``.

    The scales live in group ``scales`` (default: the dataset's own group), created there
    when missing (:func:`dimension`; resizable where ``ds`` can grow along that axis,
    labelled as ``schema.AXIS_LABELS`` says).  An axis whose named dimension already has
    another length gets the dimension ``<dataset>_<axis>`` instead.
    """
    group = ds.parent if scales is None else scales
    base = ds.name.rsplit("/", 1)[-1]
    for axis, name in enumerate(dims):
        n = int(ds.shape[axis])
        grows = ds.maxshape is not None and ds.maxshape[axis] is None
        labels = schema.AXIS_LABELS.get(name)
        if name == base and ds.parent == group:  # a coordinate variable: its own scale
            if not ds.is_scale:
                ds.make_scale(name)
            continue
        else:
            try:
                scale = dimension(group, name, n, resizable=grows, labels=labels)
            except ValueError:
                scale = dimension(group, f"{base}_{axis}", n, resizable=grows)
        ds.dims[axis].attach_scale(scale)


def set_coordinates(group, coords: dict) -> None:
    """Name, in attribute ``coordinates`` of each data variable of ``group``, the
    variables of ``group`` that ``coords`` lists for its dimensions (CF convention;
    xarray makes them coordinates)."""
    import h5py

    listed = {c for names in coords.values() for c in names}
    used: set[str] = set()
    for key, ds in group.items():
        if not isinstance(ds, h5py.Dataset) or ds.is_scale or key in listed:
            continue
        dims = [d[0].name.rsplit("/", 1)[-1] for d in ds.dims if len(d)]
        names = [c for d in dims for c in coords.get(d, ()) if c in group and c != key]
        if names:
            ds.attrs["coordinates"] = " ".join(dict.fromkeys(names))
            used.update(names)
    # coordinates no variable names (the frame times of /interfaces) go in the group's
    # own attribute `coordinates`, as xarray writes them; read_attrs leaves it out
    rest = [c for names in coords.values() for c in names if c in group and c not in used]
    if rest:
        group.attrs["coordinates"] = " ".join(dict.fromkeys(rest))


# --------------------------------------------------------------------------- opening


@contextlib.contextmanager
def _in_memory(h5py, path: Path):
    """An HDF5 file built in memory and written to ``path`` in one plain write on success.

    The HDF5 library handles a full disk badly (errors at every later call, then a crash
    when its objects are freed); a file built in memory and written with one ``write``
    turns a full disk into one :class:`OSError`, which :func:`atomic_path` reports.
    """
    f = h5py.File(path.name, "w", driver="core", backing_store=False)
    try:
        yield f
        f.flush()
        image = f.id.get_file_image()
    finally:
        f.close()
    from interfacelab.errors import DiskFullError
    from interfacelab.limits import DISK_MARGIN, disk_full_message, free_space

    have = free_space(path)
    if have < len(image) + DISK_MARGIN:
        target = path.with_name(path.name.split(".tmp-")[0].removeprefix("."))
        raise DiskFullError(
            disk_full_message(target, len(image) + DISK_MARGIN - have, written=path)
        )
    with open(path, "wb") as fh:
        fh.write(image)


def _open_read(h5py, p: Path):
    """Open ``p`` read-only; a file being written in SWMR mode (or left marked "open for
    write" by a writer that was killed, or cut short by a full disk) is opened as an SWMR
    reader."""
    try:
        return h5py.File(p, "r")
    except OSError as e:
        text = str(e)
    # being written in SWMR mode, or left so by a writer that was killed or ran out of space
    try:
        return h5py.File(p, "r", swmr=True)
    except OSError:
        pass
    if "already open for write" in text or "unable to lock" in text.lower():
        from interfacelab.io.lock import busy_message, writer_pid

        pid = writer_pid(p)
        if pid is not None:
            raise InputError(
                busy_message(p, pid) + "; it can be read once the run has started"
            ) from None
    if "Permission denied" in text or "errno = 13" in text:
        raise InputError(f"{p}: cannot read it (permission denied)") from None
    raise InputError(f"{p}: not an HDF5 file (or it is damaged)") from None


def open_checked(path: str | os.PathLike):
    """Open an interfacelab file read-only after checking it is one we can read.

    Raises
    ------
    InputError
        Not a file, not HDF5, another format, or a newer ``format_version``.
    """
    import h5py

    p = Path(path)
    if not p.exists():
        raise InputError(f"{p}: no such file")
    if not p.is_file():
        raise InputError(f"{p}: not a file")
    f = _open_read(h5py, p)
    fmt = from_attr(f.attrs.get("format"))
    if fmt != schema.FORMAT_NAME:
        f.close()
        what = "has no root attribute `format`" if fmt is None else f"has format {fmt!r}"
        raise InputError(f"{p}: not an interfacelab file ({what})")
    version = from_attr(f.attrs.get("format_version"))
    if not isinstance(version, int):
        f.close()
        raise InputError(f"{p}: root attribute `format_version` is missing or not an integer")
    if version > schema.FORMAT_VERSION:
        f.close()
        raise InputError(
            f"{p}: format_version {version} is newer than this interfacelab reads "
            f"({schema.FORMAT_VERSION}); upgrade interfacelab"
        )
    if version < 1:
        f.close()
        raise InputError(f"{p}: format_version {version} is not valid")
    return f


def _check_group(f, path: Path, group: str, datasets: dict, attrs: tuple) -> dict[str, int]:
    """Check required datasets, dtypes and consistent shapes; return symbol sizes."""
    if group not in f:
        raise InputError(f"{path}: group /{group} is missing")
    g = f[group]
    sizes: dict[str, int] = {}
    for name, (kind, shape) in datasets.items():
        full = f"/{group}/{name}"
        if name not in g:
            raise InputError(f"{path}: dataset {full} is missing")
        ds = g[name]
        if not hasattr(ds, "shape"):
            raise InputError(f"{path}: {full} is not a dataset")
        if ds.dtype.kind not in (kind, "u" if kind == "i" else kind):
            want = "floating-point" if kind == "f" else "integer"
            raise InputError(f"{path}: dataset {full} must be {want}; got dtype {ds.dtype}")
        if len(ds.shape) != len(shape):
            raise InputError(
                f"{path}: dataset {full} must have {len(shape)} dimension(s); got shape {ds.shape}"
            )
        for sym, n in zip(shape, ds.shape, strict=True):
            if isinstance(sym, int):
                if n != sym:
                    raise InputError(
                        f"{path}: dataset {full} has shape {ds.shape}; expected {shape}"
                    )
                continue
            base, plus = (sym[:-2], 1) if sym.endswith("+1") else (sym, 0)
            want = sizes.get(base)
            if want is None:
                sizes[base] = n - plus
            elif n != want + plus:
                raise InputError(
                    f"{path}: dataset {full} has shape {ds.shape}, inconsistent with "
                    f"{base} = {want} from the other datasets of /{group}"
                )
    for a in attrs:
        if a not in g.attrs:
            raise InputError(f"{path}: attribute `{a}` of /{group} is missing")
    return sizes


# --------------------------------------------------------------------------- metadata


@dataclass(frozen=True)
class FileMeta:
    """Root attributes, provenance and parameters of a file."""

    path: Path
    format_version: int
    groups: tuple[str, ...]
    root: dict = field(default_factory=dict)
    provenance: dict = field(default_factory=dict)
    parameters: dict = field(default_factory=dict)


def _meta(f, path: Path) -> FileMeta:
    return FileMeta(
        path=path,
        format_version=int(from_attr(f.attrs["format_version"])),
        groups=tuple(sorted(k for k in f.keys())),
        root=read_attrs(f),
        provenance=read_attrs(f["provenance"]) if "provenance" in f else {},
        parameters=read_attrs(f["parameters"]) if "parameters" in f else {},
    )


def read_meta(path: str | os.PathLike) -> FileMeta:
    """Validate the root of ``path`` and return its metadata."""
    p = Path(path)
    with open_checked(p) as f:
        return _meta(f, p)


def write_root(f, provenance: dict | None, parameters: dict | None) -> None:
    """Root attributes (format, version, creation time) and the ``/provenance`` and
    ``/parameters`` groups of a new file."""
    f.attrs["format"] = schema.FORMAT_NAME
    f.attrs["format_version"] = np.int64(schema.FORMAT_VERSION)
    f.attrs["created"] = now_iso()
    f.attrs["software_version"] = f"interfacelab {__version__}"
    write_attrs(f.create_group("provenance"), provenance or make_provenance())
    write_attrs(f.create_group("parameters"), parameters or {})


# --------------------------------------------------------------------------- interfaces


def _write_interfaces_group(f, data: InterfaceData) -> None:
    g = f.create_group("interfaces")
    n = max(1, data.n_points)
    g.create_dataset(
        "points",
        data=np.asarray(data.points, dtype=np.float64).reshape(-1, 2),
        chunks=(min(n, 65536), 2),
        maxshape=(None, 2),
        compression="gzip",
        compression_opts=4,
        shuffle=True,
    )
    for name, arr, dtype in (
        ("offsets", data.offsets, np.int64),
        ("frame", data.frame, np.int64),
        ("interface", data.interface, np.int64),
        ("period", data.period, np.float64),
        ("time", data.time, np.float64),
        ("frame_label", data.frame_label, np.int64),
    ):
        a = np.asarray(arr, dtype=dtype)
        g.create_dataset(name, data=a, chunks=(max(1, min(a.size, 65536)),), maxshape=(None,))
    for name in ("frame_label", *(k for k in schema.INTERFACES_DIMS if k != "frame_label")):
        attach_dimensions(g[name], schema.INTERFACES_DIMS[name])
    write_attrs(
        g,
        {
            "orientation": data.orientation,
            "units": data.units,
            "time_units": data.time_units,
            "source": data.source,
            "n_frames": data.n_frames,
            "n_polylines": data.n_polylines,
            **data.extra,
        },
    )
    if data.frame_data:
        fd = g.create_group("frame_data")
        for name, arr in data.frame_data.items():
            ds = fd.create_dataset(name, data=np.asarray(arr))
            dims = schema.FRAME_DATA_DIMS.get(name, schema.FRAME_DATA_DEFAULT_DIMS)[: ds.ndim]
            dims += tuple(f"{name}_{axis}" for axis in range(len(dims), ds.ndim))
            attach_dimensions(ds, dims, g)
    set_coordinates(g, schema.INTERFACES_COORDS)


def write_interfaces(
    path: str | os.PathLike,
    data: InterfaceData,
    *,
    provenance: dict | None = None,
    parameters: dict | None = None,
    force: bool = False,
) -> Path:
    """Write an interfaces file atomically; refuse to overwrite unless ``force``."""
    import h5py

    validate_interface_arrays(data, where="interfaces to write")
    with atomic_path(path, force=force) as tmp, _in_memory(h5py, tmp) as f:
        write_root(f, provenance, parameters)
        _write_interfaces_group(f, data)
    return Path(path)


def validate_interface_arrays(data: InterfaceData, *, where: str) -> None:
    """Check the internal consistency of ragged interface arrays.

    Raises
    ------
    InputError
        Naming ``where`` (a file and dataset, usually) and the problem.
    """
    pts, off = data.points, data.offsets
    m, nf = data.n_polylines, data.n_frames
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InputError(f"{where}: points must have shape (P, 2); got {pts.shape}")
    if off.size < 1 or off[0] != 0 or off[-1] != pts.shape[0] or np.any(np.diff(off) < 0):
        raise InputError(
            f"{where}: offsets must rise from 0 to the number of points ({pts.shape[0]})"
        )
    bad = ~np.isfinite(pts)
    if bad.any():
        first = int(np.argmax(bad.any(axis=1)))
        poly = int(np.searchsorted(off, first, side="right") - 1)
        raise InputError(
            f"{where}: points contain NaN or infinite coordinates "
            f"(point {first}, in polyline {poly})"
        )
    if m and (data.frame.min() < 0 or data.frame.max() >= nf):
        raise InputError(f"{where}: frame indices must lie in 0..{nf - 1}")
    counts = np.diff(off)
    if m and counts.min() < 4:
        i = int(np.argmin(counts))
        raise InputError(
            f"{where}: polyline {i} (frame {int(data.frame_label[data.frame[i]])}, "
            f"interface {int(data.interface[i])}) has {int(counts[i])} points; "
            "at least 4 are needed"
        )
    per = data.period
    if np.any(np.isfinite(per) & (per <= 0)) or np.any(np.isinf(per)):
        raise InputError(f"{where}: periods must be > 0 (or NaN for open interfaces)")
    for name, arr in data.frame_data.items():
        if np.shape(arr)[:1] != (nf,):
            raise InputError(
                f"{where}: frame_data/{name} must have one row per frame ({nf}); "
                f"got shape {np.shape(arr)}"
            )
    if data.orientation not in ORIENTATIONS:
        raise InputError(f"{where}: orientation must be one of {ORIENTATIONS}")


def read_interfaces(path: str | os.PathLike) -> tuple[InterfaceData, FileMeta]:
    """Read and validate the ``/interfaces`` group of ``path``."""
    p = Path(path)
    with open_checked(p) as f:
        _check_group(f, p, "interfaces", schema.INTERFACES_DATASETS, schema.INTERFACES_ATTRS)
        g = f["interfaces"]
        attrs = read_attrs(g)
        extra = {
            k: v
            for k, v in attrs.items()
            if k not in schema.INTERFACES_ATTRS and k not in ("n_frames", "n_polylines")
        }
        data = InterfaceData(
            points=g["points"][...].astype(np.float64),
            offsets=g["offsets"][...].astype(np.int64),
            frame=g["frame"][...].astype(np.int64),
            interface=g["interface"][...].astype(np.int64),
            period=g["period"][...].astype(np.float64),
            time=g["time"][...].astype(np.float64),
            frame_label=g["frame_label"][...].astype(np.int64),
            orientation=str(attrs["orientation"]),
            units=str(attrs["units"]),
            time_units=str(attrs["time_units"]),
            source=str(attrs["source"]),
            extra=extra,
            frame_data={k: v[...] for k, v in g["frame_data"].items()} if "frame_data" in g else {},
        )
        meta = _meta(f, p)
    validate_interface_arrays(data, where=f"{p}: /interfaces")
    return data, meta


# --------------------------------------------------------------------------- spectrum


@dataclass(frozen=True)
class SpectrumData:
    """Contents of a ``/spectrum`` group.

    ``hk2`` holds one row per polyline used, ``|h_k|^2`` for k = 1..n//2 (paper
    eq. 3 normalisation, not doubled); ``hk2_mean`` and ``hk2_err`` are the
    mean over rows and its standard error.  ``extra`` holds the optional datasets of
    ``schema.SPECTRUM_OPTIONAL`` (correlation times, time windows), when present.
    ``attrs`` holds the group's attributes; ``attrs["verdicts"]`` (one per mode) and
    ``attrs["warnings"]`` are lists of str, stored as string datasets (JSON text in a
    version 1 file).
    """

    q: np.ndarray
    hk2: np.ndarray
    w2: np.ndarray
    frame: np.ndarray
    interface: np.ndarray
    time: np.ndarray
    hk2_mean: np.ndarray
    hk2_err: np.ndarray
    attrs: dict
    meta: FileMeta | None = None
    extra: dict = field(default_factory=dict)

    @property
    def length(self) -> float:
        return float(self.attrs["length"])


def write_spectrum(
    path: str | os.PathLike,
    spec: SpectrumData,
    *,
    provenance: dict | None = None,
    parameters: dict | None = None,
    force: bool = False,
) -> Path:
    """Write a spectrum file atomically; refuse to overwrite unless ``force``."""
    import h5py

    with atomic_path(path, force=force) as tmp, _in_memory(h5py, tmp) as f:
        write_root(f, provenance, parameters)
        g = f.create_group("spectrum")
        for name in schema.SPECTRUM_DATASETS:
            arr = np.asarray(getattr(spec, name))
            kw = {"compression": "gzip", "shuffle": True} if arr.size > 4096 else {}
            g.create_dataset(name, data=arr, **kw)
        for name, arr in spec.extra.items():
            if name not in schema.SPECTRUM_OPTIONAL:
                raise ValueError(f"unknown optional spectrum dataset {name!r}")
            arr = np.asarray(arr)
            kw = {"compression": "gzip", "shuffle": True} if arr.size > 4096 else {}
            g.create_dataset(name, data=arr, **kw)
        for name in (*schema.SPECTRUM_DATASETS, *spec.extra):
            attach_dimensions(g[name], schema.SPECTRUM_DIMS[name])
        write_attrs(g, spec.attrs)  # verdicts and warnings become string datasets
        set_coordinates(g, schema.SPECTRUM_COORDS)
    return Path(path)


def read_spectrum(path: str | os.PathLike) -> SpectrumData:
    """Read and validate the ``/spectrum`` group of ``path``."""
    p = Path(path)
    with open_checked(p) as f:
        _check_group(f, p, "spectrum", schema.SPECTRUM_DATASETS, schema.SPECTRUM_ATTRS)
        g = f["spectrum"]
        arrays = {name: g[name][...] for name in schema.SPECTRUM_DATASETS}
        present = {k: v for k, v in schema.SPECTRUM_OPTIONAL.items() if k in g}
        if present:
            _check_group(f, p, "spectrum", {**schema.SPECTRUM_DATASETS, **present}, ())
        extra = {name: g[name][...] for name in present}
        attrs = read_attrs(g)
        meta = _meta(f, p)
    for name in ("q", "hk2_mean"):
        if not np.all(np.isfinite(arrays[name])):
            raise InputError(f"{p}: dataset /spectrum/{name} contains NaN or infinite values")
    if np.any(arrays["q"] <= 0):
        raise InputError(f"{p}: dataset /spectrum/q must be > 0")
    return SpectrumData(**arrays, attrs=attrs, meta=meta, extra=extra)


# --------------------------------------------------------------------------- summary


def summarize(path: str | os.PathLike) -> dict:
    """A JSON-ready summary of any interfacelab file (``interfacelab info``)."""
    p = Path(path)
    with open_checked(p) as f:
        meta = _meta(f, p)
        out: dict[str, Any] = {
            "file": str(p),
            "format_version": meta.format_version,
            "groups": list(meta.groups),
            "frames": 0,
            "created": meta.root.get("created"),
            "software_version": meta.root.get("software_version"),
            "provenance": meta.provenance,
            "parameters": meta.parameters,
        }
        if "interfaces" in f:
            _check_group(f, p, "interfaces", schema.INTERFACES_DATASETS, schema.INTERFACES_ATTRS)
            g = f["interfaces"]
            period = g["period"][...]
            counts = np.diff(g["offsets"][...])
            time = g["time"][...]
            finite = period[np.isfinite(period)]
            out["frames"] = int(time.size)
            out["interfaces"] = {
                "polylines": int(counts.size),
                "points": int(g["points"].shape[0]),
                "points_per_polyline": [int(counts.min()), int(counts.max())]
                if counts.size
                else [0, 0],
                "periodic": int(finite.size),
                "open": int(period.size - finite.size),
                "periods": sorted({float(x) for x in np.unique(finite)})[:8],
                "time_range": [float(time.min()), float(time.max())] if time.size else None,
                **read_attrs(g),
            }
            fd = g.get("frame_data")
            if fd is not None and "found" in fd:
                found = fd["found"][...].astype(bool)
                labels = g["frame_label"][...]
                out["interfaces"]["frames_found"] = int(found.sum())
                out["interfaces"]["missing_frames"] = [int(v) for v in labels[~found]]
        if "snapshots" in f and "time" in f["snapshots"]:
            from interfacelab.io.snapshot_frames import readable_frames

            g = f["snapshots"]
            n_frames, notes = readable_frames(g, f, p)
            step = g["step"][:n_frames] if "step" in g else np.zeros(0)
            out["frames"] = max(out["frames"], n_frames)
            out["warnings"] = out.get("warnings", []) + notes
            out["snapshots"] = {
                "frames": n_frames,
                "n_cells": int(g["types"].shape[0]) if "types" in g else None,
                "steps": [int(step.min()), int(step.max())] if step.size else None,
                "resumable": "checkpoint" in f,
                **read_attrs(g),
            }
        if "spectrum" in f:
            _check_group(f, p, "spectrum", schema.SPECTRUM_DATASETS, schema.SPECTRUM_ATTRS)
            g = f["spectrum"]
            attrs = read_attrs(g)
            out["frames"] = max(out["frames"], int(np.unique(g["frame"][...]).size))
            out["spectrum"] = {
                "modes": int(g["q"].shape[0]),
                "rows": int(g["hk2"].shape[0]),
                **attrs,
            }
    return out

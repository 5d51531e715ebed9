"""Traced interface points as text and NumPy files, and ImageJ ROIs.

Formats read (one row per point, as people export from Fiji or a notebook):

* CSV with a header naming the columns ``frame,interface,y,x`` in any order and an
  optional ``time`` column; other columns are ignored (a *table*).
* Fiji's XY coordinates (an *XY file*): a CSV with columns ``X`` and ``Y`` (or ``x``,
  ``y``; other columns, such as a row-number column, are ignored), or the two-column
  tab-separated text without header of File > Save As > XY Coordinates. One interface,
  in image coordinates (x the column, y the row); its frame is given by the caller.
* ImageJ ROIs (``.roi``, RoiSet ``.zip``; :mod:`interfacelab.io.imagej`): frames from the
  ROIs' positions, pixels, image coordinates.
* ``.npz`` with 1-D arrays ``frame``, ``interface``, ``y``, ``x`` and optionally ``time``.
* ``.npy``: a structured array with those fields, or a plain (P, 4) or (P, 5) array
  with the columns in the order ``frame, interface, y, x[, time]``.

CSV and text files may be comma- or tab-separated (the first line decides).

Writers: :func:`write_points_csv` (``frame,interface,time,y,x``) and
:func:`write_spectrum_csv` (``q,hk2,hk2_err``), both with 17 significant digits so
that numbers survive the round trip exactly.
"""

from __future__ import annotations

import csv
import itertools
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from interfacelab.errors import InputError
from interfacelab.io.atomic import atomic_path

REQUIRED = ("frame", "interface", "y", "x")
OPTIONAL = ("time",)
POINT_SUFFIXES = (".csv", ".txt", ".npy", ".npz", ".roi", ".zip")
#: The layouts of :class:`TracedPoints`.
LAYOUTS = ("table", "xy", "imagej")


@dataclass(frozen=True)
class TracedPoints:
    """Traced points read from one file.

    Attributes
    ----------
    columns : dict of (P,) float64 ndarray
        ``frame``, ``interface``, ``y``, ``x`` (and ``time`` when the file has one).
    layout : {"table", "xy", "imagej"}
        ``"table"``: frame, interface, y, x as the file numbers and names them (``y`` the
        coordinate along the interface); ``"xy"``: a Fiji XY file, one interface whose
        frame the caller assigns (``frame`` and ``interface`` are 0 here); ``"imagej"``: ROIs,
        frames from their positions, in pixels. For ``"xy"`` and ``"imagej"`` ``x`` is the
        image column and ``y`` the row.
    """

    columns: dict
    layout: str

    @property
    def image_coordinates(self) -> bool:
        """True when ``x`` and ``y`` are the image's column and row (XY files, ROIs)."""
        return self.layout != "table"


def read_points(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read traced points; return columns ``frame``, ``interface``, ``y``, ``x`` (+ ``time``).

    See :func:`read_traced_points`, which also says the file's layout.
    """
    return read_traced_points(path).columns


def read_traced_points(path: str | os.PathLike) -> TracedPoints:
    """Read traced points in any of the formats of this module.

    Raises
    ------
    InputError
        Naming the file (and line or column) for a missing column, a value that is
        not a number, a non-integer frame or interface number, an empty table, or a ROI
        that is not a line.
    """
    p = Path(path)
    if not p.exists():
        raise InputError(f"{p}: no such file")
    if not p.is_file():
        raise InputError(f"{p}: not a file")
    suffix = p.suffix.lower()
    layout = "table"
    if suffix in (".csv", ".txt"):
        cols, layout = _read_csv(p)
    elif suffix == ".npz":
        cols = _read_npz(p)
    elif suffix == ".npy":
        cols = _read_npy(p)
    elif suffix in (".roi", ".zip"):
        from interfacelab.io.imagej import read_roi_points

        cols, layout = read_roi_points(p), "imagej"
    else:
        raise InputError(
            f"{p}: unknown points format {suffix!r} (expected .csv, .txt, .npy, .npz, .roi or .zip)"
        )
    return TracedPoints(_check_columns(p, cols), layout)


def _read_csv(p: Path) -> tuple[dict[str, np.ndarray], str]:
    try:
        fh = open(p, newline="", encoding="utf-8-sig")  # noqa: SIM115
    except OSError as e:
        raise InputError(f"{p}: cannot read ({e.strerror})") from None
    with fh:
        try:
            # Comment lines become empty rows, so that line numbers stay those of the file.
            lines = ["\n" if ln.lstrip().startswith("#") else ln for ln in fh]
        except UnicodeDecodeError:
            raise InputError(f"{p}: not a CSV text file") from None
    first = next((ln for ln in lines if ln.strip()), "")
    delimiter = "\t" if "\t" in first and "," not in first else ","
    reader = csv.reader(lines, delimiter=delimiter)
    try:
        header = next(reader)
        while not any(cell.strip() for cell in header):
            header = next(reader)
    except StopIteration:
        raise InputError(f"{p}: empty file (expected a header frame,interface,y,x)") from None
    except csv.Error:
        raise InputError(f"{p}: not a CSV text file") from None
    names = [h.strip().lower() for h in header]
    layout = "table"
    pending: list[tuple[int, list[str]]] = []
    if len(names) == 2 and all(_is_number(h) for h in names):
        # File > Save As > XY Coordinates: two columns, no header
        idx, layout = {"x": 0, "y": 1}, "xy"
        pending = [(reader.line_num, header)]
    elif "x" in names and "y" in names and "frame" not in names and "interface" not in names:
        idx, layout = {"x": names.index("x"), "y": names.index("y")}, "xy"
    else:
        missing = [c for c in REQUIRED if c not in names]
        if missing:
            raise InputError(
                f"{p}: missing column(s) {', '.join(missing)} in header "
                f"{','.join(header)!r} (need frame,interface,y,x, time optional; or X,Y "
                "for a Fiji XY file)"
            )
        idx = {c: names.index(c) for c in REQUIRED + OPTIONAL if c in names}
    values: dict[str, list[float]] = {c: [] for c in idx}
    try:
        rows = ((reader.line_num, row) for row in reader)
        for line, row in itertools.chain(pending, rows):
            if not row or all(not cell.strip() for cell in row):
                continue
            for c, j in idx.items():
                if j >= len(row):
                    raise InputError(f"{p}: line {line}: column `{c}` is missing")
                cell = row[j].strip()
                try:
                    values[c].append(float(cell))
                except ValueError:
                    raise InputError(
                        f"{p}: line {line}: column `{c}` is not a number ({cell!r})"
                    ) from None
    except csv.Error:
        raise InputError(f"{p}: not a CSV text file") from None
    cols = {c: np.asarray(v, dtype=np.float64) for c, v in values.items()}
    if layout == "xy":
        cols["frame"] = np.zeros(cols["x"].size)
        cols["interface"] = np.zeros(cols["x"].size)
    return cols, layout


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _read_npz(p: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(p, allow_pickle=False) as z:
            names = list(z.files)
            missing = [c for c in REQUIRED if c not in names]
            if missing:
                raise InputError(
                    f"{p}: missing array(s) {', '.join(missing)} (have {', '.join(names)})"
                )
            return {c: _numeric(p, c, z[c]) for c in REQUIRED + OPTIONAL if c in names}
    except InputError:
        raise
    except Exception:
        raise InputError(f"{p}: not a NumPy .npz file") from None


def _read_npy(p: Path) -> dict[str, np.ndarray]:
    try:
        a = np.load(p, allow_pickle=False)
    except Exception:
        raise InputError(f"{p}: not a NumPy .npy file") from None
    if a.dtype.names:
        missing = [c for c in REQUIRED if c not in a.dtype.names]
        if missing:
            raise InputError(f"{p}: missing field(s) {', '.join(missing)}")
        return {c: _numeric(p, c, a[c]) for c in REQUIRED + OPTIONAL if c in a.dtype.names}
    if a.ndim != 2 or a.shape[1] not in (4, 5):
        raise InputError(
            f"{p}: array must have shape (P, 4) or (P, 5) with columns "
            f"frame, interface, y, x[, time]; got {a.shape}"
        )
    names = REQUIRED + OPTIONAL
    return {names[j]: _numeric(p, names[j], a[:, j]) for j in range(a.shape[1])}


def _numeric(p: Path, name: str, a) -> np.ndarray:
    a = np.asarray(a)
    if a.dtype.kind not in "biuf":
        raise InputError(f"{p}: column `{name}` is not numeric (dtype {a.dtype})")
    if a.ndim != 1:
        raise InputError(f"{p}: column `{name}` must be 1-D; got shape {a.shape}")
    return a.astype(np.float64)


def _check_columns(p: Path, cols: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    sizes = {c: v.size for c, v in cols.items()}
    if len(set(sizes.values())) != 1:
        raise InputError(f"{p}: columns have different lengths {sizes}")
    if cols["x"].size == 0:
        raise InputError(f"{p}: no points")
    for c in ("frame", "interface"):
        v = cols[c]
        bad = ~np.isfinite(v) | (v != np.round(v)) | (v < 0)
        if bad.any():
            i = int(np.argmax(bad))
            raise InputError(
                f"{p}: row {i + 1}: column `{c}` must be a non-negative integer; got {v[i]!r}"
            )
    for c in ("y", "x", "time"):
        if c in cols and not np.all(np.isfinite(cols[c])):
            i = int(np.argmax(~np.isfinite(cols[c])))
            raise InputError(f"{p}: row {i + 1}: column `{c}` is NaN or infinite")
    return cols


def write_points_csv(path, columns: dict[str, np.ndarray], *, force: bool = False) -> Path:
    """Write points as CSV ``frame,interface,time,y,x`` (17 significant digits)."""
    with atomic_path(path, force=force) as tmp:
        table = np.column_stack(
            [columns[c] for c in ("frame", "interface", "time", "y", "x")]
        ).astype(np.float64)
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write("frame,interface,time,y,x\n")
            for fr, it, t, y, x in table.tolist():
                fh.write(f"{int(fr)},{int(it)},{t!r},{y!r},{x!r}\n")
    return Path(path)


def write_spectrum_csv(path, q, hk2, hk2_err, *, force: bool = False) -> Path:
    """Write the mean spectrum as CSV ``q,hk2,hk2_err`` (17 significant digits)."""
    with atomic_path(path, force=force) as tmp:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write("q,hk2,hk2_err\n")
            for a, b, c in zip(
                np.asarray(q, float).tolist(),
                np.asarray(hk2, float).tolist(),
                np.asarray(hk2_err, float).tolist(),
                strict=True,
            ):
                fh.write(f"{a!r},{b!r},{c!r}\n")
    return Path(path)

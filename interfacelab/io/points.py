"""Traced interface points as text and NumPy files.

Formats read (one row per point, as people export from Fiji or a notebook):

* CSV with a header naming the columns ``frame,interface,y,x`` in any order and an
  optional ``time`` column; other columns are ignored.
* ``.npz`` with 1-D arrays ``frame``, ``interface``, ``y``, ``x`` and optionally ``time``.
* ``.npy``: a structured array with those fields, or a plain (P, 4) or (P, 5) array
  with the columns in the order ``frame, interface, y, x[, time]``.

Writers: :func:`write_points_csv` (``frame,interface,time,y,x``) and
:func:`write_spectrum_csv` (``q,hk2,hk2_err``), both with 17 significant digits so
that numbers survive the round trip exactly.
"""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np

from interfacelab.errors import InputError
from interfacelab.io.atomic import atomic_path

REQUIRED = ("frame", "interface", "y", "x")
OPTIONAL = ("time",)
POINT_SUFFIXES = (".csv", ".txt", ".npy", ".npz")


def read_points(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read traced points; return columns ``frame``, ``interface``, ``y``, ``x`` (+ ``time``).

    Raises
    ------
    InputError
        Naming the file (and line or column) for a missing column, a value that is
        not a number, a non-integer frame or interface number, or an empty table.
    """
    p = Path(path)
    if not p.exists():
        raise InputError(f"{p}: no such file")
    if not p.is_file():
        raise InputError(f"{p}: not a file")
    suffix = p.suffix.lower()
    if suffix in (".csv", ".txt"):
        cols = _read_csv(p)
    elif suffix == ".npz":
        cols = _read_npz(p)
    elif suffix == ".npy":
        cols = _read_npy(p)
    else:
        raise InputError(f"{p}: unknown points format {suffix!r} (expected .csv, .npy or .npz)")
    return _check_columns(p, cols)


def _read_csv(p: Path) -> dict[str, np.ndarray]:
    try:
        fh = open(p, newline="", encoding="utf-8-sig")  # noqa: SIM115
    except OSError as e:
        raise InputError(f"{p}: cannot read ({e.strerror})") from None
    with fh:
        # Comment lines become empty rows, so that line numbers stay those of the file.
        reader = csv.reader("\n" if ln.lstrip().startswith("#") else ln for ln in fh)
        try:
            header = next(reader)
            while not header:
                header = next(reader)
        except StopIteration:
            raise InputError(f"{p}: empty file (expected a header frame,interface,y,x)") from None
        except (csv.Error, UnicodeDecodeError):
            raise InputError(f"{p}: not a CSV text file") from None
        names = [h.strip().lower() for h in header]
        missing = [c for c in REQUIRED if c not in names]
        if missing:
            raise InputError(
                f"{p}: missing column(s) {', '.join(missing)} in header "
                f"{','.join(header)!r} (need frame,interface,y,x; time optional)"
            )
        wanted = [c for c in REQUIRED + OPTIONAL if c in names]
        idx = {c: names.index(c) for c in wanted}
        values: dict[str, list[float]] = {c: [] for c in wanted}
        try:
            for row in reader:
                if not row or all(not cell.strip() for cell in row):
                    continue
                line = reader.line_num
                for c in wanted:
                    j = idx[c]
                    if j >= len(row):
                        raise InputError(f"{p}: line {line}: column `{c}` is missing")
                    cell = row[j].strip()
                    try:
                        values[c].append(float(cell))
                    except ValueError:
                        raise InputError(
                            f"{p}: line {line}: column `{c}` is not a number ({cell!r})"
                        ) from None
        except (csv.Error, UnicodeDecodeError):
            raise InputError(f"{p}: not a CSV text file") from None
    return {c: np.asarray(v, dtype=np.float64) for c, v in values.items()}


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

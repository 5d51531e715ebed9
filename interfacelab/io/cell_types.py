"""The populations of the cells of label images (``extract LABELS --mode labels --types TYPES``).

TYPES is either

* a table ``label,type`` (CSV with that header; ``type`` A or B, or 0 or 1, where 0 is A as
  in simulations), one row per cell label, the same for every frame; or
* an image or stack of the label images' size and frame count (a dye channel, a mask):
  each cell's mean intensity over its pixels, thresholded (Otsu's threshold over the cells'
  means, or ``--threshold``), brighter cells being population A.  Colour images are read as
  the mean of their channels.

:func:`with_cell_types` pairs the label frames with their type signal, so that the frame
loop receives ``(H, W, 2)`` frames: channel 0 the labels, channel 1 the type signal (for a
table, 1 for A and 0 for B, split at 0.5).
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from interfacelab.errors import InputError
from interfacelab.io.frames import is_frame_input, open_frames

__all__ = ["TABLE_THRESHOLD", "LabelFrames", "read_cell_types", "with_cell_types"]

#: The type signal of a table (1 for A, 0 for B) is split here.
TABLE_THRESHOLD = 0.5
_A = {"a", "0"}
_B = {"b", "1"}


def read_cell_types(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """A table ``label,type``: labels (int64, ascending) and whether each is population A.

    Raises
    ------
    InputError
        Naming the file and the line: no ``label`` and ``type`` columns, a label that is not
        a whole number >= 1, a type other than A/B/0/1, a label listed twice, no rows.
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file", option="types")
    try:
        with open(p, newline="", encoding="utf-8-sig") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{p}: cannot read the types table ({exc})", option="types") from None
    header = [h.strip().lower() for h in rows[0]] if rows else []
    if "label" not in header or "type" not in header:
        raise InputError(
            f"{p}: a types table needs the columns label,type (got {','.join(header) or 'none'})",
            option="types",
        )
    il, it = header.index("label"), header.index("type")
    labels, is_a = [], []
    for n, row in enumerate(rows[1:], start=2):
        if not any(c.strip() for c in row):
            continue
        try:
            lab_s, typ = row[il].strip(), row[it].strip().lower()
            lab = float(lab_s)
        except (IndexError, ValueError):
            raise InputError(f"{p}, line {n}: expected label,type; got {','.join(row)}",
                             option="types") from None  # fmt: skip
        if not (lab >= 1 and lab == int(lab)):
            raise InputError(f"{p}, line {n}: a cell label is a whole number >= 1; got {lab_s}",
                             option="types")  # fmt: skip
        if typ not in _A | _B:
            raise InputError(f"{p}, line {n}: type must be A, B, 0 or 1; got {row[it].strip()}",
                             option="types")  # fmt: skip
        labels.append(int(lab))
        is_a.append(typ in _A)
    if not labels:
        raise InputError(f"{p}: the types table has no rows", option="types")
    lab_arr = np.asarray(labels, dtype=np.int64)
    order = np.argsort(lab_arr, kind="stable")
    lab_arr, a_arr = lab_arr[order], np.asarray(is_a, dtype=bool)[order]
    twice = np.flatnonzero(np.diff(lab_arr) == 0)
    if twice.size:
        raise InputError(f"{p}: label {lab_arr[twice[0]]} is listed twice", option="types")
    return lab_arr, a_arr


@dataclass
class LabelFrames:
    """Label frames paired with their type signal; iterates like a
    :class:`~interfacelab.io.frames.FrameSource`, yielding ``(label, (H, W, 2) float64)``
    (or None for a frame either file cannot decode)."""

    source: object
    types_source: object | None = None
    table: tuple[np.ndarray, np.ndarray] | None = None
    types_path: Path | None = None
    warnings: list = field(default_factory=list)

    def __getattr__(self, name):  # height, width, times, pixel_size, ... of the labels
        if name in ("source", "types_source", "table", "types_path", "warnings"):
            raise AttributeError(name)
        return getattr(self.source, name)

    @property
    def n_channels(self) -> int:
        return 2

    @property
    def dtype(self) -> np.dtype:
        return np.dtype(np.float64)

    def __len__(self) -> int:
        return self.source.n_frames

    def __iter__(self):
        if self.types_source is not None:
            for (label, frame), (_, signal) in zip(self.source, self.types_source, strict=False):
                if frame is None or signal is None:
                    yield label, None
                    continue
                sig = signal.astype(np.float64).mean(axis=2)
                yield label, np.dstack([frame[:, :, 0].astype(np.float64), sig])
            self.warnings[:] = list(self.source.warnings) + list(self.types_source.warnings)
            return
        known, is_a = self.table
        for label, frame in self.source:
            if frame is None:
                yield label, None
                continue
            lab = frame[:, :, 0]
            ids = np.unique(lab)
            ids = ids[ids != 0].astype(np.int64)
            at = np.clip(np.searchsorted(known, ids), 0, known.size - 1)
            absent = known[at] != ids
            if absent.any():
                raise InputError(
                    f"{self.types_path}: no type for cell label {ids[absent][0]} (frame "
                    f"{label}; {int(absent.sum())} label(s) of that frame are not in the table)",
                    option="types",
                )
            lut_a = is_a[at]
            where = np.searchsorted(ids, lab)
            where = np.clip(where, 0, max(ids.size - 1, 0))
            signal = np.where(lab == 0, 0.0, lut_a[where] if ids.size else 0.0)
            yield label, np.dstack([lab.astype(np.float64), signal.astype(np.float64)])
        self.warnings[:] = list(self.source.warnings)

    def close(self) -> None:
        """Release the types stack (the labels' source is closed by its opener)."""
        if self.types_source is not None:
            self.types_source.close()

    def __enter__(self) -> LabelFrames:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def with_cell_types(source, types, *, frames: slice | None = None, where: str) -> LabelFrames:
    """Pair the label frames of ``source`` with the populations in ``types``.

    Parameters
    ----------
    source : FrameSource
        The label images (one channel).
    types : path
        A table ``label,type`` (``.csv``/``.txt``) or an image/stack readable by
        :func:`~interfacelab.io.frames.open_frames`.
    frames : slice, optional
        The frames selected from the labels (``--frames``), selected from a types stack too.
    where : str
        The labels input's name, for errors.

    Raises
    ------
    InputError
        Naming ``--types``: an unreadable file, or an image of another size or frame count.
    """
    p = Path(types)
    if not is_frame_input(p):
        return LabelFrames(source, table=read_cell_types(p), types_path=p)
    tsrc = open_frames([p], frames=frames)
    shape = (tsrc.width, tsrc.height, tsrc.n_frames)
    if shape != (source.width, source.height, source.n_frames):
        tsrc.close()
        raise InputError(
            f"--types {p}: {shape[0]} x {shape[1]} px, {shape[2]} frame(s); the label images "
            f"{where} are {source.width} x {source.height} px, {source.n_frames} frame(s)"
            + ("" if frames is None else " (after --frames)")
            + ": a types image must have their size and frames",
            option="types",
        )
    return LabelFrames(source, types_source=tsrc, types_path=p)

"""Interfaces from traced points: group rows into polylines per frame and interface."""

from __future__ import annotations

import numpy as np

from interfacelab.choices import UNITS
from interfacelab.data import InterfaceData, offsets_from_counts
from interfacelab.errors import InputError
from interfacelab.validation import require_positive

MIN_POINTS = 4


def interfaces_from_points(
    columns: dict[str, np.ndarray],
    *,
    period: float | None = None,
    units: str = "px",
    time_units: str | None = None,
    where: str = "points",
) -> InterfaceData:
    """Group traced points into interface polylines.

    Parameters
    ----------
    columns : dict of (P,) ndarray
        ``frame``, ``interface``, ``y``, ``x`` and optionally ``time``, one entry
        per point (see :func:`interfacelab.io.points.read_points`).
    period : float, optional
        Period L of every interface along y; None for open interfaces.
    units : {"cell", "px", "um"}
        Length unit of ``y`` and ``x``.
    time_units : str, optional
        Unit of the ``time`` column; ``"frame"`` (time = frame number) without one.
    where : str
        Name of the input, used in error messages.

    Returns
    -------
    InterfaceData
        Polylines ordered by frame number, then interface number; within a
        polyline the points keep the order of the input.

    Raises
    ------
    InputError
        A polyline with fewer than 4 points, a frame whose rows disagree on the
        time, a non-positive period, an unknown unit.
    """
    if units not in UNITS:
        raise InputError(
            f"`units` must be one of {', '.join(UNITS)}; got {units!r}", option="units"
        )
    if period is not None:
        period = require_positive("period", period)
    frame = columns["frame"].astype(np.int64)
    iface = columns["interface"].astype(np.int64)
    order = np.lexsort((iface, frame))  # stable: keeps point order within a polyline
    frame, iface = frame[order], iface[order]
    points = np.column_stack([columns["y"][order], columns["x"][order]]).astype(np.float64)

    new = np.ones(frame.size, dtype=bool)
    new[1:] = (frame[1:] != frame[:-1]) | (iface[1:] != iface[:-1])
    starts = np.flatnonzero(new)
    counts = np.diff(np.append(starts, frame.size))
    short = np.flatnonzero(counts < MIN_POINTS)
    if short.size:
        i = starts[short[0]]
        raise InputError(
            f"{where}: frame {frame[i]}, interface {iface[i]} has {counts[short[0]]} "
            f"point(s); at least {MIN_POINTS} are needed"
        )
    poly_frame_label = frame[starts]
    labels, poly_frame = np.unique(poly_frame_label, return_inverse=True)

    if "time" in columns:
        t = columns["time"][order]
        first = np.searchsorted(frame, labels)
        time = t[first]
        mismatch = t != time[np.searchsorted(labels, frame)]
        if mismatch.any():
            j = int(np.argmax(mismatch))
            raise InputError(
                f"{where}: frame {frame[j]} has rows with different times "
                f"({time[np.searchsorted(labels, frame[j])]!r} and {t[j]!r})"
            )
        tu = time_units or "s"
    else:
        time = labels.astype(np.float64)
        tu = "frame"

    m = starts.size
    return InterfaceData(
        points=points,
        offsets=offsets_from_counts(counts),
        frame=poly_frame.astype(np.int64),
        interface=iface[starts],
        period=np.full(m, np.nan if period is None else period),
        time=time.astype(np.float64),
        frame_label=labels.astype(np.int64),
        units=units,
        time_units=tu,
        source="points",
    )


def points_from_interfaces(data: InterfaceData) -> dict[str, np.ndarray]:
    """The inverse of :func:`interfaces_from_points`: one row per point."""
    counts = data.counts
    frame_idx = np.repeat(data.frame, counts)
    return {
        "frame": data.frame_label[frame_idx],
        "interface": np.repeat(data.interface, counts),
        "time": data.time[frame_idx],
        "y": data.points[:, 0],
        "x": data.points[:, 1],
    }

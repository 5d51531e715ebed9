"""In-memory containers for interfaces: plain arrays, no I/O.

An :class:`InterfaceData` holds every interface polyline of a run, ragged, in the
same layout as the ``/interfaces`` group of the HDF5 format (``docs/format.md``):
all points concatenated, with ``offsets`` marking where each polyline starts.
The library (``extract``, ``analysis``, ``io``) passes these arrays around; it
never needs a Python object per polyline.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from interfacelab.errors import InputError

ORIENTATIONS = ("y", "x")


@dataclass(frozen=True)
class InterfaceData:
    """Interface polylines of all frames, ragged.

    Attributes
    ----------
    points : (P, 2) float64 ndarray
        Points of all polylines, columns ``(y, x)`` in ``units``.
    offsets : (M + 1,) int64 ndarray
        Polyline ``i`` is ``points[offsets[i]:offsets[i + 1]]``.
    frame : (M,) int64 ndarray
        Index (into ``time`` and ``frame_label``) of the frame of each polyline.
    interface : (M,) int64 ndarray
        Interface number of each polyline within its frame.
    period : (M,) float64 ndarray
        Period L of each polyline along the interface, NaN for an open one.
    time : (F,) float64 ndarray
        Time of each frame, in ``time_units``.
    frame_label : (F,) int64 ndarray
        The frame numbers as the source numbered them (CSV ``frame`` column,
        sample index of a bridge simulation, ...).
    orientation : {"y", "x"}
        Direction the interface runs along; ``"y"`` means ``h = x(y)``.
    units : {"cell", "px", "um"}
        Length unit of ``points`` and ``period``.
    time_units : str
        Unit of ``time`` (``"tau"``, ``"s"``, ``"frame"``, ``"sample"``...).
    source : str
        What made the polylines: ``"points"``, ``"bridge"``, ``"snapshot"``...
    extra : dict
        Further attributes of ``/interfaces`` (scalars).
    frame_data : dict of ndarray
        Optional per-frame diagnostics, arrays whose first axis is the frame
        (``short_edge_fraction``, ``width``, ... for interfaces from simulations).
    """

    points: np.ndarray
    offsets: np.ndarray
    frame: np.ndarray
    interface: np.ndarray
    period: np.ndarray
    time: np.ndarray
    frame_label: np.ndarray
    orientation: str = "y"
    units: str = "cell"
    time_units: str = "frame"
    source: str = "points"
    extra: dict = field(default_factory=dict)
    frame_data: dict = field(default_factory=dict)

    @property
    def n_polylines(self) -> int:
        return int(self.offsets.size - 1)

    @property
    def n_frames(self) -> int:
        return int(self.time.size)

    @property
    def n_points(self) -> int:
        return int(self.points.shape[0])

    @property
    def counts(self) -> np.ndarray:
        """(M,) int64: number of points of each polyline."""
        return np.diff(self.offsets)

    def polyline(self, i: int) -> np.ndarray:
        """(m, 2) view of polyline ``i`` as ``(y, x)``."""
        return self.points[self.offsets[i] : self.offsets[i + 1]]

    def select_frames(self, keep: np.ndarray) -> InterfaceData:
        """Keep only the frames where ``keep`` ((F,) bool) is True; frames are renumbered."""
        keep = np.asarray(keep, dtype=bool)
        new_index = np.cumsum(keep) - 1
        sel = keep[self.frame]
        counts = self.counts[sel]
        offsets = np.zeros(counts.size + 1, dtype=np.int64)
        np.cumsum(counts, out=offsets[1:])
        point_mask = np.repeat(sel, self.counts)
        return replace(
            self,
            points=self.points[point_mask],
            offsets=offsets,
            frame=new_index[self.frame[sel]].astype(np.int64),
            interface=self.interface[sel],
            period=self.period[sel],
            time=self.time[keep],
            frame_label=self.frame_label[keep],
            frame_data={k: np.asarray(v)[keep] for k, v in self.frame_data.items()},
        )


def offsets_from_counts(counts: np.ndarray) -> np.ndarray:
    """(M + 1,) int64 offsets of consecutive polylines with ``counts`` points each."""
    counts = np.asarray(counts, dtype=np.int64)
    offsets = np.zeros(counts.size + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    return offsets


def interfaces_from_profiles(
    h: np.ndarray,
    *,
    period: float,
    time: np.ndarray | None = None,
    units: str = "cell",
    time_units: str = "sample",
    source: str = "bridge",
) -> InterfaceData:
    """One frame per row of ``h`` ((S, L) profiles x(y) at y = 0, 1, ..., L - 1).

    Used for Brownian-bridge samples: each sample becomes one frame holding one
    periodic interface of period ``period``.
    """
    h = np.asarray(h, dtype=np.float64)
    s, n = h.shape
    y = np.arange(n, dtype=np.float64)
    points = np.empty((s * n, 2), dtype=np.float64)
    points[:, 0] = np.tile(y, s)
    points[:, 1] = h.ravel()
    frames = np.arange(s, dtype=np.int64)
    return InterfaceData(
        points=points,
        offsets=offsets_from_counts(np.full(s, n)),
        frame=frames,
        interface=np.zeros(s, dtype=np.int64),
        period=np.full(s, float(period)),
        time=frames.astype(np.float64) if time is None else np.asarray(time, dtype=np.float64),
        frame_label=frames.copy(),
        units=units,
        time_units=time_units,
        source=source,
    )


def join_frames(parts: list[InterfaceData], names: list[str]) -> InterfaceData:
    """Join the frames of several inputs, in the order given, into one InterfaceData.

    Parameters
    ----------
    parts : list of InterfaceData
        The inputs' interfaces, all in the same units.
    names : list of str
        The inputs' names, for the error messages.

    Raises
    ------
    InputError
        If a frame label appears in two inputs, or the units differ.
    """

    labels = np.concatenate([d.frame_label for d in parts])
    uniq, counts = np.unique(labels, return_counts=True)
    if np.any(counts > 1):
        dup = int(uniq[np.argmax(counts > 1)])
        raise InputError(f"frame {dup} appears in more than one input ({', '.join(names)})")
    frame_base = np.cumsum([0] + [d.n_frames for d in parts[:-1]])
    point_base = np.cumsum([0] + [d.n_points for d in parts[:-1]])
    tails = zip(parts[1:], point_base[1:], strict=True)
    offsets = [parts[0].offsets] + [d.offsets[1:] + b for d, b in tails]
    joined = replace(
        parts[0],
        points=np.concatenate([d.points for d in parts]),
        offsets=np.concatenate(offsets),
        frame=np.concatenate([d.frame + b for d, b in zip(parts, frame_base, strict=True)]),
        interface=np.concatenate([d.interface for d in parts]),
        period=np.concatenate([d.period for d in parts]),
        time=np.concatenate([d.time for d in parts]),
        frame_label=labels,
    )
    units = {d.units for d in parts}
    if len(units) > 1:
        raise InputError(f"inputs have different units ({', '.join(sorted(units))})")
    return joined

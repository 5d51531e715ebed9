"""How many frames of a simulation file may be read, and the names of its series.

Shared by the trajectory writer and every reader (``extract``, ``info``): a frame is
readable when every per-frame dataset holds it and the newest valid checkpoint counts it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from interfacelab.io.lock import writer_pid

#: Per-frame scalar series of /snapshots.
FRAME_SERIES = {
    "time": np.float64,
    "step": np.int64,
    "energy": np.float64,
    "energy_double": np.float64,
    "energy_quad": np.float64,
    "line_length": np.float64,
    "kinetic": np.float64,
    "n_flips": np.int64,
    "n_rebuilds": np.int64,
    "n_t1": np.int64,
}
CHECKPOINT_SCALARS = ("time", "xi", "eta")
CHECKPOINT_COUNTERS = ("step", "n_flips", "n_rebuilds", "n_t1", "n_frames")


def per_frame(ds) -> bool:
    """Whether dataset ``ds`` of /snapshots grows with the frames."""
    return getattr(ds, "maxshape", None) is not None and len(ds.maxshape) >= 1 and (
        ds.maxshape[0] is None
    )


def common_length(g) -> int:
    """The number of frames every per-frame dataset of group ``g`` holds."""
    lengths = [ds.shape[0] for ds in g.values() if per_frame(ds)]
    return int(min(lengths)) if lengths else 0


def newest_checkpoint_frames(f) -> int | None:
    """Frames counted by the newest valid checkpoint of an open file (None: no checkpoint)."""
    if "checkpoint" not in f or "slot_step" not in f["checkpoint"]:
        return None
    c = f["checkpoint"]
    steps = c["slot_step"][...]
    if np.all(steps < 0):
        return 0
    slot = int(np.argmax(steps))
    try:
        counters = c[f"slot{slot}/counters"][...]
    except KeyError:
        return None
    return int(counters[CHECKPOINT_COUNTERS.index("n_frames")])


def readable_frames(g, f, path: Path) -> tuple[int, list[str]]:
    """How many frames of ``/snapshots`` group ``g`` may be read, with warnings.

    Every per-frame dataset must hold a frame, and a frame written after the newest
    checkpoint (a run stopped mid-write; it is redone by ``--resume``) is left out.
    """
    lengths = {name: ds.shape[0] for name, ds in g.items() if per_frame(ds)}
    n = min(lengths.values()) if lengths else 0
    warnings = []
    pid = writer_pid(path)
    if pid is None and lengths and max(lengths.values()) != n:
        longer = sorted(k for k, v in lengths.items() if v > n)
        warnings.append(
            f"{path}: per-frame datasets of different lengths ({', '.join(longer)}: "
            f"{max(lengths.values())}, the others {n}; a run interrupted by an older "
            f"interfacelab): read the {n} frames they share"
        )
    ck = newest_checkpoint_frames(f)
    if ck is not None and ck < n:
        n = ck
    if pid is not None:
        who = f"PID {pid}" if pid > 0 else "another process"
        warnings.append(f"{path}: being written by {who}: read the {n} frames written so far")
    return int(n), warnings



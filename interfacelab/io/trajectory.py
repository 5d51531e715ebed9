"""Streaming trajectories: frames appended as a run goes, checkpoints for ``--resume``.

A trajectory file is an interfacelab file (``docs/format.md``) with a ``/snapshots``
group whose datasets grow along the frame axis (chunked, one frame per chunk) and a
``/checkpoint`` group holding everything needed to continue the run bit for bit.  After
every frame the file is flushed, so a run stopped at any moment (Ctrl-C, SIGTERM, even
``kill -9``) leaves a readable file with every frame written so far.

The checkpoint has two slots written alternately.  A slot is marked invalid
(``slot_step = -1``) and flushed before it is overwritten, and marked with its step only
after its data are flushed, so one valid checkpoint always exists.  On resume, frames
written after the newest valid checkpoint (there is at most one) are dropped, and the
run continues from that checkpoint.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from interfacelab.errors import InputError
from interfacelab.io.atomic import check_output
from interfacelab.io.hdf5 import _from_attr, _read_attrs, _write_root, open_checked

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


@dataclass
class Checkpoint:
    """State to continue a run from: model arrays (``arrays``), scalars and counters."""

    arrays: dict
    time: float
    xi: float
    eta: float
    step: int
    n_frames: int
    n_flips: int = 0
    n_rebuilds: int = 0
    n_t1: int = 0


class TrajectoryWriter:
    """Append frames of a cell simulation to an HDF5 file, with checkpoints.

    Use :meth:`create` for a new run and :meth:`resume` to continue one.
    """

    def __init__(self, f, path: Path):
        self.f = f
        self.path = path
        self.g = f["snapshots"]
        self.n_frames = int(self.g["time"].shape[0])
        self._slot = 0

    # -------------------------------------------------------------- opening

    @classmethod
    def create(
        cls,
        path,
        *,
        types: np.ndarray,
        box: float,
        frame_arrays: dict,
        checkpoint_arrays: dict,
        attrs: dict,
        parameters: dict,
        provenance: dict,
        force: bool = False,
    ) -> TrajectoryWriter:
        """Create a new trajectory file (refusing an existing one unless ``force``).

        ``frame_arrays`` maps a dataset name to ``(shape, dtype)`` of one frame (datasets of
        shape (F, *shape) growing along F); ``checkpoint_arrays`` maps a name to
        ``(shape, dtype)`` of a checkpointed array.
        """
        import h5py

        p = check_output(path, force=force)
        p.parent.mkdir(parents=True, exist_ok=True)
        if p.exists():
            os.remove(p)
        n = int(types.shape[0])
        f = h5py.File(p, "w")
        try:
            _write_root(f, provenance, parameters)
            g = f.create_group("snapshots")
            for name, (shape, dtype) in frame_arrays.items():
                shape = tuple(int(x) for x in shape)
                # Integer arrays (vertex topology, mostly -1 padding) compress ~10x, cheaply.
                packed = np.dtype(dtype).kind == "i"
                g.create_dataset(
                    name,
                    shape=(0, *shape),
                    maxshape=(None, *shape),
                    chunks=(1, *shape),
                    dtype=np.int32 if packed else dtype,
                    **(
                        {"compression": "gzip", "compression_opts": 1, "shuffle": True}
                        if packed
                        else {}
                    ),
                )
            for name, dtype in FRAME_SERIES.items():
                g.create_dataset(name, shape=(0,), maxshape=(None,), chunks=(1024,), dtype=dtype)
            g.create_dataset("types", data=np.asarray(types, dtype=np.int64))
            g.attrs["box"] = float(box)
            g.attrs["n_cells"] = n
            for k, v in attrs.items():
                g.attrs[k] = v
            c = f.create_group("checkpoint")
            c.create_dataset("slot_step", data=np.full(2, -1, dtype=np.int64))
            for slot in (0, 1):
                s = c.create_group(f"slot{slot}")
                for name, (shape, dtype) in checkpoint_arrays.items():
                    s.create_dataset(name, shape=tuple(int(x) for x in shape), dtype=dtype)
                s.create_dataset("scalars", shape=(len(CHECKPOINT_SCALARS),), dtype=np.float64)
                s.create_dataset("counters", shape=(len(CHECKPOINT_COUNTERS),), dtype=np.int64)
            f.flush()
        except BaseException:
            f.close()
            p.unlink(missing_ok=True)
            raise
        return cls(f, p)

    @classmethod
    def resume(cls, path) -> tuple[TrajectoryWriter, Checkpoint, dict]:
        """Open an interrupted run for appending; return the writer, checkpoint and parameters.

        Raises
        ------
        InputError
            If the file has no valid checkpoint.
        """
        import h5py

        p = Path(path)
        with open_checked(p) as f:  # validates format and version
            if "snapshots" not in f or "checkpoint" not in f:
                raise InputError(f"{p}: not a resumable simulation (no /snapshots or /checkpoint)")
        f = h5py.File(p, "a")
        try:
            ck = read_checkpoint(f, p)
            params = _read_attrs(f["parameters"])
            g = f["snapshots"]
            # Frames saved after the checkpoint are redone by the resumed run.
            for name, ds in g.items():
                if name != "types" and ds.maxshape[0] is None and ds.shape[0] > ck.n_frames:
                    ds.resize(ck.n_frames, axis=0)
            f.flush()
        except BaseException:
            f.close()
            raise
        w = cls(f, p)
        w._slot = 1 - int(np.argmax(f["checkpoint/slot_step"][...]))
        return w, ck, params

    # -------------------------------------------------------------- writing

    def append_frame(self, arrays: dict, series: dict) -> None:
        """Append one frame (``arrays``: name -> array of one frame; ``series``: scalars), flush."""
        g = self.g
        i = self.n_frames
        for name, value in arrays.items():
            ds = g[name]
            ds.resize(i + 1, axis=0)
            ds[i] = value
        for name in FRAME_SERIES:
            ds = g[name]
            ds.resize(i + 1, axis=0)
            ds[i] = series.get(name, 0)
        self.n_frames = i + 1
        self.f.flush()

    def write_checkpoint(self, ck: Checkpoint) -> None:
        """Write ``ck`` into the older slot, safely (see the module docstring)."""
        c = self.f["checkpoint"]
        slot = self._slot
        steps = c["slot_step"]
        steps[slot] = -1
        self.f.flush()
        s = c[f"slot{slot}"]
        for name, value in ck.arrays.items():
            s[name][...] = value
        s["scalars"][...] = [getattr(ck, k) for k in CHECKPOINT_SCALARS]
        s["counters"][...] = [getattr(ck, k) for k in CHECKPOINT_COUNTERS]
        self.f.flush()
        steps[slot] = ck.step
        self.f.flush()
        self._slot = 1 - slot

    def set_attrs(self, **attrs) -> None:
        for k, v in attrs.items():
            self.g.attrs[k] = v
        self.f.flush()

    def close(self) -> None:
        if self.f.id.valid:
            self.f.flush()
            self.f.close()


def read_checkpoint(f, path: Path) -> Checkpoint:
    """The newest valid checkpoint of an open trajectory file."""
    c = f["checkpoint"]
    steps = c["slot_step"][...]
    if np.all(steps < 0):
        raise InputError(f"{path}: no valid checkpoint (the run stopped before its first frame)")
    slot = int(np.argmax(steps))
    s = c[f"slot{slot}"]
    scalars = dict(zip(CHECKPOINT_SCALARS, s["scalars"][...].tolist(), strict=True))
    counters = dict(zip(CHECKPOINT_COUNTERS, s["counters"][...].tolist(), strict=True))
    arrays = {k: v[...] for k, v in s.items() if k not in ("scalars", "counters")}
    return Checkpoint(arrays=arrays, **scalars, **counters)


@dataclass(frozen=True)
class Snapshots:
    """Frames of a cell simulation, read from ``/snapshots``.

    ``positions`` holds the degrees of freedom of each frame: cell centres (F, N, 2) for
    the Voronoi model, vertices (F, V, 2) for the vertex model, whose topology per frame is
    in ``arrays`` (``cell_vertices`` (F, N, K), ``cell_counts`` (F, N)).
    """

    positions: np.ndarray
    types: np.ndarray  # (N,)
    box: float
    series: dict  # name -> (F,) array
    attrs: dict
    parameters: dict
    index: np.ndarray  # (F,) frame numbers in the file of the frames read
    arrays: dict  # further per-frame arrays (vertex topology)

    @property
    def model(self) -> str:
        return str(self.attrs.get("model", self.parameters.get("model", "")))


def read_snapshots(path, *, frames: slice | None = None) -> Snapshots:
    """Read (a slice of) the frames of a simulation file, validated."""
    p = Path(path)
    with open_checked(p) as f:
        if "snapshots" not in f:
            raise InputError(f"{p}: group /snapshots is missing")
        g = f["snapshots"]
        attrs = _read_attrs(g)
        main = "vertices" if attrs.get("model") == "vertex" else "positions"
        for name in (main, "types", "time"):
            if name not in g:
                raise InputError(f"{p}: dataset /snapshots/{name} is missing")
        pos = g[main]
        if pos.ndim != 3 or pos.shape[2] != 2:
            raise InputError(f"{p}: /snapshots/{main} must have shape (F, n, 2); got {pos.shape}")
        n_frames = int(g["time"].shape[0])
        idx = np.arange(n_frames)[frames if frames is not None else slice(None)]
        positions = pos[idx] if idx.size else np.zeros((0, pos.shape[1], 2))
        series = {k: g[k][...][idx] for k in FRAME_SERIES if k in g}
        extra = {}
        for name in ("cell_vertices", "cell_counts"):
            if name in g:
                extra[name] = g[name][idx] if idx.size else np.zeros((0, *g[name].shape[1:]))
        types = g["types"][...]
        params = _read_attrs(f["parameters"]) if "parameters" in f else {}
    if "box" not in attrs:
        raise InputError(f"{p}: attribute `box` of /snapshots is missing")
    if main == "positions" and types.shape != (positions.shape[1],):
        raise InputError(f"{p}: /snapshots/types must have shape ({positions.shape[1]},)")
    if not np.all(np.isfinite(positions)):
        raise InputError(f"{p}: /snapshots/{main} contains NaN or infinite values")
    box = float(_from_attr(attrs["box"]))
    return Snapshots(positions, types, box, series, attrs, params, idx, extra)

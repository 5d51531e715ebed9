"""Streaming trajectories: frames appended as a run goes, checkpoints for ``--resume``.

A trajectory file is an interfacelab file (``docs/format.md``) with a ``/snapshots``
group whose datasets grow along the frame axis (chunked, one frame per chunk) and a
``/checkpoint`` group holding everything needed to continue the run bit for bit.  After
every frame the file is flushed, so a run stopped at any moment (Ctrl-C, SIGTERM, even
``kill -9``) leaves a readable file with every frame written so far.  The writer streams
in HDF5's SWMR mode, so other processes can read the frames of a running simulation, and
holds a lock file so that no second process writes the same output.  A full disk ends
the run at its last complete frame (:class:`~interfacelab.errors.DiskFullError`).

The checkpoint has two slots written alternately.  A slot is marked invalid
(``slot_step = -1``) and flushed before it is overwritten, and marked with its step only
after its data are flushed, so one valid checkpoint always exists.  On resume, frames
written after the newest valid checkpoint (there is at most one) are dropped, and the
run continues from that checkpoint.
"""

from __future__ import annotations

import contextlib
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from interfacelab.errors import DiskFullError, InputError
from interfacelab.io import schema
from interfacelab.io.atomic import check_output, make_folder, raise_write_error
from interfacelab.io.hdf5 import (
    attach_dimensions,
    dimension,
    from_attr,
    open_checked,
    read_attrs,
    set_coordinates,
    write_root,
)
from interfacelab.io.lock import RESERVE, OutputLock
from interfacelab.io.snapshot_frames import (
    CHECKPOINT_COUNTERS,
    CHECKPOINT_SCALARS,
    FRAME_SERIES,
    readable_frames,
)
from interfacelab.io.snapshot_frames import common_length as _common_length
from interfacelab.io.snapshot_frames import per_frame as _per_frame
from interfacelab.io.superblock import clear_status_flags
from interfacelab.limits import (
    DISK_MARGIN,
    disk_full_message,
    file_size_limit,
    free_space,
    is_disk_full,
)

#: Writers open in this process, by path.
_LIVE: dict = {}

#: Writers of files whose writes failed and that cannot be closed safely; a process holding
#: any should end with ``os._exit`` (the command line does) rather than a normal exit,
#: during which the HDF5 library would try to flush and free them.
ABANDONED: list = []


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

    Use :meth:`create` for a new run and :meth:`resume` to continue one, then
    :meth:`start` once the run's metadata are written.  The writer holds the file's
    :class:`~interfacelab.io.lock.OutputLock` until :meth:`close`, and after
    :meth:`start` writes in HDF5's single-writer/multiple-reader mode (SWMR), so that
    readers can follow the run.

    Before every frame the free space (and the file-size limit) is checked; when the
    disk cannot take the frame, or a write fails for lack of space, the file is cut back
    to its last complete frame and checkpoint and closed, and :class:`DiskFullError` says
    how much space is needed.  :attr:`committed` is the number of frames with a
    checkpoint that matches them: the frames a resumed run keeps.
    """

    def __init__(self, f, path: Path, lock: OutputLock):
        self.f = f
        self.path = path
        self.lock = lock
        self.g = f["snapshots"]
        # Datasets stay open for the writer's life: a dataset closed after a failed write
        # would make the HDF5 library report errors (and crash) while freeing it.
        self._ds = {name: ds for name, ds in self.g.items() if _per_frame(ds)}
        #: Dimension scales that grow with the frames (``frame``; none in a version 1 file).
        self._scales = [ds for ds in self._ds.values() if ds.is_scale]
        c = f["checkpoint"]
        self._slot_step = c["slot_step"]
        self._slots = [{name: ds for name, ds in c[f"slot{k}"].items()} for k in (0, 1)]
        self.n_frames = _common_length(self.g)
        self.committed = self.n_frames
        self.swmr = False
        self.broken = False
        self._slot = 0
        self._frame_bytes = sum(
            int(np.prod(ds.shape[1:], dtype=np.int64)) * ds.dtype.itemsize
            for name, ds in self.g.items()
            if _per_frame(ds) and not ds.is_scale
        )
        #: Bytes a frame adds to the file, estimated (compressed topology counted at 1/4).
        self.frame_bytes_estimate = int(
            sum(
                int(np.prod(ds.shape[1:], dtype=np.int64))
                * ds.dtype.itemsize
                * (0.25 if ds.compression else 1.0)
                for ds in self.g.values()
                if _per_frame(ds) and not ds.is_scale
            )
            * 1.05
            + 256
        )
        _LIVE[Path(path)] = self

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

        Raises
        ------
        InputError
            If the output exists (without ``force``), another process writes it, its
            folder cannot be written or the disk cannot hold the first frame.
        """
        import h5py

        p = check_output(path, force=force)
        make_folder(p)
        lock = OutputLock(p, reserve=RESERVE).acquire()
        f = None
        try:
            check_output(p, force=force)  # again, now that no one else can write it
            ck_bytes = sum(
                int(np.prod(shape, dtype=np.int64)) * np.dtype(dt).itemsize
                for shape, dt in checkpoint_arrays.values()
            )
            fr_bytes = sum(
                int(np.prod(shape, dtype=np.int64)) * np.dtype(dt).itemsize
                for shape, dt in frame_arrays.values()
            )
            _require_space(p, 2 * ck_bytes + fr_bytes + (16 << 10), replaced=True)
            if p.exists():
                os.remove(p)
            n = int(types.shape[0])
            f = h5py.File(p, "w", libver="latest")
            write_root(f, provenance, parameters)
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
            # dimension scales now: no object can be made once streaming (SWMR) starts
            _label_snapshots(g)
            _label_checkpoint(c)
            f.flush()
            return cls(f, p, lock)
        except BaseException as e:
            if f is not None:
                _LIVE.pop(p, None)
                lock.free_reserve()
                with contextlib.suppress(Exception):
                    f.close()
            if f is not None or not isinstance(e, InputError):
                p.unlink(missing_ok=True)
            lock.release()
            raise_write_error(e, p)
            raise

    @classmethod
    def resume(cls, path) -> tuple[TrajectoryWriter, Checkpoint, dict]:
        """Open an interrupted run for appending; return the writer, checkpoint and parameters.

        Frames written after the newest valid checkpoint are dropped (the resumed run
        writes them again).  A file left marked "open for write" by a writer that was
        killed is cleared first (the lock shows that writer is gone).

        Raises
        ------
        InputError
            If the file has no valid checkpoint, is read-only, is being written by another
            process, or stores fewer frames than its checkpoint counts.
        """
        import h5py

        p = Path(path)
        lock = OutputLock(p, reserve=RESERVE).acquire()
        f = None
        try:
            if p.is_file():
                clear_status_flags(p)  # a writer that was killed or ran out of space
            with open_checked(p) as f0:  # validates format and version
                if "snapshots" not in f0 or "checkpoint" not in f0:
                    raise InputError(
                        f"{p}: not a resumable simulation (no /snapshots or /checkpoint)"
                    )
            if not os.access(p, os.W_OK):
                raise InputError(f"{p}: cannot --resume a read-only file (permission denied)")
            f = h5py.File(p, "a", libver="latest")
            ck = read_checkpoint(f, p)
            params = read_attrs(f["parameters"])
            g = f["snapshots"]
            stored = _common_length(g)
            if stored < ck.n_frames:
                raise InputError(
                    f"{p}: damaged: its checkpoint counts {ck.n_frames} frames but only "
                    f"{stored} are stored; it cannot be resumed"
                )
            # Frames saved after the checkpoint are redone by the resumed run.
            for ds in g.values():
                if _per_frame(ds) and ds.shape[0] != ck.n_frames:
                    ds.resize(ck.n_frames, axis=0)
            f.flush()
            w = cls(f, p, lock)
            w._slot = 1 - int(np.argmax(f["checkpoint/slot_step"][...]))
            return w, ck, params
        except BaseException as e:
            if f is not None:
                _LIVE.pop(p, None)
                with contextlib.suppress(Exception):
                    f.close()
            lock.release()
            raise_write_error(e, p)
            raise

    def start(self) -> None:
        """Begin streaming: SWMR mode (readers may follow), where the file's format allows.

        Attributes cannot be changed after this; datasets can still grow.
        """
        try:
            self.f.swmr_mode = True
            self.swmr = True
        except Exception:  # noqa: BLE001 - a file made before SWMR was used (old superblock)
            self.swmr = False

    # -------------------------------------------------------------- writing

    def append_frame(self, arrays: dict, series: dict) -> None:
        """Append one frame (``arrays``: name -> array of one frame; ``series``: scalars), flush.

        Raises
        ------
        DiskFullError
            If the disk (or the file-size limit) cannot take the frame; the file then ends
            at its last complete frame and checkpoint and is closed.
        """
        self._require_space(self._frame_bytes + (16 << 10))
        i = self.n_frames
        try:
            for name, value in arrays.items():
                ds = self._ds[name]
                ds.resize(i + 1, axis=0)
                ds[i] = value
            for name in FRAME_SERIES:
                ds = self._ds[name]
                ds.resize(i + 1, axis=0)
                ds[i] = series.get(name, 0)
            for ds in self._scales:
                ds.resize(i + 1, axis=0)
            self.f.flush()
        except Exception as e:  # noqa: BLE001 - cut back to the last frame, then re-raise
            self._fail(e)
            raise
        self.n_frames = i + 1

    def write_checkpoint(self, ck: Checkpoint) -> None:
        """Write ``ck`` into the older slot, safely (see the module docstring)."""
        slot = self._slot
        steps = self._slot_step
        try:
            steps[slot] = -1
            self.f.flush()
            s = self._slots[slot]
            for name, value in ck.arrays.items():
                s[name][...] = value
            s["scalars"][...] = [getattr(ck, k) for k in CHECKPOINT_SCALARS]
            s["counters"][...] = [getattr(ck, k) for k in CHECKPOINT_COUNTERS]
            self.f.flush()
            steps[slot] = ck.step
            self.f.flush()
        except Exception as e:  # noqa: BLE001
            self._fail(e, slot=slot)
            raise
        self._slot = 1 - slot
        self.committed = int(ck.n_frames)

    def _require_space(self, need: int) -> None:
        have = free_space(self.path)
        if have < need + DISK_MARGIN:
            self._fail(None)
            raise DiskFullError(self._full_message(need + DISK_MARGIN - have))

    def _full_message(self, more: float) -> str:
        return (
            f"{disk_full_message(self.path, more)}; {self.committed} frames kept in "
            f"{self.path}; free space and continue with --resume"
        )

    def _fail(self, exc: BaseException | None, slot: int | None = None) -> None:
        """Cut the file back to its last committed frame and close it; turn a write that
        failed for lack of space into :class:`DiskFullError`."""
        if self.f.id.valid:
            self.lock.free_reserve()  # room for the last metadata writes
            try:
                if slot is not None:
                    self._slot_step[slot] = -1
                for ds in self._ds.values():
                    if ds.shape[0] != self.committed:
                        ds.resize(self.committed, axis=0)
                self.f.flush()
            except Exception:  # noqa: BLE001 - the file could not be mended
                self.broken = True
            self.n_frames = self.committed
            self.close()
        if exc is not None and is_disk_full(exc):
            message = self._full_message(self._frame_bytes + DISK_MARGIN)
            if self.broken:
                message += " (the file could not be closed cleanly and may be damaged)"
            raise DiskFullError(message) from None

    @staticmethod
    def open_for(path) -> TrajectoryWriter | None:
        """The writer this process has open on ``path``, if any (to close it after an
        interrupt that came before its caller had it)."""
        return _LIVE.get(Path(path))

    def close(self) -> None:
        """Flush and close the file and release its lock (idempotent).

        A file whose last writes failed is not closed: the HDF5 library crashes when it
        frees such a file's objects, so it is abandoned (see :data:`ABANDONED`), as it
        stands on disk after its last successful flush.
        """
        try:
            if self.broken:
                if self not in ABANDONED:
                    ABANDONED.append(self)
            elif self.f.id.valid:
                with contextlib.suppress(Exception):
                    self.f.flush()
                with contextlib.suppress(Exception):
                    self.f.close()
        finally:
            _LIVE.pop(self.path, None)
            self.lock.release()


def _label_snapshots(g) -> None:
    """Dimension scales and coordinates of a new ``/snapshots`` group (``schema.SNAPSHOT_DIMS``;
    the ``frame`` dimension grows with the frames)."""
    for name in sorted(g, key=lambda k: k not in schema.SNAPSHOT_DIMS):
        ds = g[name]
        if ds.is_scale:
            continue
        dims = schema.SNAPSHOT_DIMS.get(name)
        if dims is None:
            first = ("frame",) if _per_frame(ds) else (f"{name}_0",)
            dims = first + tuple(f"{name}_{axis}" for axis in range(1, ds.ndim))
        attach_dimensions(ds, dims)
    set_coordinates(g, schema.SNAPSHOT_COORDS)


def _label_checkpoint(c) -> None:
    """Dimension scales of a new ``/checkpoint`` group; the scales live in ``/checkpoint``
    and serve both slots."""
    dimension(c, "scalar", len(CHECKPOINT_SCALARS), labels=CHECKPOINT_SCALARS)
    dimension(c, "counter", len(CHECKPOINT_COUNTERS), labels=CHECKPOINT_COUNTERS)
    attach_dimensions(c["slot_step"], schema.CHECKPOINT_DIMS["slot_step"])
    for slot in (0, 1):
        s = c[f"slot{slot}"]
        main = next((k for k in ("positions", "vertices") if k in s), None)
        for name, ds in s.items():
            key = main if name == "velocities" and main is not None else name
            dims = schema.CHECKPOINT_DIMS.get(key)
            if dims is None or len(dims) != ds.ndim:
                dims = tuple(f"{name}_{axis}" for axis in range(ds.ndim))
            attach_dimensions(ds, dims, c)


def _require_space(p: Path, need: int, *, replaced: bool = False) -> None:
    have = free_space(p)
    if replaced and p.is_file():
        have += 0 if file_size_limit() is not None else p.stat().st_size
    if have < need + DISK_MARGIN:
        raise DiskFullError(disk_full_message(p, need + DISK_MARGIN - have))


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
    warnings: tuple = field(default=())  # a file being written, ragged datasets

    @property
    def model(self) -> str:
        return str(self.attrs.get("model", self.parameters.get("model", "")))


def padded_loops(cell_vertices: np.ndarray, width: int = schema.VERTEX_LOOP_WIDTH) -> np.ndarray:
    """Each cell's vertex loop padded with -1 to ``width`` corners, as vertex snapshots store it.

    Parameters
    ----------
    cell_vertices : (N, K) int64
        Vertex indices of each cell's loop, -1 past its last corner.
    width : int
        Stored corners per cell (:data:`interfacelab.io.schema.VERTEX_LOOP_WIDTH`); loops
        longer than this are cut, so check ``K`` against it first.
    """
    n, k = cell_vertices.shape
    if k == width:
        return cell_vertices
    out = np.full((n, width), -1, dtype=np.int64)
    m = min(k, width)
    out[:, :m] = cell_vertices[:, :m]
    return out


def read_snapshots(path, *, frames: slice | None = None) -> Snapshots:
    """Read (a slice of) the frames of a simulation file, validated.

    A file being written (by ``simulate`` in another process) gives the frames written
    so far; a file with per-frame datasets of different lengths gives the frames they
    share.  Both are said in :attr:`Snapshots.warnings`.
    """
    p = Path(path)
    with open_checked(p) as f:
        if "snapshots" not in f:
            raise InputError(f"{p}: group /snapshots is missing")
        g = f["snapshots"]
        attrs = read_attrs(g)
        main = "vertices" if attrs.get("model") == "vertex" else "positions"
        for name in (main, "types", "time"):
            if name not in g:
                raise InputError(f"{p}: dataset /snapshots/{name} is missing")
        pos = g[main]
        if pos.ndim != 3 or pos.shape[2] != 2:
            raise InputError(f"{p}: /snapshots/{main} must have shape (F, n, 2); got {pos.shape}")
        n_frames, warnings = readable_frames(g, f, p)
        idx = np.arange(n_frames)[frames if frames is not None else slice(None)]
        positions = pos[idx] if idx.size else np.zeros((0, pos.shape[1], 2))
        series = {k: g[k][:n_frames][idx] for k in FRAME_SERIES if k in g}
        extra = {}
        for name in ("cell_vertices", "cell_counts"):
            if name in g:
                extra[name] = g[name][idx] if idx.size else np.zeros((0, *g[name].shape[1:]))
        types = g["types"][...]
        params = read_attrs(f["parameters"]) if "parameters" in f else {}
    if "box" not in attrs:
        raise InputError(f"{p}: attribute `box` of /snapshots is missing")
    if main == "positions" and types.shape != (positions.shape[1],):
        raise InputError(f"{p}: /snapshots/types must have shape ({positions.shape[1]},)")
    if not np.all(np.isfinite(positions)):
        raise InputError(f"{p}: /snapshots/{main} contains NaN or infinite values")
    box = float(from_attr(attrs["box"]))
    return Snapshots(positions, types, box, series, attrs, params, idx, extra, tuple(warnings))

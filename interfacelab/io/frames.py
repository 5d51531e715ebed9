"""Frames of microscopy input for ``interfacelab extract``: videos, TIFF stacks, image files.

:func:`open_frames` opens what the user named and returns a :class:`FrameSource`, which
yields ``(frame_label, frame)`` pairs, one frame at a time, each an ``(H, W, C)`` array in
the file's own dtype.  Inputs understood:

* one video (``.mp4``, ``.avi``, ...; read with OpenCV, channels in RGB order);
* one TIFF: a single image, a multi-page file, an ImageJ hyperstack or an OME-TIFF
  (``tifffile``'s first series; frame axes ``T``, ``Z``, ``I``, ``Q`` and any other
  non-channel axis are flattened into frames in order, ``C`` and ``S`` are channels);
* several single-image files (PNG, JPEG, BMP, TIFF), a *sequence* in natural order of
  their names, or a glob pattern (``"frames/*.png"``);
* several stacks or videos of identical (frames, height, width), one channel per file
  (*channel files*, like ``c2.tif c3.tif``).

Nothing is read in bulk: a video is decoded frame by frame, a TIFF page by page (only the
pages of the selected frames and channels), a sequence file by file.  A frame that cannot
be decoded is yielded as ``None`` with a line in :attr:`FrameSource.warnings`.

Every user error is an :class:`~interfacelab.errors.InputError` with a one-line message
naming the file or option.
"""

from __future__ import annotations

import contextlib
import fnmatch
import glob
import logging
import math
import os
import re
import warnings as _pywarnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from interfacelab.errors import InputError

__all__ = [
    "FRAME_SUFFIXES",
    "IMAGE_SUFFIXES",
    "TIFF_SUFFIXES",
    "VIDEO_SUFFIXES",
    "FrameSource",
    "is_frame_input",
    "is_label_array",
    "open_frames",
]

VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".m4v", ".wmv", ".mpg", ".mpeg")
TIFF_SUFFIXES = (".tif", ".tiff")
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp") + TIFF_SUFFIXES
FRAME_SUFFIXES = VIDEO_SUFFIXES + IMAGE_SUFFIXES

_GLOB_CHARS = ("*", "?", "[")
# Skipping at most this many video frames is done with grab(); farther, with a seek.
_MAX_GRAB = 32

# Length units (normalised, see _norm_unit) in micrometres.
_LENGTH_UM = {
    "um": 1.0,
    "micron": 1.0,
    "microns": 1.0,
    "micrometer": 1.0,
    "micrometre": 1.0,
    "nm": 1e-3,
    "pm": 1e-6,
    "a": 1e-4,
    "angstrom": 1e-4,
    "mm": 1e3,
    "cm": 1e4,
    "m": 1e6,
    "inch": 25400.0,
}
# Time units (normalised) in seconds.
_TIME_S = {
    "s": 1.0,
    "sec": 1.0,
    "second": 1.0,
    "seconds": 1.0,
    "ms": 1e-3,
    "msec": 1e-3,
    "millisecond": 1e-3,
    "milliseconds": 1e-3,
    "us": 1e-6,
    "usec": 1e-6,
    "microsecond": 1e-6,
    "microseconds": 1e-6,
    "min": 60.0,
    "minute": 60.0,
    "minutes": 60.0,
    "h": 3600.0,
    "hr": 3600.0,
    "hour": 3600.0,
    "hours": 3600.0,
    "d": 86400.0,
    "day": 86400.0,
    "days": 86400.0,
}


class _Undecodable(Exception):
    """A page or frame that exists but cannot be decoded (internal)."""


# --------------------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------------------


def is_frame_input(path: str | os.PathLike) -> bool:
    """True if ``path`` (a file name or a glob pattern) names a video or image by its suffix.

    The test is case-insensitive and does not touch the file system; a pattern such as
    ``"frames/*.png"`` or ``"*.[tT][iI][fF]"`` counts when its suffix matches.
    """
    name = Path(os.fspath(path)).name
    if Path(name).suffix.lower() in FRAME_SUFFIXES:
        return True
    if not any(ch in name for ch in _GLOB_CHARS) or "." not in name:
        return False
    tail = "*" + name[name.rfind(".") :]
    return any(
        fnmatch.fnmatchcase("a" + s, tail) or fnmatch.fnmatchcase("a" + s.upper(), tail)
        for s in FRAME_SUFFIXES
    )


#: Label arrays saved with NumPy: (Y, X) or (T, Y, X) integers (Cellpose ``masks``, ...).
LABEL_ARRAY_SUFFIXES = (".npy",)
#: Fewest rows and columns of a label array (traced-point arrays have 4 or 5 columns).
MIN_LABEL_ARRAY_SIDE = 16


def is_label_array(path: str | os.PathLike) -> bool:
    """True if ``path`` is a ``.npy`` file holding an integer image or stack of images
    (a label image saved by Cellpose, StarDist or NumPy), not a table of traced points.

    Only the file's header is read (the array is memory-mapped, not loaded).
    """
    p = Path(os.fspath(path))
    if p.suffix.lower() not in LABEL_ARRAY_SUFFIXES or not p.is_file():
        return False
    try:
        arr = np.load(p, mmap_mode="r", allow_pickle=False)
    except (OSError, ValueError):
        return False
    return (
        arr.dtype.kind in "iu"
        and arr.ndim in (2, 3)
        and min(arr.shape[-2:]) >= MIN_LABEL_ARRAY_SIDE
    )


@dataclass
class FrameSource:
    """Frames of one input, opened by :func:`open_frames`; iterate to read them.

    Attributes
    ----------
    kind : {"video", "stack", "images", "channel-files"}
        One video; one multi-frame TIFF; a sequence of single-image files (also a single
        image); several stacks, videos or images, one channel (or several) per file.
    paths : tuple of Path
        The files, in the order they are read (a sequence in natural order of names).
    height, width : int
        Frame size in pixels.
    n_channels : int
        Channels ``C`` of every yielded frame (after the ``channels`` selection).
    dtype : numpy.dtype
        Dtype of the yielded frames (the files' own: uint8, uint16, float32, bool...).
    frame_labels : ndarray, shape (F,), int64
        Original frame numbers of the selected frames, in the order yielded.
    times : ndarray, shape (F,), float64
        Time of each selected frame: ``label * frame_interval`` in seconds when the
        interval is known, else the label.
    time_units : {"s", "frame"}
    pixel_size : float or None
        Micrometres per pixel from the file's metadata; None when unknown.
    frame_interval : float or None
        Seconds between consecutive frames (labels); None when unknown.
    channel_names : tuple of str, length C
        ``("R", "G", "B")`` for colour, ``("0", "1", ...)`` for planes, file stems for
        channel files.
    warnings : list of str
        One line per problem, e.g. a frame that could not be decoded; appended to while
        iterating.
    """

    kind: str
    paths: tuple[Path, ...]
    height: int
    width: int
    n_channels: int
    dtype: np.dtype
    frame_labels: np.ndarray
    times: np.ndarray
    time_units: str
    pixel_size: float | None = None
    frame_interval: float | None = None
    channel_names: tuple[str, ...] = ()
    warnings: list[str] = field(default_factory=list)
    _generate: Callable[[], Iterator[np.ndarray | None]] | None = field(
        default=None, repr=False, compare=False
    )
    _closers: list[Callable[[], None]] = field(default_factory=list, repr=False, compare=False)

    @property
    def n_frames(self) -> int:
        """Number of selected frames ``F``."""
        return int(len(self.frame_labels))

    def __len__(self) -> int:
        return self.n_frames

    def __iter__(self) -> Iterator[tuple[int, np.ndarray | None]]:
        """Yield ``(frame_label, frame)``; ``frame`` is ``(H, W, C)`` or None if undecodable.

        Frames are read one at a time.  Iterating again reads the frames again.
        """
        frames = self._generate() if self._generate is not None else iter(())
        for label, frame in zip(self.frame_labels, frames, strict=False):
            yield int(label), frame

    def close(self) -> None:
        """Release the files (idempotent)."""
        closers, self._closers = self._closers, []
        for close in closers:
            close()

    def __enter__(self) -> FrameSource:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def open_frames(
    inputs: Sequence[str | os.PathLike] | str | os.PathLike,
    *,
    frames: slice | None = None,
    channels: Sequence[int] | None = None,
    channel_files: bool | None = None,
) -> FrameSource:
    """Open videos, TIFF stacks or image files as a stream of frames.

    Parameters
    ----------
    inputs : sequence of str or Path
        One video or TIFF; several single images (a sequence); several stacks or videos
        of equal (frames, H, W), one per channel.  Strings with ``*``, ``?`` or ``[`` that
        are not existing files are expanded as glob patterns (natural order).
    frames : slice, optional
        Frames to read, by index 0..n-1 (not label); negative indices as in Python; the
        step must be > 0.
    channels : sequence of int, optional
        Channels to yield, by 0-based index (RGB order for colour), in the order given.
        For channel files the index runs over the channels of all files in order.
    channel_files : bool, optional
        None: several inputs with more than one frame each are channel files, several
        single images a sequence.  True: every file gives channels (single images give
        one frame).  False: the inputs are a sequence of single images.  Ignored for a
        single input.

    Returns
    -------
    FrameSource
        Close it (or use it as a context manager) when done.

    Raises
    ------
    InputError
        A missing, unreadable or unsupported file; files of different shapes; ``frames``
        or ``channels`` out of range.
    """
    paths = _expand_inputs(inputs)
    warns: list[str] = []
    if len(paths) == 1:
        return _open_single(paths[0], frames, channels, warns)
    readers: list = []
    try:
        for p in paths:
            readers.append(_open_reader(p, warns))
        per_channel = _decide_channel_files(readers, channel_files)
        if per_channel:
            return _open_channel_files(readers, frames, channels, warns)
        for r in readers:
            r.release()
        return _open_sequence(readers, frames, channels, warns)
    except BaseException:
        for r in readers:
            r.close()
        raise


# --------------------------------------------------------------------------------------
# Inputs
# --------------------------------------------------------------------------------------


def _supported() -> str:
    return ", ".join(FRAME_SUFFIXES)


def _natural_key(p: Path | str) -> tuple:
    parts = re.split(r"(\d+)", str(p), flags=re.ASCII)
    return tuple((0, int(s), s) if i % 2 else (1, s.lower(), s) for i, s in enumerate(parts))


def _expand_inputs(inputs) -> list[Path]:
    """Paths from ``inputs`` (glob patterns expanded), each checked to exist and be supported."""
    if isinstance(inputs, str | os.PathLike):
        inputs = [inputs]
    out: list[Path] = []
    for item in inputs:
        s = os.fspath(item)
        p = Path(s)
        if any(ch in s for ch in _GLOB_CHARS) and not p.exists():
            matches = sorted(glob.glob(s, recursive=True), key=_natural_key)
            if not matches:
                raise InputError(f"{s}: no files match this pattern")
            files = [Path(m) for m in matches if Path(m).is_file() and is_frame_input(m)]
            if not files:
                raise InputError(
                    f"{s}: no image or video files match this pattern (supported: {_supported()})"
                )
            out.extend(files)
        else:
            out.append(p)
    if not out:
        raise InputError("no input files given (expected a video, TIFF stack or images)")
    for p in out:
        if not p.exists():
            raise InputError(f"{p}: no such file")
        if p.is_dir():
            raise InputError(f"{p}: is a folder, not an image or video file")
        if p.suffix.lower() not in FRAME_SUFFIXES and not is_label_array(p):
            what = repr(p.suffix) if p.suffix else "(no suffix)"
            raise InputError(f"{p}: unsupported file type {what} (supported: {_supported()})")
    return out


def _reason(e: BaseException) -> str:
    text = str(e).strip().splitlines()
    line = text[0].strip() if text else type(e).__name__
    return line if len(line) <= 160 else line[:157] + "..."


def _unreadable(p: Path, reason: str) -> InputError:
    return InputError(f"{p}: not a readable image ({reason})")


def _video_error(p: Path) -> InputError:
    return InputError(f"{p}: cannot read video (unreadable, truncated or unsupported codec)")


def _open_reader(p: Path, warns: list[str]):
    suffix = p.suffix.lower()
    if suffix in VIDEO_SUFFIXES:
        return _VideoReader(p, warns)
    if suffix in TIFF_SUFFIXES:
        return _TiffReader(p, warns)
    if suffix in LABEL_ARRAY_SUFFIXES:
        return _LabelArrayReader(p, warns)
    return _ImageReader(p, warns)


# --------------------------------------------------------------------------------------
# Frame and channel selection
# --------------------------------------------------------------------------------------


def _slice_spec(sl: slice) -> str:
    parts = ["" if v is None else str(v) for v in (sl.start, sl.stop, sl.step)]
    return ":".join(parts) if sl.step is not None else ":".join(parts[:2])


def _select_frames(sl: slice | None, n: int, where: str) -> list[int]:
    """Frame indices selected by ``sl`` over ``0..n-1``.

    Raises
    ------
    InputError
        Start or stop beyond the frames, a step <= 0, or an empty selection.
    """
    if sl is None:
        return list(range(n))
    spec = _slice_spec(sl)
    outside = InputError(
        f"--frames {spec}: outside {where} ({n} frames, 0-{n - 1})", option="frames"
    )
    try:
        start, stop, step = (None if v is None else int(v) for v in (sl.start, sl.stop, sl.step))
    except (TypeError, ValueError):
        raise InputError(
            f"--frames {spec}: START:STOP:STEP must be integers", option="frames"
        ) from None
    if step is not None and step <= 0:
        raise InputError(f"--frames {spec}: STEP must be > 0", option="frames")
    if start is not None and not -n <= start <= n - 1:
        raise outside
    if stop is not None and not -n <= stop <= n:
        raise outside
    idx = list(range(n)[slice(start, stop, step)])
    if not idx:
        raise outside
    return idx


def _check_channels(channels: Sequence[int] | None, n: int, where: str) -> list[int] | None:
    """The channel indices as a list (None for all), each checked to be in ``0..n-1``."""
    if channels is None:
        return None
    out = []
    for c in channels:
        try:
            i = int(c)
        except (TypeError, ValueError):
            raise InputError(
                f"--channels: {c!r} is not a channel number", option="channels"
            ) from None
        if not 0 <= i < n:
            raise InputError(
                f"--channels: channel {i} is out of range; {where} has {n} channel(s) (0-{n - 1})",
                option="channels",
            )
        out.append(i)
    if not out:
        raise InputError("--channels: give at least one channel", option="channels")
    return out


def _pick(frame: np.ndarray, channels: Sequence[int] | None) -> np.ndarray:
    """``frame[..., channels]`` as a contiguous ``(H, W, C)`` array."""
    if channels is None:
        return np.ascontiguousarray(frame)
    if len(channels) == 1:
        return np.ascontiguousarray(frame[..., channels[0] : channels[0] + 1])
    return np.ascontiguousarray(frame[..., list(channels)])


def _channel_names(n: int, colour: bool) -> tuple[str, ...]:
    if colour and n in (3, 4):
        return ("R", "G", "B", "A")[:n]
    return tuple(str(i) for i in range(n))


def _times(labels: np.ndarray, interval: float | None) -> tuple[np.ndarray, str]:
    if interval is not None:
        return labels.astype(np.float64) * interval, "s"
    return labels.astype(np.float64), "frame"


def _stem_labels(paths: Sequence[Path]) -> np.ndarray:
    """Integers ending the file stems if all have one, distinct and increasing; else 0..n-1."""
    nums = []
    for p in paths:
        m = re.search(r"(\d+)$", p.stem, flags=re.ASCII)
        if m is None:
            return np.arange(len(paths), dtype=np.int64)
        nums.append(int(m.group(1)))
    a = np.asarray(nums, dtype=np.int64)
    if a.size > 1 and not np.all(np.diff(a) > 0):
        return np.arange(len(paths), dtype=np.int64)
    return a


# --------------------------------------------------------------------------------------
# One input
# --------------------------------------------------------------------------------------


def _open_single(p: Path, frames, channels, warns: list[str]) -> FrameSource:
    reader = _open_reader(p, warns)
    try:
        sel = _select_frames(frames, reader.n_frames, str(p))
        reader.prime(sel[0])
        chans = _check_channels(channels, reader.n_channels, str(p))
        if isinstance(reader, _VideoReader):
            kind = "video"
        elif isinstance(reader, _TiffReader | _LabelArrayReader) and reader.n_frames > 1:
            kind = "stack"
        else:
            kind = "images"
        all_labels = _stem_labels([p]) if kind == "images" else np.arange(reader.n_frames)
        labels = np.asarray(all_labels, dtype=np.int64)[sel]
        times, units = _times(labels, reader.frame_interval)
        names = reader.channel_names
        return FrameSource(
            kind=kind,
            paths=(p,),
            height=reader.height,
            width=reader.width,
            n_channels=len(chans) if chans is not None else reader.n_channels,
            dtype=np.dtype(reader.dtype),
            frame_labels=labels,
            times=times,
            time_units=units,
            pixel_size=reader.pixel_size,
            frame_interval=reader.frame_interval,
            channel_names=tuple(names[c] for c in chans) if chans is not None else names,
            warnings=warns,
            _generate=lambda: reader.frames(sel, chans, labels),
            _closers=[reader.close],
        )
    except BaseException:
        reader.close()
        raise


# --------------------------------------------------------------------------------------
# Several inputs
# --------------------------------------------------------------------------------------


def _shape3(r) -> tuple[int, int, int]:
    return (r.n_frames, r.height, r.width)


def _decide_channel_files(readers: list, channel_files: bool | None) -> bool:
    if channel_files is True:
        return True
    multi = [r for r in readers if r.n_frames > 1]
    if channel_files is False:
        if multi:
            r = multi[0]
            raise InputError(
                f"{r.path}: has {r.n_frames} frames, but a sequence of files needs single "
                "images (or give one stack per channel)",
                option="channel_files",
            )
        return False
    if not multi:
        return False
    if len(multi) == len(readers):
        return True
    first = readers[0]
    other = next(r for r in readers[1:] if (r.n_frames > 1) != (first.n_frames > 1))
    raise InputError(
        f"{other.path}: shape (frames, H, W) {_shape3(other)} differs from {first.path} "
        f"{_shape3(first)}; give single images (a sequence) or stacks of equal length "
        "(one per channel)"
    )


def _open_sequence(readers: list, frames, channels, warns: list[str]) -> FrameSource:
    readers = sorted(readers, key=lambda r: _natural_key(r.path))
    paths = tuple(r.path for r in readers)
    where = f"{paths[0]}..{paths[-1].name}"
    sel = _select_frames(frames, len(readers), where)
    first = readers[sel[0]]
    for k in sel[1:]:
        r = readers[k]
        if (r.height, r.width) != (first.height, first.width):
            raise InputError(
                f"{r.path}: image size (H, W) {(r.height, r.width)} differs from "
                f"{first.path} {(first.height, first.width)}"
            )
    first.prime(0)
    chans = _check_channels(channels, first.n_channels, str(first.path))
    labels = _stem_labels(paths)[sel]
    times, units = _times(labels, None)
    ref = (first.height, first.width, first.n_channels, np.dtype(first.dtype))

    def generate() -> Iterator[np.ndarray | None]:
        for k, label in zip(sel, labels, strict=True):
            r = readers[k]
            try:
                frame = next(iter(r.frames([0], None, [int(label)])))
            finally:
                r.release()
            if frame is not None:
                got = (*frame.shape, frame.dtype)
                if got != ref:
                    raise InputError(
                        f"{r.path}: image (H, W, C, dtype) {_fmt(got)} differs from "
                        f"{first.path} {_fmt(ref)}"
                    )
                frame = _pick(frame, chans)
            yield frame

    names = first.channel_names
    return FrameSource(
        kind="images",
        paths=paths,
        height=first.height,
        width=first.width,
        n_channels=len(chans) if chans is not None else first.n_channels,
        dtype=np.dtype(first.dtype),
        frame_labels=labels,
        times=times,
        time_units=units,
        pixel_size=first.pixel_size,
        frame_interval=None,
        channel_names=tuple(names[c] for c in chans) if chans is not None else names,
        warnings=warns,
        _generate=generate,
        _closers=[r.close for r in readers],
    )


def _fmt(shape_dtype: tuple) -> str:
    *dims, dt = shape_dtype
    return f"({', '.join(str(d) for d in dims)}, {np.dtype(dt).name})"


def _open_channel_files(readers: list, frames, channels, warns: list[str]) -> FrameSource:
    first = readers[0]
    for r in readers[1:]:
        if _shape3(r) != _shape3(first):
            raise InputError(
                f"{r.path}: shape (frames, H, W) {_shape3(r)} differs from {first.path} "
                f"{_shape3(first)}; channel files must have equal shapes"
            )
    paths = tuple(r.path for r in readers)
    where = " + ".join(str(p) for p in paths)
    sel = _select_frames(frames, first.n_frames, where)
    for r in readers:
        r.prime(sel[0])
        if (r.height, r.width) != (first.height, first.width):
            raise InputError(
                f"{r.path}: shape (frames, H, W) {_shape3(r)} differs from {first.path} "
                f"{_shape3(first)}; channel files must have equal shapes"
            )
    # Global channel g -> (reader index, local channel).
    table = [(i, c) for i, r in enumerate(readers) for c in range(r.n_channels)]
    all_names = [
        r.path.stem if r.n_channels == 1 else f"{r.path.stem}:{name}"
        for r in readers
        for name in r.channel_names
    ]
    chans = _check_channels(channels, len(table), where)
    wanted = list(range(len(table))) if chans is None else chans
    used = sorted({table[g][0] for g in wanted})
    local = {i: sorted({table[g][1] for g in wanted if table[g][0] == i}) for i in used}
    order = [(table[g][0], local[table[g][0]].index(table[g][1])) for g in wanted]
    dtype = np.result_type(*(np.dtype(readers[i].dtype) for i in used))
    labels = np.arange(first.n_frames, dtype=np.int64)[sel]
    interval = next((r.frame_interval for r in readers if r.frame_interval), None)
    pixel = next((r.pixel_size for r in readers if r.pixel_size), None)
    times, units = _times(labels, interval)

    def generate() -> Iterator[np.ndarray | None]:
        streams = {i: readers[i].frames(sel, local[i], labels) for i in used}
        for _ in sel:
            got = {i: next(s) for i, s in streams.items()}
            if any(v is None for v in got.values()):
                yield None
                continue
            planes = [got[i][..., j] for i, j in order]
            yield np.stack(planes, axis=-1).astype(dtype, copy=False)

    return FrameSource(
        kind="channel-files",
        paths=paths,
        height=first.height,
        width=first.width,
        n_channels=len(wanted),
        dtype=np.dtype(dtype),
        frame_labels=labels,
        times=times,
        time_units=units,
        pixel_size=pixel,
        frame_interval=interval,
        channel_names=tuple(all_names[g] for g in wanted),
        warnings=warns,
        _generate=generate,
        _closers=[r.close for r in readers],
    )


# --------------------------------------------------------------------------------------
# Video
# --------------------------------------------------------------------------------------


def _bgr_to_rgb(frame: np.ndarray) -> np.ndarray:
    """OpenCV's (H, W) / BGR / BGRA frame as (H, W, C) in gray / RGB / RGBA order."""
    if frame.ndim == 2:
        return frame[:, :, None]
    if frame.shape[2] == 3:
        return np.ascontiguousarray(frame[:, :, ::-1])
    if frame.shape[2] == 4:
        return np.ascontiguousarray(frame[:, :, [2, 1, 0, 3]])
    return frame


def _quiet_ffmpeg() -> None:
    """Keep FFmpeg's own log lines ("moov atom not found") off stderr: a video that cannot
    be read is reported in one line of ours.  OpenCV reads the level once, when its FFmpeg
    backend first opens a file; a level the user set is kept."""
    os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")  # AV_LOG_QUIET


class _VideoReader:
    """A video read frame by frame with ``cv2.VideoCapture``."""

    def __init__(self, path: Path, warns: list[str]):
        import cv2

        self.path = path
        self._warns = warns
        self._cached: tuple[int, np.ndarray] | None = None
        self._pos = 0
        self._cap = None
        cap = self._open_capture()
        fps = float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
        count = cap.get(cv2.CAP_PROP_FRAME_COUNT)
        n = int(round(count)) if math.isfinite(count) else 0
        self.height = int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT) or 0)
        self.width = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH) or 0)
        if n <= 0:
            n = self._count_frames()
        if n <= 0:
            self.close()
            raise _video_error(path)
        self.n_frames = n
        self.frame_interval = 1.0 / fps if math.isfinite(fps) and fps > 0 else None
        self.pixel_size = None
        self.n_channels = 3
        self.channel_names = _channel_names(3, True)
        self.dtype = np.dtype(np.uint8)

    def _open_capture(self):
        _quiet_ffmpeg()
        import cv2

        self.close()
        cap = cv2.VideoCapture(str(self.path))
        if not cap.isOpened():
            cap.release()
            raise _video_error(self.path)
        self._cap = cap
        self._pos = 0
        return cap

    def _count_frames(self) -> int:
        n = 0
        while self._cap.grab():
            n += 1
        self._open_capture()
        return n

    def _seek(self, t: int) -> None:
        import cv2

        if t < self._pos or t - self._pos > _MAX_GRAB:
            if self._cap.set(cv2.CAP_PROP_POS_FRAMES, t):
                self._pos = t
            elif t < self._pos:
                self._open_capture()

    def _read(self, t: int) -> np.ndarray | None:
        """Frame ``t`` as (H, W, C) RGB, or None if it cannot be decoded."""
        if self._cached is not None and self._cached[0] == t:
            frame = self._cached[1]
            self._cached = None
            return frame
        self._cached = None
        if self._cap is None:
            self._open_capture()
        try:
            self._seek(t)
            while self._pos < t:
                if not self._cap.grab():
                    return None
                self._pos += 1
            ok, frame = self._cap.read()
        except Exception:
            return None
        self._pos += 1
        if not ok or frame is None:
            return None
        return _bgr_to_rgb(frame)

    def prime(self, t: int) -> None:
        """Read frame ``t`` now (kept for the first iteration); learn the frame shape."""
        frame = self._read(t)
        if frame is None:
            raise _video_error(self.path)
        self._cached = (t, frame)
        self.height, self.width, self.n_channels = frame.shape
        self.dtype = frame.dtype
        self.channel_names = _channel_names(self.n_channels, True)

    def frames(self, indices, channels, labels) -> Iterator[np.ndarray | None]:
        stopped = False
        for k, (t, label) in enumerate(zip(indices, labels, strict=True)):
            frame = None if stopped else self._read(int(t))
            if frame is None and not stopped:
                stopped = True
                rest = len(indices) - k - 1
                last = f"; the {rest} later selected frame(s) are missing too" if rest else ""
                _warn(
                    self._warns,
                    f"{self.path}: frame {int(label)} could not be decoded, the video stops "
                    f"decoding there{last}",
                )
            yield None if frame is None else _pick(frame, channels)

    def release(self) -> None:
        self.close()

    def close(self) -> None:
        cap, self._cap = self._cap, None
        if cap is not None:
            cap.release()


def _warn(warns: list[str], message: str) -> None:
    if message not in warns:
        warns.append(message)


# --------------------------------------------------------------------------------------
# TIFF
# --------------------------------------------------------------------------------------


_ENDS_EARLY = "the file ends before this page"


class _TiffReader:
    """A TIFF's first series, read page by page (frames x channel pages)."""

    def __init__(self, path: Path, warns: list[str]):
        self.path = path
        self._warns = warns
        self._tif = None
        self._series = None
        self._raw = None
        self._damaged = False
        self._ended = False
        with _library_log(warns, path):
            tif = self._open()
        try:
            with _library_log(warns, path):
                self._layout(tif)
            self.pixel_size = _tiff_pixel_size(tif, self._series.keyframe)
            self.frame_interval = _tiff_interval(tif) if len(self._frame_axes) <= 1 else None
        except InputError:
            self.close()
            raise
        except Exception as e:
            self.close()
            raise _unreadable(path, _reason(e)) from None
        if len(self._frame_axes) > 1:
            axes = ", ".join(self._frame_axes)
            _warn(warns, f"{path}: axes {axes} are flattened into {self.n_frames} frames")

    # -- layout --------------------------------------------------------------------------

    def _open(self):
        import tifffile

        try:
            tif = tifffile.TiffFile(self.path)
        except Exception as e:
            raise _unreadable(self.path, _reason(e)) from None
        try:
            series = tif.series[0]
        except Exception as e:
            tif.close()
            raise _unreadable(self.path, f"no image data: {_reason(e)}") from None
        self._tif, self._series = tif, series
        return tif

    def _layout(self, tif) -> None:
        series = self._series
        kf = series.keyframe
        axes, shape = str(series.axes), tuple(int(v) for v in series.shape)
        page_axes, page_shape = str(kf.axes), tuple(int(v) for v in kf.shape)
        k = len(page_axes)
        described = _imagej_layout(tif, page_axes, page_shape)
        if described is not None and math.prod(shape[: len(shape) - k]) != math.prod(
            described[1][: len(described[1]) - k]
        ):
            # tifffile fell back to the pages it found: the ImageJ description says more
            axes, shape = described
            self._damaged = True
        if (
            k == 0
            or not axes.endswith(page_axes)
            or shape[len(shape) - k :] != page_shape
            or page_axes not in ("YX", "YXS", "SYX")
        ):
            raise _unreadable(
                self.path, f"unsupported TIFF layout: axes {axes} with pages of axes {page_axes}"
            )
        lead_axes, lead_shape = axes[:-k], shape[:-k]
        self._page_axes, self._page_shape = page_axes, page_shape
        self._lead_shape = lead_shape
        self._frame_pos = [i for i, a in enumerate(lead_axes) if a not in "CS"]
        self._chan_pos = [i for i, a in enumerate(lead_axes) if a in "CS"]
        self._frame_axes = [lead_axes[i] for i in self._frame_pos]
        self._frame_shape = tuple(lead_shape[i] for i in self._frame_pos)
        self._chan_shape = tuple(lead_shape[i] for i in self._chan_pos)
        self._samples = page_shape[page_axes.index("S")] if "S" in page_axes else 1
        self.n_frames = math.prod(self._frame_shape)
        self.height = page_shape[page_axes.index("Y")]
        self.width = page_shape[page_axes.index("X")]
        n_lead_ch = math.prod(self._chan_shape)
        self.n_channels = n_lead_ch * self._samples
        self.dtype = np.dtype(kf.dtype)
        # PhotometricInterpretation MinIsWhite (0): raw 0 displays white.  Frames are
        # yielded as displayed (inverted), so a 1-bit mask whose raw 0 is the foreground
        # (as ImageJ and MATLAB write them) reads True there.
        self._min_is_white = int(getattr(kf, "photometric", 1)) == 0
        colour = int(getattr(kf, "photometric", 1)) == 2 and self._samples in (3, 4)
        samples = _channel_names(self._samples, colour)
        if n_lead_ch == 1:
            self.channel_names = samples if self._samples > 1 else ("0",)
        elif self._samples == 1:
            self.channel_names = tuple(str(c) for c in range(n_lead_ch))
        else:
            self.channel_names = tuple(f"{c}:{s}" for c in range(n_lead_ch) for s in samples)
        self._n_pages = math.prod(lead_shape)
        # pages missing from the IFD chain: ImageJ > 4 GB writes one IFD, a truncated file
        # has lost the IFDs at its end (tifffile's series may still count them)
        present = min(len(series.pages), len(tif.pages))
        self._use_raw = present < self._n_pages and self._raw_possible(kf)
        if self._use_raw:
            present = self._raw_layout()[3]
        elif len(series.pages) < self._n_pages:
            damage = "; the file is truncated or damaged" if self._damaged else ""
            raise _unreadable(
                self.path, f"only {present} of {self._n_pages} pages are present{damage}"
            )
        if present < self._n_pages:
            dims = " x ".join(f"{n} {a}" for a, n in zip(lead_axes, lead_shape, strict=True))
            per = self._n_pages // max(self.n_frames, 1)
            _warn(
                self._warns,
                f"{self.path}: truncated or damaged: it describes {self._n_pages} planes "
                f"({dims}), {present} are in the file; frames from {present // per} on "
                "are missing",
            )

    def _raw_possible(self, kf) -> bool:
        """Whether pages can be read at their offsets from the first (contiguous raw data)."""
        return (
            self._series.dataoffset is not None
            and int(kf.compression) == 1
            and kf.bitspersample % 8 == 0
            and bool(kf.is_contiguous)
        )

    def _raw_layout(self):
        """(dtype, bytes per page, data offset, pages present) of contiguous raw pages."""
        if self._raw is None:
            kf = self._series.keyframe
            dtype = np.dtype(kf.dtype).newbyteorder(self._tif.byteorder)
            page_bytes = math.prod(self._page_shape) * dtype.itemsize
            offset = int(self._series.dataoffset)
            n_avail = min(self._n_pages, max(0, (self.path.stat().st_size - offset) // page_bytes))
            self._raw = (dtype, page_bytes, offset, n_avail)
        return self._raw

    def _raw_page(self, i: int) -> np.ndarray:
        """Page ``i`` read from its byte offset: nothing stays mapped, so memory is one page
        whatever the length of the stack (a memory map would keep every page read resident)."""
        dtype, page_bytes, offset, n_avail = self._raw_layout()
        if i >= n_avail:
            raise _Undecodable(_ENDS_EARLY)
        fh = self._tif.filehandle
        fh.seek(offset + i * page_bytes)
        buf = fh.read(page_bytes)
        if len(buf) != page_bytes:
            raise _Undecodable(_ENDS_EARLY)
        return np.frombuffer(buf, dtype=dtype).reshape(self._page_shape).copy()

    # -- reading -------------------------------------------------------------------------

    def _ensure_open(self) -> None:
        if self._tif is None:
            with _library_log(self._warns, self.path):
                self._open()

    def _page_index(self, frame: int, lead_channel: int) -> int:
        if not self._lead_shape:
            return 0
        full = [0] * len(self._lead_shape)
        if self._frame_shape:
            for pos, v in zip(
                self._frame_pos, np.unravel_index(frame, self._frame_shape), strict=True
            ):
                full[pos] = int(v)
        if self._chan_shape:
            for pos, v in zip(
                self._chan_pos, np.unravel_index(lead_channel, self._chan_shape), strict=True
            ):
                full[pos] = int(v)
        return int(np.ravel_multi_index(tuple(full), self._lead_shape))

    def _page(self, i: int) -> np.ndarray:
        """Page ``i`` of the series as (H, W, S)."""
        if self._use_raw:
            a = self._raw_page(i)
        else:
            page = self._series.pages[i]
            if page is None:
                raise _Undecodable("the page is missing")
            a = np.asarray(page.asarray())
        if a.shape != self._page_shape:
            a = a.reshape(self._page_shape)
        if self._page_axes == "SYX":
            a = np.moveaxis(a, 0, -1)
        elif self._page_axes == "YX":
            a = a[:, :, None]
        a = a.astype(a.dtype.newbyteorder("="), copy=False)
        if self._min_is_white:
            a = _invert(a)
        return a

    def _frame(self, t: int, channels: Sequence[int] | None) -> np.ndarray:
        wanted = range(self.n_channels) if channels is None else channels
        if channels is None and len(self._chan_pos) == 0:
            return np.ascontiguousarray(self._page(self._page_index(t, 0)))
        planes: dict[int, np.ndarray] = {}
        out = []
        for c in wanted:
            lc, s = divmod(int(c), self._samples)
            if lc not in planes:
                planes[lc] = self._page(self._page_index(t, lc))
            out.append(planes[lc][:, :, s])
        return np.stack(out, axis=-1)

    def prime(self, t: int) -> None:
        """Nothing to do: the header gave the frame shape."""

    def frames(self, indices, channels, labels) -> Iterator[np.ndarray | None]:
        self._ensure_open()
        for t, label in zip(indices, labels, strict=True):
            try:
                with _library_log(self._warns, self.path):
                    frame = self._frame(int(t), channels)
            except InputError:
                raise
            except Exception as e:
                if not (isinstance(e, _Undecodable) and str(e) == _ENDS_EARLY):
                    text = f"frame {int(label)} could not be decoded ({_reason(e)})"
                elif not self._ended:  # one line for all the frames past the end
                    text = f"the file ends before frame {int(label)}; later frames are missing"
                    self._ended = True
                else:
                    text = None
                if text is not None:
                    _warn(self._warns, f"{self.path}: {text}")
                frame = None
            yield frame

    def release(self) -> None:
        """Close the file; it is reopened when frames are read."""
        self.close()

    def close(self) -> None:
        self._raw = None
        tif, self._tif, self._series = self._tif, None, None
        if tif is not None:
            tif.close()


def _imagej_layout(tif, page_axes: str, page_shape: tuple) -> tuple[str, tuple] | None:
    """(axes, shape) of the series an ImageJ file's description declares, or None.

    ImageJ hyperstacks order their planes T, Z, C (outermost first); ``images`` is their
    number.  Used to tell a truncated or damaged file, whose pages tifffile can no longer
    find, from a shorter movie.
    """
    try:
        meta = tif.imagej_metadata if tif.is_imagej else None
    except Exception:
        meta = None
    if not meta:
        return None
    try:
        images = int(meta.get("images", 1))
        dims = [(a, int(meta.get(key, 1))) for a, key in (("T", "frames"), ("Z", "slices"))]
        dims.append(("C", int(meta.get("channels", 1))))
    except (TypeError, ValueError):
        return None
    if images <= 1:
        return None
    dims = [(a, n) for a, n in dims if n > 1]
    if math.prod(n for _, n in dims) != images:
        dims = [("I", images)]
    axes = "".join(a for a, _ in dims) + page_axes
    return axes, tuple(n for _, n in dims) + tuple(page_shape)


class _LogLines(logging.Handler):
    """Collects a library's log records as warning lines of one input."""

    def __init__(self, warns: list[str], path: Path):
        super().__init__(logging.WARNING)
        self._warns, self._path = warns, path

    def emit(self, record: logging.LogRecord) -> None:
        text = " ".join(record.getMessage().split())
        text = re.sub(r"^<[^>]*>\s*", "", text)  # tifffile's "<tifffile.TiffFile 'x'>"
        _warn(self._warns, f"{self._path}: {text}")


@contextlib.contextmanager
def _library_log(warns: list[str], path: Path):
    """Route tifffile's log messages into ``warns`` instead of stderr while reading."""
    log = logging.getLogger("tifffile")
    handler = _LogLines(warns, path)
    propagate = log.propagate
    log.addHandler(handler)
    log.propagate = False
    try:
        yield
    finally:
        log.removeHandler(handler)
        log.propagate = propagate


def _invert(a: np.ndarray) -> np.ndarray:
    """Display values of a MinIsWhite page: ``~a`` (bool), ``max - a`` (integer), ``-a``."""
    if a.dtype == np.bool_:
        return ~a
    if np.issubdtype(a.dtype, np.integer):
        return (np.iinfo(a.dtype).max - a).astype(a.dtype)
    return -a


def _norm_unit(unit) -> str:
    u = str(unit).strip().lower()
    for micro in ("\\u00b5", "\\xb5", "\u00b5", "\u03bc"):
        u = u.replace(micro, "u")
    return u.replace("\u00e5", "a").rstrip(".")


def _xres(kf) -> float | None:
    """Pixels per resolution unit along x, or None."""
    tag = kf.tags.get("XResolution")
    if tag is None:
        return None
    v = tag.value
    try:
        x = float(v[0]) / float(v[1]) if isinstance(v, tuple | list) else float(v)
    except (TypeError, ValueError, ZeroDivisionError, IndexError):
        return None
    return x if math.isfinite(x) and x > 0 else None


def _tiff_pixel_size(tif, kf) -> float | None:
    """Micrometres per pixel: ImageJ unit + XResolution, OME PhysicalSizeX, or a cm unit."""
    xres = _xres(kf)
    ij = tif.imagej_metadata if tif.is_imagej else None
    if ij and ij.get("unit"):
        factor = _LENGTH_UM.get(_norm_unit(ij["unit"]))
        return factor / xres if factor is not None and xres is not None else None
    if tif.is_ome:
        size = _ome_pixel_size(tif.ome_metadata)
        if size is not None:
            return size
    unit = kf.tags.get("ResolutionUnit")
    if unit is not None and xres is not None:
        try:
            if int(unit.value) == 3:
                return 1e4 / xres
        except (TypeError, ValueError):
            pass
    return None


def _tiff_interval(tif) -> float | None:
    """Seconds between frames: ImageJ finterval (tunit), or OME TimeIncrement."""
    ij = tif.imagej_metadata if tif.is_imagej else None
    if ij and ij.get("finterval"):
        factor = _TIME_S.get(_norm_unit(ij.get("tunit", "s")))
        try:
            v = float(ij["finterval"])
        except (TypeError, ValueError):
            return None
        return v * factor if factor is not None and math.isfinite(v) and v > 0 else None
    if tif.is_ome:
        px = _ome_pixels(tif.ome_metadata)
        if px is not None and px.get("TimeIncrement"):
            return _positive(px.get("TimeIncrement"), px.get("TimeIncrementUnit", "s"), _TIME_S)
    return None


def _ome_pixels(xml: str | None) -> dict | None:
    """Attributes of the first ``Pixels`` element of OME-XML, or None."""
    if not xml:
        return None
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(xml)
    except ET.ParseError:
        return None
    for el in root.iter():
        if el.tag == "Pixels" or el.tag.endswith("}Pixels"):
            return dict(el.attrib)
    return None


def _ome_pixel_size(xml: str | None) -> float | None:
    px = _ome_pixels(xml)
    if px is None or not px.get("PhysicalSizeX"):
        return None
    return _positive(px["PhysicalSizeX"], px.get("PhysicalSizeXUnit", "\u00b5m"), _LENGTH_UM)


def _positive(value, unit, table: dict[str, float]) -> float | None:
    factor = table.get(_norm_unit(unit))
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v * factor if factor is not None and math.isfinite(v) and v > 0 else None


# --------------------------------------------------------------------------------------
# PNG, JPEG, BMP
# --------------------------------------------------------------------------------------


def _decode_image(p: Path, warns: list[str] | None = None) -> np.ndarray:
    """A PNG/JPEG/BMP as (H, W, C) (gray, RGB or RGBA), in its own dtype.

    What the decoding libraries print goes into the error, or into ``warns``."""
    import cv2

    try:
        data = np.fromfile(p, dtype=np.uint8)
    except OSError as e:
        raise _Undecodable(e.strerror or _reason(e)) from None
    with _captured_stderr() as said:
        img = cv2.imdecode(data, cv2.IMREAD_UNCHANGED) if data.size else None
    if img is None:
        detail = f": {said[0]}" if said else ""
        raise _Undecodable(f"OpenCV cannot decode it{detail}")
    if said and warns is not None:  # decoded, with a complaint ("Premature end of JPEG")
        _warn(warns, f"{p}: {said[0]}")
    return _bgr_to_rgb(img)


@contextlib.contextmanager
def _captured_stderr():
    """Capture what C libraries (libpng, libjpeg) write to file descriptor 2 while decoding.

    Yields a list that receives the lines written ("libpng error: PNG input buffer is
    incomplete"), so that they become part of our one line instead of preceding it.
    """
    import sys
    import tempfile

    lines: list[str] = []
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):  # no real stderr (a test runner's)
        fd = 2
    sys.stderr.flush()
    try:
        saved = os.dup(fd)
    except OSError:
        yield lines
        return
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), fd)
        try:
            yield lines
        finally:
            os.dup2(saved, fd)
            os.close(saved)
            sink.seek(0)
            text = sink.read(4096).decode("utf-8", "replace")
            lines.extend(" ".join(t.split()) for t in text.splitlines() if t.strip())


def _image_size(p: Path) -> tuple[int, int] | None:
    """(H, W) from the file header (Pillow), or None if Pillow cannot tell."""
    try:
        from PIL import Image
    except ImportError:
        return None
    try:
        with _pywarnings.catch_warnings():
            _pywarnings.simplefilter("ignore")
            with Image.open(p) as im:
                w, h = im.size
    except Exception:
        return None
    return int(h), int(w)


class _ImageReader:
    """One PNG, JPEG or BMP file: a single frame decoded with OpenCV."""

    n_frames = 1

    def __init__(self, path: Path, warns: list[str]):
        self.path = path
        self._warns = warns
        self._cached: np.ndarray | None = None
        self.pixel_size = None
        self.frame_interval = None
        size = _image_size(path)
        if size is None:
            self.prime(0)
        else:
            self.height, self.width = size
            self.n_channels = None
            self.dtype = None
            self.channel_names = ()

    def prime(self, t: int = 0) -> None:
        """Decode the image now (kept for the first iteration); learn its shape and dtype."""
        if self._cached is not None:
            return
        try:
            img = _decode_image(self.path, self._warns)
        except _Undecodable as e:
            raise _unreadable(self.path, str(e)) from None
        self._cached = img
        self.height, self.width, self.n_channels = img.shape
        self.dtype = img.dtype
        self.channel_names = _channel_names(self.n_channels, True)

    def frames(self, indices, channels, labels) -> Iterator[np.ndarray | None]:
        for _t, label in zip(indices, labels, strict=True):
            img, self._cached = self._cached, None
            if img is None:
                try:
                    img = _decode_image(self.path, self._warns)
                except _Undecodable as e:
                    _warn(
                        self._warns, f"{self.path}: frame {int(label)} could not be decoded ({e})"
                    )
            yield None if img is None else _pick(img, channels)

    def release(self) -> None:
        self._cached = None

    def close(self) -> None:
        self._cached = None


class _LabelArrayReader:
    """A ``.npy`` label image (Y, X) or stack (T, Y, X) of integers, memory-mapped."""

    n_channels = 1
    pixel_size = None
    frame_interval = None
    channel_names = ("0",)

    def __init__(self, path: Path, warns: list[str]):
        self.path = path
        try:
            arr = np.load(path, mmap_mode="r", allow_pickle=False)
        except (OSError, ValueError) as e:
            raise _unreadable(path, _reason(e)) from None
        if arr.dtype.kind not in "iu" or arr.ndim not in (2, 3):
            raise _unreadable(
                path, f"a label array is (Y, X) or (T, Y, X) integers; got {arr.dtype} {arr.shape}"
            )
        self._arr = arr if arr.ndim == 3 else arr[None]
        self.n_frames, self.height, self.width = self._arr.shape
        self.dtype = self._arr.dtype

    def prime(self, t: int = 0) -> None:
        """Nothing to decode: the array is memory-mapped."""

    def frames(self, indices, channels, labels) -> Iterator[np.ndarray | None]:
        for t in indices:
            yield _pick(np.asarray(self._arr[t])[:, :, None], channels)

    def release(self) -> None:
        """Nothing is cached."""

    def close(self) -> None:
        self._arr = None

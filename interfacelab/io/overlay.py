"""Overlay images: the traced interfaces drawn over the microscopy frames.

``interfacelab extract --overlay out.png|out.mp4`` writes one of these so that a user sees at
a glance what was measured: each frame is contrast-stretched to 8-bit RGB, the segmentation
classes are tinted faintly over it, and the stored (single-valued) profiles are drawn as
strong anti-aliased lines (interface 0 yellow, interface 1 red, any other white) over the
raw traced contours, drawn thin and faint in the same colours, so that what the overhang
rule dropped shows as faint line without a strong one; the frame label is in the top-left
corner.

A frame without an interface can carry its *diagnostic*: the smoothed signal maps the
segmentation thresholded (:meth:`OverlayWriter.add` ``signals``), drawn beside the frame in
false colour with the class boundary at the threshold used, and under them the histogram
of each signal with the threshold used (red) and a suggested one (green, dashed) marked,
under the reason the frame failed.

Outputs
-------
``.png``, one frame
    The rendered frame.
``.png``, several frames
    A contact sheet of up to 16 frames chosen evenly among the ``n_frames`` (by the position
    of the :meth:`OverlayWriter.add` call), in a near-square grid; only the chosen frames are
    rendered and kept in memory, as tiles small enough that the sheet's longer side is at
    most about 2400 px.
``.mp4``
    Every frame, streamed to disk as it comes (codec ``mp4v``).

Files are written atomically: nothing appears at the target until :meth:`OverlayWriter.close`
succeeds, and an exception inside the ``with`` block leaves neither the target nor a
temporary file behind.  Existing outputs are refused unless ``force`` is set, checked when
the writer is created, before any work is done.
"""

from __future__ import annotations

import contextlib
import math
import operator
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from types import TracebackType

import cv2
import numpy as np

from interfacelab.errors import DiskFullError, InputError
from interfacelab.io.atomic import atomic_path, check_output
from interfacelab.limits import disk_full_message, free_space
from interfacelab.signals import note_written
from interfacelab.validation import require_positive

__all__ = ["OVERLAY_SUFFIXES", "OverlayWriter"]

OVERLAY_SUFFIXES = (".png", ".mp4")

# Colours are RGB (frames are rendered in RGB and flipped to BGR only when written).
_INTERFACE_COLOURS = ((255, 255, 0), (255, 0, 0))  # interface 0 yellow, 1 red
_OTHER_COLOUR = (255, 255, 255)
_CLASS_TINTS = {1: (255, 140, 0), 2: (0, 200, 255)}  # class A orange, class B cyan
_TINT_ALPHA = 0.25
_RAW_ALPHA = 0.55  # opacity of the raw traced contours under the stored profiles
_USED_COLOUR = (255, 60, 60)  # histogram: threshold used
_SUGGESTED_COLOUR = (60, 230, 60)  # histogram: suggested threshold
_HIST_BINS = 96
_DIAGNOSTIC_SIDE = 1200  # a failed frame's composite is at least this wide or tall (px)
_OUTLINE = ((-1, -1), (-1, 1), (1, -1), (1, 1), (0, -1), (0, 1), (-1, 0), (1, 0))
_PERCENTILES = (0.5, 99.5)
_SAMPLE_PIXELS = 1 << 18  # about this many pixels are used for the percentiles
# OpenCV's own log lines (a failed MP4 write) must not reach stderr: failures are ours to say.
cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)

_MIN_FREE = 64 << 10  # bytes that must stay free while an MP4 is written
_SHIFT = 4  # sub-pixel bits of cv2 drawing coordinates (1/16 px)
_COORD_LIMIT = 1.0e6  # polyline coordinates are clipped to +-this (int32 after the shift)
_MONTAGE_TILES = 16
_MONTAGE_SIDE = 2400
_MONTAGE_GAP = 4  # px between tiles
_MONTAGE_BACKGROUND = (40, 40, 40)
_FOURCC = "mp4v"


class OverlayWriter:
    """Write rendered overlay frames to a PNG (frame or contact sheet) or an MP4 movie.

    Use as a context manager: on normal exit the file is written atomically (:meth:`close`);
    on an exception nothing is written.  ::

        with OverlayWriter("out.png", n_frames=len(frames)) as ov:
            for label, img, cls, lines in frames:
                ov.add(label, img, cls, lines)

    Parameters
    ----------
    path : str or os.PathLike
        Output file; must end in ``.png`` or ``.mp4`` (any case).  Missing parent folders
        are created when it is written.
    n_frames : int
        Number of frames that will be added (>= 1).  With a PNG it decides between a single
        frame (1) and a contact sheet (> 1) and which frames go on the sheet.
    force : bool, optional
        Overwrite an existing output.
    fps : float, optional
        Frame rate of an MP4.
    max_side : int, optional
        Frames longer than this (px) on their longer side are downscaled before drawing.

    Raises
    ------
    InputError
        If the suffix is not ``.png``/``.mp4``, the output exists and ``force`` is False,
        its folder cannot be used, or (MP4) this OpenCV build cannot write MP4 files.
    ValueError
        If ``n_frames`` < 1 or ``max_side`` < 16.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        *,
        n_frames: int,
        force: bool = False,
        fps: float = 10.0,
        max_side: int = 1600,
    ):
        p = Path(path)
        suffix = p.suffix.lower()
        if suffix not in OVERLAY_SUFFIXES:
            raise InputError(f"{path}: --overlay must end in .png or .mp4", option="overlay")
        self._path = check_output(p, force=force, option="overlay")
        self._suffix = suffix
        self._force = bool(force)
        self._n_frames = operator.index(n_frames)
        if self._n_frames < 1:
            raise ValueError(f"n_frames must be >= 1; got {n_frames!r}")
        self._max_side = operator.index(max_side)
        if self._max_side < 16:
            raise ValueError(f"max_side must be >= 16; got {max_side!r}")
        self._fps = require_positive("fps", fps)
        self._count = 0  # add() calls so far
        self._closed = False

        # PNG: tiles chosen for the sheet, by call position -> rendered RGB frame.
        self._tiles: dict[int, np.ndarray] = {}
        if self._n_frames == 1:
            self._chosen = {0}
            self._render_side = self._max_side
            self._grid = 1
        else:
            k = min(_MONTAGE_TILES, self._n_frames)
            picks = np.rint(np.linspace(0, self._n_frames - 1, k)).astype(int)
            self._chosen = {int(i) for i in picks}
            cols, rows = _grid_shape(len(self._chosen))
            self._grid = max(cols, rows)
            tile = (_MONTAGE_SIDE - (self._grid - 1) * _MONTAGE_GAP) // self._grid
            self._render_side = max(16, min(self._max_side, tile))

        # MP4: opened at the first frame, which fixes the size.
        self._writer: cv2.VideoWriter | None = None
        self._frame_size: tuple[int, int] | None = None  # (height, width), both even
        self._tmp: Path | None = None
        if self._suffix == ".mp4":
            _probe_mp4(self._path, self._fps)

    # ------------------------------------------------------------------ context manager

    def __enter__(self) -> OverlayWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            self.close()
        else:
            self._abort()

    def __del__(self) -> None:  # never leave a temporary MP4 behind
        with contextlib.suppress(Exception):
            if not self._closed:
                self._abort()

    @property
    def path(self) -> Path:
        """The output file."""
        return self._path

    # ------------------------------------------------------------------ frames

    def add(
        self,
        label: int,
        image: np.ndarray,
        classes: np.ndarray | None,
        polylines: Sequence[np.ndarray],
        *,
        note: str | None = None,
        raw: Sequence[np.ndarray] | None = None,
        signals: Sequence[np.ndarray] | None = None,
        thresholds: Sequence[float] | None = None,
        suggested: Sequence[float] | None = None,
        signal_names: Sequence[str] | None = None,
    ) -> None:
        """Render one frame and add it to the output.

        Parameters
        ----------
        label : int
            Frame label shown in the corner (``"frame {label}"``).
        image : ndarray, shape (H, W) or (H, W, C)
            The frame, any numeric dtype.  Each channel is contrast-stretched between its
            0.5th and 99.5th percentiles (non-finite pixels are shown black).  C == 1: gray;
            C == 2: channel 0 green, channel 1 magenta; C >= 3: the first three as RGB.
        classes : ndarray of int, shape (H, W), or None
            Class map: 0 background (untinted), 1 class A (orange), 2 class B (cyan); other
            values untinted.  None: no tint.
        polylines : sequence of ndarray, each shape (m, 2)
            Interface ``i`` as ``(row, col)`` pixel coordinates, origin at the centre of the
            top-left pixel, sub-pixel.  Non-finite rows split a line.  Interface 0 is drawn
            yellow, 1 red, others white.  These are what was measured (the stored
            profiles), drawn strongly.
        note : str, optional
            Text under the label, e.g. ``"no interface: ..."`` (wrapped to the width).
        raw : sequence of ndarray, each shape (m, 2), optional
            The raw traced contours, ``(row, col)``, drawn thin and faint in the colour of
            the polyline of the same index (under it).
        signals : sequence of ndarray, each shape (H, W), optional
            Diagnostic: the signal maps that were thresholded (e.g. local contrast).  Given,
            the frame is drawn with one false-colour panel per signal beside it and a
            histogram of each signal under it.
        thresholds, suggested : sequence of float, optional
            Per signal, the threshold used and a suggested one (NaN: none), marked on the
            histograms and (used) as a white contour on the maps.
        signal_names : sequence of str, optional
            Per signal, the name written over its panel.

        Raises
        ------
        ValueError
            If the arrays have the wrong shapes, the writer is closed, or more than
            ``n_frames`` frames are added.
        InputError
            (MP4) If the video writer cannot be opened.
        """
        if self._closed:
            raise ValueError(f"{self._path}: overlay writer is closed")
        if self._count >= self._n_frames:
            raise ValueError(f"{self._path}: more than n_frames={self._n_frames} frames added")
        position = self._count
        extra = {
            "note": note,
            "raw": raw,
            "signals": signals,
            "thresholds": thresholds,
            "suggested": suggested,
            "signal_names": signal_names,
        }
        if self._suffix == ".png":
            if position in self._chosen:  # other frames are not rendered at all
                self._tiles[position] = render_frame(
                    label, image, classes, polylines, max_side=self._render_side, **extra
                )
        else:
            rgb = render_frame(label, image, classes, polylines, max_side=self._max_side, **extra)
            self._write_video_frame(rgb)
        self._count += 1  # a frame that failed to render does not count

    def close(self) -> None:
        """Write the output (PNG) or finish it (MP4) and move it onto :attr:`path`.

        With fewer frames added than ``n_frames`` the output holds those that were added;
        with none, no file is written.  Calling it again does nothing.

        Raises
        ------
        InputError
            If the output appeared in the meantime and ``force`` is False.
        """
        if self._closed:
            return
        self._closed = True
        if self._suffix == ".png":
            tiles = [self._tiles[i] for i in sorted(self._tiles)]
            self._tiles = {}
            if not tiles:
                return
            rgb = tiles[0] if self._n_frames == 1 else _montage(tiles)
            ok, buf = cv2.imencode(".png", np.ascontiguousarray(rgb[:, :, ::-1]))
            if not ok:  # pragma: no cover - PNG encoding is always available
                raise InputError(f"{self._path}: cannot encode PNG", option="overlay")
            with atomic_path(self._path, force=self._force) as tmp:
                tmp.write_bytes(buf.tobytes())
            return
        writer, tmp = self._writer, self._tmp
        self._writer = None
        if writer is None or tmp is None:
            return
        try:
            writer.release()
            if self._path.exists() and not self._force:  # appeared while we worked
                raise InputError(
                    f"{self._path}: output exists; pass --force to overwrite it", option="overlay"
                )
            os.replace(tmp, self._path)
            note_written(self._path)
        finally:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
            self._tmp = None

    # ------------------------------------------------------------------ internals

    def _abort(self) -> None:
        """Discard everything: release the video writer and delete its temporary file."""
        self._closed = True
        self._tiles = {}
        writer, self._writer = self._writer, None
        if writer is not None:
            with contextlib.suppress(Exception):
                writer.release()
        tmp, self._tmp = self._tmp, None
        if tmp is not None:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()

    def _write_video_frame(self, rgb: np.ndarray) -> None:
        if self._writer is None:
            h, w = rgb.shape[:2]
            h, w = h + h % 2, w + w % 2
            self._path.parent.mkdir(parents=True, exist_ok=True)
            tmp = self._path.with_name(f".{self._path.stem}.tmp-{os.getpid()}{self._suffix}")
            writer = cv2.VideoWriter(
                str(tmp), cv2.VideoWriter.fourcc(*_FOURCC), self._fps, (w, h), True
            )
            self._tmp = tmp  # set before the check so that _abort removes any stub file
            if not writer.isOpened():
                writer.release()
                self._abort()
                raise InputError(
                    f"{self._path}: cannot write MP4 with this OpenCV build", option="overlay"
                )
            self._writer, self._frame_size = writer, (h, w)
        assert self._frame_size is not None
        frame = _fit(rgb, self._frame_size)
        self._writer.write(np.ascontiguousarray(frame[:, :, ::-1]))
        # OpenCV reports a failed write only in its log: a full disk is seen here
        tmp_path = self._tmp
        if free_space(tmp_path) < _MIN_FREE:
            message = disk_full_message(self._path, written=tmp_path)
            self._abort()
            raise DiskFullError(message)


# ---------------------------------------------------------------------------- rendering


def render_frame(
    label: int,
    image: np.ndarray,
    classes: np.ndarray | None,
    polylines: Sequence[np.ndarray],
    *,
    note: str | None = None,
    max_side: int = 1600,
    raw: Sequence[np.ndarray] | None = None,
    signals: Sequence[np.ndarray] | None = None,
    thresholds: Sequence[float] | None = None,
    suggested: Sequence[float] | None = None,
    signal_names: Sequence[str] | None = None,
) -> np.ndarray:
    """Render one overlay frame; see :meth:`OverlayWriter.add` for the parameters.

    Returns
    -------
    ndarray of uint8, shape (h, w, 3)
        RGB; ``(h, w) == (H, W)`` unless the frame was downscaled so that ``max(h, w) ==
        max_side``.  With ``signals`` (a diagnostic), a composite: the frame and one panel
        per signal side by side (longer side of the row at most ``max_side``), the reason
        and the histograms under them.
    """
    img = _as_image(image)
    height, width = img.shape[:2]
    if classes is not None and np.shape(classes) != (height, width):
        raise ValueError(f"classes must have shape {(height, width)}; got {np.shape(classes)}")
    if signals:
        return _render_diagnostic(
            label,
            img,
            classes,
            polylines,
            raw,
            note=note,
            max_side=max_side,
            signals=signals,
            thresholds=thresholds,
            suggested=suggested,
            names=signal_names,
        )
    rgb, sy, sx = _render_image(img, classes, max_side)
    _draw_lines(rgb, polylines, raw, sy, sx)
    lines = [f"frame {label}"] + (_wrap(note, rgb.shape[1]) if note else [])
    _draw_text(rgb, lines)
    return rgb


def _as_image(image: np.ndarray) -> np.ndarray:
    """``image`` as (H, W, C), checked."""
    img = np.asarray(image)
    if img.ndim == 2:
        img = img[:, :, None]
    if img.ndim != 3 or img.shape[2] < 1 or img.shape[0] < 1 or img.shape[1] < 1:
        raise ValueError(f"image must have shape (H, W) or (H, W, C); got {np.shape(image)}")
    if img.dtype == bool:
        img = img.astype(np.uint8)
    if not (np.issubdtype(img.dtype, np.integer) or np.issubdtype(img.dtype, np.floating)):
        raise ValueError(f"image must be integer or real; got dtype {img.dtype}")
    return img


def _render_size(height: int, width: int, max_side: int) -> tuple[int, int]:
    scale = min(1.0, max_side / max(height, width))
    if scale < 1.0:
        return max(1, round(height * scale)), max(1, round(width * scale))
    return height, width


def _render_image(img: np.ndarray, classes, max_side: int, size: tuple[int, int] | None = None):
    """The (H, W, C) frame stretched to RGB and tinted, downscaled to fit ``max_side`` (or
    resized to ``size``); returns it and the scale (sy, sx)."""
    height, width = img.shape[:2]
    size = size or _render_size(height, width, max_side)
    n_ch = img.shape[2]
    chans = [_stretch(img[:, :, c], size) for c in range(min(n_ch, 3))]
    if n_ch == 1:
        rgb = np.stack([chans[0]] * 3, axis=-1)
    elif n_ch == 2:  # channel 0 green, channel 1 magenta
        rgb = np.stack([chans[1], chans[0], chans[1]], axis=-1)
    else:
        rgb = np.stack(chans, axis=-1)
    if classes is not None:
        _tint(rgb, np.asarray(classes), size)
    return rgb, size[0] / height, size[1] / width


def _draw_lines(rgb, polylines, raw, sy: float, sx: float) -> None:
    """Raw contours thin and faint, then the stored profiles strong, in place."""
    strong = max(2, round(max(rgb.shape[:2]) / 500))
    if raw:
        layer = rgb.copy()
        for i, line in enumerate(raw):
            _draw_polyline(layer, line, sy, sx, _colour(i), 1)
        cv2.addWeighted(layer, _RAW_ALPHA, rgb, 1.0 - _RAW_ALPHA, 0.0, dst=rgb)
    for i, line in enumerate(polylines):
        _draw_polyline(rgb, line, sy, sx, _colour(i), strong)


def _colour(i: int) -> tuple[int, int, int]:
    return _INTERFACE_COLOURS[i] if i < len(_INTERFACE_COLOURS) else _OTHER_COLOUR


def _render_diagnostic(
    label, img, classes, polylines, raw, *, note, max_side, signals, thresholds, suggested, names
) -> np.ndarray:
    """Frame | signal maps side by side, the reason and a histogram per signal under them."""
    height, width = img.shape[:2]
    n = len(signals)
    thresholds = list(thresholds or []) + [math.nan] * n
    suggested = list(suggested or []) + [math.nan] * n
    names = list(names or []) + [f"signal {i}" for i in range(len(names or []), n)]
    # the composite fits the box the frame alone would fill (so tiles of a contact sheet
    # stay alike), raised to _DIAGNOSTIC_SIDE for small frames so that it stays legible
    box_h, box_w = _render_size(height, width, max_side)
    grow = min(max_side, _DIAGNOSTIC_SIDE) / max(box_h, box_w)
    if grow > 1.0:
        box_h, box_w = round(box_h * grow), round(box_w * grow)
    gap = _MONTAGE_GAP
    pw = min((box_w - n * gap) / (n + 1), 0.75 * (box_h - gap) * width / height)
    pw = max(16, int(pw))
    ph = max(16, round(pw * height / width))
    frame_rgb, sy, sx = _render_image(img, classes, max_side, size=(ph, pw))
    _draw_lines(frame_rgb, polylines, raw, sy, sx)
    _draw_text(frame_rgb, [f"frame {label}"])
    panels = [frame_rgb]
    for i, sig in enumerate(signals):
        sig = np.asarray(sig, dtype=np.float32)
        if sig.shape != (height, width):
            raise ValueError(f"signals must have shape {(height, width)}; got {sig.shape}")
        panels.append(_signal_panel(sig, (ph, pw), thresholds[i], names[i]))
    hist_h = max(60, ph // 3)
    text = np.zeros((hist_h, pw, 3), np.uint8)
    text[:] = _MONTAGE_BACKGROUND
    _draw_text(text, _wrap(note or "no interface", pw), scale_for=max(ph, pw))
    strip = [text] + [
        _histogram_panel(sig, (hist_h, pw), thresholds[i], suggested[i])
        for i, sig in enumerate(signals)
    ]
    out = np.empty((ph + gap + hist_h, (n + 1) * pw + n * gap, 3), np.uint8)
    out[:] = _MONTAGE_BACKGROUND
    for j, (top, bottom) in enumerate(zip(panels, strip, strict=True)):
        x0 = j * (pw + gap)
        out[:ph, x0 : x0 + pw] = top
        out[ph + gap :, x0 : x0 + pw] = bottom
    return out


def _finite_sample(sig: np.ndarray) -> np.ndarray:
    h, w = sig.shape
    step = max(1, math.ceil(math.sqrt(h * w / _SAMPLE_PIXELS)))
    sample = sig[::step, ::step].ravel()
    return sample[np.isfinite(sample)]


def _signal_panel(sig: np.ndarray, size: tuple[int, int], threshold: float, name: str):
    """False-colour map of one signal, its class boundary at ``threshold`` in white."""
    sample = _finite_sample(sig)
    lo, hi = (float(v) for v in np.percentile(sample, _PERCENTILES)) if sample.size else (0, 1)
    if not hi > lo:
        hi = lo + 1.0
    small = cv2.resize(sig, (size[1], size[0]), interpolation=cv2.INTER_AREA)
    small = np.nan_to_num(small, nan=lo, posinf=hi, neginf=lo)
    grey = np.clip((small - lo) * (255.0 / (hi - lo)) + 0.5, 0, 255).astype(np.uint8)
    rgb = np.ascontiguousarray(cv2.applyColorMap(grey, cv2.COLORMAP_VIRIDIS)[:, :, ::-1])
    if np.isfinite(threshold):
        mask = (small > threshold).astype(np.uint8)
        contours, _ = cv2.findContours(mask, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
        cv2.drawContours(rgb, contours, -1, (255, 255, 255), 1, cv2.LINE_AA)
    _draw_text(rgb, [name])
    return rgb


def _histogram_panel(sig, size: tuple[int, int], threshold: float, suggested: float):
    """Histogram (square-root counts) of a signal with the used and suggested thresholds."""
    h, w = size
    out = np.zeros((h, w, 3), np.uint8)
    out[:] = (25, 25, 25)
    sample = _finite_sample(np.asarray(sig, dtype=np.float32))
    if sample.size == 0:
        _draw_text(out, ["no finite values"])
        return out
    lo, hi = (float(v) for v in np.percentile(sample, _PERCENTILES))
    marks = [v for v in (threshold, suggested) if np.isfinite(v)]
    lo, hi = min([lo, *marks]), max([hi, *marks])
    tiny = 1e-6 * max(1.0, abs(lo), abs(hi))
    pad = 0.04 * (hi - lo) if hi - lo > tiny else 0.05 * max(1.0, abs(lo))
    lo, hi = lo - pad, hi + pad
    counts, _ = np.histogram(sample, bins=_HIST_BINS, range=(lo, hi))
    font = cv2.FONT_HERSHEY_SIMPLEX
    fs = max(0.3, min(1.0, w / 900))
    (_, th), _ = cv2.getTextSize("0", font, fs, 1)
    top, bottom = 2 * th + 8, h - th - 6  # room for the legend above, the range below
    if bottom - top < 8:
        top, bottom = 2, h - 2
    peak = math.sqrt(float(counts.max())) or 1.0

    def x_of(v: float) -> int:
        return round((v - lo) / (hi - lo) * (w - 1))

    for b, c in enumerate(counts):
        if c == 0:
            continue
        x0, x1 = round(b * w / _HIST_BINS), max(round((b + 1) * w / _HIST_BINS) - 1, 0)
        y = bottom - round(math.sqrt(float(c)) / peak * (bottom - top))
        cv2.rectangle(out, (x0, y), (x1, bottom), (190, 190, 190), -1)
    if np.isfinite(threshold):
        x = x_of(threshold)
        cv2.line(out, (x, top), (x, bottom), _USED_COLOUR, 2)
    if np.isfinite(suggested):
        x = x_of(suggested)
        for y in range(top, bottom, 8):
            cv2.line(out, (x, y), (x, min(y + 4, bottom)), _SUGGESTED_COLOUR, 2)
    legend = [(f"used {threshold:.4g}", _USED_COLOUR)] if np.isfinite(threshold) else []
    if np.isfinite(suggested):
        legend.append((f"suggested {suggested:.4g}", _SUGGESTED_COLOUR))
    x = 4
    for text, colour in legend:
        cv2.putText(out, text, (x, th + 4), font, fs, colour, 1, cv2.LINE_AA)
        x += cv2.getTextSize(text, font, fs, 1)[0][0] + 12
    for text, right in ((f"{lo:.3g}", False), (f"{hi:.3g}", True)):
        x = w - cv2.getTextSize(text, font, fs, 1)[0][0] - 2 if right else 2
        cv2.putText(out, text, (x, h - 4), font, fs, (230, 230, 230), 1, cv2.LINE_AA)
    return out


def _wrap(text: str, width_px: int) -> list[str]:
    """``text`` split into lines that fit ``width_px`` in :func:`_draw_text`'s font."""
    scale = min(2.0, max(0.35, width_px / 1200))
    thick = max(1, round(scale * 1.5))
    margin = max(2, round(6 * scale))
    words, lines, cur = text.split(), [], ""
    for word in words:
        trial = f"{cur} {word}".strip()
        tw = cv2.getTextSize(trial, cv2.FONT_HERSHEY_SIMPLEX, scale, thick)[0][0]
        if cur and tw > width_px - 2 * margin:
            lines.append(cur)
            cur = word
        else:
            cur = trial
    if cur:
        lines.append(cur)
    return lines


def _stretch(channel: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Contrast-stretch one channel (H, W) to uint8 of shape ``size`` (downscaled if smaller)."""
    h, w = channel.shape
    step = max(1, math.ceil(math.sqrt(h * w / _SAMPLE_PIXELS)))
    sample = channel[::step, ::step]
    if np.issubdtype(sample.dtype, np.floating):
        sample = sample[np.isfinite(sample)]
    if sample.size:
        lo, hi = (float(v) for v in np.percentile(sample, _PERCENTILES))
    else:
        lo, hi = 0.0, 1.0
    if not hi > lo:
        hi = lo + 1.0
    x = np.asarray(channel, dtype=np.float32)
    if size != (h, w):
        x = cv2.resize(x, (size[1], size[0]), interpolation=cv2.INTER_AREA)
    else:
        x = x.copy()
    x -= np.float32(lo)
    x *= np.float32(255.0 / (hi - lo))
    np.clip(x, 0.0, 255.0, out=x)
    np.nan_to_num(x, copy=False, nan=0.0)
    x += np.float32(0.5)
    return x.astype(np.uint8)


def _tint(rgb: np.ndarray, cls: np.ndarray, size: tuple[int, int]) -> None:
    """Blend the class tints into ``rgb`` (h, w, 3) in place; ``cls`` is (H, W)."""
    if cls.dtype == bool or not np.issubdtype(cls.dtype, np.integer):
        cls = cls.astype(np.int64)
    codes = np.zeros(cls.shape, dtype=np.uint8)
    for k in _CLASS_TINTS:
        codes[cls == k] = k
    if codes.shape != size:
        codes = cv2.resize(codes, (size[1], size[0]), interpolation=cv2.INTER_NEAREST)
    lut = np.zeros((256, 3), dtype=np.uint8)
    for k, colour in _CLASS_TINTS.items():
        lut[k] = colour
    mask = codes > 0
    if not mask.any():
        return
    blended = cv2.addWeighted(rgb, 1.0 - _TINT_ALPHA, lut[codes], _TINT_ALPHA, 0.0)
    rgb[mask] = blended[mask]


def _draw_polyline(
    rgb: np.ndarray,
    line: np.ndarray,
    sy: float,
    sx: float,
    colour: tuple[int, int, int],
    thickness: int,
) -> None:
    """Draw one (m, 2) ``(row, col)`` polyline, scaled by (sy, sx), anti-aliased, in place."""
    pts = np.asarray(line, dtype=np.float64)
    if pts.size == 0:
        return
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"each polyline must have shape (m, 2); got {np.shape(line)}")
    # pixel centres map to pixel centres under the resize: c' = (c + 1/2) s - 1/2
    xy = np.column_stack([(pts[:, 1] + 0.5) * sx - 0.5, (pts[:, 0] + 0.5) * sy - 0.5])
    finite = np.isfinite(xy).all(axis=1)
    np.clip(xy, -_COORD_LIMIT, _COORD_LIMIT, out=xy)
    fixed = np.rint(np.where(finite[:, None], xy, 0.0) * (1 << _SHIFT)).astype(np.int32)
    # split into runs of finite points
    edges = np.flatnonzero(np.diff(np.concatenate([[0], finite.astype(np.int8), [0]])))
    runs = [fixed[a:b] for a, b in zip(edges[::2], edges[1::2], strict=True)]
    segments = [r.reshape(-1, 1, 2) for r in runs if len(r) >= 2]
    if segments:
        cv2.polylines(rgb, segments, False, colour, thickness, cv2.LINE_AA, _SHIFT)
    for r in runs:
        if len(r) == 1:
            centre = (int(r[0, 0]), int(r[0, 1]))
            cv2.circle(rgb, centre, thickness << _SHIFT, colour, -1, cv2.LINE_AA, _SHIFT)


def _draw_text(rgb: np.ndarray, lines: list[str], scale_for: int | None = None) -> None:
    """Write ``lines`` in the top-left corner of ``rgb``, white with a black outline.

    The font scales with ``max(h, w)`` of ``rgb``, or with ``scale_for`` pixels.
    """
    h, w = rgb.shape[:2]
    font = cv2.FONT_HERSHEY_SIMPLEX
    scale = min(2.0, max(0.35, (scale_for or max(h, w)) / 1200))
    thick = max(1, round(scale * 1.5))
    margin = max(2, round(6 * scale))
    y = margin
    for text in lines:
        text = text.encode("ascii", "replace").decode("ascii")  # Hershey fonts are ASCII
        (_, th), base = cv2.getTextSize(text, font, scale, thick)
        y += th
        org = (margin, y)
        for dx, dy in _OUTLINE:  # an outline of the same stroke: the same glyph advances
            at = (org[0] + dx * thick, org[1] + dy * thick)
            cv2.putText(rgb, text, at, font, scale, (0, 0, 0), thick, cv2.LINE_AA)
        cv2.putText(rgb, text, org, font, scale, (255, 255, 255), thick, cv2.LINE_AA)
        y += base + margin // 2


# ---------------------------------------------------------------------------- layout


def _grid_shape(n: int) -> tuple[int, int]:
    """(cols, rows) of a near-square grid holding n tiles."""
    cols = max(1, math.ceil(math.sqrt(n)))
    return cols, max(1, math.ceil(n / cols))


def _montage(tiles: list[np.ndarray]) -> np.ndarray:
    """Tiles (h_i, w_i, 3) in a near-square grid, row by row; cells sized to the largest."""
    cols, rows = _grid_shape(len(tiles))
    ch = max(t.shape[0] for t in tiles)
    cw = max(t.shape[1] for t in tiles)
    gap = _MONTAGE_GAP
    sheet = np.empty((rows * ch + (rows - 1) * gap, cols * cw + (cols - 1) * gap, 3), np.uint8)
    sheet[:] = _MONTAGE_BACKGROUND
    for i, t in enumerate(tiles):
        r, c = divmod(i, cols)
        y0, x0 = r * (ch + gap), c * (cw + gap)
        sheet[y0 : y0 + t.shape[0], x0 : x0 + t.shape[1]] = t
    return sheet


def _fit(rgb: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """``rgb`` (h, w, 3) downscaled to fit ``size`` (H, W) if larger, padded black to it."""
    h, w = rgb.shape[:2]
    if (h, w) == size:
        return rgb
    scale = min(size[0] / h, size[1] / w)
    if scale < 1.0:
        nw, nh = max(1, min(size[1], round(w * scale))), max(1, min(size[0], round(h * scale)))
        rgb = cv2.resize(rgb, (nw, nh), interpolation=cv2.INTER_AREA)
        h, w = nh, nw
    out = np.zeros((*size, 3), dtype=np.uint8)
    y0, x0 = (size[0] - h) // 2, (size[1] - w) // 2
    out[y0 : y0 + h, x0 : x0 + w] = rgb
    return out


def _probe_mp4(path: Path, fps: float) -> None:
    """Raise InputError now, before any work, if this OpenCV build cannot write MP4."""
    with tempfile.TemporaryDirectory(prefix="interfacelab-overlay-") as tmp:
        writer = cv2.VideoWriter(
            str(Path(tmp) / "probe.mp4"), cv2.VideoWriter.fourcc(*_FOURCC), fps, (16, 16), True
        )
        ok = writer.isOpened()
        writer.release()
    if not ok:
        raise InputError(f"{path}: cannot write MP4 with this OpenCV build", option="overlay")

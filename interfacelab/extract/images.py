"""Interfaces from microscopy frames: segment, trace, profile, scale, frame by frame.

The loop is streaming: one frame is read, segmented (:mod:`.segment`), traced
(:mod:`.boundary`) and dropped before the next is read, so a movie of any length runs in
the memory of a few frames.  A frame where no interface is found (a population absent, the
two populations not yet in contact, a frame that could not be decoded) is kept as a
*missing* frame with the reason, never silently dropped: it is a frame of the output with
no polylines, flagged in ``frame_data/found``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from interfacelab.data import InterfaceData, offsets_from_counts
from interfacelab.errors import InputError
from interfacelab.extract.boundary import (
    TraceParams,
    choose_axis,
    single_valued_profile,
    trace_boundaries,
)
from interfacelab.extract.segment import SegmentationParams, segment_frame

__all__ = ["ImageExtraction", "Roi", "extract_image_frames", "parse_roi"]


@dataclass(frozen=True)
class Roi:
    """Rectangle of pixels ``x0 <= col < x1``, ``y0 <= row < y1``."""

    x0: int
    y0: int
    x1: int
    y1: int

    def check(self, height: int, width: int, where: str) -> None:
        if not (0 <= self.x0 < self.x1 <= width and 0 <= self.y0 < self.y1 <= height):
            raise InputError(
                f"--roi {self.x0},{self.y0},{self.x1},{self.y1} is outside the frames of "
                f"{where} ({width} x {height} px: 0 <= X0 < X1 <= {width}, "
                f"0 <= Y0 < Y1 <= {height})",
                option="roi",
            )
        if self.x1 - self.x0 < 8 or self.y1 - self.y0 < 8:
            raise InputError("--roi must be at least 8 x 8 pixels", option="roi")


def parse_roi(spec: str | None) -> Roi | None:
    """``X0,Y0,X1,Y1`` (pixels, columns then rows, end exclusive) as a :class:`Roi`."""
    if spec is None:
        return None
    parts = spec.replace(":", ",").split(",")
    try:
        vals = [int(p) for p in parts]
    except ValueError:
        vals = []
    if len(vals) != 4:
        raise InputError(f"--roi must be X0,Y0,X1,Y1 in pixels; got {spec!r}", option="roi")
    return Roi(*vals)


@dataclass
class ImageExtraction:
    """Result of :func:`extract_image_frames`.

    Attributes
    ----------
    data : InterfaceData
        Open interfaces of all frames (missing frames have no polylines).
    frame_data : dict of ndarray
        Per-frame diagnostics, also in ``data.frame_data``.
    axis : str
        The interface direction used (``"x"`` or ``"y"``).
    warnings : list of str
        One line per problem (missing frames, undecodable frames).
    missing : list of int
        Labels of the frames without an interface.
    """

    data: InterfaceData
    frame_data: dict
    axis: str
    warnings: list = field(default_factory=list)
    missing: list = field(default_factory=list)


def extract_image_frames(
    source,
    seg_params: SegmentationParams,
    trace_params: TraceParams,
    *,
    roi: Roi | None = None,
    scale: float = 1.0,
    units: str = "px",
    progress=None,
    overlay=None,
) -> ImageExtraction:
    """Trace the interface in every frame of ``source``.

    Parameters
    ----------
    source : FrameSource
        Frames from :func:`interfacelab.io.frames.open_frames`, iterated once.
    seg_params, trace_params
        Segmentation and tracing settings.
    roi : Roi, optional
        Frames are cropped to it before segmentation (thresholds are computed inside it);
        coordinates stay those of the full frame.
    scale : float
        Output units per pixel (1 for px, the pixel size in µm, or that over the cell size).
    units : {"px", "um", "cell"}
    progress : Progress, optional
        Advanced once per frame.
    overlay : OverlayWriter, optional
        Receives every frame with its classes and traced pieces.

    Returns
    -------
    ImageExtraction
    """
    n_max = int(trace_params.n_interfaces)
    y0, x0 = (roi.y0, roi.x0) if roi is not None else (0, 0)
    axis = None if trace_params.axis == "auto" else trace_params.axis
    labels, warnings, missing = [], [], []
    pts, counts, frame_idx, iface = [], [], [], []
    found, n_over, depth, lengths, thresholds, fractions = [], [], [], [], [], []
    n_thr = seg_params.n_channels
    for k, (label, frame) in enumerate(source):
        labels.append(int(label))
        row_len = np.full(n_max, np.nan)
        thr = np.full(n_thr, np.nan)
        frac = np.full(3, np.nan)
        over, deep, reason, pieces = 0, 0.0, None, []
        seg = None
        if frame is None:
            reason = "could not be decoded"
        else:
            if roi is not None:
                frame = frame[roi.y0 : roi.y1, roi.x0 : roi.x1]
            seg = segment_frame(frame, seg_params)
            thr[:] = seg.thresholds
            frac[:] = seg.fractions
            reason = seg.missing
            if reason is None:
                pieces = trace_boundaries(seg, trace_params, seg_params.sigma)
                if not pieces:
                    reason = _no_boundary(seg.pair)
        if pieces:
            if axis is None:
                axis = choose_axis(pieces)
            col = 1 if axis == "y" else 0  # interfaces numbered by mean height, low first
            pieces.sort(key=lambda p: float(np.mean(p[:, col])))
            profiles = [single_valued_profile(p, axis, trace_params.fold_tol) for p in pieces]
            profiles = [p for p in profiles if p.along.size >= 4]
            off_along, off_h = (y0, x0) if axis == "y" else (x0, y0)
            for j, p in enumerate(profiles):
                pts.append(np.column_stack([(p.along + off_along), (p.height + off_h)]) * scale)
                counts.append(p.along.size)
                frame_idx.append(k)
                iface.append(j)
                row_len[j] = p.length * scale
                over += p.n_overhangs
                deep = max(deep, p.max_depth)
            if not profiles:
                reason = _no_boundary(seg.pair)
        if reason is not None:
            missing.append(int(label))
            warnings.append(f"frame {label}: no interface ({reason})")
        found.append(reason is None)
        n_over.append(over)
        depth.append(deep * scale)
        lengths.append(row_len)
        thresholds.append(thr)
        fractions.append(frac)
        if overlay is not None:
            img = frame if frame is not None else np.zeros((8, 8), np.uint8)
            overlay.add(
                int(label),
                img,
                seg.classes if seg is not None else None,
                pieces,
                note=None if reason is None else f"no interface: {reason}",
            )
        if progress is not None:
            progress.advance()
    warnings.extend(getattr(source, "warnings", []))
    n_frames = len(labels)
    if n_frames == 0:
        raise InputError("no frames were read")
    points = np.concatenate(pts) if pts else np.zeros((0, 2))
    frame_data = {
        "found": np.asarray(found, dtype=bool),
        "n_overhangs": np.asarray(n_over, dtype=np.int64),
        "max_overhang_depth": np.asarray(depth, dtype=np.float64),
        "length": np.asarray(lengths, dtype=np.float64).reshape(n_frames, n_max),
        "threshold": np.asarray(thresholds, dtype=np.float64).reshape(n_frames, n_thr),
        "class_fraction": np.asarray(fractions, dtype=np.float64).reshape(n_frames, 3),
    }
    times = np.asarray(source.times, dtype=np.float64)[:n_frames]
    data = InterfaceData(
        points=np.asarray(points, dtype=np.float64),
        offsets=offsets_from_counts(np.asarray(counts, dtype=np.int64)),
        frame=np.asarray(frame_idx, dtype=np.int64),
        interface=np.asarray(iface, dtype=np.int64),
        period=np.full(len(counts), np.nan),
        time=times,
        frame_label=np.asarray(labels, dtype=np.int64),
        orientation=axis or "y",
        units=units,
        time_units=source.time_units,
        source="images",
        frame_data=frame_data,
    )
    return ImageExtraction(
        data=data, frame_data=frame_data, axis=axis or "y", warnings=warnings, missing=missing
    )


def _no_boundary(pair: tuple[int, int]) -> str:
    if pair == (1, 0):
        return "no boundary between tissue and empty substrate"
    return "the two populations do not touch"

"""Interfaces from microscopy frames: segment, trace, profile, scale, frame by frame.

The loop is streaming: one frame is read, segmented (:mod:`.segment`), traced
(:mod:`.boundary`) and dropped before the next is read, so a movie of any length runs in
the memory of a few frames.  A frame where no interface is found (a population absent, the
two populations not yet in contact, a frame that could not be decoded) is kept as a
*missing* frame with the reason, never silently dropped: it is a frame of the output with
no polylines, flagged in ``frame_data/found``.

Per frame it also records how much of each traced contour the stored single-valued
profile represents (``coverage``, ``dropped_fraction``; a warning where the overhang rule
drops more than :data:`MAX_DROPPED` of a contour or the profile spans less than
:data:`MIN_COVERAGE` of it), the blur width of the edge across the stored lines
(``edge_width``, pixels, :func:`frame_edge_width`) and, in sheet mode with two fronts,
the width of the gap between them (``gap_width``, output units).  For label images
(``--mode labels``, :mod:`.labels`) it records each frame's cells: ``n_cells``,
``mean_cell_area`` (px^2), ``cell_size`` (px), ``short_edge_fraction`` and
``n_interface_edges`` of the A|B edges, ``junctions_3``, ``junctions_4``,
``junctions_5plus`` (3-, 4-, >= 5-fold vertices on the interface).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from interfacelab.data import InterfaceData, offsets_from_counts
from interfacelab.errors import InputError
from interfacelab.extract.boundary import (
    Profile,
    TraceParams,
    choose_axis,
    edge_width,
    gap_width,
    piece_axis,
    profile_rows_cols,
    single_valued_profile,
    trace_boundaries,
)
from interfacelab.extract.labels import CellStats, cell_edges_image, segment_labels
from interfacelab.extract.segment import SegmentationParams, segment_frame
from interfacelab.limits import check_memory

__all__ = [
    "MAX_DROPPED",
    "MIN_COVERAGE",
    "ImageExtraction",
    "Roi",
    "extract_image_frames",
    "frame_edge_width",
    "measure_edge_width",
    "as_roi",
]

#: A frame is warned about where the overhang rule drops more than this fraction of a
#: traced contour's arc length ...
MAX_DROPPED = 0.10
#: ... or where the stored profile spans less than this fraction of the contour's extent.
MIN_COVERAGE = 0.90


@dataclass(frozen=True)
class Roi:
    """Rectangle of pixels ``x0 <= col < x1``, ``y0 <= row < y1``."""

    x0: int
    y0: int
    x1: int
    y1: int

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, columns) of the rectangle."""
        return self.y1 - self.y0, self.x1 - self.x0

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


def check_interface_count(n, height: int, width: int, n_frames: int, where: str) -> None:
    """Check ``--interfaces N`` against the frames before any is read.

    At most one interface per pixel of the longer side of the analysed frames, and the
    per-frame, per-interface diagnostics (4 float64 arrays of frames x N) within memory.

    Raises
    ------
    InputError
        Naming ``--interfaces`` and the limit.
    """
    if not isinstance(n, int) or isinstance(n, bool):
        return  # "auto": as many as span the field
    limit = max(height, width)
    if n > limit:
        raise InputError(
            f"--interfaces must be <= {limit}, the longer side of the frames of {where} "
            f"({width} x {height} px); got {n}",
            option="interfaces",
        )
    check_memory(32.0 * n * n_frames, f"--interfaces {n} for {n_frames} frames", "interfaces")


def as_roi(value) -> Roi | None:
    """A :class:`Roi` from ``(x0, y0, x1, y1)`` pixels (columns then rows, end exclusive)."""
    if value is None or isinstance(value, Roi):
        return value
    try:
        vals = [int(v) for v in value]
    except (TypeError, ValueError):
        vals = []
    if len(vals) != 4:
        raise InputError(f"`roi` must be (x0, y0, x1, y1) in pixels; got {value!r}", option="roi")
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
        One line per problem (missing frames, undecodable frames, profiles that cover
        too little of their contour, interfaces whose own axis differs from the file's).
    missing : list of int
        Labels of the frames without an interface.
    reasons : dict of int to str
        Why each missing frame has no interface, by label.
    edge_width_px : float
        Median over the frames with an interface of ``frame_data["edge_width"]`` (NaN
        if none could be measured).
    """

    data: InterfaceData
    frame_data: dict
    axis: str
    warnings: list = field(default_factory=list)
    missing: list = field(default_factory=list)
    reasons: dict = field(default_factory=dict)
    edge_width_px: float = float("nan")


def measure_edge_width(fld: np.ndarray, lines: list[np.ndarray], sigma: float) -> float:
    """:func:`~interfacelab.extract.boundary.edge_width` with cuts long enough for the edge.

    Works on any map that steps across the lines (a smoothed signal, the boundary field).

    The cuts start at ``max(12, 5 sigma + 4)`` px and are lengthened to four widths plus
    4 px when the first fit says the edge is wider (at most twice).

    Parameters
    ----------
    fld : (H, W) float ndarray
        Boundary field.
    lines : list of (m, 2) float ndarray
        ``(row, col)`` pixel coordinates of the stored profiles.
    sigma : float
        Smoothing scale of the segmentation, pixels.

    Returns
    -------
    float
        Pixels, NaN where it cannot be measured.
    """
    radius = max(12.0, 5.0 * float(sigma) + 4.0)
    s = np.nan
    for _ in range(3):
        s = edge_width(fld, lines, radius=radius)
        if not np.isfinite(s):
            s = edge_width(fld, lines, radius=2.0 * radius) if radius < 64 else np.nan
            if not np.isfinite(s):
                return float("nan")
        if 4.0 * s + 4.0 <= radius * 1.05:
            return float(s)
        radius = 4.0 * s + 4.0
    return float(s)


def frame_edge_width(seg, lines: list[np.ndarray], sigma: float) -> float:
    """Blur width (px) of one segmented frame's edge across its stored lines.

    Measured on the smoothed signals the classes were thresholded from
    (``Segmentation.signals``: both dyes at an A|B line, their mean; the label; the local
    contrast of a sheet), which are the blurred image itself; the boundary field may be
    rescaled locally (so that its 0.5 level stays on the edge) and its profile across the
    line is then not the image's blur.  Without signals, or where none gives a width, the
    boundary field is used.

    Parameters
    ----------
    seg : Segmentation
    lines : list of (m, 2) float ndarray
        ``(row, col)`` pixel coordinates of the stored profiles.
    sigma : float
        Smoothing scale of the segmentation, pixels.

    Returns
    -------
    float
        Pixels; NaN where it cannot be measured.
    """
    signals = seg.signals
    n = min(len(signals), 2 if seg.pair == (1, 2) else 1)
    widths = [measure_edge_width(sig, lines, sigma) for sig in signals[:n]]
    widths = [w for w in widths if np.isfinite(w)]
    if widths:
        return float(np.mean(widths))
    return measure_edge_width(seg.field, lines, sigma)


def _signal_names(seg, n: int) -> list[str]:
    if seg.pair == (1, 0):
        return ["local contrast s/m"][:n] + [f"signal {i}" for i in range(1, n)]
    if n == 1:
        return ["label intensity"]
    names = ["dye A", "dye B", "footprint contrast s/m"]
    return names[:n] + [f"signal {i}" for i in range(len(names), n)]


def _diagnostic(seg) -> dict:
    """Keyword arguments of ``overlay.add`` that show why a frame failed."""
    signals = seg.signals
    if signals:
        thresholds = tuple(seg.thresholds)
        names = _signal_names(seg, len(signals))
    else:  # segmentation without its signals: the boundary field, traced at 0.5
        signals, thresholds, names = (seg.field,), (0.5,), ["boundary field"]
    suggested = tuple(seg.suggested)
    n = len(signals)
    suggested = tuple(float(v) for v in suggested[:n]) + (float("nan"),) * (n - len(suggested))
    return {
        "signals": tuple(signals),
        "thresholds": tuple(float(t) for t in thresholds[:n]),
        "suggested": suggested,
        "signal_names": tuple(names),
    }


@dataclass
class _Frame:
    """What one frame contributed (lists per interface, padded when the file is built)."""

    lengths: list = field(default_factory=list)
    coverage: list = field(default_factory=list)
    dropped: list = field(default_factory=list)


def _coverage_warning(label, j, p: Profile, axis: str, own: str) -> str | None:
    bad = p.dropped_fraction > MAX_DROPPED or p.coverage < MIN_COVERAGE
    if not bad and own == axis:
        return None
    text = (
        f"frame {label}: interface {j}: the stored profile along {axis} drops "
        f"{p.dropped_fraction:.0%} of the traced contour's length and spans "
        f"{p.coverage:.0%} of its extent ({p.span:.0f} of {p.extent:.0f} px)"
    )
    if own != axis:
        text += f"; this contour runs along {own}, the file's axis is {axis}"
    return text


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
    """Trace the interface(s) in every frame of ``source``.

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
        Receives every frame with its classes, the stored profiles, the raw traced
        contours and, for a frame without an interface, its segmentation signals.

    Returns
    -------
    ImageExtraction

    Notes
    -----
    With ``trace_params.axis == "auto"`` the file's axis is decided at the first frame
    with an interface, by the length-weighted majority of its contours' own axes
    (:func:`~interfacelab.extract.boundary.piece_axis`), and kept for the run (one
    ``orientation`` per file).  A later contour whose own axis differs is still stored
    along the file's axis, with a warning.
    """
    n_fixed = None if trace_params.auto else int(trace_params.n_interfaces)
    y0, x0 = (roi.y0, roi.x0) if roi is not None else (0, 0)
    axis = None if trace_params.axis == "auto" else trace_params.axis
    labels, warnings, missing, reasons = [], [], [], {}
    pts, counts, frame_idx, iface = [], [], [], []
    found, n_over, depth, thresholds, fractions = [], [], [], [], []
    per_frame: list[_Frame] = []
    widths, gaps, scales = [], [], []
    cell_stats: list[CellStats | None] = []  # labels mode: each frame's cells
    n_thr = seg_params.n_channels
    for k, (label, frame) in enumerate(source):
        labels.append(int(label))
        rec = _Frame()
        thr = np.full(n_thr, np.nan)
        frac = np.full(3, np.nan)
        over, deep = 0, 0.0
        if roi is not None and frame is not None:
            frame = frame[roi.y0 : roi.y1, roi.x0 : roi.x1]
        seg, pieces, reason = _segment_and_trace(frame, seg_params, trace_params)
        if seg is not None and reason is None and seg_params.auto_scale:
            # one scale for the whole movie, the one the first good frame chose, so that
            # front positions (and the gap between them) are comparable across frames
            extra = float(np.sqrt(max(seg.sigma**2 - seg_params.sigma**2, 0.0)))
            seg_params = replace(seg_params, tissue_scale=extra, auto_scale=False)
        if seg is not None:
            thr[:] = seg.thresholds
            frac[:] = seg.fractions
        own_axes = [piece_axis(p, trace_params.fold_tol) for p in pieces]
        if pieces and axis is None:
            axis = choose_axis(pieces, own_axes)
        width, gap = np.nan, np.nan
        drawn, raw = [], []
        if pieces:
            profiles = _ordered_profiles(pieces, own_axes, axis, trace_params.fold_tol)
            off_along, off_h = (y0, x0) if axis == "y" else (x0, y0)
            for j, (p, own, piece) in enumerate(profiles):
                pts.append(np.column_stack([(p.along + off_along), (p.height + off_h)]) * scale)
                counts.append(p.along.size)
                frame_idx.append(k)
                iface.append(j)
                rec.lengths.append(p.length * scale)
                rec.coverage.append(p.coverage)
                rec.dropped.append(p.dropped_fraction)
                over += p.n_overhangs
                deep = max(deep, p.max_depth)
                text = _coverage_warning(label, j, p, axis, own)
                if text is not None:
                    warnings.append(text)
                drawn.append(profile_rows_cols(p, axis))
                raw.append(piece)
            if not profiles:
                reason = _no_boundary(seg.pair)
            else:
                width = frame_edge_width(seg, drawn, seg.sigma)
                if seg.pair == (1, 0) and len(profiles) == 2:
                    gap = gap_width(profiles[0][0], profiles[1][0], classes=seg.classes, axis=axis)
                    gap *= scale
        if reason is not None:
            missing.append(int(label))
            reasons[int(label)] = reason
            warnings.append(f"frame {label}: no interface ({reason})")
        found.append(reason is None)
        n_over.append(over)
        depth.append(deep * scale)
        per_frame.append(rec)
        thresholds.append(thr)
        fractions.append(frac)
        widths.append(width)
        gaps.append(gap)
        scales.append(float(seg.sigma) if seg is not None else np.nan)
        cell_stats.append(getattr(seg, "cells", None))
        if overlay is not None:
            img = frame if frame is not None else np.zeros((8, 8), np.uint8)
            if seg_params.mode == "labels" and frame is not None:
                img = cell_edges_image(frame[..., 0])  # the cells' outlines, not their numbers
            if np.issubdtype(img.dtype, np.floating):
                img = np.nan_to_num(img, nan=0.0, posinf=0.0, neginf=0.0)
            extra = _diagnostic(seg) if (reason is not None and seg is not None) else {}
            overlay.add(
                int(label),
                img,
                seg.classes if seg is not None else None,
                drawn,
                note=None if reason is None else f"no interface: {reason}",
                raw=raw,
                **extra,
            )
        if progress is not None:
            progress.advance()
    warnings.extend(getattr(source, "warnings", []))
    n_frames = len(labels)
    if n_frames == 0:
        raise InputError("no frames were read")
    n_max = n_fixed or max([1] + [len(r.lengths) for r in per_frame])

    def padded(name: str) -> np.ndarray:
        out = np.full((n_frames, n_max), np.nan)
        for i, r in enumerate(per_frame):
            vals = getattr(r, name)
            out[i, : len(vals)] = vals
        return out

    points = np.concatenate(pts) if pts else np.zeros((0, 2))
    frame_data = {
        "found": np.asarray(found, dtype=bool),
        "n_overhangs": np.asarray(n_over, dtype=np.int64),
        "max_overhang_depth": np.asarray(depth, dtype=np.float64),
        "length": padded("lengths"),
        "coverage": padded("coverage"),
        "dropped_fraction": padded("dropped"),
        "edge_width": np.asarray(widths, dtype=np.float64),
        "sigma": np.asarray(scales, dtype=np.float64),
        "gap_width": np.asarray(gaps, dtype=np.float64),
        "threshold": np.asarray(thresholds, dtype=np.float64).reshape(n_frames, n_thr),
        "class_fraction": np.asarray(fractions, dtype=np.float64).reshape(n_frames, 3),
    }
    if seg_params.mode == "labels":
        frame_data.update(_cell_frame_data(cell_stats))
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
    ok = np.isfinite(frame_data["edge_width"])
    return ImageExtraction(
        data=data,
        frame_data=frame_data,
        axis=axis or "y",
        warnings=warnings,
        missing=missing,
        reasons=reasons,
        edge_width_px=float(np.median(frame_data["edge_width"][ok])) if ok.any() else np.nan,
    )


def _segment_and_trace(frame, seg_params: SegmentationParams, trace_params: TraceParams):
    """(Segmentation or None, pieces, reason or None) of one (cropped) frame."""
    if frame is None:
        return None, [], "could not be decoded"
    bad = _non_finite(frame)
    if bad is not None:
        return None, [], bad
    if seg_params.mode == "labels":  # channel 0: the labels, channel 1: the type signal
        given = seg_params.threshold[0] if seg_params.threshold else None
        seg = segment_labels(frame[..., 0], frame[..., 1], threshold=given, sigma=seg_params.sigma)
    else:
        seg = segment_frame(frame, seg_params)
    if seg.missing is not None:
        return seg, [], seg.missing
    pieces = trace_boundaries(seg, trace_params, seg.sigma)  # the scale used in this frame
    return seg, pieces, None if pieces else _no_boundary(seg.pair)


def _cell_frame_data(stats: list) -> dict:
    """Per-frame arrays of the cells of label images (NaN / 0 where not measured)."""

    def col(name, fill=np.nan, dtype=np.float64):
        return np.array([fill if c is None else getattr(c, name) for c in stats], dtype=dtype)

    junctions = np.array(
        [np.zeros(3, np.int64) if c is None else c.junctions for c in stats], dtype=np.int64
    ).reshape(len(stats), 3)
    return {
        "n_cells": col("n_cells", 0, np.int64),
        "mean_cell_area": col("mean_area"),
        "cell_size": col("cell_size"),
        "short_edge_fraction": col("short_edge_fraction"),
        "n_interface_edges": col("n_interface_edges", 0, np.int64),
        "junctions_3": junctions[:, 0],
        "junctions_4": junctions[:, 1],
        "junctions_5plus": junctions[:, 2],
    }


def _non_finite(frame: np.ndarray) -> str | None:
    """Why a float frame cannot be segmented (NaN or infinite pixels), or None.

    NaN marks "no data" in float images (a registered or stitched movie's borders, a
    ratio image where the denominator is 0); segmentation cannot guess values there, so
    the frame is listed missing with this reason and a remedy.
    """
    if not np.issubdtype(frame.dtype, np.floating):
        return None
    finite = np.isfinite(frame).all(axis=-1) if frame.ndim == 3 else np.isfinite(frame)
    if finite.all():
        return None
    n = int(finite.size - np.count_nonzero(finite))
    row, col = np.unravel_index(int(np.argmin(finite)), finite.shape)
    return (
        f"{n} NaN or infinite pixel(s), the first at x={col}, y={row} (in the analysed "
        "region); crop them away with --roi or replace them (Fiji: Process > Math > "
        "Remove NaNs)"
    )


def _ordered_profiles(pieces, own_axes, axis: str, fold_tol: float) -> list:
    """(Profile, own axis, piece) of each piece along ``axis``, by mean height (low first);
    profiles of fewer than 4 points are left out."""
    col = 1 if axis == "y" else 0
    order = sorted(range(len(pieces)), key=lambda i: float(np.mean(pieces[i][:, col])))
    out = []
    for i in order:
        p = single_valued_profile(pieces[i], axis, fold_tol)
        if p.along.size >= 4:
            out.append((p, own_axes[i], pieces[i]))
    return out


def _no_boundary(pair: tuple[int, int]) -> str:
    if pair == (1, 0):
        return "no boundary between tissue and empty substrate"
    return "the two populations do not touch"

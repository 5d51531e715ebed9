"""Segmentation modes, sub-pixel boundary tracing and the overhang rule on small frames
with a known boundary."""

from __future__ import annotations

import numpy as np
import pytest

from interfacelab.errors import InputError
from interfacelab.extract.boundary import (
    TraceParams,
    arc_length,
    choose_axis,
    single_valued_profile,
    trace_boundaries,
)
from interfacelab.extract.segment import SegmentationParams, segment_frame


def _coverage(h: np.ndarray, width: int, ss: int = 8) -> np.ndarray:
    """Fraction of each pixel left of col = h(row) (h sampled at the row centres)."""
    n = h.size
    rows = (np.arange(n * ss) + 0.5) / ss - 0.5
    hs = np.interp(rows, np.arange(n), h)
    cols = np.arange(width)
    return np.clip(hs[:, None] - (cols[None, :] - 0.5), 0, 1).reshape(n, ss, width).mean(1)


def _blur(img, sigma):
    import cv2

    return cv2.GaussianBlur(img.astype(np.float32), (0, 0), sigma)


def _two_channel(h, width, rng, *, noise=2.0, bright=(200.0, 120.0), empty_right=None):
    a = _coverage(h, width)
    b = 1.0 - a
    if empty_right is not None:
        b[:, empty_right:] = 0.0
    ch = [_blur(10 + bright[0] * a, 1.2), _blur(14 + bright[1] * b, 1.2)]
    ch = [c + rng.normal(0, noise, c.shape) for c in ch]
    return np.clip(np.dstack(ch), 0, 255).astype(np.uint8)


def _profile(frame, mode="two-channel", **kw):
    params = SegmentationParams(mode=mode, **kw)
    seg = segment_frame(frame, params)
    pieces = trace_boundaries(seg, TraceParams(), params.sigma)
    return seg, pieces


@pytest.fixture
def wavy():
    rows = np.arange(256)
    return 128 + 12 * np.sin(2 * np.pi * rows / 128) + 4 * np.cos(2 * np.pi * rows / 37)


def test_two_channel_recovers_boundary(wavy, rng):
    frame = _two_channel(wavy, 256, rng)
    seg, pieces = _profile(frame)
    assert seg.pair == (1, 2)
    assert seg.fractions[0] == 0.0  # no empty pixels: A meets B everywhere
    assert len(pieces) == 1
    prof = single_valued_profile(pieces[0], "y")
    # the line stops 2 sigma = 3 px from the frame's edge
    assert prof.along[0] == pytest.approx(2.5, abs=0.51)
    assert prof.along[-1] == pytest.approx(252.5, abs=0.51)
    truth = np.interp(prof.along, np.arange(256), wavy)
    err = prof.height - truth
    assert np.sqrt(np.mean(err**2)) < 0.15
    assert abs(err.mean()) < 0.05
    assert prof.n_overhangs == 0


def test_two_channel_illumination_and_brightness_cancel(wavy, rng):
    """The boundary field A/(A+B) of rescaled dyes: a dim B dye and a 2x illumination
    gradient move the traced line by well under a pixel."""
    frame = _two_channel(wavy, 256, rng, bright=(220.0, 40.0)).astype(np.float32)
    frame *= np.linspace(0.85, 1.15, 256)[None, :, None]
    seg, pieces = _profile(frame)
    prof = single_valued_profile(pieces[0], "y")
    truth = np.interp(prof.along, np.arange(256), wavy)
    assert np.sqrt(np.mean((prof.height - truth) ** 2)) < 0.35


def test_contact_line_ends_where_b_ends(rng):
    """B occupies only rows < 150: the A|B line ends there, not along A's empty front."""
    h = np.full(256, 100.0)
    frame = _two_channel(h, 256, rng)
    frame[150:, :, 1] = 14  # no B below row 150: A meets empty substrate there
    seg, pieces = _profile(frame)
    rows = pieces[0][:, 0]
    assert rows.min() <= 3.5 and 145 < rows.max() < 156
    assert arc_length(pieces[0]) == pytest.approx(rows.max() - rows.min(), rel=0.02)


def test_missing_population_is_reported(rng):
    frame = _two_channel(np.full(128, 64.0), 128, rng)
    frame[:, :, 1] = rng.normal(14, 2, frame.shape[:2]).clip(0, 255)  # B absent, noise only
    seg = segment_frame(frame, SegmentationParams())
    assert seg.missing.startswith("no population B found: signal 1 is not bimodal")
    assert seg.separability[1] < 0.68 < seg.separability[0]


def test_one_label(wavy, rng):
    a = _coverage(wavy, 256)
    img = _blur(20 + 150 * a, 1.5) + rng.normal(0, 3, a.shape)
    seg, pieces = _profile(img.astype(np.float32), mode="one-label")
    assert seg.pair == (1, 2)
    prof = single_valued_profile(pieces[0], "y")
    truth = np.interp(prof.along, np.arange(256), wavy)
    assert np.sqrt(np.mean((prof.height - truth) ** 2)) < 0.2


def test_sheet_local_contrast(rng):
    """Textured tissue left of a straight front, flat substrate right of it."""
    n = 256
    texture = _blur(rng.normal(0, 1, (n, n)), 1.0) * 60
    cov = _coverage(np.full(n, 128.3), n)
    img = 120 + texture * cov + rng.normal(0, 1.0, (n, n))
    seg, pieces = _profile(img.astype(np.float32), mode="sheet", sigma=3.0)
    assert seg.pair == (1, 0)
    assert 0.45 < seg.fractions[1] < 0.55
    prof = single_valued_profile(pieces[0], "y")
    # the sheet line sits halfway to the tissue's local contrast level, which a textured
    # tissue sets only to a fraction of its texture scale: 0.57 px off here (seeds 1-5 of the
    # same frame: 0.1-0.6 px); sheet mode is good to 1.5-2 px RMS on phase contrast
    assert abs(np.median(prof.height) - 128.3) < 0.75
    assert prof.along[-1] - prof.along[0] > 240  # 2 sigma trimmed at each end


def test_horizontal_interface_axis_x(wavy, rng):
    frame = _two_channel(wavy, 256, rng).swapaxes(0, 1).copy()
    seg, pieces = _profile(frame)
    assert choose_axis(pieces) == "x"
    prof = single_valued_profile(pieces[0], "x")
    truth = np.interp(prof.along, np.arange(256), wavy)
    assert np.sqrt(np.mean((prof.height - truth) ** 2)) < 0.15


def test_overhang_first_crossing_rule():
    """An S-fold of depth 5 px is cut by the first-crossing rule and counted once."""
    s = np.concatenate([np.arange(0, 20.0), np.arange(20, 15, -1.0), np.arange(15, 40.0)])
    h = np.concatenate([np.zeros(20), np.full(5, 3.0), np.full(25, 6.0)])
    piece = np.column_stack([s, h])
    prof = single_valued_profile(piece, "y")
    assert np.all(np.diff(prof.along) > 0)
    assert prof.n_overhangs == 1
    assert prof.max_depth == pytest.approx(5.0)
    # the profile keeps the first crossing of each height: x = 0 below s = 20
    assert prof.height[prof.along < 20].max() == 0.0
    # reversing the piece gives the same profile
    rev = single_valued_profile(piece[::-1], "y")
    assert rev.along[0] == 0.0 and rev.along[-1] == 39.0
    # jitter shallower than fold_tol is not counted
    jit = np.column_stack([[0, 1, 2, 1.6, 3, 4], [0, 0, 0, 0, 0, 0.0]])
    assert single_valued_profile(jit, "y").n_overhangs == 0


def test_several_interfaces_longest_first(rng):
    """Two fronts (a scratch): tissue | gap | tissue."""
    n = 200
    a = _coverage(np.full(n, 60.0), n) + (1 - _coverage(np.full(n, 140.0), n))
    frame = _blur(20 + 150 * a, 1.2) + rng.normal(0, 2, a.shape)
    params = SegmentationParams(mode="one-label")
    seg = segment_frame(frame.astype(np.float32), params)
    one = trace_boundaries(seg, TraceParams(n_interfaces=1), params.sigma)
    two = trace_boundaries(seg, TraceParams(n_interfaces=2), params.sigma)
    assert len(one) == 1 and len(two) == 2
    cols = sorted(float(np.mean(p[:, 1])) for p in two)
    assert cols == pytest.approx([60.0, 140.0], abs=0.3)


def test_parameter_errors():
    with pytest.raises(InputError, match="--mode must be one of"):
        SegmentationParams(mode="three-channel")
    with pytest.raises(InputError, match="--sigma must be > 0"):
        SegmentationParams(sigma=0)
    with pytest.raises(InputError, match="--threshold takes 2 value"):
        SegmentationParams(threshold=(1.0,))
    with pytest.raises(InputError, match="--threshold-method"):
        SegmentationParams(threshold_method="mean")
    with pytest.raises(InputError, match="--axis must be one of"):
        TraceParams(axis="z")
    with pytest.raises(InputError, match="--interfaces must be >= 1"):
        TraceParams(n_interfaces=0)
    with pytest.raises(InputError, match="two-channel mode needs two channels"):
        segment_frame(np.zeros((16, 16), np.uint8), SegmentationParams())


def test_manual_thresholds_are_used(wavy, rng):
    frame = _two_channel(wavy, 256, rng)
    seg = segment_frame(frame, SegmentationParams(threshold=(100.0, 60.0)))
    assert seg.thresholds == (100.0, 60.0)
    assert seg.levels[0][0] < 100 < seg.levels[0][1]

"""Sheet mode on phase contrast that is not made for it: late scratch assays (a narrow
gap with migrating cells and debris, uneven halos, the tissue covering 90 % or more of the
frame), two fronts far apart in a wide frame, frames without a boundary (which must come
back with what a diagnostic needs), and the real scratch-assay and PHANTAST frames with
default options."""

from __future__ import annotations

import re

import numpy as np
import pytest

from interfacelab.extract.boundary import TraceParams, single_valued_profile, trace_boundaries
from interfacelab.extract.segment import SegmentationParams, segment_frame
from tests import synthetic_images as synth


def _fronts(frame, params=None, n=2):
    """Segment with ``params`` (default: sheet, every option default), trace ``n`` pieces,
    and return the segmentation and the profiles ordered left to right."""
    params = params or SegmentationParams(mode="sheet")
    seg = segment_frame(frame, params)
    assert seg.missing is None, seg.missing
    pieces = trace_boundaries(seg, TraceParams(n_interfaces=n), seg.sigma)
    profiles = [single_valued_profile(p, "y") for p in pieces]
    return seg, sorted(profiles, key=lambda p: float(p.height.mean()))


def _rms(prof, h):
    err = prof.height - np.interp(prof.along, np.arange(h.size), h)
    return float(np.sqrt(np.mean(err**2)))


@pytest.mark.parametrize(
    ("gap", "seed", "rms_max"),
    # measured RMS per front over seeds 30-60 (px; cells are 12 px): gap 70: 3.2-4.8;
    # gap 55: 3.4-6.2
    [(70, 30, 7.5), (55, 50, 7.5)],
)
def test_late_scratch_both_fronts_with_defaults(gap, seed, rms_max):
    """A late scratch: 1024 x 1024, a gap of 55-70 px (4.5-6 cells; the tissue covers 93-95 %
    of the frame), 60 cells migrating in it, debris, halos varying +-60 % across the field,
    JPEG.  The previous sheet mode refused such frames ("not bimodal", separability
    0.51-0.62 at sigma 4 and 16); with every option default both fronts are found, each
    spanning the field, within a few pixels of the truth (a fraction of a cell: phase
    contrast defines the edge only as well as the texture does).  At a gap of 40 px (3
    cells) with that many migrating cells, some cell touches both fronts and joins them
    into one contour (the class map is right there; splitting such a contour is the
    tracer's business)."""
    n = 1024
    hl = synth.random_walk_interface(n, x0=500 - gap / 2, amplitude_px=8, corr_px=10, seed=seed)
    hr = synth.random_walk_interface(n, x0=500 + gap / 2, amplitude_px=8, corr_px=10, seed=seed + 1)
    frame = synth.render_scratch(hl, hr, n, migrating=60, seed=seed + 2, jpeg_quality=85)
    seg, profiles = _fronts(frame)
    assert len(profiles) == 2
    assert seg.fractions[1] > 0.9  # the tissue is most of the frame
    for prof, h in zip(profiles, (hl, hr), strict=True):
        assert np.ptp(prof.along) >= 0.95 * n
        assert _rms(prof, h) < rms_max, _rms(prof, h)


def test_two_fronts_1500_px_apart_in_a_wide_frame():
    """2304 x 1536 (W x H), sheets left of x ~ 400 and right of x ~ 1900: segmentation
    gives both tissue regions and the substrate between, and the two longest pieces are
    the two fronts, each spanning >= 95 % of the rows (measured 98.9 %, RMS 1.9 and 1.6 px)."""
    hl = synth.random_walk_interface(1536, x0=400, amplitude_px=15, corr_px=10, seed=10)
    hr = synth.random_walk_interface(1536, x0=1900, amplitude_px=15, corr_px=10, seed=11)
    frame = synth.render_scratch(hl, hr, 2304, migrating=120, seed=12)
    seg, profiles = _fronts(frame)
    cls = seg.classes
    assert np.mean(cls[:, 100:300] == 1) > 0.99 and np.mean(cls[:, 2000:2200] == 1) > 0.99
    assert np.mean(cls[:, 600:1700] == 0) > 0.99
    assert len(profiles) == 2
    for prof, h in zip(profiles, (hl, hr), strict=True):
        assert np.ptp(prof.along) >= 0.95 * 1536
        assert _rms(prof, h) < 4.0


def _complete(message: str) -> bool:
    """One sentence with balanced brackets that does not end mid-clause."""
    return (
        message.count("(") == message.count(")")
        and not message.rstrip().endswith(("(", ",", ":", "<"))
        and re.search(r"[A-Za-z0-9)]$", message.rstrip()) is not None
    )


@pytest.mark.parametrize("what", ["substrate only", "tissue only"])
def test_frame_without_a_boundary_comes_back_with_diagnostics(what):
    """No refusal by exception: the Segmentation says why in a complete sentence and
    carries the thresholded signal and a suggested threshold for an overlay."""
    edge = -50.0 if what == "substrate only" else 600.0
    frame = synth.render_phase_contrast(np.full(512, edge), 512, seed=3)
    seg = segment_frame(frame, SegmentationParams(mode="sheet"))
    assert seg.missing is not None and seg.missing.startswith("no tissue found: ")
    assert _complete(seg.missing), seg.missing
    (signal,) = seg.signals
    assert signal.shape == (512, 512) and signal.dtype == np.float32
    (suggested,) = seg.suggested
    assert np.isfinite(suggested) and suggested > 0
    assert len(seg.thresholds) == len(seg.separability) == 1


def test_two_channel_missing_population_message_is_complete(rng):
    frame = np.dstack(
        [
            np.where(np.arange(128)[None, :] < 64, 200, 10) + rng.normal(0, 2, (128, 128)),
            rng.normal(14, 2, (128, 128)),  # B absent: noise only
        ]
    ).astype(np.float32)
    seg = segment_frame(frame, SegmentationParams())
    assert seg.missing.startswith("no population B found: signal 1 is not bimodal")
    assert _complete(seg.missing), seg.missing
    assert len(seg.signals) == len(seg.suggested) == 2


def test_fixed_tissue_scale_is_used():
    """A movie can be measured at one scale: tissue_scale replaces the per-frame choice."""
    frame = synth.render_phase_contrast(np.full(256, 128.0), 256, seed=4)
    seg = segment_frame(frame, SegmentationParams(mode="sheet", tissue_scale=6.0))
    assert seg.sigma == pytest.approx(np.hypot(4.0, 6.0))


def test_sheet_accuracy_with_defaults_on_a_confluent_edge():
    """The default (automatic tissue scale) on the confluent phase-contrast renderer of
    test_extract_synthetic: as accurate as sigma = 4 there (measured 1.4-1.6 px RMS)."""
    for seed in (5, 6):
        h = synth.random_walk_interface(1024, x0=480, amplitude_px=15, corr_px=8, seed=seed)
        frame = synth.render_phase_contrast(h, 1024, seed=seed + 100, jpeg_quality=80)
        _, (prof,) = _fronts(frame, n=1)
        assert _rms(prof, h) < 2.0
        assert np.ptp(prof.along) > 0.9 * 1024


# ------------------------------------------------------------------ real frames


def test_real_scratch_frames_with_defaults(shared_dir):
    """ScratchAnalySEG 0, 5, 10 h with `--mode sheet` alone: two fronts in every frame,
    each spanning the field, the tissue side of each the textured one."""
    import cv2

    from tests.unit.test_extract_real import _side_texture

    root = shared_dir / "data" / "real" / "scratchanalyseg"
    for k in (0, 5, 10):
        gray = cv2.imread(str(root / f"{k}.jpeg"), cv2.IMREAD_GRAYSCALE)
        seg = segment_frame(gray, SegmentationParams(mode="sheet"))
        assert seg.missing is None and seg.separability[0] > 0.8  # measured 0.89-0.91
        pieces = trace_boundaries(seg, TraceParams(n_interfaces=2), seg.sigma)
        profiles = [single_valued_profile(p, "y") for p in pieces]  # rows increasing
        lines = [np.column_stack([p.along, p.height]) for p in profiles]
        left, right = sorted(lines, key=lambda p: float(p[:, 1].mean()))
        for line in (left, right):
            assert np.ptp(line[:, 0]) > 0.9 * gray.shape[0]
        assert 0.25 * 1531 < left[:, 1].mean() < right[:, 1].mean() < 0.8 * 1531
        for line, tissue_side in ((left, 1), (right, 0)):
            a, b = _side_texture(gray, line)
            tissue, gap = (a, b) if tissue_side == 0 else (b, a)
            assert np.mean(tissue > gap) > 0.75


def test_real_phantast_demo_with_defaults(shared_dir):
    import tifffile

    from tests.unit.test_extract_real import _side_texture

    rgb = tifffile.imread(shared_dir / "data" / "real" / "phantast_matlab" / "Demo_Image.tif")
    seg = segment_frame(rgb, SegmentationParams(mode="sheet"))
    assert seg.missing is None and seg.separability[0] > 0.75  # measured 0.82
    (line,) = trace_boundaries(seg, TraceParams(), seg.sigma)
    from interfacelab.extract.boundary import arc_length

    assert arc_length(line) > 150
    a, b = _side_texture(rgb.astype(np.float32).mean(axis=2), line, d=6.0, sigma=2.0)
    frac = np.mean(a > b)
    assert frac > 0.75 or frac < 0.25  # one side textured (cells), the other flat

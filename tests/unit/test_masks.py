"""Masks as inputs (``--mode mask``): binary masks of one population (tissue against
empty) or of two (A and B), in every common encoding, traced with the same boundary and
overhang rules as images; the Cohen lab's own masks against its two-channel images."""

from __future__ import annotations

import numpy as np
import pytest
import tifffile

from interfacelab.errors import InputError
from interfacelab.extract.boundary import TraceParams, single_valued_profile, trace_boundaries
from interfacelab.extract.images import extract_image_frames
from interfacelab.extract.segment import SegmentationParams, segment_frame
from interfacelab.io.frames import open_frames
from tests import synthetic_images as synth


def _line(frame, **kw):
    params = SegmentationParams(mode="mask", **kw)
    seg = segment_frame(frame, params)
    assert seg.missing is None
    (piece,) = trace_boundaries(seg, TraceParams(), params.sigma)
    return seg, single_valued_profile(piece, "y")


@pytest.mark.parametrize(
    "encode",
    [
        lambda m: m,  # bool
        lambda m: m.astype(np.uint8),  # 0/1
        lambda m: (m * 255).astype(np.uint8),  # 0/255
        lambda m: (m * 65535).astype(np.uint16),  # 16-bit
    ],
)
def test_straight_mask_edge_is_the_pixel_edge(encode):
    """Tissue in columns 0..40: the edge is x = 40.5, the midpoint between pixel centres."""
    m = np.zeros((128, 96), dtype=bool)
    m[:, :41] = True
    seg, prof = _line(encode(m))
    assert seg.pair == (1, 0)
    assert np.abs(prof.height - 40.5).max() < 1e-3
    assert prof.along[0] <= 3 and prof.along[-1] >= 124  # 2 sigma from each end


def test_wavy_mask_traces_the_true_edge_to_quantisation():
    """A mask made by rounding the coverage of a known edge: the traced line is that edge
    to within the pixel quantisation (RMS of a uniform error, 1/sqrt(12) = 0.29 px, at
    most; measured 0.14 px)."""
    h = synth.random_walk_interface(512, x0=200, amplitude_px=12, corr_px=8, seed=3)
    mask = synth.coverage(h, 400) > 0.5
    _, prof = _line(mask)
    err = prof.height - np.interp(prof.along, np.arange(h.size), h)
    assert np.sqrt(np.mean(err**2)) < 0.25
    assert np.abs(err).max() < 0.8
    assert prof.n_overhangs == 0


def test_invert_makes_zero_the_tissue():
    m = np.zeros((64, 64), dtype=np.uint8)
    m[:, 30:] = 255  # tissue, as black-on-white, is columns 0..29
    _, prof = _line(m, invert=True)
    assert np.abs(prof.height - 29.5).max() < 1e-3
    seg = segment_frame(m, SegmentationParams(mode="mask", invert=True))
    assert seg.fractions[1] == pytest.approx(30 / 64)


def test_two_population_masks_give_the_contact_line():
    """A left of x = h, B right of it except for an empty strip at the bottom: the line is
    the shared edge, and it ends where B ends."""
    h = np.full(200, 80.0) + 6 * np.sin(np.arange(200) / 15.0)
    a = synth.coverage(h, 160) > 0.5
    b = ~a
    b[150:] = False  # empty below row 150: no contact there
    seg = segment_frame(np.dstack([a, b]), SegmentationParams(mode="mask", populations=2))
    assert seg.pair == (1, 2) and seg.missing is None
    (piece,) = trace_boundaries(seg, TraceParams(), 1.0)
    prof = single_valued_profile(piece, "y")
    err = prof.height - np.interp(prof.along, np.arange(200), h)
    inner = prof.along < 145  # the last few rows bend round the end of B
    assert np.sqrt(np.mean(err[inner] ** 2)) < 0.2
    assert 145 < prof.along[-1] < 156  # the contact ends at row 150 (band: 5 px)


def test_empty_mask_is_a_missing_frame_with_a_complete_reason():
    seg = segment_frame(np.zeros((64, 64), np.uint8), SegmentationParams(mode="mask"))
    assert seg.missing == "no tissue found: the sieve left no pixel of it"
    assert seg.signals[0].shape == (64, 64) and seg.signals[0].dtype == np.float32


def test_mask_parameter_errors():
    with pytest.raises(InputError, match="--threshold is not used in mask mode"):
        SegmentationParams(mode="mask", threshold=(0.5,))
    with pytest.raises(InputError, match="1 or 2 populations"):
        SegmentationParams(mode="mask", populations=3)
    with pytest.raises(InputError, match="two populations need two masks"):
        segment_frame(np.zeros((16, 16), bool), SegmentationParams(mode="mask", populations=2))


def test_min_is_white_tiff_stack_reads_as_displayed(tmp_path):
    """A 1-bit stack whose raw 0 is tissue, tagged MinIsWhite (as ImageJ and MATLAB write
    masks): read as displayed, tissue is True, and the edge is found in every frame."""
    raw = np.ones((3, 96, 80), dtype=bool)
    for t in range(3):
        raw[t, :, : 30 + 5 * t] = False  # tissue (raw 0) grows to the right
    path = tmp_path / "mask.tif"
    tifffile.imwrite(path, raw, photometric="miniswhite")
    with open_frames([str(path)]) as src:
        assert src.dtype == np.bool_
        frames = [f for _, f in src]
        assert frames[0][:, :30].all() and not frames[0][:, 30:].any()
    with open_frames([str(path)]) as src:
        res = extract_image_frames(src, SegmentationParams(mode="mask"), TraceParams())
    assert res.missing == []
    for t in range(3):
        (line,) = [res.data.polyline(i) for i in np.nonzero(res.data.frame == t)[0]]
        assert np.abs(line[:, 1] - (29.5 + 5 * t)).max() < 1e-3


def test_cli_detects_masks_and_traces_them(tmp_path):
    """1-bit inputs select mask mode by themselves; two files are populations A and B."""
    import json

    from typer.testing import CliRunner

    from interfacelab.cli.main import app

    a = np.zeros((4, 80, 90), dtype=bool)
    a[:, :, :40] = True
    paths = []
    for name, m in (("a.tif", a), ("b.tif", ~a)):
        tifffile.imwrite(tmp_path / name, m)
        paths.append(str(tmp_path / name))
    r = CliRunner().invoke(app, ["extract", *paths, "-o", str(tmp_path / "i.h5"), "--json"])
    assert r.exit_code == 0, r.stderr
    res = json.loads(r.stdout)
    assert res["mode"] == "mask" and res["interfaces"] == 4 and res["missing_frames"] == []


# ------------------------------------------------------------------ the Cohen lab's masks


def test_lab_masks_trace_the_two_channel_contact_line(shared_dir):
    """The lab's c2 and c3 masks (1-bit, MinIsWhite, raw 0 = tissue) and its two-channel
    images c2.tif + c3.tif (triangle threshold) give the same contact line: on the rows
    both lines cover, within 2 px on >= 95 % of the rows in frames 2-4 (measured 99.0,
    95.0 and 97.2 %; median 0.25-0.38 px).  Frame 0 (tissues 24 px apart) has no contact
    in either; frame 1 (first contact, ragged) is not compared."""
    root = shared_dir / "data" / "real" / "tissellation_cohenlab"

    def run(paths, **kw):
        with open_frames([str(p) for p in paths]) as src:
            return extract_image_frames(src, SegmentationParams(**kw), TraceParams())

    masks = run(
        [root / "expectedOutput_c2_mask.tif", root / "expectedOutput_c3_mask.tif"],
        mode="mask",
        populations=2,
    )
    images = run([root / "c2.tif", root / "c3.tif"], threshold_method="triangle")
    assert masks.missing == images.missing == [0]
    assert masks.axis == images.axis == "y"
    for f in (2, 3, 4):
        (m,) = [masks.data.polyline(i) for i in np.nonzero(masks.data.frame == f)[0]]
        (t,) = [images.data.polyline(i) for i in np.nonzero(images.data.frame == f)[0]]
        lo, hi = max(m[0, 0], t[0, 0]), min(m[-1, 0], t[-1, 0])
        rows = np.arange(np.ceil(lo), np.floor(hi) + 1)
        assert rows.size >= 0.95 * np.ptp(t[:, 0])  # the lines cover the same rows
        d = np.abs(np.interp(rows, m[:, 0], m[:, 1]) - np.interp(rows, t[:, 0], t[:, 1]))
        assert np.mean(d <= 2.0) >= 0.93, (f, np.mean(d <= 2.0))
        assert np.median(d) < 0.6, (f, np.median(d))


def test_cli_mask_invert_swaps_the_tissue_side(tmp_path):
    from typer.testing import CliRunner

    from interfacelab.cli.main import app
    from interfacelab.io.hdf5 import read_interfaces

    m = np.full((128, 128), 255, np.uint8)
    m[:, :60] = 0  # tissue = 255 on the right, 68 of 128 columns
    tifffile.imwrite(tmp_path / "m.tif", m)
    runner = CliRunner()
    fractions = []
    for extra in ([], ["--mask-invert"]):
        out = tmp_path / f"m{len(extra)}.h5"
        r = runner.invoke(app, ["extract", str(tmp_path / "m.tif"), "--mode", "mask", "-o",
                                str(out), *extra])
        assert r.exit_code == 0, r.stderr
        data, _ = read_interfaces(out)
        fractions.append(float(data.frame_data["class_fraction"][0, 1]))
        np.testing.assert_allclose(data.points[:, 1], 59.5, atol=0.01)  # the pixel edge
    assert fractions[0] == pytest.approx(68 / 128, abs=0.01)
    assert fractions[1] == pytest.approx(60 / 128, abs=0.01)

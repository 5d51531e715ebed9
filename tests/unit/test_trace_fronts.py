"""Orientation per interface, coverage of the stored profiles, ``--interfaces auto``, the
edge width measured from the frames and the gap width between two sheet fronts.

Frames are rendered here: a scratch-assay-like sheet (textured tissue | empty gap |
textured tissue) and two-colour frames blurred by a known Gaussian."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np
import pytest

from interfacelab.extract.boundary import (
    Profile,
    TraceParams,
    _principal_axis,
    choose_axis,
    edge_width,
    gap_width,
    piece_axis,
    profile_rows_cols,
    single_valued_profile,
    trace_boundaries,
)
from interfacelab.extract.images import extract_image_frames, measure_edge_width
from interfacelab.extract.segment import SegmentationParams, segment_frame
from interfacelab.io.hdf5 import read_interfaces
from tests.synthetic_images import coverage, random_walk_interface, render_two_channel


def scratch_frame(
    height: int, width: int, fronts: tuple[float, float], *, amp: float = 25.0, seed: int = 0
):
    """(H, W) uint8 sheet frame: tissue left of front 0 and right of front 1, gap between.

    Tissue: grey 105 with a smooth random texture (std 30 grey levels, correlation 1.5 px);
    substrate: flat 120; PSF 1 px; Gaussian noise 3.  Each front is ``x0 + sum_k amp/k
    sin(2 pi k y / H + phi_k)`` (k = 1..11).  Returns the frame and the two true fronts
    ((H,) each, columns).
    """
    rng = np.random.default_rng(seed)
    rows = np.arange(height)
    hs = []
    for x0 in fronts:
        h = np.full(height, float(x0))
        for k in range(1, 12):
            h += amp / k * np.sin(2 * np.pi * k * rows / height + rng.uniform(0, 2 * np.pi))
        hs.append(h)
    tissue = coverage(hs[0], width, supersample=None) + (
        1.0 - coverage(hs[1], width, supersample=None)
    )
    tex = cv2.GaussianBlur(rng.standard_normal((height, width)).astype(np.float32), (0, 0), 1.5)
    tex /= tex.std()
    img = 120.0 * (1.0 - tissue) + tissue * (105.0 + 30.0 * tex)
    img = cv2.GaussianBlur(img.astype(np.float32), (0, 0), 1.0)
    img += 3.0 * rng.standard_normal(img.shape).astype(np.float32)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8), hs


@dataclass
class Frames:
    """The part of FrameSource that extract_image_frames reads."""

    frames: list
    time_units: str = "frame"
    warnings: list = field(default_factory=list)

    @property
    def times(self):
        return np.arange(len(self.frames), dtype=float)

    @property
    def n_frames(self):
        return len(self.frames)

    def __iter__(self):
        yield from enumerate(self.frames)


# ----------------------------------------------------------------------------- orientation


def test_piece_axis_from_own_geometry():
    rows = np.arange(0, 1500.0, 0.7)
    vertical = np.column_stack([rows, 400 + 20 * np.sin(rows / 90)])
    horizontal = vertical[:, ::-1].copy()
    assert piece_axis(vertical) == "y" and piece_axis(horizontal) == "x"
    # two vertical fronts 1500 px apart: the pooled principal axis is x (the old rule) ...
    right = vertical + [0, 1500]
    assert _principal_axis(np.concatenate([vertical, right])) == "x"
    # ... each front's own axis, and their length-weighted majority, is y
    assert choose_axis([vertical, right]) == "y"
    # a short horizontal piece does not outvote a long vertical one
    assert choose_axis([vertical, horizontal[:300]]) == "y"


def test_coverage_and_dropped_fraction_of_a_fold():
    """A contour that folds back by 30 px over a 100 px run: the first-crossing rule drops
    the fold (arc fraction known exactly), and the profile still spans the extent."""
    s = np.concatenate([np.arange(0, 100.0), np.arange(100.0, 70, -1), np.arange(70.0, 201)])
    h = np.zeros_like(s)
    prof = single_valued_profile(np.column_stack([s, h]), "y")
    assert prof.extent == 200.0 and prof.span == 200.0 and prof.coverage == 1.0
    # dropped: the 30 steps back and the 30 steps forward to 100 (the kept points cover
    # 0..100 and 101..200): 60 of 260 unit steps, less the half-steps at the run's ends
    assert prof.dropped_fraction == pytest.approx(59.5 / 260.0, abs=0.01)
    # a hook at the start (the contour dips below its first point): coverage < 1
    s2 = np.concatenate([np.arange(50.0, 20, -1), np.arange(20.0, 101)])
    hook = single_valued_profile(np.column_stack([s2, np.zeros_like(s2)]), "y")
    assert hook.extent == 80.0 and hook.coverage == pytest.approx(50.0 / 80.0)


# ----------------------------------------------------------------------------- auto fronts


@pytest.fixture(scope="module")
def wide_scratch(tmp_path_factory):
    """Two vertical fronts 1500 px apart in a 2304 x 1536 frame, through the command."""
    from tests.cli.conftest import Invoker

    d = tmp_path_factory.mktemp("scratch")
    img, hs = scratch_frame(1536, 2304, (402.0, 1902.0))
    src = d / "scratch.png"
    assert cv2.imwrite(str(src), img)
    out = d / "fronts.h5"
    res = Invoker().json("extract", src, "-o", out)
    return res, out, hs, d


def test_two_fronts_1500px_apart_span_the_rows(wide_scratch):
    """Defaults only (no --mode, --axis, --sigma or --interfaces): sheet mode, auto fronts,
    axis y; both stored profiles span >= 95 % of the 1536 rows (measured 98.8 %)."""
    res, out, hs, _ = wide_scratch
    assert res["mode"] == "sheet" and res["axis"] == "y" and res["n_interfaces"] == "auto"
    assert res["interfaces"] == 2 and res["frames_found"] == 1
    data, meta = read_interfaces(out)
    assert data.orientation == "y" and meta.parameters["interfaces"] == "auto"
    for j in (0, 1):
        line = data.polyline(j)
        assert np.ptp(line[:, 0]) >= 0.95 * 1536
        truth = np.interp(line[:, 0], np.arange(1536), hs[j])
        assert np.median(np.abs(line[:, 1] - truth)) < 3.0  # the front, not a fragment
    np.testing.assert_array_less(0.95, data.frame_data["coverage"][0])
    np.testing.assert_array_less(data.frame_data["dropped_fraction"][0], 0.10)
    assert not [w for w in res["warnings"] if "stored profile" in w]
    # the gap: 1500 px between the true fronts on average
    assert res["gap_width"][0] == pytest.approx(np.mean(hs[1] - hs[0]), abs=5.0)
    assert data.frame_data["gap_width"][0] == pytest.approx(res["gap_width"][0])


def test_auto_keeps_spanning_fronts_only(rng):
    """A small island of tissue in the gap is a closed contour that spans little: auto keeps
    the two fronts; with --interfaces 3 the island would be the third."""
    img, _ = scratch_frame(384, 512, (100.0, 400.0), amp=6.0, seed=3)
    yy, xx = np.mgrid[:384, :512]
    island = (yy - 190) ** 2 / 60.0**2 + (xx - 250) ** 2 / 30.0**2 < 1
    img[island] = np.clip(105 + 30 * rng.standard_normal(int(island.sum())), 0, 255)
    params = SegmentationParams(mode="sheet")
    seg = segment_frame(img, params)
    auto = trace_boundaries(seg, TraceParams(n_interfaces="auto"), params.sigma)
    three = trace_boundaries(seg, TraceParams(n_interfaces=3), params.sigma)
    assert len(three) == 3 and len(auto) == 2
    cols = sorted(float(np.mean(p[:, 1])) for p in auto)
    assert cols[0] == pytest.approx(100, abs=5) and cols[1] == pytest.approx(400, abs=5)


def test_interfaces_option_is_checked():
    from interfacelab.errors import InputError

    assert TraceParams(n_interfaces="auto").auto and TraceParams(n_interfaces=2.0).n_interfaces == 2
    for bad in (0, -1, 1.5, "two", True):
        with pytest.raises(InputError, match="--interfaces"):
            TraceParams(n_interfaces=bad)


# ----------------------------------------------------------------------------- coverage


def _two_dyes(mask: np.ndarray, rng, blur: float = 1.2) -> np.ndarray:
    a = cv2.GaussianBlur(mask.astype(np.float32), (0, 0), blur)
    ch = [12 + 190 * a, 14 + 150 * (1 - a)]
    ch = [c + rng.normal(0, 2.0, c.shape) for c in ch]
    return np.clip(np.dstack(ch), 0, 255).astype(np.uint8)


def test_overhang_warning_per_frame_with_numbers(rng):
    """A mushroom-shaped bulge of population A (head 60 px tall on a 12 px neck): the
    first-crossing rule drops the head's hidden sides, more than 10 % of the contour; the
    frame is warned about with the numbers, and frame_data carries them."""
    yy, xx = np.mgrid[:256, :256]
    flat = xx < 100
    mushroom = flat | ((np.abs(yy - 128) < 6) & (xx < 125)) | (
        (yy - 128) ** 2 / 30.0**2 + (xx - 150) ** 2 / 25.0**2 < 1
    )
    frames = Frames([_two_dyes(flat, rng), _two_dyes(mushroom, rng)])
    res = extract_image_frames(frames, SegmentationParams(mode="two-channel"), TraceParams())
    fd = res.frame_data
    assert fd["dropped_fraction"][0, 0] < 0.02 and fd["coverage"][0, 0] > 0.99
    assert 0.15 < fd["dropped_fraction"][1, 0] < 0.5  # measured 0.27
    warned = [w for w in res.warnings if "stored profile" in w]
    assert len(warned) == 1 and warned[0].startswith("frame 1: interface 0:")
    assert f"drops {fd['dropped_fraction'][1, 0]:.0%}" in warned[0]


def test_wrong_axis_is_warned(rng):
    """--axis x on a vertical front: stored along x, the profile keeps a sliver of the
    contour; the warning says the contour runs along y."""
    h = 128 + 10 * np.sin(np.arange(256) / 20.0)
    mask = np.arange(256)[None, :] < h[:, None]
    res = extract_image_frames(
        Frames([_two_dyes(mask, rng)]), SegmentationParams(mode="two-channel"), TraceParams("x")
    )
    assert res.axis == "x" and res.frame_data["dropped_fraction"][0, 0] > 0.5
    assert any("runs along y, the file's axis is x" in w for w in res.warnings)


# ----------------------------------------------------------------------------- edge width


@pytest.mark.parametrize("psf", [1.5, 3.0])
def test_edge_width_recovers_known_blur(psf):
    """Two-colour frames (cell texture 20 %, shot noise) blurred by a Gaussian PSF and
    smoothed by sigma = 1 px: the measured edge width is the total Gaussian blur
    sqrt(psf^2 + 1 + 1/12) (the last term: the pixel box) to 8 %.  Measured (seeds 0-2,
    mean of the two dyes): psf 1.5: 1.73, 1.85, 1.88 px (true 1.83); 3.0: 3.21, 3.11, 3.36
    (3.18); 5.0: 5.53, 5.20, 5.23 (5.11)."""
    from interfacelab.extract.images import frame_edge_width

    true = math.sqrt(psf**2 + 1.0 + 1.0 / 12.0)
    for seed in range(2):
        h = random_walk_interface(512, x0=256, amplitude_px=10, corr_px=4, seed=seed)
        img = render_two_channel(h, 512, psf_sigma=psf, texture=0.2, seed=seed)
        params = SegmentationParams(mode="two-channel", sigma=1.0)
        seg = segment_frame(img, params)
        pieces = trace_boundaries(seg, TraceParams(), params.sigma)
        line = profile_rows_cols(single_valued_profile(pieces[0], "y"), "y")
        measured = frame_edge_width(seg, [line], params.sigma)
        assert measured == pytest.approx(true, rel=0.08), (psf, seed, measured, true)


def test_edge_width_of_an_exact_erf():
    """On a noiseless map erf(d / (sqrt 2 s)) of the distance d to a tilted straight line,
    the estimator returns s to 2 % (measured 0.7: 0.707, 1: 0.983, 2.5: 2.483, 6: 5.993);
    cuts too short to reach the plateaus give NaN rather than a wrong number."""
    from scipy.special import erf

    yy, xx = np.mgrid[:300, :200].astype(float)
    c, sn = math.cos(0.2), math.sin(0.2)
    dist = (xx - 100.3) * c - (yy - 150) * sn
    rows = np.arange(300.0)
    line = np.column_stack([rows, 100.3 + (rows - 150) * sn / c])
    for s in (0.7, 1.0, 2.5, 6.0):
        fld = (0.5 * (1 + erf(dist / (math.sqrt(2) * s)))).astype(np.float32)
        assert edge_width(fld, [line], radius=5 * s + 2) == pytest.approx(s, rel=0.025)
        assert measure_edge_width(fld, [line], sigma=1.0) == pytest.approx(s, rel=0.025)
        # the level of the two sides does not matter
        assert edge_width(40 - 25 * fld, [line], radius=5 * s + 2) == pytest.approx(s, rel=0.025)
    assert math.isnan(edge_width(fld, [line], radius=4.0))


# ----------------------------------------------------------------------------- gap width


def _profile(along, height):
    return Profile(np.asarray(along, float), np.asarray(height, float), 0, 0.0, 0.0)


def test_gap_width_is_area_over_common_span():
    s = np.arange(0, 401.0)
    p0 = _profile(s, 100 + 10 * np.sin(2 * np.pi * s / 400))
    p1 = _profile(s[50:], 300 + 0 * s[50:])
    # over s in [50, 400]: mean of 200 - 10 sin(2 pi s / 400)
    ss = np.linspace(50, 400, 100001)
    expect = np.mean(200 - 10 * np.sin(2 * np.pi * ss / 400))
    assert gap_width(p0, p1) == pytest.approx(expect, abs=1e-3)
    assert gap_width(p1, p0) == pytest.approx(expect, abs=1e-3)
    assert math.isnan(gap_width(_profile([0, 10], [0, 0]), _profile([20, 30], [5, 5])))
    # the mid-line lies on tissue (class 1): the fronts bound a strip, not a gap
    classes = np.zeros((401, 400), np.uint8)
    assert gap_width(p0, p1, classes=classes, axis="y") == pytest.approx(expect, abs=1e-3)
    classes[:, 150:250] = 1
    assert math.isnan(gap_width(p0, p1, classes=classes, axis="y"))


def test_gap_width_through_the_command(tmp_path):
    """Two frames, the gap narrowing by 40 px: JSON gap_width per frame in the file's units,
    the human-readable line, --gap-plot and --psf."""
    from tests.cli.conftest import Invoker

    cli = Invoker()
    paths = []
    truth = []
    for i, (a, b) in enumerate([(80.0, 300.0), (100.0, 280.0)]):
        img, hs = scratch_frame(256, 384, (a, b), amp=5.0, seed=i)
        p = tmp_path / f"f_{i}.png"
        assert cv2.imwrite(str(p), img)
        paths.append(p)
        truth.append(float(np.mean(hs[1] - hs[0])) * 0.5)
    out = tmp_path / "g.h5"
    args = ["extract", *paths, "-o", out, "--pixel-size", "0.5", "--psf", "1.0"]
    res = cli.json(*args, "--gap-plot", tmp_path / "gap.png")
    assert res["gap_width_units"] == "um" and res["psf_px"] == 1.0
    # sheet fronts are traced to 1-2 px (measured 1.4 and 3.8 px wider than the truth),
    # the narrowing by 20 um to 0.5 um
    assert res["gap_width"] == pytest.approx(truth, abs=2.5)
    assert res["gap_width"][0] - res["gap_width"][1] == pytest.approx(20.0, abs=1.5)
    assert (tmp_path / "gap.png").stat().st_size > 1000 and res["gap_plot"]
    data, meta = read_interfaces(out)
    assert meta.parameters["psf_px"] == 1.0 and np.isfinite(meta.parameters["edge_width_px"])
    text = cli(*args, "--force").stdout
    assert "gap width (um) per frame: " in text and "edge width " in text
    cli.fails(*args, "--force", "--psf", "-1", match="psf")
    cli.fails(*args, "--force", "--gap-plot", tmp_path / "gap.jpg", match="--gap-plot")

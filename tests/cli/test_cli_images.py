"""extract from microscopy frames: TIFF stacks, channel files, image sequences, videos.

Every input is a small synthetic frame with a known boundary: population A (channel 0)
bright left of ``col = 60 + 5 sin(2 pi row / 50)``, population B (channel 1) bright right
of it, blurred and noisy.
"""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
import tifffile

from interfacelab.io.hdf5 import read_interfaces

H, W = 128, 120  # frame size (rows, columns)
X0 = 60.0  # mean boundary column, px
PX_UM = 0.5  # pixel size of the TIFF metadata, um
N_FRAMES = 4


def boundary(shift: float = 0.0) -> np.ndarray:
    """The true boundary column of each row, (H, 1)."""
    rows = np.arange(H, dtype=np.float64)[:, None]
    return X0 + shift + 5.0 * np.sin(2 * np.pi * rows / 50.0)


def _blur_noise(img: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    img = cv2.GaussianBlur(img, (0, 0), 1.5) + rng.normal(0.0, 6.0, img.shape)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def two_channel(seed: int, *, b_present: bool = True, gap: float = 0.0) -> np.ndarray:
    """(2, H, W) uint8: A left of the boundary, B right of it (B absent: noise only).

    With ``gap`` > 0 the populations are separated by a dark gap of that many pixels.
    """
    rng = np.random.default_rng(seed)
    cols = np.arange(W, dtype=np.float64)[None, :]
    h = boundary(0.5 * seed)
    a = np.where(cols < h - gap / 2, 200.0, 20.0)
    b = np.where(cols >= h + gap / 2, 180.0, 20.0) if b_present else np.full((H, W), 20.0)
    return np.stack([_blur_noise(a, rng), _blur_noise(b, rng)])


def sheet_image(seed: int, fronts: tuple[float, ...] = (X0,)) -> np.ndarray:
    """(H, W) uint8 phase-contrast-like sheet: textured tissue, flat substrate.

    One front: tissue left of it.  Two fronts (a scratch): tissue left of the first and
    right of the second, an empty gap between.
    """
    rng = np.random.default_rng(seed)
    texture = cv2.GaussianBlur(rng.normal(0.0, 1.0, (H, W)), (0, 0), 1.0)
    texture = 110.0 + 40.0 * texture / texture.std()
    cols = np.arange(W, dtype=np.float64)[None, :]
    rows = np.arange(H, dtype=np.float64)[:, None]
    wave = 3.0 * np.sin(2 * np.pi * rows / 40.0)
    tissue = cols < fronts[0] + wave
    if len(fronts) == 2:
        tissue |= cols > fronts[1] + wave
    img = np.where(tissue, texture, 110.0) + rng.normal(0.0, 1.0, (H, W))
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def imagej_write(path, stack: np.ndarray, axes: str):
    tifffile.imwrite(
        path,
        stack,
        imagej=True,
        metadata={"axes": axes, "finterval": 2.0, "unit": "um"},
        resolution=(1 / PX_UM, 1 / PX_UM),
    )
    return path


def write_mp4(path, frames: list[np.ndarray]):
    """Frames (2, H, W) as colour video: A in red, B in green (written BGR)."""
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 5.0, (W, H))
    assert vw.isOpened()
    for a, b in frames:
        bgr = np.zeros((H, W, 3), np.uint8)
        bgr[..., 2] = a
        bgr[..., 1] = b
        vw.write(bgr)
    vw.release()
    return path


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("frames")
    frames = np.stack([two_channel(i) for i in range(N_FRAMES)])  # T, C, Y, X
    out = {
        "frames": frames,
        "stack": imagej_write(d / "stack.tif", frames, "TCYX"),
        "a": imagej_write(d / "a.tif", frames[:, 0], "TYX"),
        "b": imagej_write(d / "b.tif", frames[:, 1], "TYX"),
        "mp4": write_mp4(d / "movie.mp4", list(frames)),
    }
    seq = []
    for i in range(3):
        p = d / f"sheet_{i + 1}.png"
        assert cv2.imwrite(str(p), sheet_image(i))
        seq.append(p)
    out["sequence"] = seq
    return out


def outputs(path):
    return sorted(p.name for p in path.iterdir())


def heights(data, frame: int | None = None) -> np.ndarray:
    """The height column of the points (of one frame index, or all)."""
    if frame is None:
        return data.points[:, 1]
    rows = [
        data.points[data.offsets[j] : data.offsets[j + 1]]
        for j in range(data.n_polylines)
        if data.frame[j] == frame
    ]
    return np.concatenate(rows)[:, 1]


# ----------------------------------------------------------------------------- stacks


def test_stack_in_um_and_spectrum_fit(cli, inputs, tmp_path):
    out = tmp_path / "i.h5"
    res = cli.json("extract", inputs["stack"], "-o", out, "--kt", "1", "--gamma0", "2")
    assert res["frames"] == N_FRAMES and res["interfaces"] == N_FRAMES
    assert res["frames_found"] == N_FRAMES and res["missing_frames"] == []
    assert res["units"] == "um" and res["px_per_unit"] == pytest.approx(2.0)
    assert res["pixel_size_um"] == pytest.approx(PX_UM)
    assert res["time_units"] == "s" and res["mode"] == "two-channel" and res["axis"] == "y"
    assert res["periodic"] is False and res["warnings"] == []
    assert res["overhangs"] == [0] * N_FRAMES
    data, meta = read_interfaces(out)
    assert data.units == "um" and data.time_units == "s" and data.orientation == "y"
    np.testing.assert_array_equal(data.frame_label, np.arange(N_FRAMES))
    np.testing.assert_allclose(data.time, 2.0 * np.arange(N_FRAMES))
    np.testing.assert_array_equal(data.frame, np.arange(N_FRAMES))
    np.testing.assert_array_equal(data.interface, np.zeros(N_FRAMES))
    assert np.all(np.isnan(data.period))
    assert data.frame_data["found"].tolist() == [True] * N_FRAMES
    along = data.points[:, 0]
    assert along.min() >= 0 and along.max() <= H * PX_UM
    assert along.max() - along.min() > 0.85 * H * PX_UM  # spans most of the height
    for f in range(N_FRAMES):  # frame f is shifted by 0.5 f px
        assert heights(data, f).mean() == pytest.approx((X0 + 0.5 * f) * PX_UM, abs=0.5)
    # the wavy boundary: at least one full period of the 5 px sine is seen in the heights
    h0 = heights(data, 0)
    assert 8 * PX_UM < h0.max() - h0.min() < 12 * PX_UM
    length = data.frame_data["length"][:, 0]
    np.testing.assert_allclose(length, res["mean_length"], rtol=0.05)
    assert length.min() > along.max() - along.min()  # arc length exceeds the span
    assert meta.parameters["px_per_unit"] == pytest.approx(2.0)
    assert meta.parameters["frame_interval_s"] == pytest.approx(2.0)
    # edge width: PSF 1.5 px and smoothing 1 px, sqrt(1.5^2 + 1^2) = 1.80 px (measured 1.8x)
    assert meta.parameters["edge_width_px"] == pytest.approx(1.80, abs=0.15)
    assert res["edge_width_px"] == pytest.approx(meta.parameters["edge_width_px"])
    assert np.all(np.abs(data.frame_data["edge_width"] - 1.80) < 0.2)
    assert "psf_px" not in meta.parameters and res["psf_px"] is None
    assert res["coverage"] == [[1.0]] * N_FRAMES and res["dropped_fraction"][0][0] < 0.05
    assert res["gap_width"] == [None] * N_FRAMES and res["gap_width_units"] == "um"

    spec = cli.json("spectrum", out, "-o", tmp_path / "s.h5")
    assert spec["periodic"] is False and spec["detrend"] == "chord"
    assert spec["n_interfaces"] == N_FRAMES and spec["units"] == "um"
    assert spec["length"] == pytest.approx(np.ptp(along), rel=0.05)  # open: L = the span
    np.testing.assert_allclose(spec["q"][0], 2 * np.pi / spec["length"], rtol=1e-9)
    assert len(spec["q"]) > 4 and all(np.isfinite(spec["hk2"]))
    # the default range starts well above the blur's wavelength: too few modes on a
    # 128-row frame, so the chain is checked on an explicit range
    fit = cli.json("fit", "cwt", tmp_path / "s.h5", "--q2-max", "1")
    assert fit["success"] and fit["n_modes"] >= 3 and fit["n_interfaces"] == N_FRAMES
    assert fit["length"] == pytest.approx(spec["length"])
    assert np.isfinite(fit["kt_over_gamma_eff"]) and fit["kt_over_gamma_eff"] > 0
    # a drawn boundary, not a thermal one: no A is known, but kT and gamma0 travel with the file
    assert fit["kt"] == 1.0 and fit["gamma0"] == 2.0
    assert fit["A"] == pytest.approx(2.0 * fit["kt_over_gamma_eff"], rel=1e-12)


def test_stack_units_and_scales(cli, inputs, tmp_path):
    ref = None
    cases = [
        (("--units", "px"), "px", 1.0),
        (("--pixel-size", "0.25"), "um", 4.0),
        (("--cell-size", "5"), "cell", 5 / PX_UM),
    ]
    for k, (opts, units, px_per_unit) in enumerate(cases):
        out = tmp_path / f"o{k}.h5"
        res = cli.json("extract", inputs["stack"], "-o", out, *opts)
        assert res["units"] == units
        assert res["px_per_unit"] == pytest.approx(px_per_unit)  # cell: 0.5 / 5 cell per px
        assert res["pixel_size_um"] == pytest.approx(0.25 if k == 1 else PX_UM)
        data, _ = read_interfaces(out)
        assert data.units == units
        assert heights(data, 0).mean() == pytest.approx(X0 / px_per_unit, abs=1.0 / px_per_unit)
        if ref is None:
            ref = data.points
        else:  # the same traced points, only scaled
            np.testing.assert_allclose(data.points * px_per_unit, ref, rtol=1e-9, atol=1e-9)
    cli.fails(
        "extract", inputs["stack"], "-o", tmp_path / "x.h5", "--units", "cell", match="--cell-size"
    )


def test_channel_files_equal_the_two_channel_stack(cli, inputs, tmp_path):
    a = cli.json("extract", inputs["stack"], "-o", tmp_path / "s.h5")
    b = cli.json("extract", inputs["a"], inputs["b"], "-o", tmp_path / "c.h5")
    assert (b["frames"], b["interfaces"], b["units"]) == (a["frames"], a["interfaces"], "um")
    assert b["px_per_unit"] == pytest.approx(a["px_per_unit"])
    da, _ = read_interfaces(tmp_path / "s.h5")
    db, _ = read_interfaces(tmp_path / "c.h5")
    np.testing.assert_array_equal(da.offsets, db.offsets)
    np.testing.assert_allclose(db.points, da.points, atol=1e-6)
    np.testing.assert_allclose(db.time, da.time)
    # explicit --channel-files, channels swapped: B left of A, the same line
    cli.json(
        "extract",
        inputs["b"],
        inputs["a"],
        "--channel-files",
        "--channels",
        "1,0",
        "-o",
        tmp_path / "w.h5",
    )
    dw, _ = read_interfaces(tmp_path / "w.h5")
    np.testing.assert_allclose(dw.points, da.points, atol=1e-6)


def test_frames_without_contact_are_missing(cli, inputs, tmp_path):
    frames = inputs["frames"].copy()
    frames[1] = two_channel(11, b_present=False)  # no population B
    frames[2] = two_channel(12, gap=24.0)  # A and B do not touch
    src = imagej_write(tmp_path / "m.tif", frames, "TCYX")
    out = tmp_path / "m.h5"
    res = cli.json("extract", src, "-o", out)
    assert res["frames"] == N_FRAMES and res["frames_found"] == 2
    assert res["missing_frames"] == [1, 2] and res["interfaces"] == 2
    assert any("frame 1" in w and "population B" in w for w in res["warnings"]), res["warnings"]
    assert any("frame 2" in w and "do not touch" in w for w in res["warnings"]), res["warnings"]
    data, _ = read_interfaces(out)
    assert data.frame_data["found"].tolist() == [True, False, False, True]
    assert data.frame.tolist() == [0, 3]  # the found frames are still written
    np.testing.assert_array_equal(data.frame_label, np.arange(N_FRAMES))
    assert np.isnan(data.frame_data["length"][1:3]).all()
    human = cli("extract", src, "-o", tmp_path / "h.h5")
    assert "2 of 4 frames with an interface" in human.stdout
    assert "missing frames (no interface): 1, 2" in human.stdout
    assert "warning: frame 1: no interface" in human.stderr


def test_frame_selection(cli, inputs, tmp_path):
    out = tmp_path / "f.h5"
    res = cli.json("extract", inputs["stack"], "--frames", "1:3", "-o", out)
    assert res["frames"] == 2 and res["interfaces"] == 2
    data, _ = read_interfaces(out)
    np.testing.assert_array_equal(data.frame_label, [1, 2])
    np.testing.assert_allclose(data.time, [2.0, 4.0])
    cli.json("extract", inputs["stack"], "--frames", "::3", "-o", tmp_path / "g.h5")
    data, _ = read_interfaces(tmp_path / "g.h5")
    np.testing.assert_array_equal(data.frame_label, [0, 3])
    cli.fails(
        "extract", inputs["stack"], "--frames", "10:20", "-o", tmp_path / "x.h5", match="--frames"
    )
    cli.fails(
        "extract", inputs["stack"], "--frames", "a:b", "-o", tmp_path / "x.h5", match="--frames"
    )
    assert outputs(tmp_path) == ["f.h5", "g.h5"]


# ----------------------------------------------------------------------------- videos


def test_channels_and_colour_video(cli, inputs, tmp_path):
    cli.fails(
        "extract", inputs["stack"], "--channels", "5", "-o", tmp_path / "x.h5", match="--channels"
    )
    cli.fails(
        "extract", inputs["stack"], "--channels", "a,b", "-o", tmp_path / "x.h5", match="--channels"
    )
    err = cli.fails("extract", inputs["mp4"], "-o", tmp_path / "x.h5", match="--mode")
    assert "--channels" in err and "3 channels" in err
    assert outputs(tmp_path) == []
    out = tmp_path / "v.h5"
    res = cli.json("extract", inputs["mp4"], "--channels", "0,1", "-o", out)
    assert res["mode"] == "two-channel" and res["units"] == "px" and res["pixel_size_um"] is None
    assert res["frames"] == N_FRAMES and res["missing_frames"] == []
    assert res["time_units"] == "s"  # 5 fps
    data, _ = read_interfaces(out)
    np.testing.assert_allclose(data.time, 0.2 * np.arange(N_FRAMES), atol=1e-9)
    for f in range(N_FRAMES):
        assert heights(data, f).mean() == pytest.approx(X0 + 0.5 * f, abs=1.0)
    # red and green swapped: A is the green channel, i.e. right of the boundary, same line
    cli.json("extract", inputs["mp4"], "--channels", "1,0", "-o", tmp_path / "s.h5")
    ds, _ = read_interfaces(tmp_path / "s.h5")
    assert heights(ds, 0).mean() == pytest.approx(heights(data, 0).mean(), abs=0.5)


def test_bad_files_fail_with_one_line(cli, inputs, tmp_path):
    rng = np.random.default_rng(3)
    junk = tmp_path / "x.mp4"
    junk.write_bytes(rng.bytes(4096))
    cli.fails("extract", junk, "-o", tmp_path / "o.h5", match=f"{junk}: cannot read video")
    tif = tmp_path / "x.tif"
    tif.write_bytes(rng.bytes(4096))
    cli.fails("extract", tif, "-o", tmp_path / "o.h5", match=f"{tif}: not a readable image")
    png = tmp_path / "x.png"
    png.write_bytes(rng.bytes(4096))
    cli.fails("extract", png, "-o", tmp_path / "o.h5", match=f"{png}")
    none = tmp_path / "none.tif"
    cli.fails("extract", none, "-o", tmp_path / "o.h5", match=f"{none}: no such file")
    cli.fails("extract", tmp_path / "*.jpg", "-o", tmp_path / "o.h5", match="no files match")
    assert not (tmp_path / "o.h5").exists()


def test_truncated_video_fails_or_warns(cli, inputs, tmp_path):
    data = inputs["mp4"].read_bytes()
    half = tmp_path / "half.mp4"
    half.write_bytes(data[: len(data) // 2])
    result = cli("extract", half, "--channels", "0,1", "-o", tmp_path / "o.h5", "--json", code=None)
    assert "Traceback" not in result.stderr
    if result.exit_code == 0:
        res = json.loads(result.stdout)
        assert res["warnings"] or res["frames_found"] == res["frames"]
    else:
        assert result.exit_code == 2
        assert result.stderr.count("\n") == 1 and "half.mp4" in result.stderr
        assert not (tmp_path / "o.h5").exists()


def test_truncated_avi_keeps_the_decodable_frames(cli, tmp_path):
    src = tmp_path / "v.avi"
    vw = cv2.VideoWriter(str(src), cv2.VideoWriter_fourcc(*"MJPG"), 5.0, (W, H))
    assert vw.isOpened()
    for i in range(8):
        a, b = two_channel(i)
        vw.write(np.dstack([np.zeros_like(a), b, a]))  # BGR: A red, B green
    vw.release()
    data = src.read_bytes()
    half = tmp_path / "half.avi"
    half.write_bytes(data[: len(data) // 2])
    result = cli("extract", half, "--channels", "0,1", "-o", tmp_path / "o.h5", "--json", code=None)
    assert "Traceback" not in result.stderr
    if result.exit_code != 0:  # a decoder that gives up at once: one line
        assert result.exit_code == 2 and result.stderr.count("\n") == 1
        return
    res = json.loads(result.stdout)
    assert res["frames"] == 8 and 0 < res["frames_found"] < 8
    assert res["missing_frames"] == list(range(res["frames_found"], 8))
    assert any("could not be decoded" in w for w in res["warnings"]), res["warnings"]
    human = cli("extract", half, "--channels", "0,1", "-o", tmp_path / "h.h5")
    assert "missing frames" in human.stdout and "could not be decoded" in human.stderr


def test_no_interface_at_all_fails(cli, tmp_path):
    one = tmp_path / "one.tif"
    tifffile.imwrite(one, two_channel(0, b_present=False), imagej=True, metadata={"axes": "CYX"})
    err = cli.fails("extract", one, "-o", tmp_path / "o.h5", match="no interface found")
    assert "population B" in err
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.full((H, W), 128, np.uint8))
    err2 = cli.fails(
        "extract",
        blank,
        "--mode",
        "sheet",
        "-o",
        tmp_path / "o.h5",
        "--overlay",
        tmp_path / "ov.png",
        match="no interface found",
    )
    # the command fails, but the diagnostic overlay is written and named in the message
    assert outputs(tmp_path) == ["blank.png", "one.tif", "ov.png"]
    assert "diagnostic overlay" in err2 and str(tmp_path / "ov.png") in err2
    assert err2.count("(") == err2.count(")")  # the message's parentheses are closed


# ----------------------------------------------------------------------------- options


def test_roi(cli, inputs, tmp_path):
    cli.fails(
        "extract", inputs["stack"], "--roi", "0,0,5000,10", "-o", tmp_path / "x.h5", match="--roi"
    )
    cli.fails("extract", inputs["stack"], "--roi", "1,2,3", "-o", tmp_path / "x.h5", match="--roi")
    assert outputs(tmp_path) == []
    x0, y0, x1, y1 = 30, 20, 100, 110
    out = tmp_path / "r.h5"
    res = cli.json(
        "extract", inputs["stack"], "--roi", f"{x0},{y0},{x1},{y1}", "--units", "px", "-o", out
    )
    assert res["frames_found"] == N_FRAMES
    data, meta = read_interfaces(out)
    along, height = data.points.T
    assert along.min() >= y0 and along.max() <= y1 - 1
    assert height.min() >= x0 and height.max() <= x1 - 1
    assert along.max() - along.min() > 0.8 * (y1 - y0)
    assert height.mean() == pytest.approx(X0 + 0.75, abs=1.5)  # full-frame coordinates
    assert meta.parameters["roi"] == [x0, y0, x1, y1]


def test_overlays_and_existing_outputs(cli, inputs, tmp_path):
    png, mp4 = tmp_path / "ov.png", tmp_path / "ov.mp4"
    res = cli.json("extract", inputs["stack"], "-o", tmp_path / "a.h5", "--overlay", png)
    assert res["overlay"] == str(png)
    img = cv2.imread(str(png))
    assert img is not None and img.ndim == 3 and min(img.shape[:2]) >= 64
    cli.json("extract", inputs["stack"], "-o", tmp_path / "b.h5", "--overlay", mp4)
    cap = cv2.VideoCapture(str(mp4))
    try:
        n = 0
        while True:
            ok, frame = cap.read()
            if not ok:
                break
            n += 1
            assert frame.shape[2] == 3
    finally:
        cap.release()
    assert n == N_FRAMES
    before = {p: p.stat().st_mtime_ns for p in (png, mp4, tmp_path / "a.h5")}
    cli.fails(
        "extract", inputs["stack"], "-o", tmp_path / "a.h5", match="output exists; pass --force"
    )
    cli.fails(
        "extract",
        inputs["stack"],
        "-o",
        tmp_path / "c.h5",
        "--overlay",
        png,
        match="output exists; pass --force",
    )
    cli.fails(
        "extract",
        inputs["stack"],
        "-o",
        tmp_path / "c.h5",
        "--overlay",
        tmp_path / "x.gif",
        match="--overlay",
    )
    junk = tmp_path / "junk.mp4"  # refused before the input is even opened
    junk.write_bytes(b"\0" * 64)
    cli.fails("extract", junk, "-o", tmp_path / "a.h5", match="a.h5: output exists")
    cli.fails("extract", junk, "-o", tmp_path / "c.h5", "--overlay", png, match="output exists")
    assert {p: p.stat().st_mtime_ns for p in before} == before
    assert not (tmp_path / "c.h5").exists()
    cli("extract", inputs["stack"], "-o", tmp_path / "a.h5", "--overlay", png, "--force")
    assert cv2.imread(str(png)) is not None


def test_horizontal_interface(cli, inputs, tmp_path):
    frames = np.ascontiguousarray(inputs["frames"].swapaxes(2, 3))  # T, C, X -> rows, Y -> cols
    src = imagej_write(tmp_path / "t.tif", frames, "TCYX")
    for axis in ("x", "auto"):
        out = tmp_path / f"{axis}.h5"
        res = good = cli.json("extract", src, "--axis", axis, "--units", "px", "-o", out)
        assert res["axis"] == "x" and res["frames_found"] == N_FRAMES
        assert res["overhangs_total"] == 0
        data, _ = read_interfaces(out)
        assert data.orientation == "x"
        assert heights(data, 0).mean() == pytest.approx(X0, abs=1.0)
        assert np.ptp(data.points[:, 0]) > 0.85 * H
    # forcing the wrong axis: the line is read across, a few points and many overhangs
    res = cli.json("extract", src, "--axis", "y", "--units", "px", "-o", tmp_path / "y.h5")
    assert res["axis"] == "y" and res["overhangs_total"] > 0
    assert res["points"] < 0.5 * good["points"]


def test_mixed_inputs_and_period(cli, inputs, tmp_path):
    csv = tmp_path / "p.csv"
    csv.write_text("frame,interface,y,x\n0,0,0,1\n0,0,1,1\n")
    cli.fails("extract", csv, inputs["stack"], "-o", tmp_path / "o.h5", match="cannot mix")
    cli.fails("extract", inputs["stack"], csv, "-o", tmp_path / "o.h5", match="cannot mix")
    cli.fails(
        "extract", inputs["stack"], "--period", "64", "-o", tmp_path / "o.h5", match="--period"
    )
    assert outputs(tmp_path) == ["p.csv"]


# ----------------------------------------------------------------------------- sheets


def test_png_sequence_in_sheet_mode(cli, inputs, tmp_path):
    out = tmp_path / "q.h5"
    res = cli.json("extract", *inputs["sequence"], "-o", out)
    assert res["mode"] == "sheet" and res["units"] == "px" and res["time_units"] == "frame"
    assert res["frames"] == 3 and res["frames_found"] == 3
    data, _ = read_interfaces(out)
    np.testing.assert_array_equal(data.frame_label, [1, 2, 3])  # numbers ending the names
    for f in range(3):
        assert heights(data, f).mean() == pytest.approx(X0, abs=2.0)
    res = cli.json("extract", inputs["sequence"][0].parent / "sheet_*.png", "-o", tmp_path / "g.h5")
    assert res["frames"] == 3
    # a damaged file in a sequence is a missing frame, not an error
    bad = tmp_path / "sheet_4.png"
    bad.write_bytes(inputs["sequence"][0].read_bytes()[:300])
    res = cli.json("extract", *inputs["sequence"], bad, "-o", tmp_path / "d.h5")
    assert res["frames"] == 4 and res["missing_frames"] == [4]
    assert any(str(bad) in w and "could not be decoded" in w for w in res["warnings"])


def test_scratch_has_two_fronts_numbered_left_to_right(cli, tmp_path):
    src = tmp_path / "scratch.png"
    assert cv2.imwrite(str(src), sheet_image(5, fronts=(35.0, 85.0)))
    out = tmp_path / "s.h5"
    res = cli.json("extract", src, "--mode", "sheet", "--interfaces", "2", "-o", out)
    assert res["frames"] == 1 and res["interfaces"] == 2 and res["frames_found"] == 1
    data, _ = read_interfaces(out)
    assert data.interface.tolist() == [0, 1] and data.frame.tolist() == [0, 0]
    means = [data.points[data.offsets[j] : data.offsets[j + 1], 1].mean() for j in (0, 1)]
    assert means[0] == pytest.approx(35.0, abs=2.0)
    assert means[1] == pytest.approx(85.0, abs=2.0)
    assert np.isfinite(data.frame_data["length"][0]).all()
    # sheet mode's default, --interfaces auto: both fronts span the field
    auto = cli.json("extract", src, "--mode", "sheet", "-o", tmp_path / "auto.h5")
    assert auto["interfaces"] == 2 and auto["n_interfaces"] == "auto"
    assert auto["gap_width"][0] == pytest.approx(50.0, abs=2.0) and auto["gap_width_units"] == "px"
    one = cli.json("extract", src, "--mode", "sheet", "--interfaces", "1", "-o", tmp_path / "1.h5")
    assert one["interfaces"] == 1 and one["gap_width"] == [None]
    cli.fails("extract", src, "--interfaces", "two", "-o", tmp_path / "x.h5", match="--interfaces")
    cli.fails("extract", src, "--interfaces", "0", "-o", tmp_path / "x.h5", match="--interfaces")


def test_bad_kt_is_refused_before_reading_frames(cli, tmp_path):
    junk = tmp_path / "junk.mp4"
    junk.write_bytes(b"\0" * 64)
    cli.fails("extract", junk, "--kt", "-1", "-o", tmp_path / "o.h5", match="`kt` must be")

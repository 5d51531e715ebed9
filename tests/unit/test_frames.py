"""Frame readers for microscopy input (interfacelab.io.frames): synthetic files and real ones."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
import tifffile

from interfacelab.errors import InputError
from interfacelab.io.frames import (
    IMAGE_SUFFIXES,
    TIFF_SUFFIXES,
    FrameSource,
    is_frame_input,
    open_frames,
)

H, W = 24, 32


def _read_all(src: FrameSource) -> list[tuple[int, np.ndarray | None]]:
    return list(src)


def _hyperstack(path: Path, t=4, c=2, dtype=np.uint16) -> np.ndarray:
    """ImageJ TCYX stack whose pixel value encodes (frame, channel): 100 * t + 10 * c."""
    a = np.zeros((t, c, H, W), dtype=dtype)
    for i in range(t):
        for j in range(c):
            a[i, j] = 100 * i + 10 * j
    a[..., 0, 0] += 1  # not constant over the frame
    tifffile.imwrite(
        path,
        a,
        imagej=True,
        metadata={"axes": "TCYX", "unit": "um", "finterval": 2.5},
        resolution=(1 / 0.65, 1 / 0.65),
    )
    return a


def _write_video(path: Path, fourcc: str, n: int = 12, fps: float = 10.0) -> bool:
    """A BGR video of pure red frames whose blue channel grows with the frame index."""
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*fourcc), fps, (64, 48))
    if not w.isOpened():
        w.release()
        return False
    for i in range(n):
        img = np.zeros((48, 64, 3), np.uint8)
        img[..., 2] = 220  # red (BGR order)
        img[..., 0] = min(255, 5 * i)  # blue
        w.write(img)
    w.release()
    return path.exists() and path.stat().st_size > 0


# --------------------------------------------------------------------------------------
# Suffixes
# --------------------------------------------------------------------------------------


def test_suffix_tuples():
    assert set(TIFF_SUFFIXES) <= set(IMAGE_SUFFIXES)


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("movie.mp4", True),
        ("MOVIE.AVI", True),
        ("stack.TIF", True),
        ("a/b/0.jpeg", True),
        (Path("x.png"), True),
        ("frames/*.png", True),
        ("frames/img_??.tiff", True),
        ("*.[tT][iI][fF]", True),
        ("points.csv", False),
        ("frames/*", False),
        ("*.txt", False),
        ("noext", False),
    ],
)
def test_is_frame_input(name, expected):
    assert is_frame_input(name) is expected


# --------------------------------------------------------------------------------------
# TIFF
# --------------------------------------------------------------------------------------


def test_imagej_hyperstack(tmp_path):
    p = tmp_path / "hs.tif"
    a = _hyperstack(p)
    with open_frames([p]) as src:
        assert src.kind == "stack"
        assert src.paths == (p,)
        assert (src.n_frames, src.height, src.width, src.n_channels) == (4, H, W, 2)
        assert src.dtype == np.uint16
        assert src.channel_names == ("0", "1")
        assert src.pixel_size == pytest.approx(0.65, rel=1e-3)
        assert src.frame_interval == pytest.approx(2.5)
        assert src.time_units == "s"
        np.testing.assert_array_equal(src.frame_labels, [0, 1, 2, 3])
        assert src.frame_labels.dtype == np.int64
        np.testing.assert_allclose(src.times, [0, 2.5, 5, 7.5])
        assert src.times.dtype == np.float64
        frames = _read_all(src)
        assert [lab for lab, _ in frames] == [0, 1, 2, 3]
        for lab, f in frames:
            assert f.shape == (H, W, 2) and f.dtype == np.uint16
            np.testing.assert_array_equal(f, np.moveaxis(a[lab], 0, -1))
        assert src.warnings == []


def test_imagej_time_unit(tmp_path):
    p = tmp_path / "tu.tif"
    a = np.zeros((3, 8, 9), np.uint8)
    tifffile.imwrite(p, a, imagej=True, metadata={"axes": "TYX", "finterval": 2, "tunit": "min"})
    with open_frames([p]) as src:
        assert src.frame_interval == pytest.approx(120.0)
        np.testing.assert_allclose(src.times, [0, 120, 240])
        assert src.pixel_size is None
        assert src.n_channels == 1


def test_channel_selection_and_swap(tmp_path):
    p = tmp_path / "hs.tif"
    a = _hyperstack(p)
    with open_frames([p], channels=[1, 0]) as src:
        assert src.n_channels == 2
        assert src.channel_names == ("1", "0")
        for lab, f in src:
            np.testing.assert_array_equal(f[..., 0], a[lab, 1])
            np.testing.assert_array_equal(f[..., 1], a[lab, 0])
    with open_frames([p], channels=[1]) as src:
        assert src.n_channels == 1
        f = next(iter(src))[1]
        assert f.shape == (H, W, 1)
        np.testing.assert_array_equal(f[..., 0], a[0, 1])


def test_reads_only_selected_channel_pages(tmp_path, monkeypatch):
    p = tmp_path / "hs.tif"
    _hyperstack(p, t=5, c=3)
    read = []
    original = tifffile.TiffPage.asarray

    def counting(self, *args, **kwargs):
        read.append(self.index)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(tifffile.TiffPage, "asarray", counting)
    with open_frames([p], channels=[2], frames=slice(1, None, 2)) as src:
        _read_all(src)
    # Pages are ordered T, C: frame t, channel c is page 3 t + c.
    assert read == [3 * 1 + 2, 3 * 3 + 2]


def test_streaming_never_reads_whole_stack(tmp_path, monkeypatch):
    p = tmp_path / "long.tif"
    rng = np.random.default_rng(1)
    a = rng.integers(0, 255, (200, 16, 16), dtype=np.uint8)
    tifffile.imwrite(p, a, imagej=True, metadata={"axes": "TYX"})

    def forbidden(*args, **kwargs):
        raise AssertionError("the whole stack was read")

    monkeypatch.setattr(tifffile.TiffPageSeries, "asarray", forbidden)
    monkeypatch.setattr(tifffile.TiffFile, "asarray", forbidden)
    monkeypatch.setattr(tifffile, "imread", forbidden)
    reads = []
    original = tifffile.TiffPage.asarray

    def counting(self, *args, **kwargs):
        reads.append(1)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(tifffile.TiffPage, "asarray", counting)
    with open_frames([p]) as src:
        assert src.n_frames == 200
        n = 0
        for lab, f in src:
            np.testing.assert_array_equal(f[..., 0], a[lab])
            n += 1
        assert n == 200
    assert len(reads) == 200
    reads.clear()
    with open_frames([p], frames=slice(0, None, 50)) as src:
        assert [lab for lab, _ in src] == [0, 50, 100, 150]
    assert len(reads) == 4


def test_truncated_imagej_uses_raw_pages(tmp_path):
    p = tmp_path / "tr.tif"
    a = np.arange(3 * 2 * 8 * 9, dtype=np.uint16).reshape(3, 2, 8, 9)
    tifffile.imwrite(p, a, imagej=True, metadata={"axes": "TCYX"}, truncate=True)
    with open_frames([p], channels=[1]) as src:
        assert (src.n_frames, src.n_channels) == (3, 1)
        for lab, f in src:
            assert f.dtype == np.uint16 and f.dtype.isnative
            np.testing.assert_array_equal(f[..., 0], a[lab, 1])


def test_ome_tiff_metadata(tmp_path):
    p = tmp_path / "x.ome.tif"
    a = np.arange(3 * 2 * 8 * 9, dtype=np.uint16).reshape(3, 2, 8, 9)
    tifffile.imwrite(
        p,
        a,
        ome=True,
        metadata={
            "axes": "TCYX",
            "PhysicalSizeX": 0.3,
            "TimeIncrement": 3,
            "TimeIncrementUnit": "min",
        },
    )
    with open_frames([p], frames=slice(1, None)) as src:
        assert src.kind == "stack"
        assert src.pixel_size == pytest.approx(0.3)
        assert src.frame_interval == pytest.approx(180.0)
        np.testing.assert_array_equal(src.frame_labels, [1, 2])
        np.testing.assert_allclose(src.times, [180, 360])
        for lab, f in src:
            np.testing.assert_array_equal(f, np.moveaxis(a[lab], 0, -1))


def test_ome_pixel_size_unit(tmp_path):
    p = tmp_path / "nm.ome.tif"
    tifffile.imwrite(
        p,
        np.zeros((2, 8, 9), np.uint8),
        ome=True,
        metadata={"axes": "TYX", "PhysicalSizeX": 250, "PhysicalSizeXUnit": "nm"},
    )
    with open_frames([p]) as src:
        assert src.pixel_size == pytest.approx(0.25)
        assert src.frame_interval is None
        assert src.time_units == "frame"
        np.testing.assert_allclose(src.times, [0, 1])


def test_plain_multipage(tmp_path):
    p = tmp_path / "plain.tiff"
    a = np.random.default_rng(2).random((5, 8, 9)).astype(np.float32)
    tifffile.imwrite(p, a, photometric="minisblack")
    with open_frames([p], frames=slice(-2, None)) as src:
        assert src.kind == "stack"
        assert src.dtype == np.float32
        assert src.pixel_size is None and src.frame_interval is None
        np.testing.assert_array_equal(src.frame_labels, [3, 4])
        np.testing.assert_allclose(src.times, [3, 4])
        for lab, f in src:
            np.testing.assert_array_equal(f[..., 0], a[lab])


def test_flattened_frame_axes(tmp_path):
    p = tmp_path / "tz.tif"
    a = np.arange(2 * 3 * 4 * 5, dtype=np.uint8).reshape(2, 3, 4, 5)
    tifffile.imwrite(p, a, imagej=True, metadata={"axes": "TZYX", "finterval": 1.0})
    with open_frames([p]) as src:
        assert src.n_frames == 6
        assert src.frame_interval is None and src.time_units == "frame"
        assert any("flattened" in w for w in src.warnings)
        got = [f[..., 0] for _, f in src]
        np.testing.assert_array_equal(np.stack(got), a.reshape(6, 4, 5))


def test_resolution_unit_centimeter_and_inch(tmp_path):
    cm = tmp_path / "cm.tif"
    tifffile.imwrite(
        cm,
        np.zeros((8, 9), np.uint8),
        resolution=(1e4 / 0.5, 1e4 / 0.5),
        resolutionunit="CENTIMETER",
    )
    inch = tmp_path / "inch.tif"
    tifffile.imwrite(inch, np.zeros((8, 9), np.uint8), resolution=(72, 72), resolutionunit="INCH")
    with open_frames([cm]) as src:
        assert src.pixel_size == pytest.approx(0.5)
        assert src.kind == "images" and src.n_frames == 1
    with open_frames([inch]) as src:
        assert src.pixel_size is None


def test_rgb_tiff(tmp_path):
    p = tmp_path / "rgb.tif"
    a = np.zeros((8, 9, 3), np.uint8)
    a[..., 0], a[..., 1], a[..., 2] = 10, 20, 30
    tifffile.imwrite(p, a)
    with open_frames([p]) as src:
        assert (src.n_frames, src.n_channels) == (1, 3)
        assert src.channel_names == ("R", "G", "B")
        f = next(iter(src))[1]
        np.testing.assert_array_equal(f, a)
    planar = tmp_path / "planar.tif"
    tifffile.imwrite(planar, np.moveaxis(a, -1, 0), photometric="rgb", planarconfig="separate")
    with open_frames([planar], channels=[2]) as src:
        assert src.channel_names == ("B",)
        np.testing.assert_array_equal(next(iter(src))[1][..., 0], 30)


def test_corrupt_page_yields_none(tmp_path):
    p = tmp_path / "cz.tif"
    a = np.random.default_rng(0).integers(0, 255, (4, 32, 32), dtype=np.uint8)
    tifffile.imwrite(p, a, compression="zlib", photometric="minisblack")
    with tifffile.TiffFile(p) as t:
        off, n = t.pages[2].dataoffsets[0], t.pages[2].databytecounts[0]
    raw = bytearray(p.read_bytes())
    raw[off : off + n] = bytes(n)
    p.write_bytes(bytes(raw))
    with open_frames([p]) as src:
        frames = _read_all(src)
        assert [lab for lab, _ in frames] == [0, 1, 2, 3]
        assert frames[2][1] is None
        np.testing.assert_array_equal(frames[3][1][..., 0], a[3])
        assert len(src.warnings) == 1 and "frame 2 could not be decoded" in src.warnings[0]


def test_corrupt_tiff(tmp_path):
    p = tmp_path / "bad.tif"
    p.write_bytes(np.random.default_rng(3).integers(0, 255, 1000, dtype=np.uint8).tobytes())
    with pytest.raises(InputError, match=r"bad\.tif: not a readable image \(") as e:
        open_frames([p])
    assert "\n" not in str(e.value)


# --------------------------------------------------------------------------------------
# Image sequences
# --------------------------------------------------------------------------------------


def _png_sequence(folder: Path, names=("10", "0", "5"), dtype=np.uint8) -> dict[int, np.ndarray]:
    out = {}
    for k, name in enumerate(names):
        img = np.full((H, W), 1000 * k + 7 if dtype == np.uint16 else 40 * k + 7, dtype)
        assert cv2.imwrite(str(folder / f"{name}.png"), img)
        out[name] = img
    return out


def test_png_sequence_natural_sort_and_labels(tmp_path):
    imgs = _png_sequence(tmp_path)
    given = [tmp_path / "10.png", tmp_path / "0.png", tmp_path / "5.png"]
    with open_frames(given) as src:
        assert src.kind == "images"
        assert [p.name for p in src.paths] == ["0.png", "5.png", "10.png"]
        np.testing.assert_array_equal(src.frame_labels, [0, 5, 10])
        np.testing.assert_allclose(src.times, [0, 5, 10])
        assert src.time_units == "frame" and src.frame_interval is None
        assert (src.n_channels, src.dtype) == (1, np.uint8)
        for lab, f in src:
            assert f.shape == (H, W, 1)
            np.testing.assert_array_equal(f[..., 0], imgs[str(lab)])
    with open_frames(given, frames=slice(1, None)) as src:
        np.testing.assert_array_equal(src.frame_labels, [5, 10])


def test_sixteen_bit_png_preserved(tmp_path):
    imgs = _png_sequence(tmp_path, names=("0", "1"), dtype=np.uint16)
    with open_frames(sorted(tmp_path.glob("*.png"))) as src:
        assert src.dtype == np.uint16
        for lab, f in src:
            assert f.dtype == np.uint16
            np.testing.assert_array_equal(f[..., 0], imgs[str(lab)])


def test_colour_png_is_rgb(tmp_path):
    bgr = np.zeros((H, W, 3), np.uint8)
    bgr[..., 0], bgr[..., 1], bgr[..., 2] = 10, 20, 30  # B, G, R
    cv2.imwrite(str(tmp_path / "c.png"), bgr)
    bgra = np.dstack([bgr, np.full((H, W), 40, np.uint8)])
    cv2.imwrite(str(tmp_path / "a.png"), bgra)
    with open_frames([tmp_path / "c.png"]) as src:
        assert src.channel_names == ("R", "G", "B")
        f = next(iter(src))[1]
        assert f[0, 0].tolist() == [30, 20, 10]
    with open_frames([tmp_path / "a.png"], channels=[3, 0]) as src:
        assert src.channel_names == ("A", "R")
        assert next(iter(src))[1][0, 0].tolist() == [40, 30]


def test_jpeg_sequence(tmp_path):
    for i in (0, 5, 10):
        cv2.imwrite(str(tmp_path / f"{i}.jpeg"), np.full((H, W), 20 * i + 10, np.uint8))
    with open_frames([str(tmp_path / "*.jpeg")]) as src:
        np.testing.assert_array_equal(src.frame_labels, [0, 5, 10])
        assert src.n_channels == 1
        vals = [int(np.median(f)) for _, f in src]
        assert vals == pytest.approx([10, 110, 210], abs=3)


def test_labels_fall_back_to_positions(tmp_path):
    for name in ("b", "a", "c"):
        cv2.imwrite(str(tmp_path / f"{name}.png"), np.zeros((H, W), np.uint8))
    with open_frames([str(tmp_path / "*.png")]) as src:
        assert [p.name for p in src.paths] == ["a.png", "b.png", "c.png"]
        np.testing.assert_array_equal(src.frame_labels, [0, 1, 2])
    for name in ("x1", "y1"):
        cv2.imwrite(str(tmp_path / f"{name}.bmp"), np.zeros((H, W), np.uint8))
    with open_frames([str(tmp_path / "*.bmp")]) as src:
        np.testing.assert_array_equal(src.frame_labels, [0, 1])


def test_glob_errors(tmp_path):
    with pytest.raises(InputError, match=r"\*\.png: no files match this pattern"):
        open_frames([str(tmp_path / "*.png")])
    (tmp_path / "notes.txt").write_text("x")
    with pytest.raises(InputError, match=r"no image or video files match this pattern"):
        open_frames([str(tmp_path / "*.txt")])


def test_sequence_size_mismatch(tmp_path):
    cv2.imwrite(str(tmp_path / "0.png"), np.zeros((H, W), np.uint8))
    cv2.imwrite(str(tmp_path / "1.png"), np.zeros((H + 1, W), np.uint8))
    msg = rf"1\.png: image size \(H, W\) \({H + 1}, {W}\) differs from .*0\.png \({H}, {W}\)"
    with pytest.raises(InputError, match=msg):
        open_frames([tmp_path / "0.png", tmp_path / "1.png"])


def test_sequence_channel_mismatch_while_reading(tmp_path):
    cv2.imwrite(str(tmp_path / "0.png"), np.zeros((H, W), np.uint8))
    cv2.imwrite(str(tmp_path / "1.png"), np.zeros((H, W, 3), np.uint8))
    with open_frames([tmp_path / "0.png", tmp_path / "1.png"]) as src:
        it = iter(src)
        assert next(it)[1].shape == (H, W, 1)
        with pytest.raises(InputError, match=r"1\.png: image \(H, W, C, dtype\) .* differs"):
            next(it)


def test_sequence_truncated_image_yields_none(tmp_path):
    for i in range(3):
        cv2.imwrite(str(tmp_path / f"{i}.png"), np.full((H, W), i, np.uint8))
    bad = tmp_path / "2.png"
    bad.write_bytes(bad.read_bytes()[:60])
    with open_frames([str(tmp_path / "*.png")]) as src:
        frames = _read_all(src)
        assert frames[0][1] is not None and frames[2][1] is None
        assert any("frame 2 could not be decoded" in w for w in src.warnings)


def test_corrupt_png(tmp_path):
    p = tmp_path / "x.png"
    p.write_bytes(b"not a png at all" * 10)
    with pytest.raises(
        InputError, match=r"x\.png: not a readable image \(OpenCV cannot decode it\)"
    ):
        open_frames([p])


# --------------------------------------------------------------------------------------
# Channel files
# --------------------------------------------------------------------------------------


def _stack(path: Path, value: int, n=5, shape=(H, W)) -> np.ndarray:
    a = np.zeros((n, *shape), np.uint8)
    for i in range(n):
        a[i] = value + i
    tifffile.imwrite(path, a, imagej=True, metadata={"axes": "ZYX"})
    return a


def test_channel_files(tmp_path):
    a = _stack(tmp_path / "c2.tif", 10)
    b = _stack(tmp_path / "c3.tif", 50)
    with open_frames([tmp_path / "c2.tif", tmp_path / "c3.tif"]) as src:
        assert src.kind == "channel-files"
        assert (src.n_frames, src.height, src.width, src.n_channels) == (5, H, W, 2)
        assert src.channel_names == ("c2", "c3")
        assert src.dtype == np.uint8
        np.testing.assert_array_equal(src.frame_labels, np.arange(5))
        for lab, f in src:
            np.testing.assert_array_equal(f[..., 0], a[lab])
            np.testing.assert_array_equal(f[..., 1], b[lab])
    # Given order is the channel order (no sorting); channels index over all files.
    with open_frames(
        [tmp_path / "c3.tif", tmp_path / "c2.tif"], channels=[1], frames=slice(3, None)
    ) as src:
        assert src.channel_names == ("c2",)
        assert [(lab, int(f[0, 0, 0])) for lab, f in src] == [(3, 13), (4, 14)]


def test_tiff_sequence(tmp_path):
    for i in (10, 2, 1):
        tifffile.imwrite(
            tmp_path / f"frame_{i}.tif",
            np.full((H, W), i, np.uint16),
            resolution=(1e4 / 0.4, 1e4 / 0.4),
            resolutionunit="CENTIMETER",
        )
    with open_frames([str(tmp_path / "frame_*.tif")]) as src:
        assert src.kind == "images"
        assert [p.name for p in src.paths] == ["frame_1.tif", "frame_2.tif", "frame_10.tif"]
        np.testing.assert_array_equal(src.frame_labels, [1, 2, 10])
        assert src.pixel_size == pytest.approx(0.4)
        assert src.dtype == np.uint16
        assert [(lab, int(f[0, 0, 0])) for lab, f in src] == [(1, 1), (2, 2), (10, 10)]


def test_channel_files_of_videos(tmp_path):
    a, b = tmp_path / "a.avi", tmp_path / "b.avi"
    if not (_write_video(a, "MJPG", n=6) and _write_video(b, "MJPG", n=6)):
        pytest.skip("this OpenCV build cannot write MJPG .avi")
    with open_frames([a, b], channels=[3, 0]) as src:
        assert src.kind == "channel-files"
        assert src.channel_names == ("b:R", "a:R")
        assert src.frame_interval == pytest.approx(0.1)
        frames = _read_all(src)
        assert len(frames) == 6 and all(f.shape == (48, 64, 2) for _, f in frames)
        assert frames[0][1].mean() > 180


def test_channel_files_forced_for_single_images(tmp_path):
    cv2.imwrite(str(tmp_path / "r.png"), np.full((H, W), 1, np.uint8))
    cv2.imwrite(str(tmp_path / "g.png"), np.full((H, W), 2, np.uint8))
    with open_frames([tmp_path / "r.png", tmp_path / "g.png"], channel_files=True) as src:
        assert src.kind == "channel-files"
        assert (src.n_frames, src.n_channels) == (1, 2)
        assert next(iter(src))[1][0, 0].tolist() == [1, 2]


def test_channel_files_shape_mismatch(tmp_path):
    _stack(tmp_path / "c2.tif", 10)
    _stack(tmp_path / "c3.tif", 10, n=4)
    msg = r"c3\.tif: shape \(frames, H, W\) \(4, 24, 32\) differs from .*c2\.tif \(5, 24, 32\)"
    with pytest.raises(InputError, match=msg):
        open_frames([tmp_path / "c2.tif", tmp_path / "c3.tif"])


def test_mixed_single_and_stack(tmp_path):
    _stack(tmp_path / "c2.tif", 10)
    cv2.imwrite(str(tmp_path / "one.png"), np.zeros((H, W), np.uint8))
    with pytest.raises(InputError, match=r"c2\.tif: shape \(frames, H, W\) \(5, 24, 32\) differs"):
        open_frames([tmp_path / "one.png", tmp_path / "c2.tif"])
    with pytest.raises(InputError, match=r"c2\.tif: has 5 frames, but a sequence") as e:
        open_frames([tmp_path / "one.png", tmp_path / "c2.tif"], channel_files=False)
    assert e.value.option == "channel_files"


def test_channel_out_of_range_channel_files(tmp_path):
    _stack(tmp_path / "c2.tif", 10)
    _stack(tmp_path / "c3.tif", 10)
    with pytest.raises(
        InputError, match=r"channel 2 is out of range; .* has 2 channel\(s\) \(0-1\)"
    ):
        open_frames([tmp_path / "c2.tif", tmp_path / "c3.tif"], channels=[2])


# --------------------------------------------------------------------------------------
# Frame and channel errors
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("sl", "spec"),
    [
        (slice(4, None), "4:"),
        (slice(None, 9), ":9"),
        (slice(0, 9, 2), "0:9:2"),
        (slice(-9, None), "-9:"),
        (slice(2, 2), "2:2"),
        (slice(3, 1, None), "3:1"),
    ],
)
def test_frames_outside(tmp_path, sl, spec):
    p = tmp_path / "hs.tif"
    _hyperstack(p)
    msg = rf"^--frames {spec}: outside .*hs\.tif \(4 frames, 0-3\)$"
    with pytest.raises(InputError, match=msg) as e:
        open_frames([p], frames=sl)
    assert e.value.option == "frames"


def test_frames_bad_step(tmp_path):
    p = tmp_path / "hs.tif"
    _hyperstack(p)
    with pytest.raises(InputError, match=r"--frames ::0: STEP must be > 0"):
        open_frames([p], frames=slice(None, None, 0))
    with pytest.raises(InputError, match=r"--frames ::-1: STEP must be > 0"):
        open_frames([p], frames=slice(None, None, -1))


def test_frames_in_range_edges(tmp_path):
    p = tmp_path / "hs.tif"
    _hyperstack(p)
    with open_frames([p], frames=slice(3, 4)) as src:
        np.testing.assert_array_equal(src.frame_labels, [3])
    with open_frames([p], frames=slice(-4, None, 3)) as src:
        np.testing.assert_array_equal(src.frame_labels, [0, 3])


def test_channels_out_of_range(tmp_path):
    p = tmp_path / "hs.tif"
    _hyperstack(p)
    msg = r"^--channels: channel 2 is out of range; .*hs\.tif has 2 channel\(s\) \(0-1\)$"
    with pytest.raises(InputError, match=msg) as e:
        open_frames([p], channels=[0, 2])
    assert e.value.option == "channels"
    with pytest.raises(InputError, match=r"channel -1 is out of range"):
        open_frames([p], channels=[-1])
    with pytest.raises(InputError, match=r"--channels: give at least one channel"):
        open_frames([p], channels=[])


def test_file_errors(tmp_path):
    with pytest.raises(InputError, match=r"missing\.tif: no such file$"):
        open_frames([tmp_path / "missing.tif"])
    (tmp_path / "pts.csv").write_text("frame,interface,y,x\n")
    with pytest.raises(
        InputError, match=r"pts\.csv: unsupported file type '\.csv' \(supported: \.mp4"
    ):
        open_frames([tmp_path / "pts.csv"])
    (tmp_path / "d.tif").mkdir()
    with pytest.raises(InputError, match=r"d\.tif: is a folder"):
        open_frames([tmp_path / "d.tif"])
    with pytest.raises(InputError, match=r"no input files given"):
        open_frames([])


# --------------------------------------------------------------------------------------
# Video
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize(("fourcc", "suffix"), [("mp4v", ".mp4"), ("MJPG", ".avi")])
def test_video(tmp_path, fourcc, suffix):
    p = tmp_path / f"v{suffix}"
    if not _write_video(p, fourcc):
        pytest.skip(f"this OpenCV build cannot write {fourcc} {suffix}")
    with open_frames([p]) as src:
        assert src.kind == "video"
        assert (src.n_frames, src.height, src.width, src.n_channels) == (12, 48, 64, 3)
        assert src.dtype == np.uint8
        assert src.channel_names == ("R", "G", "B")
        assert src.frame_interval == pytest.approx(0.1)
        assert src.time_units == "s"
        np.testing.assert_allclose(src.times, np.arange(12) / 10.0)
        frames = _read_all(src)
        assert len(frames) == 12 and all(f is not None for _, f in frames)
        f = frames[0][1]
        assert f.shape == (48, 64, 3)
        assert f[..., 0].mean() > 180 and f[..., 2].mean() < 40  # red first
        assert frames[11][1][..., 2].mean() > frames[0][1][..., 2].mean() + 30
        # Iterating again reads the frames again.
        again = _read_all(src)
        np.testing.assert_array_equal(again[3][1], frames[3][1])
    with open_frames([p], frames=slice(2, None, 3), channels=[2, 0]) as src:
        np.testing.assert_array_equal(src.frame_labels, [2, 5, 8, 11])
        np.testing.assert_allclose(src.times, [0.2, 0.5, 0.8, 1.1])
        frames = _read_all(src)
        assert all(f.shape == (48, 64, 2) for _, f in frames)
        assert frames[0][1][..., 1].mean() > 180  # red is now channel 1


def test_video_seek_is_frame_accurate(tmp_path):
    p = tmp_path / "v.mkv"  # FFV1 is lossless: exact values
    if not _write_video(p, "FFV1", n=80):
        pytest.skip("this OpenCV build cannot write FFV1 .mkv")
    with open_frames([p], frames=slice(5, None, 37)) as src:  # seeks (step > grab limit)
        got = [(lab, int(f[0, 0, 2])) for lab, f in src]
    assert got == [(5, 25), (42, 210), (79, 255)]
    with open_frames([p], frames=slice(3, 12, 4)) as src:  # grabs
        got = [(lab, int(f[0, 0, 2])) for lab, f in src]
    assert got == [(3, 15), (7, 35), (11, 55)]


@pytest.mark.parametrize(("fourcc", "suffix"), [("mp4v", ".mp4"), ("MJPG", ".avi")])
def test_truncated_video(tmp_path, fourcc, suffix):
    p = tmp_path / f"t{suffix}"
    if not _write_video(p, fourcc, n=30):
        pytest.skip(f"this OpenCV build cannot write {fourcc} {suffix}")
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    try:
        src = open_frames([p])
    except InputError as e:
        assert "cannot read video" in str(e)
        return
    with src:
        frames = _read_all(src)
        assert len(frames) == src.n_frames
        missing = [lab for lab, f in frames if f is None]
        if missing:
            # None from the first undecodable frame to the end, with one warning.
            assert missing == list(range(missing[0], src.n_frames))
            assert len(src.warnings) == 1
            assert f"frame {missing[0]} could not be decoded" in src.warnings[0]


def test_unreadable_video(tmp_path):
    p = tmp_path / "junk.mp4"
    p.write_bytes(np.random.default_rng(4).integers(0, 255, 5000, dtype=np.uint8).tobytes())
    with pytest.raises(InputError, match=r"junk\.mp4: cannot read video \(unreadable, truncated"):
        open_frames([p])


def test_video_frames_outside(tmp_path):
    p = tmp_path / "v.avi"
    if not _write_video(p, "MJPG", n=6):
        pytest.skip("this OpenCV build cannot write MJPG .avi")
    with pytest.raises(InputError, match=r"--frames 6:: outside .*v\.avi \(6 frames, 0-5\)"):
        open_frames([p], frames=slice(6, None, None))


def test_frame_source_context_manager(tmp_path):
    p = tmp_path / "hs.tif"
    _hyperstack(p)
    src = open_frames(str(p))  # a single string is one input
    with src as s:
        assert s is src and len(s) == 4
    src.close()  # idempotent


# --------------------------------------------------------------------------------------
# Real files (../shared/data/real)
# --------------------------------------------------------------------------------------


def _real(shared_dir: Path, *parts: str) -> Path:
    p = shared_dir.joinpath("data", "real", *parts)
    if not p.exists():
        pytest.skip(f"{p} is not present")
    return p


def test_real_channel_files(shared_dir):
    c2 = _real(shared_dir, "tissellation_cohenlab", "c2.tif")
    c3 = _real(shared_dir, "tissellation_cohenlab", "c3.tif")
    with open_frames([c2, c3]) as src:
        assert src.kind == "channel-files"
        assert (src.n_frames, src.height, src.width, src.n_channels) == (5, 817, 549, 2)
        assert src.dtype == np.uint8
        assert src.channel_names == ("c2", "c3")
        assert src.pixel_size is None
        frames = _read_all(src)
        assert [lab for lab, _ in frames] == [0, 1, 2, 3, 4]
        with tifffile.TiffFile(c3) as t:
            np.testing.assert_array_equal(frames[4][1][..., 1], t.pages[4].asarray())


def test_real_demo_image(shared_dir):
    p = _real(shared_dir, "phantast_matlab", "Demo_Image.tif")
    with open_frames([p]) as src:
        assert (src.n_frames, src.height, src.width, src.n_channels) == (1, 250, 250, 3)
        f = next(iter(src))[1]
        assert f.shape == (250, 250, 3) and f.dtype == np.uint8


def test_real_jpeg_sequence(shared_dir):
    folder = _real(shared_dir, "scratchanalyseg")
    with open_frames([folder / "10.jpeg", folder / "0.jpeg", folder / "5.jpeg"]) as src:
        assert src.kind == "images"
        np.testing.assert_array_equal(src.frame_labels, [0, 5, 10])
        assert (src.height, src.width, src.n_channels) == (1531, 1531, 1)
        assert src.dtype == np.uint8
        f = next(iter(src))[1]
        assert f.shape == (1531, 1531, 1)

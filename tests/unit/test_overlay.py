"""OverlayWriter: PNG frames and contact sheets, MP4 movies, atomic and refusing outputs."""

import cv2
import numpy as np
import pytest

from interfacelab.errors import InputError
from interfacelab.io.overlay import _MONTAGE_GAP, OVERLAY_SUFFIXES, OverlayWriter

H, W = 120, 160


def synthetic_frame(rng, h=H, w=W):
    """2-channel uint16 frame, class map (left A, right B, a background band) and a sine line.

    The interface runs top to bottom at col = w/2 + 10 sin(2 pi row / h).
    """
    img = rng.integers(1000, 3000, size=(h, w, 2), dtype=np.uint16)
    rows = np.arange(h, dtype=float)
    cols = w / 2 + 10 * np.sin(2 * np.pi * rows / h)
    classes = np.zeros((h, w), np.uint8)
    cc = np.arange(w)[None, :]
    classes[cc < cols[:, None]] = 1
    classes[cc >= cols[:, None]] = 2
    classes[: h // 10] = 0
    line = np.column_stack([rows, cols])
    return img, classes, line


def read_rgb(path):
    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    assert bgr is not None
    return bgr[:, :, ::-1].astype(int)


def leftovers(folder, target):
    """Files in folder other than target (temporary files included)."""
    return sorted(p.name for p in folder.iterdir() if p.name != target.name)


def test_png_single_frame(tmp_path, rng):
    img, classes, line = synthetic_frame(rng)
    out = tmp_path / "out.png"
    with OverlayWriter(out, n_frames=1) as ov:
        assert ov.path == out
        ov.add(3, img, classes, [line])
    rgb = read_rgb(out)
    assert rgb.shape == (H, W, 3)
    # yellow (R, G high, B low) where the curve passes, away from the label text
    for r in (40, 60, 80, 100, 115):
        c = int(round(line[r, 1]))
        red, green, blue = rgb[r, c]
        assert red > 180 and green > 180 and blue < 100, (r, c, rgb[r, c])
    assert leftovers(tmp_path, out) == []

    # the same frame without classes: tinted regions differ, the background band does not
    out2 = tmp_path / "plain.png"
    with OverlayWriter(out2, n_frames=1) as ov:
        ov.add(3, img, None, [])
    plain = read_rgb(out2)
    a_region = (slice(30, 110), slice(5, 30))  # class A, well left of the line
    b_region = (slice(30, 110), slice(W - 30, W - 5))  # class B
    band = (slice(2, H // 10 - 2), slice(W - 40, W - 5))  # class 0, right of the text
    tinted = read_rgb(out)
    for region in (a_region, b_region):
        assert np.abs(tinted[region] - plain[region]).mean() > 10
    assert np.abs(tinted[band] - plain[band]).max() <= 1
    # class A is tinted orange (red up, blue down), class B cyan (blue up, red down)
    da = (tinted[a_region] - plain[a_region]).mean(axis=(0, 1))
    db = (tinted[b_region] - plain[b_region]).mean(axis=(0, 1))
    assert da[0] > da[2] and db[2] > db[0]


def test_second_interface_red_and_note(tmp_path, rng):
    img, classes, line = synthetic_frame(rng)
    line1 = line + [0, 40]
    out = tmp_path / "two.png"
    with OverlayWriter(out, n_frames=1) as ov:
        ov.add(0, img, classes, [line, line1], note="no interface found")
    rgb = read_rgb(out)
    r = 70
    red, green, blue = rgb[r, int(round(line1[r, 1]))]
    assert red > 180 and green < 100 and blue < 100


def test_montage_of_20_frames(tmp_path, rng):
    img, classes, line = synthetic_frame(rng, 48, 64)
    out = tmp_path / "sheet.png"
    with OverlayWriter(out, n_frames=20) as ov:
        for i in range(20):
            ov.add(100 + i, img, classes, [line])
        assert len(ov._tiles) == 16  # only the chosen tiles are kept
        assert min(ov._tiles) == 0 and max(ov._tiles) == 19
    rgb = read_rgb(out)
    g = _MONTAGE_GAP
    assert rgb.shape == (4 * 48 + 3 * g, 4 * 64 + 3 * g, 3)


def test_montage_large_frames_fit_2400(tmp_path, rng):
    img = rng.random((1000, 1500)).astype(np.float32)
    out = tmp_path / "sheet.png"
    with OverlayWriter(out, n_frames=5) as ov:  # 5 tiles: a 3 x 2 grid
        for i in range(5):
            ov.add(i, img, None, [])
    h, w = read_rgb(out).shape[:2]
    assert 2000 < w <= 2410 and h < w


def test_montage_fewer_frames_than_announced(tmp_path, rng):
    img, classes, line = synthetic_frame(rng, 48, 64)
    out = tmp_path / "sheet.png"
    with OverlayWriter(out, n_frames=20) as ov:
        for i in range(3):  # positions 0, 1, 2: 0 and 1 are chosen (of 0, 1, 3, ...)
            ov.add(i, img, classes, [line])
    rgb = read_rgb(out)
    assert rgb.shape == (48, 2 * 64 + _MONTAGE_GAP, 3)


def test_mp4_five_frames(tmp_path, rng):
    out = tmp_path / "movie.mp4"
    with OverlayWriter(out, n_frames=5, fps=5.0) as ov:
        for i in range(5):
            img, classes, line = synthetic_frame(rng, 61, 81)  # odd: padded to even
            ov.add(i, img, classes, [line])
    assert leftovers(tmp_path, out) == []
    cap = cv2.VideoCapture(str(out))
    frames = []
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        frames.append(frame)
    cap.release()
    assert len(frames) == 5
    assert all(f.shape == (62, 82, 3) for f in frames)


def test_mp4_later_frames_fitted_to_first(tmp_path, rng):
    out = tmp_path / "movie.mp4"
    with OverlayWriter(out, n_frames=3) as ov:
        for shape in ((40, 60), (80, 60), (20, 30)):
            ov.add(0, rng.random(shape), None, [])
    cap = cv2.VideoCapture(str(out))
    assert int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)) == 60
    assert int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT)) == 40
    n = 0
    while cap.read()[0]:
        n += 1
    cap.release()
    assert n == 3


@pytest.mark.parametrize("suffix", OVERLAY_SUFFIXES)
def test_existing_output_refused_without_force(tmp_path, rng, suffix):
    out = tmp_path / f"out{suffix}"
    out.write_bytes(b"old")
    with pytest.raises(InputError, match="exists") as info:
        OverlayWriter(out, n_frames=1)
    assert info.value.option == "overlay"
    assert out.read_bytes() == b"old"
    img, classes, line = synthetic_frame(rng)
    with OverlayWriter(out, n_frames=1, force=True) as ov:
        ov.add(0, img, classes, [line])
    assert out.read_bytes() != b"old"
    assert leftovers(tmp_path, out) == []


@pytest.mark.parametrize("name", ["out.jpg", "out.tif", "out", "out.png.txt"])
def test_wrong_suffix_refused(tmp_path, name):
    with pytest.raises(InputError, match="must end in .png or .mp4") as info:
        OverlayWriter(tmp_path / name, n_frames=1)
    assert info.value.option == "overlay"


def test_uppercase_suffix_accepted(tmp_path, rng):
    out = tmp_path / "OUT.PNG"
    with OverlayWriter(out, n_frames=1) as ov:
        ov.add(0, rng.random((20, 30)), None, [])
    assert cv2.imread(str(out)).shape == (20, 30, 3)


@pytest.mark.parametrize("suffix", OVERLAY_SUFFIXES)
def test_exception_leaves_nothing(tmp_path, rng, suffix):
    out = tmp_path / "sub" / f"out{suffix}"
    img, classes, line = synthetic_frame(rng)
    with pytest.raises(RuntimeError, match="boom"):
        with OverlayWriter(out, n_frames=3) as ov:
            ov.add(0, img, classes, [line])
            ov.add(1, img, classes, [line])
            raise RuntimeError("boom")
    assert not out.exists()
    assert not out.parent.exists() or list(out.parent.iterdir()) == []


@pytest.mark.parametrize(
    "make",
    [
        lambda rng: rng.random((50, 70)).astype(np.float32),  # (H, W) float32
        lambda rng: rng.random((50, 70, 1)),  # (H, W, 1) float64
        lambda rng: rng.integers(0, 255, (50, 70, 3), dtype=np.uint8),  # RGB
        lambda rng: rng.random((50, 70, 5)).astype(np.float32),  # > 3 channels
        lambda rng: np.full((50, 70), 7, np.int32),  # constant
        lambda rng: rng.random((50, 70)) > 0.5,  # bool
    ],
)
def test_dtypes_and_channels(tmp_path, rng, make):
    img = make(rng)
    out = tmp_path / "out.png"
    with OverlayWriter(out, n_frames=1) as ov:
        ov.add(0, img, None, [np.array([[10.0, 5.0], [40.0, 60.0]])])
    assert cv2.imread(str(out)).shape == (50, 70, 3)


def test_nonfinite_pixels_and_points(tmp_path, rng):
    img = rng.random((50, 70)).astype(np.float32)
    img[:5] = np.nan
    img[5:8] = np.inf
    img[8:10] = -np.inf
    line = np.array([[10.0, 5.0], [np.nan, np.nan], [20.0, 30.0], [40.0, 60.0], [45.0, 1e12]])
    out = tmp_path / "out.png"
    with OverlayWriter(out, n_frames=1) as ov:
        ov.add(0, img, None, [line, np.empty((0, 2))], note="naïve — ok")
    assert cv2.imread(str(out)).shape == (50, 70, 3)


def test_gray_stretch_percentiles(tmp_path):
    ramp = np.tile(np.linspace(0.0, 1.0, 200, dtype=np.float32), (100, 1))
    out = tmp_path / "out.png"
    with OverlayWriter(out, n_frames=1) as ov:
        ov.add(0, ramp, None, [])
    rgb = read_rgb(out)
    row = rgb[80]
    assert row[0, 0] == 0 and row[-1, 0] == 255
    assert abs(int(row[100, 0]) - 128) <= 3
    assert (row[:, 0] == row[:, 1]).all() and (row[:, 1] == row[:, 2]).all()


def test_huge_frame_downscaled(tmp_path, rng):
    img = rng.integers(0, 60000, size=(2000, 3000), dtype=np.uint16)
    classes = np.zeros((2000, 3000), np.uint8)
    classes[:, :1500] = 1
    rows = np.arange(2000, dtype=float)
    line = np.column_stack([rows, np.full(2000, 2100.0)])
    out = tmp_path / "big.png"
    with OverlayWriter(out, n_frames=1, max_side=600) as ov:
        ov.add(0, img, classes, [line])
    rgb = read_rgb(out)
    assert rgb.shape == (400, 600, 3)
    # the line at col 2100 of 3000 lands at col (2100.5) * 0.2 - 0.5 = 419.6 of 600
    r = 300
    cols = np.flatnonzero((rgb[r, :, 0] > 180) & (rgb[r, :, 1] > 180) & (rgb[r, :, 2] < 100))
    assert cols.size and abs(cols.mean() - 419.6) < 1.0


def test_bad_arguments(tmp_path, rng):
    with pytest.raises(ValueError, match="n_frames"):
        OverlayWriter(tmp_path / "a.png", n_frames=0)
    with pytest.raises(InputError, match="fps"):
        OverlayWriter(tmp_path / "a.mp4", n_frames=1, fps=0)
    ov = OverlayWriter(tmp_path / "a.png", n_frames=1)
    with pytest.raises(ValueError, match="classes"):
        ov.add(0, np.zeros((10, 10)), np.zeros((5, 5), np.uint8), [])
    with pytest.raises(ValueError, match="polyline"):
        ov.add(0, np.zeros((10, 10)), None, [np.zeros((3, 3))])
    ov.add(0, np.zeros((10, 10)), None, [])
    with pytest.raises(ValueError, match="n_frames"):
        ov.add(1, np.zeros((10, 10)), None, [])
    ov.close()
    ov.close()  # idempotent
    assert cv2.imread(str(tmp_path / "a.png")).shape == (10, 10, 3)
    with pytest.raises(ValueError, match="closed"):
        ov.add(2, np.zeros((10, 10)), None, [])


def test_no_frames_writes_nothing(tmp_path):
    for name in ("a.png", "a.mp4"):
        with OverlayWriter(tmp_path / name, n_frames=4):
            pass
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------------------- what is measured


def test_stored_profile_strong_raw_contour_faint(tmp_path):
    """The stored profile in full yellow, 2 px wide; the raw contour where it differs (an
    overhang the profile cut) thin and blended with the frame."""
    img = np.full((120, 160), 100, np.uint8)
    img[0, 0], img[-1, -1] = 0, 200  # the stretch maps 100 to mid grey
    rows = np.arange(120, dtype=float)
    stored = np.column_stack([rows, np.full(120, 50.0)])
    raw = np.column_stack([rows, np.where((rows > 40) & (rows < 80), 110.0, 50.0)])
    out = tmp_path / "o.png"
    with OverlayWriter(out, n_frames=1) as ov:
        ov.add(0, img, None, [stored], raw=[raw])
    rgb = read_rgb(out)
    grey = rgb[60, 130]
    assert abs(int(grey[0]) - int(grey[2])) < 3
    r, g, b = rgb[60, 50]
    assert r > 240 and g > 240 and b < 30  # strong
    assert (rgb[60, 49:52, 2] < 60).sum() >= 2  # at least 2 px wide
    faint = rgb[60, 108:113]
    best = faint[np.argmax(faint[:, 0] - faint[:, 2])]
    assert 20 < best[0] - best[2] < 200 and best[0] < 240  # yellowish, not full yellow


def test_diagnostic_of_a_failed_frame():
    """A failed frame: the frame and its signal map side by side, the reason and the
    histogram under them, with the used (red) and suggested (green) thresholds at their
    places on the histogram's axis."""
    from interfacelab.io.overlay import _HIST_BINS, _MONTAGE_GAP, render_frame

    rng = np.random.default_rng(3)
    sig = rng.random((120, 160)).astype(np.float32)  # uniform on [0, 1)
    rgb = render_frame(
        7,
        (sig * 255).astype(np.uint8),
        None,
        [],
        note="no interface: no tissue found: the local contrast is not bimodal (separability "
        "0.62 < 0.68)",
        signals=[sig],
        thresholds=[0.3],
        suggested=[0.7],
        signal_names=["local contrast s/m"],
    )
    gap = _MONTAGE_GAP
    # a small frame's composite is raised to 1200 px: two panels of 598 x 448 px
    pw = (rgb.shape[1] - gap) // 2
    ph = round(pw * 120 / 160)
    hist_h = rgb.shape[0] - ph - gap
    assert rgb.shape[1] == 1200 and pw == 598 and hist_h == max(60, ph // 3)
    hist = rgb[ph + gap :, pw + gap :].astype(int)
    red = (hist[..., 0] > 200) & (hist[..., 1] < 100) & (hist[..., 2] < 100)
    green = (hist[..., 1] > 200) & (hist[..., 0] < 100) & (hist[..., 2] < 100)
    # the axis runs from lo - 4 % to hi + 4 % of the 0.5 .. 99.5 percentile range
    lo, hi = np.percentile(sig, (0.5, 99.5))
    pad = 0.04 * (hi - lo)

    def x_of(v):
        return (v - lo + pad) / (hi - lo + 2 * pad) * (pw - 1)

    lower = slice(hist_h // 3, hist_h - hist_h // 5)  # below the legend, above the labels
    assert abs(np.flatnonzero(red[lower].any(axis=0)).mean() - x_of(0.3)) < 1.5
    assert abs(np.flatnonzero(green[lower].any(axis=0)).mean() - x_of(0.7)) < 1.5
    assert _HIST_BINS <= pw
    # the reason, under the frame, wrapped into the panel: white text on the dark panel
    text = rgb[ph + gap :, :pw].astype(int)
    assert (text.min(axis=2) > 200).sum() > 50
    # in a contact sheet of large frames the composite fits the frame's own tile
    big = np.zeros((1500, 1000), np.uint8)
    tile = render_frame(0, big, None, [], signals=[big.astype(np.float32)], max_side=600)
    assert max(tile.shape[:2]) <= 600


def test_failed_frame_in_a_sheet_and_a_movie(tmp_path, rng):
    img, classes, line = synthetic_frame(rng)
    sig = rng.random((H, W)).astype(np.float32)
    for name in ("sheet.png", "movie.mp4"):
        with OverlayWriter(tmp_path / name, n_frames=3) as ov:
            ov.add(0, img, classes, [line])
            ov.add(
                1,
                img,
                classes,
                [],
                note="no interface: x",
                signals=[sig, sig],
                thresholds=[0.5, 0.4],
                suggested=[float("nan"), 0.6],
            )
            ov.add(2, img, classes, [line], raw=[line])
        assert (tmp_path / name).stat().st_size > 1000
    sheet = read_rgb(tmp_path / "sheet.png")
    assert sheet.shape[1] > 3 * W  # the diagnostic tile is wider than a frame

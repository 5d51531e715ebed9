"""The synthetic-frame renderer used to test ``interfacelab extract`` (tests/synthetic_images)."""

from __future__ import annotations

import numpy as np
import pytest
import tifffile
from scipy import ndimage

from tests import synthetic_images as si

N_ROWS, WIDTH = 128, 160


@pytest.fixture(scope="module")
def h_smooth() -> np.ndarray:
    return si.random_walk_interface(N_ROWS, x0=80.0, amplitude_px=6.0, corr_px=4.0, seed=7)


def _exact_area(h: np.ndarray) -> float:
    """Area left of the piecewise-linear h (pixel edges from -0.5), per half row trapezoids."""
    hp = np.concatenate([h[:1], h, h[-1:]])
    top, bot = 0.5 * (hp[:-2] + hp[1:-1]), 0.5 * (hp[1:-1] + hp[2:])
    return float(np.sum(0.25 * (top + 2.0 * h + bot) + 0.5))


# ---------------------------------------------------------------- profiles


def test_random_walk_interface_moments_and_determinism():
    h = si.random_walk_interface(1024, x0=300.0, amplitude_px=12.0, corr_px=3.0, seed=1)
    assert h.shape == (1024,) and h.dtype == np.float64
    assert h.mean() == pytest.approx(300.0, abs=1e-9)
    assert np.sqrt(np.mean((h - 300.0) ** 2)) == pytest.approx(12.0, rel=1e-9)
    again = si.random_walk_interface(1024, x0=300.0, amplitude_px=12.0, corr_px=3.0, seed=1)
    np.testing.assert_array_equal(h, again)
    other = si.random_walk_interface(1024, x0=300.0, amplitude_px=12.0, corr_px=3.0, seed=2)
    assert not np.allclose(h, other)
    # smooth at the pixel scale: the second difference is small next to the first
    assert np.std(np.diff(h, 2)) < 0.5 * np.std(np.diff(h))


def test_random_walk_interface_periodic():
    h = si.random_walk_interface(256, x0=0.0, amplitude_px=5.0, corr_px=2.0, seed=3, periodic=True)
    # the wrap-around step is as small as an ordinary step
    assert abs(h[0] - h[-1]) < 4.0 * np.abs(np.diff(h)).max()


def test_voronoi_interface_is_piecewise_linear_and_bounded():
    h = si.voronoi_interface(512, x0=100.0, cell_px=12.0, seed=5)
    assert h.shape == (512,)
    assert h.mean() == pytest.approx(100.0, abs=1e-9)
    assert np.abs(np.diff(h)).max() <= 1.5 + 1e-9
    kinks = np.abs(np.diff(h, 2)) > 1e-9
    # straight segments ~ cell_px long: a few kinks per cell, not one per row
    assert 512 / 12 / 2 < kinks.sum() < 512 / 12 * 2 * 2
    np.testing.assert_array_equal(h, si.voronoi_interface(512, x0=100.0, cell_px=12.0, seed=5))


# ---------------------------------------------------------------- coverage


@pytest.mark.parametrize("supersample", [8, None])
def test_coverage_sums_to_area_left_of_h(h_smooth, supersample):
    cov = si.coverage(h_smooth, WIDTH, supersample=supersample)
    assert cov.shape == (N_ROWS, WIDTH) and cov.dtype == np.float32
    assert cov.min() >= 0.0 and cov.max() <= 1.0
    # integral of h dy over the rows (pixel edges start at x = -0.5)
    assert cov.sum() == pytest.approx(np.sum(h_smooth + 0.5), rel=1e-3)
    assert cov.sum() == pytest.approx(_exact_area(h_smooth), rel=1e-5)
    # each row: full pixels left of h, then a fractional one, then zeros
    assert np.all(np.diff(cov, axis=1) <= 1e-6)


def test_coverage_exact_vs_supersampled(h_smooth):
    exact = si.coverage(h_smooth, WIDTH, supersample=None)
    fine = si.coverage(h_smooth, WIDTH, supersample=128)
    assert np.abs(exact - fine).max() < 1e-3
    assert np.abs(exact - si.coverage(h_smooth, WIDTH, supersample=8)).max() < 0.02


def test_coverage_straight_and_clipped_edges():
    cov = si.coverage(np.full(4, 2.25), 6, supersample=None)
    np.testing.assert_allclose(cov[0], [1, 1, 0.75, 0, 0, 0], atol=1e-7)
    assert si.coverage(np.full(3, 50.0), 6).sum() == pytest.approx(18.0)
    assert si.coverage(np.full(3, -5.0), 6).sum() == 0.0


# ---------------------------------------------------------------- renderers

RENDERERS = {
    "two_channel": (si.render_two_channel, (N_ROWS, WIDTH, 2)),
    "one_label": (si.render_one_label, (N_ROWS, WIDTH)),
    "phase_contrast": (si.render_phase_contrast, (N_ROWS, WIDTH)),
}


@pytest.mark.parametrize("name", list(RENDERERS))
@pytest.mark.parametrize("dtype", [np.uint8, np.uint16, np.float32])
def test_renderers_shape_dtype_determinism(h_smooth, name, dtype):
    render, shape = RENDERERS[name]
    a = render(h_smooth, WIDTH, seed=11, dtype=dtype)
    assert a.shape == shape and a.dtype == dtype
    np.testing.assert_array_equal(a, render(h_smooth, WIDTH, seed=11, dtype=dtype))
    np.testing.assert_array_equal(
        a, render(h_smooth, WIDTH, seed=np.random.default_rng(11), dtype=dtype)
    )
    assert not np.array_equal(a, render(h_smooth, WIDTH, seed=12, dtype=dtype))
    if dtype == np.uint16:  # levels scaled by 257: same look as uint8
        a8 = render(h_smooth, WIDTH, seed=11, dtype=np.uint8)
        assert a.mean() / 257.0 == pytest.approx(a8.mean(), rel=0.02)


def _sides(h: np.ndarray, width: int, margin: float = 6.0):
    x = np.arange(width)[None, :]
    return x < h[:, None] - margin, x > h[:, None] + margin


def test_two_channel_intensities_per_side(h_smooth):
    frame = si.render_two_channel(h_smooth, WIDTH, seed=1).astype(np.float64)
    left, right = _sides(h_smooth, WIDTH)
    a, b = frame[..., 0], frame[..., 1]
    # channel 0: dye of A (left), ~ background 10 on the right; channel 1 the reverse
    assert a[left].mean() == pytest.approx(190.0, rel=0.15)
    assert a[right].mean() == pytest.approx(10.0, abs=5.0)
    assert b[right].mean() == pytest.approx(134.0, rel=0.15)
    assert b[left].mean() == pytest.approx(14.0, abs=5.0)


def test_one_label_intensities_per_side(h_smooth):
    frame = si.render_one_label(h_smooth, WIDTH, seed=1).astype(np.float64)
    left, right = _sides(h_smooth, WIDTH)
    assert frame[left].mean() == pytest.approx(190.0, rel=0.15)
    assert frame[right].mean() == pytest.approx(35.0, rel=0.2)


def test_two_channel_straight_edge_is_at_h_subpixel():
    """Noiseless, untextured, evenly lit: the 50 % crossing of each row lies at h."""
    x_edge = 70.3
    h = np.full(32, x_edge)
    frame = si.render_two_channel(
        h, WIDTH, seed=0, photons=None, illumination=0.0, texture=0.0, dtype=np.float32
    )
    for c, (bg, br) in enumerate([(10.0, 180.0), (14.0, 120.0)]):
        row = frame[16, :, c].astype(np.float64)
        frac = (row - bg) / br
        if c == 1:
            frac = 1.0 - frac
        i = int(np.flatnonzero(frac < 0.5)[0])  # first column right of the edge
        crossing = i - 1 + (frac[i - 1] - 0.5) / (frac[i - 1] - frac[i])
        assert crossing == pytest.approx(x_edge, abs=0.02)


def test_jpeg_round_trip(h_smooth):
    raw = si.render_two_channel(h_smooth, WIDTH, seed=3)
    jpg = si.render_two_channel(h_smooth, WIDTH, seed=3, jpeg_quality=75)
    assert jpg.shape == raw.shape and jpg.dtype == np.uint8
    assert not np.array_equal(jpg, raw)
    assert np.abs(jpg.astype(float) - raw).mean() < 6.0
    pc = si.render_phase_contrast(h_smooth, WIDTH, seed=3, jpeg_quality=60)
    assert pc.shape == (N_ROWS, WIDTH) and pc.dtype == np.uint8
    with pytest.raises(ValueError, match="uint8"):
        si.render_phase_contrast(h_smooth, WIDTH, seed=3, jpeg_quality=60, dtype=np.uint16)


def test_phase_contrast_texture_left_of_h(h_smooth):
    frame = si.render_phase_contrast(h_smooth, WIDTH, seed=2).astype(np.float64)
    mean = ndimage.gaussian_filter(frame, 3.0)
    local_std = np.sqrt(np.clip(ndimage.gaussian_filter(frame**2, 3.0) - mean**2, 0, None))
    left, right = _sides(h_smooth, WIDTH, margin=10.0)
    assert np.median(local_std[left]) > 4.0 * np.median(local_std[right])
    # mid-grey substrate
    assert frame[right].mean() == pytest.approx(120.0, rel=0.3)


def test_swapaxes_gives_horizontal_interface(h_smooth):
    frame = si.render_two_channel(h_smooth, WIDTH, seed=4).swapaxes(0, 1)
    assert frame.shape == (WIDTH, N_ROWS, 2)
    top = np.arange(WIDTH)[:, None] < h_smooth[None, :] - 6
    assert frame[..., 0][top].mean() > 5.0 * frame[..., 0][~top].mean()


# ---------------------------------------------------------------- stacks


@pytest.mark.parametrize(
    ("imagej", "n_frames"), [(True, 3), (True, None), (False, None), (False, 3)]
)
@pytest.mark.parametrize("two_channel", [True, False])
def test_write_tiff_stack_round_trip(tmp_path, h_smooth, imagej, n_frames, two_channel):
    render = si.render_two_channel if two_channel else si.render_phase_contrast
    frames = [render(h_smooth, WIDTH, seed=s) for s in range(3)]
    path = tmp_path / "stack.tif"
    assert si.write_tiff_stack(path, iter(frames), imagej=imagej, n_frames=n_frames) == 3
    stack = tifffile.imread(path)
    expected = np.stack(frames)
    if two_channel:
        assert stack.shape == (3, 2, N_ROWS, WIDTH)
        stack = np.moveaxis(stack, 1, -1)
    np.testing.assert_array_equal(stack, expected)
    if imagej and n_frames is not None:
        with tifffile.TiffFile(path) as tif:
            assert tif.series[0].axes.startswith("T")


def test_write_tiff_stack_checks(tmp_path, h_smooth):
    frame = si.render_phase_contrast(h_smooth, WIDTH, seed=0)
    with pytest.raises(ValueError, match="no frames"):
        si.write_tiff_stack(tmp_path / "a.tif", [])
    with pytest.raises(ValueError, match="differs"):
        si.write_tiff_stack(tmp_path / "b.tif", [frame, frame[:-1]])


# ---------------------------------------------------------------- cell contrast, scratch


def test_two_channel_cell_contrast_is_one_level_per_cell():
    """cell_contrast = 0.5: each cell's brightness lies in [0.5, 1.5] of the mean, with
    sharp steps between neighbours; 0 gives the frame rendered before the option existed."""
    h = np.full(96, 200.0)  # all A
    kw = dict(texture=0.0, photons=None, illumination=0.0, psf_sigma=0.0, dtype=np.float32)
    flat = si.render_two_channel(h, 128, seed=2, cell_contrast=0.0, **kw)[..., 0]
    assert np.ptp(flat) < 1e-3
    cells = si.render_two_channel(h, 128, seed=2, cell_contrast=0.5, cell_px=14, **kw)[..., 0]
    gain = (cells - 10.0) / 180.0
    assert 0.5 - 1e-3 <= gain.min() and gain.max() <= 1.5 + 1e-3
    assert np.ptp(gain) > 0.8  # neighbours differ a lot
    # piecewise constant: most pixels equal their right neighbour
    assert np.mean(np.abs(np.diff(gain, axis=1)) < 1e-6) > 0.8
    a = si.render_two_channel(h, 128, seed=3)
    b = si.render_two_channel(h, 128, seed=3, cell_contrast=0.0)
    np.testing.assert_array_equal(a, b)


def test_render_scratch_two_fronts_gap_and_determinism():
    n, w = 256, 320
    hl = si.random_walk_interface(n, x0=100, amplitude_px=4, corr_px=6, seed=1)
    hr = si.random_walk_interface(n, x0=200, amplitude_px=4, corr_px=6, seed=2)
    kw = dict(migrating=0, debris=0, noise=0.0, illumination=0.0, psf_sigma=0.0)
    img = si.render_scratch(hl, hr, w, seed=3, dtype=np.float32, **kw).astype(np.float64)
    # the gap (between the fronts, away from them) is flat substrate, the sheets textured
    gap = img[:, 120:180]
    assert np.ptp(gap) < 1e-3 and gap.mean() == pytest.approx(120.0, abs=1e-3)
    assert img[:, :80].std() > 10 and img[:, 220:].std() > 10
    np.testing.assert_array_equal(
        si.render_scratch(hl, hr, w, seed=3), si.render_scratch(hl, hr, w, seed=3)
    )
    busy = si.render_scratch(hl, hr, w, seed=3, migrating=20, debris=40, noise=0.0)
    assert busy.dtype == np.uint8 and busy.shape == (n, w)
    assert busy[:, 120:180].astype(float).std() > 2  # cells and debris in the gap
    with pytest.raises(ValueError, match="right of h_left"):
        si.render_scratch(hr, hl, w, seed=3)


def test_render_phase_contrast_unchanged_by_the_scratch_refactor():
    """The sheet texture is shared with render_scratch; the frames of a seed are the same
    as before (checksum of the frame rendered before the refactor)."""
    h = si.random_walk_interface(64, x0=30, amplitude_px=3, corr_px=4, seed=1)
    img = si.render_phase_contrast(h, 64, seed=2)
    assert int(img.astype(np.int64).sum()) == _PHASE_SUM


_PHASE_SUM = 490203  # the same frame rendered by the code before render_scratch existed

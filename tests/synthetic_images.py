"""Synthetic microscopy frames with a known interface, for testing ``interfacelab extract``.

Every renderer takes the true interface ``h`` -- one boundary column per pixel row -- and
draws a frame in which population A (or the cell sheet) lies at columns ``x < h(y)`` and
population B (or the empty substrate) at ``x > h(y)``.  Extraction can then be scored by
comparing its traced boundary with ``h``.

Pixel convention (the same as ``skimage.measure.find_contours``): ``x`` is the column index,
``y`` the row index, pixel centres sit at integer coordinates and the origin is the centre of
the top-left pixel.  Pixel ``(y, x)`` covers ``[x - 0.5, x + 0.5] x [y - 0.5, y + 0.5]``.  The
true boundary is the curve ``col = h(row)``, with ``h`` interpolated linearly between row
centres (and held constant over the outer half rows 0 - 0.5 and n - 1 + 0.5).

All frames have a vertical interface.  For a horizontal one, ``row = h(col)``, render as
usual and call ``frame.swapaxes(0, 1)`` (``len(h)`` columns, ``width`` rows; two-channel
frames keep their channel axis last); A is then above the interface.

Profiles:

* :func:`random_walk_interface` -- CWT-like rough profile (Fourier amplitudes ~ 1/q),
  smoothed at ``corr_px``.
* :func:`voronoi_interface` -- piecewise-linear zig-zag like a boundary along cell edges.

Frames:

* :func:`coverage` -- exact area fraction of each pixel left of ``h`` (class A).
* :func:`render_two_channel` -- A in channel 0, B in channel 1 (two fluorescent dyes).
* :func:`render_one_label` -- A fluorescent, B unlabelled confluent tissue (dim).
* :func:`render_phase_contrast` -- a cell sheet (left) against empty substrate (right).
* :func:`render_scratch` -- a scratch assay: two sheets, a gap with migrating cells and
  debris, uneven halos (``render_scratch(h_left, h_right, width, ...)``).
* :func:`write_tiff_stack` -- stream frames to a (multi-GB) TIFF one at a time.

Intensity parameters are in 8-bit grey levels; for ``uint16`` output they are multiplied by
257 (= 65535 / 255) so a ``uint16`` frame looks like the ``uint8`` one; float output is left in
8-bit units, unrounded and unclipped above.  Everything is deterministic given ``seed`` (an
int or a :class:`numpy.random.Generator`, which is then advanced).  Only numpy,
scipy.ndimage, OpenCV and (for :func:`write_tiff_stack`) tifffile are used, so benchmarks can
import this module too.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import cv2
import numpy as np

__all__ = [
    "coverage",
    "illumination_field",
    "random_walk_interface",
    "render_one_label",
    "render_phase_contrast",
    "render_scratch",
    "render_two_channel",
    "voronoi_interface",
    "write_tiff_stack",
]

SeedLike = int | np.random.Generator | None


def _rng(seed: SeedLike) -> np.random.Generator:
    return np.random.default_rng(seed)


# --------------------------------------------------------------------------------------
# interface profiles
# --------------------------------------------------------------------------------------


def random_walk_interface(
    n_rows: int,
    *,
    x0: float,
    amplitude_px: float,
    corr_px: float,
    seed: SeedLike,
    periodic: bool = False,
    exponent: float = 1.0,
) -> np.ndarray:
    """Rough single-valued interface with a capillary-wave-like spectrum.

    ``h(y) = x0 + sum_q A_q cos(q y + phi_q)`` with Gaussian random mode amplitudes of RMS
    ``~ q**-exponent * exp(-(q corr_px)**2 / 2)`` (``exponent = 1`` gives the CWT spectrum
    ``<|h_q|^2> ~ 1/q^2``, a Brownian-bridge-like profile), then shifted to mean ``x0`` and
    rescaled to RMS ``amplitude_px`` about it.

    Parameters
    ----------
    n_rows : int
        Number of pixel rows (profile samples at y = 0 .. n_rows - 1).
    x0 : float
        Mean boundary column.
    amplitude_px : float
        RMS deviation of h about x0, in pixels (exact after rescaling).
    corr_px : float
        Gaussian smoothing length in pixels; modes with ``q > 1 / corr_px`` are suppressed,
        so the profile is smooth at the pixel scale for ``corr_px >~ 2``.  0 = no smoothing.
    seed : int or numpy.random.Generator
        Random seed.
    periodic : bool, optional
        If True, h is periodic over n_rows (modes ``q = 2 pi k / n_rows``).  If False (the
        default), the first n_rows samples of a profile of period ``2 * n_rows``, so the two
        ends are unrelated (an open window, as in a microscope field of view).
    exponent : float, optional
        Spectral exponent of the mode amplitudes (``|h_q| ~ q**-exponent``).

    Returns
    -------
    numpy.ndarray
        ``(n_rows,)`` float64 boundary column h(y) per row.
    """
    if n_rows < 2:
        raise ValueError("n_rows must be >= 2")
    rng = _rng(seed)
    n = n_rows if periodic else 2 * n_rows
    k = np.arange(n // 2 + 1)
    q = 2.0 * np.pi * k / n
    amp = np.zeros_like(q)
    amp[1:] = q[1:] ** -float(exponent) * np.exp(-0.5 * (q[1:] * float(corr_px)) ** 2)
    modes = amp * (rng.standard_normal(q.size) + 1j * rng.standard_normal(q.size))
    h = np.fft.irfft(modes, n=n)[:n_rows]
    h -= h.mean()
    rms = np.sqrt(np.mean(h**2))
    if rms > 0:
        h *= float(amplitude_px) / rms
    return h + float(x0)


def voronoi_interface(
    n_rows: int,
    *,
    x0: float,
    cell_px: float,
    seed: SeedLike,
    amplitude_px: float | None = None,
    max_slope: float = 1.5,
) -> np.ndarray:
    """Piecewise-linear zig-zag profile, like a boundary running along Voronoi cell edges.

    Vertices are placed at rows spaced by ``cell_px * U(0.5, 1.1)`` (straight segments of
    length about ``cell_px``) with columns ``x0 + amplitude_px * N(0, 1)``; each step is
    limited to ``|dx/dy| <= max_slope`` so the profile is single-valued and not too steep.
    h is the linear interpolation between vertices, shifted to mean x0.

    Parameters
    ----------
    n_rows : int
        Number of pixel rows.
    x0 : float
        Mean boundary column.
    cell_px : float
        Cell size (typical segment length) in pixels.
    seed : int or numpy.random.Generator
        Random seed.
    amplitude_px : float, optional
        RMS column scatter of the vertices; default ``0.3 * cell_px``.
    max_slope : float, optional
        Largest |dx/dy| of a segment.

    Returns
    -------
    numpy.ndarray
        ``(n_rows,)`` float64 boundary column h(y) per row (kinks at the vertices).
    """
    if cell_px <= 0:
        raise ValueError("cell_px must be > 0")
    rng = _rng(seed)
    amplitude = 0.3 * cell_px if amplitude_px is None else float(amplitude_px)
    n_vert = int(np.ceil(n_rows / (0.5 * cell_px))) + 3
    dy = cell_px * rng.uniform(0.5, 1.1, n_vert)
    yv = -cell_px * rng.uniform(0.0, 1.0) + np.concatenate([[0.0], np.cumsum(dy)])
    target = amplitude * rng.standard_normal(yv.size)
    xv = np.empty_like(target)
    xv[0] = target[0]
    for i in range(1, xv.size):
        step = max_slope * (yv[i] - yv[i - 1])
        xv[i] = xv[i - 1] + np.clip(target[i] - xv[i - 1], -step, step)
    h = np.interp(np.arange(n_rows, dtype=np.float64), yv, xv)
    return h - h.mean() + float(x0)


# --------------------------------------------------------------------------------------
# coverage
# --------------------------------------------------------------------------------------


def _clip_antiderivative(u: np.ndarray) -> np.ndarray:
    """G(u) = integral_{-inf}^{u} clip(t, 0, 1) dt."""
    return np.where(u <= 0.0, 0.0, np.where(u >= 1.0, u - 0.5, 0.5 * u * u))


def _mean_clip_linear(u0: np.ndarray, u1: np.ndarray) -> np.ndarray:
    """Mean of clip(u, 0, 1) for u running linearly from u0 to u1."""
    du = u1 - u0
    small = np.abs(du) < 1e-6
    safe = np.where(small, 1.0, du)
    exact = (_clip_antiderivative(u1) - _clip_antiderivative(u0)) / safe
    return np.where(small, np.clip(0.5 * (u0 + u1), 0.0, 1.0), exact)


def coverage(h: np.ndarray, width: int, *, supersample: int | None = 8) -> np.ndarray:
    """Fraction of each pixel lying left of the boundary ``x = h(y)`` (class A).

    The boundary is ``h`` interpolated linearly between row centres and held constant over
    the outer half rows.  In x the coverage of a horizontal line through pixel ``(y, x)`` is
    exact, ``clip(h - (x - 0.5), 0, 1)``; in y it is averaged over ``supersample`` equally
    spaced sub-rows (exact for the piecewise-linear h when ``supersample`` is even, since
    each half row then gets the midpoint rule of a linear function -- except where h
    crosses a pixel edge within the half row), or computed exactly with
    ``supersample=None`` (closed-form integral of the clipped linear function).

    Parameters
    ----------
    h : array_like
        ``(n_rows,)`` boundary column per row.
    width : int
        Number of columns.
    supersample : int or None, optional
        Sub-rows per pixel row, or None for the exact area.

    Returns
    -------
    numpy.ndarray
        ``(n_rows, width)`` float32 in [0, 1]; class B is ``1 - coverage``.  Each row sums
        to ``clip(mean h over the row + 0.5, 0, width)``.
    """
    h = np.asarray(h, dtype=np.float64)
    if h.ndim != 1 or h.size < 1:
        raise ValueError("h must be a non-empty 1-D array")
    n = h.size
    x = np.arange(width, dtype=np.float64)[None, :]
    if supersample is None:
        hp = np.concatenate([h[:1], h, h[-1:]])
        h_top = 0.5 * (hp[:-2] + hp[1:-1])  # h at y - 0.5
        h_bot = 0.5 * (hp[1:-1] + hp[2:])  # h at y + 0.5
        u_mid = h[:, None] - x + 0.5
        cov = 0.5 * (
            _mean_clip_linear(h_top[:, None] - x + 0.5, u_mid)
            + _mean_clip_linear(u_mid, h_bot[:, None] - x + 0.5)
        )
        return cov.astype(np.float32)
    s = int(supersample)
    if s < 1:
        raise ValueError("supersample must be >= 1 or None")
    rows = np.arange(n, dtype=np.float64)
    acc = np.zeros((n, width), dtype=np.float64)
    for k in range(s):
        hs = np.interp(rows + (k + 0.5) / s - 0.5, rows, h)
        acc += np.clip(hs[:, None] - x + 0.5, 0.0, 1.0)
    return (acc / s).astype(np.float32)


# --------------------------------------------------------------------------------------
# shared rendering pieces
# --------------------------------------------------------------------------------------


def illumination_field(shape: tuple[int, int], *, strength: float, seed: SeedLike) -> np.ndarray:
    """Smooth uneven illumination ``1 + strength * f(y, x)``, f a random quadratic, max|f| = 1.

    Parameters
    ----------
    shape : tuple of int
        ``(rows, cols)``.
    strength : float
        Peak relative deviation (use < 1).
    seed : int or numpy.random.Generator
        Random seed.

    Returns
    -------
    numpy.ndarray
        float32 field in ``[1 - strength, 1 + strength]`` (clipped at 0).
    """
    rng = _rng(seed)
    ny, nx = shape
    v = np.linspace(-1.0, 1.0, ny)[:, None]
    u = np.linspace(-1.0, 1.0, nx)[None, :]
    c = rng.standard_normal(5)
    f = c[0] * u + c[1] * v + c[2] * u * u + c[3] * v * v + c[4] * u * v
    f = f - f.mean()
    peak = np.abs(f).max()
    if peak > 0:
        f = f / peak
    return np.clip(1.0 + float(strength) * f, 0.0, None).astype(np.float32)


def _voronoi_facets(shape: tuple[int, int], cell_px: float, rng: np.random.Generator):
    """Jittered-grid Voronoi tessellation covering ``shape`` (seeds and cell polygons)."""
    ny, nx = shape
    margin = 3.0 * cell_px
    gy = np.arange(-margin, ny + margin, cell_px)
    gx = np.arange(-margin, nx + margin, cell_px)
    yy, xx = np.meshgrid(gy, gx, indexing="ij")
    seeds = np.stack([xx.ravel(), yy.ravel()], axis=1)  # (x, y)
    seeds += rng.uniform(-0.4, 0.4, seeds.shape) * cell_px
    rect = (
        int(np.floor(-margin - cell_px)),
        int(np.floor(-margin - cell_px)),
        int(np.ceil(nx + 2 * margin + 2 * cell_px)),
        int(np.ceil(ny + 2 * margin + 2 * cell_px)),
    )
    sub = cv2.Subdiv2D(rect)
    sub.insert(seeds.astype(np.float32))
    facets, _ = sub.getVoronoiFacetList([])
    inner = (
        (seeds[:, 0] > -2 * cell_px)
        & (seeds[:, 0] < nx + 2 * cell_px)
        & (seeds[:, 1] > -2 * cell_px)
        & (seeds[:, 1] < ny + 2 * cell_px)
    )
    keep = np.flatnonzero(inner)
    return seeds[keep], [facets[i] for i in keep]


_SHIFT = 4  # sub-pixel bits for cv2 drawing


def _fixed(pts: np.ndarray) -> np.ndarray:
    return np.rint(np.asarray(pts, dtype=np.float64) * (1 << _SHIFT)).astype(np.int32)


def _blur(img: np.ndarray, sigma: float) -> np.ndarray:
    if sigma <= 0:
        return img
    return cv2.GaussianBlur(
        img, (0, 0), sigmaX=sigma, sigmaY=sigma, borderType=cv2.BORDER_REPLICATE
    )


def _unit(field: np.ndarray) -> np.ndarray:
    f = field - field.mean()
    sd = f.std()
    return f / sd if sd > 0 else f


def _cell_texture(
    shape: tuple[int, int], cell_px: float, n_fields: int, rng: np.random.Generator
) -> np.ndarray:
    """``(rows, cols, n_fields)`` unit-std float32 textures: per-cell levels + fine noise."""
    _, facets = _voronoi_facets(shape, cell_px, rng)
    levels = np.zeros((*shape, n_fields), dtype=np.float32)
    values = rng.standard_normal((len(facets), n_fields))
    for poly, val in zip(facets, values, strict=True):
        cv2.fillConvexPoly(levels, _fixed(poly), tuple(float(v) for v in val), cv2.LINE_8, _SHIFT)
    out = np.empty_like(levels)
    for c in range(n_fields):
        fine = _blur(rng.standard_normal(shape).astype(np.float32), 2.0)
        out[..., c] = _unit(_blur(0.8 * levels[..., c] + 1.5 * fine, 1.0))
    return out


def _cell_levels(
    shape: tuple[int, int], cell_px: float, n_fields: int, rng: np.random.Generator
) -> np.ndarray:
    """``(rows, cols, n_fields)`` float32: one level per Voronoi cell, uniform in [-1, 1]."""
    _, facets = _voronoi_facets(shape, cell_px, rng)
    levels = np.zeros((*shape, n_fields), dtype=np.float32)
    values = rng.uniform(-1.0, 1.0, (len(facets), n_fields))
    for poly, val in zip(facets, values, strict=True):
        cv2.fillConvexPoly(levels, _fixed(poly), tuple(float(v) for v in val), cv2.LINE_8, _SHIFT)
    return levels


def _phase_tissue(
    shape: tuple[int, int], cell_px: float, substrate: float, halo_gain, rng: np.random.Generator
) -> np.ndarray:
    """Phase-contrast look of a confluent sheet: cell levels, dark nuclei, bright halos.

    ``halo_gain`` (grey levels; a scalar or a ``shape`` array) scales the halos along the
    cell outlines.
    """
    seeds, facets = _voronoi_facets(shape, cell_px, rng)
    tissue = np.zeros(shape, dtype=np.float32)
    levels = substrate - 15.0 + 12.0 * rng.standard_normal(len(facets))
    for poly, level in zip(facets, levels, strict=True):
        cv2.fillConvexPoly(tissue, _fixed(poly), float(level), cv2.LINE_8, _SHIFT)
    nuclei = np.zeros(shape, dtype=np.float32)
    centres = seeds + rng.uniform(-0.12, 0.12, seeds.shape) * cell_px
    radii = cell_px * rng.uniform(0.18, 0.26, len(seeds))
    for (cx, cy), r in zip(_fixed(centres), radii, strict=True):
        cv2.circle(nuclei, (int(cx), int(cy)), int(r * (1 << _SHIFT)), 1.0, -1, cv2.LINE_8, _SHIFT)
    edges = np.zeros(shape, dtype=np.uint8)
    cv2.polylines(edges, [_fixed(p) for p in facets], True, 255, 1, cv2.LINE_AA, _SHIFT)
    halo = _blur(edges.astype(np.float32) / 255.0, 0.6)
    return tissue - 20.0 * _blur(nuclei, 0.8) + halo_gain * halo


def _scale_for(dtype) -> float:
    dt = np.dtype(dtype)
    if np.issubdtype(dt, np.integer):
        return np.iinfo(dt).max / 255.0
    return 1.0


def _quantise(img: np.ndarray, dtype, jpeg_quality: int | None) -> np.ndarray:
    """Round and clip to ``dtype``; optional JPEG round trip per channel (uint8 only)."""
    dt = np.dtype(dtype)
    if np.issubdtype(dt, np.integer):
        info = np.iinfo(dt)
        out = np.clip(np.rint(img), info.min, info.max).astype(dt)
    else:
        out = np.clip(img, 0.0, None).astype(dt)
    if jpeg_quality is None:
        return out
    if dt != np.uint8:
        raise ValueError("jpeg_quality needs dtype=np.uint8")
    chans = out[..., None] if out.ndim == 2 else out
    res = np.empty_like(chans)
    for c in range(chans.shape[-1]):
        ok, buf = cv2.imencode(
            ".jpg",
            np.ascontiguousarray(chans[..., c]),
            [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)],
        )
        if not ok:
            raise RuntimeError("cv2.imencode failed")
        res[..., c] = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE)
    return res[..., 0] if out.ndim == 2 else res


def _shot_noise(
    signal: np.ndarray, photons: float | None, full_scale: float, rng: np.random.Generator
) -> np.ndarray:
    """Poisson noise with ``photons`` photo-electrons at intensity ``full_scale``."""
    if photons is None:
        return signal
    gain = float(photons) / float(full_scale)  # electrons per grey level
    return (rng.poisson(np.clip(signal, 0.0, None) * gain) / gain).astype(np.float32)


def _check_h(h: np.ndarray, width: int) -> np.ndarray:
    h = np.asarray(h, dtype=np.float64)
    if h.ndim != 1 or h.size < 2:
        raise ValueError("h must be a 1-D array of at least 2 rows")
    if width < 2:
        raise ValueError("width must be >= 2")
    return h


# --------------------------------------------------------------------------------------
# renderers
# --------------------------------------------------------------------------------------


def render_two_channel(
    h: np.ndarray,
    width: int,
    *,
    psf_sigma: float = 1.5,
    brightness: tuple[float, float] = (180.0, 120.0),
    background: tuple[float, float] = (10.0, 14.0),
    illumination: float = 0.3,
    photons: float | None = 50.0,
    jpeg_quality: int | None = None,
    texture: float = 0.2,
    cell_px: float = 12.0,
    cell_contrast: float = 0.0,
    seed: SeedLike,
    dtype=np.uint8,
) -> np.ndarray:
    """Two-colour fluorescence frame: population A (x < h) in channel 0, B in channel 1.

    Channel c = ``(background[c] + brightness[c] * cov_c * (1 + texture * t_c) * (1 +
    cell_contrast * u_c))`` blurred by a Gaussian PSF, times a smooth illumination field
    (shared by both channels), with Poisson shot noise, rounded/clipped to ``dtype`` and
    optionally JPEG-compressed.  ``cov_0 = coverage(h)``, ``cov_1 = 1 - cov_0``; ``t_c`` is a
    unit-std cell-like texture (random level per Voronoi cell of size ``cell_px`` plus fine
    noise, smooth over ~1-2 px); ``u_c`` is one level per cell of another Voronoi
    tessellation of the same cell size, uniform in [-1, 1] (``cell_contrast = 0.5``: each
    cell 50 % to 150 % of the mean brightness, neighbours differing sharply at their
    common edge).

    Parameters
    ----------
    h : array_like
        ``(n_rows,)`` true boundary column per row.
    width : int
        Number of columns.
    psf_sigma : float, optional
        Gaussian PSF standard deviation in pixels (0 = none).
    brightness, background : tuple of float, optional
        Per-channel dye brightness (at full coverage) and background, 8-bit grey levels.
    illumination : float, optional
        Peak relative unevenness of the illumination (see :func:`illumination_field`).
    photons : float or None, optional
        Mean photo-electrons per pixel at a channel's full brightness; the noise std there is
        ``brightness / sqrt(photons)`` (25 grey levels for 180 and 50).  None = noiseless.
    jpeg_quality : int or None, optional
        If given, JPEG round trip of each channel at this quality (uint8 only).
    texture : float, optional
        Relative RMS brightness variation within each population (clipped at -100 %).
    cell_px : float, optional
        Cell size of the texture in pixels.
    cell_contrast : float, optional
        Half-range of the per-cell brightness factor (0 = none; use < 1).
    seed : int or numpy.random.Generator
        Random seed (texture, illumination, noise and cell levels use independent child
        streams; ``cell_contrast = 0`` gives the same frame as before it existed).
    dtype : numpy dtype, optional
        Output dtype (uint8, uint16 -- levels x 257 -- or a float type).

    Returns
    -------
    numpy.ndarray
        ``(n_rows, width, 2)`` frame of ``dtype``.  ``.swapaxes(0, 1)`` gives a horizontal
        interface.
    """
    h = _check_h(h, width)
    shape = (h.size, width)
    tex_rng, ill_rng, noise_rng, cell_rng = _rng(seed).spawn(4)
    cov = coverage(h, width, supersample=None)
    tex = _cell_texture(shape, cell_px, 2, tex_rng)
    illum = illumination_field(shape, strength=illumination, seed=ill_rng)
    cells = _cell_levels(shape, cell_px, 2, cell_rng) if cell_contrast else None
    scale = _scale_for(dtype)
    out = np.empty((*shape, 2), dtype=np.float32)
    for c, frac in enumerate((cov, 1.0 - cov)):
        gain = np.clip(1.0 + texture * tex[..., c], 0.0, None)
        if cells is not None:
            gain = gain * (1.0 + float(cell_contrast) * cells[..., c])
        sig = float(background[c]) + float(brightness[c]) * frac * gain
        sig = _blur(sig.astype(np.float32), psf_sigma) * illum
        sig = _shot_noise(sig, photons, brightness[c], noise_rng)
        out[..., c] = sig * scale
    return _quantise(out, dtype, jpeg_quality)


def render_one_label(
    h: np.ndarray,
    width: int,
    *,
    psf_sigma: float = 1.5,
    brightness: float = 180.0,
    autofluorescence: float = 25.0,
    background: float = 10.0,
    illumination: float = 0.3,
    photons: float | None = 50.0,
    jpeg_quality: int | None = None,
    texture: float = 0.2,
    cell_px: float = 12.0,
    seed: SeedLike,
    dtype=np.uint8,
) -> np.ndarray:
    """One-label fluorescence frame: labelled A (x < h) bright, unlabelled tissue B dim.

    ``background + brightness * cov * (1 + texture t_A) + autofluorescence * (1 - cov) *
    (1 + texture t_B)``, PSF-blurred, times the illumination field, Poisson noise (``photons``
    photo-electrons at ``brightness``), rounded/clipped, optional JPEG.  See
    :func:`render_two_channel` for the parameters.

    Returns
    -------
    numpy.ndarray
        ``(n_rows, width)`` frame of ``dtype``.
    """
    h = _check_h(h, width)
    shape = (h.size, width)
    tex_rng, ill_rng, noise_rng = _rng(seed).spawn(3)
    cov = coverage(h, width, supersample=None)
    tex = _cell_texture(shape, cell_px, 2, tex_rng)
    illum = illumination_field(shape, strength=illumination, seed=ill_rng)
    gain_a = np.clip(1.0 + texture * tex[..., 0], 0.0, None)
    gain_b = np.clip(1.0 + texture * tex[..., 1], 0.0, None)
    sig = background + brightness * cov * gain_a + autofluorescence * (1.0 - cov) * gain_b
    sig = _blur(sig.astype(np.float32), psf_sigma) * illum
    sig = _shot_noise(sig, photons, brightness, noise_rng)
    return _quantise(sig * _scale_for(dtype), dtype, jpeg_quality)


def render_phase_contrast(
    h: np.ndarray,
    width: int,
    *,
    cell_px: float = 12.0,
    psf_sigma: float = 1.0,
    illumination: float = 0.3,
    noise: float = 4.0,
    jpeg_quality: int | None = None,
    substrate: float = 120.0,
    seed: SeedLike,
    dtype=np.uint8,
) -> np.ndarray:
    """Phase-contrast / bright-field-like frame: a cell sheet (x < h) on empty substrate.

    The tissue is a random Voronoi tessellation (cell size ``cell_px``): cell interiors at
    random grey levels a little darker than the substrate (about ``substrate - 15 +- 12``),
    a darker nucleus per cell, and thin bright halos (+90) along the cell outlines (drawn
    anti-aliased with cv2 and softened by 0.6 px).  The substrate is flat ``substrate`` grey.
    The two are mixed by the exact :func:`coverage`, so the tissue edge is exactly at h;
    then PSF blur, uneven illumination, Gaussian noise of std ``noise``, rounding/clipping
    and optional JPEG.  Tissue is therefore told from substrate by its local contrast
    (local std / local mean), not by its mean level.

    Parameters
    ----------
    h : array_like
        ``(n_rows,)`` true sheet-edge column per row.
    width : int
        Number of columns.
    cell_px : float, optional
        Cell size in pixels.
    psf_sigma : float, optional
        Gaussian PSF standard deviation in pixels.
    illumination : float, optional
        Peak relative unevenness of the illumination.
    noise : float, optional
        Gaussian noise std in 8-bit grey levels (0 = none).
    jpeg_quality : int or None, optional
        JPEG round trip at this quality (uint8 only).
    substrate : float, optional
        Substrate grey level (8-bit units).
    seed : int or numpy.random.Generator
        Random seed.
    dtype : numpy dtype, optional
        Output dtype.

    Returns
    -------
    numpy.ndarray
        ``(n_rows, width)`` frame of ``dtype``.
    """
    h = _check_h(h, width)
    shape = (h.size, width)
    tex_rng, ill_rng, noise_rng = _rng(seed).spawn(3)
    tissue = _phase_tissue(shape, cell_px, substrate, 90.0, tex_rng)
    cov = coverage(h, width, supersample=None)
    img = substrate + cov * (tissue - substrate)
    img = _blur(img.astype(np.float32), psf_sigma)
    img = img * illumination_field(shape, strength=illumination, seed=ill_rng)
    if noise > 0:
        img = img + float(noise) * noise_rng.standard_normal(shape).astype(np.float32)
    return _quantise(img * _scale_for(dtype), dtype, jpeg_quality)


def render_scratch(
    h_left: np.ndarray,
    h_right: np.ndarray,
    width: int,
    *,
    cell_px: float = 12.0,
    migrating: int = 40,
    debris: int = 150,
    halo_variation: float = 0.6,
    illumination: float = 0.3,
    noise: float = 4.0,
    psf_sigma: float = 1.0,
    jpeg_quality: int | None = None,
    substrate: float = 120.0,
    seed: SeedLike,
    dtype=np.uint8,
) -> np.ndarray:
    """Phase-contrast scratch assay: two sheets with a gap between, cells and debris in it.

    The left sheet covers ``x < h_left(y)``, the right one ``x > h_right(y)`` (exact
    :func:`coverage` of each), with the cell texture of :func:`render_phase_contrast`.  In
    the gap: ``migrating`` single cells (discs of the same texture, 0.6-1.1 cell
    diameters, their centres placed uniformly in the gap, so some touch a front and many
    lie free in it) and ``debris`` specks (1-2.5 px, brighter or darker than the substrate
    by 25-70 grey levels).  The halos' brightness varies smoothly across the field by
    ``1 +- halo_variation`` (a random quadratic, :func:`illumination_field`), so the
    tissue's contrast is uneven; then PSF blur, illumination, noise and quantisation as in
    :func:`render_phase_contrast`.  The fronts are the truth: migrating cells are not part
    of either sheet.

    Parameters
    ----------
    h_left, h_right : array_like
        ``(n_rows,)`` columns of the two fronts, ``h_left < h_right`` on every row.
    width : int
        Number of columns.
    cell_px, illumination, noise, psf_sigma, jpeg_quality, substrate, dtype
        As in :func:`render_phase_contrast`.
    migrating : int
        Single cells in the gap.
    debris : int
        Specks in the whole field.
    halo_variation : float
        Peak relative variation of the halo brightness (use < 1).
    seed : int or numpy.random.Generator
        Random seed.

    Returns
    -------
    numpy.ndarray
        ``(n_rows, width)`` frame of ``dtype``.
    """
    h_left = _check_h(h_left, width)
    h_right = _check_h(h_right, width)
    if h_right.shape != h_left.shape or np.any(h_right <= h_left):
        raise ValueError("h_right must be right of h_left on every row")
    shape = (h_left.size, width)
    tex_rng, ill_rng, noise_rng, halo_rng, gap_rng = _rng(seed).spawn(5)
    halo_gain = 90.0 * illumination_field(shape, strength=halo_variation, seed=halo_rng)
    tissue = _phase_tissue(shape, cell_px, substrate, halo_gain, tex_rng)
    cov = coverage(h_left, width, supersample=None) + 1.0 - coverage(
        h_right, width, supersample=None
    )
    cells = np.zeros(shape, dtype=np.uint8)
    rows = gap_rng.integers(0, shape[0], migrating)
    for r, u, d in zip(
        rows, gap_rng.uniform(0, 1, migrating), gap_rng.uniform(0.6, 1.1, migrating), strict=True
    ):
        cx = h_left[r] + u * (h_right[r] - h_left[r])
        centre = (int(round(cx * (1 << _SHIFT))), int(round(r * (1 << _SHIFT))))
        radius = int(0.5 * d * cell_px * (1 << _SHIFT))
        cv2.circle(cells, centre, radius, 255, -1, cv2.LINE_AA, _SHIFT)
    cov = np.maximum(np.clip(cov, 0.0, 1.0), cells.astype(np.float32) / 255.0)
    img = substrate + cov * (tissue - substrate)
    specks = np.zeros(shape, dtype=np.float32)
    pos = gap_rng.uniform((0, 0), (shape[1], shape[0]), (debris, 2))
    radius = gap_rng.uniform(1.0, 2.5, debris)
    value = gap_rng.uniform(25.0, 70.0, debris) * gap_rng.choice((-1.0, 1.0), debris)
    for (x, y), r, v in zip(_fixed(pos), radius, value, strict=True):
        rr = int(r * (1 << _SHIFT))
        cv2.circle(specks, (int(x), int(y)), rr, float(v), -1, cv2.LINE_AA, _SHIFT)
    img = _blur((img + specks).astype(np.float32), psf_sigma)
    img = img * illumination_field(shape, strength=illumination, seed=ill_rng)
    if noise > 0:
        img = img + float(noise) * noise_rng.standard_normal(shape).astype(np.float32)
    return _quantise(img * _scale_for(dtype), dtype, jpeg_quality)


# --------------------------------------------------------------------------------------
# stacks
# --------------------------------------------------------------------------------------


def write_tiff_stack(
    path: str | Path,
    frames: Iterable[np.ndarray],
    *,
    imagej: bool = True,
    n_frames: int | None = None,
) -> int:
    """Write frames to a TIFF one at a time (for multi-GB stacks that do not fit in memory).

    Two-channel frames ``(H, W, C)`` are stored channel-planar, so
    ``tifffile.imread(path)`` returns ``(T, C, H, W)`` (``np.moveaxis(stack, 1, -1)`` gives
    ``(T, H, W, C)``); one-channel frames give ``(T, H, W)``.

    Parameters
    ----------
    path : str or pathlib.Path
        Output file.
    frames : iterable of numpy.ndarray
        Frames of equal shape ``(H, W)`` or ``(H, W, C)`` and dtype (uint8/uint16/float32),
        consumed lazily.
    imagej : bool, optional
        Write an ImageJ hyperstack (data contiguous after a single IFD, as ImageJ itself
        writes files over 4 GB).  If False, a BigTIFF with one page per plane.
    n_frames : int, optional
        Number of frames, if known: ImageJ then labels the stack axis as time (T);
        without it the frames are appended and ImageJ labels that axis Z.  A different
        number of frames than ``n_frames`` raises.

    Returns
    -------
    int
        Number of frames written.
    """
    import tifffile

    it = iter(frames)
    try:
        first = np.asarray(next(it))
    except StopIteration:
        raise ValueError("no frames to write") from None
    if first.ndim not in (2, 3):
        raise ValueError("frames must be (H, W) or (H, W, C)")
    shape, dtype = first.shape, first.dtype

    def planar(frame: np.ndarray) -> np.ndarray:
        frame = np.asarray(frame)
        if frame.shape != shape or frame.dtype != dtype:
            raise ValueError(f"frame {frame.shape} {frame.dtype} differs from {shape} {dtype}")
        return np.moveaxis(frame, -1, 0) if frame.ndim == 3 else frame[None]

    def all_frames():
        yield first
        yield from it

    count = 0
    with tifffile.TiffWriter(path, bigtiff=not imagej, imagej=imagej) as tw:
        if imagej and n_frames is not None:
            n_ch = shape[2] if first.ndim == 3 else 1

            def pages():
                nonlocal count
                for frame in all_frames():
                    count += 1
                    if count > n_frames:
                        raise ValueError(f"more than n_frames={n_frames} frames")
                    yield from planar(frame)

            full = (n_frames, n_ch, shape[0], shape[1])
            tw.write(pages(), shape=full, dtype=dtype, metadata={"axes": "TCYX"}, truncate=True)
        else:
            for frame in all_frames():
                data = planar(frame)
                tw.write(data if data.shape[0] > 1 else data[0], contiguous=True, truncate=imagej)
                count += 1
    if n_frames is not None and count != n_frames:
        raise ValueError(f"wrote {count} frames, expected n_frames={n_frames}")
    return count

"""Make ``samples/collision_movie.tif``: a synthetic two-colour movie of two cell
populations meeting along a fluctuating interface, with a known answer.

What it is: an ImageJ hyperstack (axes TCYX) of 24 frames, 2 channels, 512 x 256 pixels,
uint8, pixel size 0.65 µm and frame interval 60 s in its metadata, as a microscope would
save it.  Population A fills the left of the field (channel 0), population B the right
(channel 1); they touch along a roughly vertical interface x = 128 px + h(y).  The
heights are random Fourier modes with the capillary-wave spectrum
<|h_k|^2> = (kT/gamma) / (L q^2) over the frame height L = 512 px (paper eq. 4), every mode
up to the pixel scale, with kT/gamma = 4 px = 2.6 µm, a fresh draw per frame.  Each frame
is rendered with exact pixel coverage, cell-scale brightness texture (every cell of a
Voronoi tiling with 14 px cells is 50% dimmer to 50% brighter than the mean, independently
in each population), a Gaussian PSF of 1.5 px, uneven illumination and shot noise.

``interfacelab extract samples/collision_movie.tif`` then ``spectrum`` and ``fit cwt`` should
give kT/gamma_eff close to 2.6 µm (docs/images.md, docs/tutorial.md).

How to regenerate (from the repository root)::

    python samples/make_sample_movie.py            # writes samples/collision_movie.tif

The output depends only on the seed below.  The file is not committed (it is 6 MB); the
tutorial makes it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

HEIGHT, WIDTH, FRAMES = 512, 256, 24
X0 = 128.0
CELL_PX = 14.0
TEXTURE = 0.5
PSF_PX = 1.5
KT_OVER_GAMMA_PX = 4.0
PIXEL_SIZE_UM = 0.65
FRAME_INTERVAL_S = 60.0
SEED = 20261214


def cwt_profile(rng: np.random.Generator, y: np.ndarray, n_modes: int) -> np.ndarray:
    """h(y) = sum_k 2 Re(h_k e^{i q y}), complex Gaussian h_k of CWT variance (px)."""
    k = np.arange(1, n_modes + 1)
    q = 2 * np.pi * k / HEIGHT
    var = KT_OVER_GAMMA_PX / (HEIGHT * q**2)
    hk = np.sqrt(var / 2) * (rng.standard_normal(k.size) + 1j * rng.standard_normal(k.size))
    return 2 * np.real(np.exp(1j * np.outer(y, q)) @ hk)


def coverage(h: np.ndarray, supersample: int = 8) -> np.ndarray:
    """(HEIGHT, WIDTH) fraction of each pixel left of x = h(y), h sampled finely in y."""
    cols = np.arange(WIDTH)
    frac = np.clip(h[:, None] - (cols[None, :] - 0.5), 0.0, 1.0)
    return frac.reshape(HEIGHT, supersample, WIDTH).mean(axis=1)


def blur(img: np.ndarray, sigma: float) -> np.ndarray:
    from scipy.ndimage import gaussian_filter

    return gaussian_filter(img, sigma, mode="nearest")


def cell_texture(rng: np.random.Generator) -> np.ndarray:
    """(HEIGHT, WIDTH) brightness factor, uniform in 1 +- TEXTURE, constant on Voronoi cells."""
    from scipy.spatial import cKDTree

    n_cells = int(HEIGHT * WIDTH / CELL_PX**2)
    seeds = rng.uniform((0, 0), (HEIGHT, WIDTH), size=(n_cells, 2))
    yy, xx = np.mgrid[0:HEIGHT, 0:WIDTH]
    _, owner = cKDTree(seeds).query(np.column_stack([yy.ravel(), xx.ravel()]))
    factor = rng.uniform(1.0 - TEXTURE, 1.0 + TEXTURE, n_cells)
    return factor[owner].reshape(HEIGHT, WIDTH)


def render(rng: np.random.Generator) -> np.ndarray:
    ss = 8
    y = (np.arange(HEIGHT * ss) + 0.5) / ss - 0.5
    h = X0 + cwt_profile(rng, y, n_modes=HEIGHT // 2)
    a = coverage(h, ss)
    yy, xx = np.mgrid[0:HEIGHT, 0:WIDTH]
    light = 1.0 + 0.25 * np.cos(np.pi * xx / WIDTH) * np.cos(0.5 * np.pi * yy / HEIGHT)
    channels = []
    for frac, bright, dark in ((a, 150.0, 12.0), (1.0 - a, 100.0, 15.0)):
        mean = blur(dark + bright * frac * cell_texture(rng), PSF_PX) * light
        photons = rng.poisson(mean * 4.0) / 4.0  # about 4 photo-electrons per grey level
        channels.append(np.clip(np.rint(photons), 0, 255).astype(np.uint8))
    return np.stack(channels)  # (C, H, W)


def main(path: Path = Path(__file__).with_name("collision_movie.tif"), seed: int = SEED) -> None:
    import tifffile

    rng = np.random.default_rng(seed)
    movie = np.stack([render(rng) for _ in range(FRAMES)])  # (T, C, H, W)
    tifffile.imwrite(
        path,
        movie,
        imagej=True,
        resolution=(1.0 / PIXEL_SIZE_UM, 1.0 / PIXEL_SIZE_UM),
        metadata={"axes": "TCYX", "unit": "um", "finterval": FRAME_INTERVAL_S},
    )
    print(f"wrote {path}: {FRAMES} frames, 2 channels, {HEIGHT} x {WIDTH} px")


if __name__ == "__main__":
    main()

"""Open segments of capillary-wave interfaces with a known kT/gamma, as traced points.

Each segment is cut from its own long periodic CWT interface of period ``period`` px sampled
once per pixel (``<|h_k|^2> = D / (P q^2)``, D = kT/gamma, every mode up to Nyquist), so the
segments are independent, and is given an offset and a tilt that the spectrum must remove.
"""

from __future__ import annotations

import numpy as np


def cwt_segments(seed, *, n_seg=150, span=700, diffusion=3.0, period=8192, y0=50.0):
    """Traced points of ``n_seg`` open segments, one per frame (columns of an .npz).

    Returns
    -------
    dict of ndarray
        ``frame``, ``interface``, ``y``, ``x``, ``time``: one row per point [px, frames].
    """
    rng = np.random.default_rng(seed)
    k = np.arange(1, period // 2 + 1)
    q = 2 * np.pi * k / period
    var = diffusion / (period * q**2)
    c = rng.normal(size=(n_seg, k.size)) + 1j * rng.normal(size=(n_seg, k.size))
    c *= np.sqrt(var / 2)
    c[:, -1] = c[:, -1].real * np.sqrt(2)  # the Nyquist mode is real
    full = np.zeros((n_seg, period // 2 + 1), complex)
    full[:, 1:] = c
    h = np.fft.irfft(full * period, n=period, axis=1)
    y = np.arange(span + 1, dtype=float)
    start = rng.integers(0, period - span - 1, n_seg)
    x = h[np.arange(n_seg)[:, None], start[:, None] + np.arange(span + 1)[None, :]]
    x = x + 200.0 + 0.02 * y[None, :] * rng.normal(size=(n_seg, 1))
    n = span + 1
    return {
        "frame": np.repeat(np.arange(n_seg), n),
        "interface": np.zeros(n_seg * n, dtype=np.int64),
        "y": np.tile(y + y0, n_seg),
        "x": x.ravel(),
        "time": np.repeat(np.arange(n_seg, dtype=float), n),
    }

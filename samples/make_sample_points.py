"""Make ``samples/points.csv``: traced points of synthetic capillary-wave interfaces.

What it is: 24 frames of a periodic strip geometry with two interfaces per frame, each
traced at 192 slightly irregular positions along y over one period L = 48 (cell units),
as someone clicking along an interface in Fiji would export them
(``frame,interface,time,y,x``).  The heights are random Fourier modes with the
capillary-wave spectrum <|h_k|^2> = kT / (gamma L q^2), q = 2 pi k / L (paper eq. 4),
kT = 0.01 and gamma = 0.02, so kT/gamma = 0.5 and, with gamma0 = gamma, A = 1.
The interfaces sit at x = 12 and x = 36 and frames are 100 time units apart.

How to regenerate (from the repository root)::

    python samples/make_sample_points.py            # writes samples/points.csv

The output depends only on the seed below.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

L = 48.0
KT = 0.01
GAMMA = 0.02
FRAMES = 24
POINTS_PER_INTERFACE = 192
SEED = 20261214


def cwt_profile(rng: np.random.Generator, y: np.ndarray, n_modes: int) -> np.ndarray:
    """h(y) = sum_k 2 Re(h_k e^{i q y}) with complex Gaussian h_k of CWT variance."""
    k = np.arange(1, n_modes + 1)
    q = 2 * np.pi * k / L
    var = KT / (GAMMA * L * q**2)  # <|h_k|^2>
    hk = np.sqrt(var / 2) * (rng.standard_normal(k.size) + 1j * rng.standard_normal(k.size))
    return 2 * np.real(np.exp(1j * np.outer(y, q)) @ hk)


def main(path: Path = Path(__file__).with_name("points.csv")) -> None:
    rng = np.random.default_rng(SEED)
    # Modes up to the Nyquist mode k = L/2 of the n = L sampling grid.  On that grid the
    # +k and -k waves of the Nyquist mode fall on one bin, so its power reads twice
    # kT/(gamma L q^2): aliasing, as in any real, sampled interface.
    n_modes = int(L // 2)
    rows = []
    for frame in range(FRAMES):
        for interface, x0 in enumerate((12.0, 36.0)):
            step = L / POINTS_PER_INTERFACE
            y = (np.arange(POINTS_PER_INTERFACE) + 0.5) * step
            y = y + rng.uniform(-0.3, 0.3, y.size) * step  # irregular tracing
            x = x0 + cwt_profile(rng, y, n_modes)
            for yy, xx in zip(y, x, strict=True):
                rows.append(f"{frame},{interface},{100.0 * frame:g},{yy:.6f},{xx:.6f}")
    path.write_text("frame,interface,time,y,x\n" + "\n".join(rows) + "\n")
    print(f"wrote {path}: {len(rows)} points")


if __name__ == "__main__":
    main()

"""Make ``samples/sample_traj.gsd``: a small HOOMD-blue GSD trajectory of two particle types
meeting along two known interfaces, as another simulator would write it.

What it is: 5 frames of N = 400 particles in a 2-D periodic square box of side 24 (GSD's
box centred on the origin, float32 positions, ``configuration/dimensions = 2``), at a
density of 1/1.44 per unit area, so one cell (the square root of the mean area per
particle) is 1.2 GSD length units.  The particles sit on a 20 x 20 square lattice of
spacing 1.2 with Gaussian jitter of 0.2 spacing, fresh each frame.  Type ``A`` (typeid 0)
fills the strip ``h(y) - L/2 <= x < h(y)`` (centred coordinates), type ``B`` (typeid 1)
the rest, with ``h(y) = a sin(2 pi y / L + phi_f)``, ``a = 1.8`` (1.5 cells) and a phase
``phi_f = 0.6 f`` that moves with the frame ``f``; ``configuration/step`` is ``1000 f``.
The file records no time, so ``extract`` uses the step.

``interfacelab extract samples/sample_traj.gsd --types 0,1 -o gsd_interfaces.h5`` traces
both interfaces of every frame (docs/gsd.md gives the output and the accuracy against
``h``).

How to regenerate (from the repository root)::

    python samples/make_sample_gsd.py            # writes samples/sample_traj.gsd

The output depends only on the seed below; the file (about 60 kB) is not committed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

SIDE = 20  # lattice sites per side: N = SIDE^2
SPACING = 1.2  # GSD length units between sites: one cell = 1.2 units
JITTER = 0.2  # Gaussian jitter, in spacings
AMPLITUDE = 1.8  # of h(y), GSD length units
PHASE_STEP = 0.6  # radians per frame
FRAMES = 5
STEPS_PER_FRAME = 1000
SEED = 20261217
OUT = Path(__file__).with_name("sample_traj.gsd")


def interface(y: np.ndarray, frame: int, box: float) -> np.ndarray:
    """h(y) of frame ``frame`` (centred coordinates, GSD length units)."""
    return AMPLITUDE * np.sin(2 * np.pi * y / box + PHASE_STEP * frame)


def frame_particles(rng: np.random.Generator, frame: int) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) float32 positions in the centred box and (N,) typeids of one frame."""
    box = SIDE * SPACING
    g = (np.arange(SIDE) + 0.5) * SPACING - box / 2
    x, y = (a.ravel() for a in np.meshgrid(g, g))
    x = x + rng.normal(0.0, JITTER * SPACING, x.size)
    y = y + rng.normal(0.0, JITTER * SPACING, y.size)
    x = np.mod(x + box / 2, box) - box / 2
    y = np.mod(y + box / 2, box) - box / 2
    d = np.mod(x - interface(y, frame, box) + box / 2, box)  # in [0, box): A in [0, L/2)
    typeid = np.where(d < box / 2, 0, 1).astype(np.uint32)
    pos = np.column_stack([x, y, np.zeros_like(x)]).astype(np.float32)
    return pos, typeid


def main(out: Path = OUT) -> Path:
    import gsd.hoomd

    rng = np.random.default_rng(SEED)
    box = SIDE * SPACING
    with gsd.hoomd.open(str(out), "w") as traj:
        for f in range(FRAMES):
            pos, typeid = frame_particles(rng, f)
            fr = gsd.hoomd.Frame()
            fr.configuration.step = STEPS_PER_FRAME * f
            fr.configuration.box = [box, box, 0.0, 0.0, 0.0, 0.0]
            fr.configuration.dimensions = 2
            fr.particles.N = pos.shape[0]
            fr.particles.types = ["A", "B"]
            fr.particles.typeid = typeid
            fr.particles.position = pos
            traj.append(fr)
    return out


if __name__ == "__main__":
    print(f"wrote {main()}")

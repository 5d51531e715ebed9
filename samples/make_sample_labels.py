"""Make a small segmented tissue with a known answer: ``samples/cell_labels.tif`` (label
images), ``samples/cell_types.csv`` (each cell's population) and ``samples/cell_dye.tif``
(a dye channel that marks population A).

What it is: 3 frames of 256 x 256 px, uint16, each pixel labelled by its nearest cell
centre in a field of 16 x 16 cells (a Voronoi tessellation rendered at 16 px per cell, as a
segmentation such as Cellpose would deliver it, 0 = background nowhere).  The
centres are a square lattice jittered by up to 0.35 cell, afresh in each frame; cell k
keeps label k + 1 in every frame.  Population A is the cells left of the wavy line
x = 8 + 1.5 sin(2 pi y / 16) cells, B the rest, so the A|B interface runs along y through
the middle of the field.  The dye image is 200 in A cells and 40 in B cells, with
Gaussian noise of 15 grey levels, uint8.

``interfacelab extract samples/cell_labels.tif --mode labels --types samples/cell_types.csv
-o labels.h5`` (or ``--types samples/cell_dye.tif``) then traces the interface along the
cells' edges (docs/labels.md).

How to regenerate (from the repository root)::

    python samples/make_sample_labels.py           # writes the three files in samples/

The output depends only on the seed below.  The files are not committed; docs/labels.md
makes them.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

CELLS = 16  # cells per side of the periodic box
PX_PER_CELL = 16
FRAMES = 3
JITTER = 0.35
SEED = 20261217


def render_labels(
    centres: np.ndarray, box: float, px_per_cell: float, *, periodic: bool = True
) -> np.ndarray:
    """(P, P) uint16 label image of the Voronoi tessellation of ``centres``.

    Parameters
    ----------
    centres : (N, 2) float ndarray
        Cell centres (x, y) in cell units, in [0, box).
    box : float
        Side of the periodic box, cells.
    px_per_cell : float
        Pixels per cell length; the image has ``P = round(box * px_per_cell)`` pixels a
        side, pixel (row, col) covering [col, col + 1) x [row, row + 1) / px_per_cell.
    periodic : bool
        Nearest centre by minimum image (a periodic box), or in the plane (a field whose
        border cuts the cells).

    Returns
    -------
    (P, P) uint16 ndarray
        Label ``k + 1`` where centre ``k`` is the nearest.
    """
    from scipy.spatial import cKDTree

    size = int(round(box * px_per_cell))
    tree = cKDTree(np.mod(centres, box) * px_per_cell, boxsize=size if periodic else None)
    g = np.arange(size) + 0.5
    x, y = np.meshgrid(g, g)
    _, idx = tree.query(np.column_stack([x.ravel(), y.ravel()]))
    return (idx + 1).reshape(size, size).astype(np.uint16)


def sample(seed: int = SEED):
    """(labels (F, P, P) uint16, is_a (N,) bool, dye (F, P, P) uint8)."""
    rng = np.random.default_rng(seed)
    g = np.arange(CELLS) + 0.5
    lattice = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    frames, dyes = [], []
    is_a = None
    for _ in range(FRAMES):
        centres = np.mod(lattice + rng.uniform(-JITTER, JITTER, lattice.shape), CELLS)
        if is_a is None:
            is_a = centres[:, 0] < CELLS / 2 + 1.5 * np.sin(2 * np.pi * centres[:, 1] / CELLS)
        lab = render_labels(centres, CELLS, PX_PER_CELL, periodic=False)
        frames.append(lab)
        dye = np.where(is_a[lab.astype(np.int64) - 1], 200.0, 40.0)
        dye += rng.normal(0.0, 15.0, dye.shape)
        dyes.append(np.clip(np.rint(dye), 0, 255).astype(np.uint8))
    return np.stack(frames), is_a, np.stack(dyes)


def main(folder: Path = Path(__file__).parent) -> None:
    import tifffile

    labels, is_a, dye = sample()
    tifffile.imwrite(folder / "cell_labels.tif", labels, imagej=True, metadata={"axes": "TYX"})
    tifffile.imwrite(folder / "cell_dye.tif", dye, imagej=True, metadata={"axes": "TYX"})
    with open(folder / "cell_types.csv", "w", newline="") as fh:
        out = csv.writer(fh)
        out.writerow(["label", "type"])
        for k, a in enumerate(is_a):
            out.writerow([k + 1, "A" if a else "B"])
    print(f"wrote {folder / 'cell_labels.tif'}, {folder / 'cell_types.csv'}, "
          f"{folder / 'cell_dye.tif'}")  # fmt: skip


if __name__ == "__main__":
    main()

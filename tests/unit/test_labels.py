"""Label images of cells (``extract --mode labels``): a tessellation rendered from known
seeds, where the A|B boundary and the short edges are known exactly, and bad inputs."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from interfacelab.errors import InputError
from interfacelab.extract.boundary import TraceParams
from interfacelab.extract.images import extract_image_frames
from interfacelab.extract.labels import looks_like_labels, segment_labels
from interfacelab.extract.segment import SegmentationParams
from interfacelab.extract.snapshots import trace_voronoi_interfaces

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location(
    "make_sample_labels", ROOT / "samples" / "make_sample_labels.py"
)
sample_labels = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(sample_labels)
render_labels = sample_labels.render_labels

BOX = 20  # cells per side
PX = 24.0  # pixels per cell


class _Frames:
    """A minimal frame source: (label, (H, W, 2)) frames of labels and type signal."""

    def __init__(self, frames):
        self.frames = frames
        self.n_frames = len(frames)
        self.times = np.arange(self.n_frames, dtype=float)
        self.time_units = "frame"
        self.warnings = []

    def __iter__(self):
        yield from enumerate(self.frames)


def _strips(seed: int):
    """Random (Poisson) seeds in a periodic box, population A in the strip L/4 <= x < 3L/4."""
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0.0, BOX, (BOX * BOX, 2))
    types = ((pos[:, 0] >= BOX / 4) & (pos[:, 0] < 3 * BOX / 4)).astype(np.int64)
    lab = render_labels(pos, BOX, PX).astype(np.int64)
    signal = (types == 0)[lab - 1].astype(np.float64)  # type 0 is population A
    return pos, types, lab, signal


def _distance_to_loops(points: np.ndarray, loops: list[np.ndarray]) -> np.ndarray:
    """Distance (px) of (row, col) points to the true A|B Voronoi boundary (periodic)."""
    segs = []
    for loop in loops:  # (y, x) cell units, unwrapped; closes shifted by (L, 0)
        closed = np.vstack([loop, loop[:1] + [BOX, 0.0]])
        for dy in (-BOX, 0, BOX):
            for dx in (-BOX, 0, BOX):
                c = closed + [dy, dx]
                segs.append(np.stack([c[:-1], c[1:]], axis=1))
    seg = np.concatenate(segs) * PX - 0.5  # box coordinate -> pixel-centre coordinate
    a, b = seg[:, 0], seg[:, 1]
    ab = b - a
    d = points[:, None, :] - a[None]
    t = np.clip((d * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12), 0.0, 1.0)
    near = a[None] + t[..., None] * ab[None]
    return np.sqrt(((points[:, None, :] - near) ** 2).sum(-1)).min(axis=1)


def test_interface_lies_on_the_label_boundary_and_short_edges_match():
    frames, truth, exact_edges = [], [], []
    for seed in range(4):
        pos, types, lab, signal = _strips(seed)
        frames.append(np.dstack([lab, signal]))
        res = trace_voronoi_interfaces(pos, types, BOX)
        truth.append(res.loops)
        exact_edges.append(np.concatenate(res.edge_lengths))
    out = extract_image_frames(
        _Frames(frames),
        SegmentationParams(mode="labels", threshold=(0.5,)),
        TraceParams(n_interfaces=2),
    )
    data = out.data
    assert out.missing == [] and data.n_polylines == 8
    rms = []
    for k in range(data.n_polylines):
        yx = data.points[data.offsets[k] : data.offsets[k + 1]]  # (along y, height x) in px
        dist = _distance_to_loops(yx, truth[int(data.frame[k])])
        rms.append(float(np.sqrt(np.mean(dist**2))))
        assert np.ptp(yx[:, 0]) > 0.9 * BOX * PX  # each interface spans the field
    assert max(rms) <= 1.0, rms  # measured 0.14-0.17 px
    # the short-edge fraction against the tessellation's own (exact Voronoi geometry)
    fd = data.frame_data
    n_img = int(fd["n_interface_edges"].sum())
    short_img = int(np.rint(fd["short_edge_fraction"] * fd["n_interface_edges"]).sum())
    lengths = np.concatenate(exact_edges)
    p_exact = float(np.mean(lengths < 0.05))
    err = np.sqrt(p_exact * (1 - p_exact) / lengths.size)
    p_img = short_img / n_img
    assert abs(p_img - p_exact) <= 2 * err, (p_img, p_exact, err)  # 0.056 vs 0.051 +- 0.012
    assert n_img > 0.9 * lengths.size  # edges cut by the frame's border are left out
    # cells: 400 per frame, cell length sqrt(mean area) = 24 px
    assert fd["n_cells"].tolist() == [400] * 4
    np.testing.assert_allclose(fd["cell_size"], PX, rtol=0.02)
    assert (fd["junctions_3"] > 50).all() and (fd["junctions_4"] >= 1).all()


def test_short_edges_of_a_tension_sharpened_tessellation(tmp_path):
    """A Voronoi-model run with interfacial tension (gamma0 = 0.64, kT = 0.001): four-fold
    vertices crowd the interfaces, 39 % of their edges are short; rendered at 24 px per
    cell, the label image gives the same fraction."""
    import interfacelab
    from interfacelab.io.trajectory import read_snapshots

    run = tmp_path / "sim.h5"
    interfacelab.simulate_voronoi(
        run, length=16, kt=0.001, gamma0=0.64, dt=0.001, steps=20000, save_every=5000, seed=3
    )
    snaps = read_snapshots(run)
    box = float(snaps.box)
    n_img = short_img = n_exact = short_exact = 0
    fours = 0
    for f in range(1, snaps.positions.shape[0]):
        pos, types = np.mod(snaps.positions[f], box), np.asarray(snaps.types)
        lab = render_labels(pos, box, 24).astype(np.int64)
        cells = segment_labels(lab, (types == 0)[lab - 1].astype(float), threshold=0.5).cells
        n_img += cells.n_interface_edges
        short_img += int(np.count_nonzero(cells.interface_edge_lengths < cells.short_edge))
        fours += int(cells.junctions[1])
        exact = np.concatenate(trace_voronoi_interfaces(pos, types, box).edge_lengths)
        n_exact += exact.size
        short_exact += int(np.count_nonzero(exact < 0.05))
    p_exact = short_exact / n_exact
    err = np.sqrt(p_exact * (1 - p_exact) / n_exact)
    assert p_exact > 0.3  # 0.388 +- 0.030 (258 edges in 4 frames)
    assert abs(short_img / n_img - p_exact) <= 2 * err, (short_img / n_img, p_exact, err)  # 0.394
    assert fours > 60  # four-fold vertices on the interface: 26 in the last frame alone


def test_four_fold_vertices_of_a_square_lattice():
    """A square lattice: every vertex four-fold, a zero-length edge after every unit edge
    (short-edge fraction 1/2, as the simulation tracer counts it)."""
    n = 8
    g = np.arange(n) + 0.5
    pos = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    pos += np.random.default_rng(0).uniform(-1e-6, 1e-6, pos.shape)
    types = (pos[:, 0] >= n / 2).astype(np.int64)
    lab = render_labels(pos, n, 20).astype(np.int64)
    seg = segment_labels(lab, (types == 0)[lab - 1].astype(float), threshold=0.5)
    exact = trace_voronoi_interfaces(pos, types, n).short_edge_fraction
    assert exact.tolist() == [0.5, 0.5]
    c = seg.cells
    assert c.n_interface_edges == 13  # edges that reach the frame's border are left out
    assert c.short_edge_fraction == pytest.approx(7 / 13)  # 7 four-fold vertices inside
    assert c.junctions.tolist() == [0, 7, 0]
    assert c.cell_size == pytest.approx(20.0)


def test_gaps_between_cells_are_closed_and_labels_renumbered():
    _, _, lab, signal = _strips(0)
    gappy = lab * 1000  # any label values
    edge = np.zeros(lab.shape, dtype=bool)
    edge[:, 1:] |= lab[:, 1:] != lab[:, :-1]
    gappy[edge] = 0  # a one-pixel background line between cells, as segmentations leave
    full = segment_labels(lab, signal, threshold=0.5)
    thin = segment_labels(gappy, signal, threshold=0.5)
    assert thin.missing is None and thin.cells.n_cells == full.cells.n_cells == 400
    assert abs(thin.cells.n_interface_edges - full.cells.n_interface_edges) <= 3


def test_types_from_a_dye_image_by_otsu():
    _, types, lab, _ = _strips(1)
    rng = np.random.default_rng(5)
    dye = np.where((types == 0)[lab - 1], 180.0, 50.0) * rng.uniform(0.7, 1.3, lab.max())[lab - 1]
    dye += rng.normal(0, 20, lab.shape)
    seg = segment_labels(lab, dye)
    assert seg.missing is None
    assert seg.cells.n_a == int(np.sum(types == 0))
    assert 50 < seg.thresholds[0] < 180 and seg.separability[0] > 0.8


def test_auto_recognises_label_images_not_fluorescence():
    _, _, lab, _ = _strips(2)
    assert looks_like_labels(lab.astype(np.uint16))
    rng = np.random.default_rng(0)
    fluo = rng.poisson(400 + 300 * (lab % 3), lab.shape).astype(np.uint16)
    assert not looks_like_labels(fluo)
    dark = np.where(lab % 5 == 0, fluo, 0).astype(np.uint16)  # 16-bit, dark background
    assert not looks_like_labels(dark)
    assert not looks_like_labels(np.full((64, 64), 7, np.uint16))  # one value


def test_bad_inputs_give_one_reason():
    _, types, lab, signal = _strips(3)
    one = segment_labels(lab, np.ones(lab.shape), threshold=0.5)
    assert one.missing == "one population only: all 400 cells are of population A"
    flat = segment_labels(lab, np.random.default_rng(0).normal(100, 1, lab.shape))
    assert flat.missing.startswith("one population only: the cells' mean type signal")
    apart = lab.copy()
    col = np.arange(lab.shape[1])
    bands = (np.abs(col - 0.25 * lab.shape[1]) < 30) | (np.abs(col - 0.75 * lab.shape[1]) < 30)
    apart[:, bands] = 0  # background between the populations, wider than the gap closed
    far = segment_labels(apart, signal, threshold=0.5)
    assert far.missing.startswith("the two populations do not touch")
    with pytest.raises(InputError, match="types image must have the label image's shape"):
        segment_labels(lab, signal[:-1], threshold=0.5)
    with pytest.raises(InputError, match="integer labels"):
        segment_labels(lab + 0.5, signal)


def _watershed_collision(root: Path, tmp_path: Path) -> tuple[Path, Path]:
    """The Cohen lab's two-channel collision stack as label images: a classical watershed
    (scikit-image) of the summed, normalised dyes, markers at their local maxima, and each
    cell's population from its mean c2 against its mean c3."""
    import tifffile
    from scipy import ndimage
    from skimage.feature import peak_local_max
    from skimage.filters import gaussian, threshold_triangle
    from skimage.segmentation import watershed

    c2 = tifffile.imread(root / "c2.tif").astype(np.float64)
    c3 = tifffile.imread(root / "c3.tif").astype(np.float64)
    stack, rows, first = [], ["label,type\n"], 0
    for f in range(c2.shape[0]):
        a = c2[f] / np.percentile(c2[f], 99.5)
        b = c3[f] / np.percentile(c3[f], 99.5)
        s = gaussian(a + b, 1.5)
        tissue = ndimage.binary_fill_holes(
            ndimage.binary_opening(s > threshold_triangle(s), iterations=2)
        )
        peaks = peak_local_max(s, min_distance=4, labels=tissue.astype(int), exclude_border=False)
        markers = np.zeros(s.shape, dtype=np.int64)
        markers[tuple(peaks.T)] = first + 1 + np.arange(len(peaks))  # labels unique per movie
        lab = watershed(-s, markers, mask=tissue)
        n = int(lab.max()) + 1
        count = np.maximum(np.bincount(lab.ravel(), minlength=n), 1)
        mean_a = np.bincount(lab.ravel(), weights=a.ravel(), minlength=n) / count
        mean_b = np.bincount(lab.ravel(), weights=b.ravel(), minlength=n) / count
        ids = np.unique(lab[lab > 0])
        rows += [f"{k},{'A' if mean_a[k] > mean_b[k] else 'B'}\n" for k in ids]
        stack.append(lab.astype(np.uint16))
        first = n - 1
    labels, types = tmp_path / "collision_labels.tif", tmp_path / "collision_types.csv"
    tifffile.imwrite(labels, np.stack(stack), imagej=True, metadata={"axes": "TYX"})
    types.write_text("".join(rows))
    return labels, types


def test_real_collision_watershed_cell_resolved_interface(shared_dir, tmp_path):
    from scipy.spatial import cKDTree

    from interfacelab.io.hdf5 import read_interfaces
    from interfacelab.workflows.extract import extract_files

    root = shared_dir / "data" / "real" / "tissellation_cohenlab"
    labels, types = _watershed_collision(root, tmp_path)
    res = extract_files([labels], tmp_path / "cells.h5", types=types)
    assert res["mode"] == "labels"  # auto mode recognised the uint16 label stack
    assert res["missing_frames"] == [0]  # the tissues are apart in frame 0
    cells = res["cells"]
    assert cells["n_cells"][0] > 100 and cells["n_cells"][-1] > 600  # 170 ... 763
    assert 12.0 < cells["cell_size_px"] < 15.0  # 13.3 px: the watershed's regions
    assert cells["n_interface_edges"] > 120  # 153 (5, 37, 52, 59 in frames 1-4)
    assert 0.0 <= cells["short_edge_fraction"] < 0.06  # 0.020 +- 0.011
    assert cells["junctions"][0] > 100 and cells["junctions"][2] == 0  # 150 / 4 / 0
    # beside the two-channel contact line of the same frames (docs/images.md)
    two = extract_files(
        [root / "c2.tif", root / "c3.tif"], tmp_path / "dyes.h5", threshold_method="triangle"
    )
    assert two["missing_frames"] == [0]
    a, _ = read_interfaces(tmp_path / "cells.h5")
    b, _ = read_interfaces(tmp_path / "dyes.h5")
    for f in (2, 3, 4):
        pa = a.points[a.offsets[f - 1] : a.offsets[f]]  # one interface per found frame
        pb = b.points[b.offsets[f - 1] : b.offsets[f]]
        d, _ = cKDTree(pb).query(pa)
        assert np.median(d) < 6.0  # 3.8, 3.9, 4.1 px: along cell edges, a third of a cell
        assert a.frame_data["length"][f, 0] > b.frame_data["length"][f, 0]  # edges zigzag

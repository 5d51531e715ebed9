"""extract LABELS --mode labels --types TYPES: the sample label images (a tessellation with
a known A|B boundary) end to end, and one clean line for each bad input."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
import tifffile

from interfacelab.io.hdf5 import read_interfaces

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location(
    "make_sample_labels", ROOT / "samples" / "make_sample_labels.py"
)
sample_labels = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(sample_labels)


@pytest.fixture(scope="module")
def sample(tmp_path_factory):
    folder = tmp_path_factory.mktemp("labels")
    sample_labels.main(folder)
    return folder


def test_labels_with_a_table_or_a_dye_give_the_same_interface(cli, sample, tmp_path):
    labels = sample / "cell_labels.tif"
    table = cli.json(
        "extract",
        labels,
        "--mode",
        "labels",
        "--types",
        sample / "cell_types.csv",
        "-o",
        tmp_path / "t.h5",
    )
    dye = cli.json("extract", labels, "--types", sample / "cell_dye.tif", "-o", tmp_path / "d.h5")
    assert table["mode"] == dye["mode"] == "labels"  # auto mode recognised the label image
    assert table["missing_frames"] == [] and table["frames"] == 3
    assert table["cells"]["n_cells"] == [256, 256, 256]
    assert table["cells"] == dye["cells"]
    assert table["cells"]["cell_size_px"] == pytest.approx(16.0, rel=0.01)
    assert table["cells"]["n_interface_edges"] >= 90  # 100: about 33 cells along each frame
    a, _ = read_interfaces(tmp_path / "t.h5")
    b, _ = read_interfaces(tmp_path / "d.h5")
    np.testing.assert_array_equal(a.points, b.points)
    # the interface runs along y through the middle of the 256 px field
    x = a.points[:, 1]
    assert 100 < x.mean() < 156 and np.ptp(a.points[:, 0]) > 240
    keys = {
        "junctions_3",
        "junctions_4",
        "junctions_5plus",
        "mean_cell_area",
        "n_cells",
        "short_edge_fraction",
        "n_interface_edges",
        "cell_size",
    }
    assert keys <= set(a.frame_data)
    assert a.frame_data["n_cells"].tolist() == [256] * 3


def test_units_cell_from_the_mean_cell_area(cli, sample, tmp_path):
    res = cli.json(
        "extract",
        sample / "cell_labels.tif",
        "--types",
        sample / "cell_types.csv",
        "--units",
        "cell",
        "-o",
        tmp_path / "c.h5",
    )
    assert res["units"] == "cell"
    assert res["px_per_unit"] == pytest.approx(16.0, rel=0.01)
    human = cli(
        "extract",
        sample / "cell_labels.tif",
        "--types",
        sample / "cell_types.csv",
        "-o",
        tmp_path / "h.h5",
    )
    assert "short-edge fraction" in human.stdout and "3/4/>=5-fold" in human.stdout


def test_bad_inputs(cli, sample, tmp_path):
    labels = sample / "cell_labels.tif"
    out = tmp_path / "o.h5"
    cli.fails("extract", labels, "-o", out, match="--mode labels needs --types")
    cli.fails("extract", labels, "--mode", "labels", "-o", out, match="--mode labels needs --types")
    cli.fails(
        "extract",
        sample / "cell_dye.tif",
        "--mode",
        "sheet",
        "--types",
        sample / "cell_types.csv",
        "-o",
        out,
        match="--types is for label images",
    )
    # one population
    one = tmp_path / "one.csv"
    one.write_text("label,type\n" + "".join(f"{k},A\n" for k in range(1, 257)))
    cli.fails("extract", labels, "--types", one, "-o", out, match="one population only")
    # labels that do not touch: A and B apart by background
    lab = tifffile.imread(labels)
    cols = np.arange(lab.shape[2])
    lab[:, :, (cols > 90) & (cols < 170)] = 0
    apart = tmp_path / "apart.tif"
    tifffile.imwrite(apart, lab, imagej=True, metadata={"axes": "TYX"})
    cli.fails(
        "extract",
        apart,
        "--types",
        sample / "cell_types.csv",
        "-o",
        out,
        match="the two populations do not touch",
    )
    # a TYPES file of another shape
    dye = tifffile.imread(sample / "cell_dye.tif")
    small = tmp_path / "small.tif"
    tifffile.imwrite(small, dye[:, :128, :], imagej=True, metadata={"axes": "TYX"})
    cli.fails(
        "extract", labels, "--types", small, "-o", out, match="a types image must have their size"
    )
    two = tmp_path / "two.tif"
    tifffile.imwrite(two, dye[:2], imagej=True, metadata={"axes": "TYX"})
    cli.fails("extract", labels, "--types", two, "-o", out, match="2 frame(s)")
    bad = tmp_path / "bad.csv"
    bad.write_text("cell,population\n1,A\n")
    cli.fails("extract", labels, "--types", bad, "-o", out, match="needs the columns label,type")
    short = tmp_path / "short.csv"
    short.write_text("label,type\n1,A\n2,B\n")
    cli.fails("extract", labels, "--types", short, "-o", out, match="no type for cell label 3")
    wrong = tmp_path / "wrong.csv"
    wrong.write_text("label,type\n1,C\n")
    cli.fails("extract", labels, "--types", wrong, "-o", out, match="type must be A, B, 0 or 1")
    cli.fails(
        "extract",
        labels,
        "--types",
        sample / "cell_types.csv",
        "--threshold",
        "0.3",
        "-o",
        out,
        match="--threshold is for a types image",
    )
    assert not out.exists()


def test_a_numpy_label_array_reads_as_the_tiff_does(cli, sample, tmp_path):
    """Label arrays saved with NumPy (Cellpose's masks, a stack or one frame) are label
    images, recognised in auto mode; a traced-points .npy (a few columns) stays points."""
    stack = tifffile.imread(sample / "cell_labels.tif")
    np.save(tmp_path / "stack.npy", stack.astype(np.uint32))
    types = sample / "cell_types.csv"
    tif = cli.json("extract", sample / "cell_labels.tif", "--types", types, "-o", tmp_path / "a.h5")
    npy = cli.json("extract", tmp_path / "stack.npy", "--types", types, "-o", tmp_path / "b.h5")
    assert npy["mode"] == "labels" and npy["cells"] == tif["cells"]
    a, _ = read_interfaces(tmp_path / "a.h5")
    b, _ = read_interfaces(tmp_path / "b.h5")
    np.testing.assert_array_equal(a.points, b.points)
    np.save(tmp_path / "one.npy", stack[1].astype(np.int64))
    one = cli.json("extract", tmp_path / "one.npy", "--types", types, "-o", tmp_path / "c.h5")
    assert one["frames"] == 1 and one["mode"] == "labels"
    rows = np.array([[0, 0, y, 5.0 + 0.1 * y] for y in range(20)], dtype=np.float64)
    np.save(tmp_path / "points.npy", rows)
    pts = cli.json("extract", tmp_path / "points.npy", "-o", tmp_path / "p.h5")
    assert pts["points"] == 20 and "mode" not in pts

"""The real frames of ../shared/data/real (PROVENANCE.md there) through ``extract`` with
defaults: the scratch assay's two fronts span the field, the overlays draw the stored
profiles, the failed first frame of the collision stack gets its diagnostic.  Skipped when
../shared is absent."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from interfacelab.io.hdf5 import read_interfaces
from tests.cli.conftest import Invoker
from tests.conftest import SHARED

REAL = SHARED / "data" / "real"


def _need(path):
    if not path.exists():
        pytest.skip("../shared is not present")
    return path


def _drawn_fraction(overlay, data, j, colour):
    """Fraction of the stored points of polyline j (px, axis y) on which the overlay shows
    the interface's colour."""
    rgb = cv2.imread(str(overlay))[:, :, ::-1].astype(int)
    pts = np.rint(data.polyline(j)).astype(int)
    r, g, b = (rgb[pts[:, 0], pts[:, 1], c] for c in range(3))
    if colour == "yellow":
        hit = (r > 200) & (g > 200) & (b < 90)
    else:
        hit = (r > 200) & (g < 90) & (b < 90)
    return float(hit.mean())


def test_scratch_fronts_with_sheet_mode_alone(tmp_path):
    """``--mode sheet`` alone on the 0 h scratch frame (1531 x 1531): two fronts, both
    stored along y over >= 95 % of the rows, the gap between them (measured 482 px), and
    the overlay draws the stored profiles (>= 90 % of their points in their colours)."""
    src = _need(REAL / "scratchanalyseg" / "0.jpeg")
    out, ov = tmp_path / "s.h5", tmp_path / "s.png"
    res = Invoker().json("extract", src, "--mode", "sheet", "-o", out, "--overlay", ov)
    assert res["axis"] == "y" and res["interfaces"] == 2 and res["n_interfaces"] == "auto"
    data, _ = read_interfaces(out)
    for j, colour in ((0, "yellow"), (1, "red")):
        assert np.ptp(data.polyline(j)[:, 0]) >= 0.95 * 1531
        assert _drawn_fraction(ov, data, j, colour) >= 0.9
    assert 400 < res["gap_width"][0] < 600
    assert np.isfinite(res["edge_width_px"]) and res["edge_width_px"] > 1
    # the fronts fold: the warnings say by how much, with the numbers stored
    dropped = np.asarray(res["dropped_fraction"][0])
    assert (dropped > 0.1).all()
    assert sum("stored profile along y drops" in w for w in res["warnings"]) == 2


def test_collision_first_frame_fails_with_a_diagnostic(tmp_path):
    """Frame 0 of the collision stack (the tissues do not touch yet) alone: the command
    fails with one complete line naming the diagnostic overlay, which is written."""
    root = _need(REAL / "tissellation_cohenlab")
    ov = tmp_path / "d.png"
    err = Invoker().fails(
        "extract",
        root / "c2.tif",
        root / "c3.tif",
        "--threshold-method",
        "triangle",
        "--frames",
        "0:1",
        "-o",
        tmp_path / "c.h5",
        "--overlay",
        ov,
        match="the two populations do not touch",
    )
    assert "diagnostic overlay" in err and err.count("(") == err.count(")")
    rgb = cv2.imread(str(ov))
    # wider than tall: the portrait frame and its two dye maps side by side
    assert rgb is not None and rgb.shape[1] > rgb.shape[0]
    assert not (tmp_path / "c.h5").exists()

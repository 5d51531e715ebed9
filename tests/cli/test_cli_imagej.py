"""Fiji and napari through the command line: extract reads ROI sets and XY files, export
writes a ROI set that reads back (roifile) to the same points; bad inputs, one line."""

from __future__ import annotations

import numpy as np
import roifile
from roifile import ROI_TYPE, ImagejRoi

from interfacelab.io.hdf5 import read_interfaces


def test_roi_set_extract_export_round_trip(cli, tmp_path):
    x = np.linspace(3.0, 120.0, 60)
    rois = []
    for f in (2, 5):  # ImageJ stack positions 3 and 6
        for j in (0, 1):
            y = 30 + 50 * j + 4 * np.sin(x / 11 + f)
            r = ImagejRoi.frompoints(np.column_stack([x, y]), position=f, name=f"r{f}{j}")
            r.roitype = ROI_TYPE.POLYLINE
            rois.append(r)
    roifile.roiwrite(tmp_path / "RoiSet.zip", rois, mode="w")
    res = cli.json("extract", tmp_path / "RoiSet.zip", "-o", tmp_path / "i.h5")
    assert (res["frames"], res["interfaces"], res["points"], res["units"]) == (2, 4, 240, "px")
    assert res["axis"] == "x"
    data, _ = read_interfaces(tmp_path / "i.h5")
    np.testing.assert_array_equal(data.frame_label, [2, 5])
    out = cli.json("export", tmp_path / "i.h5", "-o", tmp_path / "back.zip")
    assert (out["kind"], out["rois"], out["px_per_unit"]) == ("rois", 4, 1.0)
    back = roifile.roiread(tmp_path / "back.zip")
    assert [r.name for r in back] == ["f0002-i0", "f0002-i1", "f0005-i0", "f0005-i1"]
    assert [r.position for r in back] == [3, 3, 6, 6]
    for a, b in zip(rois, back, strict=True):  # float32 in, float32 out: exact
        np.testing.assert_array_equal(a.coordinates(), b.coordinates())
    text = cli("export", tmp_path / "i.h5", "-o", tmp_path / "again.zip").stdout
    assert "4 ImageJ ROIs (segmented lines) on 2 frames, 240 points (1 px per px)" in text


def test_xy_files_as_frames_and_bad_inputs(cli, tmp_path):
    files = []
    for k in range(3):
        p = tmp_path / f"xy_{k}.csv"
        p.write_text(" ,X,Y\n" + "".join(f"{i},{20 + k + np.sin(i)},{2.0 * i}\n" for i in range(9)))
        files.append(p)
    res = cli.json("extract", *files, "-o", tmp_path / "xy.h5", "--frames", "0::10")
    assert (res["frames"], res["interfaces"], res["axis"]) == (3, 3, "y")  # vertical
    data, meta = read_interfaces(tmp_path / "xy.h5")
    np.testing.assert_array_equal(data.frame_label, [0, 10, 20])
    np.testing.assert_allclose(data.points[9:18, 1], 21 + np.sin(np.arange(9)))
    cli.fails(
        "export", tmp_path / "xy.h5", "-o", tmp_path / "one.roi", match="a .roi file holds one ROI"
    )
    oval = ImagejRoi()
    oval.roitype = ROI_TYPE.OVAL
    oval.left, oval.top, oval.right, oval.bottom = 0, 0, 9, 9
    oval.name = "blob"
    oval.tofile(tmp_path / "blob.roi")
    o = tmp_path / "o.h5"
    cli.fails("extract", tmp_path / "blob.roi", "-o", o, match="ROI 'blob' is an oval, not a line")
    (tmp_path / "noxy.csv").write_text("u,v\n1,2\n")
    cli.fails("extract", tmp_path / "noxy.csv", "-o", o, match="or X,Y for a Fiji XY file")
    cli.fails("extract", *files, "-o", o, "--frames", "0:4", match="numbers 4 frame(s), but 3")
    sim = tmp_path / "sim.h5"
    cli("extract", files[0], "-o", sim, "--units", "cell")
    cli.fails("export", sim, "-o", tmp_path / "s.zip", match="interfaces in cell with no pixel")
    assert not o.exists() and not (tmp_path / "s.zip").exists()

"""ImageJ / Fiji interchange: interfaces written as a ROI set read back with roifile to
the same points (float32), ROIs made with roifile and Fiji XY files read as interfaces,
and bad inputs refused in one line."""

from __future__ import annotations

import zipfile
from dataclasses import replace

import numpy as np
import pytest
import roifile
from roifile import ROI_TYPE, ImagejRoi

from interfacelab.data import InterfaceData, offsets_from_counts
from interfacelab.errors import InputError
from interfacelab.io.hdf5 import read_interfaces, write_interfaces
from interfacelab.io.imagej import read_roi_points
from interfacelab.io.points import read_traced_points
from interfacelab.workflows.extract import extract_points_files
from interfacelab.workflows.files import export_file


def wavy_interfaces(orientation="y", units="px", frames=(0, 3, 7), n=200, scale=1.0):
    """Two open interfaces per frame: along 0..511 px, heights about 100 and 300 px."""
    rng = np.random.default_rng(4)
    pts, counts, frame, iface = [], [], [], []
    along = np.linspace(0.0, 511.0, n)
    for k, _ in enumerate(frames):
        for j, h0 in enumerate((100.0, 300.0)):
            h = h0 + 8 * np.sin(along / 40 + k) + rng.normal(0, 0.7, n)
            pts.append(np.column_stack([along, h]) / scale)
            counts.append(n)
            frame.append(k)
            iface.append(j)
    m = len(counts)
    return InterfaceData(
        points=np.concatenate(pts),
        offsets=offsets_from_counts(np.array(counts)),
        frame=np.array(frame),
        interface=np.array(iface),
        period=np.full(m, np.nan),
        time=np.asarray(frames, dtype=float),
        frame_label=np.asarray(frames),
        orientation=orientation,
        units=units,
        source="images",
    )


def image_xy(data: InterfaceData, i: int, scale: float = 1.0) -> np.ndarray:
    """Polyline i of ``data`` as ImageJ (x, y) = (column, row) pixels."""
    p = data.points[data.offsets[i] : data.offsets[i + 1]] * scale
    return p[:, ::-1] if data.orientation == "y" else p


@pytest.mark.parametrize("orientation", ["y", "x"])
def test_exported_roi_set_reads_back_with_roifile(tmp_path, orientation):
    data = wavy_interfaces(orientation)
    h5 = write_interfaces(tmp_path / "i.h5", data, parameters={"px_per_unit": 1.0})
    res = export_file(h5, tmp_path / "rois.zip")
    assert (res["kind"], res["rois"], res["frames"], res["points"]) == ("rois", 6, 3, 1200)
    rois = roifile.roiread(tmp_path / "rois.zip")
    assert [r.name for r in rois] == [f"f{f:04d}-i{j}" for f in (0, 3, 7) for j in (0, 1)]
    assert [r.position for r in rois] == [1, 1, 4, 4, 8, 8]  # ImageJ counts from 1
    assert all(r.roitype == ROI_TYPE.POLYLINE and r.subpixelresolution for r in rois)
    err = max(
        np.abs(r.coordinates().astype(np.float64) - image_xy(data, i)).max()
        for i, r in enumerate(rois)
    )
    # float32 of coordinates below 512 px: half a unit in the last place, 2**-15 px
    assert err <= 2.0**-15 and err == pytest.approx(res["max_round_off_px"])
    # and extract reads the set back to the same interfaces, orientation included
    extract_points_files([tmp_path / "rois.zip"], tmp_path / "back.h5")
    back, _ = read_interfaces(tmp_path / "back.h5")
    assert back.orientation == orientation
    np.testing.assert_array_equal(back.frame_label, data.frame_label)
    np.testing.assert_array_equal(back.offsets, data.offsets)
    assert np.abs(back.points - data.points).max() <= 2.0**-15


def test_export_converts_units_to_pixels_and_writes_one_roi(tmp_path):
    data = wavy_interfaces(units="um", scale=2.5, frames=(5,))  # 2.5 px per um
    h5 = write_interfaces(tmp_path / "um.h5", data, parameters={"px_per_unit": 2.5})
    export_file(h5, tmp_path / "um.zip")
    rois = roifile.roiread(tmp_path / "um.zip")
    assert np.abs(rois[1].coordinates() - image_xy(data, 1, 2.5)).max() <= 2.0**-15
    one = InterfaceData(
        points=data.points[:200],
        offsets=np.array([0, 200]),
        frame=np.array([0]),
        interface=np.array([0]),
        period=np.array([np.nan]),
        time=np.array([5.0]),
        frame_label=np.array([5]),
        units="um",
    )
    h1 = write_interfaces(tmp_path / "one.h5", one, parameters={"pixel_size_um": 0.4})
    res = export_file(h1, tmp_path / "one.roi")
    assert res["px_per_unit"] == pytest.approx(2.5)
    roi = roifile.roiread(tmp_path / "one.roi")
    assert (roi.name, roi.position, roi.roitype) == ("f0005-i0", 6, ROI_TYPE.POLYLINE)
    assert np.abs(roi.coordinates() - image_xy(one, 0, 2.5)).max() <= 2.0**-15


def test_export_refuses_files_without_a_pixel_scale(tmp_path):
    sim = replace(wavy_interfaces(), units="cell", source="snapshot")
    h5 = write_interfaces(tmp_path / "sim.h5", sim)
    with pytest.raises(InputError, match="interfaces in cell with no pixel scale"):
        export_file(h5, tmp_path / "s.zip")
    res = export_file(h5, tmp_path / "s.zip", px_per_unit=20.0)  # given: used
    assert res["px_per_unit"] == 20.0
    r = roifile.roiread(tmp_path / "s.zip")[0]
    want = image_xy(sim, 0, 20.0)  # up to 10220 px: float32 keeps 24 bits
    assert np.all(np.abs(r.coordinates() - want) <= np.abs(want) * 2.0**-24)
    with pytest.raises(InputError, match="a .roi file holds one ROI and the input has 6"):
        export_file(h5, tmp_path / "s.roi", px_per_unit=1.0)
    with pytest.raises(InputError, match="--px-per-unit is for ImageJ ROI outputs"):
        export_file(h5, tmp_path / "s.csv", px_per_unit=1.0)
    with pytest.raises(InputError, match="outside the range ImageJ ROIs store"):
        export_file(h5, tmp_path / "big.zip", px_per_unit=1e6)


def roi(points, kind, **position):
    r = ImagejRoi.frompoints(np.asarray(points), **position)
    r.roitype = kind
    return r


def test_rois_made_with_roifile_read_as_interfaces(tmp_path):
    x = np.arange(10.0, 60.0, 5.0)
    y = 40 + np.sin(x / 7)
    rois = [
        roi(np.column_stack([x, y]), ROI_TYPE.POLYLINE, position=0),  # stack position 1
        roi(np.column_stack([x, y + 30]), ROI_TYPE.FREELINE, position=0),
        roi(np.column_stack([x, y]).round().astype(int), ROI_TYPE.POLYGON, t=2),  # hyperstack
        roi(np.column_stack([x, y]), ROI_TYPE.FREEHAND, z=4),
        roi(np.column_stack([x, y]).round().astype(int), ROI_TYPE.TRACED, position=6),
    ]
    roifile.roiwrite(tmp_path / "set.zip", rois, mode="w")
    cols = read_roi_points(tmp_path / "set.zip")
    n = x.size
    np.testing.assert_array_equal(cols["frame"], np.repeat([0, 0, 2, 4, 6], n))
    np.testing.assert_array_equal(cols["interface"], np.repeat([0, 1, 0, 0, 0], n))
    y32 = y.astype(np.float32).astype(np.float64)
    x32 = x.astype(np.float32).astype(np.float64)
    # line selections: as stored (pixel centres); area selections: minus half a pixel
    np.testing.assert_array_equal(cols["x"][:n], x32)
    np.testing.assert_array_equal(cols["y"][:n], y32)
    np.testing.assert_array_equal(cols["y"][n : 2 * n], (y + 30).astype(np.float32))
    np.testing.assert_array_equal(cols["y"][2 * n : 3 * n], np.round(y) - 0.5)
    np.testing.assert_array_equal(cols["x"][3 * n : 4 * n], x32 - 0.5)
    np.testing.assert_array_equal(cols["x"][4 * n :], x - 0.5)
    # through extract: five frames... along x (wider than tall), points stored (x, y)
    res = extract_points_files([tmp_path / "set.zip"], tmp_path / "o.h5")
    assert (res["frames"], res["interfaces"], res["points"], res["axis"]) == (4, 5, 5 * n, "x")
    data, meta = read_interfaces(tmp_path / "o.h5")
    np.testing.assert_array_equal(data.frame_label, [0, 2, 4, 6])
    assert data.orientation == "x" and meta.parameters["axis"] == "x"
    np.testing.assert_array_equal(data.points[:n], np.column_stack([x32, y32]))
    # a single .roi file: one interface on its frame
    rois[3].tofile(tmp_path / "one.roi")
    one = read_traced_points(tmp_path / "one.roi")
    assert one.layout == "imagej"
    np.testing.assert_array_equal(one.columns["frame"], np.full(n, 4.0))


def test_a_vertical_roi_keeps_orientation_y(tmp_path):
    yy = np.linspace(0.0, 80.0, 30)
    roifile.roiwrite(
        tmp_path / "v.zip", [roi(np.column_stack([20 + np.sin(yy), yy]), ROI_TYPE.POLYLINE)]
    )
    res = extract_points_files([tmp_path / "v.zip"], tmp_path / "v.h5")
    data, _ = read_interfaces(tmp_path / "v.h5")
    assert res["axis"] == data.orientation == "y"
    np.testing.assert_allclose(data.points[:, 0], yy, atol=1e-5)  # (y, x): y along


XY_TEXTS = {
    "upper.csv": "X,Y\n{rows}",
    "lower.csv": "x,y\n{rows}",
    "indexed.csv": " ,X,Y,Value\n{indexed}",
    "fiji.txt": "{tabs}",  # File > Save As > XY Coordinates: tab-separated, no header
}


@pytest.mark.parametrize("name", list(XY_TEXTS))
def test_fiji_xy_files_read_as_one_interface(tmp_path, name):
    x = np.linspace(0, 90, 12)
    y = 50 + 2 * np.cos(x / 9)
    pairs = list(zip(x.tolist(), y.tolist(), strict=True))
    text = XY_TEXTS[name].format(
        rows="".join(f"{a!r},{b!r}\n" for a, b in pairs),
        indexed="".join(f"{i + 1},{a!r},{b!r},7\n" for i, (a, b) in enumerate(pairs)),
        tabs="".join(f"{a!r}\t{b!r}\n" for a, b in pairs),
    )
    (tmp_path / name).write_text(text)
    t = read_traced_points(tmp_path / name)
    assert t.layout == "xy"
    np.testing.assert_array_equal(t.columns["x"], x)
    np.testing.assert_array_equal(t.columns["y"], y)
    np.testing.assert_array_equal(t.columns["frame"], 0)


def test_xy_files_are_frames_in_order_or_numbered_by_frames(tmp_path):
    paths = []
    for k in range(3):
        p = tmp_path / f"frame{k}.csv"
        p.write_text("X,Y\n" + "".join(f"{a},{10 + k + 0.1 * a}\n" for a in range(8)))
        paths.append(p)
    res = extract_points_files(paths, tmp_path / "a.h5")
    data, _ = read_interfaces(tmp_path / "a.h5")
    assert (res["frames"], res["axis"]) == (3, "x")
    np.testing.assert_array_equal(data.frame_label, [0, 1, 2])
    np.testing.assert_array_equal(data.points[8:16, 1], 11 + 0.1 * np.arange(8))
    extract_points_files(paths, tmp_path / "b.h5", frames=slice(10, None, 5))
    np.testing.assert_array_equal(read_interfaces(tmp_path / "b.h5")[0].frame_label, [10, 15, 20])
    with pytest.raises(InputError, match="numbers 2 frame"):
        extract_points_files(paths, tmp_path / "c.h5", frames=slice(0, 4, 2))


def test_bad_imagej_inputs_are_one_clean_line(tmp_path):
    oval = ImagejRoi()
    oval.roitype = ROI_TYPE.OVAL
    oval.left, oval.top, oval.right, oval.bottom = 1, 2, 30, 20
    oval.name = "cell 3"
    rect = ImagejRoi.frompoints([[0, 0], [9, 0], [9, 9], [0, 9]], name="box")
    rect.roitype = ROI_TYPE.RECT
    roifile.roiwrite(tmp_path / "oval.zip", [oval], mode="w")
    rect.tofile(tmp_path / "rect.roi")
    zipfile.ZipFile(tmp_path / "empty.zip", "w").close()
    (tmp_path / "notzip.zip").write_bytes(b"PK not really")
    (tmp_path / "noxy.csv").write_text("a,b,c\n1,2,3\n4,5,6\n")
    cases = {
        "oval.zip": "ROI 'cell 3' is an oval, not a line",
        "rect.roi": "ROI 'box' is a rectangle, not a line",
        "empty.zip": "no ROIs in this ROI set",
        "notzip.zip": "not a ZIP file",
        "noxy.csv": "missing column(s) frame, interface, y, x",
    }
    for name, match in cases.items():
        with pytest.raises(InputError) as e:
            read_traced_points(tmp_path / name)
        msg = str(e.value)
        assert "\n" not in msg and match in msg and name in msg, msg
    with pytest.raises(InputError, match="or X,Y for a Fiji XY file"):
        read_traced_points(tmp_path / "noxy.csv")
    roifile.roiwrite(
        tmp_path / "ok.zip", [roi([[0, 0], [1, 1], [2, 1], [3, 2]], ROI_TYPE.POLYLINE)], mode="w"
    )
    with pytest.raises(InputError, match="ImageJ ROI coordinates are pixels; --units um"):
        extract_points_files([tmp_path / "ok.zip"], tmp_path / "o.h5", units="um")
    with pytest.raises(InputError, match="--frames numbers Fiji XY files"):
        extract_points_files([tmp_path / "ok.zip"], tmp_path / "o.h5", frames=slice(0, 1))

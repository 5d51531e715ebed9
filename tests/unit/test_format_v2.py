"""Format version 2: every group of every file the package writes opens in xarray (through
h5netcdf) with named dimensions and coordinates and no warning; verdicts are string
datasets that read back as lists; the version 1 samples in tests/data/v1 still read, with
the values recorded when they were written."""

from __future__ import annotations

import gzip
import json
import shutil
import warnings
from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from interfacelab.cli.main import app
from interfacelab.data import InterfaceData, offsets_from_counts
from interfacelab.io import schema
from interfacelab.io.hdf5 import (
    SpectrumData,
    make_provenance,
    read_interfaces,
    read_meta,
    read_spectrum,
    summarize,
    write_interfaces,
    write_spectrum,
)
from interfacelab.io.trajectory import Checkpoint, TrajectoryWriter, read_snapshots

xr = pytest.importorskip("xarray")
pytest.importorskip("h5netcdf")

ROOT = Path(__file__).resolve().parents[2]
V1 = ROOT / "tests" / "data" / "v1"


def run(*args) -> dict:
    result = CliRunner().invoke(app, [str(a) for a in args] + ["--json"])
    assert result.exit_code == 0, (result.stdout, result.stderr)
    return json.loads(result.stdout)


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    """One file of every kind the package writes, tiny."""
    d = tmp_path_factory.mktemp("v2")
    f = {k: d / f"{k}.h5" for k in ("points", "spectrum", "window", "voronoi", "vertex")}
    f |= {k: d / f"{k}.h5" for k in ("bridge", "voronoi_interfaces")}
    run(
        "extract",
        ROOT / "samples" / "points.csv",
        "--period",
        "48",
        "--units",
        "cell",
        "-o",
        f["points"],
    )
    run("spectrum", f["points"], "-o", f["spectrum"])
    run("spectrum", f["points"], "-o", f["window"], "--window", "100")
    common = ("--steps", "30", "--save-every", "10", "--seed", "1", "--threads", "1")
    run("simulate", "voronoi", "-o", f["voronoi"], "--length", "6", *common)
    run("simulate", "vertex", "-o", f["vertex"], "--length", "4", *common)
    run("simulate", "bridge", "-o", f["bridge"], "--length", "16", "--samples", "20")
    run("extract", f["voronoi"], "-o", f["voronoi_interfaces"])
    return f


def groups(path: Path) -> list[str]:
    out = ["/"]
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: out.append(name) if isinstance(obj, h5py.Group) else None)
    return out


def open_group(path: Path, group: str):
    """The group as an xarray Dataset, loaded; any warning fails."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with xr.open_dataset(path, engine="h5netcdf", group=group) as ds:
            return ds.load()


KINDS = ("points", "spectrum", "window", "voronoi", "vertex", "bridge", "voronoi_interfaces")


@pytest.mark.parametrize("kind", KINDS)
def test_xarray_opens_every_group_with_named_dimensions(files, kind):
    path = files[kind]
    assert read_meta(path).format_version == schema.FORMAT_VERSION == 2
    seen = 0
    for group in groups(path):
        ds = open_group(path, group)
        assert not [d for d in ds.sizes if str(d).startswith("phony_dim")], (group, ds.sizes)
        with h5py.File(path, "r") as f:
            g = f[group]
            names = {
                k
                for k, v in g.items()
                if isinstance(v, h5py.Dataset)
                and "not a netCDF variable" not in str(v.attrs.get("NAME", b""))
            }
            for k in names:  # every dataset of the group reads, with its shape
                assert ds[k].shape == g[k].shape, (group, k)
                seen += 1
    assert seen >= 7


def test_spectrum_group_has_q_as_coordinate_of_mode(files):
    ds = open_group(files["spectrum"], "spectrum")
    s = read_spectrum(files["spectrum"])
    assert ds["hk2"].dims == ("row", "mode")
    assert "q" in ds.coords and ds["q"].dims == ("mode",)
    assert {"frame", "interface", "time"} <= set(ds.coords)
    np.testing.assert_array_equal(ds["q"].values, s.q)
    np.testing.assert_array_equal(ds["hk2_mean"].values, s.hk2_mean)
    assert ds.sizes["mode"] == 24 and ds.sizes["row"] == 48
    assert ds["tau_int"].dims == ("mode",)
    # the verdicts are a string variable along mode, read back as a list by the package
    assert ds["verdicts"].dims == ("mode",)
    assert list(ds["verdicts"].values) == s.attrs["verdicts"] == ["short"] * 24
    assert "verdicts" not in ds.attrs
    # selecting by q works as with any xarray coordinate
    k3 = ds["hk2_mean"].swap_dims(mode="q").sel(q=s.q[2])
    assert float(k3) == s.hk2_mean[2]
    w = open_group(files["window"], "spectrum")
    assert w["window_hk2"].dims == ("window", "mode")
    assert {"window_start", "window_end", "window_time", "q"} <= set(w.coords)
    assert w.sizes["window"] == read_spectrum(files["window"]).extra["window_hk2"].shape[0]


def test_interfaces_group_dimensions(files):
    ds = open_group(files["points"], "interfaces")
    data, _ = read_interfaces(files["points"])
    assert ds["points"].dims == ("point", "yx")
    assert list(ds["yx"].values) == ["y", "x"]
    assert ds["period"].dims == ("polyline",) and ds["offsets"].dims == ("polyline_edge",)
    assert ds["frame_label"].dims == ("frame_label",) and "time" in ds.coords
    np.testing.assert_array_equal(ds["time"].values, data.time)
    np.testing.assert_array_equal(ds["points"].values, data.points)
    fd = open_group(files["voronoi_interfaces"], "interfaces/frame_data")
    assert fd["width"].dims == ("frame_label", "interface_number")
    assert fd.sizes["frame_label"] == 4


def test_snapshot_groups_dimensions(files):
    for kind, main, n in (("voronoi", "positions", 36), ("vertex", "vertices", 32)):
        ds = open_group(files[kind], "snapshots")
        snaps = read_snapshots(files[kind])
        assert ds[main].dims == ("frame", "vertex" if kind == "vertex" else "cell", "xy")
        assert ds.sizes["frame"] == 4 and ds[main].shape[1] == n
        assert {"time", "step", "types", "xy"} <= set(ds.coords)
        np.testing.assert_array_equal(ds["time"].values, snaps.series["time"])
        np.testing.assert_array_equal(ds[main].values, snaps.positions)
        ck = open_group(files[kind], "checkpoint/slot0")
        assert ck[main].dims[1] == "xy" and ck["velocities"].dims == ck[main].dims
    vertex = open_group(files["vertex"], "snapshots")
    assert vertex["cell_vertices"].dims == ("frame", "cell", "corner")
    ck = open_group(files["vertex"], "checkpoint")
    assert list(ck["counter"].values) == ["step", "n_flips", "n_rebuilds", "n_t1", "n_frames"]


def test_streamed_file_keeps_its_frame_dimension_through_swmr_and_resume(tmp_path):
    path = tmp_path / "t.h5"
    w = TrajectoryWriter.create(
        path,
        types=np.array([0, 0, 1, 1]),
        box=2.0,
        frame_arrays={"positions": ((4, 2), np.float64)},
        checkpoint_arrays={"positions": ((4, 2), np.float64), "velocities": ((4, 2), np.float64)},
        attrs={"model": "voronoi"},
        parameters={"model": "voronoi"},
        provenance=make_provenance("test"),
    )
    w.start()
    assert w.swmr  # the scales were made before streaming began
    pos = np.arange(8.0).reshape(4, 2)
    for i in range(3):
        w.append_frame({"positions": pos + i}, {"time": 0.5 * i, "step": 10 * i})
        if i < 2:  # the third frame has no checkpoint: a resumed run drops it
            w.write_checkpoint(
                Checkpoint(
                    arrays={"positions": pos + i, "velocities": 0 * pos},
                    time=0.5 * i,
                    xi=0.0,
                    eta=0.0,
                    step=10 * i,
                    n_frames=i + 1,
                )
            )
    w.close()
    with h5py.File(path, "r") as f:
        assert f["snapshots/frame"].shape == (3,)
    ds = open_group(path, "snapshots")
    assert ds.sizes["frame"] == 3
    w, ck, _ = TrajectoryWriter.resume(path)
    assert ck.n_frames == 2
    w.start()
    w.append_frame({"positions": pos + 7}, {"time": 9.0, "step": 90})
    w.write_checkpoint(
        Checkpoint(
            arrays={"positions": pos + 7, "velocities": 0 * pos},
            time=9.0,
            xi=0.0,
            eta=0.0,
            step=90,
            n_frames=3,
        )
    )
    w.close()
    ds = open_group(path, "snapshots")
    np.testing.assert_array_equal(ds["time"].values, [0.0, 0.5, 9.0])
    np.testing.assert_array_equal(ds["positions"].values[2], pos + 7)
    assert read_snapshots(path).positions.shape == (3, 4, 2)


def test_verdicts_and_warnings_round_trip_as_string_datasets(tmp_path):
    q = np.array([0.5, 1.0, 1.5])
    spec = SpectrumData(
        q=q,
        hk2=np.ones((2, 3)),
        w2=np.ones(2),
        frame=np.arange(2),
        interface=np.zeros(2, int),
        time=np.arange(2.0),
        hk2_mean=np.ones(3),
        hk2_err=np.full(3, 0.1),
        attrs={
            "n_points": 6,
            "length": 12.0,
            "periodic": True,
            "detrend": "none",
            "units": "cell",
            "method": "pchip+fft",
            "normalisation": schema.NORMALISATION,
            "n_interfaces": 2,
            "t_min": float("nan"),
            "w2_mean": 1.0,
            "w2_err": 0.0,
            "verdicts": ["ok", "drift", "short"],
            "warnings": ["a ü warning", "another"],
            "frames_left_out": [3, 4],
            "no_notes": [],
        },
    )
    path = write_spectrum(tmp_path / "s.h5", spec)
    back = read_spectrum(path)
    assert back.attrs["verdicts"] == ["ok", "drift", "short"]
    assert back.attrs["warnings"] == ["a ü warning", "another"]
    assert back.attrs["frames_left_out"] == [3, 4] and back.attrs["no_notes"] == []
    with h5py.File(path, "r") as f:
        g = f["spectrum"]
        assert "verdicts" not in g.attrs and h5py.check_string_dtype(g["verdicts"].dtype)
        assert g["verdicts"].dims[0][0].name == "/spectrum/mode"
    ds = open_group(path, "spectrum")
    assert list(ds["warnings"].values) == ["a ü warning", "another"]
    assert ds["warnings"].dims == ("warning",) and ds.sizes["no_notes_item"] == 0
    assert summarize(path)["spectrum"]["verdicts"] == ["ok", "drift", "short"]


# --------------------------------------------------------------------------- version 1


@pytest.fixture(scope="module")
def v1(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("v1")
    for gz in V1.glob("*.h5.gz"):
        with gzip.open(gz, "rb") as src, open(d / gz.name.removesuffix(".gz"), "wb") as dst:
            shutil.copyfileobj(src, dst)
    return d


def test_v1_interfaces_read_as_recorded(v1):
    for name, points, n_poly, n_frames, time in (
        ("interfaces_points.h5", 110593.04508, 12, 6, 1500.0),
        ("interfaces_voronoi.h5", 457.54670817306703, 8, 4, 0.6),
        ("bridge.h5", 2486.5967178701767, 20, 20, 190.0),
    ):
        data, meta = read_interfaces(v1 / name)
        assert meta.format_version == 1
        assert data.points.sum() == pytest.approx(points, rel=1e-14)
        assert (data.n_polylines, data.n_frames) == (n_poly, n_frames)
        assert data.time.sum() == pytest.approx(time, rel=1e-14)
    data, _ = read_interfaces(v1 / "interfaces_voronoi.h5")
    assert np.nansum(data.frame_data["width"]) == pytest.approx(0.578824140422507, rel=1e-14)
    assert data.extra["profile"] == "first-crossing" and data.extra["n_failed_frames"] == 0


def test_v1_spectrum_reads_verdicts_as_a_list(v1):
    for name in ("spectrum_points.h5", "spectrum_window.h5"):
        s = read_spectrum(v1 / name)
        assert s.meta.format_version == 1
        assert s.q.sum() == pytest.approx(39.269908169872416, rel=1e-14)
        assert s.hk2.sum() == pytest.approx(43.85365278874211, rel=1e-14)
        assert s.hk2_err.sum() == pytest.approx(0.1538390329891424, rel=1e-14)
        assert s.extra["tau_int"].sum() == pytest.approx(1330.4421719261795, rel=1e-14)
        assert s.attrs["verdicts"] == ["short"] * 24  # JSON text in the v1 file
        assert s.attrs["equilibrated"] is False and s.attrs["stationary_from"] == 300.0
    s = read_spectrum(v1 / "spectrum_window.h5")
    assert s.extra["window_hk2"].sum() == pytest.approx(21.92682639437105, rel=1e-14)


def test_v1_snapshots_read_and_resume(v1, tmp_path):
    for name, total, n_t1 in (
        ("voronoi.h5", 881.1786341388905, 0),
        ("vertex.h5", 515.9598477580402, 9),
    ):
        s = read_snapshots(v1 / name)
        assert s.positions.shape[0] == 4
        assert s.positions.sum() == pytest.approx(total, rel=1e-14)
        assert s.series["time"].sum() == pytest.approx(0.6, rel=1e-14)
        assert int(s.series["n_t1"].sum()) == n_t1
    assert int(read_snapshots(v1 / "vertex.h5").arrays["cell_vertices"].sum()) == 4800
    # a version 1 run can be continued: its frames grow as before, without scales
    path = tmp_path / "voronoi.h5"
    shutil.copy(v1 / "voronoi.h5", path)
    res = run(
        "simulate",
        "voronoi",
        "-o",
        path,
        "--length",
        "6",
        "--steps",
        "40",
        "--save-every",
        "10",
        "--seed",
        "1",
        "--threads",
        "1",
        "--resume",
    )
    assert res["frames"] == 5
    s = read_snapshots(path)
    assert s.positions.shape == (5, 36, 2) and read_meta(path).format_version == 1
    assert s.positions[:4].sum() == pytest.approx(881.1786341388905, rel=1e-14)


def test_v1_files_in_info_and_spectrum(v1, tmp_path):
    info = run("info", v1 / "spectrum_points.h5")
    assert info["format_version"] == 1
    assert info["spectrum"]["modes"] == 24 and info["spectrum"]["verdicts"] == ["short"] * 24
    info = run("info", v1 / "vertex.h5")
    assert info["frames"] == 4 and info["snapshots"]["steps"] == [0, 30]
    out = tmp_path / "s.h5"
    res = run("spectrum", v1 / "interfaces_points.h5", "-o", out)
    assert sum(res["hk2"]) == pytest.approx(0.9344012323447173, rel=1e-12)
    assert res["w2"] == pytest.approx(1.8651491603582715, rel=1e-12)
    assert read_meta(out).format_version == 2  # what is written is version 2
    assert open_group(out, "spectrum").sizes["mode"] == 24


def test_v1_and_v2_spectra_of_the_same_run_fit_alike(v1, files):
    # spectrum_points.h5 (v1) and files["spectrum"] (v2) are both `spectrum` of samples/points.csv
    old = run("fit", "cwt", v1 / "spectrum_points.h5")
    new = run("fit", "cwt", files["spectrum"])
    assert old["kt_over_gamma_eff"] == pytest.approx(0.4843503605130529, rel=1e-12)
    for key in ("kt_over_gamma_eff", "kt_over_gamma_eff_err", "chi2_reduced", "n_modes"):
        assert new[key] == old[key], key
    assert new["warnings"] == old["warnings"]


def test_frame_data_of_images_and_empty_interfaces_open_in_xarray(tmp_path):
    frames = 3
    data = InterfaceData(
        points=np.c_[np.tile(np.arange(5.0), 2), np.ones(10)],
        offsets=offsets_from_counts(np.array([5, 5])),
        frame=np.array([0, 2]),
        interface=np.array([0, 0]),
        period=np.full(2, np.nan),
        time=np.arange(3.0),
        frame_label=np.array([4, 5, 6]),
        extra={"labels": ["a", "b"]},
        frame_data={  # as extract writes for microscopy (docs/format.md)
            "found": np.array([True, False, True]),
            "length": np.ones((frames, 1)),
            "class_fraction": np.full((frames, 3), 1 / 3),
            "threshold": np.ones((frames, 2)),
        },
    )
    path = write_interfaces(tmp_path / "i.h5", data)
    back, _ = read_interfaces(path)
    assert back.extra == {"labels": ["a", "b"]}
    np.testing.assert_array_equal(back.frame_data["found"], [True, False, True])
    fd = open_group(path, "interfaces/frame_data")
    assert fd["class_fraction"].dims == ("frame_label", "class")
    assert fd["threshold"].dims == ("frame_label", "signal")
    assert fd["length"].dims == ("frame_label", "interface_number")
    assert fd["found"].dtype == bool
    g = open_group(path, "interfaces")
    assert list(g["class"].values) == ["empty", "A", "B"]
    assert list(g["labels"].values) == ["a", "b"]
    empty = replace(
        data,
        points=np.zeros((0, 2)),
        offsets=np.array([0]),
        frame=np.zeros(0, np.int64),
        interface=np.zeros(0, np.int64),
        period=np.zeros(0),
        extra={},
        frame_data={},
    )
    path = write_interfaces(tmp_path / "e.h5", empty)
    sizes = open_group(path, "interfaces").sizes
    assert (sizes["point"], sizes["polyline"], sizes["frame_label"]) == (0, 0, 3)

"""extract from traced points and export back: formats and the exact round trip."""

from __future__ import annotations

import numpy as np

from interfacelab.io.hdf5 import read_interfaces
from tests.conftest import sine_rows, write_points_csv


def test_extract_csv_round_trip_is_exact(cli, tmp_path):
    rng = np.random.default_rng(1)
    rows = []
    for f in (3, 7):  # non-consecutive frame numbers are kept
        for i in (0, 1):
            for _ in range(9):
                rows.append((f, i, 10.0 * f + 0.25, rng.uniform(0, 20), rng.normal(5, 2)))
    src = write_points_csv(
        tmp_path / "p.csv",
        [(r[0], r[1], repr(r[3]), repr(r[4]), r[2]) for r in rows],
        header="frame,interface,y,x,time",
    )
    res = cli.json("extract", src, "-o", tmp_path / "i.h5", "--units", "um")
    assert (res["frames"], res["interfaces"], res["points"], res["units"]) == (2, 4, 36, "um")
    data, meta = read_interfaces(tmp_path / "i.h5")
    np.testing.assert_array_equal(data.frame_label, [3, 7])
    np.testing.assert_array_equal(data.time, [30.25, 70.25])
    assert np.all(np.isnan(data.period))
    cli("export", tmp_path / "i.h5", "-o", tmp_path / "back.csv")
    lines = (tmp_path / "back.csv").read_text().splitlines()
    assert lines[0] == "frame,interface,time,y,x"
    back = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    want = np.array([(r[0], r[1], r[2], r[3], r[4]) for r in rows])
    np.testing.assert_array_equal(back, want)  # exact, to the last bit
    assert "extract" in meta.provenance["command_line"]


def test_extract_periodic_and_npy_npz(cli, tmp_path):
    rows = np.array(sine_rows(frames=2, interfaces=2, n=12, length=12.0), dtype=float)
    np.save(tmp_path / "p.npy", rows)
    np.savez(tmp_path / "p.npz", frame=rows[:, 0], interface=rows[:, 1], y=rows[:, 2], x=rows[:, 3])
    a = cli.json("extract", tmp_path / "p.npy", "--period", "12", "-o", tmp_path / "a.h5")
    b = cli.json("extract", tmp_path / "p.npz", "--period", "12", "-o", tmp_path / "b.h5")
    assert a["interfaces"] == b["interfaces"] == 4 and a["periodic"]
    da, _ = read_interfaces(tmp_path / "a.h5")
    db, _ = read_interfaces(tmp_path / "b.h5")
    np.testing.assert_array_equal(da.points, db.points)
    np.testing.assert_array_equal(da.period, np.full(4, 12.0))
    assert da.time_units == "frame"


def test_several_inputs_are_joined_by_frame(cli, tmp_path):
    a = write_points_csv(tmp_path / "a.csv", sine_rows(frames=1))
    rows_b = [(2, *r[1:]) for r in sine_rows(frames=1)]
    b = write_points_csv(tmp_path / "b.csv", rows_b)
    res = cli.json("extract", a, b, "-o", tmp_path / "j.h5")
    assert res["frames"] == 2 and res["interfaces"] == 4
    cli.fails("extract", a, a, "-o", tmp_path / "k.h5", match="frame 0 appears in more than one")
    assert not (tmp_path / "k.h5").exists()


def test_info_summarises(cli, tmp_path):
    src = write_points_csv(
        tmp_path / "p.csv", sine_rows(frames=3, time=True), header="frame,interface,y,x,time"
    )
    cli("extract", src, "--period", "16", "-o", tmp_path / "i.h5")
    info = cli.json("info", tmp_path / "i.h5")
    assert info["format_version"] == 2
    assert info["frames"] == 3
    assert "interfaces" in info["groups"]
    assert info["interfaces"]["polylines"] == 6
    text = cli("info", tmp_path / "i.h5").stdout
    assert "interfacelab format 2" in text and "6 polylines" in text

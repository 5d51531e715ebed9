"""``interfacelab extract traj.gsd`` and ``export SIM.h5 -o traj.gsd`` end to end
(docs/gsd.md): the worked example on samples/make_sample_gsd.py, the exact round trip of
our own snapshots, and one clean line for each bad input."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from tests.conftest import ROOT

gsd_hoomd = pytest.importorskip("gsd.hoomd")


def _sample(path):
    spec = importlib.util.spec_from_file_location(
        "make_sample_gsd", ROOT / "samples" / "make_sample_gsd.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mod.main(path)
    return mod


def test_sample_gsd_worked_example(cli, tmp_path):
    """docs/gsd.md: both interfaces of every frame, in cell units, close to h(y)."""
    from interfacelab.io.hdf5 import read_interfaces

    traj = tmp_path / "sample_traj.gsd"
    mod = _sample(traj)
    out = tmp_path / "gsd_interfaces.h5"
    lines = cli("extract", traj, "--types", "0,1", "-o", out).stdout.splitlines()
    assert lines[0].startswith(f"wrote {out}: 5 frames, 10 interfaces (periodic, L = 20)")
    assert lines[1] == ("lengths in cell units: 1 cell = 1.2 GSD length units (sqrt(box area / N))")
    assert lines[2] == "time: the GSD step (the file records no time)"
    data, _ = read_interfaces(out)
    assert data.units == "cell" and data.time_units == "step"
    np.testing.assert_array_equal(data.time, [0, 1000, 2000, 3000, 4000])
    box, s = mod.SIDE * mod.SPACING, mod.SPACING
    resid = []
    for i in range(data.n_polylines):
        p = data.points[data.offsets[i] : data.offsets[i + 1]] * s
        h = mod.interface(p[:, 0] - box / 2, int(data.frame_label[data.frame[i]]), box)
        want = h if data.interface[i] == 0 else h + box / 2  # type A on +x of interface 0
        resid.append((np.mod(p[:, 1] - want + box / 2, box) - box / 2) / s)
    r = np.concatenate(resid)
    rms = float(np.sqrt(np.mean(r**2)))
    assert 0.3 < rms < 0.5 and np.abs(r).max() < 1.0  # measured 0.39 cell, max 0.87
    # the same types by name (the file's particles/types are A and B)
    named = tmp_path / "named.h5"
    cli("extract", traj, "--types", "A,B", "-o", named)
    again, _ = read_interfaces(named)
    np.testing.assert_array_equal(again.points, data.points)


def test_export_then_extract_equals_extract(cli, tmp_path):
    from interfacelab.io.hdf5 import read_interfaces

    sim = tmp_path / "sim.h5"
    cli("simulate", "voronoi", "--length", "6", "--steps", "20", "--save-every", "10",
        "--seed", "4", "-o", sim)  # fmt: skip
    line = cli("export", sim, "-o", tmp_path / "traj.gsd").stdout
    assert (
        line == f"wrote {tmp_path / 'traj.gsd'}: 3 frames of 36 cells (voronoi snapshots as GSD)\n"
    )
    res = cli.json("extract", tmp_path / "traj.gsd", "-o", tmp_path / "b.h5")
    assert res["types"] == ["A", "B"] and res["time_units"] == "tau" and res["period"] == 6.0
    cli("extract", sim, "-o", tmp_path / "a.h5")
    a, _ = read_interfaces(tmp_path / "a.h5")
    b, _ = read_interfaces(tmp_path / "b.h5")
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.time, b.time)
    np.testing.assert_array_equal(a.frame_label, b.frame_label)


def test_bad_gsd_inputs_end_in_one_line(cli, tmp_path):
    text = tmp_path / "text.gsd"
    text.write_text("not a gsd file\n")
    out = tmp_path / "out.h5"
    cli.fails("extract", text, "-o", out, match="text.gsd: not a readable HOOMD GSD file")
    traj = tmp_path / "sample.gsd"
    _sample(traj)
    cli.fails("extract", traj, "--types", "0,2", "-o", out,
              match="has no particle type 2; its types are 0 (A), 1 (B)")  # fmt: skip
    cli.fails("extract", traj, "--types", "1,1", "-o", out, match="two different types")
    cli.fails("extract", traj, "--period", "5", "-o", out, match="--period is for traced points")
    cli.fails("extract", traj, traj, "-o", out, match="one GSD trajectory at a time")
    with gsd_hoomd.open(str(traj), "r") as t:
        fr = t[0]
    fr.configuration.dimensions = 3
    fr.configuration.box = [24, 24, 24, 0, 0, 0]
    with gsd_hoomd.open(str(tmp_path / "box3d.gsd"), "w") as t:
        t.append(fr)
    cli.fails("extract", tmp_path / "box3d.gsd", "-o", out, match="has a 3-D box")
    cli.fails("export", traj, "-o", tmp_path / "x.gsd", match="sample.gsd: not an HDF5 file")
    assert not out.exists() and not (tmp_path / "x.gsd").exists()


def test_cellgpu_netcdf_through_the_cli(cli, tmp_path):
    from tests.unit.test_gsd import write_cellgpu

    g = (np.arange(6) + 0.5) * 2.0  # 6 x 6 jittered lattice in a box of side 12: 2 units/cell
    x, y = (a.ravel() for a in np.meshgrid(g, g))
    rng = np.random.default_rng(1)
    pos = np.column_stack([x, y]) + rng.uniform(-0.2, 0.2, (36, 2))
    types = (pos[:, 0] >= 6.0).astype(np.int32)
    write_cellgpu(tmp_path / "run.nc", np.stack([pos, pos]), types, 12.0, [0.0, 5.0])
    out = tmp_path / "nc.h5"
    lines = cli("extract", tmp_path / "run.nc", "-o", out).stdout.splitlines()
    assert lines[0].startswith(f"wrote {out}: 2 frames, 4 interfaces (periodic, L = 6)")
    assert lines[1] == (
        "lengths in cell units: 1 cell = 2 cellGPU length units (sqrt(box area / N))"
    )
    cli.fails("extract", tmp_path / "run.nc", "--types", "0,1", "-o", out,
              match="--types is for label images")  # fmt: skip

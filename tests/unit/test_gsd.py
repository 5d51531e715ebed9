"""GSD trajectories in and out (docs/gsd.md): the same seeds as an interfacelab snapshot
file and as a GSD frame give identical interfaces; export -> GSD -> extract is exact;
files of other shapes end in one line."""

from __future__ import annotations

import shutil

import h5py
import numpy as np
import pytest

gsd_hoomd = pytest.importorskip("gsd.hoomd")

from interfacelab.errors import InputError  # noqa: E402
from interfacelab.io.hdf5 import read_interfaces  # noqa: E402
from interfacelab.workflows.extract import (  # noqa: E402
    extract_cellgpu_file,
    extract_gsd_file,
    extract_snapshot_file,
    input_kind,
)
from interfacelab.workflows.files import export_file  # noqa: E402
from interfacelab.workflows.simulate import (  # noqa: E402
    simulate_vertex_file,
    simulate_voronoi_file,
)

RUN = dict(length=6, steps=40, save_every=20, seed=2, progress=False)
L = 6.0  # N = 36 cells of unit area


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("gsd_runs")
    simulate_voronoi_file(d / "voronoi.h5", **RUN)
    simulate_vertex_file(d / "vertex.h5", **RUN)
    return d


def write_frames(path, positions, typeid, box, *, types=("A", "B"), dimensions=2, steps=None):
    """A GSD file as another simulator would write it: centred box, float32 positions."""
    with gsd_hoomd.open(str(path), "w") as out:
        for f, pos in enumerate(positions):
            fr = gsd_hoomd.Frame()
            fr.configuration.step = int(steps[f]) if steps is not None else 1000 * f
            fr.configuration.box = box
            fr.configuration.dimensions = dimensions
            fr.particles.N = pos.shape[0]
            fr.particles.types = list(types)
            fr.particles.typeid = np.asarray(typeid, dtype=np.uint32)
            z = np.zeros((pos.shape[0], 1))
            fr.particles.position = np.hstack([pos, z]).astype(np.float32)
            out.append(fr)


def interfaces(path):
    data, _ = read_interfaces(path)
    return data


def assert_same_interfaces(a, b, *, time=True):
    for name in ("points", "offsets", "frame", "interface", "period", "frame_label"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    if time:
        np.testing.assert_array_equal(a.time, b.time)
    assert a.frame_data.keys() == b.frame_data.keys()
    for k in a.frame_data:
        np.testing.assert_array_equal(a.frame_data[k], b.frame_data[k], err_msg=k)
    assert a.units == b.units == "cell"


def quantized_copy(runs, tmp_path):
    """The Voronoi run with its positions on a 2^-20 grid in [0, L): exact in float32,
    also after the -L/2 shift of a centred box."""
    sim = tmp_path / "sim.h5"
    shutil.copy(runs / "voronoi.h5", sim)
    with h5py.File(sim, "r+") as f:
        pos = f["snapshots/positions"][...]
        q = np.round(np.mod(pos, L) * 2.0**20) / 2.0**20
        q[q >= L] -= L
        f["snapshots/positions"][...] = q
        types = f["snapshots/types"][...]
        steps = f["snapshots/step"][...]
    return sim, q, types, steps


def test_input_kind():
    assert input_kind(["traj.gsd"]) == "gsd"
    assert input_kind(["TRAJ.GSD"]) == "gsd"
    with pytest.raises(InputError, match="one GSD trajectory at a time"):
        input_kind(["a.gsd", "b.gsd"])


def test_same_seeds_as_snapshot_and_as_gsd_frame(runs, tmp_path):
    sim, q, types, steps = quantized_copy(runs, tmp_path)
    traj = tmp_path / "other.gsd"
    write_frames(traj, q - L / 2, types, [L, L, 0, 0, 0, 0], steps=steps)
    extract_snapshot_file(sim, tmp_path / "a.h5")
    res = extract_gsd_file(traj, tmp_path / "b.h5")
    a, b = interfaces(tmp_path / "a.h5"), interfaces(tmp_path / "b.h5")
    assert_same_interfaces(a, b, time=False)  # bitwise: the shift is exact here
    np.testing.assert_array_equal(b.time, steps.astype(float))  # no time in the file
    assert res["time_units"] == "step" and b.time_units == "step"
    assert res["length_per_cell"] == 1.0 and res["types"] == ["A", "B"]
    assert a.n_frames == 3 and a.n_polylines == 6

    # A box of side 2L (density 1/4): lengths rescaled by sqrt(box area / N) = 2 exactly.
    write_frames(tmp_path / "big.gsd", 2 * (q - L / 2), types, [2 * L, 2 * L, 0, 0, 0, 0])
    res = extract_gsd_file(tmp_path / "big.gsd", tmp_path / "c.h5")
    assert res["length_per_cell"] == 2.0 and res["period"] == L
    np.testing.assert_array_equal(interfaces(tmp_path / "c.h5").points, a.points)


def test_float32_positions_cost_float32_round_off(runs, tmp_path):
    """Positions that float32 cannot hold move the traced vertices by float32 round-off."""
    sim = runs / "voronoi.h5"
    with h5py.File(sim, "r") as f:
        pos, types = f["snapshots/positions"][...], f["snapshots/types"][...]
    write_frames(tmp_path / "f32.gsd", np.mod(pos, L) - L / 2, types, [L, L, 0, 0, 0, 0])
    extract_snapshot_file(sim, tmp_path / "a.h5")
    extract_gsd_file(tmp_path / "f32.gsd", tmp_path / "b.h5")
    a, b = interfaces(tmp_path / "a.h5"), interfaces(tmp_path / "b.h5")
    np.testing.assert_array_equal(a.offsets, b.offsets)  # the same tessellation
    err = float(np.max(np.abs(a.points - b.points)))
    assert 0 < err < 1e-5  # measured 2.7e-7 (positions moved by up to 3.5e-7)


@pytest.mark.parametrize("model", ["voronoi", "vertex"])
def test_export_gsd_extract_round_trips_exactly(runs, tmp_path, model):
    sim = runs / f"{model}.h5"
    res = export_file(sim, tmp_path / "traj.gsd")
    assert res == {
        "output": str(tmp_path / "traj.gsd"),
        "kind": "gsd",
        "rows": 3,
        "frames": 3,
        "particles": 36,
        "model": model,
    }
    extract_snapshot_file(sim, tmp_path / "a.h5")
    out = extract_gsd_file(tmp_path / "traj.gsd", tmp_path / "b.h5", types=("A", "B"))
    assert out["network"] is (model == "vertex")
    assert out["time_units"] == "tau"
    a, b = interfaces(tmp_path / "a.h5"), interfaces(tmp_path / "b.h5")
    assert_same_interfaces(a, b)
    assert a.time_units == b.time_units == "tau"
    with h5py.File(tmp_path / "b.h5") as f:
        params = dict(f["parameters"].attrs)
        assert params["source"] == "gsd" and params["kt"] == 0.005 and params["seed"] == 2


def test_vertex_export_holds_what_the_docs_say(runs, tmp_path):
    sim = runs / "vertex.h5"
    export_file(sim, tmp_path / "v.gsd")
    with h5py.File(sim) as f:
        verts = f["snapshots/vertices"][...]
        cv = f["snapshots/cell_vertices"][...]
        cc = f["snapshots/cell_counts"][...]
        types = f["snapshots/types"][...]
        steps = f["snapshots/step"][...]
        time = f["snapshots/time"][...]
    with gsd_hoomd.open(str(tmp_path / "v.gsd"), "r") as traj:
        assert len(traj) == 3
        for k, fr in enumerate(traj):
            assert fr.configuration.dimensions == 2
            np.testing.assert_array_equal(fr.configuration.box, [L, L, 0, 0, 0, 0])
            assert fr.configuration.step == steps[k]
            assert fr.particles.N == 36 and fr.particles.types == ["A", "B"]
            np.testing.assert_array_equal(fr.particles.typeid, types)
            pos = fr.particles.position
            assert pos.dtype == np.float32 and np.all(pos[:, 2] == 0)
            assert np.all(pos[:, :2] >= -L / 2) and np.all(pos[:, :2] < L / 2)
            exact = fr.log["particles/interfacelab/position"]
            d = np.mod(exact, L) - L / 2 - pos[:, :2]
            assert np.max(np.abs(d - L * np.round(d / L))) < 1e-6
            area = fr.log["particles/interfacelab/area"]
            assert area.shape == (36,) and abs(area.sum() - L * L) < 1e-9
            np.testing.assert_allclose(fr.particles.diameter, 2 * np.sqrt(area / np.pi), 1e-6)
            np.testing.assert_array_equal(fr.log["interfacelab/vertices"], verts[k])
            np.testing.assert_array_equal(fr.log["interfacelab/cell_vertices"], cv[k])
            np.testing.assert_array_equal(fr.log["interfacelab/cell_counts"], cc[k])
            assert fr.log["interfacelab/time"].tolist() == [time[k]]


def test_types_by_id_or_name_and_swapped(runs, tmp_path):
    sim, q, types, _ = quantized_copy(runs, tmp_path)
    write_frames(tmp_path / "t.gsd", q - L / 2, types, [L, L, 0, 0, 0, 0], types=("X", "Y"))
    extract_gsd_file(tmp_path / "t.gsd", tmp_path / "a.h5", types=(0, 1))
    extract_gsd_file(tmp_path / "t.gsd", tmp_path / "b.h5", types=("X", "Y"))
    res = extract_gsd_file(tmp_path / "t.gsd", tmp_path / "c.h5", types=(1, 0))
    assert res["types"] == ["Y", "X"]
    a, b, c = (interfaces(tmp_path / f"{k}.h5") for k in "abc")
    np.testing.assert_array_equal(a.points, b.points)
    # Swapped types: the interface with type 0 on its +x side is now the other one.
    for f in range(a.n_frames):
        for k in (0, 1):
            pa = a.points[a.offsets[2 * f + k] : a.offsets[2 * f + k + 1]]
            pc = c.points[c.offsets[2 * f + 1 - k] : c.offsets[2 * f + 2 - k]]
            np.testing.assert_allclose(pa[:, 0], pc[:, 0], rtol=0, atol=1e-12)
            d = pa[:, 1] - pc[:, 1]
            np.testing.assert_allclose(d, L * np.round(d / L), atol=1e-12)


@pytest.mark.parametrize(
    ("box", "dimensions", "types", "typeid", "chosen", "match"),
    [
        (
            [L, L, 0, 0, 0, 0],
            2,
            ("A", "B"),
            None,
            (0, 2),
            "has no particle type 2; its types are 0 (A), 1 (B)",
        ),
        ([L, L, 0, 0, 0, 0], 2, ("A", "B"), None, ("A", "C"), "has no particle type 'C'"),
        (
            [L, L, 0, 0, 0, 0],
            2,
            ("A", "B"),
            0,
            (0, 1),
            "no particle of type 1 (B) in the frames read",
        ),
        ([L, L, 0, 0, 0, 0], 2, ("A", "B", "C"), 2, (0, 1), "particle(s) of type 2 (C) besides"),
        (
            [L, L, L, 0, 0, 0],
            3,
            ("A", "B"),
            None,
            (0, 1),
            "has a 3-D box (configuration/dimensions = 3)",
        ),
        ([L, L, 0, 0.1, 0, 0], 2, ("A", "B"), None, (0, 1), "has a tilted box (xy = 0.1"),
        ([L, 7.0, 0, 0, 0, 0], 2, ("A", "B"), None, (0, 1), "rectangular box (Lx = 6, Ly = 7)"),
    ],
)
def test_bad_gsd_files_end_in_one_line(
    runs, tmp_path, box, dimensions, types, typeid, chosen, match
):
    _, q, t, _ = quantized_copy(runs, tmp_path)
    if typeid == 0:
        t = np.zeros_like(t)
    elif typeid == 2:
        t = t.copy()
        t[:3] = 2
    path = tmp_path / "bad.gsd"
    write_frames(path, q - L / 2, t, box, types=types, dimensions=dimensions)
    with pytest.raises(InputError) as exc:
        extract_gsd_file(path, tmp_path / "out.h5", types=chosen)
    msg = str(exc.value)
    assert match in msg and "\n" not in msg and msg.startswith(str(path)), msg
    assert not (tmp_path / "out.h5").exists()


def test_not_a_gsd_file(tmp_path):
    path = tmp_path / "text.gsd"
    path.write_text("frame,interface,y,x\n")
    with pytest.raises(InputError, match=r"text.gsd: not a readable HOOMD GSD file"):
        extract_gsd_file(path, tmp_path / "out.h5")
    with pytest.raises(InputError, match="no such file"):
        extract_gsd_file(tmp_path / "missing.gsd", tmp_path / "out.h5")


def test_export_refuses_files_without_snapshots(runs, tmp_path):
    extract_snapshot_file(runs / "voronoi.h5", tmp_path / "if.h5")
    with pytest.raises(InputError, match="has no /snapshots"):
        export_file(tmp_path / "if.h5", tmp_path / "x.gsd")
    assert not (tmp_path / "x.gsd").exists()


# ---------------------------------------------------------------- cellGPU's NetCDF files


def write_cellgpu(path, positions, types, box, time, *, vertex=False):
    """A netCDF-3 file with the layout of cellGPU's SPVDatabaseNetCDF (docs/gsd.md)."""
    from scipy.io import netcdf_file

    n_rec, n = positions.shape[:2]
    with netcdf_file(str(path), "w") as nc:
        nc.createDimension("rec", None)
        nc.createDimension("Nv", n)
        nc.createDimension("dof", 2 * n)
        nc.createDimension("boxdim", 4)
        nc.createDimension("unit", 1)
        variables = {
            "time": ("d", ("rec", "unit")),
            "means0": ("d", ("rec", "unit")),
            "pos": ("d", ("rec", "dof")),
            "type": ("i", ("rec", "Nv")),
            "director": ("d", ("rec", "Nv")),
            "BoxMatrix": ("d", ("rec", "boxdim")),
        }
        if vertex:
            variables["Vneighs"] = ("i", ("rec", "dof"))
        v = {k: nc.createVariable(k, t, dims) for k, (t, dims) in variables.items()}
        for r in range(n_rec):
            v["time"][r] = [time[r]]
            v["means0"][r] = [3.8]
            v["pos"][r] = positions[r].reshape(-1)
            v["type"][r] = types
            v["director"][r] = np.zeros(n)
            v["BoxMatrix"][r] = [box, 0.0, 0.0, box]
            if vertex:
                v["Vneighs"][r] = np.zeros(2 * n, dtype=np.int32)


def test_cellgpu_netcdf_gives_the_interfaces_of_the_same_snapshots(runs, tmp_path):
    sim = runs / "voronoi.h5"
    with h5py.File(sim) as f:
        pos, types = f["snapshots/positions"][...], f["snapshots/types"][...]
        time = f["snapshots/time"][...]
    t = types.astype(np.int32).copy()
    t[:4] -= 5  # cells with an external force: cellGPU stores type - 5
    write_cellgpu(tmp_path / "run.nc", np.mod(pos, L), t, L, time)
    assert input_kind([tmp_path / "run.nc"]) == "cellgpu"
    extract_snapshot_file(sim, tmp_path / "a.h5")
    res = extract_cellgpu_file(tmp_path / "run.nc", tmp_path / "b.h5")
    assert res["format"] == "cellgpu" and res["time_units"] == "tau"
    assert_same_interfaces(interfaces(tmp_path / "a.h5"), interfaces(tmp_path / "b.h5"))


def test_bad_cellgpu_files_end_in_one_line(runs, tmp_path):
    with h5py.File(runs / "voronoi.h5") as f:
        pos, types = np.mod(f["snapshots/positions"][...], L), f["snapshots/types"][...]
    cases = {
        "vertex.nc": (dict(vertex=True), types, "a cellGPU vertex-model file"),
        "three.nc": ({}, np.where(np.arange(36) < 2, 2, types), "cell type 2 found"),
        "one.nc": ({}, np.zeros(36, int), "no cell of type 1"),
    }
    for name, (kw, t, match) in cases.items():
        write_cellgpu(tmp_path / name, pos, t, L, np.arange(3.0), **kw)
        with pytest.raises(InputError) as exc:
            extract_cellgpu_file(tmp_path / name, tmp_path / "out.h5")
        assert match in str(exc.value) and "\n" not in str(exc.value), str(exc.value)
    (tmp_path / "text.nc").write_text("not netcdf\n")
    with pytest.raises(InputError, match="text.nc: not a netCDF-3 file"):
        extract_cellgpu_file(tmp_path / "text.nc", tmp_path / "out.h5")
    assert not (tmp_path / "out.h5").exists()


def test_the_api_takes_the_types_by_name_or_typeid(tmp_path):
    """interfacelab.extract(types=...) as --types: typeids or the file's type names."""
    import gsd.hoomd

    import interfacelab as il

    rng = np.random.default_rng(7)
    side = 6.0
    pos = np.zeros((36, 3), np.float32)
    pos[:, :2] = rng.uniform(-side / 2, side / 2, (36, 2))
    path = tmp_path / "t.gsd"
    with gsd.hoomd.open(path, "w") as f:
        fr = gsd.hoomd.Frame()
        fr.configuration.box = [side, side, 0, 0, 0, 0]
        fr.configuration.dimensions = 2
        fr.particles.N = 36
        fr.particles.position = pos
        fr.particles.types = ["left", "right"]
        fr.particles.typeid = (pos[:, 0] > 0).astype(np.uint32)
        f.append(fr)
    by_id = il.extract(path, types=(0, 1))
    by_name = il.extract(path, types=("left", "right"))
    np.testing.assert_array_equal(by_id.data.points, by_name.data.points)
    assert by_name.to_dict()["types"] == ["left", "right"]

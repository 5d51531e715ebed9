"""Starts whose zero-temperature relaxation cuts cells off from their strip (islands) are
re-typed on the relaxed centres and relaxed again; starts without islands are left as they
were (interfacelab.models.type_clusters, interfacelab.workflows.simulate.heal_islands)."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from interfacelab.models.type_clusters import island_cells
from interfacelab.workflows import simulate

# L = 12, seed 6: its relaxation at dt = 0.01 cuts one cell off (found by a scan of seeds)
RUN = dict(
    length=12.0, steps=20, save_every=10, kt=0.001, gamma0=0.64, dt=0.01,
    tension_convention="cellgpu", dynamics="hmc", relax_steps=500, progress=False,
)  # fmt: skip


def test_island_cells_are_those_outside_their_types_largest_cluster():
    # a strip of six cells 0..5 in a row, as triangles (i, i+1, i+2); cell 4 is of the
    # other type, as are 0 and 1: cell 4 is cut off from them by cells 2, 3 and 5
    triples = np.array([[0, 1, 2], [1, 2, 3], [2, 3, 4], [3, 4, 5]])
    types = np.array([1, 1, 0, 0, 1, 0])
    assert island_cells(triples, types).tolist() == [4]
    assert island_cells(triples, np.array([1, 1, 1, 0, 0, 0])).size == 0


def test_a_start_with_islands_is_retyped_and_has_none(tmp_path):
    out = tmp_path / "s.h5"
    res = simulate.simulate_voronoi_file(out, seed=6, **RUN)
    assert res["start"] == {"islands": 1, "retypings": 1, "islands_left": 0}
    assert not res["warnings"]
    with h5py.File(out, "r") as f:
        g = f["snapshots"]
        assert g.attrs["start_retypings"] == 1 and g.attrs["start_islands"] == 1
        types = g["types"][...]
        first = g["positions"][0]
        tri = f["checkpoint/slot0/triangles"][...]
    # the stored types are those the run used: no cell of the first frame is cut off
    from interfacelab.models.delaunay import DelaunayState

    assert island_cells(DelaunayState(first, 12.0).triangles, types).size == 0
    assert island_cells(tri, types).size == 0


def test_a_start_without_islands_is_unchanged(tmp_path, monkeypatch):
    res = simulate.simulate_voronoi_file(tmp_path / "a.h5", seed=7, **RUN)
    assert res["start"] == {"islands": 0, "retypings": 0, "islands_left": 0}
    with h5py.File(tmp_path / "a.h5", "r") as f:
        assert "start_retypings" not in f["snapshots"].attrs
        kept = f["snapshots/positions"][...]
    # the same run without the check: bit for bit (what earlier versions wrote)
    monkeypatch.setattr(
        simulate, "heal_islands", lambda sim, n, retype: {"islands": 0, "retypings": 0,
                                                          "islands_left": 0},
    )  # fmt: skip
    simulate.simulate_voronoi_file(tmp_path / "b.h5", seed=7, **RUN)
    with h5py.File(tmp_path / "b.h5", "r") as f:
        np.testing.assert_array_equal(f["snapshots/positions"][...], kept)


def test_islands_left_after_the_retypings_are_a_warning(tmp_path, monkeypatch):
    monkeypatch.setattr(simulate, "MAX_RETYPINGS", 0)
    res = simulate.simulate_voronoi_file(tmp_path / "w.h5", seed=6, **RUN)
    assert res["start"] == {"islands": 1, "retypings": 0, "islands_left": 1}
    (w,) = res["warnings"]
    assert "1 cell(s) cut off from their strip" in w and "--seed" in w
    # extract says how many frames hold islands, and that they are not interfaces
    from interfacelab.cli.extract import _island_lines
    from interfacelab.workflows.extract import extract_snapshot_file

    ext = extract_snapshot_file(tmp_path / "w.h5", tmp_path / "i.h5", progress=False)
    assert ext["frames"] == 3 and ext["frames_with_islands"] == 3 and ext["islands_max"] == 1
    (line,) = _island_lines(ext)
    assert "in 3 of 3 frames, up to 1 per frame" in line and "not in the spectrum" in line
    # and the spectrum warns, in its file too (fit cwt prints the file's warnings again)
    from interfacelab.io.hdf5 import read_spectrum
    from interfacelab.workflows.spectrum import spectrum_file

    spec = spectrum_file(tmp_path / "i.h5", tmp_path / "s.h5")
    (w,) = [w for w in spec["warnings"] if "islands" in w]
    assert "3 of 3 frames hold islands" in w and "defect of the start" in w
    assert any(
        "3 of 3 frames hold islands" in x
        for x in read_spectrum(tmp_path / "s.h5").attrs["warnings"]
    )
    healed = simulate.simulate_voronoi_file(tmp_path / "h.h5", seed=7, **RUN)
    assert healed["start"]["islands"] == 0
    ext = extract_snapshot_file(tmp_path / "h.h5", tmp_path / "j.h5", progress=False)
    assert ext["frames_with_islands"] == 0 and _island_lines(ext) == []


@pytest.mark.parametrize("start", [None, {"islands": 2, "retypings": 1, "islands_left": 0}])
def test_no_warning_without_islands_left(start):
    assert simulate.start_warnings(start) == []


def test_a_sweep_run_records_its_start(tmp_path):
    from interfacelab.sweep.runner import execute_run

    params = {k: v for k, v in RUN.items() if k != "progress"}
    res = execute_run(
        {"model": "voronoi", "folder": str(tmp_path / "run"), "params": params, "seed": 6,
         "analysis": {"t_min": 0.0}}
    )  # fmt: skip
    assert res["summary"]["simulate"]["start"] == {
        "islands": 1, "retypings": 1, "islands_left": 0
    }  # fmt: skip
    assert res["summary"]["extract"]["frames_with_islands"] == 0


def _record(**kw) -> dict:
    """A paper_scale.py job/record for the L = 12, seed 6 start."""
    record = dict(
        model="cellgpu", length=12.0, kt=0.001, gamma0=0.64, dt=0.01, hmc_length=10,
        steps=20, save_every=10, relax_steps=500, initial_roughness=0.0, seed=6,
    )  # fmt: skip
    return {**record, **kw}


def test_paper_scale_counts_a_starts_islands_and_their_history(tmp_path, monkeypatch):
    from tests.scripts import load_script

    ps = load_script("benchmarks/paper_scale.py", "paper_scale_islands")
    assert ps.start_islands(_record()) == [94]  # the first relaxation, before any re-typing
    assert ps.start_islands(_record(seed=7)) == []
    monkeypatch.setattr(simulate, "MAX_RETYPINGS", 0)  # the start as before the re-typing
    simulate.simulate_voronoi_file(tmp_path / "old.h5", seed=6, **RUN)
    h = ps.island_history(tmp_path / "old.h5")
    assert h["frames_sampled"] == 3 and h["frames_with_islands"] == 3
    assert h["most_island_cells"] == 1 and h["first"] == 0.0 and h["last"] == h["run_end"]
    monkeypatch.setattr(simulate, "MAX_RETYPINGS", 3)
    simulate.simulate_voronoi_file(tmp_path / "new.h5", seed=6, **RUN)
    h = ps.island_history(tmp_path / "new.h5")
    assert h["frames_with_islands"] == 0 and h["first"] is None


def test_old_starts_switch_the_retyping_off(monkeypatch):
    """``--old-starts`` (the runs made before the re-typing): each job says so, and the
    worker that runs it does not re-type (run_job itself is not called here: it pins the
    process's NUMBA_NUM_THREADS)."""
    from tests.scripts import load_script

    ps = load_script("benchmarks/paper_scale.py", "paper_scale_old")
    monkeypatch.setattr(simulate, "MAX_RETYPINGS", 3)
    ps.use_start_protocol({"old_start": False})
    assert simulate.MAX_RETYPINGS == 3
    ps.use_start_protocol({"old_start": True})
    assert simulate.MAX_RETYPINGS == 0
    args = ps.argparse.Namespace(
        figure="fig5", models=["cellgpu"], ratios=[640.0], length=28.0, time=100.0,
        frame_time=10.0, dt=0.02, dt_guess=0.035, hmc_length=10, hmc_persistence=0.02,
        t1_length=0.1, relax_steps=2000, starts=["flat"], burn=10.0, work=ps.Path("w"),
        data=ps.Path("d"), keep_trajectories=False, old_starts=True,
    )  # fmt: skip
    (job,) = ps.plan(args)
    assert job["old_start"] is True

"""``sweep --extend`` planning: which runs of a spec lengthen the runs of a sweep folder,
with their seeds kept, and every spec that differs in more than ``steps`` refused."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest

from interfacelab.errors import InputError
from interfacelab.sweep.extend import move_extended_runs, plan_extensions
from interfacelab.sweep.runner import plan_sweep
from interfacelab.sweep.spec import parse_spec

SPEC = """
model = "voronoi"
replicates = 2
seed = 11
[grid]
kt = 0.005
gamma0 = 0.02
save_every = 500
[[cases]]
length = 12
steps = {s12}
[[cases]]
length = 20
steps = {s20}
"""


def _spec(s12=20000, s20=90000, text=SPEC):
    return parse_spec(tomllib.loads(text.format(s12=s12, s20=s20)), "s.toml")


def _folder(tmp_path, spec, started=True):
    """A sweep folder of ``spec`` as a finished sweep leaves it (without running anything):
    the manifest, and per run a simulation file, interfaces, spectrum and done.json."""
    out = tmp_path / "out"
    out.mkdir(exist_ok=True)
    _, manifest = plan_sweep(spec, out)
    for e in manifest["runs"]:
        if started:
            folder = out / e["folder"]
            folder.mkdir(parents=True)
            files = {k: str(folder / f"{k}.h5") for k in ("simulation", "interfaces", "spectrum")}
            for f in files.values():
                Path(f).write_text(e["id"])
            (folder / "done.json").write_text(json.dumps({"files": files, "wall_seconds": 1.0}))
    (out / "manifest.json").write_text(json.dumps(manifest))
    return out, manifest


def test_longer_runs_keep_their_seeds_and_record_where_they_grew_from(tmp_path):
    old = _spec()
    out, manifest = _folder(tmp_path, old)
    new = _spec(s20=180000)  # only the L = 20 runs grow
    tasks, plan = plan_sweep(new, out, extend=True)
    before = {(e["params"]["length"], e["replicate"]): e for e in manifest["runs"]}
    after = {(e["params"]["length"], e["replicate"]): e for e in plan["runs"]}
    for r in (0, 1):
        same, grown = after[(12, r)], after[(20, r)]
        assert same == {**before[(12, r)], "status": "done", **_done(same)}
        assert "extended_from" not in same
        assert grown["id"] != before[(20, r)]["id"]  # the id names the parameters
        assert grown["seed"] == before[(20, r)]["seed"]  # ... the seed is the run's
        assert grown["params"]["steps"] == 180000
        assert grown["extended_from"] == [{"id": before[(20, r)]["id"], "steps": 90000}]
        assert grown["status"] == "pending"
    assert sorted(t["id"] for t in tasks) == sorted(after[(20, r)]["id"] for r in (0, 1))
    assert {t["seed"] for t in tasks} == {before[(20, r)]["seed"] for r in (0, 1)}

    # the folders move after the manifest is written; the derived files are gone, the
    # simulation (to be resumed) is kept
    (out / "manifest.json").write_text(json.dumps(plan))
    assert move_extended_runs(plan, out) == 2
    assert move_extended_runs(plan, out) == 0  # idempotent
    for r in (0, 1):
        assert not (out / before[(20, r)]["folder"]).exists()
        moved = out / after[(20, r)]["folder"]
        assert sorted(p.name for p in moved.iterdir()) == ["simulation.h5"]
        assert (moved / "simulation.h5").read_text() == before[(20, r)]["id"]
        assert (out / after[(12, r)]["folder"] / "done.json").is_file()

    # resuming with the same (new) spec keeps the seeds and the history; a second
    # extension adds to the history and still keeps the first seed
    _, again = plan_sweep(new, out)
    assert [e["seed"] for e in again["runs"]] == [e["seed"] for e in plan["runs"]]
    assert [e.get("extended_from") for e in again["runs"]] == [
        e.get("extended_from") for e in plan["runs"]
    ]
    (out / "manifest.json").write_text(json.dumps(again))
    _, third = plan_sweep(_spec(s20=360000), out, extend=True)
    grown = [e for e in third["runs"] if e["params"]["length"] == 20]
    assert [e["seed"] for e in grown] == [before[(20, r)]["seed"] for r in (0, 1)]
    assert [len(e["extended_from"]) for e in grown] == [2, 2]
    assert [e["extended_from"][1]["steps"] for e in grown] == [180000, 180000]
    # same-length runs of an earlier extension keep their seeds in a later one
    _, fourth = plan_sweep(_spec(s12=40000, s20=180000), out, extend=True)
    assert [e["seed"] for e in fourth["runs"] if e["params"]["length"] == 20] == [
        before[(20, r)]["seed"] for r in (0, 1)
    ]


def _done(entry):
    return {k: entry[k] for k in ("files", "wall_seconds", "error")}


def test_an_interrupted_extension_is_finished_by_the_same_command(tmp_path):
    """Killed after the new manifest was written and before any folder moved: the same
    spec (with or without --extend) plans the same runs and the move is done then."""
    out, manifest = _folder(tmp_path, _spec())
    new = _spec(s12=40000, s20=180000)
    _, plan = plan_sweep(new, out, extend=True)
    (out / "manifest.json").write_text(json.dumps(plan))  # ... and killed here
    for extend in (False, True):
        tasks, again = plan_sweep(new, out, extend=extend)
        assert again["runs"] == plan["runs"] and len(tasks) == 4
    assert move_extended_runs(again, out) == 4
    assert all(not (out / e["folder"]).exists() for e in manifest["runs"])


def test_a_run_never_started_is_a_new_run(tmp_path):
    out, manifest = _folder(tmp_path, _spec(), started=False)
    tasks, plan = plan_sweep(_spec(s20=180000), out, extend=True)
    fresh = _spec(s20=180000).runs()
    assert [e["seed"] for e in plan["runs"]] == [r.seed for r in fresh]
    assert not any("extended_from" in e for e in plan["runs"])
    assert len(tasks) == 4


@pytest.mark.parametrize(
    ("new", "match"),
    [
        (SPEC.replace("kt = 0.005", "kt = 0.01"), "another specification"),
        (SPEC.replace("save_every = 500", "save_every = 1000"), "another specification"),
        (SPEC.replace("replicates = 2", "replicates = 3"), "another specification"),
        (SPEC.replace("length = 20", "length = 28"), "another specification"),
        (SPEC.replace("steps = {s20}", "steps = 50000"), r"has 90000 steps already.*only "),
    ],
)
def test_extend_refuses_more_than_longer_runs(tmp_path, new, match):
    out, _ = _folder(tmp_path, _spec())
    spec = parse_spec(tomllib.loads(new.format(s12=20000, s20=90000)), "s.toml")
    with pytest.raises(InputError, match=match):
        plan_sweep(spec, out, extend=True)
    # without --extend the message says how to lengthen the runs
    if "another" not in match:
        with pytest.raises(InputError, match="raise only `steps` and add --extend"):
            plan_sweep(spec, out)


def test_extend_needs_a_sweep_one_length_per_point_and_a_cell_model(tmp_path):
    with pytest.raises(InputError, match="no sweep to extend"):
        plan_sweep(_spec(), tmp_path / "none", extend=True)
    axis = 'model = "voronoi"\n[grid]\nlength = 8\nkt = 0.005\ngamma0 = 0.02\n'
    axis += "save_every = 100\nsteps = [1000, 2000]\n"
    spec = parse_spec(tomllib.loads(axis), "a.toml")
    out, _ = _folder(tmp_path, spec)
    longer = parse_spec(tomllib.loads(axis.replace("[1000, 2000]", "[2000, 4000]")), "a.toml")
    with pytest.raises(InputError, match="one length per grid point"):
        plan_sweep(longer, out, extend=True)
    bridge = parse_spec(
        tomllib.loads(
            'model = "bridge"\n[grid]\npotential = "cusp"\nkt = 0.1\nlength = 8\nsamples = 3'
        ),
        "b.toml",
    )
    with pytest.raises(InputError, match="bridge sweep's runs are not resumed"):
        plan_extensions({"spec": bridge.to_dict(), "runs": []}, bridge, tmp_path)

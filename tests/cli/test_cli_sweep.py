"""``interfacelab sweep`` on a real dask.distributed LocalCluster (loopback, 2 workers):
every run completes, the outputs equal the single commands' for the same seeds, a killed
worker's run is retried from its checkpoint, a second invocation does no work, and bad
specs give one clear line."""

from __future__ import annotations

import json
import os
import signal
import threading
import time

import h5py
import numpy as np
import pytest

pytest.importorskip("distributed")

BRIDGE = """
model = "bridge"
replicates = 1
seed = 7
[grid]
potential = ["harmonic", "cusp", "combined"]
kt = 0.01
gamma = [0.01, 0.02]
cusp = 0.008
length = 24
samples = 500
"""

VORONOI = """
model = "voronoi"
replicates = 1
seed = 3
[grid]
length = {length}
kt = 0.005
gamma0 = 0.02
steps = {steps}
save_every = 500
[analysis]
t_min = 0
"""


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def _points(path):
    with h5py.File(path, "r") as f:
        return f["interfaces/points"][...]


def _single_bridge(cli, run, path):
    """The single command of a bridge run: only the options its potential uses."""
    p = run["params"]
    args = ["--potential", p["potential"], "--kt", p["kt"], "--length", p["length"]]
    for key in ("gamma", "cusp"):
        if key in p:
            args += [f"--{key}", p[key]]
    cli("simulate", "bridge", *args, "--samples", p["samples"], "--seed", run["seed"], "-o", path)


def test_bridge_sweep_matches_single_commands_and_resumes(cli, tmp_path):
    """A grid over the three potentials with shared gamma and cusp: each run gets only the
    options its potential uses (the cusp runs no gamma, so their two gamma values are one
    run), every run completes and equals the single command with the same seed."""
    spec = _write(tmp_path, "b.toml", BRIDGE)
    out = tmp_path / "out"
    res = cli.json("sweep", spec, "-o", out, "--workers", "2", "--no-progress")
    assert res["runs"] == 5 and res["done"] == 5 and res["skipped"] == 0
    assert res["failed"] == []
    manifest = json.loads((out / "manifest.json").read_text())
    assert {r["status"] for r in manifest["runs"]} == {"done"}
    assert len({r["seed"] for r in manifest["runs"]}) == 5  # seeds derived, distinct
    used = [
        (r["params"]["potential"], "gamma" in r["params"], "cusp" in r["params"])
        for r in manifest["runs"]
    ]
    assert (
        used
        == [("harmonic", True, False)] * 2
        + [("cusp", False, True)]
        + [("combined", True, True)] * 2
    )
    for i, run in enumerate(manifest["runs"]):
        single = tmp_path / f"single{i}.h5"
        _single_bridge(cli, run, single)
        assert np.array_equal(_points(out / run["files"]["interfaces"]), _points(single))
        assert (out / run["files"]["spectrum"]).is_file()
    # a second invocation does no work
    mtimes = {f: f.stat().st_mtime_ns for f in out.rglob("*.h5")}
    again = cli.json("sweep", spec, "-o", out, "--workers", "2")
    assert again["done"] == 0 and again["skipped"] == 5
    assert again["wall_seconds"] < 2.0  # no cluster is started when nothing is left
    assert {f: f.stat().st_mtime_ns for f in out.rglob("*.h5")} == mtimes
    # the same folder with another spec is refused
    other = _write(tmp_path, "c.toml", BRIDGE.replace("replicates = 1", "replicates = 3"))
    cli.fails("sweep", other, "-o", out, match="another specification")


def test_bridge_sweep_with_cases_runs_each_case_and_labels_its_groups(cli, tmp_path):
    """[[cases]]: length and samples set together, crossed with the grid's kt; each run
    equals its single command, the groups of `fit` are labelled by the case's options."""
    from interfacelab.sweep.aggregate import sweep_groups

    text = (
        'model = "bridge"\nreplicates = 1\nseed = 5\n[grid]\npotential = "harmonic"\n'
        "kt = [0.01, 0.02]\ngamma = 0.01\n[[cases]]\nlength = 16\nsamples = 300\n"
        "[[cases]]\nlength = 32\nsamples = 100\n"
    )
    out = tmp_path / "cases"
    res = cli.json("sweep", _write(tmp_path, "k.toml", text), "-o", out, "--workers", "2")
    assert res["runs"] == 4 and res["done"] == 4 and res["failed"] == []
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["spec"]["cases"] == [
        {"length": 16, "samples": 300},
        {"length": 32, "samples": 100},
    ]
    got = [
        (r["params"]["kt"], r["params"]["length"], r["params"]["samples"]) for r in manifest["runs"]
    ]
    assert got == [(0.01, 16, 300), (0.01, 32, 100), (0.02, 16, 300), (0.02, 32, 100)]
    run = manifest["runs"][1]
    single = tmp_path / "single.h5"
    _single_bridge(cli, run, single)
    assert np.array_equal(_points(out / run["files"]["interfaces"]), _points(single))
    labels = [g.label for g in sweep_groups(out)]
    assert "kt = 0.01, length = 32, samples = 100" in labels and len(labels) == 4


def test_killed_worker_is_retried_from_its_checkpoint(cli, tmp_path):
    """A worker is SIGKILLed while its Voronoi run is half done; the run is rescheduled,
    resumes from its checkpoint and ends bitwise equal to the single command."""
    from distributed import Client, LocalCluster

    from interfacelab.sweep.runner import run_sweep
    from interfacelab.sweep.spec import load_spec

    spec = load_spec(_write(tmp_path, "v.toml", VORONOI.format(steps=200000, length=8)))
    out = tmp_path / "vout"
    (run,) = spec.runs()
    sim = out / "runs" / run.run_id / "simulation.h5"
    killed = {}

    def killer(client):
        deadline = time.time() + 120
        while time.time() < deadline:  # wait for some frames, then kill the worker
            if sim.exists():
                try:
                    with h5py.File(sim, "r", swmr=True) as f:  # streams in SWMR mode
                        n = f["snapshots/time"].shape[0] if "snapshots/time" in f else 0
                except OSError:
                    n = 0
                if n >= 20:
                    break
            time.sleep(0.2)
        for worker, keys in client.processing().items():
            if keys:
                pid = client.run(os.getpid, workers=[worker])[worker]
                os.kill(pid, signal.SIGKILL)
                killed["pid"] = pid
                return

    with (
        LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            env={"NUMBA_NUM_THREADS": "1"},
        ) as cluster,
        Client(cluster) as client,
    ):
        t = threading.Thread(target=killer, args=(client,))
        t.start()
        res = run_sweep(spec, out, client=client, progress=False)
        t.join()
    assert "pid" in killed, "the run finished before a worker could be killed"
    assert res["done"] == 1 and res["failed"] == []
    done = json.loads((sim.parent / "done.json").read_text())
    assert done["worker_pid"] != killed["pid"]
    single = tmp_path / "single.h5"
    cli(
        "simulate",
        "voronoi",
        "--length",
        8,
        "--kt",
        0.005,
        "--gamma0",
        0.02,
        "--steps",
        200000,
        "--save-every",
        500,
        "--seed",
        run.seed,
        "-o",
        single,
    )
    with h5py.File(sim, "r") as a, h5py.File(single, "r") as b:
        assert a["snapshots/positions"].shape == b["snapshots/positions"].shape
        assert np.array_equal(a["snapshots/positions"][-1], b["snapshots/positions"][-1])


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ('model = "voronoi"\nsteps = 3\n[grid]\nlength = 6', "unknown key `steps`"),
        ('model = "voronoy"\n[grid]\nlength = 6', "`model` must be one of"),
        (
            'model = "bridge"\n[grid]\npotential = "cusp"\nkt = "hot"\nlength = 8\nsamples = 3',
            "`grid.kt` must be a number",
        ),
        ('model = "bridge"\n[grid]\n', "[grid] table is missing or empty"),
        (
            'model = "bridge"\n[grid]\npotential = "cusp"\nkt = []\nlength = 8\nsamples = 3',
            "empty list",
        ),
        (
            'model = "bridge"\n[grid]\npotential = "cusp"\nkt = 0.1\nlength = 8\nsampels = 3',
            "did you mean `samples`",
        ),
        ('model = "bridge"\nreplicates = 0\n[grid]\nkt = 1', "`replicates` must lie in 1..100000"),
        ('model = "bridge"\n[grid]\npotential = "cusp"\nkt = 0.1\nlength = 8', "needs `samples`"),
        ("model = [", "not valid TOML"),
    ],
)
def test_bad_specs(cli, tmp_path, text, match):
    spec = _write(tmp_path, "bad.toml", text)
    cli.fails("sweep", spec, "-o", tmp_path / "o", match=match)
    assert not (tmp_path / "o").exists()


def test_unreachable_scheduler_and_bad_options(cli, tmp_path):
    """An unreachable scheduler: one line, and no folder or manifest is made (an existing
    folder is left as it was)."""
    spec = _write(tmp_path, "b.toml", BRIDGE)
    (tmp_path / "empty").mkdir()
    cli.fails(
        "sweep",
        spec,
        "-o",
        tmp_path / "empty",
        "--scheduler",
        "tcp://127.0.0.1:9",
        match="cannot reach the Dask scheduler",
    )
    assert list((tmp_path / "empty").iterdir()) == []
    cli.fails("sweep", spec, "-o", tmp_path / "o", "--workers", "0", match="--workers")
    cli.fails("sweep", tmp_path / "nope.toml", "-o", tmp_path / "o", match="no such file")
    assert not (tmp_path / "o").exists()


AGG = """
model = "voronoi"
replicates = 2
seed = 5
[grid]
length = 6
kt = 0.005
gamma0 = [0.02, 0.08, 0.32]
steps = 2000
save_every = 200
[analysis]
t_min = 1
"""


def test_fits_over_a_sweep_folder(cli, tmp_path):
    """fit cwt / fit sharpening on a sweep folder: replicates averaged per grid point."""
    from interfacelab.io.fit_input import load_spectrum_for_fit
    from interfacelab.sweep.aggregate import group_fit_input, sweep_groups

    out = tmp_path / "agg"
    cli("sweep", _write(tmp_path, "a.toml", AGG), "-o", out, "--workers", "2", "--no-progress")
    groups = sweep_groups(out)
    assert len(groups) == 3 and all(len(g.spectra) == 2 for g in groups)
    g = groups[0]
    avg = group_fit_input(g)
    reps = [load_spectrum_for_fit(p) for p in g.spectra]
    assert np.allclose(avg.mean, (reps[0].mean + reps[1].mean) / 2)
    assert np.allclose(avg.err, np.hypot(reps[0].err, reps[1].err) / 2)
    fit = cli.json("fit", "cwt", out, "--plot", tmp_path / "collapse.png")
    assert len(fit["files"]) == 3 and fit["rescaled"] is True
    assert all("2 replicates averaged" in " ".join(r["warnings"]) for r in fit["files"])
    assert (tmp_path / "collapse.png").stat().st_size > 10_000
    sh = cli.json("fit", "sharpening", out, "--q-range", "1,3.2", "--plot", tmp_path / "s.png")
    assert [round(r["gamma0_over_kt"]) for r in sh["files"]] == [4, 16, 64]
    assert "B1" in sh and "B2_ci" in sh
    cli.fails("fit", "cwt", tmp_path, match="not a sweep folder")


def test_failed_runs_are_reported_with_their_parameters(cli, tmp_path):
    """A run whose interfaces file is damaged fails (its options are all valid, so only
    the run can tell); it is reported with its parameters, the other run completes."""
    from interfacelab.sweep.spec import load_spec

    spec = _write(
        tmp_path,
        "f.toml",
        BRIDGE.replace('potential = ["harmonic", "cusp", "combined"]', 'potential = "combined"'),
    )
    out = tmp_path / "fout"
    bad_run = load_spec(spec).runs()[1]
    (out / "runs" / bad_run.run_id).mkdir(parents=True)
    (out / "runs" / bad_run.run_id / "interfaces.h5").write_bytes(b"not an hdf5 file")
    r = cli("sweep", spec, "-o", out, "--workers", "2", "--retries", "0", "--json", code=1)
    res = json.loads(r.stdout)
    assert res["runs"] == 2 and res["done"] == 1 and len(res["failed"]) == 1
    bad = res["failed"][0]
    assert bad["id"] == bad_run.run_id and bad["params"]["gamma"] == 0.02
    assert "interfaces.h5" in bad["error"]
    assert bad_run.run_id in r.stderr  # reported on stderr as it happens
    manifest = json.loads((out / "manifest.json").read_text())
    assert sorted(e["status"] for e in manifest["runs"]) == ["done", "failed"]
    # a second invocation retries only the failed run
    again = cli("sweep", spec, "-o", out, "--workers", "2", "--retries", "0", "--json", code=1)
    assert json.loads(again.stdout)["skipped"] == 1


def test_extend_lengthens_runs_bit_for_bit_as_the_single_command(cli, tmp_path):
    """A Voronoi sweep of 2000 steps, then the same spec with 4000 and --extend: each run
    keeps its seed, is resumed and ends bitwise equal to the single 4000-step command; its
    spectrum is made again over the longer run; a spec that changes more is refused."""
    out = tmp_path / "ext"
    short = _write(tmp_path, "e.toml", AGG.replace("[0.02, 0.08, 0.32]", "0.02"))
    cli("sweep", short, "-o", out, "--workers", "2", "--no-progress")
    before = json.loads((out / "manifest.json").read_text())["runs"]
    longer = _write(tmp_path, "e4.toml", short.read_text().replace("2000", "4000"))
    # without --extend the folder is refused, and the message says what to do
    cli.fails("sweep", longer, "-o", out, match="raise only `steps` and add --extend")
    res = cli.json("sweep", longer, "-o", out, "--workers", "2", "--extend")
    assert res["done"] == 2 and res["extended"] == 2 and res["failed"] == []
    after = json.loads((out / "manifest.json").read_text())["runs"]
    assert [r["seed"] for r in after] == [r["seed"] for r in before]
    assert [r["extended_from"] for r in after] == [[{"id": r["id"], "steps": 2000}] for r in before]
    assert all(not (out / r["folder"]).exists() for r in before)
    for run in after:
        single = tmp_path / f"single{run['replicate']}.h5"
        p = run["params"]
        cli(
            "simulate", "voronoi", "--length", p["length"], "--kt", p["kt"], "--gamma0",
            p["gamma0"], "--steps", 4000, "--save-every", 200, "--seed", run["seed"], "-o", single,
        )  # fmt: skip
        with h5py.File(out / run["files"]["simulation"], "r") as a, h5py.File(single, "r") as b:
            assert a["snapshots/positions"].shape == b["snapshots/positions"].shape
            assert a["snapshots/positions"].shape[0] == 21
            assert np.array_equal(a["snapshots/positions"][...], b["snapshots/positions"][...])
        with h5py.File(out / run["files"]["spectrum"], "r") as s, h5py.File(single) as b:
            assert s["spectrum/time"][-1] == b["snapshots/time"][-1] > 0
    again = cli.json("sweep", longer, "-o", out, "--workers", "2", "--extend")
    assert again["done"] == 0 and again["skipped"] == 2 and again["extended"] == 0
    other = _write(tmp_path, "o.toml", longer.read_text().replace("kt = 0.005", "kt = 0.01"))
    cli.fails("sweep", other, "-o", out, "--extend", match="differ only in `steps`")
    cli.fails("sweep", short, "-o", out, "--extend", match="only lengthens runs")
    cli.fails("sweep", short, "-o", tmp_path / "none", "--extend", match="no sweep to extend")
    assert not (tmp_path / "none").exists()

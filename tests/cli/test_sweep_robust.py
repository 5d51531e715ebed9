"""``interfacelab sweep`` under bad input, a file-size limit, signals and other local users.

Every check of a spec happens before a folder is made or a cluster started; the runner's
defaults are the CLI's; the local cluster speaks TLS with credentials of its own, so a
second process cannot submit work; a run that hits a file-size limit stops the sweep with
one line and the same command resumes it; Ctrl-C and SIGTERM shut the cluster down and
leave no process behind.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from tests.cli.subprocesses import file_size_limit
from tests.cli.test_cli_sweep import _write

pytest.importorskip("distributed")
pytest.importorskip("cryptography")

BRIDGE = """
model = "bridge"
replicates = 2
seed = 7
[grid]
potential = "combined"
kt = 0.01
gamma = [0.01, 0.02]
cusp = 0.008
length = 24
samples = 500
"""

VORONOI = """
model = "voronoi"
replicates = 2
seed = 3
[grid]
length = 8
kt = 0.005
gamma0 = 0.02
steps = 2000000
save_every = 1000
"""


def test_unused_options_are_left_out_and_merge_runs():
    from interfacelab.sweep.runner import check_runs
    from interfacelab.sweep.spec import parse_spec, simulate_options

    spec = parse_spec(
        {
            "model": "bridge",
            "grid": {
                "potential": ["harmonic", "cusp", "combined"],
                "kt": 0.01,
                "gamma": [0.01, 0.02],
                "cusp": 0.008,
                "length": 8,
                "samples": 3,
            },
        },
        "p.toml",
    )
    check_runs(spec)  # every run valid: harmonic runs get no cusp, cusp runs no gamma
    params = [r.params for r in spec.runs()]
    assert len(params) == 5  # 2 harmonic, 1 cusp (gamma unused), 2 combined
    assert [sorted(set(p) & {"gamma", "cusp"}) for p in params] == [
        ["gamma"],
        ["gamma"],
        ["cusp"],
        ["cusp", "gamma"],
        ["cusp", "gamma"],
    ]
    # without gamma and cusp the CLI's defaults apply, and every run is valid
    grid = {k: v for k, v in spec.grid.items() if k not in ("gamma", "cusp")}
    bare = parse_spec({"model": "bridge", "grid": grid}, "q.toml")
    check_runs(bare)
    assert [simulate_options("bridge", r.params) for r in bare.runs()] == [
        {**grid, "potential": "harmonic", "gamma": 0.01},
        {**grid, "potential": "cusp", "cusp": 0.008},
        {**grid, "potential": "combined", "gamma": 0.01, "cusp": 0.008},
    ]


def _bad(tmp_path, text):
    return _write(tmp_path, "bad.toml", textwrap.dedent(text))


BRIDGE_LINES = 'model = "bridge"\n[grid]\npotential = "combined"\nkt = 0.01\nlength = 8\n'


@pytest.mark.parametrize(
    ("text", "args", "match"),
    [
        (BRIDGE_LINES + "samples = 5", ["--scheduler", "notanaddress"], "not a scheduler address"),
        (BRIDGE_LINES + "samples = 5", ["--scheduler", "ftp://h:21"], "unknown scheme 'ftp'"),
        (BRIDGE_LINES + "samples = 5", ["--scheduler", "tcp://h:0"], "port must lie in 1..65535"),
        ("replicates = 1000000000\n" + BRIDGE_LINES + "samples = 5", [], "1..100000"),
        (
            BRIDGE_LINES.replace(
                "length = 8", "length = [" + ",".join(map(str, range(2, 1002))) + "]"
            )
            + "samples = ["
            + ",".join(map(str, range(1, 1001)))
            + "]",
            [],
            "1000000 grid points x 1 replicates = 1000000 runs, more than the 100000",
        ),
        (BRIDGE_LINES + "samples = 1000000000000", [], "lower --samples"),
        (BRIDGE_LINES + "samples = [5, 0]", [], "point samples = 0: --samples must be >= 1"),
        (BRIDGE_LINES.replace("kt = 0.01", "kt = -1.0") + "samples = 5", [], "`kt` must be"),
        (
            BRIDGE_LINES.replace('"combined"', '["cusp", "quartic"]') + "samples = 5",
            [],
            'point potential = "quartic": `potential` must be one of',
        ),
        (
            BRIDGE_LINES.replace('"combined"', '"cusp"') + "gamma = 0.01\nsamples = 5",
            [],
            "`gamma` is used by no run",
        ),
        ("seed = -1\n" + BRIDGE_LINES + "samples = 5", [], "`seed` must lie in 0.."),
        (BRIDGE_LINES + "samples = 5\n[analysis]\nt_min = -1.0", [], "`t_min` must be finite"),
        (BRIDGE_LINES + "samples = 5\n[analysis]\npoints = 2", [], "`points` must be 0"),
        (
            'model = "voronoi"\n[grid]\nlength = 8\nkt = 0.005\ngamma0 = 0.02\n'
            "steps = 100000000000000000\nsave_every = 10",
            [],
            "--steps must lie in",
        ),
        (
            'model = "vertex"\n[grid]\nlength = [8, 2]\nkt = 0.005\ngamma0 = 0.02\n'
            "steps = 10\nsave_every = 10",
            [],
            "point length = 2: --length must be >= 4",
        ),
        (
            'model = "voronoi"\n[grid]\nlength = 8\nkt = 0.005\ngamma0 = 0.02\n'
            "steps = 10\nsave_every = 10\nthermostat_tau = 2.0",
            [],
            "`thermostat_tau` is used by no run: only dynamics md uses it",
        ),
    ],
)
def test_spec_errors_come_before_any_folder_or_cluster(cli, tmp_path, text, args, match):
    spec = _bad(tmp_path, text)
    made = tmp_path / "made"
    made.mkdir()  # an existing empty folder stays empty
    for out in (tmp_path / "o", made):
        t0 = time.perf_counter()
        cli.fails("sweep", spec, "-o", out, *args, match=match)
        assert time.perf_counter() - t0 < 2.0
    assert not (tmp_path / "o").exists()
    assert list(made.iterdir()) == []


def test_output_folder_and_spec_size_errors(cli, tmp_path):
    spec = _write(tmp_path, "b.toml", BRIDGE)
    (tmp_path / "afile").write_text("x")
    cli.fails("sweep", spec, "-o", tmp_path / "afile" / "sub", match="afile is not a folder")
    cli.fails("sweep", spec, "-o", tmp_path / "afile", match="exists and is not a folder")
    big = _write(tmp_path, "big.toml", BRIDGE + "# " + "x" * (1 << 20) + "\n")
    cli.fails("sweep", big, "-o", tmp_path / "o", match="bytes a sweep specification may have")
    cli.fails("sweep", spec, "-o", tmp_path / "o", "--workers", "100000", match="--workers")
    cli.fails("sweep", spec, "-o", tmp_path / "o", "--retries", "-1", match="--retries")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "b.toml", "big.toml"]


_INTRUDER = r"""
import json, os, sys, asyncio
from distributed import Client, Security
from distributed.comm import connect

out = {}
def attempt(name, address, **kw):
    try:
        with Client(address, timeout=5, **kw) as c:
            out[name] = "ran in pid %d" % c.run_on_scheduler(os.getpid)
    except Exception as e:
        out[name] = "refused: " + type(e).__name__

scheduler, worker = sys.argv[1], sys.argv[2]
attempt("plain", scheduler)
attempt("plain tcp", scheduler.replace("tls://", "tcp://"))
attempt("own credentials", scheduler, security=Security.temporary())

async def raw(address):
    try:
        comm = await connect(address, timeout=5)
        await comm.write({"op": "identity"})
        return "answered: %r" % (await comm.read(),)
    except Exception as e:
        return "refused: " + type(e).__name__

out["raw worker"] = asyncio.run(raw(worker.replace("tls://", "tcp://")))
print(json.dumps(out))
"""


def test_local_cluster_refuses_other_processes(tmp_path):
    """The sweep's own cluster runs a function; a second local process, without the
    cluster's credentials or with credentials of its own, cannot."""
    from contextlib import ExitStack

    from interfacelab.sweep.runner import _client

    with ExitStack() as stack:
        client = _client(None, 1, stack)
        scheduler = client.scheduler.address
        (worker,) = client.scheduler_info()["workers"]
        assert scheduler.startswith("tls://127.0.0.1:") and worker.startswith("tls://127.0.0.1:")
        assert client.submit(os.getpid).result(timeout=30) != os.getpid()  # it works for us
        p = subprocess.run(
            [sys.executable, "-c", _INTRUDER, scheduler, worker],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert p.returncode == 0, p.stderr[-2000:]
        result = json.loads(p.stdout.strip().splitlines()[-1])
    assert set(result) == {"plain", "plain tcp", "own credentials", "raw worker"}
    assert all(v.startswith("refused") for v in result.values()), result


def _group_processes(pgid: int) -> list[int]:
    """Live (not zombie) processes of the process group ``pgid``."""
    found = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            stat = Path(f"/proc/{d}/stat").read_text()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if int(fields[2]) == pgid and fields[0] != "Z":
            found.append(int(d))
    return found


def _wait_gone(pgid: int, timeout: float = 20.0) -> list[int]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        left = _group_processes(pgid)
        if not left:
            return []
        time.sleep(0.2)
    return _group_processes(pgid)


def _spawn(args, **kw):
    return subprocess.Popen(
        [sys.executable, "-m", "interfacelab", *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        **kw,
    )


def _kill_group(p):
    if p.poll() is None:
        p.kill()
    try:
        p.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        pass
    try:
        os.killpg(p.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def _run_limited(args, nbytes, timeout=300):
    """The CLI in a subprocess under ulimit -f ``nbytes`` (SIGXFSZ ignored); none left behind."""
    p = _spawn(args, preexec_fn=file_size_limit(nbytes))
    try:
        stdout, stderr = p.communicate(timeout=timeout)
        left = _wait_gone(p.pid)
    finally:
        _kill_group(p)
    assert left == [], left
    return p.returncode, stdout, stderr


def test_file_size_limit_refuses_a_bridge_sweep_before_any_work(cli, tmp_path):
    """Under ulimit -f 64 kB a bridge run's interfaces file (about 160 kB) cannot be
    written: one line naming the run's file, exit 2, nothing made (the physics test below
    stops a running sweep and resumes it)."""
    spec = _write(tmp_path, "b.toml", BRIDGE)
    out = tmp_path / "out"
    code, stdout, stderr = _run_limited(["sweep", spec, "-o", out, "--no-progress"], 64 << 10)
    assert code == 2, (code, stderr)
    assert stderr.count("\n") == 1 and stderr.startswith("interfacelab: error: "), stderr
    assert "/interfaces.h5: " in stderr and "65.5 kB" in stderr and stdout == ""
    assert not out.exists()


VORONOI_SMALL = """
model = "voronoi"
replicates = 2
seed = 3
[grid]
length = 6
kt = 0.005
gamma0 = 0.02
steps = 20000
save_every = 100
"""


@pytest.mark.physics
def test_file_size_limit_stops_a_running_sweep_and_it_resumes_bit_identically(cli, tmp_path):
    """Voronoi runs reach ulimit -f 128 kB after their first frames: the sweep stops with
    one line, exit 2, a valid manifest, every run's frames so far readable and no
    temporary file; without the limit the same command resumes the runs, and each ends
    bit for bit equal to the single uninterrupted command (about 2 min on 2 cores)."""
    spec = _write(tmp_path, "v.toml", VORONOI_SMALL)
    out = tmp_path / "out"
    args = ["sweep", spec, "-o", out, "--workers", "2", "--no-progress"]
    code, stdout, stderr = _run_limited(args, 128 << 10)
    assert code == 2, (code, stderr)
    assert stderr.count("\n") == 1 and stderr.startswith("interfacelab: error: run "), stderr
    assert "file-size limit" in stderr and "run the same command to resume" in stderr
    manifest = json.loads((out / "manifest.json").read_text())
    assert len(manifest["runs"]) == 2 and list(out.rglob("done.json")) == []
    assert [f for f in out.rglob("*") if ".tmp-" in f.name] == []
    for sim in out.glob("runs/*/simulation.h5"):
        with h5py.File(sim, "r") as f:
            assert f["snapshots/positions"].shape[0] == f["snapshots/time"].shape[0] >= 1

    res = cli.json(*args)
    assert (res["runs"], res["done"], res["failed"]) == (2, 2, [])
    manifest = json.loads((out / "manifest.json").read_text())
    for run in manifest["runs"]:
        single = tmp_path / f"{run['id']}.h5"
        cli(
            "simulate",
            "voronoi",
            "--length",
            6,
            "--kt",
            0.005,
            "--gamma0",
            0.02,
            "--steps",
            20000,
            "--save-every",
            100,
            "--seed",
            run["seed"],
            "-o",
            single,
        )
        with h5py.File(out / run["files"]["simulation"], "r") as a, h5py.File(single, "r") as b:
            assert a["snapshots/positions"].shape == b["snapshots/positions"].shape
            assert np.array_equal(a["snapshots/positions"][...], b["snapshots/positions"][...])


def _moment(out: Path, pid: int, when: str) -> bool:
    """Whether a sweep writing ``out`` (process ``pid``) has reached the moment ``when``."""
    if when == "starting":  # worker processes exist, the cluster is not up yet
        return len(_group_processes(pid)) >= 3 and not (out / "manifest.json").exists()
    pattern = {"started": "runs/*", "simulating": "runs/*/simulation.h5"}[when]
    return bool(list(out.glob(pattern)))


def _signal_sweep(tmp_path, signum, when):
    """Start a Voronoi sweep, send ``signum`` at the moment ``when`` (:func:`_moment`),
    check that it ends with one line, exit 130, a valid manifest and no process left."""
    spec = _write(tmp_path, "v.toml", VORONOI)
    out = tmp_path / "vout"
    p = _spawn(["sweep", spec, "-o", out, "--workers", "2", "--no-progress"])
    try:
        deadline = time.monotonic() + 120
        while not _moment(out, p.pid, when) and time.monotonic() < deadline:
            assert p.poll() is None, p.communicate()
            time.sleep(0.02)
        assert _moment(out, p.pid, when), f"not {when} within 120 s"
        assert len(_group_processes(p.pid)) >= 3  # the sweep, its workers, their tracker
        p.send_signal(signum)
        stdout, stderr = p.communicate(timeout=60)
        left = _wait_gone(p.pid)
    finally:
        _kill_group(p)
    assert left == [], left
    assert p.returncode == 130, (p.returncode, stderr)
    if when == "starting":
        assert (
            stderr == "interfacelab: error: interrupted; no run was started, nothing was written\n"
        )
        assert not out.exists()
        return
    assert stderr == (
        f"interfacelab: error: interrupted; 0 of 2 runs done and kept in {out}; "
        "run the same command again to resume\n"
    )
    manifest = json.loads((out / "manifest.json").read_text())
    assert [r["status"] for r in manifest["runs"]] == ["pending", "pending"]


@pytest.mark.parametrize(
    ("signum", "when"),
    [(signal.SIGINT, "started"), (signal.SIGTERM, "started"), (signal.SIGINT, "starting")],
)
def test_signal_shuts_the_cluster_down(tmp_path, signum, when):
    """Ctrl-C or SIGTERM while the cluster starts or as soon as a run has started on a
    worker: the cluster (workers, nannies) is shut down, one line, exit 130."""
    _signal_sweep(tmp_path, signum, when)


@pytest.mark.physics
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_signal_while_simulating_shuts_the_cluster_down(tmp_path, signum):
    """As above, once the runs write their simulation files (after the workers compiled)."""
    _signal_sweep(tmp_path, signum, "simulating")

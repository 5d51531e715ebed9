"""Nothing lost: cell simulations under a file-size limit, SIGTERM at random moments, two
writers of one file, readers of a running simulation, ragged files of older versions,
and the bounds of the size-like options."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from interfacelab.errors import DiskFullError, InputError
from interfacelab.io.lock import OutputLock, lock_path
from interfacelab.io.superblock import lookup3, status_flags
from interfacelab.io.trajectory import read_snapshots
from interfacelab.workflows.extract import extract_snapshot_file
from interfacelab.workflows.simulate import simulate_vertex_file, simulate_voronoi_file
from tests.cli.subprocesses import run_cli
from tests.cli.test_cli_voronoi import wait_for_frames

VORONOI = dict(length=8, kt=0.005, gamma0=0.02, dt=0.01, seed=3)
ARGS = ["--length", "8", "--kt", "0.005", "--gamma0", "0.02", "--dt", "0.01", "--seed", "3"]


def assert_one_error_line(err: str, *words: str) -> str:
    errors = [line for line in err.splitlines() if "error:" in line]
    assert len(errors) == 1, err
    assert "Traceback" not in err and "internal error" not in err, err
    for w in words:
        assert w in errors[0], (w, errors[0])
    return errors[0]


def assert_consistent(path, frames: int | None = None) -> int:
    """Every per-frame dataset equally long, matching the checkpoint; no frame of zeros."""
    with h5py.File(path, "r") as f:
        g = f["snapshots"]
        lengths = {k: d.shape[0] for k, d in g.items() if d.maxshape and d.maxshape[0] is None}
        n = set(lengths.values())
        assert len(n) == 1, lengths
        (n,) = n
        steps = f["checkpoint/slot_step"][...]
        slot = int(np.argmax(steps))
        assert steps[slot] >= 0
        assert int(f[f"checkpoint/slot{slot}/counters"][-1]) == n
        main = "vertices" if "vertices" in g else "positions"
        pos = g[main][...]
        assert np.all(np.abs(pos).reshape(n, -1).max(axis=1) > 0)  # no frame of zeros
        assert int(g["step"][-1]) == int(steps[slot])
    if frames is not None:
        assert n == frames
    return n


# ---------------------------------------------------------------- full disk / size limit


@pytest.mark.parametrize("model", ["voronoi", "vertex"])
def test_file_size_limit_keeps_every_reported_frame_and_resume_is_bit_identical(
    model, tmp_path
):
    steps, every = 6000, 100
    args = ["simulate", model, *ARGS, "--steps", steps, "--save-every", every, "--no-progress"]
    whole = tmp_path / "whole.h5"
    run = {"voronoi": simulate_voronoi_file, "vertex": simulate_vertex_file}[model]
    run(whole, steps=steps, save_every=every, progress=False, **VORONOI)
    part = tmp_path / "part.h5"
    limit = 260_000 if model == "voronoi" else 330_000
    code, out, err = run_cli(*args, "-o", part, limit=limit)
    assert code == 2 and out == "", (code, out, err)
    line = assert_one_error_line(err, "file-size limit", "frames kept", "--resume")
    kept = int(line.split("; ")[-2].split()[0])
    assert 3 <= kept < steps // every + 1, line
    assert_consistent(part, kept)
    assert part.stat().st_size <= limit
    extracted = extract_snapshot_file(part, tmp_path / "i.h5")
    assert extracted["frames"] == kept
    # the limit lifted, the run continues and ends exactly as the uninterrupted one
    res = run(part, steps=steps, save_every=every, progress=False, resume=True, **VORONOI)
    assert res["frames"] == steps // every + 1
    a, b = read_snapshots(whole), read_snapshots(part)
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.series["energy"], b.series["energy"])
    assert not lock_path(part).exists()


def test_a_write_that_fails_for_lack_of_space_ends_at_the_last_complete_frame(tmp_path):
    """The space check is bypassed, so HDF5 itself hits the limit mid-frame: the file is
    cut back to its last frame with a checkpoint, and resumes bit for bit."""
    part = tmp_path / "part.h5"
    script = f"""
import resource, signal, sys
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
import interfacelab.io.trajectory as t
t.free_space = lambda path: 1 << 40
t.TrajectoryWriter._require_space = lambda self, need: None
from interfacelab.cli.entry import run
resource.setrlimit(resource.RLIMIT_FSIZE, (150_000, 150_000))
sys.argv = ["interfacelab", "simulate", "voronoi", *{ARGS!r}, "--steps", "6000",
            "--save-every", "100", "-o", {str(part)!r}, "--no-progress"]
run()
"""
    proc = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr[-2000:])
    lines = proc.stderr.splitlines()  # the disk warning as the run starts, then our line
    assert all(x.startswith(("warning: ", "interfacelab: error: ")) for x in lines), lines
    assert len(lines) <= 2, lines  # no library noise
    line = assert_one_error_line(proc.stderr, "file-size limit", "frames kept")
    kept = int(line.split("; ")[-2].split()[0])
    assert kept >= 3
    assert read_snapshots(part).positions.shape[0] == kept
    whole = tmp_path / "whole.h5"
    simulate_voronoi_file(whole, steps=6000, save_every=100, progress=False, **VORONOI)
    simulate_voronoi_file(
        tmp_path / "part.h5", steps=6000, save_every=100, progress=False, resume=True, **VORONOI
    )
    a, b = read_snapshots(whole), read_snapshots(tmp_path / "part.h5")
    np.testing.assert_array_equal(a.positions, b.positions)


def test_a_disk_that_cannot_hold_the_run_is_announced_and_ends_cleanly(tmp_path, monkeypatch):
    import interfacelab.io.trajectory as t
    import interfacelab.limits as limits
    import interfacelab.workflows.streaming as streaming

    # a disk with 300 kB free that fills as the file grows
    room = 300_000
    real = limits.free_space

    def fake_free(path):
        size = sum(p.stat().st_size for p in tmp_path.glob("*.h5"))
        return min(real(path), max(room - size, 0))

    for module in (t, limits, streaming):  # the writer's checks and the up-front warning
        monkeypatch.setattr(module, "free_space", fake_free)
    warnings = []
    out = tmp_path / "v.h5"
    with pytest.raises(DiskFullError, match="frames kept") as e:
        simulate_voronoi_file(
            out, steps=20000, save_every=100, progress=False, on_warning=warnings.append,
            **VORONOI,
        )
    assert len(warnings) == 1 and "201 frames need about" in warnings[0]
    kept = int(str(e.value).split("; ")[-2].split()[0])
    assert_consistent(out, kept)


# ---------------------------------------------------------------- signals


def start_long_run(path, **kw):
    """A Voronoi run far too long to finish by itself, in a subprocess (the caller ends it)."""
    return subprocess.Popen(
        [sys.executable, "-m", "interfacelab", "simulate", "voronoi", *ARGS,
         "--steps", "10000000", "--save-every", "100", "-o", str(path), "--no-progress"],
        stdout=kw.get("stdout", subprocess.PIPE),
        stderr=kw.get("stderr", subprocess.PIPE),
        text=True,
    )


def _sigterm_trial(path, delay, after_first_frame=False):
    """SIGTERM ``delay`` s after the start (or after the first frame was written)."""
    proc = start_long_run(path)
    try:
        if after_first_frame:
            wait_for_frames(path, 1, proc)
        time.sleep(delay)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)  # a SIGTERM that is ignored fails here
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return proc.returncode, err


def _check_stopped_run(path, code, err, reference):
    if code == -signal.SIGTERM:  # before Python set up its handlers: nothing was written
        assert not path.exists()
        return None
    assert code in (2, 130), (code, err)  # 130: while Python was still importing
    assert_one_error_line(err, "interrupted")
    if code == 130 or not path.exists():
        assert "no output was written" in err
        return None
    try:
        n = assert_consistent(path)
    except OSError as e:
        raise AssertionError((code, err)) from e
    assert f"{n} frames kept" in err
    assert not lock_path(path).exists()
    res = extract_snapshot_file(path, path.with_suffix(".i.h5"))
    assert res["frames"] == n and res["missing_frames"] == []
    # resume two frames further: bit-identical with the uninterrupted reference
    last = int(read_snapshots(path).series["step"][-1])
    simulate_voronoi_file(
        path, steps=last + 200, save_every=100, progress=False, resume=True, **VORONOI
    )
    got = read_snapshots(path)
    assert got.positions.shape[0] == n + 2
    np.testing.assert_array_equal(got.positions, reference.positions[: n + 2])
    return n


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "ref.h5"
    simulate_voronoi_file(out, steps=60000, save_every=100, progress=False, **VORONOI)
    return read_snapshots(out)


@pytest.mark.parametrize("delay, after_first_frame", [(0.05, False), (1.0, False), (0.3, True)])
def test_sigterm_leaves_a_consistent_file_that_resumes_bit_for_bit(
    tmp_path, reference, delay, after_first_frame
):
    path = tmp_path / "t.h5"
    code, err = _sigterm_trial(path, delay, after_first_frame)
    n = _check_stopped_run(path, code, err, reference)
    if after_first_frame:
        assert n is not None and n >= 1


@pytest.mark.physics
def test_sigterm_at_twenty_random_moments(tmp_path, reference):
    """Six moments in the first second (imports, set-up), fourteen while frames stream."""
    rng = np.random.default_rng(12)
    trials = [(float(d), False) for d in rng.uniform(0, 1, 6)]
    trials += [(float(d), True) for d in rng.uniform(0, 1.5, 14)]
    kept = []
    for i, (delay, after) in enumerate(trials):
        path = tmp_path / f"t{i}.h5"
        code, err = _sigterm_trial(path, delay, after)
        kept.append(_check_stopped_run(path, code, err, reference))
    assert all(k is not None and k >= 1 for k in kept[6:]), kept


# ---------------------------------------------------------------- concurrency


def test_a_second_writer_is_refused_and_a_reader_follows_the_run(cli, tmp_path):
    path = tmp_path / "same.h5"
    proc = start_long_run(path)
    try:
        wait_for_frames(path, 4, proc)  # 3 frames with their checkpoints at least
        err = cli.fails(
            "simulate", "voronoi", *ARGS, "--steps", "400", "-o", path, "--force",
            match="being written by another interfacelab process",
        )
        assert f"PID {proc.pid}" in err
        err = cli.fails(
            "simulate", "voronoi", *ARGS, "--steps", "20000000", "--save-every", "100",
            "-o", path, "--resume", match=f"PID {proc.pid}",
        )
        info = cli("info", path)
        assert f"being written by PID {proc.pid}" in info.stderr
        s = read_snapshots(path)
        assert s.positions.shape[0] >= 3 and any("being written" in w for w in s.warnings)
        res = cli.json("extract", path, "-o", tmp_path / "live.h5")
        assert res["frames"] >= 3 and any(f"PID {proc.pid}" in w for w in res["warnings"])
        assert proc.poll() is None  # the run went on
    finally:
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2 and "frames kept" in err
    assert_consistent(path)


def test_atomic_outputs_refuse_a_second_writer(tmp_path):
    from interfacelab.io.points import write_spectrum_csv

    out = tmp_path / "s.csv"
    with OutputLock(out):  # taken and given back
        assert lock_path(out).read_text().strip() == str(os.getpid())
    assert not lock_path(out).exists()
    child = subprocess.Popen(
        [sys.executable, "-c",
         "import sys, time; from interfacelab.io.lock import OutputLock;"
         f"l = OutputLock({str(out)!r}).acquire(); print('held', flush=True); time.sleep(30)"],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout.readline().strip() == "held"
        with pytest.raises(InputError, match=f"PID {child.pid}"):
            write_spectrum_csv(out, np.ones(3), np.ones(3), np.ones(3))
        assert not out.exists()
    finally:
        child.kill()
        child.wait()
        child.stdout.close()
    write_spectrum_csv(out, np.ones(3), np.ones(3), np.ones(3))  # the dead holder is no obstacle
    assert out.exists() and not lock_path(out).exists()


# ---------------------------------------------------------------- damaged and old files


def test_a_ragged_file_of_an_older_version_reads_the_common_frames(cli, tmp_path):
    path = tmp_path / "r.h5"
    simulate_voronoi_file(path, steps=1400, save_every=100, progress=False, **VORONOI)
    with h5py.File(path, "a") as f:  # as left by SIGTERM in version 0.2.0
        for name in ("positions", "time"):
            d = f["snapshots"][name]
            d.resize(16, axis=0)
            d[15] = d[14]
    s = read_snapshots(path)
    assert s.positions.shape[0] == 15
    assert any("different lengths" in w for w in s.warnings)
    res = cli.json("extract", path, "-o", tmp_path / "i.h5")
    assert res["frames"] == 15


def test_a_killed_writer_leaves_a_file_that_resume_and_readers_open(tmp_path):
    path = tmp_path / "k.h5"
    proc = start_long_run(path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_for_frames(path, 4, proc)  # a frame counts once its checkpoint is written too
    finally:
        proc.kill()
        proc.wait()
    assert status_flags(path) != 0  # marked "open for write" by the killed writer
    n = read_snapshots(path).positions.shape[0]
    assert n >= 3
    last = int(read_snapshots(path).series["step"][-1])
    simulate_voronoi_file(
        path, steps=last + 100, save_every=100, progress=False, resume=True, **VORONOI
    )
    assert status_flags(path) == 0
    assert_consistent(path)


def test_lookup3_matches_the_reference_values():
    # Bob Jenkins' lookup3.c self-test values of hashlittle()
    assert lookup3(b"") == 0xDEADBEEF
    assert lookup3(b"", 0xDEADBEEF) == 0xBD5B7DDE
    assert lookup3(b"Four score and seven years ago") == 0x17770551
    assert lookup3(b"Four score and seven years ago", 1) == 0xCD628161


# ---------------------------------------------------------------- bounds and resume


@pytest.mark.parametrize(
    "extra, match",
    [
        (["--seed", "-1"], "--seed must lie in 0.."),
        (["--seed", "99999999999999999999"], "--seed must lie in 0.."),
        (["--steps", str(10**27)], "--steps must lie in 0.."),
        (["--length", "1e9"], "--length must be <= 100000"),
        (["--length", "30000"], "of memory"),
        (["--save-every", "0"], "--save-every must lie in 1.."),
    ],
)
def test_absurd_options_are_one_clean_line(cli, tmp_path, extra, match):
    out = tmp_path / "x.h5"
    t0 = time.perf_counter()
    cli.fails("simulate", "voronoi", *ARGS, *extra, "-o", out, match=match)
    assert time.perf_counter() - t0 < 10
    assert list(tmp_path.iterdir()) == []


def test_resume_with_fewer_steps_says_why_not(cli, tmp_path):
    out = tmp_path / "v.h5"
    cli("simulate", "voronoi", *ARGS, "--steps", "400", "--save-every", "100", "-o", out)
    cli.fails(
        "simulate", "voronoi", *ARGS, "--steps", "200", "--save-every", "100", "-o", out,
        "--resume", match="already at step 400, beyond --steps 200",
    )
    res = cli.json(
        "simulate", "voronoi", *ARGS, "--steps", "400", "--save-every", "100", "-o", out,
        "--resume",
    )
    assert res["steps_run"] == 0 and "nothing to run" in res["warnings"][0]


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write read-only files")
def test_resume_of_a_read_only_file_is_one_clean_line(cli, tmp_path):
    out = tmp_path / "v.h5"
    cli("simulate", "voronoi", *ARGS, "--steps", "200", "--save-every", "100", "-o", out)
    out.chmod(0o444)
    cli.fails(
        "simulate", "voronoi", *ARGS, "--steps", "400", "--save-every", "100", "-o", out,
        "--resume", match="read-only",
    )


def test_an_output_under_a_file_is_one_clean_line(cli, tmp_path):
    (tmp_path / "plain").write_text("x")
    cli.fails(
        "simulate", "voronoi", *ARGS, "--steps", "20", "-o", tmp_path / "plain" / "v.h5",
        match="is not a folder",
    )


# ---------------------------------------------------------------- Ctrl-C everywhere


@pytest.fixture(scope="module")
def interfaces_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("sig")
    sim = d / "sim.h5"
    simulate_voronoi_file(sim, steps=4000, save_every=10, progress=False, **VORONOI)
    extract_snapshot_file(sim, d / "i.h5")
    return d / "i.h5"


def wait_for_handler(pid, sig, timeout=30.0):
    """Wait until process ``pid`` catches ``sig`` (its Python code has started); Linux."""
    status = f"/proc/{pid}/status"
    if not os.path.exists(status):
        time.sleep(0.5)
        return
    deadline = time.time() + timeout
    while time.time() < deadline:
        try:
            with open(status) as fh:
                caught = next(int(x.split()[1], 16) for x in fh if x.startswith("SigCgt:"))
        except (OSError, StopIteration):
            return
        if caught & (1 << (int(sig) - 1)):
            return
        time.sleep(0.005)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize("delay", [0.0, 0.3, 0.8])
def test_an_interrupted_spectrum_says_so_and_leaves_nothing(tmp_path, interfaces_file, sig, delay):
    out = tmp_path / "s.h5"
    proc = subprocess.Popen(
        [sys.executable, "-m", "interfacelab", "spectrum", str(interfaces_file), "-o", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        wait_for_handler(proc.pid, signal.SIGTERM)
        time.sleep(delay)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode in (0, 130), (proc.returncode, err)  # never death by the signal
    if proc.returncode == 0:  # it finished first: a whole output
        assert out.exists()
    elif out.exists():  # stopped while reporting: the output is whole and the line says so
        assert err.endswith(f"interfacelab: error: interrupted; only {out} was written\n"), err
        assert sorted(tmp_path.iterdir()) == [out]
        h5py.File(out, "r").close()
    else:
        assert err == "interfacelab: error: interrupted; no output was written\n"
        assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------- full disk: extract, spectrum


@pytest.fixture(scope="module")
def two_channel_movie(tmp_path_factory):
    import tifffile

    rng = np.random.default_rng(4)
    frames, h, w = 6, 96, 160
    y = np.arange(h)[:, None]
    x = np.arange(w)[None, :]
    movie = np.zeros((frames, 2, h, w), np.uint16)
    for t in range(frames):
        front = 80 + 6 * np.sin(2 * np.pi * y / 48 + t) + rng.normal(0, 1, (h, 1))
        a = (x < front).astype(float)
        movie[t, 0] = 200 + 1500 * a + rng.normal(0, 40, (h, w))
        movie[t, 1] = 200 + 1500 * (1 - a) + rng.normal(0, 40, (h, w))
    path = tmp_path_factory.mktemp("movie") / "m.tif"
    tifffile.imwrite(path, movie, imagej=True, metadata={"axes": "TCYX"})
    return path


@pytest.mark.parametrize("overlay", [False, True])
def test_extract_under_a_file_size_limit_is_one_line_and_leaves_nothing(
    tmp_path, two_channel_movie, overlay
):
    out = tmp_path / "o" / "i.h5"
    extra = ["--overlay", tmp_path / "o" / "ov.mp4"] if overlay else []
    args = ["extract", two_channel_movie, "-o", out, "--pixel-size", "1", *extra]
    code, _, err = run_cli(*args, limit=12_000)
    assert code == 2, (code, err)
    assert err.count("\n") == 1 and "file-size limit" in err and "Traceback" not in err, err
    # no output, no temporary file (the folder itself is not made when the limit is seen
    # before any work)
    folder = tmp_path / "o"
    assert not folder.exists() or [p.name for p in folder.iterdir()] == []
    code, _, err = run_cli(*args)  # the limit lifted
    assert code == 0, err
    assert out.exists()


def test_spectrum_under_a_file_size_limit_is_one_line_and_leaves_nothing(
    tmp_path, interfaces_file
):
    before = interfaces_file.read_bytes()
    out = tmp_path / "s.h5"
    code, _, err = run_cli("spectrum", interfaces_file, "-o", out, "--plot", tmp_path / "s.png",
                           limit=20_000)
    assert code == 2 and err.count("\n") == 1 and "file-size limit" in err, (code, err)
    assert list(tmp_path.iterdir()) == []
    assert interfaces_file.read_bytes() == before  # the input is intact
    code, _, err = run_cli("spectrum", interfaces_file, "-o", out, "--plot", tmp_path / "s.png")
    assert code == 0, err
    assert out.exists() and (tmp_path / "s.png").exists()

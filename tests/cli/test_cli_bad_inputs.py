"""Bad and edge-case inputs of simulate bridge, extract, spectrum, export, info and fit:
each ends in one ``interfacelab: error:`` line on stderr (never "internal error", never a
traceback), exit code 2, within 10 s, and leaves nothing in the output folder; damaged
stacks are read as the movie they describe, with the lost frames listed missing."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from tests.cli.subprocesses import run_cli
from tests.conftest import sine_rows, write_points_csv

#: The memory the tests pretend to have (bytes): the bounds do not depend on the machine.
FAKE_MEMORY = 8 << 30
LIMIT_S = 10.0


@pytest.fixture(autouse=True)
def _fixed_memory(monkeypatch):
    import interfacelab.limits

    monkeypatch.setattr(interfacelab.limits, "available_memory", lambda: FAKE_MEMORY)


def listing(folder) -> list[str]:
    return sorted(os.listdir(folder))


def fails_cleanly(cli, folder, *args, match: str) -> str:
    """Run ``args``; one clean error line naming ``match``, exit 2, fast, no leftovers."""
    before = listing(folder)
    t0 = time.perf_counter()
    result = cli(*args, code=None)
    wall = time.perf_counter() - t0
    err = result.stderr
    assert result.exit_code == 2, (result.exit_code, result.stdout, err)
    assert err.count("\n") == 1 and err.endswith("\n"), repr(err)
    assert err.startswith("interfacelab"), err
    assert "error:" in err and "internal error" not in err and "Traceback" not in err, err
    assert match in err, (match, err)
    assert wall < LIMIT_S, wall
    assert listing(folder) == before
    return err


def two_channel_frames(n_frames: int = 6, size: int = 64) -> np.ndarray:
    """(T, C, Y, X) uint8: channel 0 bright left of a wavy vertical line, channel 1 right."""
    x = np.arange(size)[None, :]
    out = np.empty((n_frames, 2, size, size), np.uint8)
    for t in range(n_frames):
        h = size / 2 + 4 * np.sin(np.arange(size) / 5 + t)
        a = x < h[:, None]
        out[t, 0] = np.where(a, 180, 10)
        out[t, 1] = np.where(a, 14, 120)
    return out


@pytest.fixture
def movie(tmp_path):
    import tifffile

    path = tmp_path / "in" / "movie.tif"
    path.parent.mkdir(exist_ok=True)
    tifffile.imwrite(path, two_channel_frames(), imagej=True, metadata={"axes": "TCYX"})
    return path


@pytest.fixture
def bridge_file(cli, tmp_path):
    path = tmp_path / "in" / "bridge.h5"
    cli("simulate", "bridge", "--samples", "40", "--length", "32", "-o", path)
    return path


@pytest.fixture
def out(tmp_path):
    folder = tmp_path / "out"
    folder.mkdir()
    return folder


# ------------------------------------------------------------------ simulate bridge


@pytest.mark.parametrize(
    "args, match",
    [
        (["--samples", "1000000000000"], "--samples 1000000000000 x --length 100"),
        (["--length", "100000000", "--samples", "1000"], "lower --samples or --length"),
        (["--length", "1000000000", "--samples", "1"], "of memory, more than the 4.3 GB"),
        (["--samples", "0"], "--samples must be >= 1"),
        (["--samples", "-5"], "got -5"),
        (["--seed", "-1"], "--seed must lie in 0..9223372036854775807"),
        (["--seed", "99999999999999999999"], "--seed must lie in 0..9223372036854775807"),
        (["--length", "1e9"], "--length"),
    ],
)
def test_bridge_sizes_and_seeds(cli, out, args, match):
    fails_cleanly(cli, out, "simulate", "bridge", *args, "-o", out / "b.h5", match=match)


def test_bridge_memory_bound_is_what_it_measures():
    # 48 B per step was measured as 43 B (peak RSS over the baseline, 2e7 steps); the bound
    # lets through what fits and refuses twice that
    from interfacelab.models.bridge import MEMORY_PER_STEP, check_bridge_size

    fits = int(0.5 * FAKE_MEMORY / MEMORY_PER_STEP / 1000) // 2
    assert check_bridge_size(3, fits, 1000) == (3, fits, 1000)
    with pytest.raises(Exception, match="--samples"):
        check_bridge_size(3, 4 * fits, 1000)


def _run_limited(args, fsize: int, timeout: float = 60.0):
    return run_cli(*args, limit=fsize, timeout=timeout)


def test_bridge_file_larger_than_the_space_left_is_refused_up_front(out):
    # ulimit -f 100 kB: 1000 bridges of length 100 write about 1.2 MB (10.5 B per step)
    code, _, err = _run_limited(
        ["simulate", "bridge", "--samples", "1000", "-o", out / "b.h5"], 100_000
    )
    assert code == 2, err
    assert err.count("\n") == 1 and "would write about 1.2 MB" in err, err
    assert "lower --samples or --length" in err
    assert listing(out) == []


# ------------------------------------------------------------------ extract


@pytest.mark.parametrize("sigma", ["1e9", "1e5", "16"])
def test_extract_sigma_against_the_frame(cli, movie, out, sigma):
    fails_cleanly(
        cli,
        out,
        "extract",
        movie,
        "--sigma",
        sigma,
        "-o",
        out / "e.h5",
        match="--sigma must be < 16 pixels (a quarter of the smaller side of the frames of",
    )


def test_extract_sigma_against_the_roi(cli, movie, out):
    fails_cleanly(
        cli,
        out,
        "extract",
        movie,
        "--sigma",
        "8",
        "--roi",
        "0,0,30,64",
        "-o",
        out / "e.h5",
        match="--sigma must be < 7.5 pixels (a quarter of the smaller side of the --roi",
    )


def test_extract_interfaces_against_the_frame(cli, movie, out):
    fails_cleanly(
        cli,
        out,
        "extract",
        movie,
        "--interfaces",
        "1000000000",
        "-o",
        out / "e.h5",
        match="--interfaces must be <= 64, the longer side of the frames of",
    )


def test_float_tiff_with_nan_is_a_missing_frame_and_a_clean_error(cli, tmp_path, out):
    import tifffile

    frames = two_channel_frames(1).astype(np.float32)
    frames[0, 0, 10, 12] = np.nan
    path = tmp_path / "nan.tif"
    tifffile.imwrite(path, frames, imagej=True, metadata={"axes": "TCYX"})
    err = fails_cleanly(
        cli, out, "extract", path, "-o", out / "e.h5", match="1 NaN or infinite pixel(s)"
    )
    assert "x=12, y=10" in err and "--roi" in err and "Remove NaNs" in err
    # cropped away, the frame is used
    res = cli.json("extract", path, "--roi", "20,0,64,64", "-o", out / "e.h5")
    assert res["frames_found"] == 1 and res["missing_frames"] == []


def _truncated(path, fraction: float):
    data = path.read_bytes()
    cut = path.with_name(f"cut_{path.name}")
    cut.write_bytes(data[: int(len(data) * fraction)])
    return cut


@pytest.mark.parametrize("imagej", [True, False])
def test_truncated_two_channel_stack_keeps_its_layout(cli, tmp_path, out, imagej):
    import tifffile

    path = tmp_path / "stack.tif"
    kw = {"imagej": True} if imagej else {}
    tifffile.imwrite(path, two_channel_frames(), metadata={"axes": "TCYX"}, **kw)
    cut = _truncated(path, 0.5)
    result = cli("extract", cut, "-o", out / "e.h5", "--json")
    res = json.loads(result.stdout)
    # six two-channel frames, as the file describes: three read, three listed missing
    assert res["frames"] == 6 and res["mode"] == "two-channel"
    assert res["missing_frames"] == [3, 4, 5] and res["frames_found"] == 3
    assert any("truncated or damaged" in w and "6 T x 2 C" in w for w in res["warnings"])
    assert "tifffile" not in result.stderr  # tifffile's log went into our warnings
    assert listing(out) == ["e.h5"]


def test_truncated_stack_without_readable_frames_is_an_error(cli, tmp_path, out):
    import tifffile

    path = tmp_path / "stack.tif"
    tifffile.imwrite(path, two_channel_frames(), imagej=True, metadata={"axes": "TCYX"})
    cut = _truncated(path, 0.05)  # the header and part of the first plane
    fails_cleanly(cli, out, "extract", cut, "-o", out / "e.h5", match=str(cut))


def _png_cut_short(path):
    import cv2

    img = (np.random.default_rng(0).random((256, 256)) * 255).astype(np.uint8)
    ok, buf = cv2.imencode(".png", img)
    path.write_bytes(buf.tobytes()[: buf.size * 6 // 10])


@pytest.mark.parametrize(
    "name, want",
    [
        ("movie.mp4", "cannot read video (unreadable, truncated or unsupported codec)"),
        ("cut.png", "not a readable image (OpenCV cannot decode it: libpng error: "),
    ],
)
def test_library_noise_stays_off_stderr(tmp_path, out, name, want):
    bad = tmp_path / name
    if name.endswith(".mp4"):
        bad.write_bytes(b"this is not a video\n" * 100)
    else:
        _png_cut_short(bad)
    t0 = time.perf_counter()
    code, stdout, err = _run_limited(["extract", bad, "-o", out / "e.h5"], 1 << 30)
    assert time.perf_counter() - t0 < 3 * LIMIT_S  # a fresh interpreter: imports included
    assert code == 2 and stdout == ""
    # one line, ours: no "moov atom not found" / "libpng error" printed before it
    assert err.startswith(f"interfacelab: error: {bad}: {want}") and err.count("\n") == 1, err
    assert listing(out) == []


def test_corrupt_vertex_topology(cli, tmp_path, out):
    import h5py

    sim = tmp_path / "vx.h5"
    cli("simulate", "vertex", "--length", "6", "--steps", "20", "--save-every", "10", "-o", sim)
    with h5py.File(sim, "a") as f:
        n_vertices = f["snapshots/vertices"].shape[1]
        cv = f["snapshots/cell_vertices"]
        row = cv[1, 3]
        row[0] = 100000
        cv[1, 3] = row
    fails_cleanly(
        cli,
        out,
        "extract",
        sim,
        "-o",
        out / "e.h5",
        match=f"snapshots/cell_vertices: frame 1, cell 3 names vertex 100000, outside "
        f"0..{n_vertices - 1} (damaged vertex topology)",
    )
    with h5py.File(sim, "a") as f:
        cv = f["snapshots/cell_vertices"]
        row = cv[1, 3]
        row[0] = 0
        cv[1, 3] = row
        cc = f["snapshots/cell_counts"]
        counts = cc[1]
        counts[3] = 0
        cc[1] = counts
    fails_cleanly(
        cli,
        out,
        "extract",
        sim,
        "-o",
        out / "e.h5",
        match="cell 3 has 0 vertices; a loop needs 3..",
    )


# ------------------------------------------------------------------ spectrum


def test_spectrum_points_sane_maximum(cli, bridge_file, out):
    fails_cleanly(
        cli,
        out,
        "spectrum",
        bridge_file,
        "--points",
        "1000000000",
        "-o",
        out / "s.h5",
        match="--points must be <= 1048576 (2^20); got --points 1000000000",
    )


def test_spectrum_points_against_memory(cli, bridge_file, out, monkeypatch):
    import interfacelab.limits
    from interfacelab.analysis.spectrum import MAX_POINTS

    # 40 interfaces x 2^20 points x 48 B = 2.0 GB, more than half of 2 GB
    monkeypatch.setattr(interfacelab.limits, "available_memory", lambda: 2_000_000_000)
    fails_cleanly(
        cli,
        out,
        "spectrum",
        bridge_file,
        "--points",
        str(MAX_POINTS),
        "-o",
        out / "s.h5",
        match="--points 1048576 for 40 interfaces would need 2.0 GB of memory, more than the "
        "1.0 GB this command may use; lower --points",
    )


# ------------------------------------------------------------------ unwritable outputs


@pytest.fixture
def a_file(tmp_path):
    path = tmp_path / "out" / "plain_file"
    path.parent.mkdir(exist_ok=True)
    path.write_text("not a folder\n")
    return path


def test_output_under_a_regular_file(cli, movie, bridge_file, a_file, tmp_path):
    folder = a_file.parent
    csv = write_points_csv(tmp_path / "p.csv", sine_rows(frames=2))
    cases = [
        ("spectrum", bridge_file, "-o", a_file / "s.h5"),
        ("export", bridge_file, "-o", a_file / "e.csv"),
        ("extract", movie, "-o", a_file / "e.h5"),
        ("extract", csv, "--period", "16", "-o", a_file / "e.h5"),
        ("simulate", "bridge", "--samples", "10", "-o", a_file / "b.h5"),
        ("spectrum", bridge_file, "-o", folder / "s.h5", "--plot", a_file / "s.png"),
        ("fit", "cwt", bridge_file, "--plot", a_file / "f.png"),
    ]
    for args in cases:
        fails_cleanly(cli, folder, *args, match=f"{a_file} is not a folder")


@pytest.mark.skipif(not os.path.isdir("/sys/kernel"), reason="needs Linux's /sys")
def test_output_in_a_folder_nobody_may_write(cli, movie, bridge_file):
    # /sys refuses new files to every user, root included
    for args in (
        ("spectrum", bridge_file, "-o", "/sys/il_test.h5"),
        ("export", bridge_file, "-o", "/sys/il_test.csv"),
        ("extract", movie, "-o", "/sys/il_test.h5"),
        ("simulate", "bridge", "--samples", "10", "-o", "/sys/il_test.h5"),
    ):
        fails_cleanly(cli, "/sys", *args, match="cannot write in /sys (permission denied)")


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write in a read-only folder")
def test_read_only_output_folder(cli, movie, bridge_file, tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        for args in (
            ("spectrum", bridge_file, "-o", folder / "s.h5"),
            ("export", bridge_file, "-o", folder / "e.csv"),
            ("extract", movie, "-o", folder / "e.h5"),
        ):
            fails_cleanly(cli, folder, *args, match="permission denied")
    finally:
        folder.chmod(0o700)


# ------------------------------------------------------------------ stale temporaries


def _killed_writer(folder, name: str) -> tuple[int, str]:
    """A process that made ``.NAME.tmp-PID`` in ``folder`` and was SIGKILLed."""
    code = (
        "import os, sys, time\n"
        f"p = os.path.join({str(folder)!r}, '.{name}.tmp-%d' % os.getpid())\n"
        "open(p, 'w').write('partial')\n"
        "print(p, flush=True)\n"
        "time.sleep(60)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        tmp = proc.stdout.readline().strip()
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()
    assert os.path.exists(tmp)
    return proc.pid, tmp


def test_stale_temporaries_of_killed_runs_are_removed(cli, movie, out):
    _, dead = _killed_writer(out, "e.h5")
    alive = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        live_tmp = out / f".e.h5.tmp-{alive.pid}"
        live_tmp.write_text("another run, still writing")
        other = out / ".other.h5.tmp-1"  # another output's: not ours to judge
        other.write_text("x")
        res = cli.json("extract", movie, "-o", out / "e.h5")
        assert res["frames"] == 6
        assert not os.path.exists(dead)
        assert live_tmp.exists() and other.exists()
    finally:
        alive.kill()
        alive.wait()


def test_sigkilled_extract_leaves_nothing_after_the_next_run(cli, tmp_path, out):
    import tifffile

    movie = tmp_path / "long.tif"
    tifffile.imwrite(movie, two_channel_frames(24, 96), imagej=True, metadata={"axes": "TCYX"})
    args = ["extract", movie, "-o", out / "e.h5", "--overlay", out / "o.mp4", "--no-progress"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "interfacelab", *map(str, args)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 60
        while proc.poll() is None and time.monotonic() < deadline:
            if any(n.startswith(".o.tmp-") for n in os.listdir(out)):
                break  # the overlay is being streamed: kill it there
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    left = [n for n in listing(out) if ".tmp-" in n]
    if not left:
        pytest.skip("the run ended before it could be killed mid-write")
    res = cli.json(*args, "--force")
    assert res["frames"] == 24 and res["frames_found"] == 24
    assert listing(out) == ["e.h5", "o.mp4"]


def test_remove_stale_temporaries_names(tmp_path):
    from interfacelab.io.atomic import remove_stale_temporaries

    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    dead = proc.pid
    names = [
        f".o.h5.tmp-{dead}",  # an HDF5 output's
        f".ov.tmp-{dead}.mp4",  # an overlay's (.STEM.tmp-PID.SUFFIX)
        f".o.h5.tmp-{os.getpid()}",  # this process's own
        f".o.h5.tmp-{dead}x",  # not a temporary name
        ".o.h5.tmp-99999999999999999999",  # no such PID
    ]
    for n in names:
        (tmp_path / n).write_text("x")
    assert {p.name for p in remove_stale_temporaries(tmp_path / "o.h5")} == {
        names[0],
        names[4],
    }
    assert {p.name for p in remove_stale_temporaries(tmp_path / "ov.mp4")} == {names[1]}
    assert sorted(listing(tmp_path)) == sorted([names[2], names[3]])


# ------------------------------------------------------------------ inputs of info, fit, export


def test_damaged_and_foreign_inputs(cli, bridge_file, movie, tmp_path, out):
    cut = _truncated(bridge_file, 0.1)
    for args, match in [
        (("info", cut), "not an HDF5 file (or it is damaged)"),
        (("info", movie), "not an HDF5 file"),
        (("fit", "cwt", cut), "not an HDF5 file"),
        (("fit", "bridge", cut), "not an HDF5 file"),
        (("fit", "cwt", movie), "not an HDF5 file"),
        (("export", cut, "-o", out / "e.csv"), "not an HDF5 file"),
        (("spectrum", cut, "-o", out / "s.h5"), "not an HDF5 file"),
        (("extract", cut, "-o", out / "e.h5"), "not an HDF5 file"),
        (("fit", "cwt", bridge_file, "--q2-max", "-1"), "q2_max"),
        (("fit", "cwt", bridge_file, "--q2-max", "nan"), "q2_max"),
    ]:
        fails_cleanly(cli, out, *args, match=match)

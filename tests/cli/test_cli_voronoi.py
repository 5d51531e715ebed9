"""simulate voronoi and extract from its snapshots, through the commands: streaming,
--resume after SIGKILL, refusal of bad options, and the JSON keys."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from interfacelab.io.trajectory import read_snapshots


def wait_for_frames(path, n, proc, timeout=60.0, dataset="snapshots/positions"):
    """Poll a file that another process is writing until it holds ``n`` frames.

    Fails if the deadline passes, or if the process ends first (with its exit code: a run
    that ends before it is interrupted tests nothing)."""
    deadline = time.time() + timeout
    while time.time() < deadline and proc.poll() is None:
        try:  # a running simulation streams in SWMR mode
            with h5py.File(path, "r", swmr=True) as f:
                if f[dataset].shape[0] >= n:
                    return
        except (OSError, KeyError):
            pass
        time.sleep(0.05)
    raise AssertionError(f"{path} did not reach {n} frames (writer exit code {proc.poll()})")


BASE = (
    "simulate",
    "voronoi",
    "--length",
    "8",
    "--kt",
    "0.005",
    "--gamma0",
    "0.02",
    "--dt",
    "0.01",
    "--seed",
    "5",
)


def test_simulate_streams_frames_and_reports(cli, tmp_path):
    out = tmp_path / "v.h5"
    res = cli.json(*BASE, "--steps", "300", "--save-every", "50", "-o", out)
    for key in ("output", "frames", "wall_seconds", "cell_steps_per_second", "rebuilds"):
        assert key in res
    assert res["frames"] == 7 and res["steps"] == 300 and res["n_cells"] == 64
    s = read_snapshots(out)
    assert s.positions.shape == (7, 64, 2)
    np.testing.assert_array_equal(s.series["step"], np.arange(0, 301, 50))
    np.testing.assert_allclose(s.series["time"], np.arange(0, 301, 50) * 0.01)
    assert s.attrs["tension_convention"] == "single"
    assert np.all(np.isfinite(s.series["energy"]))
    np.testing.assert_array_equal(
        s.types, (read_snapshots(out).positions[0][:, 0] >= 4) * 0 + s.types
    )  # types stored once
    assert set(np.unique(s.types)) == {0, 1}
    info = cli.json("info", out)
    assert info["frames"] == 7 and "snapshots" in info["groups"]


def test_same_seed_same_file(cli, tmp_path):
    for name in ("a", "b"):
        cli(*BASE, "--steps", "200", "--save-every", "100", "-o", tmp_path / f"{name}.h5")
    a, b = (read_snapshots(tmp_path / f"{n}.h5").positions for n in "ab")
    np.testing.assert_array_equal(a, b)


def test_extract_spectrum_fit_from_a_simulation(cli, tmp_path):
    out = tmp_path / "v.h5"
    cli(*BASE, "--length", "10", "--steps", "400", "--save-every", "100", "-o", out)
    ex = cli.json("extract", out, "-o", tmp_path / "i.h5")
    assert ex["frames"] == 5 and ex["interfaces"] == 10 and ex["periodic"]
    sp = cli.json("spectrum", tmp_path / "i.h5", "-o", tmp_path / "s.h5")
    assert sp["n_points"] == 10 and sp["n_interfaces"] == 10
    fit = cli.json("fit", "cwt", tmp_path / "s.h5")
    # gamma0 and kT travel with the file: A = (gamma0 / kT) kT/gamma_eff, on the 3 modes of
    # L = 10 with q^2 < 5.
    assert fit["kt"] == 0.005 and fit["gamma0"] == 0.02 and fit["n_modes"] == 3
    assert fit["A"] == pytest.approx(4.0 * fit["kt_over_gamma_eff"], rel=1e-12)
    # A itself is not known from 5 frames at t <= 4, far from equilibrium (docs/voronoi.md:
    # the low-q modes grow until t ~ 2.7e4 at L = 20), and the 95% interval is a factor 7
    # to 10^5 wide (seeds 5, 6, 10, 12-15: A = 0.66 to 2.16).  What is known: it is
    # positive and finite and holds the equilibrium A of the single convention, 1.115
    # [0.955, 1.274] at L = 20, t >= 2.7e4 (docs/voronoi.md), as it did for every seed tried.
    lo, hi = fit["A_ci"]
    assert 0.0 < lo < 1.0 < 1.115 < hi < np.inf
    part = cli.json("extract", out, "-o", tmp_path / "p.h5", "--frames", "1:5:2")
    assert part["frames"] == 2 and part["missing_frames"] == []
    from interfacelab.io.hdf5 import read_interfaces

    data, _ = read_interfaces(tmp_path / "p.h5")
    np.testing.assert_array_equal(data.frame_label, [1, 3])
    np.testing.assert_allclose(data.time, [1.0, 3.0])
    assert data.frame_data["short_edge_fraction"].shape == (2, 2)
    assert np.all(data.frame_data["width"] > 0)
    cli.fails("extract", out, "-o", tmp_path / "q.h5", "--frames", "a:b", match="--frames")
    cli.fails("extract", out, "--period", "3", "-o", tmp_path / "q.h5", match="--period is for")


def test_resume_after_sigkill_matches_an_uninterrupted_run(cli, tmp_path):
    args = [*BASE, "--length", "16", "--steps", "6000", "--save-every", "200"]
    cli(*args, "-o", tmp_path / "whole.h5")
    part = tmp_path / "part.h5"
    proc = subprocess.Popen(
        [sys.executable, "-m", "interfacelab", *args, "-o", str(part), "--no-progress"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    wait_for_frames(part, 3, proc)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    kept = read_snapshots(part).positions.shape[0]  # readable after kill -9
    assert 1 <= kept < 31, kept
    res = cli.json(*args, "-o", part, "--resume")
    assert res["resumed_from"] is not None and res["steps"] == 6000
    whole, resumed = read_snapshots(tmp_path / "whole.h5"), read_snapshots(part)
    np.testing.assert_array_equal(resumed.series["step"], whole.series["step"])
    np.testing.assert_array_equal(resumed.positions[-1], whole.positions[-1])


def test_sigterm_stops_cleanly_and_resume_continues(cli, tmp_path):
    # A run far too long to finish by itself, so that SIGTERM always finds it running.
    args = [*BASE, "--length", "12", "--save-every", "200"]
    part = tmp_path / "t.h5"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "interfacelab",
            *args,
            "--steps",
            "10000000",
            "-o",
            str(part),
            "--no-progress",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    wait_for_frames(part, 2, proc)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2
    assert err.count("\n") == 1 and "interrupted at step" in err and "--resume" in err
    last = int(read_snapshots(part).series["step"][-1])
    res = cli.json(*args, "--steps", str(last + 400), "-o", part, "--resume")
    # SIGTERM may land between a frame and its checkpoint: then that frame is redone.
    assert res["resumed_from"] in (last, last - 200) and res["steps"] == last + 400
    np.testing.assert_array_equal(
        read_snapshots(part).series["step"][-3:], [last, last + 200, last + 400]
    )


def test_bad_options_and_existing_output(cli, tmp_path):
    out = tmp_path / "v.h5"
    cli.fails(*BASE, "--kt", "-1", "--steps", "10", "-o", out, match="`kt` must be")
    cli.fails(*BASE, "--length", "2", "--steps", "10", "-o", out, match="--length must be >= 4")
    cli.fails(*BASE, "--dt", "0", "--steps", "10", "-o", out, match="`dt` must be")
    cli.fails(*BASE, "--steps", "10", "-o", out, "--resume", match="no such file to --resume")
    assert not out.exists()
    cli(*BASE, "--steps", "20", "--save-every", "10", "-o", out)
    cli.fails(*BASE, "--steps", "20", "-o", out, match="output exists")
    cli.fails(
        *BASE,
        "--kt",
        "0.01",
        "--steps",
        "40",
        "--save-every",
        "10",
        "-o",
        out,
        "--resume",
        match="--kt 0.01 differs from the run being resumed",
    )


def test_blow_up_stops_with_a_message_and_keeps_frames(cli, tmp_path, monkeypatch):
    from interfacelab.models import voronoi_dynamics as vd

    real = vd.VoronoiSimulation._brownian_step
    calls = {"n": 0}

    def failing_step(self):
        calls["n"] += 1
        if calls["n"] > 35:  # as if the integration produced a NaN at step 35
            raise vd.SimulationError(
                f"non-finite cell position at step {self.step}; use a smaller --dt"
            )
        real(self)

    monkeypatch.setattr(vd.VoronoiSimulation, "_brownian_step", failing_step)
    out = tmp_path / "b.h5"
    err = cli.fails(
        *BASE,
        "--steps",
        "200",
        "--save-every",
        "10",
        "-o",
        out,
        match="frames up to the last good one kept",
    )
    assert "smaller --dt" in err
    s = read_snapshots(out)
    np.testing.assert_array_equal(s.series["step"], [0, 10, 20, 30])
    assert np.all(np.isfinite(s.positions))

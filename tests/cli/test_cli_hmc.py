"""simulate voronoi|vertex --dynamics hmc through the commands: the step and acceptance
reported, bitwise resume (also after SIGKILL), and refusals in one line."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import h5py
import numpy as np
import pytest

from interfacelab.io.trajectory import read_snapshots
from tests.cli.test_cli_voronoi import wait_for_frames


def base(model):
    return (
        "simulate", model, "--length", "6", "--kt", "0.01", "--gamma0", "0.05",
        "--dt", "0.02", "--seed", "4", "--dynamics", "hmc", "--relax-steps", "500",
    )  # fmt: skip


@pytest.mark.parametrize("model", ["voronoi", "vertex"])
def test_hmc_reports_its_tuned_step_and_acceptance(cli, tmp_path, model):
    out = tmp_path / "h.h5"
    res = cli.json(*base(model), "--steps", "1000", "--save-every", "100", "-o", out)
    assert res["dynamics"] == "hmc" and res["trajectories"] == 100
    tune = res["hmc_tuning"]
    assert tune["dt_start"] == 0.02 and tune["trajectories"] == 50
    assert res["hmc_dt"] == tune["dt"] > 0.03  # the tuning lengthened the step
    assert 0.6 < res["acceptance"] <= 1.0
    s = read_snapshots(out)
    assert s.attrs["hmc_dt"] == res["hmc_dt"]
    # frames every 100 steps of the tuned dt
    np.testing.assert_allclose(np.diff(s.series["time"]), 100 * res["hmc_dt"], rtol=1e-12)
    with h5py.File(out) as f:
        p = dict(f["parameters"].attrs)
    assert p["hmc_length"] == 10 and p["hmc_friction"] == 0.1 and p["dt"] == 0.02
    text = cli(*base(model), "--steps", "1000", "--save-every", "100", "-o", out, "--force")
    assert "hmc: dt" in text.stdout and "acceptance" in text.stdout
    assert "hmc tuning: dt 0.02 ->" in text.stdout


@pytest.mark.parametrize("model", ["voronoi", "vertex"])
def test_hmc_resume_is_bitwise(cli, tmp_path, model):
    whole, part = tmp_path / "whole.h5", tmp_path / "part.h5"
    cli(*base(model), "--steps", "1000", "--save-every", "100", "-o", whole)
    cli(*base(model), "--steps", "500", "--save-every", "100", "-o", part)
    res = cli.json(*base(model), "--steps", "1000", "--save-every", "100", "-o", part, "--resume")
    assert res["resumed_from"] == 500 and res["trajectories"] == 100
    a, b = read_snapshots(whole), read_snapshots(part)
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.series["time"], b.series["time"])
    np.testing.assert_array_equal(a.series["energy"], b.series["energy"])
    cli.fails(
        *base(model), "--steps", "1000", "--save-every", "100", "-o", part, "--resume",
        "--hmc-friction", "0.2", match="--hmc-friction 0.2 differs",
    )  # fmt: skip


def test_hmc_resume_after_sigkill_matches_an_uninterrupted_run(cli, tmp_path):
    args = [*base("voronoi"), "--length", "12", "--steps", "20000", "--save-every", "500"]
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
    res = cli.json(*args, "-o", part, "--resume")
    assert res["resumed_from"] is not None and res["steps"] == 20000
    whole, resumed = read_snapshots(tmp_path / "whole.h5"), read_snapshots(part)
    np.testing.assert_array_equal(resumed.series["step"], whole.series["step"])
    np.testing.assert_array_equal(resumed.positions, whole.positions)


def test_hmc_refusals(cli, tmp_path):
    out = tmp_path / "x.h5"
    b = base("voronoi")
    cli.fails(*b, "--steps", "105", "-o", out, match="--steps must be a multiple of --hmc-length")
    cli.fails(
        *b, "--steps", "100", "--save-every", "15", "-o", out,
        match="--save-every must be a multiple of --hmc-length (10)",
    )  # fmt: skip
    cli.fails(*b, "--steps", "100", "--kt", "0", "-o", out, match="--kt must be > 0")
    cli.fails(
        *b, "--steps", "100", "--hmc-length", "0", "-o", out, match="--hmc-length must lie in 1.."
    )
    cli.fails(
        *b, "--steps", "100", "--hmc-friction", "0", "-o", out, match="`hmc_friction` must be"
    )
    cli.fails(
        *b,
        "--steps",
        "100",
        "--hmc-acceptance",
        "1",
        "-o",
        out,
        match="--hmc-acceptance must be < 1",
    )
    assert not out.exists()

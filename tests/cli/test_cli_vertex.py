"""simulate vertex and extract from its snapshots, through the commands."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from interfacelab.io.trajectory import read_snapshots
from interfacelab.models.t1 import check_topology
from interfacelab.models.vertex import network_from_cells
from interfacelab.models.vertex_network import VertexNetwork
from tests.cli.test_cli_voronoi import wait_for_frames

BASE = (
    "simulate",
    "vertex",
    "--length",
    "10",
    "--kt",
    "0.005",
    "--gamma0",
    "0.02",
    "--dt",
    "0.01",
    "--seed",
    "3",
)


def test_simulate_vertex_streams_frames_with_topology(cli, tmp_path):
    out = tmp_path / "x.h5"
    res = cli.json(*BASE, "--steps", "1000", "--save-every", "250", "-o", out)
    for key in ("output", "frames", "wall_seconds", "cell_steps_per_second", "t1"):
        assert key in res
    assert res["frames"] == 5 and res["n_cells"] == 100 and res["n_vertices"] == 200
    assert res["t1"] > 0
    s = read_snapshots(out)
    assert s.model == "vertex" and s.positions.shape == (5, 200, 2)
    counts = s.arrays["cell_counts"]
    assert counts.shape == (5, 100) and np.all(counts.sum(axis=1) == 600)
    # Every stored frame is a valid 3-fold network on the torus.
    for f in range(5):
        cv = s.arrays["cell_vertices"][f]
        vv, vc = network_from_cells(cv, counts[f], 200)
        check_topology(VertexNetwork(s.positions[f], vv, vc, cv, counts[f], s.box))
    info = cli.json("info", out)
    assert info["frames"] == 5 and info["snapshots"]["model"] == "vertex"


def test_extract_spectrum_fit_from_a_vertex_run(cli, tmp_path):
    out = tmp_path / "x.h5"
    cli(*BASE, "--steps", "600", "--save-every", "200", "-o", out)
    ex = cli.json("extract", out, "-o", tmp_path / "i.h5")
    assert ex["frames"] == 4 and ex["interfaces"] == 8 and ex["missing_frames"] == []
    cli("spectrum", tmp_path / "i.h5", "-o", tmp_path / "s.h5")
    fit = cli.json("fit", "cwt", tmp_path / "s.h5")
    # kT and gamma0 travel with the file: A = (gamma0 / kT) kT/gamma_eff, on the 3 modes of
    # L = 10 with q^2 < 5.
    assert fit["kt"] == 0.005 and fit["gamma0"] == 0.02 and fit["n_modes"] == 3
    assert fit["A"] == pytest.approx(4.0 * fit["kt_over_gamma_eff"], rel=1e-12)
    # A itself is not known from 4 frames at t <= 6: the interface is far from equilibrium
    # (it takes t ~ 1e4 at L = 20, docs/vertex.md) and 4 frames x 2 interfaces leave 95%
    # intervals a factor 10 to 10^5 wide (seeds 3-11: A = 0.69 to 1.72).  What is known: the
    # interval is positive and finite and holds the equilibrium A = 1.0 that docs/vertex.md
    # measured at L = 20, t = 4e4 (it did for every seed tried).
    lo, hi = fit["A_ci"]
    assert 0.0 < lo < 1.0 < hi < np.inf


def test_vertex_resume_after_sigkill_matches_an_uninterrupted_run(cli, tmp_path):
    args = [*BASE, "--length", "16", "--steps", "5000", "--save-every", "200"]
    cli(*args, "-o", tmp_path / "whole.h5")
    part = tmp_path / "part.h5"
    proc = subprocess.Popen(
        [sys.executable, "-m", "interfacelab", *args, "-o", str(part), "--no-progress"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    wait_for_frames(part, 3, proc, dataset="snapshots/vertices")
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    res = cli.json(*args, "-o", part, "--resume")
    assert res["resumed_from"] is not None and res["steps"] == 5000
    whole, resumed = read_snapshots(tmp_path / "whole.h5"), read_snapshots(part)
    np.testing.assert_array_equal(resumed.series["step"], whole.series["step"])
    np.testing.assert_array_equal(resumed.positions[-1], whole.positions[-1])
    np.testing.assert_array_equal(
        resumed.arrays["cell_vertices"][-1], whole.arrays["cell_vertices"][-1]
    )


def test_vertex_bad_options(cli, tmp_path):
    out = tmp_path / "x.h5"
    cli.fails(*BASE, "--t1-length", "0", "--steps", "10", "-o", out, match="`t1_length` must be")
    cli.fails(*BASE, "--t1-length", "0.7", "--steps", "10", "-o", out, match="--t1-length must be")
    cli.fails(*BASE, "--kt", "-1", "--steps", "10", "-o", out, match="`kt` must be")
    assert not out.exists()

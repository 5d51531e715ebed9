"""The command line of a start that was re-typed for its islands: simulate's --json `start`,
its warning-free run, and the line `info` gives (docs/voronoi.md, "Starts without islands")."""

from __future__ import annotations

# L = 12, seed 6: its relaxation at dt = 0.01 cuts one cell off (tests/unit/test_start_islands.py)
ARGS = (
    "simulate", "voronoi", "--length", "12", "--steps", "20", "--save-every", "10",
    "--kt", "0.001", "--gamma0", "0.64", "--dt", "0.01", "--tension-convention", "cellgpu",
    "--dynamics", "hmc", "--relax-steps", "500",
)  # fmt: skip


def test_simulate_reports_the_retyped_start_and_info_says_so(cli, tmp_path):
    out = tmp_path / "s.h5"
    res = cli.json(*ARGS, "--seed", "6", "-o", out)
    assert res["start"] == {"islands": 1, "retypings": 1, "islands_left": 0}
    line = cli("info", out).stdout.splitlines()[2]
    assert line.startswith("  snapshots: 3 frames of 144 cells")
    assert "start re-typed 1 time(s): its relaxation had left 1 cell(s) cut off" in line
    # a start without islands says nothing of it
    plain = tmp_path / "p.h5"
    assert cli.json(*ARGS, "--seed", "7", "-o", plain)["start"]["retypings"] == 0
    assert "re-typed" not in cli("info", plain).stdout

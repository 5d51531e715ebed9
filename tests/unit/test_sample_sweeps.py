"""The bundled paper-scale sweep specifications parse, pass every up-front check and plan
the runs they say (7 sizes x 2 starts x 5 replicates, x 2 conventions for Voronoi), each
as long as its size needs."""

from __future__ import annotations

from pathlib import Path

import pytest

from interfacelab.sweep.runner import check_sweep, plan_sweep
from interfacelab.sweep.spec import load_spec

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


@pytest.mark.parametrize(
    ("name", "runs"),
    [("sweep_paper_scale_voronoi.toml", 140), ("sweep_paper_scale_vertex.toml", 70)],
)
def test_paper_scale_sweeps_are_valid(tmp_path, name, runs):
    spec = load_spec(SAMPLES / name)
    check_sweep(spec, tmp_path / "study")
    planned, _ = plan_sweep(spec, tmp_path / "study")
    assert len(planned) == runs
    lengths = {r["params"]["length"] for r in planned}
    assert lengths == {55, 60, 65, 70, 80, 90, 100}
    assert {r["params"]["initial_roughness"] for r in planned} == {0.0, 2.0}
    assert all(r["params"]["dynamics"] == "hmc" for r in planned)
    assert not (tmp_path / "study").exists()  # checking and planning write nothing
    # each run as long as its size needs ([[cases]]): steps and burn grow with L
    by_model = {}
    for r in planned:
        key = r["params"].get("tension_convention", "vertex")
        p = r["params"]
        by_model.setdefault(key, {})[p["length"]] = (
            p["steps"], p["save_every"], r["analysis"]["t_min"]
        )  # fmt: skip
    for per_length in by_model.values():
        rows = [per_length[n] for n in sorted(per_length)]
        assert all(a[0] < b[0] and a[2] < b[2] for a, b in zip(rows[:-1], rows[1:], strict=True))
        assert all(1000 <= steps / every <= 2000 for steps, every, _ in rows)

"""Blow-up detection of the cell models and the up-front --dt advice (issue 12, item 5).

Thresholds and their measurements: interfacelab/models/stability.py.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from interfacelab.errors import InputError
from interfacelab.io.trajectory import read_snapshots
from interfacelab.models import stability
from interfacelab.models.stability import dt_warning
from interfacelab.models.vertex_dynamics import VertexSimulation
from interfacelab.models.vertex_network import vertex_network_from_points
from interfacelab.models.voronoi_dynamics import (
    SimulationError,
    VoronoiSimulation,
    random_positions,
    strip_types,
)
from interfacelab.workflows.simulate import simulate_vertex_file, simulate_voronoi_file

SMALL = dict(length=6.0, kt=0.005, gamma0=0.02, seed=0, progress=False)


def _make(model: str, L: int = 6, seed: int = 0, **kw):
    box = float(L)
    pos = random_positions(L * L, box, seed)
    types = strip_types(pos, box)
    kw = dict(dict(dt=0.01, kt=0.005, gamma0=0.02, seed=seed), **kw)
    if model == "voronoi":
        return VoronoiSimulation(pos, types, box, **kw)
    return VertexSimulation(vertex_network_from_points(pos, box), types, **kw)


def _fails(fn, out, **kw) -> tuple[str, float]:
    t0 = time.perf_counter()
    with pytest.raises(InputError) as info:
        fn(out, **SMALL, **kw)
    return str(info.value), time.perf_counter() - t0


def _check_kept(out, last_step: int) -> np.ndarray:
    """Every kept frame readable, finite, with a sane energy; returns their steps."""
    s = read_snapshots(out)
    steps = np.asarray(s.series["step"])
    assert steps.size >= 1 and steps[-1] <= last_step
    energy = np.asarray(s.series["energy"])
    assert np.all(np.isfinite(energy))
    # a Poisson start has ~1 per cell; the energy bound is 10 (kA + p0^2 + kT + 1) = 180;
    # the frames of a dt = 0.3 blow-up reach 2.1 per cell (seed 0, block noise)
    assert np.all(energy / 36 < 3.0), energy / 36
    return steps


@pytest.mark.parametrize(
    "fn, dt",
    [(simulate_vertex_file, 1e9), (simulate_voronoi_file, 1e9), (simulate_voronoi_file, 0.3)],
    ids=["vertex-1e9", "voronoi-1e9", "voronoi-0.3"],
)
def test_large_dt_stops_naming_dt_and_keeps_the_frames_before(tmp_path, fn, dt):
    out = tmp_path / "run.h5"
    msg, seconds = _fails(fn, out, dt=dt, steps=400, save_every=2)
    assert f"use a smaller --dt (now {dt:g})" in msg and "blew up" in msg, msg
    if dt == 1e9:  # stopped at the first step: only the start was saved
        assert "frames up to the last good one kept" in msg, msg
    else:  # the frames of the 20 wild steps are kept and said to show the blow-up
        assert "of which those after step 0 already show the blow-up" in msg, msg
    assert seconds < 20, seconds  # measured 0.1-0.5 s once compiled
    step = int(msg.split(":")[0].split()[-1])
    # dt = 1e9: stopped at the first step (cells move ~1e10 cell sizes); dt = 0.3: the
    # sheet is scrambled from the first steps and stopped after 20 wild steps at most
    assert step == 1 if dt == 1e9 else 1 <= step <= stability.WILD_STEPS + 5, msg
    steps = _check_kept(out, step - 1)
    assert steps[0] == 0


@pytest.mark.parametrize(
    "thermostat, what", [("none", "cells moved"), ("nose-hoover", "the Nose-Hoover thermostat")]
)
def test_md_blow_up_stops_too(tmp_path, thermostat, what):
    msg, _ = _fails(
        simulate_voronoi_file,
        tmp_path / "md.h5",
        dt=1e9,
        steps=50,
        save_every=5,
        dynamics="md",
        thermostat=thermostat,
    )
    assert msg.startswith(f"step 1: {what}") and "smaller --dt (now 1e+09)" in msg, msg


def test_persistent_wild_steps_record_the_last_good_step():
    sim = _make("voronoi", dt=0.3)
    with pytest.raises(SimulationError) as info:
        sim.run(200)
    e = info.value
    assert e.step == sim.step + 1
    assert "smaller --dt (now 0.3)" in str(e) and str(e).startswith(f"step {e.step}: ")
    assert 0 <= e.last_good_step < e.step


def test_energy_bound_and_triangulation_failure_name_dt():
    sim = _make("vertex")
    sim._e_limit = 0.5 * sim.e_quad  # as if the energy ran away
    with pytest.raises(SimulationError, match=r"^step 1: energy per cell .* smaller --dt"):
        sim.run(1)

    from interfacelab.models.delaunay import TriangulationError

    sim = _make("voronoi")

    def broken(positions):
        raise TriangulationError("coincident points")

    sim.delaunay.repair = broken
    with pytest.raises(SimulationError, match=r"^step 1: the Delaunay triangulation cannot"):
        sim.run(3)
    with pytest.raises(SimulationError, match=r"^relaxation step 1: .*smaller --dt"):
        sim.relax(3)


@pytest.mark.parametrize("model", ["voronoi", "vertex"])
def test_runs_at_the_defaults_never_come_near_the_limits(model):
    """dt = 0.01, kT = 0.005 from a Poisson start, 3 seeds x 1500 steps (L = 6).

    Measured: no wild step at all; after the first 20 steps the rms displacement per
    step is <= 0.019 (limit 0.5) and the largest <= 0.057 (limit 2); E / N <= 0.9
    (bound 180).
    """
    rms_max = far_max = 0.0
    for seed in range(3):
        sim = _make(model, seed=seed)
        n = sim.coordinates.shape[0]
        for k in range(1500):
            sim.run(1)
            assert sim._wild == 0
            if k >= 20:
                rms_max = max(rms_max, math.sqrt(sim._move_stats[2] / n))
                far_max = max(far_max, math.sqrt(sim._move_stats[1]))
        assert sim.energy / sim.n_cells < 1.2
    print(f"\n{model}: rms <= {rms_max:.3g}, largest <= {far_max:.3g} per step")
    assert rms_max < 0.03 < stability.STEP_RMS_LIMIT
    assert far_max < 0.1 < stability.STEP_MAX_LIMIT


def test_the_poisson_transient_at_ten_times_the_paper_dt_is_not_a_blow_up():
    """dt = 0.1 (Voronoi): the first steps move cells by many cell sizes (rms > 1),
    the sheet relaxes; measured longest wild streak 1-2 of the 20 allowed."""
    for seed in range(3):
        sim = _make("voronoi", seed=seed, dt=0.1)
        longest = 0
        for _ in range(300):
            sim.run(1)
            longest = max(longest, sim._wild)
        assert longest <= 5, (seed, longest)


def test_dt_warning():
    for model in ("voronoi", "vertex"):
        for dynamics in ("brownian", "md"):
            assert dt_warning(model, 0.01, dynamics=dynamics) is None
        for dt in (0.3, 1e9):
            w = dt_warning(model, dt)
            assert w.startswith(f"--dt {dt:g} is large") and "use --dt" in w, w
    # measured blow-ups: Voronoi from dt = 0.175, vertex from 0.05-0.06 (defaults)
    assert 0.15 <= stability.blowup_dt("voronoi") <= 0.2
    assert 0.045 <= stability.blowup_dt("vertex") <= 0.06
    assert dt_warning("voronoi", 0.08) is None and dt_warning("voronoi", 0.1) is not None
    assert dt_warning("vertex", 0.025) is None and dt_warning("vertex", 0.03) is not None
    # stiffer sheets get a smaller advised dt; cellGPU's convention doubles gamma0
    assert dt_warning("voronoi", 0.07, ka=10.0) is not None
    assert stability.blowup_dt("voronoi", gamma0=1.0, tension="cellgpu") < stability.blowup_dt(
        "voronoi", gamma0=1.0
    )
    with pytest.raises(ValueError):
        dt_warning("bridge", 0.01)

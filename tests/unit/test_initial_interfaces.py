"""Pre-roughened starts (``--initial-roughness A0``): the drawn interfaces carry A0 times
the capillary-wave spectrum, A0 = 0 is today's flat strips, and bad starts are refused."""

from __future__ import annotations

import numpy as np
import pytest

from interfacelab.errors import InputError
from interfacelab.io.trajectory import read_snapshots
from interfacelab.models.initial_interfaces import (
    capillary_interfaces,
    cwt_mode_variance,
    rough_strip_types,
)
from interfacelab.models.voronoi_dynamics import random_positions, strip_types
from interfacelab.workflows.simulate import (
    simulate_vertex_file,
    simulate_voronoi_file,
    start_types,
)


def test_the_modes_carry_a0_times_the_cwt_spectrum():
    """<|FFT(h)_k / n|^2> over 1600 seeds = A0 kT / (gamma0 L q^2)."""
    box, a0, kt, gamma0, n = 40.0, 1.5, 0.01, 0.02, 256
    y = np.arange(n) * box / n
    acc = np.zeros((2, 20))
    seeds = 1600
    for seed in range(seeds):
        h = capillary_interfaces(box, a0, kt, gamma0, seed).heights(y)
        acc += np.abs(np.fft.rfft(h, axis=1)[:, 1:21] / n) ** 2
    q, var = cwt_mode_variance(box, a0, kt, gamma0)
    assert q.size == 20 and q[-1] == pytest.approx(np.pi)  # modes up to the cell scale
    ratio = acc / seeds / var
    # 64000 exponential draws: the mean ratio has a relative sd of 0.4 %; each of the
    # 40 (interface, mode) pairs one of 2.5 % (1600 draws)
    assert ratio.mean() == pytest.approx(1.0, abs=0.02)
    assert np.all(np.abs(ratio - 1.0) < 0.12), ratio
    # the stored Fourier amplitudes are the FFT's
    w = capillary_interfaces(box, a0, kt, gamma0, 7)
    c = np.fft.rfft(w.heights(y), axis=1)[:, 1:21] / n
    np.testing.assert_allclose(c, w.fourier_amplitudes(), rtol=1e-9, atol=1e-12)


def test_a0_zero_is_the_flat_strips_and_draws_nothing():
    pos = random_positions(400, 20.0, 3)
    flat = capillary_interfaces(20.0, 0.0, 0.005, 0.02, 3)
    assert not flat.coefficients.any()
    np.testing.assert_array_equal(rough_strip_types(pos, 20.0, flat), strip_types(pos, 20.0))
    params = {"initial_roughness": 0.0, "kt": 0.005, "gamma0": 0.02, "seed": 3}
    np.testing.assert_array_equal(start_types(pos, 20.0, params), strip_types(pos, 20.0))


def test_a0_zero_runs_are_bit_identical_to_runs_without_the_option(tmp_path):
    kw = {"length": 6.0, "steps": 40, "save_every": 20, "seed": 5, "progress": False}
    simulate_voronoi_file(tmp_path / "a.h5", **kw)
    simulate_voronoi_file(tmp_path / "b.h5", initial_roughness=0.0, **kw)
    a, b = read_snapshots(tmp_path / "a.h5"), read_snapshots(tmp_path / "b.h5")
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.types, b.types)
    np.testing.assert_array_equal(a.types, strip_types(random_positions(36, 6.0, 5), 6.0))
    assert a.parameters["initial_roughness"] == 0.0


def test_rough_types_follow_the_drawn_interfaces_and_keep_the_positions():
    box, seed = 30.0, 11
    pos = random_positions(900, box, seed)
    waves = capillary_interfaces(box, 2.0, 0.02, 0.02, seed)
    types = rough_strip_types(pos, box, waves)
    h_mid, h_edge = waves.heights(pos[:, 1])
    x = pos[:, 0]
    # type 0 between the edge interface and the middle one, x in [h_edge, L/2 + h_mid) mod L
    u = np.mod(x - h_edge, box)
    np.testing.assert_array_equal(types == 0, u < 0.5 * box + h_mid - h_edge)
    assert 0.4 < types.mean() < 0.6
    assert np.count_nonzero(types != strip_types(pos, box)) > 20  # the waves moved cells
    # the interfaces' own stream: the positions' stream is untouched, the seed repeats
    np.testing.assert_array_equal(
        rough_strip_types(pos, box, capillary_interfaces(box, 2.0, 0.02, 0.02, seed)), types
    )
    other = rough_strip_types(pos, box, capillary_interfaces(box, 2.0, 0.02, 0.02, seed + 1))
    assert np.count_nonzero(other != types) > 20


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"gamma0": 0.0}, "--initial-roughness 1 needs --gamma0 > 0"),
        ({"kt": 0.0}, "--initial-roughness 1 needs --gamma0 > 0 and --kt > 0"),
        ({"initial_roughness": -1.0}, "initial_roughness"),
        ({"initial_roughness": float("inf")}, "initial_roughness"),
    ],
)
def test_starts_without_a_cwt_amplitude_are_refused(tmp_path, kw, match):
    args = {"length": 6.0, "steps": 0, "initial_roughness": 1.0, "progress": False, **kw}
    with pytest.raises(InputError, match=match) as e:
        simulate_voronoi_file(tmp_path / "v.h5", **args)
    assert e.value.option == "initial_roughness"
    assert "\n" not in str(e.value)
    assert not (tmp_path / "v.h5").exists()
    with pytest.raises(InputError, match=match):
        simulate_vertex_file(tmp_path / "w.h5", **args)


def test_a_start_whose_strips_pinch_off_is_refused():
    pos = random_positions(144, 12.0, 0)
    waves = capillary_interfaces(12.0, 400.0, 0.05, 0.01, 0)
    with pytest.raises(InputError, match="--initial-roughness: the drawn interfaces leave a strip"):
        rough_strip_types(pos, 12.0, waves)
    with pytest.raises(InputError, match="needs --gamma0 > 0"):
        capillary_interfaces(12.0, 1.0, 0.05, 0.0, 0)


def test_vertex_runs_take_the_types_of_the_same_points(tmp_path):
    kw = {"length": 8.0, "steps": 0, "kt": 0.02, "gamma0": 0.02, "seed": 2, "progress": False}
    simulate_voronoi_file(tmp_path / "v.h5", initial_roughness=3.0, **kw)
    simulate_vertex_file(tmp_path / "w.h5", initial_roughness=3.0, **kw)
    v, w = read_snapshots(tmp_path / "v.h5"), read_snapshots(tmp_path / "w.h5")
    assert w.parameters["initial_roughness"] == 3.0
    np.testing.assert_array_equal(v.types, w.types)
    assert np.count_nonzero(v.types != strip_types(random_positions(64, 8.0, 2), 8.0)) > 0


def test_resume_refuses_a_different_initial_roughness(tmp_path):
    out = tmp_path / "v.h5"
    kw = {"length": 6.0, "kt": 0.02, "gamma0": 0.02, "save_every": 10, "progress": False}
    simulate_voronoi_file(out, steps=10, initial_roughness=2.0, **kw)
    with pytest.raises(
        InputError,
        match=r"--initial-roughness 0.0 differs from the run being "
        r"resumed \(2.0\)",
    ) as e:
        simulate_voronoi_file(out, steps=20, resume=True, **kw)
    assert e.value.option == "initial_roughness"
    res = simulate_voronoi_file(out, steps=20, resume=True, initial_roughness=2.0, **kw)
    assert res["frames"] >= 1


def test_the_initial_frame_of_a_long_run_fits_a_near_a0():
    """extract + spectrum of the initial frames: the per-mode A over the low modes (q <= 1,
    where the cell-scale scatter of a flat start adds < 0.1 at kT/gamma0 = 2), and ``fit
    cwt`` of the six frames jointly."""
    import interfacelab as il

    a0, kt, gamma0, box = 2.0, 0.04, 0.02, 40.0
    per_mode, flat, rough = [], [], []
    for seed in range(6):
        for a, into in ((a0, per_mode), (0.0, flat)):
            sim = il.simulate_voronoi(
                length=box, steps=0, kt=kt, gamma0=gamma0, initial_roughness=a, seed=seed
            )
            s = il.spectrum(il.extract(sim))
            q = np.asarray(s.q)
            low = q <= 1.0
            into.append(np.asarray(s.hk2)[low] * box * q[low] ** 2 * gamma0 / kt)
            if a:
                rough.append(s)
    a_rough = float(np.mean(per_mode))
    a_flat = float(np.mean(flat))
    print(f"initial frames, q <= 1: A = {a_rough:.3f} (A0 = {a0}), flat start {a_flat:.3f}")
    # 6 seeds x 2 interfaces x 6 modes = 72 exponential draws: sd 12 %
    assert a_flat < 0.1
    assert a_rough == pytest.approx(a0 + a_flat, rel=0.3)
    fit = il.fit_cwt(rough, q_range=(0.1, 1.0), unweighted=True)  # measured: 2.19 [1.86, 2.57]
    assert fit.n_modes == 36
    assert fit.A_ci[0] < a0 < fit.A_ci[1]
    assert fit.A == pytest.approx(a0, rel=0.25)


def test_a_sweep_grid_takes_initial_roughness_and_checks_it_before_starting():
    from interfacelab.sweep.runner import check_runs
    from interfacelab.sweep.spec import parse_spec

    grid = {
        "length": 6.0, "kt": 0.02, "gamma0": 0.02, "steps": 0, "save_every": 10,
        "initial_roughness": [0.0, 3.0],
    }  # fmt: skip
    spec = parse_spec({"model": "voronoi", "grid": grid})
    check_runs(spec)
    bad = parse_spec({"model": "vertex", "grid": {**grid, "gamma0": 0.0}})
    with pytest.raises(InputError, match="--initial-roughness 3 needs --gamma0 > 0"):
        check_runs(bad)

"""The public API's chain equals the command line's: every number of ``to_dict()`` equals
the command's ``--json`` for the same inputs, seed and options, with ``output=`` and in
memory alike.

Left out of the comparison, and only these: wall-clock figures (``wall_seconds``,
``cell_steps_per_second``, ``steps_per_second``: timings of this run, not results).
File names are compared after mapping the command's folder onto the API's (with
``output=``), or onto None (in memory: no file to name).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import interfacelab as il
from interfacelab.io.trajectory import read_snapshots

SAMPLES = Path(__file__).resolve().parents[2] / "samples"
WALL_CLOCK = {"wall_seconds", "cell_steps_per_second", "steps_per_second"}


def mapped(value, paths: dict[str, str | None]):
    """``value`` with the timings left out and the command's file names mapped."""
    if isinstance(value, dict):
        return {k: mapped(v, paths) for k, v in value.items() if k not in WALL_CLOCK}
    if isinstance(value, list):
        return [mapped(v, paths) for v in value]
    if isinstance(value, str):
        if value in paths:
            return paths[value]
        for a, b in paths.items():
            value = value.replace(a, b if b is not None else il.api.IN_MEMORY)
    return value


def assert_same(api: dict, cli: dict, paths: dict[str, str | None]) -> None:
    got, want = mapped(api, {}), mapped(cli, paths)
    assert set(got) == set(want)
    for key in want:
        assert got[key] == want[key], key


def test_points_chain_equals_the_commands(cli, tmp_path):
    c, a = tmp_path / "cli", tmp_path / "api"
    c.mkdir()
    a.mkdir()
    src = SAMPLES / "points.csv"
    ex = cli.json("extract", src, "--period", "48", "--units", "cell", "-o", c / "i.h5")
    sp = cli.json("spectrum", c / "i.h5", "-o", c / "s.h5")
    fit = cli.json("fit", "cwt", c / "s.h5")
    fit_q = cli.json("fit", "cwt", c / "s.h5", "--q-range", "0.2,1.5")
    fit_i = cli.json("fit", "cwt", c / "i.h5")  # the spectrum computed on the fly

    files = {str(c / n): str(a / n) for n in ("i.h5", "s.h5")}
    e = il.extract(src, a / "i.h5", period=48, units="cell")
    s = il.spectrum(e, a / "s.h5")
    assert s.path == a / "s.h5" and e.path == a / "i.h5"
    assert_same(e.to_dict(), ex, files)
    assert_same(s.to_dict(), sp, files)
    assert_same(il.fit_cwt(s).to_dict(), fit, files)
    assert_same(il.fit_cwt(a / "s.h5", q_range=(0.2, 1.5)).to_dict(), fit_q, files)
    assert_same(il.fit_cwt(e).to_dict(), fit_i, files)

    # in memory: no file written anywhere, the same numbers
    gone = {str(c / n): None for n in ("i.h5", "s.h5")}
    e = il.extract(str(src), period=48, units="cell")
    s = il.spectrum(e)
    f = il.fit_cwt(s)
    assert e.path is None and s.path is None
    assert_same(e.to_dict(), ex, gone)
    assert_same(s.to_dict(), sp, gone)
    assert_same(f.to_dict(), fit, gone)
    assert_same(il.fit_cwt(s, q_range=(0.2, 1.5)).to_dict(), fit_q, gone)
    assert_same(il.fit_cwt(e).to_dict(), fit_i, gone)
    assert sorted(p.name for p in a.iterdir()) == ["i.h5", "s.h5"]

    # the documented value (docs/spectrum.md): correlation-aware errors, 17 modes
    assert f.kt_over_gamma_eff == fit["kt_over_gamma_eff"]
    assert f.kt_over_gamma_eff == pytest.approx(0.4844, abs=5e-5)
    assert f.n_modes == 17
    assert f.kt_over_gamma_eff_ci == tuple(fit["kt_over_gamma_eff_ci"])
    np.testing.assert_array_equal(s.q, sp["q"])
    np.testing.assert_array_equal(s.hk2, sp["hk2"])


def test_voronoi_chain_equals_the_commands(cli, tmp_path):
    c, a = tmp_path / "cli", tmp_path / "api"
    c.mkdir()
    a.mkdir()
    run = dict(length=6, steps=600, save_every=100, seed=3)
    options = [x for k, v in run.items() for x in (f"--{k.replace('_', '-')}", str(v))]
    sim = cli.json("simulate", "voronoi", *options, "-o", c / "sim.h5")
    ex = cli.json("extract", c / "sim.h5", "-o", c / "i.h5")
    sp = cli.json("spectrum", c / "i.h5", "-o", c / "s.h5")
    fit = cli.json("fit", "cwt", c / "s.h5")

    r = il.simulate_voronoi(**run)  # in memory
    gone = {str(c / n): None for n in ("sim.h5", "i.h5", "s.h5")}
    assert_same(r.to_dict(), sim, gone)
    cli_frames = read_snapshots(c / "sim.h5")
    assert r.positions.shape == (7, 36, 2)
    assert np.array_equal(r.positions, cli_frames.positions)  # bit for bit
    assert np.array_equal(r.time, cli_frames.series["time"])
    e = il.extract(r)
    s = il.spectrum(e)
    f = il.fit_cwt(s)
    assert_same(e.to_dict(), ex, gone)
    assert_same(s.to_dict(), sp, gone)
    assert_same(f.to_dict(), fit, gone)
    assert np.isfinite(f.A) and f.A_ci[0] < f.A < f.A_ci[1]

    # with files
    files = {str(c / n): str(a / n) for n in ("sim.h5", "i.h5", "s.h5")}
    r = il.simulate_voronoi(a / "sim.h5", **run)
    assert_same(r.to_dict(), sim, files)
    e = il.extract(r, a / "i.h5")
    assert_same(e.to_dict(), ex, files)
    assert_same(il.spectrum(a / "i.h5", a / "s.h5").to_dict(), sp, files)
    assert_same(il.fit_cwt(il.read(a / "s.h5")).to_dict(), fit, files)


def test_bridge_chain_equals_the_commands(cli, tmp_path):
    sim = cli.json(
        "simulate", "bridge", "--length", "32", "--samples", "400", "--seed", "5",
        "-o", tmp_path / "b.h5",
    )  # fmt: skip
    fit = cli.json("fit", "bridge", tmp_path / "b.h5")
    fit_c = cli.json("fit", "cwt", tmp_path / "b.h5")

    gone = {str(tmp_path / "b.h5"): None}
    b = il.simulate_bridge(length=32, samples=400, seed=5)  # gamma, cusp: the defaults
    assert_same(b.to_dict(), sim, gone)
    assert b.data.n_frames == 400 and b.parameters["gamma"] == 0.01
    assert_same(il.fit_bridge(b).to_dict(), fit, gone)
    assert_same(il.fit_cwt(b).to_dict(), fit_c, gone)
    assert il.fit_bridge(b).gamma_eff == fit["gamma_eff"]


def test_xi_and_sharpening_equal_the_commands(cli, tmp_path):
    src = SAMPLES / "points.csv"
    cli_spectra, api_spectra = [], []
    for g in (0.01, 0.02, 0.04):
        i, s = tmp_path / f"i{g}.h5", tmp_path / f"s{g}.h5"
        opts = ["--period", "48", "--units", "cell", "--kt", "0.01", "--gamma0", str(g)]
        cli("extract", src, *opts, "-o", i)
        cli("spectrum", i, "--window", "8", "-o", s)
        cli_spectra.append(s)
        e = il.extract(src, period=48, units="cell", kt=0.01, gamma0=g)
        api_spectra.append(il.spectrum(e, window=8))
    gone = {str(p): None for p in cli_spectra}
    xi = cli.json("fit", "xi", cli_spectra[0], "--q-range", "0.1,2")
    got = il.fit_xi(api_spectra[0], q_range=(0.1, 2))
    assert_same(got.to_dict(), xi, gone)
    assert got.xi.shape == (len(xi["windows"]),) and np.array_equal(
        got.time, [w["time"] for w in xi["windows"]]
    )
    sh = cli.json("fit", "sharpening", *cli_spectra)
    assert_same(il.fit_sharpening(api_spectra).to_dict(), sh, gone)


def test_vertex_run_equals_the_command(cli, tmp_path):
    sim = cli.json(
        "simulate", "vertex", "--length", "6", "--steps", "200", "--save-every", "100",
        "--seed", "3", "-o", tmp_path / "v.h5",
    )  # fmt: skip
    ex = cli.json("extract", tmp_path / "v.h5", "-o", tmp_path / "i.h5")
    gone = {str(tmp_path / n): None for n in ("v.h5", "i.h5")}
    r = il.simulate_vertex(length=6, steps=200, save_every=100, seed=3)
    assert_same(r.to_dict(), sim, gone)
    assert np.array_equal(r.positions, read_snapshots(tmp_path / "v.h5").positions)
    assert_same(il.extract(r).to_dict(), ex, gone)


def test_export_equals_the_command(cli, tmp_path):
    """interfacelab.export writes the same CSV and ImageJ ROI set as ``export``, from a file
    or from an in-memory result, and its to_dict() is the command's --json."""
    import roifile

    src = SAMPLES / "points.csv"
    ifc = tmp_path / "i.h5"
    cli("extract", src, "--period", "48", "-o", ifc)
    for name, extra in (("rows.csv", ()), ("rois.zip", ("--px-per-unit", "2"))):
        want = cli.json("export", ifc, "-o", tmp_path / f"cli-{name}", *extra)
        kw = {"px_per_unit": 2.0} if extra else {}
        got = il.export(ifc, tmp_path / f"api-{name}", **kw)
        assert_same(got.to_dict(), want, {str(tmp_path / f"cli-{name}"): str(got.path)})
        memory = il.export(il.extract(str(src), period=48), tmp_path / f"mem-{name}", **kw)
        assert_same(memory.to_dict(), want, {str(tmp_path / f"cli-{name}"): str(memory.path)})
        if name.endswith(".csv"):
            ref = (tmp_path / f"cli-{name}").read_bytes()
            assert got.path.read_bytes() == ref and memory.path.read_bytes() == ref
        else:
            ref = [r.coordinates() for r in roifile.roiread(tmp_path / f"cli-{name}")]
            for p in (got.path, memory.path):
                back = [r.coordinates() for r in roifile.roiread(p)]
                assert len(back) == len(ref) == 48
                for x, y in zip(back, ref, strict=True):
                    np.testing.assert_array_equal(x, y)

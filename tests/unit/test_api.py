"""The public API: cheap to import, one name per step (``interfacelab.extract`` too, which
is also a subpackage), typed results that read back, errors that say what is wrong, and no
file left behind without ``output=``.  That its numbers are the commands' is checked in
tests/cli/test_api_chain.py."""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

import interfacelab as il
from interfacelab.errors import InputError
from interfacelab.workflows.files import info_file

SAMPLE = Path(__file__).resolve().parents[2] / "samples" / "points.csv"
STEPS = ("read", "simulate_voronoi", "simulate_vertex", "simulate_bridge", "extract",
         "spectrum", "fit_cwt", "fit_bridge", "fit_xi", "fit_sharpening")  # fmt: skip


@pytest.fixture(scope="module")
def chain():
    e = il.extract(SAMPLE, period=48, units="cell", kt=0.01, gamma0=0.02)
    s = il.spectrum(e)
    return e, s, il.fit_cwt(s)


def test_import_is_cheap_and_the_api_loads_on_first_use():
    code = (
        "import sys, interfacelab as il\n"
        "heavy = {'numpy', 'h5py', 'numba', 'interfacelab.api', 'interfacelab.workflows'}\n"
        "print(sorted(heavy & set(sys.modules)))\n"
        "il.fit_cwt\n"
        "print('interfacelab.api' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split("\n")[:2] == ["[]", "True"]


def test_every_step_is_public_and_documented():
    assert set(STEPS) <= set(il.__all__) and set(il.__all__) <= set(dir(il))
    for name in STEPS:
        f = getattr(il, name)
        assert callable(f)
        doc = getattr(il.api, name).__doc__
        assert "Parameters" in doc and "Returns" in doc, name
    with pytest.raises(AttributeError, match="no attribute 'fit_gamma'"):
        il.fit_gamma  # noqa: B018


def test_extract_is_the_step_and_still_the_subpackage(chain):
    import interfacelab.extract.points as points_module
    from interfacelab.extract import boundary

    assert boundary.__name__ == "interfacelab.extract.boundary"
    assert il.extract.points is points_module
    e = il.extract(SAMPLE, period=48, units="cell", kt=0.01, gamma0=0.02)
    assert e.to_dict() == chain[0].to_dict()


def test_results_hold_typed_values(chain):
    e, s, f = chain
    assert e.data.n_frames == 24 and e.data.n_polylines == 48 and e.data.units == "cell"
    assert e.parameters["kt"] == 0.01
    assert s.q.shape == s.hk2.shape == s.hk2_err.shape == (24,)
    np.testing.assert_allclose(s.q, 2 * np.pi * np.arange(1, 25) / 48)
    assert s.length == 48.0 and s.units == "cell" and s.tau_int == s.to_dict()["tau_int"]
    assert f.kt_over_gamma_eff == pytest.approx(0.4844, abs=5e-5)
    assert f.A == pytest.approx(0.02 / 0.01 * f.kt_over_gamma_eff, rel=1e-12)
    lo, hi = f.A_ci
    assert lo < f.A < hi and isinstance(f.A_ci, tuple)
    q = np.array([0.5, 1.0])
    np.testing.assert_allclose(f.model(q), f.kt_over_gamma_eff / (48 * q**2))
    assert f.n_modes == 17 and f.range_rule == f.to_dict()["range_rule"]
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        f.nothing  # noqa: B018
    assert repr(e) == "<Interfaces 24 frames, 48 interfaces, 9216 points in cell, in memory>"
    assert repr(s) == "<Spectrum 24 modes, L = 48 cell, in memory>"
    assert repr(f).startswith("<CWTFit A = 0.9687 [0.9147, 1.026], 17 modes")
    d = f.to_dict()
    d["A"] = None
    assert f.A == f.to_dict()["A"]  # to_dict() is a copy


def test_in_memory_steps_leave_no_file(tmp_path, monkeypatch, chain):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    monkeypatch.chdir(tmp_path)
    e = il.extract(SAMPLE, period=48, units="cell")
    f = il.fit_cwt(il.spectrum(e), q_range=(0.2, 1.5))
    assert f.n_modes == 10 and list(tmp_path.iterdir()) == []
    # typed data as such (no parameters) give the same spectrum
    raw = il.spectrum(e.data)
    np.testing.assert_array_equal(raw.hk2, chain[1].hk2)
    assert list(tmp_path.iterdir()) == []


def test_read_gives_what_the_next_step_takes(tmp_path, chain):
    e = il.extract(SAMPLE, tmp_path / "i.h5", period=48, units="cell", kt=0.01, gamma0=0.02)
    il.spectrum(e, tmp_path / "s.h5")
    i, s = il.read(tmp_path / "i.h5"), il.read(tmp_path / "s.h5")
    assert isinstance(i, il.results.Interfaces) and isinstance(s, il.results.Spectrum)
    assert i.to_dict() == info_file(tmp_path / "i.h5")
    np.testing.assert_array_equal(i.data.points, chain[0].data.points)
    assert il.fit_cwt(s).to_dict() == {**chain[2].to_dict(), "input": str(tmp_path / "s.h5")}
    sim = il.simulate_voronoi(tmp_path / "v.h5", length=6, steps=20, save_every=10, seed=2)
    r = il.read(tmp_path / "v.h5")
    assert isinstance(r, il.results.Simulation) and r.model == "voronoi"
    np.testing.assert_array_equal(r.positions, sim.positions)
    assert r.positions.shape == (3, 36, 2)
    (tmp_path / "x.h5").write_bytes(b"not hdf5")
    with pytest.raises(InputError, match="x.h5"):
        il.read(tmp_path / "x.h5")


def test_joint_fit_of_two_spectra(chain):
    s = chain[1]
    j = il.fit_cwt([s, s])
    assert j.joint is True and len(j.files) == 2 and j.files[0]["input"] is None
    assert j.A == pytest.approx(chain[2].A, rel=1e-9)


def test_bad_calls_say_what_is_wrong(chain):
    e, s, f = chain
    with pytest.raises(TypeError, match="unexpected keyword argument 'lenght'"):
        il.simulate_voronoi(lenght=8)
    with pytest.raises(InputError, match="q_range must be a pair of numbers"):
        il.fit_cwt(s, q_range="0.2,1.5")
    with pytest.raises(TypeError, match="expected a path or Interfaces result; got Spectrum"):
        il.spectrum(s)
    with pytest.raises(TypeError, match="expected a path or Simulation result; got Interfaces"):
        il.extract(e)
    with pytest.raises(TypeError, match="got CWTFit"):
        il.fit_cwt(f)
    with pytest.raises(InputError, match="resume needs output="):
        il.simulate_vertex(resume=True)
    with pytest.raises(InputError) as err:
        il.simulate_voronoi(length=2)
    assert err.value.option == "length"


def test_nothing_below_the_api_imports_it():
    from tests.unit.test_import_graph import import_graph

    graph = import_graph()
    users = {m for m, deps in graph.items() if deps & {"interfacelab.api", "interfacelab.results"}}
    assert users == {"interfacelab", "interfacelab.api"}
    assert "interfacelab.cli.main" not in graph["interfacelab.api"]

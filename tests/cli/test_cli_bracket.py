"""``fit cwt IN --bracket OTHER``: the bracket verdict on two runs of one equilibrium (they
agree) and on two different ones (they do not), its one line and its JSON, the side each
run started from, and ``interfacelab.fit_cwt(..., bracket=...)`` equal to ``--json``."""

from __future__ import annotations

import numpy as np
import pytest

import interfacelab as il
from interfacelab.data import interfaces_from_profiles
from interfacelab.io.hdf5 import write_interfaces

#: Keys ``fit cwt --json`` had before --bracket: all kept, with the same values.
BRACKET_KEYS = {"verdict", "agree", "z", "A_other", "A_other_ci", "initial_roughness"}


def cwt_run(path, seed, *, a=1.0, kt=0.01, gamma0=0.02, length=32, frames=200, a0=0.0):
    """An interfaces file of ``frames`` independent frames, 2 periodic CWT interfaces each,
    at A = ``a``: ``<|h_k|^2> = a kT / (gamma0 L q^2)``, with a run's /parameters."""
    rng = np.random.default_rng(seed)
    k = np.arange(1, length // 2)
    q = 2 * np.pi * k / length
    var = a * kt / (gamma0 * length * q**2)
    c = (rng.normal(size=(2 * frames, k.size)) + 1j * rng.normal(size=(2 * frames, k.size))) * (
        np.sqrt(var / 2)
    )
    full = np.zeros((2 * frames, length // 2 + 1), complex)
    full[:, 1 : k.size + 1] = c
    h = np.fft.irfft(full * length, n=length, axis=1) + 8.0
    data = interfaces_from_profiles(h, period=float(length), source="voronoi")
    data.frame[:] = np.repeat(np.arange(frames), 2)
    data.interface[:] = np.tile([0, 1], frames)
    data.time[:] = np.repeat(np.arange(frames, dtype=float), 2)
    params = {"model": "voronoi", "kt": kt, "gamma0": gamma0, "length": float(length)}
    if a0 is not None:
        params["initial_roughness"] = a0
    write_interfaces(path, data, parameters=params)
    return path


def test_two_runs_of_one_equilibrium_are_bracketed(cli, tmp_path):
    flat = cwt_run(tmp_path / "flat.h5", 1, a0=0.0)
    rough = cwt_run(tmp_path / "rough.h5", 4, a0=3.0)
    plain = cli.json("fit", "cwt", flat)
    res = cli.json("fit", "cwt", flat, "--bracket", rough)
    b = res.pop("bracket")
    assert res == plain  # the existing keys unchanged
    assert BRACKET_KEYS <= set(b)
    assert b["agree"] is True
    assert b["verdict"].startswith("bracketed: the flat and rough (A0 = 3) starts agree (z = ")
    assert abs(b["z"]) < 1.96  # measured -0.77; over 30 such pairs z has sd 0.82
    assert b["initial_roughness"] == [0.0, 3.0]
    assert b["sides"] == ["below", "above"]
    other = cli.json("fit", "cwt", rough, "--q2-max", str(plain["q2_max"]))
    assert b["A_other"] == pytest.approx(other["A"], rel=1e-12)
    assert b["A_other_ci"] == pytest.approx(other["A_ci"], rel=1e-12)
    assert b["z"] == pytest.approx(
        (plain["A"] - other["A"])
        / np.hypot(plain["kt_over_gamma_eff_err"], other["kt_over_gamma_eff_err"])
        * plain["kt_over_gamma_eff"]
        / plain["A"],
        rel=1e-9,
    )
    assert b["modes_dof"] == plain["n_modes"] and b["modes_p_value"] >= 0.01
    assert 0.9 < plain["A"] < 1.1 and 0.9 < b["A_other"] < 1.1
    # human output: one line more than without --bracket
    text = cli("fit", "cwt", flat, "--bracket", rough).stdout.splitlines()
    assert len(text) == len(cli("fit", "cwt", flat).stdout.splitlines()) + 1
    assert text[-1] == f"bracket: {b['verdict']}"


def test_two_different_equilibria_are_not_bracketed(cli, tmp_path):
    flat = cwt_run(tmp_path / "flat.h5", 1, a0=0.0)
    rough = cwt_run(tmp_path / "rough.h5", 3, a=1.6, a0=3.0)
    b = cli.json("fit", "cwt", flat, "--bracket", rough)["bracket"]
    assert b["agree"] is False
    assert b["z"] < -3
    assert b["verdict"].startswith(
        f"not bracketed: the flat and rough (A0 = 3) starts disagree: A differs by "
        f"{abs(b['z']):.2g} sigma"
    )
    assert b["verdict"].endswith("; run longer")
    assert 1.45 < b["A_other"] < 1.75


def test_a_same_side_bracket_and_unrecorded_starts_are_warned(cli, tmp_path):
    a = cwt_run(tmp_path / "a.h5", 1, a0=0.0)
    b = cwt_run(tmp_path / "b.h5", 2, a0=0.0)
    res = cli.json("fit", "cwt", a, "--bracket", b)["bracket"]
    assert res["agree"] is True and res["sides"] == ["below", "below"]
    assert res["verdict"].startswith("agree, but not a bracket (same side): the two flat starts")
    assert any("both runs started below equilibrium" in w for w in res["warnings"])
    out = cli("fit", "cwt", a, "--bracket", b)
    assert "warning: bracket: both runs started below equilibrium" in out.stderr
    old = cwt_run(tmp_path / "old.h5", 2, a0=None)
    res = cli.json("fit", "cwt", a, "--bracket", old)["bracket"]
    assert res["initial_roughness"] == [0.0, None] and res["sides"] == ["below", "unknown"]
    assert res["verdict"].startswith(
        "agree, but the bracket is unknown (a start is not known): "
        "the flat and unrecorded starts agree"
    )
    assert any("does not record its initial_roughness" in w for w in res["warnings"])


def test_bracket_needs_one_input_and_one_other(cli, tmp_path):
    a = cwt_run(tmp_path / "a.h5", 1)
    b = cwt_run(tmp_path / "b.h5", 2)
    cli.fails("fit", "cwt", a, b, "--bracket", b, match="--bracket compares one input")
    cli.fails("fit", "cwt", a, "--bracket", tmp_path / "none.h5", match="none.h5")


def test_the_api_bracket_equals_the_command(cli, tmp_path):
    flat = cwt_run(tmp_path / "flat.h5", 1, a0=0.0)
    rough = cwt_run(tmp_path / "rough.h5", 3, a=1.6, a0=3.0)
    want = cli.json("fit", "cwt", flat, "--bracket", rough)
    got = il.fit_cwt(flat, bracket=rough)
    assert got.to_dict() == want
    assert got.bracket == want["bracket"]
    assert il.fit_cwt(flat).bracket is None
    # an in-memory spectrum as the other side
    s = il.spectrum(rough)
    assert il.fit_cwt(flat, bracket=s).bracket["z"] == pytest.approx(want["bracket"]["z"])


def test_runs_started_flat_and_rough_carry_their_sides_through_extract(cli, tmp_path):
    kw = ["--length", "8", "--steps", "0", "--kt", "0.02", "--gamma0", "0.02"]
    cli("simulate", "voronoi", *kw, "-o", tmp_path / "f.h5")
    cli("simulate", "voronoi", *kw, "--initial-roughness", "3", "-o", tmp_path / "r.h5")
    cli("extract", tmp_path / "f.h5", "-o", tmp_path / "fi.h5")
    cli("extract", tmp_path / "r.h5", "-o", tmp_path / "ri.h5")
    b = cli.json("fit", "cwt", tmp_path / "fi.h5", "--bracket", tmp_path / "ri.h5")["bracket"]
    assert b["initial_roughness"] == [0.0, 3.0]
    assert b["sides"][0] == "below"
    cli.fails(
        "simulate", "voronoi", *kw[:4], "--gamma0", "0", "--initial-roughness", "1",
        "-o", tmp_path / "z.h5", match="--initial-roughness 1 needs --gamma0 > 0",
    )  # fmt: skip


@pytest.mark.physics
def test_flat_and_rough_starts_converge_to_one_spectrum(cli, tmp_path):
    """The bracket test of the Voronoi model: L = 10, MD with Nose-Hoover (dt = 0.01, kT =
    0.005, gamma0 = 0.02), 2000 tau each, one run from flat strips and one from A0 = 3.

    Measured: 290 s on 2 cores shared with other work (almost all of it the two runs);
    both runs look stationary from t = 200 tau; before t = 50 the rough start's q = 2 pi/L
    mode sits at a per-mode A of ~2-4 against ~0.15 for the flat one; over t >= 200 the
    three fitted modes agree within their ~10 % errors (z_k = 0.40, 0.46, -0.35, chi2 p =
    0.92) and A = 1.10 [0.58, 2.08] (flat) against 1.06 [0.49, 2.26] (rough), z = 0.16."""
    from interfacelab.io.hdf5 import read_spectrum

    runs = {}
    for name, a0, seed in (("flat", "0", "1"), ("rough", "3", "2")):
        cli(
            "simulate", "voronoi", "--length", "10", "--dynamics", "md", "--steps", "200000",
            "--save-every", "100", "--seed", seed, "--initial-roughness", a0,
            "-o", tmp_path / f"{name}.h5",
        )  # fmt: skip
        cli("extract", tmp_path / f"{name}.h5", "-o", tmp_path / f"{name}_i.h5")
        cli("spectrum", tmp_path / f"{name}_i.h5", "-o", tmp_path / f"{name}_s.h5")
        runs[name] = read_spectrum(tmp_path / f"{name}_s.h5")
    # the starts are on either side: the lowest mode early on, as A per mode
    early = {}
    for name, s in runs.items():
        rows = s.time < 50
        early[name] = float(np.mean(s.hk2[rows, 0]) * 10 * s.q[0] ** 2 * 0.02 / 0.005)
    assert early["flat"] < 0.5 < 1.5 < early["rough"], early
    res = cli.json(
        "fit", "cwt", tmp_path / "flat_s.h5", "--bracket", tmp_path / "rough_s.h5",
        "--t-min", "200",
    )  # fmt: skip
    b = res["bracket"]
    assert b["agree"] is True, b["verdict"]
    assert b["verdict"].startswith("bracketed: the flat and rough (A0 = 3) starts agree")
    assert b["sides"] == ["below", "above"]
    assert b["modes_dof"] == 3 and all(abs(m["z"]) < 3 for m in b["modes"])
    assert 0.6 < res["A"] < 1.6 and 0.6 < b["A_other"] < 1.6

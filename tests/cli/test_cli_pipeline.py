"""End to end through the commands: simulate/extract -> spectrum -> fit, and the JSON
keys that scripts rely on (docs/tutorial.md, docs/spectrum.md)."""

from __future__ import annotations

import numpy as np
import pytest

from interfacelab.io.hdf5 import read_interfaces

PNG = b"\x89PNG\r\n\x1a\n"


def synthetic_cwt_csv(path, *, kt, gamma, length, frames, seed, interfaces=2):
    """Traced points of periodic CWT interfaces: <|h_k|^2> = kT/(gamma L q^2)."""
    rng = np.random.default_rng(seed)
    n = int(length)
    k = np.arange(1, n // 2 + 1)
    q = 2 * np.pi * k / length
    var = kt / (gamma * length * q**2)
    y = np.arange(n) * length / n
    rows = ["frame,interface,y,x"]
    for f in range(frames):
        for i in range(interfaces):
            hk = np.sqrt(var / 2) * (rng.standard_normal(k.size) + 1j * rng.standard_normal(k.size))
            if n % 2 == 0:  # the Nyquist mode is real: |h|^2 has the same mean
                hk[-1] = np.sqrt(var[-1]) * rng.standard_normal()
            full = np.zeros(n // 2 + 1, complex)
            full[1:] = hk * n
            x = np.fft.irfft(full, n) + (0.25 + 0.5 * i) * length
            rows += [
                f"{f},{i},{yy!r},{xx!r}" for yy, xx in zip(y.tolist(), x.tolist(), strict=True)
            ]
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.mark.parametrize(("gamma", "length"), [(0.02, 40.0), (0.5, 64.0), (5.0, 100.0)])
def test_synthetic_cwt_through_the_commands(cli, tmp_path, gamma, length):
    kt = 0.01
    src = synthetic_cwt_csv(
        tmp_path / "p.csv",
        kt=kt,
        gamma=gamma,
        length=length,
        frames=30,
        seed=int(gamma * 100 + length),
    )
    ex = cli.json(
        "extract",
        src,
        "--period",
        str(length),
        "--units",
        "cell",
        "--kt",
        str(kt),
        "--gamma0",
        str(gamma),
        "-o",
        tmp_path / "i.h5",
    )
    assert ex["frames"] == 30 and ex["interfaces"] == 60
    sp = cli.json("spectrum", tmp_path / "i.h5", "-o", tmp_path / "s.h5")
    for key in ("q", "hk2", "hk2_err", "w2", "n_interfaces"):
        assert key in sp
    n = int(length)
    np.testing.assert_allclose(sp["q"], 2 * np.pi * np.arange(1, n // 2 + 1) / length)
    assert sp["n_interfaces"] == 60 and sp["n_points"] == n
    fit = cli.json("fit", "cwt", tmp_path / "s.h5")
    for key in ("kt_over_gamma_eff", "kt_over_gamma_eff_ci", "A", "A_ci", "q2_max", "n_modes"):
        assert key in fit
    lo, hi = fit["kt_over_gamma_eff_ci"]
    assert lo < kt / gamma < hi
    # gamma0 = gamma, so A = 1: over 8 seeds per case A was 0.98 +- 0.04 (L = 40),
    # 1.01 +- 0.03 (64) and 0.99 +- 0.03 (100), never more than 0.11 from 1
    assert fit["A_ci"][0] < 1.0 < fit["A_ci"][1]
    assert fit["A"] == pytest.approx(1.0, abs=0.15)
    assert fit["q2_max"] == 5.0
    assert fit["n_modes"] == int(np.sum((2 * np.pi * np.arange(1, n // 2 + 1) / length) ** 2 < 5))


def test_bridge_simulate_fit_and_spectrum(cli, tmp_path):
    out = tmp_path / "b.h5"
    sim = cli.json(
        "simulate",
        "bridge",
        "--potential",
        "harmonic",
        "--kt",
        "0.01",
        "--gamma",
        "0.02",
        "--length",
        "64",
        "--samples",
        "4000",
        "--seed",
        "3",
        "-o",
        out,
    )
    for key in ("output", "frames", "wall_seconds"):
        assert key in sim
    assert sim["frames"] == 4000
    data, meta = read_interfaces(out)
    assert data.source == "bridge" and meta.parameters["potential"] == "harmonic"
    assert meta.provenance["seed"] == 3
    np.testing.assert_array_equal(data.period, 64.0)
    np.testing.assert_array_equal(data.polyline(0)[:, 0], np.arange(64.0))
    assert np.all(data.points[data.offsets[:-1], 1] == 0.0)  # h(0) = 0

    fb = cli.json("fit", "bridge", out)
    for key in ("gamma_eff", "gamma_eff_ci", "variance_mean", "prediction", "prediction_paper"):
        assert key in fb
    assert fb["gamma_eff_ci"][0] < fb["gamma_eff"] < fb["gamma_eff_ci"][1]
    assert fb["prediction_paper"] == pytest.approx(0.04)
    assert fb["gamma_eff"] == pytest.approx(0.04, rel=0.05)

    # The same file through spectrum and fit cwt: a lattice walk has
    # L<|h_k|^2> = Var(s) / (4 sin^2(q/2)), which is Var(s)/q^2 = (kT/gamma)/q^2 at low q.
    sp = cli.json("spectrum", out, "-o", tmp_path / "bs.h5")
    q, hk2 = np.array(sp["q"]), np.array(sp["hk2"])
    lattice = 64 * hk2 * 4 * np.sin(q / 2) ** 2  # = Var(s) for every mode, exactly
    assert lattice.mean() == pytest.approx(0.5, rel=0.02)
    fc = cli.json("fit", "cwt", tmp_path / "bs.h5", "--q2-max", "0.5")
    assert fc["A"] is None  # no gamma0 in a bridge file
    assert fc["kt_over_gamma_eff"] == pytest.approx(0.5, rel=0.04)


def test_same_seed_same_file_contents(cli, tmp_path):
    args = ("simulate", "bridge", "--potential", "cusp", "--length", "32", "--samples", "300")
    cli(*args, "--seed", "9", "-o", tmp_path / "a.h5")
    cli(*args, "--seed", "9", "-o", tmp_path / "b.h5")
    cli(*args, "--seed", "10", "-o", tmp_path / "c.h5")
    a, b, c = (read_interfaces(tmp_path / f"{x}.h5")[0].points for x in "abc")
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_plots_and_spectrum_export(cli, tmp_path):
    src = synthetic_cwt_csv(tmp_path / "p.csv", kt=0.01, gamma=0.05, length=32.0, frames=10, seed=1)
    cli("extract", src, "--period", "32", "-o", tmp_path / "i.h5")
    sp = cli.json(
        "spectrum", tmp_path / "i.h5", "-o", tmp_path / "s.h5", "--plot", tmp_path / "s.png"
    )
    assert (tmp_path / "s.png").read_bytes()[:8] == PNG
    fit = cli.json("fit", "cwt", tmp_path / "s.h5", "--plot", tmp_path / "f.png", "--unweighted")
    assert (tmp_path / "f.png").read_bytes()[:8] == PNG
    assert fit["weighted"] is False
    cli("export", tmp_path / "s.h5", "-o", tmp_path / "s.csv")
    lines = (tmp_path / "s.csv").read_text().splitlines()
    assert lines[0] == "q,hk2,hk2_err"
    table = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    np.testing.assert_array_equal(table[:, 0], sp["q"])
    np.testing.assert_array_equal(table[:, 1], sp["hk2"])


def test_fit_cwt_reads_an_interfaces_file_directly(cli, tmp_path):
    src = synthetic_cwt_csv(tmp_path / "p.csv", kt=0.01, gamma=0.05, length=32.0, frames=10, seed=2)
    cli("extract", src, "--period", "32", "-o", tmp_path / "i.h5")
    fit = cli.json("fit", "cwt", tmp_path / "i.h5", "--kt", "0.01", "--gamma0", "0.05")
    assert fit["spectrum_computed"] is True and fit["n_modes"] == 4
    # gamma0 = gamma, so A = 1.  Over seeds 0-19 of these 20 profiles, A was 0.98 +- 0.12
    # (0.81 to 1.20) and every 95% interval held 1.
    assert fit["A_ci"][0] < 1.0 < fit["A_ci"][1]
    assert fit["A"] == pytest.approx(1.0, abs=0.3)
    assert fit["A"] == pytest.approx(0.05 / 0.01 * fit["kt_over_gamma_eff"], rel=1e-12)


def test_open_interfaces_are_detrended(cli, tmp_path):
    rows = ["frame,interface,y,x"]
    rng = np.random.default_rng(0)
    for f in range(4):
        y = np.sort(rng.uniform(0, 50, 60))
        x = 3.0 + 0.2 * y + 0.3 * np.sin(y / 3.0)  # tilted, so a linear trend to remove
        rows += [f"{f},0,{a!r},{b!r}" for a, b in zip(y.tolist(), x.tolist(), strict=True)]
    (tmp_path / "o.csv").write_text("\n".join(rows) + "\n")
    cli("extract", tmp_path / "o.csv", "-o", tmp_path / "o.h5")
    sp = cli.json("spectrum", tmp_path / "o.h5", "-o", tmp_path / "s.h5")
    assert sp["detrend"] == "chord" and sp["periodic"] is False
    assert sp["w2"] < 0.2  # the tilt (variance ~ 8) is gone
    old = cli.json("spectrum", tmp_path / "o.h5", "-o", tmp_path / "l.h5", "--detrend", "linear")
    assert old["detrend"] == "linear" and old["w2"] < 0.2
    fit = cli.json("fit", "cwt", tmp_path / "l.h5")
    assert any("biases L<|h_k|^2> q^2 high by about 20%" in w for w in fit["warnings"])
    fit = cli.json("fit", "cwt", tmp_path / "s.h5")
    assert not any("least-squares" in w for w in fit["warnings"])


def test_growing_open_interfaces_are_not_cut_silently(cli, tmp_path):
    # a contact line that grows through a movie: 55 px in the first frame, 197 px in the last
    rows = ["frame,interface,y,x"]
    rng = np.random.default_rng(5)
    for f, span in enumerate([55, 90, 130, 170, 197]):
        y = np.arange(100 - span / 2, 100 + span / 2 + 0.5, 1.0)
        x = np.cumsum(rng.normal(size=y.size))
        rows += [f"{f},0,{a!r},{b!r}" for a, b in zip(y.tolist(), x.tolist(), strict=True)]
    (tmp_path / "g.csv").write_text("\n".join(rows) + "\n")
    cli("extract", tmp_path / "g.csv", "-o", tmp_path / "g.h5")
    # default: the shortest frame (1 of 5) is left out, and named; the others are still cut
    r = cli("spectrum", tmp_path / "g.h5", "-o", tmp_path / "s.h5")
    assert "1 of 5 frames left out of the spectrum (frame 0)" in r.stderr
    assert "frame 4 keeps 46% of its 197 px" in r.stderr
    assert "(--t-min 2)" in r.stderr
    # every frame, cut to the first frame's 55 px: said plainly
    r = cli("spectrum", tmp_path / "g.h5", "-o", tmp_path / "c.h5", "--span", "common")
    assert "5 of 5 frames lose more than 10% of their own span" not in r.stderr
    assert "4 of 5 frames lose more than 10% of their own span" in r.stderr
    assert "frame 4 keeps 28% of its 197 px" in r.stderr
    sp = cli.json("spectrum", tmp_path / "g.h5", "-o", tmp_path / "s2.h5", "--span", "common")
    assert sp["length"] == pytest.approx(55.0, abs=1.0) and sp["frames_left_out"] == []
    assert sp["span_kept"][-1] == pytest.approx(55 / 197, abs=0.01)
    assert any("common window" in w for w in sp["warnings"])

"""Time-resolved spectra, correlation-aware errors, equilibration verdicts, fit xi and fit
sharpening through the commands (issue 6), on synthetic interface time series whose
dynamics are known (tests/synthetic_series.py)."""

from __future__ import annotations

import numpy as np
import pytest

from interfacelab.io.hdf5 import read_spectrum
from tests import synthetic_series as ss

L, N_PTS, MODES = 32.0, 32, 16  # modes up to Nyquist


def _run(
    tmp_path,
    cli,
    name,
    *,
    start="stationary",
    frames=400,
    dt=1.0,
    tau1=40.0,
    b=0.5,
    seed=1,
    power=2.0,
    interfaces=1,
    extra=(),
):
    """Interfaces file of ``interfaces`` independent OU interfaces per frame."""
    rows = []
    for i in range(interfaces):
        h, q, var, tau = ss.ou_modes(
            MODES,
            frames,
            dt,
            length=L,
            b=b,
            tau1=tau1,
            power=power,
            start=start,
            seed=seed + 1000 * i,
        )
        rows += ss.interface_rows(h, L, N_PTS, dt=dt, interface=i, x0=8.0 * i)
    csv = tmp_path / f"{name}.csv"
    ss.write_series_csv(csv, rows)
    ifc = tmp_path / f"{name}.h5"
    cli("extract", csv, "--period", L, "--units", "cell", "-o", ifc, *extra)
    return ifc, q, var, tau


def test_spectrum_reports_correlation_times(cli, tmp_path):
    ifc, q, var, tau = _run(tmp_path, cli, "st", frames=2000, tau1=20.0)
    out = tmp_path / "s.h5"
    res = cli.json("spectrum", ifc, "-o", out)
    assert res["errors"] == "correlated"
    tau_int = np.array(res["tau_int"])[:MODES]
    exact = 1.0 * (0.5 + np.exp(-2 / tau) / (1 - np.exp(-2 / tau)))  # dt (1/2 + r/(1-r))
    good = 2000 >= 200 * exact  # enough frames for the estimate
    assert good.sum() >= 5
    assert np.all(np.abs(tau_int[good] / exact[good] - 1) < 0.2)
    n_eff = np.array(res["n_eff"])[:MODES]
    assert n_eff[0] < 0.1 * n_eff[-1]  # the slow first mode has few independent samples
    err, naive = np.array(res["hk2_err"]), np.array(res["hk2_err_naive"])
    assert err[0] > 3 * naive[0]  # correlation-aware errors are larger where modes are slow
    assert res["equilibrated"] is True and res["stationary_from"] == 0.0
    s = read_spectrum(out)
    assert np.allclose(s.extra["tau_int"][:MODES], tau_int)
    assert s.attrs["errors"] == "correlated"


def test_equilibration_flags_a_relaxing_start(cli, tmp_path):
    """A flat start whose slowest modes relax over the whole run: too short, or drifting."""
    ifc, *_ = _run(tmp_path, cli, "flat", start="flat", frames=600, tau1=600.0)
    res = cli.json("spectrum", ifc, "-o", tmp_path / "s.h5")
    assert res["equilibrated"] is False
    assert {"short", "drift"} & set(res["verdicts"][:3])
    assert any("short" in w or "drift" in w for w in res["warnings"])
    fit = cli.json("fit", "cwt", tmp_path / "s.h5", "--q2-max", "2")
    assert fit["equilibrated"] is False
    assert any("not equilibrated" in w for w in fit["warnings"])
    r = cli("fit", "cwt", tmp_path / "s.h5", "--q2-max", "2")
    assert "warning:" in r.stderr and "modes dominating the fit" in r.stdout


def test_fit_cwt_keys_and_q_range(cli, tmp_path):
    ifc, *_ = _run(tmp_path, cli, "st", extra=("--kt", "0.01", "--gamma0", "0.02"))
    cli("spectrum", ifc, "-o", tmp_path / "s.h5")
    fit = cli.json("fit", "cwt", tmp_path / "s.h5")
    for key in ("equilibrated", "stationary_from", "dominant_modes", "mode_verdicts", "A"):
        assert key in fit
    assert fit["errors"] == "correlated"
    assert fit["dominant_modes"][0]["share"] > 0
    lo, hi = fit["A_ci"]
    assert lo < 1.0 < hi  # b = 0.5 = kT/gamma0 -> A = 1
    small = cli.json("fit", "cwt", tmp_path / "s.h5", "--q-range", "1,3.2")
    assert small["q_range"] == [1.0, 3.2]
    assert min(m["q"] for m in small["mode_verdicts"]) >= 1.0
    naive = cli.json("fit", "cwt", tmp_path / "s.h5", "--naive-errors")
    assert naive["errors"] == "naive"
    cli.fails("fit", "cwt", tmp_path / "s.h5", "--q-range", "1.0,1.1", match="no modes with")
    cli.fails("fit", "cwt", tmp_path / "s.h5", "--q-range", "1.0,1.2", match="at least 2")
    cli.fails("fit", "cwt", tmp_path / "s.h5", "--q-range", "2,1", match="--q-range")


def test_windows_and_fit_xi(cli, tmp_path):
    """A flat start relaxing under Brownian dynamics (tau ~ 1/q^2): xi(t) ~ t^(1/2)."""
    ifc, *_ = _run(
        tmp_path,
        cli,
        "flat",
        start="flat",
        frames=800,
        dt=2.0,
        tau1=20000.0,
        seed=3,
        interfaces=8,
        extra=("--kt", "0.01", "--gamma0", "0.02"),
    )
    out = tmp_path / "w.h5"
    res = cli.json("spectrum", ifc, "-o", out, "--window", "160", "--plot", tmp_path / "w.png")
    assert len(res["windows"]["time"]) == 10
    assert (tmp_path / "w.png").stat().st_size > 10_000
    fx = cli.json("fit", "xi", out, "--plot", tmp_path / "xi.png")
    xi = [w["xi"] for w in fx["windows"]]
    assert xi[-1] > 3 * xi[0]  # the correlation length grows
    # the same fits on the exact mean relaxation, <|h_k|^2>(t) = B/(L q^2) (1 - e^(-2t/tau_k))
    from interfacelab.analysis.fit_xi import fit_power_law, fit_xi

    k = np.arange(1, MODES + 1)
    q = 2 * np.pi * k / L
    tau = 20000.0 * (q[0] / q) ** 2
    t = np.array([w["time"] for w in fx["windows"]])
    exact = [fit_xi(q, (1 - np.exp(-2 * tt / tau)) / q**2, 0.01 / q**2).xi for tt in t]
    exact_law = fit_power_law(t, np.array(exact), 0.01 * np.array(exact))
    lo, hi = fx["alpha_ci"]
    assert lo < exact_law.alpha < hi  # about 0.6 here: ~t^(1/2) only asymptotically
    assert 0.4 < fx["alpha"] < 0.9
    # t_eq is where the power law reaches xi = L / (2 pi); its interval holds the t_eq of the
    # power law fitted to the exact relaxation (measured: 3433 [2261, 5214] against 4379)
    assert fx["xi_target"] == pytest.approx(L / (2 * np.pi))
    t_eq = (fx["xi_target"] / fx["B"]) ** (1 / fx["alpha"])
    assert fx["t_equilibrium"] == pytest.approx(t_eq, rel=1e-9)
    t_eq_exact = (L / (2 * np.pi * exact_law.B)) ** (1 / exact_law.alpha)
    lo, hi = fx["t_equilibrium_ci"]
    assert lo < t_eq_exact < hi
    assert (tmp_path / "xi.png").stat().st_size > 10_000


def test_fit_sharpening_recovers_b1_b2(cli, tmp_path):
    """Files whose interfaces have A = 1/(B1^2 x + B2) at x = gamma0/kT."""
    b1, b2 = 0.3, 1.2
    files = []
    for i, x in enumerate([2.0, 8.0, 32.0, 128.0]):
        kt = 0.01
        gamma0 = x * kt
        a = 1.0 / (b1**2 * x + b2)
        ifc, *_ = _run(
            tmp_path,
            cli,
            f"x{i}",
            frames=400,
            tau1=1.0,
            b=a * kt / gamma0,
            seed=10 + i,
            extra=("--kt", str(kt), "--gamma0", str(gamma0)),
        )
        out = tmp_path / f"s{i}.h5"
        cli("spectrum", ifc, "-o", out)
        files.append(out)
    res = cli.json(
        "fit", "sharpening", *files, "--q-range", "0.5,3.2", "--plot", tmp_path / "sh.png"
    )
    assert res["B1_ci"][0] < b1 < res["B1_ci"][1]
    assert res["B2_ci"][0] < b2 < res["B2_ci"][1]
    assert len(res["files"]) == 4
    assert (tmp_path / "sh.png").stat().st_size > 10_000
    cli.fails("fit", "sharpening", *files[:2], match="3 or more")


def test_collapse_of_several_files(cli, tmp_path):
    files = []
    for i, seed in enumerate((4, 5)):
        ifc, *_ = _run(
            tmp_path, cli, f"c{i}", tau1=1.0, seed=seed, extra=("--kt", "0.01", "--gamma0", "0.02")
        )
        cli("spectrum", ifc, "-o", tmp_path / f"c{i}s.h5")
        files.append(tmp_path / f"c{i}s.h5")
    res = cli.json("fit", "cwt", *files, "--plot", tmp_path / "collapse.png")
    assert res["rescaled"] is True and len(res["files"]) == 2
    assert res["A_ci"][0] < 1.0 < res["A_ci"][1]
    assert (tmp_path / "collapse.png").stat().st_size > 10_000


def test_bad_inputs(cli, tmp_path):
    # a file without a time axis (one frame): windows and fit xi refuse it
    ifc, *_ = _run(tmp_path, cli, "one", frames=1)
    cli.fails("spectrum", ifc, "-o", tmp_path / "x.h5", "--window", "5", match="time axis")
    # one window only
    ifc2, *_ = _run(tmp_path, cli, "short", frames=20)
    cli.fails("spectrum", ifc2, "-o", tmp_path / "y.h5", "--window", "1000", match="1 window")
    cli.fails("spectrum", ifc2, "-o", tmp_path / "y.h5", "--window", "-1", match="--window")
    # fit xi on a spectrum without windows
    cli("spectrum", ifc2, "-o", tmp_path / "nw.h5")
    cli.fails("fit", "xi", tmp_path / "nw.h5", match="no time windows")
    # mismatched files: different units and no kT/gamma0 to rescale them
    ifc3, *_ = _run(tmp_path, cli, "px", frames=20)
    csv = tmp_path / "px.csv"
    ss.write_series_csv(csv, ss.interface_rows(np.zeros((20, 3), complex) + 0.1, L, N_PTS, dt=1.0))
    cli("extract", csv, "--period", L, "--units", "px", "-o", tmp_path / "px2.h5")
    cli("spectrum", tmp_path / "px2.h5", "-o", tmp_path / "px2s.h5")
    cli.fails("fit", "cwt", tmp_path / "nw.h5", tmp_path / "px2s.h5", match="different units")
    # fit sharpening without kT/gamma0
    cli.fails(
        "fit",
        "sharpening",
        tmp_path / "nw.h5",
        tmp_path / "nw.h5",
        tmp_path / "nw.h5",
        match="kT and gamma0",
    )


def test_fit_xi_reports_a_non_growing_xi_instead_of_failing(cli, tmp_path, monkeypatch):
    """xi(t) = B t^alpha with alpha <= 0 (every window after equilibrium): the fit is
    reported with a note and no equilibration time, not refused."""
    import dataclasses

    import interfacelab.workflows.fit as wf

    ifc, *_ = _run(tmp_path, cli, "st", frames=800, dt=2.0, tau1=200.0, interfaces=4)
    out = tmp_path / "w.h5"
    cli("spectrum", ifc, "-o", out, "--window", "160")
    real = wf.fit_power_law

    def shrinking(*args, **kwargs):
        return dataclasses.replace(real(*args, **kwargs), alpha=-0.05)

    monkeypatch.setattr(wf, "fit_power_law", shrinking)
    res = wf.fit_xi_file(out)
    assert res["alpha"] == -0.05
    assert res["t_equilibrium"] is None and res["t_equilibrium_ci"] is None
    assert any("does not grow" in n for n in res.get("notes", []) + res.get("warnings", []))

"""The paper's Figs. 2, 3 and 5 at reduced scale, from the interfacelab commands.

Yue, Packard & Sussman, *Scale-dependent sharpening of interfacial fluctuations in shape-based
models of dense cellular sheets*: Fig. 2 (Brownian-bridge variance scaling), Fig. 3
(the collapse of the rescaled Voronoi spectra for several L) and Fig. 5
(spectra for several gamma0 and kT, and the sharpening factor A against
gamma0/kT with the fit 1/(B1^2 gamma0/kT + B2)).

Every number comes from a real ``interfacelab`` command, run as ``python -m interfacelab ...``
in a subprocess with ``--json`` and printed as it starts; the figures are drawn from their JSON.
See docs/paper_figures.md, which shows the commands of ``--scale small``.

    python docs/make_figures.py [--scale smallest|small] [--out DIR] [--work DIR] [--jobs N]
                                [--figures 2,3,5] [--dry-run]

``--scale small`` (the committed figures, docs/img/fig*.png) takes about 10 minutes on 2
cores; ``--scale smallest`` (the test's) under a minute.  Independent runs go ``--jobs`` at a
time (default 2), each with NUMBA_NUM_THREADS=1.  Intermediate files, the list of commands
(``commands.txt``) and every number (``summary.json``) go to ``--work`` (default
out/paper_figures).  ``--dry-run`` prints the commands and runs nothing.

    python docs/make_figures.py --from-data DIR [--out DIR]

``--from-data DIR`` runs no simulation: it draws Figs. 3 and 5 at the paper's scale
(fig3_paper_scale.png, fig5_paper_scale.png in ``--out``) from DIR/summary.json and the
spectra that benchmarks/paper_scale.py stored in DIR (docs/data/paper_scale).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import subprocess
import sys
import textwrap
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE / "img"
DEFAULT_WORK = Path("out") / "paper_figures"
FIGURE_FILES = {2: "fig2_bridge.png", 3: "fig3_collapse.png", 5: "fig5_sharpening.png"}

# Paper values (Fig. 3: kT = 0.005, gamma0 = 0.02, A = 0.450 for Voronoi; Fig. 5 inset fit).
KT, GAMMA0, DT = 0.005, 0.02, 0.01
PAPER_A = 0.45
PAPER_B1, PAPER_B2 = 0.093, 1.565

# Each scale: the Brownian-bridge grid (Fig. 2), the Voronoi sizes and runs (Fig. 3), and the
# (kT, gamma0, dt, steps, save_every, t_min) runs at one size (Fig. 5).  Times: t = steps * dt.
SCALES: dict[str, dict] = {
    "smallest": {
        "bridge": {
            "kts": [0.01, 0.04],
            "gammas": [0.01],
            "cusps": [0.008],
            "lengths": [16, 64],
            "samples": 2000,
        },
        "fig3": {
            "lengths": [8, 10],
            "conventions": ["single"],
            "steps": 20_000,
            "save_every": 1_000,
            "t_min": 50.0,
            "unweighted": False,
        },
        "fig5": {
            "length": 8,
            "convention": "single",
            "runs": [
                (0.005, 0.02, 0.01, 20_000, 1_000, 50.0),
                (0.005, 0.08, 0.01, 10_000, 500, 20.0),
                (0.005, 0.32, 0.01, 10_000, 500, 20.0),
            ],
        },
    },
    "small": {
        "bridge": {
            "kts": [0.005, 0.01, 0.02, 0.04],
            "gammas": [0.005, 0.04],
            "cusps": [0.004, 0.032],
            "lengths": [16, 40, 100],
            "samples": 5000,
        },
        "fig3": {
            "lengths": [10, 14, 20],
            "conventions": ["single", "cellgpu"],
            "steps": 1_000_000,
            "save_every": 5_000,
            "t_min": 5000.0,
            "unweighted": True,
        },
        "fig5": {
            "length": 14,
            "convention": "cellgpu",
            "runs": [
                (0.005, 0.02, 0.01, 1_000_000, 5_000, 5000.0),  # = the L = 14 run of Fig. 3
                (0.005, 0.08, 0.01, 200_000, 1_000, 200.0),
                (0.005, 0.32, 0.01, 200_000, 1_000, 200.0),
                (0.001, 0.32, 0.01, 200_000, 1_000, 200.0),
                (0.001, 0.64, 0.001, 600_000, 3_000, 100.0),
            ],
        },
    },
}


def _g(x: float) -> str:
    """A number as it appears in commands and file names (0.005, 1e-05, 5000)."""
    return f"{x:g}"


def _split(command: str) -> list[str]:
    """The argv of one command written as a shell line (paths quoted with shlex.quote)."""
    return shlex.split(command)


@dataclass
class Chain:
    """Commands that run one after the other (a simulation and its analysis)."""

    name: str
    figure: int
    commands: list[tuple[str, list[str]]]  # (id, argv after "interfacelab")
    cost: float  # estimated relative cost, for scheduling the longest first
    info: dict = field(default_factory=dict)


@dataclass
class Plan:
    scale: str
    work: Path
    chains: list[Chain]
    finals: list[tuple[int, str, list[str]]]  # (figure, id, argv), after all chains
    figures: tuple[int, ...]

    def commands(self) -> list[tuple[int, str, list[str]]]:
        out = [(c.figure, cid, argv) for c in self.chains for cid, argv in c.commands]
        return out + list(self.finals)

    def command_lines(self) -> list[str]:
        return ["interfacelab " + shlex.join(argv) for _, _, argv in self.commands()]


def _voronoi_chain(
    work: Path,
    name: str,
    figure: int,
    *,
    length,
    kt,
    gamma0,
    dt,
    steps,
    save_every,
    t_min,
    convention,
    seed,
) -> Chain:
    sim, ifc, spec = (str(work / f"{name}{s}.h5") for s in ("", "_interfaces", "_spectrum"))
    q = shlex.quote
    cmds = [
        (
            f"{name}:simulate",
            _split(
                f"simulate voronoi --length {length:g} --kt {kt:g} --gamma0 {gamma0:g} "
                f"--dt {dt:g} --steps {steps} --save-every {save_every} --seed {seed} "
                f"--tension-convention {convention} -o {q(sim)} --force --json"
            ),
        ),
        (f"{name}:extract", _split(f"extract {q(sim)} -o {q(ifc)} --force --json")),
        (
            f"{name}:spectrum",
            _split(f"spectrum {q(ifc)} -o {q(spec)} --t-min {t_min:g} --force --json"),
        ),
    ]
    info = dict(
        length=length,
        kt=kt,
        gamma0=gamma0,
        dt=dt,
        steps=steps,
        t=steps * dt,
        t_min=t_min,
        convention=convention,
        seed=seed,
        spectrum=spec,
    )
    return Chain(name, figure, cmds, cost=length**2 * steps, info=info)


def build_plan(
    scale: str, work: Path | str = DEFAULT_WORK, figures: tuple[int, ...] = (2, 3, 5)
) -> Plan:
    """Every command of a scale, in a fixed order (``--dry-run`` prints them)."""
    if scale not in SCALES:
        raise ValueError(f"unknown scale {scale!r}; choose from {', '.join(SCALES)}")
    spec = SCALES[scale]
    work = Path(work)
    chains: list[Chain] = []
    finals: list[tuple[int, str, list[str]]] = []
    # Seeds: 1.. for the bridges, 101.. for Fig. 3, 201.. for Fig. 5, so that --figures
    # never changes a run.
    seed = 0

    if 2 in figures:
        b = spec["bridge"]
        for potential, key, values in (
            ("harmonic", "--gamma", b["gammas"]),
            ("cusp", "--cusp", b["cusps"]),
        ):
            for kt in b["kts"]:
                for v in values:
                    for length in b["lengths"]:
                        seed += 1
                        name = f"fig2_{potential}_kt{_g(kt)}_{key[2]}{_g(v)}_L{length}"
                        path = str(work / f"{name}.h5")
                        cmds = [
                            (
                                f"{name}:simulate",
                                _split(
                                    f"simulate bridge --potential {potential} --kt {kt:g} "
                                    f"{key} {v:g} --length {length} --samples {b['samples']} "
                                    f"--method exact --seed {seed} -o {shlex.quote(path)} "
                                    "--force --json"
                                ),
                            ),
                            (f"{name}:fit", _split(f"fit bridge {shlex.quote(path)} --json")),
                        ]
                        info = dict(potential=potential, kt=kt, param=v, length=length)
                        chains.append(Chain(name, 2, cmds, cost=1e5, info=info))

    f3, f5 = spec["fig3"], spec["fig5"]
    fig3_runs: dict[tuple[int, str], Chain] = {}
    if 3 in figures or 5 in figures:
        seed = 100
        for convention in f3["conventions"]:
            for length in f3["lengths"]:
                # Fig. 3 runs are made for Fig. 5 too when Fig. 5 reuses one of them.
                reused = (
                    length == f5["length"]
                    and convention == f5["convention"]
                    and any(r[:3] == (KT, GAMMA0, DT) and r[3] == f3["steps"] for r in f5["runs"])
                )
                seed += 1
                if 3 not in figures and not reused:
                    continue
                name = f"fig3_{convention}_L{length}"
                ch = _voronoi_chain(
                    work,
                    name,
                    3,
                    length=length,
                    kt=KT,
                    gamma0=GAMMA0,
                    dt=DT,
                    steps=f3["steps"],
                    save_every=f3["save_every"],
                    t_min=f3["t_min"],
                    convention=convention,
                    seed=seed,
                )
                fig3_runs[(length, convention)] = ch
                chains.append(ch)
    if 3 in figures:
        for convention in f3["conventions"]:
            specs = " ".join(
                shlex.quote(fig3_runs[(L, convention)].info["spectrum"]) for L in f3["lengths"]
            )
            png = shlex.quote(str(work / f"fig3_{convention}_collapse.png"))
            finals.append(
                (
                    3,
                    f"fig3:{convention}:cwt",
                    _split(f"fit cwt {specs} --q2-max 5 --plot {png} --force --json"),
                )
            )
            if f3["unweighted"]:
                finals.append(
                    (
                        3,
                        f"fig3:{convention}:cwt_unweighted",
                        _split(f"fit cwt {specs} --q2-max 5 --unweighted --json"),
                    )
                )
    if 5 in figures:
        spectra = []
        seed = 200
        for kt, gamma0, dt, steps, save_every, t_min in f5["runs"]:
            seed += 1
            key = (f5["length"], f5["convention"])
            if (kt, gamma0, dt) == (KT, GAMMA0, DT) and key in fig3_runs and steps == f3["steps"]:
                ch = fig3_runs[key]
            else:
                name = f"fig5_kt{_g(kt)}_g{_g(gamma0)}"
                ch = _voronoi_chain(
                    work,
                    name,
                    5,
                    length=f5["length"],
                    kt=kt,
                    gamma0=gamma0,
                    dt=dt,
                    steps=steps,
                    save_every=save_every,
                    t_min=t_min,
                    convention=f5["convention"],
                    seed=seed,
                )
                chains.append(ch)
            spectra.append(ch.info["spectrum"])
        files = " ".join(shlex.quote(f) for f in spectra)
        png = shlex.quote(str(work / "fig5_sharpening_cli.png"))
        # at the smallest size (L = 8) the default window 2 <= q <= 3.1 holds one mode only
        window = " --q-range 2,3.2" if scale == "smallest" else ""
        finals.append(
            (
                5,
                "fig5:sharpening",
                _split(f"fit sharpening {files}{window} --plot {png} --force --json"),
            )
        )
    return Plan(scale, work, chains, finals, tuple(figures))


# ----------------------------------------------------------------------------------- running


class Runner:
    """Runs commands as ``python -m interfacelab ARGV`` and keeps their JSON and wall time."""

    def __init__(self, jobs: int, log):
        self.jobs = jobs
        self.log = log
        self.results: dict[str, dict] = {}
        self.walls: dict[str, float] = {}
        self.lock = threading.Lock()
        self.env = dict(os.environ)
        if jobs > 1:
            self.env["NUMBA_NUM_THREADS"] = "1"
        self.env.setdefault("MPLBACKEND", "Agg")

    def run(self, cid: str, argv: list[str]) -> dict:
        line = "interfacelab " + shlex.join(argv)
        with self.lock:
            print(f"$ {line}", flush=True)
        t0 = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, "-m", "interfacelab", *argv],
            env=self.env,
            capture_output=True,
            text=True,
        )
        wall = time.perf_counter() - t0
        with self.lock:
            self.log.write(f"$ {line}\n# {wall:.2f} s, exit {proc.returncode}\n{proc.stderr}\n")
            self.log.flush()
        if proc.returncode != 0:
            raise RuntimeError(f"command failed (exit {proc.returncode}): {line}\n{proc.stderr}")
        res = json.loads(proc.stdout)
        with self.lock:
            self.results[cid] = res
            self.walls[cid] = wall
        return res

    def chain(self, ch: Chain) -> None:
        for cid, argv in ch.commands:
            self.run(cid, argv)

    def run_all(self, plan: Plan) -> None:
        chains = sorted(plan.chains, key=lambda c: -c.cost)  # longest first; stable
        with ThreadPoolExecutor(max_workers=self.jobs) as pool:
            for fut in [pool.submit(self.chain, c) for c in chains]:
                fut.result()
            for fut in [pool.submit(self.run, cid, argv) for _, cid, argv in plan.finals]:
                fut.result()


# -------------------------------------------------------------------------------- statistics


def _prefactor_fit(v, err, x) -> dict:
    """Weighted fit of V = alpha * x through the origin, with a 95 % interval (t, n-1 dof,
    scaled by sqrt(max(1, chi2_reduced)))."""
    from scipy import stats

    v, err, x = (np.asarray(a, dtype=np.float64) for a in (v, err, x))
    w = 1.0 / err**2
    alpha = float(np.sum(w * v * x) / np.sum(w * x * x))
    n = v.size
    chi2 = float(np.sum(w * (v - alpha * x) ** 2) / max(n - 1, 1))
    se = math.sqrt(max(1.0, chi2) / float(np.sum(w * x * x)))
    t = float(stats.t.ppf(0.975, max(n - 1, 1)))
    return {
        "alpha": alpha,
        "alpha_ci": [alpha - t * se, alpha + t * se],
        "chi2_reduced": chi2,
        "n_points": int(n),
    }


def bridge_summary(plan: Plan, results: dict) -> dict:
    out = {}
    for potential in ("harmonic", "cusp"):
        rows = []
        for ch in plan.chains:
            if ch.figure != 2 or ch.info["potential"] != potential:
                continue
            r = results[f"{ch.name}:fit"]
            kt, p, length = ch.info["kt"], ch.info["param"], ch.info["length"]
            scale = kt / p if potential == "harmonic" else (kt / p) ** 2
            v_exact = kt * length / (3.0 * r["prediction"])
            rows.append(
                {
                    "kt": kt,
                    "param": p,
                    "length": length,
                    "variance_mean": r["variance_mean"],
                    "variance_mean_err": r["variance_mean_err"],
                    "collapse_x": scale,
                    "variance_exact": v_exact,
                    "ratio_to_exact": r["variance_mean"] / v_exact,
                    "z": (r["variance_mean"] - v_exact) / r["variance_mean_err"],
                    "gamma_eff": r["gamma_eff"],
                    "gamma_eff_ci": r["gamma_eff_ci"],
                }
            )
        if not rows:
            continue
        v = [r["variance_mean"] for r in rows]
        e = [r["variance_mean_err"] for r in rows]
        x = [r["collapse_x"] * r["length"] for r in rows]
        fit = _prefactor_fit(v, e, x)
        ratios = np.array([r["ratio_to_exact"] for r in rows])
        zs = np.array([r["z"] for r in rows])
        out[potential] = {
            "samples": SCALES[plan.scale]["bridge"]["samples"],
            "collapse": "kT L / gamma" if potential == "harmonic" else "(kT/c)^2 L",
            "prefactor": fit["alpha"],
            "prefactor_ci": fit["alpha_ci"],
            "prefactor_expected": 1 / 6 if potential == "harmonic" else 1 / 3,
            "prefactor_chi2_reduced": fit["chi2_reduced"],
            "ratio_to_exact_mean": float(ratios.mean()),
            "ratio_to_exact_max_dev": float(np.max(np.abs(ratios - 1))),
            "z_max_abs": float(np.max(np.abs(zs))),
            "points": rows,
        }
    return out


def _fit_numbers(r: dict) -> dict:
    keys = (
        "A",
        "A_ci",
        "kt_over_gamma_eff",
        "kt_over_gamma_eff_ci",
        "n_modes",
        "chi2_reduced",
        "equilibrated",
        "stationary_from",
        "weighted",
        "warnings",
    )
    return {k: r.get(k) for k in keys}


def _spectrum_numbers(res: dict, info: dict) -> dict:
    q = np.asarray(res["q"], dtype=np.float64)
    c = info["gamma0"] * info["length"] / info["kt"]
    w2_cwt = info["kt"] * info["length"] / (12 * info["gamma0"])
    return {
        "q": q.tolist(),
        "rescaled": (c * np.asarray(res["hk2"], dtype=np.float64)).tolist(),
        "rescaled_err": (c * np.asarray(res["hk2_err"], dtype=np.float64)).tolist(),
        "w2": res["w2"],
        "w2_over_cwt": res["w2"] / w2_cwt,
        "w2_over_cwt_err": (res.get("w2_err") or float("nan")) / w2_cwt,
        "n_interfaces": res["n_interfaces"],
        "equilibrated": res.get("equilibrated"),
        "stationary_from": res.get("stationary_from"),
    }


def collapse_summary(plan: Plan, results: dict) -> dict:
    out = {}
    f3 = SCALES[plan.scale]["fig3"]
    for convention in f3["conventions"]:
        joint = results.get(f"fig3:{convention}:cwt")
        if joint is None:
            continue
        per = {}
        for ch, fr in zip(
            (c for c in plan.chains if c.figure == 3 and c.info["convention"] == convention),
            joint["files"],
            strict=True,
        ):
            d = _fit_numbers(fr)
            d.update(
                length=ch.info["length"],
                t=ch.info["t"],
                t_min=ch.info["t_min"],
                spectrum=_spectrum_numbers(results[f"{ch.name}:spectrum"], ch.info),
                short_edge_fraction=results[f"{ch.name}:extract"].get("short_edge_fraction_mean"),
                equilibration_time_L25=ch.info["length"] ** 2.5,
            )
            per[str(ch.info["length"])] = d
        entry = {"joint": _fit_numbers(joint), "per_length": per}
        unw = results.get(f"fig3:{convention}:cwt_unweighted")
        if unw is not None:
            entry["joint_unweighted"] = _fit_numbers(unw)
        out[convention] = entry
    return out


def sharpening_summary(plan: Plan, results: dict) -> dict:
    r = results["fig5:sharpening"]
    f5 = SCALES[plan.scale]["fig5"]
    spectra = {ch.info["spectrum"]: ch for ch in plan.chains if "spectrum" in ch.info}
    rows = []
    for fr in r["files"]:
        ch = spectra[fr["input"]]
        d = dict(fr)
        d.update(
            kt=ch.info["kt"],
            gamma0=ch.info["gamma0"],
            dt=ch.info["dt"],
            t=ch.info["t"],
            t_min=ch.info["t_min"],
            spectrum=_spectrum_numbers(results[f"{ch.name}:spectrum"], ch.info),
        )
        rows.append(d)
    keys = (
        "B1",
        "B1_ci",
        "B2",
        "B2_ci",
        "chi2_reduced",
        "n_points",
        "success",
        "message",
        "q_range",
    )
    out = {k: r.get(k) for k in keys}
    out.update(
        length=f5["length"],
        convention=f5["convention"],
        points=rows,
        paper={"B1": PAPER_B1, "B2": PAPER_B2},
    )
    return out


# ---------------------------------------------------------------------------------- figures


def _mpl():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"font.size": 10, "axes.labelsize": 11, "legend.fontsize": 8})
    return plt


def _log_ticks(axis, ticks) -> None:
    """Plain tick labels at the given values of a log axis (no 2x10^1 minor labels)."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullFormatter, NullLocator

    axis.set_major_locator(FixedLocator(ticks))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_locator(NullLocator())
    axis.set_minor_formatter(NullFormatter())


def draw_fig2(path: Path, summary: dict) -> None:
    plt = _mpl()
    fig, axes = plt.subplots(
        2, 2, figsize=(11, 8.4), constrained_layout=True, gridspec_kw={"height_ratios": [1.35, 1]}
    )
    markers = ["o", "s", "^", "D"]
    cmap = plt.get_cmap("coolwarm")
    for col, potential in enumerate(("harmonic", "cusp")):
        ax, axc = axes[0][col], axes[1][col]
        s = summary.get(potential)
        if s is None:
            ax.set_visible(False)
            axc.set_visible(False)
            continue
        pts = s["points"]
        kts = sorted({p["kt"] for p in pts})
        params = sorted({p["param"] for p in pts})
        colour = {kt: cmap(i / max(len(kts) - 1, 1)) for i, kt in enumerate(kts)}
        sym = "\\gamma" if potential == "harmonic" else "c"
        lengths = np.array(sorted({p["length"] for p in pts}), dtype=float)
        ll = np.geomspace(lengths.min() / 1.2, lengths.max() * 1.2, 50)
        n = len(kts) * len(params)
        for i, kt in enumerate(kts):
            for j, par in enumerate(params):
                sel = sorted(
                    (p for p in pts if p["kt"] == kt and p["param"] == par),
                    key=lambda p: p["length"],
                )
                L = np.array([p["length"] for p in sel], dtype=float)
                v = np.array([p["variance_mean"] for p in sel])
                e = np.array([p["variance_mean_err"] for p in sel])
                x = sel[0]["collapse_x"]
                mfc = colour[kt] if j == 0 else "none"
                ax.errorbar(
                    L, v, yerr=1.96 * e, fmt=markers[j % 4], color=colour[kt], ms=6, mfc=mfc, lw=0.8
                )
                ax.plot(ll, s["prefactor"] * x * ll, "--", color=colour[kt], lw=0.8)
                # collapse: <Var> / (x L), x = kT/gamma or (kT/c)^2; offsets only to separate
                k = i * len(params) + j
                shift = 1 + 0.05 * (k - (n - 1) / 2) / max(n - 1, 1)
                axc.errorbar(
                    L * shift,
                    v / (x * L),
                    yerr=1.96 * e / (x * L),
                    fmt=markers[j % 4],
                    color=colour[kt],
                    ms=5,
                    mfc=mfc,
                    lw=0.8,
                )
        exact = s["prefactor_expected"]
        axc.plot(
            ll,
            exact * (1 - 1 / ll**2),
            "k--",
            lw=1.2,
            label=f"exact: {'1/6' if potential == 'harmonic' else '1/3'}"
            r" $\times\,(1 - 1/L^2)$",
        )
        axc.axhline(
            s["prefactor"],
            color="0.5",
            lw=0.8,
            ls=":",
            label=f"fitted prefactor {s['prefactor']:.4f}",
        )
        for a in (ax, axc):
            a.set_xscale("log")
            _log_ticks(a.xaxis, lengths)
            a.set_xlabel("bridge length $L$")
        ax.set_yscale("log")
        axc.set_ylim(exact * 0.9, exact * 1.1)
        if potential == "harmonic":
            axc.set_ylabel(r"$\langle \mathrm{Var}\rangle\,\gamma/(k_BT\,L)$")
            title = (
                r"harmonic $\epsilon = (\gamma/2)s^2$; dashed: $\alpha\,(k_BT/\gamma)L$, "
                rf"$\alpha = {s['prefactor']:.4f}$"
            )
            ctitle = r"collapse by $k_BT\,L/\gamma$"
        else:
            axc.set_ylabel(r"$\langle \mathrm{Var}\rangle\,(c/k_BT)^2/L$")
            title = (
                r"cusp $\epsilon = c|s|$; dashed: $\beta\,(k_BT/c)^2L$, "
                rf"$\beta = {s['prefactor']:.4f}$"
            )
            ctitle = r"collapse by $(k_BT/c)^2 L$"
        ax.set_ylabel(r"$\langle \mathrm{Var}\rangle$ (across bridges, mean over $y$)")
        ax.set_title(title, fontsize=10)
        axc.set_title(ctitle + " (95% error bars)", fontsize=10)
        handles = [
            plt.Line2D([], [], color=colour[kt], marker="o", ls="", label=f"$k_BT$ = {kt:g}")
            for kt in kts
        ]
        handles += [
            plt.Line2D(
                [],
                [],
                color="0.3",
                marker=markers[j % 4],
                ls="",
                mfc="0.3" if j == 0 else "none",
                label=f"${sym}$ = {par:g}",
            )
            for j, par in enumerate(params)
        ]
        ax.legend(handles=handles, loc="upper left", frameon=False, ncol=2)
        axc.legend(loc="upper right", frameon=False)
    samples = next(iter(summary.values()))["samples"]
    fig.suptitle(
        "Fig. 2 (reduced scale): Brownian-bridge variance scaling (exact sampling, "
        f"{samples} bridges per point)",
        fontsize=11,
    )
    fig.savefig(path, dpi=130)
    plt.close(fig)


def _ci(d: dict, key: str = "A") -> str:
    lo, hi = d[f"{key}_ci"]
    return f"{d[key]:.3g} [{lo:.3g}, {hi:.3g}]"


def _errorbar_log(ax, q, y, e, **kw):
    q, y, e = (np.asarray(a, dtype=np.float64) for a in (q, y, e))
    ok = (q > 0) & np.isfinite(y) & (y > 0)
    e = np.nan_to_num(e[ok])
    lower = np.minimum(e, 0.95 * y[ok])
    return ax.errorbar(q[ok], y[ok], yerr=[lower, e], **kw)


def draw_fig3(path: Path, summary: dict) -> None:
    plt = _mpl()
    conventions = list(summary)
    fig, axes = plt.subplots(
        1,
        len(conventions),
        figsize=(5.6 * len(conventions), 4.8),
        sharey=True,
        constrained_layout=True,
        squeeze=False,
    )
    labels = {
        "single": "single (forces $-\\nabla E$)",
        "cellgpu": "cellgpu ($2\\gamma_0$ in forces)",
    }
    for ax, convention in zip(axes[0], conventions, strict=True):
        s = summary[convention]
        per = s["per_length"]
        cmap = plt.get_cmap("Blues" if convention == "single" else "Greens")
        qmin, qmax = np.inf, 0.0
        for i, (L, d) in enumerate(per.items()):
            sp = d["spectrum"]
            col = cmap(0.45 + 0.55 * i / max(len(per) - 1, 1))
            eq = "" if d["equilibrated"] else ", not equil."
            _errorbar_log(
                ax,
                sp["q"],
                sp["rescaled"],
                sp["rescaled_err"],
                fmt="o",
                ms=4,
                lw=0.8,
                color=col,
                label=f"$L$ = {L} ($t$ = {d['t']:g}{eq}): $A$ = {_ci(d)}",
            )
            qmin, qmax = min(qmin, min(sp["q"])), max(qmax, max(sp["q"]))
        qq = np.geomspace(qmin / 1.1, qmax * 1.1, 100)
        j = s["joint"]
        qf = qq[qq**2 < 5]
        ax.plot(qf, j["A"] / qf**2, "k-", lw=1.5, label=f"joint fit $q^2<5$: $A$ = {_ci(j)}")
        ax.plot(qq, 1 / qq**2, ":", color="0.4", lw=1, label="CWT, $A$ = 1")
        ax.plot(qq, PAPER_A / qq**2, "--", color="C3", lw=1, label=f"paper, $A$ = {PAPER_A}")
        ax.set_xscale("log")
        ax.set_yscale("log")
        _log_ticks(ax.xaxis, [0.3, 0.5, 1, 2, 3])
        ax.set_xlabel("$q$")
        eq = "equilibrated" if j["equilibrated"] else "NOT equilibrated (low-q modes short)"
        ax.set_title(f"Voronoi, {labels.get(convention, convention)}\n{eq}", fontsize=9)
        ax.legend(loc="lower left", frameon=False)
        # inset: the rescaled width w^2 / (kT L / 12 gamma0) against L (CWT: 1)
        ins = ax.inset_axes([0.66, 0.66, 0.31, 0.29])
        Ls = [int(L) for L in per]
        w = [per[L]["spectrum"]["w2_over_cwt"] for L in per]
        we = [1.96 * per[L]["spectrum"].get("w2_over_cwt_err", float("nan")) for L in per]
        ins.errorbar(Ls, w, yerr=np.nan_to_num(we), fmt="o", ms=4, color=cmap(0.8), lw=0.8)
        ins.axhline(1.0, color="0.4", ls=":", lw=1)
        ins.axhline(j["A"], color="k", lw=1)
        ins.set_xlim(min(Ls) - 3, max(Ls) + 3)
        ins.set_ylim(0, max(1.3, max(w) * 1.2))
        ins.set_xticks(Ls)
        ins.tick_params(labelsize=7)
        ins.set_xlabel("$L$", fontsize=8, labelpad=0)
        ins.set_ylabel(r"$12\gamma_0 w^2 / k_BT L$", fontsize=8)
        ins.set_title("width (CWT: dotted; fitted $A$: solid)", fontsize=7)
    axes[0][0].set_ylabel(r"$\gamma_0 L \langle|h_k|^2\rangle / k_BT$")
    fig.suptitle(
        f"Fig. 3 (reduced): rescaled spectra, $k_BT$ = {KT}, $\\gamma_0$ = {GAMMA0}", fontsize=10
    )
    fig.savefig(path, dpi=130)
    plt.close(fig)


def draw_fig5(path: Path, summary: dict) -> None:
    plt = _mpl()
    fig, (ax, axa) = plt.subplots(
        1, 2, figsize=(11.5, 4.8), constrained_layout=True, gridspec_kw={"width_ratios": [1.25, 1]}
    )
    pts = summary["points"]
    qlo, qhi = summary["q_range"]
    kts = sorted({p["kt"] for p in pts}, reverse=True)
    cmaps = [plt.get_cmap(n) for n in ("Reds", "Blues", "Greens", "Purples")]
    ymin, ymax = np.inf, 0.0
    qmin, qmax = np.inf, 0.0
    for cm, kt in zip(cmaps, kts, strict=False):
        sel = sorted((p for p in pts if p["kt"] == kt), key=lambda p: p["gamma0"])
        for i, p in enumerate(sel):
            sp = p["spectrum"]
            col = cm(0.4 + 0.6 * i / max(len(sel) - 1, 1))
            _errorbar_log(
                ax,
                sp["q"],
                sp["rescaled"],
                sp["rescaled_err"],
                fmt="o-",
                ms=4,
                lw=0.8,
                color=col,
                label=f"$k_BT$ = {kt:g}, $\\gamma_0$ = {p['gamma0']:g} ($t$ = {p['t']:g})",
            )
            q = np.asarray(sp["q"])
            y = np.asarray(sp["rescaled"])
            win = (q >= qlo) & (q <= qhi)
            if win.any():
                ymin, ymax = min(ymin, y[win].min()), max(ymax, y[win].max())
            qmin, qmax = min(qmin, q.min()), max(qmax, q.max())
    qq = np.geomspace(qmin / 1.1, qmax * 1.1, 100)
    ax.plot(qq, PAPER_A / qq**2, "k--", lw=1, label=f"$A/q^2$, $A$ = {PAPER_A} (paper)")
    ax.plot(qq, 1 / qq**2, ":", color="0.4", lw=1, label="CWT, $A$ = 1")
    if np.isfinite(ymin):
        ax.add_patch(
            plt.Rectangle(
                (qlo, ymin / 1.4),
                qhi - qlo,
                ymax * 1.4 - ymin / 1.4,
                fill=False,
                ls=":",
                lw=1.2,
                ec="k",
            )
        )
    ax.set_xscale("log")
    ax.set_yscale("log")
    _log_ticks(ax.xaxis, [0.3, 0.5, 1, 2, 3])
    ax.set_xlabel("$q$")
    ax.set_ylabel(r"$\gamma_0 L \langle|h_k|^2\rangle / k_BT$")
    ax.set_title(
        f"Voronoi ({summary['convention']}), $L$ = {summary['length']}; dotted box: "
        f"the $q$ window of $A$",
        fontsize=9,
    )
    ax.legend(loc="lower left", frameon=False)

    x = np.array([p["gamma0_over_kt"] for p in pts])
    a = np.array([p["A"] for p in pts])
    axa.set_xscale("log")
    ci = np.array([[np.nan if v is None else v for v in p["A_ci"]] for p in pts])
    axa.errorbar(
        x,
        a,
        yerr=[np.clip(a - ci[:, 0], 0, None), np.clip(ci[:, 1] - a, 0, None)],
        fmt="o",
        color="C0",
        ms=5,
        label=f"$A$, ${qlo:g} \\leq q \\leq {qhi:g}$ (95% CI)",
    )
    xx = np.geomspace(x.min() / 2, x.max() * 2, 200)
    if summary["success"]:
        b1, b2 = summary["B1"], summary["B2"]
        axa.plot(
            xx,
            1 / (b1**2 * xx + b2),
            "k-",
            lw=1.2,
            label=f"fit: $B_1$ = {b1:.3g}, $B_2$ = {b2:.3g}",
        )
    axa.plot(
        xx,
        1 / (PAPER_B1**2 * xx + PAPER_B2),
        "--",
        lw=1,
        color="0.5",
        label=f"paper: $B_1$ = {PAPER_B1}, $B_2$ = {PAPER_B2}",
    )
    axa.set_xlabel(r"$\gamma_0 / k_BT$")
    axa.set_ylabel(r"sharpening factor $A = \gamma_0/\gamma_{\rm eff}$", color="C0")
    axa.set_ylim(0, max(1.0, float(np.nanmax(ci[:, 1]))) * 1.1)
    axa.legend(loc="upper right", frameon=False)
    sef = np.array(
        [np.nan if p["short_edge_fraction"] is None else p["short_edge_fraction"] for p in pts]
    )
    if np.isfinite(sef).any():
        ax2 = axa.twinx()
        ax2.plot(x, 100 * sef, "s", color="C1", ms=5, mfc="none", label="short edges (< 0.05), %")
        ax2.set_ylabel("interface edges shorter than 0.05 (%)", color="C1")
        ax2.set_ylim(0, max(10.0, float(np.nanmax(100 * sef)) * 1.3))
        ax2.legend(loc="lower left", frameon=False)
    axa.set_title(
        "inset of Fig. 5: $A$ vs $\\gamma_0/k_BT$, fit $1/(B_1^2\\gamma_0/k_BT+B_2)$", fontsize=9
    )
    fig.suptitle(
        "Fig. 5 (reduced): spectra for several $\\gamma_0$ and $k_BT$, and the "
        "small-scale sharpening factor",
        fontsize=10,
    )
    fig.savefig(path, dpi=130)
    plt.close(fig)


# ------------------------------------------------------------ from committed data (paper scale)

#: The figures of ``--from-data`` (docs/img), by figure number.
FROM_DATA_FILES = {3: "fig3_paper_scale.png", 5: "fig5_paper_scale.png"}
#: Panel order and labels of the models of benchmarks/paper_scale.py.
MODEL_ORDER = ("single", "cellgpu", "vertex")
MODEL_LABELS = {
    "single": "Voronoi, single (forces $-\\nabla E$)",
    "cellgpu": "Voronoi, cellgpu ($2\\gamma_0$ in forces)",
    "vertex": "vertex model",
}
MODEL_COLOURS = {"single": "C0", "cellgpu": "C2", "vertex": "C4"}
MODEL_CMAPS = {"single": "Blues", "cellgpu": "Greens", "vertex": "Purples"}
#: fit cwt's default window when summary.json does not record one: q^2 < 5 (docs/spectrum.md).
DEFAULT_Q2_MAX = 5.0


def _num(x) -> float:
    """A JSON number as float; None (JSON's NaN) as NaN."""
    return float("nan") if x is None else float(x)


def _pair(ci) -> tuple[float, float]:
    if not ci:
        return (float("nan"), float("nan"))
    return (_num(ci[0]), _num(ci[1]))


def _ci_text(value, ci) -> str:
    lo, hi = _pair(ci)
    return f"{_num(value):.3g} [{lo:.3g}, {hi:.3g}]"


def _models(rows) -> list[str]:
    present = {r["model"] for r in rows}
    return [m for m in MODEL_ORDER if m in present] + sorted(present - set(MODEL_ORDER))


def _yerr(value, ci) -> list[list[float]]:
    """Asymmetric error bar [[below], [above]] of a 95 % interval (0 where it is not finite)."""
    v = _num(value)
    lo, hi = _pair(ci)
    below = v - lo if math.isfinite(lo) else 0.0
    above = hi - v if math.isfinite(hi) else 0.0
    return [[max(below, 0.0)], [max(above, 0.0)]]


def read_rescaled(path: Path, row: dict) -> dict:
    """The rescaled spectrum of one stored run (paper eq. 4; Fig. 3's ordinate).

    Parameters
    ----------
    path : Path
        A spectrum file of benchmarks/paper_scale.py (``interfacelab.read`` gives a Spectrum).
    row : dict
        Its system in summary.json; its ``kt``, ``gamma0``, ``length`` are used only where the
        file's ``/parameters`` lack them.

    Returns
    -------
    dict
        ``q`` (K,) [1/cell], ``rescaled`` = gamma0 L <|h_k|^2> / kT (K,) [cell^2] (A/q^2 for
        the capillary-wave law with gamma_eff = gamma0/A), ``rescaled_err`` (K,) its standard
        error, and the ``kt``, ``gamma0`` [energy, energy/cell] and ``length`` L [cell] used.
    """
    import interfacelab as il

    if not path.is_file():
        raise SystemExit(f"--from-data: {path} is missing (summary.json names it)")
    s = il.read(str(path))
    p = s.parameters or {}
    kt = float(p.get("kt", row["kt"]))
    gamma0 = float(p.get("gamma0", row["gamma0"]))
    length = float(s.length) if s.length else float(row["length"])
    c = gamma0 * length / kt
    return {
        "q": np.asarray(s.q, dtype=np.float64),
        "rescaled": c * np.asarray(s.hk2, dtype=np.float64),
        "rescaled_err": c * np.asarray(s.hk2_err, dtype=np.float64),
        "kt": kt,
        "gamma0": gamma0,
        "length": length,
    }


def _starts(row: dict) -> dict:
    """A of each start of a system: flat (``A_flat``) and rough (the bracket's ``A_other``)."""
    b = row.get("bracket") or {}
    return {
        "flat": (row.get("A_flat"), row.get("A_flat_ci")),
        "rough": (b.get("A_other"), b.get("A_other_ci")),
    }


def _flags(row: dict) -> tuple[bool, bool]:
    """(equilibrated, bracketed) of a system, False where summary.json does not say True."""
    return row.get("equilibrated") is True, (row.get("bracket") or {}).get("agree") is True


def _equilibrated_from(row: dict) -> float | None:
    """The t_min from which summary.json's refit (``from_stationary``, made where a start has
    a ``drift`` mode) calls the system equilibrated; None without one."""
    fs = row.get("from_stationary") or {}
    return _num(fs.get("t_min")) if fs.get("equilibrated") is True else None


def _large_q_max(row: dict) -> float:
    """The upper end of a system's large-scale window (summary.json), 1.3 where it has none."""
    window = row.get("q_range_large_scale") or (None, 1.3)
    return float(window[1])


def _roughness(rows) -> float | None:
    for r in rows:
        a0 = (r.get("bracket") or {}).get("initial_roughness")
        if a0:
            return _num(a0[1])
    return None


def _large_scale_window() -> tuple[float, float] | None:
    """benchmarks/paper_scale.py's large-scale q window [1/cell] (its ``LARGE_SCALE_Q``), for
    a summary.json that does not record it; None where the script is not there."""
    import importlib.util

    path = HERE.parent / "benchmarks" / "paper_scale.py"
    if not path.is_file():
        return None
    spec = importlib.util.spec_from_file_location("_paper_scale", path)
    mod = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(mod)
    except Exception:  # a broken script only costs the label
        return None
    window = getattr(mod, "LARGE_SCALE_Q", None)
    return tuple(window) if window else None


def _record(folder: Path, spectrum_name: str) -> dict:
    path = folder / (Path(spectrum_name).stem + ".json")
    return json.loads(path.read_text()) if path.is_file() else {}


def draw_fig3_from_data(path: Path, data: Path, fig3: dict) -> dict:
    """Fig. 3 at the paper's scale: rescaled spectra of every L and start, per model, with
    the collapse fit A/q^2 (paper eq. 4, A = gamma0/gamma_eff); below, A against L.

    Parameters
    ----------
    path : Path
        The PNG to write.
    data : Path
        The folder of benchmarks/paper_scale.py (spectra under ``data/fig3``).
    fig3 : dict
        summary.json's ``fig3``: ``systems`` (one per model and L, both starts) and
        ``collapse`` (per model, the joint fit of every L).

    Returns
    -------
    dict
        The numbers drawn, by model: ``collapse`` (A, A_ci, n_modes, warnings; None for a
        model with one L) and ``systems`` (per L [cell]: A, A_ci and those of each start, the
        bracket verdict and ``equilibrated``), all as in summary.json.
    """
    plt = _mpl()
    rows = fig3.get("systems", [])
    collapse = fig3.get("collapse", {}) or {}
    models = _models(rows)
    a0 = _roughness(rows)
    n = max(len(models), 1)
    fig = plt.figure(figsize=(max(5.4 * n, 10.0), 8.4), constrained_layout=True)
    gs = fig.add_gridspec(2, n, height_ratios=[1.6, 1])
    axes = [fig.add_subplot(gs[0, i]) for i in range(n)]
    for ax in axes[1:]:
        ax.sharey(axes[0])
    axl = fig.add_subplot(gs[1, :])
    numbers: dict = {}
    folder = data / "fig3"
    for ax, model in zip(axes, models, strict=False):
        sel = sorted((r for r in rows if r["model"] == model), key=lambda r: r["length"])
        cmap = plt.get_cmap(MODEL_CMAPS.get(model, "Greys"))
        qmin, qmax = np.inf, 0.0
        systems = []
        for i, r in enumerate(sel):
            col = cmap(0.55 + 0.45 * i / max(len(sel) - 1, 1))
            eq, br = _flags(r)
            t_eq = _equilibrated_from(r)
            status = ("bracketed" if br else "NOT bracketed") + (
                ""
                if eq
                else f", equil. $t \\geq$ {t_eq:.2g}"
                if t_eq is not None
                else ", not equil."
            )
            for j, name in enumerate(r["spectra"]):
                start = _start_of(name)
                sp = read_rescaled(folder / name, r)
                shift = 1.0 if start == "flat" else 1.025  # rough start drawn a little right
                _errorbar_log(
                    ax,
                    sp["q"] * shift,
                    sp["rescaled"],
                    1.96 * sp["rescaled_err"],
                    fmt="o" if start == "flat" else "s",
                    mfc=col if start == "flat" else "none",
                    ms=4,
                    lw=0.8,
                    color=col,
                    label=(
                        f"$L$ = {r['length']:g}: $A$ = {_ci_text(r['A'], r['A_ci'])}"
                        + (
                            ""
                            if r.get("A_large_scale") is None
                            else f"; $q \\leq$ {_large_q_max(r):g}: "
                            + _ci_text(r["A_large_scale"], r.get("A_large_scale_ci"))
                        )
                        + f"; {status}"
                        if j == 0
                        else None
                    ),
                )
                qmin, qmax = min(qmin, float(sp["q"].min())), max(qmax, float(sp["q"].max()))
            starts = _starts(r)
            systems.append(
                {
                    "length": r["length"],
                    "A": r.get("A"),
                    "A_ci": r.get("A_ci"),
                    "A_flat": starts["flat"][0],
                    "A_flat_ci": starts["flat"][1],
                    "A_rough": starts["rough"][0],
                    "A_rough_ci": starts["rough"][1],
                    "A_large_scale": r.get("A_large_scale"),
                    "A_large_scale_ci": r.get("A_large_scale_ci"),
                    "q_range_large_scale": r.get("q_range_large_scale"),
                    "bracket_agree": br,
                    "bracket_verdict": (r.get("bracket") or {}).get("verdict"),
                    "equilibrated": eq,
                    "equilibrated_from": t_eq,
                    "warnings": r.get("warnings") or [],
                }
            )
        if not np.isfinite(qmin):
            continue
        qq = np.geomspace(qmin / 1.1, qmax * 1.1, 100)
        c = collapse.get(model)
        # the collapse of every L; with one L, that system's fit (both starts together)
        fit, what = (c, "collapse, all $L$") if c else (sel[0] if len(sel) == 1 else None, "fit")
        if fit and fit.get("A") is not None:
            if fit.get("q_range"):
                lo, hi = _pair(fit["q_range"])
                qf, window = qq[(qq >= lo / 1.05) & (qq <= hi * 1.05)], f"{lo:.3g} ≤ $q$ ≤ {hi:.3g}"
            else:
                qf, window = qq[qq**2 < DEFAULT_Q2_MAX], f"$q^2$ < {DEFAULT_Q2_MAX:g}"
            ax.plot(
                qf,
                _num(fit["A"]) / qf**2,
                "k-",
                lw=1.5,
                label=f"{what} ({window}): $A$ = {_ci_text(fit['A'], fit.get('A_ci'))}",
            )
        ax.plot(qq, 1 / qq**2, ":", color="0.4", lw=1, label="CWT, $A$ = 1")
        ax.plot(qq, PAPER_A / qq**2, "--", color="C3", lw=1, label=f"paper, $A$ = {PAPER_A}")
        ax.plot([], [], "o", color="0.35", ms=4, label="flat start ($A_0$ = 0), filled")
        rough = "rough start" + ("" if a0 is None else f" ($A_0$ = {a0:g})") + ", hollow"
        ax.plot([], [], "s", color="0.35", mfc="none", ms=4, label=rough)
        ax.set_xscale("log")
        ax.set_yscale("log")
        _log_ticks(ax.xaxis, [0.2, 0.3, 0.5, 1, 2, 3])
        ax.set_xlabel("$q$ (1/cell)")
        not_eq = [
            f"{s['length']:g}"
            for s in systems
            if not s["equilibrated"] and s["equilibrated_from"] is None
        ]
        later = [
            f"$L$ = {s['length']:g} from $t$ = {s['equilibrated_from']:.2g}"
            for s in systems
            if not s["equilibrated"] and s["equilibrated_from"] is not None
        ]
        not_br = [f"{s['length']:g}" for s in systems if not s["bracket_agree"]]
        flags = []
        if not_eq:
            flags.append(f"NOT equilibrated at $L$ = {', '.join(not_eq)}")
        if later:
            flags.append(f"equilibrated at {', '.join(later)} (a drift flag before)")
        if not_br:
            flags.append(f"NOT bracketed at $L$ = {', '.join(not_br)}")
        if c and c.get("warnings"):
            flags.append(f"collapse fit: {len(c['warnings'])} warning(s)")
        head = MODEL_LABELS.get(model, model)
        ax.set_title(
            head + "\n" + ("\n".join(flags) if flags else "every L equilibrated and bracketed"),
            fontsize=8.5,
            color="C3" if flags else "k",
        )
        ax.legend(loc="lower left", frameon=False, fontsize=6.5)
        numbers[model] = {
            "collapse": (
                {k: c.get(k) for k in ("A", "A_ci", "n_modes", "warnings")} if c else None
            ),
            "systems": systems,
        }
    if models:
        axes[0].set_ylabel(r"$\gamma_0 L \langle|h_k|^2\rangle / k_BT$ (cell$^2$)")

    # A against L per model: each start, the two together, the two together in the
    # large-scale window where summary.json has it; the collapse as a band.  Models side by
    # side at each L, within a model the four fits; offsets scale with the spacing of L.
    lengths = sorted({s["length"] for m in numbers.values() for s in m["systems"]})
    unit = min(np.diff(lengths)) if len(lengths) > 1 else 4.0
    offsets = {"flat": -0.12, "rough": -0.04, "joint": 0.04, "large": 0.12}
    top = 1.3
    large_window = None
    for k, model in enumerate(numbers):
        col = MODEL_COLOURS.get(model, f"C{k + 5}")
        dx = 0.3 * (k - (len(numbers) - 1) / 2)
        for s in numbers[model]["systems"]:
            large_window = large_window or s.get("q_range_large_scale")
            for what, (v, ci, fmt, mfc) in {
                "flat": (s["A_flat"], s["A_flat_ci"], "o", col),
                "rough": (s["A_rough"], s["A_rough_ci"], "s", "none"),
                "joint": (s["A"], s["A_ci"], "D", col),
                "large": (s.get("A_large_scale"), s.get("A_large_scale_ci"), "^", col),
            }.items():
                if v is None:
                    continue
                axl.errorbar(
                    [s["length"] + unit * (offsets[what] + dx)],
                    [_num(v)],
                    yerr=_yerr(v, ci),
                    fmt=fmt,
                    mfc=mfc,
                    color=col,
                    ms=6 if what == "joint" else 4,
                    lw=1.2 if what == "joint" else 0.7,
                    alpha=1.0 if what == "joint" else 0.7,
                )
            hi = _pair(s["A_ci"])[1]
            if math.isfinite(hi):
                top = max(top, 1.15 * hi)
        c = numbers[model]["collapse"]
        label = MODEL_LABELS.get(model, model)
        if c and c.get("A") is not None:
            lo, hi = _pair(c.get("A_ci"))
            axl.axhline(_num(c["A"]), color=col, lw=1)
            if math.isfinite(lo) and math.isfinite(hi):
                axl.axhspan(lo, hi, color=col, alpha=0.12, lw=0)
            label += f": collapse $A$ = {_ci_text(c['A'], c.get('A_ci'))}"
        axl.plot([], [], "D", color=col, label=label)
    axl.axhline(1.0, color="0.4", ls=":", lw=1, label="CWT, $A$ = 1")
    axl.axhline(PAPER_A, color="C3", ls="--", lw=1, label=f"paper, $A$ = {PAPER_A}")
    axl.plot([], [], "o", color="0.35", ms=4, label="flat start")
    axl.plot([], [], "s", color="0.35", mfc="none", ms=4, label="rough start")
    axl.plot([], [], "D", color="0.35", ms=6, label="both starts together (95% CI)")
    if any(s.get("A_large_scale") is not None for m in numbers.values() for s in m["systems"]):
        large_window = large_window or _large_scale_window()
        if large_window:
            lo, hi = _pair(large_window)
            wl = f"{lo:g} ≤ $q$ ≤ {hi:g}"
        else:
            wl = "the large-scale window of benchmarks/paper_scale.py"
        axl.plot([], [], "^", color="0.35", ms=5, label=f"both starts, {wl}")
    if lengths:
        axl.set_xticks(lengths)
        axl.set_xlim(lengths[0] - 0.6 * unit, lengths[-1] + 0.6 * unit)
    axl.set_ylim(0, min(top, 5.0))
    axl.set_xlabel("$L$ (cells)")
    axl.set_ylabel(r"$A = \gamma_0/\gamma_{\rm eff}$")
    axl.set_title(
        "A against L (bands: the collapse fit's 95% CI; a start's CI may run off the axis)",
        fontsize=8.5,
    )
    axl.legend(loc="upper left", frameon=False, fontsize=7, ncol=3 if n > 1 else 2)
    kt, g0 = (rows[0]["kt"], rows[0]["gamma0"]) if rows else (KT, GAMMA0)
    fig.suptitle(
        f"Fig. 3 at the paper's scale (HMC, exact sampling): rescaled spectra, $k_BT$ = {kt:g},"
        f" $\\gamma_0$ = {g0:g}; error bars 95%",
        fontsize=10,
    )
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return numbers


def _start_of(name: str) -> str:
    """The start ("rough" or "flat") of a spectrum named by benchmarks/paper_scale.py."""
    return "rough" if Path(name).stem.endswith("_rough") else "flat"


def _fig5_points(data: Path, fig5: dict, model: str, rows: list[dict]) -> tuple[list, str]:
    """A in the sharpening window of each spectrum (flat and rough) of one model, and where
    it came from: summary.json's ``files`` of the sharpening fit when it keeps them, else
    ``fit cwt --q-range`` of each stored spectrum over the window of the fit (the same
    numbers: fit sharpening fits each spectrum so)."""
    import interfacelab as il

    sh = (fig5.get("sharpening") or {}).get(model) or {}
    folder = data / "fig5"
    window = sh.get("q_range")
    by_name = {Path(f["input"]).name: f for f in sh.get("files") or [] if "input" in f}
    points, source = [], "summary.json"
    for r in rows:
        for name in r["spectra"]:
            start = _start_of(name)
            f = by_name.get(name)
            if f is None:
                path = folder / name
                if not path.is_file():
                    raise SystemExit(f"--from-data: {path} is missing (summary.json names it)")
                f = il.fit_cwt(str(path), q_range=tuple(window) if window else None).to_dict()
                source = "refitted"
            rec = _record(folder, name)
            sef = rec.get("short_edge_fraction")
            if sef is None and start == "flat":
                sef = r.get("short_edge_fraction")
            points.append(
                {
                    "gamma0_over_kt": r["gamma0_over_kt"],
                    "start": start,
                    "A": f.get("A"),
                    "A_ci": f.get("A_ci"),
                    "short_edge_fraction": sef,
                    "equilibrated": r.get("equilibrated") is True,
                    "bracketed": (r.get("bracket") or {}).get("agree") is True,
                }
            )
    return points, source


def draw_fig5_from_data(path: Path, data: Path, fig5: dict) -> dict:
    """Fig. 5's inset at the paper's scale: A(gamma0/kT) in the sharpening window per model
    and start, the fit 1/(B1^2 gamma0/kT + B2) (paper eq. 17) with B1, B2 from summary.json,
    the paper's curve, and the short-edge fraction against gamma0/kT.

    Parameters
    ----------
    path : Path
        The PNG to write.
    data : Path
        The folder of benchmarks/paper_scale.py (spectra and records under ``data/fig5``).
    fig5 : dict
        summary.json's ``fig5``: ``systems`` (one per model and gamma0/kT, both starts) and
        ``sharpening`` (per model, the fit of B1 and B2).

    Returns
    -------
    dict
        The numbers drawn, by model: ``sharpening`` (B1, B1_ci, B2, B2_ci, q_range [1/cell],
        success, or ``error``, as in summary.json), ``points`` (gamma0/kT [1/cell], start,
        A, A_ci, short_edge_fraction, equilibrated, bracketed) and ``points_from``
        ("summary.json", or "refitted": A fitted here from the spectra over the fit's
        window, as fit sharpening does).
    """
    plt = _mpl()
    rows = fig5.get("systems", [])
    sharpening = fig5.get("sharpening", {}) or {}
    models = _models(rows)
    fig, (ax, axs) = plt.subplots(
        1, 2, figsize=(12, 5.0), constrained_layout=True, gridspec_kw={"width_ratios": [1.3, 1]}
    )
    numbers: dict = {}
    xall, top, flags = [], 1.3, []
    for k, model in enumerate(models):
        col = MODEL_COLOURS.get(model, f"C{k + 5}")
        sel = sorted((r for r in rows if r["model"] == model), key=lambda r: r["gamma0_over_kt"])
        points, source = _fig5_points(data, fig5, model, sel)
        for p in points:
            # starts and models side by side at each gamma0/kT
            shift = (0.97 if p["start"] == "flat" else 1.03) * 1.15 ** (k - (len(models) - 1) / 2)
            x = p["gamma0_over_kt"] * shift
            fmt, mfc = ("o", col) if p["start"] == "flat" else ("s", "none")
            if p["A"] is not None:
                ax.errorbar(
                    [x],
                    [_num(p["A"])],
                    yerr=_yerr(p["A"], p["A_ci"]),
                    fmt=fmt,
                    mfc=mfc,
                    color=col,
                    ms=5,
                    lw=0.8,
                )
                hi = _pair(p["A_ci"])[1]
                top = max(top, 1.1 * _num(p["A"]) if not math.isfinite(hi) else 1.1 * hi)
            if p["short_edge_fraction"] is not None:
                axs.plot([x], [100 * _num(p["short_edge_fraction"])], fmt, mfc=mfc, color=col)
            xall.append(p["gamma0_over_kt"])
        sh = sharpening.get(model)
        name = MODEL_LABELS.get(model, model)
        if sh and "error" not in sh and sh.get("B1") is not None and xall:
            xx = np.geomspace(min(xall) / 2, max(xall) * 2, 200)
            # the fit over the kT = 0.005 systems solid where summary.json has one (the
            # kT = 0.001 interfaces keep their start's topology), that over all dotted
            fits = [(sh, "all systems", ":" if sh.get("kt_0.005_only") else "-", 1.0)]
            if sh.get("kt_0.005_only"):
                fits.insert(0, (sh["kt_0.005_only"], "$k_BT$ = 0.005", "-", 1.3))
            for f, which, style, lw in fits:
                if f.get("B1") is None:
                    continue
                b1, b2 = _num(f["B1"]), _num(f["B2"])
                ok = "" if f.get("success", True) else " (fit did not converge)"
                ax.plot(
                    xx,
                    1 / (b1**2 * xx + b2),
                    style,
                    color=col,
                    lw=lw,
                    label=f"{name}, {which}: $B_1$ = {_ci_text(f['B1'], f.get('B1_ci'))}, "
                    f"$B_2$ = {_ci_text(f['B2'], f.get('B2_ci'))}{ok}",
                )
        else:
            why = (sh or {}).get("error", "fewer than 3 values of gamma0/kT")
            ax.plot([], [], "-", color=col, label=f"{name}: no fit ({why})")
        axs.plot([], [], "o", color=col, label=name)
        bad_eq = [f"{r['gamma0_over_kt']:g}" for r in sel if r.get("equilibrated") is not True]
        bad_br = [
            f"{r['gamma0_over_kt']:g}"
            for r in sel
            if (r.get("bracket") or {}).get("agree") is not True
        ]
        frozen = [f"{r['gamma0_over_kt']:g}" for r in sel if r.get("topology_sampled") is False]
        said = [
            f"{what} at {'all' if len(at) == len(sel) else ', '.join(at)}"
            for what, at in (
                ("NOT equilibrated", bad_eq),
                ("NOT bracketed", bad_br),
                ("topology NOT sampled", frozen),
            )
            if at
        ]
        if said:  # a line per model (wrapped), so that the title stays short
            flags += textwrap.wrap(f"{model}, by gamma0/kT: " + "; ".join(said), width=75)
        numbers[model] = {
            "sharpening": dict(sh) if sh else None,
            "points": points,
            "points_from": source,
        }
    if xall:
        xx = np.geomspace(min(xall) / 2, max(xall) * 2, 200)
        ax.plot(
            xx,
            1 / (PAPER_B1**2 * xx + PAPER_B2),
            "--",
            color="0.5",
            lw=1,
            label=f"paper: $B_1$ = {PAPER_B1}, $B_2$ = {PAPER_B2}",
        )
    windows = {tuple(s["q_range"]) for s in sharpening.values() if s and s.get("q_range")}
    wtext = ", ".join(f"{lo:g} ≤ $q$ ≤ {hi:g}" for lo, hi in sorted(windows)) or "default"
    ax.plot([], [], "o", color="0.35", ms=5, label="flat start (95% CI)")
    ax.plot([], [], "s", color="0.35", mfc="none", ms=5, label="rough start")
    for a in (ax, axs):
        a.set_xscale("log")
        a.set_xlabel(r"$\gamma_0 / k_BT$ (1/cell)")
        if xall:
            a.set_xlim(min(xall) / 1.6, max(xall) * 1.6)
            _log_ticks(a.xaxis, sorted(set(xall)))
    ax.set_ylabel(r"$A = \gamma_0/\gamma_{\rm eff}$ (95% CI)")
    ax.set_ylim(0, min(top, 4.0))
    ax.legend(loc="best", frameon=False, fontsize=7)
    ax.set_title(
        f"A in the window {wtext} (1/cell), fit $1/(B_1^2\\gamma_0/k_BT+B_2)$\n"
        + ("\n".join(flags) if flags else "every system equilibrated and bracketed"),
        fontsize=8.5,
        color="C3" if flags else "k",
    )
    axs.plot([], [], "o", color="0.35", label="flat start")
    axs.plot([], [], "s", color="0.35", mfc="none", label="rough start")
    axs.set_ylabel("interface edges shorter than 0.05 cell (%)")
    axs.set_ylim(bottom=0)
    axs.set_title("short-edge fraction (records of the runs)", fontsize=9)
    axs.legend(loc="upper left", frameon=False, fontsize=7)
    lengths = sorted({r["length"] for r in rows})
    fig.suptitle(
        "Fig. 5 at the paper's scale (HMC, exact sampling), $L$ = "
        + ", ".join(f"{v:g}" for v in lengths),
        fontsize=10,
    )
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return numbers


def from_data(data: Path, out: Path) -> dict:
    """``--from-data DIR``: Figs. 3 and 5 from benchmarks/paper_scale.py's stored spectra and
    DIR/summary.json; runs no simulation.

    Parameters
    ----------
    data : Path
        DIR, holding ``summary.json`` and the spectra and records under ``fig3/``, ``fig5/``.
    out : Path
        Where the PNGs go (:data:`FROM_DATA_FILES`).

    Returns
    -------
    dict
        ``fig3``, ``fig5``: the numbers drawn (:func:`draw_fig3_from_data`,
        :func:`draw_fig5_from_data`), also printed; ``figures``: the PNGs by figure number;
        ``missing``: the figures summary.json lacks (not drawn, and said so on stdout).
    """
    if not (data / "summary.json").is_file():
        raise SystemExit(
            f"--from-data: no summary.json in {data} (make it with python "
            f"benchmarks/paper_scale.py summary --data {data})"
        )
    summary = json.loads((data / "summary.json").read_text())
    out.mkdir(parents=True, exist_ok=True)
    res: dict = {"data": str(data), "figures": {}, "missing": []}
    for fig, draw in ((3, draw_fig3_from_data), (5, draw_fig5_from_data)):
        key = f"fig{fig}"
        if not (summary.get(key) or {}).get("systems"):
            res["missing"].append(key)
            print(f"Fig. {fig}: {data / 'summary.json'} holds no {key} systems; not drawn")
            continue
        png = out / FROM_DATA_FILES[fig]
        res[key] = draw(png, data, summary[key])
        res["figures"][str(fig)] = str(png)
    print_from_data(res)
    return res


def print_from_data(res: dict) -> None:
    for model, d in res.get("fig3", {}).items():
        c = d["collapse"]
        head = f"Fig. 3 {model}: "
        if c:
            head += f"collapse A = {_ci_text(c['A'], c['A_ci'])} ({c['n_modes']} modes)"
            head += f"; {len(c['warnings'] or [])} warning(s)"
        else:
            head += "no collapse fit (one L)"
        print(head)
        for s in d["systems"]:
            print(
                f"   L = {s['length']:g}: A = {_ci_text(s['A'], s['A_ci'])} (flat "
                f"{_ci_text(s['A_flat'], s['A_flat_ci'])}, rough "
                f"{_ci_text(s['A_rough'], s['A_rough_ci'])}); bracketed {s['bracket_agree']}, "
                f"equilibrated {s['equilibrated']}"
            )
            if s["A_large_scale"] is not None:
                print(
                    "      large-scale window: A = "
                    f"{_ci_text(s['A_large_scale'], s['A_large_scale_ci'])}"
                )
            for w in s["warnings"]:
                print(f"      warning: {w}")
    for model, d in res.get("fig5", {}).items():
        sh = d["sharpening"] or {}
        if "error" in sh:
            print(f"Fig. 5 {model}: no sharpening fit: {sh['error']}")
        elif sh.get("B1") is not None:
            print(
                f"Fig. 5 {model}: B1 = {_ci_text(sh['B1'], sh.get('B1_ci'))}, B2 = "
                f"{_ci_text(sh['B2'], sh.get('B2_ci'))} over q in {sh.get('q_range')} "
                f"(paper {PAPER_B1}, {PAPER_B2})"
            )
        else:
            print(f"Fig. 5 {model}: no sharpening fit (fewer than 3 values of gamma0/kT)")
        if d["points_from"] != "summary.json":
            print(
                "   A per spectrum fitted here over the fit's window (summary.json keeps "
                "B1, B2 only)"
            )
        for p in d["points"]:
            sef = p["short_edge_fraction"]
            print(
                f"   gamma0/kT = {p['gamma0_over_kt']:g} {p['start']}: A = "
                f"{_ci_text(p['A'], p['A_ci'])}, short edges "
                f"{'n/a' if sef is None else f'{100 * sef:.1f} %'}, equilibrated "
                f"{p['equilibrated']}, bracketed {p['bracketed']}"
            )
    for fig, png in res["figures"].items():
        print(f"Fig. {fig}: {png}")


# ------------------------------------------------------------------------------------- main


def _parse_figures(text: str) -> tuple[int, ...]:
    try:
        figs = tuple(sorted({int(v) for v in text.split(",") if v.strip()}))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--figures: expected e.g. 2,3,5; got {text!r}") from None
    if not figs or not set(figs) <= set(FIGURE_FILES):
        raise argparse.ArgumentTypeError(f"--figures: choose from 2, 3, 5; got {text!r}")
    return figs


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument(
        "--scale",
        choices=list(SCALES),
        default="small",
        help="small: the committed figures (~10 min on 2 cores); smallest: < 1 min",
    )
    p.add_argument(
        "--out", type=Path, default=DEFAULT_OUT, help="where the PNGs go (default: docs/img)"
    )
    p.add_argument(
        "--work",
        type=Path,
        default=None,
        help="intermediate files, commands.txt and summary.json "
        "(default: out/paper_figures; with --out, OUT/work)",
    )
    p.add_argument("--jobs", type=int, default=2, help="commands run at a time (default 2)")
    p.add_argument(
        "--figures",
        type=_parse_figures,
        default=(2, 3, 5),
        help="which figures, e.g. 3,5 (default 2,3,5)",
    )
    p.add_argument("--dry-run", action="store_true", help="print the commands, run nothing")
    p.add_argument(
        "--replot",
        action="store_true",
        help="redraw the figures from WORK/summary.json, run nothing",
    )
    p.add_argument(
        "--from-data",
        type=Path,
        default=None,
        metavar="DIR",
        help="draw Figs. 3 and 5 at the paper's scale (OUT/fig3_paper_scale.png, "
        "fig5_paper_scale.png) from DIR/summary.json and the spectra of "
        "benchmarks/paper_scale.py, e.g. docs/data/paper_scale; run nothing",
    )
    args = p.parse_args(argv)
    if args.jobs < 1:
        p.error("--jobs must be >= 1")
    if args.from_data is not None and (args.dry_run or args.replot):
        p.error("--from-data runs nothing already; drop --dry-run/--replot")
    if args.work is None:
        args.work = DEFAULT_WORK if args.out == DEFAULT_OUT else args.out / "work"
    return args


def main(argv=None) -> dict:
    args = parse_args(argv)
    if args.from_data is not None:
        return from_data(args.from_data, args.out)
    plan = build_plan(args.scale, args.work, args.figures)
    if args.dry_run:
        for line in plan.command_lines():
            print(line)
        return {"commands": plan.command_lines()}
    if args.replot:
        summary = json.loads((args.work / "summary.json").read_text())
        args.out.mkdir(parents=True, exist_ok=True)
        draw_all(summary, args.out)
        print_summary(summary)
        return summary
    args.work.mkdir(parents=True, exist_ok=True)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.work / "commands.txt").write_text("\n".join(plan.command_lines()) + "\n")
    t0 = time.perf_counter()
    with open(args.work / "commands.log", "w") as log:
        runner = Runner(args.jobs, log)
        runner.run_all(plan)
    wall_commands = time.perf_counter() - t0

    summary: dict = {"scale": args.scale, "jobs": args.jobs, "commands": plan.command_lines()}
    seconds = {}
    for fig, cid, _ in plan.commands():
        seconds[str(fig)] = seconds.get(str(fig), 0.0) + runner.walls[cid]
    if 2 in plan.figures:
        summary["fig2"] = bridge_summary(plan, runner.results)
    if 3 in plan.figures:
        summary["fig3"] = collapse_summary(plan, runner.results)
    if 5 in plan.figures:
        summary["fig5"] = sharpening_summary(plan, runner.results)
    summary["figures"] = draw_all(summary, args.out)
    summary["timing"] = {
        "wall_seconds_commands": wall_commands,
        "wall_seconds_total": time.perf_counter() - t0,
        "command_seconds_by_figure": seconds,
        "command_seconds": dict(runner.walls),
        "cpu_count": os.cpu_count(),
    }
    (args.work / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    print_summary(summary)
    return summary


def draw_all(summary: dict, out: Path) -> dict:
    """Draw the figures whose numbers are in ``summary``; their paths by figure number."""
    drawn = {}
    for fig, draw in ((2, draw_fig2), (3, draw_fig3), (5, draw_fig5)):
        if f"fig{fig}" in summary:
            draw(out / FIGURE_FILES[fig], summary[f"fig{fig}"])
            drawn[str(fig)] = str(out / FIGURE_FILES[fig])
    return drawn


def print_summary(s: dict) -> None:
    print(
        f"\n== scale {s['scale']}: {len(s['commands'])} commands, "
        f"{s['timing']['wall_seconds_total']:.0f} s wall with {s['jobs']} job(s)"
    )
    for fig, sec in s["timing"]["command_seconds_by_figure"].items():
        print(f"   Fig. {fig}: {sec:.0f} s of command time")
    for potential, d in s.get("fig2", {}).items():
        lo, hi = d["prefactor_ci"]
        print(
            f"Fig. 2 {potential}: <Var> = alpha x {d['collapse']}, alpha = {d['prefactor']:.4f}"
            f" [{lo:.4f}, {hi:.4f}] (exact {d['prefactor_expected']:.4f}); <Var>/exact: mean "
            f"{d['ratio_to_exact_mean']:.4f}, max |dev| {d['ratio_to_exact_max_dev']:.3f}, "
            f"max |z| {d['z_max_abs']:.2f}"
        )
    for convention, d in s.get("fig3", {}).items():
        j = d["joint"]
        line = (
            f"Fig. 3 {convention}: joint A = {_ci(j)} ({j['n_modes']} modes, "
            f"equilibrated {j['equilibrated']})"
        )
        if "joint_unweighted" in d:
            line += f"; unweighted A = {_ci(d['joint_unweighted'])}"
        print(line)
        for L, p in d["per_length"].items():
            print(
                f"   L = {L}: A = {_ci(p)}, equilibrated {p['equilibrated']}, stationary from "
                f"{p['stationary_from']}, w2/w2_CWT = {p['spectrum']['w2_over_cwt']:.3f}"
            )
    if "fig5" in s:
        d = s["fig5"]
        print(
            f"Fig. 5 ({d['convention']}, L = {d['length']}): B1 = {d['B1']:.4g} "
            f"{_fmt_ci(d['B1_ci'])}, B2 = {d['B2']:.4g} {_fmt_ci(d['B2_ci'])} "
            f"(paper 0.093, 1.565); {d['message']}"
        )
        for p in d["points"]:
            sef = p["short_edge_fraction"]
            print(
                f"   gamma0/kT = {p['gamma0_over_kt']:g}: A = {_ci(p)}, short edges "
                f"{'n/a' if sef is None else f'{100 * sef:.1f} %'}, equilibrated "
                f"{p['equilibrated']}"
            )


def _fmt_ci(ci) -> str:
    lo, hi = (float("nan") if v is None else v for v in ci)
    return f"[{lo:.3g}, {hi:.3g}]"


if __name__ == "__main__":
    main()

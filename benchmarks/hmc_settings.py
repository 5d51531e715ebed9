"""Benchmark: how fast HMC's settings decorrelate the slowest interface modes.

A cheap screen of ``--dynamics hmc`` settings (trajectory length K, friction, target
acceptance, persistent uniform delta) beside MD with Nose-Hoover, on the two-population
Voronoi strips at the paper's kT = 0.005, gamma0 = 0.02 (single convention).  Each run
relaxes and tunes as ``interfacelab simulate`` does, drops ``--burn`` tau, then records every
``--frame`` tau, for each of the two interfaces (at x = L/2 and x = 0), the modes k = 1, 2
of the type-1 cells in the half box around it,

    g_k = |sum_{type 1, |x - x_interface| < L/4} exp(2 pi i k y / L)|^2,

which is L^2 |h_k|^2 of that interface up to the (small, fast) density noise of the cells:
the type-1 cells fill the side of the interface, so the sum is minus the Fourier transform of
the height.  It needs no interface extraction, so a setting costs only its simulation; the
equilibrium mean of g_1 is a check (about L^2 kT / (L gamma0 q^2) = 50 at L = 20).  Reported
per run: the tuned step, the acceptance, the CPU time per tau of simulated time, and the
integrated autocorrelation time of g_1 and g_2 of each interface (Sokal's window, c = 5).
``benchmarks/equilibration_times.py`` measures the real |h_1|^2 through extraction for the
settings chosen here.

    NUMBA_NUM_THREADS=1 python benchmarks/hmc_settings.py --length 20 --time 20000 \
        --seeds 1 2 --workers 2 --json docs/data/equilibration/hmc_settings_L20.json \
        --runs 'md:dynamics=md,dt=0.01' 'default:' 'K100:K=100,friction=0.01,acceptance=0.85'

Not part of CI.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

KT, GAMMA0 = 0.005, 0.02


def interface_modes(positions: np.ndarray, types: np.ndarray, box: float) -> list[float]:
    """[g_1, g_2] of the interface at x = L/2, then of the one at x = 0 (module docstring)."""
    x, y = positions[:, 0] % box, positions[:, 1]
    t1 = types == 1
    middle = (x >= 0.25 * box) & (x < 0.75 * box)
    out = []
    for side in (t1 & middle, t1 & ~middle):
        for k in (1, 2):
            out.append(float(np.abs(np.exp(2j * np.pi * k * y[side] / box).sum()) ** 2))
    return out


def sokal_time(x: np.ndarray, frame_dt: float, c: float = 5.0) -> float:
    """Integrated autocorrelation time [tau] of a series, Sokal's automatic window."""
    x = np.asarray(x, dtype=np.float64) - np.mean(x)
    n = x.size
    f = np.fft.rfft(x, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:n]
    acf /= acf[0]
    tau = 0.5
    for w in range(1, n):
        tau += acf[w]
        if w >= c * tau:
            break
    return tau * frame_dt


def parse_run(text: str) -> dict:
    """'label:key=value,...' -> settings (keys: dynamics, dt, K, friction, acceptance,
    delta, tune)."""
    label, _, rest = text.partition(":")
    cfg = {"label": label}
    for item in filter(None, rest.split(",")):
        key, _, value = item.partition("=")
        key = {"acceptance": "target_acceptance"}.get(key.strip(), key.strip())
        cfg[key] = value.strip() if key == "dynamics" else float(value)
    return cfg


def run_one(job: dict) -> dict:
    os.environ["NUMBA_NUM_THREADS"] = "1"
    from interfacelab.models.voronoi_dynamics import (
        VoronoiSimulation,
        random_positions,
        strip_types,
    )

    length, seed = job["length"], job["seed"]
    dynamics = job.get("dynamics", "hmc")
    n = int(round(length * length))
    pos = random_positions(n, length, seed)
    kw = dict(dt=job.get("dt", 0.02), kt=KT, gamma0=GAMMA0, dynamics=dynamics, seed=seed)
    if dynamics == "hmc":
        from interfacelab.parameters import VORONOI

        kw.update(
            hmc_length=int(job.get("K", VORONOI["hmc_length"].default)),
            hmc_friction=job.get("friction", VORONOI["hmc_friction"].default),
            hmc_acceptance=job.get("target_acceptance", VORONOI["hmc_acceptance"].default),
            hmc_persistence=job.get("delta", VORONOI["hmc_persistence"].default),
        )
    sim = VoronoiSimulation(pos, strip_types(pos, length), length, **kw)
    sim.relax(2000)
    if dynamics == "hmc":
        sim.tune(int(job.get("tune", 300 * sim.hmc_length)))
    stride = sim.hmc_length if dynamics == "hmc" else 1
    every = max(stride, int(round(job["frame"] / sim.dt / stride)) * stride)
    frame_dt = every * sim.dt
    sim.run(int(job["burn"] / frame_dt) * every)
    if dynamics == "hmc":
        sim.n_accepted = sim.n_trajectories = 0
    c0 = time.process_time()
    rows = []
    for _ in range(int(job["time"] / frame_dt)):
        sim.run(every)
        rows.append(interface_modes(sim.positions, sim.types, length))
    cpu = time.process_time() - c0
    g = np.array(rows)
    return dict(
        job,
        dt=sim.dt,
        acceptance=sim.acceptance if dynamics == "hmc" else None,
        core_seconds_per_tau=cpu / (len(rows) * frame_dt),
        tau_g1=[sokal_time(g[:, 0], frame_dt), sokal_time(g[:, 2], frame_dt)],
        tau_g2=[sokal_time(g[:, 1], frame_dt), sokal_time(g[:, 3], frame_dt)],
        mean_g1=float(g[:, [0, 2]].mean()),
    )


def _se(a: np.ndarray) -> float:
    return float(a.std(ddof=1) / math.sqrt(a.size)) if a.size > 1 else math.nan


def summarise(records: list[dict]) -> list[dict]:
    """Per setting: mean tau of g_1, g_2 over seeds and interfaces (with standard errors),
    core-seconds per tau, and core-seconds per tau_int of g_1."""
    out = []
    for label in dict.fromkeys(r["label"] for r in records):
        rs = [r for r in records if r["label"] == label]
        t1 = np.array([t for r in rs for t in r["tau_g1"]])
        t2 = np.array([t for r in rs for t in r["tau_g2"]])
        cost = float(np.mean([r["core_seconds_per_tau"] for r in rs]))
        out.append(
            dict(
                label=label,
                settings={k: v for k, v in rs[0].items() if k in ("dynamics", "K",
                          "friction", "target_acceptance", "delta")},  # fmt: skip
                seeds=len(rs),
                dt=float(np.mean([r["dt"] for r in rs])),
                acceptance=None if rs[0]["acceptance"] is None
                else float(np.mean([r["acceptance"] for r in rs])),
                tau_g1=float(t1.mean()),
                tau_g1_err=_se(t1),
                tau_g2=float(t2.mean()),
                tau_g2_err=_se(t2),
                core_seconds_per_tau=cost,
                core_seconds_per_tau_g1=float(t1.mean()) * cost,
            )
        )
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", nargs="+", required=True, help="LABEL:key=value,... per setting")
    ap.add_argument("--length", type=float, default=20.0)
    ap.add_argument("--time", type=float, default=20000.0, help="tau recorded per run")
    ap.add_argument("--burn", type=float, default=2000.0, help="tau dropped first")
    ap.add_argument("--frame", type=float, default=5.0, help="tau between records")
    ap.add_argument("--seeds", nargs="+", type=int, default=[1, 2])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    jobs = [
        dict(parse_run(r), length=args.length, time=args.time, burn=args.burn,
             frame=args.frame, seed=s)  # fmt: skip
        for s in args.seeds
        for r in args.runs
    ]
    with ProcessPoolExecutor(max_workers=args.workers, mp_context=get_context("spawn")) as pool:
        records = list(pool.map(run_one, jobs))
    table = summarise(records)
    print("| setting | dt | acceptance | tau(g_1) [tau] | tau(g_2) [tau] | core-s per tau | "
          "core-s per tau(g_1) |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for t in table:
        acc = "" if t["acceptance"] is None else f"{t['acceptance']:.3f}"
        print(
            f"| {t['label']} | {t['dt']:.4f} | {acc} | {t['tau_g1']:.0f} ± {t['tau_g1_err']:.0f} "
            f"| {t['tau_g2']:.0f} ± {t['tau_g2_err']:.0f} | {t['core_seconds_per_tau']:.4f} "
            f"| {t['core_seconds_per_tau_g1']:.2f} |"
        )
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(
            json.dumps({"command": " ".join(sys.argv), "summary": table, "runs": records},
                       indent=1)  # fmt: skip
        )


if __name__ == "__main__":
    main()

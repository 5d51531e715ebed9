"""Physics benchmark: the large-scale sharpening factor A of the Voronoi and vertex models.

The paper (Fig. 3) reports A = gamma0/gamma_eff = 0.450 for Voronoi interfaces at L = 55-100
with cellGPU, whose Voronoi forces apply the line tension twice (``--tension-convention
cellgpu``); with 2 gamma0 in the force, plain CWT already predicts A = 0.5.  This script runs
both conventions (and, with ``--models voronoi,vertex``, the vertex model, which counts gamma0
once as cellGPU's vertex model does; the paper reports A = 0.998 for it) at a small L
(gamma0 = 0.02, kT = 0.005, dt = 0.01, Brownian dynamics, several seeds), in parallel
processes, then extract -> spectrum -> fit cwt on the frames after ``--t-min``, pooling the
seeds of each convention, and prints A with its 95% CI.

It also prints the low-q mode powers in successive time windows, to show that they have
stopped growing (the paper's Fig. 4: low-q modes equilibrate slowly, tau ~ L^2.5 under
Brownian dynamics).  Not part of CI; at the defaults it takes ~20-25 minutes on 2 cores.

    python benchmarks/physics_voronoi_sharpening.py [--length 16] [--seeds 3] [--steps 1500000]
        [--t-min 5000] [--workers 2] [--models voronoi,vertex] [--out DIR]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

KT, GAMMA0, DT = 0.005, 0.02, 0.01


def run_one(args) -> dict:
    """One seed of one model: simulate -> extract through the chain of ``interfacelab
    pipeline`` (:func:`interfacelab.workflows.chain.run_chain`)."""
    os.environ["NUMBA_NUM_THREADS"] = "1"
    from interfacelab.workflows.chain import run_chain

    out, length, steps, save_every, seed, convention = args
    files = {
        "simulation": Path(out) / f"{convention}_seed{seed}.h5",
        "interfaces": Path(out) / f"{convention}_seed{seed}_interfaces.h5",
    }
    t0 = time.perf_counter()
    simulate = dict(
        length=length,
        kt=KT,
        gamma0=GAMMA0,
        dt=DT,
        steps=steps,
        save_every=save_every,
        seed=seed,
        relax_steps=200,
    )
    if convention != "vertex":
        simulate["tension_convention"] = convention
    model = "vertex" if convention == "vertex" else "voronoi"
    res = run_chain(model, files, simulate=simulate, force=True, progress=False)["simulate"]
    if convention == "vertex":
        res["flips"], res["rebuilds"] = res["t1"], 0
    res["interfaces"] = str(files["interfaces"])
    res["total_seconds"] = time.perf_counter() - t0
    return res


def pooled_fit(files, t_min: float, q2_max: float) -> tuple:
    from interfacelab.analysis.fit_cwt import fit_cwt
    from interfacelab.analysis.spectrum import average_spectrum, compute_spectrum
    from interfacelab.io.hdf5 import read_interfaces

    rows, times, length = [], [], None
    for path in files:
        data, meta = read_interfaces(path)
        data = data.select_frames(data.time >= t_min)
        sp = compute_spectrum(data.points, data.offsets, data.period)
        rows.append(sp.hk2)
        times.append(data.time[data.frame])
        length, q = sp.length, sp.q
    hk2 = np.concatenate(rows)
    mean, err = average_spectrum(hk2)
    weighted = fit_cwt(q, mean, err, length, q2_max=q2_max, kt=KT, gamma0=GAMMA0)
    plain = fit_cwt(q, mean, err, length, q2_max=q2_max, kt=KT, gamma0=GAMMA0, weighted=False)
    return q, hk2, np.concatenate(times), weighted, plain, length


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--length", type=float, default=16.0)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--steps", type=int, default=1_500_000)
    ap.add_argument("--save-every", type=int, default=2000)
    ap.add_argument("--t-min", type=float, default=5000.0, help="equilibration time dropped")
    ap.add_argument("--q2-max", type=float, default=5.0)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--out", type=Path, default=Path("out/physics_voronoi"))
    ap.add_argument("--models", default="voronoi", help="comma-separated: voronoi, vertex")
    args = ap.parse_args()
    kinds = []
    for model in args.models.split(","):
        kinds += ["single", "cellgpu"] if model.strip() == "voronoi" else [model.strip()]
    args.out.mkdir(parents=True, exist_ok=True)
    jobs = [
        (str(args.out), args.length, args.steps, args.save_every, seed, conv)
        for conv in kinds
        for seed in range(1, args.seeds + 1)
    ]
    print(
        f"L = {args.length:g}, gamma0 = {GAMMA0}, kT = {KT}, dt = {DT}, {args.steps} steps "
        f"(t = {args.steps * DT:g}), frames every {args.save_every} steps, t_min = {args.t_min:g}, "
        f"{args.seeds} seeds per convention, {args.workers} workers",
        flush=True,
    )
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        results = list(pool.map(run_one, jobs))
    for (_, _, _, _, seed, conv), r in zip(jobs, results, strict=True):
        print(
            f"  {conv:8s} seed {seed}: {r['frames']} frames, {r['cell_steps_per_second']:.3e} "
            f"cell-steps/s, {r['flips']} flips, {r['rebuilds']} rebuilds, "
            f"{r['total_seconds']:.0f} s",
            flush=True,
        )
    print(f"simulations done in {time.perf_counter() - t0:.0f} s")
    for conv in kinds:
        files = [
            r["interfaces"]
            for (_, _, _, _, _, c), r in zip(jobs, results, strict=True)
            if c == conv
        ]
        q, hk2, times, w, u, length = pooled_fit(files, args.t_min, args.q2_max)
        print(f"\n{conv}: {hk2.shape[0]} interface profiles with t >= {args.t_min:g}")
        print(
            f"  weighted fit   A = {w.A:.3f}  95% CI [{w.A_ci[0]:.3f}, {w.A_ci[1]:.3f}]  "
            f"({w.n_modes} modes, chi2_red {w.chi2_reduced:.2f}; {w.message})"
        )
        print(
            f"  unweighted fit A = {u.A:.3f}  95% CI [{u.A_ci[0]:.3f}, {u.A_ci[1]:.3f}]  "
            "(MATLAB-style, as the paper)"
        )
        edges = np.quantile(times, [0.0, 1 / 3, 2 / 3, 1.0])
        rescale = GAMMA0 * length / KT
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            sel = (times >= lo) & (times <= hi)
            low = rescale * hk2[sel, :3].mean(axis=0) * q[:3] ** 2
            print(
                f"  window t in [{lo:8.0f}, {hi:8.0f}]: gamma0 L q^2 |h_k|^2 / kT for k=1,2,3 "
                f"= {np.array2string(low, precision=3)}"
            )


if __name__ == "__main__":
    main()

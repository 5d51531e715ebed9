"""Benchmark: time to equilibrium of the lowest interface mode under each dynamics.

For each dynamics (Brownian, MD with Nose-Hoover, and HMC where the package has
``--dynamics hmc``) and each box side L, this script runs the two-population Voronoi strips
(gamma0 = 0.02, kT = 0.005, single tension convention) from the flat start of
``interfacelab simulate voronoi`` through the chain of ``interfacelab pipeline``
(:func:`interfacelab.workflows.chain.run_chain`: simulate, then extract), takes the spectrum
``|h_k(t)|^2`` of each interface of each frame with the package's spectrum code
(:func:`interfacelab.analysis.spectrum.compute_spectrum`) and measures, for the lowest mode
k = 1 (q = 2 pi / L):

- the **time to equilibrium** t_eq from the flat start: the first time at which a 5-frame
  running mean of ``<|h_1|^2>(t)`` (the mean over both interfaces and every seed) reaches
  ``(1 - 1/e)`` of the way from its first frame to its plateau (the mean after ``--discard``
  expected tau_int), with a 95 % CI from a bootstrap over the interfaces (independent
  replicates); a weighted fit of ``m(t) = P - (P - m0) exp(-t / tau)`` is reported beside it
  (with one mode and tens of replicates the curve is noisy and that fit is often
  unconstrained, so the model-free crossing time is the headline number);
- the **integrated autocorrelation time** ``tau_int`` of ``|h_1|^2`` in equilibrium (frames
  after ``discard`` = 3 t_eq, at least ``--discard`` expected tau_int), from the
  autocorrelation pooled over the replicates with Sokal's automatic window (c = 5), with an
  error from a bootstrap over the replicates (Sokal's formula beside it);
- both in units of tau and of **core-seconds**: the CPU time of the simulation (the
  ``simulate`` stage, ``time.process_time`` of a single-threaded worker) per unit of
  simulated time, measured in the same run;
- the exponents ``tau ~ L^z`` (weighted least squares of log tau on log L, 95 % CIs) against
  the paper's z = 2.5 (Brownian) and 1.25 (MD), and the speed-up per core-second of the
  fastest exact route over Brownian dynamics at L = 28 (from the fits when L = 28 was not run);
- the paper's Fig. 4: ``xi(t)`` from windowed spectra (``interfacelab spectrum --window``,
  ``interfacelab fit xi``: eq. 15, ``xi(t) = B t^alpha``) of flat starts at ``--fig4-length``,
  drawn into ``docs/img/fig4_xi.png`` with :func:`plot_fig4`.

Not part of CI.  Each (dynamics, L, seed) run is stored under ``--out`` (a ``.npz`` of the
k = 1..3 series and a ``.json`` of its timings) and not run again when present, so a run can
be extended or re-analysed (``--analyse-only``).  Prints a markdown table and writes every
number to ``--json``.

    NUMBA_NUM_THREADS=1 nice -n 10 python benchmarks/equilibration_times.py \\
        [--dynamics brownian md hmc] [--lengths 10 14 20 28 40] [--seeds 4] [--workers 2] \\
        [--out out/equilibration] [--json docs/data/equilibration/equilibration_times.json]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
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
#: The integrated autocorrelation time of |h_1|^2 measured at L = 14 (issue 15: t = 2e4,
#: frames every 20 tau) and the paper's exponents: the expected tau_int(L) sets run lengths.
EXPECTED = {"brownian": (863.0, 2.5), "md": (38.0, 1.25), "hmc": (38.0, 1.25)}
#: The paper's exponents z of tau_eq ~ L^z.
PAPER_Z = {"brownian": 2.5, "md": 1.25}
SPEEDUP_LENGTH = 28.0
#: Default frames and run lengths, in expected tau_int (per seed).
FRAMES_PER_TAU = 10
DYNAMICS_ALL = ("brownian", "md", "hmc")


# ------------------------------------------------------------------ analysis (no I/O)


def expected_tau(dynamics: str, length: float) -> float:
    """Expected tau_int of |h_1|^2 [tau] from the L = 14 measurement and the paper's exponent."""
    tau14, z = EXPECTED[dynamics]
    return tau14 * (length / 14.0) ** z


def _autocovariance(x: np.ndarray, mean: float) -> np.ndarray:
    """Biased autocovariance ``C(j) = (1/M) sum_t (x_t - mean)(x_{t+j} - mean)``, (M,)."""
    m = x.size
    n = 1 << int(math.ceil(math.log2(2 * m - 1)))
    f = np.fft.rfft(x - mean, n)
    return np.fft.irfft(f * np.conj(f), n)[:m] / m


def _sokal(rho: np.ndarray, dt: float, c: float) -> tuple[float, int, bool]:
    """tau(W) = dt (1/2 + sum_{j<=W} rho_j) at the smallest W >= c tau(W)/dt (Sokal)."""
    half = rho.size // 2
    taus = 0.5 + np.cumsum(rho[1 : half + 1])
    lags = np.arange(1, half + 1)
    ok = np.nonzero(lags >= c * taus)[0]
    if ok.size:
        w = int(ok[0])
        return float(max(taus[w], 0.5) * dt), w + 1, True
    w = int(np.argmax(taus))
    return float(max(taus[w], 0.5) * dt), w + 1, False


def pooled_integrated_time(
    series, dt: float, *, c: float = 5.0, n_boot: int = 400, seed: int = 0
) -> dict:
    """Integrated autocorrelation time of R independent equilibrium series of one observable.

    Parameters
    ----------
    series : (R, M) array_like of float64
        R replicates (rows: the interfaces of independent runs) of M equally spaced frames.
    dt : float
        Frame spacing [time].
    c : float
        Sokal's windowing constant.
    n_boot : int
        Bootstrap resamples of the replicates (0: none).
    seed : int
        Seed of the bootstrap.

    Returns
    -------
    dict
        ``tau_int`` [time] (``dt (1/2 + sum_{j=1..W} rho(j))``, ``rho`` the autocovariance
        averaged over the replicates about their common mean, normalised at lag 0),
        ``window`` (W, frames), ``reliable`` (a window was found and ``R M dt >= 50 tau_int``),
        ``err_sokal`` (``tau sqrt(2 (2W + 1) / (R M))``), ``err_boot`` and ``ci_boot``
        (standard deviation and 2.5/97.5 % percentiles over bootstrap resamples of the
        replicates), ``err`` (the larger of the two: a bootstrap over few replicates
        underestimates), ``n_replicates``,
        ``n_frames``.
    """
    x = np.asarray(series, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] < 8 or not np.all(np.isfinite(x)):
        raise ValueError(f"series must be a finite (R, M >= 8) array; got shape {x.shape}")
    r, m = x.shape

    def estimate(rows: np.ndarray) -> tuple[float, int, bool]:
        mean = float(rows.mean())
        cov = np.mean([_autocovariance(row, mean) for row in rows], axis=0)
        if cov[0] <= 0:
            return 0.5 * dt, 0, False
        return _sokal(cov / cov[0], dt, c)

    tau, w, found = estimate(x)
    err_sokal = tau * math.sqrt(2.0 * (2 * w + 1) / (r * m))
    boot = []
    if n_boot and r >= 2:
        rng = np.random.default_rng(seed)
        boot = [estimate(x[rng.integers(0, r, r)])[0] for _ in range(n_boot)]
    err_boot = float(np.std(boot, ddof=1)) if len(boot) > 1 else float("nan")
    ci = [float(v) for v in np.percentile(boot, [2.5, 97.5])] if boot else [math.nan] * 2
    return {
        "tau_int": tau,
        "window": int(w),
        "reliable": bool(found and r * m * dt >= 50 * tau),
        "err_sokal": float(err_sokal),
        "err_boot": err_boot,
        "ci_boot": ci,
        "err": max(err_boot, err_sokal) if np.isfinite(err_boot) else float(err_sokal),
        "n_replicates": int(r),
        "n_frames": int(m),
    }


def _fit_relaxation_curve(t: np.ndarray, y: np.ndarray, e: np.ndarray, p: float):
    """Weighted least squares of ``p - (p - m0) exp(-t / tau)`` (``p`` fixed); (m0, tau) or None."""
    from scipy.optimize import curve_fit

    span, step = float(t[-1] - t[0]), float(t[1] - t[0])
    target = y[0] + (1 - 1 / math.e) * (p - y[0])
    above = np.nonzero(y >= target)[0]
    tau0 = float(np.clip(t[above[0]] - t[0] if above.size else 0.3 * span, step, 0.5 * span))
    try:
        popt, _ = curve_fit(
            lambda s, m0, tau: p - (p - m0) * np.exp(-s / tau),
            t - t[0],
            y,
            p0=(min(y[0], p), tau0),
            sigma=e,
            bounds=([-np.inf, 0.05 * step], [np.inf, span]),
            maxfev=20000,
        )
    except (RuntimeError, ValueError):
        return None
    return float(popt[0]), float(popt[1])


def _crossing_time(t: np.ndarray, y: np.ndarray, m0: float, plateau: float) -> float:
    """First time a 5-frame running mean of ``y`` reaches ``m0 + (1 - 1/e)(plateau - m0)``."""
    k = min(5, y.size)
    run = np.convolve(y, np.ones(k) / k, mode="valid")
    tr = t[k // 2 : k // 2 + run.size]
    target = m0 + (1 - 1 / math.e) * (plateau - m0)
    above = np.nonzero(run >= target)[0]
    if not above.size:
        return math.nan
    j = int(above[0])
    if j == 0:
        return float(tr[0] - t[0])
    f = (target - run[j - 1]) / (run[j] - run[j - 1])
    return float(tr[j - 1] + f * (tr[j] - tr[j - 1]) - t[0])


def relaxation_time(times, replicates, *, t_plateau=None, n_boot: int = 400, seed: int = 0) -> dict:
    """Time for ``<|h_1|^2>(t)`` to relax from the flat start to its plateau.

    Parameters
    ----------
    times : (M,) array_like of float64
        Frame times [time], increasing, equally spaced, starting at the flat start.
    replicates : (R, M) array_like of float64
        ``|h_1|^2`` of each replicate interface (independent runs; both interfaces of a
        strip count as two) at each frame [length^2].
    t_plateau : float, optional
        The plateau ``P`` is the mean over the frames with ``t - t_0 >= t_plateau``
        (default: the second half of the run).
    n_boot : int
        Bootstrap resamples of the replicates for the CIs.
    seed : int
        Seed of the bootstrap.

    Returns
    -------
    dict
        ``tau_eq`` [time]: the relaxation time of ``m(t) = P - (P - m0) exp(-t / tau_eq)``
        fitted (``m0``, ``tau_eq``; ``P`` fixed) to the replicate mean, weighted by its
        standard error at each frame (for an Ornstein-Uhlenbeck mode this is the relaxation
        time of ``<|h|^2>``, equal to the tau_int of ``|h|^2``), bounded to ``[dt/20, run]``;
        ``tau_eq_ci`` (95 %, bootstrap percentiles over the replicates, each resample
        refitting ``P`` too), ``plateau``, ``plateau_ci``, ``m0``, ``contrast`` ``(P - m0) / P``
        (the relaxation is resolved only when it is well above 0); ``t_cross`` [time]: the
        first time a 5-frame running mean of the replicate mean reaches
        ``y_0 + (1 - 1/e)(P - y_0)`` (``y_0`` the first frame; model-free), with
        ``t_cross_ci``; ``success``.
    """
    t = np.asarray(times, dtype=np.float64)
    x = np.asarray(replicates, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != t.size or t.size < 8:
        raise ValueError(f"replicates must be (R, M = {t.size} >= 8); got {x.shape}")
    r = x.shape[0]
    late = t - t[0] >= (0.5 * (t[-1] - t[0]) if t_plateau is None else t_plateau)
    if late.sum() < 2:
        raise ValueError("t_plateau leaves fewer than 2 frames for the plateau")

    def one(rows: np.ndarray):
        y = rows.mean(axis=0)
        if rows.shape[0] > 1:
            e = rows.std(axis=0, ddof=1) / math.sqrt(rows.shape[0])
        else:
            e = np.full_like(y, y.std())
        e = np.maximum(e, 1e-3 * np.abs(y).mean() + 1e-300)
        p = float(y[late].mean())
        fit = _fit_relaxation_curve(t, y, e, p)
        if fit is None:
            return None
        m0, tau = fit
        return p, m0, tau, _crossing_time(t, y, float(y[0]), p)

    best = one(x)
    if best is None:
        return {"success": False, "message": "relaxation fit failed", "n_replicates": int(r)}
    boot = []
    if n_boot and r >= 2:
        rng = np.random.default_rng(seed)
        for _ in range(n_boot):
            b = one(x[rng.integers(0, r, r)])
            if b is not None:
                boot.append(b)
    boot = np.array(boot) if boot else np.full((1, 4), np.nan)

    def ci(col: int) -> list[float]:
        v = boot[:, col]
        v = v[np.isfinite(v)]
        return [float(a) for a in np.percentile(v, [2.5, 97.5])] if v.size > 1 else [math.nan] * 2

    p, m0, tau, tc = best
    return {
        "success": True,
        "method": "fit m(t) = P - (P - m0) exp(-t/tau_eq), P the late mean; "
        "CI: bootstrap over replicates",
        "tau_eq": tau,
        "tau_eq_ci": ci(2),
        "plateau": p,
        "plateau_ci": ci(0),
        "m0": m0,
        "contrast": (p - m0) / p if p > 0 else math.nan,
        "t_cross": tc,
        "t_cross_ci": ci(3),
        "n_replicates": int(r),
        "n_boot": int(boot.shape[0]) if np.isfinite(boot[:, 2]).all() else 0,
    }


def power_law_fit(lengths, taus, errs=None, *, confidence: float = 0.95) -> dict:
    """Fit ``tau = a L^z`` by least squares of ``log tau`` on ``log L``.

    Parameters
    ----------
    lengths, taus : (n,) array_like of float64
        Box sides and times.
    errs : (n,) array_like of float64, optional
        Standard errors of ``taus`` (same units): a weighted fit, whose covariance is
        scaled by ``max(1, chi2 / dof)`` when the scatter exceeds the errors, and a normal
        quantile.  None: an unweighted fit whose errors come from the scatter alone (the
        covariance scaled by ``chi2 / dof``, a Student t quantile with ``dof`` degrees of
        freedom; needs 3 points or more).
    confidence : float
        Level of the interval of ``z``.

    Returns
    -------
    dict
        ``z``, ``z_err``, ``z_ci``, ``log_a``, ``cov`` (2x2, of ``(log_a, z)``), ``chi2``,
        ``dof``, ``n``, ``quantile`` (of ``z_ci``) and ``success`` (False with fewer than 2
        points, 3 unweighted).
    """
    from scipy.stats import norm
    from scipy.stats import t as student_t

    L = np.asarray(lengths, dtype=np.float64)
    tau = np.asarray(taus, dtype=np.float64)
    weighted = errs is not None
    err = np.asarray(errs if weighted else tau, dtype=np.float64)
    ok = np.isfinite(L) & np.isfinite(tau) & np.isfinite(err) & (tau > 0) & (err > 0)
    if ok.sum() < (2 if weighted else 3):
        return {"success": False, "n": int(ok.sum()), "message": "too few points"}
    xl, yl, sl = np.log(L[ok]), np.log(tau[ok]), err[ok] / tau[ok]
    a = np.column_stack([np.ones_like(xl), xl])
    w = 1.0 / sl**2  # unweighted: all 1
    cov = np.linalg.inv(a.T @ (a * w[:, None]))
    beta = cov @ (a.T @ (w * yl))
    chi2 = float(np.sum(w * (yl - a @ beta) ** 2))
    dof = int(ok.sum() - 2)
    if not weighted:
        cov = cov * chi2 / dof
        zq = float(student_t.ppf(0.5 + confidence / 2, dof))
    else:
        if dof > 0:
            cov = cov * max(1.0, chi2 / dof)
        zq = float(norm.ppf(0.5 + confidence / 2))
    z, zerr = float(beta[1]), float(math.sqrt(cov[1, 1]))
    return {
        "success": True,
        "z": z,
        "z_err": zerr,
        "z_ci": [z - zq * zerr, z + zq * zerr],
        "log_a": float(beta[0]),
        "cov": cov.tolist(),
        "chi2": chi2,
        "dof": dof,
        "n": int(ok.sum()),
        "quantile": zq,
    }


def power_law_predict(fit: dict, length: float) -> tuple[float, float]:
    """``(tau, sigma of log tau)`` of a :func:`power_law_fit` at ``length``."""
    g = np.array([1.0, math.log(length)])
    cov = np.asarray(fit["cov"])
    return float(math.exp(fit["log_a"] + fit["z"] * g[1])), float(math.sqrt(g @ cov @ g))


def ou_series(n_rep: int, n_frames: int, tau_h: float, dt: float, *, plateau=1.0, seed=0):
    """|h|^2 of complex Ornstein-Uhlenbeck modes started at h = 0 (for the tests).

    ``h_{n+1} = a h_n + sqrt(P (1 - a^2)) xi_n``, ``a = exp(-dt / tau_h)``, ``xi`` complex unit
    normal: ``E|h_n|^2 = P (1 - a^{2n})`` (relaxation time ``tau_h / 2``) and, in equilibrium,
    ``|h|^2`` has autocorrelation ``a^{2j}``, so ``tau_int = dt (1 + a^2) / (2 (1 - a^2))``.
    Returns (n_rep, n_frames) float64.
    """
    rng = np.random.default_rng(seed)
    a = math.exp(-dt / tau_h)
    s = math.sqrt(plateau * (1 - a * a) / 2)
    h = np.zeros(n_rep, dtype=np.complex128)
    out = np.empty((n_rep, n_frames))
    for j in range(n_frames):
        out[:, j] = np.abs(h) ** 2
        h = a * h + s * (rng.normal(size=n_rep) + 1j * rng.normal(size=n_rep))
    return out


# ------------------------------------------------------------------ runs


def has_hmc() -> bool:
    """Whether the package's Voronoi model offers ``dynamics="hmc"``."""
    from interfacelab.parameters import VORONOI

    return "hmc" in (VORONOI["dynamics"].choices or ())


def plan(dynamics: str, length: float, args, *, t_total=None, purpose="main") -> list[dict]:
    """The runs (one per seed) of one (dynamics, L): steps, frame interval, parameters."""
    dt = {"brownian": args.dt_brownian, "md": args.dt_md, "hmc": args.dt_hmc}[dynamics]
    tau = expected_tau(dynamics, length)
    per_tau = args.tau_per_seed.get(dynamics, 30.0)
    t_run = t_total if t_total is not None else per_tau * tau
    if purpose == "relax":
        t_run = args.relax_tau * tau
    interval = tau / FRAMES_PER_TAU if purpose != "fig4" else t_run / args.fig4_frames
    save_every = max(1, int(round(interval / dt)))
    params = dict(
        length=float(length),
        kt=KT,
        gamma0=GAMMA0,
        dt=dt,
        dynamics=dynamics,
        relax_steps=args.relax_steps,
    )
    if dynamics == "md":
        params["thermostat"] = "nose-hoover"
    if dynamics == "hmc":
        k = args.hmc_length or 10  # the package's default trajectory length
        if args.hmc_length:
            params["hmc_length"] = k
        if args.hmc_friction:
            params["hmc_friction"] = args.hmc_friction
        if args.hmc_acceptance:
            params["hmc_acceptance"] = args.hmc_acceptance
        if args.hmc_persistence is not None:
            params["hmc_persistence"] = args.hmc_persistence
        save_every = max(k, int(round(save_every / k)) * k)
    steps = int(math.ceil(t_run / dt / save_every)) * save_every
    if purpose == "main":
        seeds = range(1, args.seeds_for.get((dynamics, float(length)), args.seeds) + 1)
    elif purpose == "relax":  # more flat starts, for the relaxation only: seeds 101, 102, ...
        seeds = range(101, 101 + args.relax_seeds_for.get((dynamics, float(length)), 0))
    else:
        seeds = range(1, args.fig4_seeds + 1)
    return [
        dict(
            purpose=purpose,
            dynamics=dynamics,
            length=float(length),
            seed=seed,
            steps=steps,
            save_every=save_every,
            params=params,
            name=f"{purpose}_{dynamics}_L{length:g}_seed{seed}",
            out=str(args.out),
        )
        for seed in seeds
    ]


_WARM: set[str] = set()


def run_one(job: dict) -> dict:
    """One seed: simulate, then extract (the chain), then the k = 1..3 series of each interface.

    Writes ``<name>.npz`` (``time`` (F,), ``hk2`` (F, 2, 3), ``q`` (3,)) and ``<name>.json``
    (timings, parameters) into the job's folder; returns the JSON dict.
    """
    os.environ["NUMBA_NUM_THREADS"] = "1"
    from interfacelab.analysis.spectrum import compute_spectrum
    from interfacelab.io.hdf5 import read_interfaces
    from interfacelab.workflows.chain import run_chain

    out = Path(job["out"])
    if job["dynamics"] not in _WARM:  # compile the kernels outside the timed run
        warm = {k: out / f"warmup_{os.getpid()}_{k}.h5" for k in ("simulation", "interfaces")}
        short = dict(job["params"], steps=2 * job["params"].get("hmc_length", 10), seed=0)
        short["save_every"] = short["steps"] // 2
        run_chain("voronoi", warm, simulate=short, force=True, progress=False)
        for path in warm.values():
            path.unlink(missing_ok=True)
        _WARM.add(job["dynamics"])
    files = {
        "simulation": out / f"{job['name']}.h5",
        "interfaces": out / f"{job['name']}_interfaces.h5",
    }
    sim = dict(job["params"], steps=job["steps"], save_every=job["save_every"], seed=job["seed"])
    c0, w0 = time.process_time(), time.perf_counter()
    res = run_chain("voronoi", files, simulate=sim, extract=False, force=True, progress=False)
    cpu_sim, wall_sim = time.process_time() - c0, time.perf_counter() - w0
    c0 = time.process_time()
    run_chain("voronoi", files, simulate=None, extract=True, force=True, progress=False)
    cpu_extract = time.process_time() - c0
    data, _meta = read_interfaces(files["interfaces"])
    sp = compute_spectrum(data.points, data.offsets, data.period)
    hk2 = np.full((data.n_frames, 2, 3), np.nan)
    for row in range(sp.hk2.shape[0]):
        i = int(data.interface[row])
        if i < 2:
            hk2[data.frame[row], i] = sp.hk2[row, :3]
    t = np.asarray(data.time, dtype=np.float64)
    np.savez(out / f"{job['name']}.npz", time=t, hk2=hk2, q=np.asarray(sp.q[:3]))
    files["simulation"].unlink(missing_ok=True)  # the frames are kept as interfaces + series
    s = res["simulate"]
    record = dict(
        job,
        t_total=float(t[-1] - t[0]),
        frames=int(t.size),
        frame_dt=float(t[1] - t[0]),
        cpu_seconds_simulate=cpu_sim,
        wall_seconds_simulate=wall_sim,
        cpu_seconds_extract=cpu_extract,
        core_seconds_per_tau=cpu_sim / float(t[-1] - t[0]),
        cell_steps_per_core_second=job["steps"] * round(job["length"] ** 2) / cpu_sim,
        cell_steps_per_second_wall=s.get("cell_steps_per_second"),
        frames_missing=int(np.isnan(hk2[:, :, 0]).any(axis=1).sum()),
        hmc=s.get("hmc"),
    )
    (out / f"{job['name']}.json").write_text(json.dumps(record, indent=1, default=str))
    return record


def run_jobs(jobs: list[dict], workers: int) -> None:
    """Run the jobs not yet stored, longest first, in ``workers`` single-threaded processes."""
    todo = [j for j in jobs if not (Path(j["out"]) / f"{j['name']}.json").exists()]
    todo.sort(key=lambda j: -j["steps"] * j["length"] ** 2)
    if not todo:
        return
    cost = sum(j["steps"] * j["length"] ** 2 for j in todo) / 4.5e6
    print(
        f"running {len(todo)} runs, ~{cost / 3600:.2f} core-hours at 4.5e6 cell-steps/s", flush=True
    )
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        for rec in pool.map(run_one, todo):
            print(
                f"  {rec['name']}: t = {rec['t_total']:g}, {rec['frames']} frames, "
                f"{rec['cpu_seconds_simulate']:.0f} core-s "
                f"({rec['cell_steps_per_core_second']:.2e} cell-steps per core-s), "
                f"extract {rec['cpu_seconds_extract']:.0f} core-s",
                flush=True,
            )


def load_group(jobs: list[dict]) -> tuple[list[dict], np.ndarray, np.ndarray, np.ndarray]:
    """The stored runs of one (dynamics, L): records, time (M,), hk2 (R, M, 3), q (3,)."""
    recs, series, t, q = [], [], None, None
    for j in jobs:
        base = Path(j["out"]) / j["name"]
        if not base.with_suffix(".json").exists():
            continue
        recs.append(json.loads(base.with_suffix(".json").read_text()))
        z = np.load(base.with_suffix(".npz"))
        m = z["time"].size if t is None else min(t.size, z["time"].size)
        t, q = z["time"][:m], z["q"]
        series = [s[:m] for s in series] + [z["hk2"][:m, 0], z["hk2"][:m, 1]]
    if not recs:
        return [], np.empty(0), np.empty((0, 0, 3)), np.empty(3)
    x = np.stack(series)  # (R, M, 3)
    good = np.all(np.isfinite(x[:, :, 0]), axis=0)
    return recs, t[good], x[:, good], q


def analyse_group(recs, t, x, q, dynamics, length, args, relax=None) -> dict:
    """Relaxation, tau_int and costs of one (dynamics, L).

    ``relax`` is ``load_group`` of the extra, shorter flat starts (same frame times): they
    join the main runs, cut to their length, in the relaxation fit only.
    """
    y = x[:, :, 0]
    tau_exp = expected_tau(dynamics, length)
    t_r, y_r, n_extra = t, y, 0
    if relax is not None and relax[0]:
        m = min(relax[1].size, t.size)
        if np.allclose(relax[1][:m], t[:m]):
            t_r = t[:m]
            y_r = np.concatenate([y[:, :m], relax[2][:, :m, 0]])
            n_extra = len(relax[0])
    rel = relaxation_time(
        t_r, y_r, t_plateau=min(args.discard * tau_exp, 0.5 * (t_r[-1] - t_r[0])),
        n_boot=args.bootstrap,
    )  # fmt: skip
    rel["extra_seeds"] = n_extra
    rel["t_fitted"] = float(t_r[-1] - t_r[0])
    discard = args.discard * tau_exp
    if rel["success"]:
        discard = max(discard, 3.0 * np.nan_to_num(rel["t_cross"]))
    discard = min(discard, 0.5 * (t[-1] - t[0]))
    eq = t - t[0] >= discard
    dt = float(np.median(np.diff(t)))
    tint = pooled_integrated_time(y[:, eq], dt, n_boot=args.bootstrap)
    cost = float(np.mean([r["core_seconds_per_tau"] for r in recs]))
    rate = float(np.mean([r["cell_steps_per_core_second"] for r in recs]))
    plateau = float(y[:, eq].mean())
    a1 = GAMMA0 * length * q[0] ** 2 * plateau / KT
    out = dict(
        dynamics=dynamics,
        length=length,
        n_cells=round(length**2),
        seeds=len(recs),
        dt=recs[0]["params"]["dt"],
        t_per_seed=float(t[-1] - t[0]),
        frame_dt=dt,
        discard=float(discard),
        expected_tau_int=tau_exp,
        relaxation=rel,
        tau_int=tint,
        plateau_hk2=plateau,
        A_k1=float(a1),
        core_seconds_per_tau=cost,
        cell_steps_per_core_second=rate,
        core_seconds_total=float(sum(r["cpu_seconds_simulate"] for r in recs)),
        core_seconds_extract=float(sum(r["cpu_seconds_extract"] for r in recs)),
        hmc=[r.get("hmc") for r in recs] if dynamics == "hmc" else None,
    )
    out["tau_int_core_seconds"] = tint["tau_int"] * cost
    if rel["success"]:
        out["t_eq_core_seconds"] = rel["t_cross"] * cost
    return out


def _ci_err(value: float, ci) -> float:
    """Standard error from a 95 % interval (half width / 1.96), NaN if the interval is."""
    lo, hi = ci
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return math.nan
    return 0.5 * (hi - lo) / 1.96


def exponents(rows: list[dict]) -> dict:
    """tau_eq ~ L^z and tau_int ~ L^z per dynamics (weighted log-log fits)."""
    out = {}
    for dyn in DYNAMICS_ALL:
        sel = [r for r in rows if r["dynamics"] == dyn]
        if len(sel) < 2:
            continue
        L = [r["length"] for r in sel]
        te = [r["relaxation"].get("t_cross", math.nan) for r in sel]
        tee = [
            _ci_err(
                r["relaxation"].get("t_cross", math.nan),
                r["relaxation"].get("t_cross_ci", [math.nan] * 2),
            )
            for r in sel
        ]
        ti = [r["tau_int"]["tau_int"] for r in sel]
        tie = [r["tau_int"]["err"] for r in sel]
        out[dyn] = {
            "t_eq": power_law_fit(L, te, tee),
            "tau_int": power_law_fit(L, ti, tie),
            "paper_z": PAPER_Z.get(dyn),
            "lengths": L,
        }
    return out


def speedups(rows: list[dict], fits: dict, length: float = SPEEDUP_LENGTH) -> dict:
    """Core-seconds of BD over each other route at ``length``: measured there or from the fits."""
    z95 = 1.96

    def at(dyn: str, key: str):
        row = next((r for r in rows if r["dynamics"] == dyn and r["length"] == length), None)
        rate = [r["cell_steps_per_core_second"] for r in rows if r["dynamics"] == dyn]
        if not rate:
            return None
        dt = next(r["dt"] for r in rows if r["dynamics"] == dyn)
        cost = round(length**2) / dt / float(np.mean(rate))  # core-s per tau
        if row is not None:
            if key == "t_eq":
                v = row["relaxation"].get("t_cross", math.nan)
                s = _ci_err(v, row["relaxation"].get("t_cross_ci", [math.nan] * 2)) / v
            else:
                v, s = row["tau_int"]["tau_int"], row["tau_int"]["err"] / row["tau_int"]["tau_int"]
            return v, s, row["core_seconds_per_tau"], "measured"
        fit = fits.get(dyn, {}).get(key)
        if not fit or not fit.get("success"):
            return None
        v, s = power_law_predict(fit, length)
        return v, s, cost, "extrapolated from the L^z fit"

    out = {}
    for key in ("t_eq", "tau_int"):
        bd = at("brownian", key)
        if bd is None:
            continue
        for dyn in ("md", "hmc"):
            other = at(dyn, key)
            if other is None:
                continue
            ratio_tau = bd[0] / other[0]
            ratio = bd[0] * bd[2] / (other[0] * other[2])
            s = math.sqrt(bd[1] ** 2 + other[1] ** 2)
            s = s if np.isfinite(s) and s < 20 else math.nan
            out[f"{key}_{dyn}"] = {
                "length": length,
                "speedup_per_core_second": ratio,
                "ci": [ratio * math.exp(-z95 * s), ratio * math.exp(z95 * s)],
                "speedup_per_tau": ratio_tau,
                "brownian": {"tau": bd[0], "core_seconds_per_tau": bd[2], "source": bd[3]},
                dyn: {"tau": other[0], "core_seconds_per_tau": other[2], "source": other[3]},
            }
    return out


# ------------------------------------------------------------------ Fig. 4


def fig4_xi(jobs: list[dict], dynamics: str, window: float, work: Path) -> dict | None:
    """xi(t) of the pooled flat starts of one dynamics (``spectrum --window``, ``fit xi``)."""
    from dataclasses import replace

    from interfacelab.data import join_frames
    from interfacelab.io.hdf5 import read_interfaces, write_interfaces
    from interfacelab.workflows.fit import fit_xi_file
    from interfacelab.workflows.spectrum import spectrum_file

    parts, meta = [], None
    for j in jobs:
        path = Path(j["out"]) / f"{j['name']}_interfaces.h5"
        if not path.exists():
            continue
        d, meta = read_interfaces(path)
        parts.append(replace(d, frame_label=d.frame_label + 10**9 * j["seed"], frame_data={}))
    if not parts:
        return None
    pooled = work / f"fig4_{dynamics}_pooled_interfaces.h5"
    write_interfaces(
        pooled, join_frames(parts, [str(p) for p in range(len(parts))]),
        parameters=meta.parameters, force=True,
    )  # fmt: skip
    spec = work / f"fig4_{dynamics}_windows.h5"
    spectrum_file(pooled, spec, window=window, force=True)
    from interfacelab.analysis.fit_xi import fit_xi
    from interfacelab.errors import InputError
    from interfacelab.io.hdf5 import read_spectrum

    # the power law is fitted over the growth phase: the windows before the first one whose
    # spectrum is CWT-like over the modes (xi unresolved: xi >> L / 2 pi reached)
    sp = read_spectrum(spec)
    times = np.asarray(sp.extra["window_time"], dtype=np.float64)
    scale = GAMMA0 * sp.length / KT
    t_stop = float(times[-1])
    for j in range(1, times.size):
        f = fit_xi(sp.q, scale * sp.extra["window_hk2"][j], scale * sp.extra["window_hk2_err"][j])
        if f.success and not np.isfinite(f.xi_ci[1]):
            t_stop = float(0.5 * (times[j - 1] + times[j]))
            break
    note, res = None, None
    for frac in (1.0, 0.5, 0.25):  # shorter ranges when xi does not grow (alpha <= 0)
        try:
            res = fit_xi_file(spec, t_range=(0.0, frac * t_stop))
        except InputError as err:
            note, res = str(err), None
            continue
        if res.get("alpha") is not None and res["alpha"] > 0:
            break
        note, res = f"alpha = {res.get('alpha')} <= 0 over t <= {frac * t_stop:g}", None
    if res is None:
        return {"error": note, "seeds": len(parts), "window": window}
    res["t_range_fitted"] = [0.0, frac * t_stop]
    res["seeds"] = len(parts)
    res["window"] = window
    return res


def _resolved(window: dict) -> bool:
    """A window of ``fit xi`` whose xi has a finite 95 % interval, at t > 0."""
    ci = window.get("xi_ci") or [None, None]
    vals = [window.get("xi"), *ci]
    return bool(
        window.get("success") and window["time"] > 0
        and all(v is not None and np.isfinite(v) for v in vals)
    )  # fmt: skip


def plot_fig4(path: Path, results: dict, length: float) -> Path:
    """The paper's Fig. 4c-d: xi(t) from flat starts under each dynamics, with B t^alpha.

    Parameters
    ----------
    path : Path
        PNG to write.
    results : dict
        ``{dynamics: fit_xi_file result}``: ``windows`` (time [tau], xi and xi_ci [cell
        lengths]) and the power law ``B``, ``alpha``, ``alpha_ci``.
    length : float
        Box side L [cell lengths] (the line xi = L / 2 pi is drawn).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    names = {"brownian": "Brownian", "md": "MD (Nose-Hoover)", "hmc": "HMC"}
    for i, (dyn, res) in enumerate(results.items()):
        w = [x for x in res.get("windows", []) if _resolved(x)]
        if not w:
            continue
        t = np.array([x["time"] for x in w])
        xi = np.array([x["xi"] for x in w])
        lo = np.array([x["xi_ci"][0] for x in w])
        hi = np.array([x["xi_ci"][1] for x in w])
        color = f"C{i}"
        hi_t = (res.get("t_range_fitted") or [0.0, np.inf])[1]
        inside = t <= hi_t
        for sel, face, lab in ((inside, color, ""), (~inside, "none", " (not fitted)")):
            if sel.any():
                ax.errorbar(
                    t[sel], xi[sel], yerr=[xi[sel] - lo[sel], hi[sel] - xi[sel]], fmt="o",
                    ms=3.5, color=color, mfc=face, capsize=2,
                    label=f"{names.get(dyn, dyn)}, {res['seeds']} seeds{lab}",
                )  # fmt: skip
        if res.get("alpha") is not None and inside.sum() >= 2:
            tt = np.geomspace(t[inside].min(), t[inside].max(), 50)
            a, ci = res["alpha"], res["alpha_ci"]
            ax.plot(
                tt, res["B"] * tt**a, "--", color=color,
                label=rf"$\xi = B t^\alpha$, $\alpha$ = {a:.2f} [{ci[0]:.2f}, {ci[1]:.2f}]",
            )  # fmt: skip
    ax.axhline(length / (2 * np.pi), color="0.5", lw=0.8, ls=":", label=r"$L / 2\pi$")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"time $t$ [$\tau$]")
    ax.set_ylabel(r"$\xi$ [cell lengths]")
    ax.set_title(
        f"Voronoi, L = {length:g}, flat start: $\\gamma_0$ = {GAMMA0}, $k_BT$ = {KT}", fontsize=9
    )
    ax.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return path


# ------------------------------------------------------------------ report


def _f(v, digits=3) -> str:
    if v is None or not np.isfinite(v):
        return "-"
    return f"{v:.{digits}g}"


def table(rows: list[dict]) -> str:
    """The equilibration-time table (markdown)."""
    head = (
        "| dynamics | L | N | seeds (+ flat starts) | t per seed [τ] | t_eq [τ] (95% CI) "
        "| exp. fit τ [τ] (95% CI) | τ_int [τ] ± err | core-s per τ | t_eq [core-s] "
        "| τ_int [core-s] | A from k=1 |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for r in rows:
        rel, ti = r["relaxation"], r["tau_int"]
        ci = rel.get("tau_eq_ci", [math.nan] * 2)
        cc = rel.get("t_cross_ci", [math.nan] * 2)
        lines.append(
            f"| {r['dynamics']} | {r['length']:g} | {r['n_cells']} | {r['seeds']} "
            f"(+{rel.get('extra_seeds', 0)}) | {r['t_per_seed']:.0f} "
            f"| {_f(rel.get('t_cross'))} ({_f(cc[0])}–{_f(cc[1])}) "
            f"| {_f(rel.get('tau_eq'))} ({_f(ci[0])}–{_f(ci[1])}) "
            f"| {_f(ti['tau_int'])} ± {_f(ti['err'], 2)}{'' if ti['reliable'] else ' (short)'} "
            f"| {r['core_seconds_per_tau']:.2e} | {_f(r.get('t_eq_core_seconds'))} "
            f"| {_f(r['tau_int_core_seconds'])} | {r['A_k1']:.2f} |"
        )
    return head + "\n".join(lines)


def _git_commit() -> str | None:
    if os.environ.get("INTERFACELAB_COMMIT"):
        return os.environ["INTERFACELAB_COMMIT"]
    try:
        return subprocess.run(
            ["git", "-C", str(ROOT), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def _seeds_for(items: list[str]) -> dict:
    out = {}
    for item in items:
        try:
            key, n = item.split("=")
            dyn, length = key.split(":")
            out[(dyn, float(length))] = int(n)
        except ValueError:
            raise SystemExit(
                f"--seeds-for must be DYNAMICS:L=N (e.g. brownian:20=2); got {item!r}"
            ) from None
    return out


def _tau_per_seed(items: list[str]) -> dict:
    out = {"brownian": 30.0, "md": 60.0, "hmc": 60.0}
    for item in items:
        try:
            dyn, n = item.split("=")
            out[dyn] = float(n)
        except ValueError:
            raise SystemExit(
                f"--tau-per-seed must be DYNAMICS=N (e.g. brownian=24); got {item!r}"
            ) from None
    return out


def main(argv=None) -> None:
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dynamics", nargs="+", default=list(DYNAMICS_ALL), choices=DYNAMICS_ALL)
    ap.add_argument("--lengths", nargs="+", type=float, default=[10, 14, 20, 28, 40])
    ap.add_argument(
        "--lengths-for", nargs="*", default=[],
        help="DYNAMICS=L1,L2,... overrides --lengths for one dynamics (e.g. md=10,14,20,28)",
    )  # fmt: skip
    ap.add_argument("--seeds", type=int, default=4, help="independent runs per (dynamics, L)")
    ap.add_argument("--seeds-for", nargs="*", default=[], help="DYNAMICS:L=N, e.g. brownian:20=2")
    ap.add_argument(
        "--relax-seeds-for", nargs="*", default=[],
        help="extra, shorter flat starts for the relaxation fit: DYNAMICS:L=N (seeds 101, ...)",
    )  # fmt: skip
    ap.add_argument(
        "--relax-tau", type=float, default=5.0,
        help="length of those extra runs, in expected tau_int",
    )  # fmt: skip
    ap.add_argument(
        "--tau-per-seed", nargs="*", default=[],
        help="run length per seed in expected tau_int: DYNAMICS=N (default brownian=30 md=60)",
    )  # fmt: skip
    ap.add_argument(
        "--discard",
        type=float,
        default=3.0,
        help="least equilibration dropped, in expected tau_int",
    )
    ap.add_argument("--dt-brownian", type=float, default=0.01)
    ap.add_argument("--dt-md", type=float, default=0.01)
    ap.add_argument(
        "--dt-hmc", type=float, default=0.01, help="hmc: initial step (tuned during --relax-steps)"
    )
    ap.add_argument(
        "--hmc-length", type=int, default=None,
        help="hmc: leapfrog steps per trajectory (default: the package's)",
    )  # fmt: skip
    ap.add_argument(
        "--hmc-friction", type=float, default=None,
        help="hmc: momentum refresh rate 1/tau of the partial refresh (default: the package's)",
    )  # fmt: skip
    ap.add_argument(
        "--hmc-acceptance", type=float, default=None,
        help="hmc: target acceptance of the step tuning (default: the package's)",
    )  # fmt: skip
    ap.add_argument(
        "--hmc-persistence", type=float, default=None,
        help="hmc: step of the persistent Metropolis uniform (default: the package's)",
    )  # fmt: skip
    ap.add_argument("--relax-steps", type=int, default=200)
    ap.add_argument(
        "--fig4-length", type=float, default=40.0, help="L of Fig. 4's flat starts (0: none)"
    )
    ap.add_argument("--fig4-seeds", type=int, default=2)
    ap.add_argument(
        "--fig4-time", nargs="*", default=["brownian=4000", "md=1000"], help="DYNAMICS=T"
    )
    ap.add_argument("--fig4-frames", type=int, default=200)
    ap.add_argument(
        "--fig4-windows", nargs="*", default=["brownian=16", "md=40", "hmc=40"],
        help="time windows of Fig. 4's spectra per dynamics: DYNAMICS=N",
    )  # fmt: skip
    ap.add_argument("--bootstrap", type=int, default=400)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("out/equilibration"))
    ap.add_argument(
        "--json", type=Path, default=Path("docs/data/equilibration/equilibration_times.json")
    )
    ap.add_argument("--figure", type=Path, default=Path("docs/img/fig4_xi.png"))
    ap.add_argument("--analyse-only", action="store_true", help="use the stored runs; run nothing")
    ap.add_argument(
        "--only", choices=("main", "relax", "fig4"), default=None,
        help="run only these runs (the analysis uses every stored one)",
    )  # fmt: skip
    args = ap.parse_args(argv)
    args.seeds_for = _seeds_for(args.seeds_for)
    args.relax_seeds_for = _seeds_for(args.relax_seeds_for)
    args.tau_per_seed = _tau_per_seed(args.tau_per_seed)
    lengths_for = {}
    for item in args.lengths_for:
        dyn, _, ls = item.partition("=")
        lengths_for[dyn] = [float(v) for v in ls.split(",") if v]
    args.out.mkdir(parents=True, exist_ok=True)

    dynamics = list(args.dynamics)
    skipped = []
    if "hmc" in dynamics and not has_hmc():
        dynamics.remove("hmc")
        skipped.append("hmc: this interfacelab has no --dynamics hmc yet; skipped")
        print(skipped[-1], flush=True)
    groups = {}
    for dyn in dynamics:
        for length in lengths_for.get(dyn, args.lengths):
            groups[(dyn, float(length))] = plan(dyn, length, args)
    relax_jobs = {key: plan(key[0], key[1], args, purpose="relax") for key in groups}
    fig4_t = dict((k, float(v)) for k, v in (item.split("=") for item in args.fig4_time))
    fig4_jobs = {}
    if args.fig4_length > 0:
        for dyn in dynamics:
            if dyn in fig4_t:
                fig4_jobs[dyn] = plan(
                    dyn, args.fig4_length, args, t_total=fig4_t[dyn], purpose="fig4"
                )
    jobs = [
        j for part in (groups, relax_jobs, fig4_jobs) for js in part.values() for j in js
    ]  # fmt: skip
    t0 = time.perf_counter()
    if not args.analyse_only:
        run_jobs([j for j in jobs if args.only is None or j["purpose"] == args.only], args.workers)
    wall = time.perf_counter() - t0

    rows = []
    for (dyn, length), js in groups.items():
        recs, t, x, q = load_group(js)
        if len(recs) == 0 or t.size < 16:
            print(f"{dyn} L = {length:g}: no stored runs", flush=True)
            continue
        relax = load_group(relax_jobs[(dyn, length)])
        rows.append(analyse_group(recs, t, x, q, dyn, length, args, relax=relax))
    fits = exponents(rows)
    speed = speedups(rows, fits)
    fig4 = {}
    for dyn, js in fig4_jobs.items():
        t_run = js[0]["steps"] * js[0]["params"]["dt"]
        n_win = dict((k, int(v)) for k, v in (i.split("=") for i in args.fig4_windows))
        res = fig4_xi(js, dyn, t_run / n_win.get(dyn, 16), args.out)
        if res is not None:
            fig4[dyn] = res
    if fig4:
        plot_fig4(args.figure, fig4, args.fig4_length)
    all_recs = [
        json.loads((Path(j["out"]) / f"{j['name']}.json").read_text())
        for j in jobs
        if (Path(j["out"]) / f"{j['name']}.json").exists()
    ]
    core_h = sum(r["cpu_seconds_simulate"] + r["cpu_seconds_extract"] for r in all_recs) / 3600

    print()
    print(table(rows))
    print()
    for dyn, f in fits.items():
        for key in ("t_eq", "tau_int"):
            p = f[key]
            if p.get("success"):
                print(
                    f"{dyn:8s} {key:7s} ~ L^z: z = {p['z']:.2f} [{p['z_ci'][0]:.2f}, "
                    f"{p['z_ci'][1]:.2f}] (chi2 {p['chi2']:.2f}, dof {p['dof']}; paper "
                    f"{f['paper_z']})"
                )
    for key, s in speed.items():
        print(
            f"speed-up at L = {s['length']:g} ({key}): {s['speedup_per_core_second']:.1f}x per "
            f"core-second [{s['ci'][0]:.1f}, {s['ci'][1]:.1f}] (per tau "
            f"{s['speedup_per_tau']:.1f}x; BD {s['brownian']['source']})"
        )
    for dyn, res in fig4.items():
        a = res.get("alpha")
        ci = res.get("alpha_ci") or [math.nan, math.nan]
        print(f"Fig. 4 {dyn}: alpha = {_f(a)} [{_f(ci[0])}, {_f(ci[1])}], B = {_f(res.get('B'))}")
    print(f"core-hours (all stored runs, simulate + extract): {core_h:.2f}; wall {wall:.0f} s")

    doc = {
        "description": __doc__.splitlines()[0],
        "command": "python benchmarks/equilibration_times.py "
        + " ".join(sys.argv[1:] if argv is None else argv),
        "commit": _git_commit(),
        "parameters": {
            "kt": KT,
            "gamma0": GAMMA0,
            "tension_convention": "single",
            "model": "voronoi",
        },
        "observable": "|h_1|^2 (k = 1, q = 2 pi / L) of each of the two interfaces "
        "(compute_spectrum)",
        "cost": "core-seconds: process CPU time of the single-threaded simulate stage",
        "skipped": skipped,
        "rows": rows,
        "exponents": fits,
        "speedup": speed,
        "fig4": {dyn: {k: v for k, v in r.items() if k != "input"} for dyn, r in fig4.items()},
        "fig4_length": args.fig4_length,
        "runs": all_recs,
        "core_hours": core_h,
    }
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(_finite(doc), indent=1, default=_jsonable))
    print(f"wrote {args.json}" + (f" and {args.figure}" if fig4 else ""))


def _finite(v):
    """``v`` with every non-finite float as None (strict JSON)."""
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_finite(x) for x in v]
    if isinstance(v, float | np.floating) and not np.isfinite(v):
        return None
    return v


def _jsonable(v):
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, Path):
        return str(v)
    return str(v)


if __name__ == "__main__":
    main()

"""Use case of ``interfacelab pipeline``: the whole job on an embedded default.

The chain of :mod:`interfacelab.workflows.chain` (simulate -> extract -> spectrum -> fit
cwt, and fit bridge for bridges) in one call, on a small
system with the paper's parameters, every intermediate file and the figures written to
one folder.  It is a demonstration and a smoke test of the chain, not a measurement:
at L = 12 and a run of a few thousand tau the low-q modes have not relaxed, and the
result says so whenever ``fit cwt`` does not find the fitted modes equilibrated.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable
from pathlib import Path

from interfacelab._json import jsonable
from interfacelab.analysis.fit_cwt import CELL_Q2_MAX
from interfacelab.errors import InputError
from interfacelab.io.atomic import check_output, write_json
from interfacelab.parameters import BRIDGE, MODELS, PARAMETERS, VORONOI
from interfacelab.validation import require_count, require_positive
from interfacelab.workflows.chain import run_chain

#: Total time steps of the default run, chosen for about 30 s on one core (measured on a
#: 2-core machine, see the command's help): t = steps * dt = 3000 tau at dt = 0.01.
DEFAULT_STEPS = {"voronoi": 300_000, "vertex": 300_000}
#: Fewest time steps of a cell-model pipeline (at least a few frames to fit).
MIN_STEPS = 100
#: Time step of the cell models: the model's default (the paper's).
DT = VORONOI["dt"].default
#: A frame is saved every this many steps (fewer for short runs: at least ~20 frames).
SAVE_EVERY = 500
#: Fraction of the run dropped as burn-in before the spectrum (``t_min``).
BURN_IN = 0.2
#: Default box side of the cell models (a small demonstration: 144 cells) and length of
#: the bridges (the model's).
DEFAULT_LENGTH = {"voronoi": 12.0, "vertex": 12.0, "bridge": BRIDGE["length"].default}
#: The pipeline's kT and gamma0 are the models' defaults (the paper's).
DEFAULT_KT = {model: PARAMETERS[model]["kt"].default for model in MODELS}
#: The paper's combined bridge potential, eps(s) = c|s| + (gamma/2) s^2, at the model's
#: default coefficients.
BRIDGE_GAMMA = BRIDGE["gamma"].default
BRIDGE_CUSP = BRIDGE["cusp"].default
DEFAULT_SAMPLES = 20_000
#: Fewest bridges of a bridge pipeline.
MIN_SAMPLES = 3
#: CWT fit window: q^2 < 5 (the fit cwt default) for cells; the lattice walk of the bridge
#: follows Var(s)/q^2 only at small q (docs/tutorial.md, section 5).
DEFAULT_Q2_MAX = {"voronoi": CELL_Q2_MAX, "vertex": CELL_Q2_MAX, "bridge": 0.5}

FILES = {
    "voronoi": ("simulation", "interfaces", "spectrum", "spectrum_plot", "fit", "fit_plot"),
    "bridge": ("interfaces", "spectrum", "spectrum_plot", "fit", "fit_plot", "fit_bridge"),
}
FILES["vertex"] = FILES["voronoi"]
FILE_NAMES = {
    "simulation": "simulation.h5",
    "interfaces": "interfaces.h5",
    "spectrum": "spectrum.h5",
    "spectrum_plot": "spectrum.png",
    "fit": "fit.json",
    "fit_plot": "fit.png",
    "fit_bridge": "fit_bridge.json",
}


def _check_options(model, length, steps, samples, kt, gamma0, tension_convention, q2_max):
    """The pipeline's options checked by the model's rules (:mod:`interfacelab.parameters`)
    and its own: at least :data:`MIN_STEPS` steps or :data:`MIN_SAMPLES` bridges, and
    kT > 0 (a fit needs thermal fluctuations)."""
    if model not in MODELS:
        raise InputError(
            f"--model must be one of {', '.join(MODELS)}; got {model!r}", option="model"
        )
    tension_convention = VORONOI["tension_convention"].check(tension_convention)
    if tension_convention != "single" and model != "voronoi":
        raise InputError(
            f"--tension-convention {tension_convention} is a Voronoi option; the {model} "
            "model counts gamma0 once",
            option="tension_convention",
        )
    length = DEFAULT_LENGTH[model] if length is None else length
    kt = DEFAULT_KT[model] if kt is None else kt
    if model == "bridge":
        if steps is not None:
            raise InputError(
                "--steps is not used by the bridge model (exact sampling); use --samples",
                option="steps",
            )
        if gamma0 is not None:
            raise InputError(
                f"--gamma0 is not used by the bridge model (the paper's combined potential, "
                f"gamma = {BRIDGE_GAMMA:g}, c = {BRIDGE_CUSP:g})",
                option="gamma0",
            )
        samples = DEFAULT_SAMPLES if samples is None else samples
        checked = BRIDGE.check(potential="combined", kt=kt, length=length, samples=samples)
        samples = require_count("samples", checked["samples"], low=MIN_SAMPLES)
    else:
        if samples is not None:
            raise InputError(
                f"--samples is a bridge option; the {model} model takes --steps",
                option="samples",
            )
        steps = DEFAULT_STEPS[model] if steps is None else steps
        gamma0 = PARAMETERS[model]["gamma0"].default if gamma0 is None else gamma0
        checked = PARAMETERS[model].check(length=length, kt=kt, gamma0=gamma0, steps=steps)
        steps = require_count("steps", checked["steps"], low=MIN_STEPS)
        gamma0 = checked["gamma0"]
    length = checked["length"]
    kt = require_positive("kt", checked["kt"])
    q2_max = require_positive("q2_max", DEFAULT_Q2_MAX[model] if q2_max is None else q2_max)
    return length, steps, samples, kt, gamma0, q2_max


class _Threads:
    """Run with ``n`` Numba threads, restoring the previous number afterwards."""

    def __init__(self, n: int | None):
        self.n = n
        self.old = None

    def __enter__(self):
        if self.n is None:
            return self
        import numba

        top = numba.config.NUMBA_NUM_THREADS
        if not 1 <= int(self.n) <= top:
            raise InputError(f"--threads must lie in 1..{top}; got {self.n}", option="threads")
        self.old = numba.get_num_threads()
        numba.set_num_threads(int(self.n))
        return self

    def __exit__(self, *exc):
        if self.old is not None:
            import numba

            numba.set_num_threads(self.old)


@contextlib.contextmanager
def _no_resume_hints():
    """Errors of the chain's stages, less the advice to --resume (the pipeline has none)."""
    try:
        yield
    except InputError as e:
        raise _no_resume_hint(e) from None


def _no_resume_hint(e: InputError) -> InputError:
    """A simulation stopped midway suggests --resume, which the pipeline does not take."""
    msg = str(e)
    cut = msg.find("; continue with the same command")
    if cut < 0:
        return e
    return InputError(msg[:cut] + "; rerun the pipeline with --force to start again")


def run_pipeline(
    out_dir="out/pipeline",
    *,
    model: str = "voronoi",
    length: float | None = None,
    steps: int | None = None,
    samples: int | None = None,
    seed: int = 1,
    kt: float | None = None,
    gamma0: float | None = None,
    tension_convention: str = "single",
    q2_max: float | None = None,
    threads: int | None = 1,
    force: bool = False,
    progress: bool | None = None,
    log: Callable[[str], None] | None = None,
    command_line: str | None = None,
) -> dict:
    """simulate -> extract -> spectrum -> fit cwt (bridge: simulate -> spectrum -> fit cwt
    and fit bridge), writing every file into ``out_dir``; returns the JSON-ready summary.

    Cell models (``voronoi``, ``vertex``): an L x L box (default L = 12, 144 cells), kT =
    0.005, gamma0 = 0.02, dt = 0.01, Brownian dynamics, frames every 500 steps (fewer for
    short runs), the first 20% of the run dropped (``t_min``) before the spectrum, and the
    CWT fit over q^2 < 5.  ``bridge``: S = 20000 exact samples of the paper's combined
    potential (kT = 0.01, gamma = 0.01, c = 0.008) of length 100, fitted over q^2 < 0.5.

    ``threads`` Numba threads are used (default 1: a small system runs fastest on one,
    and much slower on threads that compete for cores); None leaves the setting alone.
    ``log`` receives one line per stage (the CLI writes them to stderr).  Every output
    is checked before any work and refused if it exists, unless ``force``.
    """
    length, steps, samples, kt, gamma0, q2_max = _check_options(
        model, length, steps, samples, kt, gamma0, tension_convention, q2_max
    )
    seed = PARAMETERS[model]["seed"].check(seed)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"{out}: exists and is not a folder", option="output")
    files = {key: out / FILE_NAMES[key] for key in FILES[model]}
    for path in files.values():
        check_output(path, force=force, option="output")
    say = log or (lambda line: None)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    stages: dict[str, float] = {}

    with _Threads(threads), _no_resume_hints():
        if model == "bridge":
            res = _bridge(
                files, length, samples, kt, seed, q2_max, force, progress, say, command_line, stages
            )
        else:
            res = _cells(
                files,
                model,
                length,
                steps,
                kt,
                gamma0,
                tension_convention,
                seed,
                q2_max,
                force,
                progress,
                say,
                command_line,
                stages,
            )
    res.update(
        output=str(out),
        files={k: str(v) for k, v in files.items()},
        model=model,
        length=length,
        seed=seed,
        kt=kt,
        q2_max=q2_max,
        threads=threads,
        stage_seconds=stages,
        wall_seconds=time.perf_counter() - t_start,
    )
    return jsonable(res)


def _fit_summary(fit: dict) -> dict:
    return {
        "A": fit.get("A"),
        "A_ci": fit.get("A_ci"),
        "kt_over_gamma_eff": fit["kt_over_gamma_eff"],
        "kt_over_gamma_eff_ci": fit["kt_over_gamma_eff_ci"],
        "n_modes": fit["n_modes"],
        "equilibrated": fit["equilibrated"],
        "stationary_from": fit.get("stationary_from"),
        "warnings": list(fit["warnings"]),
    }


def _cells(
    files,
    model,
    length,
    steps,
    kt,
    gamma0,
    convention,
    seed,
    q2_max,
    force,
    progress,
    say,
    command_line,
    stage_seconds,
) -> dict:
    save_every = min(SAVE_EVERY, max(1, steps // 20))
    n_saves = steps // save_every
    burn_step = math.ceil(BURN_IN * n_saves) * save_every
    t_min = burn_step * DT
    n_cells = int(round(length * length))
    say(
        f"simulate {model}: L = {length:g} ({n_cells} cells), kT = {kt:g}, gamma0 = {gamma0:g}, "
        f"{steps} steps (t = {steps * DT:g} tau), a frame every {save_every}; then extract, "
        f"the spectrum of the frames with t >= {t_min:g} tau, fit cwt over q^2 < {q2_max:g}"
    )
    simulate = dict(
        length=length, kt=kt, gamma0=gamma0, dt=DT, steps=steps, save_every=save_every, seed=seed
    )
    if model == "voronoi":
        simulate["tension_convention"] = convention
    out = run_chain(
        model,
        files,
        simulate=simulate,
        # a hair below the frame time, so float round-off in the stored times drops no frame
        spectrum={"t_min": t_min * (1 - 1e-9) if t_min > 0 else None},
        fit={"q2_max": q2_max},
        force=force,
        progress=progress,
        command_line=command_line,
        log=say,
        stage_seconds=stage_seconds,
    )
    sim, ex, spec, fit = (out[k] for k in ("simulate", "extract", "spectrum", "fit"))
    res = _fit_summary(fit)
    res.update(
        steps=sim["steps"],
        dt=DT,
        time=sim["steps"] * DT,
        save_every=save_every,
        gamma0=gamma0,
        tension_convention=convention if model == "voronoi" else "single",
        n_cells=sim["n_cells"],
        frames=sim["frames"],
        t_min=t_min,
        frames_used=spec["n_frames"],
        n_interfaces=spec["n_interfaces"],
        short_edge_fraction=ex.get("short_edge_fraction_mean"),
        cell_steps_per_second=sim.get("cell_steps_per_second"),
    )
    return res


def _bridge(
    files, length, samples, kt, seed, q2_max, force, progress, say, command_line, stage_seconds
) -> dict:
    from interfacelab.workflows.fit import fit_bridge_file

    say(
        f"simulate bridge: {samples} exact samples, combined potential (kT = {kt:g}, "
        f"gamma = {BRIDGE_GAMMA:g}, c = {BRIDGE_CUSP:g}), L = {length}; then the spectrum, "
        f"fit cwt over q^2 < {q2_max:g} and fit bridge"
    )
    simulate = dict(
        potential="combined",
        kt=kt,
        gamma=BRIDGE_GAMMA,
        cusp=BRIDGE_CUSP,
        length=length,
        samples=samples,
        method="exact",
        seed=seed,
    )
    out = run_chain(
        "bridge",
        files,
        simulate=simulate,
        spectrum={},
        fit={"q2_max": q2_max},
        force=force,
        progress=progress,
        command_line=command_line,
        log=say,
        stage_seconds=stage_seconds,
    )
    spec, fit = out["spectrum"], out["fit"]
    say(f"fit bridge -> {files['fit_bridge']}")
    t0 = time.perf_counter()
    br = fit_bridge_file(files["interfaces"])
    stage_seconds["fit_bridge"] = time.perf_counter() - t0
    write_json(files["fit_bridge"], br, force=force)
    res = _fit_summary(fit)
    lo, hi = br["gamma_eff_ci"]
    res.update(
        samples=samples,
        steps=None,
        potential="combined",
        gamma=BRIDGE_GAMMA,
        cusp=BRIDGE_CUSP,
        gamma0=None,
        n_interfaces=spec["n_interfaces"],
        gamma_eff=br["gamma_eff"],
        gamma_eff_ci=br["gamma_eff_ci"],
        prediction=br["prediction"],
        prediction_paper=br["prediction_paper"],
        prediction_in_ci=(
            None
            if br["prediction"] is None or lo is None or hi is None
            else bool(lo <= br["prediction"] <= hi)
        ),
    )
    return res

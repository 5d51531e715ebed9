"""``interfacelab pipeline``: simulate -> extract -> spectrum -> fit on an embedded default."""

from __future__ import annotations

import sys
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from interfacelab.cli._common import FORCE_HELP, JSON_HELP, command_line, emit, fmt, fmt_ci, warn
from interfacelab.parameters import BRIDGE, MODELS, TENSION_CONVENTIONS, VORONOI

#: The choices of --model and --tension-convention, as declared in interfacelab.parameters.
Model = StrEnum("Model", {m: m for m in MODELS})
Convention = StrEnum("Convention", {c: c for c in TENSION_CONVENTIONS})


def pipeline(
    output: Annotated[
        Path, typer.Option("-o", "--output", help="Folder for every file and figure.")
    ] = Path("out/pipeline"),
    model: Annotated[
        Model, typer.Option(help="voronoi or vertex (cell sheet) or bridge (one interface).")
    ] = Model.voronoi,
    length: Annotated[
        float | None,
        typer.Option(
            help="Box side L (default 12: 144 cells), or bridge length "
            f"(default {BRIDGE['length'].default})."
        ),
    ] = None,
    steps: Annotated[
        int | None,
        typer.Option(help="Time steps of the cell models (default 300000, t = 3000 tau)."),
    ] = None,
    samples: Annotated[
        int | None, typer.Option(help="Bridges sampled (bridge model; default 20000).")
    ] = None,
    seed: Annotated[int, typer.Option(help="Random seed.")] = 1,
    kt: Annotated[
        float | None,
        typer.Option(
            "--kt",
            help=f"kT (default {VORONOI['kt'].default:g}; bridge {BRIDGE['kt'].default:g}).",
        ),
    ] = None,
    gamma0: Annotated[
        float | None,
        typer.Option(
            help=f"Heterotypic line tension gamma0 (default {VORONOI['gamma0'].default:g})."
        ),
    ] = None,
    tension_convention: Annotated[
        Convention | None,
        typer.Option(help="Voronoi: single (forces -grad E, default) or cellgpu (2 gamma0)."),
    ] = None,
    q2_max: Annotated[
        float | None, typer.Option(help="Fit the modes with q^2 < this (default 5; bridge 0.5).")
    ] = None,
    threads: Annotated[
        int, typer.Option(help="Numba threads (1 is fastest for so small a system).")
    ] = 1,
    progress: Annotated[
        bool | None, typer.Option("--progress/--no-progress", help="Progress bars on stderr.")
    ] = None,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """The whole job on a small default: simulate -> extract -> spectrum -> fit cwt.

    Default: the Voronoi model at L = 12, kT = 0.005, gamma0 = 0.02 (the paper's), 300000
    steps (about 30 s on one core), a frame every 500 steps, the first 20% dropped as
    burn-in; prints A = gamma0/gamma_eff with its 95% CI and whether the fitted modes
    look equilibrated, and writes simulation.h5, interfaces.h5, spectrum.h5, spectrum.png,
    fit.json and fit.png into the folder.  So short a run is a demonstration, not a
    measurement of the sharpening factor.  --model bridge: exact samples of the paper's
    combined bridge, fitted with fit cwt and fit bridge (gamma_eff vs the exact value).
    """
    from interfacelab.workflows.pipeline import run_pipeline

    def log(line: str) -> None:
        sys.stderr.write(f"pipeline: {line}\n")
        sys.stderr.flush()

    res = run_pipeline(
        output,
        model=model.value,
        length=length,
        steps=steps,
        samples=samples,
        seed=seed,
        kt=kt,
        gamma0=gamma0,
        tension_convention="single" if tension_convention is None else tension_convention.value,
        q2_max=q2_max,
        threads=threads,
        force=force,
        progress=progress,
        log=log,
        command_line=command_line(),
    )
    emit(res, as_json, _lines(res))
    warn(res["warnings"], as_json)


def _lines(res: dict) -> list[str]:
    window = f"{res['n_modes']} modes with q^2 < {fmt(res['q2_max'])}"
    if res["model"] == "bridge":
        lines = [
            f"{res['samples']} exact bridges of length {res['length']}, combined potential "
            f"(kT = {fmt(res['kt'])}, gamma = {fmt(res['gamma'])}, c = {fmt(res['cusp'])})",
            f"gamma_eff = {fmt(res['gamma_eff'])}  95% CI {fmt_ci(res['gamma_eff_ci'])}  "
            f"(fit bridge); exact equilibrium prediction {fmt(res['prediction'])}"
            + (
                ", inside the CI"
                if res["prediction_in_ci"]
                else ", outside the CI"
                if res["prediction_in_ci"] is False
                else ""
            )
            + f"; paper's approximation {fmt(res['prediction_paper'])}",
            f"kT/gamma_eff = {fmt(res['kt_over_gamma_eff'])}  95% CI "
            f"{fmt_ci(res['kt_over_gamma_eff_ci'])}  (fit cwt, {window}; the lattice "
            "walk's Var(s))",
        ]
    else:
        lines = [
            f"{res['model']}, L = {fmt(res['length'])} ({res['n_cells']} cells), "
            f"kT = {fmt(res['kt'])}, gamma0 = {fmt(res['gamma0'])}, tension "
            f"{res['tension_convention']}: {res['steps']} steps (t = {fmt(res['time'])} tau), "
            f"spectrum of {res['frames_used']} of {res['frames']} frames (t >= "
            f"{fmt(res['t_min'])} tau)",
            f"A = gamma0/gamma_eff = {fmt(res['A'])}  95% CI {fmt_ci(res['A_ci'])}  ({window})",
            f"kT/gamma_eff = {fmt(res['kt_over_gamma_eff'])}  95% CI "
            f"{fmt_ci(res['kt_over_gamma_eff_ci'])}",
        ]
    lines.append(_verdict(res))
    names = " ".join(Path(p).name for p in res["files"].values())
    lines.append(f"wrote {names} in {res['output']} ({fmt(res['wall_seconds'], 3)} s)")
    return lines


def _verdict(res: dict) -> str:
    """The equilibration verdict of fit cwt, said plainly."""
    eq = res["equilibrated"]
    if res["model"] == "bridge":
        said = {True: "yes", False: "no", None: "not judged"}[eq]
        return (
            "equilibrium: by construction (independent exact samples); fit cwt's time-series "
            f"check, which reads the samples as frames, says equilibrated = {said}"
        )
    if eq is True:
        return "equilibrated: yes (every fitted mode passes the run-length and drift checks)"
    what = (
        "NO - the fitted low-q modes have not relaxed"
        if eq is False
        else "not judged (too few or unequally spaced frames)"
    )
    return (
        f"equilibrated: {what}; this A is a demonstration, not a measurement (run longer "
        "or larger: simulate, extract, spectrum --t-min, fit cwt; see the README)"
    )

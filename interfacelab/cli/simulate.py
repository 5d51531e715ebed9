"""``interfacelab simulate ...``: the models (Brownian bridge, Voronoi, vertex)."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from interfacelab.cli._common import (
    FORCE_HELP,
    JSON_HELP,
    command_line,
    emit,
    fmt,
    set_threads,
    stderr_warning,
)

app = typer.Typer(
    help="Simulate models of an interface; write an interfaces file.",
    no_args_is_help=True,
    rich_markup_mode=None,
)


class Potential(StrEnum):
    harmonic = "harmonic"
    cusp = "cusp"
    combined = "combined"


class Method(StrEnum):
    exact = "exact"
    langevin = "langevin"


# kept in the library, shared with the sweep runner (imported here without numpy)
DEFAULT_GAMMA = 0.01  # = interfacelab.models.bridge.DEFAULT_GAMMA (a test checks)
DEFAULT_CUSP = 0.008  # = interfacelab.models.bridge.DEFAULT_CUSP


@app.command("bridge")
def bridge(
    output: Annotated[Path, typer.Option("-o", "--output", help="Output interfaces file (.h5).")],
    potential: Annotated[
        Potential, typer.Option(help="Per-step surface energy eps(s): (gamma/2)s^2, c|s|, or both.")
    ] = Potential.combined,
    kt: Annotated[float, typer.Option("--kt", help="Temperature kT (energy units).")] = 0.01,
    gamma: Annotated[
        float | None,
        typer.Option(
            help=f"Harmonic coefficient gamma (harmonic, combined; default {DEFAULT_GAMMA})."
        ),
    ] = None,
    cusp: Annotated[
        float | None,
        typer.Option(help=f"Cusp coefficient c (cusp, combined; default {DEFAULT_CUSP})."),
    ] = None,
    length: Annotated[int, typer.Option(help="Bridge length L: number of unit steps in y.")] = 100,
    samples: Annotated[int, typer.Option(help="Number of independent bridges.")] = 10000,
    method: Annotated[
        Method, typer.Option(help="exact: iid equilibrium slopes; langevin: Landau relaxation.")
    ] = Method.exact,
    seed: Annotated[int, typer.Option(help="Random seed; the same seed gives the same file.")] = 0,
    relax: Annotated[
        float, typer.Option(help="langevin: slope relaxation times per unit step.")
    ] = 8.0,
    inner_dt: Annotated[
        float, typer.Option(help="langevin: inner time step, in slope relaxation times.")
    ] = 0.05,
    threads: Annotated[int | None, typer.Option(help="Numba threads (default: all cores).")] = None,
    progress: Annotated[
        bool | None, typer.Option("--progress/--no-progress", help="Progress bar on stderr.")
    ] = None,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Brownian bridges h(y), h(0) = h(L) = 0, with harmonic, cusp or combined surface energy.

    Each sample is written as one frame holding one periodic interface of period L,
    so `spectrum` and `fit cwt` read the file too; `fit bridge` gives gamma_eff.
    """
    from interfacelab.errors import InputError
    from interfacelab.workflows.simulate import simulate_bridge_file

    pot = potential.value
    uses_gamma = pot in ("harmonic", "combined")
    uses_cusp = pot in ("cusp", "combined")
    if gamma is not None and not uses_gamma:
        raise InputError(f"--gamma is not used by the {pot} potential", option="gamma")
    if cusp is not None and not uses_cusp:
        raise InputError(f"--cusp is not used by the {pot} potential", option="cusp")
    g = (DEFAULT_GAMMA if gamma is None else gamma) if uses_gamma else 0.0
    c = (DEFAULT_CUSP if cusp is None else cusp) if uses_cusp else 0.0
    set_threads(threads)
    res = simulate_bridge_file(
        output,
        potential=pot,
        kt=kt,
        gamma=g,
        cusp=c,
        length=length,
        samples=samples,
        method=method.value,
        seed=seed,
        relax=relax,
        inner_dt=inner_dt,
        force=force,
        progress=progress,
        command_line=command_line(),
    )
    emit(
        res,
        as_json,
        [
            f"wrote {res['output']}: {res['samples']} {pot} bridges of length {length} "
            f"({method.value}), {fmt(res['wall_seconds'], 3)} s, "
            f"{fmt(res['steps_per_second'], 3)} steps/s"
        ],
    )


class Dynamics(StrEnum):
    brownian = "brownian"
    md = "md"


class Convention(StrEnum):
    single = "single"
    cellgpu = "cellgpu"


class Thermostat(StrEnum):
    nose_hoover = "nose-hoover"
    none = "none"


@app.command("voronoi")
def voronoi(
    output: Annotated[Path, typer.Option("-o", "--output", help="Output simulation file (.h5).")],
    length: Annotated[float, typer.Option(help="Box side L; N = round(L^2) cells.")] = 20.0,
    kt: Annotated[float, typer.Option("--kt", help="Temperature kT.")] = 0.005,
    gamma0: Annotated[float, typer.Option(help="Heterotypic line tension gamma0.")] = 0.02,
    dt: Annotated[float, typer.Option(help="Time step.")] = 0.01,
    steps: Annotated[int, typer.Option(help="Total number of time steps of the run.")] = 10000,
    save_every: Annotated[int, typer.Option(help="Write a frame every K steps.")] = 100,
    seed: Annotated[int, typer.Option(help="Random seed; the same seed gives the same file.")] = 0,
    dynamics: Annotated[
        Dynamics, typer.Option(help="brownian (overdamped) or md (velocity Verlet).")
    ] = Dynamics.brownian,
    p0: Annotated[float, typer.Option(help="Preferred perimeter p0.")] = 4.0,
    ka: Annotated[float, typer.Option(help="Area stiffness kA.")] = 1.0,
    tension_convention: Annotated[
        Convention,
        typer.Option(help="single: forces -grad E; cellgpu: forces with 2 gamma0, as cellGPU."),
    ] = Convention.single,
    thermostat: Annotated[
        Thermostat, typer.Option(help="md: Nose-Hoover at kT, or none (NVE).")
    ] = Thermostat.nose_hoover,
    thermostat_tau: Annotated[float, typer.Option(help="md: thermostat time constant.")] = 1.0,
    relax_steps: Annotated[
        int, typer.Option(help="Zero-temperature relaxation steps before the run.")
    ] = 0,
    resume: Annotated[
        bool, typer.Option(help="Continue an interrupted run in OUT up to --steps.")
    ] = False,
    threads: Annotated[int | None, typer.Option(help="Numba threads (default: all cores).")] = None,
    progress: Annotated[
        bool | None, typer.Option("--progress/--no-progress", help="Progress bar on stderr.")
    ] = None,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """The periodic Voronoi model of a two-population sheet (paper eq. 1), frames streamed to OUT.

    Cells are the Voronoi cells of their centres; two types in strips of width L/2.
    Ctrl-C or SIGTERM stop cleanly: every frame written is kept; --resume continues.
    """
    from interfacelab.workflows.simulate import simulate_voronoi_file

    set_threads(threads)
    res = simulate_voronoi_file(
        output,
        length=length,
        kt=kt,
        gamma0=gamma0,
        dt=dt,
        steps=steps,
        save_every=save_every,
        seed=seed,
        dynamics=dynamics.value,
        p0=p0,
        ka=ka,
        tension_convention=tension_convention.value,
        thermostat=thermostat.value,
        thermostat_tau=thermostat_tau,
        relax_steps=relax_steps,
        resume=resume,
        force=force,
        progress=progress,
        command_line=command_line(),
        on_warning=stderr_warning,
    )
    emit(
        res,
        as_json,
        [
            f"wrote {res['output']}: {res['frames']} frames, {res['n_cells']} cells, "
            f"step {res['steps']} ({dynamics.value}, tension {tension_convention.value})",
            f"{fmt(res['cell_steps_per_second'], 3)} cell-steps/s, {res['flips']} flips, "
            f"{res['rebuilds']} rebuilds, {fmt(res['wall_seconds'], 3)} s",
        ],
    )


@app.command("vertex")
def vertex(
    output: Annotated[Path, typer.Option("-o", "--output", help="Output simulation file (.h5).")],
    length: Annotated[float, typer.Option(help="Box side L; N = round(L^2) cells.")] = 20.0,
    kt: Annotated[float, typer.Option("--kt", help="Temperature kT.")] = 0.005,
    gamma0: Annotated[float, typer.Option(help="Line tension gamma0 per heterotypic edge.")] = 0.02,
    dt: Annotated[float, typer.Option(help="Time step.")] = 0.01,
    steps: Annotated[int, typer.Option(help="Total number of time steps of the run.")] = 10000,
    save_every: Annotated[int, typer.Option(help="Write a frame every K steps.")] = 100,
    seed: Annotated[int, typer.Option(help="Random seed; the same seed gives the same file.")] = 0,
    dynamics: Annotated[
        Dynamics, typer.Option(help="brownian (overdamped) or md (velocity Verlet).")
    ] = Dynamics.brownian,
    p0: Annotated[float, typer.Option(help="Preferred perimeter p0.")] = 4.0,
    ka: Annotated[float, typer.Option(help="Area stiffness kA.")] = 1.0,
    t1_length: Annotated[
        float, typer.Option(help="Edges shorter than this undergo a T1 transition.")
    ] = 0.01,
    thermostat: Annotated[
        Thermostat, typer.Option(help="md: Nose-Hoover at kT, or none (NVE).")
    ] = Thermostat.nose_hoover,
    thermostat_tau: Annotated[float, typer.Option(help="md: thermostat time constant.")] = 1.0,
    relax_steps: Annotated[
        int, typer.Option(help="Zero-temperature relaxation steps before the run.")
    ] = 0,
    resume: Annotated[
        bool, typer.Option(help="Continue an interrupted run in OUT up to --steps.")
    ] = False,
    threads: Annotated[int | None, typer.Option(help="Numba threads (default: all cores).")] = None,
    progress: Annotated[
        bool | None, typer.Option("--progress/--no-progress", help="Progress bar on stderr.")
    ] = None,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """The periodic vertex model with T1 transitions (paper eq. 1), frames streamed to OUT.

    Vertices are the degrees of freedom; the initial network is the Voronoi tessellation
    of seeded random points in the two-strip geometry; gamma0 acts once per heterotypic
    edge (as cellGPU's vertex model).  Ctrl-C or SIGTERM stop cleanly; --resume continues.
    """
    from interfacelab.workflows.simulate import simulate_vertex_file

    set_threads(threads)
    res = simulate_vertex_file(
        output,
        length=length,
        kt=kt,
        gamma0=gamma0,
        dt=dt,
        steps=steps,
        save_every=save_every,
        seed=seed,
        dynamics=dynamics.value,
        p0=p0,
        ka=ka,
        t1_length=t1_length,
        thermostat=thermostat.value,
        thermostat_tau=thermostat_tau,
        relax_steps=relax_steps,
        resume=resume,
        force=force,
        progress=progress,
        command_line=command_line(),
        on_warning=stderr_warning,
    )
    emit(
        res,
        as_json,
        [
            f"wrote {res['output']}: {res['frames']} frames, {res['n_cells']} cells, "
            f"{res['n_vertices']} vertices, step {res['steps']} ({dynamics.value})",
            f"{fmt(res['cell_steps_per_second'], 3)} cell-steps/s, {res['t1']} T1 transitions, "
            f"{fmt(res['wall_seconds'], 3)} s",
        ],
    )

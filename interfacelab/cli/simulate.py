"""``interfacelab simulate ...``: the models (Brownian bridge, Voronoi, vertex).

The options of each command that are model parameters are built from their declaration
in :mod:`interfacelab.parameters` (:func:`declared_options`): names, defaults, types,
choices and help come from there; only the options of the command itself (output,
resume, threads, progress, force, json) are written here.
"""

from __future__ import annotations

import inspect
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
from interfacelab.parameters import BRIDGE, VERTEX, VORONOI, Parameter, ParameterSet

app = typer.Typer(
    help="Simulate models of an interface; write an interfaces file.",
    no_args_is_help=True,
    rich_markup_mode=None,
)

_ENUMS: dict[tuple[str, ...], type] = {}


def _choice_type(p: Parameter) -> type:
    """A StrEnum of the parameter's choices (typer lists them in --help), one per tuple."""
    if p.choices not in _ENUMS:
        members = {c.replace("-", "_"): c for c in p.choices}
        _ENUMS[p.choices] = StrEnum(p.name.title().replace("_", ""), members)
    return _ENUMS[p.choices]


def _option(p: Parameter) -> inspect.Parameter:
    """The typer option of a declared parameter."""
    if p.choices is not None:
        kind = _choice_type(p)
        default = kind(p.default)
    elif p.optional:  # None: the default where used (the help says which)
        kind, default = p.type | None, None
    else:
        kind, default = p.type, p.default
    return inspect.Parameter(
        p.name,
        inspect.Parameter.POSITIONAL_OR_KEYWORD,
        default=default,
        annotation=Annotated[kind, typer.Option(help=p.help_text)],
    )


def declared_options(model: ParameterSet):
    """Decorator: the command takes ``model``'s declared parameters (those with ``cli``)
    as options, after ``output`` and before its own options; the function receives them
    in ``**values`` (choices as plain strings, see :func:`plain`)."""

    def decorate(function):
        signature = inspect.signature(function, eval_str=True)
        own = [q for q in signature.parameters.values() if q.kind is not q.VAR_KEYWORD]
        declared = [_option(p) for p in model if p.cli]
        function.__signature__ = signature.replace(parameters=[own[0], *declared, *own[1:]])
        return function

    return decorate


def plain(values: dict) -> dict:
    """The options' values with the choices as their strings."""
    return {k: getattr(v, "value", v) for k, v in values.items()}


@app.command("bridge")
@declared_options(BRIDGE)
def bridge(
    output: Annotated[Path, typer.Option("-o", "--output", help="Output interfaces file (.h5).")],
    threads: Annotated[int | None, typer.Option(help="Numba threads (default: idle cores)")] = None,
    progress: Annotated[
        bool | None, typer.Option("--progress/--no-progress", help="Progress bar on stderr.")
    ] = None,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
    **values,
) -> None:
    """Brownian bridges h(y), h(0) = h(L) = 0, with harmonic, cusp or combined surface energy.

    Each sample is written as one frame holding one periodic interface of period L,
    so `spectrum` and `fit cwt` read the file too; `fit bridge` gives gamma_eff.
    """
    from interfacelab.workflows.simulate import simulate_bridge_file

    values = plain(values)
    pot, method, length = values["potential"], values["method"], values["length"]
    set_threads(threads)
    res = simulate_bridge_file(
        output, force=force, progress=progress, command_line=command_line(), **values
    )
    emit(
        res,
        as_json,
        [
            f"wrote {res['output']}: {res['samples']} {pot} bridges of length {length} "
            f"({method}), {fmt(res['wall_seconds'], 3)} s, "
            f"{fmt(res['steps_per_second'], 3)} steps/s"
        ],
    )


_RESUME_HELP = "Continue an interrupted run in OUT up to --steps."


@app.command("voronoi")
@declared_options(VORONOI)
def voronoi(
    output: Annotated[Path, typer.Option("-o", "--output", help="Output simulation file (.h5).")],
    resume: Annotated[bool, typer.Option(help=_RESUME_HELP)] = False,
    threads: Annotated[int | None, typer.Option(help="Numba threads (default: idle cores)")] = None,
    progress: Annotated[
        bool | None, typer.Option("--progress/--no-progress", help="Progress bar on stderr.")
    ] = None,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
    **values,
) -> None:
    """The periodic Voronoi model of a two-population sheet (paper eq. 1), frames streamed to OUT.

    Cells are the Voronoi cells of their centres; two types in strips of width L/2.
    Ctrl-C or SIGTERM stop cleanly: every frame written is kept; --resume continues.
    """
    from interfacelab.workflows.simulate import simulate_voronoi_file

    values = plain(values)
    set_threads(threads)
    res = simulate_voronoi_file(
        output,
        resume=resume,
        force=force,
        progress=progress,
        command_line=command_line(),
        on_warning=stderr_warning,
        **values,
    )
    emit(
        res,
        as_json,
        [
            f"wrote {res['output']}: {res['frames']} frames, {res['n_cells']} cells, "
            f"step {res['steps']} ({res['dynamics']}, tension {res['tension_convention']})",
            f"{fmt(res['cell_steps_per_second'], 3)} cell-steps/s, {res['flips']} flips, "
            f"{res['rebuilds']} rebuilds, {fmt(res['wall_seconds'], 3)} s",
            *_hmc_lines(res),
        ],
    )


def _hmc_lines(res: dict) -> list[str]:
    """The step and acceptance of an HMC run (and its tuning), one line each."""
    if res.get("dynamics") != "hmc":
        return []
    acc = res["acceptance"]
    lines = [
        f"hmc: dt {fmt(res['hmc_dt'], 4)}, {res['trajectories']} trajectories, acceptance "
        + (f"{acc:.3f}" if acc is not None else "-")
    ]
    tune = res.get("hmc_tuning")
    if tune and tune["trajectories"]:
        lines.append(
            f"hmc tuning: dt {fmt(tune['dt_start'], 4)} -> {fmt(tune['dt'], 4)} over "
            f"{tune['trajectories']} trajectories (acceptance {tune['acceptance']:.3f})"
        )
    return lines


@app.command("vertex")
@declared_options(VERTEX)
def vertex(
    output: Annotated[Path, typer.Option("-o", "--output", help="Output simulation file (.h5).")],
    resume: Annotated[bool, typer.Option(help=_RESUME_HELP)] = False,
    threads: Annotated[int | None, typer.Option(help="Numba threads (default: idle cores)")] = None,
    progress: Annotated[
        bool | None, typer.Option("--progress/--no-progress", help="Progress bar on stderr.")
    ] = None,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
    **values,
) -> None:
    """The periodic vertex model with T1 transitions (paper eq. 1), frames streamed to OUT.

    Vertices are the degrees of freedom; the initial network is the Voronoi tessellation
    of seeded random points in the two-strip geometry; gamma0 acts once per heterotypic
    edge (as cellGPU's vertex model).  Ctrl-C or SIGTERM stop cleanly; --resume continues.
    """
    from interfacelab.workflows.simulate import simulate_vertex_file

    values = plain(values)
    set_threads(threads)
    res = simulate_vertex_file(
        output,
        resume=resume,
        force=force,
        progress=progress,
        command_line=command_line(),
        on_warning=stderr_warning,
        **values,
    )
    emit(
        res,
        as_json,
        [
            f"wrote {res['output']}: {res['frames']} frames, {res['n_cells']} cells, "
            f"{res['n_vertices']} vertices, step {res['steps']} ({res['dynamics']})",
            f"{fmt(res['cell_steps_per_second'], 3)} cell-steps/s, {res['t1']} T1 transitions, "
            f"{fmt(res['wall_seconds'], 3)} s",
            *_hmc_lines(res),
        ],
    )

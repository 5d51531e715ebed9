"""``interfacelab sweep``: a grid of runs on Dask, resumable, with a manifest."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from interfacelab.cli._common import JSON_HELP, emit


def sweep(
    spec: Annotated[Path, typer.Argument(metavar="SPEC.toml", help="The sweep specification.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Output folder.")],
    scheduler: Annotated[
        str | None,
        typer.Option(
            metavar="ADDRESS",
            help="A running Dask scheduler (tcp://host:8786), e.g. from dask-jobqueue on "
            "SLURM/PBS; default a local cluster.",
        ),
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(help="Workers of the local cluster (default: one per core)."),
    ] = None,
    retries: Annotated[int, typer.Option(help="Retries of a run that failed.")] = 2,
    progress: Annotated[
        bool | None, typer.Option("--progress/--no-progress", help="Progress on stderr.")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Run every run of SPEC.toml (one Dask task each) into a folder, with a manifest.

    Re-running the same spec skips finished runs and resumes interrupted ones from their
    checkpoints; a task whose worker died is retried and resumes too. Failed runs are
    listed with their parameters, and the exit code is 1 if any failed.
    """
    from interfacelab.errors import InputError
    from interfacelab.sweep.runner import run_sweep
    from interfacelab.sweep.spec import load_spec

    if scheduler is not None and workers is not None:
        raise InputError("give --scheduler or --workers, not both", option="workers")
    if workers is not None and workers < 1:
        raise InputError(f"--workers must be >= 1; got {workers}", option="workers")
    if retries < 0:
        raise InputError(f"--retries must be >= 0; got {retries}", option="retries")
    s = load_spec(spec)
    res = run_sweep(
        s, output, scheduler=scheduler, workers=workers, retries=retries, progress=progress
    )
    lines = [
        f"sweep {s.name} ({s.model}): {res['runs']} runs, {res['done']} done now, "
        f"{res['skipped']} already done, {len(res['failed'])} failed; "
        f"{res['wall_seconds']:.1f} s; manifest {res['manifest']}"
    ]
    for f in res["failed"]:
        lines.append(f"  failed: {f['id']} {f['params']} seed {f['seed']}: {f['error']}")
    emit(res, as_json, lines)
    if res["failed"]:
        raise typer.Exit(code=1)

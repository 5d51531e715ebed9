"""``interfacelab sweep``: a grid of runs on Dask, resumable, with a manifest."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from interfacelab.cli._common import JSON_HELP, emit

#: The most worker processes of the local cluster.
MAX_WORKERS = 1024
#: The most retries of a failed run.
MAX_RETRIES = 100


def _interrupted(output: Path) -> None:
    """One line saying how far the sweep got; exit code 130 (as for Ctrl-C)."""
    import json
    import sys

    from interfacelab.io.sweep_manifest import MANIFEST

    text = "interrupted; no run was started, nothing was written"
    try:
        runs = json.loads((output / MANIFEST).read_text())["runs"]
        n_done = sum(r.get("status") == "done" for r in runs)
        text = (
            f"interrupted; {n_done} of {len(runs)} runs done and kept in {output}; "
            "run the same command again to resume"
        )
    except (OSError, ValueError, KeyError, TypeError):
        pass
    sys.stderr.write(f"interfacelab: error: {text}\n")
    sys.stderr.flush()
    raise SystemExit(130)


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
    extend: Annotated[
        bool,
        typer.Option(
            "--extend",
            help="Lengthen the runs of the sweep in -o: SPEC.toml may differ from its spec "
            "only in `steps`, none shorter; each longer run is resumed from its last frame "
            "with its seed, and its interfaces and spectrum are made again.",
        ),
    ] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Run every run of SPEC.toml (one Dask task each) into a folder, with a manifest.

    Re-running the same spec skips finished runs and resumes interrupted ones from their
    checkpoints; a task whose worker died is retried and resumes too. Failed runs are
    listed with their parameters, and the exit code is 1 if any failed.

    The whole spec is checked before a folder is made or a cluster started. The local
    cluster listens on 127.0.0.1 and speaks TLS with credentials of its own, so no other
    process can run code through it. A full disk stops the sweep (exit 2), Ctrl-C or
    SIGTERM shut the cluster down (exit 130); the same command then resumes.

    To lengthen the runs when their slowest modes are short, raise `steps` in the spec and
    run it with --extend on the same folder.
    """
    from interfacelab.errors import InputError
    from interfacelab.sweep.runner import run_sweep
    from interfacelab.sweep.spec import load_spec
    from interfacelab.validation import require_count

    if scheduler is not None and workers is not None:
        raise InputError("give --scheduler or --workers, not both", option="workers")
    if workers is not None:
        require_count("workers", workers, low=1, high=MAX_WORKERS)
    require_count("retries", retries, low=0, high=MAX_RETRIES)
    s = load_spec(spec)
    try:
        res = run_sweep(
            s,
            output,
            scheduler=scheduler,
            workers=workers,
            retries=retries,
            progress=progress,
            extend=extend,
        )
    except KeyboardInterrupt:  # Ctrl-C or SIGTERM: the cluster is shut down by now
        _interrupted(output)
    lines = [
        f"sweep {s.name} ({s.model}): {res['runs']} runs, {res['done']} done now, "
        f"{res['skipped']} already done, {len(res['failed'])} failed"
        + (f", {res['extended']} lengthened" if res["extended"] else "")
        + "; "
        f"{res['wall_seconds']:.1f} s; manifest {res['manifest']}"
    ]
    for f in res["failed"]:
        lines.append(f"  failed: {f['id']} {f['params']} seed {f['seed']}: {f['error']}")
    emit(res, as_json, lines)
    if res["failed"]:
        raise typer.Exit(code=1)

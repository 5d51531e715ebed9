"""``interfacelab extract`` and ``interfacelab export``."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from interfacelab.cli._common import FORCE_HELP, JSON_HELP, command_line, emit, fmt


class Units(StrEnum):
    cell = "cell"
    px = "px"
    um = "um"


def extract(
    inputs: Annotated[
        list[Path],
        typer.Argument(
            metavar="INPUT...",
            help="A simulation file (.h5) or traced points: CSV with header "
            "frame,interface,y,x[,time], or .npy/.npz.",
        ),
    ],
    output: Annotated[Path, typer.Option("-o", "--output", help="Output interfaces file (.h5).")],
    period: Annotated[
        float | None,
        typer.Option(help="Interfaces are periodic along y with this period L (else open)."),
    ] = None,
    units: Annotated[Units, typer.Option(help="Length unit of y and x.")] = Units.px,
    kt: Annotated[float | None, typer.Option("--kt", help="Record kT (for fit cwt's A).")] = None,
    gamma0: Annotated[
        float | None, typer.Option(help="Record the microscopic tension gamma0 (for A).")
    ] = None,
    frames: Annotated[
        str | None, typer.Option(help="Simulation frames START:STOP:STEP (default all).")
    ] = None,
    progress: Annotated[
        bool | None, typer.Option("--progress/--no-progress", help="Progress bar on stderr.")
    ] = None,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Interface polylines from simulation snapshots or traced points.

    From a Voronoi simulation: the heterotypic Voronoi edges joined into the two periodic
    interfaces of each frame, with the short-edge fraction and the erf width per frame.
    From traced points: one polyline per (frame, interface).
    """
    from interfacelab.errors import InputError
    from interfacelab.pipeline import extract_points_files, extract_snapshot_file

    h5 = [p for p in inputs if p.suffix.lower() in (".h5", ".hdf5")]
    if h5:
        if len(inputs) != 1:
            raise InputError("extract takes one simulation file at a time")
        if period is not None:
            raise InputError(
                "--period is for traced points; a simulation file knows its box", option="period"
            )
        res = extract_snapshot_file(
            inputs[0],
            output,
            frames=frames,
            force=force,
            command_line=command_line(),
            progress=progress,
        )
        emit(
            res,
            as_json,
            [
                f"wrote {res['output']}: {res['frames']} frames, {res['interfaces']} interfaces "
                f"(periodic, L = {res['period']:g}), {res['points']} points in cell; "
                f"short-edge fraction {fmt(res['short_edge_fraction_mean'], 3)}"
            ],
        )
        return
    res = extract_points_files(
        inputs,
        output,
        period=period,
        units=units.value,
        kt=kt,
        gamma0=gamma0,
        force=force,
        command_line=command_line(),
    )
    kind = f"periodic, L = {period:g}" if period is not None else "open"
    emit(
        res,
        as_json,
        [
            f"wrote {res['output']}: {res['frames']} frames, {res['interfaces']} interfaces "
            f"({kind}), {res['points']} points in {res['units']}"
        ],
    )


def export(
    input: Annotated[Path, typer.Argument(metavar="IN.h5", help="Interfaces or spectrum file.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Output CSV file.")],
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Write interfaces (frame,interface,time,y,x) or the mean spectrum (q,hk2,hk2_err) as CSV."""
    from interfacelab.pipeline import export_file

    res = export_file(input, output, force=force)
    emit(res, as_json, [f"wrote {res['output']}: {res['rows']} rows ({res['kind']})"])

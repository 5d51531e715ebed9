"""``interfacelab extract`` and ``interfacelab export``."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from interfacelab.cli._common import FORCE_HELP, JSON_HELP, command_line, emit


class Units(StrEnum):
    cell = "cell"
    px = "px"
    um = "um"


def extract(
    inputs: Annotated[
        list[Path],
        typer.Argument(
            metavar="INPUT...",
            help="Traced points: CSV with header frame,interface,y,x[,time], or .npy/.npz.",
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
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Interface polylines from traced points; one polyline per (frame, interface)."""
    from interfacelab.pipeline import extract_points_files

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

"""``interfacelab spectrum``: PCHIP interpolation + FFT of every interface."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from interfacelab.choices import DETRENDS, SPAN_MODES
from interfacelab.cli._common import FORCE_HELP, JSON_HELP, command_line, emit, fmt, warn

#: The choices of --span and --detrend (declared in :mod:`interfacelab.choices`).
SpanMode = StrEnum("SpanMode", {v: v for v in SPAN_MODES})
Detrend = StrEnum("Detrend", {v: v for v in DETRENDS})


def spectrum(
    input: Annotated[Path, typer.Argument(metavar="IN.h5", help="Interfaces file.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Output spectrum file (.h5).")],
    points: Annotated[
        int | None, typer.Option("--points", help="Samples per interface n (default round(L)).")
    ] = None,
    t_min: Annotated[float | None, typer.Option(help="Drop frames with time < T.")] = None,
    detrend: Annotated[
        Detrend | None,
        typer.Option(
            help="Detrending before the FFT (default: chord for open, none for periodic). "
            "chord subtracts the line through the profile's two ends (unbiased for open "
            "segments); linear, the least-squares line, biases open spectra high."
        ),
    ] = None,
    window: Annotated[
        float | None,
        typer.Option(
            help="Also store mean spectra over consecutive time windows of this width (for "
            "fit xi); --plot then draws them coloured by time."
        ),
    ] = None,
    span: Annotated[
        SpanMode,
        typer.Option(
            help="Open interfaces: the window sampled. auto: the one every frame covers, "
            "unless a few frames (at most a quarter) with much shorter lines would cut it "
            "(they are left out, and named); common: every frame, cut to the window all "
            "cover."
        ),
    ] = SpanMode["auto"],
    plot: Annotated[Path | None, typer.Option(help="Write the log-log spectrum as PNG.")] = None,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """|h_k|^2 versus q = 2 pi k / L for k = 1..n/2, averaged over frames and interfaces.

    Error bars account for the correlation between frames (integrated autocorrelation time
    of every mode); every mode is checked for equilibration (run long enough, no drift
    between the two halves), with warnings on stderr.
    """
    from interfacelab.workflows.spectrum import spectrum_file

    res = spectrum_file(
        input,
        output,
        n_points=points,
        t_min=t_min,
        detrend=None if detrend is None else detrend.value,
        window=window,
        span_mode=span.value,
        plot=plot,
        force=force,
        command_line=command_line(),
    )
    lines = [
        f"wrote {res['output']}: {res['n_interfaces']} interfaces, n = {res['n_points']}, "
        f"L = {fmt(res['length'])} {res['units']}, detrend {res['detrend']}",
        f"w^2 = {fmt(res['w2'])} +- {fmt(res['w2_err'], 2)}",
    ]
    tau = [t for t in res["tau_int"] if t is not None]
    if tau:
        lines.append(
            f"errors correlation-aware: tau_int {fmt(min(tau), 3)} to {fmt(max(tau), 3)} "
            f"{res['time_units']}; equilibrated: {'yes' if res['equilibrated'] else 'no'}"
        )
    if "windows" in res:
        lines.append(f"{len(res['windows']['time'])} time windows of {fmt(window)}")
    if plot is not None:
        lines.append(f"wrote {plot}")
    emit(res, as_json, lines)
    warn(res["warnings"], as_json)

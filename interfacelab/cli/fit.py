"""``interfacelab fit ...``: capillary-wave and Brownian-bridge fits with 95% CIs."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from interfacelab.cli._common import FORCE_HELP, JSON_HELP, emit, fmt, fmt_ci

app = typer.Typer(
    help="Fit models to spectra or bridges.", no_args_is_help=True, rich_markup_mode=None
)


@app.command("cwt", no_args_is_help=True)
def cwt(
    input: Annotated[
        Path, typer.Argument(metavar="IN.h5", help="Spectrum file (or interfaces file).")
    ],
    q2_max: Annotated[float, typer.Option(help="Fit the modes with q^2 < this.")] = 5.0,
    unweighted: Annotated[
        bool, typer.Option(help="Plain least squares with a residual t interval (as MATLAB fit).")
    ] = False,
    kt: Annotated[float | None, typer.Option("--kt", help="kT, if the file lacks it.")] = None,
    gamma0: Annotated[
        float | None, typer.Option(help="gamma0, if the file lacks it (gives A).")
    ] = None,
    t_min: Annotated[float | None, typer.Option(help="Use only frames with time >= T.")] = None,
    plot: Annotated[Path | None, typer.Option(help="Write the spectrum and fit as PNG.")] = None,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Fit L<|h_k|^2> = (kT/gamma_eff)/q^2 (paper eq. 4); A = gamma0/gamma_eff when known."""
    from interfacelab.pipeline import fit_cwt_file

    res = fit_cwt_file(
        input,
        q2_max=q2_max,
        weighted=not unweighted,
        kt=kt,
        gamma0=gamma0,
        t_min=t_min,
        plot=plot,
        force=force,
    )
    how = "weighted" if res["weighted"] else "unweighted"
    lines = [
        f"kT/gamma_eff = {fmt(res['kt_over_gamma_eff'])}  95% CI "
        f"{fmt_ci(res['kt_over_gamma_eff_ci'])}  ({res['n_modes']} modes with q^2 < "
        f"{fmt(res['q2_max'])}, {how}, {res['n_interfaces']} interfaces)"
    ]
    if res.get("A") is not None:
        lines.append(f"A = gamma0/gamma_eff = {fmt(res['A'])}  95% CI {fmt_ci(res['A_ci'])}")
    if plot is not None:
        lines.append(f"wrote {plot}")
    emit(res, as_json, lines)


@app.command("bridge", no_args_is_help=True)
def bridge(
    input: Annotated[Path, typer.Argument(metavar="IN.h5", help="Output of simulate bridge.")],
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """gamma_eff = kT L / (3 <Var>) of Brownian bridges, with the exact and the paper's value."""
    from interfacelab.pipeline import fit_bridge_file

    res = fit_bridge_file(input)
    lines = [
        f"gamma_eff = {fmt(res['gamma_eff'])}  95% CI {fmt_ci(res['gamma_eff_ci'])}  "
        f"({res['n_samples']} bridges, L = {res['length']}, {res['potential']})",
        f"exact equilibrium prediction {fmt(res['prediction'])}; "
        f"paper's approximation {fmt(res['prediction_paper'])}",
    ]
    emit(res, as_json, lines)

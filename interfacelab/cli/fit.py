"""``interfacelab fit ...``: capillary-wave and Brownian-bridge fits with 95% CIs."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from interfacelab.cli._common import (
    FORCE_HELP,
    JSON_HELP,
    emit,
    fit_verdicts,
    fit_window,
    fmt,
    fmt_ci,
    warn,
)

app = typer.Typer(
    help="Fit models to spectra or bridges.", no_args_is_help=True, rich_markup_mode=None
)


@app.command("cwt", no_args_is_help=True)
def cwt(
    inputs: Annotated[
        list[Path],
        typer.Argument(
            metavar="IN.h5...",
            help="Spectrum file(s) (or interfaces files); several give a joint fit of their "
            "rescaled spectra and, with --plot, their collapse.",
        ),
    ],
    q2_max: Annotated[
        float | None,
        typer.Option(
            help="Fit the modes with q^2 < this (default: from the file's units and "
            "resolution; q^2 < 5 in cell units, for images wavelengths from the blur limit "
            "up to the span)."
        ),
    ] = None,
    q_range: Annotated[
        str | None,
        typer.Option(
            metavar="QMIN,QMAX",
            help="Fit only QMIN <= q <= QMAX (overrides --q2-max): A at small or large scales.",
        ),
    ] = None,
    unweighted: Annotated[
        bool, typer.Option(help="Plain least squares with a residual t interval (as MATLAB fit).")
    ] = False,
    naive_errors: Annotated[
        bool,
        typer.Option(
            help="Weight by errors that treat frames as independent (default: the "
            "correlation-aware errors of the spectrum)."
        ),
    ] = False,
    kt: Annotated[float | None, typer.Option("--kt", help="kT, if the file lacks it.")] = None,
    gamma0: Annotated[
        float | None, typer.Option(help="gamma0, if the file lacks it (gives A).")
    ] = None,
    t_min: Annotated[float | None, typer.Option(help="Use only frames with time >= T.")] = None,
    plot: Annotated[Path | None, typer.Option(help="Write the spectrum and fit as PNG.")] = None,
    bracket: Annotated[
        Path | None,
        typer.Option(
            metavar="OTHER.h5",
            help="Also fit OTHER (the same system started from the other side, "
            "simulate --initial-roughness) over this window and say whether the two agree.",
        ),
    ] = None,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Fit L<|h_k|^2> = (kT/gamma_eff)/q^2 (paper eq. 4); A = gamma0/gamma_eff when known.

    Reports whether the fitted modes look equilibrated, from which time the run looks
    stationary, and which modes dominate the fit.
    """
    from interfacelab.cli.parsing import parse_q_range
    from interfacelab.workflows.fit import fit_cwt_file

    res = fit_cwt_file(
        inputs if len(inputs) > 1 else inputs[0],
        q2_max=q2_max,
        q_range=parse_q_range(q_range),
        weighted=not unweighted,
        naive_errors=naive_errors,
        kt=kt,
        gamma0=gamma0,
        t_min=t_min,
        plot=plot,
        force=force,
        bracket=bracket,
    )
    how = "weighted" if res["weighted"] else "unweighted"
    lines = []
    for r in res.get("files", []):
        a = f", A = {fmt(r['A'])} {fmt_ci(r['A_ci'])}" if r.get("A") is not None else ""
        lines.append(
            f"  {r['input']}: kT/gamma_eff = {fmt(r['kt_over_gamma_eff'])} "
            f"{fmt_ci(r['kt_over_gamma_eff_ci'])}{a} ({r['n_modes']} modes, "
            f"{fit_window(r)})"
        )
        lines.append(f"    {fit_verdicts(r)}")
    what = "joint: " if "files" in res else ""
    if res.get("joint") is False:
        emit(res, as_json, lines)
        _warn_all(res, as_json)
        return
    if "files" in res and res.get("rescaled"):
        lines.append(
            f"{what}A = gamma0/gamma_eff = {fmt(res['A'])}  95% CI {fmt_ci(res['A_ci'])}  "
            f"({res['n_modes']} modes, {how}, {len(res['files'])} files)"
        )
    else:
        lines.append(
            f"{what}kT/gamma_eff = {fmt(res['kt_over_gamma_eff'])}  95% CI "
            f"{fmt_ci(res['kt_over_gamma_eff_ci'])}  ({res['n_modes']} modes, {how}, "
            f"{res['n_interfaces']} interfaces)"
        )
        if res.get("A") is not None:
            lines.append(f"A = gamma0/gamma_eff = {fmt(res['A'])}  95% CI {fmt_ci(res['A_ci'])}")
    lines.append(fit_verdicts(res))
    lines.append(f"window: {fit_window(res)}; {res['range_rule']}")
    dom = ", ".join(
        f"q = {fmt(d['q'], 3)} ({100 * d['share']:.0f}%)" for d in res["dominant_modes"]
    )
    lines.append(f"modes dominating the fit: {dom}")
    if "bracket" in res:
        lines.append(f"bracket: {res['bracket']['verdict']}")
    if plot is not None:
        lines.append(f"wrote {plot}")
    emit(res, as_json, lines)
    _warn_all(res, as_json)
    if "bracket" in res:
        warn(res["bracket"]["warnings"], as_json, prefix="bracket: ")


def _warn_all(res: dict, as_json: bool) -> None:
    """The result's warnings, then each file's (of a joint fit) prefixed by its name."""
    warn(res["warnings"], as_json)
    for r in res.get("files", []):
        warn(r.get("warnings", []), as_json, prefix=f"{r['input']}: ")


@app.command("bridge", no_args_is_help=True)
def bridge(
    input: Annotated[Path, typer.Argument(metavar="IN.h5", help="Output of simulate bridge.")],
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """gamma_eff = kT L / (3 <Var>) of Brownian bridges, with the exact and the paper's value."""
    from interfacelab.workflows.fit import fit_bridge_file

    res = fit_bridge_file(input)
    lines = [
        f"gamma_eff = {fmt(res['gamma_eff'])}  95% CI {fmt_ci(res['gamma_eff_ci'])}  "
        f"({res['n_samples']} bridges, L = {res['length']}, {res['potential']})",
        f"exact equilibrium prediction {fmt(res['prediction'])}; "
        f"paper's approximation {fmt(res['prediction_paper'])}",
    ]
    emit(res, as_json, lines)
    warn(res.get("warnings", []), as_json)


@app.command("xi", no_args_is_help=True)
def xi(
    input: Annotated[
        Path, typer.Argument(metavar="IN.h5", help="Spectrum file made with spectrum --window.")
    ],
    q_range: Annotated[
        str | None, typer.Option(metavar="QMIN,QMAX", help="Modes fitted in each window.")
    ] = None,
    t_range: Annotated[
        str | None,
        typer.Option(metavar="TMIN,TMAX", help="Windows used for the power law xi = B t^alpha."),
    ] = None,
    kt: Annotated[float | None, typer.Option("--kt", help="kT, if the file lacks it.")] = None,
    gamma0: Annotated[float | None, typer.Option(help="gamma0, if the file lacks it.")] = None,
    plot: Annotated[
        Path | None, typer.Option(help="Write a window's fit and xi(t) as PNG (paper Fig. 4).")
    ] = None,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Approach to equilibrium: A/(q^2 + xi^-2) per time window, then xi(t) = B t^alpha.

    Also the time at which xi reaches L/2pi: equilibrium needs xi >> L/2pi (paper Sec. 3).
    """
    from interfacelab.cli.parsing import parse_q_range, parse_range
    from interfacelab.workflows.fit import fit_xi_file

    res = fit_xi_file(
        input,
        q_range=parse_q_range(q_range),
        t_range=parse_range(t_range, "t_range"),
        kt=kt, gamma0=gamma0, plot=plot, force=force
    )
    tu = res["time_units"]
    lines = []
    for w in res["windows"]:
        lines.append(
            f"  t = {fmt(w['time'])} {tu}: xi = {fmt(w['xi'])} {fmt_ci(w['xi_ci'])}, "
            f"A = {fmt(w['A'])} {fmt_ci(w['A_ci'])}, chi2_red = {fmt(w['chi2_reduced'], 3)}"
            + ("" if w["message"] == "ok" else " (see warnings)")
        )
    if res["alpha"] is not None:
        lines.append(
            f"xi = B t^alpha: alpha = {fmt(res['alpha'])}  95% CI {fmt_ci(res['alpha_ci'])}, "
            f"B = {fmt(res['B'])}  95% CI {fmt_ci(res['B_ci'])}"
        )
        lines.append(
            f"xi reaches L/2pi = {fmt(res['xi_target'])} at t = {fmt(res['t_equilibrium'])} "
            f"{tu}  95% CI {fmt_ci(res['t_equilibrium_ci'])} (equilibrium needs xi >> L/2pi)"
        )
    lines.append(f"window: {res['range_rule']}")
    if plot is not None:
        lines.append(f"wrote {plot}")
    emit(res, as_json, lines)
    warn(res["warnings"], as_json)


@app.command("sharpening", no_args_is_help=True)
def sharpening(
    inputs: Annotated[
        list[Path],
        typer.Argument(
            metavar="IN.h5...", help="Spectrum files at different gamma0/kT (with kT, gamma0)."
        ),
    ],
    q_range: Annotated[
        str | None,
        typer.Option(
            metavar="QMIN,QMAX",
            help="q window of A = gamma0/gamma_eff (default 2,3.1: single-cell wavelengths, "
            "the paper's Fig. 5 inset).",
        ),
    ] = None,
    naive_errors: Annotated[
        bool, typer.Option(help="Errors that treat frames as independent.")
    ] = False,
    t_min: Annotated[float | None, typer.Option(help="Use only frames with time >= T.")] = None,
    plot: Annotated[
        Path | None, typer.Option(help="Write A vs gamma0/kT with the fit as PNG.")
    ] = None,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Sharpening factor A = gamma0/gamma_eff vs gamma0/kT, fitted with 1/(B1^2 gamma0/kT + B2)."""
    from interfacelab.cli.parsing import parse_q_range
    from interfacelab.workflows.fit import fit_sharpening_file

    res = fit_sharpening_file(
        inputs,
        q_range=parse_q_range(q_range),
        naive_errors=naive_errors,
        t_min=t_min,
        plot=plot,
        force=force,
    )
    lines = [
        f"  gamma0/kT = {fmt(r['gamma0_over_kt'])}: A = {fmt(r['A'])} {fmt_ci(r['A_ci'])}"
        for r in res["files"]
    ]
    lines.append(
        f"A = 1/(B1^2 gamma0/kT + B2): B1 = {fmt(res['B1'])}  95% CI {fmt_ci(res['B1_ci'])}, "
        f"B2 = {fmt(res['B2'])}  95% CI {fmt_ci(res['B2_ci'])}"
    )
    lines.append(
        f"verdicts: chi2_red = {fmt(res['chi2_reduced'], 3)} over {res['n_points']} points"
        + "".join(
            f"; {r['input']} NOT equilibrated" for r in res["files"] if r["equilibrated"] is False
        )
    )
    if plot is not None:
        lines.append(f"wrote {plot}")
    emit(res, as_json, lines)
    warn(res.get("warnings", []), as_json)

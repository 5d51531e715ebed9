"""Helpers shared by the command modules: output and option types.

Kept free of numpy and numba so that ``interfacelab --help`` stays fast.
"""

from __future__ import annotations

import json
import math
import shlex
import sys
from typing import Any

import typer

from interfacelab._json import jsonable  # noqa: F401 (re-exported for the commands)

#: The command line being run, set by the top-level group before dispatch.
COMMAND_LINE: str | None = None


def command_line() -> str:
    """The command line as typed, for provenance."""
    if COMMAND_LINE is not None:
        return COMMAND_LINE
    return shlex.join(["interfacelab", *sys.argv[1:]])


def emit(result: dict, as_json: bool, lines: list[str]) -> None:
    """Print ``result`` as one JSON object (``--json``) or ``lines`` for people."""
    if as_json:
        sys.stdout.write(json.dumps(jsonable(result)) + "\n")
    else:
        for line in lines:
            typer.echo(line)


def warn(lines, as_json: bool, limit: int = 20, prefix: str = "") -> None:
    """Warnings on stderr, one line each (also in the JSON result; not repeated there).

    Beyond ``limit`` lines, one more line says how many were left out.
    """
    if as_json:
        return
    lines = list(lines)
    if lines:
        sys.stdout.flush()  # the result's lines first, where both streams meet
    for w in lines[:limit]:
        sys.stderr.write(f"warning: {prefix}{w}\n")
    if len(lines) > limit:
        sys.stderr.write(
            f"warning: {prefix}... and {len(lines) - limit} more (--json lists them all)\n"
        )


def stderr_warning(line: str) -> None:
    """Print one warning line on stderr at once (for long runs; JSON mode too)."""
    sys.stdout.flush()
    sys.stderr.write(f"warning: {line}\n")
    sys.stderr.flush()


def fit_verdicts(res: dict) -> str:
    """One line qualifying a CWT fit: chi2_reduced and its p-value, a mode holding more than
    half of the information, the mode verdicts in the window and whether it is equilibrated."""
    from interfacelab.analysis.fit_cwt import CHI2_P_WARN, DOMINANT_SHARE  # after the fit

    parts = []
    chi2 = res.get("chi2_reduced")
    if chi2 is not None:
        p = res.get("chi2_p_value")
        poor = " POOR" if p is not None and p < CHI2_P_WARN else ""
        parts.append(f"chi2_red = {fmt(chi2, 3)} (p = {fmt(p, 2)}){poor}")
    dom = res.get("dominant_modes") or []
    if dom and dom[0]["share"] > DOMINANT_SHARE:
        top = dom[0]
        parts.append(f"ONE MODE DOMINATES (q = {fmt(top['q'], 3)}, {100 * top['share']:.0f}%)")
    counts = res.get("verdict_counts") or {}
    if counts:
        names = {"-": "not judged"}
        parts.append(
            "modes: " + ", ".join(f"{n} {names.get(v, v)}" for v, n in counts.items())
        )
    eq = res.get("equilibrated")
    parts.append(
        {True: "equilibrated", False: "NOT equilibrated", None: "equilibration not judged"}[eq]
    )
    return "verdicts: " + "; ".join(parts)


def fit_window(res: dict) -> str:
    """The fit window of a CWT fit result in q and in wavelength, with the rule that set it."""
    qr = res.get("q_range")
    wl = res.get("wavelength_range")
    if not qr:
        return f"q^2 < {fmt(res.get('q2_max'))}"
    text = f"{fmt(qr[0])} <= q <= {fmt(qr[1])}"
    units = f" {res['units']}" if res.get("units") else ""
    fq, fwl = res.get("fitted_q_range"), res.get("fitted_wavelength_range")
    if fq and fwl:
        text += (
            f", fitted modes q = {fmt(fq[0])} to {fmt(fq[1])}, "
            f"wavelengths {fmt(fwl[0])} to {fmt(fwl[1])}{units}"
        )
    elif wl:
        text += f", wavelengths {fmt(wl[0])} to {fmt(wl[1])}{units}"
    return text


def fmt(x: Any, digits: int = 4) -> str:
    """A number with ``digits`` significant digits, or "n/a"."""
    if x is None:
        return "n/a"
    try:
        v = float(x)
    except (TypeError, ValueError):
        return str(x)
    return f"{v:.{digits}g}" if math.isfinite(v) else "n/a"


def fmt_ci(ci) -> str:
    if ci is None:
        return "n/a"
    return f"[{fmt(ci[0])}, {fmt(ci[1])}]"


def set_threads(threads: int | None) -> None:
    """Use ``threads`` Numba threads (None: the default of :mod:`interfacelab.threads`)."""
    import numba

    from interfacelab.threads import configure_threading, resolve_threads

    n = resolve_threads(threads)
    configure_threading()
    numba.set_num_threads(n)


JSON_HELP = "Print one JSON object on stdout (logs and progress go to stderr)."
FORCE_HELP = "Overwrite existing outputs."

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


def warn(lines, as_json: bool, limit: int = 20) -> None:
    """Warnings on stderr, one line each (also in the JSON result; not repeated there)."""
    if as_json:
        return
    for w in list(lines)[:limit]:
        sys.stderr.write(f"warning: {w}\n")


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
    """Use ``threads`` Numba threads (None: all cores)."""
    if threads is None:
        return
    import numba

    from interfacelab.errors import InputError

    if threads < 1 or threads > numba.config.NUMBA_NUM_THREADS:
        raise InputError(
            f"--threads must lie in 1..{numba.config.NUMBA_NUM_THREADS}; got {threads}",
            option="threads",
        )
    numba.set_num_threads(threads)


JSON_HELP = "Print one JSON object on stdout (logs and progress go to stderr)."
FORCE_HELP = "Overwrite existing outputs."

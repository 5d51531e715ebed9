"""The ``interfacelab`` command: a thin typer layer over :mod:`interfacelab.workflows`.

Errors a user can cause end as one line on stderr and exit code 2; anything
unexpected as one line and exit code 1 (``INTERFACELAB_DEBUG=1`` shows the
traceback).  This module imports neither numpy, numba nor OpenCV: the command
modules import the library inside their bodies.
"""

from __future__ import annotations

import os
import shlex
import sys
from typing import Annotated

import typer
from typer.core import TyperGroup

try:  # recent typer releases carry their own copy of click
    from typer._click import exceptions as click
except ImportError:  # pragma: no cover - older typer uses click itself
    from click import exceptions as click

from interfacelab import signals
from interfacelab._version import __version__
from interfacelab.cli import _common
from interfacelab.cli import extract as _extract
from interfacelab.cli import fit as _fit
from interfacelab.cli import info as _info
from interfacelab.cli import pipeline_command as _pipeline
from interfacelab.cli import simulate as _simulate
from interfacelab.cli import spectrum as _spectrum
from interfacelab.cli import sweep as _sweep
from interfacelab.errors import InterfacelabError
from interfacelab.signals import (
    RECEIVED,
    WRITTEN,
    ignore_stops,
    interrupted_message,
    quiet_unraisable,
    stop_on_signals,
)


def _fail(prefix: str, message: str, code: int) -> None:
    ignore_stops()  # the command is ending: a second Ctrl-C must not cut its report short
    one_line = " ".join(str(message).split())
    sys.stderr.write(f"{prefix}: error: {one_line}\n")
    sys.stderr.flush()
    trajectory = sys.modules.get("interfacelab.io.trajectory")
    abandoned = trajectory is not None and trajectory.ABANDONED
    if signals.AS_COMMAND and (code == 130 or RECEIVED or abandoned):
        # Interrupted: the outputs are already cleaned up, and Python may turn an interrupt
        # that was caught (inside an import) into death by SIGINT (exit status -2).
        # A file whose writes failed: the HDF5 library would crash freeing it at exit.
        sys.stdout.flush()
        os._exit(code)
    sys.exit(code)


class _Group(TyperGroup):
    """Top-level group that turns every error into one line on stderr."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        prog = prog_name or "interfacelab"
        stop_on_signals()
        quiet_unraisable()
        argv = list(sys.argv[1:] if args is None else args)
        _common.COMMAND_LINE = shlex.join(["interfacelab", *map(str, argv)])
        WRITTEN.clear()
        try:
            rv = super().main(
                args=args,
                prog_name=prog,
                complete_var=complete_var,
                standalone_mode=False,
                **extra,
            )
        except click.NoArgsIsHelpError as e:
            typer.echo(e.ctx.get_help() if e.ctx else str(e))
            sys.exit(0)
        except click.UsageError as e:
            where = e.ctx.command_path if e.ctx is not None else prog
            _fail(where, e.format_message(), 2)
        except typer.Abort:
            _fail(prog, "aborted", 130)
        except InterfacelabError as e:
            _fail(prog, str(e), 2)
        except KeyboardInterrupt:
            _fail(prog, interrupted_message(), 130)
        except click.ClickException as e:
            _fail(prog, e.format_message(), e.exit_code)
        except PermissionError as e:
            where = f"{e.filename}: " if e.filename else ""
            _fail(prog, f"{where}permission denied", 2)
        except MemoryError:
            _fail(prog, "out of memory; use smaller inputs or options", 2)
        except OSError as e:
            from interfacelab.limits import disk_full_message, is_disk_full

            if not is_disk_full(e):
                _internal(prog, e)
            _fail(prog, disk_full_message(e.filename or "."), 2)
        except Exception as e:  # noqa: BLE001 - the last line of defence
            _internal(prog, e)
        if rv == 130:  # typer turns KeyboardInterrupt into exit code 130, silently
            _fail(prog, interrupted_message(), 130)
        ignore_stops()  # finished: a stop signal now would only kill the exit itself
        sys.exit(rv if isinstance(rv, int) else 0)


def _after_a_stop(e: BaseException) -> bool:
    """Whether error ``e`` is a stop signal in disguise.

    A library may swallow the KeyboardInterrupt a stop signal raised and fail in its own
    words instead (numba's import turns it into ``ImportError``): the error then carries
    the interrupt in its chain, or, in the ``interfacelab`` process itself, a stop signal
    has been recorded.
    """
    seen: set[int] = set()
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            return True
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return bool(signals.AS_COMMAND and RECEIVED)


def _internal(prog: str, e: BaseException) -> None:
    """A real bug: one line asking for a report (the traceback with INTERFACELAB_DEBUG=1).

    An error that a stop signal caused is reported as the interruption it is.
    """
    if _after_a_stop(e):
        _fail(prog, interrupted_message(), 130)
    if os.environ.get("INTERFACELAB_DEBUG"):
        raise e
    _fail(
        prog,
        f"internal error: {type(e).__name__}: {e} "
        "(please report it; INTERFACELAB_DEBUG=1 shows the traceback)",
        1,
    )


app = typer.Typer(
    cls=_Group,
    name="interfacelab",
    help="Interfacial fluctuations of two-population cell sheets: "
    "simulate, extract, spectrum, fit.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"interfacelab {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
) -> None:
    """Interfacial fluctuations of two-population cell sheets.

    Workflow: simulate (or trace) -> extract -> spectrum -> fit.  Every command
    that computes something takes --json.  See docs/ for the physics conventions.
    """


app.add_typer(_simulate.app, name="simulate")
app.command("extract", no_args_is_help=True)(_extract.extract)
app.command("export", no_args_is_help=True)(_extract.export)
app.command("spectrum", no_args_is_help=True)(_spectrum.spectrum)
app.add_typer(_fit.app, name="fit")
app.command("info", no_args_is_help=True)(_info.info)
app.command("pipeline")(_pipeline.pipeline)
app.command("sweep", no_args_is_help=True)(_sweep.sweep)


def run() -> None:
    """Console-script entry point."""
    command = typer.main.get_command(app)
    command.main(prog_name="interfacelab")

"""The console-script entry point: stop signals are handled before anything is imported.

SIGTERM and SIGHUP stop a command as Ctrl-C does, and an interrupt that arrives while
the command-line layer is still being imported ends in the same one line as one that
arrives later, never in a traceback.
"""

from __future__ import annotations

import sys

from interfacelab import signals
from interfacelab.signals import (
    ignore_stops,
    interrupted_message,
    quiet_unraisable,
    stop_on_signals,
)


def run() -> None:
    """Run the ``interfacelab`` command."""
    signals.AS_COMMAND = True
    stop_on_signals()
    quiet_unraisable()
    try:
        from interfacelab.cli.main import run as main

        main()
    except KeyboardInterrupt:  # before the command's handlers took over, or in its error report
        import os

        ignore_stops()
        sys.stderr.write(f"interfacelab: error: {interrupted_message()}\n")
        sys.stderr.flush()
        os._exit(130)  # not sys.exit: Python may turn an interrupt caught into death by SIGINT

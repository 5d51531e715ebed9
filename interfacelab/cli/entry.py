"""The console-script entry point: stop signals are handled before anything is imported.

SIGTERM and SIGHUP stop a command as Ctrl-C does, and an interrupt that arrives while
the command-line layer is still being imported ends in the same one line as one that
arrives later, never in a traceback.
"""

from __future__ import annotations

import signal
import sys

INTERRUPTED = "interfacelab: error: interrupted; no output was written\n"


def _raise_interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


def stop_on_signals() -> None:
    """SIGTERM and SIGHUP raise KeyboardInterrupt (unless the caller chose to ignore them)."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        return
    for name in ("SIGTERM", "SIGHUP"):
        sig = getattr(signal, name, None)
        if sig is not None and signal.getsignal(sig) in (signal.SIG_DFL, None):
            signal.signal(sig, _raise_interrupt)


def run() -> None:
    """Run the ``interfacelab`` command."""
    stop_on_signals()
    try:
        from interfacelab.cli.main import run as main

        main()
    except KeyboardInterrupt:  # before the command's own handlers took over
        sys.stderr.write(INTERRUPTED)
        sys.exit(130)

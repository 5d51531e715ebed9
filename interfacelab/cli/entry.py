"""The console-script entry point: stop signals are handled before anything is imported.

SIGTERM and SIGHUP stop a command as Ctrl-C does, and an interrupt that arrives while
the command-line layer is still being imported ends in the same one line as one that
arrives later, never in a traceback.
"""

from __future__ import annotations

import signal
import sys

from interfacelab.signals import PROCESS_STOPS, RECEIVED

INTERRUPTED = "interfacelab: error: interrupted; no output was written\n"

#: Whether this process is the ``interfacelab`` command (not the CLI called in-process):
#: only then may an interrupted command end with ``os._exit``.
AS_COMMAND = False


def _raise_interrupt(signum, frame) -> None:
    RECEIVED.append(signum)
    PROCESS_STOPS.append(signum)
    raise KeyboardInterrupt


def stop_on_signals() -> None:
    """SIGINT, SIGTERM and SIGHUP raise KeyboardInterrupt (unless the caller chose to ignore
    them), and are recorded in :data:`interfacelab.signals.RECEIVED`."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        return
    for name in ("SIGINT", "SIGTERM", "SIGHUP"):
        sig = getattr(signal, name, None)
        if sig is None:
            continue
        current = signal.getsignal(sig)
        if current in (signal.SIG_DFL, None, signal.default_int_handler):
            signal.signal(sig, _raise_interrupt)


def quiet_unraisable() -> None:
    """Two kinds of "Exception ignored in ..." reports are not shown (idempotent).

    * a KeyboardInterrupt raised by a stop signal inside a finalizer: the signal is
      recorded in :data:`interfacelab.signals.RECEIVED` and the command stops anyway;
    * the errors h5py reports while freeing the objects of a file whose writes failed
      (a full disk, already reported in one line).

    Every other one is shown as usual.
    """
    if getattr(sys.unraisablehook, "_interfacelab", False):
        return
    default = sys.unraisablehook

    def hook(unraisable) -> None:
        if unraisable.exc_type is not None and issubclass(unraisable.exc_type, KeyboardInterrupt):
            return
        where = repr(getattr(unraisable, "object", ""))
        if "h5py" in where and "dealloc" in where:
            return
        default(unraisable)

    hook._interfacelab = True
    sys.unraisablehook = hook


def run() -> None:
    """Run the ``interfacelab`` command."""
    global AS_COMMAND
    AS_COMMAND = True
    stop_on_signals()
    quiet_unraisable()
    try:
        from interfacelab.cli.main import run as main

        main()
    except KeyboardInterrupt:  # before the command's own handlers took over
        import os

        sys.stderr.write(INTERRUPTED)
        sys.stderr.flush()
        os._exit(130)  # not sys.exit: Python may turn an interrupt caught into death by SIGINT

"""SIGTERM and Ctrl-C as a clean stop, never in the middle of a write.

:class:`StopSignals` turns SIGTERM, SIGINT and SIGHUP into :class:`KeyboardInterrupt`
for the duration of a command, so that ``finally`` blocks run and files are closed.  A
signal that arrives inside :meth:`StopSignals.deferred` (a frame and its checkpoint
being written) is held until the block ends.  Handlers can only be installed from the
main thread; elsewhere (a Dask worker's thread pool) the class does nothing.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading

#: Whether this process is the ``interfacelab`` command (not the CLI called in-process):
#: only then may an interrupted command end with ``os._exit``.
AS_COMMAND = False

#: Stop signals this process has received (any handler of interfacelab's records them).
RECEIVED: list[int] = []
#: Stop signals the command's process-wide handler turned into KeyboardInterrupt
#: (``interfacelab.cli.entry``).  Library code may swallow such an interrupt (an import,
#: a compiler), so :class:`StopSignals` also stops on any recorded here.
PROCESS_STOPS: list[int] = []

#: Outputs this command has already renamed into place (:func:`note_written`): an
#: interrupt that comes after them must not say that nothing was written.
WRITTEN: list[str] = []

_SIGNALS = tuple(
    s for s in (getattr(signal, n, None) for n in ("SIGTERM", "SIGINT", "SIGHUP")) if s
)


class StopSignals:
    """Context manager: stop signals raise KeyboardInterrupt, except in deferred blocks."""

    def __init__(self) -> None:
        self.received: int | None = None
        self._depth = 0
        self._pending = False
        self._old: dict = {}

    def _handle(self, signum, frame) -> None:
        self.received = signum
        RECEIVED.append(signum)
        if self._depth > 0:
            self._pending = True
            return
        raise KeyboardInterrupt

    def __enter__(self) -> StopSignals:
        if threading.current_thread() is threading.main_thread():
            for s in _SIGNALS:
                with contextlib.suppress(ValueError, OSError):
                    self._old[s] = signal.signal(s, self._handle)
        if PROCESS_STOPS:  # a stop that came before and was swallowed on the way
            self.received = PROCESS_STOPS[-1]
        return self

    def __exit__(self, *exc) -> None:
        for s, h in self._old.items():
            with contextlib.suppress(ValueError, OSError, TypeError):
                signal.signal(s, h)
        self._old = {}

    @contextlib.contextmanager
    def deferred(self):
        """Hold stop signals back until the block ends (then raise KeyboardInterrupt)."""
        self._depth += 1
        try:
            yield
        finally:
            self._depth -= 1
        if self._depth == 0 and self._pending:
            self._pending = False
            raise KeyboardInterrupt

    def check(self) -> None:
        """Raise KeyboardInterrupt if a stop signal arrived and was held back."""
        if self._depth == 0 and (self._pending or self.received is not None):
            self._pending = False
            raise KeyboardInterrupt


def _raise_interrupt(signum, frame) -> None:
    RECEIVED.append(signum)
    PROCESS_STOPS.append(signum)
    raise KeyboardInterrupt


def stop_on_signals() -> None:
    """SIGINT, SIGTERM and SIGHUP raise KeyboardInterrupt (unless the caller chose to ignore
    them), and are recorded in :data:`RECEIVED`."""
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
    """Three kinds of "Exception ignored in ..." reports are not shown (idempotent).

    * a KeyboardInterrupt raised by a stop signal inside a finalizer: the signal is
      recorded in :data:`interfacelab.signals.RECEIVED` and the command stops anyway;
    * any error in a finalizer once a stop signal was received: an interrupt can leave a
      library's half-built objects behind (llvmlite's, when it lands in a compilation),
      whose finalizers then fail; the command is stopping and reports it in one line;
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
        if RECEIVED:
            return
        where = repr(getattr(unraisable, "object", ""))
        if "h5py" in where and "dealloc" in where:
            return
        default(unraisable)

    hook._interfacelab = True
    sys.unraisablehook = hook


def note_written(path) -> None:
    """Record that output ``path`` is complete and in place (see :data:`WRITTEN`)."""
    WRITTEN.append(str(path))


def interrupted_message() -> str:
    """What an interrupted command says about its outputs: none, or the ones in place."""
    if not WRITTEN:
        return "interrupted; no output was written"
    done = ", ".join(dict.fromkeys(WRITTEN))
    return f"interrupted; only {done} {'was' if len(set(WRITTEN)) == 1 else 'were'} written"


def ignore_stops() -> None:
    """Ignore stop signals from now on: the command has finished and is reporting.

    Python restores the default action of a signal it handled when it shuts down, so a
    Ctrl-C in a finished command's last milliseconds would otherwise kill it (exit status
    -2) after its outputs were complete and its summary printed.  Only the ``interfacelab``
    process itself does this (:data:`AS_COMMAND`), from its main thread.
    """
    if not AS_COMMAND or threading.current_thread() is not threading.main_thread():
        return
    for s in _SIGNALS:
        with contextlib.suppress(ValueError, OSError):
            signal.signal(s, signal.SIG_IGN)

"""Terminal progress of a sweep: runs done / running / failed, with an ETA (stderr)."""

from __future__ import annotations

import sys
import time


class SweepProgress:
    """One updating stderr line; failure reports are printed on their own lines.

    Parameters
    ----------
    total : int
        Runs to do.
    enabled : bool or None
        None: only when stderr is a terminal.  Failure reports are always printed.
    """

    def __init__(self, total: int, enabled: bool | None = None):
        self.total = max(int(total), 1)
        self.done = 0
        self.failed = 0
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self._t0 = time.perf_counter()

    @property
    def running(self) -> int:
        return self.total - self.done - self.failed

    def update(self, done: int = 0, failed: int = 0) -> None:
        self.done += done
        self.failed += failed
        self._draw()

    def report(self, line: str) -> None:
        if self.enabled:
            sys.stderr.write("\r\x1b[K")
        sys.stderr.write(f"sweep: {line}\n")
        self._draw()

    def _draw(self) -> None:
        if not self.enabled:
            return
        finished = self.done + self.failed
        el = time.perf_counter() - self._t0
        eta = el / finished * (self.total - finished) if finished else float("nan")
        sys.stderr.write(
            f"\rsweep: {self.done}/{self.total} done, {self.running} to go, "
            f"{self.failed} failed, {el:6.1f} s elapsed, ETA {eta:6.1f} s "
        )
        sys.stderr.flush()

    def __enter__(self) -> SweepProgress:
        self._draw()
        return self

    def __exit__(self, *exc) -> None:
        if self.enabled:
            sys.stderr.write("\n")
            sys.stderr.flush()

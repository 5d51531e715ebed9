"""A minimal progress bar on stderr for long work (simulations, big batches).

It draws only when enabled and stderr is a terminal (or when forced), so logs and
tests stay clean; the final line is left on screen when the work ends.
"""

from __future__ import annotations

import sys
import time


class Progress:
    """Progress of ``total`` units of work, drawn as one updating stderr line.

    Parameters
    ----------
    total : int
        Units of work in all.
    label : str
        What is being done ("simulate bridge").
    unit : str
        Name of one unit ("samples").
    enabled : bool or None
        None: draw only when stderr is a terminal.
    """

    def __init__(self, total: int, label: str, unit: str = "", enabled: bool | None = None):
        self.total = max(int(total), 1)
        self.label = label
        self.unit = unit
        self.done = 0
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self._t0 = time.perf_counter()
        self._last = 0.0

    def advance(self, n: int = 1) -> None:
        self.done += int(n)
        now = time.perf_counter()
        if self.enabled and (now - self._last > 0.2 or self.done >= self.total):
            self._last = now
            self._draw(now)

    def _draw(self, now: float) -> None:
        frac = min(self.done / self.total, 1.0)
        width = 28
        bar = "#" * int(frac * width) + "-" * (width - int(frac * width))
        el = now - self._t0
        eta = el / frac - el if frac > 0 else float("nan")
        rate = self.done / el if el > 0 else float("nan")
        sys.stderr.write(
            f"\r{self.label} [{bar}] {100 * frac:5.1f}% {self.done}/{self.total} {self.unit}"
            f"  {rate:.4g} {self.unit}/s, {el:6.1f} s elapsed, ETA {eta:6.1f} s "
        )
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            self._draw(time.perf_counter())
            sys.stderr.write("\n")
            sys.stderr.flush()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

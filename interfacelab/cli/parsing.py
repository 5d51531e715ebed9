"""Option strings of the command line parsed into the typed values the library takes.

The library (:mod:`interfacelab.workflows` and below) takes tuples and slices; the
strings ``QMIN,QMAX``, ``MIN,MAX`` and ``START:STOP:STEP`` are read only here, so
that an error names the option as the user typed it.
"""

from __future__ import annotations

import math

from interfacelab.errors import InputError


def parse_q_range(spec: str | None) -> tuple[float, float] | None:
    """``QMIN,QMAX`` as a pair of floats, ``0 <= QMIN < QMAX``."""
    if spec is None:
        return None
    try:
        lo, hi = (float(v) for v in spec.split(","))
    except ValueError:
        raise InputError(f"--q-range must be QMIN,QMAX; got {spec!r}", option="q_range") from None
    if not (0 <= lo < hi and math.isfinite(hi * hi)):
        raise InputError(
            f"--q-range needs 0 <= QMIN < QMAX (and QMAX^2 finite); got {spec!r}",
            option="q_range",
        )
    return lo, hi


def parse_frames(spec: str | None) -> slice | None:
    """``START:STOP:STEP`` (Python slice syntax, any part optional) as a slice."""
    if spec is None:
        return None
    parts = spec.split(":")
    if len(parts) > 3:
        raise InputError(f"--frames must be START:STOP:STEP; got {spec!r}", option="frames")
    try:
        vals = [int(p) if p.strip() else None for p in parts]
    except ValueError:
        raise InputError(
            f"--frames must be START:STOP:STEP of integers; got {spec!r}", option="frames"
        ) from None
    if len(vals) == 1:
        return slice(vals[0], vals[0] + 1 if vals[0] is not None else None)
    if len(vals) == 3 and vals[2] is not None and vals[2] <= 0:
        raise InputError(f"--frames STEP must be > 0; got {spec!r}", option="frames")
    return slice(*vals)


def parse_range(spec: str | None, option: str) -> tuple[float, float] | None:
    """``MIN,MAX`` as a pair of floats with MIN < MAX; errors name ``--option``."""
    if spec is None:
        return None
    try:
        lo, hi = (float(v) for v in spec.split(","))
    except ValueError:
        raise InputError(
            f"--{option.replace('_', '-')} must be MIN,MAX; got {spec!r}", option=option
        ) from None
    if not lo < hi:
        raise InputError(
            f"--{option.replace('_', '-')} needs MIN < MAX; got {spec!r}", option=option
        )
    return lo, hi



def parse_roi(spec: str | None) -> tuple[int, int, int, int] | None:
    """``X0,Y0,X1,Y1`` (pixels, columns then rows, end exclusive) as four ints."""
    if spec is None:
        return None
    try:
        vals = [int(p) for p in spec.replace(":", ",").split(",")]
    except ValueError:
        vals = []
    if len(vals) != 4:
        raise InputError(f"--roi must be X0,Y0,X1,Y1 in pixels; got {spec!r}", option="roi")
    return tuple(vals)

"""Exceptions raised for bad input.

Every error a user can cause (a bad file, a bad option value) is raised as an
:class:`InputError` whose message is one line that names the file, dataset or
parameter and says what is wrong, e.g. ``"`kt` must be > 0; got -1.0"``.  The
command-line layer prints that line on stderr and exits with a non-zero code,
without a traceback.
"""

import math


class InterfacelabError(Exception):
    """Base class of all errors raised deliberately by interfacelab."""


class InputError(InterfacelabError, ValueError):
    """Bad input: a file, dataset, array or parameter that cannot be used.

    Parameters
    ----------
    message : str
        One line naming the offending input and the problem.
    option : str, optional
        Name of the parameter (``"kt"``); the CLI shows it as ``--kt``.
    """

    def __init__(self, message: str, *, option: str | None = None):
        super().__init__(message)
        self.option = option


class DiskFullError(InputError):
    """A write failed, or would fail, for lack of disk space or a file-size limit."""


def require_positive(name: str, value: float, *, strict: bool = True) -> float:
    """Return ``float(value)`` if it is finite and > 0 (>= 0 if not strict), else raise.

    Raises
    ------
    InputError
        Naming ``name``, e.g. "`kt` must be > 0; got -1.0".
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"`{name}` must be a number; got {value!r}", option=name) from None
    ok = v > 0 if strict else v >= 0
    if not (ok and v == v and v != float("inf")):
        rel = ">" if strict else ">="
        raise InputError(f"`{name}` must be finite and {rel} 0; got {value!r}", option=name)
    return v


def require_interval(name: str, pair, *, low: float | None = None) -> tuple[float, float] | None:
    """Return ``pair`` as ``(lo, hi)`` floats with ``lo < hi`` (and ``lo >= low``), None as None.

    Raises
    ------
    InputError
        Naming ``name``, e.g. "`q_range` needs MIN < MAX; got (2.0, 1.0)".
    """
    if pair is None:
        return None
    try:
        lo, hi = (float(v) for v in pair)
    except (TypeError, ValueError):
        raise InputError(f"`{name}` must be a pair (MIN, MAX); got {pair!r}", option=name) from None
    if not (lo < hi and math.isfinite(lo) and math.isfinite(hi * hi)):
        raise InputError(f"`{name}` needs finite MIN < MAX; got {pair!r}", option=name)
    if low is not None and lo < low:
        raise InputError(f"`{name}` needs MIN >= {low:g}; got {pair!r}", option=name)
    return lo, hi

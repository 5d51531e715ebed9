"""The rules every option and parameter is checked by: one module, one message per rule.

Each ``require_*`` function returns the value converted to its type (a float, an int)
or raises :class:`~interfacelab.errors.InputError` with one line that names the
parameter and the rule, e.g. "`kt` must be finite and > 0; got -1.0" or
"--steps must lie in 0..9007199254740992; got -1".  The rule objects (:class:`Positive`,
:class:`Count`, :class:`Seed`, :class:`Choice`) are the same rules as values, for the
declarations of :mod:`interfacelab.parameters`: calling one with a name and a value
applies it, and ``str()`` says what it accepts.

This module imports neither numpy nor anything heavier than the standard library, so
the command line can build its options from the declarations without loading numpy.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass

from interfacelab.errors import InputError

__all__ = [
    "MAX_SEED",
    "Choice",
    "Count",
    "Positive",
    "Seed",
    "flag",
    "require_choice",
    "require_count",
    "require_finite",
    "require_fraction",
    "require_integer",
    "require_interval",
    "require_positive",
    "require_seed",
]

#: Seeds are stored as signed 64-bit integers in the files' parameters.
MAX_SEED = 2**63 - 1


def flag(name: str | None) -> str:
    """The command-line spelling of a parameter name, without dashes: ``t1_length`` ->
    ``t1-length``."""
    return (name or "").replace("_", "-")


def require_finite(name: str, value) -> float:
    """Return ``float(value)`` if it is a finite number, else raise naming ``name``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"`{name}` must be a number; got {value!r}", option=name) from None
    if not math.isfinite(v):
        raise InputError(f"`{name}` must be finite; got {value!r}", option=name)
    return v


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
    if not (ok and math.isfinite(v)):
        rel = ">" if strict else ">="
        raise InputError(f"`{name}` must be finite and {rel} 0; got {value!r}", option=name)
    return v


def require_interval(
    name: str, pair, *, low: float | None = None, open_above: bool = False
) -> tuple[float, float] | None:
    """Return ``pair`` as ``(lo, hi)`` floats with ``lo < hi`` (and ``lo >= low``), None as None.

    Both ends must be finite, except ``hi = inf`` with ``open_above`` (a range with no
    upper bound).

    Raises
    ------
    InputError
        Naming ``name``, e.g. "`q_range` needs finite MIN < MAX; got (2.0, 1.0)".
    """
    if pair is None:
        return None
    try:
        lo, hi = (float(v) for v in pair)
    except (TypeError, ValueError):
        raise InputError(f"`{name}` must be a pair (MIN, MAX); got {pair!r}", option=name) from None
    finite_hi = math.isfinite(hi * hi) or (open_above and hi == math.inf)
    if not (lo < hi and math.isfinite(lo) and finite_hi):
        raise InputError(f"`{name}` needs finite MIN < MAX; got {pair!r}", option=name)
    if low is not None and lo < low:
        raise InputError(f"`{name}` needs MIN >= {low:g}; got {pair!r}", option=name)
    return lo, hi


def require_fraction(name: str, value) -> float:
    """Return ``float(value)`` if it lies strictly between 0 and 1 (a confidence level)."""
    try:
        c = float(value)
    except (TypeError, ValueError):
        raise InputError(f"`{name}` must be a number; got {value!r}", option=name) from None
    if not 0.0 < c < 1.0:
        raise InputError(f"`{name}` must be in (0, 1); got {value!r}", option=name)
    return c


def require_integer(name: str, value, minimum: int, maximum: int | None = None) -> int:
    """Return ``value`` as an int if it is an integer in [minimum, maximum], else raise.

    Python and NumPy integers are accepted; bools, floats (even 8.0) and strings are not
    (for library calls, where a float is a mistake; options use :func:`require_count`).

    Raises
    ------
    InputError
        E.g. "`length` must be an integer >= 2; got 1".
    """
    bound = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"
    message = f"`{name}` must be an integer {bound}; got {value!r}"
    if isinstance(value, bool):
        raise InputError(message, option=name)
    try:
        n = operator.index(value)  # NumPy bools refuse too
    except TypeError:
        raise InputError(message, option=name) from None
    if n < minimum or (maximum is not None and n > maximum):
        raise InputError(message, option=name)
    return n


def _as_int(option: str, value) -> int:
    """``value`` as an int, if it is one (an integral float too: 12.0), else raise."""
    try:
        v = int(value)
    except (TypeError, ValueError, OverflowError):
        v = None
    if v is None or (isinstance(value, float) and value != v):
        raise InputError(f"--{flag(option)} must be a whole number; got {value!r}", option=option)
    return v


def require_count(option: str, value, *, low: int = 1, high: int | None = None) -> int:
    """Return ``value`` as an int in ``low..high``, else raise naming ``--option``.

    A whole float (12.0) is accepted, as option values and TOML numbers give them.

    Raises
    ------
    InputError
        "--length must be a whole number; got 12.5", "--steps must be >= 100; got 10",
        "--steps must lie in 0..9007199254740992; got -1".
    """
    v = _as_int(option, value)
    if v < low or (high is not None and v > high):
        rng = f"lie in {low}..{high}" if high is not None else f"be >= {low}"
        raise InputError(f"--{flag(option)} must {rng}; got {value}", option=option)
    return v


def require_seed(value, option: str = "seed") -> int:
    """Return ``value`` as an int if it is a valid seed (0 <= seed < 2**63), else raise."""
    v = _as_int(option, value)
    if not 0 <= v <= MAX_SEED:
        raise InputError(
            f"--{flag(option)} must lie in 0..{MAX_SEED} (2^63 - 1); got {value}", option=option
        )
    return v


def require_choice(name: str, value, choices) -> str:
    """Return ``value`` if it is one of ``choices`` (strings), else raise naming ``name``."""
    if not isinstance(value, str) or value not in choices:
        raise InputError(
            f"`{name}` must be one of {', '.join(choices)}; got {value!r}", option=name
        )
    return value


# ------------------------------------------------------------------ rules as values


@dataclass(frozen=True)
class Positive:
    """A finite number > 0 (``strict``) or >= 0, optionally ``< below`` and ``<= at_most``."""

    strict: bool = True
    below: float | None = None
    at_most: float | None = None

    def __call__(self, name: str, value) -> float:
        v = require_positive(name, value, strict=self.strict)
        if self.below is not None and v >= self.below:
            raise InputError(f"--{flag(name)} must be < {self.below:g}; got {v:g}", option=name)
        if self.at_most is not None and v > self.at_most:
            raise InputError(f"--{flag(name)} must be <= {self.at_most:g}; got {v:g}", option=name)
        return v

    def __str__(self) -> str:
        text = "> 0" if self.strict else ">= 0"
        if self.below is not None:
            text += f", < {self.below:g}"
        if self.at_most is not None:
            text += f", <= {self.at_most:g}"
        return text


@dataclass(frozen=True)
class Count:
    """A whole number in ``low..high`` (an integral float is accepted, as options give)."""

    low: int = 1
    high: int | None = None

    def __call__(self, name: str, value) -> int:
        return require_count(name, value, low=self.low, high=self.high)

    def __str__(self) -> str:
        return f">= {self.low}" if self.high is None else f"{self.low}..{self.high}"


@dataclass(frozen=True)
class Seed:
    """A seed: a whole number in 0..2^63 - 1."""

    def __call__(self, name: str, value) -> int:
        return require_seed(value, name)

    def __str__(self) -> str:
        return f"0..{MAX_SEED}"


@dataclass(frozen=True)
class Choice:
    """One of the strings ``values``."""

    values: tuple[str, ...]

    def __call__(self, name: str, value) -> str:
        return require_choice(name, value, self.values)

    def __str__(self) -> str:
        return " | ".join(self.values)

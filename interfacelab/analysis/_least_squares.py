"""Small helpers shared by the fits (:mod:`.fit_cwt`, :mod:`.fit_xi`, :mod:`.fit_sharpening`)."""

from __future__ import annotations

import math

import numpy as np

from interfacelab.errors import InputError


def num(v) -> float | None:
    """``float(v)``, or None for None, NaN or infinity (JSON-ready)."""
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def inverse_normal(j: np.ndarray) -> np.ndarray:
    """``(J^T J)^-1`` by SVD of the column-scaled ``J``; NaN when ``J`` is rank deficient."""
    d = np.sqrt(np.sum(j * j, axis=0))
    if not np.all(np.isfinite(d) & (d > 0)):
        return np.full((j.shape[1],) * 2, np.nan)
    _, s, vt = np.linalg.svd(j / d, full_matrices=False)
    if not s[-1] > 1e-10 * s[0]:
        return np.full((j.shape[1],) * 2, np.nan)
    v = vt.T / s
    return (v @ v.T) / np.outer(d, d)


def frozen(a) -> np.ndarray:
    """A read-only float64 copy of ``a``."""
    a = np.array(a, dtype=np.float64)
    a.setflags(write=False)
    return a


def as_1d(name: str, a, k: int | None = None, like: str = "q") -> np.ndarray:
    """``a`` as a 1-D float64 array (of length ``k``, that of ``like``, when given)."""
    try:
        v = np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"`{name}` must be a real 1-D array; got {type(a).__name__}") from None
    if v.ndim != 1:
        raise InputError(f"`{name}` must be 1-D; got shape {v.shape}")
    if k is not None and v.shape[0] != k:
        raise InputError(f"`{name}` must have the length of `{like}` ({k}); got {v.shape[0]}")
    return v


def positive_interval(value: float, err: float, crit: float) -> tuple[float, float]:
    """Interval of a positive quantity, symmetric in its logarithm.

    ``value * exp(-+ crit * err / value)``: the delta-method standard error of ``ln value`` is
    ``err / value``.  For ``err << value`` it is the Wald interval ``value -+ crit * err`` to
    first order; for large relative errors it stays above 0 (a Wald interval would cross it).

    Parameters
    ----------
    value : float
        Estimate, > 0 (otherwise NaN bounds are returned).
    err : float
        Its standard error (``inf`` gives ``(0, inf)``).
    crit : float
        Critical value (a Student-t or normal quantile).

    Returns
    -------
    (float, float)
        ``(lo, hi)`` with ``0 < lo <= value <= hi`` for finite ``err``.
    """
    value, err = float(value), float(err)
    if not (math.isfinite(value) and value > 0 and err >= 0):
        return (math.nan, math.nan)
    if not math.isfinite(err):
        return (0.0, math.inf)
    s = crit * err / value
    if s > 700.0:  # exp overflows; the bounds are 0+ and inf to double precision
        return (value * math.exp(-700.0), math.inf)
    return (value * math.exp(-s), value * math.exp(s))

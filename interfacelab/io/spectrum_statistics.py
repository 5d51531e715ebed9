"""How a spectrum file stores the statistics of its mean spectrum, both ways.

``interfacelab spectrum`` computes correlation-aware errors and per-mode verdicts
(:func:`interfacelab.analysis.time_series.spectrum_statistics`) and, with ``--window``,
mean spectra over time windows; :func:`encode_statistics` turns them into the
``/spectrum`` group's attributes and optional datasets, :func:`decode_statistics` reads
them back for the fits (``fit cwt``, ``fit xi``, a sweep's aggregation).  The names and
meanings are those of docs/format.md (``/spectrum``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np

__all__ = ["StoredStatistics", "decode_statistics", "encode_statistics", "stored_warnings"]


def encode_statistics(stats, windows=None) -> tuple[dict, dict]:
    """The ``/spectrum`` attributes and optional datasets that hold ``stats`` (and ``windows``).

    Parameters
    ----------
    stats : SpectrumStatistics
        From :func:`~interfacelab.analysis.time_series.spectrum_statistics`.
    windows : Windows, optional
        From :func:`~interfacelab.analysis.time_series.time_windows` (``--window``).

    Returns
    -------
    attrs : dict
        ``errors`` ("correlated" or "independent"), ``verdicts`` (one per mode), and for
        correlated errors ``frame_interval``, ``equilibrated``, ``stationary_from`` (NaN for
        none) and ``drift_z_crit``.
    extra : dict of str to ndarray
        ``hk2_err_naive`` (K,); for correlated errors ``tau_int``, ``n_eff``, ``drift_z`` (K,);
        with windows ``window_start``, ``window_end``, ``window_time``, ``window_frames`` (W,)
        and ``window_hk2``, ``window_hk2_err`` (W, K).
    """
    attrs = {
        "errors": "correlated" if stats.correlated else "independent",
        "verdicts": list(stats.verdicts),
    }
    if stats.correlated:
        attrs.update(
            frame_interval=float(stats.dt),
            equilibrated=bool(stats.equilibrated),
            stationary_from=(
                float("nan") if stats.stationary_from is None else float(stats.stationary_from)
            ),
            drift_z_crit=float(stats.z_crit),
        )
    extra = {"hk2_err_naive": stats.err_naive}
    if stats.correlated:
        extra.update(tau_int=stats.tau_int, n_eff=stats.n_eff, drift_z=stats.drift_z)
    if windows is not None:
        extra.update(
            window_start=windows.start,
            window_end=windows.end,
            window_time=windows.time,
            window_frames=windows.frames,
            window_hk2=windows.hk2,
            window_hk2_err=windows.hk2_err,
        )
    return attrs, extra


@dataclass
class StoredStatistics:
    """The statistics a spectrum file holds for its K modes (see :func:`encode_statistics`)."""

    errors: str
    verdicts: tuple
    equilibrated: bool | None
    stationary_from: float | None
    err_naive: np.ndarray
    tau_int: np.ndarray
    warnings: list = field(default_factory=list)


def _as_list(value) -> list:
    """A stored list: a JSON string (format 1), a sequence or None."""
    if value is None:
        return []
    if isinstance(value, str):
        return list(json.loads(value))
    return [str(v) for v in value]


def stored_warnings(attrs: dict) -> list[str]:
    """The warnings ``interfacelab spectrum`` stored with a spectrum (attribute ``warnings``)."""
    return [str(w) for w in _as_list(attrs.get("warnings"))]


def decode_statistics(spec) -> StoredStatistics | None:
    """The statistics stored in a spectrum, or None for a file made before they were stored.

    Parameters
    ----------
    spec : SpectrumData
        As :func:`~interfacelab.io.hdf5.read_spectrum` returns it.

    Returns
    -------
    StoredStatistics or None
        Verdicts of a length other than K read as unknown (``"-"``); a NaN
        ``stationary_from`` as None.
    """
    attrs = spec.attrs
    if "errors" not in attrs:
        return None
    k = spec.q.shape[0]
    verdicts = tuple(_as_list(attrs.get("verdicts")))
    stat_from = attrs.get("stationary_from")
    eq = attrs.get("equilibrated")
    return StoredStatistics(
        errors=str(attrs.get("errors")),
        verdicts=verdicts if len(verdicts) == k else ("-",) * k,
        equilibrated=None if eq is None else bool(eq),
        stationary_from=(
            float(stat_from) if stat_from is not None and np.isfinite(float(stat_from)) else None
        ),
        err_naive=spec.extra.get("hk2_err_naive", spec.hk2_err),
        tau_int=spec.extra.get("tau_int", np.full(k, np.nan)),
        warnings=stored_warnings(attrs),
    )

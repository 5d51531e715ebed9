"""Mean spectra ready to fit, read from a file: a spectrum file, or an interfaces file
whose spectrum is computed on the fly.

:func:`load_spectrum_for_fit` is what ``fit cwt``, ``fit xi`` and the sweep aggregation read;
it returns an :class:`~interfacelab.analysis.mean_spectrum.FitInput`.  Open interfaces are
sampled over the window :func:`~interfacelab.analysis.mean_spectrum.open_window_for`
chooses, as ``spectrum`` does.
"""

from __future__ import annotations

import numpy as np

from interfacelab.analysis.mean_spectrum import (
    FitInput,
    open_window_for,
    select_t_min,
    spectrum_of,
)
from interfacelab.errors import InputError

__all__ = ["load_spectrum_for_fit"]


def _from_statistics(q, stats, length, n_rows, params, units, computed, attrs=None, extra=None):
    return FitInput(
        q=q,
        mean=stats.mean,
        err=stats.err,
        err_naive=stats.err_naive,
        length=float(length),
        n_rows=int(n_rows),
        params=params,
        units=units,
        computed=computed,
        errors="correlated" if stats.correlated else "independent",
        verdicts=tuple(stats.verdicts),
        equilibrated=stats.equilibrated,
        stationary_from=stats.stationary_from,
        tau_int=stats.tau_int,
        attrs=attrs or {},
        extra=extra or {},
        notes=list(stats.notes),
    )


def _spectrum_notes(attrs: dict, where) -> list[str]:
    """The warnings a spectrum file stored, and one about an open spectrum made with the
    old least-squares detrend."""
    from interfacelab.io.spectrum_statistics import stored_warnings

    out = stored_warnings(attrs)
    if attrs.get("detrend") == "linear" and not bool(attrs.get("periodic", True)):
        out.insert(
            0,
            f"{where}: open interfaces detrended by a least-squares line (the default "
            "before interfacelab 0.2.0), which biases L<|h_k|^2> q^2 high by about 20%; "
            "recompute the spectrum (interfacelab spectrum) to subtract the end-point chord",
        )
    return out


def load_spectrum_for_fit(input, *, t_min: float | None = None) -> FitInput:
    """The mean spectrum of a spectrum file, or of an interfaces file computed on the fly,
    with correlation-aware errors (recomputed from the rows when ``t_min`` is given); the
    spectrum command's warnings (attr ``warnings``) become the input's notes."""
    from interfacelab.analysis.time_series import spectrum_statistics
    from interfacelab.io.hdf5 import read_interfaces, read_meta, read_spectrum
    from interfacelab.io.spectrum_statistics import decode_statistics

    meta = read_meta(input)
    if "spectrum" in meta.groups:
        s = read_spectrum(input)
        units = s.attrs.get("units", "")
        stored = decode_statistics(s)
        if t_min is not None or stored is None:  # recompute (or an older file)
            rows = np.ones(s.hk2.shape[0], dtype=bool) if t_min is None else s.time >= t_min
            if not rows.any():
                raise InputError(f"--t-min {t_min:g} leaves no spectrum rows of {input}")
            times, frame = np.unique(s.time[rows], return_inverse=True)
            stats = spectrum_statistics(s.hk2[rows], frame, times)
            fi = _from_statistics(
                s.q, stats, s.length, rows.sum(), meta.parameters, units, False, s.attrs, s.extra
            )
            fi.notes = _spectrum_notes(s.attrs, input) + fi.notes
            return fi
        return FitInput(
            q=s.q,
            mean=s.hk2_mean,
            err=s.hk2_err,
            err_naive=stored.err_naive,
            length=s.length,
            n_rows=int(s.hk2.shape[0]),
            params=meta.parameters,
            units=units,
            computed=False,
            errors=stored.errors,
            verdicts=stored.verdicts,
            equilibrated=stored.equilibrated,
            stationary_from=stored.stationary_from,
            tau_int=stored.tau_int,
            attrs=s.attrs,
            extra=s.extra,
            notes=_spectrum_notes(s.attrs, input),
        )
    if "interfaces" in meta.groups:
        data, _ = read_interfaces(input)
        data = select_t_min(data, t_min, str(input))
        data, open_span, notes, _ = open_window_for(data, "auto", str(input))
        spec, _, _ = spectrum_of(data, span=open_span)
        stats = spectrum_statistics(spec.hk2, data.frame, data.time)
        fi = _from_statistics(
            spec.q, stats, spec.length, spec.hk2.shape[0], meta.parameters, data.units, True
        )
        fi.notes = notes + fi.notes
        return fi
    raise InputError(f"{input}: has neither /spectrum nor /interfaces; nothing to fit")

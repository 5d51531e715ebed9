"""Mean spectra ready to fit: a spectrum file, or an interfaces file computed on the fly.

:func:`load_spectrum_for_fit` is what ``fit cwt``, ``fit xi`` and the sweep aggregation read,
so it sits below the use cases of :mod:`interfacelab.workflows` and
:mod:`interfacelab.sweep.aggregate` (neither imports the other through it).  Open interfaces
are sampled over the window :func:`open_window_for` chooses, as ``spectrum`` does.
"""

from __future__ import annotations

from dataclasses import dataclass
from dataclasses import field as dc_field

import numpy as np

from interfacelab.data import InterfaceData
from interfacelab.errors import InputError

__all__ = [
    "SPAN_MODES",
    "FitInput",
    "load_spectrum_for_fit",
    "none_nan",
    "open_window_for",
    "select_t_min",
    "spectrum_of",
]


def spectrum_of(data: InterfaceData, *, n_points=None, detrend=None, span=None):
    from interfacelab.analysis.spectrum import average_spectrum, compute_spectrum

    spec = compute_spectrum(
        data.points, data.offsets, data.period, n_points=n_points, detrend=detrend, span=span
    )
    mean, err = average_spectrum(spec.hk2)
    return spec, mean, err


def select_t_min(data: InterfaceData, t_min: float | None, where: str) -> InterfaceData:
    if t_min is None:
        return data
    keep = data.time >= t_min
    if not keep.any():
        raise InputError(
            f"--t-min {t_min:g} leaves no frames of {where} "
            f"(times run from {data.time.min():g} to {data.time.max():g})",
            option="t_min",
        )
    return data.select_frames(keep)


def none_nan(values) -> list:
    return [float(v) if np.isfinite(v) else None for v in np.asarray(values, dtype=np.float64)]


SPAN_MODES = ("auto", "common")


def open_window_for(data: InterfaceData, span_mode: str, where: str):
    """Frames and window for open interfaces (``--span``): see ``choose_open_window``.

    Returns the data (frames that do not cover the window left out), the window (None for
    the default, or periodic data), the warnings and the labels of the frames left out.
    """
    from interfacelab.analysis.spectrum import choose_open_window, polyline_extent

    if data.n_polylines == 0 or not np.all(np.isnan(data.period)) or span_mode == "common":
        return data, None, [], []
    ext = polyline_extent(data.points, data.offsets)
    win = choose_open_window(ext, data.frame, data.n_frames)
    present = np.zeros(data.n_frames, dtype=bool)
    present[data.frame] = True
    out = present & ~win.keep
    if win.span is None or not out.any():
        return data, None, [], []
    labels = [int(v) for v in data.frame_label[out]]
    u = f" {data.units}" if data.units else ""
    shown = ", ".join(str(v) for v in labels[:10]) + (" ..." if len(labels) > 10 else "")
    common = (
        f"every frame would be cut to the {win.common_length:.4g}{u} they all cover"
        if win.common_length > 0
        else "they do not all overlap"
    )
    msg = (
        f"{where}: {len(labels)} of {int(present.sum())} frames left out of the spectrum "
        f"(frame {shown}): their interfaces do not cover the window y in "
        f"[{win.span[0]:.4g}, {win.span[1]:.4g}] ({win.span[1] - win.span[0]:.4g}{u}) that the "
        f"others share; with them {common} (--span common keeps every frame)"
    )
    return data.select_frames(win.keep | ~present), win.span, [msg], labels


@dataclass
class FitInput:
    """A mean spectrum ready to fit, with its errors and equilibration verdicts."""

    q: np.ndarray
    mean: np.ndarray
    err: np.ndarray
    err_naive: np.ndarray
    length: float
    n_rows: int
    params: dict
    units: str
    computed: bool
    errors: str
    verdicts: tuple
    equilibrated: bool | None
    stationary_from: float | None
    tau_int: np.ndarray
    attrs: dict = dc_field(default_factory=dict)
    extra: dict = dc_field(default_factory=dict)
    notes: list = dc_field(default_factory=list)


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

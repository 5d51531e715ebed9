"""Mean spectra ready to fit, and the spectra of interfaces chosen for them (no I/O).

:class:`FitInput` is what the fits take: a mean spectrum with its correlation-aware errors
and per-mode equilibration verdicts, from a spectrum file
(:func:`interfacelab.io.fit_input.load_spectrum_for_fit`), a replicate average or a pool of
several inputs (:mod:`interfacelab.analysis.pooling`).  :func:`spectrum_of`,
:func:`select_t_min` and :func:`open_window_for` choose the frames and window of open
interfaces exactly as ``interfacelab spectrum`` does.
"""

from __future__ import annotations

from dataclasses import dataclass
from dataclasses import field as dc_field

import numpy as np

from interfacelab.data import InterfaceData
from interfacelab.errors import InputError

__all__ = [
    "FitInput",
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

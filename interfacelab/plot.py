"""Matplotlib figures.

matplotlib is imported inside the functions, with the non-interactive Agg backend, so importing
this module (and the command-line interface) stays cheap and works without a display.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from interfacelab.errors import InputError

__all__ = ["plot_spectrum"]


def _figure():
    # An Agg canvas on a bare Figure: no pyplot, no global backend switch, no display needed.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.5, 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def plot_spectrum(
    path,
    q,
    hk2,
    hk2_err,
    length: float,
    *,
    fit=None,
    kt: float | None = None,
    gamma0: float | None = None,
    title: str | None = None,
) -> Path:
    """Log-log plot of the fluctuation spectrum with the capillary-wave prediction; writes a PNG.

    Plots ``L |h_k|^2`` against ``q``, or the rescaled ``gamma0 L |h_k|^2 / kT`` when both ``kt``
    and ``gamma0`` are given (paper Fig. large_scale), with error bars; the CWT line
    (``A / q^2`` with ``A = 1`` when ``kt`` and ``gamma0`` are known) and, with ``fit``, the fitted
    line; the fit range ``q^2 < q2_max`` is shaded (``fit.q2_max``, or fit_cwt's default 5).

    Parameters
    ----------
    path : str or Path
        Output PNG file (written at 150 dpi).
    q : (K,) array_like of float64
        Wavevectors [1 / length].
    hk2, hk2_err : (K,) array_like of float64
        Mean ``|h_k|^2`` and its standard error (``hk2_err`` may be None or NaN) [length^2].
    length : float
        ``L`` [length].
    fit : CWTFit, optional
        A result of :func:`interfacelab.analysis.fit_cwt.fit_cwt`; its line and range are drawn.
    kt, gamma0 : float, optional
        With both, the spectrum is rescaled by ``gamma0 / kT`` and the CWT line ``1 / q^2`` drawn.
    title : str, optional

    Returns
    -------
    Path
        The file written.
    """
    qv = np.asarray(q, dtype=np.float64)
    hv = np.asarray(hk2, dtype=np.float64)
    if qv.ndim != 1 or hv.shape != qv.shape:
        raise InputError(
            f"`q` and `hk2` must be 1-D of equal length; got {qv.shape} and {hv.shape}"
        )
    ev = np.full_like(hv, np.nan) if hk2_err is None else np.asarray(hk2_err, dtype=np.float64)
    if ev.shape != qv.shape:
        raise InputError(f"`hk2_err` must have the shape of `q` {qv.shape}; got {ev.shape}")
    length = float(length)
    rescale = kt is not None and gamma0 is not None
    factor = length * (float(gamma0) / float(kt) if rescale else 1.0)
    yv, yerr = factor * hv, factor * ev
    ok = (qv > 0) & np.isfinite(yv) & (yv > 0)

    fig = _figure()
    ax = fig.add_subplot()
    ax.set_xscale("log")
    ax.set_yscale("log")
    qq = np.geomspace(qv[ok].min(), qv[ok].max(), 200) if ok.any() else np.array([])

    q2_max = float(getattr(fit, "q2_max", 5.0))  # fit_cwt's default range without a fit
    if ok.any():
        ax.axvspan(qv[ok].min() / 1.2, np.sqrt(q2_max), color="0.9", zorder=0, lw=0)
        ax.axvline(np.sqrt(q2_max), color="0.6", lw=0.8, ls=":", zorder=0)
        ax.text(
            np.sqrt(q2_max),
            0.02,
            f" $q^2 < {q2_max:g}$",
            transform=ax.get_xaxis_transform(),
            ha="right",
            va="bottom",
            color="0.4",
            fontsize=8,
        )

    err = np.where(np.isfinite(yerr[ok]), yerr[ok], 0.0)
    lower = np.minimum(err, 0.999 * yv[ok])  # keep the lower bar above zero on a log axis
    ax.errorbar(
        qv[ok],
        yv[ok],
        yerr=[lower, err],
        fmt="o",
        ms=3.5,
        capsize=2,
        lw=0.8,
        color="C0",
        label="data",
    )
    if rescale and qq.size:
        ax.plot(qq, 1.0 / qq**2, "k--", lw=1, label="CWT, $A = 1$")
    if fit is not None and getattr(fit, "success", False) and qq.size:
        if rescale:
            a = float(fit.kt_over_gamma_eff) * float(gamma0) / float(kt)
            lo, hi = (v * float(gamma0) / float(kt) for v in fit.kt_over_gamma_eff_ci)
            label = f"fit $A = {a:#.3g}$ [{lo:#.3g}, {hi:#.3g}]"
        else:
            a = float(fit.kt_over_gamma_eff)
            lo, hi = fit.kt_over_gamma_eff_ci
            label = f"fit $k_BT/\\gamma_{{eff}} = {a:#.3g}$ [{lo:#.3g}, {hi:#.3g}]"
        inside = qq**2 < q2_max
        ax.plot(qq[inside], a / qq[inside] ** 2, "C3-", lw=1.3, label=label)
        ax.plot(qq[~inside], a / qq[~inside] ** 2, "C3:", lw=1.0)
    ax.set_xlabel("$q$")
    ax.set_ylabel(r"$\gamma_0 L |h_k|^2 / k_BT$" if rescale else r"$L |h_k|^2$")
    if title:
        ax.set_title(title)
    ax.legend(fontsize=8, frameon=False)
    out = Path(path)
    fig.savefig(out, dpi=150)
    return out

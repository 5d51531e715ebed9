"""Matplotlib figures.

matplotlib is imported inside the functions, with the non-interactive Agg backend, so importing
this module (and the command-line interface) stays cheap and works without a display.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from interfacelab.errors import InputError

__all__ = [
    "plot_collapse",
    "plot_gap_width",
    "plot_sharpening",
    "plot_spectrum",
    "plot_windows",
    "plot_xi",
]


def _figure():
    # An Agg canvas on a bare Figure: no pyplot, no global backend switch, no display needed.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.5, 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


_UNIT_TEX = {"um": r"\mu\mathrm{m}", "px": r"\mathrm{px}", "cell": r"\mathrm{cell}"}
_UNIT_TEXT = {"um": "\u00b5m", "px": "px", "cell": "cell"}


def unit_text(units: str | None) -> str:
    """Plain-text form of a length unit for titles and legends: ``"um"`` -> ``"µm"``."""
    if not units:
        return ""
    return _UNIT_TEXT.get(str(units), str(units))


def _unit_tex(units: str | None) -> str:
    # Mathtext form of a length unit, to raise to a power: r"\mu\mathrm{m}".
    if not units:
        return ""
    return _UNIT_TEX.get(str(units), r"\mathrm{" + str(units) + "}")


def _time_label(time_units: str | None, symbol: str = "t") -> str:
    tu = "" if time_units is None else str(time_units)
    if tu in ("", "frame", "frames"):
        return "frame" if tu else symbol
    return f"{symbol} ({unit_text(tu)})"


def plot_gap_width(path, time, width, *, units: str, time_units: str, title=None) -> Path:
    """Gap width between two sheet fronts against time (scratch assays); writes a PNG.

    Parameters
    ----------
    path : str or Path
        Output PNG file (written at 150 dpi).
    time : (F,) array_like of float64
        Frame times [``time_units``] (frame indices when ``time_units`` is ``"frame"`` or ``""``).
    width : (F,) array_like of float64
        Mean gap width per frame [``units``]; NaN where it was not measured (one front or none).
    units : {"px", "um", "cell"}
        Length unit of ``width``.
    time_units : str
        Unit of ``time``: e.g. ``"s"``, ``"h"``, ``"frame"`` or ``""``.
    title : str, optional

    Returns
    -------
    Path
        The file written.
    """
    t = np.asarray(time, dtype=np.float64)
    w = np.asarray(width, dtype=np.float64)
    if t.ndim != 1 or w.shape != t.shape:
        raise InputError(
            f"`time` and `width` must be 1-D of equal length; got {t.shape} and {w.shape}"
        )
    fig = _figure()
    ax = fig.add_subplot()
    ok = np.isfinite(t) & np.isfinite(w)
    # The line breaks at unmeasured frames (NaN), so no width is drawn where none was measured.
    ax.plot(t, w, "o-", ms=4, lw=1.0, color="C0", label="measured")
    missing = np.isfinite(t) & ~np.isfinite(w)
    if missing.any():
        # Frames without two fronts: ticks on the time axis, so a gap in the curve is explained.
        ax.plot(
            t[missing],
            np.zeros(int(missing.sum())),
            "x",
            color="0.5",
            ms=5,
            transform=ax.get_xaxis_transform(),
            clip_on=False,
            label=f"not measured ({int(missing.sum())} frame{'s' if missing.sum() > 1 else ''})",
        )
    if ok.any():
        ax.set_ylim(bottom=0.0, top=1.08 * float(np.max(w[ok])))
    ax.set_xlabel(_time_label(time_units))
    ax.set_ylabel(f"gap width ({unit_text(units)})" if units else "gap width")
    ax.legend(fontsize=8, frameon=False)
    if title:
        ax.set_title(title, fontsize=10)
    out = Path(path)
    fig.savefig(out, dpi=150)
    return out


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


def _rescale(length, kt, gamma0):
    rescale = kt is not None and gamma0 is not None
    return float(length) * (float(gamma0) / float(kt) if rescale else 1.0), rescale


def _ylabel(rescale: bool) -> str:
    return r"$\gamma_0 L |h_k|^2 / k_BT$" if rescale else r"$L |h_k|^2$"


def plot_windows(
    path, q, windows, length, *, kt=None, gamma0=None, time_units="", title=None
) -> Path:
    """Spectra of consecutive time windows, coloured from light (early) to dark (late).

    The paper's Fig. xi_time(a): the low-q modes grow towards the CWT line as the interface
    equilibrates.  ``windows`` is a :class:`~interfacelab.analysis.time_series.Windows`.
    """
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    qv = np.asarray(q, dtype=np.float64)
    factor, rescale = _rescale(length, kt, gamma0)
    fig = _figure()
    ax = fig.add_subplot()
    ax.set_xscale("log")
    ax.set_yscale("log")
    t = np.asarray(windows.time, dtype=np.float64)
    norm = Normalize(vmin=float(t.min()), vmax=float(t.max()))
    cmap = colormaps["viridis_r"]
    for j in range(t.size):
        y = factor * np.asarray(windows.hk2[j])
        ok = (qv > 0) & np.isfinite(y) & (y > 0)
        ax.plot(qv[ok], y[ok], "o-", ms=2.5, lw=0.7, color=cmap(norm(t[j])))
    if rescale:
        ax.plot(qv, 1.0 / qv**2, "k--", lw=1, label="CWT, $A = 1$")
        ax.legend(fontsize=8, frameon=False)
    bar = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax)
    bar.set_label(f"time ({time_units})" if time_units else "time")
    ax.set_xlabel("$q$")
    ax.set_ylabel(_ylabel(rescale))
    if title:
        ax.set_title(title, fontsize=9)
    out = Path(path)
    fig.savefig(out, dpi=150)
    return out


def plot_xi(path, q, windows, fits, power, length, *, kt=None, gamma0=None, time_units="") -> Path:
    """Two panels as the paper's Fig. xi_time(b, c): one window's spectrum with its fit of
    ``A / (q^2 + xi^-2)``, and ``xi(t)`` with the power law ``B t^alpha``."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(1, 2)
    qv = np.asarray(q, dtype=np.float64)
    factor, rescale = _rescale(length, kt, gamma0)
    good = [j for j, f in enumerate(fits) if f.success and np.isfinite(f.xi)]
    j = good[len(good) // 2] if good else 0
    y = factor * np.asarray(windows.hk2[j])
    e = factor * np.asarray(windows.hk2_err[j])
    ok = (qv > 0) & np.isfinite(y) & (y > 0)
    for ax in (ax1, ax2):
        ax.set_xscale("log")
        ax.set_yscale("log")
    lower = np.minimum(np.nan_to_num(e[ok]), 0.999 * y[ok])
    ax1.errorbar(qv[ok], y[ok], yerr=[lower, np.nan_to_num(e[ok])], fmt="o", ms=3, lw=0.7)
    f = fits[j]
    if f.success and np.isfinite(f.xi):
        qq = np.geomspace(qv[ok].min(), qv[ok].max(), 200)
        ax1.plot(
            qq,
            f.A / (qq**2 + f.xi**-2),
            "C3-",
            label=rf"$A/(q^2+\xi^{{-2}})$, $\xi = {f.xi:#.3g}$",
        )
        ax1.plot(qq, f.A / qq**2, "k--", lw=0.8, label=r"$A/q^2$")
        ax1.legend(fontsize=8, frameon=False)
    ax1.set_xlabel("$q$")
    ax1.set_ylabel(_ylabel(rescale))
    ax1.set_title(f"window at t = {windows.time[j]:.4g} {time_units}", fontsize=9)
    t = np.asarray(windows.time, dtype=np.float64)
    xi = np.array([fi.xi if fi.success else np.nan for fi in fits])
    lo = np.array([fi.xi_ci[0] if fi.success else np.nan for fi in fits])
    hi = np.array([fi.xi_ci[1] if fi.success else np.nan for fi in fits])
    show = np.isfinite(xi) & (xi > 0)
    xs, his, los = xi[show], hi[show], np.nan_to_num(lo[show], nan=0.0)
    up = np.zeros_like(xs)
    np.subtract(his, xs, out=up, where=np.isfinite(his))  # unresolved: no upper bar
    down = np.clip(xs - los, 0, 0.999 * xs)
    ax2.errorbar(t[show], xs, yerr=[down, up], fmt="o", ms=3, lw=0.7)
    if power is not None and power.success:
        tt = np.geomspace(t[show].min(), t[show].max(), 100) if show.any() else t
        ax2.plot(
            tt,
            power.B * tt**power.alpha,
            "C3-",
            label=rf"$B t^\alpha$, $\alpha = {power.alpha:#.3g}$ "
            rf"[{power.alpha_ci[0]:#.3g}, {power.alpha_ci[1]:#.3g}]",
        )
    ax2.axhline(float(length) / (2 * np.pi), color="0.5", ls=":", lw=0.8, label=r"$L/2\pi$")
    ax2.legend(fontsize=8, frameon=False)
    ax2.set_xlabel(f"t ({time_units})" if time_units else "t")
    ax2.set_ylabel(r"$\xi$")
    out = Path(path)
    fig.savefig(out, dpi=150)
    return out


def plot_sharpening(path, x, A, A_err, fit=None, short_edges=None) -> Path:
    """The sharpening factor ``A`` against ``gamma0/kT`` with the fit of
    ``1/(B1^2 gamma0/kT + B2)`` (paper Fig. varyinggamma inset), and the short-edge fraction
    on a second axis when known."""
    x = np.asarray(x, dtype=np.float64)
    a = np.asarray(A, dtype=np.float64)
    e = np.asarray(A_err, dtype=np.float64)
    fig = _figure()
    ax = fig.add_subplot()
    ax.set_xscale("log")
    ax.errorbar(x, a, yerr=e, fmt="o", ms=4, color="C0", label="A in the q window")
    if fit is not None and fit.success:
        xx = np.geomspace(x.min() / 1.5, x.max() * 1.5, 200)
        ax.plot(
            xx,
            fit.predict(xx),
            "k--",
            lw=1,
            label=f"$1/(B_1^2 x + B_2)$: $B_1 = {fit.B1:#.3g}$, $B_2 = {fit.B2:#.3g}$",
        )
    ax.set_xlabel(r"$\gamma_0 / k_BT$")
    ax.set_ylabel(r"$A = \gamma_0/\gamma_{eff}$", color="C0")
    ax.legend(fontsize=8, frameon=False, loc="upper right")
    if short_edges is not None and np.isfinite(np.asarray(short_edges, dtype=float)).any():
        ax2 = ax.twinx()
        ax2.plot(x, 100 * np.asarray(short_edges, dtype=float), "s", color="C1", ms=4)
        ax2.set_ylabel("short edges on the interface (%)", color="C1")
    out = Path(path)
    fig.savefig(out, dpi=150)
    return out


def plot_collapse(path, spectra, fit=None, q_window=None) -> Path:
    """Rescaled spectra of several files on one plot (the paper's Fig. large_scale): each
    ``(label, q, y, y_err)`` with ``y = gamma0 L |h_k|^2 / kT`` (or ``L |h_k|^2``), the CWT
    line and the joint fit ``A / q^2``."""
    fig = _figure()
    ax = fig.add_subplot()
    ax.set_xscale("log")
    ax.set_yscale("log")
    qmin, qmax = np.inf, 0.0
    for i, (label, q, y, e) in enumerate(spectra):
        q, y, e = (np.asarray(v, dtype=np.float64) for v in (q, y, e))
        ok = (q > 0) & np.isfinite(y) & (y > 0)
        lower = np.minimum(np.nan_to_num(e[ok]), 0.999 * y[ok])
        ax.errorbar(
            q[ok],
            y[ok],
            yerr=[lower, np.nan_to_num(e[ok])],
            fmt="o",
            ms=3,
            lw=0.6,
            color=f"C{i % 10}",
            label=label,
        )
        if ok.any():
            qmin, qmax = min(qmin, q[ok].min()), max(qmax, q[ok].max())
    if np.isfinite(qmin):
        qq = np.geomspace(qmin, qmax, 200)
        ax.plot(qq, 1 / qq**2, "k:", lw=0.8, label="CWT, $A = 1$")
        if fit is not None and fit.success:
            a = fit.kt_over_gamma_eff
            lo, hi = fit.kt_over_gamma_eff_ci
            ax.plot(qq, a / qq**2, "k--", lw=1.2, label=f"fit {a:#.3g} [{lo:#.3g}, {hi:#.3g}]")
        if q_window is not None:
            ax.axvspan(q_window[0], q_window[1], color="0.9", zorder=0, lw=0)
    ax.set_xlabel("$q$")
    ax.set_ylabel(r"$\gamma_0 L |h_k|^2 / k_BT$")
    ax.legend(fontsize=7, frameon=False)
    out = Path(path)
    fig.savefig(out, dpi=150)
    return out

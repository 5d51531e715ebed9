"""Matplotlib figures.

matplotlib is imported inside the functions, with the non-interactive Agg backend, so importing
this module (and the command-line interface) stays cheap and works without a display.

Every axis carries its unit, taken from the file's length unit (``"um"``, ``"px"``, ``"cell"``;
µm is typeset): ``q`` in unit⁻¹, ``L <|h_k|^2>`` in unit³, the rescaled spectrum
``gamma0 L <|h_k|^2> / kT`` in unit² (``gamma0 / kT`` is an inverse length in 2-D, and the CWT
line ``1 / q^2`` is an area).  Spectra with more than ``bin_above`` (60) modes are drawn as
log-binned means with their standard errors (:func:`log_bin_spectrum`), the raw modes faint
behind them.  Each ``plot_*`` function writes a PNG; the ``_*_figure`` builders return the
:class:`matplotlib.figure.Figure` (the tests read its artists).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from interfacelab.errors import InputError

__all__ = [
    "fit_q_range",
    "fit_title",
    "fit_verdicts",
    "log_bin_spectrum",
    "plot_collapse",
    "plot_gap_width",
    "plot_sharpening",
    "plot_spectrum",
    "plot_windows",
    "plot_xi",
    "unit_text",
]

#: Spectra with more modes than this are drawn log-binned.
BIN_ABOVE = 60
#: Log bins per decade of ``q``.
BINS_PER_DECADE = 10

_UNIT_TEXT = {"um": "\u00b5m", "px": "px", "cell": "cell"}
_DPI = 150
_SHADE = "#dfe6ee"  # the fit range: a pale blue-grey, visible in the legend too


def _figure(figsize=(5.5, 4.2)):
    # An Agg canvas on a bare Figure: no pyplot, no global backend switch, no display needed.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig, path) -> Path:
    out = Path(path)
    fig.savefig(out, dpi=_DPI)
    return out


# --------------------------------------------------------------------------- units


def unit_text(units: str | None) -> str:
    """Printable form of a length unit: ``"um"`` -> ``"µm"``, ``"px"``, ``"cell"``; ``""``
    for an unknown (None or empty) unit."""
    if not units:
        return ""
    return _UNIT_TEXT.get(str(units), str(units))


def _power(units: str | None, n: int) -> str:
    # "µm$^{-1}$", "px$^{3}$", "µm"; "" without a unit.
    u = unit_text(units)
    if not u or n == 0:
        return ""
    return u if n == 1 else f"{u}$^{{{n}}}$"


def _label(symbol: str, units: str | None, n: int = 1) -> str:
    u = _power(units, n)
    return f"{symbol} ({u})" if u else symbol


def _q_label(units) -> str:
    return _label("$q$", units, -1)


def _spectrum_label(units, rescale: bool) -> str:
    if rescale:
        return _label(r"$\gamma_0 L\langle|h_k|^2\rangle / k_BT$", units, 2)
    return _label(r"$L\langle|h_k|^2\rangle$", units, 3)


def _time_label(time_units: str | None, symbol: str = "t") -> str:
    tu = "" if time_units is None else str(time_units)
    if tu in ("frame", "frames"):
        return "frame"
    return f"{symbol} ({unit_text(tu)})" if tu else symbol


def _num(v) -> float:
    if v is None:
        return float("nan")
    try:
        return float(v)
    except (TypeError, ValueError):
        return float("nan")


def _g(v, digits: int = 3) -> str:
    v = _num(v)
    return f"{v:#.{digits}g}".rstrip(".") if math.isfinite(v) else "n/a"


# --------------------------------------------------------------------------- binning


def log_bin_spectrum(q, y, y_err=None, *, per_decade: int = BINS_PER_DECADE):
    """Means of a spectrum in logarithmic bins of ``q``, with their standard errors.

    Modes with ``q > 0`` and a finite, positive ``y`` are put in ``per_decade`` bins per decade
    between the smallest and the largest ``q``; empty bins are dropped.  A bin of ``n`` modes
    has the mean ``y_b = sum(y) / n`` and, the modes being independent, the standard error
    ``sqrt(sum(y_err^2)) / n`` (NaN when a mode of the bin has no error).  It is drawn at
    ``q_b = mean(q^-2)^(-1/2)``, where a pure ``A / q^2`` spectrum's bin mean lies exactly on
    the line.

    Parameters
    ----------
    q : (K,) array_like of float64
        Wavevectors [1 / length].
    y : (K,) array_like of float64
        Spectrum, e.g. ``L <|h_k|^2>`` [length^3].
    y_err : (K,) array_like of float64, optional
        Standard errors of ``y`` (NaN where unknown).
    per_decade : int
        Bins per decade of ``q``.

    Returns
    -------
    q_b, y_b, y_b_err : (B,) float64 ndarray
        Bin positions [1 / length], means and standard errors [units of ``y``].
    count : (B,) int64 ndarray
        Modes in each bin.
    """
    qv = np.asarray(q, dtype=np.float64)
    yv = np.asarray(y, dtype=np.float64)
    ev = np.full_like(yv, np.nan) if y_err is None else np.asarray(y_err, dtype=np.float64)
    if qv.ndim != 1 or yv.shape != qv.shape or ev.shape != qv.shape:
        raise InputError(
            "`q`, `y` and `y_err` must be 1-D of equal length; got "
            f"{qv.shape}, {yv.shape} and {ev.shape}"
        )
    if int(per_decade) < 1:
        raise InputError(f"`per_decade` must be >= 1; got {per_decade!r}")
    ok = (qv > 0) & np.isfinite(qv) & np.isfinite(yv) & (yv > 0)
    qv, yv, ev = qv[ok], yv[ok], ev[ok]
    empty = np.zeros(0)
    if qv.size == 0:
        return empty, empty, empty, np.zeros(0, dtype=np.int64)
    lo, hi = float(qv.min()), float(qv.max())
    nb = max(1, int(math.ceil(per_decade * math.log10(hi / lo) - 1e-9))) if hi > lo else 1
    edges = lo * 10.0 ** (np.arange(nb + 1) / per_decade)
    idx = np.clip(np.searchsorted(edges, qv, side="right") - 1, 0, nb - 1)
    count = np.bincount(idx, minlength=nb)
    keep = count > 0
    n = count[keep].astype(np.float64)
    y_b = np.bincount(idx, weights=yv, minlength=nb)[keep] / n
    inv_q2 = np.bincount(idx, weights=qv**-2, minlength=nb)[keep] / n
    q_b = inv_q2**-0.5
    missing = np.bincount(idx, weights=(~np.isfinite(ev)).astype(np.float64), minlength=nb)
    e2 = np.bincount(idx, weights=np.where(np.isfinite(ev), ev, 0.0) ** 2, minlength=nb)
    y_b_err = np.sqrt(e2[keep]) / n
    y_b_err[missing[keep] > 0] = np.nan
    return q_b, y_b, y_b_err, count[keep].astype(np.int64)


def _bars(y, e):
    # Error bars for a log axis: no bar where unknown, the lower bar kept above zero.
    e = np.where(np.isfinite(e), e, 0.0)
    return [np.minimum(e, 0.999 * y), e]


def _draw_spectrum(ax, q, y, e, *, color="C0", label="data", bin_above=BIN_ABOVE, ms=3.5):
    """Modes as points with error bars, or, above ``bin_above`` modes, faint raw modes behind
    log-binned means.  Returns the (q, y) range drawn, or None when nothing is positive."""
    ok = (q > 0) & np.isfinite(y) & (y > 0)
    if not ok.any():
        return None
    qv, yv, ev = q[ok], y[ok], e[ok]
    if qv.size > bin_above:
        ax.plot(qv, yv, ".", ms=2.0, color=color, alpha=0.22, mew=0, zorder=1)
        if label == "data":  # a legend entry that can be seen: the raw dots are tiny
            ax.plot([], [], ".", ms=6, color=color, alpha=0.35, mew=0, label=f"{qv.size} modes")
        qb, yb, eb, _ = log_bin_spectrum(qv, yv, ev)
        ax.errorbar(
            qb,
            yb,
            yerr=_bars(yb, eb),
            fmt="o",
            ms=ms + 0.5,
            capsize=2,
            lw=0.9,
            color=color,
            mec="white",
            mew=0.5,
            zorder=3,
            label=(
                f"log-binned mean ± s.e. ({BINS_PER_DECADE}/decade)" if label == "data" else label
            ),
        )
    else:
        ax.errorbar(
            qv,
            yv,
            yerr=_bars(yv, ev),
            fmt="o",
            ms=ms,
            capsize=2,
            lw=0.8,
            color=color,
            zorder=3,
            label=label,
        )
    return float(qv.min()), float(qv.max())


def _legend(ax, **kw):
    # A white, borderless legend box: readable over the shaded fit range.
    leg = ax.legend(frameon=True, fancybox=False, framealpha=0.85, edgecolor="none", **kw)
    return leg


def _log_axes(ax):
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.tick_params(which="both", direction="in", top=True, right=True)


def _sparse_minor_labels(v, _pos=None) -> str:
    # Minor tick labels of a short log axis: only at 2 and 5 times a power of ten, as plain
    # numbers, so that they never overlap.
    if not v > 0:
        return ""
    m = v / 10.0 ** math.floor(math.log10(v) + 1e-9)
    return f"{v:g}" if any(abs(m - k) < 1e-6 for k in (2.0, 5.0)) else ""


def _tidy_log_ticks(ax):
    """On log axes spanning less than two decades, label the minor ticks at 2 and 5 only."""
    from matplotlib.ticker import FuncFormatter

    for axis, lim in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        if axis.get_scale() != "log" or not (lim[0] > 0 and lim[1] > 0):
            continue
        if abs(math.log10(lim[1] / lim[0])) < 2.0:
            axis.set_major_formatter(FuncFormatter(lambda v, _p=None: f"{v:g}"))
            axis.set_minor_formatter(FuncFormatter(_sparse_minor_labels))


# --------------------------------------------------------------------------- fit range


def fit_q_range(fit=None, summary: dict | None = None, q_range=None):
    """The ``q`` range of a fit, ``(q_min, q_max)`` [1 / length], or None.

    In order: an explicit ``q_range``; the key ``q_range`` of the fit's JSON dictionary
    ``summary``; the fit's (or the dictionary's) ``q_min`` and ``sqrt(q2_max)``.
    """
    if q_range is None and summary is not None:
        q_range = summary.get("q_range")
    if q_range is not None:
        lo, hi = (_num(v) for v in q_range)
        return (max(0.0, lo) if math.isfinite(lo) else 0.0), hi
    q2 = _num(_get(fit, summary, "q2_max"))
    if not (math.isfinite(q2) and q2 > 0):
        return None
    lo = _num(_get(fit, summary, "q_min", 0.0))
    return (max(0.0, lo) if math.isfinite(lo) else 0.0), math.sqrt(q2)


def _shade_range(ax, q_lo, q_hi, q_data_min, units, prefix=""):
    """Shade ``q_lo <= q <= q_hi`` (``q_lo = 0``: from the left edge), with a legend entry
    giving the range in wavelengths ``2 pi / q`` in the file's units."""
    u = unit_text(units)
    lam_lo = 2 * np.pi / q_hi
    if q_lo > 0:
        text = f"{prefix}fit range, λ = {lam_lo:.3g}–{2 * np.pi / q_lo:.3g}"
    else:
        text = f"{prefix}fit range, λ ≥ {lam_lo:.3g}"
    text += f" {u}" if u else ""
    left = q_lo if q_lo > 0 else q_data_min / 1.5
    ax.axvspan(left, q_hi, fc=_SHADE, ec="none", zorder=0, label=text)
    ax.axvline(q_hi, color="0.55", lw=0.8, ls=":", zorder=0)
    if q_lo > 0:
        ax.axvline(q_lo, color="0.55", lw=0.8, ls=":", zorder=0)
    return text


# --------------------------------------------------------------------------- fit verdicts


def _get(fit, summary, key, default=None):
    if summary is not None and key in summary and summary[key] is not None:
        return summary[key]
    if fit is not None and not isinstance(fit, dict):
        return getattr(fit, key, default)
    return default


def _chi2_p(fit, summary) -> float:
    """p-value of chi2_reduced: the fit's own (``chi2_p_value``) when it reports one, else
    from chi2 with ``n_modes - 1`` degrees of freedom (fit_cwt's definition)."""
    p = _num(_get(fit, summary, "chi2_p_value"))
    if math.isfinite(p):
        return p
    chi2 = _num(_get(fit, summary, "chi2_reduced"))
    dof = int(_num(_get(fit, summary, "n_modes", 0)) or 0) - 1
    if not (math.isfinite(chi2) and dof >= 1):
        return float("nan")
    from scipy.stats import chi2 as chi2_dist

    return float(chi2_dist.sf(chi2 * dof, dof))


def _max_share(fit, summary):
    dom = None if summary is None else summary.get("dominant_modes")
    if dom is None and callable(getattr(fit, "dominant_modes", None)):
        dom = fit.dominant_modes(1)
    if not dom:
        return None
    first = dom[0]
    return _num(first.get("share")), _num(first.get("q"))


def _short_rule(rule) -> str:
    """The first clause of the fit's range rule (up to the first comma or parenthesis), with
    ``um`` typeset and ``>=`` as ``≥``: the full sentence is in the JSON and the fit output."""
    if not rule:
        return ""
    import re

    text = re.split(r"[,(;]", str(rule), maxsplit=1)[0].strip()
    text = re.sub(r"\bum\b", "\u00b5m", text)
    for a, b in ((">=", "≥"), ("<=", "≤"), ("^2", "²")):
        text = text.replace(a, b)
    return text if len(text) <= 100 else text[:99] + "…"


def fit_verdicts(fit=None, summary: dict | None = None, *, units=None) -> tuple[list[str], bool]:
    """The lines of a fit plot's verdict box, and whether any of them is a warning.

    Reads the fit result (a :class:`~interfacelab.analysis.fit_cwt.CWTFit`) and, when given,
    its JSON dictionary ``summary`` (``fit cwt --json``: ``chi2_reduced``, a p-value key
    ``chi2_p_value`` if the fit reports one, ``n_modes``, ``equilibrated``,
    ``dominant_modes``, ``range_rule``, ``warnings``, ``length``, ``n_interfaces``).  Flagged
    (``(!)``, and ``True`` returned) at fit cwt's warning levels: p below ``CHI2_P_WARN``
    (0.001), not equilibrated, one mode holding more than ``DOMINANT_SHARE`` (half) of the
    information, any warning.
    """
    from interfacelab.analysis.fit_cwt import CHI2_P_WARN, DOMINANT_SHARE

    lines, bad = [], False
    n = int(_num(_get(fit, summary, "n_modes", 0)) or 0)
    length = _num(_get(fit, summary, "length"))
    n_if = _get(fit, summary, "n_interfaces")
    lines.append(f"{n} mode{'s' if n != 1 else ''} fitted")
    sample = []
    if math.isfinite(length):
        sample.append(f"L = {length:.5g}" + (f" {unit_text(units)}" if unit_text(units) else ""))
    if n_if is not None:
        sample.append(f"{int(n_if)} interface{'s' if int(n_if) != 1 else ''}")
    if sample:
        lines.append(", ".join(sample))
    chi2 = _num(_get(fit, summary, "chi2_reduced"))
    if math.isfinite(chi2):
        p = _chi2_p(fit, summary)
        pt = "" if not math.isfinite(p) else (f", p = {p:.2g}" if p >= 1e-4 else ", p < 1e-4")
        flag = math.isfinite(p) and p < CHI2_P_WARN
        bad |= flag
        lines.append(rf"$\chi^2_\mathrm{{red}}$ = {chi2:.2f}{pt}" + ("  (!)" if flag else ""))
    else:
        lines.append(r"$\chi^2_\mathrm{red}$: n/a (no errors or too few modes)")
    eq = summary.get("equilibrated", "missing") if summary is not None else "missing"
    if eq is True:
        lines.append("equilibrated in the fit range")
    elif eq is False:
        lines.append("NOT equilibrated in the fit range  (!)")
        bad = True
    elif eq is None:
        lines.append("equilibration not judged")
    share = _max_share(fit, summary)
    if share is not None and math.isfinite(share[0]):
        flag = share[0] > DOMINANT_SHARE
        bad |= flag
        u = _power(units, -1)
        at = f"q = {_g(share[1])}" + (f" {u}" if u else "")
        pct = f"largest mode share {100 * share[0]:.0f}%"
        lines.append(f"{pct}  (!)\n   at {at}" if flag else f"{pct} ({at})")
    rule = _short_rule(None if summary is None else summary.get("range_rule"))
    if rule:
        import textwrap

        lines.append("\n".join(textwrap.wrap(f"range: {rule}", 46, subsequent_indent="   ")))
    warns = _get(fit, summary, "warnings")
    if warns is not None:
        nw = len(warns)
        bad |= nw > 0
        more = " (printed by fit cwt)" if nw else ""
        lines.append(f"{nw} warning{'s' if nw != 1 else ''}{more}")
    return lines, bad


def fit_title(fit=None, summary: dict | None = None, *, units=None, kind: str = "CWT") -> str:
    """``"CWT fit: kT/γ_eff = 2.70 [2.35, 3.05] µm"`` from a fit or its JSON dictionary."""
    b = _num(_get(fit, summary, "kt_over_gamma_eff"))
    ci = _get(fit, summary, "kt_over_gamma_eff_ci") or (float("nan"), float("nan"))
    u = unit_text(units)
    text = (
        rf"{kind} fit: $k_BT/\gamma_\mathrm{{eff}}$ = {_g(b)} [{_g(ci[0])}, {_g(ci[1])}]"
    )
    return text + (f" {u}" if u else "")


# --------------------------------------------------------------------------- spectrum


def _spectrum_figure(
    q,
    hk2,
    hk2_err,
    length: float,
    *,
    fit=None,
    kt=None,
    gamma0=None,
    title=None,
    units=None,
    summary=None,
    q_range=None,
    default_range: bool = False,
    bin_above: int = BIN_ABOVE,
):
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
    factor, rescale = _rescale(length, kt, gamma0)
    scale = factor / length  # gamma0/kT (1 when not rescaled): turns the fitted B into A
    yv, yerr = factor * hv, factor * ev

    have_fit = fit is not None and bool(_get(fit, summary, "success", True))
    if have_fit:
        # A fit plot: the legend and the verdicts in a column beside the axes, over no data.
        fig = _figure((8.2, 4.4))
        grid = fig.add_gridspec(1, 2, width_ratios=[3.0, 1.55])
        ax, side = fig.add_subplot(grid[0]), fig.add_subplot(grid[1])
        side.axis("off")
    else:
        fig = _figure()
        ax, side = fig.add_subplot(), None
    _log_axes(ax)
    drawn = _draw_spectrum(ax, qv, yv, yerr, bin_above=bin_above)
    qq = np.geomspace(drawn[0], drawn[1], 200) if drawn else np.zeros(0)
    rng = fit_q_range(fit, summary, q_range) if have_fit or q_range is not None else None
    if rng is None and not have_fit and units == "cell":
        rng = (0.0, math.sqrt(5.0))  # fit_cwt's default range in cell units
    if rng is not None and drawn:
        default = not have_fit and (q_range is None or default_range)
        _shade_range(ax, rng[0], rng[1], drawn[0], units, prefix="default " if default else "")
    if rescale and qq.size:
        ax.plot(qq, 1.0 / qq**2, "k--", lw=1, label="CWT, $A = 1$")
    if have_fit and qq.size:
        b = _num(_get(fit, summary, "kt_over_gamma_eff"))
        lo, hi = _get(fit, summary, "kt_over_gamma_eff_ci")
        if rescale:
            a, lo, hi = b * scale, _num(lo) * scale, _num(hi) * scale
            label = rf"fit, $A = \gamma_0/\gamma_\mathrm{{eff}}$ = {_g(a)} [{_g(lo)}, {_g(hi)}]"
        else:
            a = b
            label = r"fit $(k_BT/\gamma_\mathrm{eff})\,q^{-2}$"
        inside = np.ones(qq.size, dtype=bool)
        if rng is not None:
            inside = (qq >= rng[0]) & (qq <= rng[1])
        ax.plot(qq[inside], a / qq[inside] ** 2, "C3-", lw=1.5, label=label, zorder=4)
        ax.plot(qq[~inside], a / qq[~inside] ** 2, "C3:", lw=1.0, zorder=4)
    if drawn:
        # The axes follow the data, not the shading (a fit range may reach past the modes).
        ax.set_xlim(drawn[0] / 1.4, drawn[1] * 1.4)
    ax.set_xlabel(_q_label(units))
    ax.set_ylabel(_spectrum_label(units, rescale))
    _tidy_log_ticks(ax)
    if side is not None:
        fig.suptitle(title or fit_title(fit, summary, units=units), fontsize=11)
        handles, labels = ax.get_legend_handles_labels()
        side.legend(handles, labels, loc="upper left", fontsize=8, frameon=False,
                    borderaxespad=0.0)
        lines, bad = fit_verdicts(fit, summary, units=units)
        side.text(
            0.0,
            0.0,
            "\n".join(lines),
            transform=side.transAxes,
            ha="left",
            va="bottom",
            fontsize=8,
            linespacing=1.5,
            bbox={
                "boxstyle": "round,pad=0.5",
                "fc": "#fff4e0" if bad else "#f4f4f4",
                "ec": "#d08000" if bad else "0.7",
                "lw": 0.8,
            },
        )
    else:
        if title:
            ax.set_title(title, fontsize=10)
        _legend(ax, fontsize=7.5, loc="upper right")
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
    units: str | None = None,
    summary: dict | None = None,
    q_range=None,
    default_range: bool = False,
    bin_above: int = BIN_ABOVE,
) -> Path:
    """Log-log plot of the fluctuation spectrum with the capillary-wave prediction; writes a PNG.

    Plots ``L <|h_k|^2>`` [unit³] against ``q`` [unit⁻¹], or the rescaled
    ``gamma0 L <|h_k|^2> / kT`` [unit²] when both ``kt`` and ``gamma0`` are given (paper Fig.
    3), with error bars; above ``bin_above`` modes as log-binned means
    (:func:`log_bin_spectrum`) with the raw modes faint.  The CWT line (``1 / q^2`` when
    rescaled) and, with ``fit``, the fitted line, solid over the fit range, which is shaded
    (:func:`fit_q_range`; without a fit only in ``cell`` units, fit_cwt's default
    ``q^2 < 5``, or an explicit ``q_range``).  A fit plot is titled with the fitted
    ``kT/gamma_eff`` and its CI and carries the fit's verdicts (:func:`fit_verdicts`).

    Parameters
    ----------
    path : str or Path
        Output PNG file (written at 150 dpi).
    q : (K,) array_like of float64
        Wavevectors [1 / length].
    hk2, hk2_err : (K,) array_like of float64
        Mean ``<|h_k|^2>`` and its standard error (``hk2_err`` may be None or NaN) [length^2].
    length : float
        ``L`` [length].
    fit : CWTFit, optional
        A result of :func:`interfacelab.analysis.fit_cwt.fit_cwt`; its line and range are drawn.
    kt, gamma0 : float, optional
        With both, the spectrum is rescaled by ``gamma0 / kT`` and the CWT line ``1 / q^2`` drawn.
    title : str, optional
        Replaces the fit title (``"CWT fit: kT/γ_eff = …"``) or titles a spectrum.
    units : {"um", "px", "cell"}, optional
        The file's length unit, written on the axes.
    summary : dict, optional
        The fit's JSON dictionary (``fit cwt --json``), for ``q_range``, the p-value of
        ``chi2_reduced``, ``equilibrated``, ``warnings``, ``length``, ``n_interfaces``.
    q_range : (float, float), optional
        Shade this ``q`` range [1 / length] instead of the fit's.
    default_range : bool
        ``q_range`` is the default fit window (labelled "default fit range").
    bin_above : int
        Draw log-binned means above this many modes.

    Returns
    -------
    Path
        The file written.
    """
    fig = _spectrum_figure(
        q,
        hk2,
        hk2_err,
        length,
        fit=fit,
        kt=kt,
        gamma0=gamma0,
        title=title,
        units=units,
        summary=summary,
        q_range=q_range,
        default_range=default_range,
        bin_above=bin_above,
    )
    return _save(fig, path)


def _rescale(length, kt, gamma0) -> tuple[float, bool]:
    """(gamma0 L / kT, or L; whether rescaled), by
    :func:`~interfacelab.analysis.pooling.rescale_factor`."""
    from interfacelab.analysis.pooling import rescale_factor

    return rescale_factor(length, kt, gamma0), kt is not None and gamma0 is not None


# --------------------------------------------------------------------------- time windows


def _windows_figure(q, windows, length, *, kt=None, gamma0=None, time_units="", title=None,
                    units=None, bin_above=BIN_ABOVE):
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    qv = np.asarray(q, dtype=np.float64)
    factor, rescale = _rescale(length, kt, gamma0)
    fig = _figure()
    ax = fig.add_subplot()
    _log_axes(ax)
    t = np.asarray(windows.time, dtype=np.float64)
    norm = Normalize(vmin=float(t.min()), vmax=float(t.max()))
    cmap = colormaps["viridis_r"]
    for j in range(t.size):
        y = factor * np.asarray(windows.hk2[j], dtype=np.float64)
        ok = (qv > 0) & np.isfinite(y) & (y > 0)
        if int(ok.sum()) > bin_above:
            # Many modes: the binned means as a line (no bars: the windows overlap each other).
            qb, yb, _, _ = log_bin_spectrum(qv[ok], y[ok])
            ax.plot(qb, yb, "o-", ms=2.5, lw=0.8, color=cmap(norm(t[j])))
        else:
            ax.plot(qv[ok], y[ok], "o-", ms=2.5, lw=0.7, color=cmap(norm(t[j])))
    if rescale:
        ok = qv > 0
        ax.plot(qv[ok], 1.0 / qv[ok] ** 2, "k--", lw=1, label="CWT, $A = 1$")
        ax.legend(fontsize=8, frameon=False)
    bar = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax)
    bar.set_label("window centre, " + _time_label(time_units))
    ax.set_xlabel(_q_label(units))
    ax.set_ylabel(_spectrum_label(units, rescale))
    _tidy_log_ticks(ax)
    if title:
        ax.set_title(title, fontsize=10)
    return fig


def plot_windows(
    path,
    q,
    windows,
    length,
    *,
    kt=None,
    gamma0=None,
    time_units="",
    title=None,
    units=None,
    bin_above: int = BIN_ABOVE,
) -> Path:
    """Spectra of consecutive time windows, coloured from light (early) to dark (late).

    The paper's Fig. 4(a): the low-q modes grow towards the CWT line as the interface
    equilibrates.  ``windows`` is a :class:`~interfacelab.analysis.time_series.Windows`;
    ``units`` the file's length unit (axes as in :func:`plot_spectrum`); spectra of more than
    ``bin_above`` modes are drawn as their log-binned means.
    """
    fig = _windows_figure(
        q,
        windows,
        length,
        kt=kt,
        gamma0=gamma0,
        time_units=time_units,
        title=title,
        units=units,
        bin_above=bin_above,
    )
    return _save(fig, path)


def _xi_figure(q, windows, fits, power, length, *, kt=None, gamma0=None, time_units="",
               units=None, q_range=None, bin_above=BIN_ABOVE):
    fig = _figure((10, 4.2))
    ax1, ax2 = fig.subplots(1, 2)
    qv = np.asarray(q, dtype=np.float64)
    factor, rescale = _rescale(length, kt, gamma0)
    good = [j for j, f in enumerate(fits) if f.success and np.isfinite(f.xi)]
    j = good[len(good) // 2] if good else 0
    y = factor * np.asarray(windows.hk2[j], dtype=np.float64)
    e = factor * np.asarray(windows.hk2_err[j], dtype=np.float64)
    for ax in (ax1, ax2):
        _log_axes(ax)
    drawn = _draw_spectrum(ax1, qv, y, e, bin_above=bin_above, ms=3)
    if q_range is not None and drawn:
        _shade_range(ax1, float(q_range[0]), float(q_range[1]), drawn[0], units)
    f = fits[j]
    u1 = unit_text(units)
    if f.success and np.isfinite(f.xi) and drawn:
        qq = np.geomspace(drawn[0], drawn[1], 200)
        ax1.plot(
            qq,
            f.A / (qq**2 + f.xi**-2),
            "C3-",
            label=rf"$A/(q^2+\xi^{{-2}})$, $\xi$ = {_g(f.xi)}" + (f" {u1}" if u1 else ""),
        )
        ax1.plot(qq, f.A / qq**2, "k--", lw=0.8, label=r"$A/q^2$")
    if drawn:
        _legend(ax1, fontsize=7.5)
    ax1.set_xlabel(_q_label(units))
    ax1.set_ylabel(_spectrum_label(units, rescale))
    _tidy_log_ticks(ax1)
    tu = unit_text(time_units) if time_units not in ("frame", "frames") else ""
    ax1.set_title(
        f"window at t = {windows.time[j]:.4g}" + (f" {tu}" if tu else ""), fontsize=9
    )
    t = np.asarray(windows.time, dtype=np.float64)
    xi = np.array([fi.xi if fi.success else np.nan for fi in fits])
    lo = np.array([fi.xi_ci[0] if fi.success else np.nan for fi in fits])
    hi = np.array([fi.xi_ci[1] if fi.success else np.nan for fi in fits])
    show = np.isfinite(xi) & (xi > 0) & (t > 0)
    xs, his, los = xi[show], hi[show], np.nan_to_num(lo[show], nan=0.0)
    up = np.zeros_like(xs)
    np.subtract(his, xs, out=up, where=np.isfinite(his))  # unresolved: no upper bar
    down = np.clip(xs - los, 0, 0.999 * xs)
    ax2.errorbar(t[show], xs, yerr=[down, up], fmt="o", ms=3, lw=0.7, label=r"$\xi$ (95% CI)")
    if power is not None and power.success and show.any():
        tt = np.geomspace(t[show].min(), t[show].max(), 100)
        ax2.plot(
            tt,
            power.B * tt**power.alpha,
            "C3-",
            label=rf"$B t^\alpha$, $\alpha$ = {_g(power.alpha)} "
            rf"[{_g(power.alpha_ci[0])}, {_g(power.alpha_ci[1])}]",
        )
    ax2.axhline(float(length) / (2 * np.pi), color="0.5", ls=":", lw=0.8, label=r"$L/2\pi$")
    ax2.legend(fontsize=7.5, frameon=False)
    ax2.set_xlabel(_time_label(time_units))
    ax2.set_ylabel(_label(r"$\xi$", units, 1))
    _tidy_log_ticks(ax2)
    return fig


def plot_xi(
    path,
    q,
    windows,
    fits,
    power,
    length,
    *,
    kt=None,
    gamma0=None,
    time_units="",
    units=None,
    q_range=None,
    bin_above: int = BIN_ABOVE,
) -> Path:
    """Two panels as the paper's Fig. 4(b, c): one window's spectrum with its fit of
    ``A / (q^2 + xi^-2)`` (``q_range`` shaded when given), and ``xi(t)`` [unit] with the power
    law ``B t^alpha``.  Axes in the file's ``units`` as in :func:`plot_spectrum`."""
    fig = _xi_figure(
        q,
        windows,
        fits,
        power,
        length,
        kt=kt,
        gamma0=gamma0,
        time_units=time_units,
        units=units,
        q_range=q_range,
        bin_above=bin_above,
    )
    return _save(fig, path)


# --------------------------------------------------------------------------- sharpening


def _sharpening_figure(x, A, A_err, fit=None, short_edges=None, *, units=None, q_range=None):
    x = np.asarray(x, dtype=np.float64)
    a = np.asarray(A, dtype=np.float64)
    e = np.asarray(A_err, dtype=np.float64)
    fig = _figure()
    ax = fig.add_subplot()
    ax.set_xscale("log")
    ax.tick_params(which="both", direction="in", top=True)
    window = ""
    if q_range is not None:
        u = _power(units, -1)
        window = f" in ${_g(q_range[0])} \\leq q \\leq {_g(q_range[1])}$" + (f" {u}" if u else "")
    ax.errorbar(x, a, yerr=e, fmt="o", ms=4, color="C0", label="A" + window)
    if fit is not None and fit.success:
        xx = np.geomspace(x.min() / 1.5, x.max() * 1.5, 200)
        # B1^2 x is dimensionless: B1 is in unit^(1/2).
        b1 = _g(fit.B1) + (f" {unit_text(units)}$^{{1/2}}$" if unit_text(units) else "")
        ax.plot(
            xx,
            fit.predict(xx),
            "k--",
            lw=1,
            label=f"$1/(B_1^2 x + B_2)$: $B_1$ = {b1}, $B_2$ = {_g(fit.B2)}",
        )
    ax.set_xlabel(_label(r"$x = \gamma_0 / k_BT$", units, -1))
    ax.set_ylabel(r"$A = \gamma_0/\gamma_\mathrm{eff}$", color="C0")
    ax.legend(fontsize=7.5, frameon=False, loc="upper right")
    if short_edges is not None and np.isfinite(np.asarray(short_edges, dtype=float)).any():
        ax2 = ax.twinx()
        ax2.plot(x, 100 * np.asarray(short_edges, dtype=float), "s", color="C1", ms=4)
        ax2.set_ylabel("short edges on the interface (%)", color="C1")
    return fig


def plot_sharpening(path, x, A, A_err, fit=None, short_edges=None, *, units=None,
                    q_range=None) -> Path:
    """The sharpening factor ``A`` against ``gamma0/kT`` [unit⁻¹] with the fit of
    ``1/(B1^2 gamma0/kT + B2)`` (paper Fig. 5 inset; ``B1`` [unit^1/2] so that
    ``B1^2 gamma0/kT`` is dimensionless), the ``q`` window in the legend when given, and the
    short-edge fraction on a second axis when known."""
    fig = _sharpening_figure(x, A, A_err, fit, short_edges, units=units, q_range=q_range)
    return _save(fig, path)


# --------------------------------------------------------------------------- collapse


def _collapse_figure(spectra, fit=None, q_window=None, *, units=None, rescaled=True,
                     bin_above=BIN_ABOVE):
    fig = _figure()
    ax = fig.add_subplot()
    _log_axes(ax)
    qmin, qmax = np.inf, 0.0
    for i, (label, q, y, e) in enumerate(spectra):
        q, y, e = (np.asarray(v, dtype=np.float64) for v in (q, y, e))
        drawn = _draw_spectrum(
            ax, q, y, e, color=f"C{i % 10}", label=label, bin_above=bin_above, ms=3
        )
        if drawn:
            qmin, qmax = min(qmin, drawn[0]), max(qmax, drawn[1])
    if np.isfinite(qmin):
        qq = np.geomspace(qmin, qmax, 200)
        if rescaled:
            ax.plot(qq, 1 / qq**2, "k:", lw=0.8, label="CWT, $A = 1$")
        if fit is not None and fit.success:
            a = fit.kt_over_gamma_eff
            lo, hi = fit.kt_over_gamma_eff_ci
            what = "$A$" if rescaled else r"$k_BT/\gamma_\mathrm{eff}$"
            u = "" if rescaled or not unit_text(units) else f" {unit_text(units)}"
            ax.plot(
                qq, a / qq**2, "k--", lw=1.2, label=f"joint fit {what} = {_g(a)} "
                f"[{_g(lo)}, {_g(hi)}]{u}"
            )
        ax.set_xlim(qmin / 1.4, qmax * 1.4)
        if q_window is not None:
            _shade_range(ax, float(q_window[0]), float(q_window[1]), qmin, units)
        elif fit is not None and fit.success:
            rng = fit_q_range(fit)
            if rng is not None:
                _shade_range(ax, rng[0], rng[1], qmin, units)
    ax.set_xlabel(_q_label(units))
    ax.set_ylabel(_spectrum_label(units, rescaled))
    _tidy_log_ticks(ax)
    _legend(ax, fontsize=7)
    return fig


def plot_collapse(path, spectra, fit=None, q_window=None, *, units=None, rescaled=True,
                  bin_above: int = BIN_ABOVE) -> Path:
    """Rescaled spectra of several files on one plot (the paper's Fig. 3): each
    ``(label, q, y, y_err)`` with ``y = gamma0 L <|h_k|^2> / kT`` [unit²] (``rescaled``) or
    ``L <|h_k|^2>`` [unit³], the CWT line and the joint fit ``A / q^2``; the fit's ``q``
    window shaded.  Spectra of more than ``bin_above`` modes are drawn log-binned."""
    fig = _collapse_figure(
        spectra, fit, q_window, units=units, rescaled=rescaled, bin_above=bin_above
    )
    return _save(fig, path)


# --------------------------------------------------------------------------- scratch assays


def _gap_width_figure(time, width, *, units, time_units, title=None):
    t = np.asarray(time, dtype=np.float64)
    w = np.asarray(width, dtype=np.float64)
    if t.ndim != 1 or w.shape != t.shape:
        raise InputError(
            f"`time` and `width` must be 1-D of equal length; got {t.shape} and {w.shape}"
        )
    fig = _figure()
    ax = fig.add_subplot()
    ax.tick_params(which="both", direction="in", top=True, right=True)
    ok = np.isfinite(t) & np.isfinite(w)
    # The line breaks at unmeasured frames (NaN), so no width is drawn where none was measured.
    ax.plot(t, w, "o-", ms=4, lw=1.0, color="C0", label="measured")
    missing = np.isfinite(t) & ~np.isfinite(w)
    if missing.any():
        # Frames without two fronts: crosses on the time axis, so a break in the line is explained.
        nm = int(missing.sum())
        ax.plot(
            t[missing],
            np.zeros(nm),
            "x",
            color="0.5",
            ms=5,
            transform=ax.get_xaxis_transform(),
            clip_on=False,
            label=f"not measured ({nm} frame{'s' if nm > 1 else ''})",
        )
    if ok.any():
        ax.set_ylim(bottom=0.0, top=1.08 * float(np.max(w[ok])))
    ax.set_xlabel(_time_label(time_units or "frame"))
    ax.set_ylabel(_label("gap width", units, 1))
    if missing.any():
        ax.legend(fontsize=8, frameon=False)
    if title:
        ax.set_title(title, fontsize=10)
    return fig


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
    fig = _gap_width_figure(time, width, units=units, time_units=time_units, title=title)
    return _save(fig, path)

"""Interfacial width from the density profile of one cell type (paper, "Interfacial width").

The density of one cell type is averaged along y and fitted near each interface with

    rho(x) = 1/2 (1 + s erf((x - x0) / (sqrt(2) w))),

``s = +1`` where the density rises with x and ``s = -1`` where it falls (the convention here:
``w`` is the standard deviation of a Gaussian-distributed interface position).

Estimator
---------
*Profile.*  Cell centres are binned by their x distance ``d`` from a reference position of
the interface (wrapped periodically), in bins of width ``Delta = L / bins`` (about one cell
by default) centred on ``d = k Delta``.  The density in a bin is the fraction of its cells
of the chosen type (or the mean of a given indicator); with unit-area cells, counting
centres is counting area.  Each interface uses only the bins nearer to it than to the other
interface (the window ends half-way to the other interface on each side), so the two erfs
of the strip geometry never overlap in a fit.

*Model.*  The fitted model is the erf *averaged over each bin* (cells spread uniformly
within a bin), in closed form from ``int erf(u) du = u erf(u) + exp(-u^2) / sqrt(pi)``.
Fitting the erf at the bin centres instead would give ``sqrt(w^2 + Delta^2 / 12)``, 4 %
too wide at ``w = Delta = 1``.

*Fit.*  Binomial least squares over the bins: each bin weighted by ``n / (p (1 - p))`` with
``p`` the model density (one refit after an equal-weight start; ``p`` kept within ``0.5 / n``
of 0 and 1), parameters the offset of ``x0`` from the reference and ``w``.  Standard errors
are binomial (cells independent), inflated by the overdispersion ``phi`` when it exceeds 1:
the Pearson chi^2 per degree of freedom over the bins that expect at least one cell of each
type, so correlated cells, as neighbours in a tissue are, widen the error bars.  Bins are
treated as independent.  A width below a quarter of the bin width (a step inside one bin, as
for a flat interface between ordered cells) is not resolved by this estimator; the fit then
says so in its message.

*Frames.*  ``x`` may hold several frames; each is binned relative to its own reference
position (the interface's mean position then, as in the paper), and the counts are pooled
before one fit per interface.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from interfacelab.analysis._least_squares import positive_interval
from interfacelab.errors import InputError
from interfacelab.validation import require_positive

__all__ = ["ErfWidth", "erf_profile", "erf_width", "strip_edges"]

_Z95 = 1.959963984540054


@dataclass(frozen=True)
class ErfWidth:
    """Erf widths of the two interfaces of a strip; index 0 rising, index 1 falling.

    Attributes
    ----------
    width : (2,) float64 ndarray
        ``w`` of each interface [length].
    width_err : (2,) float64 ndarray
        Standard error of ``w`` (NaN if it could not be estimated).
    width_ci : (2, 2) float64 ndarray
        95 % confidence interval ``[lo, hi]`` of ``w``, normal in ``ln w`` (delta method:
        ``w exp(-+ 1.96 err / w)``), so ``0 < lo``; NaN where ``w`` or its error is not finite.
    center : (2,) float64 ndarray
        Fitted ``x0``: the reference position plus ``offset`` (for several frames, the
        references' mean plus ``offset``), in the convention of the given ``center``.
    center_err : (2,) float64 ndarray
        Standard error of ``x0`` (0 if the centre was fixed).
    offset : (2,) float64 ndarray
        Fitted ``x0`` relative to the reference positions.
    covariance : (2, 2, 2) float64 ndarray
        Covariance of ``(x0, w)`` of each interface.
    success : (2,) bool ndarray
        Whether each fit converged.
    message : tuple of str
        What went wrong for a failed fit, or a warning for a successful one (a width below
        a quarter of the bin width is not resolved); "" if all is well.
    direction : (2,) int64 ndarray
        ``[+1, -1]``: the density rises with x at interface 0 and falls at interface 1.
    bin_width : float
        ``Delta`` [length].
    profile_x : tuple of ndarray
        Per interface, bin centres relative to the reference position.
    profile : tuple of ndarray
        Per interface, the density in each bin (NaN for an empty bin).
    counts : tuple of ndarray
        Per interface, the number of cells in each bin.
    """

    width: np.ndarray
    width_err: np.ndarray
    width_ci: np.ndarray
    center: np.ndarray
    center_err: np.ndarray
    offset: np.ndarray
    covariance: np.ndarray
    success: np.ndarray
    message: tuple[str, str]
    direction: np.ndarray
    bin_width: float
    profile_x: tuple[np.ndarray, np.ndarray]
    profile: tuple[np.ndarray, np.ndarray]
    counts: tuple[np.ndarray, np.ndarray]


def erf_profile(lo, hi, x0: float, w: float, direction: int = 1) -> np.ndarray:
    """Mean of ``1/2 (1 + s erf((x - x0) / (sqrt(2) w)))`` over each bin ``[lo, hi]``.

    Parameters
    ----------
    lo, hi : array_like of float64
        Bin edges (``hi > lo``) [length].
    x0, w : float
        Interface position and width (``w > 0``) [length].
    direction : {1, -1}
        Rising (+1) or falling (-1) with x.

    Returns
    -------
    ndarray of float64
        The bin-averaged profile; tends to the point profile as ``hi - lo -> 0``.
    """
    from scipy.special import erf

    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    s = math.sqrt(2.0) * w

    def antiderivative(x):
        u = (x - x0) / s
        return s * (u * erf(u) + np.exp(-(u * u)) / math.sqrt(math.pi))

    return 0.5 + 0.5 * direction * (antiderivative(hi) - antiderivative(lo)) / (hi - lo)


# ---------------------------------------------------------------------------- validation


def _as_frames(x) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("`x` must be a real array of shape (N,) or (F, N)") from None
    if a.ndim not in (1, 2) or a.shape[-1] == 0:
        raise InputError(f"`x` must have shape (N,) or (F, N) with N >= 1; got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError("`x` must be finite; got NaN or infinite values")
    return a.reshape(-1, a.shape[-1])


def _as_indicator(values, shape: tuple[int, int], cell_type: int) -> np.ndarray:
    v = np.asarray(values)
    f, n = shape
    if v.shape not in ((n,), (f, n)) and not (v.ndim == 2 and v.shape == (1, n)):
        raise InputError(
            f"`types_or_indicator` must have shape ({n},) or ({f}, {n}) like `x`; got {v.shape}"
        )
    if v.dtype == np.bool_:
        ind = v.astype(np.float64)
    elif np.issubdtype(v.dtype, np.integer):
        ind = (v == cell_type).astype(np.float64)
    elif np.issubdtype(v.dtype, np.floating):
        ind = v.astype(np.float64)
        if not np.all((ind >= 0) & (ind <= 1)):
            raise InputError("`types_or_indicator` as floats must lie in [0, 1] (an indicator)")
    else:
        raise InputError(
            f"`types_or_indicator` must be integer types, bool or float; got dtype {v.dtype}"
        )
    return np.broadcast_to(ind.reshape(-1, n), shape)


def _as_centres(center, n_frames: int) -> np.ndarray:
    try:
        c = np.asarray(center, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("`center` must be a real array of shape (2,) or (F, 2)") from None
    if c.shape == (2,):
        c = np.broadcast_to(c, (n_frames, 2))
    if c.shape != (n_frames, 2):
        raise InputError(f"`center` must have shape (2,) or ({n_frames}, 2); got {c.shape}")
    if not np.all(np.isfinite(c)):
        raise InputError("`center` must be finite")
    return c


def _as_bins(bins, box: float) -> int:
    if bins is None:
        return max(8, int(math.floor(box + 0.5)))
    if isinstance(bins, bool) or not float(bins).is_integer() or int(bins) < 8:
        raise InputError(f"`bins` must be an integer >= 8; got {bins!r}", option="bins")
    return int(bins)


# ---------------------------------------------------------------------------- estimator


def strip_edges(x, indicator, box: float, *, pooled: bool = False) -> np.ndarray:
    """Rising and falling edges ``(F, 2)`` of a periodic strip of high ``indicator``.

    The strip's centre is the circular mean of x weighted by the indicator, its width the
    indicator's mean times L; the edges are the centre -+ half the width, in ``[0, L)``.
    ``pooled``: one estimate from all frames together, shape ``(1, 2)``.

    Raises
    ------
    InputError
        If the indicator shows no strip (its first circular moment is below 0.1 of its
        value for a sharp strip).
    """
    x = np.asarray(x, dtype=np.float64).reshape(-1, np.shape(x)[-1])
    ind = np.broadcast_to(np.asarray(indicator, dtype=np.float64).reshape(-1, x.shape[1]), x.shape)
    if pooled:
        x, ind = x.reshape(1, -1), ind.reshape(1, -1)
    total = ind.sum(axis=1)
    z = (ind * np.exp(2j * np.pi * x / box)).sum(axis=1)
    frac = total / x.shape[1]
    sharp = np.sinc(frac) * total  # |z| of a sharp strip holding the same fraction
    if np.any(total == 0) or np.any(np.abs(z) < 0.1 * sharp) or np.any(frac >= 1):
        raise InputError(
            "`types_or_indicator` shows no strip of the chosen type (all one type, or mixed); "
            "pass `center`"
        )
    mid = np.angle(z) * box / (2 * np.pi)
    half = 0.5 * frac * box
    return np.mod(np.column_stack([mid - half, mid + half]), box)


def _fit_one(lo, hi, rho, counts, direction, lims, fix_center):
    """Least-squares fit of the bin-averaged erf; returns (x0, w, cov (2,2), ok, message)."""
    from scipy.optimize import OptimizeWarning, curve_fit

    ok_bins = counts > 0
    lo, hi, rho, n = lo[ok_bins], hi[ok_bins], rho[ok_bins], counts[ok_bins]
    n_par = 1 if fix_center else 2
    if lo.size <= n_par:
        return np.nan, np.nan, np.full((2, 2), np.nan), False, "too few occupied bins"
    delta = float(np.median(hi - lo))
    w_max = max(lims[1] - lims[0], delta)
    # start: w from the number of bins in the transition, x0 at the reference
    mid = np.count_nonzero((rho > 0.1) & (rho < 0.9))
    w0 = float(np.clip(0.4 * mid * delta, 0.25 * delta, 0.5 * w_max))
    lims_lo = [1e-9 * delta] if fix_center else [lims[0], 1e-9 * delta]
    lims_hi = [w_max] if fix_center else [lims[1], w_max]

    def model(_, *par):
        return erf_profile(lo, hi, 0.0 if fix_center else par[0], par[-1], direction)

    par = [w0] if fix_center else [0.0, w0]
    # binomial least squares: weights from the binomial variance of the current model
    # (first pass: equal per-cell weights)
    var = np.full(lo.size, 0.25)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OptimizeWarning)
        try:
            for _ in range(2):
                par, pcov = curve_fit(
                    model,
                    lo,
                    rho,
                    p0=par,
                    sigma=np.sqrt(var / n),
                    absolute_sigma=True,
                    bounds=(lims_lo, lims_hi),
                )
                p_model = model(None, *par)
                p = np.clip(p_model, 0.5 / n, 1.0 - 0.5 / n)
                var = p * (1.0 - p)
        except (RuntimeError, ValueError) as exc:
            return np.nan, np.nan, np.full((2, 2), np.nan), False, f"fit failed: {exc}"
    # overdispersion: Pearson chi^2 per degree of freedom over the bins that expect at least
    # one cell of each kind (saturated bins carry no information on it); never below 1
    informative = np.minimum(p_model, 1.0 - p_model) * n >= 1.0
    dof = np.count_nonzero(informative) - len(par)
    if dof > 0:
        r = rho - p_model
        phi = float(np.sum((n * r * r / var)[informative]) / dof)
        pcov = pcov * max(phi, 1.0)
    if fix_center:
        x0, w = 0.0, float(par[0])
        cov = np.zeros((2, 2))
        cov[1, 1] = pcov[0, 0]
    else:
        x0, w = float(par[0]), float(par[1])
        cov = pcov
    if w < 0.25 * delta:
        msg = (
            f"w = {w:.3g} is below the resolution of bins of width {delta:.3g} (a step within "
            "one bin); width_err is not meaningful"
        )
    elif not np.all(np.isfinite(cov)):
        msg = "covariance could not be estimated"
    else:
        msg = ""
    return x0, w, np.asarray(cov, dtype=np.float64), True, msg


def erf_width(
    x,
    types_or_indicator,
    box: float,
    *,
    center=None,
    bins: int | None = None,
    cell_type: int = 0,
    fix_center: bool = False,
) -> ErfWidth:
    """Erf widths of both interfaces of a periodic strip from the density profile along x.

    Parameters
    ----------
    x : (N,) or (F, N) array_like of float64
        x coordinates of the cell centres, one row per frame [length].
    types_or_indicator : (N,) or (F, N) array_like
        Integer cell types (the density is that of ``cell_type``), or a bool / float
        indicator in [0, 1] of the cells counted.
    box : float
        Side L of the periodic box.
    center : (2,) or (F, 2) array_like of float64, optional
        Reference positions of the rising and the falling interface of each frame (e.g. the
        mean x of the traced interfaces); x is measured from them, and the fitted ``x0`` is
        an offset from them.  Default: one reference for all frames, the edges of the pooled
        strip from :func:`strip_edges` (per-frame estimates would add their own noise to the
        width; pass per-frame centres to follow interfaces that drift).
    bins : int, optional
        Number of bins across the box, ``Delta = L / bins``; default ``round(L)`` (about one
        cell per bin in cell units).
    cell_type : int
        The type whose density is profiled, when integer types are given.
    fix_center : bool
        Fix ``x0`` at the reference (fit ``w`` only, as the paper's "x relative to the mean
        location of the interface"); default fits the offset too.

    Returns
    -------
    ErfWidth
        Index 0: the interface where the density rises with x; index 1: where it falls.  For
        type 0 of the strip geometry these are interfaces 0 and 1 of
        :func:`interfacelab.extract.snapshots.trace_voronoi_interfaces`.

    Raises
    ------
    InputError
        Bad shapes or values; no strip when ``center`` is not given.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(1)
    >>> L, w = 32.0, 1.5
    >>> x = rng.uniform(0, L, (50, 2000))
    >>> h0, h1 = rng.normal(0, w, (2,) + x.shape)
    >>> types = (np.mod(x - h0, L) >= L / 2 + h1 - h0).astype(int)  # type 0 in [h0, L/2 + h1)
    >>> fit = erf_width(x, types, L, center=[0.0, L / 2])
    >>> bool(np.all(np.abs(fit.width - w) < 0.05))
    True
    """
    xf = _as_frames(x)
    n_frames, n = xf.shape
    box = require_positive("box", box)
    ind = _as_indicator(types_or_indicator, xf.shape, cell_type)
    n_bins = _as_bins(bins, box)
    delta = box / n_bins
    if center is None:
        ref = np.broadcast_to(strip_edges(xf, ind, box, pooled=True), (n_frames, 2))
    else:
        ref = _as_centres(center, n_frames)
    # extent of the high-density strip (rising -> falling, going +x) and of the low one
    w_high = np.mod(ref[:, 1] - ref[:, 0], box)
    w_low = box - w_high
    direction = np.array([1, -1], dtype=np.int64)

    out = {k: [] for k in ("x0", "w", "cov", "ok", "msg", "px", "rho", "n")}
    for k, s in enumerate(direction):
        d = np.mod(xf - ref[:, k : k + 1] + 0.5 * box, box) - 0.5 * box
        ext_neg = 0.5 * (w_low if s > 0 else w_high).min()
        ext_pos = 0.5 * (w_high if s > 0 else w_low).min()
        k_neg = int(math.floor(ext_neg / delta - 0.5 + 1e-9))
        k_pos = int(math.floor(ext_pos / delta - 0.5 + 1e-9))
        centres = np.arange(-k_neg, k_pos + 1) * delta
        edges = np.append(centres - 0.5 * delta, centres[-1] + 0.5 * delta)
        counts = np.histogram(d.ravel(), edges)[0].astype(np.float64)
        sums = np.histogram(d.ravel(), edges, weights=ind.ravel())[0]
        with np.errstate(invalid="ignore", divide="ignore"):
            rho = sums / counts
        x0, w, cov, ok, msg = _fit_one(
            edges[:-1], edges[1:], rho, counts, int(s), (-ext_neg, ext_pos), fix_center
        )
        for key, val in zip(
            ("x0", "w", "cov", "ok", "msg", "px", "rho", "n"),
            (x0, w, cov, ok, msg, centres, rho, counts.astype(np.int64)),
            strict=True,
        ):
            out[key].append(val)

    width = np.array(out["w"])
    cov = np.array(out["cov"])
    err = np.sqrt(np.diagonal(cov, axis1=1, axis2=2))
    width_err = err[:, 1]
    # symmetric in ln w (delta method), so the interval of this positive quantity stays > 0
    ci = np.array(
        [positive_interval(w, e, _Z95) for w, e in zip(width, width_err, strict=True)]
    ).reshape(-1, 2)
    # mean reference per interface, unwrapped relative to the first frame
    mean_ref = ref[0] + np.mean(np.mod(ref - ref[0] + 0.5 * box, box) - 0.5 * box, axis=0)
    offset = np.array(out["x0"])
    return ErfWidth(
        width=width,
        width_err=width_err,
        width_ci=ci,
        center=mean_ref + offset,
        center_err=err[:, 0],
        offset=offset,
        covariance=cov,
        success=np.array(out["ok"], dtype=bool),
        message=tuple(out["msg"]),
        direction=direction,
        bin_width=float(delta),
        profile_x=tuple(out["px"]),
        profile=tuple(out["rho"]),
        counts=tuple(out["n"]),
    )

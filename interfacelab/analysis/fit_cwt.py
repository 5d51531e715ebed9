"""Capillary-wave-theory fit of the low-q fluctuation spectrum.

Model (paper eq. 4): ``L <|h_k|^2> = B / q^2`` with ``B = kT / gamma_eff``, fitted to
the modes with ``q^2 < q2_max``.  When ``kt`` and ``gamma0`` are known the sharpening factor
``A = gamma0 / gamma_eff = (gamma0 / kT) B`` is reported too (Fig. 3).

Weighted fit (default)
    Each averaged ``|h_k|^2`` is close to Gamma distributed (a mean of exponential variables), so
    its standard error is proportional to its *expected* value.  Weights from each mode's own
    sample error ``1 / hk2_err_k^2`` would favour modes that came out low and bias ``B`` low.
    Instead each mode keeps its relative error ``r_k = hk2_err_k / hk2_k`` (for a scale family
    the sample CV is independent of the sample mean) and its error bar is taken from the fitted
    model, ``sigma_k = model_k r_k``; the weights are iterated from the fitted model until ``B``
    converges.  The standard error is the heteroscedasticity-robust sandwich estimate with the
    small-sample leverage correction (HC3), because the weights are themselves estimates; the
    interval is symmetric in ``ln B`` (``B exp(-+ t se / B)``, Student t with ``K - 1`` degrees
    of freedom), so it never reaches 0.  See ``docs/spectrum.md`` for the derivation and the
    measured coverage.
Unweighted fit (``weighted=False``)
    Ordinary least squares of ``L hk2`` against ``1 / q^2`` with the residual-based standard
    error that MATLAB's ``fit`` reports (the interval is again taken symmetric in ``ln B``).
    That interval is too narrow when the low-q modes dominate (they have the largest values and
    the largest scatter).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from interfacelab.analysis._least_squares import as_1d as _as_1d
from interfacelab.analysis._least_squares import positive_interval
from interfacelab.errors import InputError
from interfacelab.validation import require_positive

__all__ = ["CWTFit", "FitRange", "choose_fit_range", "default_fit_range", "fit_cwt"]

_MAX_ITER = 100
_RTOL = 1e-12

#: Default ``q^2`` limit in cell units (paper Fig. 3).
CELL_Q2_MAX = 5.0
#: Shortest wavelength fitted on images, pixels (no resolution information at all).
MIN_WAVELENGTH_PX = 8.0
#: The shortest wavelength fitted on images is at least this many smoothing scales.
SIGMA_FACTOR = 4.0
#: Blur multiplies ``L |h_k|^2`` by ``exp(-q^2 s^2)``; modes attenuated below this are left out.
#: At 0.95 the kept modes read on average about 1.7% low (``ln(1 / 0.95) / 3``); at 0.9, 3.5%.
MIN_TRANSFER = 0.95
#: ``lambda >= BLUR_FACTOR s`` keeps ``exp(-q^2 s^2) >= MIN_TRANSFER``: 2 pi / sqrt(-ln 0.95) =
#: 27.7.
BLUR_FACTOR = 2.0 * math.pi / math.sqrt(-math.log(MIN_TRANSFER))
#: ``chi2_reduced`` whose p-value is below this is reported as poor.
CHI2_P_WARN = 1e-3
#: A mode holding more than this share of the fit's information is reported.
DOMINANT_SHARE = 0.5


@dataclass(frozen=True)
class CWTFit:
    """Result of :func:`fit_cwt`.

    Attributes
    ----------
    kt_over_gamma_eff : float
        Fitted ``B = kT / gamma_eff`` [length]; NaN only when ``success`` is False.
    kt_over_gamma_eff_ci : (float, float)
        Confidence interval of ``B`` at level ``confidence``, ``B exp(-+ t se / B)``: both ends
        > 0.
    kt_over_gamma_eff_err : float
        Standard error of ``B``.
    A, A_ci : float or None, (float, float) or None
        ``gamma0 / gamma_eff = (gamma0 / kT) B`` and its interval, when ``kt`` and ``gamma0``
        were given.
    q2_max : float
        Modes with ``q^2 < q2_max`` were fitted.
    n_modes : int
        Number of modes fitted.
    weighted : bool
        Weighted (model-proportional errors) or ordinary least squares.
    iterations : int
        Weight iterations until ``B`` converged (1 for the unweighted fit).
    chi2_reduced : float
        ``sum(((L hk2 - model) / sigma)^2) / (n_modes - 1)`` with ``sigma = model r_k`` (the
        relative errors of ``hk2_err``); about 1 when the scatter matches the error bars.  NaN
        when no errors are available or ``n_modes < 2``.
    success : bool
    message : str
        Why the fit failed, or notes (modes dropped, errors assumed).
    q_min : float
        Modes with ``q >= q_min`` were fitted (0 without a lower bound).
    mode_q, mode_share : (n_modes,) float64 ndarray
        The fitted modes' ``q`` and each one's share of the fit's information
        (``w_k x_k^2 / sum w x^2``, ``x = 1/q^2``, the leverage): which modes dominate ``B``.
    notes : tuple of str
        The notes of ``message`` one by one.
    """

    kt_over_gamma_eff: float
    kt_over_gamma_eff_ci: tuple[float, float]
    kt_over_gamma_eff_err: float
    A: float | None
    A_ci: tuple[float, float] | None
    q2_max: float
    n_modes: int
    weighted: bool
    iterations: int
    chi2_reduced: float
    success: bool
    message: str
    q_min: float = 0.0
    mode_q: np.ndarray = field(default_factory=lambda: np.zeros(0))
    mode_share: np.ndarray = field(default_factory=lambda: np.zeros(0))
    notes: tuple = ()

    @property
    def chi2_p_value(self) -> float:
        """P-value of ``chi2_reduced`` (chi^2 law, ``n_modes - 1`` dof); NaN without one."""
        if not (math.isfinite(self.chi2_reduced) and self.n_modes >= 2):
            return float("nan")
        from scipy.stats import chi2 as chi2_dist

        dof = self.n_modes - 1
        return float(chi2_dist.sf(self.chi2_reduced * dof, dof))

    def dominant_modes(self, n: int = 3) -> list[dict]:
        """The ``n`` modes with the largest share of the fit, largest first."""
        order = np.argsort(-self.mode_share, kind="stable")[:n]
        return [{"q": float(self.mode_q[i]), "share": float(self.mode_share[i])} for i in order]

    def to_dict(self) -> dict:
        """JSON-ready dictionary of plain Python types (NaN becomes None)."""

        def num(v):
            if v is None:
                return None
            v = float(v)
            return v if math.isfinite(v) else None

        def pair(p):
            return None if p is None else [num(p[0]), num(p[1])]

        fitted = self.fitted_q_range()

        return {
            "kt_over_gamma_eff": num(self.kt_over_gamma_eff),
            "kt_over_gamma_eff_ci": pair(self.kt_over_gamma_eff_ci),
            "kt_over_gamma_eff_err": num(self.kt_over_gamma_eff_err),
            "A": num(self.A),
            "A_ci": pair(self.A_ci),
            "q2_max": float(self.q2_max),
            "n_modes": int(self.n_modes),
            "weighted": bool(self.weighted),
            "iterations": int(self.iterations),
            "chi2_reduced": num(self.chi2_reduced),
            "chi2_p_value": num(self.chi2_p_value),
            "success": bool(self.success),
            "message": str(self.message),
            "q_min": float(self.q_min),
            "fitted_q_range": fitted,
            "fitted_wavelength_range": (
                None if fitted is None else [2.0 * math.pi / q for q in reversed(fitted)]
            ),
            "dominant_modes": self.dominant_modes(),
        }

    def fitted_q_range(self) -> list[float] | None:
        """``[q_lo, q_hi]`` of the modes the fit used [1 / length]; None without modes.

        The window (``q_min``, ``q2_max``) bounds these; it can be much wider than what a
        spectrum holds (a ``--q-range`` from 0.01), so the fitted wavelengths are reported
        from the modes themselves.
        """
        q = np.asarray(self.mode_q, dtype=float)
        q = q[np.isfinite(q) & (q > 0)]
        return None if q.size == 0 else [float(q.min()), float(q.max())]


@dataclass(frozen=True)
class FitRange:
    """The window of modes a CWT fit uses, and the rule that chose it.

    Attributes
    ----------
    q_min : float
        Modes with ``q >= q_min`` [1 / length] (0: from the longest wave).
    q2_max : float
        Modes with ``q^2 < q2_max`` [1 / length^2].
    rule : str
        One sentence saying which rule set the window (shown to the user and in JSON).
    q_max : float or None
        The upper end as stated (inclusive windows keep ``q2_max`` a hair above
        ``q_max^2``); None: ``sqrt(q2_max)``.
    """

    q_min: float
    q2_max: float
    rule: str
    q_max: float | None = None

    @classmethod
    def inclusive(cls, q_min: float, q_max: float, rule: str) -> FitRange:
        """The window ``q_min <= q <= q_max``."""
        return cls(float(q_min), float(q_max) ** 2 * (1.0 + 1e-12), rule, float(q_max))

    def q_range(self, q_lowest: float) -> tuple[float, float]:
        """``(q_lo, q_hi)``: ``q_min``, or ``q_lowest`` (the spectrum's first mode) without one."""
        hi = self.q_max if self.q_max is not None else math.sqrt(self.q2_max)
        return (self.q_min if self.q_min > 0 else float(q_lowest), hi)

    def wavelength_range(self, q_lowest: float) -> tuple[float, float]:
        """``(lambda_min, lambda_max) = 2 pi / (q_hi, q_lo)`` [length]."""
        lo, hi = self.q_range(q_lowest)
        return (2.0 * math.pi / hi, 2.0 * math.pi / lo if lo > 0 else math.inf)


def _param(params: dict, key: str) -> float | None:
    v = params.get(key)
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) and v > 0 else None


def default_fit_range(units: str, params: dict, *, length: float, n_points=None) -> FitRange:
    """Default fit window from a file's units and resolution.

    Parameters
    ----------
    units : str
        Length unit of the spectrum: ``"cell"`` (simulations), ``"px"`` or ``"um"``.
    params : dict
        The file's ``/parameters``.  Images carry ``px_per_unit`` and ``sigma_px`` (the
        smoothing scale, pixels), and where known ``psf_px`` (optics, Gaussian sigma, pixels)
        and ``edge_width_px`` (the blur width of the boundary measured on the frames, pixels).
    length : float
        Span ``L`` of the spectrum [length].
    n_points : int, optional
        Samples of the spectrum's grid over ``L`` (used only without any pixel scale).

    Returns
    -------
    FitRange

    Notes
    -----
    * Cell units without image parameters (simulations): ``q^2 < 5``.
    * Images: wavelengths ``lambda >= max(8 px, 4 sigma_eff, BLUR_FACTOR s)`` up to the span,
      ``sigma_eff = sqrt(sigma_px^2 + psf_px^2)``.  A traced contour of an edge blurred by a
      Gaussian of width ``s`` is the interface convolved with it, so ``L |h_k|^2`` is
      multiplied by ``exp(-q^2 s^2)``; ``lambda >= 2 pi s / sqrt(-ln 0.95) = 27.7 s`` keeps
      that factor >= 0.95 (the fit is limited to those modes, not corrected: evenly weighted
      modes up to that limit read about ``ln(1 / 0.95) / 3 = 1.7%`` low).  ``s`` is the measured
      ``edge_width_px``; without it, ``sigma_eff`` (the smoothing alone blurs the edge that
      much, so it is a lower bound).  In cell units from images the window is also kept
      within ``q^2 < 5``.
    * Traced points in px (no resolution known): ``lambda >= 8 px``.  Other units without a
      pixel scale: ``lambda >= 8`` grid spacings ``L / n_points`` (or ``q^2 < 5`` without
      ``n_points``).
    """
    px_per_unit = _param(params, "px_per_unit")
    sigma = _param(params, "sigma_px")
    if px_per_unit is None and units == "px":
        px_per_unit = 1.0
    if sigma is not None and px_per_unit is not None:
        psf = _param(params, "psf_px")
        edge = _param(params, "edge_width_px")
        sigma_eff = math.hypot(sigma, psf or 0.0)
        s = edge if edge is not None else sigma_eff
        candidates = {
            f"{MIN_WAVELENGTH_PX:g} px": MIN_WAVELENGTH_PX,
            f"4 sigma_eff = {SIGMA_FACTOR * sigma_eff:.4g} px": SIGMA_FACTOR * sigma_eff,
            f"{BLUR_FACTOR:.1f} s = {BLUR_FACTOR * s:.4g} px": BLUR_FACTOR * s,
        }
        which = max(candidates, key=candidates.get)
        lam_px = candidates[which]
        lam = lam_px / px_per_unit
        blur = (
            f"s = edge_width_px = {s:.3g} px, measured on the frames"
            if edge is not None
            else "s = sigma_eff: edge width not measured, a lower bound"
        )
        in_units = "" if units == "px" else f" = {lam:.4g} {units}"
        rule = (
            f"images: wavelengths >= {which}{in_units} up to the span, the longest of 8 px, "
            f"4 sigma_eff and {BLUR_FACTOR:.1f} s (sigma_eff = sqrt(sigma_px^2 + psf_px^2) = "
            f"{sigma_eff:.3g} px, sigma_px = {sigma:g}, psf_px = "
            f"{'unknown' if psf is None else f'{psf:g}'}; {blur}), so that the blur "
            f"transfer exp(-q^2 s^2) >= {MIN_TRANSFER:g} on every fitted mode (the fit is "
            "limited to them, not corrected)"
        )
        if units == "cell" and (2.0 * math.pi / lam) ** 2 > CELL_Q2_MAX:
            return FitRange(0.0, CELL_Q2_MAX, rule + f"; in cell units also q^2 < {CELL_Q2_MAX:g}")
        return FitRange.inclusive(0.0, 2.0 * math.pi / lam, rule)
    if units == "cell":
        return FitRange(0.0, CELL_Q2_MAX, f"cell units: q^2 < {CELL_Q2_MAX:g} (the default)")
    if px_per_unit is not None:
        lam = MIN_WAVELENGTH_PX / px_per_unit
        scale = "" if units == "px" else f" (= {lam:.4g} {units})"
        return FitRange.inclusive(
            0.0,
            2.0 * math.pi / lam,
            f"no resolution information: wavelengths >= {MIN_WAVELENGTH_PX:g} px{scale} up "
            "to the span; give --q-range if the edge is blurred",
        )
    if n_points:
        lam = MIN_WAVELENGTH_PX * float(length) / int(n_points)
        return FitRange.inclusive(
            0.0,
            2.0 * math.pi / lam,
            f"no pixel scale for units {units!r}: wavelengths >= 8 grid spacings "
            f"(8 L/n = {lam:.4g} {units}) up to the span; give --q-range",
        )
    return FitRange(
        0.0,
        CELL_Q2_MAX,
        f"no resolution information for units {units!r}: q^2 < {CELL_Q2_MAX:g}; give --q-range",
    )


def choose_fit_range(
    units: str,
    params: dict,
    *,
    length: float,
    n_points=None,
    q2_max: float | None = None,
    q_range: tuple[float, float] | None = None,
) -> FitRange:
    """The fit window: ``q_range`` (inclusive) or ``q2_max`` when given, else the default.

    ``q_range`` overrides ``q2_max``; without either, :func:`default_fit_range`.
    """
    if q_range is not None:
        lo, hi = float(q_range[0]), float(q_range[1])
        return FitRange.inclusive(lo, hi, f"--q-range {lo:g},{hi:g} given")
    if q2_max is not None:
        q2 = require_positive("q2_max", q2_max)
        return FitRange(0.0, q2, f"--q2-max {q2:g} given: q^2 < {q2:g}")
    return default_fit_range(units, params, length=length, n_points=n_points)


def _failed(msg, q2_max, n_modes, weighted, scale, q_min=0.0) -> CWTFit:
    nan = float("nan")
    return CWTFit(
        kt_over_gamma_eff=nan,
        kt_over_gamma_eff_ci=(nan, nan),
        kt_over_gamma_eff_err=nan,
        A=None if scale is None else nan,
        A_ci=None if scale is None else (nan, nan),
        q2_max=q2_max,
        n_modes=n_modes,
        weighted=weighted,
        iterations=0,
        chi2_reduced=nan,
        success=False,
        message=msg,
        q_min=q_min,
    )


def fit_cwt(
    q,
    hk2,
    hk2_err,
    length: float,
    *,
    q2_max: float = CELL_Q2_MAX,
    weighted: bool = True,
    kt: float | None = None,
    gamma0: float | None = None,
    confidence: float = 0.95,
    q_min: float = 0.0,
) -> CWTFit:
    """Fit ``L <|h_k|^2> = B / q^2`` (``B = kT / gamma_eff``) to the modes with ``q^2 < q2_max``.

    Parameters
    ----------
    q : (K,) array_like of float64
        Wavevectors [1 / length].
    hk2 : (K,) array_like of float64
        Averaged ``|h_k|^2`` (one-sided, not doubled: docs/notation.md) [length^2].
    hk2_err : (K,) array_like of float64 or None
        Standard errors of ``hk2``, e.g. from
        :func:`~interfacelab.analysis.spectrum.average_spectrum`.  Only their ratio to
        ``hk2`` is used.  If None or all NaN (a single sample), every mode is given the same
        relative error.
    length : float
        ``L``, the length the spectrum was computed over [length].
    q2_max : float, optional
        Upper limit of ``q^2`` of the fitted modes (strict), default 5 (paper Fig. 3).
    weighted : bool, optional
        Weighted fit with model-proportional errors (default), or ordinary least squares.
    kt, gamma0 : float, optional
        Temperature and explicit line tension; with both, ``A = gamma0 / gamma_eff`` is reported.
    confidence : float, optional
        Confidence level of the intervals, default 0.95.
    q_min : float, optional
        Lower limit of ``q`` (inclusive), for a window of q: with ``q2_max = q_max^2`` it
        fits ``q_min <= q < q_max`` (the paper's two regimes, small and large scales).

    Returns
    -------
    CWTFit
        ``success`` is False, with a message, when fewer than 2 usable modes lie below
        ``q2_max`` (no interval can be formed) or the data are unusable.

    Raises
    ------
    InputError
        Bad shapes or parameter values (``length``, ``q2_max``, ``kt``, ``gamma0``, ``confidence``).

    Examples
    --------
    >>> import numpy as np
    >>> q = 2 * np.pi * np.arange(1, 9) / 16
    >>> fit = fit_cwt(q, 0.1 / (16 * q**2), 0.01 / (16 * q**2), 16.0)
    >>> round(fit.kt_over_gamma_eff, 12), fit.n_modes
    (0.1, 5)
    """
    qv = _as_1d("q", q, None)
    k = qv.shape[0]
    hv = _as_1d("hk2", hk2, k)
    ev = np.full(k, np.nan) if hk2_err is None else _as_1d("hk2_err", hk2_err, k)
    length = require_positive("length", length)
    q2_max = require_positive("q2_max", q2_max)
    try:
        confidence = float(confidence)
    except (TypeError, ValueError):
        raise InputError(f"`confidence` must be a number; got {confidence!r}") from None
    if not 0.0 < confidence < 1.0:
        raise InputError(f"`confidence` must be in (0, 1); got {confidence!r}", option="confidence")
    scale = None
    if kt is not None and gamma0 is not None:
        scale = require_positive("gamma0", gamma0) / require_positive("kt", kt)
    elif kt is not None:
        require_positive("kt", kt)
    elif gamma0 is not None:
        require_positive("gamma0", gamma0)
    weighted = bool(weighted)

    q_min = float(q_min)
    if not (math.isfinite(q_min) and q_min >= 0):
        raise InputError(f"`q_min` must be >= 0; got {q_min!r}", option="q_range")
    in_range = np.isfinite(qv) & (qv > 0) & (qv * qv < q2_max) & (qv >= q_min)
    n_range = int(np.count_nonzero(in_range))
    window = f"{q_min:g} <= q < {math.sqrt(q2_max):.4g}" if q_min > 0 else f"q^2 < {q2_max:g}"
    if n_range == 0:
        return _failed(f"no modes with {window}", q2_max, 0, weighted, scale, q_min)
    usable = in_range & np.isfinite(hv) & (hv > 0)
    notes = []
    if np.count_nonzero(usable) < n_range:
        notes.append(
            f"{n_range - int(np.count_nonzero(usable))} modes with hk2 <= 0 or NaN dropped"
        )
    rel = ev / hv
    have_err = usable & np.isfinite(rel) & (rel > 0)
    if weighted or np.any(have_err):
        if not np.any(have_err):
            rel = np.ones(k)
            if weighted:
                notes.append("hk2_err unavailable; equal relative errors assumed")
        elif weighted:
            dropped = int(np.count_nonzero(usable & ~have_err))
            if dropped:
                notes.append(f"{dropped} modes without a usable hk2_err dropped")
            usable = have_err
    n_modes = int(np.count_nonzero(usable))
    if n_modes < 2:
        msg = f"{n_modes} usable mode(s) with {window}; at least 2 are needed"
        return _failed("; ".join([msg, *notes]), q2_max, n_modes, weighted, scale, q_min)

    x = 1.0 / qv[usable] ** 2
    y = length * hv[usable]
    r = rel[usable]
    have_chi2 = bool(np.all(np.isfinite(r)))
    if weighted:
        b, var, iterations, converged, w = _weighted(x, y, r)
    else:
        b, var, iterations, converged = _ordinary(x, y)
        w = np.ones_like(x)
    info = w * x * x
    share = info / info.sum()
    chi2 = float("nan")
    if have_chi2:
        chi2 = float(np.sum(((y - b * x) / (b * x * r)) ** 2) / (n_modes - 1))

    from scipy.stats import chi2 as chi2_dist
    from scipy.stats import t as student_t

    dof = n_modes - 1
    p_chi2 = float(chi2_dist.sf(chi2 * dof, dof)) if math.isfinite(chi2) else math.nan
    if p_chi2 < CHI2_P_WARN:
        notes.append(
            f"poor fit: chi2_reduced = {chi2:.3g} with {dof} dof, p = {p_chi2:.2g}: the modes "
            "scatter more than their errors allow (the spectrum may deviate from B/q^2 in the "
            "window, e.g. blur or sharpening, or the errors are too small because frames are "
            "correlated); the interval comes from the scatter"
        )
    err = math.sqrt(var)
    ci = positive_interval(
        b, err, float(student_t.ppf(0.5 + confidence / 2.0, n_modes - 1))
    )
    if not math.isfinite(err):
        notes.append(
            "one mode carries the whole fit (leverage 1): no finite interval from the scatter"
        )
    success = bool(converged and math.isfinite(b) and math.isfinite(err) and b > 0)
    if not converged:
        notes.insert(0, f"weights did not converge in {_MAX_ITER} iterations")
    elif not b > 0:
        notes.insert(0, "fitted kT/gamma_eff is not positive")
    return CWTFit(
        kt_over_gamma_eff=float(b),
        kt_over_gamma_eff_ci=(float(ci[0]), float(ci[1])),
        kt_over_gamma_eff_err=float(err),
        A=None if scale is None else float(scale * b),
        A_ci=None if scale is None else (float(scale * ci[0]), float(scale * ci[1])),
        q2_max=q2_max,
        n_modes=n_modes,
        weighted=weighted,
        iterations=iterations,
        chi2_reduced=chi2,
        success=success,
        message="; ".join(notes) if notes else "ok",
        q_min=q_min,
        mode_q=qv[usable].copy(),
        mode_share=share,
        notes=tuple(notes),
    )


def _ordinary(x: np.ndarray, y: np.ndarray) -> tuple[float, float, int, bool]:
    """OLS of y = B x through the origin; residual-based variance (MATLAB ``fit``)."""
    sxx = float(np.sum(x * x))
    b = float(np.sum(x * y) / sxx)
    s2 = float(np.sum((y - b * x) ** 2) / (x.shape[0] - 1))
    return b, s2 / sxx, 1, True


def _weighted(x: np.ndarray, y: np.ndarray, r: np.ndarray):
    """WLS of y = B x with sigma_k = B x_k r_k, weights iterated from the model.

    Returns B, its sandwich variance with the small-sample (HC3) leverage correction, the
    number of iterations, convergence and the final weights.
    """
    b = float(np.sum(x * y) / np.sum(x * x))  # start from OLS
    converged = False
    iterations = 0
    w = np.ones_like(x)
    while iterations < _MAX_ITER and not converged:
        iterations += 1
        sigma = np.abs(b) * x * r
        w = 1.0 / sigma**2
        b_new = float(np.sum(w * x * y) / np.sum(w * x * x))
        converged = abs(b_new - b) <= _RTOL * abs(b_new)
        b = b_new
    swxx = float(np.sum(w * x * x))
    resid = y - b * x
    lev = w * x * x / swxx  # leverage of each mode (its share of the information)
    if np.any(lev >= 1.0 - 1e-12):
        return b, math.inf, iterations, converged, w
    var = float(np.sum((w * x * resid / (1.0 - lev)) ** 2) / swxx**2)
    return b, var, iterations, converged, w

"""Approach to equilibrium: the correlation length xi(t) of a spectrum and its power-law growth.

Before the low-q modes have equilibrated the rescaled spectrum bends over below a wavevector
``1 / xi(t)``; the paper fits each time window with (eq. 15, Fig. 4)

    y_k = (gamma0 L / kT) <|h_k(t)|^2> = A / (q_k^2 + xi(t)^-2),

which reduces to the capillary-wave spectrum ``A / q^2`` (eq. 4) when
``xi >> 1 / q``.  When ``gamma0`` and ``kT`` are unknown, ``y = L <|h_k|^2>`` may be fitted
instead and ``A`` is then ``kT / gamma_eff`` [length].  The fitted ``xi(t)`` grows as a power law
``xi(t) = B t^alpha`` over a range of times, and a system of size ``L`` has equilibrated once
``xi >> L / (2 pi)`` (paper, discussion of Fig. 4); :func:`equilibration_time` turns a
power-law fit into the time at which ``xi = factor L / (2 pi)``.

Statistics (both fits)
    Weighted least squares with the given standard errors as ``sigma``.  The parameter
    covariance is ``(J^T W J)^-1`` scaled by ``max(1, chi2_reduced)``: the error bars are
    trusted when the scatter is consistent with them, and inflated when the points scatter more
    than they allow (model mismatch, or errors underestimated because frames are correlated),
    but never shrunk.  Intervals are Student t with ``n - 2`` degrees of freedom: Wald
    intervals (for the positive ``A`` and ``B`` in their logarithms, so they stay above 0),
    except for ``xi``, whose interval is the profile (``Delta chi^2``) interval of ``xi^-2``
    with the same critical value ``t^2 max(1, chi2_reduced)`` (see :func:`fit_xi`).
    The measured coverage on synthetic data is in ``tests/unit/test_fit_xi.py``.

    ``sigma`` is used as given.  An averaged ``|h_k|^2`` is close to Gamma distributed, so a
    mode's *sample* standard error is correlated with its value; with few frames per window,
    errors from each mode's own scatter weight the modes that came out low more and bias ``A``
    low (``fit_cwt`` iterates model-based errors for that reason).  Pass errors proportional to
    a smooth estimate of the spectrum when that matters.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from interfacelab.analysis._least_squares import as_1d as _as_1d
from interfacelab.analysis._least_squares import frozen as _frozen
from interfacelab.analysis._least_squares import inverse_normal as _inverse_normal
from interfacelab.analysis._least_squares import num as _num
from interfacelab.analysis._least_squares import positive_interval
from interfacelab.errors import InputError
from interfacelab.validation import require_fraction, require_interval, require_positive

__all__ = ["XiFit", "PowerLawFit", "fit_xi", "fit_power_law", "equilibration_time"]

UNRESOLVED = "xi not resolved: the spectrum is CWT-like over the range (xi >> 1/q_min)"
FLAT = "xi not resolved from below: the spectrum is flat over the range (xi << 1/q_max)"


def _pair(p) -> list:
    return [_num(p[0]), _num(p[1])]


def _matrix(m: np.ndarray) -> list:
    return [[_num(v) for v in row] for row in np.asarray(m)]


@dataclass(frozen=True, eq=False)
class XiFit:
    """Result of :func:`fit_xi` for one time window (read-only).

    Attributes
    ----------
    A : float
        Amplitude of ``A / (q^2 + xi^-2)``: ``gamma0 / gamma_eff`` for a spectrum rescaled by
        ``gamma0 L / kT``, ``kT / gamma_eff`` [length] for ``L <|h_k|^2>``.  NaN only when
        ``success`` is False.
    A_ci : (float, float)
        Confidence interval of ``A`` at level ``confidence`` (Student t, ``n_modes - 2`` dof),
        symmetric in ``ln A``: both ends > 0.
    xi : float
        Correlation length [length]; ``inf`` when the best fit is the pure ``A / q^2`` law.
    xi_ci : (float, float)
        Confidence interval of ``xi``: the profile interval of ``u = xi^-2`` (see
        :func:`fit_xi`) mapped through ``xi = u^-1/2``.  The upper end is ``inf`` when the data
        are consistent with the pure ``A / q^2`` law (``message`` says ``xi not resolved``), the
        lower end 0 when they are consistent with a flat spectrum (``xi << 1 / q_max``).
    cov : (2, 2) ndarray
        Covariance of ``(A, xi)`` (delta method from ``(A, xi^-2)``), scaled by
        ``max(1, chi2_reduced)``.  When ``xi`` is infinite the ``xi`` variance is ``inf`` and the
        cross terms are NaN.
    n_modes : int
        Number of modes fitted.
    chi2_reduced : float
        ``sum(((y - model) / y_err)^2) / (n_modes - 2)``; about 1 when the scatter matches the
        error bars.
    success : bool
    message : str
        ``"ok"``, why the fit failed, or notes (modes dropped, ``xi`` not resolved, large chi2).
    """

    A: float
    A_ci: tuple[float, float]
    xi: float
    xi_ci: tuple[float, float]
    cov: np.ndarray
    n_modes: int
    chi2_reduced: float
    success: bool
    message: str

    @property
    def A_err(self) -> float:
        """Standard error of ``A`` (square root of ``cov[0, 0]``)."""
        return float(math.sqrt(self.cov[0, 0])) if self.cov[0, 0] >= 0 else float("nan")

    @property
    def xi_err(self) -> float:
        """Standard error of ``xi`` by the delta method (``inf`` when ``xi`` is infinite).

        ``xi_err / xi`` is the standard error of ``ln xi``, the ``sigma`` that
        :func:`fit_power_law` uses.
        """
        return float(math.sqrt(self.cov[1, 1])) if self.cov[1, 1] >= 0 else float("nan")

    def to_dict(self) -> dict:
        """JSON-ready dictionary of plain Python types (NaN and inf become None)."""
        return {
            "A": _num(self.A),
            "A_ci": _pair(self.A_ci),
            "xi": _num(self.xi),
            "xi_ci": _pair(self.xi_ci),
            "cov": _matrix(self.cov),
            "n_modes": int(self.n_modes),
            "chi2_reduced": _num(self.chi2_reduced),
            "success": bool(self.success),
            "message": str(self.message),
        }


@dataclass(frozen=True, eq=False)
class PowerLawFit:
    """Result of :func:`fit_power_law`: ``xi(t) = B t^alpha`` (read-only).

    Attributes
    ----------
    B : float
        Prefactor [length / time^alpha]; NaN only when ``success`` is False.
    B_ci : (float, float)
        Confidence interval of ``B``: ``exp`` of the Student-t interval of ``ln B``.
    alpha : float
        Exponent (the paper finds about 0.4 for Brownian and 0.8 for molecular dynamics).
    alpha_ci : (float, float)
        Confidence interval of ``alpha`` (Student t, ``n_points - 2`` dof).
    cov : (2, 2) ndarray
        Covariance of ``(ln B, alpha)``, scaled by ``max(1, chi2_reduced)``.  Note: of ``ln B``,
        not ``B``; ``var(B) ~ B^2 cov[0, 0]``.
    n_points : int
        Number of times fitted.
    chi2_reduced : float
        ``sum(((ln xi - ln B - alpha ln t) / (xi_err / xi))^2) / (n_points - 2)``.
    success : bool
    message : str
        ``"ok"``, why the fit failed, or notes (points dropped, large chi2).
    """

    B: float
    B_ci: tuple[float, float]
    alpha: float
    alpha_ci: tuple[float, float]
    cov: np.ndarray
    n_points: int
    chi2_reduced: float
    success: bool
    message: str

    def predict(self, t) -> np.ndarray:
        """``B t^alpha`` at the times ``t`` (array_like, > 0) [length]."""
        return self.B * np.asarray(t, dtype=np.float64) ** self.alpha

    def to_dict(self) -> dict:
        """JSON-ready dictionary of plain Python types (NaN and inf become None)."""
        return {
            "B": _num(self.B),
            "B_ci": _pair(self.B_ci),
            "alpha": _num(self.alpha),
            "alpha_ci": _pair(self.alpha_ci),
            "cov": _matrix(self.cov),
            "n_points": int(self.n_points),
            "chi2_reduced": _num(self.chi2_reduced),
            "success": bool(self.success),
            "message": str(self.message),
        }


def _t_quantile(confidence: float, dof: int) -> float:
    from scipy.stats import t as student_t

    return float(student_t.ppf(0.5 + confidence / 2.0, dof))


def _chi2_note(chi2: float, dof: int, what: str) -> str | None:
    from scipy.stats import chi2 as chi2_dist

    if math.isfinite(chi2) and chi2_dist.sf(chi2 * dof, dof) < 1e-3:
        return (
            f"chi2_reduced = {chi2:.3g}: the {what} scatter more than their errors allow; "
            "intervals inflated by sqrt(chi2_reduced)"
        )
    return None


def _nan_pair() -> tuple[float, float]:
    return (float("nan"), float("nan"))


def _xi_failed(msg: str, n_modes: int) -> XiFit:
    nan = float("nan")
    return XiFit(
        A=nan,
        A_ci=_nan_pair(),
        xi=nan,
        xi_ci=_nan_pair(),
        cov=_frozen(np.full((2, 2), nan)),
        n_modes=n_modes,
        chi2_reduced=nan,
        success=False,
        message=msg,
    )


def fit_xi(q, y, y_err, *, q_range=None, confidence: float = 0.95) -> XiFit:
    """Fit ``y = A / (q^2 + xi^-2)`` (paper eq. 15) to one time window of a spectrum.

    Parameters
    ----------
    q : (K,) array_like of float64
        Wavevectors ``2 pi k / L`` [1 / length].
    y : (K,) array_like of float64
        Rescaled spectrum ``(gamma0 L / kT) <|h_k|^2>`` [length^2, with ``A`` dimensionless],
        or ``L <|h_k|^2>`` [length^3] when ``gamma0`` and ``kT`` are unknown (then
        ``A = kT / gamma_eff`` [length]).
    y_err : (K,) array_like of float64
        Standard errors of ``y`` (same units), used as ``sigma`` of the weighted fit.
    q_range : (float, float), optional
        Fit the modes with ``q_lo <= q <= q_hi`` (inclusive; ``q_hi`` may be ``inf``).  Default:
        all finite ``q > 0``.
    confidence : float, optional
        Level of the intervals, default 0.95.

    Returns
    -------
    XiFit
        ``success`` is False, with a message, when fewer than 3 usable modes are in range or
        the optimiser fails.  Modes with non-finite or non-positive ``y`` or ``y_err`` are
        dropped (noted in ``message``).

    Raises
    ------
    InputError
        Bad shapes, ``q_range`` or ``confidence``.

    Notes
    -----
    The fit is weighted nonlinear least squares (``scipy.optimize.least_squares``, ``trf``) in
    ``(A, u)`` with ``u = xi^-2 >= 0``, so ``xi > 0`` always, and ``u = 0`` (``xi = inf``) is the
    capillary-wave limit, reached continuously.  The start is the straight line through the
    two lowest-q and the two highest-q modes in ``1 / y = q^2 / A + u / A``.

    The covariance of ``(A, u)`` is ``(J^T W J)^-1`` with ``W = diag(y_err^-2)``, scaled by
    ``s = max(1, chi2_reduced)``, and mapped to ``(A, xi)`` by the delta method.  The interval of
    ``A`` is symmetric in ``ln A``, ``A exp(-+ t sigma_A / A)`` with Student t at ``n_modes - 2``
    degrees of freedom, so it stays above 0 (``A +- t sigma_A`` to first order).  The
    interval of ``u`` is ``{u >= 0 : chi2_min(u) - chi2_min <= t^2 s}`` with ``chi2_min(u)``
    minimised over ``A`` (in closed form, ``A`` enters linearly); it equals ``u +- t sigma_u``
    where the model is linear in ``u`` and stays right where it is not: for ``xi << 1 / q_max``
    (``u >> q^2``) ``A`` and ``u`` are nearly degenerate and a Wald interval on ``u`` would reach
    ``u = 0`` although the data exclude the ``A / q^2`` law.  The interval of ``xi`` is that of
    ``u`` mapped through ``xi = u^-1/2``.

    When ``u = 0`` is inside the interval the data are consistent with the pure ``A / q^2`` law
    over the fitted range (``xi >> 1 / q_min``): the fit still succeeds, the upper end of
    ``xi_ci`` is ``inf`` and ``message`` says ``xi not resolved``.  When a flat spectrum
    (``u -> inf``) is inside it the lower end is 0 and ``message`` says so; when the best fit
    itself is flat, ``A`` and ``xi`` cannot be separated and ``success`` is False.

    Examples
    --------
    >>> import numpy as np
    >>> q = 2 * np.pi * np.arange(1, 51) / 100
    >>> y = 0.45 / (q**2 + 10.0**-2)
    >>> fit = fit_xi(q, y, 0.1 * y)
    >>> round(fit.A, 9), round(fit.xi, 9), fit.n_modes
    (0.45, 10.0, 50)
    """
    qv = _as_1d("q", q, None, "q")
    k = qv.shape[0]
    yv = _as_1d("y", y, k, "q")
    ev = _as_1d("y_err", y_err, k, "q")
    confidence = require_fraction("confidence", confidence)
    q_interval = require_interval("q_range", q_range, low=0.0, open_above=True)
    lo, hi = q_interval or (0.0, math.inf)

    in_range = np.isfinite(qv) & (qv > 0) & (qv >= lo) & (qv <= hi)
    n_range = int(np.count_nonzero(in_range))
    usable = in_range & np.isfinite(yv) & (yv > 0) & np.isfinite(ev) & (ev > 0)
    n = int(np.count_nonzero(usable))
    notes = []
    if n < n_range:
        notes.append(f"{n_range - n} modes with non-finite or non-positive y or y_err dropped")
    if n < 3:
        where = "" if q_range is None else f" in q_range = [{lo:g}, {hi:g}]"
        msg = f"{n} usable mode(s){where}; at least 3 are needed"
        return _xi_failed("; ".join([msg, *notes]), n)

    order = np.argsort(qv[usable], kind="stable")
    q2 = qv[usable][order] ** 2
    yy = yv[usable][order]
    sig = ev[usable][order]

    p0 = _xi_start(q2, yy, sig)

    def resid(p):
        return (p[0] / (q2 + p[1]) - yy) / sig

    def jac(p):
        d = 1.0 / (q2 + p[1])
        return np.column_stack((d / sig, -p[0] * d * d / sig))

    from scipy.optimize import least_squares

    res = least_squares(
        resid,
        p0,
        jac=jac,
        bounds=([0.0, 0.0], [np.inf, np.inf]),
        method="trf",
        x_scale="jac",
        ftol=1e-12,
        xtol=1e-12,
        gtol=1e-12,
        max_nfev=2000,
    )
    p = np.array(res.x, dtype=np.float64)
    j = jac(p)
    s_u0 = math.sqrt(_inverse_normal(j)[1, 1])  # NaN when singular: no snapping
    if p[1] < 1e-6 * s_u0:
        # trf only approaches the bound u = 0; put it there (the pure A / q^2 law, xi = inf,
        # with A its weighted linear fit).
        f = 1.0 / (q2 * sig)
        p = np.array([float(np.sum(f * yy / sig) / np.sum(f * f)), 0.0])
        j = jac(p)
    a, u = float(p[0]), float(p[1])
    dof = n - 2
    chi2 = float(np.sum(resid(p) ** 2) / dof)
    cov_au = _inverse_normal(j) * max(1.0, chi2)
    flat = _profile_chi2(q2, yy / sig, sig, math.inf) <= chi2 * dof * (1 + 1e-12)
    ok = bool(res.status > 0 and a > 0 and np.all(np.isfinite(cov_au)) and not flat)
    if not ok:
        if res.status <= 0:
            why = res.message
        elif flat or u > q2[-1]:
            why = (
                "xi < 1/q_max: the spectrum is flat over the range (it does not fall with q), "
                "so A and xi are not separately determined"
            )
        else:
            why = "singular or non-finite covariance"
        return _xi_failed("; ".join([f"fit failed: {why}", *notes]), n)

    note = _chi2_note(chi2, dof, "modes")
    if note:
        notes.append(note)
    tq = _t_quantile(confidence, dof)
    sa = math.sqrt(cov_au[0, 0])
    u_lo, u_hi = _profile_interval(q2, yy / sig, sig, u, chi2 * dof, tq**2 * max(1.0, chi2))
    xi = 1.0 / math.sqrt(u) if u > 0 else math.inf
    xi_ci = (
        1.0 / math.sqrt(u_hi) if u_hi < math.inf else 0.0,
        1.0 / math.sqrt(u_lo) if u_lo > 0 else math.inf,
    )
    if u_lo <= 0:
        notes.insert(0, UNRESOLVED)
    if u_hi == math.inf:
        notes.insert(0, FLAT)
    if u > 0:
        dxi = -0.5 * u**-1.5
        tr = np.array([[1.0, 0.0], [0.0, dxi]])
        cov = tr @ cov_au @ tr.T
    else:
        cov = np.array([[cov_au[0, 0], np.nan], [np.nan, np.inf]])
    return XiFit(
        A=a,
        A_ci=positive_interval(a, sa, tq),
        xi=xi,
        xi_ci=xi_ci,
        cov=_frozen(cov),
        n_modes=n,
        chi2_reduced=chi2,
        success=True,
        message="; ".join(notes) if notes else "ok",
    )


def _profile_chi2(q2: np.ndarray, ys: np.ndarray, sig: np.ndarray, u: float) -> float:
    """chi^2 minimised over A at fixed u (A enters linearly); ``u = inf``: a flat spectrum."""
    f = 1.0 / sig if u == math.inf else 1.0 / ((q2 + u) * sig)
    sf = float(np.sum(f * ys))
    return float(np.sum(ys * ys) - sf * sf / np.sum(f * f))


def _profile_interval(q2, ys, sig, u_hat, chi2_min, crit) -> tuple[float, float]:
    """``{u >= 0 : chi2_profile(u) - chi2_min <= crit}``, as (u_lo, u_hi); u_hi may be inf."""
    from scipy.optimize import brentq

    def excess(u):
        return _profile_chi2(q2, ys, sig, u) - chi2_min - crit

    if excess(0.0) <= 0:
        u_lo = 0.0
    else:
        u_lo = float(brentq(excess, 0.0, u_hat, xtol=1e-14 * u_hat, rtol=1e-12))
    if excess(math.inf) <= 0:
        return u_lo, math.inf
    # Bracket above u_hat on a log scale, then solve in log u.
    lo = math.log(u_hat) if u_hat > 0 else math.log(1e-6 * float(q2[0]))
    hi = lo
    for _ in range(200):
        hi += math.log(4.0)
        if excess(math.exp(hi)) > 0:
            break
    else:  # pragma: no cover - excess(inf) > 0 guarantees a sign change
        return u_lo, math.inf
    u_hi = math.exp(brentq(lambda v: excess(math.exp(v)), lo, hi, xtol=1e-12, rtol=1e-12))
    return u_lo, u_hi


def _xi_start(q2: np.ndarray, y: np.ndarray, sig: np.ndarray) -> np.ndarray:
    """Start (A, u): the line 1/y = q^2/A + u/A through the two lowest- and highest-q modes.

    It is checked against a coarse log grid of u (A profiled out), whose best point replaces it
    when it fits better, so that a poor two-point estimate cannot leave the fit in the wrong
    basin.
    """
    ql, qh = float(np.mean(q2[:2])), float(np.mean(q2[-2:]))
    zl, zh = float(np.mean(1.0 / y[:2])), float(np.mean(1.0 / y[-2:]))
    slope = (zh - zl) / (qh - ql) if qh > ql else 0.0
    u0 = 0.0
    if slope > 0:
        u0 = (zl - slope * ql) / slope
    u0 = max(u0, 1e-3 * float(q2[0]))  # strictly inside the bound u >= 0
    ys = y / sig
    grid = np.geomspace(1e-3 * float(q2[0]), 1e3 * float(q2[-1]), 49)
    f = 1.0 / ((q2[None, :] + grid[:, None]) * sig)  # (49, K)
    chi = np.sum(ys * ys) - (f @ ys) ** 2 / np.sum(f * f, axis=1)
    best = float(grid[int(np.argmin(chi))])
    if _profile_chi2(q2, ys, sig, best) < _profile_chi2(q2, ys, sig, u0):
        u0 = best
    f = 1.0 / ((q2 + u0) * sig)
    return np.array([float(np.sum(f * ys) / np.sum(f * f)), u0])


def _power_failed(msg: str, n: int) -> PowerLawFit:
    nan = float("nan")
    return PowerLawFit(
        B=nan,
        B_ci=_nan_pair(),
        alpha=nan,
        alpha_ci=_nan_pair(),
        cov=_frozen(np.full((2, 2), nan)),
        n_points=n,
        chi2_reduced=nan,
        success=False,
        message=msg,
    )


def fit_power_law(t, xi, xi_err, *, t_range=None, confidence: float = 0.95) -> PowerLawFit:
    """Fit ``xi(t) = B t^alpha`` (paper Fig. 4 c-d) by weighted least squares in logs.

    Parameters
    ----------
    t : (N,) array_like of float64
        Times of the windows [time].
    xi : (N,) array_like of float64
        Fitted correlation lengths, e.g. :attr:`XiFit.xi` [length].
    xi_err : (N,) array_like of float64
        Their standard errors, e.g. :attr:`XiFit.xi_err` [length].  ``xi_err / xi`` is used as
        the standard error of ``ln xi``.
    t_range : (float, float), optional
        Fit the points with ``t_lo <= t <= t_hi`` (inclusive).  Default: all.
    confidence : float, optional
        Level of the intervals, default 0.95.

    Returns
    -------
    PowerLawFit
        ``success`` is False, with a message, when fewer than 3 usable points remain.  Points
        with ``t <= 0``, non-finite or non-positive ``xi`` (an unresolved window has
        ``xi = inf``) or non-finite or non-positive ``xi_err`` are dropped and counted in
        ``message``.

    Raises
    ------
    InputError
        Bad shapes, ``t_range`` or ``confidence``.

    Notes
    -----
    ``ln xi = ln B + alpha ln t`` is linear, so the fit is weighted linear least squares with
    ``sigma = xi_err / xi``; covariance ``(X^T W X)^-1`` scaled by ``max(1, chi2_reduced)`` and
    Student-t intervals with ``n_points - 2`` degrees of freedom, as in :func:`fit_xi`.  The
    interval of ``B`` is ``exp`` of the interval of ``ln B``.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.geomspace(100, 20000, 15)
    >>> fit = fit_power_law(t, 0.8 * t**0.4, 0.04 * t**0.4)
    >>> round(fit.B, 9), round(fit.alpha, 9)
    (0.8, 0.4)
    """
    tv = _as_1d("t", t, None, "t")
    k = tv.shape[0]
    xv = _as_1d("xi", xi, k, "t")
    ev = _as_1d("xi_err", xi_err, k, "t")
    confidence = require_fraction("confidence", confidence)
    if t_range is None:
        in_range = np.isfinite(tv)
        where = ""
    else:
        lo, hi = require_interval("t_range", t_range, low=0.0, open_above=True)
        in_range = np.isfinite(tv) & (tv >= lo) & (tv <= hi)
        where = f" in t_range = [{lo:g}, {hi:g}]"
    notes = []
    bad_t = in_range & ~(tv > 0)
    if np.any(bad_t):
        notes.append(f"{int(np.count_nonzero(bad_t))} points with t <= 0 dropped")
    in_range &= tv > 0
    good_xi = np.isfinite(xv) & (xv > 0)
    if np.any(in_range & ~good_xi):
        notes.append(
            f"{int(np.count_nonzero(in_range & ~good_xi))} points with non-finite (unresolved) "
            "or non-positive xi dropped"
        )
    in_range &= good_xi
    good_err = np.isfinite(ev) & (ev > 0)
    if np.any(in_range & ~good_err):
        notes.append(
            f"{int(np.count_nonzero(in_range & ~good_err))} points with non-finite or "
            "non-positive xi_err dropped"
        )
    usable = in_range & good_err
    n = int(np.count_nonzero(usable))
    if n < 3:
        return _power_failed(
            "; ".join([f"{n} usable point(s){where}; at least 3 are needed"] + notes), n
        )
    lt = np.log(tv[usable])
    lx = np.log(xv[usable])
    sl = ev[usable] / xv[usable]
    if np.ptp(lt) == 0:
        return _power_failed("; ".join(["all usable points have the same t", *notes]), n)

    # Centre ln t for a well-conditioned solve, then map back to (ln B, alpha).
    t0 = float(np.average(lt, weights=sl**-2))
    x = np.column_stack((np.ones(n), lt - t0)) / sl[:, None]
    coef, *_ = np.linalg.lstsq(x, lx / sl, rcond=None)
    dof = n - 2
    chi2 = float(np.sum((lx / sl - x @ coef) ** 2) / dof)
    cov_c = np.linalg.inv(x.T @ x) * max(1.0, chi2)
    tr = np.array([[1.0, -t0], [0.0, 1.0]])  # ln B = c0 - alpha t0
    cov = tr @ cov_c @ tr.T
    log_b = float(coef[0] - coef[1] * t0)
    alpha = float(coef[1])
    note = _chi2_note(chi2, dof, "points")
    if note:
        notes.append(note)
    tq = _t_quantile(confidence, dof)
    sb, sa = math.sqrt(cov[0, 0]), math.sqrt(cov[1, 1])
    return PowerLawFit(
        B=math.exp(log_b),
        B_ci=(math.exp(log_b - tq * sb), math.exp(log_b + tq * sb)),
        alpha=alpha,
        alpha_ci=(alpha - tq * sa, alpha + tq * sa),
        cov=_frozen(cov),
        n_points=n,
        chi2_reduced=chi2,
        success=True,
        message="; ".join(notes) if notes else "ok",
    )


def equilibration_time(
    fit: PowerLawFit, length: float, *, factor: float = 1.0, confidence: float = 0.95
) -> tuple[float, tuple[float, float]]:
    """Time at which ``xi(t) = factor L / (2 pi)``, from a power-law fit ``xi = B t^alpha``.

    The paper (discussion of Fig. 4) takes ``xi >> L / (2 pi)`` as the condition for
    equilibrium, hence ``tau ~ L^(1/alpha)``; ``factor`` sets how many times ``L / (2 pi)``.

    Parameters
    ----------
    fit : PowerLawFit
        A successful result of :func:`fit_power_law`.
    length : float
        System size ``L`` [length].
    factor : float, optional
        ``xi`` at equilibrium in units of ``L / (2 pi)``, default 1.
    confidence : float, optional
        Level of the interval, default 0.95.

    Returns
    -------
    t_eq : float
        ``(factor L / (2 pi B))^(1 / alpha)`` [time].
    ci : (float, float)
        ``exp`` of the Student-t interval (``n_points - 2`` dof) of ``ln t_eq``, whose variance
        is propagated from the covariance of ``(ln B, alpha)`` by the delta method:
        ``grad ln t_eq = (-1 / alpha, -ln t_eq / alpha)``.

    Raises
    ------
    InputError
        ``fit`` is not a successful :class:`PowerLawFit` or has ``alpha <= 0`` (``xi`` does not
        grow); bad ``length``, ``factor`` or ``confidence``.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.geomspace(100, 20000, 15)
    >>> fit = fit_power_law(t, 0.8 * t**0.4, 0.04 * t**0.4)
    >>> t_eq, ci = equilibration_time(fit, 100.0)
    >>> round(t_eq / (100 / (2 * np.pi * 0.8)) ** 2.5, 9)
    1.0
    """
    if not isinstance(fit, PowerLawFit):
        raise InputError(f"`fit` must be a PowerLawFit; got {type(fit).__name__}")
    if not fit.success:
        raise InputError(f"`fit` did not succeed: {fit.message}")
    if not fit.alpha > 0:
        raise InputError(f"`fit.alpha` must be > 0 for xi to reach L/2pi; got {fit.alpha!r}")
    length = require_positive("length", length)
    factor = require_positive("factor", factor)
    confidence = require_fraction("confidence", confidence)
    log_t = (math.log(factor * length / (2.0 * math.pi)) - math.log(fit.B)) / fit.alpha
    grad = np.array([-1.0 / fit.alpha, -log_t / fit.alpha])
    var = float(grad @ np.asarray(fit.cov) @ grad)
    half = _t_quantile(confidence, fit.n_points - 2) * math.sqrt(max(var, 0.0))
    return math.exp(log_t), (math.exp(log_t - half), math.exp(log_t + half))

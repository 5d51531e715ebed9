"""Small-scale sharpening factor against gamma0 / kT: the Brownian-bridge form.

The paper (eq. 17, inset of Fig. 5) fits the
sharpening factor measured at about one cell size with

    A = gamma0 / gamma_eff = 1 / (B1^2 x + B2),        x = gamma0 / kT,

the reduced form of eq. 16 (a cusp term ``c^2 / kT`` plus a harmonic
term ``2 gamma`` in ``gamma_eff``, eq. 14), with constant ``B1`` and
``B2``; the paper finds ``B1 = 0.093``, ``B2 = 1.565`` for ``x`` from 4 to 2560.

Statistics as in :mod:`interfacelab.analysis.fit_xi`: weighted least squares with
``sigma = A_err``, covariance ``(J^T W J)^-1`` scaled by ``max(1, chi2_reduced)``, Student-t
intervals with ``n - 2`` degrees of freedom, taken in ``ln B1`` and ``ln B2`` (when
positive) so that they never reach 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from interfacelab.analysis._least_squares import as_1d, positive_interval
from interfacelab.analysis._least_squares import frozen as _frozen
from interfacelab.analysis._least_squares import inverse_normal as _inverse_normal
from interfacelab.analysis._least_squares import num as _num
from interfacelab.errors import InputError

__all__ = ["SharpeningFit", "fit_sharpening"]


@dataclass(frozen=True, eq=False)
class SharpeningFit:
    """Result of :func:`fit_sharpening` (read-only).

    Attributes
    ----------
    B1 : float
        Cusp coefficient (>= 0, dimensionless); NaN only when ``success`` is False.
    B1_ci : (float, float)
        Confidence interval of ``B1`` (Student t, ``n_points - 2`` dof), symmetric in
        ``ln B1`` (both ends > 0).  When ``B1 = 0`` (at its bound) the interval is
        ``(0, sqrt(b_hi))`` with ``b_hi`` the upper end of the Wald interval on ``B1^2``.
    B2 : float
        Harmonic coefficient (dimensionless; ``1 / B2`` is ``A`` at ``x -> 0``).
    B2_ci : (float, float)
        Confidence interval of ``B2``, symmetric in ``ln B2`` when ``B2 > 0`` (Wald otherwise).
    cov : (2, 2) ndarray
        Covariance of ``(B1, B2)``, scaled by ``max(1, chi2_reduced)``.  At ``B1 = 0`` the
        ``B1`` variance is ``inf`` and the cross terms NaN.
    n_points : int
        Number of points fitted.
    chi2_reduced : float
        ``sum(((A - model) / A_err)^2) / (n_points - 2)``.
    success : bool
    message : str
        ``"ok"``, why the fit failed, or notes (``B1`` at its bound, large chi2).
    """

    B1: float
    B1_ci: tuple[float, float]
    B2: float
    B2_ci: tuple[float, float]
    cov: np.ndarray
    n_points: int
    chi2_reduced: float
    success: bool
    message: str

    def predict(self, x) -> np.ndarray:
        """``A(x) = 1 / (B1^2 x + B2)`` at ``x = gamma0 / kT`` (array_like)."""
        return 1.0 / (self.B1**2 * np.asarray(x, dtype=np.float64) + self.B2)

    def to_dict(self) -> dict:
        """JSON-ready dictionary of plain Python types (NaN and inf become None)."""
        return {
            "B1": _num(self.B1),
            "B1_ci": [_num(v) for v in self.B1_ci],
            "B2": _num(self.B2),
            "B2_ci": [_num(v) for v in self.B2_ci],
            "cov": [[_num(v) for v in row] for row in np.asarray(self.cov)],
            "n_points": int(self.n_points),
            "chi2_reduced": _num(self.chi2_reduced),
            "success": bool(self.success),
            "message": str(self.message),
        }


def _positive_1d(name: str, a, k: int | None) -> np.ndarray:
    v = as_1d(name, a, k, like="x")
    if not np.all(np.isfinite(v) & (v > 0)):
        bad = v[~(np.isfinite(v) & (v > 0))][0]
        raise InputError(f"`{name}` must be finite and > 0 everywhere; got {bad!r}")
    return v


def _failed(msg: str, n: int) -> SharpeningFit:
    nan = float("nan")
    return SharpeningFit(
        B1=nan,
        B1_ci=(nan, nan),
        B2=nan,
        B2_ci=(nan, nan),
        cov=_frozen(np.full((2, 2), nan)),
        n_points=n,
        chi2_reduced=nan,
        success=False,
        message=msg,
    )


def fit_sharpening(x, A, A_err, *, confidence: float = 0.95) -> SharpeningFit:
    """Fit ``A = 1 / (B1^2 x + B2)`` (paper eq. 17).

    Parameters
    ----------
    x : (N,) array_like of float64
        ``gamma0 / kT`` of each point [1 / length, or dimensionless in the paper's units].
    A : (N,) array_like of float64
        Measured sharpening factors ``gamma0 / gamma_eff`` (dimensionless), e.g. from
        :func:`~interfacelab.analysis.fit_cwt.fit_cwt` over a high-q range.
    A_err : (N,) array_like of float64
        Standard errors of ``A``, used as ``sigma``.
    confidence : float, optional
        Level of the intervals, default 0.95.

    Returns
    -------
    SharpeningFit
        ``success`` is False, with a message, when fewer than 3 points are given, all ``x``
        are equal, or the optimiser fails.

    Raises
    ------
    InputError
        ``x``, ``A`` or ``A_err`` not 1-D, of different lengths, or not finite and > 0 every
        where; ``confidence`` not in (0, 1).

    Notes
    -----
    ``1 / A = b x + B2`` with ``b = B1^2`` is linear, so the weighted straight-line fit of
    ``1 / A`` (``sigma_{1/A} = A_err / A^2``) gives the start.  The fit itself is weighted
    nonlinear least squares of ``A`` (``scipy.optimize.least_squares``, ``trf``) in
    ``(b >= 0, B2)``, which is the same problem as in ``(B1 >= 0, B2)`` but stays regular at
    ``B1 = 0``; the covariance of ``(b, B2)`` is mapped to ``(B1, B2)`` by the delta method
    (``dB1 / db = 1 / (2 B1)``), which equals ``(J^T W J)^-1`` computed in ``(B1, B2)``.
    It is scaled by ``max(1, chi2_reduced)``; Student-t intervals with ``n - 2`` dof.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.geomspace(4, 2560, 8)
    >>> a = 1 / (0.093**2 * x + 1.565)
    >>> fit = fit_sharpening(x, a, 0.05 * a)
    >>> round(fit.B1, 9), round(fit.B2, 9)
    (0.093, 1.565)
    """
    xv = _positive_1d("x", x, None)
    n = xv.shape[0]
    av = _positive_1d("A", A, n)
    ev = _positive_1d("A_err", A_err, n)
    try:
        confidence = float(confidence)
    except (TypeError, ValueError):
        raise InputError(f"`confidence` must be a number; got {confidence!r}") from None
    if not 0.0 < confidence < 1.0:
        raise InputError(f"`confidence` must be in (0, 1); got {confidence!r}", option="confidence")
    if n < 3:
        return _failed(f"{n} point(s); at least 3 are needed", n)
    if np.ptp(xv) == 0:
        return _failed("all x are equal; B1 and B2 cannot be separated", n)

    # Start: weighted line through 1/A = b x + B2.
    sz = ev / av**2
    design = np.column_stack((xv, np.ones(n))) / sz[:, None]
    (b0, c0), *_ = np.linalg.lstsq(design, (1.0 / av) / sz, rcond=None)
    b0 = float(b0) if b0 > 0 else 1e-6 * abs(float(c0)) / float(np.max(xv))
    c0 = float(c0)
    if np.any(b0 * xv + c0 <= 0):  # keep the start free of poles: 1/A > 0 at every x
        c0 = 0.5 * float(np.min(1.0 / av - b0 * xv).clip(min=np.min(1.0 / av)))

    def resid(p):
        return (1.0 / (p[0] * xv + p[1]) - av) / ev

    def jac(p):
        m2 = (p[0] * xv + p[1]) ** -2
        return np.column_stack((-xv * m2 / ev, -m2 / ev))

    from scipy.optimize import least_squares
    from scipy.stats import chi2 as chi2_dist
    from scipy.stats import t as student_t

    res = least_squares(
        resid,
        np.array([b0, c0]),
        jac=jac,
        bounds=([0.0, -np.inf], [np.inf, np.inf]),
        method="trf",
        x_scale="jac",
        ftol=1e-12,
        xtol=1e-12,
        gtol=1e-12,
        max_nfev=2000,
    )
    p = np.array(res.x, dtype=np.float64)
    j = jac(p)
    s_b0 = math.sqrt(_inverse_normal(j)[0, 0])  # NaN when singular: no snapping
    if p[0] < 1e-6 * s_b0:
        # trf only approaches the bound b = 0; put it there (A = 1 / B2 is then the weighted
        # mean of A).
        w = ev**-2
        p = np.array([0.0, float(np.sum(w) / np.sum(w * av))])
        j = jac(p)
    b, b2 = float(p[0]), float(p[1])
    dof = n - 2
    chi2 = float(np.sum(resid(p) ** 2) / dof)
    cov_b = _inverse_normal(j) * max(1.0, chi2)
    if res.status <= 0 or not np.all(np.isfinite(cov_b)):
        why = res.message if res.status <= 0 else "singular or non-finite covariance"
        return _failed(f"fit failed: {why}", n)

    notes = []
    if math.isfinite(chi2) and chi2_dist.sf(chi2 * dof, dof) < 1e-3:
        notes.append(
            f"chi2_reduced = {chi2:.3g}: the points scatter more than A_err allows; intervals "
            "inflated by sqrt(chi2_reduced)"
        )
    if np.any(b * xv + b2 <= 0):
        notes.append("the fitted 1/A is not positive at every x (B2 < 0)")
    tq = float(student_t.ppf(0.5 + confidence / 2.0, dof))
    s_b, s_b2 = math.sqrt(cov_b[0, 0]), math.sqrt(cov_b[1, 1])
    # positive parameters: intervals symmetric in the logarithm, so they never reach 0
    b2_ci = positive_interval(b2, s_b2, tq) if b2 > 0 else (b2 - tq * s_b2, b2 + tq * s_b2)
    if b > 0:
        b1 = math.sqrt(b)
        tr = np.array([[0.5 / b1, 0.0], [0.0, 1.0]])
        cov = tr @ cov_b @ tr.T
        # ln B1 = ln(b) / 2: the interval of B1 is the square root of that of b
        lo, hi = positive_interval(b, s_b, tq)
        b1_ci = (math.sqrt(lo), math.sqrt(hi))
    else:
        b1 = 0.0
        cov = np.array([[np.inf, np.nan], [np.nan, cov_b[1, 1]]])
        b1_ci = (0.0, math.sqrt(tq * s_b))
        notes.insert(0, "B1 = 0 at its bound: A does not decrease with x over the data")
    return SharpeningFit(
        B1=b1,
        B1_ci=b1_ci,
        B2=b2,
        B2_ci=b2_ci,
        cov=_frozen(cov),
        n_points=n,
        chi2_reduced=chi2,
        success=True,
        message="; ".join(notes) if notes else "ok",
    )

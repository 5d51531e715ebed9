"""gamma_eff of Brownian-bridge samples, with a confidence interval (paper appendix).

The variance across samples at each stored point y, averaged over y = 0 ... L-1, is
<Var>; gamma_eff = kT L / (3 <Var>) (docs/bridge.md, from the paper's
eq. 26, <Var> = kT L / (3 gamma_eff)).  The samples are independent, so
the uncertainty of <Var> follows from its sample-to-sample spread: with
q_i = mean_y (h_i(y) - hbar(y))^2, <Var> = S / (S - 1) mean_i q_i exactly, and its
delete-one jackknife standard error is S / (S - 1) std(q) / sqrt(S) x (S - 1) / (S - 2)
(closed form, no resampling).  The interval is a Student-t interval (S - 1 degrees of
freedom) on ln <Var>, with standard error err(<Var>) / <Var> (delta method), mapped to
gamma_eff through the monotone map V -> kT L / (3 V): it is symmetric in ln gamma_eff and
both ends are positive and finite however few the samples (a t interval on <Var> itself
would reach <Var> = 0, gamma_eff = inf).
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

from interfacelab.analysis._least_squares import positive_interval
from interfacelab.analysis.bridge_theory import (
    check_bridge_parameters,
    predict_gamma_eff,
    predict_gamma_eff_paper,
)
from interfacelab.errors import InputError
from interfacelab.validation import require_positive

__all__ = ["BridgeFit", "fit_bridge"]


@dataclass(frozen=True, eq=False)
class BridgeFit:
    """Result of :func:`fit_bridge` (read-only).

    Attributes
    ----------
    gamma_eff : float
        kT L / (3 <Var>) (energy per length).
    gamma_eff_ci : tuple of float
        (lo, hi) confidence interval of gamma_eff, symmetric in ln gamma_eff (both ends > 0);
        (0, inf) for S = 2.
    variance_mean : float
        <Var>, the across-sample variance (ddof=1) averaged over y = 0 ... L-1 (length^2).
    variance_mean_err : float
        Jackknife standard error of ``variance_mean`` (sample-to-sample spread); inf
        for S = 2.
    variance_profile : (L,) ndarray
        Across-sample variance (ddof=1) at each y.
    profile_expected : (L,) ndarray
        Var(s)_fit y (L - y) / L with Var(s)_fit = <Var> 6 L / (L^2 - 1), the bridge
        profile (paper eq. 25) of the same mean.
    n_samples, length : int
        S and L.
    kt : float
        Temperature used in gamma_eff.
    prediction : float or None
        Exact equilibrium gamma_eff of the potential for this L
        (:func:`~interfacelab.analysis.bridge_theory.predict_gamma_eff`), when given.
    prediction_paper : float or None
        The paper's c^2 / kT + 2 gamma (eq. 14), when given.
    confidence : float
        Level of ``gamma_eff_ci``.
    slope_variance : float
        Var(s)_fit = <Var> 6 L / (L^2 - 1) (2 kT / gamma_eff x L^2 / (L^2 - 1)).
    profile_chi2 : float
        Sum over y = 1 ... L-1 of ((variance_profile - profile_expected) / se)^2, se the
        standard error of each sample variance from the fourth central moment.  Points
        are correlated along y, so its expectation is ~profile_dof but its spread is
        wider than a chi^2 law's.
    profile_dof : int
        L - 2 (L - 1 points with nonzero expectation, one fitted scale).
    profile_max_rel_dev : float
        max over y >= 1 of |variance_profile / profile_expected - 1|.
    profile_max_abs_z : float
        max over y >= 1 of |variance_profile - profile_expected| / se.
    message : str
        "ok", or why there is no interval (S = 2).
    """

    gamma_eff: float
    gamma_eff_ci: tuple[float, float]
    variance_mean: float
    variance_mean_err: float
    variance_profile: np.ndarray
    profile_expected: np.ndarray
    n_samples: int
    length: int
    kt: float
    prediction: float | None
    prediction_paper: float | None
    confidence: float
    slope_variance: float
    profile_chi2: float
    profile_dof: int
    profile_max_rel_dev: float
    profile_max_abs_z: float
    message: str

    def to_dict(self) -> dict:
        """JSON-ready summary (plain Python types; non-finite numbers become None).

        Keys: gamma_eff, gamma_eff_ci ([lo, hi]), variance_mean, variance_mean_err,
        prediction, prediction_paper, n_samples, length, kt, confidence,
        slope_variance, profile_chi2, profile_dof, profile_max_rel_dev,
        profile_max_abs_z, message.  The (L,) profiles are left out.
        """
        return {
            "gamma_eff": _json_float(self.gamma_eff),
            "gamma_eff_ci": [_json_float(v) for v in self.gamma_eff_ci],
            "variance_mean": _json_float(self.variance_mean),
            "variance_mean_err": _json_float(self.variance_mean_err),
            "prediction": _json_float(self.prediction),
            "prediction_paper": _json_float(self.prediction_paper),
            "n_samples": int(self.n_samples),
            "length": int(self.length),
            "kt": _json_float(self.kt),
            "confidence": _json_float(self.confidence),
            "slope_variance": _json_float(self.slope_variance),
            "profile_chi2": _json_float(self.profile_chi2),
            "profile_dof": int(self.profile_dof),
            "profile_max_rel_dev": _json_float(self.profile_max_rel_dev),
            "profile_max_abs_z": _json_float(self.profile_max_abs_z),
            "message": str(self.message),
        }


def _json_float(value) -> float | None:
    if value is None:
        return None
    v = float(value)
    return v if math.isfinite(v) else None


def fit_bridge(
    h: np.ndarray,
    *,
    kt: float,
    potential: str | None = None,
    gamma: float = 0.0,
    cusp: float = 0.0,
    confidence: float = 0.95,
) -> BridgeFit:
    """Effective surface tension gamma_eff = kT L / (3 <Var>) of Brownian-bridge samples.

    Parameters
    ----------
    h : (S, L) array_like of float
        S >= 2 independent interfaces h(y) at y = 0 ... L-1, L >= 2, as returned by
        :func:`interfacelab.models.bridge.simulate_bridge` (h(0) = h(L) = 0).
    kt : float
        Temperature kT (energy), > 0.
    potential : {"harmonic", "cusp", "combined"}, optional
        When given (with its ``gamma`` and ``cusp``), ``prediction`` and
        ``prediction_paper`` are filled in.
    gamma, cusp : float, optional
        Coefficients of the potential, as in ``simulate_bridge``.
    confidence : float, optional
        Level of the interval, in (0, 1); default 0.95.

    Returns
    -------
    BridgeFit
        gamma_eff with its interval, <Var> with its standard error, the variance
        profile against Var(s) y (L - y) / L, and the predictions.

    Raises
    ------
    InputError
        If ``h`` is not a finite 2-D array with S >= 2 and L >= 2, has no variance, or an
        option is bad.

    Notes
    -----
    The averaged variance of a pinned walk of L slopes is <Var> = Var(s) (L^2 - 1) / (6 L),
    so gamma_eff = 2 kT / Var(s) x L^2 / (L^2 - 1) (paper appendix, eq.
    eq. 26, in the convention of docs/bridge.md).

    Examples
    --------
    >>> from interfacelab.models.bridge import simulate_bridge
    >>> h = simulate_bridge("harmonic", kt=0.01, gamma=0.02, length=32, samples=20000, seed=1)
    >>> fit = fit_bridge(h, kt=0.01, potential="harmonic", gamma=0.02)
    >>> abs(fit.gamma_eff / fit.prediction - 1) < 0.03
    True
    """
    try:
        h = np.asarray(h)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"`h` must be an array of shape (samples, length); {exc}", option="h"
        ) from None
    if h.ndim != 2:
        raise InputError(
            f"`h` must be a 2-D array (samples, length); got ndim={h.ndim}", option="h"
        )
    n_samples, length = h.shape
    if n_samples < 2 or length < 2:
        raise InputError(
            f"`h` must have >= 2 samples and length >= 2; got shape {h.shape}", option="h"
        )
    if not (np.issubdtype(h.dtype, np.floating) or np.issubdtype(h.dtype, np.integer)):
        raise InputError(f"`h` must be a real numeric array; got dtype {h.dtype}", option="h")
    h = h.astype(np.float64, copy=False)
    if not np.isfinite(h).all():
        raise InputError("`h` must be finite; got NaN or inf values", option="h")
    kt = require_positive("kt", kt)
    confidence = require_positive("confidence", confidence)
    if not confidence < 1.0:
        raise InputError(f"`confidence` must be in (0, 1); got {confidence!r}", option="confidence")
    if potential is not None:
        potential, kt, gamma, cusp = check_bridge_parameters(potential, kt, gamma, cusp)

    centred = h - h.mean(axis=0)
    sq = centred * centred
    correction = n_samples / (n_samples - 1.0)
    variance_profile = correction * sq.mean(axis=0)
    q = sq.mean(axis=1)
    variance_mean = correction * float(q.mean())
    if not variance_mean > 0.0:
        raise InputError("`h` has zero variance across samples", option="h")
    gamma_eff = kt * length / (3.0 * variance_mean)
    message = "ok"
    if n_samples >= 3:
        variance_mean_err = _jackknife_error(q)
        t = float(stats.t.ppf(0.5 + 0.5 * confidence, n_samples - 1))
        # symmetric in ln <Var> = -ln gamma_eff + const: both ends > 0 and finite
        gamma_eff_ci = positive_interval(
            gamma_eff, gamma_eff * variance_mean_err / variance_mean, t
        )
    else:
        # two centred samples are mirror images: their spread says nothing
        variance_mean_err = math.inf
        gamma_eff_ci = (0.0, math.inf)
        message = "no interval from 2 samples: gamma_eff_ci needs >= 3"

    slope_var = variance_mean * 6.0 * length / (length * length - 1.0)
    y = np.arange(length, dtype=np.float64)
    profile_expected = slope_var * y * (length - y) / length
    chi2, max_rel, max_z = _profile_check(
        variance_profile, profile_expected, (sq * sq).mean(axis=0), n_samples
    )

    prediction = prediction_paper = None
    if potential is not None:
        prediction = predict_gamma_eff(potential, kt=kt, gamma=gamma, cusp=cusp, length=length)
        prediction_paper = predict_gamma_eff_paper(potential, kt=kt, gamma=gamma, cusp=cusp)

    variance_profile.setflags(write=False)
    profile_expected.setflags(write=False)
    return BridgeFit(
        gamma_eff=gamma_eff,
        gamma_eff_ci=gamma_eff_ci,
        variance_mean=variance_mean,
        variance_mean_err=variance_mean_err,
        variance_profile=variance_profile,
        profile_expected=profile_expected,
        n_samples=int(n_samples),
        length=int(length),
        kt=kt,
        prediction=prediction,
        prediction_paper=prediction_paper,
        confidence=confidence,
        slope_variance=slope_var,
        profile_chi2=chi2,
        profile_dof=int(length - 2),
        profile_max_rel_dev=max_rel,
        profile_max_abs_z=max_z,
        message=message,
    )


def _jackknife_error(q: np.ndarray) -> float:
    """Jackknife standard error of <Var> = S / (S - 1) mean(q), q_i = mean_y (h_i - hbar)^2.

    Deleting sample i gives <Var>_(-i) = (S mean(q) - S / (S - 1) q_i) / (S - 2), so the
    jackknife error is sqrt(S / (S - 1)) / (S - 2) * sqrt(sum_i (q_i - mean q)^2),
    i.e. S / (S - 1) std(q) / sqrt(S) times (S - 1) / (S - 2).
    """
    n = q.size
    spread = float(np.sqrt(np.sum((q - q.mean()) ** 2)))
    return math.sqrt(n / (n - 1.0)) / (n - 2.0) * spread


def _profile_check(observed, expected, m4, n_samples):
    """(chi2, max relative deviation, max |z|) of the profile over y >= 1.

    The standard error of a sample variance is sqrt((m4 - s^4 (S - 3) / (S - 1)) / S),
    m4 the fourth central moment.
    """
    obs = observed[1:]
    exp = expected[1:]
    var_of_var = (m4[1:] - obs * obs * (n_samples - 3.0) / (n_samples - 1.0)) / n_samples
    ok = (exp > 0.0) & (var_of_var > 0.0)
    if not ok.any():
        return math.nan, math.nan, math.nan
    z = (obs[ok] - exp[ok]) / np.sqrt(var_of_var[ok])
    rel = np.abs(obs[ok] / exp[ok] - 1.0)
    return float(np.sum(z * z)), float(rel.max()), float(np.abs(z).max())

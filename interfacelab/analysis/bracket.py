"""Bracket verdict: do two runs started on either side of equilibrium agree?

A run started from flat strips approaches the equilibrium spectrum from below, one
started from pre-roughened interfaces (``--initial-roughness A0`` above the sharpening
factor A) from above.  When both have relaxed, their capillary-wave fits (paper eq. 4,
``L <|h_k|^2> = (kT / gamma_eff) / q^2``) must agree within their errors; while either
is still relaxing they differ, in A or in single modes.  :func:`bracket_verdict`
compares two fits:

* **A** (``gamma0 / gamma_eff``, or ``kT / gamma_eff`` where kT and gamma0 are unknown):
  ``z = (A_1 - A_2) / sqrt(s_1^2 + s_2^2)`` with each fit's own standard error (from the
  correlation-aware errors of the spectrum unless naive errors were asked for);
* **each fitted mode** common to both (same q): the per-mode estimate
  ``a_k = (gamma0 / kT) L q_k^2 <|h_k|^2>`` (A measured by that mode alone) and its
  error, ``z_k = (a_k,1 - a_k,2) / sqrt(e_k,1^2 + e_k,2^2)``, and their sum of squares
  ``chi2 = sum z_k^2`` against the chi^2 law with one degree of freedom per mode.

The starts agree when ``|z| < Z_AGREE`` and the modes' chi^2 has a p-value of at least
``P_MODES``.  Which side each run started from follows from its recorded A0 against the
two runs' pooled A (inverse-variance mean): A0 = 0 (flat) is below, A0 above A is above.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["P_MODES", "Z_AGREE", "BracketSide", "bracket_verdict"]

#: |z| of A below which the two starts agree (two-sided 95 %).
Z_AGREE = 1.96
#: Smallest p-value of the modes' chi^2 at which the two starts agree.
P_MODES = 0.01
#: Relative tolerance on q when matching the two runs' modes.
Q_RTOL = 1e-9


@dataclass(frozen=True)
class BracketSide:
    """One run's fit, as the bracket compares it.

    Attributes
    ----------
    label : str
        Its input's name.
    b, b_err : float
        The fitted ``B = kT / gamma_eff`` and its standard error [length].
    b_ci : (float, float) or None
        B's confidence interval [length].
    scale : float or None
        ``gamma0 / kT`` [1 / length] where both are known (``A = scale B``), else None.
    q : (K,) ndarray of float64
        The fitted modes [1 / length].
    mode_b, mode_err : (K,) ndarray of float64
        Per-mode estimates of B, ``L q^2 <|h_k|^2>``, and their errors [length].
    initial_roughness : float or None
        The run's ``/parameters`` ``initial_roughness`` A0; None where the file does not
        record it.
    """

    label: str
    b: float
    b_err: float
    b_ci: tuple[float, float] | None
    scale: float | None
    q: np.ndarray
    mode_b: np.ndarray
    mode_err: np.ndarray
    initial_roughness: float | None

    def compared(self, has_a: bool) -> tuple[float, float, tuple | None, np.ndarray, np.ndarray]:
        """``(value, err, ci, mode_value, mode_err)`` on A's scale (``has_a``) or B's."""
        s = self.scale if has_a else 1.0
        ci = None if self.b_ci is None else (s * self.b_ci[0], s * self.b_ci[1])
        return s * self.b, s * self.b_err, ci, s * self.mode_b, s * self.mode_err


def _start_name(a0: float | None) -> str:
    if a0 is None:
        return "unrecorded"
    return "flat" if a0 == 0 else f"rough (A0 = {a0:g})"


def _side(a0: float | None, reference: float, has_a: bool) -> str:
    """``below``, ``above`` or ``unknown``: where a start at A0 lies against A."""
    if a0 is None:
        return "unknown"
    if a0 == 0:
        return "below"
    if not (has_a and math.isfinite(reference)):
        return "unknown"
    return "above" if a0 > reference else "below"


def _z(a: float, sa: float, b: float, sb: float) -> float:
    s = math.hypot(sa, sb)
    return (a - b) / s if s > 0 and math.isfinite(s) else math.nan


def _num(v):
    v = float(v)
    return v if math.isfinite(v) else None


def bracket_verdict(this: BracketSide, other: BracketSide) -> dict:
    """Compare two fits (module docstring): the ``bracket`` key of ``fit cwt --json``.

    Parameters
    ----------
    this, other : BracketSide
        The fit of the input and of ``--bracket``'s.

    Returns
    -------
    dict
        ``verdict`` (one sentence), ``agree`` (bool), ``z`` (A's z, signed this - other),
        ``A_other``, ``A_other_ci`` (None where kT/gamma0 are unknown; then
        ``kt_over_gamma_eff_other`` holds the other fit), ``initial_roughness`` ``[this,
        other]`` (None: not recorded), ``sides`` (``below``/``above``/``unknown``),
        ``modes`` (``[{"q", "z"}]``), ``modes_chi2``, ``modes_dof``, ``modes_p_value``,
        ``max_mode_z`` (|z| and its ``max_mode_q``), ``other`` (its input) and ``warnings``.
    """
    from scipy.stats import chi2 as chi2_dist

    has_a = this.scale is not None and other.scale is not None
    what = "A" if has_a else "kT/gamma_eff"
    v1, s1, _, m1, e1 = this.compared(has_a)
    v2, s2, ci2, m2, e2 = other.compared(has_a)
    warnings = []
    if (this.scale is None) != (other.scale is None):
        warnings.append(
            "one input has kT and gamma0, the other not: compared on kT/gamma_eff and raw "
            "modes (give --kt and --gamma0)"
        )
    z = _z(v1, s1, v2, s2)
    # the common modes
    zs, qs = [], []
    for i, q in enumerate(this.q):
        j = np.flatnonzero(np.isclose(other.q, q, rtol=Q_RTOL, atol=0.0))
        if j.size:
            zk = _z(m1[i], e1[i], m2[j[0]], e2[j[0]])
            if math.isfinite(zk):
                zs.append(zk)
                qs.append(float(q))
    zs_a = np.asarray(zs, dtype=np.float64)
    if zs_a.size == 0:
        warnings.append("no fitted modes in common (different L?): compared on A only")
        chi2 = p = math.nan
        kmax = None
    else:
        chi2 = float(np.sum(zs_a * zs_a))
        p = float(chi2_dist.sf(chi2, zs_a.size))
        kmax = int(np.argmax(np.abs(zs_a)))
    a_ok = math.isfinite(z) and abs(z) < Z_AGREE
    modes_ok = not math.isfinite(p) or p >= P_MODES
    agree = bool(a_ok and modes_ok)

    # which side each started from, against the pooled A
    w = [1.0 / e**2 if e > 0 and math.isfinite(e) else 0.0 for e in (s1, s2)]
    reference = (w[0] * v1 + w[1] * v2) / (w[0] + w[1]) if sum(w) > 0 else math.nan
    a0s = [this.initial_roughness, other.initial_roughness]
    sides = [_side(a0, reference, has_a) for a0 in a0s]
    names = [_start_name(a0) for a0 in a0s]
    starts = (
        f"the two {names[0]} starts"
        if names[0] == names[1]
        else f"the {names[0]} and {names[1]} starts"
    )
    same_side = sides[0] == sides[1] and sides[0] != "unknown"
    if a0s[0] is None or a0s[1] is None:
        warnings.append(
            "a run does not record its initial_roughness (made before --initial-roughness, "
            "or not a simulation): the sides of the bracket are unknown"
        )
    if same_side:
        warnings.append(
            f"both runs started {sides[0]} equilibrium ({what} = {reference:.3g}): they do not "
            "bracket it; start one from the other side (--initial-roughness 0 for below, "
            f"an A0 well above {reference:.3g} for above)"
        )
    if agree:
        if sorted(sides) == ["above", "below"]:
            head = "bracketed"
        elif same_side:
            head = "agree, but not a bracket (same side)"
        else:
            head = "agree, but the bracket is unknown (a start is not known)"
        verdict = f"{head}: {starts} agree (z = {z:.2g}"
        if math.isfinite(p):
            verdict += f"; {zs_a.size} modes, chi2 p = {p:.2g}"
        verdict += ")"
    else:
        why = []
        if not a_ok:
            why.append(
                f"{what} differs by {abs(z):.2g} sigma"
                if math.isfinite(z)
                else f"{what} has no error"
            )
        if not modes_ok:
            why.append(
                f"the modes differ (chi2 p = {p:.2g}; q = {qs[kmax]:.3g} by "
                f"{abs(zs_a[kmax]):.2g} sigma)"
            )
        verdict = f"not bracketed: {starts} disagree: " + " and ".join(why) + "; run longer"
    return {
        "verdict": verdict,
        "agree": agree,
        "z": _num(z),
        "A_other": _num(v2) if has_a else None,
        "A_other_ci": [_num(ci2[0]), _num(ci2[1])] if has_a and ci2 is not None else None,
        "kt_over_gamma_eff_other": _num(other.b),
        "compared": what,
        "initial_roughness": a0s,
        "sides": sides,
        "modes": [{"q": q, "z": float(v)} for q, v in zip(qs, zs, strict=True)],
        "modes_chi2": _num(chi2),
        "modes_dof": int(zs_a.size),
        "modes_p_value": _num(p),
        "max_mode_z": None if kmax is None else float(abs(zs_a[kmax])),
        "max_mode_q": None if kmax is None else qs[kmax],
        "z_agree": Z_AGREE,
        "p_modes": P_MODES,
        "other": other.label,
        "warnings": warnings,
    }

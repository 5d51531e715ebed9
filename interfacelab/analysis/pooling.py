"""Mean spectra rescaled and pooled: replicate averages and the inputs of joint fits.

Spectra of different L, kT and gamma0 collapse onto one curve when rescaled by
``gamma0 L / kT`` (the y axis of the paper's Fig. 3): ``gamma0 L <|h_k|^2> / kT = A / q^2``
(eq. 4 with A = gamma0/gamma_eff).  :func:`rescale_factor` is that factor, used by the
joint fits, the sharpening fit and the figures; :func:`average_replicates` averages
independent runs of one grid point; :func:`pool_for_joint_fit` stacks several inputs
for one fit (``fit cwt a.h5 b.h5 ...``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from interfacelab.analysis.mean_spectrum import FitInput
from interfacelab.errors import InputError

__all__ = [
    "VERDICT_RANK",
    "JointPool",
    "average_replicates",
    "joint_blockers",
    "pool_for_joint_fit",
    "rescale_factor",
]

#: Per-mode verdicts from best to worst: a pooled mode carries the worst of its inputs.
VERDICT_RANK = {"-": 0, "ok": 1, "short": 2, "drift": 3}
#: Parameters that must agree for spectra to be pooled without rescaling.
PHYSICAL = ("kt", "gamma", "cusp", "potential", "gamma0", "tension_convention")


def rescale_factor(length: float, kt: float | None = None, gamma0: float | None = None) -> float:
    """``gamma0 L / kT`` (Fig. 3's y axis per unit ``<|h_k|^2>``), or ``L`` without kT, gamma0.

    Parameters
    ----------
    length : float
        L, the interface length [length unit].
    kt, gamma0 : float, optional
        Temperature [energy] and line tension [energy/length]; both or neither.

    Returns
    -------
    float
        The factor that makes ``factor * <|h_k|^2>`` equal ``A / q^2`` (dimensionless times
        length² when rescaled; ``L <|h_k|^2>`` [length³] when not).
    """
    if kt is None or gamma0 is None:
        return float(length)
    return float(length) * float(gamma0) / float(kt)


def average_replicates(reps: list[FitInput], names: list[str], label: str) -> FitInput:
    """The average of independent replicate spectra of one grid point.

    mean: the average of the replicates' means; error ``sqrt(sum_i err_i^2) / n`` (the
    replicates are independent); verdicts: per mode the worst (:data:`VERDICT_RANK`);
    ``equilibrated`` only if every replicate is.  With several replicates a note gives
    their scatter as a reduced chi², about 1 when it matches the errors.

    Parameters
    ----------
    reps : list of FitInput
        The replicates' mean spectra, on the same modes.
    names : list of str
        Their files, for error messages.
    label : str
        The grid point, for error messages.
    """
    q0 = reps[0].q
    for p, r in zip(names, reps, strict=True):
        if r.q.shape != q0.shape or not np.allclose(r.q, q0):
            raise InputError(f"{p}: its modes differ from the other replicates of {label}")
    means = np.stack([r.mean for r in reps])
    errs = np.stack([r.err for r in reps])
    n = len(reps)
    mean = means.mean(axis=0)
    err = np.sqrt(np.sum(errs**2, axis=0)) / n
    notes = []
    if n > 1:
        with np.errstate(divide="ignore", invalid="ignore"):
            chi2 = np.nansum((means - mean) ** 2 / (errs**2 + 1e-300)) / ((n - 1) * means.shape[1])
        notes.append(f"{n} replicates averaged; replicate scatter chi2 = {chi2:.3g}")
    verdicts = tuple(
        max((r.verdicts[i] for r in reps), key=lambda v: VERDICT_RANK.get(v, 0))
        for i in range(q0.size)
    )
    eqs = [r.equilibrated for r in reps]
    starts = [r.stationary_from for r in reps]
    sef = [r.attrs.get("short_edge_fraction") for r in reps]
    sef = [v for v in sef if v is not None]
    return FitInput(
        q=q0,
        mean=mean,
        err=err,
        err_naive=np.sqrt(np.sum(np.stack([r.err_naive for r in reps]) ** 2, axis=0)) / n,
        length=reps[0].length,
        n_rows=sum(r.n_rows for r in reps),
        params={**reps[0].params},
        units=reps[0].units,
        computed=False,
        errors=reps[0].errors,
        verdicts=verdicts,
        equilibrated=None if any(e is None for e in eqs) else all(eqs),
        stationary_from=None if any(s is None for s in starts) else max(starts),
        tau_int=np.nanmax(np.stack([r.tau_int for r in reps]), axis=0)
        if all(np.isfinite(r.tau_int).any() for r in reps)
        else np.full(q0.size, np.nan),
        attrs={
            **reps[0].attrs,
            "short_edge_fraction": float(np.mean(sef)) if sef else None,
            "replicates": n,
        },
        notes=notes,
    )


@dataclass(frozen=True)
class JointPool:
    """Several inputs' mean spectra stacked for one fit.

    Attributes
    ----------
    fit_input : FitInput
        All modes of all inputs, each scaled by its :func:`rescale_factor`, so that the fit
        of ``y = B / q^2`` gives A (rescaled) or kT/gamma_eff (not rescaled) directly.
    curves : list of (label, q, y, err)
        The scaled spectra, one per input, for the collapse figure.
    rescaled : bool
        Whether every input had kT and gamma0.
    units : set of str
        The inputs' length units.
    """

    fit_input: FitInput
    curves: list
    rescaled: bool
    units: set


def joint_blockers(loaded: list[FitInput], kts: list, gamma0s: list) -> list[str]:
    """Why the inputs cannot be fitted as one curve: the parameters they differ in, when
    they have no kT and gamma0 to rescale them (empty when they can).

    Raises
    ------
    InputError
        If they cannot be rescaled and differ in their length units.
    """
    if all(k is not None and g is not None for k, g in zip(kts, gamma0s, strict=True)):
        return []
    units = {fi.units for fi in loaded}
    if len(units) > 1:
        raise InputError(
            "fit cwt: the files have different units (" + ", ".join(sorted(units)) + ") and "
            "no kT and gamma0 to rescale them; give files of one kind"
        )
    import json

    def key(value) -> str:
        return json.dumps(value, sort_keys=True)

    return [k for k in PHYSICAL if len({key(fi.params.get(k)) for fi in loaded}) > 1]


def pool_for_joint_fit(
    labels: list[str], loaded: list[FitInput], kts: list, gamma0s: list, *, naive: bool = False
) -> JointPool:
    """Stack the inputs' mean spectra, each scaled by ``gamma0 L / kT`` (or by ``L`` when
    some input lacks kT or gamma0), for one fit of ``B / q^2``.

    Parameters
    ----------
    labels : list of str
        The inputs' names, for the figure's legend.
    loaded : list of FitInput
        Their mean spectra.
    kts, gamma0s : list of float or None
        Their kT and gamma0 (from the files or given).
    naive : bool
        Use the errors that treat frames as independent.
    """
    rescaled = all(k is not None and g is not None for k, g in zip(kts, gamma0s, strict=True))
    qs, ys, es, curves = [], [], [], []
    for label, fi, kt, gamma0 in zip(labels, loaded, kts, gamma0s, strict=True):
        factor = rescale_factor(fi.length, kt, gamma0) if rescaled else float(fi.length)
        err = fi.err_naive if naive else fi.err
        qs.append(fi.q)
        ys.append(factor * fi.mean)
        es.append(factor * err)
        curves.append((label, fi.q, factor * fi.mean, factor * err))
    e = np.concatenate(es)
    pooled = FitInput(
        q=np.concatenate(qs),
        mean=np.concatenate(ys),
        err=e,
        err_naive=e,
        length=1.0,
        n_rows=sum(fi.n_rows for fi in loaded),
        params={},
        units="",
        computed=False,
        errors=loaded[0].errors,
        verdicts=tuple(v for fi in loaded for v in fi.verdicts),
        equilibrated=None,
        stationary_from=None,
        tau_int=np.concatenate([fi.tau_int for fi in loaded]),
    )
    return JointPool(pooled, curves, rescaled, {fi.units for fi in loaded})

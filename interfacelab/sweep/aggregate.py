"""Aggregate a sweep folder: replicates averaged per grid point, ready for the fits.

``fit cwt DIR`` and ``fit sharpening DIR`` read a sweep's manifest, take the spectrum of
every finished run, and average the replicates of each grid point:

* mean spectrum: the average of the replicates' mean spectra;
* error: ``sqrt(sum_i err_i^2) / n`` from the replicates' correlation-aware errors
  (replicates are independent), and, as a check, the scatter between replicates,
  ``replicate_chi2`` (about 1 when that scatter matches the errors);
* verdicts: per mode the worst over the replicates (``drift`` > ``short`` > ``ok``);
  ``equilibrated`` only if every replicate is.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from interfacelab.errors import InputError

__all__ = ["SweepGroup", "group_fit_input", "is_sweep_folder", "sweep_groups"]

_RANK = {"-": 0, "ok": 1, "short": 2, "drift": 3}


def is_sweep_folder(path) -> bool:
    from interfacelab.sweep.manifest import MANIFEST

    return Path(path).is_dir() and (Path(path) / MANIFEST).is_file()


@dataclass(frozen=True)
class SweepGroup:
    """The finished runs of one grid point."""

    params: dict
    spectra: tuple
    label: str


def _label(params: dict, axes) -> str:
    keys = [k for k in axes if k in params] or list(params)
    return ", ".join(f"{k} = {params[k]}" for k in keys)


def sweep_groups(folder) -> list[SweepGroup]:
    """Grid points of a sweep folder with at least one finished run that has a spectrum."""
    from interfacelab.sweep.manifest import read_manifest

    folder = Path(folder)
    manifest = read_manifest(folder)
    axes = [k for k, v in manifest["spec"]["grid"].items() if isinstance(v, list)]
    groups: dict[str, list] = {}
    params_of: dict[str, dict] = {}
    for run in manifest["runs"]:
        spec = run.get("files", {}).get("spectrum")
        if run.get("status") != "done" or spec is None:
            continue
        key = json.dumps(run["params"], sort_keys=True)
        groups.setdefault(key, []).append(folder / spec)
        params_of[key] = run["params"]
    if not groups:
        raise InputError(
            f"{folder}: no finished run with a spectrum (run the sweep, with [analysis] "
            "spectrum = true)"
        )
    return [
        SweepGroup(params=params_of[k], spectra=tuple(v), label=_label(params_of[k], axes))
        for k, v in groups.items()
    ]


def group_fit_input(group: SweepGroup, *, t_min: float | None = None):
    """The replicate average of one grid point as a :class:`~interfacelab.fit_input.FitInput`."""
    from interfacelab.fit_input import FitInput, load_spectrum_for_fit

    reps = [load_spectrum_for_fit(p, t_min=t_min) for p in group.spectra]
    q0 = reps[0].q
    for p, r in zip(group.spectra, reps, strict=True):
        if r.q.shape != q0.shape or not np.allclose(r.q, q0):
            raise InputError(f"{p}: its modes differ from the other replicates of {group.label}")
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
        max((r.verdicts[i] for r in reps), key=lambda v: _RANK.get(v, 0)) for i in range(q0.size)
    )
    eqs = [r.equilibrated for r in reps]
    starts = [r.stationary_from for r in reps]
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
            "short_edge_fraction": _mean_attr(reps, "short_edge_fraction"),
            "replicates": n,
        },
        notes=notes,
    )


def _mean_attr(reps, key):
    vals = [r.attrs.get(key) for r in reps if r.attrs.get(key) is not None]
    return float(np.mean(vals)) if vals else None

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

from interfacelab.errors import InputError
from interfacelab.sweep.spec import CASE_ANALYSIS_KEYS

__all__ = ["SweepGroup", "group_fit_input", "is_sweep_folder", "sweep_groups"]


def is_sweep_folder(path) -> bool:
    from interfacelab.io.sweep_manifest import MANIFEST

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
    from interfacelab.io.sweep_manifest import read_manifest

    folder = Path(folder)
    manifest = read_manifest(folder)
    axes = [k for k, v in manifest["spec"]["grid"].items() if isinstance(v, list)]
    cases = manifest["spec"].get("cases") or []
    axes += [
        k for k in (cases[0] if cases else {}) if k not in axes and k not in CASE_ANALYSIS_KEYS
    ]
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
    """The replicate average of one grid point, a
    :class:`~interfacelab.analysis.mean_spectrum.FitInput`
    (:func:`interfacelab.analysis.pooling.average_replicates`)."""
    from interfacelab.analysis.pooling import average_replicates
    from interfacelab.io.fit_input import load_spectrum_for_fit

    reps = [load_spectrum_for_fit(p, t_min=t_min) for p in group.spectra]
    return average_replicates(reps, [str(p) for p in group.spectra], group.label)

"""Longer runs in an existing sweep folder (``interfacelab sweep SPEC -o DIR --extend``).

A run's id and seed are hashes of its parameters, ``steps`` among them, so a spec whose
``steps`` grew names other runs.  With ``--extend`` the sweep instead lengthens the runs it
holds: the new spec may differ from the folder's only in ``steps`` (:data:`RUN_LENGTH_KEYS`,
in the grid or the cases), each run's no shorter than before, and in its ``name``.  A run
whose ``steps`` grew

- keeps its seed (the manifest records it, and ``extended_from`` lists the runs it grew from);
- moves to the folder of its new id, where its simulation file is resumed from its last
  frame up to the new ``steps`` (``simulate --resume``), bit for bit the run that the single
  command ``simulate ... --seed SEED --steps STEPS`` makes;
- has its interfaces and spectrum made again from the whole, longer run.

The order keeps the folder valid at every point: the new manifest is written first, then
each lengthened run's ``done.json``, spectrum and interfaces are deleted and its folder is
renamed (:func:`move_extended_runs`).  An interruption in between is finished by the same
command: a manifest entry with ``extended_from`` whose old folder still exists is moved then.
"""

from __future__ import annotations

import os
from pathlib import Path

from interfacelab.errors import InputError
from interfacelab.io.sweep_manifest import DONE
from interfacelab.sweep.spec import (
    RUN_LENGTH_KEYS,
    spec_without_run_length,
    without_run_length,
)

__all__ = ["move_extended_runs", "plan_extensions"]

#: A lengthened run's files made from its simulation, deleted before it is resumed
#: (``done.json`` first: a run without it is not done, whatever else its folder holds).
DERIVED_FILES = (DONE, "spectrum.h5", "interfaces.h5")


def plan_extensions(old: dict, spec, out) -> dict[str, dict]:
    """Which runs of ``spec`` lengthen a run of the manifest ``old``, checked.

    Parameters
    ----------
    old : dict
        The manifest of the folder ``out``.
    spec : SweepSpec
        The new specification.
    out : path
        The sweep folder (for messages).

    Returns
    -------
    dict
        New run id -> ``{"seed": int, "extended_from": [{"id", "steps"}, ...]}`` for every
        run whose ``steps`` grew and whose folder exists (the earliest run first).  Runs of
        the same length keep their id; a longer run that was never started is a new run
        (its own id and seed); neither is listed.

    Raises
    ------
    InputError
        The specs differ in more than the run lengths; a bridge sweep (its runs are not
        resumed); ``steps`` is an axis (a run's earlier length would be ambiguous); a run
        shorter than the one in the folder.
    """
    where = f"{spec.source or 'spec'}: --extend {out}"
    if spec.model == "bridge":
        raise InputError(f"{where}: a bridge sweep's runs are not resumed, so not lengthened")
    if _runs_less_lengths(old["spec"]) != _runs_less_lengths(spec.to_dict()):
        raise InputError(
            f"{where}: the folder holds a sweep of another specification (it may differ only "
            f"in {', '.join(f'`{k}`' for k in RUN_LENGTH_KEYS)}); give a new -o folder",
            option="output",
        )
    earlier: dict[tuple, dict] = {}
    for entry in old["runs"]:
        key = (without_run_length(entry["params"]), entry["replicate"])
        if key in earlier:
            raise InputError(
                f"{where}: two runs of the folder differ only in `steps` (an axis of runs "
                "of several lengths); --extend needs one length per grid point",
                option="output",
            )
        earlier[key] = entry
    plan: dict[str, dict] = {}
    seen: set[tuple] = set()
    for run in spec.runs():
        key = (without_run_length(run.params), run.replicate)
        if key in seen:
            raise InputError(
                f"{where}: two runs of the spec differ only in `steps`; --extend needs one "
                "length per grid point",
                option="output",
            )
        seen.add(key)
        before = earlier[key]  # the specs match less the lengths, so every run has one
        old_steps, new_steps = int(before["params"]["steps"]), int(run.params["steps"])
        if new_steps < old_steps:
            raise InputError(
                f"{where}: run {before['id']} ({_params_text(run.params)}) has {old_steps} "
                f"steps already; the spec asks for {new_steps}, and --extend only lengthens "
                "runs",
                option="output",
            )
        if new_steps > old_steps and (Path(out) / "runs" / before["id"]).is_dir():
            plan[run.run_id] = {
                "seed": int(before["seed"]),
                "extended_from": [
                    *before.get("extended_from", []),
                    {"id": before["id"], "steps": old_steps},
                ],
            }
    return plan


def move_extended_runs(manifest: dict, out) -> int:
    """Move each lengthened run's folder to its new id, its derived files deleted first.

    Idempotent: an entry whose earlier folder is gone (moved already, or never made) is
    left alone.  Returns the number of folders moved.
    """
    out = Path(out)
    moved = 0
    for entry in manifest["runs"]:
        history = entry.get("extended_from")
        if not history:
            continue
        old_folder = out / "runs" / history[-1]["id"]
        new_folder = out / entry["folder"]
        if not old_folder.is_dir() or new_folder.exists():
            continue
        for name in DERIVED_FILES:
            (old_folder / name).unlink(missing_ok=True)
        os.replace(old_folder, new_folder)
        moved += 1
    return moved


def _runs_less_lengths(spec: dict) -> dict:
    """What decides a spec's runs but their lengths (its ``name`` only labels it: a longer
    copy of ``study.toml`` may be ``study_long.toml``)."""
    out = spec_without_run_length(spec)
    out.pop("name", None)
    return out


def _params_text(params: dict) -> str:
    return ", ".join(f"{k} = {v}" for k, v in params.items() if k not in RUN_LENGTH_KEYS)

"""The chain simulate -> extract -> spectrum -> fit cwt, written once.

``interfacelab pipeline`` (:mod:`interfacelab.workflows.pipeline`) runs it on a small
default system, the sweep runner (:mod:`interfacelab.sweep.runner`) once per run of a
grid, and ``benchmarks/physics_voronoi_sharpening.py`` once per seed.  Each stage is the
use case of its command, so every file of the chain is the one the command would write.

Stages and their files (``files`` keys):

============  ==================================  ===========================================
stage         writes                              skipped when
============  ==================================  ===========================================
simulate      ``simulation`` (cells) or           ``simulate`` is None
              ``interfaces`` (bridge)
extract       ``interfaces`` (cell models)        the model is ``bridge``; ``extract`` False
spectrum      ``spectrum`` (+ ``spectrum_plot``)  ``spectrum`` is None
fit           ``fit`` (JSON, + ``fit_plot``)      ``fit`` is None
============  ==================================  ===========================================

With ``keep_done`` (the sweep's retried tasks) a stage whose output exists is not run
again, and a cell simulation whose file exists is resumed from its last checkpoint (or
started again when it was killed before its first one).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from interfacelab.io.atomic import write_json
from interfacelab.workflows.extract import extract_snapshot_file
from interfacelab.workflows.fit import fit_cwt_file
from interfacelab.workflows.simulate import (
    simulate_bridge_file,
    simulate_vertex_file,
    simulate_voronoi_file,
)
from interfacelab.workflows.spectrum import spectrum_file

__all__ = ["SIMULATE", "run_chain"]

#: The simulate use case of each model.
SIMULATE = {
    "bridge": simulate_bridge_file,
    "voronoi": simulate_voronoi_file,
    "vertex": simulate_vertex_file,
}


def run_chain(
    model: str,
    files: dict[str, Path],
    *,
    simulate: dict | None,
    extract: bool = True,
    spectrum: dict | None = None,
    fit: dict | None = None,
    keep_done: bool = False,
    force: bool = False,
    progress: bool | None = None,
    command_line: str | None = None,
    on_warning: Callable[[str], None] | None = None,
    log: Callable[[str], None] | None = None,
    stage_seconds: dict[str, float] | None = None,
) -> dict[str, dict]:
    """Run the stages of the chain that are asked for; return each stage's ``--json`` result.

    Parameters
    ----------
    model : {"bridge", "voronoi", "vertex"}
        The model simulated.
    files : dict of str to Path
        The outputs, by the keys of the module's table (``simulation``, ``interfaces``,
        ``spectrum``, ``spectrum_plot``, ``fit``, ``fit_plot``; the plots are optional).
    simulate : dict or None
        Keyword arguments of the model's simulate use case (its parameters and ``seed``),
        or None to start from existing files.
    extract : bool
        Extract the interfaces of a cell simulation.
    spectrum : dict or None
        Keyword arguments of :func:`~interfacelab.workflows.spectrum.spectrum_file`
        (``t_min``, ``window``, ``n_points``), or None to stop before the spectrum.
    fit : dict or None
        Keyword arguments of :func:`~interfacelab.workflows.fit.fit_cwt_file` (``q2_max``),
        or None for no fit; the fit's result is also written as JSON to ``files["fit"]``.
    keep_done : bool
        Skip stages whose output exists; resume a cell simulation whose file exists.
    force : bool
        Overwrite existing outputs (ignored with ``keep_done``).
    progress, command_line, on_warning
        Passed to the stages (progress bars, provenance, the simulations' warnings).
    log : callable, optional
        Receives one line as each stage starts.
    stage_seconds : dict, optional
        Filled with each stage's wall time (seconds).

    Returns
    -------
    dict
        ``{"simulate": ..., "extract": ..., "spectrum": ..., "fit": ...}`` for the stages
        that ran.
    """
    say = log or (lambda line: None)
    timings = {} if stage_seconds is None else stage_seconds
    out: dict[str, dict] = {}

    def stage(name: str, fn, *args, **kwargs) -> dict:
        t0 = time.perf_counter()
        out[name] = fn(*args, **kwargs)
        timings[name] = time.perf_counter() - t0
        return out[name]

    def skip(key: str) -> bool:
        return keep_done and Path(files[key]).exists()

    common = dict(progress=progress, command_line=command_line)
    if simulate is not None:
        target = files["interfaces" if model == "bridge" else "simulation"]
        say(f"simulate {model} -> {target}")
        if model == "bridge":
            if not skip("interfaces"):
                stage("simulate", simulate_bridge_file, target, force=force, **common, **simulate)
        else:
            stage(
                "simulate",
                _simulate_cells,
                model,
                target,
                simulate,
                keep_done,
                force,
                common,
                on_warning,
            )
    if model != "bridge" and extract:
        if not skip("interfaces"):
            say(f"extract -> {files['interfaces']}")
            stage(
                "extract",
                extract_snapshot_file,
                files["simulation"],
                files["interfaces"],
                force=force,
                **common,
            )
    if spectrum is not None and not skip("spectrum"):
        say(f"spectrum -> {files['spectrum']}")
        stage(
            "spectrum",
            spectrum_file,
            files["interfaces"],
            files["spectrum"],
            plot=files.get("spectrum_plot"),
            force=force,
            command_line=command_line,
            **spectrum,
        )
    if fit is not None:
        say(f"fit cwt -> {files['fit']}")
        res = stage(
            "fit", fit_cwt_file, files["spectrum"], plot=files.get("fit_plot"), force=force, **fit
        )
        write_json(files["fit"], res, force=force)
    return out


def _simulate_cells(model, path: Path, options: dict, keep_done, force, common, on_warning):
    """A Voronoi or vertex run; with ``keep_done``, resumed when its file exists."""
    run = SIMULATE[model]
    kw = dict(options, on_warning=on_warning, **common)
    if keep_done and Path(path).exists():
        if _resumable(path):
            # every error of the resume (an interrupt, other parameters, a full disk, another
            # writer) ends the task with the file as it was: frames are never thrown away
            return run(path, resume=True, **kw)
        Path(path).unlink()  # killed before its first checkpoint: start again
    return run(path, force=force and not keep_done, **kw)


def _resumable(path: Path) -> bool:
    """Whether a simulation file may hold frames to resume: a process is writing it, or it
    has a checkpoint that counts a frame.  Only a file with neither (a run killed before its
    first checkpoint, or before its HDF5 file was complete) is started again.  The file is
    opened as every reader opens it (:func:`interfacelab.io.hdf5.open_checked`), so one left
    marked "open for write" by a killed writer is read, not taken for a broken one."""
    from interfacelab.errors import InputError
    from interfacelab.io.hdf5 import open_checked
    from interfacelab.io.lock import writer_pid
    from interfacelab.io.snapshot_frames import newest_checkpoint_frames

    if writer_pid(path) is not None:
        return True
    try:
        with open_checked(path) as f:
            frames = newest_checkpoint_frames(f)
    except InputError:
        return False
    return bool(frames)

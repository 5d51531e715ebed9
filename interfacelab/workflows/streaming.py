"""Streamed simulation runs: frames to disk as they are made, resume, stop cleanly.

The Voronoi and vertex use cases (:mod:`interfacelab.workflows.simulate`) hand their
stepping loop to :func:`stream_run`, which writes every ``save_every``-th frame,
checkpoints, watches disk space and signals, and on ``--resume`` continues bit for bit.
"""

from __future__ import annotations

import contextlib
import time
from pathlib import Path

from interfacelab.errors import DiskFullError, InputError
from interfacelab.io.trajectory import Checkpoint, TrajectoryWriter
from interfacelab.limits import DISK_MARGIN, free_space, human_bytes
from interfacelab.models.delaunay import TriangulationError
from interfacelab.models.stability import dt_warning
from interfacelab.models.voronoi_dynamics import SimulationError
from interfacelab.parameters import PARAMETERS
from interfacelab.progress import Progress
from interfacelab.signals import StopSignals

#: Memory a simulated cell needs, bounded generously (bytes; positions, velocities,
#: triangulation or vertex network, neighbour lists and work arrays).
CELL_BYTES = 2048


@contextlib.contextmanager
def setup_interrupted(output, resume: bool):
    """Ctrl-C or SIGTERM while a run is being set up: one clean line, nothing left."""

    try:
        yield
    except KeyboardInterrupt:
        writer = TrajectoryWriter.open_for(output)  # opened, but not yet handed back
        if writer is not None:
            writer.close()
        if resume:
            raise InputError(f"interrupted; {output} was left as it was") from None
        if writer is not None:
            Path(output).unlink(missing_ok=True)
        raise InputError("interrupted before the first frame; no output was written") from None


def open_for_resume(output, params: dict):
    """Open an interrupted run for ``--resume``; refuse one made with other parameters.

    ``params`` is the run's record (:meth:`interfacelab.parameters.ParameterSet.check`);
    the parameters compared are the model's
    :meth:`~interfacelab.parameters.ParameterSet.resume_keys`.

    Returns ``(writer, checkpoint)``; the caller closes the writer.
    """

    if not Path(output).exists():
        raise InputError(f"{output}: no such file to --resume", option="resume")
    writer, ck, old = TrajectoryWriter.resume(output)
    # the model's physical parameters, seed and save_every (interfacelab.parameters)
    for key in PARAMETERS[params["model"]].resume_keys():
        if key in old and key in params and old[key] != params[key]:
            writer.close()
            raise InputError(
                f"{output}: --{key.replace('_', '-')} {params[key]} differs from the run "
                f"being resumed ({old[key]})",
                option=key,
            )
    if int(params["steps"]) < ck.step:
        writer.close()
        raise InputError(
            f"{output}: the run is already at step {ck.step}, beyond --steps {params['steps']}; "
            f"pass --steps > {ck.step} to extend it",
            option="steps",
        )
    return writer, ck


def dt_warnings(model: str, params: dict, tension_convention: str) -> list[str]:
    """A warning when ``--dt`` is large for the stiffness of the model (models.stability).

    None for HMC: a trajectory that blows up is rejected, and the tuning shortens the step.
    """
    if params["dynamics"] == "hmc":
        return []

    w = dt_warning(
        model,
        params["dt"],
        ka=params["ka"],
        gamma0=params["gamma0"],
        kt=params["kt"],
        p0=params["p0"],
        dynamics=params["dynamics"],
        tension_convention=tension_convention,
    )
    return [w] if w else []


def frames_ahead(start: int, steps: int, save_every: int, first: bool) -> int:
    """Frames a run from step ``start`` to ``steps`` writes (one every ``save_every`` steps
    and one at the end; ``first``: also one at ``start``)."""
    if steps <= start:
        return int(first)
    n = steps // save_every - start // save_every
    if steps % save_every:
        n += 1
    return int(n) + int(first)


def space_warning(writer, frames: int) -> str | None:
    """A warning when the disk (or the file-size limit) cannot hold the frames to come."""

    # what the writer's check before each frame keeps free counts as needed
    need = frames * writer.frame_bytes_estimate + DISK_MARGIN + (16 << 10)
    have = free_space(writer.path)
    if need <= have:
        return None
    return (
        f"{writer.path}: the run's {frames} frames need about {human_bytes(need)}, but only "
        f"{human_bytes(have)} can be written there; it will stop when the disk is full, "
        "keeping every frame written (raise --save-every to write fewer frames)"
    )


def stream_run(
    sim,
    writer,
    *,
    steps,
    save_every,
    progress,
    output,
    resumed_from,
    label,
    frame,
    checkpoint,
    series,
    warnings=(),
    on_warning=None,
) -> dict:
    """Advance ``sim`` to ``steps``, saving a frame and a checkpoint every ``save_every``.

    Ctrl-C and SIGTERM stop cleanly between frames (a signal that arrives while a frame
    and its checkpoint are written is held until both are complete, so every per-frame
    dataset has the same length); a blow-up or a full disk stops with a message, keeping
    every frame written before.  ``frame``, ``checkpoint`` and ``series`` return the
    model's arrays and extra per-frame scalars.  ``warnings`` (and one about disk space,
    if the frames to come may not fit) are passed to ``on_warning`` as the run starts and
    returned.  Returns the common part of the JSON summary.
    """

    def save() -> None:
        writer.append_frame(
            frame(),
            {
                "time": sim.time,
                "step": sim.step,
                "energy": sim.energy,
                "energy_quad": sim.e_quad,
                "line_length": sim.l_het,
                "kinetic": sim.kinetic_energy,
                **series(),
            },
        )
        extra = series()
        writer.write_checkpoint(
            Checkpoint(
                arrays=checkpoint(),
                time=sim.time,
                xi=sim.xi,
                eta=sim.eta,
                step=sim.step,
                n_frames=writer.n_frames,
                n_flips=int(extra.get("n_flips", 0)),
                n_rebuilds=int(extra.get("n_rebuilds", 0)),
                n_t1=int(extra.get("n_t1", 0)),
            )
        )

    warnings = list(warnings)
    start_step = sim.step
    t0 = time.perf_counter()
    status = "done"
    message = None
    last_good = None
    with StopSignals() as stop:
        try:
            if resumed_from is not None and sim.step >= steps:
                warnings.append(
                    f"{output}: the run is already at step {sim.step} = --steps; nothing to "
                    "run (pass a larger --steps to extend it)"
                )
            ahead = frames_ahead(sim.step, steps, save_every, resumed_from is None)
            space = space_warning(writer, ahead)
            if space:
                warnings.append(space)
            if on_warning is not None:
                for w in warnings:
                    on_warning(w)
            writer.start()
            if resumed_from is None:
                with stop.deferred():
                    save()
            total = max(steps - sim.step, 0)
            with Progress(total, label, "steps", enabled=progress) as bar:
                while sim.step < steps:
                    n = min(save_every - sim.step % save_every, steps - sim.step)
                    sim.run(n)
                    bar.advance(n)
                    stop.check()
                    if sim.step % save_every == 0 or sim.step == steps:
                        with stop.deferred():
                            save()
        except KeyboardInterrupt:
            status = "interrupted"
        except DiskFullError as e:
            status = "disk full"
            message = str(e)
        except (SimulationError, TriangulationError, InputError) as e:  # a blow-up
            status = "failed"
            message = str(e) if isinstance(e, SimulationError) else f"step {sim.step}: {e}"
            last_good = getattr(e, "last_good_step", None)
        finally:
            writer.close()
            frames = writer.committed
    wall = time.perf_counter() - t0
    done = sim.step - start_step
    if status != "done" and frames == 0 and resumed_from is None:
        Path(output).unlink(missing_ok=True)
    if status == "interrupted" and frames == 0 and resumed_from is None:
        raise InputError("interrupted before the first frame; no output was written")
    if status == "interrupted":
        raise InputError(
            f"interrupted at step {sim.step}; {frames} frames kept in {output}; "
            "continue with the same command and --resume"
        )
    if status == "disk full":
        if frames == 0 and resumed_from is None:
            message = message.split("; 0 frames kept")[0] + "; no output was written"
        raise DiskFullError(message)
    if status == "failed":
        saved = (sim.step // save_every) * save_every  # the last frame saved before the stop
        if last_good is not None and frames and saved > last_good:
            raise InputError(
                f"{message}; {frames} frames kept in {output}, of which those after step "
                f"{last_good} already show the blow-up (extract --frames leaves them out)"
            )
        raise InputError(f"{message}; {frames} frames up to the last good one kept in {output}")
    return {
        "output": str(output),
        "frames": int(frames),
        "steps": int(sim.step),
        "steps_run": int(done),
        "resumed_from": resumed_from,
        "wall_seconds": wall,
        "cell_steps_per_second": done * sim.n_cells / wall if wall > 0 and done else None,
        "energy": sim.energy,
        "warnings": warnings,
    }

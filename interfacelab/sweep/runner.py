"""Run a sweep on Dask: one task per run, resumable, with a manifest.

Layout of the output folder::

    DIR/manifest.json            the spec, and per run: parameters, seed, status, files, error
    DIR/runs/<run id>/simulation.h5   (cell models; bridge: interfaces.h5 directly)
    DIR/runs/<run id>/interfaces.h5   (cell models, when [analysis] extract)
    DIR/runs/<run id>/spectrum.h5     (when [analysis] spectrum)
    DIR/runs/<run id>/done.json       written last: the run's result; its presence = done

Each task (:func:`execute_run`) is idempotent: it skips the steps whose output exists and
resumes a simulation from its last checkpoint (``--resume``), so a task retried after its
worker died loses at most the steps since the last saved frame, and re-running a sweep
skips finished runs without starting a cluster.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from interfacelab.errors import InputError
from interfacelab.sweep.manifest import DONE, MANIFEST, read_manifest

__all__ = ["execute_run", "plan_sweep", "read_manifest", "run_sweep"]

def _write_json(path: Path, data) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_text(json.dumps(data, indent=1, sort_keys=True))
    os.replace(tmp, path)


def _simulate(model: str, path: Path, params: dict, seed: int) -> dict:
    from interfacelab import pipeline

    if model == "bridge":
        return pipeline.simulate_bridge_file(
            path, seed=seed, force=True, progress=False, command_line=None, **params
        )
    run = pipeline.simulate_voronoi_file if model == "voronoi" else pipeline.simulate_vertex_file
    resume = path.exists()
    if resume:
        try:
            return run(path, seed=seed, resume=True, progress=False, **params)
        except InputError:
            path.unlink()  # killed before its first checkpoint: start again
    return run(path, seed=seed, progress=False, **params)


def execute_run(task: dict) -> dict:
    """Do one run (a Dask task): simulate, extract, spectrum, as far as not yet done.

    Parameters
    ----------
    task : dict
        ``model``, ``folder`` (the run's folder), ``params``, ``seed``, ``analysis``.

    Returns
    -------
    dict
        The run's result (also written to ``done.json``): files, wall time, the key numbers.
    """
    from interfacelab import pipeline

    t0 = time.perf_counter()
    folder = Path(task["folder"])
    folder.mkdir(parents=True, exist_ok=True)
    done = folder / DONE
    if done.is_file():
        return json.loads(done.read_text())
    model, params, seed, analysis = task["model"], task["params"], task["seed"], task["analysis"]
    files = {}
    summary: dict = {}
    if model == "bridge":
        ifc = folder / "interfaces.h5"
        if not ifc.exists():
            sim = _simulate(model, ifc, params, seed)
            summary["simulate"] = {k: sim.get(k) for k in ("frames", "steps_per_second")}
        files["interfaces"] = str(ifc)
    else:
        sim_path = folder / "simulation.h5"
        sim = _simulate(model, sim_path, params, seed)
        summary["simulate"] = {
            k: sim.get(k) for k in ("frames", "cell_steps_per_second", "wall_seconds")
        }
        files["simulation"] = str(sim_path)
        ifc = folder / "interfaces.h5"
        if analysis.get("extract", True):
            if not ifc.exists():
                ex = pipeline.extract_snapshot_file(sim_path, ifc, progress=False)
                summary["extract"] = {k: ex.get(k) for k in ("frames", "missing_frames")}
            files["interfaces"] = str(ifc)
    if analysis.get("spectrum", True) and "interfaces" in files:
        spec = folder / "spectrum.h5"
        if not spec.exists():
            res = pipeline.spectrum_file(
                files["interfaces"],
                spec,
                t_min=analysis.get("t_min"),
                window=analysis.get("window"),
                n_points=analysis.get("points"),
            )
            summary["spectrum"] = {
                k: res.get(k) for k in ("n_interfaces", "equilibrated", "stationary_from")
            }
        files["spectrum"] = str(spec)
    result = {
        "files": files,
        "summary": summary,
        "wall_seconds": time.perf_counter() - t0,
        "worker_pid": os.getpid(),
    }
    _write_json(done, result)
    return result


def plan_sweep(spec, out) -> tuple[list[dict], dict]:
    """The tasks of a sweep and its manifest (existing entries kept, statuses refreshed)."""
    out = Path(out)
    manifest_path = out / MANIFEST
    if manifest_path.exists():
        old = read_manifest(out)
        if old.get("spec") != spec.to_dict():
            raise InputError(
                f"{out}: holds a sweep of another specification; give a new -o folder (or "
                "the same spec to resume it)",
                option="output",
            )
    tasks, entries = [], []
    for run in spec.runs():
        folder = out / "runs" / run.run_id
        task = {
            "model": spec.model,
            "folder": str(folder),
            "params": run.params,
            "seed": run.seed,
            "analysis": spec.analysis_options(),
            "id": run.run_id,
        }
        entry = run.to_dict()
        entry["folder"] = str(folder.relative_to(out))
        if (folder / DONE).is_file():
            entry.update(status="done", **_done_entry(folder, out))
        else:
            entry["status"] = "pending"
            tasks.append(task)
        entries.append(entry)
    manifest = {
        "format": "interfacelab-sweep-1",
        "spec": spec.to_dict(),
        "spec_file": spec.source,
        "runs": entries,
    }
    return tasks, manifest


def _done_entry(folder: Path, out: Path) -> dict:
    res = json.loads((folder / DONE).read_text())
    files = {k: str(Path(v).resolve().relative_to(out.resolve())) for k, v in res["files"].items()}
    return {"files": files, "wall_seconds": res.get("wall_seconds"), "error": None}


def _client(scheduler: str | None, workers: int | None, stack):
    """A Dask client: a loopback LocalCluster by default, or the scheduler at ADDRESS."""
    import logging

    from distributed import Client, LocalCluster

    logging.getLogger("distributed").setLevel(logging.CRITICAL)
    if scheduler is not None:
        try:
            return stack.enter_context(Client(scheduler, timeout=10))
        except (OSError, TimeoutError) as e:
            raise InputError(
                f"--scheduler {scheduler}: cannot reach the Dask scheduler ({e})",
                option="scheduler",
            ) from None
    n = workers if workers is not None else max(1, (os.cpu_count() or 1))
    env = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    cluster = stack.enter_context(
        LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            env=env,
            silence_logs=logging.CRITICAL,
        )
    )
    return stack.enter_context(Client(cluster))


def run_sweep(
    spec,
    out,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    client=None,
    retries: int = 2,
    progress: bool | None = None,
) -> dict:
    """Run every pending run of ``spec`` into the folder ``out``.

    Parameters
    ----------
    spec : SweepSpec
    out : path
        Output folder (created); re-running with the same spec resumes it.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); default a LocalCluster.
    workers : int, optional
        Workers of the LocalCluster (default the number of cores).
    client : distributed.Client, optional
        Use this client (tests, notebooks) instead of making one.
    retries : int
        Times a task that raised is retried (a task whose worker died is rescheduled by
        Dask on its own, and resumes from its checkpoint).

    Returns
    -------
    dict
        ``runs``, ``done``, ``skipped``, ``failed`` (with each failed run's parameters and
        error), ``output``, ``wall_seconds`` (DESIGN's sweep keys).
    """
    from contextlib import ExitStack

    from interfacelab.sweep.progress import SweepProgress

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"{out}: exists and is not a folder", option="output")
    t0 = time.perf_counter()
    tasks, manifest = plan_sweep(spec, out)
    out.mkdir(parents=True, exist_ok=True)
    _write_json(out / MANIFEST, manifest)
    skipped = len(manifest["runs"]) - len(tasks)
    failed: list[dict] = []
    done = 0
    by_id = {e["id"]: e for e in manifest["runs"]}
    if tasks:
        with ExitStack() as stack:
            if client is None:
                client = _client(scheduler, workers, stack)
            from distributed import as_completed

            futures = {}
            for t in tasks:
                f = client.submit(
                    execute_run, t, key=f"interfacelab-{t['id']}", retries=retries, pure=False
                )
                futures[f] = t
            bar = stack.enter_context(SweepProgress(len(tasks), enabled=progress))
            for fut in as_completed(futures):
                t = futures[fut]
                entry = by_id[t["id"]]
                try:
                    fut.result()
                    entry.update(status="done", **_done_entry(Path(t["folder"]), out))
                    done += 1
                    bar.update(done=1)
                except Exception as e:  # noqa: BLE001 - every failure is reported, not raised
                    msg = f"{type(e).__name__}: {e}".splitlines()[0]
                    entry.update(status="failed", error=msg)
                    failed.append(
                        {"id": t["id"], "params": t["params"], "seed": t["seed"], "error": msg}
                    )
                    bar.update(failed=1)
                    bar.report(f"run {t['id']} {json.dumps(t['params'])} failed: {msg}")
                _write_json(out / MANIFEST, manifest)
    return {
        "output": str(out),
        "manifest": str(out / MANIFEST),
        "model": spec.model,
        "runs": len(manifest["runs"]),
        "done": done,
        "skipped": skipped,
        "failed": failed,
        "wall_seconds": time.perf_counter() - t0,
    }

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

Everything is checked before any folder is made or cluster started (:func:`check_sweep`):
every run's options, the output folder, the scheduler's address.  The local cluster talks
TLS with credentials made for it alone (``distributed.Security.temporary()``), so no other
process, of this user or another, can connect to it and run code.  A run that finds the disk
full stops the sweep with one line; Ctrl-C and SIGTERM close the cluster and its worker
processes.  Either way the manifest stays valid, and the same command resumes the sweep.
"""

from __future__ import annotations

import contextlib
import itertools
import json
import os
import re
import signal
import threading
import time
from pathlib import Path

from interfacelab.errors import DiskFullError, InputError
from interfacelab.io.atomic import write_json
from interfacelab.io.sweep_manifest import DONE, MANIFEST, read_manifest
from interfacelab.parameters import BRIDGE, PARAMETERS
from interfacelab.sweep.extend import move_extended_runs, plan_extensions
from interfacelab.sweep.spec import simulate_options

__all__ = [
    "check_output_folder",
    "check_runs",
    "check_scheduler",
    "check_sweep",
    "execute_run",
    "plan_sweep",
    "read_manifest",
    "run_sweep",
]

#: Seconds between two writes of the manifest while runs finish (it is written at the end too).
MANIFEST_EVERY = 1.0
#: Schemes a scheduler's address may have.
SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")
#: Bytes of memory the sweep process holds per run (task, manifest entry, future).
RUN_BYTES = 4096


def _write_json(path: Path, data) -> None:
    """Write the manifest or a run's result over its previous version, atomically."""
    write_json(path, data, force=True)


# --------------------------------------------------------------------------- checks


def _check_bridge(opts: dict, output: Path | None) -> None:
    from interfacelab.models.bridge import check_bridge_size

    params = BRIDGE.check(**opts)  # the rules of simulate bridge (interfacelab.parameters)
    # memory, and the file against the free space and ulimit -f
    check_bridge_size(params["seed"], params["samples"], params["length"], output)


def _check_cell(model: str, opts: dict) -> None:
    from interfacelab.workflows.simulate import check_cell_run

    check_cell_run(PARAMETERS[model], opts)  # the rules of simulate MODEL, and memory


def _point_text(params: dict, axes) -> str:
    keys = [k for k in axes if k in params]
    if not keys:
        return "[grid]"
    return "[grid] point " + ", ".join(f"{k} = {json.dumps(params[k])}" for k in keys)


#: Grids of at most this many points have every point checked; larger ones a selection
#: (:func:`_points_to_check`).
FULL_CHECK_POINTS = 500
#: Options that decide which other options a run uses (``used_with`` in the declarations).
SELECTORS = {
    model: tuple(dict.fromkeys(p.used_with[0] for p in declared if p.used_with is not None))
    for model, declared in PARAMETERS.items()
}
#: Options whose largest (smallest) value makes a run the largest, per model.
LARGEST = {
    "bridge": ("samples", "length"),
    "voronoi": ("length", "steps", "relax_steps"),
    "vertex": ("length", "steps", "relax_steps"),
}
SMALLEST = {"bridge": (), "voronoi": ("save_every",), "vertex": ("save_every",)}


def _points_to_check(spec) -> list[dict]:
    """The grid points to check before a sweep starts.

    Up to :data:`FULL_CHECK_POINTS` points: all of them.  Beyond: for every combination of
    the values of the options that select others (:data:`SELECTORS`: potential, method,
    dynamics), each value of each axis on the first point, and the largest run
    (:data:`LARGEST`, :data:`SMALLEST`).  Options are checked one by one except for the
    run's size, so this finds every bad value.
    """
    from interfacelab.sweep.spec import run_params

    if spec.n_points <= FULL_CHECK_POINTS:
        return spec.points()
    axes = {k: v for k, v in spec.grid.items() if isinstance(v, list)}
    cases = spec.simulate_cases or [{}]
    base = {k: (v[0] if isinstance(v, list) else v) for k, v in spec.grid.items()}
    base.update(cases[0])
    selectors = [k for k in SELECTORS[spec.model] if k in axes]
    found = []
    for combo in itertools.product(*(axes[k] for k in selectors)):
        start = dict(base, **dict(zip(selectors, combo, strict=True)))
        found.append(start)
        found += [dict(start, **{k: v}) for k, vals in axes.items() for v in vals]
        found += [dict(start, **case) for case in cases]
    big = dict(base)
    for keys, pick in ((LARGEST[spec.model], max), (SMALLEST[spec.model], min)):
        for k in keys:
            if k in axes and all(isinstance(v, (int, float)) for v in axes[k]):
                big[k] = pick(axes[k])
    found += [dict(big, **case) for case in cases]  # every case with the largest grid values
    seen, out = set(), []
    for point in found:
        params = run_params(spec.model, point)
        key = json.dumps(params, sort_keys=True)
        if key not in seen:
            seen.add(key)
            out.append(params)
    return out


def _check_unused(spec) -> None:
    """Refuse a grid option that no run uses (``gamma`` with only the cusp potential)."""
    from interfacelab.sweep.spec import USED_ONLY_WITH

    for key, (selector, using, default) in USED_ONLY_WITH[spec.model].items():
        if key not in spec.grid and key not in spec.case_keys:
            continue
        values = spec.values(selector, default)
        if not any(v in using for v in values):
            raise InputError(
                f"{spec.source}: [grid] `{key}` is used by no run: only {selector} "
                f"{' or '.join(using)} uses it"
            )


def check_runs(spec, out=None) -> None:
    """Check the options of the runs of ``spec`` (ranges, memory, disk) before any work.

    Each run is checked as its simulate command would check it, with the options it gets
    (:func:`interfacelab.sweep.spec.simulate_options`): every run of a grid of up to
    :data:`FULL_CHECK_POINTS` points, in a larger one a selection that holds every value
    with every potential, method or dynamics, and the largest run (:func:`_points_to_check`).
    An option of the grid that no run uses is an error too.  With the output folder
    ``out``, a bridge run's file is checked against the free space and ``ulimit -f``.

    Raises
    ------
    InputError
        One line naming the spec file, the grid point and the option.
    """
    from interfacelab.limits import check_memory
    from interfacelab.sweep.spec import run_folder_name

    axes = list(spec.axes)
    for params in _points_to_check(spec):
        opts = simulate_options(spec.model, params)
        file = None
        if out is not None:
            file = Path(out) / "runs" / run_folder_name(params, 0) / "interfaces.h5"
        try:
            if spec.model == "bridge":
                _check_bridge(opts, file)
            else:
                _check_cell(spec.model, opts)
        except InputError as e:
            raise InputError(
                f"{spec.source}: {_point_text(params, axes)}: {e}", option=e.option
            ) from None
    _check_unused(spec)
    n_runs = spec.n_points * spec.replicates
    check_memory(n_runs * RUN_BYTES, "the sweep's runs")


def check_output_folder(out) -> Path:
    """Check that the folder ``out`` exists and is writable, or can be made; make nothing."""
    out = Path(out)
    if out.exists():
        if not out.is_dir():
            raise InputError(f"-o {out}: exists and is not a folder", option="output")
        if not os.access(out, os.W_OK | os.X_OK):
            raise InputError(f"-o {out}: the folder is not writable", option="output")
        return out
    for parent in out.parents:
        if parent.exists():
            if not parent.is_dir():
                raise InputError(f"-o {out}: {parent} is not a folder", option="output")
            if not os.access(parent, os.W_OK | os.X_OK):
                raise InputError(
                    f"-o {out}: cannot make the folder ({parent} is not writable)", option="output"
                )
            break
    return out


_ADDRESS = re.compile(
    r"^(?:(?P<scheme>[A-Za-z][A-Za-z0-9+.-]*)://)?(?P<host>\[[0-9A-Fa-f:.]+\]|[^:/\[\]\s]+):(?P<port>[0-9]{1,5})/?$"
)


def check_scheduler(address: str) -> str:
    """Check the syntax of a scheduler address (``tcp://host:8786``); return it.

    Raises
    ------
    InputError
        Naming ``--scheduler`` and the expected form.
    """
    form = "give SCHEME://HOST:PORT, e.g. tcp://login1:8786"
    m = _ADDRESS.match(address)
    if m is None:
        raise InputError(
            f"--scheduler {address!r}: not a scheduler address; {form}", option="scheduler"
        )
    scheme = (m["scheme"] or "tcp").lower()
    if scheme not in SCHEMES:
        raise InputError(
            f"--scheduler {address!r}: unknown scheme {scheme!r} (one of {', '.join(SCHEMES)}); "
            f"{form}",
            option="scheduler",
        )
    if not 1 <= int(m["port"]) <= 65535:
        raise InputError(
            f"--scheduler {address!r}: the port must lie in 1..65535; {form}", option="scheduler"
        )
    return address


def check_sweep(spec, out, scheduler: str | None = None) -> Path:
    """Everything :func:`run_sweep` checks before it makes a folder or starts a cluster."""
    out = check_output_folder(out)
    if scheduler is not None:
        check_scheduler(scheduler)
    check_runs(spec, out)
    return out


# --------------------------------------------------------------------------- one run


#: What a run's ``done.json`` keeps of each stage's result (cell models, bridges).
_SUMMARY_KEYS = {
    False: {
        # start: the Voronoi start's islands and re-typings (docs/voronoi.md)
        "simulate": ("frames", "cell_steps_per_second", "wall_seconds", "start"),
        "extract": ("frames", "missing_frames", "frames_with_islands"),
        "spectrum": ("n_interfaces", "equilibrated", "stationary_from"),
    },
    True: {
        "simulate": ("frames", "steps_per_second"),
        "spectrum": ("n_interfaces", "equilibrated", "stationary_from"),
    },
}


def execute_run(task: dict) -> dict:
    """Do one run (a Dask task): simulate, extract, spectrum, as far as not yet done.

    Parameters
    ----------
    task : dict
        ``model``, ``folder`` (the run's folder), ``params``, ``seed``, ``analysis``.

    Returns
    -------
    dict
        The run's result (also written to ``done.json``): files, wall time, the key
        numbers, the simulation's warnings.
    """
    from interfacelab.workflows.chain import run_chain

    t0 = time.perf_counter()
    folder = Path(task["folder"])
    folder.mkdir(parents=True, exist_ok=True)
    done = folder / DONE
    if done.is_file():
        return json.loads(done.read_text())
    model, params, seed, analysis = task["model"], task["params"], task["seed"], task["analysis"]
    files = {"interfaces": folder / "interfaces.h5", "spectrum": folder / "spectrum.h5"}
    if model != "bridge":
        files["simulation"] = folder / "simulation.h5"
    extract = model != "bridge" and analysis.get("extract", True)
    spectrum = analysis.get("spectrum", True) and (model == "bridge" or extract)
    options = {"t_min": "t_min", "window": "window", "n_points": "points"}
    warnings: list[str] = []
    out = run_chain(
        model,
        files,
        simulate=dict(simulate_options(model, params), seed=seed),
        extract=extract,
        spectrum={k: analysis.get(a) for k, a in options.items()} if spectrum else None,
        keep_done=True,
        progress=False,
        on_warning=warnings.append,
    )
    summary = {
        stage: {k: out[stage].get(k) for k in keys}
        for stage, keys in _SUMMARY_KEYS[model == "bridge"].items()
        if stage in out
    }
    kept = {"simulation": True, "interfaces": model == "bridge" or extract, "spectrum": spectrum}
    files = {k: str(v) for k, v in files.items() if kept[k]}
    result = {
        "files": files,
        "summary": summary,
        "warnings": warnings,
        "wall_seconds": time.perf_counter() - t0,
        "worker_pid": os.getpid(),
    }
    _write_json(done, result)
    return result


def plan_sweep(spec, out, extend: bool = False) -> tuple[list[dict], dict]:
    """The tasks of a sweep and its manifest (existing entries kept, statuses refreshed).

    With ``extend``, the folder's sweep may differ from ``spec`` in its runs' ``steps``:
    the runs that grew keep their seeds and are listed with ``extended_from``
    (:mod:`interfacelab.sweep.extend`; :func:`run_sweep` moves their folders)."""
    out = Path(out)
    manifest_path = out / MANIFEST
    known: dict[str, dict] = {}
    if manifest_path.exists():
        old = read_manifest(out)
        if old.get("spec") != spec.to_dict():
            if not extend:
                raise InputError(
                    f"{out}: holds a sweep of another specification; give a new -o folder "
                    "(or the same spec to resume it, or raise only `steps` and add --extend "
                    "to lengthen its runs)",
                    option="output",
                )
            known = plan_extensions(old, spec, out)
        for e in old["runs"]:  # runs lengthened before keep their seeds
            if e.get("extended_from") and e["id"] not in known:
                known[e["id"]] = {"seed": e["seed"], "extended_from": e["extended_from"]}
    elif extend:
        raise InputError(
            f"-o {out}: no sweep to extend (no {MANIFEST}); leave out --extend to start one",
            option="output",
        )
    tasks, entries = [], []
    for run in spec.runs():
        folder = out / "runs" / run.run_id
        entry = run.to_dict()
        if run.run_id in known:
            entry.update(known[run.run_id])
        task = {
            "model": spec.model,
            "folder": str(folder),
            "params": run.params,
            "seed": entry["seed"],
            "analysis": spec.analysis_options(run.params),
            "id": run.run_id,
        }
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


def local_security():
    """TLS credentials made for one local cluster: a throw-away CA, key and certificate.

    The scheduler and the workers accept only peers holding them, and they live in the
    sweep's processes alone (the workers get them through the process that starts them,
    not through files or the environment).
    """
    from distributed import Security

    try:
        return Security.temporary()
    except ImportError:
        raise InputError(
            "the local cluster's TLS credentials need the `cryptography` package; "
            "install it (pip install cryptography)"
        ) from None


def _client(scheduler: str | None, workers: int | None, stack):
    """A Dask client: a loopback LocalCluster speaking TLS, or the scheduler at ADDRESS."""
    import logging

    from distributed import Client, LocalCluster

    logging.getLogger("distributed").setLevel(logging.CRITICAL)
    if scheduler is not None:
        try:
            return stack.enter_context(Client(scheduler, timeout=10))
        except (OSError, TimeoutError, ValueError, TypeError) as e:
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
            protocol="tls://",
            security=local_security(),
            dashboard_address=None,
            env=env,
            silence_logs=logging.CRITICAL,
        )
    )
    return stack.enter_context(Client(cluster))


class _SignalHold:
    """Context: after :meth:`hold`, Ctrl-C and SIGTERM are ignored until the block ends.

    Entered before the cluster, held from the moment it starts closing, so that an
    impatient second Ctrl-C cannot leave worker processes behind; while the cluster
    starts, a stop signal is held back (:meth:`deferred`).  Main thread only.
    """

    def __init__(self) -> None:
        self._old: dict = {}

    def hold(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return
        for s in (signal.SIGINT, signal.SIGTERM):
            old = signal.signal(s, signal.SIG_IGN)
            self._old.setdefault(s, old)

    @contextlib.contextmanager
    def deferred(self):
        """Within the block, a stop signal is noted; at its end it raises KeyboardInterrupt."""
        if threading.current_thread() is not threading.main_thread():
            yield
            return
        got = []
        old = {
            s: signal.signal(s, lambda n, f: got.append(n)) for s in (signal.SIGINT, signal.SIGTERM)
        }
        try:
            yield
        finally:
            for s, h in old.items():
                signal.signal(s, h)
        if got:
            raise KeyboardInterrupt

    def __enter__(self) -> _SignalHold:
        return self

    def __exit__(self, *exc) -> None:
        for s, h in self._old.items():
            signal.signal(s, h)
        self._old = {}


def _write_json_quietly(path: Path, data) -> None:
    with contextlib.suppress(InputError, OSError):
        if path.parent.is_dir():
            _write_json(path, data)


def _failure_text(e: BaseException) -> str:
    return f"{type(e).__name__}: {e}".splitlines()[0]


def _is_disk_full(e: BaseException) -> bool:
    from interfacelab.limits import is_disk_full

    return isinstance(e, DiskFullError) or is_disk_full(e)


def run_sweep(
    spec,
    out,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    client=None,
    retries: int = 2,
    progress: bool | None = None,
    extend: bool = False,
) -> dict:
    """Run every pending run of ``spec`` into the folder ``out``.

    Parameters
    ----------
    spec : SweepSpec
    out : path
        Output folder (created); re-running with the same spec resumes it.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); default a LocalCluster
        on 127.0.0.1 that speaks TLS with credentials of its own (:func:`local_security`).
    workers : int, optional
        Workers of the LocalCluster (default the number of cores).
    client : distributed.Client, optional
        Use this client (tests, notebooks) instead of making one.
    retries : int
        Times a task that raised is retried (a task whose worker died is rescheduled by
        Dask on its own, and resumes from its checkpoint).
    extend : bool
        Lengthen the runs of the sweep in ``out``: ``spec`` may differ from its spec only
        in ``steps``, none shorter; a longer run is resumed with its seed and its
        interfaces and spectrum are made again (:mod:`interfacelab.sweep.extend`).

    Returns
    -------
    dict
        ``runs``, ``done``, ``skipped``, ``failed`` (with each failed run's parameters and
        error), ``extended`` (runs lengthened by this call), ``output``, ``wall_seconds``
        (the keys of ``sweep --json``, docs/sweep.md).

    Raises
    ------
    InputError
        Before any folder is made or cluster started: a bad option of a run, an output
        folder that cannot be made, a bad or unreachable scheduler address.
    DiskFullError
        A run (or the manifest) found the disk full or the file-size limit reached: the
        sweep stops, every finished run and the manifest are kept, and the same call
        resumes it once there is space.
    KeyboardInterrupt
        Ctrl-C (or SIGTERM, where the caller turns it into KeyboardInterrupt): the cluster
        is shut down, finished runs are kept and the manifest written.
    """
    from contextlib import ExitStack

    from interfacelab.sweep.progress import SweepProgress

    t0 = time.perf_counter()
    out = check_sweep(spec, out, scheduler if client is None else None)
    tasks, manifest = plan_sweep(spec, out, extend=extend)
    skipped = len(manifest["runs"]) - len(tasks)
    failed: list[dict] = []
    done = extended = 0
    by_id = {e["id"]: e for e in manifest["runs"]}
    if not tasks:
        out.mkdir(parents=True, exist_ok=True)
        _write_json(out / MANIFEST, manifest)
        extended = move_extended_runs(manifest, out)
    else:
        with ExitStack() as stack:
            # On the way out, in this order: stop signals held, the runs cancelled, the
            # manifest written, the client and cluster closed, signals restored.
            hold = stack.enter_context(_SignalHold())
            if client is None:
                with hold.deferred():  # a cluster half started cannot be closed
                    client = _client(scheduler, workers, stack)
            from distributed import as_completed

            out.mkdir(parents=True, exist_ok=True)
            _write_json(out / MANIFEST, manifest)
            stack.callback(_write_json_quietly, out / MANIFEST, manifest)
            extended = move_extended_runs(manifest, out)  # the new manifest first
            futures = {}
            stack.callback(lambda: futures and client.cancel(list(futures)))
            stack.callback(hold.hold)
            for t in tasks:
                f = client.submit(
                    execute_run, t, key=f"interfacelab-{t['id']}", retries=retries, pure=False
                )
                futures[f] = t
            bar = stack.enter_context(SweepProgress(len(tasks), enabled=progress))
            last_write = time.monotonic()
            for fut in as_completed(futures):
                t = futures[fut]
                entry = by_id[t["id"]]
                try:
                    fut.result()
                    entry.update(status="done", **_done_entry(Path(t["folder"]), out))
                    done += 1
                    bar.update(done=1)
                except Exception as e:  # noqa: BLE001 - every failure is reported, not raised
                    msg = _failure_text(e)
                    entry.update(status="failed", error=msg)
                    if _is_disk_full(e):
                        _write_json(out / MANIFEST, manifest)
                        why = re.sub(r"; free space and continue with --resume$", "", str(e))
                        raise DiskFullError(
                            f"run {t['id']}: {why}; {done + skipped} of {len(by_id)} runs done "
                            f"and kept in {out}; free some space (or raise the limit) and run "
                            "the same command to resume"
                        ) from None
                    failed.append(
                        {"id": t["id"], "params": t["params"], "seed": t["seed"], "error": msg}
                    )
                    bar.update(failed=1)
                    bar.report(f"run {t['id']} {json.dumps(t['params'])} failed: {msg}")
                if time.monotonic() - last_write >= MANIFEST_EVERY:
                    _write_json(out / MANIFEST, manifest)
                    last_write = time.monotonic()
            _write_json(out / MANIFEST, manifest)
    return {
        "output": str(out),
        "manifest": str(out / MANIFEST),
        "model": spec.model,
        "runs": len(manifest["runs"]),
        "done": done,
        "skipped": skipped,
        "failed": failed,
        "extended": extended,
        "wall_seconds": time.perf_counter() - t0,
    }

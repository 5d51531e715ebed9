"""The paper's Fig. 3 (A across L) and Fig. 5 (A against gamma0/kT) with exact sampling.

Every run is hybrid Monte Carlo (``--dynamics hmc``: exact equilibrium at any step, the
step tuned during ``--relax-steps``), started twice: from flat strips
(``--initial-roughness 0``, equilibrium approached from below) and from strips already
rougher than the expected equilibrium (``--initial-roughness ROUGH``, from above).  Each run
goes through the chain of ``interfacelab pipeline`` (simulate -> extract -> spectrum, the
frames before ``--burn`` left out); only the spectrum file is kept, under ``--data``, with
a JSON record of the run (core-seconds, tuned step, acceptance).  With
``--keep-trajectories`` the simulation files stay in ``--work``: the same command with a
longer ``--time`` (and the same ``--frame-time`` and ``--dt-guess``, which set the frame
spacing) and a fresh ``--data`` then extends each run from its last frame, bit for bit as
one long run.  Then, per system:

* ``fit cwt FLAT --bracket ROUGH``: the bracket verdict (do the two starts agree?);
* ``fit cwt FLAT ROUGH``: A = gamma0 / gamma_eff with its 95% interval and mode verdicts;

and per model the joint fit of every L (the collapse of Fig. 3).  ``summary.json`` in
``--data`` holds every number; ``docs/make_figures.py --from-data`` draws the figures from it
and from the spectra, without running anything.

    python benchmarks/paper_scale.py fig3 --lengths 20 28 40 --models single cellgpu vertex \
        --time 20000 --burn 2000 --workers 2
    python benchmarks/paper_scale.py fig5 --length 28 --models single cellgpu --time 5000
    python benchmarks/paper_scale.py summary        # the fits only, from the stored spectra
    python benchmarks/paper_scale.py cases --models single cellgpu   # a sweep's [[cases]]
    python benchmarks/paper_scale.py topology --work W   # kept runs: interface vertex counts
    python benchmarks/paper_scale.py swaps --work W      # kept runs: would type swaps move?
    python benchmarks/paper_scale.py starts              # islands of the committed starts
    python benchmarks/paper_scale.py islands --work W    # kept runs: when they held islands

Not part of CI.  The cost of every run (core-seconds) is in its record; docs/results.md
gives the measured totals.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.equilibration_times import power_law_fit, power_law_predict  # noqa: E402

KT, GAMMA0 = 0.005, 0.02
#: Initial roughness of the runs started from above (in units of bare CWT at gamma0).
ROUGH = 2.0
#: Fig. 5's (kT, gamma0) pairs: gamma0/kT = 4 ... 2560 (the paper's range).
FIG5_PAIRS = (
    (0.005, 0.02),
    (0.005, 0.08),
    (0.005, 0.32),
    (0.005, 1.28),
    (0.001, 0.64),
    (0.001, 2.56),
)
MODELS = {
    "single": ("voronoi", {"tension_convention": "single"}),
    "cellgpu": ("voronoi", {"tension_convention": "cellgpu"}),
    "vertex": ("vertex", {}),
}


def job_name(figure, model, length, kt, gamma0, start) -> str:
    return f"{figure}_{model}_L{length:g}_kt{kt:g}_g{gamma0:g}_{start}"


def simulate_options(job: dict) -> dict:
    """The simulate keywords of a job (or of the record it left)."""
    model, extra = MODELS[job["model"]]
    simulate = dict(
        length=job["length"],
        kt=job["kt"],
        gamma0=job["gamma0"],
        dt=job["dt"],
        dynamics="hmc",
        hmc_length=job["hmc_length"],
        steps=job["steps"],
        save_every=job["save_every"],
        relax_steps=job["relax_steps"],
        initial_roughness=job["initial_roughness"],
        seed=job["seed"],
        **extra,
    )
    if job.get("hmc_persistence") is not None:  # records made before it existed have none
        simulate["hmc_persistence"] = job["hmc_persistence"]
    if model == "vertex" and job.get("t1_length") is not None:
        simulate["t1_length"] = job["t1_length"]
    return simulate


def use_start_protocol(job: dict) -> None:
    """With ``old_start`` (``--old-starts``), this process's runs start as before
    2026-12-25: a start whose relaxation left islands is not re-typed.  Each run is a
    worker process of its own, so the switch stays in it."""
    if job.get("old_start"):
        import interfacelab.workflows.simulate as workflow

        workflow.MAX_RETYPINGS = 0


def run_job(job: dict) -> dict:
    """One run: simulate (HMC) -> extract -> spectrum; keep the spectrum and a record."""
    os.environ["NUMBA_NUM_THREADS"] = "1"
    from interfacelab.workflows.chain import run_chain

    work, data = Path(job["work"]), Path(job["data"])
    name = job["name"]
    record_path = data / f"{name}.json"
    if record_path.exists():
        return json.loads(record_path.read_text())
    files = {
        "simulation": work / f"{name}.h5",
        "interfaces": work / f"{name}_interfaces.h5",
        "spectrum": work / f"{name}_spectrum.h5",
    }
    model = MODELS[job["model"]][0]
    simulate = simulate_options(job)
    use_start_protocol(job)
    c0, w0 = time.process_time(), time.perf_counter()
    res = run_chain(
        model,
        files,
        simulate=simulate,
        extract=True,
        spectrum={"t_min": job["burn"]},
        force=False,
        keep_done=True,
        progress=False,
    )
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    data.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(files["spectrum"], data / f"{name}.h5")
    s = res["simulate"]
    record = dict(
        job,
        core_seconds=cpu,
        wall_seconds=wall,
        core_hours=cpu / 3600.0,
        hmc_dt=s.get("hmc_dt"),
        acceptance=s.get("acceptance"),
        hmc_tuning=s.get("hmc_tuning"),
        start_islands=s.get("start"),  # islands after relaxation, re-typings (docs/voronoi.md)
        t=s["steps"] * s.get("hmc_dt", job["dt"]),
        frames=s["frames"],
        short_edge_fraction=res.get("extract", {}).get("short_edge_fraction_mean"),
        interface_topology=interface_topology(files["interfaces"], t_min=job["burn"]),
    )
    record_path.write_text(json.dumps(record, indent=1, default=str))
    for key, f in files.items():
        if key != "simulation" or not job.get("keep_trajectory"):
            f.unlink(missing_ok=True)
    return record


def interface_topology(interfaces, t_min: float = 0.0) -> dict:
    """How the interfaces' topology moves: the vertices per interface (one per
    heterotypic edge of the tessellation), frame by frame after ``t_min``.

    A vertex is gained or lost only by a T1 at the interface, so a count that never moves
    while the height modes decorrelate says the sampler explores one interface topology:
    its small-scale spectrum then depends on the start (docs/results.md, Fig. 5).

    Returns
    -------
    dict
        ``vertices_first``, ``vertices_last``: the mean count of each interface over the
        first and last quarter of the frames; ``changes``: frame-to-frame changes of any
        count; ``lasting_changes``: those of the counts' running median over
        :data:`LASTING_FRAMES` frames (a vertex that appears for a frame or two and goes
        is not a new topology); ``lasting_changes_per_1000_tau``; ``flicker``: the
        fraction of counts off that median; ``time_span`` (tau) and ``frames``.
    """
    import h5py
    import numpy as np
    from scipy.ndimage import median_filter

    with h5py.File(interfaces, "r") as f:
        g = f["interfaces"]
        counts = np.diff(g["offsets"][...])
        frame, number = g["frame"][...], g["interface"][...]
        time = g["time"][...]
    n_frames, n_ifc = len(time), int(number.max()) + 1
    table = np.full((n_frames, n_ifc), -1)
    table[frame, number] = counts
    keep = time >= t_min
    table, time = table[keep], time[keep]
    quarter = max(1, len(time) // 4)
    changes = int((np.diff(table, axis=0) != 0).any(axis=1).sum())
    lasting = median_filter(table, size=(LASTING_FRAMES, 1), mode="nearest")
    n_lasting = int((np.diff(lasting, axis=0) != 0).any(axis=1).sum())
    span = float(time[-1] - time[0]) if len(time) > 1 else 0.0
    return dict(
        vertices_first=[float(v) for v in table[:quarter].mean(axis=0)],
        vertices_last=[float(v) for v in table[-quarter:].mean(axis=0)],
        changes=changes,
        lasting_changes=n_lasting,
        lasting_changes_per_1000_tau=1000.0 * n_lasting / span if span > 0 else None,
        flicker=float((table != lasting).mean()),
        time_span=span,
        frames=int(len(time)),
    )


#: Frames of the running median that tells a lasting change of an interface's vertex
#: count from a flicker (:func:`interface_topology`).
LASTING_FRAMES = 5


#: Lasting changes of the interfaces' vertex counts a run needs for its interface
#: topology to count as sampled (as a mode needs 50 correlation times to be ``ok``).
TOPOLOGY_SAMPLED = 50


def _topology_of(starts: dict) -> dict:
    """A system's ``topology`` (each start's interface_topology, where its record has one)
    and ``topology_sampled``: every start's vertex counts changed lastingly at least
    :data:`TOPOLOGY_SAMPLED` times (None where a record has none)."""
    topo = {s: r.get("interface_topology") for s, r in starts.items()}
    if any(t is None for t in topo.values()):
        return dict(topology=topo, topology_sampled=None)
    sampled = all(t["lasting_changes"] >= TOPOLOGY_SAMPLED for t in topo.values())
    return dict(topology=topo, topology_sampled=sampled)


#: The frames of a kept simulation whose interfaces :func:`add_topology` reads.
TOPOLOGY_FRAMES = slice(None, None, 2)


def add_topology(data: Path, work: Path) -> None:
    """Give the run records in ``data`` that have none an ``interface_topology``, from the
    simulation files kept in ``work`` (``--keep-trajectories``): their interfaces are
    extracted again (every second frame, :data:`TOPOLOGY_FRAMES`) into a scratch file."""
    import tempfile

    from interfacelab.workflows.extract import extract_snapshot_file

    for path in sorted(data.glob("*.json")):
        record = json.loads(path.read_text())
        sim = work / f"{record['name']}.h5"
        if record.get("interface_topology") or not sim.is_file():
            continue
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "interfaces.h5"
            extract_snapshot_file(sim, out, frames=TOPOLOGY_FRAMES, progress=False)
            record["interface_topology"] = interface_topology(out, t_min=record["burn"])
        path.write_text(json.dumps(record, indent=1, default=str))
        print(f"{record['name']}: {record['interface_topology']}", flush=True)


def swap_line_changes(positions, types, box: float):
    """What exchanging the types of two neighbouring cells would change, for every
    heterotypic edge of the Voronoi tessellation of ``positions``.

    Exchanging the positions (and momenta) of two cells of different types is the same
    as exchanging their types; the tessellation does not change, nor (cells alike but for
    their type) E_quad, so the energy changes by gamma_eff dL_het only.  A Metropolis swap
    move that picks one of the n_het heterotypic edges at random accepts with
    min(1, exp(-gamma_eff dL_het / kT) n_het / (n_het + dn_het)).

    Parameters
    ----------
    positions : (N, 2) float ndarray
        Cell centres (any image; wrapped into [0, box)).
    types : (N,) int ndarray
        Cell types 0 and 1.
    box : float
        Side of the periodic square box.

    Returns
    -------
    dl : (n_het,) ndarray
        dL_het of each swap (cell units of length).
    dn : (n_het,) ndarray of int
        Change of the number of heterotypic edges.
    l_het : float
        L_het of the configuration.
    """
    import numpy as np

    from interfacelab.models.delaunay import DelaunayState
    from interfacelab.models.voronoi import VoronoiForces

    pos = np.ascontiguousarray(np.asarray(positions, dtype=np.float64) % box)
    types = np.asarray(types, dtype=np.int64)
    n = len(pos)
    tri = DelaunayState(pos, box)
    model = VoronoiForces(n, types, box)
    _, l_het = model.compute(pos, tri.triangles, tri.tri_nbr)
    cells, _, lengths = model.voronoi_edges()
    keep = cells[:, 0] != cells[:, 1]  # an edge to a cell's own image never changes
    cells, lengths = cells[keep], lengths[keep]
    het = types[cells[:, 0]] != types[cells[:, 1]]
    sign = np.where(het, -1.0, 1.0)  # a swap turns the others' edges het <-> homotypic
    dl_cell = np.zeros(n)
    dn_cell = np.zeros(n, dtype=np.int64)
    for end in (0, 1):
        np.add.at(dl_cell, cells[:, end], sign * lengths)
        np.add.at(dn_cell, cells[:, end], sign.astype(np.int64))
    pair = np.sort(cells[het], axis=1)
    key = pair[:, 0] * n + pair[:, 1]
    unique, inverse = np.unique(key, return_inverse=True)
    l_pair = np.bincount(inverse, weights=lengths[het], minlength=len(unique))[inverse]
    m_pair = np.bincount(inverse, minlength=len(unique))[inverse]
    s, t = cells[het, 0], cells[het, 1]
    # the edges joining s and t stay heterotypic: take them back out of both sums
    dl = dl_cell[s] + dl_cell[t] + 2.0 * l_pair
    dn = dn_cell[s] + dn_cell[t] + 2 * m_pair
    return dl, dn, float(l_het)


def swap_acceptance(dl, dn, gamma_eff: float, kt: float):
    """log10 of each swap's Metropolis probability (:func:`swap_line_changes`); 0 for a
    certain one.  log10, because at gamma_eff / kT ~ 1e3 the probabilities underflow."""
    import numpy as np

    n_het = len(dl)
    log_p = -gamma_eff * np.asarray(dl) / kt + np.log(n_het / (n_het + np.asarray(dn)))
    return np.minimum(log_p, 0.0) / np.log(10.0)


#: Where in a kept run :func:`add_swaps` looks at the swaps (fractions of its frames).
SWAP_FRACTIONS = (0.25, 0.5, 0.75, 1.0)


def add_swaps(data: Path, work: Path) -> None:
    """Give the run records in ``data`` whose simulation file is kept in ``work`` a
    ``swap_moves`` entry: at :data:`SWAP_FRACTIONS` of the run, the heterotypic edges,
    L_het less the two flat interfaces' 2 L, the smallest dL_het of a type swap, the swaps
    that lower it, and the log10 Metropolis probability of the likeliest swap."""
    import h5py
    import numpy as np

    from interfacelab.models.voronoi import VoronoiForces

    for path in sorted(data.glob("*.json")):
        record = json.loads(path.read_text())
        sim = work / f"{record['name']}.h5"
        if not sim.is_file():
            continue
        with h5py.File(sim, "r") as f:
            par = f["parameters"].attrs
            box = float(par["box"])
            kt = float(par["kt"])
            types = f["snapshots/types"][...]
            # the tension per unit length that the run's forces (and its HMC energy) use
            g_eff = VoronoiForces(
                len(types), types, box, gamma0=float(par["gamma0"]),
                tension_convention=str(par["tension_convention"]),
            ).gamma_force  # fmt: skip
            frames = f["snapshots/positions"]
            picks = [max(0, math.ceil(x * len(frames)) - 1) for x in SWAP_FRACTIONS]
            rows = []
            for i in picks:
                dl, dn, l_het = swap_line_changes(frames[i], types, box)
                log_p = swap_acceptance(dl, dn, g_eff, kt)
                rows.append(
                    dict(
                        time=float(f["snapshots/time"][i]),
                        heterotypic_edges=int(len(dl)),
                        excess_length=l_het - 2.0 * box,
                        min_dl=float(dl.min()),
                        downhill=int((dl < 0).sum()),
                        best_log10_probability=float(log_p.max()),
                        mean_probability=float(np.mean(10.0**log_p)),
                    )
                )
        record["swap_moves"] = rows
        path.write_text(json.dumps(record, indent=1, default=str))
        print(f"{record['name']}: {rows}", flush=True)


def start_islands(record: dict) -> list[int]:
    """The island cells (:func:`~interfacelab.models.type_clusters.island_cells`) that the
    first zero-temperature relaxation of a record's start leaves: for the Voronoi model,
    the start as every run had it before re-typing (docs/voronoi.md, "Starts without
    islands")."""
    from interfacelab.models.type_clusters import island_cells
    from interfacelab.parameters import VERTEX, VORONOI
    from interfacelab.workflows.simulate import check_cell_run, vertex_start, voronoi_start

    vertex = MODELS[record["model"]][0] == "vertex"
    params = check_cell_run(VERTEX if vertex else VORONOI, simulate_options(record))
    sim = (vertex_start if vertex else voronoi_start)(params)
    sim.relax(params["relax_steps"])
    return island_cells(sim.cell_triples, sim.types).tolist()


def count_start_islands(data: Path) -> None:
    """Print the islands of every distinct start among the records of ``data`` (its fig*
    folders), and per model kind how many starts had any."""
    seen: dict[str, set] = {"voronoi": set(), "vertex": set()}
    with_islands = {"voronoi": 0, "vertex": 0}
    for path in sorted(data.glob("fig*/*.json")):
        record = json.loads(path.read_text())
        if "seed" not in record:  # a summary
            continue
        kind = MODELS[record["model"]][0]
        keys = ("model", "length", "kt", "gamma0", "seed", "dt", "relax_steps")
        key = tuple(record[k] for k in keys) + (record["initial_roughness"],)
        if key in seen[kind]:
            continue
        seen[kind].add(key)
        cells = start_islands(record)
        with_islands[kind] += bool(cells)
        print(f"{record['name']} (seed {record['seed']}): island cells {cells}", flush=True)
    for kind, keys in seen.items():
        print(f"{kind}: {with_islands[kind]} of {len(keys)} starts had islands after relaxing")


#: Frames of a kept run that :func:`island_history` looks at (spread evenly, last included).
ISLAND_SAMPLES = 100


def island_history(simulation: Path) -> dict:
    """When a kept run (Voronoi) held islands: the island cells of :data:`ISLAND_SAMPLES`
    frames spread over it, and the times of the first and last frame with any."""
    import h5py
    import numpy as np

    from interfacelab.models.delaunay import DelaunayState
    from interfacelab.models.type_clusters import island_cells

    with h5py.File(simulation, "r") as f:
        box = float(f["parameters"].attrs["box"])
        types = f["snapshots/types"][...]
        positions, time = f["snapshots/positions"], f["snapshots/time"][...]
        picks = np.unique(np.linspace(0, len(time) - 1, ISLAND_SAMPLES).round().astype(int))
        counts = [
            len(island_cells(DelaunayState(positions[i] % box, box).triangles, types))
            for i in picks
        ]
    held = [float(time[i]) for i, c in zip(picks, counts, strict=True) if c]
    return dict(
        frames_sampled=int(len(picks)),
        frames_with_islands=len(held),
        most_island_cells=int(max(counts)),
        first=held[0] if held else None,
        last=held[-1] if held else None,
        sample_spacing=float(time[-1] - time[0]) / max(1, len(picks) - 1),
        run_end=float(time[-1]),
    )


def _worker_signals() -> None:
    """A worker leaves stops to the parent, which terminates it: Ctrl-C (sent to the whole
    process group) is ignored and SIGTERM ends it (while a simulation runs, the package's
    StopSignals make both a clean stop, its file closed)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def run_all(jobs: list[dict], workers: int, work: Path) -> bool:
    """Run the jobs in ``workers`` processes (files in ``work``), printing each record as
    it lands.

    A job that fails, Ctrl-C, SIGTERM or SIGHUP ends the others at once: the queued jobs
    are cancelled and the running workers terminated, not waited for (a pool left to
    itself finishes the running jobs first, which at the paper's scale takes hours, and a
    parent killed by SIGTERM would leave them running).  The records of the finished jobs
    are kept, so the same command goes on from where it stopped.  Returns whether every
    job finished.
    """
    import contextlib
    import multiprocessing
    import signal

    from interfacelab.signals import StopSignals

    done = False
    with StopSignals() as stops:  # the stop signals raise KeyboardInterrupt here
        pool = ProcessPoolExecutor(max_workers=workers, initializer=_worker_signals)
        futures = {pool.submit(run_job, job): job for job in jobs}
        try:
            for fut in as_completed(futures):
                name = futures[fut]["name"]
                try:
                    rec = fut.result()
                except Exception as e:  # a worker's error, or a worker that died
                    print(
                        f"{name}: failed: {type(e).__name__}: {e} (the other runs were "
                        f"stopped; their files are in {work})",
                        file=sys.stderr,
                        flush=True,
                    )
                    return False
                print(
                    f"{rec['name']}: t = {rec['t']:.0f}, dt {rec['hmc_dt']:.4g}, acceptance "
                    f"{rec['acceptance']:.3f}, {rec['core_hours']:.3f} core-hours",
                    flush=True,
                )
            done = True
        except KeyboardInterrupt:
            why = signal.Signals(stops.received).name if stops.received else "SIGINT"
            print(
                f"stopped ({why}): the unfinished runs' files are in {work}; the same "
                "command resumes them",
                file=sys.stderr,
            )
            return False
        finally:
            # a second signal waits until the workers are ended, then is dropped
            with contextlib.suppress(KeyboardInterrupt), stops.deferred():
                children = [] if done else multiprocessing.active_children()
                for child in children:
                    child.terminate()
                pool.shutdown(wait=True, cancel_futures=True)  # at once: the workers are gone
                for child in children:
                    child.join()
    return True


def plan(args) -> list[dict]:
    jobs = []
    pairs = [(KT, GAMMA0)] if args.figure == "fig3" else list(FIG5_PAIRS)
    if args.figure == "fig5" and args.ratios:  # only these gamma0/kT (seeds stay the same)
        keep = {round(r) for r in args.ratios}
    else:
        keep = None
    lengths = args.lengths if args.figure == "fig3" else [args.length]
    seed = 1000 if args.figure == "fig3" else 2000
    for model in args.models:
        if args.figure == "fig5":
            # each model's seeds from its place in MODELS, whichever --models are run
            # (single 2001-2012, cellgpu 2013-2024: those of the committed runs)
            seed = 2000 + 2 * len(pairs) * list(MODELS).index(model)
        for length in lengths:
            for kt, gamma0 in pairs:
                if keep is not None and round(gamma0 / kt) not in keep:
                    seed += 2
                    continue
                # Fig. 5's stiffer interfaces relax faster and need shorter steps: time,
                # burn-in and frame spacing scale as (GAMMA0 / gamma0)^0.5, the expected
                # tuned step as (GAMMA0 / gamma0)^0.63 (measured at L = 10, kT = 0.001:
                # dt = 0.017, 0.0034, 0.0019 at gamma0 = 0.32, 1.28, 2.56), halved for cellgpu
                slow = min(1.0, (GAMMA0 / gamma0) ** 0.5)
                dt_guess = args.dt_guess * min(1.0, (GAMMA0 / gamma0) ** 0.63)
                if model == "cellgpu" and gamma0 > GAMMA0:
                    dt_guess *= 0.5
                for start, a0 in (("flat", 0.0), ("rough", ROUGH)):
                    seed += 1  # the same seed whichever starts are run
                    if start not in args.starts:
                        continue
                    k = args.hmc_length
                    steps_guess = args.time * slow / dt_guess
                    interval = args.frame_time * slow / dt_guess
                    save_every = max(k, int(round(interval / k)) * k)
                    steps = int(math.ceil(steps_guess / save_every)) * save_every
                    jobs.append(
                        dict(
                            figure=args.figure,
                            model=model,
                            length=float(length),
                            kt=kt,
                            gamma0=gamma0,
                            start=start,
                            initial_roughness=a0,
                            seed=seed,
                            dt=args.dt,
                            hmc_length=k,
                            hmc_persistence=args.hmc_persistence,
                            t1_length=args.t1_length if model == "vertex" else None,
                            steps=steps,
                            save_every=save_every,
                            relax_steps=args.relax_steps,
                            burn=args.burn * slow,
                            keep_trajectory=args.keep_trajectories,
                            old_start=args.old_starts,
                            name=job_name(args.figure, model, length, kt, gamma0, start),
                            work=str(args.work),
                            data=str(args.data / args.figure),
                        )
                    )
    return jobs


#: The large-scale window (wavelengths of 5 cells and more) reported beside the paper's q^2 < 5.
LARGE_SCALE_Q = (0.01, 1.3)


def _fit(files, bracket=None, q_range=None, t_min=None) -> dict:
    import interfacelab as il

    r = il.fit_cwt(
        [str(f) for f in files],
        bracket=str(bracket) if bracket else None,
        q_range=q_range,
        t_min=t_min,
    )
    return r.to_dict()


def _from_stationary(files, joint: dict) -> dict | None:
    """The system refitted from where the verdicts call it stationary (``fit cwt``'s own
    ``--t-min`` suggestion), when a file has a mode whose halves disagree (``drift``): None
    otherwise (a ``short`` mode needs a longer run, not a later start)."""
    drifting = [
        f.get("stationary_from")
        for f in joint.get("files") or [joint]
        if any(m["verdict"] == "drift" for m in f.get("mode_verdicts") or [])
    ]
    if not drifting or None in drifting:
        return None
    t_min = max(drifting) * (1 + 1e-9)  # the first frame at or after it
    j = _fit(files, t_min=t_min)
    large = _fit(files, q_range=LARGE_SCALE_Q, t_min=t_min)
    return dict(
        t_min=t_min,
        A=j.get("A"),
        A_ci=j.get("A_ci"),
        A_large_scale=large.get("A"),
        A_large_scale_ci=large.get("A_ci"),
        equilibrated=j.get("equilibrated"),
        verdict_counts=j.get("verdict_counts"),
    )


def _fit_start(row: dict) -> float | None:
    """Where a system's sharpening fit starts: where summary's refit calls its starts
    stationary (``from_stationary``, made when a mode drifted), else the burn (None)."""
    fs = row.get("from_stationary") or {}
    return fs.get("t_min")


#: Fractions of a Fig. 5 run from which A in the window is refitted, start by start: if the
#: starts have met, A does not move with the fit's start and the two agree.
HISTORY_FRACTIONS = (0.1, 0.25, 0.5, 0.75)


def _fig5_window_history(folder: Path, row: dict, q_range) -> None:
    """A in the sharpening window of each start of a Fig. 5 system, fitted from later and
    later times (row ``window_history``: start -> [[t_min, A, lo, hi], ...])."""
    import interfacelab as il
    from interfacelab.workflows.fit import SHARPENING_Q_RANGE

    history = {}
    for name, t_end in zip(row["spectra"], row["t"], strict=True):
        points = []
        for frac in HISTORY_FRACTIONS:
            t_min = frac * t_end
            try:
                f = il.fit_cwt(
                    str(folder / name), q_range=q_range or SHARPENING_Q_RANGE, t_min=t_min
                ).to_dict()
            except il.InterfacelabError:
                continue
            points.append([t_min, f["A"], *f["A_ci"]])
        history[_start_name(name)] = points
    row["window_history"] = history


def _start_name(spectrum: str) -> str:
    return Path(spectrum).stem.rsplit("_", 1)[1]


#: The paper's sizes (Fig. 3), where the extrapolated cost of a run is reported.
PAPER_LENGTHS = (55, 60, 65, 70, 80, 90, 100)
#: A mode is ``ok`` when the run after the burn spans this many of its correlation times.
OK_SPAN = 50.0
#: The burn of a paper-scale run, in correlation times of its k = 1 mode (HMC's time to
#: equilibrium from a flat start was 2-3 of them at L = 14-28, docs/results.md).
BURN_SPAN = 3.0
#: Frames a paper-scale run writes (its save_every follows): at L = 100 a frame is 0.16 MB
#: (Voronoi) to 0.32 MB (vertex), and frames 25 tau_int(k = 1) apart resolve that mode.
PAPER_FRAMES = 2000


def _power_law_at(fit: dict, length: float) -> list[float]:
    """A :func:`power_law_fit` (unweighted) at ``length``, with the interval of the line
    there at the fit's level: ``[value, lo, hi]``."""
    value, sigma = power_law_predict(fit, length)
    e = fit["quantile"] * sigma
    return [value, value * math.exp(-e), value * math.exp(e)]


def paper_scale_run(model_fit: dict, length: float) -> dict:
    """What one run at ``length`` needs for its k = 1 mode to be ``ok``: the k = 1 tau_int
    extrapolated (with its 95% interval), the run time (BURN_SPAN + OK_SPAN of them), the
    tuned step, steps, save_every for PAPER_FRAMES frames, and core-hours."""
    tau = _power_law_at(model_fit["tau_int_k1_fit"], length)
    dt = _power_law_at(model_fit["hmc_dt_fit"], length)[0]
    t_run = [(BURN_SPAN + OK_SPAN) * v for v in tau]
    save_every = max(1, math.ceil(t_run[0] / dt / PAPER_FRAMES / 1000)) * 1000  # 1000s
    steps = math.ceil(t_run[0] / dt / save_every) * save_every
    per_step = model_fit["core_s_per_cell_step"] * length**2 / 3600
    return dict(
        length=length,
        tau_int_k1=tau,
        burn=BURN_SPAN * tau[0],
        t_run=t_run,
        hmc_dt=dt,
        steps=steps,
        save_every=save_every,
        core_hours=[v / dt * per_step for v in t_run],
    )


def relaxation_at_paper_scale(folder: Path) -> dict:
    """Per model, from the Fig. 3 runs: the k = 1 mode's integrated correlation time
    tau_int (each start one point) fitted as c L^z, the tuned HMC step fitted the same way,
    the measured core-seconds per cell-step (the median of the runs), and what a run at
    the paper's L needs (:func:`paper_scale_run`)."""
    import interfacelab as il

    rows: dict = {}
    for p in sorted(folder.glob("*.json")):
        r = json.loads(p.read_text())
        h5 = folder / f"{r['name']}.h5"
        if not h5.is_file():
            continue
        tau = il.read(h5).spectrum.extra["tau_int"]
        rows.setdefault(r["model"], []).append(
            dict(
                length=r["length"],
                start=r["start"],
                t=r["t"],
                tau_int_k1=float(tau[0]),
                hmc_dt=r["hmc_dt"],
                core_s_per_cell_step=r["core_seconds"] / (r["steps"] * r["length"] ** 2),
            )
        )
    out = {}
    for model, pts in sorted(rows.items()):
        if len({q["length"] for q in pts}) < 3:
            continue
        lengths = [q["length"] for q in pts]
        fit = dict(
            points=pts,
            tau_int_k1_fit=power_law_fit(lengths, [q["tau_int_k1"] for q in pts]),
            hmc_dt_fit=power_law_fit(lengths, [q["hmc_dt"] for q in pts]),
            core_s_per_cell_step=sorted(q["core_s_per_cell_step"] for q in pts)[len(pts) // 2],
            ok_span=OK_SPAN,
            burn_span=BURN_SPAN,
        )
        fit["paper_scale"] = {str(n): paper_scale_run(fit, n) for n in PAPER_LENGTHS}
        out[model] = fit
    return out


def _round_up(x: float) -> int:
    """x rounded up to 2 significant digits."""
    step = 10 ** max(0, math.floor(math.log10(x)) - 1)
    return int(math.ceil(x / step) * step)


def sweep_cases(summary: dict, models, replicates: int = 5, starts: int = 2) -> str:
    """``[[cases]]`` blocks of a paper-scale sweep (docs/sweep.md) from summary.json: one per
    model (``tension_convention`` for the Voronoi ones) and L, with the steps and frames a
    run needs, and the cost, as TOML comments."""
    rel = summary["fig3"]["relaxation"]
    lines, total = [], [0.0, 0.0, 0.0]
    for model in models:
        fit = rel[model]
        z, (lo, hi) = fit["tau_int_k1_fit"]["z"], fit["tau_int_k1_fit"]["z_ci"]
        lines.append(f"# {model}: tau_int(k = 1) ~ L^{z:.2f} [{lo:.2f}, {hi:.2f}]")
        for n in PAPER_LENGTHS:
            run = fit["paper_scale"][str(n)]
            ch = run["core_hours"]
            total = [a + b * replicates * starts for a, b in zip(total, ch, strict=True)]
            tau = run["tau_int_k1"]
            lines += [
                "[[cases]]",
                *([f'tension_convention = "{model}"'] if model in ("single", "cellgpu") else []),
                f"length = {n}",
                f"steps = {run['steps']}          # t ~ {run['t_run'][0]:.3g} tau at dt "
                f"{run['hmc_dt']:.4f}: {BURN_SPAN + OK_SPAN:g} tau_int(k = 1) = "
                f"{tau[0]:.3g} [{tau[1]:.3g}, {tau[2]:.3g}] tau",
                f"save_every = {run['save_every']}    # {ch[0]:.3g} [{ch[1]:.3g}, {ch[2]:.3g}] "
                "core-hours per run",
                f"t_min = {_round_up(run['burn'])}",
            ]
    lines.append(
        f"# {total[0]:.0f} [{total[1]:.0f}, {total[2]:.0f}] core-hours for {replicates} "
        f"replicates x {starts} starts (95% intervals of the extrapolated tau_int)"
    )
    return "\n".join(lines)


def summarise(data: Path, q_range=None) -> dict:
    """Fits of every stored system: bracket verdict, A, each model's collapse (Fig. 3) and
    sharpening fit (Fig. 5, over ``q_range``, default the fit's 2 <= q <= 3.1)."""
    import interfacelab as il

    out: dict = {}
    for fig in ("fig3", "fig5"):
        folder = data / fig
        if not folder.is_dir():
            continue
        records = [json.loads(p.read_text()) for p in sorted(folder.glob("*.json"))]
        systems: dict = {}
        for r in records:
            key = (r["model"], r["length"], r["kt"], r["gamma0"])
            systems.setdefault(key, {})[r["start"]] = r
        rows = []
        for (model, length, kt, gamma0), starts in sorted(systems.items()):
            if "flat" not in starts:
                continue
            flat = folder / f"{starts['flat']['name']}.h5"
            both = "rough" in starts
            rough = folder / f"{starts['rough']['name']}.h5" if both else None
            files = [flat, rough] if both else [flat]
            # without a rough start there is no bracket: the flat run's own fit
            bracket = _fit([flat], bracket=rough)
            joint = _fit(files)
            try:
                large = _fit(files, q_range=LARGE_SCALE_Q)
            except il.InterfacelabError:  # fewer than 2 modes in the window (L < 10)
                large = {}
            rows.append(
                dict(
                    model=model,
                    length=length,
                    kt=kt,
                    gamma0=gamma0,
                    gamma0_over_kt=gamma0 / kt,
                    A=joint.get("A"),
                    A_ci=joint.get("A_ci"),
                    chi2_reduced=joint.get("chi2_reduced"),
                    q_range_large_scale=list(LARGE_SCALE_Q),
                    A_large_scale=large.get("A"),
                    A_large_scale_ci=large.get("A_ci"),
                    n_modes_large_scale=large.get("n_modes"),
                    chi2_reduced_large_scale=large.get("chi2_reduced"),
                    A_flat=bracket.get("A"),
                    A_flat_ci=bracket.get("A_ci"),
                    bracket=bracket.get("bracket"),
                    n_modes=joint.get("n_modes"),
                    mode_verdicts=joint.get("mode_verdicts") or joint.get("verdicts"),
                    equilibrated=joint.get("equilibrated"),
                    # frames before t_min (the burn) are left out of every fit above
                    t_min=[starts[s]["burn"] for s in starts],
                    stationary_from=[f.get("stationary_from") for f in joint.get("files", [])],
                    from_stationary=_from_stationary(files, joint),
                    warnings=joint.get("warnings"),
                    core_hours=sum(s["core_hours"] for s in starts.values()),
                    hmc_dt=[starts[s]["hmc_dt"] for s in starts],
                    acceptance=[starts[s]["acceptance"] for s in starts],
                    t=[starts[s]["t"] for s in starts],
                    short_edge_fraction=starts["flat"].get("short_edge_fraction"),
                    spectra=[f.name for f in files],
                    **_topology_of(starts),
                    # what each start's relaxation left (records made since the re-typing)
                    start_islands={s: starts[s].get("start_islands") for s in starts},
                )
            )
        if fig == "fig5":
            for r in rows:
                _fig5_window_history(folder, r, q_range)
        out[fig] = {"systems": rows}
        if fig == "fig3":
            collapse = {}
            for model in sorted({r["model"] for r in rows}):
                files = [
                    folder / name for r in rows if r["model"] == model for name in r["spectra"]
                ]
                if len({r["length"] for r in rows if r["model"] == model}) > 1:
                    j = _fit(files)
                    collapse[model] = {k: j.get(k) for k in ("A", "A_ci", "n_modes", "warnings")}
                    j = _fit(files, q_range=LARGE_SCALE_Q)
                    collapse[model].update(
                        A_large_scale=j.get("A"),
                        A_large_scale_ci=j.get("A_ci"),
                        n_modes_large_scale=j.get("n_modes"),
                        warnings_large_scale=j.get("warnings"),
                    )
            out[fig]["collapse"] = collapse
            out[fig]["relaxation"] = relaxation_at_paper_scale(folder)
        if fig == "fig5":
            sharpening = {}
            for model in sorted({r["model"] for r in rows}):
                files = [str(folder / n) for r in rows if r["model"] == model for n in r["spectra"]]
                # each system from its fit start: the burn, or where its starts are
                # stationary if a mode drifted (_fit_start)
                starts = [_fit_start(r) for r in rows if r["model"] == model for _ in r["spectra"]]
                if len({r["gamma0_over_kt"] for r in rows if r["model"] == model}) >= 3:
                    try:
                        f = il.fit_sharpening(files, q_range=q_range, t_min=starts).to_dict()
                    except il.InterfacelabError as e:
                        sharpening[model] = {"error": str(e)}
                        continue
                    keep = (
                        "B1", "B1_ci", "B2", "B2_ci", "chi2_reduced", "q_range", "success",
                        "files",
                    )  # fmt: skip
                    sharpening[model] = {k: f.get(k) for k in keep}
                    # and over the kT = 0.005 systems only (gamma0/kT <= 256): their runs are
                    # 3-10x longer than kT = 0.001's, whose starts have not met
                    pick = [r for r in rows if r["model"] == model and r["kt"] == KT]
                    low = [str(folder / n) for r in pick for n in r["spectra"]]
                    low_starts = [_fit_start(r) for r in pick for _ in r["spectra"]]
                    if len({Path(f).name.split("_g")[1] for f in low}) >= 3:
                        f = il.fit_sharpening(low, q_range=q_range, t_min=low_starts).to_dict()
                        sharpening[model]["kt_0.005_only"] = {
                            k: f.get(k) for k in keep if k != "files"
                        }
            out[fig]["sharpening"] = sharpening
    (data / "summary.json").write_text(json.dumps(out, indent=1, default=str))
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "figure",
        choices=("fig3", "fig5", "summary", "cases", "topology", "swaps", "starts", "islands"),
    )
    ap.add_argument("--models", nargs="+", default=["single", "cellgpu", "vertex"])
    ap.add_argument("--lengths", nargs="+", type=float, default=[20, 28, 40])
    ap.add_argument("--length", type=float, default=28.0, help="fig5: the one L")
    ap.add_argument("--time", type=float, default=20000.0, help="tau per run (frames after --burn)")
    ap.add_argument("--burn", type=float, default=2000.0, help="tau left out at the start")
    ap.add_argument("--frame-time", type=float, default=20.0, help="tau between frames")
    ap.add_argument("--dt", type=float, default=0.02, help="initial HMC step (tuned)")
    ap.add_argument("--dt-guess", type=float, default=0.035, help="expected tuned step")
    ap.add_argument("--hmc-length", type=int, default=10)
    ap.add_argument(
        "--hmc-persistence", type=float, default=0.02,
        help="step of the persistent Metropolis uniform (0: a fresh uniform per trajectory)",
    )  # fmt: skip
    ap.add_argument(
        "--t1-length", type=float, default=0.1,
        help="vertex model: edges shorter than this are proposed for a reversible T1 between "
        "HMC trajectories (the size of the proposal region: it sets how fast the topology "
        "relaxes, not the distribution sampled)",
    )  # fmt: skip
    ap.add_argument("--relax-steps", type=int, default=2000)
    ap.add_argument("--fig5-q-range", nargs=2, type=float, help="fit sharpening window")
    ap.add_argument(
        "--ratios", nargs="+", type=float,
        help="fig5: run only these gamma0/kT (e.g. 640 2560, to lengthen them)",
    )  # fmt: skip
    ap.add_argument(
        "--starts",
        nargs="+",
        default=["flat", "rough"],
        choices=("flat", "rough"),
        help="which starts to run (both: the bracket verdict needs them)",
    )
    ap.add_argument(
        "--keep-trajectories", action="store_true",
        help="keep each run's simulation file in --work (large), so that the same command "
        "with a longer --time extends it (the run is resumed from its last frame)",
    )  # fmt: skip
    ap.add_argument(
        "--old-starts", action="store_true",
        help="start as before 2026-12-25: a start whose relaxation left islands is not "
        "re-typed (to reproduce the runs made then, bit for bit)",
    )  # fmt: skip
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--work", type=Path, default=Path("out/paper_scale"))
    ap.add_argument("--data", type=Path, default=ROOT / "docs" / "data" / "paper_scale")
    args = ap.parse_args(argv)
    if args.figure in ("fig3", "fig5"):
        args.work.mkdir(parents=True, exist_ok=True)
        jobs = plan(args)
        jobs.sort(key=lambda j: -j["steps"] * j["length"] ** 2)
        print(f"{len(jobs)} runs", flush=True)
        if not run_all(jobs, args.workers, args.work):
            sys.exit(1)
    if args.figure == "topology":  # records made before interface_topology, from --work
        add_topology(args.data / "fig5", args.work)
        return
    if args.figure == "swaps":  # would a type-swap move sample the topology? (kept runs)
        add_swaps(args.data / "fig5", args.work)
        return
    if args.figure == "starts":  # the islands each committed start's relaxation left
        count_start_islands(args.data)
        return
    if args.figure == "islands":  # when the kept runs in --work held islands
        for sim in sorted(args.work.glob("fig*.h5")):
            print(f"{sim.stem}: {island_history(sim)}", flush=True)
        return
    if args.figure == "cases":  # the [[cases]] of a paper-scale sweep, from summary.json
        summary = json.loads((args.data / "summary.json").read_text())
        print(sweep_cases(summary, args.models))
        return
    q_range = tuple(args.fig5_q_range) if args.fig5_q_range else None
    print(json.dumps(summarise(args.data, q_range), indent=1, default=str))


if __name__ == "__main__":
    main()

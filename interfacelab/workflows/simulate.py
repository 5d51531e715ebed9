"""Use cases of ``interfacelab simulate``: Brownian bridges, Voronoi and vertex runs.

Each function checks its output and parameters before any work, runs the model of
:mod:`interfacelab.models`, writes the file (bridges atomically; Voronoi and vertex
runs streamed frame by frame, see :mod:`interfacelab.workflows.streaming`) and returns
the command's ``--json`` dictionary.
"""

from __future__ import annotations

import time

import numpy as np

from interfacelab.data import interfaces_from_profiles
from interfacelab.io import schema
from interfacelab.io.atomic import check_output
from interfacelab.io.hdf5 import make_provenance, write_interfaces
from interfacelab.io.trajectory import TrajectoryWriter, padded_loops
from interfacelab.limits import check_memory
from interfacelab.models.bridge import check_bridge_size, simulate_bridge
from interfacelab.models.initial_interfaces import capillary_interfaces, rough_strip_types
from interfacelab.models.vertex_dynamics import VertexSimulation
from interfacelab.models.vertex_network import VertexNetwork, vertex_network_from_points
from interfacelab.models.voronoi_dynamics import (
    SimulationError,
    VoronoiSimulation,
    random_positions,
    strip_types,
)
from interfacelab.parameters import BRIDGE, VERTEX, VORONOI, keywords_for, takes_parameters
from interfacelab.progress import Progress
from interfacelab.workflows.streaming import (
    CELL_BYTES,
    dt_warnings,
    open_for_resume,
    setup_interrupted,
    stream_run,
)


@takes_parameters(BRIDGE)
def simulate_bridge_file(
    output,
    *,
    force: bool = False,
    progress: bool | None = None,
    command_line: str | None = None,
    **parameters,
) -> dict:
    """Simulate Brownian bridges (``interfacelab simulate bridge``) and write an interfaces file.

    Each sample is one frame holding one periodic interface h(y), y = 0..L-1, of
    period L (h(0) = h(L) = 0).  ``parameters``: those of
    :data:`interfacelab.parameters.BRIDGE` (the command's options, with its defaults;
    ``gamma`` and ``cusp`` None: the default where the potential has the term, else 0).
    See :func:`interfacelab.models.bridge.simulate_bridge`.
    """

    check_output(output, force=force)
    params = BRIDGE.check(**parameters)
    seed, samples, length = check_bridge_size(
        params["seed"], params["samples"], params["length"], output
    )
    potential, method = params["potential"], params["method"]
    kwargs = keywords_for(simulate_bridge, params)
    del kwargs["samples"]
    # Validate every parameter before any work (a zero-sample call does no work).
    simulate_bridge(potential, samples=1, **kwargs)
    steps_per_chunk = 2_000_000 if method == "exact" else 100_000
    chunk = max(1, min(int(samples), steps_per_chunk // max(int(length), 1)))
    h = np.empty((samples, length))  # filled chunk by chunk: no second copy
    t0 = time.perf_counter()
    with Progress(samples, "simulate bridge", "samples", enabled=progress) as bar:
        for first in range(0, samples, chunk):
            n = min(chunk, samples - first)
            h[first : first + n] = simulate_bridge(
                potential, samples=n, first_sample=first, **kwargs
            )
            bar.advance(n)
    wall = time.perf_counter() - t0
    data = interfaces_from_profiles(h, period=float(length))
    del h
    write_interfaces(
        output,
        data,
        provenance=make_provenance(command_line, seed=seed),
        parameters=BRIDGE.record(params),
        force=force,
    )
    steps = int(samples) * int(length)
    return {
        "output": str(output),
        "frames": int(samples),
        "samples": int(samples),
        "length": int(length),
        "potential": potential,
        "method": method,
        "seed": int(seed),
        "wall_seconds": wall,
        "steps_per_second": steps / wall if wall > 0 else None,
    }


def check_cell_run(model, parameters: dict) -> dict:
    """Check a Voronoi or vertex run's parameters and its memory; return its record.

    ``model`` is :data:`~interfacelab.parameters.VORONOI` or
    :data:`~interfacelab.parameters.VERTEX`; the record is the file's ``/parameters``.
    """
    params = model.check(**parameters)
    n_cells, length = params["n_cells"], params["length"]
    check_memory(n_cells * CELL_BYTES, f"--length {length:g} ({n_cells} cells)", "length")
    return params


def start_types(positions: np.ndarray, box: float, params: dict) -> np.ndarray:
    """The cell types of a new run: flat strips (``strip_types``), or with
    ``initial_roughness`` A0 > 0 strips bounded by capillary waves at A0 times bare CWT
    (:mod:`interfacelab.models.initial_interfaces`, drawn from ``seed``'s own stream)."""
    a0 = params.get("initial_roughness", 0.0)
    if not a0:
        return strip_types(positions, box)
    waves = capillary_interfaces(box, a0, params["kt"], params["gamma0"], params["seed"])
    return rough_strip_types(positions, box, waves)


def voronoi_start(params: dict) -> VoronoiSimulation:
    """A new run's simulation before its relaxation: the seeded random centres typed by the
    start's rule (:func:`start_types`).  ``params``: checked (:func:`check_cell_run`)."""
    box = params["box"]
    positions = random_positions(params["n_cells"], box, params["seed"])
    types = start_types(positions, box, params)
    return VoronoiSimulation(positions, types, box, **keywords_for(VoronoiSimulation, params))


def vertex_start(params: dict) -> VertexSimulation:
    """As :func:`voronoi_start` for the vertex model: the network is the Voronoi
    tessellation of the same seeded centres, its cells typed by the start's rule."""
    box = params["box"]
    positions = random_positions(params["n_cells"], box, params["seed"])
    types = start_types(positions, box, params)
    network = vertex_network_from_points(positions, box)
    return VertexSimulation(network, types, **keywords_for(VertexSimulation, params))


#: Times a start whose relaxation left islands is re-typed and relaxed again (then it is
#: run as it is, with a warning).
MAX_RETYPINGS = 3


def heal_islands(sim, relax_steps: int, retype) -> dict:
    """Re-type a relaxed start that has islands, and relax it again.

    The zero-temperature relaxation from random centres moves cells by up to a cell
    spacing, and under the line tension it can leave a cell cut off from its strip, inside
    the other type (15 of the 51 Voronoi starts of the paper-scale runs).  Such an island
    can last a whole run (at kT = 0.005 in the single convention, at every gamma0/kT from
    4 to 256; at kT = 0.001 in both), and its perimeter and the interface it left behind
    bias the run (docs/voronoi.md, "Starts without islands").  So a start with islands
    gets its types again from the start's rule (``retype``, the flat or roughened strips)
    at the *relaxed* centres, and is relaxed again, up to :data:`MAX_RETYPINGS` times.
    Starts without islands are left as they are (bit for bit the runs of earlier
    versions).

    Parameters
    ----------
    sim : VoronoiSimulation
        Relaxed; re-typed in place.
    relax_steps : int
        Steps of each further relaxation.
    retype : callable
        ``retype(positions) -> types``, (N, 2) -> (N,).

    Returns
    -------
    dict
        ``{"islands": cells in islands after the first relaxation, "retypings": rounds
        done, "islands_left": cells in islands at the end}``.
    """
    from interfacelab.models.type_clusters import island_cells

    found = left = len(island_cells(sim.cell_triples, sim.types))
    rounds = 0
    while left and rounds < MAX_RETYPINGS:
        sim.retype(retype(sim.positions))
        sim.relax(relax_steps)
        rounds += 1
        left = len(island_cells(sim.cell_triples, sim.types))
    return {"islands": found, "retypings": rounds, "islands_left": left}


def start_warnings(start: dict | None) -> list[str]:
    """The warning of a start that still has islands after its re-typings."""
    if not start or not start["islands_left"]:
        return []
    return [
        f"the start has {start['islands_left']} cell(s) cut off from their strip after "
        f"{start['retypings']} re-typing(s); at high gamma0/kT they may stay for the whole "
        "run (try another --seed or more --relax-steps)"
    ]


def start_attrs(start: dict | None) -> dict:
    """The /snapshots attributes of a re-typed start (none for a start without islands,
    so that its file is that of earlier versions)."""
    if not start or not start["retypings"]:
        return {}
    return {"start_retypings": start["retypings"], "start_islands": start["islands"]}


def relax_and_tune(sim, relax_steps: int, retype=None) -> tuple[dict | None, dict | None]:
    """The zero-temperature relaxation, then (``dynamics="hmc"``) the step tuning.

    ``retype``: the start's type rule (``positions -> types``); given, a relaxed start
    with islands is re-typed and relaxed again (:func:`heal_islands`).

    Returns
    -------
    tuning : dict or None
        The tuning's record (:meth:`interfacelab.models.hmc.HybridMonteCarlo.tune`).
    start : dict or None
        :func:`heal_islands`' record (None without ``retype`` or relaxation).
    """
    start = None
    if relax_steps:
        sim.relax(relax_steps)
        if retype is not None:
            start = heal_islands(sim, relax_steps, retype)
    if sim.dynamics == "hmc" and relax_steps:
        return sim.tune(relax_steps), start
    return None, start


def hmc_checkpoint_arrays(dynamics: str) -> dict:
    """The checkpoint array of an HMC run: (tuned dt, accepted and attempted trajectories,
    the persistent Metropolis uniform)."""
    return {"hmc": ((4,), np.float64)} if dynamics == "hmc" else {}


def hmc_attrs(sim) -> dict:
    """The /snapshots attribute of an HMC run: the leapfrog step it runs with (tuned)."""
    return {"hmc_dt": float(sim.dt)} if sim.dynamics == "hmc" else {}


def hmc_checkpoint(sim) -> dict:
    return {"hmc": sim.hmc_state} if sim.dynamics == "hmc" else {}


def hmc_summary(sim, tuning: dict | None) -> dict:
    """The ``--json`` keys of an HMC run: its step, acceptance and tuning."""
    if sim.dynamics != "hmc":
        return {}
    return {
        "hmc_dt": sim.dt,
        "acceptance": sim.acceptance,
        "trajectories": sim.n_trajectories,
        "hmc_tuning": tuning,
    }


@takes_parameters(VORONOI)
def simulate_voronoi_file(
    output,
    *,
    resume: bool = False,
    force: bool = False,
    progress: bool | None = None,
    command_line: str | None = None,
    on_warning=None,
    **parameters,
) -> dict:
    """Run the periodic Voronoi model (``interfacelab simulate voronoi``), streaming frames.

    N = round(L^2) cells of unit preferred area in a periodic box of side sqrt(N), two
    types in strips of width L/2 (type 0 for x < L/2), seeded uniform random initial
    positions, optional zero-temperature relaxation (``relax_steps``).  A frame (and a
    checkpoint) is written at step 0 and every ``save_every`` steps; ``steps`` is the
    total number of steps of the run, so ``resume`` continues an interrupted run (or
    extends a finished one) up to ``steps``.  ``parameters``: those of
    :data:`interfacelab.parameters.VORONOI` (the command's options and ``a0``, with
    the command's defaults).
    """

    params = check_cell_run(VORONOI, parameters)
    steps, save_every, relax_steps = params["steps"], params["save_every"], params["relax_steps"]
    dynamics, tension_convention = params["dynamics"], params["tension_convention"]
    box = params["box"]
    sim_kw = keywords_for(VoronoiSimulation, params)
    resumed_from = None
    tuning = None
    start = None
    with setup_interrupted(output, resume):
        if resume:
            writer, ck = open_for_resume(output, params)
            try:
                types = writer.g["types"][...]
                sim = VoronoiSimulation(
                    ck.arrays["positions"],
                    types,
                    box,
                    velocities=ck.arrays["velocities"],
                    step=ck.step,
                    time=ck.time,
                    xi=ck.xi,
                    eta=ck.eta,
                    hmc_state=ck.arrays.get("hmc"),
                    triangles=ck.arrays["triangles"],
                    tri_nbr=ck.arrays["tri_nbr"],
                    n_flips=ck.n_flips,
                    n_rebuilds=ck.n_rebuilds,
                    **sim_kw,
                )
                writer.f["parameters"].attrs["steps"] = int(steps)
            except BaseException:
                writer.close()
                raise
            resumed_from = ck.step
        else:
            check_output(output, force=force)
            sim = voronoi_start(params)
            tuning, start = relax_and_tune(
                sim, relax_steps, retype=lambda pos: start_types(pos, box, params)
            )
            types = sim.types
            attrs = {
                "model": "voronoi",
                "units": "cell",
                "time_units": "tau",
                "dynamics": dynamics,
                "tension_convention": tension_convention,
                **hmc_attrs(sim),
                **start_attrs(start),
            }
            n, t = sim.n_cells, sim.delaunay.triangles.shape[0]
            writer = TrajectoryWriter.create(
                output,
                types=types,
                box=box,
                frame_arrays={"positions": ((n, 2), np.float64)},
                checkpoint_arrays={
                    "positions": ((n, 2), np.float64),
                    "velocities": ((n, 2), np.float64),
                    "triangles": ((t, 3), np.int64),
                    "tri_nbr": ((t, 3), np.int64),
                    **hmc_checkpoint_arrays(dynamics),
                },
                attrs=attrs,
                parameters=params,
                provenance=make_provenance(command_line, seed=params["seed"]),
                force=force,
            )
    res = stream_run(
        sim,
        writer,
        steps=int(steps),
        save_every=int(save_every),
        progress=progress,
        output=output,
        resumed_from=resumed_from,
        label="simulate voronoi",
        on_warning=on_warning,
        warnings=dt_warnings("voronoi", params, tension_convention) + start_warnings(start),
        frame=lambda: {"positions": sim.positions},
        checkpoint=lambda: {
            "positions": sim.positions,
            "velocities": sim.velocities,
            "triangles": sim.delaunay.triangles,
            "tri_nbr": sim.delaunay.tri_nbr,
            **hmc_checkpoint(sim),
        },
        series=lambda: {
            "energy_double": sim.energy_double,
            "n_flips": sim.n_flips,
            "n_rebuilds": sim.n_rebuilds,
        },
    )
    res.update(
        n_cells=sim.n_cells,
        box=box,
        flips=sim.n_flips,
        rebuilds=sim.n_rebuilds,
        tension_convention=tension_convention,
        dynamics=dynamics,
        **hmc_summary(sim, tuning),
        **({"start": start} if start is not None else {}),
    )
    return res


@takes_parameters(VERTEX)
def simulate_vertex_file(
    output,
    *,
    resume: bool = False,
    force: bool = False,
    progress: bool | None = None,
    command_line: str | None = None,
    on_warning=None,
    **parameters,
) -> dict:
    """Run the periodic vertex model (``interfacelab simulate vertex``), streaming frames.

    The initial network is the Voronoi tessellation of the same seeded random points as
    ``simulate voronoi`` uses, in the same two-strip geometry; gamma0 acts once on every
    heterotypic edge (as cellGPU's vertex model); edges shorter than ``t1_length`` undergo
    T1 transitions between steps.  Frames store the vertices and the cell-vertex loops.
    ``parameters``: those of :data:`interfacelab.parameters.VERTEX`.
    """

    params = check_cell_run(VERTEX, parameters)
    steps, save_every, relax_steps = params["steps"], params["save_every"], params["relax_steps"]
    dynamics = params["dynamics"]
    box = params["box"]
    sim_kw = keywords_for(VertexSimulation, params)
    width = schema.VERTEX_LOOP_WIDTH
    resumed_from = None
    tuning = None
    with setup_interrupted(output, resume):
        if resume:
            writer, ck = open_for_resume(output, params)
            try:
                a = ck.arrays
                net = VertexNetwork(
                    vertices=a["vertices"],
                    vertex_vertices=a["vertex_vertices"],
                    vertex_cells=a["vertex_cells"],
                    cell_vertices=a["cell_vertices"],
                    cell_counts=a["cell_counts"],
                    box=box,
                )
                sim = VertexSimulation(
                    net,
                    writer.g["types"][...],
                    velocities=a["velocities"],
                    step=ck.step,
                    time=ck.time,
                    xi=ck.xi,
                    eta=ck.eta,
                    n_t1=ck.n_t1,
                    hmc_state=a.get("hmc"),
                    **sim_kw,
                )
                writer.f["parameters"].attrs["steps"] = int(steps)
            except BaseException:
                writer.close()
                raise
            resumed_from = ck.step
        else:
            check_output(output, force=force)
            sim = vertex_start(params)
            tuning, _ = relax_and_tune(sim, relax_steps)
            n, v = sim.n_cells, sim.n_vertices
            writer = TrajectoryWriter.create(
                output,
                types=sim.types,
                box=box,
                frame_arrays={
                    "vertices": ((v, 2), np.float64),
                    "cell_vertices": ((n, width), np.int64),
                    "cell_counts": ((n,), np.int64),
                },
                checkpoint_arrays={
                    "vertices": ((v, 2), np.float64),
                    "velocities": ((v, 2), np.float64),
                    "vertex_vertices": ((v, 3), np.int64),
                    "vertex_cells": ((v, 3), np.int64),
                    "cell_vertices": ((n, width), np.int64),
                    "cell_counts": ((n,), np.int64),
                    **hmc_checkpoint_arrays(dynamics),
                },
                attrs={
                    "model": "vertex",
                    "units": "cell",
                    "time_units": "tau",
                    "dynamics": dynamics,
                    "tension_convention": "single",
                    **hmc_attrs(sim),
                },
                parameters=params,
                provenance=make_provenance(command_line, seed=params["seed"]),
                force=force,
            )

    def loops() -> np.ndarray:
        if int(sim.network.cell_counts.max()) > width:
            raise SimulationError(f"a cell has more than {width} sides at step {sim.step}")
        return padded_loops(sim.network.cell_vertices, width)

    res = stream_run(
        sim,
        writer,
        steps=int(steps),
        save_every=int(save_every),
        progress=progress,
        output=output,
        resumed_from=resumed_from,
        label="simulate vertex",
        on_warning=on_warning,
        warnings=dt_warnings("vertex", params, "single"),
        frame=lambda: {
            "vertices": sim.vertices,
            "cell_vertices": loops(),
            "cell_counts": sim.network.cell_counts,
        },
        checkpoint=lambda: {
            "vertices": sim.vertices,
            "velocities": sim.velocities,
            "vertex_vertices": sim.network.vertex_vertices,
            "vertex_cells": sim.network.vertex_cells,
            "cell_vertices": loops(),
            "cell_counts": sim.network.cell_counts,
            **hmc_checkpoint(sim),
        },
        series=lambda: {"energy_double": sim.energy, "n_t1": sim.n_t1},
    )
    res.update(
        n_cells=sim.n_cells,
        n_vertices=sim.n_vertices,
        box=box,
        t1=sim.n_t1,
        dynamics=dynamics,
        **hmc_summary(sim, tuning),
    )
    return res

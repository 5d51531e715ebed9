"""Time evolution of the periodic vertex model: Brownian and molecular dynamics of vertices.

A :class:`VertexSimulation` owns the vertex network
(:class:`~interfacelab.models.vertex_network.VertexNetwork`), the cell types and
preallocated forces (:class:`~interfacelab.models.vertex.VertexForces`).  Each step moves
the vertices (the integrators of :mod:`interfacelab.models._integrators`, shared with the
Voronoi model: the same counter-based noise, drawn in blocks of vertices per step, see
:mod:`~interfacelab.models._integrators`),
then applies T1 transitions to edges shorter than ``t1_length``
(:func:`~interfacelab.models.t1.apply_t1`), then recomputes the forces.  Under
``dynamics="hmc"`` (:mod:`interfacelab.models.hmc`) the topology is held fixed during each
trajectory and changes between trajectories by reversible T1 moves with a Metropolis test
(so HMC samples exp(-E / kT) over networks).  It does no I/O.
"""

from __future__ import annotations

import math

import numpy as np

from interfacelab.models.voronoi_dynamics import ParticleDynamics
from interfacelab.parameters import VERTEX

#: Default T1 threshold (declared in :data:`interfacelab.parameters.VERTEX`).  cellGPU uses
#: 0.01 by default and 0.04 in its two-type example; 0.01 keeps short edges (the
#: near-four-fold vertices that topological sharpening is about) as long as possible while
#: leaving a margin above numerical noise of the vertex positions.
DEFAULT_T1_LENGTH = VERTEX["t1_length"].default

#: Vertex-steps per compiled call of the Brownian driver (:meth:`VertexSimulation._run_brownian`):
#: about 10-30 ms of work, so a stop signal is served promptly and the call's dispatch
#: (~15 us) is lost in it.
FUSED_VERTEX_STEPS = 1 << 19


class VertexSimulation(ParticleDynamics):
    """The periodic vertex model of paper eq. 1 with its time integrator.

    Parameters
    ----------
    network : VertexNetwork
        Initial network (copied).
    types : (N,) int ndarray
        Cell types.
    dt, kt, ka, a0, p0, gamma0 : float
        Time step, temperature and energy parameters (gamma0 once per heterotypic edge).
    t1_length : float
        Edges shorter than this undergo a T1 transition between steps.
    dynamics : {"brownian", "md", "hmc"}
    thermostat : {"nose-hoover", "none"}
    thermostat_tau : float
    hmc_length, hmc_friction, hmc_acceptance, hmc_persistence : int, float, float, float
        HMC only (:mod:`interfacelab.models.hmc`).
    seed : int
    velocities, step, time, xi, eta, n_t1, hmc_state
        State to continue from.
    """

    def __init__(
        self,
        network,
        types,
        *,
        dt: float,
        kt: float,
        ka: float = 1.0,
        a0: float = 1.0,
        p0: float = 4.0,
        gamma0: float = 0.0,
        t1_length: float = DEFAULT_T1_LENGTH,
        dynamics: str = "brownian",
        thermostat: str = "nose-hoover",
        thermostat_tau: float = 1.0,
        hmc_length: int = VERTEX["hmc_length"].default,
        hmc_friction: float = VERTEX["hmc_friction"].default,
        hmc_acceptance: float = VERTEX["hmc_acceptance"].default,
        hmc_persistence: float = VERTEX["hmc_persistence"].default,
        seed: int = 0,
        velocities=None,
        step: int = 0,
        time: float = 0.0,
        xi: float = 0.0,
        eta: float = 0.0,
        n_t1: int = 0,
        hmc_state=None,
    ):
        from dataclasses import replace

        from interfacelab.models.vertex import VertexForces

        self.network = replace(
            network,
            vertices=np.array(network.vertices, dtype=np.float64) % network.box,
            vertex_vertices=np.array(network.vertex_vertices, dtype=np.int64),
            vertex_cells=np.array(network.vertex_cells, dtype=np.int64),
            cell_vertices=np.array(network.cell_vertices, dtype=np.int64),
            cell_counts=np.array(network.cell_counts, dtype=np.int64),
        )
        self.box = float(network.box)
        self.types = np.asarray(types, dtype=np.int64).copy()
        self.n_cells = self.network.n_cells
        self.n_vertices = self.network.n_vertices
        self.t1_length = float(t1_length)
        self._init_state(
            dt, kt, gamma0, dynamics, thermostat, thermostat_tau, seed, step, time, xi, eta,
            (hmc_length, hmc_friction, hmc_acceptance, hmc_persistence, hmc_state),
        )  # fmt: skip
        self._hold_topology = dynamics == "hmc"
        self.n_t1 = int(n_t1)
        self._t1_state = np.zeros(4, dtype=np.uint64)
        self.model = VertexForces(
            self.n_vertices,
            self.n_cells,
            self.types,
            self.box,
            ka=ka,
            a0=a0,
            p0=p0,
            gamma0=gamma0,
        )
        self._init_dynamics(self.n_vertices, velocities)
        self._init_checks(self.n_vertices, self.n_cells, ka, a0, p0, "vertices")
        self._compute_forces()

    @property
    def cell_triples(self) -> np.ndarray:
        """(V, 3) int64: the three cells around each vertex, mutually adjacent
        (:func:`~interfacelab.models.type_clusters.island_cells`)."""
        return self.network.vertex_cells

    @property
    def vertices(self) -> np.ndarray:
        return self.network.vertices

    @property
    def forces(self) -> np.ndarray:
        return self.model.forces

    @property
    def energy(self) -> float:
        """E of paper eq. 1 on the vertex configuration (gamma0 once per heterotypic edge)."""
        return self.e_quad + self.gamma0 * self.l_het

    potential_energy = energy

    def _compute_forces(self) -> None:
        net = self.network
        self.e_quad, self.l_het = self.model.compute(
            net.vertices,
            net.cell_vertices,
            net.cell_counts,
            net.vertex_vertices,
            net.vertex_cells,
        )
        if not (self.e_quad <= self._e_limit and math.isfinite(self.l_het)):
            self._check_energy(self.e_quad, self.l_het)

    @property
    def coordinates(self) -> np.ndarray:
        return self.network.vertices

    def _after_move(self) -> None:
        """T1 transitions of the edges that became shorter than ``t1_length``.

        None inside an HMC trajectory (they come after it, :meth:`_between_trajectories`).
        """
        if not self._hold_topology:
            self._apply_t1()

    def _apply_t1(self) -> int:
        from interfacelab.models.t1 import apply_t1

        done = apply_t1(self.network, self.t1_length)
        self.n_t1 += done
        return done

    def _run_brownian(self, n_steps: int) -> None:
        """``n_steps`` Brownian steps in compiled calls of :data:`FUSED_VERTEX_STEPS`
        vertex-steps each (:mod:`interfacelab.models._vertex_steps`); identical bit for bit
        to one :meth:`_brownian_step` at a time.

        Between calls Python regains control (a stop signal waits at most one call, some
        10-30 ms).  Where a call stops early, the rest of that step runs here as in
        :meth:`_brownian_step`: the blow-up check of a wild move, the T1s that need a
        wider ``cell_vertices``, or the error of an energy above the bound.
        """
        import numba

        from interfacelab.models import _vertex_steps as _s
        from interfacelab.models.t1 import T1_LENGTH_FACTOR
        from interfacelab.models.vertex import N_CHUNKS

        net, m = self.network, self.model
        noise = math.sqrt(2.0 * self.kt * self.dt) if self.kt > 0 else 0.0
        parallel = m.parallel and numba.get_num_threads() > 1
        chunk = max(1, FUSED_VERTEX_STEPS // self.n_vertices)
        touched = np.zeros(self.n_vertices, dtype=np.bool_)
        out = np.zeros(3, dtype=np.int64)
        left = n_steps
        while left > 0:
            _s._brownian_steps(
                min(left, chunk),
                net.vertices,
                net.vertex_vertices,
                net.vertex_cells,
                net.cell_vertices,
                net.cell_counts,
                self.types,
                self.box,
                self.dt,
                noise,
                self.seed,
                self.step,
                self._states,
                *self._zig,
                self._move_stats,
                self.t1_length,
                T1_LENGTH_FACTOR * self.t1_length,
                touched,
                m.shortest_edges,
                parallel,
                N_CHUNKS,
                m.ka,
                m.a0,
                m.p0,
                m.gamma0,
                self._e_limit,
                m.areas,
                m.perimeters,
                m._coef,
                m._e_cell,
                m._l_vert,
                m.forces,
                m._scalars,
                out,
            )
            done, reason, n_t1 = (int(x) for x in out)
            self.n_t1 += n_t1
            if done:
                self.e_quad, self.l_het = float(m._scalars[0]), float(m._scalars[1])
                self._wild = 0
                for _ in range(done):  # time summed step by step, as in the Python loop
                    self.time += self.dt
                self.step += done
                left -= done
            if reason == _s.REASON_DONE:
                continue
            # The step that stopped the call: finish it as _brownian_step would.
            if reason == _s.REASON_MOVE:
                self._check_move()
                self._after_move()
            elif reason == _s.REASON_WIDEN:
                self.n_t1 += self._apply_t1_rest(touched)
            self._compute_forces()  # REASON_ENERGY: recomputes the same and raises
            self.step += 1
            self.time += self.dt
            left -= 1

    def _apply_t1_rest(self, touched: np.ndarray) -> int:
        """The rest of a step's T1s, after the compiled driver stopped to widen."""
        from interfacelab.models.t1 import apply_t1

        return apply_t1(self.network, self.t1_length, touched=touched)

    def _save_topology(self) -> None:
        """Nothing: the topology does not change inside a trajectory."""

    def _restore_topology(self) -> None:
        """Nothing: the topology does not change inside a trajectory."""

    def _between_trajectories(self, stream: int) -> None:
        """Reversible T1 moves after a trajectory (:mod:`interfacelab.models.hmc`): as many
        attempts as the network has edges, each on an edge picked uniformly, from the
        random stream ``stream``."""
        from interfacelab.models._rng import _seed_stream
        from interfacelab.models._t1_kernels import STATUS_WIDEN, _t1_metropolis
        from interfacelab.models.t1 import widen_cell_vertices

        net = self.network
        state = self._t1_state
        _seed_stream(self.seed, np.uint64(stream), state)
        pending = np.zeros(3)
        out = np.zeros(3, dtype=np.int64)
        n_attempts = 3 * self.n_vertices // 2
        first = done = 0
        while True:
            _t1_metropolis(
                n_attempts,
                first,
                net.vertices,
                net.vertex_vertices,
                net.vertex_cells,
                net.cell_vertices,
                net.cell_counts,
                self.types,
                self.box,
                self.model.ka,
                self.model.a0,
                self.model.p0,
                self.gamma0,
                self.kt,
                self.t1_length,
                state,
                pending,
                out,
            )
            done += int(out[0])
            if out[2] != STATUS_WIDEN:
                break
            first = int(out[1])
            widen_cell_vertices(net)
        self.n_t1 += done
        if done:
            self._compute_forces()

    def relax(self, n_steps: int, dt: float | None = None) -> None:
        """Zero-temperature steepest descent with T1s (as for every dynamics)."""
        held, self._hold_topology = self._hold_topology, False
        try:
            super().relax(n_steps, dt)
        finally:
            self._hold_topology = held

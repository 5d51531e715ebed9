"""Time evolution of the periodic Voronoi model: state, Brownian and molecular dynamics.

A :class:`VoronoiSimulation` owns the cell centres, their types, the maintained
periodic Delaunay triangulation (:class:`~interfacelab.models.delaunay.DelaunayState`)
and preallocated force arrays (:class:`~interfacelab.models.voronoi.VoronoiForces`).
It does no I/O; :mod:`interfacelab.workflows.streaming` streams its frames to disk.

Dynamics (docs/voronoi.md):

* ``brownian`` -- overdamped, r <- r + mu F dt + sqrt(2 mu kT dt) xi with mu = 1 (what
  cellGPU's Brownian integrator does; the paper writes the noise as 2 sqrt(kT/dt) eta).
* ``md`` -- momentum-conserving molecular dynamics of unit masses: velocity Verlet,
  with a Nose-Hoover thermostat at kT (``thermostat="nose-hoover"``, time constant
  ``thermostat_tau``, Q = g kT tau^2 with g = 2N) or none (NVE).  The thermostat is
  applied as a symmetric Trotter splitting around the Verlet step (Martyna, Tuckerman
  & Klein, Mol. Phys. 87, 1117 (1996)), which conserves
  H' = U + K + Q xi^2 / 2 + g kT eta.
* ``hmc`` -- generalised hybrid Monte Carlo (:mod:`interfacelab.models.hmc`): trajectories
  of ``hmc_length`` velocity-Verlet steps between partial momentum refreshes, each
  accepted or rejected by a Metropolis test on U + K, which makes the sampled
  distribution exactly exp(-U / kT) at any dt.

Each step is O(N): move, repair the triangulation by flips, recompute forces.
"""

from __future__ import annotations

import math

import numpy as np

from interfacelab.errors import InputError
from interfacelab.models import stability
from interfacelab.models.hmc import HybridMonteCarlo
from interfacelab.models.stability import SimulationError
from interfacelab.parameters import VORONOI

__all__ = [
    "ParticleDynamics",
    "SimulationError",
    "VoronoiSimulation",
    "random_positions",
    "strip_types",
]


#: Defaults of the HMC parameters (declared in :data:`interfacelab.parameters.VORONOI`).
HMC_LENGTH = VORONOI["hmc_length"].default
HMC_FRICTION = VORONOI["hmc_friction"].default
HMC_ACCEPTANCE = VORONOI["hmc_acceptance"].default
HMC_PERSISTENCE = VORONOI["hmc_persistence"].default


def strip_types(positions: np.ndarray, box: float) -> np.ndarray:
    """Two populations in strips of width L/2: type 0 for x < L/2, type 1 otherwise."""
    return (np.asarray(positions)[:, 0] >= 0.5 * box).astype(np.int64)


def random_positions(n_cells: int, box: float, seed: int) -> np.ndarray:
    """Uniform random cell centres in [0, box)^2 from ``numpy.random.default_rng(seed)``.

    Cells are numbered row by row (rows one mean spacing high, x increasing within a
    row), so that neighbours in space are neighbours in memory.
    """
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0.0, box, size=(n_cells, 2))
    rows = np.floor(pos[:, 1] * np.sqrt(n_cells) / box)
    return pos[np.lexsort((pos[:, 0], rows))]


class ParticleDynamics(HybridMonteCarlo):
    """The integrators shared by the cell-centre (Voronoi) and vertex models.

    Subclasses hold ``coordinates`` (the (n, 2) degrees of freedom, wrapped into the box),
    ``velocities``, ``forces`` and ``potential_energy``, and implement
    :meth:`_after_move` (restore the topology: Delaunay flips, T1 transitions) and
    :meth:`_compute_forces`.  Noise and initial velocities come from the counter-based
    streams of :mod:`interfacelab.models._integrators`.
    """

    def _init_state(
        self, dt, kt, gamma0, dynamics, thermostat, thermostat_tau, seed, step, time, xi, eta,
        hmc=(HMC_LENGTH, HMC_FRICTION, HMC_ACCEPTANCE, HMC_PERSISTENCE, None),
    ) -> None:  # fmt: skip
        """Run parameters and the integrator's state (step, time, Nose-Hoover xi, eta).

        ``hmc`` = (hmc_length, hmc_friction, hmc_acceptance, hmc_persistence, hmc_state):
        the trajectory parameters of ``dynamics="hmc"`` and the state to resume from (or
        None).
        """
        self.dt = float(dt)
        self.kt = float(kt)
        self.gamma0 = float(gamma0)
        self.dynamics = dynamics
        self.thermostat = thermostat if dynamics == "md" else "none"
        self.thermostat_tau = float(thermostat_tau)
        self.seed = int(seed)
        self.step = int(step)
        self.time = float(time)
        self.xi = float(xi)
        self.eta = float(eta)
        if dynamics == "hmc" and not self.kt > 0:
            raise InputError("--dynamics hmc needs --kt > 0", option="kt")
        self._init_hmc(*hmc)

    def _init_checks(self, n: int, n_cells: int, ka: float, a0: float, p0: float, what: str):
        """Blow-up checks (:mod:`interfacelab.models.stability`) for ``n`` degrees of
        freedom named ``what`` ("cells", "vertices") in a sheet of ``n_cells`` cells."""
        self._limits = stability.StepLimits(n)
        # (n_bad, max |dr|^2, sum |dr|^2) of the last move, then the limits of the last two
        self._move_stats = np.array([0.0, 0.0, 0.0, self._limits.max2, self._limits.sum2])
        self._e_limit = stability.energy_limit(n_cells, ka, a0, p0, self.kt)
        self._n_cells_e = max(int(n_cells), 1)
        self._what = what
        self._wild = 0  # wild steps in a row
        self._in_step = 0  # 1 while a step runs: the state being checked is step + 1
        self._phase = ""

    def _blew_up(self, what: str, *, streak: int = 0) -> SimulationError:
        """The SimulationError of a blow-up found at the state after the current step."""
        step = self.step + self._in_step
        where = f"{self._phase} step {step}" if self._phase else f"step {step}"
        return SimulationError(
            f"{where}: {what} — the run blew up; use a smaller --dt (now {self.dt:g})",
            step=step,
            last_good_step=step - 1 - streak,
        )

    def _check_move(self) -> None:
        """Slow path of the per-step displacement check (a wild or non-finite step)."""
        lim = self._limits
        bad, max_d2, sum_d2 = int(self._move_stats[0]), *self._move_stats[1:3]
        if bad:
            raise self._blew_up(f"{bad} coordinates became infinite or NaN")
        if sum_d2 > lim.jump_sum2:
            raise self._blew_up(f"{lim.describe(max_d2, sum_d2, self._what)} in one step")
        self._wild += 1
        if self._wild >= stability.WILD_STEPS:
            first = self.step + self._in_step - self._wild + 1
            raise self._blew_up(
                f"{lim.describe(max_d2, sum_d2, self._what)} in one step, {self._wild} "
                f"steps in a row (since step {first}) above {stability.STEP_RMS_LIMIT:g} "
                f"(rms) or {stability.STEP_MAX_LIMIT:g} cell sizes",
                streak=self._wild - 1,
            )

    def _check_energy(self, e_quad: float, l_het: float) -> None:
        """Raise SimulationError unless the energy is finite and below the bound."""
        if e_quad <= self._e_limit and math.isfinite(l_het):
            return
        if not (math.isfinite(e_quad) and math.isfinite(l_het)):
            raise self._blew_up("the energy is not finite")
        raise self._blew_up(
            f"energy per cell {e_quad / self._n_cells_e:.3g}, above the bound "
            f"{self._e_limit / self._n_cells_e:.3g}"
        )

    #: Errors of :meth:`_after_move` that mean the points moved too far in one step.
    _topology_errors: tuple = ()

    def _topology_failed(self, exc: Exception) -> SimulationError:
        """The SimulationError for one of :attr:`_topology_errors`."""
        return self._blew_up(f"the topology cannot be restored ({exc})")

    def _init_dynamics(self, n: int, velocities) -> None:
        from interfacelab.models._rng import ZIG_NORMAL

        self._zig = ZIG_NORMAL
        self._states = np.zeros((n, 4), dtype=np.uint64)
        self.velocities = np.zeros((n, 2), dtype=np.float64)
        if self.dynamics in ("md", "hmc"):
            if velocities is not None:
                self.velocities[...] = velocities
            elif self.kt > 0:
                from interfacelab.models._integrators import MAXWELL_STREAM, _maxwell_velocities

                # MAXWELL_STREAM lies above every Brownian noise stream (_integrators).
                _maxwell_velocities(
                    self.velocities, self.kt, self.seed, MAXWELL_STREAM, self._states, *self._zig
                )

    @property
    def kinetic_energy(self) -> float:
        return 0.5 * float(np.sum(self.velocities * self.velocities))

    @property
    def extended_energy(self) -> float:
        """Conserved quantity of MD: U + K (+ Q xi^2/2 + g kT eta with Nose-Hoover)."""
        h = self.potential_energy + self.kinetic_energy
        if self.thermostat == "nose-hoover":
            g = 2 * self.coordinates.shape[0]
            q = g * self.kt * self.thermostat_tau**2
            h += 0.5 * q * self.xi**2 + g * self.kt * self.eta
        return h

    def run(self, n_steps: int) -> None:
        """Advance ``n_steps`` time steps.

        Raises
        ------
        SimulationError
            If coordinates or the energy become non-finite; callers keep the frames they
            saved before and stop.
        """
        import numba

        from interfacelab.models.voronoi import PARALLEL_MIN_CELLS

        steps_fn = {"brownian": self._brownian_step, "md": self._md_step, "hmc": self._hmc_step}
        step_fn = steps_fn[self.dynamics]
        stride = self.hmc_length if self.dynamics == "hmc" else 1
        if int(n_steps) % stride:
            raise ValueError(f"hmc runs whole trajectories of {stride} steps; got {n_steps}")
        # Below PARALLEL_MIN_CELLS every parallel kernel (integrator, flip scan)
        # runs on one thread: the threads' barriers cost more than they save there, and
        # stall 20-100x when the other cores are busy (measured at 144 cells, 2 cores).
        # Results do not depend on the thread count.
        threads = numba.get_num_threads()
        small = self.coordinates.shape[0] < PARALLEL_MIN_CELLS and threads > 1
        if small:
            numba.set_num_threads(1)
        self._in_step = 1
        try:
            if self.dynamics == "brownian":
                self._run_brownian(int(n_steps))
            else:
                for _ in range(int(n_steps) // stride):
                    step_fn()
                    self.step += stride
                    self.time += stride * self.dt
        except self._topology_errors as exc:
            raise self._topology_failed(exc) from None
        finally:
            self._in_step = 0
            if small:
                numba.set_num_threads(threads)

    def _run_brownian(self, n_steps: int) -> None:
        """``n_steps`` Brownian steps, one :meth:`_brownian_step` at a time (a model may
        run them in one compiled call instead, with the same results)."""
        for _ in range(n_steps):
            self._brownian_step()
            self.step += 1
            self.time += self.dt

    def _brownian_step(self) -> None:
        from interfacelab.models._integrators import _brownian_move

        noise = math.sqrt(2.0 * self.kt * self.dt) if self.kt > 0 else 0.0
        calm = _brownian_move(
            self.coordinates,
            self.forces,
            self.box,
            self.dt,
            noise,
            self.seed,
            self.step,
            self._states,
            *self._zig,
            self._move_stats,
        )
        if not calm:
            self._check_move()
        elif self._wild:
            self._wild = 0
        self._after_move()
        self._compute_forces()

    def _thermostat_half(self, half_dt: float) -> None:
        g = 2 * self.coordinates.shape[0]
        q = g * self.kt * self.thermostat_tau**2
        self.xi += 0.5 * half_dt * (2.0 * self.kinetic_energy - g * self.kt) / q
        if not -self.xi * half_dt < 700.0:  # exp would overflow (or xi is NaN)
            raise self._blew_up("the Nose-Hoover thermostat ran away")
        self.velocities *= math.exp(-self.xi * half_dt)
        self.eta += half_dt * self.xi
        self.xi += 0.5 * half_dt * (2.0 * self.kinetic_energy - g * self.kt) / q

    def _md_step(self) -> None:
        from interfacelab.models._integrators import _drift

        half = 0.5 * self.dt
        nh = self.thermostat == "nose-hoover" and self.kt > 0
        if nh:
            self._thermostat_half(half)
        self.velocities += half * self.forces
        if not _drift(self.coordinates, self.velocities, self.box, self.dt, self._move_stats):
            self._check_move()
        elif self._wild:
            self._wild = 0
        self._after_move()
        self._compute_forces()
        self.velocities += half * self.forces
        if nh:
            self._thermostat_half(half)

    def relax(self, n_steps: int, dt: float | None = None) -> None:
        """Zero-temperature steepest descent (Brownian at kT = 0) without advancing time."""
        from interfacelab.models._integrators import _brownian_move

        h = self.dt if dt is None else float(dt)
        saved = self.step
        self._phase = "relaxation"
        self._wild = 0
        try:
            for k in range(int(n_steps)):
                self.step = k  # only for the messages of the checks
                self._in_step = 1
                calm = _brownian_move(
                    self.coordinates,
                    self.forces,
                    self.box,
                    h,
                    0.0,
                    self.seed,
                    0,
                    self._states,
                    *self._zig,
                    self._move_stats,
                )
                if not calm:
                    self._check_move()
                else:
                    self._wild = 0
                self._after_move()
                self._compute_forces()
        except self._topology_errors as exc:
            raise self._topology_failed(exc) from None
        finally:
            self.step = saved
            self._in_step = 0
            self._phase = ""
            self._wild = 0


class VoronoiSimulation(ParticleDynamics):
    """The periodic Voronoi model of paper eq. 1 with its time integrator.

    Parameters
    ----------
    positions : (N, 2) float64 ndarray
        Cell centres in [0, box); copied.
    types : (N,) int ndarray
        Cell types (0 or 1).
    box : float
        Side L of the periodic square box.
    dt, kt : float
        Time step and temperature.
    ka, a0, p0, gamma0 : float
        Energy parameters (paper eq. 1).
    tension_convention : {"single", "cellgpu"}
        Forces from gamma0 L_het (single) or 2 gamma0 L_het (cellGPU's Voronoi forces).
    dynamics : {"brownian", "md", "hmc"}
    thermostat : {"nose-hoover", "none"}
        MD only.
    thermostat_tau : float
        Nose-Hoover time constant (MD only).
    hmc_length, hmc_friction, hmc_acceptance, hmc_persistence : int, float, float, float
        HMC only: velocity-Verlet steps per trajectory, momentum refresh rate (1 / tau),
        target acceptance of the step tuning, step of the persistent Metropolis uniform
        (:mod:`interfacelab.models.hmc`).
    seed : int
        Seed of the noise (Brownian), initial velocities (MD, HMC) and HMC's refreshes
        and Metropolis tests.
    velocities, step, time, xi, eta, triangles, tri_nbr, n_flips, n_rebuilds, hmc_state
        State to continue from (``--resume``); None/0 for a fresh start.
    """

    def __init__(
        self,
        positions,
        types,
        box: float,
        *,
        dt: float,
        kt: float,
        ka: float = 1.0,
        a0: float = 1.0,
        p0: float = 4.0,
        gamma0: float = 0.0,
        tension_convention: str = "single",
        dynamics: str = "brownian",
        thermostat: str = "nose-hoover",
        thermostat_tau: float = 1.0,
        hmc_length: int = HMC_LENGTH,
        hmc_friction: float = HMC_FRICTION,
        hmc_acceptance: float = HMC_ACCEPTANCE,
        hmc_persistence: float = HMC_PERSISTENCE,
        seed: int = 0,
        velocities=None,
        step: int = 0,
        time: float = 0.0,
        xi: float = 0.0,
        eta: float = 0.0,
        hmc_state=None,
        triangles=None,
        tri_nbr=None,
        n_flips: int = 0,
        n_rebuilds: int = 0,
    ):
        from interfacelab.models.delaunay import DelaunayState, TriangulationError
        from interfacelab.models.voronoi import VoronoiForces

        self._topology_errors = (TriangulationError,)
        self.box = float(box)
        self.positions = np.array(positions, dtype=np.float64) % self.box
        self.types = np.asarray(types, dtype=np.int64).copy()
        self.n_cells = self.positions.shape[0]
        self.tension_convention = tension_convention
        self._init_state(
            dt, kt, gamma0, dynamics, thermostat, thermostat_tau, seed, step, time, xi, eta,
            (hmc_length, hmc_friction, hmc_acceptance, hmc_persistence, hmc_state),
        )  # fmt: skip
        self.delaunay = DelaunayState(self.positions, self.box, triangles, tri_nbr)
        self.delaunay.n_flips = int(n_flips)
        self.delaunay.n_rebuilds = int(n_rebuilds)
        self.model = VoronoiForces(
            self.n_cells,
            self.types,
            self.box,
            ka=ka,
            a0=a0,
            p0=p0,
            gamma0=gamma0,
            tension_convention=tension_convention,
        )
        self._init_dynamics(self.n_cells, velocities)
        self._init_checks(self.n_cells, self.n_cells, ka, a0, p0, "cells")
        self._compute_forces()

    # ------------------------------------------------------------------ observables

    @property
    def forces(self) -> np.ndarray:
        return self.model.forces

    @property
    def n_flips(self) -> int:
        return int(self.delaunay.n_flips)

    @property
    def n_rebuilds(self) -> int:
        return int(self.delaunay.n_rebuilds)

    @property
    def energy(self) -> float:
        """E of paper eq. 1: E_quad + gamma0 L_het, each heterotypic edge once."""
        return self.e_quad + self.gamma0 * self.l_het

    @property
    def energy_double(self) -> float:
        """E_quad + 2 gamma0 L_het: the energy whose gradient cellGPU's Voronoi forces are."""
        return self.e_quad + 2.0 * self.gamma0 * self.l_het

    @property
    def potential_energy(self) -> float:
        """The energy consistent with the forces of this run's convention."""
        return self.energy_double if self.tension_convention == "cellgpu" else self.energy

    @property
    def cell_triples(self) -> np.ndarray:
        """(2N, 3) int64: the Delaunay triangles, each three mutually adjacent cells
        (:func:`~interfacelab.models.type_clusters.island_cells`)."""
        return self.delaunay.triangles

    def retype(self, types) -> None:
        """Give the cells new types (a start re-typed before its run); the forces and
        energies are recomputed.  ``types``: (N,) of 0 and 1."""
        types = np.asarray(types, dtype=np.int64)
        self.types[...] = types
        self.model.types[...] = types
        self._compute_forces()

    # ------------------------------------------------------------------ stepping

    def _compute_forces(self) -> None:
        self.e_quad, self.l_het = self.model.compute(
            self.positions, self.delaunay.triangles, self.delaunay.tri_nbr
        )
        if self.model.n_degenerate:
            raise self._blew_up(f"{self.model.n_degenerate} degenerate Delaunay triangles")
        if not (self.e_quad <= self._e_limit and math.isfinite(self.l_het)):
            self._check_energy(self.e_quad, self.l_het)

    @property
    def coordinates(self) -> np.ndarray:
        return self.positions

    def _after_move(self) -> None:
        self.delaunay.repair(self.positions)

    def _delaunay_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        d = self.delaunay
        return d.triangles, d.tri_nbr, d._previous

    def _save_topology(self) -> None:
        """Keep the triangulation (and the positions it was repaired for) of the start."""
        now = self._delaunay_arrays()
        if getattr(self, "_saved_tri", None) is None:
            self._saved_tri = tuple(a.copy() for a in now)
        else:
            for keep, a in zip(self._saved_tri, now, strict=True):
                np.copyto(keep, a)

    def _restore_topology(self) -> None:
        for keep, a in zip(self._saved_tri, self._delaunay_arrays(), strict=True):
            np.copyto(a, keep)

    def _topology_failed(self, exc: Exception) -> SimulationError:
        return self._blew_up(
            f"the Delaunay triangulation cannot be repaired ({exc}); cells moved too far"
        )

"""Generalised hybrid Monte Carlo (GHMC): exact canonical sampling of the cell models.

Equilibrium averages do not depend on the dynamics, only on the distribution sampled.
Euler-Maruyama Brownian dynamics and thermostatted velocity Verlet both sample
exp(-U / kT) only as dt -> 0; hybrid Monte Carlo (Duane, Kennedy, Pendleton & Roweth,
Phys. Lett. B 195, 216 (1987)) removes the time-step bias with a Metropolis test, so the
step is limited by efficiency, not by accuracy.  One *trajectory* of the generalised
version (Horowitz, Phys. Lett. B 268, 247 (1991)) is

1. a partial momentum refresh ``v <- c v + sqrt((1 - c^2) kT) xi``, ``c = exp(-gamma K dt)``
   (``gamma`` = ``hmc_friction``, unit masses; it leaves the Maxwell distribution
   invariant and is a Langevin friction gamma applied once per trajectory);
2. ``K`` = ``hmc_length`` velocity-Verlet steps of the model's forces (the MD integrator,
   without thermostat);
3. a Metropolis test on H = U + sum v^2 / 2: accepted with probability
   min(1, exp(-(H' - H) / kT)); a rejected trajectory puts the start back and reverses
   the velocities.

Rejections are what make GHMC slow on the slow modes: each reverses every velocity, so the
interface modes move diffusively between rejections.  With ``hmc_persistence`` = delta > 0
the Metropolis uniform is not drawn afresh for each trajectory but carried along
non-reversibly (Neal, "Non-reversibly updating a uniform [0,1] value for Metropolis
accept/reject decisions", Stat. Comput. 34, 2024; arXiv:2001.11950): a value v in [-1, 1)
moves by delta each trajectory (wrapped), the test accepts when |v| < exp(-dH / kT), and
an accepted trajectory rescales v <- v exp(dH / kT).  The map is an involution on the
accepted set that keeps the measure exp(-H / kT) dv (the Jacobian of the rescaling is the
ratio of the two densities), so exp(-H / kT) x uniform(v) stays invariant and the chain
is exact; rejections come in runs, and two in a row cancel their reversals.  At L = 20
(kT = 0.005, gamma0 = 0.02) it shortens the integrated autocorrelation time of the lowest
interface modes 1.5-2.5x at the same cost (docs/results.md).

Each map is exact for exp(-H / kT): velocity Verlet is time reversible and preserves phase
space volume for *any* forces that are a function of the positions alone (each half kick
and each drift is a shear), so the test makes the chain satisfy detailed balance whenever
the forces are -grad U.  The potential U is the one whose gradient the forces are:

* Voronoi ``single``: U = E of paper eq. 1 (E_quad + gamma0 L_het);
* Voronoi ``cellgpu``: U = E_quad + 2 gamma0 L_het (cellGPU's forces are its gradient), so
  HMC samples exactly what cellGPU's Brownian dynamics samples as dt -> 0;
* vertex: U = E of paper eq. 1 at the network's topology.

A trajectory that trips a blow-up check (a wild or non-finite step, an energy above the
bound, a triangulation that cannot be repaired) is rejected like one with dH = +inf: the
checks see the same states on the reversed trajectory, so the set of allowed trajectories
is closed under reversal and detailed balance holds.

Topology inside a trajectory (docs/voronoi.md, docs/vertex.md):

* **Voronoi.**  The Delaunay triangulation is repaired by flips after every drift; it is
  the Delaunay triangulation of the current positions, a function of the positions alone
  (up to ties within the in-circle tolerance, 1e-11 relative, where both diagonals give
  the same Voronoi vertex), and E is continuous across flips.  The forces are therefore a
  function of the positions and the trajectory is exactly reversible: flips need no
  special treatment.  A rejected trajectory restores the triangulation it started from.
* **Vertex.**  A T1 inside a trajectory would make the map irreversible (the rotated edge
  does not map back), so the topology is held fixed during each trajectory, and between
  trajectories the topology moves by *reversible* T1s
  (:func:`~interfacelab.models._t1_kernels._t1_metropolis`): an edge picked uniformly, if
  shorter than ``t1_length``, is turned by 90 degrees about its midpoint keeping its
  length, and the move is accepted with probability min(1, exp(-dE / kT)).  The
  proposal is symmetric (the turned edge is as short, and turning it again gives the old
  network with two vertex labels exchanged), the map is rigid (Jacobian 1), so each move
  satisfies detailed balance and the chain samples exp(-E / kT) over networks, topology
  included.  ``t1_length`` is then only the size of the proposal region: it changes the
  speed of the topology's relaxation, not the distribution (docs/vertex.md).  The
  Brownian and MD dynamics keep the T1 rule of the paper (a short edge becomes one of
  1.5 ``t1_length``), which is not reversible.

Step size: ``dt`` is the leapfrog step.  With ``relax_steps`` > 0 the zero-temperature
relaxation is followed by ``relax_steps`` tuning steps (``relax_steps // hmc_length``
trajectories at kT, time not advanced) that adapt dt by dual averaging on log dt towards
the target acceptance ``hmc_acceptance``; dt is then fixed for the whole run (an adaptive
step during sampling would break detailed balance) and recorded in the checkpoint, so a
resumed run continues with it.
"""

from __future__ import annotations

import math

import numpy as np

from interfacelab.models import _hmc_kernels as _k

__all__ = ["HybridMonteCarlo", "metropolis_probability"]

#: Largest factor by which tuning may change dt from its starting value, either way.
TUNE_RANGE = 100.0


def metropolis_probability(delta_h: float, kt: float) -> float:
    """min(1, exp(-dH / kT)); 0 for a non-finite dH (a rejected blow-up)."""
    if not math.isfinite(delta_h):
        return 0.0
    if delta_h <= 0.0:
        return 1.0
    return math.exp(-delta_h / kt)


class HybridMonteCarlo:
    """GHMC trajectories for a :class:`~interfacelab.models.voronoi_dynamics.ParticleDynamics`.

    The host class provides ``coordinates``, ``velocities``, ``forces``, ``e_quad``,
    ``l_het``, ``potential_energy``, ``kinetic_energy``, ``kt``, ``dt``, ``seed``, ``step``,
    ``_md_step``, ``_states``, ``_zig``, ``_topology_errors`` and the hooks
    :meth:`_save_topology`, :meth:`_restore_topology` and :meth:`_between_trajectories`.

    Attributes
    ----------
    hmc_length : int
        Velocity-Verlet steps per trajectory, K.
    hmc_friction : float
        Momentum refresh rate gamma (1 / tau).
    hmc_acceptance : float
        Target acceptance of the step-size tuning.
    hmc_persistence : float
        Step delta of the persistent Metropolis uniform (0: a fresh uniform per trajectory).
    n_accepted, n_trajectories : int
        Accepted and attempted trajectories of the run (tuning not counted).
    """

    def _init_hmc(self, length, friction, acceptance, persistence, state) -> None:
        """Trajectory parameters; ``state`` = (dt, n_accepted, n_trajectories, v) to resume."""
        self.hmc_length = int(length)
        self.hmc_friction = float(friction)
        self.hmc_acceptance = float(acceptance)
        self.hmc_persistence = float(persistence)
        self.n_accepted = 0
        self.n_trajectories = 0
        # the persistent uniform v in [-1, 1): its own stream at a fresh start (HMC only:
        # the other dynamics neither draw it nor compile its kernel)
        self.accept_v = 0.0
        if self.dynamics == "hmc":
            rng_state = np.zeros(4, dtype=np.uint64)
            self.accept_v = 2.0 * _k._uniform_draw(self.seed, _k.PERSIST_STREAM, rng_state) - 1.0
        if state is not None:
            state = np.asarray(state, dtype=np.float64)
            self.dt = float(state[0])
            self.n_accepted = int(state[1])
            self.n_trajectories = int(state[2])
            self.accept_v = float(state[3])
        self._last_dh = 0.0

    @property
    def hmc_state(self) -> np.ndarray:
        """(4,) float64: the tuned dt, accepted and attempted trajectories and the
        persistent uniform v (checkpointed)."""
        return np.array(
            [self.dt, self.n_accepted, self.n_trajectories, self.accept_v], dtype=np.float64
        )

    @property
    def acceptance(self) -> float | None:
        """Fraction of the run's trajectories accepted (None before the first)."""
        return self.n_accepted / self.n_trajectories if self.n_trajectories else None

    # ------------------------------------------------------------------ hooks

    def _save_topology(self) -> None:  # pragma: no cover - overridden
        """Keep what a rejected trajectory must restore besides coordinates and forces."""

    def _restore_topology(self) -> None:  # pragma: no cover - overridden
        """Put back what :meth:`_save_topology` kept."""

    def _between_trajectories(self, stream: int) -> None:
        """Topology changes between trajectories (the vertex model's reversible T1 moves,
        drawing from ``stream``); none by default."""

    # ------------------------------------------------------------------ one trajectory

    def _trajectory(
        self, refresh_stream: int, accept_stream: int, t1_stream: int, persistent=False
    ) -> bool:
        """One GHMC trajectory (refresh, K Verlet steps, Metropolis, then the topology
        moves of :meth:`_between_trajectories` from ``t1_stream``); True if accepted.

        ``persistent``: decide with the persistent uniform (``hmc_persistence`` > 0)
        instead of a fresh draw from ``accept_stream``.
        """
        from interfacelab.models.stability import SimulationError

        kt = self.kt
        keep = math.exp(-self.hmc_friction * self.hmc_length * self.dt)
        noise = math.sqrt(max(1.0 - keep * keep, 0.0) * kt)
        _k._refresh_momenta(
            self.velocities, keep, noise, self.seed, refresh_stream, self._states, *self._zig
        )
        if persistent:
            self.accept_v += self.hmc_persistence
            if self.accept_v >= 1.0:
                self.accept_v -= 2.0
            u = abs(self.accept_v)
        else:
            u = _k._uniform_draw(self.seed, accept_stream, self._states[0])
        x, v = self.coordinates.copy(), self.velocities.copy()
        e_quad, l_het = self.e_quad, self.l_het
        self._save_topology()
        h0 = self.potential_energy + self.kinetic_energy
        try:
            for _ in range(self.hmc_length):
                self._md_step()
            h1 = self.potential_energy + self.kinetic_energy
        except (SimulationError, *self._topology_errors):
            h1 = math.inf
        self._wild = 0
        dh = h1 - h0
        self._last_dh = dh
        accepted = u < metropolis_probability(dh, kt)
        if accepted and persistent:
            # v <- v pi(x) / pi(x'): |v| < exp(-dH / kT) maps onto [0, 1)
            self.accept_v *= math.exp(dh / kt)
        if not accepted:
            np.copyto(self.coordinates, x)
            np.multiply(v, -1.0, out=self.velocities)
            self._restore_topology()
            # the forces, energies and every per-cell array of the model (areas,
            # perimeters) of the start, recomputed: one force evaluation per rejection
            self._compute_forces()
            if not (
                math.isclose(self.e_quad, e_quad, rel_tol=1e-9, abs_tol=1e-12)
                and math.isclose(self.l_het, l_het, rel_tol=1e-9, abs_tol=1e-12)
            ):
                raise SimulationError(
                    f"hmc: the start of the rejected trajectory at step {self.step} does not "
                    "give back its energy (the topology was not restored)"
                )
        self._between_trajectories(t1_stream)
        return bool(accepted)

    def _hmc_step(self) -> None:
        """The run's trajectory starting at the current step (``run`` advances the step)."""
        n = self.coordinates.shape[0]
        accepted = self._trajectory(
            _k.REFRESH_STREAM + self.step * n,
            _k.ACCEPT_STREAM + self.step,
            _k.T1_STREAM + self.step,
            persistent=self.hmc_persistence > 0.0,
        )
        self.n_trajectories += 1
        self.n_accepted += accepted

    # ------------------------------------------------------------------ tuning

    def tune(self, n_steps: int) -> dict:
        """Adapt dt towards ``hmc_acceptance`` over ``n_steps // hmc_length`` trajectories.

        Nesterov's dual averaging on log dt, with the constants of Hoffman & Gelman
        (J. Mach. Learn. Res. 15, 1593 (2014), sec. 3.2: mu = log(10 dt0), gamma = 0.05,
        t0 = 10, kappa = 0.75), driven by the Metropolis probability of each trajectory;
        the final dt is the averaged iterate, kept within :data:`TUNE_RANGE` of the
        starting dt.  The trajectories sample at kT (the configuration moves on) but do
        not advance the step or the time, and are not counted in the acceptance.

        Returns
        -------
        dict
            ``{"dt_start", "dt", "trajectories", "acceptance"}`` (acceptance: mean
            Metropolis probability over the second half of the tuning).
        """
        n_traj = int(n_steps) // self.hmc_length
        dt0 = self.dt
        if n_traj == 0:
            return {"dt_start": dt0, "dt": dt0, "trajectories": 0, "acceptance": None}
        n = self.coordinates.shape[0]
        mu = math.log(10.0 * dt0)
        lo, hi = math.log(dt0 / TUNE_RANGE), math.log(dt0 * TUNE_RANGE)
        h_bar, log_bar = 0.0, math.log(dt0)
        probs = []
        saved_phase = self._phase
        self._phase = "hmc tuning"
        try:
            for k in range(n_traj):
                self._trajectory(
                    _k.TUNE_REFRESH_STREAM + k * n,
                    _k.TUNE_ACCEPT_STREAM + k,
                    _k.TUNE_T1_STREAM + k,
                )
                p = metropolis_probability(self._last_dh, self.kt)
                t = k + 1
                h_bar += ((self.hmc_acceptance - p) - h_bar) / (t + 10.0)
                log_dt = min(max(mu - math.sqrt(t) / 0.05 * h_bar, lo), hi)
                w = t**-0.75
                log_bar = w * log_dt + (1.0 - w) * log_bar
                self.dt = math.exp(log_dt)
                if 2 * k >= n_traj:
                    probs.append(p)
        finally:
            self._phase = saved_phase
        self.dt = math.exp(log_bar)
        return {
            "dt_start": dt0,
            "dt": self.dt,
            "trajectories": n_traj,
            "acceptance": float(np.mean(probs)),
        }

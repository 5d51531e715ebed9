"""Blow-up detection and time-step advice for the explicit cell-model integrators.

Both cell models (:mod:`~interfacelab.models.voronoi_dynamics`,
:mod:`~interfacelab.models.vertex_dynamics`) advance their degrees of freedom (cell
centres, vertices) with explicit integrators: Euler-Maruyama for Brownian dynamics,
r <- r + F dt + sqrt(2 kT dt) xi, and velocity Verlet for MD.  Both are stable only for
dt below ~2 / lambda_max, lambda_max the largest eigenvalue of the Hessian of the energy
(for Verlet, 2 / sqrt(lambda_max)).  Above it the stiffest modes grow by a factor
|1 - lambda dt| per step until the sheet is scrambled: positions are random, the energy
stays at the level of a random (Poisson) tiling, and every value stays finite.
This module holds the thresholds of the per-step checks that stop such a run
(:class:`StepLimits`, :func:`energy_limit`, applied by the integrators of
:mod:`~interfacelab.models.voronoi_dynamics`) and :func:`dt_warning`, the up-front advice.

Per-step checks
---------------
Length unit: the cell size (sqrt of the mean cell area, 1 in simulation units).

* **Displacement.**  Each step, the integrator kernel returns the largest and the
  root-mean-square displacement |dr| of the degrees of freedom (before wrapping into the
  box).  A step is *wild* when the rms exceeds :data:`STEP_RMS_LIMIT` = 0.5 or the
  largest exceeds :data:`STEP_MAX_LIMIT` = 2 cell sizes.  A run stops after
  :data:`WILD_STEPS` = 20 wild steps in a row, or at once when the rms of one step
  exceeds :data:`JUMP_RMS_LIMIT` = 50 cell sizes or a coordinate is not finite.

  Why these numbers.  In a healthy Brownian run a step moves a cell by the thermal kick,
  rms sqrt(4 kT dt) in 2-D (0.014 at the paper's dt = 0.01, kT = 0.005), plus the force
  displacement |F| dt.  Measured at the defaults (kA = 1, p0 = 4, gamma0 = 0.02,
  kT = 0.005, dt = 0.01; L = 6 to 100, after the first 20 steps): rms 0.016-0.020 per
  step and largest 0.045-0.33 (Voronoi), rms 0.016-0.018 and largest 0.046-0.073
  (vertex), 25x and 6x below the limits.  A fresh start from uniform random (Poisson)
  centres is different: near-coincident centres feel forces of 100-1000 in the Voronoi
  model, so the first steps move a few cells by up to 11 cell sizes even at dt = 0.01
  (rms 0.13-0.23), and by tens at dt = 0.1 (rms 1.3-1.6), after which the sheet
  relaxes.  No single-step limit separates that transient from a blow-up, so a run stops
  only on a *persistent* excess.  Longest streak of wild steps, measured from Poisson
  starts: 0 at dt = 0.01 (both models, L = 6-40; 2 at L = 100), 1-2 at dt = 0.1
  (Voronoi, L = 6), 2-18 at dt = 0.15, just below the Voronoi model's limit; a blown-up
  run stays wild (rms 2.5-5 per step) for as long as it runs, and is stopped 20 steps
  after it started.  The jump limit of 50 cell sizes lies above every step of a run that
  recovered (rms <= 10 in the first steps at dt = 0.15, L = 6, where one cell of 36
  dominates) and stops absurd time steps (dt = 1e9 moves cells by ~1e10) in the first
  step.

* **Energy.**  The energy must be finite and E / N below :func:`energy_limit`,
  10 (kA a0^2 + p0^2 + kT + 1): ten times the energy of a cell shrunk to a point, far
  above any sheet (Poisson start ~1.0 per cell, a scrambled Voronoi sheet 1.2-1.5, an
  equilibrated one 0.01-0.03), and reached by vertex networks whose polygons tangled
  (measured 170-195 per cell after one step at dt = 1e9).

A run stopped by a persistent excess was already wild for :data:`WILD_STEPS` steps: the
error records the last step before the streak (``SimulationError.last_good_step``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from interfacelab.errors import InterfacelabError


class SimulationError(InterfacelabError):
    """The integration blew up: cells moved too far, or the energy ran away or is not finite.

    Parameters
    ----------
    message : str
        One line, naming the step and ``--dt``.
    step : int, optional
        The step whose state is bad.
    last_good_step : int, optional
        The last step whose state passed every check: ``step - 1`` for a check that
        trips at once, the step before the streak of wild steps otherwise (see
        :mod:`interfacelab.models.stability`); frames saved after it may show the blow-up.
    """

    def __init__(self, message: str, *, step: int | None = None, last_good_step=None):
        super().__init__(message)
        self.step = step
        self.last_good_step = last_good_step


#: A step is wild when the rms displacement of the degrees of freedom exceeds this (cell sizes).
STEP_RMS_LIMIT = 0.5
#: ... or when one of them moves more than this (cell sizes).
STEP_MAX_LIMIT = 2.0
#: A run stops after this many wild steps in a row.
WILD_STEPS = 20
#: A run stops at once when the rms displacement of one step exceeds this (cell sizes).
JUMP_RMS_LIMIT = 50.0
#: The energy bound is this many times the energy of a cell shrunk to a point.
ENERGY_FACTOR = 10.0


def energy_limit(n_cells: int, ka: float, a0: float, p0: float, kt: float) -> float:
    """Largest total energy a sheet of ``n_cells`` cells may have before a run is stopped.

    ENERGY_FACTOR (kA a0^2 + p0^2 + kT + 1) per cell: kA a0^2 + p0^2 is the energy of a
    cell of zero area and perimeter, kT the thermal energy per cell (equipartition), and
    the 1 keeps the bound away from zero when the stiffnesses vanish.
    """
    per_cell = ka * a0 * a0 + p0 * p0 + max(kt, 0.0) + 1.0
    return ENERGY_FACTOR * per_cell * max(int(n_cells), 1)


@dataclass
class StepLimits:
    """The displacement limits of one run as squared sums the kernels' results compare to.

    Parameters
    ----------
    n : int
        Number of degrees of freedom (cell centres or vertices).
    """

    n: int

    def __post_init__(self) -> None:
        self.max2 = STEP_MAX_LIMIT**2
        self.sum2 = STEP_RMS_LIMIT**2 * self.n
        self.jump_sum2 = JUMP_RMS_LIMIT**2 * self.n

    def describe(self, max_d2: float, sum_d2: float, what: str) -> str:
        """'cells moved 2.9 cell sizes (rms; the farthest 13.2)'."""
        rms = math.sqrt(sum_d2 / max(self.n, 1))
        return f"{what} moved {rms:.3g} cell sizes (rms; the farthest {math.sqrt(max_d2):.3g})"


# ------------------------------------------------------------------ up-front advice

#: lambda_max ~ c0 + c_a kA + c_g gamma_f + c_t kT (1 / time units), per model: the
#: stiffness whose explicit-step limit matches the measured blow-up time steps (see
#: :func:`dt_warning`).
STIFFNESS = {
    "voronoi": {"c0": 9.5, "ka": 1.6, "gamma": 2.0, "kt": 40.0},
    "vertex": {"c0": 35.0, "ka": 4.0, "gamma": 0.0, "kt": 40.0},
}

#: The warning fires above this fraction of the estimated blow-up time step.
SAFE_FRACTION = 0.5


def stiffness(model: str, *, ka: float, gamma0: float, kt: float, tension: str = "single"):
    """Estimated largest stiffness lambda_max (1 / time) of a sheet; see :func:`dt_warning`."""
    c = STIFFNESS[model]
    gamma_f = abs(gamma0) * (2.0 if tension == "cellgpu" else 1.0)
    return c["c0"] + c["ka"] * max(ka, 0.0) + c["gamma"] * gamma_f + c["kt"] * max(kt, 0.0)


def blowup_dt(
    model: str,
    *,
    ka: float = 1.0,
    gamma0: float = 0.02,
    kt: float = 0.005,
    dynamics: str = "brownian",
    tension: str = "single",
) -> float:
    """Estimated time step above which the explicit integrator blows up: 2 / lambda_max
    (Brownian, Euler-Maruyama) or 2 / sqrt(lambda_max) (MD, velocity Verlet)."""
    lam = stiffness(model, ka=ka, gamma0=gamma0, kt=kt, tension=tension)
    return 2.0 / lam if dynamics == "brownian" else 2.0 / math.sqrt(lam)


def dt_warning(
    model: str,
    dt: float,
    *,
    ka: float = 1.0,
    gamma0: float = 0.02,
    kt: float = 0.005,
    p0: float = 4.0,
    dynamics: str = "brownian",
    tension_convention: str = "single",
) -> str | None:
    """A one-line warning when ``dt`` is large for the stiffness, else None.

    The explicit integrators are stable for dt < 2 / lambda_max (Brownian,
    Euler-Maruyama: the factor |1 - lambda dt| of the stiffest mode stays below 1) and
    dt < 2 / sqrt(lambda_max) (MD, velocity Verlet, unit masses), lambda_max the largest
    eigenvalue of the Hessian of E.  The Hessian of a disordered sheet near a T1 has
    isolated near-singular entries (a power iteration on finite-difference Hessian-vector
    products gives 35-220 at the defaults, scattered with the configuration) that do not
    set the limit, so lambda_max is estimated from measured blow-ups instead:

        lambda_max = c0 + c_a kA + c_g gamma_f + c_t kT            (:data:`STIFFNESS`)

    with gamma_f = gamma0 (2 gamma0 with ``tension_convention="cellgpu"``) and, per model,
    (c0, c_a, c_g, c_t) = (9.5, 1.6, 2.0, 40) for the Voronoi model and (35, 4, 0, 40) for
    the vertex model.  Measurement: the smallest dt on a grid at which one of 3 seeds
    (L = 8, Poisson start, 300-400 steps) was stopped by the per-step checks, Brownian
    unless said:

    ======================  ===================  ==================
    parameters              Voronoi: measured /  vertex: measured /
                            2 / lambda_max       2 / lambda_max
    ======================  ===================  ==================
    defaults                0.175 / 0.176        0.05-0.06 / 0.051
    kA = 4                  0.125 / 0.124        0.04 / 0.039
    kA = 0.25               0.2 / 0.197          0.06 / 0.055
    gamma0 = 1              0.15 / 0.150         0.06 / 0.051
    kT = 0.05               0.15 / 0.152         0.05 / 0.049
    p0 = 3.7 or 3.9         0.175 / 0.176        0.05 / 0.051
    MD, defaults            0.6 / 0.59 (sqrt)    0.4 / 0.32 (sqrt)
    MD, kA = 4              0.6 / 0.50 (sqrt)    0.3 / 0.28 (sqrt)
    ======================  ===================  ==================

    (defaults: kA = a0 = 1, p0 = 4, gamma0 = 0.02, kT = 0.005).  One lambda_max explains
    both integrators' limits.  p0 in 3.7-4.0 changed nothing measurable, so it does not
    enter.  The warning fires above :data:`SAFE_FRACTION` = 0.5 of the estimated limit:
    dt > 0.088 (Voronoi) and dt > 0.026 (vertex) at the defaults, against the paper's
    dt = 0.01.

    Parameters
    ----------
    model : {"voronoi", "vertex"}
    dt : float
        Time step (simulation time units).
    ka, gamma0, kt : float
        Area stiffness, heterotypic line tension, temperature.
    p0 : float
        Preferred perimeter (accepted for completeness; it does not change the estimate).
    dynamics : {"brownian", "md"}
    tension_convention : {"single", "cellgpu"}
        Voronoi model: "cellgpu" doubles the line tension in the forces.

    Returns
    -------
    str or None
        One line naming ``--dt``, the estimated blow-up time step and the largest
        advised value; None when dt is at most the advised value.
    """
    if model not in STIFFNESS:
        raise ValueError(f"model must be one of {sorted(STIFFNESS)}; got {model!r}")
    limit = blowup_dt(
        model, ka=ka, gamma0=gamma0, kt=kt, dynamics=dynamics, tension=tension_convention
    )
    advised = SAFE_FRACTION * limit
    if not dt > advised:
        return None
    kind = "Brownian" if dynamics == "brownian" else "MD"
    return (
        f"--dt {dt:g} is large for the stiffness (kA = {ka:g}, gamma0 = {gamma0:g}, "
        f"kT = {kt:g}): {kind} runs of the {model} model blow up from about dt = "
        f"{limit:.2g}; use --dt {advised:.2g} or less"
    )

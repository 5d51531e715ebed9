"""Brownian-bridge toy model of one cell-cell interface.

Paper section "Brownian Bridge Simulations" (sec:BrownianBridgeSimulations) and appendix.

The interface h(y) is a walk in y with one unit step per cell (dy = 1), pinned to
h(0) = h(L) = 0 by the periodic box; the slope s of each step is in local equilibrium
with the per-step surface energy eps(s) at temperature kT (docs/bridge.md):

* ``"harmonic"``: eps(s) = (gamma / 2) s^2 (paper eq. 5),
* ``"cusp"``: eps(s) = c |s| (eq. 10),
* ``"combined"``: eps(s) = c |s| + (gamma / 2) s^2 (eq. 13).

Two methods:

``"exact"``
    Slopes drawn iid and exactly from p(s) ~ exp(-eps(s) / kT) (Gaussian; Laplace;
    sign times a normal truncated to [0, inf)), then pinned: h(y) = S_y - (y / L) S_L
    with S_y the partial sums.  Var h(y) = Var(s) y (L - y) / L exactly.
``"langevin"``
    The paper's Landau relaxation (eq. 9): s is
    a persistent variable that, before each unit step, relaxes for ``relax`` x tau_s
    under ds = -eps'(s) dt + sqrt(2 kT dt) xi (Gamma = 1), in Metropolis-adjusted
    (MALA) inner steps of about ``inner_dt`` x tau_s, so that exp(-eps / kT) is exactly
    stationary at any step; then the bridge drift -h / (L - y) is applied as the exact
    discrete bridge transition h(y+1) = h(y) - h(y) / (L - y) + sqrt((L-y-1)/(L-y)) s(y),
    which lands on h(L) = 0.  For ``relax`` >~ 8 successive slopes are independent and
    the result agrees with ``"exact"``; shorter relaxation correlates them and lowers
    gamma_eff (the table in ``docs/bridge.md``).

See ``docs/bridge.md`` for the derivations, and
:mod:`interfacelab.analysis.bridge_theory` for the exact predictions.
"""

import math
import os
import shutil
from pathlib import Path

import numpy as np

from interfacelab.analysis.bridge_theory import (
    check_bridge_parameters,
    check_length,
    slope_variance,
)
from interfacelab.errors import InputError
from interfacelab.limits import check_memory, free_space, human_bytes
from interfacelab.models import _bridge_kernels as _k
from interfacelab.models import _rng
from interfacelab.parameters import BRIDGE, METHODS, POTENTIALS, check_inner_steps
from interfacelab.validation import require_count, require_integer, require_seed

__all__ = [
    "POTENTIALS",
    "METHODS",
    "check_bridge_size",
    "simulate_bridge",
    "slope_relaxation_time",
]

#: Reduced cusp a = c / sqrt(gamma kT) above which the combined sampler uses Robert's
#: exponential proposal instead of half-normal rejection (measured crossover ~0.22-0.3
#: on one core; see benchmarks/bench_bridge.py).
ROBERT_FROM_A = 0.25

_MAX_INDEX = 2**63 - 1

#: Peak memory of ``simulate bridge`` per unit step (bytes): the (S, L) profiles, the
#: (S L, 2) points of the interfaces file, the temporaries made while writing it and the
#: file's image, built in memory (measured: 43 B per step above the baseline, 2e7 steps).
MEMORY_PER_STEP = 48
#: Memory per sample (one frame: offsets, frame, interface, period, time, label).
MEMORY_PER_SAMPLE = 64
#: Size of the written file per unit step (bytes; gzip gains little on random profiles:
#: measured 10.5 B per step, 2e7 steps) and per sample.
FILE_PER_STEP = 11
FILE_PER_SAMPLE = 56


def slope_relaxation_time(
    potential: str, *, kt: float, gamma: float = 0.0, cusp: float = 0.0
) -> float:
    """Relaxation time of the slope under the Landau dynamics, tau_s = Var(s) / kT.

    For the harmonic potential (an Ornstein-Uhlenbeck process ds = -gamma s dt +
    sqrt(2 kT dt) xi, Gamma = 1) this is exactly 1 / gamma, the autocorrelation time;
    for the cusp and combined potentials it is the same ratio, used as the unit of
    the ``relax`` and ``inner_dt`` options of :func:`simulate_bridge`.

    Parameters
    ----------
    potential : {"harmonic", "cusp", "combined"}
    kt : float
        Temperature kT (energy), > 0.
    gamma, cusp : float, optional
        Coefficients of eps(s) (paper eq. 13); see
        :func:`simulate_bridge`.

    Returns
    -------
    float
        tau_s in units of the relaxation "time" (1 / (Gamma x energy)).
    """
    return slope_variance(potential, kt=kt, gamma=gamma, cusp=cusp, method="closed") / float(kt)


def simulate_bridge(
    potential: str,
    *,
    kt: float,
    gamma: float = 0.0,
    cusp: float = 0.0,
    length: int,
    samples: int,
    method: str = "exact",
    seed: int = 0,
    first_sample: int = 0,
    relax: float = 8.0,
    inner_dt: float = 0.05,
) -> np.ndarray:
    """Sample Brownian-bridge interfaces h(y) with a harmonic, cusp or combined surface energy.

    Parameters
    ----------
    potential : {"harmonic", "cusp", "combined"}
        Per-step surface energy eps(s) = (gamma/2) s^2, c |s|, or c |s| + (gamma/2) s^2
        (paper eqs. 5, 10, 13).
    kt : float
        Temperature kT (energy), > 0.
    gamma : float, optional
        Harmonic coefficient (energy per length); > 0 for harmonic and combined, 0 for cusp.
    cusp : float, optional
        Cusp coefficient c (energy); > 0 for cusp and combined, 0 for harmonic.
    length : int
        Number of unit steps L >= 2 (cells along the interface, the period).
    samples : int
        Number of independent interfaces S >= 1.
    method : {"exact", "langevin"}, optional
        ``"exact"`` (default): iid equilibrium slopes, pinned walk.  ``"langevin"``: the
        paper's relaxation dynamics (eq. 9) with
        MALA inner steps and the exact discrete bridge transition; see the module docstring.
    seed : int, optional
        Seed in [0, 2**64).  Sample ``i`` uses its own xoshiro256** stream derived from
        ``(seed, i)`` by SplitMix64.
    first_sample : int, optional
        Index of the first sample returned (to split one run into chunks), >= 0.
    relax : float, optional
        Langevin only: relaxation time before each unit step (and before y = 0, from
        s = 0), in units of tau_s = Var(s) / kT (:func:`slope_relaxation_time`); > 0.
    inner_dt : float, optional
        Langevin only: inner MALA step in units of tau_s, > 0.  The number of inner steps
        per unit step is n = max(1, round(relax / inner_dt)) and the step is
        relax x tau_s / n, so the relaxation time is exactly ``relax`` x tau_s.

    Returns
    -------
    (samples, length) ndarray of float64
        h(y) at y = 0, 1, ..., L-1 of samples first_sample ... first_sample+samples-1
        (length units: cells).  h(0) = 0, and h(L) = 0 is implied: the stored interface
        is periodic with period L.

    Raises
    ------
    InputError
        For a bad option, naming it.

    Notes
    -----
    Results are reproducible bit for bit: they do not depend on the number of threads
    nor on how samples are split between calls, e.g. ``samples=10`` equals the
    concatenation of ``samples=4, first_sample=0`` and ``samples=6, first_sample=4``.

    With the exact method Var h(y) = Var(s) y (L - y) / L (cf. paper
    eq. 25), so gamma_eff = kT L / (3 <Var>) =
    2 kT / Var(s) x L^2 / (L^2 - 1): 2 gamma for harmonic, c^2 / kT for cusp
    (eq. 12), and for combined a value above the paper's
    approximation c^2 / kT + 2 gamma (eq. 14); see
    :func:`interfacelab.analysis.bridge_theory.predict_gamma_eff`.

    Examples
    --------
    >>> h = simulate_bridge("harmonic", kt=0.01, gamma=0.02, length=64, samples=1000, seed=1)
    >>> h.shape
    (1000, 64)
    >>> bool((h[:, 0] == 0).all())
    True
    """
    potential, kt, gamma, cusp = check_bridge_parameters(potential, kt, gamma, cusp)
    length = check_length(length)
    samples = require_integer("samples", samples, 1)
    method = BRIDGE["method"].check(method)
    seed = require_integer("seed", seed, 0, 2**64 - 1)
    first_sample = require_integer("first_sample", first_sample, 0, _MAX_INDEX - samples)
    relax = BRIDGE["relax"].check(relax)
    inner_dt = BRIDGE["inner_dt"].check(inner_dt)
    check_memory(8.0 * samples * length, f"`samples` {samples} x `length` {length}", "samples")

    out = np.empty((samples, length), dtype=np.float64)
    seed_u = np.uint64(seed)
    if method == "exact":
        _simulate_exact(out, potential, kt, gamma, cusp, seed_u, first_sample)
    else:
        n_inner = check_inner_steps(relax, inner_dt)
        tau = slope_relaxation_time(potential, kt=kt, gamma=gamma, cusp=cusp)
        dt = relax * tau / n_inner
        _k._bridge_langevin(
            out, seed_u, first_sample, kt, gamma, cusp, dt, n_inner, *_rng.ZIG_NORMAL
        )
    return out


def _simulate_exact(out, potential, kt, gamma, cusp, seed_u, first_sample):
    """Dispatch the exact pinned-walk kernel for ``potential`` (parameters already valid)."""
    if potential == "harmonic":
        sigma = math.sqrt(kt / gamma)
        _k._bridge_exact_harmonic(out, seed_u, first_sample, sigma, *_rng.ZIG_NORMAL)
    elif potential == "cusp":
        _k._bridge_exact_cusp(out, seed_u, first_sample, kt / cusp, *_rng.ZIG_EXP)
    else:
        sigma = math.sqrt(kt / gamma)
        a = cusp / math.sqrt(gamma * kt)
        alpha = 0.5 * (a + math.sqrt(a * a + 4.0))
        _k._bridge_exact_combined(
            out,
            seed_u,
            first_sample,
            sigma,
            a,
            alpha,
            a >= ROBERT_FROM_A,
            *_rng.ZIG_NORMAL,
            *_rng.ZIG_EXP,
        )


def check_bridge_size(seed, samples, length, output=None) -> tuple[int, int, int]:
    """Check ``--seed``, ``--samples`` and ``--length`` of ``simulate bridge`` before any work.

    Parameters
    ----------
    seed, samples, length : int
        The options; seed in 0..2**63 - 1, samples >= 1, length >= 2.
    output : path, optional
        The file to be written; if given, its disk (and ``ulimit -f``) must hold the
        estimated file size.

    Returns
    -------
    (int, int, int)
        ``seed, samples, length``.

    Raises
    ------
    InputError
        Naming the option and the limit: a value out of range, samples x length needing
        more memory than this command may use (:func:`interfacelab.limits.check_memory`,
        :data:`MEMORY_PER_STEP` bytes per step), or a file larger than the free space.
    """
    seed = require_seed(seed)
    samples = require_count("samples", samples, low=1)
    length = require_count("length", length, low=2)
    steps = samples * length
    what = f"--samples {samples} x --length {length} ({steps:.3g} steps)"
    try:
        check_memory(steps * MEMORY_PER_STEP + samples * MEMORY_PER_SAMPLE, what)
    except InputError as e:
        raise InputError(f"{e}; lower --samples or --length", option="samples") from None
    if output is not None and _writable_folder(output):  # else the writer says why not
        need = steps * FILE_PER_STEP + samples * FILE_PER_SAMPLE
        free = free_space(output)
        if need > free:
            raise InputError(
                f"{output}: {what} would write about {human_bytes(need)}, more than the "
                f"{human_bytes(free)} free there; lower --samples or --length",
                option="samples",
            )
    return seed, samples, length


def _writable_folder(output) -> bool:
    """Whether the nearest existing folder of ``output`` may be written in: a folder, with
    write permission, on a file system with a size (not /proc or /sys)."""
    folder = Path(output).absolute().parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    try:
        sized = shutil.disk_usage(folder).total > 0
    except OSError:
        return False
    return sized and folder.is_dir() and os.access(folder, os.W_OK)

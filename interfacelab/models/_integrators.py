"""Numba kernels of the time integrators for cell-centre models (no validation, no I/O).

Random numbers are counter based (:mod:`interfacelab.models._rng`): every draw comes from
an xoshiro256** stream ``(seed, index)`` fixed by the run's seed and a 64-bit stream
index, so a run is reproducible for a seed whatever the number of threads, and resuming at
step ``n`` needs no generator state beyond ``n`` itself.

Brownian noise is drawn in blocks of :data:`NOISE_BLOCK` points: block ``b`` holds points
``b * NOISE_BLOCK`` .. ``min((b + 1) * NOISE_BLOCK, N) - 1``, and its noise at step ``n``
comes from stream ``n * ceil(N / NOISE_BLOCK) + b``, the points in index order, x before y
(:func:`block_stream`).  One stream per block rather than per point saves the seeding (six
SplitMix64 rounds, ~30 ns) of all but one point in 64; the blocks are fixed by ``N``
alone, not by the threads, so the thread count still does not change a single bit.

Stream indices, per seed (disjoint regions of the 2**64 indices):

=============================  ==========================================================
``[0, 2**60)``                 Brownian noise, ``step * ceil(N / NOISE_BLOCK) + block``
                               (:data:`BROWNIAN_STREAM` = 0; below 2**60 for any run
                               whose ``step * N`` is)
``[2**60, 2**60 + 2**59)``     hybrid Monte Carlo, vertex model: reversible T1 moves after
                               the run's trajectories (``2**60 + step``) and the tuning
                               trajectories (from ``2**60 + 2**58``)
``[2**60 + 2**59, 2**61)``     hybrid Monte Carlo: momentum refreshes of the step-size
                               tuning (``interfacelab.models._hmc_kernels``)
``[2**61, 2**62)``             hybrid Monte Carlo: momentum refreshes of the run
``2**62``                      Maxwell-Boltzmann initial velocities of molecular dynamics
                               (:data:`MAXWELL_STREAM`, one stream for all points)
``2**62 + 1`` and above        hybrid Monte Carlo: Metropolis uniforms (run, then tuning
                               from ``2**62 + 2**60``)
=============================  ==========================================================

A new use of random numbers takes a region of its own in this table.  (The initial
positions and the pre-roughened interfaces of ``--initial-roughness`` come from NumPy
generators seeded by the run's seed, outside this index space.)
"""

import math

import numpy as np
from numba import njit, prange

from interfacelab.models._rng import _normal, _seed_stream


@njit(cache=True, inline="always")
def _wrap(x, box):
    """x into [0, box)."""
    x = x - box * math.floor(x / box)
    if x >= box:  # x just below 0 can round up to box
        x -= box
    return x


@njit(cache=True, inline="always")
def _wrap_near(x, box):
    """:func:`_wrap` for a point that moved by less than a box, without the division.

    For x in [-box, 2 box) floor(x / box) is -1, 0 or 1, so one conditional shift gives
    the same bits (the shift is exact where the product box * floor is); other x go
    through :func:`_wrap`.
    """
    if x < 0.0:
        if x < -box:
            return _wrap(x, box)
        x += box
        if x >= box:  # x just below 0 rounds up to box
            x -= box
    elif x >= box:
        if x >= box + box:
            return _wrap(x, box)
        x -= box
    return x


#: Points per Brownian noise block (one random stream per block and step).  Part of the
#: definition of a run's noise: changing it changes every Brownian trajectory.
NOISE_BLOCK = 64

#: First stream index of the Brownian noise (see the table in the module docstring).
BROWNIAN_STREAM = 0

#: Stream index of the Maxwell-Boltzmann initial velocities.
MAXWELL_STREAM = 2**62


def noise_blocks(n: int) -> int:
    """Number of Brownian noise blocks of ``n`` points, ``ceil(n / NOISE_BLOCK)``."""
    return -(-int(n) // NOISE_BLOCK)


def block_stream(n: int, step: int, block: int) -> int:
    """Stream index of the Brownian noise of ``block`` at ``step`` for ``n`` points."""
    return BROWNIAN_STREAM + int(step) * noise_blocks(n) + int(block)


@njit(cache=True)
def _brownian_block(positions, forces, box, dt, noise, seed, stream, st, lo, hi, kn, wn, fn):
    """Points lo..hi-1 of :func:`_brownian_move`, noise from ``stream`` (state ``st``).

    Returns the block's (bad points, largest |dr|^2, summed |dr|^2).
    """
    if noise > 0.0:
        _seed_stream(seed, stream, st)
    bad = 0
    max_d2 = 0.0
    sum_d2 = 0.0
    for i in range(lo, hi):
        dx = dt * forces[i, 0]
        dy = dt * forces[i, 1]
        if noise > 0.0:
            dx += noise * _normal(st, kn, wn, fn)
            dy += noise * _normal(st, kn, wn, fn)
        x = positions[i, 0] + dx
        y = positions[i, 1] + dy
        if not (math.isfinite(x) and math.isfinite(y)):
            bad += 1
            continue
        d2 = dx * dx + dy * dy
        max_d2 = max(max_d2, d2)
        sum_d2 += d2
        positions[i, 0] = _wrap_near(x, box)
        positions[i, 1] = _wrap_near(y, box)
    return bad, max_d2, sum_d2


@njit(cache=True, parallel=True)
def _brownian_move(positions, forces, box, dt, noise, seed, step, states, kn, wn, fn, stats):
    """Overdamped step r += F dt + noise * xi, xi unit Gaussian (noise = sqrt(2 kT dt), mu = 1).

    Paper eq. 2 as cellGPU integrates it (Euler-Maruyama, unit mobility).  ``positions`` and
    ``forces`` are (N, 2) float64; ``states`` is a uint64 work array with at least
    ``ceil(N / NOISE_BLOCK)`` rows of 4 (one per noise block; an (N, 4) array will do).
    The noise of block b comes from stream ``step * ceil(N / NOISE_BLOCK) + b`` (module
    docstring); blocks run in parallel, the points of a block in order.

    ``stats`` (5,) float64: on return stats[0] is the number of points whose new
    coordinates are NaN or infinite (left unchanged), stats[1] and stats[2] the largest
    and the summed squared displacement |dr|^2 of the step (before wrapping); stats[3]
    and stats[4] are the limits of those two (set by the caller, for the blow-up checks
    of :mod:`interfacelab.models.stability`).  Returns True when no point is bad and
    neither limit is exceeded.
    """
    n = positions.shape[0]
    n_blocks = (n + NOISE_BLOCK - 1) // NOISE_BLOCK
    base = np.uint64(BROWNIAN_STREAM) + np.uint64(step) * np.uint64(n_blocks)
    bad = 0
    max_d2 = 0.0
    sum_d2 = 0.0
    for b in prange(n_blocks):
        lo = b * NOISE_BLOCK
        bad_b, max_b, sum_b = _brownian_block(
            positions,
            forces,
            box,
            dt,
            noise,
            seed,
            base + np.uint64(b),
            states[b],
            lo,
            min(lo + NOISE_BLOCK, n),
            kn,
            wn,
            fn,
        )
        bad += bad_b
        max_d2 = max(max_d2, max_b)
        sum_d2 += sum_b
    stats[0] = bad
    stats[1] = max_d2
    stats[2] = sum_d2
    return bad == 0 and max_d2 <= stats[3] and sum_d2 <= stats[4]


@njit(cache=True)
def _fill_block_noise(seed, step, out, kn, wn, fn):
    """The unit Gaussians xi of one Brownian step: ``out`` (N, 2) float64, filled exactly
    as :func:`_brownian_move` draws them (for tests and benchmarks)."""
    n = out.shape[0]
    n_blocks = (n + NOISE_BLOCK - 1) // NOISE_BLOCK
    base = np.uint64(BROWNIAN_STREAM) + np.uint64(step) * np.uint64(n_blocks)
    st = np.empty(4, dtype=np.uint64)
    for b in range(n_blocks):
        _seed_stream(seed, base + np.uint64(b), st)
        for i in range(b * NOISE_BLOCK, min((b + 1) * NOISE_BLOCK, n)):
            out[i, 0] = _normal(st, kn, wn, fn)
            out[i, 1] = _normal(st, kn, wn, fn)


@njit(cache=True, parallel=True)
def _drift(positions, velocities, box, dt, stats):
    """r += v dt, wrapped; ``stats`` and the result as for :func:`_brownian_move`."""
    n = positions.shape[0]
    bad = 0
    max_d2 = 0.0
    sum_d2 = 0.0
    for i in prange(n):
        dx = dt * velocities[i, 0]
        dy = dt * velocities[i, 1]
        x = positions[i, 0] + dx
        y = positions[i, 1] + dy
        if not (math.isfinite(x) and math.isfinite(y)):
            bad += 1
            continue
        d2 = dx * dx + dy * dy
        max_d2 = max(max_d2, d2)
        sum_d2 += d2
        positions[i, 0] = _wrap_near(x, box)
        positions[i, 1] = _wrap_near(y, box)
    stats[0] = bad
    stats[1] = max_d2
    stats[2] = sum_d2
    return bad == 0 and max_d2 <= stats[3] and sum_d2 <= stats[4]


@njit(cache=True)
def _maxwell_velocities(velocities, kt, seed, stream, states, kn, wn, fn):
    """Maxwell-Boltzmann velocities at kT (unit mass), zero total momentum."""
    n = velocities.shape[0]
    sd = math.sqrt(kt)
    st = states[0]
    _seed_stream(seed, np.uint64(stream), st)
    for i in range(n):
        velocities[i, 0] = sd * _normal(st, kn, wn, fn)
        velocities[i, 1] = sd * _normal(st, kn, wn, fn)
    mx = 0.0
    my = 0.0
    for i in range(n):
        mx += velocities[i, 0]
        my += velocities[i, 1]
    mx /= n
    my /= n
    for i in range(n):
        velocities[i, 0] -= mx
        velocities[i, 1] -= my

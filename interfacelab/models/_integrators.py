"""Numba kernels of the time integrators for cell-centre models (no validation, no I/O).

Random numbers are counter based: the noise of cell ``i`` at step ``n`` comes from the
xoshiro256** stream ``(seed, n * N + i)`` (:mod:`interfacelab.models._rng`), so a run is
reproducible for a seed whatever the number of threads, and resuming at step ``n``
needs no generator state beyond ``n`` itself.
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


@njit(cache=True, parallel=True)
def _brownian_move(positions, forces, box, dt, noise, seed, step, states, kn, wn, fn, stats):
    """Overdamped step r += F dt + noise * xi, xi unit Gaussian (noise = sqrt(2 kT dt), mu = 1).

    ``stats`` (5,) float64: on return stats[0] is the number of points whose new
    coordinates are NaN or infinite (left unchanged), stats[1] and stats[2] the largest
    and the summed squared displacement |dr|^2 of the step (before wrapping); stats[3]
    and stats[4] are the limits of those two (set by the caller, for the blow-up checks
    of :mod:`interfacelab.models.stability`).  Returns True when no point is bad and
    neither limit is exceeded.
    """
    n = positions.shape[0]
    base = np.uint64(step) * np.uint64(n)
    bad = 0
    max_d2 = 0.0
    sum_d2 = 0.0
    for i in prange(n):
        st = states[i]
        dx = dt * forces[i, 0]
        dy = dt * forces[i, 1]
        if noise > 0.0:
            _seed_stream(seed, base + np.uint64(i), st)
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
        positions[i, 0] = _wrap(x, box)
        positions[i, 1] = _wrap(y, box)
    stats[0] = bad
    stats[1] = max_d2
    stats[2] = sum_d2
    return bad == 0 and max_d2 <= stats[3] and sum_d2 <= stats[4]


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
        positions[i, 0] = _wrap(x, box)
        positions[i, 1] = _wrap(y, box)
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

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
def _brownian_move(positions, forces, box, dt, noise, seed, step, states, kn, wn, fn):
    """Overdamped step r += F dt + noise * xi, xi unit Gaussian (noise = sqrt(2 kT dt), mu = 1).

    Returns False if a coordinate became NaN or infinite.
    """
    n = positions.shape[0]
    base = np.uint64(step) * np.uint64(n)
    bad = 0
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
        positions[i, 0] = _wrap(x, box)
        positions[i, 1] = _wrap(y, box)
    return bad == 0


@njit(cache=True, parallel=True)
def _drift(positions, velocities, box, dt):
    """r += v dt, wrapped; returns False on a non-finite coordinate."""
    n = positions.shape[0]
    bad = 0
    for i in prange(n):
        x = positions[i, 0] + dt * velocities[i, 0]
        y = positions[i, 1] + dt * velocities[i, 1]
        if not (math.isfinite(x) and math.isfinite(y)):
            bad += 1
            continue
        positions[i, 0] = _wrap(x, box)
        positions[i, 1] = _wrap(y, box)
    return bad == 0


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

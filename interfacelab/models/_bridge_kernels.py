"""Numba kernels of the Brownian-bridge model (no validation, no I/O).

Every kernel fills ``out`` (S, L) in place: row ``i`` is sample ``first + i``, drawn
from its own xoshiro256** stream seeded by ``(seed, first + i)``, so results do not
depend on the number of threads or on how samples are split between calls.  Column
``y`` holds h(y) for y = 0 ... L-1; h(0) = 0 and h(L) = 0 (not stored).

Slopes are drawn in units where the potential's natural scale is 1 and then scaled:

* harmonic: s = sigma z, z standard normal, sigma = sqrt(kT / gamma);
* cusp: s = b * (+-E), E standard exponential, b = kT / c;
* combined: s = +-sigma t with t = z - a, z a standard normal truncated to z >= a,
  sigma = sqrt(kT / gamma), a = c / sqrt(gamma kT).

The public wrapper is :func:`interfacelab.models.bridge.simulate_bridge`.
"""

import math

import numpy as np
from numba import njit, prange

from interfacelab.models._rng import (
    _exponential_and_sign,
    _laplace,
    _normal,
    _seed_stream,
    _uniform_co,
    _uniform_oc,
)

# ---------------------------------------------------------------------------- slope samplers


@njit(cache=True, inline="always")
def _truncated_normal_halfnormal(state, a, kn, wn, fn):
    """Signed t = +-(z - a), z ~ N(0, 1) | z >= a, by half-normal rejection (good for small a).

    A signed normal z is kept when |z| >= a; its sign is independent of |z| and gives
    the sign of t.  Acceptance probability erfc(a / sqrt 2).
    """
    while True:
        z = _normal(state, kn, wn, fn)
        if z >= a:
            return z - a
        if z <= -a:
            return z + a


@njit(cache=True, inline="always")
def _truncated_normal_robert(state, a, alpha, ke, we, fe):
    """Signed t = +-(z - a), z ~ N(0, 1) | z >= a, by Robert's (1995) rejection.

    Proposal z = a + E / alpha (E standard exponential), accepted with probability
    exp(-(z - alpha)^2 / 2); alpha = (a + sqrt(a^2 + 4)) / 2 maximises the acceptance
    rate (0.76 at a = 0, -> 1 as a grows).  A squeeze 1 - d^2/2 <= exp(-d^2/2) skips
    most exponentials.  The sign comes with the exponential draw.
    """
    while True:
        e, sign = _exponential_and_sign(state, ke, we, fe)
        t = e / alpha
        d = a + t - alpha
        half_d2 = 0.5 * d * d
        u = _uniform_co(state)
        if u < 1.0 - half_d2 or u < math.exp(-half_d2):
            return sign * t


# ---------------------------------------------------------------------------- exact kernels


@njit(cache=True, inline="always")
def _pin_row(row, total):
    """h(y) = S_y - (y / L) S_L in place, for a row holding the partial sums S_y."""
    length = row.shape[0]
    slope = total / length
    for y in range(length):
        row[y] -= y * slope


@njit(cache=True, parallel=True)
def _bridge_exact_harmonic(out, seed, first, sigma, kn, wn, fn):
    """Pinned walk of Gaussian slopes N(0, sigma^2)."""
    n_samples, length = out.shape
    for i in prange(n_samples):
        state = np.empty(4, dtype=np.uint64)
        _seed_stream(seed, first + i, state)
        row = out[i]
        acc = 0.0
        for y in range(length):
            row[y] = acc
            acc += sigma * _normal(state, kn, wn, fn)
        _pin_row(row, acc)


@njit(cache=True, parallel=True)
def _bridge_exact_cusp(out, seed, first, scale, ke, we, fe):
    """Pinned walk of Laplace slopes with scale ``scale`` = kT / c."""
    n_samples, length = out.shape
    for i in prange(n_samples):
        state = np.empty(4, dtype=np.uint64)
        _seed_stream(seed, first + i, state)
        row = out[i]
        acc = 0.0
        for y in range(length):
            row[y] = acc
            acc += scale * _laplace(state, ke, we, fe)
        _pin_row(row, acc)


@njit(cache=True, parallel=True)
def _bridge_exact_combined(out, seed, first, sigma, a, alpha, use_robert, kn, wn, fn, ke, we, fe):
    """Pinned walk of slopes with density ~ exp(-(c|s| + gamma s^2 / 2) / kT).

    |s| / sigma is a standard normal truncated to [a, inf) minus a; ``use_robert``
    picks Robert's sampler (large a) over half-normal rejection (small a).
    """
    n_samples, length = out.shape
    for i in prange(n_samples):
        state = np.empty(4, dtype=np.uint64)
        _seed_stream(seed, first + i, state)
        row = out[i]
        acc = 0.0
        if use_robert:
            for y in range(length):
                row[y] = acc
                acc += sigma * _truncated_normal_robert(state, a, alpha, ke, we, fe)
        else:
            for y in range(length):
                row[y] = acc
                acc += sigma * _truncated_normal_halfnormal(state, a, kn, wn, fn)
        _pin_row(row, acc)


# ---------------------------------------------------------------------------- Langevin kernel


@njit(cache=True, inline="always")
def _energy_over_kt(s, cusp, gamma, inv_kt):
    return (cusp * abs(s) + 0.5 * gamma * s * s) * inv_kt


@njit(cache=True, inline="always")
def _force(s, cusp, gamma):
    """-eps'(s); the cusp's subgradient at s = 0 is taken as 0 (a null set)."""
    if s > 0.0:
        return -cusp - gamma * s
    if s < 0.0:
        return cusp - gamma * s
    return 0.0


@njit(cache=True, inline="always")
def _mala_relax(state, s, n_inner, dt, cusp, gamma, kt, kn, wn, fn):
    """``n_inner`` Metropolis-adjusted Langevin steps of ds = -eps'(s) dt + sqrt(2 kT dt) xi.

    Proposal s' = s + F(s) dt + sqrt(2 kT dt) xi, accepted with probability
    min(1, pi(s') q(s | s') / (pi(s) q(s' | s))), pi ~ exp(-eps / kT), q the Gaussian
    proposal density; pi is then exactly stationary for any dt.
    """
    inv_kt = 1.0 / kt
    noise = math.sqrt(2.0 * kt * dt)
    inv_4ktdt = 1.0 / (4.0 * kt * dt)
    e_s = _energy_over_kt(s, cusp, gamma, inv_kt)
    f_s = _force(s, cusp, gamma)
    for _ in range(n_inner):
        kick = noise * _normal(state, kn, wn, fn)
        sp = s + f_s * dt + kick
        e_p = _energy_over_kt(sp, cusp, gamma, inv_kt)
        f_p = _force(sp, cusp, gamma)
        back = s - sp - f_p * dt
        log_alpha = (e_s - e_p) - (back * back - kick * kick) * inv_4ktdt
        if log_alpha >= 0.0 or math.log(_uniform_oc(state)) < log_alpha:
            s = sp
            e_s = e_p
            f_s = f_p
    return s


@njit(cache=True, parallel=True)
def _bridge_langevin(out, seed, first, kt, gamma, cusp, dt, n_inner, kn, wn, fn):
    """Landau-relaxation bridge (paper eq. 9).

    The slope s starts at 0 and, before each unit step y -> y + 1, relaxes for
    ``n_inner`` MALA steps of length ``dt``; then the exact discrete bridge transition
    h(y+1) = h(y) - h(y) / (L - y) + sqrt((L - y - 1) / (L - y)) s.
    """
    n_samples, length = out.shape
    for i in prange(n_samples):
        state = np.empty(4, dtype=np.uint64)
        _seed_stream(seed, first + i, state)
        row = out[i]
        s = 0.0
        h = 0.0
        for y in range(length):
            row[y] = h
            s = _mala_relax(state, s, n_inner, dt, cusp, gamma, kt, kn, wn, fn)
            remaining = length - y
            h = h - h / remaining + math.sqrt((remaining - 1.0) / remaining) * s

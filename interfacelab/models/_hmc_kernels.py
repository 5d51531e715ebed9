"""Numba kernels of generalised hybrid Monte Carlo (no validation, no I/O).

Random numbers are counter based (:mod:`interfacelab.models._rng`): the refresh of point
``i`` before the trajectory that starts at step ``s`` draws from stream
``REFRESH_STREAM + s * n + i``, its Metropolis test from ``ACCEPT_STREAM + s``; the
trajectories of the step-size tuning use ``TUNE_REFRESH_STREAM + k * n + i`` and
``TUNE_ACCEPT_STREAM + k`` for tuning trajectory ``k``; the persistent uniform starts from
``PERSIST_STREAM``; the vertex model's reversible T1 moves after a trajectory draw from
``T1_STREAM + s`` (``TUNE_T1_STREAM + k`` in tuning).  These regions lie above every
index the Brownian noise reaches (``step * n + i`` < 2**60 for any run that fits in memory)
and apart from the Maxwell draw of the initial velocities (stream 2**62).
"""

import numpy as np
from numba import njit, prange

from interfacelab.models._rng import _normal, _seed_stream, _uniform_co

#: First stream of the momentum refreshes of the run's trajectories.
REFRESH_STREAM = 2**61
#: First stream of the momentum refreshes of the tuning trajectories.
TUNE_REFRESH_STREAM = 2**60 + 2**59
#: Stream of the Metropolis uniform of the run's trajectory starting at step s: this + s.
ACCEPT_STREAM = 2**62 + 1
#: Stream of the Metropolis uniform of tuning trajectory k: this + k.
TUNE_ACCEPT_STREAM = 2**62 + 2**60
#: Stream of the starting value of the persistent Metropolis uniform.
PERSIST_STREAM = 2**62 + 2**61
#: Stream of the reversible T1 moves (vertex model) after the run's trajectory starting
#: at step s: this + s.
T1_STREAM = 2**60
#: Stream of the reversible T1 moves after tuning trajectory k: this + k.
TUNE_T1_STREAM = 2**60 + 2**58


@njit(cache=True, parallel=True)
def _refresh_momenta(velocities, keep, noise, seed, base, states, kn, wn, fn):
    """v <- keep * v + noise * xi for every point, xi unit Gaussian from stream base + i."""
    n = velocities.shape[0]
    for i in prange(n):
        st = states[i]
        _seed_stream(seed, np.uint64(base) + np.uint64(i), st)
        velocities[i, 0] = keep * velocities[i, 0] + noise * _normal(st, kn, wn, fn)
        velocities[i, 1] = keep * velocities[i, 1] + noise * _normal(st, kn, wn, fn)


@njit(cache=True)
def _uniform_draw(seed, index, state):
    """One uniform number in [0, 1) from stream ``index``."""
    _seed_stream(seed, np.uint64(index), state)
    return _uniform_co(state)

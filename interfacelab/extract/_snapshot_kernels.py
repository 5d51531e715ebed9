"""Numba kernels for tracing interfaces in Voronoi snapshots (no validation, no I/O).

The public wrapper is :func:`interfacelab.extract.snapshots.trace_voronoi_interfaces`.
"""

import numpy as np
from numba import njit

#: ``_walk_loops`` status: every node on a loop was reached from its predecessor.
WALK_OK = 0


@njit(cache=True)
def _walk_loops(nxt):
    """Decompose the successor map ``nxt`` into its cycles.

    Parameters
    ----------
    nxt : (T,) int64
        ``nxt[u]`` is the node after ``u`` (a triangle index), or -1 if ``u`` is on no loop.
        On a valid input every node with a successor is also the successor of exactly one
        node, so the nodes with ``nxt >= 0`` split into disjoint cycles.

    Returns
    -------
    order : (K,) int64
        The nodes of all loops, loop after loop, each in walking order; a loop starts at its
        lowest node index and loops are ordered by that index (deterministic).
    starts : (n_loops + 1,) int64
        Loop ``i`` is ``order[starts[i]:starts[i + 1]]``.
    status : int
        ``WALK_OK``, or ``-(u + 1)`` for the first node ``u`` whose walk did not close on
        itself (it ran into a node without a successor, or into another loop).
    """
    n = nxt.shape[0]
    seen = np.zeros(n, dtype=np.bool_)
    order = np.empty(n, dtype=np.int64)
    starts = np.empty(n + 1, dtype=np.int64)
    k = 0
    n_loops = 0
    for s in range(n):
        if nxt[s] < 0 or seen[s]:
            continue
        starts[n_loops] = k
        n_loops += 1
        v = s
        while True:
            seen[v] = True
            order[k] = v
            k += 1
            v = nxt[v]
            if v < 0:
                return order[:k], starts[: n_loops + 1], -(s + 1)
            if seen[v]:
                break
        if v != s:
            return order[:k], starts[: n_loops + 1], -(s + 1)
    starts[n_loops] = k
    return order[:k], starts[: n_loops + 1], WALK_OK

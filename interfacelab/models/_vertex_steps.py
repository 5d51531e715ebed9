"""Numba driver of the vertex model's Brownian steps: many steps in one compiled call.

One Brownian step of :class:`~interfacelab.models.vertex_dynamics.VertexSimulation` is
three kernels: the move (:func:`~interfacelab.models._integrators._brownian_move`), the
T1 transitions of the edges it made short
(:func:`~interfacelab.models._t1_kernels._apply_t1s`) and the forces at the new vertices
(:func:`~interfacelab.models._vertex_kernels._vertex_compute`).  Driven from Python, each
step pays about 10 us of dispatch for some 45 arguments and the T1 wrapper's checks:
6-7 ns per cell-step at N = 1600, a tenth of the step.  :func:`_brownian_steps` runs the
same three kernels, in the same order and on the same arrays, for up to ``n_steps``
steps, so its results are those of the Python loop bit for bit (tested).  Its T1 scan
also looks only at the vertices that had an edge shorter than the threshold plus twice
the step's largest displacement at the last forces (the same edges, found 2-3x faster).

It stops early, with the state described by its ``reason``, where the Python side has
work the kernels cannot do: a move that is not calm (a blow-up check, which may raise),
a cell that needs a wider ``cell_vertices`` array, or an energy above the bound.
"""

from __future__ import annotations

import math

from numba import njit

from interfacelab.models._integrators import _brownian_move
from interfacelab.models._t1_kernels import STATUS_WIDEN, _apply_t1s
from interfacelab.models._vertex_kernels import _vertex_compute

#: Rounding allowance of the T1 scan's bound, in units of the box: an edge's length moves
#: by at most the displacements of its ends, up to a few ulps of the coordinates.
SKIP_MARGIN = 1e-9

#: All ``n_steps`` steps were done.
REASON_DONE = 0
#: The move of the next step was done and was not calm; its T1s and forces were not.
REASON_MOVE = 1
#: The next step's T1s stopped for a wider ``cell_vertices`` (STATUS_WIDEN); its forces
#: were not computed, ``touched`` holds the vertices its T1s moved so far.
REASON_WIDEN = 2
#: The next step is complete but its energy is not finite or is above the bound.
REASON_ENERGY = 3


@njit(cache=True)
def _brownian_steps(
    n_steps,
    vertices,
    vertex_vertices,
    vertex_cells,
    cell_vertices,
    cell_counts,
    types,
    box,
    dt,
    noise,
    seed,
    step,
    states,
    kn,
    wn,
    fn,
    move_stats,
    t1_length,
    new_length,
    touched,
    l_min,
    parallel,
    n_chunks,
    ka,
    a0,
    p0,
    gamma0,
    e_limit,
    areas,
    perimeters,
    coef,
    e_cell,
    l_vert,
    forces,
    scalars,
    out,
):
    """Up to ``n_steps`` Brownian steps of the vertex model, from step number ``step``.

    Each step: the move with the noise of step ``step + k`` (``_brownian_move``), the T1s
    of the edges shorter than ``t1_length`` (``_apply_t1s`` with ``touched`` cleared),
    the areas, perimeters and forces (``_vertex_compute``).  Arrays are those of the
    Python loop (``VertexSimulation``, ``VertexForces``); ``new_length`` is the length a
    rotated edge gets, ``e_limit`` the bound on ``E_quad``.  ``l_min`` (V,) must hold
    the shortest edge of each vertex at the current vertices (as the forces do: both come
    from the last ``_vertex_compute``); the T1 scan uses it to pass over the vertices
    that no move of this step can have given a short edge, which finds the same edges.

    ``out`` (3,) int64, on return: the number of complete steps, the reason the call
    returned (``REASON_*``), the number of T1s done (in all steps, the unfinished one
    included).
    """
    n_t1 = 0
    for k in range(n_steps):
        calm = _brownian_move(
            vertices, forces, box, dt, noise, seed, step + k, states, kn, wn, fn, move_stats
        )
        if not calm:
            out[0] = k
            out[1] = REASON_MOVE
            out[2] = n_t1
            return
        touched[:] = False
        # No vertex moved by more than sqrt(max |dr|^2) since l_min was computed (at the
        # forces of the last step): pass over the vertices whose edges all stay long.
        skip_at = t1_length + 2.0 * math.sqrt(move_stats[1]) + SKIP_MARGIN * box
        n_done, status = _apply_t1s(
            vertices,
            vertex_vertices,
            vertex_cells,
            cell_vertices,
            cell_counts,
            box,
            t1_length,
            new_length,
            touched,
            l_min,
            skip_at,
        )
        n_t1 += n_done
        if status == STATUS_WIDEN:
            out[0] = k
            out[1] = REASON_WIDEN
            out[2] = n_t1
            return
        _vertex_compute(
            parallel,
            n_chunks,
            vertices,
            box,
            cell_vertices,
            cell_counts,
            vertex_vertices,
            vertex_cells,
            types,
            ka,
            a0,
            p0,
            gamma0,
            areas,
            perimeters,
            coef,
            e_cell,
            l_vert,
            l_min,
            forces,
            scalars,
        )
        if not (scalars[0] <= e_limit and math.isfinite(scalars[1])):
            out[0] = k
            out[1] = REASON_ENERGY
            out[2] = n_t1
            return
    out[0] = n_steps
    out[1] = REASON_DONE
    out[2] = n_t1

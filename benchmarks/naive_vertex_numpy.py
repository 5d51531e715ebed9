"""NumPy baseline for the vertex-model speed benchmark: vectorised forces plus a Brownian step.

What a competent NumPy programmer would write for the periodic vertex model of paper
eq. 1, E = sum_c [kA (a_c - a0)^2 + (p_c - p0)^2] + gamma0 L_het (each heterotypic edge
once), on the storage of :mod:`interfacelab.models.vertex_network`, without Numba:

* :func:`numpy_vertex_forces` -- energy and forces, fully vectorised (no Python loop over
  cells, vertices or edges): the padded (N, K) vertex loops are gathered with a mask, each
  cell unwrapped around its first vertex by minimum image; shoelace areas and perimeters by
  masked row sums; dE/dr of every (cell, corner) slot from dA/dr_k = (y_{k+1} - y_{k-1},
  x_{k-1} - x_{k+1}) / 2 and dP/dr_k = u_{k-1} - u_k (unit edge vectors); the line tension
  from the (V, 3) vertex-vertex links (each edge seen from both ends, heterotypic when the
  two cells beside it differ in type); forces gathered by ``np.bincount``.
* :func:`naive_vertex_step` -- one overdamped Brownian step (the package's convention,
  dr = F dt + sqrt(2 kT dt) xi): :func:`numpy_vertex_forces`, move, wrap, then the T1
  transitions.  The T1s reuse :func:`interfacelab.models.t1.apply_t1` (Numba): topology
  surgery has no sensible vectorised form, and it is a small part of a step, so the
  baseline is "NumPy forces and integrator + interfacelab's T1s".

``benchmarks/bench_vertex.py`` times :func:`naive_vertex_step` against ``VertexSimulation``.

    python benchmarks/naive_vertex_numpy.py     # self-test against the Numba model + timings
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from interfacelab.models.t1 import apply_t1
from interfacelab.models.vertex_dynamics import DEFAULT_T1_LENGTH

__all__ = ["naive_vertex_step", "numpy_vertex_forces"]

#: Edges shorter than this are given a zero unit vector.
MIN_LENGTH = 1e-18


def _min_image(d: np.ndarray, box: float) -> np.ndarray:
    """Minimum-image displacements (in place on a fresh array)."""
    d -= box * np.round(d / box)
    return d


def numpy_vertex_forces(
    vertices: np.ndarray,
    cell_vertices: np.ndarray,
    cell_counts: np.ndarray,
    vertex_vertices: np.ndarray,
    vertex_cells: np.ndarray,
    types: np.ndarray,
    box: float,
    *,
    ka: float = 1.0,
    a0: float = 1.0,
    p0: float = 4.0,
    gamma0: float = 0.0,
) -> tuple[np.ndarray, float]:
    """Forces on the vertices and energy of the vertex model (paper eq. 1).

    Parameters
    ----------
    vertices : (V, 2) ndarray of float64
        Vertex positions in [0, box).
    cell_vertices, cell_counts, vertex_vertices, vertex_cells : ndarray of int
        Network storage of :mod:`interfacelab.models.vertex_network` (loops
        counter-clockwise, padded with -1).
    types : (N,) ndarray of int
        Cell types; an edge is heterotypic when the types of its two cells differ.
    box : float
        Side of the periodic square box.
    ka, a0, p0, gamma0 : float
        Parameters of paper eq. 1 (gamma0 once per heterotypic edge).

    Returns
    -------
    forces : (V, 2) ndarray of float64
        -grad E.
    energy : float
        E_quad + gamma0 L_het.
    """
    h = np.asarray(vertices, dtype=np.float64)
    cv = np.asarray(cell_vertices)
    cnt = np.asarray(cell_counts)
    vv = np.asarray(vertex_vertices)
    vc = np.asarray(vertex_cells)
    typ = np.asarray(types)
    n_v = h.shape[0]
    k_max = cv.shape[1]

    # ---- padded loops: slot k of cell c, its successor and predecessor in the loop
    k = np.arange(k_max)
    mask = k[None, :] < cnt[:, None]
    cnt_col = cnt[:, None]
    nxt = (k[None, :] + 1) % cnt_col
    prv = (k[None, :] - 1) % cnt_col
    cv_safe = np.where(mask, cv, cv[:, :1])  # padding -> the first vertex (weight 0)
    d = _min_image(h[cv_safe] - h[cv[:, 0]][:, None, :], box)  # unwrapped around vertex 0
    d[~mask] = 0.0
    rows = np.arange(cv.shape[0])[:, None]
    d_next = d[rows, nxt]
    d_prev = d[rows, prv]
    x, y = d[..., 0], d[..., 1]
    xn, yn = d_next[..., 0], d_next[..., 1]
    xp, yp = d_prev[..., 0], d_prev[..., 1]

    # ---- areas, perimeters (edge k runs from slot k to slot k + 1)
    areas = 0.5 * np.sum(np.where(mask, x * yn - xn * y, 0.0), axis=1)
    e = d_next - d
    length = np.where(mask, np.hypot(e[..., 0], e[..., 1]), 0.0)
    perims = length.sum(axis=1)
    unit = e / np.maximum(length, MIN_LENGTH)[..., None]
    unit_prev = unit[rows, prv]
    da = areas - a0
    dp = perims - p0
    e_quad = float(np.sum(ka * da * da + dp * dp))

    # ---- dE_quad / dr of each slot
    ca = (2.0 * ka * da)[:, None]
    cp = (2.0 * dp)[:, None]
    gx = ca * 0.5 * (yn - yp) + cp * (unit_prev[..., 0] - unit[..., 0])
    gy = ca * 0.5 * (xp - xn) + cp * (unit_prev[..., 1] - unit[..., 1])
    owner = cv[mask]
    fx = -np.bincount(owner, weights=gx[mask], minlength=n_v)
    fy = -np.bincount(owner, weights=gy[mask], minlength=n_v)

    # ---- line tension: link (v, j) joins v and vv[v, j], between cells vc[v, j+1], vc[v, j+2]
    c1 = vc[:, [1, 2, 0]]
    c2 = vc[:, [2, 0, 1]]
    het = typ[c1] != typ[c2]  # (V, 3)
    g = _min_image(h[vv] - h[:, None, :], box)  # r_w - r_v
    l_link = np.hypot(g[..., 0], g[..., 1])
    l_het = 0.5 * float(np.sum(l_link[het]))  # each edge seen from both ends
    pull = (gamma0 * het / np.maximum(l_link, MIN_LENGTH))[..., None] * g
    forces = np.empty((n_v, 2))
    forces[:, 0] = fx + pull[..., 0].sum(axis=1)
    forces[:, 1] = fy + pull[..., 1].sum(axis=1)
    return forces, e_quad + gamma0 * l_het


def naive_vertex_step(
    network,
    types: np.ndarray,
    *,
    dt: float,
    kt: float,
    gamma0: float,
    rng: np.random.Generator,
    p0: float = 4.0,
    ka: float = 1.0,
    a0: float = 1.0,
    t1_length: float = DEFAULT_T1_LENGTH,
) -> int:
    """One Brownian step of the baseline on ``network`` (a VertexNetwork), in place.

    :func:`numpy_vertex_forces`, r += F dt + sqrt(2 kT dt) xi with xi unit Gaussian from
    ``rng``, wrap into [0, box), then :func:`interfacelab.models.t1.apply_t1` (reused).
    Returns the number of T1 transitions done.
    """
    box = float(network.box)
    forces, _ = numpy_vertex_forces(
        network.vertices,
        network.cell_vertices,
        network.cell_counts,
        network.vertex_vertices,
        network.vertex_cells,
        types,
        box,
        ka=ka,
        a0=a0,
        p0=p0,
        gamma0=gamma0,
    )
    h = network.vertices
    h += forces * dt + np.sqrt(2.0 * kt * dt) * rng.standard_normal(h.shape)
    h %= box
    h[h >= box] = 0.0  # -tiny % box rounds to box
    return apply_t1(network, t1_length)


# ---------------------------------------------------------------------------- self-test


def _self_test() -> None:
    from dataclasses import replace

    from interfacelab.models.vertex import evaluate
    from interfacelab.models.vertex_network import vertex_network_from_points
    from interfacelab.models.voronoi_dynamics import random_positions, strip_types

    n, box, gamma0 = 400, 20.0, 0.2
    rng = np.random.default_rng(7)
    pos = rng.uniform(0.0, box, size=(n, 2))
    types = (pos[:, 0] >= box / 2).astype(np.int64)  # strip: x < 10 -> 0
    net = vertex_network_from_points(pos, box)
    worst = 0.0
    for g0, p0 in ((gamma0, 4.0), (gamma0, 3.7), (0.0, 4.0)):
        ref = evaluate(net.vertices, net.cell_vertices, types, box, gamma0=g0, p0=p0)
        forces, energy = numpy_vertex_forces(
            net.vertices,
            net.cell_vertices,
            net.cell_counts,
            net.vertex_vertices,
            net.vertex_cells,
            types,
            box,
            gamma0=g0,
            p0=p0,
        )
        df = float(np.max(np.abs(forces - ref.forces)))
        de = abs(energy - ref.energy)
        worst = max(worst, df, de)
        print(
            f"N = {n}, box {box:g}, gamma0 = {g0}, p0 = {p0}: "
            f"max |dF| = {df:.2e} (max |F| = {np.max(np.abs(ref.forces)):.3g}), "
            f"|dE| = {de:.2e} (E = {ref.energy:.6f})"
        )
    if worst >= 1e-9:
        raise SystemExit(f"FAIL: disagreement {worst:.3e} >= 1e-9")
    print("agreement with interfacelab.models.vertex.evaluate: OK (< 1e-9)")

    for n, seconds in ((1600, 3.0), (10_000, 6.0)):
        box = float(np.sqrt(n))
        pos = random_positions(n, box, 1)
        types = strip_types(pos, box)
        net = vertex_network_from_points(pos, box)
        net = replace(net, cell_vertices=np.ascontiguousarray(net.cell_vertices))
        rng = np.random.default_rng(1)
        kw = dict(dt=0.01, kt=0.005, gamma0=0.2, p0=4.0, rng=rng)
        n_t1 = naive_vertex_step(net, types, **kw)  # warm
        steps = 0
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < seconds or steps < 3:
            n_t1 += naive_vertex_step(net, types, **kw)
            steps += 1
        per = (time.perf_counter() - t0) / steps
        print(
            f"naive_vertex_step N = {n:6d}: {per * 1e3:8.2f} ms/step, {1 / per:8.2f} steps/s, "
            f"{n / per:.3e} cell-steps/s ({steps} steps, {n_t1} T1s)"
        )


if __name__ == "__main__":
    _self_test()

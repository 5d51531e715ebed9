"""Naive baseline for the Voronoi speed benchmark: scipy Delaunay every step plus NumPy forces.

What a competent NumPy programmer would write for the periodic Voronoi model of paper
eq. 1, E = sum_i [kA (a_i - a0)^2 + (p_i - p0)^2] + gamma0 L_het (each heterotypic Voronoi
edge once), without Numba and without maintaining the triangulation between steps:

* :func:`numpy_forces` -- energy and forces on a given periodic Delaunay triangulation,
  fully vectorised (no Python loop over cells, triangles or edges): circumcentres of all
  triangles at once by minimum image; every Delaunay edge (t, j) once (t < u =
  tri_nbr[t, j]), its Voronoi edge h_t - h_u giving a signed fan-triangle area to each of
  its two cells, its length to both perimeters and, if heterotypic, to L_het; per-cell sums
  by ``np.bincount``; dE/dh per triangle from the per-edge derivatives; the closed-form
  circumcentre Jacobian per triangle corner (Bi et al., PRX 6, 021011 (2016), appendix);
  forces gathered by ``np.bincount``.
* :func:`naive_step` -- one overdamped Brownian step (the package's convention,
  dr = F dt + sqrt(2 kT dt) xi): ``build_periodic_delaunay`` (scipy.spatial.Delaunay of the
  points and their periodic images) from scratch, :func:`numpy_forces`, move, wrap.

``benchmarks/bench_voronoi.py`` times :func:`naive_step` against ``simulate voronoi``.

    python benchmarks/naive_voronoi_numpy.py     # self-test against the Numba model + timings
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from interfacelab.models.triangulation import build_periodic_delaunay

__all__ = ["naive_step", "numpy_forces"]

#: Voronoi edges shorter than this are given a zero unit vector (as cellGPU's clamp).
MIN_LENGTH = 1e-18


def _min_image(d: np.ndarray, box: float) -> np.ndarray:
    """Minimum-image displacements (in place on a fresh array)."""
    d -= box * np.round(d / box)
    return d


def numpy_forces(
    positions: np.ndarray,
    types: np.ndarray,
    box: float,
    triangles: np.ndarray,
    tri_nbr: np.ndarray,
    *,
    ka: float = 1.0,
    a0: float = 1.0,
    p0: float = 4.0,
    gamma0: float = 0.0,
    tension_factor: float = 1.0,
) -> tuple[np.ndarray, float]:
    """Forces and energy of the Voronoi model on a given periodic Delaunay triangulation.

    Parameters
    ----------
    positions : (N, 2) ndarray of float64
        Cell centres in [0, box).
    types : (N,) ndarray of int
        Cell types; a Voronoi edge is heterotypic when its two cells' types differ.
    box : float
        Side of the periodic square box.
    triangles, tri_nbr : (2N, 3) ndarray of int64
        Counter-clockwise Delaunay triangles and the neighbour opposite each corner, as
        returned by :func:`interfacelab.models.triangulation.build_periodic_delaunay`.
    ka, a0, p0, gamma0 : float
        Parameters of paper eq. 1.
    tension_factor : float
        The forces use tension_factor * gamma0 per unit heterotypic length (1: "single"
        convention, 2: cellGPU's Voronoi forces).

    Returns
    -------
    forces : (N, 2) ndarray of float64
        -grad(E_quad + tension_factor gamma0 L_het).
    energy : float
        E_quad + gamma0 L_het.
    """
    pos = np.asarray(positions, dtype=np.float64)
    typ = np.asarray(types)
    tri = np.asarray(triangles)
    nbr = np.asarray(tri_nbr)
    n = pos.shape[0]
    n_tri = tri.shape[0]
    gamma_force = tension_factor * gamma0

    # ---- circumcentres of all triangles, relative to corner 0 (minimum image)
    r0 = pos[tri[:, 0]]
    a = _min_image(pos[tri[:, 1]] - r0, box)
    b = _min_image(pos[tri[:, 2]] - r0, box)
    ax, ay, bx, by = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    aa = ax * ax + ay * ay
    bb = bx * bx + by * by
    d = 2.0 * (ax * by - ay * bx)
    if np.any(d <= 0.0):
        raise ValueError(f"{int(np.sum(d <= 0.0))} degenerate or inverted triangle(s)")
    cx = (by * aa - ay * bb) / d
    cy = (ax * bb - bx * aa) / d
    h = r0 + np.column_stack((cx, cy))  # Voronoi vertices, unwrapped near corner 0

    # ---- every Delaunay edge once: (t, j) with u = tri_nbr[t, j] > t
    t_all = np.repeat(np.arange(n_tri), 3)
    j_all = np.tile(np.arange(3), n_tri)
    u_all = nbr.ravel()
    once = t_all < u_all
    t_e, j_e, u_e = t_all[once], j_all[once], u_all[once]
    ca = tri[t_e, (j_e + 1) % 3]  # the directed edge ca -> cb has t on its left
    cb = tri[t_e, (j_e + 2) % 3]
    ra = pos[ca]
    dt_a = _min_image(h[t_e] - ra, box)  # h_t - r_a
    du_a = _min_image(h[u_e] - ra, box)  # h_u - r_a
    g = _min_image(pos[cb] - ra, box)  # r_b - r_a
    dt_b = dt_a - g  # h_t - r_b
    du_b = du_a - g  # h_u - r_b
    # Around cell a (CCW) the Voronoi edge runs h_u -> h_t, around cell b h_t -> h_u.
    area_a = 0.5 * (du_a[:, 0] * dt_a[:, 1] - du_a[:, 1] * dt_a[:, 0])
    area_b = 0.5 * (dt_b[:, 0] * du_b[:, 1] - dt_b[:, 1] * du_b[:, 0])
    e = dt_a - du_a  # h_t - h_u
    length = np.hypot(e[:, 0], e[:, 1])
    unit = e / np.maximum(length, MIN_LENGTH)[:, None]
    het = typ[ca] != typ[cb]

    # ---- per-cell areas, perimeters; energy
    cells = np.concatenate((ca, cb))
    areas = np.bincount(cells, weights=np.concatenate((area_a, area_b)), minlength=n)
    perims = np.bincount(cells, weights=np.concatenate((length, length)), minlength=n)
    l_het = float(np.sum(length[het]))
    da = areas - a0
    dp = perims - p0
    energy = float(np.sum(ka * da * da + dp * dp)) + gamma0 * l_het

    # ---- dE/dh per triangle, from each edge's fan triangles, length and tension
    ka_a = ka * da[ca]  # 2 kA (a - a0) times the 1/2 of the fan-triangle area
    ka_b = ka * da[cb]
    w = 2.0 * (dp[ca] + dp[cb]) + gamma_force * het  # d E / d length
    gx_t = ka_a * (-du_a[:, 1]) + ka_b * du_b[:, 1] + w * unit[:, 0]
    gy_t = ka_a * du_a[:, 0] - ka_b * du_b[:, 0] + w * unit[:, 1]
    gx_u = ka_a * dt_a[:, 1] - ka_b * dt_b[:, 1] - w * unit[:, 0]
    gy_u = -ka_a * dt_a[:, 0] + ka_b * dt_b[:, 0] - w * unit[:, 1]
    tu = np.concatenate((t_e, u_e))
    gx = np.bincount(tu, weights=np.concatenate((gx_t, gx_u)), minlength=n_tri)
    gy = np.bincount(tu, weights=np.concatenate((gy_t, gy_u)), minlength=n_tri)

    # ---- circumcentre Jacobians: dc/da, dc/db (rows: c_x, c_y; columns: x, y)
    inv = 1.0 / d
    da_xx = (2.0 * ax * by - 2.0 * cx * by) * inv
    da_xy = (2.0 * ay * by - bb + 2.0 * cx * bx) * inv
    da_yx = (bb - 2.0 * bx * ax - 2.0 * cy * by) * inv
    da_yy = (-2.0 * bx * ay + 2.0 * cy * bx) * inv
    db_xx = (-2.0 * ay * bx + 2.0 * cx * ay) * inv
    db_xy = (aa - 2.0 * ay * by - 2.0 * cx * ax) * inv
    db_yx = (2.0 * ax * bx - aa + 2.0 * cy * ay) * inv
    db_yy = (2.0 * ax * by - 2.0 * cy * ax) * inv
    # dE/dr_1 = g^T dc/da, dE/dr_2 = g^T dc/db, dE/dr_0 = g - both (h = r_0 + c(a, b))
    f1x = gx * da_xx + gy * da_yx
    f1y = gx * da_xy + gy * da_yy
    f2x = gx * db_xx + gy * db_yx
    f2y = gx * db_xy + gy * db_yy
    f0x = gx - f1x - f2x
    f0y = gy - f1y - f2y
    corners = tri.T.ravel()  # corner 0 of all triangles, then corner 1, then corner 2
    forces = np.empty((n, 2))
    forces[:, 0] = -np.bincount(corners, weights=np.concatenate((f0x, f1x, f2x)), minlength=n)
    forces[:, 1] = -np.bincount(corners, weights=np.concatenate((f0y, f1y, f2y)), minlength=n)
    return forces, energy


def naive_step(
    positions: np.ndarray,
    types: np.ndarray,
    box: float,
    *,
    dt: float,
    kt: float,
    gamma0: float,
    rng: np.random.Generator,
    p0: float = 4.0,
) -> np.ndarray:
    """One Brownian step of the naive baseline; returns the new positions in [0, box).

    Rebuilds the periodic Delaunay triangulation from scratch (scipy), computes
    :func:`numpy_forces` (kA = a0 = 1, "single" convention) and moves
    r += F dt + sqrt(2 kT dt) xi with xi unit Gaussian from ``rng``.
    """
    triangles, tri_nbr = build_periodic_delaunay(positions, box)
    forces, _ = numpy_forces(positions, types, box, triangles, tri_nbr, p0=p0, gamma0=gamma0)
    new = positions + forces * dt + np.sqrt(2.0 * kt * dt) * rng.standard_normal(positions.shape)
    new %= box
    new[new >= box] = 0.0  # -tiny % box rounds to box
    return new


# ---------------------------------------------------------------------------- self-test


def _self_test() -> None:
    from interfacelab.models.voronoi import evaluate

    n, box, gamma0 = 400, 20.0, 0.2
    rng = np.random.default_rng(7)
    pos = rng.uniform(0.0, box, size=(n, 2))
    types = (pos[:, 0] >= box / 2).astype(np.int64)  # strip: x < 10 -> 0
    tri, nbr = build_periodic_delaunay(pos, box)
    worst = 0.0
    for convention, factor in (("single", 1.0), ("cellgpu", 2.0)):
        ref = evaluate(pos, types, box, gamma0=gamma0, tension_convention=convention)
        forces, energy = numpy_forces(
            pos, types, box, tri, nbr, gamma0=gamma0, tension_factor=factor
        )
        df = float(np.max(np.abs(forces - ref.forces)))
        de = abs(energy - ref.energy)
        worst = max(worst, df, de)
        print(
            f"N = {n}, box {box:g}, gamma0 = {gamma0}, {convention:7s}: "
            f"max |dF| = {df:.2e} (max |F| = {np.max(np.abs(ref.forces)):.3g}), "
            f"|dE| = {de:.2e} (E = {ref.energy:.6f})"
        )
    if worst >= 1e-9:
        raise SystemExit(f"FAIL: disagreement {worst:.3e} >= 1e-9")
    print("agreement with interfacelab.models.voronoi.evaluate: OK (< 1e-9)")

    for n, seconds in ((1600, 3.0), (10_000, 6.0)):
        box = float(np.sqrt(n))
        rng = np.random.default_rng(1)
        side = int(round(box))
        g = np.arange(side) + 0.5
        pos = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
        pos = (pos + rng.uniform(-0.3, 0.3, pos.shape)) % box
        types = (pos[:, 0] >= box / 2).astype(np.int64)
        kw = dict(dt=0.01, kt=0.005, gamma0=0.2, p0=4.0, rng=rng)
        pos = naive_step(pos, types, box, **kw)  # warm
        steps = 0
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < seconds or steps < 3:
            pos = naive_step(pos, types, box, **kw)
            steps += 1
        per = (time.perf_counter() - t0) / steps
        print(
            f"naive_step N = {n:6d}: {per * 1e3:8.2f} ms/step, {1 / per:8.2f} steps/s, "
            f"{n / per:.3e} cell-steps/s ({steps} steps)"
        )


if __name__ == "__main__":
    _self_test()

"""Slow, readable references for the Voronoi kernels (``interfacelab.models._voronoi_kernels``).

Three independent pieces, none sharing code with the kernels:

* :func:`voronoi_shapes` -- areas, perimeters and heterotypic length from
  ``scipy.spatial.Voronoi`` of the points and their 8 periodic images (a 3x3 tiling), the
  regions of the primary points being the periodic Voronoi cells.
* :func:`fd_forces` -- central finite differences of any energy function.
* :func:`ring_forces` -- the textbook force: per cell, the counter-clockwise ring of
  circumcentres of its incident triangles, dE/dh from the polygon formulas
  (dA/dh_v = R(h_next - h_prev) / 2, dP/dh_v = unit(h_v - h_prev) + unit(h_v - h_next),
  edge lengths clamped at 1e-18 as in cellGPU), then F_i = -sum_v dE/dh_v . dh_v/dr_i with
  the explicit 2x2 circumcentre Jacobian of Bi et al., PRX 6, 021011 (2016), appendix.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import Voronoi

SHIFTS = [(dx, dy) for dx in (0, -1, 1) for dy in (0, -1, 1)]  # (0, 0) first


def _mi(d, box):
    """Minimum image of displacements."""
    return d - box * np.round(d / box)


def voronoi_shapes(positions, types, box):
    """Areas (N,), perimeters (N,) and L_het (each heterotypic edge once) by scipy."""
    pos = np.asarray(positions, dtype=float) % box
    n = len(pos)
    pts = np.concatenate([pos + box * np.array(s, dtype=float) for s in SHIFTS])
    owner = np.tile(np.arange(n), len(SHIFTS))
    vor = Voronoi(pts)
    areas = np.empty(n)
    perims = np.empty(n)
    for i in range(n):
        region = vor.regions[vor.point_region[i]]
        assert -1 not in region and len(region) >= 3
        v = vor.vertices[region]
        ang = np.arctan2(v[:, 1] - pos[i, 1], v[:, 0] - pos[i, 0])
        v = v[np.argsort(ang)]  # counter-clockwise (cells are convex)
        w = np.roll(v, -1, axis=0)
        areas[i] = 0.5 * np.sum(v[:, 0] * w[:, 1] - v[:, 1] * w[:, 0])
        perims[i] = np.sum(np.hypot(*(w - v).T))
    het_twice = 0.0  # each edge seen from both of its cells
    for (p, q), rv in zip(vor.ridge_points, vor.ridge_vertices, strict=True):
        length = None
        for cell, other in ((p, q), (q, p)):
            if cell < n and types[owner[cell]] != types[owner[other]]:
                if length is None:
                    a, b = vor.vertices[rv[0]], vor.vertices[rv[1]]
                    length = float(np.hypot(*(b - a)))
                het_twice += length
    return areas, perims, 0.5 * het_twice


def voronoi_energy(positions, types, box, *, ka=1.0, a0=1.0, p0=4.0, gamma0=0.0):
    """(E_quad + gamma0 L_het, E_quad, L_het), paper eq. 1, from :func:`voronoi_shapes`."""
    areas, perims, l_het = voronoi_shapes(positions, types, box)
    e_quad = float(np.sum(ka * (areas - a0) ** 2 + (perims - p0) ** 2))
    return e_quad + gamma0 * l_het, e_quad, l_het


def fd_forces(energy, positions, step=1e-6):
    """-grad energy(positions) by central differences: (N, 2), or (N, 2, k) when energy
    returns k values."""
    pos = np.array(positions, dtype=float)
    out = []
    for i in range(pos.shape[0]):
        for d in range(2):
            x = pos[i, d]
            pos[i, d] = x + step
            ep = np.asarray(energy(pos), dtype=float)
            pos[i, d] = x - step
            em = np.asarray(energy(pos), dtype=float)
            pos[i, d] = x
            out.append(-(ep - em) / (2 * step))
    out = np.array(out)
    return out.reshape(pos.shape + out.shape[1:])


def circumcentre_jacobians(r0, r1, r2):
    """Circumcentre h of (r0, r1, r2) and dh/dr_k as three (2, 2) matrices [k][row, col]
    = d h_row / d r_k,col, from the explicit formula with a = r1 - r0, b = r2 - r0."""
    a = r1 - r0
    b = r2 - r0
    aa, bb = a @ a, b @ b
    d = 2.0 * (a[0] * b[1] - a[1] * b[0])
    cx = (b[1] * aa - a[1] * bb) / d
    cy = (a[0] * bb - b[0] * aa) / d
    da = (
        np.array(
            [
                [2 * a[0] * b[1] - 2 * cx * b[1], 2 * a[1] * b[1] - bb + 2 * cx * b[0]],
                [bb - 2 * b[0] * a[0] - 2 * cy * b[1], -2 * b[0] * a[1] + 2 * cy * b[0]],
            ]
        )
        / d
    )
    db = (
        np.array(
            [
                [-2 * a[1] * b[0] + 2 * cx * a[1], aa - 2 * a[1] * b[1] - 2 * cx * a[0]],
                [2 * a[0] * b[0] - aa + 2 * cy * a[1], 2 * a[0] * b[1] - 2 * cy * a[0]],
            ]
        )
        / d
    )
    return r0 + np.array([cx, cy]), [np.eye(2) - da - db, da, db]


def _unit(v):
    return v / max(float(np.hypot(*v)), 1e-18)


def ring_forces(positions, types, box, triangles, *, ka=1.0, a0=1.0, p0=4.0, gamma_force=0.0):
    """Forces -grad(E_quad + gamma_force L_het) on a given triangulation, cell by cell.

    Returns (forces (N, 2), areas (N,), perimeters (N,)).
    """
    pos = np.asarray(positions, dtype=float)
    n = len(pos)
    tri = np.asarray(triangles)
    centres, jacs = [], []
    for i0, i1, i2 in tri:
        r0 = pos[i0]
        h, jac = circumcentre_jacobians(
            r0, r0 + _mi(pos[i1] - r0, box), r0 + _mi(pos[i2] - r0, box)
        )
        centres.append(h)
        jacs.append(jac)
    centres = np.array(centres)
    incident = [[] for _ in range(n)]
    for t, corners in enumerate(tri):
        for c in corners:
            incident[c].append(t)
    rings = []
    areas = np.empty(n)
    perims = np.empty(n)
    for i in range(n):
        ts = np.array(incident[i])
        v = pos[i] + _mi(centres[ts] - pos[i], box)
        order = np.argsort(np.arctan2(v[:, 1] - pos[i, 1], v[:, 0] - pos[i, 0]))
        ts, v = ts[order], v[order]
        rings.append((ts, v))
        w = np.roll(v, -1, axis=0)
        areas[i] = 0.5 * np.sum(v[:, 0] * w[:, 1] - v[:, 1] * w[:, 0])
        perims[i] = np.sum(np.hypot(*(w - v).T))
    grad_h = np.zeros((len(tri), 2))
    for i, (ts, v) in enumerate(rings):
        m = len(ts)
        for k in range(m):
            prev, here, nxt = v[k - 1], v[k], v[(k + 1) % m]
            d_area = 0.5 * np.array([nxt[1] - prev[1], prev[0] - nxt[0]])
            d_perim = _unit(here - prev) + _unit(here - nxt)
            grad_h[ts[k]] += 2 * ka * (areas[i] - a0) * d_area + 2 * (perims[i] - p0) * d_perim
            # edge (here, nxt) separates i from the other common corner of the two triangles
            t_next = ts[(k + 1) % m]
            other = (set(tri[ts[k]]) & set(tri[t_next])) - {i}
            (j,) = other
            if types[i] != types[j]:
                # each cell pays gamma_force / 2 per unit of its boundary facing unlike cells
                u = _unit(here - nxt)
                grad_h[ts[k]] += 0.5 * gamma_force * u
                grad_h[t_next] -= 0.5 * gamma_force * u
    forces = np.zeros((n, 2))
    for t, corners in enumerate(tri):
        for k, c in enumerate(corners):
            forces[c] -= grad_h[t] @ jacs[t][k]
    return forces, areas, perims


def jittered_lattice(side, jitter, seed):
    """side x side square lattice (i + 1/2, j + 1/2) plus uniform jitter, wrapped."""
    rng = np.random.default_rng(seed)
    g = np.arange(side) + 0.5
    pos = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    return (pos + rng.uniform(-jitter, jitter, pos.shape)) % side


def square_lattice_triangulation(side):
    """CCW triangles of the exact square lattice of :func:`jittered_lattice` (cell i * side
    + j at (i + 1/2, j + 1/2)), every square cut along the same diagonal."""
    tri = []
    for i in range(side):
        for j in range(side):
            c00 = i * side + j
            c10 = ((i + 1) % side) * side + j
            c11 = ((i + 1) % side) * side + (j + 1) % side
            c01 = i * side + (j + 1) % side
            tri += [(c00, c10, c11), (c00, c11, c01)]
    return np.array(tri, dtype=np.int64)


def strip_types(positions, box):
    """Type 0 for x < box / 2, else 1 (two interfaces along y)."""
    return (np.asarray(positions)[:, 0] >= box / 2).astype(np.int64)

"""Numba kernels of the vertex model: cell areas, perimeters, energy and vertex forces.

Plain functions on float64 / int64 arrays, no validation, no I/O and no allocation; the
public wrappers in :mod:`interfacelab.models.vertex` check inputs and own the work
arrays.  Network storage as in :mod:`interfacelab.models.vertex_network`.

Energy (paper eq. 1, each heterotypic edge once, no factor 1/2):

    E = sum_c [kA (a_c - a0)^2 + (p_c - p0)^2] + gamma0 L_het.

Geometry.  Cell c's loop h_0 .. h_{K-1} (counter-clockwise) is unwrapped step by step by
the minimum image, r_0 = 0, r_{m+1} = r_m + [h_{m+1} - h_m]; the area is the shoelace sum
a_c = (1/2) sum_m r_m x r_{m+1} and the perimeter p_c = sum_m |[h_{m+1} - h_m]| (the
closing step included).

Forces.  With alpha_c = 2 kA (a_c - a0) and beta_c = 2 (p_c - p0), for vertex v with
cells c_k (k = 0, 1, 2, counter-clockwise) and neighbours n_j (the edge to n_j separates
c_{j+1} and c_{j+2}), d_j = [h_v - h_{n_j}], u_j = d_j / |d_j|:

* in the loop of c_k, next = n_{k+1} and prev = n_{k+2}, so
  da_k/dh_v = (1/2) R(h_next - h_prev) = (1/2) R(d_{k+2} - d_{k+1}),
  R(x, y) = (y, -x) the rotation by -90 degrees;
* dp_k/dh_v = u_{k+1} + u_{k+2};
* dl_j/dh_v = u_j for a heterotypic edge j.

    F_v = -sum_j (beta_{j+1} + beta_{j+2} + gamma0 [het_j]) u_j
          - sum_k (alpha_k / 2) R(d_{k+2} - d_{k+1}).

Edge lengths are clamped below by :data:`MIN_LENGTH` (as cellGPU) before dividing, so a
zero-length edge contributes no perimeter force.

Each stage is a loop over a contiguous range of cells or vertices in which every element
is computed on its own (a gather, no scatter): the per-cell and per-vertex results do
not depend on how the ranges are split over threads, and the totals (E_quad, L_het) are
summed afterwards over the elements in index order.  Serial and parallel runs, with any
number of threads, are identical bit for bit.
"""

import math

import numba

#: Lower clamp of an edge length before it is divided by (cellGPU uses the same value).
MIN_LENGTH = 1e-18


@numba.njit(cache=True, error_model="numpy", inline="always")
def _wrap(d, box, half):
    """Minimum image of a displacement with |d| < 1.5 box."""
    if d > half:
        return d - box
    if d < -half:
        return d + box
    return d


@numba.njit(cache=True, error_model="numpy")
def _chunk(ch, n, n_chunks):
    """Start of chunk ``ch`` of ``n`` items split into ``n_chunks`` contiguous ranges."""
    return (ch * n) // n_chunks


@numba.njit(cache=True, error_model="numpy")
def _cells_range(
    lo, hi, vertices, box, cell_vertices, cell_counts, ka, a0, p0, areas, perimeters, coef, e_cell
):
    """Cells lo..hi-1: area, perimeter, coef = (2 kA (a - a0), 2 (p - p0)) and the
    cell's quadratic energy e_cell."""
    half = 0.5 * box
    for c in range(lo, hi):
        k = cell_counts[c]
        v0 = cell_vertices[c, 0]
        x0 = vertices[v0, 0]
        y0 = vertices[v0, 1]
        xp = x0  # previous vertex, absolute
        yp = y0
        rx = 0.0  # previous vertex, unwrapped relative to vertex 0
        ry = 0.0
        a2 = 0.0
        per = 0.0
        for m in range(1, k):
            v = cell_vertices[c, m]
            x = vertices[v, 0]
            y = vertices[v, 1]
            sx = _wrap(x - xp, box, half)
            sy = _wrap(y - yp, box, half)
            per += math.sqrt(sx * sx + sy * sy)
            nx = rx + sx
            ny = ry + sy
            a2 += rx * ny - ry * nx
            rx = nx
            ry = ny
            xp = x
            yp = y
        sx = _wrap(x0 - xp, box, half)
        sy = _wrap(y0 - yp, box, half)
        per += math.sqrt(sx * sx + sy * sy)
        a = 0.5 * a2
        areas[c] = a
        perimeters[c] = per
        da = a - a0
        dp = per - p0
        coef[c, 0] = 2.0 * ka * da
        coef[c, 1] = 2.0 * dp
        e_cell[c] = ka * da * da + dp * dp


@numba.njit(cache=True, error_model="numpy")
def _vertices_range(
    lo, hi, vertices, box, vertex_vertices, vertex_cells, types, coef, gamma0, forces, l_vert,
    l_min,
):  # fmt: skip
    """Vertices lo..hi-1: the force on each; l_vert[v], the length of the heterotypic
    edges (v, w) with w > v (so each edge is counted at one end); l_min[v], the length of
    v's shortest edge (which the next step's T1 scan uses to pass over v)."""
    half = 0.5 * box
    for v in range(lo, hi):
        x = vertices[v, 0]
        y = vertices[v, 1]
        c0 = vertex_cells[v, 0]
        c1 = vertex_cells[v, 1]
        c2 = vertex_cells[v, 2]
        n0 = vertex_vertices[v, 0]
        n1 = vertex_vertices[v, 1]
        n2 = vertex_vertices[v, 2]
        d0x = _wrap(x - vertices[n0, 0], box, half)
        d0y = _wrap(y - vertices[n0, 1], box, half)
        d1x = _wrap(x - vertices[n1, 0], box, half)
        d1y = _wrap(y - vertices[n1, 1], box, half)
        d2x = _wrap(x - vertices[n2, 0], box, half)
        d2y = _wrap(y - vertices[n2, 1], box, half)
        l0 = math.sqrt(d0x * d0x + d0y * d0y)
        l1 = math.sqrt(d1x * d1x + d1y * d1y)
        l2 = math.sqrt(d2x * d2x + d2y * d2y)
        t0 = types[c0]
        t1 = types[c1]
        t2 = types[c2]
        b0 = coef[c0, 1]
        b1 = coef[c1, 1]
        b2 = coef[c2, 1]
        # edge j separates cells j+1 and j+2
        w0 = b1 + b2
        w1 = b2 + b0
        w2 = b0 + b1
        lh = 0.0
        if t1 != t2:
            w0 += gamma0
            if n0 > v:
                lh += l0
        if t2 != t0:
            w1 += gamma0
            if n1 > v:
                lh += l1
        if t0 != t1:
            w2 += gamma0
            if n2 > v:
                lh += l2
        l_vert[v] = lh
        l_min[v] = min(l0, min(l1, l2))
        s0 = w0 / max(l0, MIN_LENGTH)
        s1 = w1 / max(l1, MIN_LENGTH)
        s2 = w2 / max(l2, MIN_LENGTH)
        gx = s0 * d0x + s1 * d1x + s2 * d2x
        gy = s0 * d0y + s1 * d1y + s2 * d2y
        # area: (alpha_k / 2) R(d_{k+2} - d_{k+1}), R(x, y) = (y, -x)
        h0 = 0.5 * coef[c0, 0]
        h1 = 0.5 * coef[c1, 0]
        h2 = 0.5 * coef[c2, 0]
        ex = h0 * (d2x - d1x) + h1 * (d0x - d2x) + h2 * (d1x - d0x)
        ey = h0 * (d2y - d1y) + h1 * (d0y - d2y) + h2 * (d1y - d0y)
        gx += ey
        gy -= ex
        forces[v, 0] = -gx
        forces[v, 1] = -gy


@numba.njit(cache=True, error_model="numpy")
def _totals(e_cell, l_vert, scalars):
    """scalars = (E_quad, L_het), summed in index order."""
    e = 0.0
    for c in range(e_cell.shape[0]):
        e += e_cell[c]
    lh = 0.0
    for v in range(l_vert.shape[0]):
        lh += l_vert[v]
    scalars[0] = e
    scalars[1] = lh


@numba.njit(cache=True, error_model="numpy", parallel=True)
def _cells_par(
    n_chunks, vertices, box, cell_vertices, cell_counts, ka, a0, p0, areas, perimeters, coef, e_cell
):
    n = cell_counts.shape[0]
    for ch in numba.prange(n_chunks):
        _cells_range(
            _chunk(ch, n, n_chunks),
            _chunk(ch + 1, n, n_chunks),
            vertices,
            box,
            cell_vertices,
            cell_counts,
            ka,
            a0,
            p0,
            areas,
            perimeters,
            coef,
            e_cell,
        )


@numba.njit(cache=True, error_model="numpy", parallel=True)
def _vertices_par(
    n_chunks, vertices, box, vertex_vertices, vertex_cells, types, coef, gamma0, forces, l_vert,
    l_min,
):  # fmt: skip
    n = vertices.shape[0]
    for ch in numba.prange(n_chunks):
        _vertices_range(
            _chunk(ch, n, n_chunks),
            _chunk(ch + 1, n, n_chunks),
            vertices,
            box,
            vertex_vertices,
            vertex_cells,
            types,
            coef,
            gamma0,
            forces,
            l_vert,
            l_min,
        )


@numba.njit(cache=True, error_model="numpy")
def _vertex_compute(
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
):
    """Areas, perimeters, forces, scalars = (E_quad, L_het) and l_min (V,), the length of
    each vertex's shortest edge.

    Work arrays: coef (N, 2), e_cell (N,), l_vert (V,).  ``parallel`` runs the two stages
    over ``n_chunks`` ranges with prange; the results are the same either way.
    """
    n_cells = cell_counts.shape[0]
    n_vert = vertices.shape[0]
    if parallel:
        _cells_par(
            n_chunks,
            vertices,
            box,
            cell_vertices,
            cell_counts,
            ka,
            a0,
            p0,
            areas,
            perimeters,
            coef,
            e_cell,
        )
        _vertices_par(
            n_chunks,
            vertices,
            box,
            vertex_vertices,
            vertex_cells,
            types,
            coef,
            gamma0,
            forces,
            l_vert,
            l_min,
        )
    else:
        _cells_range(
            0,
            n_cells,
            vertices,
            box,
            cell_vertices,
            cell_counts,
            ka,
            a0,
            p0,
            areas,
            perimeters,
            coef,
            e_cell,
        )
        _vertices_range(
            0,
            n_vert,
            vertices,
            box,
            vertex_vertices,
            vertex_cells,
            types,
            coef,
            gamma0,
            forces,
            l_vert,
            l_min,
        )
    _totals(e_cell, l_vert, scalars)

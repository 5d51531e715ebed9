"""Numba kernels of the Voronoi model: cell areas, perimeters, energy and forces.

Plain functions on float64 / int64 arrays, no validation and no I/O; the public wrappers in
:mod:`interfacelab.models.voronoi` check inputs and own the work arrays.

Geometry, per Delaunay triangle t with corners (i0, i1, i2) counter-clockwise and the
minimum-image displacements a = r_i1 - r_i0, b = r_i2 - r_i0, det = a x b (twice the
triangle's area):

* circumcentre (the Voronoi vertex) h_t = r_i0 + c with
  c = ((b_y |a|^2 - a_y |b|^2), (a_x |b|^2 - b_x |a|^2)) / (2 det);
* for the edge e_j opposite corner j (from corner j+1 to corner j+2, length |e_j|), the
  signed distance from its midpoint to h_t along the edge's inward unit normal n_j is
  s_tj = |e_j| cot(theta_j) / 2, theta_j the angle at corner j.

The Voronoi edge dual to a Delaunay edge shared by t and u runs from h_u to h_t along n_j
and has length l = s_tj + s_uj' (>= 0 exactly when the edge is locally Delaunay; at a
four-fold vertex l = 0 and nothing is singular).  Cutting every Voronoi cell at the edge
midpoints splits it into one piece per incident triangle: the corner k of t owns the
area sum_{j != k} |e_j| s_tj / 4 (the cotangent formula) and the perimeter
sum_{j != k} s_tj.  Sum of all areas = sum of triangle areas = L^2.

Forces by the chain rule through the circumcentres, F_i = -sum_t g_t . dh_t/dr_i with
g_t = dE/dh_t.  For edge j of t (cells A -> B, neighbour u) the Voronoi edge direction is
n_j, the perimeter/tension derivative is n_j, and the area derivatives
(1/2) R(h_next - h_prev) (R the rotation by +90 degrees) reduce with
h_u - r_A = e_j / 2 - s_u n_j and h_u - r_B = -e_j / 2 - s_u n_j to

    g_t = sum_j [kappa_j + (alpha_A + alpha_B) |e_j| / 2] n_j + (alpha_A - alpha_B) s_u u_j,

with alpha_c = kA (a_c - a0), kappa_j = 2 (p_A - p0) + 2 (p_B - p0) + gamma_f [type_A !=
type_B], u_j = e_j / |e_j| and n_j = R u_j.  The unit vectors come from the Delaunay
edge, never from the difference of two nearly coincident circumcentres, so near-four-fold
vertices need no clamping.  The circumcentre Jacobian is rank one per corner
(differentiate 2 a.c = |a|^2 and 2 b.c = |b|^2): dc/da = (b_y, -b_x)^T (a - c)^T / det
and dc/db = (-a_y, a_x)^T (b - c)^T / det, so the triangle's forces on its corners are

    f_1 = -(g x b) / det (a - c),   f_2 = -(a x g) / det (b - c),   f_0 = -g - f_1 - f_2.

Work is split into a fixed number C of contiguous chunks of triangles (and of cells);
each chunk sums its triangles' contributions per cell into its own buffer, in triangle
order, and the buffers are then added per cell in chunk order.  Every stage is one
function of the chunk index (``_*_chunk``), which the drivers (``_voronoi_compute``,
``_voronoi_energy``) run over the chunks either in a serial loop or in parallel
(``prange``, ``parallel=True``).  C is fixed by the caller, not by the number of threads,
so both ways and any number of threads give identical results, bit for bit.

All kernels use Numba's ``error_model="numpy"``: a division by zero (a degenerate
triangle) gives inf / nan instead of raising, and such triangles are counted.

Readable references: ``tests/naive_voronoi.py`` (scipy.spatial.Voronoi on a 3x3 tiling,
finite differences, and a per-cell ring implementation with the circumcentre Jacobian of
Bi et al., PRX 6, 021011 (2016)).
"""

import numba
import numpy as np

#: A triangle is degenerate (collinear or coincident corners, or inverted) when
#: det <= DEGENERATE_TOL (|a|^2 + |b|^2), i.e. the sine of an angle is below ~1e-12.
DEGENERATE_TOL = 1e-12

# Columns of the per-triangle geometry array ``geom`` (T, 8): displacements a, b of
# corners 1, 2 from corner 0, circumcentre c relative to corner 0, det = a x b (one
# spare column: a row is one 64-byte cache line).
G_AX, G_AY, G_BX, G_BY, G_CX, G_CY, G_DET = 0, 1, 2, 3, 4, 5, 6
N_GEOM = 8


@numba.njit(cache=True, error_model="numpy", inline="always")
def _wrap(d, box, half):
    """Minimum image of a displacement with |d| < 1.5 box."""
    if d > half:
        return d - box
    if d < -half:
        return d + box
    return d


@numba.njit(cache=True, error_model="numpy", inline="always")
def _chunk(i, n, n_chunks):
    """Start of chunk i of n items split into n_chunks contiguous chunks."""
    return (i * n) // n_chunks


@numba.njit(cache=True, error_model="numpy", inline="always")
def _neighbour_half_length(svals, tri_nbr, t, u):
    """s of the edge shared by t and u, on u's side."""
    if tri_nbr[u, 1] == t:
        return svals[u, 1]
    if tri_nbr[u, 2] == t:
        return svals[u, 2]
    return svals[u, 0]


# ------------------------------------------------------------------- stage bodies


@numba.njit(cache=True, error_model="numpy")
def _geometry_chunk(ch, positions, box, triangles, types, geom, elen, svals, part_cell, part_tri):
    """Stage 1 on triangle chunk ``ch``: displacements, circumcentre, edge lengths and
    half-lengths s_tj; the per-corner area and perimeter pieces summed into the chunk's
    own per-cell buffer part_cell[ch] (N, 2), the heterotypic length and the number of
    degenerate triangles into part_tri[ch]."""
    half = 0.5 * box
    n_tri = triangles.shape[0]
    n_chunks = part_cell.shape[0]
    acc = part_cell[ch]
    for i in range(acc.shape[0]):
        acc[i, 0] = 0.0
        acc[i, 1] = 0.0
    l_het = 0.0
    n_bad = 0.0
    for t in range(_chunk(ch, n_tri, n_chunks), _chunk(ch + 1, n_tri, n_chunks)):
        i0 = triangles[t, 0]
        i1 = triangles[t, 1]
        i2 = triangles[t, 2]
        x0 = positions[i0, 0]
        y0 = positions[i0, 1]
        ax = _wrap(positions[i1, 0] - x0, box, half)
        ay = _wrap(positions[i1, 1] - y0, box, half)
        bx = _wrap(positions[i2, 0] - x0, box, half)
        by = _wrap(positions[i2, 1] - y0, box, half)
        aa = ax * ax + ay * ay
        bb = bx * bx + by * by
        ab = ax * bx + ay * by
        det = ax * by - ay * bx
        if not det > DEGENERATE_TOL * (aa + bb):
            n_bad += 1.0
        inv = 1.0 / det
        geom[t, G_AX] = ax
        geom[t, G_AY] = ay
        geom[t, G_BX] = bx
        geom[t, G_BY] = by
        geom[t, G_CX] = 0.5 * (by * aa - ay * bb) * inv
        geom[t, G_CY] = 0.5 * (ax * bb - bx * aa) * inv
        geom[t, G_DET] = det
        # edge j is opposite corner j: e0 = b - a, e1 = -b, e2 = a
        l0 = np.sqrt(aa + bb - 2.0 * ab)
        l1 = np.sqrt(bb)
        l2 = np.sqrt(aa)
        elen[t, 0] = l0
        elen[t, 1] = l1
        elen[t, 2] = l2
        # s_j = |e_j| cot(theta_j) / 2
        s0 = 0.5 * l0 * ab * inv
        s1 = 0.5 * l1 * (aa - ab) * inv
        s2 = 0.5 * l2 * (bb - ab) * inv
        svals[t, 0] = s0
        svals[t, 1] = s1
        svals[t, 2] = s2
        q0 = 0.25 * l0 * s0
        q1 = 0.25 * l1 * s1
        q2 = 0.25 * l2 * s2
        # corner k owns the pieces of the two edges j != k
        acc[i0, 0] += q1 + q2
        acc[i1, 0] += q2 + q0
        acc[i2, 0] += q0 + q1
        acc[i0, 1] += s1 + s2
        acc[i1, 1] += s2 + s0
        acc[i2, 1] += s0 + s1
        k0 = types[i0]
        k1 = types[i1]
        k2 = types[i2]
        if k1 != k2:
            l_het += s0
        if k2 != k0:
            l_het += s1
        if k0 != k1:
            l_het += s2
    part_tri[ch, 0] = l_het
    part_tri[ch, 1] = n_bad


@numba.njit(cache=True, error_model="numpy")
def _shapes_chunk(ch, part_cell, ka, a0, p0, areas, perimeters, coef, part_energy):
    """Stage 2 on cell chunk ``ch``: areas and perimeters (chunk buffers added in chunk
    order), coef[:, 0] = kA (a - a0), coef[:, 1] = 2 (p - p0), and the chunk's quadratic
    energy in part_energy[ch]."""
    n_chunks = part_cell.shape[0]
    n_cells = part_cell.shape[1]
    e = 0.0
    for i in range(_chunk(ch, n_cells, n_chunks), _chunk(ch + 1, n_cells, n_chunks)):
        a = part_cell[0, i, 0]
        p = part_cell[0, i, 1]
        for k in range(1, n_chunks):
            a += part_cell[k, i, 0]
            p += part_cell[k, i, 1]
        areas[i] = a
        perimeters[i] = p
        da = a - a0
        dp = p - p0
        e += ka * da * da + dp * dp
        coef[i, 0] = ka * da
        coef[i, 1] = 2.0 * dp
    part_energy[ch] = e


@numba.njit(cache=True, error_model="numpy")
def _forces_chunk(ch, triangles, tri_nbr, types, geom, elen, svals, coef, gamma_f, part_force):
    """Stage 3 on triangle chunk ``ch``: g_t = dE/dh_t and the forces on the triangle's
    corners, summed into the chunk's own per-cell buffer part_force[ch] (N, 2)."""
    n_tri = triangles.shape[0]
    n_chunks = part_force.shape[0]
    acc = part_force[ch]
    for i in range(acc.shape[0]):
        acc[i, 0] = 0.0
        acc[i, 1] = 0.0
    for t in range(_chunk(ch, n_tri, n_chunks), _chunk(ch + 1, n_tri, n_chunks)):
        ax = geom[t, G_AX]
        ay = geom[t, G_AY]
        bx = geom[t, G_BX]
        by = geom[t, G_BY]
        cx = geom[t, G_CX]
        cy = geom[t, G_CY]
        det = geom[t, G_DET]
        gx = 0.0
        gy = 0.0
        for j in range(3):
            ca = triangles[t, (j + 1) % 3]
            cb = triangles[t, (j + 2) % 3]
            # half-length of the same edge on the neighbour's side (inlined by hand:
            # a helper function here costs a factor 2-4)
            u = tri_nbr[t, j]
            s_u = svals[u, 0]
            if tri_nbr[u, 1] == t:
                s_u = svals[u, 1]
            elif tri_nbr[u, 2] == t:
                s_u = svals[u, 2]
            if j == 0:
                ex = bx - ax
                ey = by - ay
            elif j == 1:
                ex = -bx
                ey = -by
            else:
                ex = ax
                ey = ay
            le = elen[t, j]
            inv_l = 1.0 / le
            ux = ex * inv_l
            uy = ey * inv_l
            alpha_a = coef[ca, 0]
            alpha_b = coef[cb, 0]
            kappa = coef[ca, 1] + coef[cb, 1]
            if types[ca] != types[cb]:
                kappa += gamma_f
            cn = kappa + 0.5 * (alpha_a + alpha_b) * le
            ce = (alpha_a - alpha_b) * s_u
            # n_j = R(u_j) = (-uy, ux)
            gx += ce * ux - cn * uy
            gy += ce * uy + cn * ux
        inv = 1.0 / det
        w1 = (gx * by - gy * bx) * inv
        w2 = (ax * gy - ay * gx) * inv
        f1x = -w1 * (ax - cx)
        f1y = -w1 * (ay - cy)
        f2x = -w2 * (bx - cx)
        f2y = -w2 * (by - cy)
        i0 = triangles[t, 0]
        i1 = triangles[t, 1]
        i2 = triangles[t, 2]
        acc[i0, 0] += -gx - f1x - f2x
        acc[i0, 1] += -gy - f1y - f2y
        acc[i1, 0] += f1x
        acc[i1, 1] += f1y
        acc[i2, 0] += f2x
        acc[i2, 1] += f2y


@numba.njit(cache=True, error_model="numpy")
def _sum_forces_chunk(ch, part_force, forces):
    """Stage 4 on cell chunk ``ch``: F_i = sum of the chunk buffers, in chunk order."""
    n_chunks = part_force.shape[0]
    n_cells = part_force.shape[1]
    for i in range(_chunk(ch, n_cells, n_chunks), _chunk(ch + 1, n_cells, n_chunks)):
        fx = part_force[0, i, 0]
        fy = part_force[0, i, 1]
        for k in range(1, n_chunks):
            fx += part_force[k, i, 0]
            fy += part_force[k, i, 1]
        forces[i, 0] = fx
        forces[i, 1] = fy


@numba.njit(cache=True, error_model="numpy")
def _total(part_energy, part_tri, scalars):
    """scalars = (E_quad, L_het, n_degenerate), chunk sums added in chunk order."""
    e_quad = 0.0
    l_het = 0.0
    n_bad = 0.0
    for ch in range(part_energy.shape[0]):
        e_quad += part_energy[ch]
        l_het += part_tri[ch, 0]
        n_bad += part_tri[ch, 1]
    scalars[0] = e_quad
    scalars[1] = l_het
    scalars[2] = n_bad


# ------------------------------------------------------------------- parallel stages
# One parallel function per stage: each stage needs all chunks of the previous one.


@numba.njit(cache=True, error_model="numpy", parallel=True)
def _geometry_par(positions, box, triangles, types, geom, elen, svals, part_cell, part_tri):
    for ch in numba.prange(part_cell.shape[0]):
        _geometry_chunk(
            ch, positions, box, triangles, types, geom, elen, svals, part_cell, part_tri
        )


@numba.njit(cache=True, error_model="numpy", parallel=True)
def _shapes_par(part_cell, ka, a0, p0, areas, perimeters, coef, part_energy):
    for ch in numba.prange(part_cell.shape[0]):
        _shapes_chunk(ch, part_cell, ka, a0, p0, areas, perimeters, coef, part_energy)


@numba.njit(cache=True, error_model="numpy", parallel=True)
def _forces_par(triangles, tri_nbr, types, geom, elen, svals, coef, gamma_f, part_force):
    for ch in numba.prange(part_force.shape[0]):
        _forces_chunk(ch, triangles, tri_nbr, types, geom, elen, svals, coef, gamma_f, part_force)


@numba.njit(cache=True, error_model="numpy", parallel=True)
def _sum_forces_par(part_force, forces):
    for ch in numba.prange(part_force.shape[0]):
        _sum_forces_chunk(ch, part_force, forces)


# ------------------------------------------------------------------- drivers


@numba.njit(cache=True, error_model="numpy")
def _voronoi_energy(
    parallel,
    positions,
    box,
    triangles,
    types,
    ka,
    a0,
    p0,
    geom,
    elen,
    svals,
    part_cell,
    part_tri,
    part_energy,
    areas,
    perimeters,
    coef,
    scalars,
):
    """Stages 1-2: areas, perimeters, per-cell coefficients and
    scalars = (E_quad, L_het, n_degenerate).  ``parallel`` selects the prange stages."""
    n_chunks = part_cell.shape[0]
    if parallel:
        _geometry_par(positions, box, triangles, types, geom, elen, svals, part_cell, part_tri)
        _shapes_par(part_cell, ka, a0, p0, areas, perimeters, coef, part_energy)
    else:
        for ch in range(n_chunks):
            _geometry_chunk(
                ch, positions, box, triangles, types, geom, elen, svals, part_cell, part_tri
            )
        for ch in range(n_chunks):
            _shapes_chunk(ch, part_cell, ka, a0, p0, areas, perimeters, coef, part_energy)
    _total(part_energy, part_tri, scalars)


@numba.njit(cache=True, error_model="numpy")
def _voronoi_compute(
    parallel,
    positions,
    box,
    triangles,
    tri_nbr,
    types,
    ka,
    a0,
    p0,
    gamma_f,
    geom,
    elen,
    svals,
    part_cell,
    part_tri,
    part_energy,
    coef,
    part_force,
    areas,
    perimeters,
    forces,
    scalars,
):
    """All four stages.  Writes areas, perimeters, forces (for tension gamma_f per unit
    heterotypic length in the force) and scalars = (E_quad, L_het, n_degenerate).

    Work arrays: geom (T, N_GEOM), elen (T, 3), svals (T, 3), part_cell (C, N, 2),
    part_tri (C, 2), part_energy (C,), coef (N, 2), part_force (C, N, 2), with C the
    number of chunks; results depend on C, not on ``parallel`` nor the number of threads.
    """
    _voronoi_energy(
        parallel,
        positions,
        box,
        triangles,
        types,
        ka,
        a0,
        p0,
        geom,
        elen,
        svals,
        part_cell,
        part_tri,
        part_energy,
        areas,
        perimeters,
        coef,
        scalars,
    )
    if parallel:
        _forces_par(triangles, tri_nbr, types, geom, elen, svals, coef, gamma_f, part_force)
        _sum_forces_par(part_force, forces)
    else:
        for ch in range(part_force.shape[0]):
            _forces_chunk(
                ch, triangles, tri_nbr, types, geom, elen, svals, coef, gamma_f, part_force
            )
        for ch in range(part_force.shape[0]):
            _sum_forces_chunk(ch, part_force, forces)


@numba.njit(cache=True, error_model="numpy")
def _voronoi_edges(triangles, tri_nbr, svals, cells, tris, lengths):
    """Each Voronoi edge once (t < u): cells (A, B), triangles (t, u) and its length
    s_t + s_u = |e| (cot_t + cot_u) / 2.  Returns the number of edges written."""
    m = 0
    for t in range(triangles.shape[0]):
        for j in range(3):
            u = tri_nbr[t, j]
            if u < t:
                continue
            cells[m, 0] = triangles[t, (j + 1) % 3]
            cells[m, 1] = triangles[t, (j + 2) % 3]
            tris[m, 0] = t
            tris[m, 1] = u
            lengths[m] = svals[t, j] + _neighbour_half_length(svals, tri_nbr, t, u)
            m += 1
    return m

"""Voronoi forces are -grad E: central finite differences of the energy.

Three energies are differentiated: the public ``evaluate`` (a fresh periodic Delaunay
triangulation at every displaced configuration, i.e. the true Voronoi energy), the
kernel's energy on a fixed triangulation (smooth even through four-fold vertices), and
the scipy.spatial.Voronoi energy of ``tests/naive_voronoi.py`` (independent geometry).
Error measure: max |F - F_fd| / max |F_fd| over all cells and components.
"""

import numpy as np
import pytest

from interfacelab.models.triangulation import build_periodic_delaunay, neighbours_from_triangles
from interfacelab.models.voronoi import TENSION_CONVENTIONS, VoronoiForces, evaluate
from tests import naive_voronoi as nv

L = 10.0
STEP = 1e-6
FD_RTOL = 1e-6


def _config(name, seed):
    if name == "uniform":
        pos = np.random.default_rng(seed).uniform(0, L, (100, 2))
    elif name == "jittered":  # like the cellGPU reference case
        pos = nv.jittered_lattice(10, 0.35, seed)
    elif name == "near-four-fold":
        pos = nv.jittered_lattice(10, 1e-3, seed)
    else:
        raise ValueError(name)
    return pos, nv.strip_types(pos, L)


def _rel_err(f, f_ref):
    return np.abs(f - f_ref).max() / np.abs(f_ref).max()


@pytest.fixture(scope="module", params=["uniform", "jittered", "near-four-fold"])
def fd_case(request):
    """A strip-typed configuration and -grad E_quad, -grad L_het by central differences of
    ``evaluate`` (fresh triangulation for every displacement)."""
    pos, types = _config(request.param, seed=21)
    params = {"ka": 1.2, "a0": 1.0, "p0": 3.8}

    def parts(x):
        ev = evaluate(x, types, L, **params)
        return np.array([ev.energy_quad, ev.line_length])

    fd = nv.fd_forces(parts, pos, STEP)
    return request.param, pos, types, params, fd[..., 0], fd[..., 1]


@pytest.mark.parametrize("gamma0", [0.0, 0.2])
@pytest.mark.parametrize("convention", TENSION_CONVENTIONS)
def test_forces_are_minus_grad_energy(fd_case, gamma0, convention):
    name, pos, types, params, fd_quad, fd_lhet = fd_case
    ev = evaluate(pos, types, L, gamma0=gamma0, tension_convention=convention, **params)
    multiplier = 2.0 if convention == "cellgpu" else 1.0
    fd = fd_quad + multiplier * gamma0 * fd_lhet
    err = _rel_err(ev.forces, fd)
    assert err < FD_RTOL, f"{name}: relative FD error {err:.2e}"
    if gamma0 > 0:
        # and not the other convention (the two differ by gamma0 grad L_het)
        wrong = fd_quad + (3.0 - multiplier) * gamma0 * fd_lhet
        assert _rel_err(ev.forces, wrong) > 1e-3


def test_line_tension_force_alone(fd_case):
    _, pos, types, params, fd_quad, fd_lhet = fd_case
    e0 = evaluate(pos, types, L, gamma0=0.0, **params)
    e1 = evaluate(pos, types, L, gamma0=1.0, **params)
    assert _rel_err(e1.forces - e0.forces, fd_lhet) < 1e-5
    assert np.abs(fd_lhet[types == types[0]]).max() > 0  # the interfaces do pull


@pytest.mark.parametrize("jitter", [0.0, 1e-9, 1e-6])
@pytest.mark.parametrize("gamma0", [0.0, 0.2])
def test_fixed_triangulation_through_four_fold_vertices(jitter, gamma0):
    # Square lattice with every vertex (nearly) four-fold, one fixed triangulation: the
    # kernel's energy (signed edge lengths) is smooth there, and its forces are its gradient.
    side = 10
    pos = nv.jittered_lattice(side, jitter, 3)
    # breathe the lattice so that forces do not vanish
    pos = (pos + 0.05 * np.sin(2 * np.pi * pos[:, ::-1] / side)) % side
    types = nv.strip_types(pos, side)
    tri = nv.square_lattice_triangulation(side)
    nbr = neighbours_from_triangles(tri)
    m = VoronoiForces(side * side, types, float(side), gamma0=gamma0, p0=3.9)
    m.compute(pos, tri, nbr)
    forces = m.forces.copy()

    def energy(x):
        e_quad, l_het = m.energy(x, tri)
        return e_quad + gamma0 * l_het

    fd = nv.fd_forces(energy, pos, 1e-6)
    assert np.abs(forces).max() > 1e-2
    assert _rel_err(forces, fd) < FD_RTOL


@pytest.mark.parametrize("name", ["uniform", "jittered"])
def test_forces_match_fd_of_scipy_energy_subset(name):
    # FD of the scipy.spatial.Voronoi energy (no code shared with the kernels) for 12 cells
    pos, types = _config(name, seed=8)
    ev = evaluate(pos, types, L, gamma0=0.2)
    cells = np.random.default_rng(0).choice(100, size=12, replace=False)
    fd = np.empty((12, 2))
    for k, i in enumerate(cells):
        for d in range(2):
            x = pos.copy()
            x[i, d] += STEP
            ep = nv.voronoi_energy(x, types, L, gamma0=0.2)[0]
            x[i, d] -= 2 * STEP
            em = nv.voronoi_energy(x, types, L, gamma0=0.2)[0]
            fd[k, d] = -(ep - em) / (2 * STEP)
    assert np.abs(ev.forces[cells] - fd).max() < FD_RTOL * np.abs(ev.forces).max()


def test_descent_lowers_energy():
    pos, types = _config("uniform", seed=4)
    ev = evaluate(pos, types, L, gamma0=0.2)
    step = 1e-6 / np.abs(ev.forces).max()
    ev2 = evaluate(pos + step * ev.forces, types, L, gamma0=0.2)
    de = ev2.energy - ev.energy
    assert de < 0
    assert de == pytest.approx(-step * np.sum(ev.forces**2), rel=1e-3)


@pytest.mark.physics
@pytest.mark.parametrize("name", ["uniform", "jittered"])
def test_forces_match_fd_of_scipy_energy_all(name):
    pos, types = _config(name, seed=8)
    for gamma0 in (0.0, 0.2):
        ev = evaluate(pos, types, L, gamma0=gamma0)
        fd = nv.fd_forces(lambda x, g=gamma0: nv.voronoi_energy(x, types, L, gamma0=g)[0], pos)
        assert _rel_err(ev.forces, fd) < FD_RTOL


@pytest.mark.physics
def test_large_system_ring_reference_and_fd_subset():
    side = 40
    pos = nv.jittered_lattice(side, 0.4, 5)
    types = nv.strip_types(pos, side)
    box = float(side)
    tri, nbr = build_periodic_delaunay(pos, box)
    m = VoronoiForces(side * side, types, box, gamma0=0.2, tension_convention="cellgpu")
    m.compute(pos, tri, nbr)
    f, areas, _ = nv.ring_forces(pos, types, box, tri, gamma_force=0.4)
    assert _rel_err(m.forces, f) < 1e-12
    assert abs(m.areas.sum() - box * box) < 1e-9
    cells = np.random.default_rng(1).choice(side * side, size=20, replace=False)
    for i in cells:
        for d in range(2):
            x = pos.copy()
            x[i, d] += STEP
            ep = evaluate(x, types, box, gamma0=0.2).energy_double
            x[i, d] -= 2 * STEP
            em = evaluate(x, types, box, gamma0=0.2).energy_double
            assert abs(m.forces[i, d] + (ep - em) / (2 * STEP)) < FD_RTOL * np.abs(f).max()

"""Long runs of the kept-Delaunay triangulation (``pytest -m physics``).

Brownian moves of sigma = sqrt(2 kT dt) = 0.01 per coordinate (kT = 0.005, dt = 0.01)
at unit density, repaired after every step; every 1000 steps the maintained
triangulation must have the neighbour sets of a fresh scipy build of the same points,
all triangles counter-clockwise, symmetric links, T = 2N and V - E + F = 0.
"""

import numpy as np
import pytest

from interfacelab.models.delaunay import DelaunayState
from tests.unit.test_delaunay import (
    assert_same_as_fresh_build,
    assert_valid_triangulation,
    brownian_run,
    min_image,
    poisson_state,
    ref_empty_circumcircles,
    square_lattice,
)

pytestmark = pytest.mark.physics

SIGMA = (2 * 0.005 * 0.01) ** 0.5


def test_brownian_10k_steps_poisson_points():
    rng, pos, state = poisson_state(n=400, box=20.0, seed=21)
    rate = brownian_run(state, pos, 20.0, rng, steps=10_000, sigma=SIGMA, check_every=1000)
    assert state.n_rebuilds == 0
    assert 10.0 < rate < 100.0  # free points: ~40 flips per step per 1000 cells


def test_brownian_10k_steps_tethered_hexagonal_sheet():
    """A fluid-like sheet: points loosely tethered to a (slightly strained) hexagonal lattice.

    The offset from the site relaxes by 5e-4 per step: rms offset 0.32 spacing.
    """
    nx, ny = 26, 30  # box 26 x 25.98, stretched to a square of side 26
    box = 26.0
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    sites = np.column_stack([(i + 0.5 * (j % 2)).ravel(), (j * box / ny).ravel()])
    rng = np.random.default_rng(22)
    tether = 5e-4
    pos = (sites + SIGMA / np.sqrt(2 * tether) * rng.standard_normal(sites.shape)) % box
    state = DelaunayState(pos, box)
    n = pos.shape[0]
    for step in range(1, 10_001):
        pos += -tether * min_image(pos - sites, box) + SIGMA * rng.standard_normal(pos.shape)
        pos %= box
        state.repair(pos)
        if step % 1000 == 0:
            assert state.is_delaunay(pos)
            assert_valid_triangulation(pos, box, state.triangles, state.tri_nbr)
            assert_same_as_fresh_build(pos, box, state.triangles)
    assert state.n_rebuilds == 0
    assert 0.1 < state.n_flips / 10_000 / n * 1000 < 40.0


def test_brownian_10k_steps_tethered_square_lattice():
    """Four-fold vertices everywhere: near-cocircular quads flip back and forth."""
    box = 20.0
    lat = square_lattice(20)
    rng = np.random.default_rng(23)
    pos = lat.copy()
    state = DelaunayState(pos, box)
    for step in range(1, 10_001):
        pos += -0.05 * min_image(pos - lat, box) + SIGMA * rng.standard_normal(pos.shape)
        pos %= box
        state.repair(pos)
        if step % 1000 == 0:
            assert state.is_delaunay(pos)
            assert ref_empty_circumcircles(pos, box, state.triangles) == 0
            assert_valid_triangulation(pos, box, state.triangles, state.tri_nbr)
            assert_same_as_fresh_build(pos, box, state.triangles)
    assert state.n_rebuilds == 0


def test_large_moves_many_steps():
    rng, pos, state = poisson_state(n=400, box=20.0, seed=24)
    for step in range(1, 301):
        pos += 0.3 * rng.standard_normal(pos.shape)
        pos %= 20.0
        state.repair(pos)
        assert state.is_delaunay(pos)
        if step % 10 == 0:
            assert_valid_triangulation(pos, 20.0, state.triangles, state.tri_nbr)
            assert_same_as_fresh_build(pos, 20.0, state.triangles)
    assert state.n_rebuilds == 0 and state.n_replays == 300


def test_brownian_larger_sheet():
    rng, pos, state = poisson_state(n=1600, box=40.0, seed=25)
    brownian_run(state, pos, 40.0, rng, steps=10_000, sigma=SIGMA, check_every=2500)
    assert state.n_rebuilds == 0

"""Brownian noise drawn in blocks (``interfacelab.models._integrators``).

The noise of block b (points b*64 .. b*64+63) at step s is stream s * ceil(N/64) + b of
``_rng``; these tests check that the integrator draws exactly that, that the draws are
unit Gaussians independent across points, blocks, steps and the two coordinates, and
that the result does not depend on the number of threads.
"""

import numba
import numpy as np
import pytest
from scipy import stats

from interfacelab.models import _integrators as _i
from interfacelab.models import _rng

SEED = 20261217


def _xi(n, step, seed=SEED):
    out = np.empty((n, 2))
    _i._fill_block_noise(np.uint64(seed), np.uint64(step), out, *_rng.ZIG_NORMAL)
    return out


def _move(positions, forces, box, dt, noise, seed, step):
    stats_ = np.array([0.0, 0.0, 0.0, np.inf, np.inf])
    states = np.zeros((positions.shape[0], 4), dtype=np.uint64)
    calm = _i._brownian_move(
        positions, forces, box, dt, noise, seed, step, states, *_rng.ZIG_NORMAL, stats_
    )
    return calm, stats_


def test_block_count_and_stream_index():
    assert _i.NOISE_BLOCK == 64
    assert [_i.noise_blocks(n) for n in (1, 63, 64, 65, 128, 1000)] == [1, 1, 1, 2, 2, 16]
    # step s, block b -> s * ceil(N / 64) + b, below the regions of the other draws
    assert _i.block_stream(1000, 0, 0) == 0
    assert _i.block_stream(1000, 3, 5) == 3 * 16 + 5
    assert _i.block_stream(10**6, 10**9, 15624) < 2**60 < _i.MAXWELL_STREAM == 2**62


@pytest.mark.parametrize("n", [1, 64, 100, 1000])
def test_blocks_are_the_documented_streams(n):
    step = 7
    xi = _xi(n, step)
    for b in range(_i.noise_blocks(n)):
        lo, hi = b * 64, min((b + 1) * 64, n)
        ref = np.empty(2 * (hi - lo))
        index = np.uint64(_i.block_stream(n, step, b))
        _rng._fill_normal(np.uint64(SEED), index, ref, *_rng.ZIG_NORMAL)
        # the points of a block in order, x before y
        np.testing.assert_array_equal(xi[lo:hi].ravel(), ref)


def test_brownian_move_adds_the_block_noise():
    n, box, dt, noise, step = 1000, 1024.0, 0.01, 0.05, 12
    rng = np.random.default_rng(3)
    pos = 512.0 + rng.uniform(-1.0, 1.0, (n, 2))
    forces = rng.normal(size=(n, 2))
    start = pos.copy()
    calm, st = _move(pos, forces, box, dt, noise, SEED, step)
    assert calm and st[0] == 0
    # r + (F dt + noise xi), as the kernel sums it: the same bits
    np.testing.assert_array_equal(pos, start + (dt * forces + noise * _xi(n, step)))
    d2 = np.sum((dt * forces + noise * _xi(n, step)) ** 2, axis=1)
    assert st[1] == pytest.approx(d2.max(), rel=1e-14)
    assert st[2] == pytest.approx(d2.sum(), rel=1e-12)
    # no noise at kT = 0: the drift alone, no draw
    pos = start.copy()
    _move(pos, forces, box, dt, 0.0, SEED, step)
    np.testing.assert_array_equal(pos, start + dt * forces)


@pytest.fixture(scope="module")
def noise_sample():
    # N = 1000: 15 full blocks and a last one of 40 points; 400 steps
    return np.stack([_xi(1000, s) for s in range(400)])  # (steps, N, 2)


def test_block_noise_moments(noise_sample):
    x = noise_sample.ravel()  # 800 000 draws
    se = 1.0 / np.sqrt(x.size)
    assert abs(x.mean()) < 4 * se
    assert abs(x.var() - 1.0) < 4 * np.sqrt(2.0) * se
    assert abs(stats.skew(x)) < 4 * np.sqrt(6.0) * se
    assert abs(stats.kurtosis(x)) < 4 * np.sqrt(24.0) * se
    assert stats.kstest(x, "norm").pvalue > 1e-3
    # every point (first, last of a block, the short last block) has unit variance
    per_point = noise_sample.var(axis=(0, 2))  # 800 draws each
    assert abs(per_point.mean() - 1.0) < 0.01
    for i in (0, 63, 64, 127, 960, 999):
        assert abs(per_point[i] - 1.0) < 5 * np.sqrt(2.0 / 800)


def _corr(a, b):
    return float(np.corrcoef(a.ravel(), b.ravel())[0, 1])


def test_block_noise_independent(noise_sample):
    xi = noise_sample
    lim = 5.0 / np.sqrt(xi[:, :, 0].size)  # 5 sigma of a correlation of 400 000 pairs
    assert abs(_corr(xi[:, :, 0], xi[:, :, 1])) < lim  # x and y of a point
    assert abs(_corr(xi[1:], xi[:-1])) < 5.0 / np.sqrt(xi[1:].size)  # consecutive steps
    assert abs(_corr(xi[:, 1:], xi[:, :-1])) < 5.0 / np.sqrt(xi[:, 1:].size)  # next point
    # the same slot of neighbouring blocks, and the last point of one block with the
    # first of the next (stream s*16+b and s*16+b+1; the step's last block and the next
    # step's first are adjacent streams too)
    a = xi[:, 0:960].reshape(400, 15, 64, 2)
    lim = 5.0 / np.sqrt(a[:, 1:].size)
    assert abs(_corr(a[:, 1:], a[:, :-1])) < lim
    assert abs(_corr(a[:, 1:, 0], a[:, :-1, 63])) < 5.0 / np.sqrt(a[:, 1:, 0].size)
    assert abs(_corr(xi[1:, 0], xi[:-1, 999])) < 5.0 / np.sqrt(xi[1:, 0].size)
    # no two blocks or steps repeat a stream
    flat = xi.reshape(-1, 2)
    assert np.unique(flat[:, 0]).size == flat.shape[0]


def test_seed_changes_every_block():
    a, b = _xi(1000, 5, seed=1), _xi(1000, 5, seed=2)
    for blk in range(16):
        assert not np.any(a[blk * 64 : (blk + 1) * 64] == b[blk * 64 : (blk + 1) * 64])


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 Numba threads")
def test_same_bits_with_one_and_two_threads():
    n, box = 5000, 70.0
    rng = np.random.default_rng(5)
    start = rng.uniform(0.0, box, (n, 2))
    forces = rng.normal(size=(n, 2))
    old = numba.get_num_threads()
    out = {}
    try:
        for threads in (1, 2):
            numba.set_num_threads(threads)
            pos = start.copy()
            for step in range(20):
                _move(pos, forces, box, 0.01, 0.1, SEED, step)
            out[threads] = pos
    finally:
        numba.set_num_threads(old)
    np.testing.assert_array_equal(out[1], out[2])


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 Numba threads")
def test_vertex_run_same_bits_with_one_and_two_threads_and_resumed():
    from dataclasses import replace

    from interfacelab.models.vertex_dynamics import VertexSimulation
    from interfacelab.models.vertex_network import vertex_network_from_points
    from interfacelab.models.voronoi_dynamics import random_positions, strip_types

    n = 1024  # >= PARALLEL_MIN_CELLS: run() keeps the threads, the forces run in parallel
    box = float(np.sqrt(n))
    pos = random_positions(n, box, 4)
    net = vertex_network_from_points(pos, box)
    kw = dict(dt=0.01, kt=0.01, p0=3.8, gamma0=0.1, seed=9)

    def make(network, **extra):
        return VertexSimulation(network, strip_types(pos, box), **kw, **extra)

    old = numba.get_num_threads()
    runs = {}
    try:
        for threads in (1, 2):
            numba.set_num_threads(threads)
            sim = make(net)
            sim.run(60)
            runs[threads] = sim
        # resumed: 30 steps, a new simulation from that state, 30 more
        numba.set_num_threads(2)
        first = make(net)
        first.run(30)
        state = replace(first.network, vertices=first.network.vertices.copy())
        second = make(state, step=first.step, time=first.time, n_t1=first.n_t1)
        second.run(30)
    finally:
        numba.set_num_threads(old)
    one, two = runs[1], runs[2]
    assert one.n_t1 == two.n_t1 == second.n_t1
    np.testing.assert_array_equal(one.vertices, two.vertices)
    np.testing.assert_array_equal(one.network.cell_vertices, two.network.cell_vertices)
    np.testing.assert_array_equal(one.vertices, second.vertices)
    assert one.energy == two.energy == second.energy

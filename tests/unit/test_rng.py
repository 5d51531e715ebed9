"""xoshiro256**, SplitMix64 seeding and the ziggurat samplers of ``interfacelab.models._rng``."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from interfacelab.models import _rng

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import naive_bridge as nb  # noqa: E402

N_BIG = 10_000_000  # tail probabilities
N_KS = 1_000_000


def _normals(seed, index, n):
    out = np.empty(n)
    _rng._fill_normal(np.uint64(seed), np.uint64(index), out, *_rng.ZIG_NORMAL)
    return out


def _exponentials(seed, index, n):
    out = np.empty(n)
    _rng._fill_exponential(np.uint64(seed), np.uint64(index), out, *_rng.ZIG_EXP)
    return out


@pytest.fixture(scope="module")
def big_normal():
    return _normals(20240611, 0, N_BIG)


@pytest.fixture(scope="module")
def big_exponential():
    return _exponentials(20240611, 1, N_BIG)


# ----------------------------------------------------------------------------- generators


def test_xoshiro_reference_vector():
    # state {1, 2, 3, 4}: the reference C implementation's first outputs
    state = np.array([1, 2, 3, 4], dtype=np.uint64)
    got = [int(_rng._next_u64(state)) for _ in range(4)]
    assert got == [11520, 0, 1509978240, 1215971899390074240]


def test_splitmix64_reference_vector():
    # splitmix64.c seeded with 1234567
    x = np.uint64(1234567)
    got = []
    for _ in range(5):
        x, out = _rng._splitmix64_next(np.uint64(x))
        got.append(int(out))
    assert got == [
        6457827717110365317,
        3203168211198807973,
        9817491932198370423,
        4593380528125082431,
        16408922859458223821,
    ]
    assert got == nb.splitmix64_outputs(1234567, 5)


@pytest.mark.parametrize(("seed", "index"), [(0, 0), (1, 0), (0, 1), (2**64 - 1, 2**63 - 1)])
def test_stream_matches_python_reference(seed, index):
    out = np.empty(2000, dtype=np.uint64)
    _rng._fill_u64(np.uint64(seed), np.uint64(index), out)
    ref = nb.Xoshiro256ss.from_stream(seed, index)
    assert [int(v) for v in out] == [ref.next_u64() for _ in range(out.size)]


def test_streams_reproducible_and_distinct():
    def first(seed, index):
        out = np.empty(8, dtype=np.uint64)
        _rng._fill_u64(np.uint64(seed), np.uint64(index), out)
        return out

    np.testing.assert_array_equal(first(5, 7), first(5, 7))
    firsts = {tuple(first(s, i)) for s in range(4) for i in range(64)}
    assert len(firsts) == 4 * 64
    state = np.empty(4, dtype=np.uint64)
    _rng._seed_stream(np.uint64(0), np.uint64(0), state)
    assert state.any()


def test_adjacent_streams_uncorrelated():
    x = _normals(3, 10, 200_000)
    y = _normals(3, 11, 200_000)
    assert abs(np.corrcoef(x, y)[0, 1]) < 4.0 / math.sqrt(x.size)


def test_unit_conversions_edges():
    top = np.uint64(2**64 - 1)
    assert _rng._u64_to_unit_co(np.uint64(0)) == 0.0
    assert _rng._u64_to_unit_co(top) == 1.0 - 2.0**-53
    assert _rng._u64_to_unit_oc(np.uint64(0)) == 2.0**-53
    assert _rng._u64_to_unit_oc(top) == 1.0


@pytest.mark.parametrize("open_low", [False, True])
def test_uniform_distribution(open_low):
    out = np.empty(N_KS)
    _rng._fill_uniform(np.uint64(4), np.uint64(0), out, open_low)
    assert out.min() > 0.0 if open_low else out.min() >= 0.0
    assert out.max() <= 1.0 if open_low else out.max() < 1.0
    assert stats.kstest(out, "uniform").pvalue > 1e-3


# ----------------------------------------------------------------------------- ziggurat tables


@pytest.mark.parametrize(
    ("tables", "r", "f", "tail"),
    [
        (
            _rng.ZIG_NORMAL,
            _rng.ZIG_NORMAL_R,
            lambda x: math.exp(-0.5 * x * x),
            math.sqrt(math.pi / 2) * math.erfc(_rng.ZIG_NORMAL_R / math.sqrt(2)),
        ),
        (_rng.ZIG_EXP, _rng.ZIG_EXP_R, lambda x: math.exp(-x), math.exp(-_rng.ZIG_EXP_R)),
    ],
    ids=["normal", "exponential"],
)
def test_ziggurat_tables_consistent(tables, r, f, tail):
    k, w, fl = tables
    assert k.dtype == np.uint64 and w.dtype == np.float64 and fl.shape == (256,)
    edges = w[1:] * 2.0**53  # x_1 < ... < x_255 = r
    assert np.all(np.diff(edges) > 0) and edges[-1] == pytest.approx(r, rel=1e-15)
    v = r * f(r) + tail
    # every layer i >= 1 has area x_i (f(x_{i-1}) - f(x_i)) = v; the top one closes the stack
    x1 = edges[0]
    assert x1 * (1.0 - f(x1)) == pytest.approx(v, rel=1e-10)
    areas = edges[1:] * (fl[1:-1] - fl[2:])
    np.testing.assert_allclose(areas, v, rtol=1e-10)
    assert np.all(k[2:] < np.uint64(2**53)) and k[1] == 0


# ----------------------------------------------------------------------------- samplers


def test_normal_matches_python_reference():
    z = _normals(7, 3, 40_000)
    ref = nb.Xoshiro256ss.from_stream(7, 3)
    np.testing.assert_array_equal(z, [ref.normal() for _ in range(z.size)])
    assert (np.abs(z) > _rng.ZIG_NORMAL_R).sum() > 0  # the tail branch ran


def test_exponential_and_laplace_match_python_reference():
    e = _exponentials(8, 2, 40_000)
    ref = nb.Xoshiro256ss.from_stream(8, 2)
    np.testing.assert_array_equal(e, [ref.exponential() for _ in range(e.size)])
    lap = np.empty(40_000)
    _rng._fill_laplace(np.uint64(9), np.uint64(1), lap, *_rng.ZIG_EXP)
    ref = nb.Xoshiro256ss.from_stream(9, 1)
    np.testing.assert_array_equal(lap, [ref.laplace() for _ in range(lap.size)])


@pytest.mark.parametrize("seed", [1, 2])
def test_normal_ks(seed):
    assert stats.kstest(_normals(seed, 0, N_KS), "norm").pvalue > 1e-3


@pytest.mark.parametrize("seed", [1, 2])
def test_exponential_ks(seed):
    assert stats.kstest(_exponentials(seed, 0, N_KS), "expon").pvalue > 1e-3


def test_laplace_ks():
    out = np.empty(N_KS)
    _rng._fill_laplace(np.uint64(3), np.uint64(0), out, *_rng.ZIG_EXP)
    assert stats.kstest(out, "laplace").pvalue > 1e-3


def _assert_count(n_hit, n, p, n_sigma=5.0):
    expected = n * p
    assert abs(n_hit - expected) < n_sigma * math.sqrt(expected), (n_hit, expected)


def test_normal_moments_and_tails(big_normal):
    z = big_normal
    n = z.size
    assert abs(z.mean()) < 5 / math.sqrt(n)
    assert abs(z.var() - 1.0) < 5 * math.sqrt(2.0 / n)
    assert abs(stats.skew(z)) < 5 * math.sqrt(6.0 / n)
    assert abs(stats.kurtosis(z)) < 5 * math.sqrt(24.0 / n)
    for cut in (1.0, 2.0, 3.0, _rng.ZIG_NORMAL_R, 3.65, 4.0, 4.5, 5.0):
        _assert_count((np.abs(z) > cut).sum(), n, math.erfc(cut / math.sqrt(2.0)))
    # both signs of the tail
    _assert_count((z > 4.0).sum(), n, 0.5 * math.erfc(4.0 / math.sqrt(2.0)))
    _assert_count((z < -4.0).sum(), n, 0.5 * math.erfc(4.0 / math.sqrt(2.0)))
    # the tail beyond r follows the normal tail law
    tail = np.abs(z[np.abs(z) > _rng.ZIG_NORMAL_R])
    cdf = lambda x: 1.0 - stats.norm.sf(x) / stats.norm.sf(_rng.ZIG_NORMAL_R)  # noqa: E731
    assert stats.kstest(tail, cdf).pvalue > 1e-3


def test_exponential_moments_and_tails(big_exponential):
    e = big_exponential
    n = e.size
    assert e.min() >= 0.0
    assert abs(e.mean() - 1.0) < 5 / math.sqrt(n)
    assert abs(e.var() - 1.0) < 5 * math.sqrt(8.0 / n)
    assert abs(stats.skew(e) - 2.0) < 0.02
    for cut in (0.5, 2.0, 5.0, _rng.ZIG_EXP_R, 9.0, 12.0):
        _assert_count((e > cut).sum(), n, math.exp(-cut))
    tail = e[e > _rng.ZIG_EXP_R] - _rng.ZIG_EXP_R
    assert stats.kstest(tail, "expon").pvalue > 1e-3

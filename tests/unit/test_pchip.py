"""PCHIP: agreement with Octave interp1(..., 'pchip'), scipy, and the naive reference."""

from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from interfacelab.analysis import _pchip_kernels as kern
from interfacelab.analysis.spectrum import pchip_interpolate, resample_interfaces
from interfacelab.errors import InputError
from tests import naive_spectrum as naive

OCTAVE = Path(__file__).resolve().parents[1] / "data" / "octave"
PCHIP_CASES = [
    "random",
    "monotone",
    "flat_sign",
    "end_zero",
    "end_clip",
    "three_points",
    "two_points",
    "unsorted",
]


def _load(case):
    return [np.loadtxt(OCTAVE / f"pchip_{case}_{s}.txt", ndmin=1) for s in ("y", "x", "yq", "xq")]


def _slopes(y, x):
    d = np.empty_like(y)
    kern._pchip_slopes(y, x, d, 0, y.shape[0])
    return d


@pytest.mark.parametrize("case", PCHIP_CASES)
def test_matches_octave_interp1(case):
    y, x, yq, xq = _load(case)
    got = pchip_interpolate(y, x, yq)
    np.testing.assert_array_equal(np.isnan(got), np.isnan(xq))  # NaN outside, like interp1
    inside = ~np.isnan(xq)
    assert inside.sum() > len(y)
    np.testing.assert_allclose(got[inside], xq[inside], rtol=0, atol=1e-9)


def test_octave_reference_exercises_end_rules():
    # The committed cases really hit both branches of the shape-preserving end-point rule.
    y, x, _, _ = _load("end_zero")
    d = _slopes(y, x)
    assert d[0] == 0.0 and d[-1] == 0.0
    y, x, _, _ = _load("end_clip")
    d = _slopes(y, x)
    del0 = (x[1] - x[0]) / (y[1] - y[0])
    deln = (x[-1] - x[-2]) / (y[-1] - y[-2])
    assert d[0] == pytest.approx(3 * del0) and d[-1] == pytest.approx(3 * deln)
    y, x, _, _ = _load("flat_sign")
    d = _slopes(y, x)
    assert np.count_nonzero(d[1:-1] == 0.0) >= 6  # extrema and flat runs get zero slope


def test_end_rule_values():
    # three-point formula ((2 h1 + h2) del1 - h1 del2) / (h1 + h2), kept when shape allows
    y = np.array([0.0, 1.0, 3.0, 4.0])
    x = np.array([0.0, 1.0, 4.0, 5.0])
    d = _slopes(y, x)
    assert d[0] == pytest.approx(((2 * 1 + 2) * 1.0 - 1 * 1.5) / 3)
    # sign opposite to the first secant -> 0
    d = _slopes(np.arange(4.0), np.array([0.0, 1.0, 6.0, 7.0]))
    assert d[0] == 0.0
    # direction changes and |d| > 3 |del1| -> 3 del1
    d = _slopes(np.arange(4.0), np.array([0.0, 1.0, -9.0, -10.0]))
    assert d[0] == 3.0


def test_two_points_linear():
    got = pchip_interpolate([1.0, 3.0], [2.0, 6.0], [1.0, 1.5, 2.5, 3.0])
    np.testing.assert_allclose(got, [2.0, 3.0, 5.0, 6.0], rtol=0, atol=1e-15)


def test_matches_scipy_random():
    rng = np.random.default_rng(3)
    for _ in range(20):
        m = int(rng.integers(3, 60))
        y = np.cumsum(rng.uniform(0.01, 2.0, m))
        x = rng.normal(size=m) * rng.uniform(0.1, 10)
        yq = np.sort(rng.uniform(y[0], y[-1], 200))
        np.testing.assert_allclose(
            pchip_interpolate(y, x, yq), PchipInterpolator(y, x)(yq), atol=1e-12
        )


def test_shape_preserving():
    rng = np.random.default_rng(4)
    y = np.cumsum(rng.uniform(0.1, 3.0, 30))
    x = np.cumsum(rng.uniform(0.0, 1.0, 30) ** 4)  # monotone, with near-flat parts
    yq = np.linspace(y[0], y[-1], 2000)
    v = pchip_interpolate(y, x, yq)
    assert np.all(np.diff(v) >= -1e-12)
    # between any two nodes the curve stays within their values when one of them is an extremum
    x2 = np.array([0.0, 2.0, 0.0, 2.0, 2.0, -1.0])
    y2 = np.array([0.0, 0.3, 1.7, 2.0, 3.0, 3.2])
    yq2 = np.linspace(0, 3.2, 3201)
    v2 = pchip_interpolate(y2, x2, yq2)
    assert v2.max() <= 2.0 + 1e-12 and v2.min() >= -1.0 - 1e-12
    flat = (yq2 >= 2.0) & (yq2 <= 3.0)
    np.testing.assert_allclose(v2[flat], 2.0, atol=1e-12)


def test_unsorted_and_descending_inputs_are_sorted():
    y = np.array([0.0, 1.0, 2.5, 4.0, 4.5])
    x = np.array([1.0, -1.0, 0.5, 2.0, 0.0])
    yq = np.linspace(0, 4.5, 91)
    ref = pchip_interpolate(y, x, yq)
    np.testing.assert_array_equal(pchip_interpolate(y[::-1], x[::-1], yq), ref)
    p = np.array([3, 0, 4, 1, 2])
    np.testing.assert_array_equal(pchip_interpolate(y[p], x[p], yq), ref)


def test_shape_of_queries_kept():
    out = pchip_interpolate([0.0, 1.0, 2.0], [0.0, 1.0, 0.0], np.zeros((2, 3)) + 0.5)
    assert out.shape == (2, 3)


@pytest.mark.parametrize(
    ("y", "x", "match"),
    [
        ([0.0, 1.0, 1.0], [0.0, 1.0, 2.0], "distinct"),
        ([0.0, 1.0, 2.0], [0.0, 1.0], "equal length"),
        ([0.0], [1.0], "equal length >= 2"),
        ([0.0, np.nan, 2.0], [0.0, 1.0, 2.0], "finite"),
    ],
)
def test_pchip_interpolate_errors(y, x, match):
    with pytest.raises(InputError, match=match):
        pchip_interpolate(y, x, [0.5])


def _random_polylines(rng, n_lines, periodic, period=40.0):
    pts, offs = [], [0]
    for _ in range(n_lines):
        m = int(rng.integers(4, 80))
        if periodic and rng.random() < 0.4:  # one period, sorted, starting anywhere (rotation)
            y = np.sort(rng.uniform(0, period, m)) + rng.uniform(-2, 2) * period
        elif periodic:
            y = rng.uniform(-period, 2 * period, m)  # unwrapped, unsorted, several periods
        else:
            y = np.concatenate(
                [rng.uniform(0, 2, 1), rng.uniform(48, 50, 1), rng.uniform(0, 50, m - 2)]
            )
            y = rng.permutation(y) if rng.random() < 0.5 else np.sort(y)
        x = rng.normal(size=m) * 2
        if m > 6 and rng.random() < 0.3:  # a duplicated y (merged by averaging x)
            y = np.asarray(y).copy()
            y[3] = y[5] + (period if periodic else 0.0)
        pts.append(np.column_stack([y, x]))
        offs.append(offs[-1] + m)
    return np.concatenate(pts), np.array(offs)


@pytest.mark.parametrize("periodic", [True, False])
def test_batched_kernel_matches_naive_scipy_loop(periodic):
    rng = np.random.default_rng(11 if periodic else 12)
    period = 40.0
    pts, offs = _random_polylines(rng, 60, periodic, period)
    per = np.full(len(offs) - 1, period if periodic else np.nan)
    for n_points in (None, 33, 64):
        samples, yq, length = resample_interfaces(pts, offs, per, n_points=n_points)
        # resample_interfaces samples open polylines at the midpoints (the grid of the
        # least-squares and no-detrend spectra); the chord spectrum samples y_lo + j L / n
        ref_det = None if periodic else "linear"
        _, _, _, ref, ref_yq, ref_length = naive.naive_spectrum(
            pts, offs, per, n_points=n_points, detrend=ref_det
        )
        assert length == ref_length
        np.testing.assert_allclose(yq, ref_yq, rtol=0, atol=1e-12)
        np.testing.assert_allclose(samples, ref, rtol=0, atol=1e-12)

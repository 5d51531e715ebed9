"""compute_spectrum, resample_interfaces, average_spectrum, parseval_w2."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from interfacelab.analysis.spectrum import (
    Spectrum,
    _sample_polylines,
    average_spectrum,
    compute_spectrum,
    parseval_w2,
    resample_interfaces,
)
from interfacelab.errors import InputError
from tests import naive_spectrum as naive

OCTAVE = Path(__file__).resolve().parents[1] / "data" / "octave"


def _pack(lines):
    pts = np.concatenate([np.column_stack(line) for line in lines])
    offs = np.concatenate([[0], np.cumsum([len(line[0]) for line in lines])])
    return pts, offs


def _random_lines(rng, n_lines, period=None, m_range=(6, 60)):
    lines = []
    for _ in range(n_lines):
        m = int(rng.integers(*m_range))
        if period is None:
            y = np.concatenate([[0.0, 30.0], rng.uniform(0, 30, m - 2)])
        else:
            y = rng.uniform(0, period, m) + rng.uniform(-2, 2) * period
        lines.append((rng.permutation(y), np.cumsum(rng.normal(size=m))))
    return lines


# ---------------------------------------------------------------- Octave reference


@pytest.mark.parametrize("case", ["open_even", "open_odd", "periodic"])
def test_spectrum_matches_octave(case):
    def load(s):
        return np.loadtxt(OCTAVE / f"spectrum_{case}_{s}.txt", ndmin=1)

    pts = np.column_stack([load("points_y"), load("points_x")])
    offs = load("offsets").astype(np.int64)
    m = len(offs) - 1
    periods = np.full(m, load("period")[0])
    n = int(load("n")[0])
    periodic = case == "periodic"
    # periodic case: default n = round(24.5) = 25, rounded half up as in Octave
    kw = {} if periodic else {"n_points": n}
    # the Octave reference detrends open profiles by least squares (the old default)
    detrend = None if periodic else "linear"
    sp = compute_spectrum(pts, offs, periods, detrend=detrend, **kw)
    samples, yq, length = resample_interfaces(pts, offs, periods, **kw)
    assert sp.n_points == n and sp.periodic == periodic
    assert sp.detrend == ("none" if periodic else "linear")
    np.testing.assert_allclose(yq, load("yq"), rtol=0, atol=1e-9)
    np.testing.assert_allclose(samples, load("samples").reshape(m, n), rtol=0, atol=1e-9)
    np.testing.assert_allclose(sp.hk2, load("hk2").reshape(m, n // 2), rtol=0, atol=1e-9)
    np.testing.assert_allclose(sp.w2, load("w2"), rtol=0, atol=1e-9)
    if periodic:
        assert sp.span is None and sp.length == 24.5
        assert sp.n_reordered == 1  # only the shuffled polyline (the unwrapped one is sorted)
    else:
        assert sp.span == (
            pytest.approx(yq[0] - length / (2 * n)),
            pytest.approx(yq[-1] + length / (2 * n)),
        )


# ---------------------------------------------------------------- exact answers


def test_single_cosine_mode_exact():
    L, n = 16.0, 16
    y = np.arange(n) * L / n
    sp = compute_spectrum(np.column_stack([y, 0.5 * np.cos(2 * np.pi * 3 * y / L)]), [0, n], [L])
    expected = np.zeros(n // 2)
    expected[2] = 0.0625
    np.testing.assert_allclose(sp.hk2[0], expected, atol=1e-15)
    np.testing.assert_allclose(sp.q, 2 * np.pi * np.arange(1, 9) / L)
    assert sp.w2[0] == pytest.approx(0.125)


def test_open_linear_trend_is_removed():
    y = np.sort(np.random.default_rng(0).uniform(0, 20, 30))
    y[0], y[-1] = 0.0, 20.0
    ramp = np.column_stack([y, 3.0 + 0.7 * y])
    for detrend in (None, "linear"):
        sp = compute_spectrum(ramp, [0, 30], [np.nan], detrend=detrend)
        assert sp.detrend == (detrend or "chord") and sp.length == 20.0 and sp.n_points == 20
        np.testing.assert_allclose(sp.hk2, 0.0, atol=1e-25)
        assert sp.w2[0] < 1e-25
    # without detrending the ramp dominates
    sp_none = compute_spectrum(
        np.column_stack([y, 3.0 + 0.7 * y]), [0, 30], [np.nan], detrend="none"
    )
    assert sp_none.w2[0] == pytest.approx(0.49 * 20**2 / 12 * (1 - 1 / 20**2))


def test_open_window_is_intersection_and_midpoint_grid():
    a = (np.linspace(0.0, 40.0, 41), np.sin(np.linspace(0.0, 40.0, 41)))
    b = (np.linspace(5.0, 50.0, 46), np.cos(np.linspace(5.0, 50.0, 46)))
    pts, offs = _pack([a, b])
    samples, yq, length = resample_interfaces(pts, offs, [np.nan, np.nan])
    assert length == 35.0 and len(yq) == 35
    np.testing.assert_allclose(yq, 5.0 + np.arange(35) + 0.5)
    sp = compute_spectrum(pts, offs, [np.nan, np.nan], span=(10.0, 30.0))
    assert sp.span == (10.0, 30.0) and sp.length == 20.0 and sp.n_points == 20


def test_periodic_detrend_linear_allowed():
    rng = np.random.default_rng(1)
    pts, offs = _pack(_random_lines(rng, 3, period=20.0))
    sp = compute_spectrum(pts, offs, np.full(3, 20.0), detrend="linear")
    assert sp.detrend == "linear" and sp.periodic
    np.testing.assert_allclose(sp.w2, parseval_w2(sp.hk2, sp.n_points), rtol=1e-12)


def test_interpolation_accuracy_smooth_profile():
    # a low-q mode sampled at 4 random points per unit length is resampled almost exactly
    rng = np.random.default_rng(2)
    L = 64.0
    y = rng.uniform(0, L, 256)
    x = 0.8 * np.sin(2 * np.pi * 2 * y / L + 0.3)
    sp = compute_spectrum(np.column_stack([y, x]), [0, 256], [L])
    assert sp.hk2[0, 1] == pytest.approx(0.16, rel=1e-3)
    assert sp.hk2[0, [0, 2, 3]].max() < 1e-6


def test_duplicates_merged_and_counted():
    L = 10.0
    y = np.array([0.0, 2.0, 4.0, 4.0, 6.0, 8.0, 10.0])  # 4.0 twice, and 10 == 0 after wrap
    x = np.array([1.0, 0.0, 1.0, 3.0, 0.0, 1.0, 3.0])
    sp_samples, _, _ = resample_interfaces(np.column_stack([y, x]), [0, 7], [L], n_points=5)
    np.testing.assert_allclose(sp_samples[0], [2.0, 0.0, 2.0, 0.0, 1.0], atol=1e-15)
    sp = compute_spectrum(np.column_stack([y, x]), [0, 7], [L], n_points=5)
    assert sp.n_reordered == 1


def test_spectrum_is_frozen_and_read_only():
    pts, offs = _pack(_random_lines(np.random.default_rng(5), 2, period=16.0))
    sp = compute_spectrum(pts, offs, [16.0, 16.0])
    assert isinstance(sp, Spectrum)
    with pytest.raises(dataclasses.FrozenInstanceError):
        sp.length = 3.0
    with pytest.raises(ValueError, match="read-only"):
        sp.hk2[0, 0] = 1.0


@pytest.mark.parametrize("periodic", [True, False])
def test_compute_spectrum_matches_naive(periodic):
    rng = np.random.default_rng(21 if periodic else 22)
    period = 30.0 if periodic else None
    pts, offs = _pack(_random_lines(rng, 40, period=period))
    per = np.full(40, period if periodic else np.nan)
    for n_points in (None, 17, 40):
        sp = compute_spectrum(pts, offs, per, n_points=n_points)
        q, hk2, w2, _, _, length = naive.naive_spectrum(pts, offs, per, n_points=n_points)
        assert sp.length == length
        np.testing.assert_allclose(sp.q, q, rtol=1e-15)
        np.testing.assert_allclose(sp.hk2, hk2, rtol=0, atol=1e-12)
        np.testing.assert_allclose(sp.w2, w2, rtol=0, atol=1e-12)


# ---------------------------------------------------------------- properties

profiles = st.integers(min_value=4, max_value=40).flatmap(
    lambda m: st.tuples(
        st.lists(st.floats(0.25, 1.0), min_size=m, max_size=m),  # gaps, the last one wraps
        st.lists(st.floats(-1.0, 1.0), min_size=m, max_size=m),
    )
)


def _periodic_profile(gaps, xs):
    g = np.asarray(gaps)
    y = np.concatenate([[0.0], np.cumsum(g[:-1])])
    return y, np.asarray(xs), float(g.sum())


@settings(max_examples=60, deadline=None)
@given(profiles, st.integers(4, 81), st.integers(-3, 3))
def test_shift_by_whole_periods_gives_same_samples(profile, n, k):
    y, x, L = _periodic_profile(*profile)
    ref, _, _ = resample_interfaces(np.column_stack([y, x]), [0, len(y)], [L], n_points=n)
    got, _, _ = resample_interfaces(np.column_stack([y + k * L, x]), [0, len(y)], [L], n_points=n)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(profiles, st.integers(4, 81), st.floats(-1.0, 1.0))
def test_shift_by_any_d_with_shifted_grid_gives_same_samples(profile, n, frac):
    y, x, L = _periodic_profile(*profile)
    d = frac * L
    o = np.array([0, len(y)])
    yq = np.arange(n) * L / n
    ref, _ = _sample_polylines(np.column_stack([y, x]), o, L, yq)
    shifted_grid = np.mod(yq + d, L)
    got, _ = _sample_polylines(np.column_stack([y + d, x]), o, L, shifted_grid)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)
    # a shift by a whole number s of grid steps rolls the samples
    s = int(round(frac * n))
    rolled, _, _ = resample_interfaces(np.column_stack([y + s * L / n, x]), o, [L], n_points=n)
    np.testing.assert_allclose(rolled, np.roll(ref, s, axis=1), rtol=0, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(profiles, st.integers(4, 81), st.randoms(use_true_random=False), st.booleans())
def test_invariant_to_point_order(profile, n, rnd, periodic):
    y, x, L = _periodic_profile(*profile)
    perm = list(range(len(y)))
    rnd.shuffle(perm)
    per = [L] if periodic else [np.nan]
    ref = compute_spectrum(np.column_stack([y, x]), [0, len(y)], per, n_points=n)
    got = compute_spectrum(np.column_stack([y[perm], x[perm]]), [0, len(y)], per, n_points=n)
    np.testing.assert_allclose(got.hk2, ref.hk2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.w2, ref.w2, rtol=0, atol=1e-12)
    assert ref.n_reordered == 0
    assert got.n_reordered == int(perm != sorted(perm))


@settings(max_examples=60, deadline=None)
@given(st.integers(4, 129), st.integers(0, 2**32 - 1), st.booleans())
def test_parseval(n, seed, periodic):
    rng = np.random.default_rng(seed)
    period = float(rng.uniform(5, 100)) if periodic else None
    lines = _random_lines(rng, 5, period=period, m_range=(4, 200))
    pts, offs = _pack(lines)
    per = np.full(5, period if periodic else np.nan)
    sp = compute_spectrum(pts, offs, per, n_points=n)
    assert sp.hk2.shape == (5, n // 2)
    np.testing.assert_allclose(sp.w2, parseval_w2(sp.hk2, n), rtol=1e-12, atol=1e-14)


def test_parseval_w2_formula_even_and_odd():
    hk2 = np.array([[1.0, 2.0, 3.0]])
    assert parseval_w2(hk2, 6)[0] == 2 * (1 + 2) + 3  # Nyquist once
    assert parseval_w2(hk2, 7)[0] == 2 * (1 + 2 + 3)
    with pytest.raises(InputError, match="n // 2 = 4"):
        parseval_w2(hk2, 8)


# ---------------------------------------------------------------- averaging


def test_average_spectrum():
    hk2 = np.array([[1.0, 2.0], [3.0, 6.0], [2.0, 4.0]])
    mean, err = average_spectrum(hk2)
    np.testing.assert_allclose(mean, [2.0, 4.0])
    np.testing.assert_allclose(err, [1.0 / np.sqrt(3), 2.0 / np.sqrt(3)])
    mean1, err1 = average_spectrum(hk2[:1])  # no warning (warnings are errors in the tests)
    np.testing.assert_allclose(mean1, [1.0, 2.0])
    assert np.all(np.isnan(err1))
    with pytest.raises(InputError, match="shape"):
        average_spectrum(np.ones(3))


# ---------------------------------------------------------------- errors


def _good():
    y = np.arange(8.0)
    return np.column_stack([y, np.sin(y)]), np.array([0, 8])


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (lambda p, o, per: (p[:3], np.array([0, 3]), per), "polyline 0 has 3 points; at least 4"),
        (
            lambda p, o, per: (np.where(np.arange(8)[:, None] == 5, np.nan, p), o, per),
            "polyline 0 has a non-finite",
        ),
        (lambda p, o, per: (p[:, :1], o, per), r"shape \(P, 2\)"),
        (lambda p, o, per: (p, np.array([0, 9]), per), "end at the number of points 8"),
        (lambda p, o, per: (p, o, [8.0, 8.0]), r"shape \(1,\)"),
        (lambda p, o, per: (p, o, [-1.0]), "finite and > 0"),
    ],
)
def test_input_errors(mutate, match):
    p, o = _good()
    p2, o2, per2 = mutate(p, o, [8.0])
    with pytest.raises(InputError, match=match):
        compute_spectrum(p2, o2, per2)


def test_error_names_the_polyline():
    p, _ = _good()
    pts = np.concatenate([p, p, p[:3]])
    with pytest.raises(InputError, match="polyline 2 has 3 points"):
        compute_spectrum(pts, [0, 8, 16, 19], [8.0, 8.0, 8.0])
    pts = np.concatenate([p, p, p]).copy()
    pts[19, 1] = np.inf
    with pytest.raises(InputError, match="polyline 2 has a non-finite coordinate"):
        compute_spectrum(pts, [0, 8, 16, 24], [8.0, 8.0, 8.0])


def test_mixed_and_unequal_periods():
    p, _ = _good()
    pts = np.concatenate([p, p])
    with pytest.raises(InputError, match="all periodic or all open"):
        compute_spectrum(pts, [0, 8, 16], [8.0, np.nan])
    with pytest.raises(InputError, match="share one period"):
        compute_spectrum(pts, [0, 8, 16], [8.0, 9.0])


def test_empty_window_and_bad_span():
    y = np.arange(8.0)
    pts = np.concatenate([np.column_stack([y, np.sin(y)]), np.column_stack([y + 10, np.sin(y)])])
    with pytest.raises(InputError, match="do not overlap.*polyline 1 starts"):
        compute_spectrum(pts, [0, 8, 16], [np.nan, np.nan])
    with pytest.raises(InputError, match="polyline 0 covers y in"):
        compute_spectrum(pts[:8], [0, 8], [np.nan], span=(1.0, 9.0))
    with pytest.raises(InputError, match="y_lo < y_hi"):
        compute_spectrum(pts[:8], [0, 8], [np.nan], span=(3.0, 3.0))
    with pytest.raises(InputError, match="open interfaces only"):
        compute_spectrum(pts[:8], [0, 8], [8.0], span=(1.0, 3.0))


def test_bad_options():
    p, o = _good()
    with pytest.raises(InputError, match="`detrend` must be"):
        compute_spectrum(p, o, [8.0], detrend="quadratic")
    with pytest.raises(InputError, match="`n_points` must be an integer >= 4"):
        compute_spectrum(p, o, [8.0], n_points=3)
    with pytest.raises(InputError, match="`n_points` must be an integer"):
        compute_spectrum(p, o, [8.0], n_points=10.5)


def test_too_few_distinct_after_wrap():
    y = np.array([0.0, 8.0, 16.0, 24.0])  # all the same point modulo 8
    with pytest.raises(InputError, match="polyline 0 has fewer than 2 distinct y values"):
        compute_spectrum(np.column_stack([y, np.ones(4)]), [0, 4], [8.0])

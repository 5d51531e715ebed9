"""erf_width: the erf width of the density profile of a strip (paper, "Interfacial width")."""

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import erf

from interfacelab.analysis.width import ErfWidth, erf_profile, erf_width, strip_edges
from interfacelab.errors import InputError


def gaussian_strip(rng, box, w, frames, n, x0=(0.0, None), drift=None):
    """Uniform cells; type 0 in [x0 + h0, x1 + h1) with h0, h1 ~ N(0, w) drawn per cell.

    The probability that a cell at x is of type 0 is then exactly the erf profile of width w
    at each interface.  ``drift`` (F,) moves both interfaces of frame f by drift[f].
    """
    lo = x0[0]
    hi = 0.5 * box if x0[1] is None else x0[1]
    x = rng.uniform(0, box, (frames, n))
    h0, h1 = rng.normal(0, w, (2, frames, n))
    shift = np.zeros((frames, 1)) if drift is None else np.asarray(drift)[:, None]
    a = lo + h0 + shift
    types = (np.mod(x - a, box) >= hi - lo + h1 - h0).astype(np.int64)
    return x, types


@pytest.mark.parametrize("w", [0.4, 1.0, 2.0])
def test_gaussian_interface_width_recovered(rng, w):
    box = 32.0
    x, types = gaussian_strip(rng, box, w, frames=150, n=1024, x0=(3.2, 21.0))
    fit = erf_width(x, types, box, center=[3.0, 21.5])
    assert isinstance(fit, ErfWidth)
    assert fit.success.all() and fit.message == ("", "")
    assert np.all(np.abs(fit.width / w - 1) < 0.04), fit.width
    assert np.allclose(fit.center, [3.2, 21.0], atol=0.05 + 0.05 * w)
    assert np.allclose(fit.offset, [0.2, -0.5], atol=0.05 + 0.05 * w)
    assert np.all((fit.width_ci[:, 0] < fit.width) & (fit.width < fit.width_ci[:, 1]))
    assert fit.direction.tolist() == [1, -1]


def test_width_does_not_depend_on_bin_width(rng):
    box, w = 32.0, 0.7
    x, types = gaussian_strip(rng, box, w, frames=200, n=1024)
    got = np.array([erf_width(x, types, box, center=[0, 16], bins=b).width for b in (16, 32, 64)])
    # bins of width 2 would give sqrt(w^2 + 4/12) = 0.9 with a point-evaluated erf
    assert np.all(np.abs(got / w - 1) < 0.04), got


def test_erf_profile_is_the_bin_average():
    lo = np.array([-2.0, -0.5, 0.1, 1.0])
    hi = lo + np.array([1.0, 1.0, 0.3, 2.5])
    x0, w = 0.2, 0.6
    for s in (1, -1):
        got = erf_profile(lo, hi, x0, w, s)
        ref = [
            quad(lambda t, s=s: 0.5 * (1 + s * erf((t - x0) / (np.sqrt(2) * w))), a, b)[0] / (b - a)
            for a, b in zip(lo, hi, strict=True)
        ]
        assert np.allclose(got, ref, rtol=1e-12, atol=1e-14)
    narrow = erf_profile(np.array([0.5]), np.array([0.5 + 1e-7]), 0.0, 1.0)
    assert np.isclose(narrow[0], 0.5 * (1 + erf(0.5 / np.sqrt(2))), rtol=1e-6)
    assert np.allclose(
        erf_profile(lo, hi, 0.0, 1e-9),
        np.clip(hi, 0, None) / (hi - lo) - np.clip(lo, 0, None) / (hi - lo),
    )  # sharp step: covered fraction


def test_error_bars_match_scatter_between_replicas(rng):
    box, w = 24.0, 1.0
    fits = [
        erf_width(*gaussian_strip(rng, box, w, frames=8, n=576), box, center=[0, 12])
        for _ in range(30)
    ]
    widths = np.array([f.width for f in fits])
    errs = np.array([f.width_err for f in fits])
    ratio = widths.std(axis=0, ddof=1) / errs.mean(axis=0)
    assert np.all((ratio > 0.6) & (ratio < 1.6)), ratio


def test_automatic_centres_and_rising_falling_order(rng):
    box, w = 32.0, 1.0
    x, types = gaussian_strip(rng, box, w, frames=100, n=1024, x0=(5.0, 19.0))
    edges = strip_edges(x, types == 0, box)
    assert np.allclose(edges.mean(axis=0), [5.0, 19.0], atol=0.3)
    fit = erf_width(x, types, box)
    assert np.allclose(fit.center, [5.0, 19.0], atol=0.1)
    assert np.all(np.abs(fit.width / w - 1) < 0.05)
    # the density of type 1 rises where that of type 0 falls
    other = erf_width(x, types, box, cell_type=1)
    assert np.allclose(other.center, [19.0, 5.0], atol=0.1)
    assert np.allclose(other.width, fit.width[::-1], rtol=0.05)


def test_indicators_give_the_same_fit(rng):
    box = 20.0
    x, types = gaussian_strip(rng, box, 0.8, frames=20, n=400)
    a = erf_width(x, types, box, center=[0, 10])
    b = erf_width(x, types == 0, box, center=[0, 10])
    c = erf_width(x, (types == 0).astype(float), box, center=[0, 10])
    assert np.allclose(a.width, b.width) and np.allclose(a.width, c.width)
    assert np.allclose(a.center, c.center)


def test_per_frame_centres_remove_the_drift(rng):
    box, w = 32.0, 0.8
    drift = np.linspace(0, 6, 120)
    x, types = gaussian_strip(rng, box, w, frames=120, n=1024, drift=drift)
    centres = np.column_stack([drift, drift + 16])
    fit = erf_width(x, types, box, center=centres)
    assert np.all(np.abs(fit.width / w - 1) < 0.05)
    assert np.allclose(fit.center, [3.0, 19.0], atol=0.1)  # the references' mean
    blurred = erf_width(x, types, box, center=[3.0, 19.0])
    assert np.all(blurred.width > 1.5 * w)  # without recentring the drift widens the profile


def test_fixed_centre(rng):
    box = 24.0
    x, types = gaussian_strip(rng, box, 1.0, frames=50, n=576)
    fit = erf_width(x, types, box, center=[0.0, 12.0], fix_center=True)
    assert np.array_equal(fit.center, [0.0, 12.0]) and np.all(fit.center_err == 0)
    assert np.all(np.abs(fit.width - 1.0) < 0.06)


def test_profile_and_single_frame(rng):
    box = 32.0
    x, types = gaussian_strip(rng, box, 1.0, frames=1, n=1024)
    fit = erf_width(x[0], types[0], box, center=[0.0, 16.0])
    assert fit.bin_width == 1.0
    for k in range(2):
        assert fit.profile_x[k].tolist() == list(range(-7, 8))  # bins in the half-way window
        assert fit.counts[k].sum() == np.count_nonzero(
            np.abs(np.mod(x[0] - 16.0 * k + 16, 32) - 16) < 7.5
        )
    assert np.all(fit.profile[0][:3] < 0.2) and np.all(fit.profile[0][-3:] > 0.8)
    assert np.all(fit.profile[1][:3] > 0.8) and np.all(fit.profile[1][-3:] < 0.2)
    assert np.all(np.abs(fit.width - 1.0) < 0.4)  # one frame of 32 x 32 cells


def test_failed_fit_says_why():
    x = np.full(50, 0.1)
    fit = erf_width(x, np.zeros(50, dtype=int), 20.0, center=[0.0, 10.0])
    assert not fit.success.any()
    assert fit.message[0] == "too few occupied bins" and np.isnan(fit.width).all()


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        ((np.zeros((2, 3, 4)), np.zeros(4, dtype=int), 10.0), {}, r"`x` must have shape"),
        ((np.zeros(4), np.zeros(5, dtype=int), 10.0), {}, r"must have shape \(4,\)"),
        ((np.zeros(4), np.full(4, 1.5), 10.0), {}, r"must lie in \[0, 1\]"),
        ((np.zeros(4), np.zeros(4, dtype=int), 0.0), {}, "`box` must be finite and > 0"),
        ((np.zeros(4), np.zeros(4, dtype=int), 10.0), {"bins": 4}, "`bins` must be an integer"),
        ((np.zeros(4), np.zeros(4, dtype=int), 10.0), {"center": [1.0]}, "`center` must have"),
        ((np.arange(4.0), np.zeros(4, dtype=int), 10.0), {}, "shows no strip"),
        ((np.array([0.0, np.nan]), np.zeros(2, dtype=int), 10.0), {}, "`x` must be finite"),
    ],
)
def test_bad_arguments(args, kwargs, match):
    with pytest.raises(InputError, match=match):
        erf_width(*args, **kwargs)


def test_sharp_step_is_flagged_as_unresolved(rng):
    box = 16.0
    x = rng.uniform(0, box, 4000)
    fit = erf_width(x, (x >= box / 2).astype(int), box, center=[0.0, 8.0])
    assert fit.success.all() and np.all(fit.width < 0.25)
    assert all("below the resolution" in m for m in fit.message)

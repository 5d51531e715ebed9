"""Open-interface spectra: the chord convention is unbiased, least squares is not.

An open segment of a capillary-wave (random-walk) profile with its end-point chord removed
is a Brownian bridge, which is in law a periodic CWT interface of period L minus a constant,
so its expected discrete spectrum is the aliased CWT sum
``<|h_k|^2> = D L / (4 n^2 sin^2(pi k / n))`` (docs/spectrum.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from interfacelab.analysis.spectrum import compute_spectrum, window_coverage
from tests.naive_spectrum import naive_spectrum


def _walk_segments(rng, m, length, n, diffusion, midpoints=False):
    """Random walks given exactly where the spectrum samples them: at y = j L / n and the far
    end L (chord), or at both ends and the midpoints (j + 1/2) L / n (least squares)."""
    y = np.arange(n + 1) * length / n
    if midpoints:
        y = np.concatenate([[0.0], (np.arange(n) + 0.5) * length / n, [length]])
    dy = np.diff(y)
    steps = rng.normal(size=(m, y.size - 1)) * np.sqrt(diffusion * dy)
    x = np.concatenate([np.zeros((m, 1)), np.cumsum(steps, axis=1)], axis=1)
    x += rng.normal(scale=5.0, size=(m, 1)) + 0.3 * y[None, :]  # offset and tilt: removed
    pts = np.column_stack([np.tile(y, m), x.ravel()])
    offs = np.arange(m + 1) * y.size
    return pts, offs


def _exact(length, n, diffusion):
    k = np.arange(1, n // 2 + 1)
    return diffusion * length / (4.0 * n**2 * np.sin(np.pi * k / n) ** 2)


def test_chord_spectrum_of_open_walks_is_exact_cwt():
    rng = np.random.default_rng(11)
    m, length, n, d = 4000, 64.0, 64, 0.7
    pts, offs = _walk_segments(rng, m, length, n, d)
    sp = compute_spectrum(pts, offs, np.full(m, np.nan))
    assert sp.detrend == "chord" and sp.n_points == n and sp.length == length
    ratio = sp.hk2.mean(axis=0) / _exact(length, n, d)
    err = sp.hk2.std(axis=0, ddof=1) / np.sqrt(m) / _exact(length, n, d)
    assert np.all(np.abs(ratio - 1.0) < 5.0 * err)
    assert abs(ratio.mean() - 1.0) < 0.01  # 32 modes pooled: unbiased to 1%
    # small q: L <|h_k|^2> q^2 = D (CWT) to within the statistics
    lq2 = length * sp.hk2.mean(axis=0)[:4] * sp.q[:4] ** 2
    np.testing.assert_allclose(lq2, d * (np.pi * np.arange(1, 5) / n) ** 2
                               / np.sin(np.pi * np.arange(1, 5) / n) ** 2, rtol=0.06)


def test_least_squares_detrend_is_biased_high():
    rng = np.random.default_rng(12)
    m, length, n, d = 3000, 64.0, 64, 0.7
    pts, offs = _walk_segments(rng, m, length, n, d, midpoints=True)
    sp = compute_spectrum(pts, offs, np.full(m, np.nan), detrend="linear")
    ratio = sp.hk2.mean(axis=0) / _exact(length, n, d)
    # the ends left apart by the least-squares line leak a J^2/L floor into L|h_k|^2 q^2,
    # <J^2> = D L / 5 for a random walk: +20% once q is past the first few modes
    assert ratio[8:].mean() == pytest.approx(1.2, abs=0.04)
    assert np.all(ratio[8:] > 1.1)


def test_chord_matches_naive_reference_and_parseval():
    rng = np.random.default_rng(3)
    lines = []
    for _ in range(5):
        y = np.sort(rng.uniform(0.0, 30.0, 40))
        y[0], y[-1] = 0.0, 30.0 + rng.uniform(0, 3)
        lines.append(np.column_stack([y, np.cumsum(rng.normal(size=40))]))
    pts = np.concatenate(lines)
    offs = np.arange(6) * 40
    sp = compute_spectrum(pts, offs, np.full(5, np.nan))
    q, hk2, w2, *_ = naive_spectrum(pts, offs, np.full(5, np.nan))
    np.testing.assert_allclose(sp.hk2, hk2, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(sp.w2, w2, rtol=1e-9, atol=1e-12)
    w_parseval = 2 * sp.hk2.sum(axis=1) - (sp.hk2[:, -1] if sp.n_points % 2 == 0 else 0)
    np.testing.assert_allclose(sp.w2, w_parseval, rtol=1e-12)
    np.testing.assert_allclose(sp.extent[:, 0], 0.0)
    np.testing.assert_allclose(sp.extent[:, 1], [line[-1, 0] for line in lines])


def test_chord_on_periodic_equals_none():
    rng = np.random.default_rng(4)
    y = np.arange(20.0)
    pts = np.column_stack([np.tile(y, 3), rng.normal(size=60)])
    offs = np.arange(4) * 20
    a = compute_spectrum(pts, offs, np.full(3, 20.0), detrend="chord")
    b = compute_spectrum(pts, offs, np.full(3, 20.0))
    np.testing.assert_allclose(a.hk2, b.hk2, rtol=1e-12, atol=1e-15)


def test_window_coverage_says_what_is_cut_and_suggests_t_min():
    # a contact line growing from 55 to 197 px over 5 frames, one polyline per frame
    spans = np.array([55.0, 90.0, 130.0, 170.0, 197.0])
    extent = np.column_stack([100.0 - spans / 2, 100.0 + spans / 2])
    cov = window_coverage(
        extent, np.arange(5), 55.0, frame_labels=[10, 11, 12, 13, 14],
        times=np.arange(5.0), units="px",
    )
    np.testing.assert_allclose(cov.kept, 55.0 / spans)
    np.testing.assert_allclose(cov.frame_span, spans)
    assert "4 of 5 frames lose more than 10%" in cov.warning
    assert "frame 14 keeps 28% of its 197 px" in cov.warning
    # from t = 2 on: 3 frames x 130 px > 5 x 55 and > 2 x 170
    assert cov.suggested_t_min == 2.0 and cov.suggested_length == pytest.approx(130.0)
    assert "--t-min 2" in cov.warning
    full = window_coverage(extent[:1], [0], 55.0)
    assert full.warning is None and full.kept[0] == 1.0


def test_choose_open_window_leaves_out_a_few_broken_frames():
    from interfacelab.analysis.spectrum import choose_open_window

    # 24 frames spanning 0-500; three broken lines (0-350, 0-280, 80-500)
    ext = np.tile([0.0, 500.0], (24, 1))
    ext[14], ext[16], ext[17] = (0.0, 350.0), (0.0, 280.0), (80.0, 500.0)
    win = choose_open_window(ext, np.arange(24), 24)
    assert win.span == (0.0, 500.0) and win.common_length == 200.0
    assert np.flatnonzero(~win.keep).tolist() == [14, 16, 17]
    # a growing contact line: at most a quarter of the frames (the shortest) are left out,
    # and the window grows; the longer frames are still cut (window_coverage reports it)
    spans = np.linspace(50, 200, 12)
    grow = np.column_stack([100 - spans / 2, 100 + spans / 2])
    win = choose_open_window(grow, np.arange(12), 12)
    assert win.keep.sum() >= 9 and win.span[1] - win.span[0] >= 1.25 * 50
    # lines that do not overlap at all: the majority window
    apart = np.array([[0.0, 100.0]] * 5 + [[200.0, 300.0]])
    win = choose_open_window(apart, np.arange(6), 6)
    assert win.common_length == 0.0 and win.span == (0.0, 100.0)
    assert win.keep.tolist() == [True] * 5 + [False]
    # nothing to improve: the common window, every frame kept
    win = choose_open_window(np.tile([0.0, 10.0], (4, 1)), np.arange(4), 4)
    assert win.span == (0.0, 10.0) and win.keep.all()

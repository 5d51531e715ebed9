"""Image extraction on synthetic 1024 x 1024 frames with a known interface (issue 5's
must-show): blur, shot noise, per-cell brightness texture, uneven illumination and JPEG
compression; the traced profile against the true h(y), and its spectrum against the true
interfaces' spectrum."""

from __future__ import annotations

import numpy as np
import pytest

from interfacelab.analysis.spectrum import average_spectrum, compute_spectrum
from interfacelab.data import offsets_from_counts
from interfacelab.extract.boundary import TraceParams, single_valued_profile, trace_boundaries
from interfacelab.extract.segment import SegmentationParams, segment_frame
from tests import synthetic_images as synth

N = 1024


def _trace(frame, mode, sigma=None):
    params = SegmentationParams(mode=mode, sigma=sigma)
    seg = segment_frame(frame, params)
    pieces = trace_boundaries(seg, TraceParams(), params.sigma)
    assert len(pieces) == 1
    return single_valued_profile(pieces[0], "y")


def _rms(prof, h):
    err = prof.height - np.interp(prof.along, np.arange(h.size), h)
    return float(np.sqrt(np.mean(err**2))), float(np.abs(err).max())


@pytest.mark.parametrize("kind", ["random-walk", "voronoi"])
@pytest.mark.parametrize("jpeg", [None, 75])
def test_two_channel_rms_below_half_pixel(kind, jpeg):
    for seed in (1, 2):
        if kind == "random-walk":
            h = synth.random_walk_interface(N, x0=512, amplitude_px=20, corr_px=8, seed=seed)
        else:
            h = synth.voronoi_interface(N, x0=512, cell_px=16, seed=seed)
        frame = synth.render_two_channel(h, N, seed=seed + 100, jpeg_quality=jpeg)
        prof = _trace(frame, "two-channel")
        rms, worst = _rms(prof, h)
        assert rms <= 0.5, (kind, jpeg, seed, rms)
        assert worst < 2.5
        assert prof.along[0] <= 3 and prof.along[-1] >= N - 4  # spans the frame
        assert prof.n_overhangs == 0


@pytest.mark.parametrize("kind", ["random-walk", "voronoi"])
def test_two_channel_rms_below_half_pixel_with_cell_scale_texture(kind):
    """Neighbouring cells differing in brightness by up to +-50 % (one level per 14 px
    cell, uniform in [0.5, 1.5], on top of the 20 % texture), PSF 1.5 px, shot noise,
    uneven illumination (30 %).  Rescaling each dye by its population's *global* median
    moved the 0.5 level of A / (A + B) towards the dimmer cell: 0.56-0.71 px RMS on these
    frames (seeds 1-3).  Each dye is now rescaled by its own population's brightness read
    a few pixels into it along the normal: measured 0.30-0.40 px, with JPEG q75 0.30-0.41 px."""
    for seed, jpeg in ((1, None), (2, 75)):
        if kind == "random-walk":
            h = synth.random_walk_interface(N, x0=512, amplitude_px=20, corr_px=8, seed=seed)
        else:
            h = synth.voronoi_interface(N, x0=512, cell_px=16, seed=seed)
        frame = synth.render_two_channel(
            h, N, seed=seed + 100, cell_px=14, cell_contrast=0.5, jpeg_quality=jpeg
        )
        prof = _trace(frame, "two-channel")
        rms, worst = _rms(prof, h)
        assert rms <= 0.45, (kind, seed, rms)
        assert prof.along[0] <= 3 and prof.along[-1] >= N - 4
        assert prof.n_overhangs == 0


def test_one_label_accuracy():
    """One label: the line is the label's mid level, so a labelled cell 20 % dimmer than
    the median moves it by a fraction of the blur width; measured RMS 0.68-1.2 px (two
    dyes cancel this in two-channel mode, where the ratio is compared)."""
    for seed in (5, 6):
        h = synth.random_walk_interface(N, x0=480, amplitude_px=15, corr_px=8, seed=seed)
        frame = synth.render_one_label(h, N, seed=seed + 1, jpeg_quality=85)
        rms, _ = _rms(_trace(frame, "one-label"), h)
        assert rms < 1.3


def test_sheet_phase_contrast_accuracy():
    """Phase contrast: the edge is defined by where the cell texture stops, so it is only
    known to a fraction of a cell (12 px here), not to half a pixel: measured RMS
    1.5-1.6 px at sigma = 4 (1.2-2.5 px over seeds and sigma = 2-6).  This test pins that
    figure; it does not meet the 0.5 px target, which the two-channel mode does."""
    for seed in (5, 6):
        h = synth.random_walk_interface(N, x0=480, amplitude_px=15, corr_px=8, seed=seed)
        frame = synth.render_phase_contrast(h, N, seed=seed + 100, jpeg_quality=80)
        prof = _trace(frame, "sheet", sigma=4.0)
        rms, _ = _rms(prof, h)
        assert rms < 2.0, rms
        assert prof.along[-1] - prof.along[0] > 0.9 * N


def test_spectrum_matches_truth_for_long_wavelengths():
    """|h_k|^2 of the extracted interfaces equals that of the true ones within the error
    bars plus the tracing error's spectrum for every mode of wavelength >= 8 px.

    The tracing error (about 0.3 px RMS) adds its own spectrum to every mode; the
    chord-detrended spectrum of this smooth interface (correlation length 6 px) falls below
    that floor at the shortest of these waves.  (The old least-squares detrend hid it under
    its own leakage, ~J^2 / (4 pi^2 k^2), the same for both.)"""
    traced, true, errors = [], [], []
    for seed in range(8):
        h = synth.random_walk_interface(N, x0=512, amplitude_px=20, corr_px=6, seed=seed)
        frame = synth.render_two_channel(h, N, seed=seed + 50, jpeg_quality=90)
        prof = _trace(frame, "two-channel")
        traced.append(np.column_stack([prof.along, prof.height]))
        miss = prof.height - np.interp(prof.along, np.arange(N), h)
        errors.append(np.column_stack([prof.along, miss]))
        rows = np.arange(N, dtype=np.float64)
        true.append(np.column_stack([rows, h]))
    span = (max(t[0, 0] for t in traced), min(t[-1, 0] for t in traced))
    n = int(round(span[1] - span[0]))

    def spectrum(polys):
        pts = np.concatenate(polys)
        off = offsets_from_counts([p.shape[0] for p in polys])
        sp = compute_spectrum(pts, off, np.full(len(polys), np.nan), n_points=n, span=span)
        mean, err = average_spectrum(sp.hk2)
        return sp.q, mean, err

    q, m_ext, e_ext = spectrum(traced)
    q_t, m_true, e_true = spectrum(true)
    assert np.array_equal(q, q_t)
    wavelength = 2 * np.pi / q * (span[1] - span[0]) / n
    long = wavelength >= 8.0
    assert long.sum() > 50
    _, m_err, _ = spectrum(errors)  # the tracing error's own spectrum
    diff = np.abs(m_ext - m_true)[long]
    assert np.all(diff <= e_true[long] + 2.0 * m_err[long]), np.max(diff / e_true[long])
    # where the interface's own fluctuations dominate, the error's spectrum is negligible
    well = long & (m_true > 10.0 * m_err)
    assert well.sum() > 20
    assert np.all(np.abs(m_ext - m_true)[well] <= e_true[well] + m_err[well])

"""The default CWT fit window from a file's units and resolution, and what a blurred edge does
to a fit over every mode (L|h_k|^2 attenuated by exp(-q^2 s^2))."""

from __future__ import annotations

import math

import numpy as np
import pytest

from interfacelab.analysis.fit_cwt import (
    BLUR_FACTOR,
    MIN_TRANSFER,
    FitRange,
    choose_fit_range,
    default_fit_range,
    fit_cwt,
)
from interfacelab.io.hdf5 import SpectrumData, make_provenance, write_spectrum
from interfacelab.workflows.fit import fit_cwt_file, fit_xi_file


def _lambda_min(rng: FitRange) -> float:
    return rng.wavelength_range(1e-3)[0]


def test_blur_factor_keeps_the_transfer_above_its_limit():
    s = 3.0
    q = 2 * math.pi / (BLUR_FACTOR * s)
    assert math.exp(-(q * s) ** 2) == pytest.approx(MIN_TRANSFER, rel=1e-12)


def test_cell_units_keep_q2_below_5():
    rng = default_fit_range("cell", {}, length=100.0, n_points=100)
    assert rng.q2_max == 5.0 and rng.q_min == 0.0 and "q^2 < 5" in rng.rule
    assert rng.q_range(2 * math.pi / 100) == pytest.approx((2 * math.pi / 100, math.sqrt(5)))
    assert rng.wavelength_range(2 * math.pi / 100)[1] == pytest.approx(100.0)


@pytest.mark.parametrize(
    ("units", "params", "lam", "needle"),
    [
        # traced points in px, nothing known about the resolution: 8 px
        ("px", {"source": "points"}, 8.0, "no resolution information"),
        # an image in px: sigma 2 px, edge width unknown -> s = sigma_eff = 2 px
        ("px", {"px_per_unit": 1.0, "sigma_px": 2.0}, BLUR_FACTOR * 2.0, "not measured"),
        # psf and a measured edge width: s = 3.1 px
        (
            "px",
            {"px_per_unit": 1.0, "sigma_px": 2.0, "psf_px": 1.5, "edge_width_px": 3.1},
            BLUR_FACTOR * 3.1,
            "measured on the frames",
        ),
        # an image in um (2 px per um), sigma 16 px: lambda_min in um
        ("um", {"px_per_unit": 2.0, "sigma_px": 16.0}, BLUR_FACTOR * 16.0 / 2.0, "= 221.9 um"),
        # a sharp edge: 8 px wins
        ("px", {"px_per_unit": 1.0, "sigma_px": 0.5, "edge_width_px": 0.2}, 8.0, ">= 8 px"),
        # traced points in um, no pixel scale: 8 grid spacings of the spectrum (L/n = 2)
        ("um", {"source": "points"}, 16.0, "8 grid spacings"),
    ],
)
def test_image_and_point_windows(units, params, lam, needle):
    rng = default_fit_range(units, params, length=1000.0, n_points=500)
    assert _lambda_min(rng) == pytest.approx(lam, rel=1e-9)
    assert rng.q_range(0.01)[1] == pytest.approx(2 * math.pi / lam, rel=1e-12)
    assert needle in rng.rule, rng.rule
    # the window is inclusive at lambda_min: the mode exactly there is fitted
    q = np.array([2 * math.pi / lam])
    assert q[0] ** 2 < rng.q2_max


def test_psf_adds_in_quadrature_to_the_smoothing_scale():
    rng = default_fit_range("px", {"px_per_unit": 1.0, "sigma_px": 3.0, "psf_px": 4.0}, length=1e3)
    assert _lambda_min(rng) == pytest.approx(BLUR_FACTOR * 5.0)  # s = sigma_eff = 5
    assert "sigma_eff = sqrt(sigma_px^2 + psf_px^2) = 5 px" in rng.rule


def test_cell_units_from_images_also_keep_q2_below_5():
    # 14 px per cell, sigma 1 px: lambda >= 27.7 px = 1.98 cell, q^2 = 10 > 5 -> q^2 < 5 wins
    rng = default_fit_range("cell", {"px_per_unit": 14.0, "sigma_px": 1.0}, length=50.0)
    assert rng.q2_max == 5.0 and "also q^2 < 5" in rng.rule
    wide = default_fit_range("cell", {"px_per_unit": 4.0, "sigma_px": 2.0}, length=50.0)
    assert _lambda_min(wide) == pytest.approx(BLUR_FACTOR * 2.0 / 4.0)


def test_explicit_options_override_the_default():
    params = {"px_per_unit": 1.0, "sigma_px": 2.0}
    by_q = choose_fit_range("px", params, length=1e3, q_range=(0.01, 0.2))
    assert (by_q.q_min, by_q.q_range(0.001)) == (0.01, (0.01, 0.2))
    assert by_q.rule == "--q-range 0.01,0.2 given"
    by_q2 = choose_fit_range("px", params, length=1e3, q2_max=0.5)
    assert by_q2.q2_max == 0.5 and by_q2.rule.startswith("--q2-max 0.5 given")
    assert choose_fit_range("px", params, length=1e3) == default_fit_range(
        "px", params, length=1e3
    )


def _blurred_fits(s, n_seeds, n_frames=50, b_true=3.0, length=1000.0):
    """Mean B/B_true and coverage over seeds of the default window and of every mode, on
    spectra attenuated by exp(-q^2 s^2) (hk2 a mean of n_frames exponential samples)."""
    q = 2 * np.pi * np.arange(1, 501) / length
    params = {"px_per_unit": 1.0, "sigma_px": 1.0, "edge_width_px": s}
    rng = default_fit_range("px", params, length=length, n_points=1000)
    mean = b_true / (length * q**2) * np.exp(-((q * s) ** 2))
    out = {"default": [], "every mode": []}
    cover = {"default": 0, "every mode": 0}
    for seed in range(n_seeds):
        samples = np.random.default_rng(seed).exponential(1.0, (n_frames, q.size)) * mean
        hk2 = samples.mean(axis=0)
        err = samples.std(axis=0, ddof=1) / math.sqrt(n_frames)
        for name, kw in (
            ("default", {"q2_max": rng.q2_max, "q_min": rng.q_min}),
            ("every mode", {"q2_max": 1e9}),
        ):
            fit = fit_cwt(q, hk2, err, length, **kw)
            out[name].append(fit.kt_over_gamma_eff / b_true)
            lo, hi = fit.kt_over_gamma_eff_ci
            cover[name] += lo <= b_true <= hi
    return {k: (float(np.mean(v)), cover[k] / n_seeds) for k, v in out.items()}


@pytest.mark.parametrize("s", [1.5, 3.0, 6.0])
def test_blurred_edge_default_window_reads_kt_over_gamma(s):
    # Measured, 50 frames, s = 1.5 / 3 / 6 px (24 / 12 / 6 modes in the default window;
    # ln(1/0.95)/3 = 1.7% low expected): seeds 0..39 (this test) mean B/B_true 0.977 /
    # 0.977 / 0.967, coverage 0.925 / 0.925 / 0.95; seeds 0..399 (physics test) 0.981 /
    # 0.978 / 0.979, coverage 0.915 / 0.918 / 0.94.  Every mode: 0.187 / 0.093 / 0.046;
    # wavelengths >= 8 px (no resolution information): 0.68 / 0.37 / 0.18; coverage 0.
    res = _blurred_fits(s, n_seeds=40)
    ratio, cover = res["default"]
    assert 0.95 < ratio < 1.0
    assert cover >= 0.8
    assert res["every mode"][0] < 0.25 and res["every mode"][1] == 0.0


@pytest.mark.physics
@pytest.mark.parametrize("s", [1.5, 3.0, 6.0])
def test_blurred_edge_default_window_many_seeds(s, capsys):
    res = _blurred_fits(s, n_seeds=400)
    with capsys.disabled():
        print(f"\ns = {s} px: {res}")
    ratio, cover = res["default"]
    assert 0.965 < ratio < 0.995 and cover >= 0.85


def _spectrum_file(path, q, mean, err, length, units, params, attrs=None, extra=None):
    rows = 4
    hk2 = np.tile(mean, (rows, 1))
    spec = SpectrumData(
        q=q,
        hk2=hk2,
        w2=np.ones(rows),
        frame=np.arange(rows),
        interface=np.zeros(rows, dtype=np.int64),
        time=np.arange(rows, dtype=np.float64),
        hk2_mean=mean,
        hk2_err=err,
        attrs={
            "n_points": 2 * q.size,
            "length": length,
            "periodic": False,
            "detrend": "chord",
            "units": units,
            "method": "pchip+fft",
            "normalisation": "test",
            "n_interfaces": rows,
            "t_min": float("nan"),
            "w2_mean": 1.0,
            "w2_err": 0.0,
            "errors": "independent",
            "verdicts": ["ok"] * q.size,
            **(attrs or {}),
        },
        extra=extra or {},
    )
    write_spectrum(path, spec, provenance=make_provenance("test"), parameters=params)
    return path


def test_fit_cwt_file_reports_the_window_it_used(tmp_path):
    length, s = 1000.0, 3.0
    q = 2 * np.pi * np.arange(1, 501) / length
    mean = 3.0 / (length * q**2) * np.exp(-((q * s) ** 2))
    rng = np.random.default_rng(5)
    noisy = mean * rng.gamma(100.0, 0.01, q.size)
    params = {"source": "images", "px_per_unit": 1.0, "sigma_px": 1.0, "edge_width_px": s}
    path = _spectrum_file(
        tmp_path / "s.h5",
        q,
        noisy,
        0.1 * noisy,
        length,
        "px",
        params,
        attrs={"warnings": ["frame 3: span cut to 55 of 197 px"]},
    )
    res = fit_cwt_file(path)
    lam = BLUR_FACTOR * s
    assert res["wavelength_range"] == pytest.approx([lam, length])
    assert res["q_range"] == pytest.approx([2 * math.pi / length, 2 * math.pi / lam])
    assert res["q2_max"] == pytest.approx((2 * math.pi / lam) ** 2, rel=1e-9)
    assert res["range_rule"].startswith("images: wavelengths >= 27.7 s = 83.23 px")
    assert res["n_modes"] == int(np.sum(2 * np.pi / q >= lam)) == 12
    assert res["units"] == "px" and res["verdict_counts"] == {"ok": 12}
    assert res["warnings"][0] == "frame 3: span cut to 55 of 197 px"
    assert abs(res["kt_over_gamma_eff"] / 3.0 - 1) < 0.06
    every = fit_cwt_file(path, q2_max=1e9)
    assert every["range_rule"] == "--q2-max 1e+09 given: q^2 < 1e+09"
    assert every["kt_over_gamma_eff"] < 0.2 * res["kt_over_gamma_eff"]
    assert any(w.startswith("poor fit: chi2_reduced") for w in every["warnings"])
    # an old file (no resolution parameters) in px: wavelengths >= 8 px
    old = _spectrum_file(tmp_path / "old.h5", q, noisy, 0.1 * noisy, length, "px", {})
    res_old = fit_cwt_file(old)
    assert res_old["wavelength_range"] == pytest.approx([8.0, length])
    assert "no resolution information" in res_old["range_rule"]


def test_fit_xi_on_images_stops_at_the_resolution_limit(tmp_path):
    length, s = 1000.0, 3.0
    q = 2 * np.pi * np.arange(1, 501) / length
    times = np.array([10.0, 20.0, 40.0, 80.0])
    xi = 5.0 * times**0.5
    win = 3.0 / (length * (q[None, :] ** 2 + xi[:, None] ** -2)) * np.exp(-((q * s) ** 2))
    extra = {
        "window_start": times - 5,
        "window_end": times + 5,
        "window_time": times,
        "window_frames": np.full(4, 10),
        "window_hk2": win,
        "window_hk2_err": 0.05 * win,
    }
    params = {"source": "images", "px_per_unit": 1.0, "sigma_px": 1.0, "edge_width_px": s}
    path = _spectrum_file(
        tmp_path / "w.h5", q, win[-1], 0.05 * win[-1], length, "px", params, extra=extra
    )
    res = fit_xi_file(path)
    lam = BLUR_FACTOR * s
    assert res["q_range"] == pytest.approx([q[0], 2 * math.pi / lam])
    assert res["range_rule"].startswith("images: wavelengths >= 27.7 s")
    n_in = int(np.sum(q <= 2 * math.pi / lam))
    assert all(w["n_modes"] == n_in for w in res["windows"])
    # within the window the blur is < 5%: xi of each window within 10% of the truth
    for w, x in zip(res["windows"], xi, strict=True):
        assert w["xi"] == pytest.approx(x, rel=0.1)
        assert 0 < w["A_ci"][0] < w["A"] < w["A_ci"][1]

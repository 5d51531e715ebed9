"""The human-readable output of fit cwt: every number comes with its verdicts (stdout) and
every warning (stderr), as in --json."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.unit.test_fit_range import _spectrum_file

LENGTH = 1000.0
Q = 2 * np.pi * np.arange(1, 501) / LENGTH
SPAN_WARNING = "frame 3: the common window keeps 55 of its 197 px"


@pytest.fixture
def blurred(tmp_path):
    """An image spectrum blurred with s = 3 px, its span cut in one frame."""
    mean = 3.0 / (LENGTH * Q**2) * np.exp(-((Q * 3.0) ** 2))
    noisy = mean * np.random.default_rng(5).gamma(100.0, 0.01, Q.size)
    params = {"source": "images", "px_per_unit": 1.0, "sigma_px": 1.0, "edge_width_px": 3.0}
    verdicts = ["ok"] * Q.size
    verdicts[1] = "short"
    return _spectrum_file(
        tmp_path / "s.h5",
        Q,
        noisy,
        0.1 * noisy,
        LENGTH,
        "px",
        params,
        attrs={"warnings": [SPAN_WARNING], "verdicts": verdicts},
    )


def test_default_fit_prints_window_verdicts_and_stored_warnings(cli, blurred):
    res = cli("fit", "cwt", blurred)
    out, err = res.stdout, res.stderr
    assert "kT/gamma_eff = " in out and "95% CI" in out
    assert "verdicts: chi2_red = " in out and "modes: 1 ok, 1 short, 10 ok" not in out
    assert "modes: 11 ok, 1 short" in out and "NOT equilibrated" in out
    # the window, then the 12 modes inside it: q = 2 pi k / 1000 for k = 1..12
    assert (
        "window: 0.006283 <= q <= 0.07549, fitted modes q = 0.006283 to 0.0754, "
        "wavelengths 83.33 to 1000 px" in out
    )
    assert "images: wavelengths >= 27.7 s = 83.23 px" in out
    assert f"warning: {SPAN_WARNING}\n" in err
    assert "warning: 1 fitted mode(s) short" in err
    assert "warning: not equilibrated in the fit range" in err
    # --json: the same warnings in the result, nothing on stderr
    js = cli.json("fit", "cwt", blurred)
    assert SPAN_WARNING in js["warnings"] and js["range_rule"].startswith("images:")
    for key in ("q2_max", "q_range", "wavelength_range", "range_rule", "chi2_p_value"):
        assert key in js
    assert js["verdict_counts"] == {"ok": 11, "short": 1}


def test_wide_q_range_reports_the_wavelengths_of_the_fitted_modes(cli, blurred):
    # a --q-range from far below the first mode: the window says 2 pi / 1e-4 = 62832 px, the
    # modes fitted reach only the span (1000 px), and the output says the latter
    js = cli.json("fit", "cwt", blurred, "--q-range", "1e-4,0.03")
    assert js["q_range"] == pytest.approx([1e-4, 0.03])
    assert js["wavelength_range"][1] == pytest.approx(2 * math.pi / 1e-4)
    assert js["n_modes"] == 4
    assert js["fitted_q_range"] == pytest.approx([Q[0], Q[3]])
    assert js["fitted_wavelength_range"] == pytest.approx([250.0, 1000.0])
    out = cli("fit", "cwt", blurred, "--q-range", "1e-4,0.03").stdout
    assert "fitted modes q = 0.006283 to 0.02513, wavelengths 250 to 1000 px" in out
    assert "62830" not in out


def test_poor_chi2_is_printed_with_its_p_value(cli, blurred):
    every = cli("fit", "cwt", blurred, "--q2-max", "1e9")
    assert "POOR" in every.stdout
    line = next(w for w in every.stderr.splitlines() if "poor fit" in w)
    assert line.startswith("warning: poor fit: chi2_reduced = ") and ", p = " in line
    js = cli.json("fit", "cwt", blurred, "--q2-max", "1e9")
    assert js["chi2_p_value"] < 1e-3 and js["chi2_reduced"] > 10



def test_dominant_mode_is_printed(cli, tmp_path):
    # the first mode measured 5 times more precisely than the others: 96% of the information
    mean = 3.0 / (LENGTH * Q**2)
    err = 0.1 * mean
    err[0] = 0.02 * mean[0]
    params = {"source": "images", "px_per_unit": 1.0, "sigma_px": 1.0, "edge_width_px": 3.0}
    path = _spectrum_file(tmp_path / "d.h5", Q, mean, err, LENGTH, "px", params)
    res = cli("fit", "cwt", path, "--q-range", "0,0.02")
    assert "ONE MODE DOMINATES (q = 0.00628, 93%)" in res.stdout
    assert "warning: one mode dominates: q = 0.006283 holds 93% of the fit's" in res.stderr
    share = cli.json("fit", "cwt", path, "--q-range", "0,0.02")["dominant_modes"][0]
    assert share["share"] > 0.5 and math.isclose(share["q"], Q[0])


def test_joint_fit_prints_each_files_warnings(cli, blurred, tmp_path):
    other = tmp_path / "other.h5"
    other.write_bytes(blurred.read_bytes())
    res = cli("fit", "cwt", blurred, other)
    assert res.stdout.count("    verdicts: ") == 2 and "\nverdicts: " in res.stdout
    assert f"warning: {blurred}: {SPAN_WARNING}" in res.stderr
    assert f"warning: {other}: {SPAN_WARNING}" in res.stderr
    js = cli.json("fit", "cwt", blurred, other)
    assert js["range_rule"].startswith("joint: the narrowest default window")
    assert js["q_range"][1] == pytest.approx(js["files"][0]["q_range"][1])

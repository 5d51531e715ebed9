"""Open segments of capillary waves with a known kT/gamma through extract -> spectrum ->
fit cwt: unbiased with the defaults and with the long waves alone (issue: open-interface
spectra were biased high by the least-squares detrend)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.synthetic_cwt import cwt_segments

TRUTH = 3.0  # kT/gamma in px


def _fits(cli, tmp_path, seed, fit_options):
    np.savez(tmp_path / f"seg{seed}.npz", **cwt_segments(seed, diffusion=TRUTH))
    cli("extract", tmp_path / f"seg{seed}.npz", "-o", tmp_path / f"i{seed}.h5")
    sp = cli.json("spectrum", tmp_path / f"i{seed}.h5", "-o", tmp_path / f"s{seed}.h5")
    assert sp["detrend"] == "chord" and sp["length"] == 700.0
    return [cli.json("fit", "cwt", tmp_path / f"s{seed}.h5", *opts) for opts in fit_options]


OPTIONS = {
    "defaults": (),
    "q2 < 0.5": ("--q2-max", "0.5"),
    "long waves (wavelength > 50 px)": ("--q-range", "0,0.1257"),
}


@pytest.mark.parametrize("seed", [1, 2])
def test_open_segments_recover_kt_over_gamma(cli, tmp_path, seed):
    fits = _fits(cli, tmp_path, seed, OPTIONS.values())
    for name, fit in zip(OPTIONS, fits, strict=True):
        b, (lo, hi) = fit["kt_over_gamma_eff"], fit["kt_over_gamma_eff_ci"]
        assert abs(b / TRUTH - 1) < 0.05, (name, b)
        assert 0 < lo <= TRUTH <= hi, (name, b, lo, hi)
    # the old least-squares detrend, for the record: biased high over q^2 < 0.5
    cli("spectrum", tmp_path / f"i{seed}.h5", "-o", tmp_path / "lin.h5", "--detrend", "linear")
    old = cli.json("fit", "cwt", tmp_path / "lin.h5", "--q2-max", "0.5")
    assert old["kt_over_gamma_eff"] > 1.1 * TRUTH


@pytest.mark.physics
def test_open_segments_coverage_over_seeds(cli, tmp_path):
    seeds = range(100, 140)
    inside = {name: 0 for name in OPTIONS}
    values = {name: [] for name in OPTIONS}
    for seed in seeds:
        for name, fit in zip(OPTIONS, _fits(cli, tmp_path, seed, OPTIONS.values()), strict=True):
            lo, hi = fit["kt_over_gamma_eff_ci"]
            inside[name] += lo <= TRUTH <= hi
            values[name].append(fit["kt_over_gamma_eff"])
    for name in OPTIONS:
        assert abs(np.mean(values[name]) / TRUTH - 1) < 0.02, (name, np.mean(values[name]))
        assert inside[name] >= 0.85 * len(seeds), (name, inside[name])

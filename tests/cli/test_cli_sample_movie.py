"""The microscopy walkthrough of docs/tutorial.md, section 8, on the synthetic movie of
samples/make_sample_movie.py: extract -> spectrum -> fit cwt recovers the kT/gamma that
the movie was made with."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from tests.conftest import ROOT


def _make_movie(path, seed=None):
    spec = importlib.util.spec_from_file_location(
        "make_sample_movie", ROOT / "samples" / "make_sample_movie.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mod.main(path) if seed is None else mod.main(path, seed=seed)
    return mod


def test_sample_movie_end_to_end(cli, tmp_path):
    movie = tmp_path / "collision_movie.tif"
    mod = _make_movie(movie)
    truth = mod.KT_OVER_GAMMA_PX * mod.PIXEL_SIZE_UM  # 2.6 um
    out = tmp_path / "movie.h5"
    res = cli.json("extract", movie, "-o", out, "--overlay", tmp_path / "movie.png")
    assert res["mode"] == "two-channel" and res["axis"] == "y"
    assert res["units"] == "um" and res["px_per_unit"] == pytest.approx(1 / 0.65)
    assert res["frames"] == res["interfaces"] == 24 and res["missing_frames"] == []
    assert res["time_units"] == "s"
    spec = tmp_path / "movie_spectrum.h5"
    cli("spectrum", out, "-o", spec)
    # default options: the fit window follows the resolution measured on the frames
    fit = cli.json("fit", "cwt", spec)
    lo, hi = fit["kt_over_gamma_eff_ci"]
    assert 0 < lo <= truth <= hi
    assert fit["kt_over_gamma_eff"] == pytest.approx(truth, rel=0.20)
    assert fit["wavelength_range"][0] > 8 * 0.65  # the blur limit, beyond 8 px
    assert fit["n_modes"] >= 6


@pytest.mark.physics
def test_textured_movies_with_default_options_over_seeds(cli, tmp_path):
    """Eight movies like the sample (texture, blur, noise, pixel size in the metadata): with
    default options every fit is within 20% of the truth and the intervals cover it."""
    values, covered = [], 0
    for seed in range(1, 9):
        movie = tmp_path / f"m{seed}.tif"
        mod = _make_movie(movie, seed=seed)
        truth = mod.KT_OVER_GAMMA_PX * mod.PIXEL_SIZE_UM
        cli("extract", movie, "-o", tmp_path / f"i{seed}.h5")
        cli("spectrum", tmp_path / f"i{seed}.h5", "-o", tmp_path / f"s{seed}.h5")
        fit = cli.json("fit", "cwt", tmp_path / f"s{seed}.h5")
        lo, hi = fit["kt_over_gamma_eff_ci"]
        values.append(fit["kt_over_gamma_eff"] / truth)
        covered += lo <= truth <= hi
    print("kT/gamma_eff / truth:", [round(v, 3) for v in values], "covered", covered)
    assert all(abs(v - 1) < 0.2 for v in values), values
    assert covered >= 7
    assert abs(float(np.mean(values)) - 1) < 0.08


def test_tutorial_sweep_section(cli, tmp_path):
    """docs/tutorial.md section 9: the bundled bridge sweep, twice, then fit cwt on it."""
    pytest.importorskip("distributed")
    spec = ROOT / "samples" / "sweep_bridges.toml"
    out = tmp_path / "sweep"
    first = cli.json("sweep", spec, "-o", out, "--workers", "2", "--no-progress")
    assert first["runs"] == 4 and first["done"] == 4 and first["failed"] == []
    second = cli.json("sweep", spec, "-o", out, "--workers", "2")
    assert second["done"] == 0 and second["skipped"] == 4
    fit = cli.json("fit", "cwt", out, "--q2-max", "0.5")
    assert len(fit["files"]) == 2
    for r in fit["files"]:
        lo, hi = r["kt_over_gamma_eff_ci"]
        assert 0 < lo < hi

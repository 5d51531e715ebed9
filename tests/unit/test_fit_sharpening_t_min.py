"""``fit_sharpening`` with one ``t_min`` per input: runs of different lengths, each fitted
from where it is stationary, give each file's A exactly as ``fit_cwt`` from that time."""

from __future__ import annotations

from pathlib import Path

import pytest

import interfacelab as il

SAMPLE = Path(__file__).resolve().parents[1] / "data" / "paper_scale_sample" / "fig5"
FILES = [str(SAMPLE / f"fig5_single_L8_kt0.005_g{g}_flat.h5") for g in ("0.02", "0.08", "0.32")]
Q = (1.0, 3.2)


def test_one_t_min_per_input_is_each_files_own_fit():
    t_min = [150.0, None, 100.0]
    fit = il.fit_sharpening(FILES, q_range=Q, t_min=t_min).to_dict()
    for path, t, row in zip(FILES, t_min, fit["files"], strict=True):
        one = il.fit_cwt(path, q_range=Q, t_min=t).to_dict()
        assert row["A"] == pytest.approx(one["A"], rel=1e-12)
        assert row["A_ci"] == pytest.approx(one["A_ci"], rel=1e-12)
    whole = il.fit_sharpening(FILES, q_range=Q).to_dict()["files"]
    assert fit["files"][1]["A"] == whole[1]["A"]  # None: every row of that file
    assert fit["files"][0]["A"] != whole[0]["A"]
    # the same number for each input is that number for all
    same = il.fit_sharpening(FILES, q_range=Q, t_min=[120.0] * 3).to_dict()
    assert same == il.fit_sharpening(FILES, q_range=Q, t_min=120.0).to_dict()


@pytest.mark.parametrize(
    ("t_min", "match"),
    [
        ([1.0, 2.0], "2 values for 3 inputs"),
        ([1.0, -5.0, 2.0], "t_min"),
        ([1.0, float("nan"), 2.0], "t_min"),
    ],
)
def test_bad_t_min_lists_are_one_clear_error(t_min, match):
    with pytest.raises(il.InterfacelabError, match=match):
        il.fit_sharpening(FILES, q_range=Q, t_min=t_min)

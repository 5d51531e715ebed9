"""``docs/make_figures.py --from-data``: Figs. 3 and 5 at the paper's scale from stored data.

The fixture tests/data/paper_scale_sample/ has benchmarks/paper_scale.py's layout (spectra,
per-run JSON records, summary.json) for tiny, short runs: L = 8, 10 (single, vertex) for
Fig. 3 and L = 8 (single, gamma0/kT = 4, 16, 64) for Fig. 5.  Its numbers mean nothing
physically; the tests check that the figures are drawn without running anything and that
every number drawn and printed is summary.json's (or, for Fig. 5's A per spectrum, the
sharpening fit's own per-spectrum A over its window).  summary.json was made with

    python benchmarks/paper_scale.py summary --data tests/data/paper_scale_sample \\
        --fig5-q-range 1.5 3.2
"""

from __future__ import annotations

import contextlib
import io
import json
import shutil
from pathlib import Path

import pytest

from tests.cli.test_paper_figures_smallest import PNG_MAGIC, load_make_figures

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "tests" / "data" / "paper_scale_sample"


@pytest.fixture(scope="module")
def mf():
    return load_make_figures()


@pytest.fixture(scope="module")
def summary():
    return json.loads((SAMPLE / "summary.json").read_text())


@pytest.fixture(scope="module")
def drawn(mf, tmp_path_factory):
    out = tmp_path_factory.mktemp("from_data")
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        res = mf.main(["--from-data", str(SAMPLE), "--out", str(out)])
    return res, out, buf.getvalue()


def test_the_fixture_is_small():
    size = sum(p.stat().st_size for p in SAMPLE.rglob("*") if p.is_file())
    assert size < 1_000_000, size


def test_both_figures_are_written(mf, drawn):
    res, out, _ = drawn
    assert res["missing"] == []
    for fig, name in mf.FROM_DATA_FILES.items():
        png = out / name
        assert res["figures"][str(fig)] == str(png)
        assert png.read_bytes()[:8] == PNG_MAGIC
        assert png.stat().st_size > 20_000, png


def test_fig3_numbers_are_the_summarys(mf, drawn, summary):
    res, _, printed = drawn
    f3 = summary["fig3"]
    assert sorted(res["fig3"]) == ["single", "vertex"]
    for model, d in res["fig3"].items():
        c = f3["collapse"][model]
        assert d["collapse"]["A"] == c["A"] and d["collapse"]["A_ci"] == c["A_ci"]
        assert d["collapse"]["n_modes"] == c["n_modes"] == 10
        assert f"Fig. 3 {model}: collapse A = {mf._ci_text(c['A'], c['A_ci'])}" in printed
        rows = sorted((r for r in f3["systems"] if r["model"] == model), key=lambda r: r["length"])
        assert [s["length"] for s in d["systems"]] == [r["length"] for r in rows] == [8.0, 10.0]
        for s, r in zip(d["systems"], rows, strict=True):
            assert (s["A"], s["A_ci"]) == (r["A"], r["A_ci"])
            assert (s["A_flat"], s["A_flat_ci"]) == (r["A_flat"], r["A_flat_ci"])
            assert (s["A_rough"], s["A_rough_ci"]) == (
                r["bracket"]["A_other"],
                r["bracket"]["A_other_ci"],
            )
            assert s["bracket_agree"] is r["bracket"]["agree"] is False
            assert s["equilibrated"] is r["equilibrated"] is False
            assert f"L = {r['length']:g}: A = {mf._ci_text(r['A'], r['A_ci'])}" in printed
    # the sample's values, to 4 digits
    single = res["fig3"]["single"]
    assert round(single["collapse"]["A"], 4) == 1.1516
    assert round(single["systems"][1]["A"], 4) == 1.2713


def test_fig5_numbers_are_the_summarys_and_the_fits(mf, drawn, summary):
    import interfacelab as il

    res, _, printed = drawn
    f5 = summary["fig5"]
    d = res["fig5"]["single"]
    sh = f5["sharpening"]["single"]
    for k in ("B1", "B1_ci", "B2", "B2_ci", "q_range"):
        assert d["sharpening"][k] == sh[k]
    assert round(sh["B1"], 4) == 0.0648 and round(sh["B2"], 4) == 0.6779
    assert f"B1 = {mf._ci_text(sh['B1'], sh['B1_ci'])}" in printed
    # the summary keeps B1, B2 only: A per spectrum is the sharpening fit's, over its window
    assert d["points_from"] == "refitted"
    rows = sorted(f5["systems"], key=lambda r: r["gamma0_over_kt"])
    files = [str(SAMPLE / "fig5" / n) for r in rows for n in r["spectra"]]
    fit = il.fit_sharpening(files, q_range=tuple(sh["q_range"])).to_dict()
    assert fit["B1"] == pytest.approx(sh["B1"], rel=1e-12)
    assert len(d["points"]) == len(fit["files"]) == 6
    for p, f in zip(d["points"], fit["files"], strict=True):
        assert p["gamma0_over_kt"] == f["gamma0_over_kt"]
        assert p["A"] == pytest.approx(f["A"], rel=1e-12)
        assert p["A_ci"] == pytest.approx(f["A_ci"], rel=1e-12)
        rec = json.loads((SAMPLE / "fig5" / (Path(f["input"]).stem + ".json")).read_text())
        assert p["short_edge_fraction"] == rec["short_edge_fraction"]
        assert p["start"] == rec["start"]
    assert [p["gamma0_over_kt"] for p in d["points"]] == [4.0, 4.0, 16.0, 16.0, 64.0, 64.0]
    # the sample's short-edge fraction rises with gamma0/kT (flat starts: 5.2, 10.7, 33 %)
    flat = [p["short_edge_fraction"] for p in d["points"] if p["start"] == "flat"]
    assert flat == sorted(flat) and round(100 * flat[-1], 1) == 33.0


def test_a_summary_without_fig3_draws_fig5_only_from_its_own_points(mf, tmp_path, capsys):
    data = tmp_path / "data"
    shutil.copytree(SAMPLE / "fig5", data / "fig5")
    s = json.loads((SAMPLE / "summary.json").read_text())
    del s["fig3"]
    # a summary that keeps the sharpening fit's per-spectrum A: those are drawn, not refitted
    files = [
        {"input": f"/elsewhere/{n}", "A": 0.5 + 0.1 * i, "A_ci": [0.4 + 0.1 * i, 0.6 + 0.1 * i]}
        for i, n in enumerate(n for r in s["fig5"]["systems"] for n in r["spectra"])
    ]
    s["fig5"]["sharpening"]["single"]["files"] = files
    (data / "summary.json").write_text(json.dumps(s))
    res = mf.main(["--from-data", str(data), "--out", str(tmp_path / "img")])
    printed = capsys.readouterr().out
    assert res["missing"] == ["fig3"] and list(res["figures"]) == ["5"]
    assert "holds no fig3 systems; not drawn" in printed
    assert not (tmp_path / "img" / mf.FROM_DATA_FILES[3]).exists()
    assert (tmp_path / "img" / mf.FROM_DATA_FILES[5]).read_bytes()[:8] == PNG_MAGIC
    d = res["fig5"]["single"]
    assert d["points_from"] == "summary.json"
    by_start = {(p["gamma0_over_kt"], p["start"]): p["A"] for p in d["points"]}
    rows = sorted(s["fig5"]["systems"], key=lambda r: r["gamma0_over_kt"])
    order = [(r["gamma0_over_kt"], st) for r in rows for st in ("flat", "rough")]
    assert [by_start[k] for k in order] == [f["A"] for f in files]


def test_missing_summary_is_one_line(mf, tmp_path):
    with pytest.raises(SystemExit) as e:
        mf.main(["--from-data", str(tmp_path), "--out", str(tmp_path / "img")])
    msg = str(e.value)
    assert msg.startswith("--from-data: no summary.json in") and "\n" not in msg
    assert not (tmp_path / "img").exists()


def test_from_data_refuses_dry_run(mf, capsys):
    with pytest.raises(SystemExit) as e:
        mf.parse_args(["--from-data", str(SAMPLE), "--dry-run"])
    assert e.value.code == 2
    assert "--from-data runs nothing already" in capsys.readouterr().err


def test_one_length_and_no_fig5(mf, tmp_path, capsys):
    """As the first real data: one model at one L, no Fig. 5 yet; no collapse fit exists."""
    data = tmp_path / "data"
    s = json.loads((SAMPLE / "summary.json").read_text())
    row = next(r for r in s["fig3"]["systems"] if r["model"] == "single" and r["length"] == 10)
    (data / "fig3").mkdir(parents=True)
    for name in row["spectra"]:
        shutil.copyfile(SAMPLE / "fig3" / name, data / "fig3" / name)
    # benchmarks/paper_scale.py's large-scale fit (0.01 <= q <= 1.3: 2 modes at L = 10)
    import interfacelab as il

    large = il.fit_cwt(
        [str(data / "fig3" / n) for n in row["spectra"]], q_range=(0.01, 1.3)
    ).to_dict()
    row.update(A_large_scale=large["A"], A_large_scale_ci=large["A_ci"])
    (data / "summary.json").write_text(json.dumps({"fig3": {"systems": [row], "collapse": {}}}))
    res = mf.main(["--from-data", str(data), "--out", str(tmp_path / "img")])
    printed = capsys.readouterr().out
    assert res["missing"] == ["fig5"] and list(res["figures"]) == ["3"]
    assert "holds no fig5 systems; not drawn" in printed
    assert "Fig. 3 single: no collapse fit (one L)" in printed
    d = res["fig3"]["single"]
    assert d["collapse"] is None and len(d["systems"]) == 1
    s = d["systems"][0]
    assert (s["A"], s["A_ci"]) == (row["A"], row["A_ci"])
    assert (s["A_large_scale"], s["A_large_scale_ci"]) == (large["A"], large["A_ci"])
    assert large["n_modes"] == 4  # 2 modes x 2 starts
    assert f"large-scale window: A = {mf._ci_text(large['A'], large['A_ci'])}" in printed
    assert (tmp_path / "img" / mf.FROM_DATA_FILES[3]).read_bytes()[:8] == PNG_MAGIC

"""docs/paper_figures.md at its own scale: ``docs/make_figures.py --scale small`` in full
(about 10 minutes on 2 cores), the commands it ran against the chapter's, and the physics
the chapter states.

    python -m pytest -m physics tests/physics/test_paper_figures_doc.py
"""

from __future__ import annotations

import shlex

import pytest

from tests.cli.test_paper_figures_smallest import (
    CHAPTER,
    PNG_MAGIC,
    doc_commands,
    finite,
    load_make_figures,
)

pytestmark = pytest.mark.physics


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    mod = load_make_figures()
    out = tmp_path_factory.mktemp("paper_figures")
    summary = mod.main(["--scale", "small", "--out", str(out), "--work", str(out / "work")])
    return mod, out, summary


def test_the_commands_run_are_the_chapters(small):
    mod, out, s = small
    prefix = str(out / "work")
    ran = [shlex.join(shlex.split(c.replace(prefix, str(mod.DEFAULT_WORK)))) for c in s["commands"]]
    assert sorted(ran) == sorted(doc_commands(CHAPTER.read_text()))
    for name in mod.FIGURE_FILES.values():
        assert (out / name).read_bytes()[:8] == PNG_MAGIC


def test_fig2_bridge_variance_collapses_on_the_exact_prefactor(small):
    _, _, s = small
    for potential, expected in (("harmonic", 1 / 6), ("cusp", 1 / 3)):
        d = s["fig2"][potential]
        assert len(d["points"]) == 24
        # 5000 bridges per point: <Var> within ~2 % (one SE) of the exact value
        assert abs(d["prefactor"] / expected - 1) < 0.02, d["prefactor"]
        assert d["ratio_to_exact_max_dev"] < 0.08, d["ratio_to_exact_max_dev"]
        assert d["z_max_abs"] < 4.5


def test_fig3_cellgpu_convention_is_sharper_than_single(small):
    _, _, s = small
    single, cellgpu = s["fig3"]["single"]["joint"], s["fig3"]["cellgpu"]["joint"]
    for j in (single, cellgpu):
        assert finite(j["A"]) and all(finite(v) for v in j["A_ci"])
        assert j["equilibrated"] is False  # t = 1e4 is far from L^2.5-scaled equilibration
    # cellGPU's factor 2 in the force: A about half that of the exact forces
    assert cellgpu["A"] < 0.8 * single["A"]
    assert 0.2 < cellgpu["A"] < 0.9


def test_fig5_small_scale_sharpening_grows_with_gamma0_over_kt(small):
    _, _, s = small
    f5 = s["fig5"]
    assert f5["success"] and finite(f5["B1"]) and finite(f5["B2"])
    pts = sorted(f5["points"], key=lambda p: p["gamma0_over_kt"])
    assert len(pts) == 5
    assert pts[-1]["A"] < pts[0]["A"]
    assert pts[-1]["short_edge_fraction"] > pts[0]["short_edge_fraction"]

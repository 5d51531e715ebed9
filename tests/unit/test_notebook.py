"""docs/api_tour.ipynb runs: every code cell, in order, in one fresh namespace (as a kernel
would), with matplotlib's Agg backend, in an empty folder; the fit it ends with has
finite numbers and a confidence interval around them."""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

NOTEBOOK = Path(__file__).resolve().parents[2] / "docs" / "api_tour.ipynb"


def code_cells(path: Path) -> list[str]:
    nb = json.loads(path.read_text())
    assert nb["nbformat"] == 4
    for cell in nb["cells"]:
        assert cell["cell_type"] in ("code", "markdown", "raw")
        if cell["cell_type"] == "code":
            assert cell["outputs"] == [] and cell["execution_count"] is None  # none stored
    return ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code"]


def test_the_notebook_is_small_and_stores_no_outputs():
    nb = json.loads(NOTEBOOK.read_text())
    assert 10 <= len(nb["cells"]) <= 16
    assert len(code_cells(NOTEBOOK)) >= 6


def test_the_api_tour_runs_to_a_plotted_fit(tmp_path, monkeypatch):
    import matplotlib.pyplot as plt

    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "__main__"}
    try:
        for i, source in enumerate(code_cells(NOTEBOOK)):
            exec(compile(source, f"{NOTEBOOK.name}, code cell {i}", "exec"), namespace)
        fit, spec = namespace["fit"], namespace["spec"]
        assert math.isfinite(fit.A) and math.isfinite(fit.kt_over_gamma_eff)
        lo, hi = fit.A_ci
        assert 0 < lo < fit.A < hi
        assert fit.n_modes >= 3
        q_lo, q_hi = fit.q_range
        assert fit.n_modes == int(((spec.q >= q_lo) & (spec.q <= q_hi)).sum())
        # the fit drawn over the spectrum, axes with units
        ax = namespace["ax"]
        assert "cell" in ax.get_xlabel() and "cell" in ax.get_ylabel()
        assert ax.get_xscale() == ax.get_yscale() == "log"
        assert [p.name for p in tmp_path.iterdir()] == ["spectrum.h5"]
    finally:
        plt.close("all")

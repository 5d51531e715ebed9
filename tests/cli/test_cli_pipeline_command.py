"""``interfacelab pipeline``: simulate -> extract -> spectrum -> fit on a default, in one
command.  Small systems and short runs here (the default run takes about 30 s)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest
import typer
from typer.testing import CliRunner

from interfacelab.cli.main import _Group
from interfacelab.cli.main import app as main_app
from interfacelab.cli.pipeline_command import _lines, _verdict, pipeline
from interfacelab.workflows.pipeline import run_pipeline

PNG = b"\x89PNG\r\n\x1a\n"
CELL_FILES = {"simulation", "interfaces", "spectrum", "spectrum_plot", "fit", "fit_plot"}
BRIDGE_FILES = {"interfaces", "spectrum", "spectrum_plot", "fit", "fit_plot", "fit_bridge"}
SMALL = ("--length", "8", "--steps", "2000")


def _local_app() -> typer.Typer:
    """The top-level group of ``interfacelab`` with only this command (main.py may not
    register it yet); errors become one stderr line exactly as there."""
    app = typer.Typer(
        cls=_Group,
        add_completion=False,
        pretty_exceptions_enable=False,
        rich_markup_mode=None,
    )

    @app.callback()
    def _root() -> None:
        """interfacelab"""

    app.command("pipeline")(pipeline)
    return app


class Invoker:
    def __init__(self):
        self.runner = CliRunner()
        self.app = _local_app()

    def __call__(self, *args, code: int | None = 0):
        result = self.runner.invoke(self.app, ["pipeline", *map(str, args)])
        if code is not None:
            assert result.exit_code == code, (result.exit_code, result.stdout, result.stderr)
        return result

    def json(self, *args) -> dict:
        return json.loads(self(*args, "--json").stdout)

    def fails(self, *args, match: str, code: int = 2) -> str:
        result = self(*args, code=None)
        assert result.exit_code == code, (result.exit_code, result.stdout, result.stderr)
        err = result.stderr
        assert err.count("\n") == 1 and err.endswith("\n"), repr(err)
        assert "Traceback" not in err and "error:" in err
        assert match in err, (match, err)
        return err


@pytest.fixture(scope="module")
def pcli() -> Invoker:
    return Invoker()


@pytest.fixture(scope="module")
def voronoi_run(pcli, tmp_path_factory):
    out = tmp_path_factory.mktemp("pipeline") / "run"
    return out, pcli.json("-o", out, *SMALL, "--seed", "3")


def _check_png(path) -> None:
    data = path.read_bytes()
    assert data[:8] == PNG and len(data) > 5000, (path, len(data))


def test_voronoi_writes_every_file_and_the_fit(voronoi_run):
    out, res = voronoi_run
    for key in (
        "output", "files", "model", "length", "steps", "wall_seconds", "A", "A_ci",
        "kt_over_gamma_eff", "kt_over_gamma_eff_ci", "equilibrated", "warnings",
        "n_modes", "t_min", "frames", "frames_used", "stage_seconds",
    ):  # fmt: skip
        assert key in res, key
    assert res["output"] == str(out) and res["model"] == "voronoi"
    assert res["length"] == 8 and res["steps"] == 2000 and res["n_cells"] == 64
    assert set(res["files"]) == CELL_FILES
    for key, path in res["files"].items():
        p = out / path.rsplit("/", 1)[-1]
        assert str(p) == path and p.is_file() and p.stat().st_size > 0, key
    _check_png(out / "spectrum.png")
    _check_png(out / "fit.png")
    lo, hi = res["A_ci"]
    assert math.isfinite(res["A"]) and lo < res["A"] < hi
    lo, hi = res["kt_over_gamma_eff_ci"]
    assert lo < res["kt_over_gamma_eff"] < hi
    assert res["A"] == pytest.approx(res["kt_over_gamma_eff"] * 0.02 / 0.005)
    # burn-in: the first 20% of the frames are dropped before the spectrum
    assert 0 < res["t_min"] < 20 and res["frames_used"] < res["frames"]
    assert res["equilibrated"] in (True, False, None) and isinstance(res["warnings"], list)
    fit = json.loads((out / "fit.json").read_text())
    assert fit["A"] == pytest.approx(res["A"]) and fit["n_modes"] == res["n_modes"]
    assert res["wall_seconds"] >= sum(res["stage_seconds"].values())


def test_existing_outputs_are_refused_without_work_then_force_reruns(pcli, voronoi_run):
    out, first = voronoi_run
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    err = pcli.fails("-o", out, *SMALL, match="exists")
    assert "--force" in err
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before
    (out / "fit.png").unlink()  # any one existing output is enough to refuse
    pcli.fails("-o", out, *SMALL, match="exists")
    assert not (out / "fit.png").exists()
    result = pcli("-o", out, *SMALL, "--seed", "3", "--force")
    text = result.stdout
    assert "A = gamma0/gamma_eff = " in text and "95% CI [" in text
    assert "equilibrated: " in text and "wrote simulation.h5 interfaces.h5" in text
    assert "pipeline: simulate voronoi" in result.stderr  # stages on stderr
    _check_png(out / "fit.png")
    again = json.loads((out / "fit.json").read_text())
    assert again["A"] == pytest.approx(first["A"])  # same seed, same answer


def test_bridge_model(pcli, tmp_path):
    out = tmp_path / "b"
    res = pcli.json("-o", out, "--model", "bridge", "--samples", "400", "--length", "64")
    assert set(res["files"]) == BRIDGE_FILES
    for name in ("interfaces.h5", "spectrum.h5", "fit.json", "fit_bridge.json"):
        assert (out / name).is_file()
    assert not (out / "simulation.h5").exists()
    _check_png(out / "spectrum.png")
    _check_png(out / "fit.png")
    lo, hi = res["gamma_eff_ci"]
    assert lo < res["gamma_eff"] < hi
    assert res["prediction"] == pytest.approx(0.0366, rel=0.01)  # exact, combined, L = 64
    assert res["prediction_in_ci"] == (lo <= res["prediction"] <= hi)
    assert res["A"] is None and res["q2_max"] == 0.5
    # fit cwt on a bridge reads the slope variance Var(s) = 2 kT/gamma_eff L^2/(L^2 - 1) ...
    var_s = 2 * res["kt"] / res["prediction"] * 64**2 / (64**2 - 1)
    # ... times the lattice walk's q^2 / (4 sin^2(q/2)), 1.00-1.04 at q^2 < 0.5 (measured
    # 0.574 against 1.02 Var(s) = 0.557; the 95% interval is +-5 %)
    assert res["kt_over_gamma_eff"] == pytest.approx(1.02 * var_s, rel=0.08)
    assert res["samples"] == 400 and res["length"] == 64
    br = json.loads((out / "fit_bridge.json").read_text())
    assert br["gamma_eff"] == pytest.approx(res["gamma_eff"])
    text = pcli("-o", out, "--model", "bridge", "--samples", "400", "--force").stdout
    assert "exact equilibrium prediction" in text and "by construction" in text


def test_vertex_model_through_the_use_case(tmp_path):
    res = run_pipeline(tmp_path / "v", model="vertex", length=6, steps=400, seed=2)
    assert set(res["files"]) == CELL_FILES and res["n_cells"] == 36
    assert res["tension_convention"] == "single"
    lo, hi = res["A_ci"]
    assert lo < res["A"] < hi


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (("--length", "-3"), "length"),
        (("--length", "3"), "--length must be >= 4"),
        (("--model", "potts"), "--model"),
        (("--steps", "10"), "--steps must be >= 100"),
        (("--kt", "0"), "kt"),
        (("--gamma0", "-1"), "gamma0"),
        (("--q2-max", "-1"), "q2_max"),
        (("--samples", "100"), "--samples is a bridge option"),
        (("--model", "bridge", "--steps", "100"), "--steps is not used by the bridge"),
        (("--model", "bridge", "--gamma0", "0.1"), "--gamma0 is not used by the bridge"),
        (("--model", "bridge", "--length", "12.5"), "--length must be a whole number"),
        (("--model", "vertex", "--tension-convention", "cellgpu"), "Voronoi option"),
        (("--threads", "0"), "--threads"),
    ],
)
def test_bad_options_one_line_and_nothing_written(pcli, tmp_path, args, match):
    out = tmp_path / "bad"
    pcli.fails("-o", out, *args, match=match)
    assert not out.exists() or not any(out.iterdir())


def test_output_folder_that_is_a_file(pcli, tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    pcli.fails("-o", f, *SMALL, match="not a folder")


def _res(**kw) -> dict:
    res = {
        "model": "voronoi", "length": 12.0, "n_cells": 144, "kt": 0.005, "gamma0": 0.02,
        "tension_convention": "single", "steps": 300000, "time": 3000.0, "frames_used": 481,
        "frames": 601, "t_min": 600.0, "A": 1.1, "A_ci": [0.9, 1.3], "n_modes": 4,
        "q2_max": 5.0, "kt_over_gamma_eff": 0.28, "kt_over_gamma_eff_ci": [0.22, 0.33],
        "equilibrated": False, "files": {"fit": "out/pipeline/fit.json"},
        "output": "out/pipeline", "wall_seconds": 30.0,
    }  # fmt: skip
    res.update(kw)
    return res


@pytest.mark.parametrize("eq", [False, None])
def test_summary_says_when_not_equilibrated(eq):
    text = "\n".join(_lines(_res(equilibrated=eq)))
    assert "not a measurement" in text
    assert ("NO" in text) if eq is False else ("not judged" in text)
    assert "0.45" not in text


def test_summary_when_equilibrated():
    v = _verdict(_res(equilibrated=True))
    assert v.startswith("equilibrated: yes") and "not a measurement" not in v


def test_help_imports_neither_numpy_nor_numba():
    code = (
        "import sys, typer\n"
        "from typer.testing import CliRunner\n"
        "from interfacelab.cli.main import _Group\n"
        "from interfacelab.cli.pipeline_command import pipeline\n"
        "app = typer.Typer(cls=_Group, add_completion=False, rich_markup_mode=None)\n"
        "app.callback()(lambda: None)\n"
        "app.command('pipeline')(pipeline)\n"
        "r = CliRunner().invoke(app, ['pipeline', '--help'])\n"
        "assert r.exit_code == 0 and '--model' in r.stdout, r.stdout\n"
        "bad = [m for m in ('numpy', 'numba', 'interfacelab.workflows') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_registered_in_main():
    names = [c.name for c in main_app.registered_commands]
    if "pipeline" not in names:
        pytest.skip("interfacelab/cli/main.py does not register `pipeline` yet")
    result = CliRunner().invoke(main_app, ["pipeline", "--help"])
    assert result.exit_code == 0 and "--model" in result.stdout

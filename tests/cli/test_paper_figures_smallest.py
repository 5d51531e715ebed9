"""docs/make_figures.py and docs/paper_figures.md cannot rot.

The script runs the paper's Figs. 2, 3 and 5 from real ``interfacelab`` commands; here it runs
at ``--scale smallest`` (about 30-50 s on 2 cores with a warm Numba cache).  The chapter
docs/paper_figures.md shows the commands of ``--scale small``: they must be exactly the
script's, and each must parse as a valid ``interfacelab`` command line.
"""

from __future__ import annotations

import importlib.util
import math
import re
import shlex
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "docs" / "make_figures.py"
CHAPTER = ROOT / "docs" / "paper_figures.md"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def load_make_figures():
    if "make_figures" in sys.modules:
        return sys.modules["make_figures"]
    spec = importlib.util.spec_from_file_location("make_figures", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["make_figures"] = mod  # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


def doc_bash_lines(text: str) -> list[str]:
    """The command lines of the ```bash blocks of a markdown text, continuation lines joined,
    comment lines dropped."""
    lines = []
    for block in re.findall(r"^```bash\n(.*?)^```", text, flags=re.S | re.M):
        joined = re.sub(r"\\\n\s*", " ", block)
        for line in joined.splitlines():
            line = line.strip()
            if line and not line.startswith("#"):
                lines.append(line)
    return lines


def doc_commands(text: str) -> list[str]:
    """The ``interfacelab ...`` commands of the ```bash blocks, normalised by shlex."""
    out = []
    for line in doc_bash_lines(text):
        words = shlex.split(line, comments=True)
        if words and words[0] == "interfacelab":
            out.append(shlex.join(words))
    return out


def parse_command(line: str):
    """Parse one ``interfacelab ...`` line with the real command-line parser (no run)."""
    import typer

    from interfacelab.cli.main import app

    cmd, name, rest = typer.main.get_command(app), "interfacelab", shlex.split(line)[1:]
    while hasattr(cmd, "commands") and rest and rest[0] in cmd.commands:
        name, cmd, rest = rest[0], cmd.commands[rest[0]], rest[1:]
    assert not hasattr(cmd, "commands"), f"not a command: {line}"
    ctx = cmd.make_context(name, list(rest))
    return cmd.name, ctx.params


def finite(x) -> bool:
    return x is not None and math.isfinite(float(x))


@pytest.fixture(scope="module")
def make_figures():
    return load_make_figures()


def test_the_chapter_shows_exactly_the_commands_of_scale_small(make_figures):
    shown = doc_commands(CHAPTER.read_text())
    planned = [shlex.join(shlex.split(c)) for c in make_figures.build_plan("small").command_lines()]
    assert len(shown) == len(set(shown)), "a command is shown twice"
    missing = [c for c in planned if c not in shown]
    extra = [c for c in shown if c not in planned]
    assert not missing, (
        f"{len(missing)} commands of --scale small are not in the chapter: {missing[:3]}"
    )
    assert not extra, f"the chapter shows commands the script does not run: {extra[:3]}"


def test_every_command_of_the_chapter_parses(make_figures):
    shown = doc_commands(CHAPTER.read_text())
    assert len(shown) > 20
    kinds = set()
    for line in shown:
        name, params = parse_command(line)
        kinds.add(name)
        assert params.get("as_json") is True, line
    assert kinds == {"bridge", "voronoi", "extract", "spectrum", "cwt", "sharpening"}
    other = [
        line for line in doc_bash_lines(CHAPTER.read_text()) if not line.startswith("interfacelab ")
    ]
    assert other and all(line.startswith("python docs/make_figures.py") for line in other), other
    for line in other:  # the script's own options must exist too
        make_figures.parse_args(shlex.split(line)[2:])


def test_the_chapter_shows_the_committed_figures(make_figures):
    text = CHAPTER.read_text()
    for name in make_figures.FIGURE_FILES.values():
        assert f"](img/{name})" in text, name
        png = ROOT / "docs" / "img" / name
        assert png.read_bytes()[:8] == PNG_MAGIC, png


def test_dry_run_runs_nothing(make_figures, tmp_path, capsys):
    res = make_figures.main(["--scale", "small", "--work", str(tmp_path / "w"), "--dry-run"])
    assert not (tmp_path / "w").exists()
    printed = capsys.readouterr().out.splitlines()
    assert printed == res["commands"] and len(printed) > 100


def test_figures_subset_keeps_the_runs(make_figures):
    full = make_figures.build_plan("small").command_lines()
    only5 = make_figures.build_plan("small", figures=(5,)).command_lines()
    # Fig. 5 reuses the L = 14 cellgpu run of Fig. 3: the same command, seed included.
    assert [c for c in only5 if "simulate voronoi" in c] == [
        c for c in full if "simulate voronoi" in c and ("fig5_" in c or "cellgpu_L14" in c)
    ]


def test_smallest_scale_makes_the_three_figures(make_figures, tmp_path):
    work = tmp_path / "work"
    s = make_figures.main(["--scale", "smallest", "--out", str(tmp_path), "--work", str(work)])
    for name in make_figures.FIGURE_FILES.values():
        png = tmp_path / name
        assert png.read_bytes()[:8] == PNG_MAGIC, png
        assert png.stat().st_size > 20_000, png
    assert s["commands"] == make_figures.build_plan("smallest", work).command_lines()
    assert (work / "commands.txt").read_text().splitlines() == s["commands"]
    assert (work / "summary.json").is_file()

    for potential in ("harmonic", "cusp"):
        d = s["fig2"][potential]
        assert finite(d["prefactor"]) and all(finite(v) for v in d["prefactor_ci"])
        # exact sampling: <Var> is the exact value within its error (2000 bridges, ~3 %)
        assert d["ratio_to_exact_max_dev"] < 0.15, d
    j = s["fig3"]["single"]["joint"]
    assert finite(j["A"]) and all(finite(v) for v in j["A_ci"]) and j["n_modes"] > 0
    assert isinstance(j["equilibrated"], bool)
    f5 = s["fig5"]
    assert f5["success"] and finite(f5["B1"]) and finite(f5["B2"])
    assert len(f5["points"]) == 3
    for p in f5["points"]:
        assert finite(p["A"]) and finite(p["short_edge_fraction"])
    assert all(finite(v) for v in s["timing"]["command_seconds"].values())

"""``[[cases]]`` in a sweep specification: options that change together (a run time that
grows with the system size), crossed with the grid; every other rule as for [grid]."""

from __future__ import annotations

import tomllib

import pytest

from interfacelab.errors import InputError
from interfacelab.sweep.runner import check_sweep, plan_sweep
from interfacelab.sweep.spec import parse_spec, run_seed

SPEC = """
model = "voronoi"
replicates = 2
seed = 11
[grid]
kt = 0.005
gamma0 = [0.02, 0.08]
save_every = 500
[[cases]]
length = 12
steps = 20000
[[cases]]
length = 20
steps = 90000
[[cases]]
length = 28
steps = 250000
"""


def _spec(text=SPEC):
    return parse_spec(tomllib.loads(text), "s.toml")


def test_cases_are_crossed_with_the_grid():
    spec = _spec()
    points = spec.points()
    # 2 gamma0 x 3 cases, each case's length and steps together
    assert len(points) == 6 and spec.n_points == 6
    assert {(p["length"], p["steps"]) for p in points} == {(12, 20000), (20, 90000), (28, 250000)}
    assert [(p["gamma0"], p["length"]) for p in points[:3]] == [(0.02, 12), (0.02, 20), (0.02, 28)]
    assert all(p["kt"] == 0.005 and p["save_every"] == 500 for p in points)
    runs = spec.runs()
    assert len(runs) == 12
    # a run's seed depends on its parameters alone: as in a grid that lists them
    for r in runs:
        assert r.seed == run_seed(11, r.replicate, r.params)
    one = _spec(
        'model = "voronoi"\nreplicates = 2\nseed = 11\n[grid]\nkt = 0.005\ngamma0 = 0.08\n'
        "save_every = 500\nlength = 20\nsteps = 90000\n"
    )
    same = [r for r in runs if r.params == one.points()[0]]
    assert [r.seed for r in same] == [r.seed for r in one.runs()]
    assert [r.run_id for r in same] == [r.run_id for r in one.runs()]
    assert spec.axes == {"gamma0": [0.02, 0.08], "length": [12, 20, 28],
                         "steps": [20000, 90000, 250000]}  # fmt: skip


def test_manifest_records_the_cases_and_a_spec_without_them_reads_as_before():
    assert _spec().to_dict()["cases"][1] == {"length": 20, "steps": 90000}
    plain = _spec('model = "bridge"\n[grid]\npotential = "cusp"\nkt = 0.1\nlength = 8\nsamples = 3')
    assert "cases" not in plain.to_dict()
    assert plain.cases == () and plain.n_points == 1


def test_cases_pass_the_up_front_checks_and_plan_their_runs(tmp_path):
    spec = _spec()
    check_sweep(spec, tmp_path / "study")
    tasks, _ = plan_sweep(spec, tmp_path / "study")
    assert sorted({(t["params"]["length"], t["params"]["steps"]) for t in tasks}) == [
        (12, 20000),
        (20, 90000),
        (28, 250000),
    ]
    assert not (tmp_path / "study").exists()
    # a bad value in one case is named with its point, as a bad grid value is
    bad = _spec(SPEC.replace("steps = 90000", "steps = -5"))
    with pytest.raises(InputError, match=r"s\.toml: \[grid\] point .*length = 20.*steps"):
        check_sweep(bad, tmp_path / "study2")


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (SPEC.replace("kt = 0.005", "kt = 0.005\nlength = 12"), "`length` is set both in"),
        (SPEC.replace("length = 20", "length = [20, 24]"), r"\[\[cases\]\] 2 `length` is a list"),
        (SPEC.replace("length = 28\n", ""), r"\[\[cases\]\] 3 sets `steps`.*same options"),
        (
            SPEC.replace("length = 28\nsteps = 250000", "length = 12\nsteps = 20000"),
            r"\[\[cases\]\] 3 repeats",
        ),  # fmt: skip
        (SPEC.replace("length = 28", "lenght = 28"), "unknown key `lenght` in .*did you mean"),
        (SPEC.replace("steps = 250000", 'steps = "long"'), r"cases\[3\]\.steps` must be an int"),
        ('model = "voronoi"\ncases = []\n[grid]\nkt = 1', "non-empty array of tables"),
        ('model = "voronoi"\ncases = 3\n[grid]\nkt = 1', "non-empty array of tables"),
        (
            SPEC.replace("length = 12\nsteps = 20000", "length = 12"),
            r"\[\[cases\]\] 1 sets `length`",
        ),  # fmt: skip
    ],
)
def test_bad_cases_are_one_line_naming_the_case(text, match):
    with pytest.raises(InputError, match=match) as err:
        _spec(text)
    assert "\n" not in str(err.value) and str(err.value).startswith("s.toml: ")


def test_required_options_may_come_from_the_cases_and_the_size_counts_them():
    no_steps = SPEC.replace("steps = 20000", "").replace("steps = 90000", "")
    no_steps = no_steps.replace("steps = 250000", "")
    with pytest.raises(InputError, match=r"needs `steps` for model voronoi \(or every"):
        _spec(no_steps)
    big = SPEC.replace("replicates = 2", "replicates = 20000")  # 2 x 3 x 20000 > 1e5
    with pytest.raises(InputError, match=r"2 grid points x 3 cases x 20000 replicates"):
        _spec(big)


def test_a_case_may_set_the_burn_of_its_runs(tmp_path):
    text = SPEC.replace("steps = 20000", "steps = 20000\nt_min = 500")
    text = text.replace("steps = 90000", "steps = 90000\nt_min = 2000")
    text = text.replace("steps = 250000", "steps = 250000\nt_min = 6000")
    spec = _spec(text + "[analysis]\nwindow = 0\n")
    tasks, manifest = plan_sweep(spec, tmp_path / "study")
    burn = {t["params"]["length"]: t["analysis"]["t_min"] for t in tasks}
    assert burn == {12: 500, 20: 2000, 28: 6000}
    assert all("t_min" not in t["params"] for t in tasks)  # not a simulate option: no seed
    assert manifest["spec"]["cases"][2] == {"length": 28, "steps": 250000, "t_min": 6000}
    assert "t_min" not in spec.axes and spec.case_keys == ["length", "steps"]
    # the runs and seeds are those of the same cases without t_min
    assert [r.seed for r in spec.runs()] == [r.seed for r in _spec().runs()]


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (
            SPEC.replace("steps = 20000", "steps = 20000\nt_min = 5") + "[analysis]\nt_min = 1\n",
            "`t_min` is set both in \\[analysis\\] and in \\[\\[cases\\]\\] 1",
        ),  # fmt: skip
        (SPEC.replace("steps = 20000", "steps = 20000\nt_min = -5"), "t_min` must be finite"),
        (
            'model = "voronoi"\n[grid]\nlength = 8\nkt = 0.005\ngamma0 = 0.02\nsteps = 10\n'
            "save_every = 5\n[[cases]]\nt_min = 1\n[[cases]]\nt_min = 2\n",
            "set only t_min; a case must set a simulate option",
        ),
        (
            SPEC.replace("steps = 20000", "steps = 20000\nt_min = 1")
            .replace("steps = 90000", "steps = 90000\nt_min = 1")
            .replace("length = 28\nsteps = 250000", "length = 12\nsteps = 20000\nt_min = 2"),
            r"\[\[cases\]\] 1 and 3 differ only in t_min",
        ),
    ],
)
def test_bad_case_burns(text, match):
    with pytest.raises(InputError, match=match):
        _spec(text)


def test_a_large_grid_with_cases_is_checked_by_selection(tmp_path):
    """Beyond 500 points the up-front check takes a selection: every case on the first
    point and on the largest; a bad value in a case is still found."""
    gammas = ", ".join(str(0.01 + 0.001 * i) for i in range(300))
    text = SPEC.replace("gamma0 = [0.02, 0.08]", f"gamma0 = [{gammas}]")
    text = text.replace("steps = 20000", "steps = 20000\nt_min = 500")
    text = text.replace("steps = 90000", "steps = 90000\nt_min = 2000")
    text = text.replace("steps = 250000", "steps = 250000\nt_min = 6000")
    spec = _spec(text)
    assert spec.n_points == 900
    check_sweep(spec, tmp_path / "study")
    with pytest.raises(InputError, match=r"length = 20.*steps"):
        check_sweep(_spec(text.replace("steps = 90000", "steps = -1")), tmp_path / "s2")

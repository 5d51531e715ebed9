"""The simulation parameters are declared once (interfacelab.parameters): the command's
options, the use cases' keywords, the files' /parameters, the resume checks and the sweep's
grid all follow the declaration, and each parameter has one rule with one message."""

from __future__ import annotations

import inspect
import json

import h5py
import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from interfacelab.cli import simulate as cli_simulate
from interfacelab.cli.main import app
from interfacelab.errors import InputError
from interfacelab.parameters import BRIDGE, PARAMETERS, VERTEX, VORONOI
from interfacelab.sweep.runner import check_runs
from interfacelab.sweep.spec import GRID_KEYS, USED_ONLY_WITH, parse_spec, simulate_options
from interfacelab.workflows import simulate

MODELS = ("bridge", "voronoi", "vertex")
#: Options of the simulate commands that are not model parameters.
COMMAND_OWN = {
    "bridge": ["output", "threads", "progress", "force", "as_json"],
    "voronoi": ["output", "resume", "threads", "progress", "force", "as_json"],
    "vertex": ["output", "resume", "threads", "progress", "force", "as_json"],
}
WORKFLOW = {
    "bridge": simulate.simulate_bridge_file,
    "voronoi": simulate.simulate_voronoi_file,
    "vertex": simulate.simulate_vertex_file,
}


def _command(model: str):
    return typer.main.get_command(cli_simulate.app).commands[model]


@pytest.mark.parametrize("model", MODELS)
def test_every_declared_parameter_is_an_option_with_its_default_and_help(model):
    declared = [p for p in PARAMETERS[model] if p.cli]
    params = _command(model).params
    names = [p.name for p in params]
    # output first, then the declared parameters in their order, then the command's own
    assert names == [COMMAND_OWN[model][0], *(p.name for p in declared), *COMMAND_OWN[model][1:]]
    options = {p.name: p for p in params}
    for p in declared:
        option = options[p.name]
        assert option.opts == [f"--{p.name.replace('_', '-')}"]
        default = getattr(option.default, "value", option.default)
        assert default == (None if p.optional else p.default), p.name
        assert option.help == p.help_text
    helptext = CliRunner().invoke(app, ["simulate", model, "--help"], terminal_width=200).stdout
    for p in declared:
        kind = "|".join(p.choices) if p.choices else {float: "float", int: "int"}[p.type]
        assert f"--{p.name.replace('_', '-')} <{kind}>" in helptext, p.name
    # the help of the bridge's coefficients states their declared defaults
    assert "default 0.01)" in options.get("gamma", options["kt"]).help or model != "bridge"


def test_a0_is_a_parameter_of_the_library_and_the_sweep_not_an_option():
    for model in ("voronoi", "vertex"):
        assert "a0" in PARAMETERS[model] and "a0" in GRID_KEYS[model]
        assert "a0" not in [p.name for p in _command(model).params]


@pytest.mark.parametrize("model", MODELS)
def test_the_use_cases_take_the_declared_keywords_with_the_declared_defaults(model):
    signature = inspect.signature(WORKFLOW[model]).parameters
    for p in PARAMETERS[model]:
        assert signature[p.name].kind is inspect.Parameter.KEYWORD_ONLY
        assert signature[p.name].default == (None if p.optional else p.default)


@pytest.mark.parametrize("model", MODELS)
def test_sweep_grid_keys_are_the_declared_names(model):
    declared = PARAMETERS[model]
    assert set(GRID_KEYS[model]) == set(declared.names) - {"seed"}
    kinds = {float: (int, float), int: int, str: str}
    assert GRID_KEYS[model] == {k: kinds[declared[k].type] for k in GRID_KEYS[model]}
    assert USED_ONLY_WITH[model] == {
        p.name: (*p.used_with, declared[p.used_with[0]].default)
        for p in declared
        if p.used_with is not None
    }


def test_sweep_runs_get_the_declared_defaults_of_the_terms_they_use():
    opts = simulate_options("bridge", {"potential": "combined"})
    assert (opts["gamma"], opts["cusp"]) == (BRIDGE["gamma"].default, BRIDGE["cusp"].default)
    assert (opts["gamma"], opts["cusp"]) == (0.01, 0.008)
    assert "cusp" not in simulate_options("bridge", {"potential": "harmonic"})
    assert "gamma" not in simulate_options("bridge", {"potential": "cusp"})
    assert simulate_options("voronoi", {"ka": 2.0}) == {"ka": 2.0}


def test_resume_keys_are_the_physical_parameters_and_the_seed_and_frame_spacing():
    for declared in (VORONOI, VERTEX):
        physical = {p.name for p in declared if p.physical}
        fixed = {"model", "n_cells", "seed", "save_every", "initial_roughness"}
        assert set(declared.resume_keys()) == fixed | physical
        run_options = {p.name for p in declared if not p.physical}
        assert run_options == {
            "steps", "save_every", "seed", "relax_steps", "initial_roughness", "hmc_acceptance",
        }  # fmt: skip
    assert "t1_length" in VERTEX.resume_keys() and "tension_convention" in VORONOI.resume_keys()


def test_the_file_records_the_checked_parameters_and_resume_refuses_a_changed_one(tmp_path):
    out = tmp_path / "v.h5"
    kw = dict(length=6.0, steps=20, save_every=10, seed=3, ka=0.5, progress=False)
    res = simulate.simulate_voronoi_file(out, **kw)
    assert (res["frames"], res["n_cells"]) == (3, 36)
    with h5py.File(out) as f:
        attrs = {
            k: (v.item() if isinstance(v, np.generic) else v)
            for k, v in f["parameters"].attrs.items()
        }
    record = VORONOI.check(**{k: v for k, v in kw.items() if k != "progress"})
    assert attrs == record
    assert record["thermostat"] == "none" and record["box"] == 6.0 and record["ka"] == 0.5
    with pytest.raises(InputError, match=r"--ka 1.0 differs from the run being resumed \(0.5\)"):
        simulate.simulate_voronoi_file(out, **{**kw, "ka": 1.0, "steps": 30}, resume=True)
    # a run option (relax_steps) may change; steps extends the run
    res = simulate.simulate_voronoi_file(out, **{**kw, "steps": 30, "relax_steps": 3}, resume=True)
    assert (res["resumed_from"], res["steps"], res["frames"]) == (20, 30, 4)


def _cli_error(*args) -> str:
    result = CliRunner().invoke(app, [str(a) for a in args])
    assert result.exit_code == 2, (result.stdout, result.stderr)
    err = result.stderr
    assert err.count("\n") == 1 and err.startswith("interfacelab: error: "), err
    return err.removeprefix("interfacelab: error: ").strip()


def _spec_error(model: str, grid: dict) -> str:
    base = {
        "bridge": {"potential": "combined", "kt": 0.01, "length": 8, "samples": 3},
        "voronoi": {"length": 4, "kt": 0.005, "gamma0": 0.02, "steps": 10, "save_every": 5},
    }[model if model == "bridge" else "voronoi"]
    spec = parse_spec({"model": model, "grid": {**base, **grid}}, "s.toml")
    with pytest.raises(InputError) as e:
        check_runs(spec)
    return str(e.value)


MD = {"dynamics": "md"}
LANGEVIN = {"method": "langevin"}


@pytest.mark.parametrize(
    ("model", "name", "value", "extra", "message"),
    [
        ("voronoi", "ka", -1.0, {}, "`ka` must be finite and >= 0; got -1.0"),
        ("voronoi", "dt", 0.0, {}, "`dt` must be finite and > 0; got 0.0"),
        ("voronoi", "gamma0", -0.5, {}, "`gamma0` must be finite and >= 0; got -0.5"),
        ("voronoi", "length", 3.0, {}, "--length must be >= 4 (N = round(L^2) >= 16 cells); got 3"),
        ("vertex", "t1_length", 0.7, {}, "--t1-length must be < 0.5; got 0.7"),
        ("vertex", "thermostat_tau", -1.0, MD, "`thermostat_tau` must be finite and > 0; got -1.0"),
        ("bridge", "kt", 0.0, {}, "`kt` must be finite and > 0; got 0.0"),
        ("bridge", "samples", 0, {}, "--samples must be >= 1; got 0"),
        ("bridge", "relax", -8.0, LANGEVIN, "`relax` must be finite and > 0; got -8.0"),
    ],
)  # fmt: skip
def test_one_rule_one_message_from_the_cli_the_use_case_and_a_sweep(
    tmp_path, model, name, value, extra, message
):
    out = tmp_path / "o.h5"
    args = [a for k, v in {**extra, name: value}.items() for a in (f"--{k.replace('_', '-')}", v)]
    assert _cli_error("simulate", model, "-o", out, *args) == message
    with pytest.raises(InputError) as e:
        WORKFLOW[model](out, **extra, **{name: value})
    assert str(e.value) == message and e.value.option == name
    spec_message = _spec_error(model, {**extra, name: [value]})
    assert spec_message == f"s.toml: [grid] point {name} = {json.dumps(value)}: {message}"
    with pytest.raises(InputError) as e:
        PARAMETERS[model].check(**extra, **{name: value})
    assert str(e.value) == message
    assert not out.exists()


def test_a_coefficient_the_potential_lacks_is_refused_alike():
    message = "--gamma is not used by the cusp potential"
    assert (
        _cli_error("simulate", "bridge", "-o", "x.h5", "--potential", "cusp", "--gamma", "0.1")
        == message
    )
    with pytest.raises(InputError, match=message):
        simulate.simulate_bridge_file("x.h5", potential="cusp", gamma=0.1)
    checked = BRIDGE.check(potential="cusp")
    assert (checked["gamma"], checked["cusp"]) == (0.0, 0.008)
    assert BRIDGE.record(checked) == {
        "model": "bridge", "potential": "cusp", "kt": 0.01, "gamma": 0.0, "cusp": 0.008,
        "length": 100, "samples": 10000, "method": "exact",
    }  # fmt: skip
    langevin = BRIDGE.record(BRIDGE.check(method="langevin"))
    assert (langevin["relax"], langevin["inner_dt"]) == (8.0, 0.05)


def test_the_models_apply_the_declared_rules():
    from interfacelab.models.vertex import evaluate as vertex_evaluate
    from interfacelab.models.voronoi import evaluate

    rng = np.random.default_rng(1)
    positions = rng.uniform(0, 6, (36, 2))
    types = (positions[:, 0] < 3).astype(int)
    ok = evaluate(positions, types, 6.0, ka=0.0, p0=0.0)  # the chosen rule: kA, p0 >= 0
    assert np.isfinite(ok.energy) and ok.energy_quad == pytest.approx(np.sum(ok.perimeters**2))
    with pytest.raises(InputError, match=r"^`gamma0` must be finite and >= 0; got -0.1$"):
        evaluate(positions, types, 6.0, gamma0=-0.1)
    with pytest.raises(InputError, match=r"^`ka` must be finite and >= 0; got -1.0$"):
        vertex_evaluate(np.zeros((3, 2)), [[0, 1, 2]] * 3, [0, 1, 0], 6.0, ka=-1.0)
    assert VORONOI.check(ka=0.0, p0=0.0)["ka"] == 0.0


@pytest.mark.parametrize("model", MODELS)
def test_the_sweeps_own_lists_name_only_declared_parameters(model):
    """The sweep's policies (required grid keys, the options that size a run, the options
    that select others) are lists of names; each must be a declared parameter."""
    from interfacelab.sweep import runner, spec

    declared = set(PARAMETERS[model].names)
    for what, names in (
        ("REQUIRED", spec.REQUIRED[model]),
        ("LARGEST", runner.LARGEST[model]),
        ("SMALLEST", runner.SMALLEST[model]),
        ("SELECTORS", runner.SELECTORS[model]),
    ):
        assert set(names) <= declared, (what, set(names) - declared)

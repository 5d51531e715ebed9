"""Sweep specifications: a TOML file describing a grid of runs of one model.

::

    model = "voronoi"          # "voronoi", "vertex" or "bridge"
    replicates = 5             # independent runs per grid point
    seed = 1                   # base seed: every run's seed is derived from it

    [grid]                     # simulate options, with underscores; a list is an axis
    kt = 0.005
    gamma0 = [0.02, 0.08]
    save_every = 500

    [[cases]]                  # optional: options that change together (no lists);
    length = 12                # the runs are the grid's points x the cases
    steps = 20000
    [[cases]]
    length = 20
    steps = 90000

    [analysis]                 # optional: what to do with each run's output
    extract = true             # voronoi / vertex: interfaces from the snapshots
    spectrum = true            # spectrum of the interfaces
    t_min = 2000               # spectrum --t-min
    window = 0                 # spectrum --window (0: none)

A run's seed is derived from the base seed, its replicate number and its parameters
(:func:`run_seed`), so adding a grid value does not change the seeds of existing runs and
a run can be repeated with the single command (the manifest records every seed).

A run's parameters are its grid point less the options its model does not use there
(:data:`USED_ONLY_WITH`): a grid over ``potential = ["harmonic", "cusp", "combined"]`` with
one ``gamma`` and one ``cusp`` gives the harmonic runs no ``cusp`` and the cusp runs no
``gamma``, so points that differ only in an unused option are one run.  The options a
point leaves out get the defaults of ``interfacelab simulate MODEL`` (:func:`simulate_options`).
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from interfacelab.errors import InputError
from interfacelab.parameters import MODELS, PARAMETERS
from interfacelab.validation import MAX_SEED

__all__ = [
    "MAX_RUNS",
    "MODELS",
    "RUN_LENGTH_KEYS",
    "RunSpec",
    "SweepSpec",
    "load_spec",
    "parse_spec",
    "run_params",
    "run_seed",
    "simulate_options",
    "spec_without_run_length",
    "without_run_length",
]

#: The most runs one sweep may hold (grid points x replicates).
MAX_RUNS = 100_000
#: The largest specification file read (bytes): a spec holds lists of values, not data.
MAX_SPEC_BYTES = 1 << 20
#: The most samples per interface a sweep's spectra may ask for ([analysis] points).
MAX_POINTS = 1 << 20

_NUM = (int, float)
_KINDS = {float: _NUM, int: int, str: str}
#: The simulate options a grid may hold, per model, with their types: every declared
#: parameter (:mod:`interfacelab.parameters`) but the seed, which the sweep derives.
GRID_KEYS = {
    model: {p.name: _KINDS[p.type] for p in PARAMETERS[model] if p.in_grid} for model in MODELS
}
#: Options every run of a model needs.
REQUIRED = {
    "voronoi": ("length", "kt", "gamma0", "steps", "save_every"),
    "vertex": ("length", "kt", "gamma0", "steps", "save_every"),
    "bridge": ("potential", "kt", "length", "samples"),
}
ANALYSIS_KEYS = {
    "extract": bool,
    "spectrum": bool,
    "t_min": _NUM,
    "window": _NUM,
    "points": int,
}
TOP_KEYS = {"model", "replicates", "seed", "grid", "cases", "analysis", "name"}
#: [analysis] options a case may set for its runs (the burn grows with the run).
CASE_ANALYSIS_KEYS = ("t_min",)
#: The options ``sweep --extend`` may raise in the spec of an existing sweep folder: a run
#: whose ``steps`` grew is resumed from its last frame with its seed and lengthened.
RUN_LENGTH_KEYS = ("steps",)

#: Options a run uses only for some values of another option: option -> (that option,
#: the values that use it, its default).  Elsewhere the option is left out of the run.
USED_ONLY_WITH = {
    model: {
        p.name: (*p.used_with, PARAMETERS[model][p.used_with[0]].default)
        for p in PARAMETERS[model]
        if p.used_with is not None
    }
    for model in MODELS
}


def run_params(model: str, point: dict) -> dict:
    """A grid point less the options its model does not use there (see :data:`USED_ONLY_WITH`).

    >>> run_params("bridge", {"potential": "cusp", "gamma": 0.01, "cusp": 0.008})
    {'potential': 'cusp', 'cusp': 0.008}
    """
    rules = USED_ONLY_WITH.get(model, {})
    out = {}
    for key, value in point.items():
        rule = rules.get(key)
        if rule is not None:
            selector, using, default = rule
            if point.get(selector, default) not in using:
                continue
        out[key] = value
    return out


def simulate_options(model: str, params: dict) -> dict:
    """The keyword arguments of the model's simulate function for a run's parameters.

    The parameters, plus the defaults of the options that are used only with some
    values of another (:attr:`interfacelab.parameters.Parameter.optional`: a bridge's
    ``gamma`` and ``cusp``) where the run uses them and the point gives none.  The
    other options left out take the declared defaults, which are the command's.
    """
    opts = dict(params)
    declared = PARAMETERS[model]
    for p in declared:
        if p.optional and p.name not in opts and declared.uses(p, opts):
            opts[p.name] = p.default
    return opts


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: its parameters, replicate, seed and folder name."""

    run_id: str
    params: dict
    replicate: int
    seed: int

    def to_dict(self) -> dict:
        return {
            "id": self.run_id,
            "params": dict(self.params),
            "replicate": self.replicate,
            "seed": self.seed,
        }


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep specification."""

    model: str
    replicates: int
    seed: int
    grid: dict
    analysis: dict = field(default_factory=dict)
    name: str = "sweep"
    source: str = ""
    #: ``[[cases]]``: tables of options set together; the runs are the grid x the cases.
    cases: tuple = ()

    @property
    def axes(self) -> dict:
        """The axes: the grid's keys whose value is a list, then the cases' keys (each with
        its values in case order, which may repeat)."""
        out = {k: v for k, v in self.grid.items() if isinstance(v, list)}
        for key in self.case_keys:
            out[key] = [c[key] for c in self.cases]
        return out

    @property
    def case_keys(self) -> list[str]:
        """The simulate options the cases set (every case sets the same ones)."""
        return list(self.simulate_cases[0]) if self.cases else []

    @property
    def simulate_cases(self) -> list[dict]:
        """The cases' simulate options (their ``t_min`` left out)."""
        return [_split_case(c)[0] for c in self.cases]

    @functools.cached_property
    def _case_analysis(self) -> dict:
        """Canonical params -> the [analysis] options its case sets (none: empty)."""
        out: dict = {}
        for p, extra in self._case_runs():
            if extra:
                out.setdefault(_canonical(p), extra)
        return out

    def _case_runs(self):
        """(params, the case's [analysis] options) of every grid point x case, in order."""
        keys = list(self.grid)
        values = [v if isinstance(v, list) else [v] for v in self.grid.values()]
        for point in itertools.product(*values):
            for case in self.cases or ({},):
                sim, extra = _split_case(case)
                yield run_params(self.model, {**dict(zip(keys, point, strict=True)), **sim}), extra

    @property
    def n_points(self) -> int:
        """Grid points x cases, before options a run does not use are left out."""
        return n_grid_points(self.grid) * max(1, len(self.cases))

    def values(self, key: str, default=None) -> list:
        """Every value ``key`` takes in the grid or the cases (``[default]`` where neither
        sets it)."""
        if key in self.grid:
            v = self.grid[key]
            return list(v) if isinstance(v, list) else [v]
        if key in self.case_keys:
            return [c[key] for c in self.cases]
        return [default]

    def points(self) -> list[dict]:
        """The distinct runs' parameters (:func:`run_params`), in grid order (last axis
        fastest), each grid point with every case in turn."""
        seen, out = set(), []
        for params, _ in self._case_runs():
            key = _canonical(params)
            if key not in seen:
                seen.add(key)
                out.append(params)
        return out

    def runs(self) -> list[RunSpec]:
        """Every run, grid points in order (the last axis fastest), replicates innermost."""
        runs = []
        for params in self.points():
            for r in range(self.replicates):
                seed = run_seed(self.seed, r, params)
                runs.append(RunSpec(_run_id(params, r), params, r, seed))
        return runs

    def to_dict(self) -> dict:
        out = {
            "model": self.model,
            "replicates": self.replicates,
            "seed": self.seed,
            "grid": self.grid,
            "analysis": self.analysis,
            "name": self.name,
        }
        if self.cases:  # a spec without cases reads as before (manifests compare this)
            out["cases"] = [dict(c) for c in self.cases]
        return out

    def analysis_options(self, params: dict | None = None) -> dict:
        """The analysis table with its defaults filled in, and, for the run of ``params``,
        what its case sets (``t_min``)."""
        cell = self.model != "bridge"
        out = {"extract": cell, "spectrum": True, "t_min": None, "window": None, "points": None}
        out.update(self.analysis)
        if params is not None:
            out.update(self._case_analysis.get(_canonical(params), {}))
        for key in ("window", "points"):  # 0: the spectrum's default
            if out.get(key) in (0, 0.0):
                out[key] = None
        return out


def _canonical(params: dict) -> str:
    return json.dumps(params, sort_keys=True, separators=(",", ":"))


def without_run_length(params: dict) -> str:
    """The canonical text of a run's parameters less its length (:data:`RUN_LENGTH_KEYS`):
    two runs with the same text differ only in how long they run."""
    return _canonical({k: v for k, v in params.items() if k not in RUN_LENGTH_KEYS})


def spec_without_run_length(spec: dict) -> dict:
    """A spec's :meth:`SweepSpec.to_dict` with the run lengths taken out of the grid and
    the cases: two specs equal here differ only in how long their runs are."""
    out = dict(spec)
    out["grid"] = {k: v for k, v in spec.get("grid", {}).items() if k not in RUN_LENGTH_KEYS}
    if "cases" in spec:
        out["cases"] = [
            {k: v for k, v in c.items() if k not in RUN_LENGTH_KEYS} for c in spec["cases"]
        ]
    return out


def run_seed(base: int, replicate: int, params: dict) -> int:
    """The seed of one run: a hash of the base seed, the replicate and the parameters."""
    text = f"{int(base)}|{int(replicate)}|{_canonical(params)}"
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:4], "little") & 0x7FFFFFFF


def run_folder_name(params: dict, replicate: int) -> str:
    """The id of a run, which names its folder: ``run-<hash of the parameters>-r<replicate>``."""
    return _run_id(params, replicate)


def _run_id(params: dict, replicate: int) -> str:
    h = hashlib.sha256(_canonical(params).encode()).hexdigest()[:8]
    return f"run-{h}-r{replicate}"


def _type_name(t) -> str:
    if t is _NUM:
        return "a number"
    return {int: "an integer", str: "a string", bool: "true or false"}[t]


def _check_value(where: str, key: str, value, kind) -> None:
    ok = isinstance(value, kind) and not (kind is not bool and isinstance(value, bool))
    if kind is _NUM and isinstance(value, bool):
        ok = False
    if not ok:
        raise InputError(
            f"{where}: `{key}` must be {_type_name(kind)}; got {value!r} ({type(value).__name__})"
        )


def _suggest(key: str, allowed) -> str:
    import difflib

    close = difflib.get_close_matches(key, list(allowed), n=1)
    return f" (did you mean `{close[0]}`?)" if close else ""


def _split_case(case: dict) -> tuple[dict, dict]:
    """A case's simulate options and its [analysis] options (:data:`CASE_ANALYSIS_KEYS`)."""
    sim = {k: v for k, v in case.items() if k not in CASE_ANALYSIS_KEYS}
    return sim, {k: v for k, v in case.items() if k in CASE_ANALYSIS_KEYS}


def n_grid_points(grid: dict) -> int:
    """The product of the lengths of the grid's axes (its list values)."""
    return math.prod(len(v) for v in grid.values() if isinstance(v, list))


def _check_size(where: str, grid: dict, replicates: int, n_cases: int = 0) -> None:
    """Refuse a grid of more than :data:`MAX_RUNS` runs before its values are looked at."""
    points = n_grid_points(grid)
    runs = points * max(1, n_cases) * replicates
    if runs > MAX_RUNS:
        cases = f" x {n_cases} cases" if n_cases else ""
        raise InputError(
            f"{where}: {points} grid points{cases} x {replicates} replicates = {runs} runs, "
            f"more than the {MAX_RUNS} a sweep may hold; split it into several sweeps"
        )


def _check_cases(where: str, cases, grid: dict, allowed: dict, model: str, analysis) -> tuple:
    """Validate ``[[cases]]``: a non-empty list of tables of grid keys (and
    :data:`CASE_ANALYSIS_KEYS`), scalar values, the same keys in every case, none of them in
    [grid] or [analysis], no case twice, no two cases that differ only in analysis."""
    if not isinstance(cases, list) or not cases or not all(isinstance(c, dict) for c in cases):
        raise InputError(f"{where}: `cases` must be a non-empty array of tables ([[cases]] blocks)")
    if len(cases) > MAX_RUNS:
        raise InputError(
            f"{where}: {len(cases)} [[cases]], more than the {MAX_RUNS} runs a sweep may hold"
        )
    keys = list(cases[0])
    if keys and all(k in CASE_ANALYSIS_KEYS for k in keys):
        raise InputError(
            f"{where}: the [[cases]] set only {', '.join(keys)}; a case must set a simulate "
            "option (put one value in [analysis])"
        )
    seen, runs = set(), {}
    for i, case in enumerate(cases, 1):
        if not case:
            raise InputError(f"{where}: [[cases]] {i} is empty")
        for key, value in case.items():
            if key in CASE_ANALYSIS_KEYS:
                if isinstance(analysis, dict) and key in analysis:
                    raise InputError(
                        f"{where}: `{key}` is set both in [analysis] and in [[cases]] {i}; "
                        "give it in one place"
                    )
                _check_value(where, f"cases[{i}].{key}", value, ANALYSIS_KEYS[key])
                _check_analysis_value(where, key, value)
                continue
            if key not in allowed:
                raise InputError(
                    f"{where}: unknown key `{key}` in [[cases]] {i} for model {model}"
                    f"{_suggest(key, allowed)}; allowed: {', '.join(sorted(allowed))}"
                )
            if key in grid:
                raise InputError(
                    f"{where}: `{key}` is set both in [grid] and in [[cases]] {i}; give it in "
                    "one place"
                )
            if isinstance(value, list):
                raise InputError(
                    f"{where}: [[cases]] {i} `{key}` is a list; a case sets one value per "
                    "option (put an axis in [grid])"
                )
            _check_value(where, f"cases[{i}].{key}", value, allowed[key])
        if set(case) != set(keys):
            raise InputError(
                f"{where}: [[cases]] {i} sets {', '.join(f'`{k}`' for k in sorted(case))}, "
                f"[[cases]] 1 sets {', '.join(f'`{k}`' for k in sorted(keys))}: every case "
                "must set the same options"
            )
        text = _canonical(case)
        if text in seen:
            raise InputError(f"{where}: [[cases]] {i} repeats an earlier case")
        seen.add(text)
        sim = _canonical(_split_case(case)[0])
        if sim in runs:
            raise InputError(
                f"{where}: [[cases]] {runs[sim]} and {i} differ only in "
                f"{', '.join(CASE_ANALYSIS_KEYS)}: they are the same runs"
            )
        runs[sim] = i
    return tuple({k: case[k] for k in keys} for case in cases)


def parse_spec(data: dict, where: str = "spec") -> SweepSpec:
    """Validate a parsed TOML document (a dict) as a sweep specification.

    Raises
    ------
    InputError
        One line naming the file and the offending key: an unknown key, a wrong type, an
        empty grid axis, a missing option, an unknown model.
    """
    for key in data:
        if key not in TOP_KEYS:
            raise InputError(f"{where}: unknown key `{key}`{_suggest(key, TOP_KEYS)}")
    model = data.get("model")
    if model is None:
        raise InputError(f"{where}: `model` is missing (one of {', '.join(MODELS)})")
    if model not in MODELS:
        raise InputError(f"{where}: `model` must be one of {', '.join(MODELS)}; got {model!r}")
    replicates = data.get("replicates", 1)
    _check_value(where, "replicates", replicates, int)
    if not 1 <= replicates <= MAX_RUNS:
        raise InputError(
            f"{where}: `replicates` must lie in 1..{MAX_RUNS} (the most runs a sweep may "
            f"hold); got {replicates}"
        )
    seed = data.get("seed", 1)
    _check_value(where, "seed", seed, int)
    if not 0 <= seed <= MAX_SEED:
        raise InputError(f"{where}: `seed` must lie in 0..{MAX_SEED} (2^63 - 1); got {seed}")
    grid = data.get("grid")
    if not isinstance(grid, dict) or not grid:
        raise InputError(f"{where}: the [grid] table is missing or empty")
    raw_cases = data.get("cases")
    n_cases = len(raw_cases) if isinstance(raw_cases, list) else 0
    _check_size(where, grid, replicates, n_cases)
    allowed = GRID_KEYS[model]
    cases = (
        ()
        if raw_cases is None
        else _check_cases(where, raw_cases, grid, allowed, model, data.get("analysis", {}))
    )
    for key, value in grid.items():
        if key not in allowed:
            raise InputError(
                f"{where}: unknown [grid] key `{key}` for model {model}"
                f"{_suggest(key, allowed)}; allowed: {', '.join(sorted(allowed))}"
            )
        values = value if isinstance(value, list) else [value]
        if isinstance(value, list) and not value:
            raise InputError(f"{where}: [grid] `{key}` is an empty list: the grid has no runs")
        for v in values:
            _check_value(where, f"grid.{key}", v, allowed[key])
        if isinstance(value, list) and len(set(map(repr, value))) != len(value):
            raise InputError(f"{where}: [grid] `{key}` repeats a value")
    set_by_cases = _split_case(cases[0])[0] if cases else {}
    missing = [k for k in REQUIRED[model] if k not in grid and k not in set_by_cases]
    if missing:
        raise InputError(
            f"{where}: [grid] needs {', '.join(f'`{k}`' for k in missing)} for model {model}"
            + (" (or every [[cases]])" if cases else "")
        )
    analysis = data.get("analysis", {})
    if not isinstance(analysis, dict):
        raise InputError(f"{where}: [analysis] must be a table")
    for key, value in analysis.items():
        if key not in ANALYSIS_KEYS:
            raise InputError(
                f"{where}: unknown [analysis] key `{key}`{_suggest(key, ANALYSIS_KEYS)}; "
                f"allowed: {', '.join(sorted(ANALYSIS_KEYS))}"
            )
        _check_value(where, f"analysis.{key}", value, ANALYSIS_KEYS[key])
        _check_analysis_value(where, key, value)
    if model == "bridge" and analysis.get("extract"):
        raise InputError(
            f"{where}: [analysis] `extract` is for cell models; bridges write interfaces"
        )
    name = data.get("name", Path(where).stem if where else "sweep")
    _check_value(where, "name", name, str)
    return SweepSpec(
        model=model,
        replicates=int(replicates),
        seed=int(seed),
        grid=dict(grid),
        analysis=dict(analysis),
        name=name,
        source=str(where),
        cases=cases,
    )


def _check_analysis_value(where: str, key: str, value) -> None:
    if key in ("t_min", "window") and not (math.isfinite(value) and value >= 0):
        raise InputError(f"{where}: [analysis] `{key}` must be finite and >= 0; got {value!r}")
    if key == "points" and value != 0 and not 4 <= value <= MAX_POINTS:
        raise InputError(
            f"{where}: [analysis] `points` must be 0 (round(L)) or lie in 4..{MAX_POINTS}; "
            f"got {value}"
        )


def load_spec(path) -> SweepSpec:
    """Read and validate a TOML sweep specification."""
    import tomllib

    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file")
    size = p.stat().st_size
    if size > MAX_SPEC_BYTES:
        raise InputError(
            f"{p}: {size} bytes, larger than the {MAX_SPEC_BYTES} bytes a sweep specification "
            "may have (it lists values; split a larger sweep into several)"
        )
    try:
        data = tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"{p}: not valid TOML ({e})") from None
    except UnicodeDecodeError:
        raise InputError(f"{p}: not a text file") from None
    return parse_spec(data, str(p))

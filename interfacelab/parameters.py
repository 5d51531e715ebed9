"""The parameters of each simulation model, declared once.

One table per model (:data:`BRIDGE`, :data:`VORONOI`, :data:`VERTEX`) lists every
parameter with its type, default, unit, rule (:mod:`interfacelab.validation`) and help
text.  Everything else derives from these tables:

* the options of ``interfacelab simulate bridge|voronoi|vertex`` (names, defaults, types,
  help; :mod:`interfacelab.cli.simulate`),
* the keywords of the ``simulate_*_file`` use cases and their validation
  (:meth:`ParameterSet.check`, the one place a value is checked),
* the ``/parameters`` attributes of the files written (:meth:`ParameterSet.check` returns
  them),
* the parameters a ``--resume`` must repeat (:meth:`ParameterSet.resume_keys`),
* the ``[grid]`` keys of a sweep and their kinds (:mod:`interfacelab.sweep.spec`), and the
  checks of every run of a sweep before it starts,
* the defaults of ``interfacelab pipeline`` where they are the model's.

A parameter is *physical* (a property of the model: kept fixed by ``--resume``) or a
*run option* (``steps``, ``relax_steps``; ``seed`` and ``save_every`` are run options a
resumed run must repeat too).  Adding a parameter is one :class:`Parameter` line here and
its use in the kernel wrapper (docs/architecture.md, "Adding a simulation parameter").

Rules chosen where the code used to disagree: ``ka >= 0`` and ``p0 >= 0`` (the energy
E = sum kA (a - a0)^2 + (p - p0)^2, its forces and the time-step estimate of
:mod:`interfacelab.models.stability` are defined at 0: kA = 0 is the perimeter-only
limit, p0 = 0 a pure perimeter contraction); ``gamma0 >= 0`` (a negative tension favours
heterotypic contacts: the two populations mix and there is no interface to measure);
``kt >= 0`` for the cell models (kT = 0 is a quench) and ``> 0`` for the bridge (its slope
distribution exp(-eps / kT) needs a temperature); ``a0 > 0``; ``dt > 0``.  Every rule
applies whatever the other options are (``--thermostat-tau`` is checked under Brownian
dynamics too).

This module imports only the standard library and :mod:`interfacelab.validation`, so
the command line builds its options from it without loading numpy.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Iterator
from dataclasses import dataclass

from interfacelab.errors import InputError
from interfacelab.validation import Choice, Count, Positive, Seed, flag

__all__ = [
    "BRIDGE",
    "DYNAMICS",
    "MAX_INNER_STEPS",
    "MAX_STEPS",
    "METHODS",
    "MODELS",
    "PARAMETERS",
    "POTENTIALS",
    "TENSION_CONVENTIONS",
    "THERMOSTATS",
    "VERTEX",
    "VORONOI",
    "Parameter",
    "check_inner_steps",
    "ParameterSet",
]

#: The simulation models.
MODELS = ("voronoi", "vertex", "bridge")
#: Surface energies of the bridge: (gamma/2) s^2, c |s|, both (paper eqs. 5, 10, 13).
POTENTIALS = ("harmonic", "cusp", "combined")
#: Bridge samplers: iid equilibrium slopes, or the Landau relaxation (eq. 9).
METHODS = ("exact", "langevin")
#: Dynamics of the cell models: overdamped Brownian, velocity-Verlet MD, or generalised
#: hybrid Monte Carlo (exact equilibrium sampling, interfacelab.models.hmc).
DYNAMICS = ("brownian", "md", "hmc")
#: Thermostats of MD runs.
THERMOSTATS = ("nose-hoover", "none")
#: How the Voronoi forces count gamma0: once (-grad E), or twice as cellGPU does.
TENSION_CONVENTIONS = ("single", "cellgpu")
#: Longest run, in time steps (2^53: times stay exact in float64).
MAX_STEPS = 2**53
#: Largest accepted number of MALA steps per unit step of a Langevin bridge (relax / inner_dt).
MAX_INNER_STEPS = 10_000_000
#: Largest box side of the cell models.
MAX_BOX_SIDE = 1e5
#: Fewest cells of a cell-model run (N = round(L^2)).
MIN_CELLS = 16


@dataclass(frozen=True)
class Parameter:
    """One declared parameter of a model.

    Attributes
    ----------
    name : str
        Keyword of the use case and ``/parameters`` attribute; the option is
        ``--name`` with dashes.
    type : type
        ``float``, ``int`` or ``str``.
    default : object
        The command's default.
    help : str
        Help text of the option (``{default}`` is replaced by the default).
    rule : callable
        ``rule(name, value) -> value``: the check (:mod:`interfacelab.validation`);
        ``str(rule)`` says what it accepts.
    unit : str
        Unit of the value ("" for counts, choices and pure numbers).
    physical : bool
        A property of the model (True) or an option of the run (False).
    fixed_on_resume : bool or None
        Whether ``--resume`` must repeat it; None: the same as ``physical``.
    used_with : (str, tuple of str) or None
        ``(option, values)``: used only where that option has one of those values.
    optional : bool
        The option's default is None, meaning ``default`` where it is used and 0 where
        it is not; a value given where it is not used is an error.
    recorded : bool or "used"
        Written to the file's ``/parameters``: always, never, or where used.
    cli : bool
        Whether ``interfacelab simulate`` has the option (``a0``: sweeps and Python only).
    in_grid : bool
        Whether a sweep's ``[grid]`` may set it (``seed``: sweeps derive every run's).
    """

    name: str
    type: type
    default: object
    help: str
    rule: Callable
    unit: str = ""
    physical: bool = True
    fixed_on_resume: bool | None = None
    used_with: tuple[str, tuple[str, ...]] | None = None
    optional: bool = False
    recorded: bool | str = True
    cli: bool = True
    in_grid: bool = True

    @property
    def choices(self) -> tuple[str, ...] | None:
        """The values a choice parameter takes, else None."""
        return self.rule.values if isinstance(self.rule, Choice) else None

    @property
    def help_text(self) -> str:
        return self.help.format(default=self.default)

    @property
    def resumed(self) -> bool:
        """Whether a ``--resume`` must repeat this parameter."""
        return self.physical if self.fixed_on_resume is None else self.fixed_on_resume

    def check(self, value):
        """``value`` checked by the parameter's rule and converted to its type."""
        return self.rule(self.name, value)


@dataclass(frozen=True)
class ParameterSet:
    """The declared parameters of one model, in the order of its command's options.

    ``finish(values) -> values`` applies the rules that join several parameters and adds
    the derived values recorded in the file (``n_cells``, ``box``).
    """

    model: str
    parameters: tuple[Parameter, ...]
    finish: Callable[[dict], dict]
    derived: tuple[str, ...] = ()

    def __iter__(self) -> Iterator[Parameter]:
        return iter(self.parameters)

    def __getitem__(self, name: str) -> Parameter:
        for p in self.parameters:
            if p.name == name:
                return p
        raise KeyError(name)

    def __contains__(self, name: str) -> bool:
        return any(p.name == name for p in self.parameters)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    def defaults(self) -> dict:
        """Every parameter's default (None for the ``optional`` ones)."""
        return {p.name: None if p.optional else p.default for p in self.parameters}

    def uses(self, p: Parameter, values: dict) -> bool:
        """Whether ``values`` (a run's options, defaults filled in) use ``p``."""
        if p.used_with is None:
            return True
        selector, using = p.used_with
        return values.get(selector, self[selector].default) in using

    def check(self, **values) -> dict:
        """Check a run's parameters (defaults for those not given); return its record.

        Returns
        -------
        dict
            ``model``, then every parameter checked and converted (an unused optional
            one as 0.0) and the derived values: the ``/parameters`` record of the file
            less the parameters :attr:`Parameter.recorded` leaves out (:meth:`record`).

        Raises
        ------
        InputError
            One line naming the option: an unknown name, a value its rule refuses, a
            value for an option the run does not use, a rule between options.
        """
        for key in values:
            if key not in self:
                raise InputError(
                    f"`{key}` is not a parameter of the {self.model} model "
                    f"(one of {', '.join(self.names)})",
                    option=key,
                )
        out: dict = {"model": self.model}
        for p in self.parameters:
            value = values.get(p.name, None if p.optional else p.default)
            if p.optional:
                if not self.uses(p, out):
                    selector = p.used_with[0]
                    if not (value is None or (_is_number(value) and value == 0)):
                        raise InputError(
                            f"--{flag(p.name)} is not used by the {out[selector]} {selector}",
                            option=p.name,
                        )
                    out[p.name] = 0.0
                    continue
                if value is None:
                    value = p.default
            out[p.name] = p.check(value)
        return self.finish(out)

    def record(self, checked: dict) -> dict:
        """The ``/parameters`` attributes of a file for the checked values."""
        out = {"model": self.model}
        for key, value in checked.items():
            if key == "model":
                continue
            p = self[key] if key in self else None
            if p is None or p.recorded is True or (p.recorded == "used" and self.uses(p, checked)):
                out[key] = value
        return out

    def resume_keys(self) -> tuple[str, ...]:
        """The ``/parameters`` a ``--resume`` must find unchanged (with ``model``)."""
        return ("model", *self.derived, *(p.name for p in self.parameters if p.resumed))


def takes_parameters(model: ParameterSet):
    """Decorator: ``function(first, *, ..., **parameters)`` takes ``model``'s parameters.

    The function's signature (``inspect.signature``, ``help()``) lists every declared
    parameter as a keyword with its default, after the positional arguments and before
    the function's own keywords; the function checks them with :meth:`ParameterSet.check`.
    """

    def decorate(function):
        signature = inspect.signature(function)
        own = list(signature.parameters.values())
        positional = [
            q for q in own if q.kind is not q.KEYWORD_ONLY and q.kind is not q.VAR_KEYWORD
        ]
        keywords = [q for q in own if q.kind is q.KEYWORD_ONLY]
        declared = [
            inspect.Parameter(
                p.name,
                inspect.Parameter.KEYWORD_ONLY,
                default=None if p.optional else p.default,
                annotation=p.type | None if p.optional else p.type,
            )
            for p in model
        ]
        function.__signature__ = signature.replace(parameters=[*positional, *declared, *keywords])
        return function

    return decorate


def keywords_for(function, values: dict) -> dict:
    """The items of ``values`` that ``function`` (a model's kernel wrapper) takes as keywords.

    A use case hands a model every checked parameter its constructor declares, so a new
    parameter reaches the model by its name alone.
    """
    taken = inspect.signature(function).parameters
    return {
        k: v for k, v in values.items() if k in taken and taken[k].kind is taken[k].KEYWORD_ONLY
    }


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


# ------------------------------------------------------------------------ the bridge


def check_inner_steps(relax: float, inner_dt: float) -> int:
    """The number of MALA steps per unit step of a Langevin bridge, max(1, round(relax /
    inner_dt)), checked against :data:`MAX_INNER_STEPS`."""
    n_inner = max(1, round(relax / inner_dt))
    if n_inner > MAX_INNER_STEPS:
        raise InputError(
            f"`inner_dt` must be >= relax / {MAX_INNER_STEPS} = {relax / MAX_INNER_STEPS!r}; "
            f"got {inner_dt!r}",
            option="inner_dt",
        )
    return n_inner


def _finish_bridge(v: dict) -> dict:
    if v["method"] == "langevin":
        check_inner_steps(v["relax"], v["inner_dt"])
    return v


_LANGEVIN = ("method", ("langevin",))

#: The Brownian bridge (``interfacelab simulate bridge``, docs/bridge.md).
BRIDGE = ParameterSet(
    "bridge",
    (
        Parameter(
            "potential", str, "combined",
            "Per-step surface energy eps(s): (gamma/2)s^2, c|s|, or both.", Choice(POTENTIALS),
        ),
        Parameter("kt", float, 0.01, "Temperature kT (energy units).", Positive(), "energy"),
        Parameter(
            "gamma", float, 0.01,
            "Harmonic coefficient gamma (harmonic, combined; default {default}).", Positive(),
            "energy", used_with=("potential", ("harmonic", "combined")), optional=True,
        ),
        Parameter(
            "cusp", float, 0.008, "Cusp coefficient c (cusp, combined; default {default}).",
            Positive(), "energy", used_with=("potential", ("cusp", "combined")), optional=True,
        ),
        Parameter(
            "length", int, 100, "Bridge length L: number of unit steps in y.", Count(2), "cell"
        ),
        Parameter(
            "samples", int, 10000, "Number of independent bridges.", Count(1), physical=False
        ),
        Parameter(
            "method", str, "exact",
            "exact: iid equilibrium slopes; langevin: Landau relaxation.", Choice(METHODS),
        ),
        Parameter(
            "seed", int, 0, "Random seed; the same seed gives the same file.", Seed(),
            physical=False, recorded=False, in_grid=False,
        ),
        Parameter(
            "relax", float, 8.0, "langevin: slope relaxation times per unit step.", Positive(),
            "tau_s", used_with=_LANGEVIN, recorded="used",
        ),
        Parameter(
            "inner_dt", float, 0.05, "langevin: inner time step, in slope relaxation times.",
            Positive(), "tau_s", used_with=_LANGEVIN, recorded="used",
        ),
    ),
    _finish_bridge,
)  # fmt: skip


# ------------------------------------------------------------------- the cell models


def _finish_cells(v: dict) -> dict:
    length = v["length"]
    n_cells = int(round(length * length))
    if n_cells < MIN_CELLS:
        raise InputError(
            f"--length must be >= 4 (N = round(L^2) >= {MIN_CELLS} cells); got {length:g}",
            option="length",
        )
    if v["dynamics"] != "md":
        v["thermostat"] = "none"
    if v["dynamics"] == "hmc":
        if not v["kt"] > 0:
            raise InputError(
                "--dynamics hmc samples at a temperature: --kt must be > 0", option="kt"
            )
        k = v["hmc_length"]
        for name in ("steps", "save_every"):
            if v[name] % k:
                raise InputError(
                    f"--{flag(name)} must be a multiple of --hmc-length ({k}): hmc saves and "
                    f"stops between whole trajectories; got {v[name]}",
                    option=name,
                )
    a0 = v.get("initial_roughness", 0.0)
    if a0 > 0 and not (v["gamma0"] > 0 and v["kt"] > 0):
        raise InputError(
            f"--initial-roughness {a0:g} needs --gamma0 > 0 and --kt > 0: bare capillary-wave "
            f"theory has no amplitude kT/gamma0 at gamma0 = {v['gamma0']:g}, kT = {v['kt']:g}",
            option="initial_roughness",
        )
    out = {}
    for key, value in v.items():
        out[key] = value
        if key == "length":
            out.update(n_cells=n_cells, box=float(n_cells) ** 0.5)
    return out


def _cell_parameters(gamma0_help: str, own: tuple[Parameter, ...]) -> tuple[Parameter, ...]:
    """The parameters the Voronoi and vertex models share, with ``own`` after ``a0``."""
    md = ("dynamics", ("md",))
    hmc = ("dynamics", ("hmc",))
    return (
        Parameter(
            "length", float, 20.0, "Box side L; N = round(L^2) cells.",
            Positive(at_most=MAX_BOX_SIDE), "cell",
        ),
        Parameter("kt", float, 0.005, "Temperature kT.", Positive(strict=False), "energy"),
        Parameter("gamma0", float, 0.02, gamma0_help, Positive(strict=False), "energy / cell"),
        Parameter("dt", float, 0.01, "Time step.", Positive(), "tau"),
        Parameter(
            "steps", int, 10000, "Total number of time steps of the run.", Count(0, MAX_STEPS),
            physical=False,
        ),
        Parameter(
            "save_every", int, 100, "Write a frame every K steps.", Count(1, MAX_STEPS),
            physical=False, fixed_on_resume=True,
        ),
        Parameter(
            "seed", int, 0, "Random seed; the same seed gives the same file.", Seed(),
            physical=False, fixed_on_resume=True, in_grid=False,
        ),
        Parameter(
            "dynamics", str, "brownian",
            "brownian (overdamped), md (velocity Verlet) or hmc (exact: Metropolis-tested "
            "Verlet trajectories).",
            Choice(DYNAMICS),
        ),
        Parameter("p0", float, 4.0, "Preferred perimeter p0.", Positive(strict=False), "cell"),
        Parameter("ka", float, 1.0, "Area stiffness kA.", Positive(strict=False), "energy"),
        Parameter("a0", float, 1.0, "Preferred cell area a0.", Positive(), "cell^2", cli=False),
        *own,
        Parameter(
            "thermostat", str, "nose-hoover", "md: Nose-Hoover at kT, or none (NVE).",
            Choice(THERMOSTATS), used_with=md,
        ),
        Parameter(
            "thermostat_tau", float, 1.0, "md: thermostat time constant.", Positive(), "tau",
            used_with=md,
        ),
        Parameter(
            "hmc_length", int, 10,
            "hmc: velocity-Verlet steps per trajectory (--steps and --save-every are "
            "multiples of it).",
            Count(1, 1_000_000), used_with=hmc, recorded="used",
        ),
        Parameter(
            "hmc_friction", float, 0.1,
            "hmc: momentum refresh rate gamma (a Langevin friction applied between "
            "trajectories).",
            Positive(), "1/tau", used_with=hmc, recorded="used",
        ),
        Parameter(
            "hmc_acceptance", float, 0.9,
            "hmc: target acceptance of the step tuning during --relax-steps.",
            Positive(below=1.0), physical=False, used_with=hmc, recorded="used",
        ),
        Parameter(
            "hmc_persistence", float, 0.02,
            "hmc: step of the persistent Metropolis uniform (Neal 2020): rejections come in "
            "runs and their velocity reversals cancel; 0 draws a fresh uniform per trajectory.",
            Positive(strict=False, below=1.0), used_with=hmc, recorded="used",
        ),
        Parameter(
            "relax_steps", int, 0,
            "Zero-temperature relaxation steps before the run (hmc: then as many steps "
            "tuning --dt).",
            Count(0, MAX_STEPS), physical=False,
        ),
        Parameter(
            "initial_roughness", float, 0.0,
            "Start the two interfaces with capillary waves at A0 times bare CWT at gamma0, "
            "kT (0: flat strips).", Positive(strict=False), physical=False,
            fixed_on_resume=True,
        ),
    )  # fmt: skip


#: The periodic Voronoi model (``interfacelab simulate voronoi``).
VORONOI = ParameterSet(
    "voronoi",
    _cell_parameters(
        "Heterotypic line tension gamma0.",
        (
            Parameter(
                "tension_convention", str, "single",
                "single: forces -grad E; cellgpu: forces with 2 gamma0, as cellGPU.",
                Choice(TENSION_CONVENTIONS),
            ),
        ),
    ),
    _finish_cells,
    derived=("n_cells",),
)  # fmt: skip

#: The periodic vertex model with T1 transitions (``interfacelab simulate vertex``).
VERTEX = ParameterSet(
    "vertex",
    _cell_parameters(
        "Line tension gamma0 per heterotypic edge.",
        (
            Parameter(
                "t1_length", float, 0.01,
                "Edges shorter than this undergo a T1 transition (with --dynamics hmc: are "
                "proposed for a reversible T1, which sets how fast the topology relaxes, "
                "not the distribution sampled).",
                Positive(below=0.5), "cell",
            ),
        ),
    ),
    _finish_cells,
    derived=("n_cells",),
)  # fmt: skip

#: Every model's parameters, by model name.
PARAMETERS = {"voronoi": VORONOI, "vertex": VERTEX, "bridge": BRIDGE}

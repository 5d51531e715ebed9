"""The public Python API: one function per command, chained by the objects they return.

.. code-block:: python

    import interfacelab as il

    sim = il.simulate_voronoi(length=8, steps=2000, save_every=50, seed=1)
    fit = il.fit_cwt(il.spectrum(il.extract(sim)))
    fit.A, fit.A_ci

Each function takes a path, or the result of the step before, and keyword arguments
named as the command's options (``--q-range`` is ``q_range``, given as a tuple; ``--frames``
is ``frames``, a slice).  It returns a :class:`~interfacelab.results.Result` whose
``to_dict()`` is what the command prints with ``--json`` for the same inputs and options.

Writing a file is optional: with ``output=`` the step writes it, as the command does;
without, the step leaves no file behind and its result keeps the output in memory (the
use case still builds the file, in a temporary folder that is removed before the function
returns, so both ways give the same numbers).  See docs/api.md.
"""

from __future__ import annotations

import inspect
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

from interfacelab._json import jsonable
from interfacelab.data import InterfaceData
from interfacelab.errors import InputError
from interfacelab.io.hdf5 import (
    SpectrumData,
    read_interfaces,
    read_meta,
    read_spectrum,
    summarize,
    write_interfaces,
    write_spectrum,
)
from interfacelab.io.trajectory import read_snapshots
from interfacelab.parameters import BRIDGE, PARAMETERS, VERTEX, VORONOI, ParameterSet
from interfacelab.results import (
    BridgeFit,
    CWTFit,
    Interfaces,
    Result,
    SharpeningFit,
    Simulation,
    Spectrum,
    XiFit,
)
from interfacelab.threads import using_default_threads
from interfacelab.workflows.extract import (
    extract_files,
    input_kind,
)
from interfacelab.workflows.files import export_file
from interfacelab.workflows.fit import (
    fit_bridge_file,
    fit_cwt_file,
    fit_sharpening_file,
    fit_xi_file,
)
from interfacelab.workflows.simulate import (
    simulate_bridge_file,
    simulate_vertex_file,
    simulate_voronoi_file,
)
from interfacelab.workflows.spectrum import spectrum_file

__all__ = [
    "export",
    "extract",
    "fit_bridge",
    "fit_cwt",
    "fit_sharpening",
    "fit_xi",
    "read",
    "simulate_bridge",
    "simulate_vertex",
    "simulate_voronoi",
    "spectrum",
]

#: What file names of the temporary folder become in a result kept in memory.
IN_MEMORY = "<in memory>"


# --------------------------------------------------------------------------- plumbing


class _Scratch:
    """A temporary folder for one call: inputs kept in memory are written there for the
    use case, outputs not asked for are written there and read back; the folder's paths
    are mapped back to the caller's names (or None) in the result."""

    def __init__(self):
        self._dir = tempfile.TemporaryDirectory(prefix="interfacelab-")
        self.root = Path(self._dir.name)
        self.names: dict[str, str | None] = {}

    def __enter__(self) -> _Scratch:
        return self

    def __exit__(self, *exc) -> None:
        self._dir.cleanup()

    def output(self, output, stem: str) -> tuple[Path, bool]:
        """(the path to write, whether it is temporary)."""
        if output is not None:
            return output, False
        p = self.root / f"{stem}.h5"
        self.names[str(p)] = None
        return p, True

    def input(self, obj, stem: str, want: tuple[type, ...]):
        """A path for ``obj``: a path as given, a result's file (or its in-memory image
        written here), or typed data (interfaces, a spectrum) written here."""
        if isinstance(obj, (str, os.PathLike)):
            return obj
        if isinstance(obj, Result):
            if not isinstance(obj, want):
                names = " or ".join(w.__name__ for w in want)
                raise TypeError(f"expected a path or {names} result; got {type(obj).__name__}")
            if obj.path is not None and Path(obj.path).is_file():
                return obj.path
            image = obj.file_image()
            if image is None:
                raise InputError(f"{obj.path}: no such file (the result's file was removed)")
            p = self._fresh(stem)
            p.write_bytes(image)
            self.names[str(p)] = None
            return p
        if isinstance(obj, InterfaceData):
            p = self._fresh(stem)
            write_interfaces(p, obj)
            self.names[str(p)] = None
            return p
        if isinstance(obj, SpectrumData):
            p = self._fresh(stem)
            params = obj.meta.parameters if obj.meta is not None else None
            write_spectrum(p, obj, parameters=params)
            self.names[str(p)] = None
            return p
        raise TypeError(f"expected a path or a result of interfacelab; got {type(obj).__name__}")

    def label(self, path) -> str | None:
        """What the files written from ``path`` record as their input: the in-memory marker
        for a file of this folder (which is removed), None (the path itself) otherwise."""
        return IN_MEMORY if str(path) in self.names else None

    def _fresh(self, stem: str) -> Path:
        p = self.root / f"{stem}.h5"
        k = 1
        while p.exists() or str(p) in self.names:
            k += 1
            p = self.root / f"{stem}-{k}.h5"
        return p

    def summary(self, res: dict) -> dict:
        """The command's JSON values, with the folder's paths mapped back."""
        return self._map(jsonable(res))

    def _map(self, value):
        if isinstance(value, dict):
            return {k: self._map(v) for k, v in value.items()}
        if isinstance(value, list):
            return [self._map(v) for v in value]
        if isinstance(value, str) and self._dir.name in value:
            if value in self.names:
                return self.names[value]
            for tmp, name in sorted(self.names.items(), key=lambda kv: -len(kv[0])):
                value = value.replace(tmp, name if name is not None else IN_MEMORY)
            return value.replace(self._dir.name, IN_MEMORY)
        return value


def _call_text(name: str, args: dict) -> str:
    """The call, for the provenance of the files it writes."""
    shown = ", ".join(
        f"{k}={v!r}" for k, v in args.items() if v is not None and not isinstance(v, Result)
    )
    return f"python: interfacelab.{name}({shown})"


def _image(path: Path, temporary: bool) -> bytes | None:
    return path.read_bytes() if temporary else None


def _interfaces_result(path: Path, temporary: bool, summary: dict) -> Interfaces:
    data, meta = read_interfaces(path)
    return Interfaces(
        path=None if temporary else Path(path),
        summary=summary,
        _image=_image(path, temporary),
        data=data,
        meta=meta,
    )


def _spectrum_result(path: Path, temporary: bool, summary: dict) -> Spectrum:
    s = read_spectrum(path)
    return Spectrum(
        path=None if temporary else Path(path),
        summary=summary,
        _image=_image(path, temporary),
        spectrum=s,
        meta=s.meta,
    )


def _simulation_result(path: Path, temporary: bool, summary: dict) -> Simulation:
    return Simulation(
        path=None if temporary else Path(path),
        summary=summary,
        _image=_image(path, temporary),
        snapshots=read_snapshots(path),
    )


def _types(value):
    """``types`` as the use case takes it: a pair of particle types (typeids or names), or
    a path."""
    if value is None:
        return None
    if isinstance(value, tuple | list):
        return tuple(value)  # typeids or names
    return Path(value)


def _numbers(value) -> list[float] | None:
    """A number or a sequence of numbers as a list of floats (None stays None)."""
    if value is None:
        return None
    return [float(value)] if isinstance(value, (int, float)) else [float(v) for v in value]


def _pair(value, name: str):
    """A (lo, hi) pair as floats, or None; a string is refused (the library takes numbers)."""
    if value is None:
        return None
    if isinstance(value, str):
        raise InputError(
            f"{name} must be a pair of numbers (lo, hi); got the string {value!r}", option=name
        )
    return tuple(float(v) for v in value)


# --------------------------------------------------------------------------- reading


def read(path: str | os.PathLike) -> Interfaces | Spectrum | Simulation:
    """Read any interfacelab file into the typed result the next step takes.

    Parameters
    ----------
    path : str or os.PathLike
        A file written by interfacelab (or by its API with ``output=``).

    Returns
    -------
    Spectrum, Interfaces or Simulation
        A spectrum file gives :class:`~interfacelab.results.Spectrum` (``q`` (K,) in
        1/units, mean ``hk2`` (K,) in units^2, ``spectrum`` the whole
        :class:`~interfacelab.io.hdf5.SpectrumData`); an interfaces file
        :class:`~interfacelab.results.Interfaces` (``data``, an
        :class:`~interfacelab.data.InterfaceData`, and ``meta``); a Voronoi or vertex run
        :class:`~interfacelab.results.Simulation` (``snapshots``).  Their ``to_dict()`` is
        ``interfacelab info --json`` of the file.

    Raises
    ------
    InputError
        Not an interfacelab file, or one with none of these groups.
    """
    p = Path(path)
    meta = read_meta(p)
    info = jsonable(summarize(p))
    if "spectrum" in meta.groups:
        s = read_spectrum(p)
        return Spectrum(path=p, summary=info, spectrum=s, meta=s.meta)
    if "interfaces" in meta.groups:
        data, meta = read_interfaces(p)
        return Interfaces(path=p, summary=info, data=data, meta=meta)
    if "snapshots" in meta.groups:
        return Simulation(path=p, summary=info, snapshots=read_snapshots(p))
    raise InputError(f"{p}: has no /spectrum, /interfaces or /snapshots group; nothing to read")


# --------------------------------------------------------------------------- simulate


def _declared(declared: ParameterSet, given: dict, call: str) -> dict:
    """The parameters given, their names checked (the use case applies the declared
    defaults and rules)."""
    for key in given:
        if key not in declared:
            raise TypeError(f"{call}() got an unexpected keyword argument {key!r}")
    return given


def _signature(declared: ParameterSet, first: str):
    """``(output=None, *, <the model's parameters>, resume=False, progress=False,
    force=False)`` for ``inspect.signature`` (help, tab completion)."""
    kw = inspect.Parameter.KEYWORD_ONLY
    params = [inspect.Parameter(first, inspect.Parameter.POSITIONAL_OR_KEYWORD, default=None)]
    params += [
        inspect.Parameter(p.name, kw, default=None if p.optional else p.default, annotation=p.type)
        for p in declared
    ]
    extra = ("resume", "progress", "force") if declared.model != "bridge" else ("progress", "force")
    params += [inspect.Parameter(n, kw, default=False, annotation=bool) for n in extra]
    return inspect.Signature(params)


def _parameter_doc(declared: ParameterSet) -> str:
    """The numpydoc entries of a model's parameters, from their declaration."""
    lines = []
    for p in declared:
        unit = f" [{p.unit}]" if p.unit else ""
        default = "None" if p.optional else repr(p.default)
        rule = str(p.rule)
        lines.append(f"    {p.name} : {p.type.__name__}, default {default}")
        lines.append(f"        {p.help_text}{unit}" + (f" ({rule})" if rule else ""))
    return "\n".join(lines)


def _declared_call(func):
    """Give ``func`` (a ``simulate_*`` taking ``**parameters``) the signature and the
    parameter docs of its model's declaration."""
    declared = PARAMETERS[func.__name__.removeprefix("simulate_")]
    func.__signature__ = _signature(declared, "output")
    func.__doc__ = func.__doc__.replace("    {parameters}", _parameter_doc(declared))
    return func


@_declared_call
def simulate_bridge(
    output: str | os.PathLike | None = None,
    *,
    progress: bool = False,
    force: bool = False,
    **parameters,
) -> Interfaces:
    """Brownian bridges (``interfacelab simulate bridge``), one periodic interface per frame.

    Parameters
    ----------
    output : path, optional
        The interfaces file to write; None keeps the bridges in memory.
    {parameters}
    progress : bool
        A progress bar on stderr.
    force : bool
        Overwrite ``output``.

    Returns
    -------
    Interfaces
        ``data``: ``samples`` frames of one periodic interface of ``length`` points, (y, h)
        in lattice units; ``to_dict()`` as ``simulate bridge --json`` (``wall_seconds``
        and ``steps_per_second`` are wall-clock figures).
    """
    args = _declared(BRIDGE, parameters, "simulate_bridge")
    with _Scratch() as scratch, using_default_threads():
        out, temporary = scratch.output(output, "bridges")
        res = simulate_bridge_file(
            out,
            **args,
            force=force,
            progress=progress,
            command_line=_call_text("simulate_bridge", parameters),
        )
        return _interfaces_result(out, temporary, scratch.summary(res))


def _simulate_cells(run, declared, output, parameters, resume, progress, force) -> Simulation:
    name = f"simulate_{declared.model}"
    args = _declared(declared, parameters, name)
    if resume and output is None:
        raise InputError("resume needs output= (the file of the run to continue)", option="resume")
    with _Scratch() as scratch, using_default_threads():
        out, temporary = scratch.output(output, declared.model)
        res = run(
            out,
            **args,
            resume=resume,
            force=force,
            progress=progress,
            command_line=_call_text(name, parameters),
        )
        return _simulation_result(out, temporary, scratch.summary(res))


@_declared_call
def simulate_voronoi(
    output: str | os.PathLike | None = None,
    *,
    resume: bool = False,
    progress: bool = False,
    force: bool = False,
    **parameters,
) -> Simulation:
    """Run the periodic Voronoi model (``interfacelab simulate voronoi``).

    N = round(L^2) cells of unit area in a periodic box of side sqrt(N), two types in
    strips of width L/2 (docs/voronoi.md).  A frame is stored at step 0 and every
    ``save_every`` steps.  The parameters are those of the command (declared in
    :data:`interfacelab.parameters.VORONOI`), with their defaults.

    Parameters
    ----------
    output : path, optional
        The simulation file to write, frame by frame; None keeps the frames in memory
        (the run then streams to a temporary file, read back when it ends).
    {parameters}
    resume : bool
        Continue the run in ``output`` up to ``steps`` (needs ``output``).
    progress : bool
        A progress bar on stderr.
    force : bool
        Overwrite ``output``.

    Returns
    -------
    Simulation
        ``positions`` (F, N, 2) cell centres in cell lengths, ``time`` (F,) in tau,
        ``snapshots`` the whole run; ``to_dict()`` as ``simulate voronoi --json``
        (``wall_seconds`` and ``cell_steps_per_second`` are wall-clock figures).
    """
    return _simulate_cells(
        simulate_voronoi_file, VORONOI, output, parameters, resume, progress, force
    )


@_declared_call
def simulate_vertex(
    output: str | os.PathLike | None = None,
    *,
    resume: bool = False,
    progress: bool = False,
    force: bool = False,
    **parameters,
) -> Simulation:
    """Run the periodic vertex model (``interfacelab simulate vertex``).

    The initial network is the Voronoi tessellation of the points :func:`simulate_voronoi`
    starts from; gamma0 acts once per heterotypic edge; edges shorter than ``t1_length``
    undergo T1 transitions (docs/vertex.md).  The parameters are those of the command
    (declared in :data:`interfacelab.parameters.VERTEX`), with their defaults.

    Parameters
    ----------
    output : path, optional
        The simulation file to write; None keeps the frames in memory.
    {parameters}
    resume : bool
        Continue the run in ``output`` up to ``steps`` (needs ``output``).
    progress : bool
        A progress bar on stderr.
    force : bool
        Overwrite ``output``.

    Returns
    -------
    Simulation
        ``positions`` (F, V, 2) vertices in cell lengths, the cell-vertex loops in
        ``snapshots.arrays``; ``to_dict()`` as ``simulate vertex --json``.
    """
    return _simulate_cells(
        simulate_vertex_file, VERTEX, output, parameters, resume, progress, force
    )


# --------------------------------------------------------------------------- extract


def extract(
    input,
    output: str | os.PathLike | None = None,
    *,
    period: float | None = None,
    units: str | None = None,
    kt: float | None = None,
    gamma0: float | None = None,
    frames: slice | None = None,
    mode: str = "auto",
    channels=None,
    channel_files: bool | None = None,
    axis: str = "auto",
    roi=None,
    sigma: float | None = None,
    threshold=None,
    threshold_method: str = "otsu",
    min_area: float | None = None,
    interfaces: int | str | None = None,
    pixel_size: float | None = None,
    cell_size: float | None = None,
    overlay: str | os.PathLike | None = None,
    psf: float | None = None,
    mask_invert: bool = False,
    gap_plot: str | os.PathLike | None = None,
    types=None,
    progress: bool = False,
    force: bool = False,
) -> Interfaces:
    """Interfaces from a simulation, microscopy frames or traced points (``interfacelab extract``).

    Parameters
    ----------
    input : path, list of paths, or Simulation
        A simulation (a :class:`~interfacelab.results.Simulation` or its ``.h5`` file);
        traced points (``.csv`` with header ``frame,interface,y,x[,time]``, ``.npy``,
        ``.npz``; several are joined frame by frame); or microscopy frames (a video, a
        TIFF stack, images or a glob; docs/images.md).
    output : path, optional
        The interfaces file to write; None keeps the interfaces in memory.
    period : float, optional
        Traced points: the interfaces are periodic along y with this period (else open).
    units : {"px", "cell", "um"}, optional
        Length unit (points: default px; images: see docs/images.md).
    kt, gamma0 : float, optional
        Recorded for ``fit_cwt``'s A = gamma0/gamma_eff (points and images).
    frames : slice, optional
        Frames of a simulation or a movie (default all).
    mode, channels, channel_files, axis, roi, sigma, threshold, threshold_method, min_area,\
 interfaces, pixel_size, cell_size, overlay, psf, mask_invert, gap_plot
        Microscopy frames only, as the options of the command (docs/images.md):
        ``channels`` a sequence of channel indices, ``threshold`` a number or a pair,
        ``roi`` (x0, y0, x1, y1) in pixels, ``interfaces`` ``"auto"`` or a count.
    types : path or (int, int), optional
        Label images (``mode="labels"``): each cell's population, a second image or a CSV
        ``label,type``; GSD trajectories: the two particle types, typeids or names
        (default (0, 1)).
    progress, force : bool
        A progress bar on stderr; overwrite the outputs.

    Returns
    -------
    Interfaces
        ``data`` (an :class:`~interfacelab.data.InterfaceData`: points (P, 2) as (y, x) in
        ``data.units``, one polyline per frame and interface) and ``meta``; ``to_dict()``
        as ``extract --json``.
    """
    given = dict(period=period, units=units, kt=kt, gamma0=gamma0, frames=frames)
    with _Scratch() as scratch:
        if isinstance(input, Result):
            inputs = [scratch.input(input, "simulation", (Simulation,))]
        elif isinstance(input, (str, os.PathLike)):
            inputs = [input]
        else:
            inputs = list(input)
        out, temporary = scratch.output(output, "interfaces")
        text = _call_text("extract", {"input": inputs if len(inputs) > 1 else inputs[0], **given})
        images = dict(
            mode=None if mode in (None, "auto") else mode,
            channels=None if channels is None else [int(c) for c in channels],
            channel_files=channel_files,
            axis=axis,
            roi=roi,
            sigma=sigma,
            threshold=_numbers(threshold),
            threshold_method=threshold_method,
            min_area=min_area,
            n_interfaces=interfaces,
            pixel_size=pixel_size,
            cell_size=cell_size,
            overlay=overlay,
            psf=psf,
            mask_invert=mask_invert,
            gap_plot=gap_plot,
        )
        res = extract_files(
            inputs,
            out,
            input_name=scratch.label(inputs[0]) if len(inputs) == 1 else None,
            types=_types(types),
            **given,
            force=force,
            command_line=text,
            progress=progress,
            **(images if input_kind(inputs) == "images" else {"axis": axis}),
        )
        return _interfaces_result(out, temporary, scratch.summary(res))


# --------------------------------------------------------------------------- spectrum


def spectrum(
    input,
    output: str | os.PathLike | None = None,
    *,
    points: int | None = None,
    t_min: float | None = None,
    detrend: str | None = None,
    window: float | None = None,
    span: str = "auto",
    plot: str | os.PathLike | None = None,
    force: bool = False,
) -> Spectrum:
    """The interfacial spectrum of every interface and its mean (``interfacelab spectrum``).

    Parameters
    ----------
    input : path, Interfaces or InterfaceData
        Interfaces: an :class:`~interfacelab.results.Interfaces` result (of
        :func:`extract`, :func:`simulate_bridge` or :func:`read`) or an interfaces file.
    output : path, optional
        The spectrum file to write; None keeps the spectrum in memory.
    points : int, optional
        Resample every interface at n points (default: from the data; >= 4).
    t_min : float, optional
        Use only frames at times >= t_min (the file's time units).
    detrend : {"chord", "linear", "none"}, optional
        Open interfaces: what is subtracted before the transform (docs/spectrum.md).
    window : float, optional
        Also mean spectra over time windows of this length (for :func:`fit_xi`).
    span : {"auto", "common"}
        Open interfaces: the window every frame covers (docs/spectrum.md).
    plot : path, optional
        Write the log-log spectrum as PNG.
    force : bool
        Overwrite the outputs.

    Returns
    -------
    Spectrum
        ``q`` (K,) in 1/units, ``hk2`` (K,) the mean ``<|h_k|^2>`` in units^2, ``hk2_err``
        (K,), ``length``, ``units``; ``to_dict()`` as ``spectrum --json``.
    """
    with _Scratch() as scratch:
        src = scratch.input(input, "interfaces", (Interfaces,))
        out, temporary = scratch.output(output, "spectrum")
        res = spectrum_file(
            src,
            out,
            input_name=scratch.label(src),
            n_points=points,
            t_min=t_min,
            detrend=detrend,
            window=window,
            span_mode=span,
            plot=plot,
            force=force,
            command_line=_call_text(
                "spectrum",
                {
                    "input": input if isinstance(input, (str, os.PathLike)) else None,
                    "points": points,
                    "t_min": t_min,
                    "detrend": detrend,
                    "window": window,
                },
            ),
        )
        result = _spectrum_result(out, temporary, scratch.summary(res))
        if str(src) in scratch.names:  # the interfaces were in memory: no file to name
            result.spectrum.attrs["input"] = IN_MEMORY
        return result


# --------------------------------------------------------------------------- fit


def _fit_inputs(scratch: _Scratch, input, stem: str, want) -> list:
    items = list(input) if isinstance(input, (list, tuple)) else [input]
    return [
        scratch.input(x, f"{stem}-{i}" if len(items) > 1 else stem, want)
        for i, x in enumerate(items)
    ]


def fit_cwt(
    input,
    *,
    q2_max: float | None = None,
    q_range: tuple[float, float] | None = None,
    unweighted: bool = False,
    naive_errors: bool = False,
    kt: float | None = None,
    gamma0: float | None = None,
    t_min: float | None = None,
    plot: str | os.PathLike | None = None,
    force: bool = False,
    bracket=None,
) -> CWTFit:
    """The capillary-wave fit ``L <|h_k|^2> = (kT/gamma_eff) / q^2`` (``interfacelab fit cwt``).

    Parameters
    ----------
    input : Spectrum, Interfaces, path, or a list of them
        A spectrum (an interfaces input has its spectrum computed on the fly, as the
        command does), a sweep folder, or several: each is fitted and their rescaled
        spectra are fitted jointly (docs/spectrum.md).
    q2_max : float, optional
        Fit modes with q^2 < q2_max (1/units^2).
    q_range : (float, float), optional
        Fit modes with q_min <= q <= q_max (1/units); overrides ``q2_max``.  Without
        either, the file's default window (docs/spectrum.md).
    unweighted : bool
        Ordinary least squares instead of weighting by the errors.
    naive_errors : bool
        Use the frames-independent errors instead of the correlation-aware ones.
    kt, gamma0 : float, optional
        Override the file's kT and gamma0 (A = gamma0/gamma_eff needs both).
    t_min : float, optional
        Use only spectrum rows at times >= t_min.
    plot : path, optional
        Write the fit (or the collapse of a joint fit) as PNG.
    force : bool
        Overwrite ``plot``.
    bracket : Spectrum, Interfaces or path, optional
        Another run of the same system, started from the other side of equilibrium
        (``initial_roughness``): fitted over the same window and compared
        (``fit cwt --bracket``); the result's ``bracket`` holds the verdict.

    Returns
    -------
    CWTFit
        ``kt_over_gamma_eff`` (units) and its 95 % CI, ``A`` = gamma0/gamma_eff and
        ``A_ci`` (NaN/None without kT and gamma0), ``q_range``, and every key of
        ``fit cwt --json`` as an attribute; ``model(q)`` the fitted spectrum.
    """
    with _Scratch() as scratch:
        srcs = _fit_inputs(scratch, input, "spectrum", (Spectrum, Interfaces))
        other = None
        if bracket is not None:
            other = scratch.input(bracket, "bracket", (Spectrum, Interfaces))
        res = fit_cwt_file(
            srcs if len(srcs) > 1 else srcs[0],
            q2_max=q2_max,
            q_range=_pair(q_range, "q_range"),
            weighted=not unweighted,
            naive_errors=naive_errors,
            kt=kt,
            gamma0=gamma0,
            t_min=t_min,
            plot=plot,
            force=force,
            bracket=other,
        )
        return CWTFit(path=None, summary=scratch.summary(res))


def fit_bridge(input) -> BridgeFit:
    """gamma_eff = kT L / (3 <Var>) of Brownian bridges (``interfacelab fit bridge``).

    Parameters
    ----------
    input : Interfaces or path
        The output of :func:`simulate_bridge`.

    Returns
    -------
    BridgeFit
        ``gamma_eff`` and ``gamma_eff_ci``, the exact and the paper's ``prediction``; every
        key of ``fit bridge --json`` as an attribute.
    """
    with _Scratch() as scratch:
        src = scratch.input(input, "bridges", (Interfaces,))
        return BridgeFit(path=None, summary=scratch.summary(fit_bridge_file(src)))


def fit_xi(
    input,
    *,
    q_range: tuple[float, float] | None = None,
    t_range: tuple[float, float] | None = None,
    kt: float | None = None,
    gamma0: float | None = None,
    plot: str | os.PathLike | None = None,
    force: bool = False,
) -> XiFit:
    """The approach to equilibrium (``interfacelab fit xi``): ``A / (q^2 + xi^-2)`` per time
    window, then ``xi(t) = B t^alpha`` (docs/time.md).

    Parameters
    ----------
    input : Spectrum or path
        A spectrum made with ``window=`` (time windows).
    q_range : (float, float), optional
        The modes fitted in each window (1/units).
    t_range : (float, float), optional
        The windows the power law is fitted over (time units).
    kt, gamma0 : float, optional
        Override the file's kT and gamma0 (the rescaling of the spectra).
    plot : path, optional
        Write xi(t) and the window spectra as PNG.
    force : bool
        Overwrite ``plot``.

    Returns
    -------
    XiFit
        ``time`` (W,) and ``xi`` (W,) per window, ``alpha`` and ``alpha_ci``, and every key
        of ``fit xi --json`` as an attribute (``B``, ``t_equilibrium``, ...).
    """
    with _Scratch() as scratch:
        src = scratch.input(input, "spectrum", (Spectrum,))
        res = fit_xi_file(
            src,
            q_range=_pair(q_range, "q_range"),
            t_range=_pair(t_range, "t_range"),
            kt=kt,
            gamma0=gamma0,
            plot=plot,
            force=force,
        )
        return XiFit(path=None, summary=scratch.summary(res))


def fit_sharpening(
    inputs,
    *,
    q_range: tuple[float, float] | None = None,
    naive_errors: bool = False,
    t_min: float | Sequence[float | None] | None = None,
    plot: str | os.PathLike | None = None,
    force: bool = False,
) -> SharpeningFit:
    """The sharpening factor A = gamma0/gamma_eff against gamma0/kT, fitted with
    ``1 / (B1^2 gamma0/kT + B2)`` (``interfacelab fit sharpening``).

    Parameters
    ----------
    inputs : list of Spectrum or paths, or a sweep folder
        Spectra at 3 or more values of gamma0/kT, each with kT and gamma0 recorded.
    q_range : (float, float), optional
        The CWT fit window of every spectrum (1/units; default 2 to 3.1).
    naive_errors : bool
        Use the frames-independent errors.
    t_min : float or sequence of float, optional
        Use only spectrum rows at times >= t_min (in the runs' time unit): one time for
        every input, or one per input (None: all its rows), for runs of different lengths
        that each become stationary at their own time.
    plot : path, optional
        Write A against gamma0/kT with the fit as PNG.
    force : bool
        Overwrite ``plot``.

    Returns
    -------
    SharpeningFit
        ``B1``, ``B2`` and every key of ``fit sharpening --json`` (``B1_ci``, ``files``).
    """
    with _Scratch() as scratch:
        srcs = _fit_inputs(scratch, inputs, "spectrum", (Spectrum, Interfaces))
        res = fit_sharpening_file(
            srcs,
            q_range=_pair(q_range, "q_range"),
            naive_errors=naive_errors,
            t_min=t_min,
            plot=plot,
            force=force,
        )
        return SharpeningFit(path=None, summary=scratch.summary(res))


# --------------------------------------------------------------------------- export


def export(
    input,
    output: str | os.PathLike,
    *,
    px_per_unit: float | None = None,
    force: bool = False,
) -> Result:
    """Write a result or file for other tools (``interfacelab export``).

    Parameters
    ----------
    input : path or Interfaces, Spectrum, Simulation
        What to export: interfaces (to ``.csv`` rows frame,interface,time,y,x, or to an
        ImageJ ROI set ``.zip`` / ``.roi``), a spectrum (``.csv`` rows q,hk2,hk2_err) or a
        simulation (``.gsd``, for OVITO, freud and HOOMD tools; docs/gsd.md).
    output : path
        The file to write; its suffix chooses the format.
    px_per_unit : float, optional
        ROI outputs: pixels per unit of the interfaces, when the file does not record it
        (docs/fiji.md).
    force : bool
        Overwrite ``output``.

    Returns
    -------
    Result
        ``path`` the file written; ``to_dict()`` as ``export --json``.
    """
    with _Scratch() as scratch:
        src = scratch.input(input, "input", (Interfaces, Spectrum, Simulation))
        res = export_file(src, output, px_per_unit=px_per_unit, force=force)
        return Result(path=Path(output), summary=scratch.summary(res))

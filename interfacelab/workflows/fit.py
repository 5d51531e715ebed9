"""Use cases of ``interfacelab fit``: the capillary-wave fit (``cwt``), bridge variances
(``bridge``), the time-resolved correlation length (``xi``) and the sharpening factor
(``sharpening``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from interfacelab.analysis.fit_bridge import fit_bridge
from interfacelab.analysis.fit_cwt import (
    CELL_Q2_MAX,
    DOMINANT_SHARE,
    FitRange,
    choose_fit_range,
    default_fit_range,
    fit_cwt,
)
from interfacelab.analysis.fit_sharpening import fit_sharpening
from interfacelab.analysis.fit_xi import equilibration_time, fit_power_law, fit_xi
from interfacelab.analysis.mean_spectrum import FitInput
from interfacelab.analysis.pooling import joint_blockers, pool_for_joint_fit, rescale_factor
from interfacelab.analysis.time_series import Windows
from interfacelab.data import InterfaceData
from interfacelab.errors import InputError
from interfacelab.io.atomic import check_output
from interfacelab.io.fit_input import load_spectrum_for_fit
from interfacelab.io.hdf5 import read_interfaces, read_meta, read_spectrum
from interfacelab.plot import (
    plot_collapse,
    plot_sharpening,
    plot_xi,
    unit_text,  # matplotlib itself is imported only to draw
)
from interfacelab.sweep.aggregate import group_fit_input, is_sweep_folder, sweep_groups
from interfacelab.validation import require_interval, require_positive
from interfacelab.workflows.spectrum import plot_mean_spectrum


def _fit_one(fi: FitInput, where, *, q2_max, q_range, weighted, naive, kt, gamma0, fit_range=None):
    """CWT fit of one input; ``q2_max``/``q_range`` None: the file's default window
    (:func:`~interfacelab.analysis.fit_cwt.default_fit_range`), or ``fit_range`` when given."""

    rng = fit_range or choose_fit_range(
        fi.units,
        fi.params,
        length=fi.length,
        n_points=fi.attrs.get("n_points"),
        q2_max=q2_max,
        q_range=q_range,
    )
    err = fi.err_naive if naive else fi.err
    fit = fit_cwt(
        fi.q,
        fi.mean,
        err,
        fi.length,
        q2_max=rng.q2_max,
        weighted=weighted,
        kt=kt,
        gamma0=gamma0,
        q_min=rng.q_min,
    )
    if not fit.success:
        lam_min = rng.wavelength_range(2 * np.pi / fi.length)[0]
        short = (
            f"; the span L = {fi.length:.4g} {fi.units} holds fewer than 2 wavelengths of "
            f"{lam_min:.4g} {fi.units} (give --q-range to fit shorter waves anyway)"
            if 2 * lam_min > fi.length
            else ""
        )
        raise InputError(
            f"{where}: CWT fit failed: {fit.message}{short} (window: {rng.rule})",
            option="q_range" if q_range is not None else "q2_max",
        )
    in_fit = np.isin(fi.q, fit.mode_q)
    judged = [v for v, m in zip(fi.verdicts, in_fit, strict=True) if m and v != "-"]
    equilibrated = None if not judged else all(v == "ok" for v in judged)
    warnings = []
    for kind in ("short", "drift"):
        bad = [
            float(q) for q, v, m in zip(fi.q, fi.verdicts, in_fit, strict=True) if m and v == kind
        ]
        if bad:
            what = (
                "shorter than 50 correlation times"
                if kind == "short"
                else "first and second halves of the run disagree"
            )
            shown = ", ".join(f"{q:.3g}" for q in bad[:6])
            warnings.append(f"{len(bad)} fitted mode(s) {kind} ({what}): q = {shown}")
    if equilibrated is False:
        warnings.append(
            "not equilibrated in the fit range"
            + (
                f"; stationary from t = {fi.stationary_from:.6g} (use --t-min)"
                if fi.stationary_from is not None
                else ""
            )
        )
    if equilibrated is None:
        warnings.append("equilibration not judged (too few or unequally spaced frames)")
    for d in fit.dominant_modes():
        if d["share"] > DOMINANT_SHARE:
            warnings.insert(
                0,
                f"one mode dominates: q = {d['q']:.4g} holds {100 * d['share']:.0f}% of the "
                "fit's information, so kT/gamma_eff rests mostly on it",
            )
    warnings += list(fit.notes)
    in_range = [v for v, m in zip(fi.verdicts, in_fit, strict=True) if m]
    counts = {v: in_range.count(v) for v in dict.fromkeys(in_range)}
    q_lowest = float(np.min(fi.q[np.isfinite(fi.q) & (fi.q > 0)]))
    out = fit.to_dict()
    out.update(
        input=str(where),
        length=float(fi.length),
        n_interfaces=int(fi.n_rows),
        kt=kt,
        gamma0=gamma0,
        spectrum_computed=fi.computed,
        errors="naive" if naive else fi.errors,
        equilibrated=equilibrated,
        stationary_from=fi.stationary_from,
        mode_verdicts=[
            {"q": float(q), "verdict": v}
            for q, v, m in zip(fi.q, fi.verdicts, in_fit, strict=True)
            if m
        ],
        verdict_counts=counts,
        units=fi.units,
        warnings=list(fi.notes) + warnings,
        q_range=[float(v) for v in rng.q_range(q_lowest)],
        wavelength_range=[float(v) for v in rng.wavelength_range(q_lowest)],
        range_rule=rng.rule,
    )
    return fit, out


def fit_cwt_file(
    input,
    *,
    q2_max: float | None = None,
    q_range: tuple[float, float] | None = None,
    weighted: bool = True,
    naive_errors: bool = False,
    kt: float | None = None,
    gamma0: float | None = None,
    t_min: float | None = None,
    plot=None,
    force: bool = False,
    bracket=None,
) -> dict:
    """Capillary-wave fit of one or several spectra (``interfacelab fit cwt``), paper eq. 4.

    With several inputs each is fitted, and the rescaled spectra ``gamma0 L |h_k|^2 / kT``
    (or ``L |h_k|^2`` when gamma0/kT are unknown) are pooled into one joint fit, whose keys
    are the top level of the result; ``--plot`` then draws their collapse (paper Fig.
    3).

    Without ``q2_max`` and ``q_range`` each file is fitted over its default window
    (:func:`~interfacelab.analysis.fit_cwt.default_fit_range`: ``q^2 < 5`` in cell units,
    for images wavelengths from the resolution limit up to the span); the result reports it
    (``q2_max``, ``q_range``, ``wavelength_range``, ``range_rule``).

    ``bracket`` (one other spectrum or interfaces file, e.g. the same system started from
    the other side of equilibrium with ``--initial-roughness``) is fitted over the
    input's window and compared with it: the result's ``bracket`` key
    (:func:`~interfacelab.analysis.bracket.bracket_verdict`).
    """

    inputs = list(input) if isinstance(input, (list, tuple)) else [input]
    if plot is not None:
        check_output(plot, force=force, option="plot")
    q2_max = require_positive("q2_max", q2_max) if q2_max is not None else None
    qr = require_interval("q_range", q_range, low=0.0)
    kt = require_positive("kt", kt) if kt is not None else None
    gamma0 = require_positive("gamma0", gamma0) if gamma0 is not None else None
    names, loaded = _expand_fit_inputs(inputs, t_min)
    fits, results = [], []
    if bracket is not None and len(loaded) != 1:
        raise InputError(
            f"--bracket compares one input with one other; got {len(loaded)} inputs",
            option="bracket",
        )
    for p, fi in zip(names, loaded, strict=True):
        k_i = kt if kt is not None else fi.params.get("kt")
        g_i = gamma0 if gamma0 is not None else fi.params.get("gamma0")
        fit, out = _fit_one(
            fi,
            p,
            q2_max=q2_max,
            q_range=qr,
            weighted=weighted,
            naive=naive_errors,
            kt=k_i,
            gamma0=g_i,
        )
        fits.append(fit)
        results.append(out)
    if len(loaded) == 1:
        fi, res = loaded[0], results[0]
        if bracket is not None:
            res["bracket"] = _bracket(
                fi, fits[0], res, bracket, t_min, weighted, naive_errors, kt, gamma0
            )
        if plot is not None:
            plot_mean_spectrum(
                plot,
                fi.q,
                fi.mean,
                fi.err_naive if naive_errors else fi.err,
                fi.length,
                {"kt": res["kt"], "gamma0": res["gamma0"]},
                fits[0],
                fi.units,
                summary=res,
            )
        res["plot"] = None if plot is None else str(plot)
        return res
    return _joint_cwt(names, loaded, results, q2_max, qr, weighted, naive_errors, plot)


def _bracket_side(fi: FitInput, fit, label: str, naive: bool, kt, gamma0):
    """The :class:`~interfacelab.analysis.bracket.BracketSide` of one fitted input."""
    from interfacelab.analysis.bracket import BracketSide

    in_fit = np.isin(fi.q, fit.mode_q)
    q = fi.q[in_fit]
    err = (fi.err_naive if naive else fi.err)[in_fit]
    factor = fi.length * q * q
    a0 = fi.params.get("initial_roughness")
    return BracketSide(
        label=label,
        b=fit.kt_over_gamma_eff,
        b_err=fit.kt_over_gamma_eff_err,
        b_ci=fit.kt_over_gamma_eff_ci,
        scale=None if kt is None or gamma0 is None else float(gamma0) / float(kt),
        q=q,
        mode_b=factor * fi.mean[in_fit],
        mode_err=factor * err,
        initial_roughness=None if a0 is None else float(a0),
    )


def _bracket(fi, fit, res, other, t_min, weighted, naive, kt, gamma0) -> dict:
    """``fit cwt --bracket OTHER``: OTHER fitted over the input's window and compared with
    it (:func:`~interfacelab.analysis.bracket.bracket_verdict`)."""
    from interfacelab.analysis.bracket import bracket_verdict

    names, loaded = _expand_fit_inputs([other], t_min)
    if len(loaded) != 1:
        raise InputError(
            f"--bracket {other}: a sweep folder of {len(loaded)} grid points; give one run",
            option="bracket",
        )
    fo = loaded[0]
    k_o = kt if kt is not None else fo.params.get("kt")
    g_o = gamma0 if gamma0 is not None else fo.params.get("gamma0")
    window = FitRange(
        float(res["q_min"]),
        float(res["q2_max"]),
        f"the window of {res['input']} ({res['range_rule']})",
    )
    fit_o, out_o = _fit_one(
        fo, names[0], q2_max=None, q_range=None, weighted=weighted, naive=naive,
        kt=k_o, gamma0=g_o, fit_range=window,
    )  # fmt: skip
    out = bracket_verdict(
        _bracket_side(fi, fit, res["input"], naive, res["kt"], res["gamma0"]),
        _bracket_side(fo, fit_o, names[0], naive, k_o, g_o),
    )
    out["warnings"] = [f"{names[0]}: {w}" for w in out_o["warnings"]] + out["warnings"]
    return out


def json_key(value) -> str:
    import json

    return json.dumps(value, sort_keys=True)


def _expand_fit_inputs(inputs, t_min) -> tuple[list[str], list[FitInput]]:
    """Spectrum files as they are; a sweep folder as one replicate-averaged input per grid
    point (:mod:`interfacelab.sweep.aggregate`).  ``t_min``: one time for every input, or
    a sequence with one per input (:func:`_t_min_per_input`)."""

    names, loaded = [], []
    for p, t in zip(inputs, _t_min_per_input(t_min, len(inputs)), strict=True):
        if Path(p).is_dir():
            if not is_sweep_folder(p):
                raise InputError(f"{p}: a folder, but not a sweep folder (no manifest.json)")
            for g in sweep_groups(p):
                names.append(g.label)
                loaded.append(group_fit_input(g, t_min=t))
        else:
            names.append(str(p))
            loaded.append(load_spectrum_for_fit(p, t_min=t))
    return names, loaded


def _t_min_per_input(t_min, n: int) -> list:
    """``t_min`` for each of ``n`` inputs: None or one number for all, or a sequence of n
    (runs of different lengths, each with its own burn), each None or finite and >= 0."""
    if t_min is None or np.ndim(t_min) == 0:
        return [t_min] * n
    values = list(t_min)
    if len(values) != n:
        raise InputError(
            f"t_min: {len(values)} values for {n} inputs; give one for all or one per input",
            option="t_min",
        )
    return [None if v is None else require_positive("t_min", v, strict=False) for v in values]


def _unit_suffix(units: str) -> str:
    return f" {unit_text(units)}".rstrip()


def _no_joint_fit(results: list[dict], differ: list[str]) -> dict:
    """The result of ``fit cwt`` on inputs that cannot be fitted as one curve."""
    first = results[0]
    return {
        "kt_over_gamma_eff": None,
        "kt_over_gamma_eff_ci": None,
        "A": None,
        "A_ci": None,
        **{k: first[k] for k in ("q2_max", "q_range", "wavelength_range", "range_rule")},
        "n_modes": 0,
        "n_interfaces": sum(r["n_interfaces"] for r in results),
        "weighted": first["weighted"],
        "rescaled": False,
        "joint": False,
        "dominant_modes": [],
        "equilibrated": None,
        "files": results,
        "warnings": [
            "no joint fit: the inputs differ in "
            + ", ".join(differ)
            + " and have no kT and gamma0 to rescale their spectra onto one curve"
        ],
        "plot": None,
    }


def _joint_cwt(inputs, loaded, results, q2_max, qr, weighted, naive, plot) -> dict:
    """One fit of every input's spectrum, rescaled by gamma0 L / kT onto one curve where
    every input has kT and gamma0 (:mod:`interfacelab.analysis.pooling`)."""
    kts = [r["kt"] for r in results]
    gamma0s = [r["gamma0"] for r in results]
    differ = joint_blockers(loaded, kts, gamma0s)
    if differ:
        return _no_joint_fit(results, differ)
    labels = [
        p if "=" in str(p) else f"{Path(p).stem} (L = {fi.length:.4g}{_unit_suffix(fi.units)})"
        for p, fi in zip(inputs, loaded, strict=True)
    ]
    pool = pool_for_joint_fit(labels, loaded, kts, gamma0s, naive=naive)
    rescale, units, curves, pooled = pool.rescaled, pool.units, pool.curves, pool.fit_input
    joint_range = None
    if q2_max is None and qr is None:
        narrow = min(results, key=lambda r: r["q2_max"])
        joint_range = FitRange(
            0.0,
            narrow["q2_max"],
            f"joint: the narrowest default window of the files, that of {narrow['input']} "
            f"({narrow['range_rule']})",
        )
    fit, joint = _fit_one(
        pooled,
        "the pooled spectra",
        q2_max=q2_max,
        q_range=qr,
        weighted=weighted,
        naive=False,
        kt=None,
        gamma0=None,
        fit_range=joint_range,
    )
    joint.pop("input")
    joint.pop("kt")
    joint.pop("gamma0")
    joint["length"] = None
    if rescale:
        joint["A"], joint["A_ci"] = joint["kt_over_gamma_eff"], joint["kt_over_gamma_eff_ci"]
    joint["rescaled"] = rescale
    joint["joint"] = True
    joint["equilibrated"] = (
        None
        if any(r["equilibrated"] is None for r in results)
        else all(r["equilibrated"] for r in results)
    )
    joint["files"] = results
    if plot is not None:
        plot_collapse(
            plot,
            curves,
            fit=fit,
            q_window=qr if qr is not None else tuple(joint["q_range"]),
            units=next(iter(units)) if len(units) == 1 else None,
            rescaled=rescale,
        )
    joint["plot"] = None if plot is None else str(plot)
    return joint


def bridge_profiles(data: InterfaceData, params: dict, where: str) -> np.ndarray:
    """(S, L) profiles of a ``simulate bridge`` file."""
    if data.source != "bridge" or params.get("model") != "bridge":
        raise InputError(
            f"{where}: not a Brownian-bridge simulation (source {data.source!r}); "
            "fit bridge reads the output of `interfacelab simulate bridge`"
        )
    length = int(params["length"])
    if np.any(data.counts != length):
        raise InputError(f"{where}: every bridge must have {length} points")
    return data.points[:, 1].reshape(-1, length)


def fit_bridge_file(input) -> dict:
    """gamma_eff of Brownian-bridge samples (``interfacelab fit bridge``), paper appendix."""

    data, meta = read_interfaces(input)
    p = meta.parameters
    h = bridge_profiles(data, p, str(input))
    fit = fit_bridge(
        h,
        kt=p["kt"],
        potential=p["potential"],
        gamma=p.get("gamma", 0.0),
        cusp=p.get("cusp", 0.0),
    )
    out = fit.to_dict()
    out.update(
        input=str(input),
        potential=p["potential"],
        method=p.get("method"),
        warnings=[] if fit.message == "ok" else [fit.message],
    )
    return out


def fit_xi_file(
    input,
    *,
    q_range: tuple[float, float] | None = None,
    t_range: tuple[float, float] | None = None,
    kt: float | None = None,
    gamma0: float | None = None,
    plot=None,
    force: bool = False,
) -> dict:
    """The approach to equilibrium (``interfacelab fit xi``), paper eq. 15, Fig. 4.

    Each time window's rescaled spectrum ``gamma0 L <|h_k|^2> / kT`` (``L <|h_k|^2>`` when
    gamma0/kT are unknown) is fitted with ``A / (q^2 + xi^-2)``; then ``xi(t) = B t^alpha`` over
    ``t_range``, and the time at which ``xi`` reaches ``L / 2 pi``.
    """

    if plot is not None:
        check_output(plot, force=force, option="plot")
    qr = require_interval("q_range", q_range, low=0.0)
    tr = require_interval("t_range", t_range)
    if kt is not None:
        require_positive("kt", kt)
    if gamma0 is not None:
        require_positive("gamma0", gamma0)
    meta = read_meta(input)
    if "spectrum" not in meta.groups:
        raise InputError(f"{input}: not a spectrum file; run interfacelab spectrum --window W")
    s = read_spectrum(input)
    if "window_hk2" not in s.extra:
        raise InputError(
            f"{input}: has no time windows; run interfacelab spectrum --window W on its "
            "interfaces (a file whose frames have a time axis)"
        )
    win = Windows(
        start=s.extra["window_start"],
        end=s.extra["window_end"],
        time=s.extra["window_time"],
        frames=s.extra["window_frames"],
        hk2=s.extra["window_hk2"],
        hk2_err=s.extra["window_hk2_err"],
    )
    if win.time.size < 2:
        raise InputError(f"{input}: has {win.time.size} time window; fit xi needs at least 2")
    kt = kt if kt is not None else meta.parameters.get("kt")
    gamma0 = gamma0 if gamma0 is not None else meta.parameters.get("gamma0")
    rescaled = kt is not None and gamma0 is not None
    scale = rescale_factor(s.length, kt, gamma0)
    units = s.attrs.get("units", "")
    if qr is not None:
        rule = f"--q-range {qr[0]:g},{qr[1]:g} given"
    elif units == "cell" and "sigma_px" not in meta.parameters:
        rule = "cell units: every mode (the paper's Fig. 4)"
    else:  # images: stop at the resolution limit, as fit cwt does
        rng = default_fit_range(
            units, meta.parameters, length=s.length, n_points=s.attrs.get("n_points")
        )
        qr = rng.q_range(float(s.q[0]))
        rule = rng.rule
    fits = [
        fit_xi(s.q, scale * win.hk2[j], scale * win.hk2_err[j], q_range=qr)
        for j in range(win.time.size)
    ]
    ok = np.array([f.success and np.isfinite(f.xi_ci[1]) for f in fits])
    xi = np.array([f.xi for f in fits])
    xi_err = np.array([f.xi_err if f.success else np.nan for f in fits])
    t = np.asarray(win.time, dtype=np.float64)
    use = ok & (t > 0)
    if tr is not None:
        use &= (t >= tr[0]) & (t <= tr[1])
    power = None
    t_eq = t_eq_ci = None
    notes = []
    if int(use.sum()) >= 3:
        power = fit_power_law(t[use], xi[use], xi_err[use])
        if power.success and power.alpha > 0:
            t_eq, t_eq_ci = equilibration_time(power, s.length)
        elif power.success:  # xi does not grow over the windows: no time to reach L / 2 pi
            notes.append(
                f"xi does not grow (alpha = {power.alpha:.3g} <= 0): no equilibration time; "
                "the windows may all lie after equilibrium, or the run is too short"
            )
        else:
            notes.append(f"power law not fitted: {power.message}")
    else:
        notes.append(
            f"{int(use.sum())} window(s) with a resolved xi (at t > 0"
            + (" in --t-range" if tr is not None else "")
            + "); the power law needs at least 3"
        )
    if plot is not None:
        plot_xi(
            plot,
            s.q,
            win,
            fits,
            power,
            s.length,
            kt=kt,
            gamma0=gamma0,
            time_units=s.attrs.get("time_units", ""),
            units=s.attrs.get("units"),
            q_range=qr,
        )
    return {
        "input": str(input),
        "length": s.length,
        "rescaled": rescaled,
        "windows": [
            {
                "time": float(t[j]),
                "start": float(win.start[j]),
                "end": float(win.end[j]),
                "frames": int(win.frames[j]),
                **fits[j].to_dict(),
            }
            for j in range(t.size)
        ],
        "B": None if power is None or not power.success else power.B,
        "B_ci": None if power is None or not power.success else list(power.B_ci),
        "alpha": None if power is None or not power.success else power.alpha,
        "alpha_ci": None if power is None or not power.success else list(power.alpha_ci),
        "power_law": None if power is None else power.to_dict(),
        "t_equilibrium": t_eq,
        "t_equilibrium_ci": None if t_eq_ci is None else list(t_eq_ci),
        "xi_target": s.length / (2 * np.pi),
        "q_range": None if qr is None else [float(qr[0]), float(qr[1])],
        "range_rule": rule,
        "time_units": s.attrs.get("time_units", ""),
        "warnings": notes
        + [f"window t = {t[j]:.6g}: {f.message}" for j, f in enumerate(fits) if f.message != "ok"],
        "plot": None if plot is None else str(plot),
    }


#: Default q window of ``fit sharpening``: about single-cell wavelengths (2 to 3 cells), our
#: reading of the dotted box of the paper's Fig. 5 (the paper gives no numbers).
SHARPENING_Q_RANGE = (2.0, 3.1)


def fit_sharpening_file(
    inputs,
    *,
    q_range: tuple[float, float] | None = None,
    naive_errors: bool = False,
    t_min: float | None = None,
    plot=None,
    force: bool = False,
) -> dict:
    """The sharpening factor against gamma0/kT (``interfacelab fit sharpening``), paper eq.
    brownianBridgeSharpeningFactorReduced: ``A = 1 / (B1^2 gamma0/kT + B2)``.

    For each spectrum file, ``A = gamma0 / gamma_eff`` from the CWT fit in the q window; then
    the model with 95 % CIs.  ``t_min``: the earliest time used, one for every input or one
    per input (runs of different lengths, each from where it is stationary).
    """

    if plot is not None:
        check_output(plot, force=force, option="plot")
    qr = require_interval("q_range", q_range, low=0.0) or SHARPENING_Q_RANGE
    inputs, loaded = _expand_fit_inputs(inputs, t_min)
    if len(inputs) < 3:
        raise InputError(
            f"fit sharpening needs spectra at 3 or more values of gamma0/kT; got {len(inputs)} "
            "file(s) or grid point(s)"
        )
    units = {fi.units for fi in loaded}
    if len(units) > 1:
        raise InputError(
            "fit sharpening: the files have different units (" + ", ".join(sorted(units)) + ")"
        )
    rows = []
    for p, fi in zip(inputs, loaded, strict=True):
        kt, gamma0 = fi.params.get("kt"), fi.params.get("gamma0")
        if kt is None or gamma0 is None:
            raise InputError(
                f"{p}: has no kT and gamma0 in /parameters; A = gamma0/gamma_eff needs both"
            )
        fit, out = _fit_one(
            fi,
            p,
            q2_max=CELL_Q2_MAX,
            q_range=qr,
            weighted=True,
            naive=naive_errors,
            kt=kt,
            gamma0=gamma0,
        )
        a_err = fit.kt_over_gamma_eff_err * float(gamma0) / float(kt)
        sef = fi.attrs.get("short_edge_fraction")
        rows.append(
            {
                "input": str(p),
                "gamma0_over_kt": float(gamma0) / float(kt),
                "A": out["A"],
                "A_ci": out["A_ci"],
                "A_err": a_err,
                "n_modes": out["n_modes"],
                "equilibrated": out["equilibrated"],
                "short_edge_fraction": None if sef is None else float(sef),
                "warnings": out["warnings"],
            }
        )
    x = np.array([r["gamma0_over_kt"] for r in rows])
    if np.unique(x).size < 3:
        raise InputError("fit sharpening needs at least 3 distinct values of gamma0/kT")
    a = np.array([r["A"] for r in rows])
    e = np.array([r["A_err"] for r in rows])
    fit = fit_sharpening(x, a, e)
    if plot is not None:
        sef = [
            np.nan if r["short_edge_fraction"] is None else r["short_edge_fraction"] for r in rows
        ]
        plot_sharpening(plot, x, a, e, fit, short_edges=sef, units=next(iter(units)), q_range=qr)
    res = fit.to_dict()
    res.update(
        q_range=[float(qr[0]), float(qr[1])],
        warnings=([] if fit.message == "ok" else [fit.message])
        + [f"{r['input']}: {w}" for r in rows for w in r["warnings"]],
        files=rows,
        plot=None if plot is None else str(plot),
    )
    return res

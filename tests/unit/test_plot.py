"""Figures: units on every axis, log-binned spectra, the fit range in the file's units, fit
plots titled as fits with their verdicts, the gap width of scratch assays."""

from __future__ import annotations

import math

import numpy as np
import pytest

from interfacelab.analysis.fit_cwt import fit_cwt
from interfacelab.errors import InputError
from interfacelab.plot import (
    _collapse_figure,
    _gap_width_figure,
    _sharpening_figure,
    _spectrum_figure,
    _windows_figure,
    _xi_figure,
    fit_q_range,
    fit_verdicts,
    log_bin_spectrum,
    plot_gap_width,
    plot_spectrum,
)

PNG = b"\x89PNG\r\n\x1a\n"


def _cwt_spectrum(k_modes, length, b=2.7, n_frames=40, seed=0):
    """Mean of ``n_frames`` exponential ``|h_k|^2`` of a CWT spectrum ``B / (L q^2)`` with a
    small white floor, and its standard error."""
    rng = np.random.default_rng(seed)
    q = 2 * np.pi * np.arange(1, k_modes + 1) / length
    true = b / (length * q**2) + 2e-4
    hk2 = true * rng.exponential(1.0, (n_frames, k_modes)).mean(axis=0)
    return q, hk2, true / math.sqrt(n_frames)


def _texts(fig) -> list[str]:
    """Every text on the figure: labels, titles, legend entries, annotations."""
    out = [t.get_text() for t in fig.findobj(lambda a: hasattr(a, "get_text"))]
    return [t for t in out if t]


def _spans(ax):
    """(x0, x1) in data coordinates and label of each axvspan of ``ax``."""
    res = []
    for p in ax.patches:
        label = p.get_label()
        if not label or label.startswith("_"):
            continue
        x = p.get_x() if hasattr(p, "get_x") else None
        res.append((x, x + p.get_width(), label))
    return res


# --------------------------------------------------------------------------- binning


def _direct_bins(q, y, e, per_decade):
    """The binning written out: bins of width 1/per_decade decade from the smallest q."""
    ok = (q > 0) & np.isfinite(y) & (y > 0)
    q, y, e = q[ok], y[ok], e[ok]
    nb = max(1, math.ceil(per_decade * math.log10(q.max() / q.min()) - 1e-9))
    rows = []
    for b in range(nb):
        lo = q.min() * 10 ** (b / per_decade)
        hi = q.min() * 10 ** ((b + 1) / per_decade)
        inside = (q >= lo) & ((q < hi) if b < nb - 1 else (q <= hi * (1 + 1e-12)))
        if not inside.any():
            continue
        n = inside.sum()
        rows.append(
            (
                np.mean(q[inside] ** -2.0) ** -0.5,
                np.mean(y[inside]),
                math.sqrt(np.sum(e[inside] ** 2)) / n,
                n,
            )
        )
    return np.array(rows)


@pytest.mark.parametrize(("k_modes", "per_decade"), [(735, 10), (97, 10), (735, 4), (61, 1)])
def test_log_bins_against_a_direct_computation(k_modes, per_decade):
    q, hk2, err = _cwt_spectrum(k_modes, 1470.0, seed=k_modes)
    qb, yb, eb, count = log_bin_spectrum(q, hk2, err, per_decade=per_decade)
    ref = _direct_bins(q, hk2, err, per_decade)
    np.testing.assert_allclose(qb, ref[:, 0], rtol=1e-12)
    np.testing.assert_allclose(yb, ref[:, 1], rtol=1e-12)
    np.testing.assert_allclose(eb, ref[:, 2], rtol=1e-12)
    np.testing.assert_array_equal(count, ref[:, 3])
    assert count.sum() == k_modes


def test_log_bins_of_a_pure_power_law_lie_on_it():
    q = 2 * np.pi * np.arange(1, 736) / 1470.0
    qb, yb, _, count = log_bin_spectrum(q, 3.0 / q**2)
    np.testing.assert_allclose(yb, 3.0 / qb**2, rtol=1e-12)
    # 2.87 decades at 10 per decade: 29 bins, 3 of them empty between k = 1, 2, 3, 4.
    assert count.size == 26 and count.sum() == 735 and count[:3].tolist() == [1, 1, 1]


def test_log_bin_errors_match_the_scatter_of_bin_means():
    # 2000 realisations of a 735-mode spectrum with independent exponential modes (40 frames):
    # the standard deviation of each bin mean across realisations equals sqrt(sum e^2)/n.
    rng = np.random.default_rng(5)
    length, frames = 1470.0, 40
    q = 2 * np.pi * np.arange(1, 736) / length
    true = 2.7 / (length * q**2)
    err = true / math.sqrt(frames)
    means = []
    for _ in range(2000):
        hk2 = true * rng.gamma(frames, 1.0 / frames, q.size)  # mean of 40 exponentials
        means.append(log_bin_spectrum(q, hk2, err)[1])
    eb = log_bin_spectrum(q, true, err)[2]
    ratio = np.std(means, axis=0, ddof=1) / eb
    # 2000 samples: a sample SD scatters by 1.6% about the truth; measured ratios 0.96-1.03
    # over 26 bins for seeds 5, 6, 7.
    assert np.all(np.abs(ratio - 1) < 0.07), ratio


def test_log_bins_drop_bad_modes_and_missing_errors_give_nan():
    q = np.array([0.0, 1.0, 1.05, 2.0, 3.0, 4.0])
    y = np.array([1.0, 1.0, 2.0, -1.0, np.nan, 4.0])
    e = np.array([0.1, 0.1, np.nan, 0.1, 0.1, 0.2])
    qb, yb, eb, count = log_bin_spectrum(q, y, e, per_decade=10)
    np.testing.assert_array_equal(count, [2, 1])
    np.testing.assert_allclose(yb, [1.5, 4.0])
    assert np.isnan(eb[0]) and eb[1] == pytest.approx(0.2)
    with pytest.raises(InputError, match="equal length"):
        log_bin_spectrum(q, y[:3])
    with pytest.raises(InputError, match="per_decade"):
        log_bin_spectrum(q, y, per_decade=0)
    assert log_bin_spectrum([1.0], [-1.0])[0].size == 0


# --------------------------------------------------------------------------- units


@pytest.mark.parametrize(
    ("units", "inv", "cube", "square"),
    [
        ("um", "µm$^{-1}$", "µm$^{3}$", "µm$^{2}$"),
        ("px", "px$^{-1}$", "px$^{3}$", "px$^{2}$"),
        ("cell", "cell$^{-1}$", "cell$^{3}$", "cell$^{2}$"),
    ],
)
def test_axes_carry_the_units(units, inv, cube, square):
    q, hk2, err = _cwt_spectrum(20, 100.0)
    fig = _spectrum_figure(q, hk2, err, 100.0, units=units)
    ax = fig.axes[0]
    assert ax.get_xlabel() == f"$q$ ({inv})"
    assert ax.get_ylabel() == rf"$L\langle|h_k|^2\rangle$ ({cube})"
    fig = _spectrum_figure(q, hk2, err, 100.0, units=units, kt=1.0, gamma0=2.0)
    assert fig.axes[0].get_ylabel() == rf"$\gamma_0 L\langle|h_k|^2\rangle / k_BT$ ({square})"
    fit = fit_cwt(q, hk2, err, 100.0, q2_max=0.5)
    fig = _spectrum_figure(q, hk2, err, 100.0, units=units, fit=fit)
    texts = _texts(fig)
    assert fig.axes[0].get_xlabel() == f"$q$ ({inv})"
    if units == "um":
        assert not any("um" in t.replace("\\gamma", "") for t in texts), texts
        assert any(t.endswith(" µm") and t.startswith("CWT fit") for t in texts)


def test_no_unit_means_no_empty_parentheses():
    q, hk2, err = _cwt_spectrum(20, 100.0)
    ax = _spectrum_figure(q, hk2, err, 100.0).axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("$q$", r"$L\langle|h_k|^2\rangle$")


def test_other_figures_carry_units():
    from interfacelab.analysis.fit_sharpening import fit_sharpening
    from interfacelab.analysis.fit_xi import fit_power_law, fit_xi
    from interfacelab.analysis.time_series import Windows

    length = 64.0
    q = 2 * np.pi * np.arange(1, 33) / length
    t = np.array([100.0, 200.0, 400.0, 800.0])
    xi_true = 0.3 * t**0.5
    hk2 = np.array([2.0 / (length * (q**2 + x**-2)) for x in xi_true])
    win = Windows(
        start=t - 50, end=t + 50, time=t, frames=np.full(4, 10), hk2=hk2, hk2_err=0.05 * hk2
    )
    fits = [fit_xi(q, length * hk2[j], 0.05 * length * hk2[j]) for j in range(4)]
    xi = np.array([f.xi for f in fits])
    power = fit_power_law(t, xi, 0.1 * xi)
    fig = _xi_figure(q, win, fits, power, length, time_units="s", units="um", q_range=(0.2, 2))
    ax1, ax2 = fig.axes
    assert ax1.get_xlabel() == "$q$ (µm$^{-1}$)"
    assert ax2.get_ylabel() == r"$\xi$ (µm)" and ax2.get_xlabel() == "t (s)"
    assert [s[:2] for s in _spans(ax1)] == [(0.2, 2.0)]
    fig = _windows_figure(q, win, length, time_units="h", units="px")
    assert fig.axes[0].get_ylabel() == r"$L\langle|h_k|^2\rangle$ (px$^{3}$)"
    assert "window centre, t (h)" in _texts(fig)
    x = np.array([2.0, 8.0, 32.0, 128.0])
    a = 1 / (0.1**2 * x + 1.5)
    sh = fit_sharpening(x, a, 0.02 * a)
    fig = _sharpening_figure(x, a, 0.02 * a, sh, units="cell", q_range=(2.0, 3.1))
    assert fig.axes[0].get_xlabel() == r"$x = \gamma_0 / k_BT$ (cell$^{-1}$)"
    assert any("cell$^{1/2}$" in s for s in _texts(fig))  # B1^2 x is dimensionless
    spectra = [("a", q, length * hk2[-1], 0.05 * length * hk2[-1])]
    fig = _collapse_figure(spectra, units="um", rescaled=False)
    assert fig.axes[0].get_ylabel() == r"$L\langle|h_k|^2\rangle$ (µm$^{3}$)"


# --------------------------------------------------------------------------- binned drawing


def _errorbar_points(ax) -> list[int]:
    from matplotlib.container import ErrorbarContainer

    return [len(c.lines[0].get_xdata()) for c in ax.containers if isinstance(c, ErrorbarContainer)]


def test_735_modes_are_drawn_as_log_binned_means_over_faint_modes():
    q, hk2, err = _cwt_spectrum(735, 1470.0)
    ax = _spectrum_figure(q, hk2, err, 1470.0, units="px").axes[0]
    n_bins = log_bin_spectrum(q, 1470.0 * hk2, 1470.0 * err)[0].size
    assert _errorbar_points(ax) == [n_bins]
    assert 20 <= n_bins <= 35
    faint = [ln for ln in ax.lines if len(ln.get_xdata()) == 735]
    assert len(faint) == 1 and faint[0].get_alpha() < 0.5
    assert faint[0].get_linestyle() == "None"
    # The binned means are the plotted markers, where binning puts them.
    marker_line = ax.containers[0].lines[0]
    qb, yb, _, _ = log_bin_spectrum(q, 1470.0 * hk2, 1470.0 * err)
    np.testing.assert_allclose(marker_line.get_xdata(), qb)
    np.testing.assert_allclose(marker_line.get_ydata(), yb)


def test_few_modes_are_drawn_one_by_one():
    q, hk2, err = _cwt_spectrum(40, 80.0)
    ax = _spectrum_figure(q, hk2, err, 80.0, units="cell").axes[0]
    assert _errorbar_points(ax) == [40]
    assert not [ln for ln in ax.lines if ln.get_alpha() is not None and ln.get_alpha() < 0.5]


# --------------------------------------------------------------------------- fit range


def test_fit_range_is_shaded_in_q_from_the_fit_result():
    q, hk2, err = _cwt_spectrum(735, 1470.0)
    fit = fit_cwt(q, hk2, err, 1470.0, q2_max=0.3**2 * (1 + 1e-12), q_min=0.02)
    summary = fit.to_dict() | {"q_range": [0.02, 0.3], "length": 1470.0}
    ax = _spectrum_figure(q, hk2, err, 1470.0, fit=fit, summary=summary, units="um").axes[0]
    spans = _spans(ax)
    assert len(spans) == 1
    x0, x1, label = spans[0]
    assert (x0, x1) == pytest.approx((0.02, 0.3), rel=1e-12)
    assert label == "fit range, λ = 20.9–314 µm"  # 2 pi / 0.3 and 2 pi / 0.02
    # Without the JSON key: the fit's own q_min and q2_max.
    ax = _spectrum_figure(q, hk2, err, 1470.0, fit=fit, units="um").axes[0]
    assert _spans(ax)[0][:2] == pytest.approx((0.02, 0.3), rel=1e-9)
    assert fit_q_range(None, {"q2_max": 0.25, "q_min": 0.0}) == (0.0, 0.5)
    assert fit_q_range(fit, summary, q_range=(0.1, 0.2)) == (0.1, 0.2)


def test_fit_range_from_zero_starts_at_the_left_edge():
    q, hk2, err = _cwt_spectrum(100, 200.0)
    fit = fit_cwt(q, hk2, err, 200.0, q2_max=0.5**2)
    ax = _spectrum_figure(q, hk2, err, 200.0, fit=fit, units="px").axes[0]
    (x0, x1, label), = _spans(ax)
    assert x1 == pytest.approx(0.5) and x0 < q[0] and x0 <= ax.get_xlim()[0] * 1.2
    assert label == "fit range, λ ≥ 12.6 px"  # 2 pi / 0.5


def test_no_fit_no_q2_band_in_pixels_but_the_default_in_cells():
    q, hk2, err = _cwt_spectrum(40, 80.0)
    assert _spans(_spectrum_figure(q, hk2, err, 80.0, units="px").axes[0]) == []
    assert _spans(_spectrum_figure(q, hk2, err, 80.0, units="um").axes[0]) == []
    (x0, x1, label), = _spans(_spectrum_figure(q, hk2, err, 80.0, units="cell").axes[0])
    assert x1 == pytest.approx(math.sqrt(5.0)) and label.startswith("default fit range")
    assert not any("q^2" in t for t in _texts(_spectrum_figure(q, hk2, err, 80.0, units="px")))
    ax = _spectrum_figure(q, hk2, err, 80.0, units="px", q_range=(0.1, 0.5)).axes[0]
    assert _spans(ax)[0][:2] == (0.1, 0.5)


# --------------------------------------------------------------------------- fit title and verdicts


def test_fit_plot_is_titled_as_a_fit_and_carries_its_verdicts():
    from scipy.stats import chi2

    q, hk2, err = _cwt_spectrum(735, 1470.0)
    fit = fit_cwt(q, hk2, err, 1470.0, q2_max=0.3**2)
    b, (lo, hi) = fit.kt_over_gamma_eff, fit.kt_over_gamma_eff_ci
    summary = fit.to_dict() | {
        "length": 1470.0,
        "n_interfaces": 40,
        "equilibrated": False,
        "warnings": ["a", "b"],
        "range_rule": "wavelengths >= 4 sigma",
    }
    fig = _spectrum_figure(q, hk2, err, 1470.0, fit=fit, summary=summary, units="um")
    title = fig.get_suptitle()
    assert title == (
        rf"CWT fit: $k_BT/\gamma_\mathrm{{eff}}$ = {b:#.3g} [{lo:#.3g}, {hi:#.3g}] µm"
    )
    box = "\n".join(t for t in _texts(fig) if "modes fitted" in t)
    p = chi2.sf(fit.chi2_reduced * (fit.n_modes - 1), fit.n_modes - 1)
    assert f"{fit.n_modes} modes fitted" in box
    assert "L = 1470 µm, 40 interfaces" in box
    assert f"= {fit.chi2_reduced:.2f}, p = {p:.2g}" in box
    assert "NOT equilibrated" in box and "2 warnings" in box
    share = fit.dominant_modes(1)[0]["share"]
    assert f"largest mode share {100 * share:.0f}%" in box
    assert "range: wavelengths ≥ 4 sigma" in box
    # The spectrum's own title is not the fit plot's.
    fig = _spectrum_figure(q, hk2, err, 1470.0, fit=fit, summary=summary, units="um")
    assert "interfacial spectrum" not in " ".join(_texts(fig))


def test_the_range_rule_is_shortened_and_typeset():
    from interfacelab.plot import _short_rule

    rule = (
        "images: wavelengths >= 19.4 s = 105.6 px = 68.65 um up to the span, the longest of "
        "8 px, 4 sigma_eff and 19.4 s (sigma_eff = ...)"
    )
    assert _short_rule(rule) == "images: wavelengths ≥ 19.4 s = 105.6 px = 68.65 µm up to the span"
    assert _short_rule("cell units: q^2 < 5 (the default)") == "cell units: q² < 5"
    assert _short_rule(None) == ""


def test_verdicts_use_a_reported_p_value_and_flag_a_dominant_mode():
    q, hk2, err = _cwt_spectrum(8, 50.0)
    fit = fit_cwt(q, hk2, err, 50.0, q2_max=10.0)
    summary = fit.to_dict() | {
        "chi2_p_value": 0.000123,
        "dominant_modes": [{"q": 0.126, "share": 0.91}],
        "equilibrated": True,
        "warnings": [],
    }
    lines, bad = fit_verdicts(fit, summary, units="cell")
    text = "\n".join(lines)
    assert "p = 0.00012  (!)" in text
    assert "largest mode share 91%  (!)" in text and "cell$^{-1}$" in text
    assert "equilibrated in the fit range" in text and "0 warnings" in text
    assert bad is True
    summary.update(chi2_p_value=0.4, dominant_modes=[{"q": 0.126, "share": 0.3}])
    assert fit_verdicts(fit, summary)[1] is False


def test_rescaled_fit_plot_shows_a_and_writes_a_png(tmp_path):
    q, hk2, err = _cwt_spectrum(8, 50.0)
    fit = fit_cwt(q, hk2, err, 50.0, q2_max=10.0, kt=1.0, gamma0=0.5)
    out = plot_spectrum(
        tmp_path / "f.png", q, hk2, err, 50.0, fit=fit, kt=1.0, gamma0=0.5, units="cell"
    )
    assert out.read_bytes()[:8] == PNG
    fig = _spectrum_figure(q, hk2, err, 50.0, fit=fit, kt=1.0, gamma0=0.5, units="cell")
    a, (alo, ahi) = fit.A, fit.A_ci
    assert any(f"= {a:#.3g} [{alo:#.3g}, {ahi:#.3g}]" in t for t in _texts(fig))


# --------------------------------------------------------------------------- gap width


def test_gap_width_plot(tmp_path):
    t = np.arange(6) * 0.5
    w = 1500.0 - 100.0 * t
    w[2] = np.nan
    fig = _gap_width_figure(t, w, units="um", time_units="h", title="scratch")
    ax = fig.axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("t (h)", "gap width (µm)")
    assert "not measured (1 frame)" in _texts(fig)
    line = ax.lines[0]
    assert np.isnan(line.get_ydata()[2])  # the line breaks where nothing was measured
    assert ax.get_ylim()[0] == 0.0
    ax = _gap_width_figure(t, w, units="px", time_units="frame").axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("frame", "gap width (px)")
    assert _gap_width_figure(t, w, units="px", time_units="").axes[0].get_xlabel() == "frame"
    out = plot_gap_width(tmp_path / "g.png", t, np.full(6, np.nan), units="px", time_units="s")
    assert out.read_bytes()[:8] == PNG
    with pytest.raises(InputError, match="equal length"):
        plot_gap_width(tmp_path / "h.png", t, w[:3], units="px", time_units="s")


# --------------------------------------------------------------------------- pipeline


def test_fit_cwt_file_plots_a_fit_with_units_and_its_json(tmp_path, monkeypatch):
    import interfacelab.plot as plot_module
    from interfacelab.workflows.extract import extract_points_files
    from interfacelab.workflows.fit import fit_cwt_file
    from interfacelab.workflows.spectrum import spectrum_file

    rng = np.random.default_rng(3)
    n, length = 64, 64.0
    k = np.arange(1, n // 2 + 1)
    q = 2 * np.pi * k / length
    amp = np.sqrt(0.5 / (length * q**2) / 2)
    rows = ["frame,interface,y,x"]
    for f in range(12):
        hk = amp * (rng.standard_normal(k.size) + 1j * rng.standard_normal(k.size))
        full = np.zeros(n // 2 + 1, complex)
        full[1:] = hk * n
        x = np.fft.irfft(full, n) + 20.0
        rows += [f"{f},0,{yy!r},{xx!r}" for yy, xx in zip(range(n), x.tolist(), strict=True)]
    (tmp_path / "p.csv").write_text("\n".join(rows) + "\n")
    extract_points_files([tmp_path / "p.csv"], tmp_path / "i.h5", period=length, units="um")
    spectrum_file(tmp_path / "i.h5", tmp_path / "s.h5", plot=tmp_path / "s.png")
    seen = {}
    real = plot_module.plot_spectrum

    def spy(*args, **kwargs):
        seen.update(kwargs)
        return real(*args, **kwargs)

    import interfacelab.workflows.spectrum as spectrum_workflow

    monkeypatch.setattr(spectrum_workflow, "plot_spectrum", spy)
    res = fit_cwt_file(tmp_path / "s.h5", plot=tmp_path / "f.png")
    assert (tmp_path / "f.png").read_bytes()[:8] == PNG
    assert seen["units"] == "um" and seen["title"] is None
    assert seen["summary"] is res and seen["fit"].n_modes == res["n_modes"]

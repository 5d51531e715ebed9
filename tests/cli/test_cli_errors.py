"""Bad input, each a test: one line on stderr naming the file or option, a non-zero
exit code, no traceback, no partial output."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from tests.conftest import sine_rows, write_points_csv


@pytest.fixture
def good_h5(cli, tmp_path):
    src = write_points_csv(tmp_path / "p.csv", sine_rows(frames=2))
    cli("extract", src, "--period", "16", "-o", tmp_path / "good.h5")
    return tmp_path / "good.h5"


def outputs(tmp_path):
    return sorted(p.name for p in tmp_path.iterdir())


def test_input_not_a_file(cli, tmp_path):
    cli.fails(
        "spectrum",
        tmp_path / "none.h5",
        "-o",
        tmp_path / "s.h5",
        match=f"{tmp_path / 'none.h5'}: no such file",
    )
    cli.fails("spectrum", tmp_path, "-o", tmp_path / "s.h5", match="not a file")
    cli.fails("extract", tmp_path / "none.csv", "-o", tmp_path / "o.h5", match="no such file")
    assert outputs(tmp_path) == []


def test_input_not_hdf5(cli, tmp_path):
    (tmp_path / "t.h5").write_text("frame,interface,y,x\n")
    cli.fails("spectrum", tmp_path / "t.h5", "-o", tmp_path / "s.h5", match="not an HDF5 file")
    cli.fails("info", tmp_path / "t.h5", match="t.h5: not an HDF5 file")
    assert outputs(tmp_path) == ["t.h5"]


def test_hdf5_of_another_format(cli, tmp_path):
    with h5py.File(tmp_path / "o.h5", "w") as f:
        f["x"] = np.arange(3)
    cli.fails(
        "spectrum", tmp_path / "o.h5", "-o", tmp_path / "s.h5", match="not an interfacelab file"
    )
    cli.fails("fit", "cwt", tmp_path / "o.h5", match="not an interfacelab file")
    assert not (tmp_path / "s.h5").exists()


def test_newer_format_version(cli, good_h5, tmp_path):
    with h5py.File(good_h5, "a") as f:
        f.attrs["format_version"] = np.int64(7)
    cli.fails("spectrum", good_h5, "-o", tmp_path / "s.h5", match="format_version 7 is newer")
    cli.fails("info", good_h5, match="upgrade interfacelab")
    assert not (tmp_path / "s.h5").exists()


def test_missing_dataset(cli, good_h5, tmp_path):
    with h5py.File(good_h5, "a") as f:
        del f["interfaces/time"]
    cli.fails(
        "spectrum", good_h5, "-o", tmp_path / "s.h5", match="dataset /interfaces/time is missing"
    )
    cli.fails("export", good_h5, "-o", tmp_path / "e.csv", match="/interfaces/time is missing")
    assert not (tmp_path / "s.h5").exists() and not (tmp_path / "e.csv").exists()


def test_nan_coordinates(cli, good_h5, tmp_path):
    rows = sine_rows(frames=1)
    rows[3] = (0, 0, 3.0, "nan")
    src = write_points_csv(tmp_path / "nan.csv", rows)
    cli.fails("extract", src, "-o", tmp_path / "n.h5", match="column `x` is NaN")
    with h5py.File(good_h5, "a") as f:
        f["interfaces/points"][5, 0] = np.nan
    cli.fails("spectrum", good_h5, "-o", tmp_path / "s.h5", match="NaN or infinite coordinates")
    assert not (tmp_path / "n.h5").exists() and not (tmp_path / "s.h5").exists()


def test_csv_missing_column(cli, tmp_path):
    src = write_points_csv(tmp_path / "m.csv", [(0, 0, 1.0)] * 5, header="frame,interface,y")
    cli.fails("extract", src, "-o", tmp_path / "o.h5", match="m.csv: missing column(s) x")
    assert not (tmp_path / "o.h5").exists()


def test_csv_non_numeric(cli, tmp_path):
    rows = sine_rows(frames=1)
    rows[4] = (0, 0, "abc", 1.0)
    src = write_points_csv(tmp_path / "b.csv", rows)
    cli.fails(
        "extract",
        src,
        "-o",
        tmp_path / "o.h5",
        match="b.csv: line 6: column `y` is not a number ('abc')",
    )
    rows = sine_rows(frames=1)
    rows[0] = (0.5, 0, 1.0, 1.0)
    src = write_points_csv(tmp_path / "c.csv", rows)
    cli.fails(
        "extract", src, "-o", tmp_path / "o.h5", match="`frame` must be a non-negative integer"
    )
    assert not (tmp_path / "o.h5").exists()


def test_interface_with_fewer_than_four_points(cli, tmp_path):
    rows = sine_rows(frames=1, interfaces=1) + [
        (0, 5, 1.0, 2.0),
        (0, 5, 2.0, 2.0),
        (0, 5, 3.0, 2.0),
    ]
    src = write_points_csv(tmp_path / "s.csv", rows)
    cli.fails(
        "extract",
        src,
        "-o",
        tmp_path / "o.h5",
        match="frame 0, interface 5 has 3 point(s); at least 4 are needed",
    )
    assert not (tmp_path / "o.h5").exists()


def test_non_positive_kt_or_length(cli, tmp_path):
    o = tmp_path / "o.h5"
    cli.fails("simulate", "bridge", "--kt", "0", "-o", o, match="`kt` must be")
    cli.fails("simulate", "bridge", "--kt", "-0.5", "-o", o, match="`kt` must be")
    cli.fails("simulate", "bridge", "--length", "0", "-o", o, match="--length must")
    cli.fails("simulate", "bridge", "--length", "-10", "-o", o, match="--length must")
    src = write_points_csv(tmp_path / "p.csv", sine_rows(frames=1))
    cli.fails("extract", src, "--period", "-3", "-o", o, match="`period` must be finite and > 0")
    cli.fails("extract", src, "--kt", "0", "-o", o, match="`kt` must be finite and > 0")
    assert not o.exists()


def test_wrong_option_for_the_potential(cli, tmp_path):
    cli.fails(
        "simulate",
        "bridge",
        "--potential",
        "cusp",
        "--gamma",
        "0.1",
        "-o",
        tmp_path / "o.h5",
        match="--gamma is not used by the cusp potential",
    )


def test_output_exists(cli, good_h5, tmp_path):
    before = good_h5.read_bytes()
    src = write_points_csv(tmp_path / "p2.csv", sine_rows(frames=1))
    cli.fails("extract", src, "-o", good_h5, match="good.h5: output exists; pass --force")
    assert good_h5.read_bytes() == before
    (tmp_path / "s.h5").write_text("keep me")
    cli.fails("spectrum", good_h5, "-o", tmp_path / "s.h5", match="output exists")
    assert (tmp_path / "s.h5").read_text() == "keep me"
    cli.fails("simulate", "bridge", "-o", good_h5, "--samples", "10", match="output exists")
    assert good_h5.read_bytes() == before
    cli("extract", src, "-o", good_h5, "--force")


def test_plot_exists_is_refused_before_work(cli, good_h5, tmp_path):
    (tmp_path / "p.png").write_text("x")
    cli.fails(
        "spectrum",
        good_h5,
        "-o",
        tmp_path / "s.h5",
        "--plot",
        tmp_path / "p.png",
        match="p.png: output exists",
    )
    assert not (tmp_path / "s.h5").exists()


def test_t_min_that_leaves_nothing(cli, good_h5, tmp_path):
    cli.fails(
        "spectrum",
        good_h5,
        "-o",
        tmp_path / "s.h5",
        "--t-min",
        "99",
        match="--t-min 99 leaves no frames",
    )


def test_fit_bridge_on_a_points_file(cli, good_h5):
    cli.fails("fit", "bridge", good_h5, match="not a Brownian-bridge simulation")


def _import_swallowing_an_interrupt(*args, **kwargs):
    """What numba's import does when Ctrl-C lands inside it: an ImportError instead."""
    try:
        raise KeyboardInterrupt
    except KeyboardInterrupt:
        raise ImportError("numba._devicearray failed to import") from None


def test_an_interrupt_a_library_swallowed_is_an_interrupt(cli, good_h5, tmp_path, monkeypatch):
    import interfacelab.workflows.spectrum as workflow

    monkeypatch.setattr(workflow, "spectrum_file", _import_swallowing_an_interrupt)
    before = outputs(tmp_path)
    err = cli.fails("spectrum", good_h5, "-o", tmp_path / "s.h5", match="interrupted", code=130)
    assert err == "interfacelab: error: interrupted; no output was written\n"
    assert outputs(tmp_path) == before


def test_a_real_import_error_is_an_internal_error(cli, good_h5, tmp_path, monkeypatch):
    import interfacelab.workflows.spectrum as workflow

    def broken(*args, **kwargs):
        raise ImportError("no module named somewhere")

    monkeypatch.setattr(workflow, "spectrum_file", broken)
    cli.fails(
        "spectrum", good_h5, "-o", tmp_path / "s.h5", match="internal error: ImportError", code=1
    )


def test_an_interrupt_after_the_output_is_in_place_says_so(cli, good_h5, tmp_path, monkeypatch):
    import interfacelab.cli.spectrum as command

    def ctrl_c(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(command, "emit", ctrl_c)  # Ctrl-C while the summary is printed
    out = tmp_path / "s.h5"
    err = cli.fails("spectrum", good_h5, "-o", out, match="interrupted", code=130)
    assert err == f"interfacelab: error: interrupted; only {out} was written\n"
    h5py.File(out, "r").close()  # whole
    monkeypatch.undo()
    out2 = tmp_path / "s2.h5"
    cli("spectrum", good_h5, "-o", out2)  # the next command starts with a clean record
    import interfacelab.workflows.spectrum as workflow

    with monkeypatch.context() as m:
        m.setattr(workflow, "spectrum_file", _import_swallowing_an_interrupt)
        err = cli.fails("spectrum", good_h5, "-o", tmp_path / "s3.h5", match="no output", code=130)

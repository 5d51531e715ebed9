"""The HDF5 interface format: round trips, validation, atomic writes."""

from __future__ import annotations

import h5py
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from interfacelab.data import InterfaceData, interfaces_from_profiles, offsets_from_counts
from interfacelab.errors import InputError
from interfacelab.io import schema
from interfacelab.io.hdf5 import (
    make_provenance,
    read_interfaces,
    read_meta,
    summarize,
    write_interfaces,
)


def make_data(counts, frames, periodic=True, seed=0) -> InterfaceData:
    rng = np.random.default_rng(seed)
    counts = np.asarray(counts, dtype=np.int64)
    m = counts.size
    pts = rng.normal(size=(int(counts.sum()), 2)) * 10.0
    frame = np.sort(rng.integers(0, frames, size=m))
    return InterfaceData(
        points=pts,
        offsets=offsets_from_counts(counts),
        frame=frame.astype(np.int64),
        interface=np.arange(m, dtype=np.int64) % 3,
        period=np.full(m, 17.5) if periodic else np.full(m, np.nan),
        time=np.linspace(0.0, 5.0, frames),
        frame_label=np.arange(frames, dtype=np.int64) * 7 + 3,
        units="um",
        time_units="s",
        source="points",
    )


def assert_same(a: InterfaceData, b: InterfaceData) -> None:
    for name in ("points", "offsets", "frame", "interface", "period", "time", "frame_label"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert (a.units, a.time_units, a.source, a.orientation) == (
        b.units,
        b.time_units,
        b.source,
        b.orientation,
    )


@settings(max_examples=30, deadline=None)
@given(
    counts=st.lists(st.integers(4, 40), min_size=1, max_size=12),
    frames=st.integers(1, 5),
    periodic=st.booleans(),
    seed=st.integers(0, 2**31),
)
def test_round_trip_is_identical(tmp_path_factory, counts, frames, periodic, seed):
    path = tmp_path_factory.mktemp("rt") / "f.h5"
    data = make_data(counts, frames, periodic, seed)
    params = {"kt": 0.01, "gamma0": 0.02, "potential": "combined", "samples": 3, "flag": True}
    write_interfaces(path, data, parameters=params, provenance=make_provenance("x y", seed=5))
    back, meta = read_interfaces(path)
    assert_same(data, back)
    assert meta.parameters == params
    assert meta.provenance["command_line"] == "x y"
    assert meta.provenance["seed"] == 5
    assert meta.format_version == schema.FORMAT_VERSION


def test_root_attributes_and_summary(tmp_path):
    path = tmp_path / "f.h5"
    write_interfaces(path, make_data([5, 6, 7], 2))
    with h5py.File(path) as f:
        assert f.attrs["format"] == "interfacelab"
        assert int(f.attrs["format_version"]) == 2
        assert f["interfaces/points"].dtype == np.float64
        assert f["interfaces/offsets"].shape == (4,)
    s = summarize(path)
    assert s["format_version"] == 2
    assert s["frames"] == 2
    assert s["interfaces"]["polylines"] == 3
    assert s["interfaces"]["points"] == 18
    assert set(s["groups"]) == {"interfaces", "parameters", "provenance"}


def test_profiles_make_one_frame_per_sample():
    h = np.arange(12.0).reshape(3, 4)
    d = interfaces_from_profiles(h, period=4.0)
    assert d.n_frames == 3 and d.n_polylines == 3
    np.testing.assert_array_equal(d.polyline(1)[:, 0], [0, 1, 2, 3])
    np.testing.assert_array_equal(d.polyline(1)[:, 1], h[1])


def test_select_frames_keeps_polylines_of_kept_frames():
    d = make_data([4, 5, 6, 7], 3, seed=3)
    keep = np.array([False, True, True])
    s = d.select_frames(keep)
    sel = keep[d.frame]
    assert s.n_polylines == sel.sum()
    np.testing.assert_array_equal(s.frame_label, d.frame_label[1:])
    kept = [d.polyline(i) for i in np.flatnonzero(sel)]
    for j, p in enumerate(kept):
        np.testing.assert_array_equal(s.polyline(j), p)


def test_refuses_to_overwrite_without_force(tmp_path):
    path = tmp_path / "f.h5"
    write_interfaces(path, make_data([5], 1))
    before = path.read_bytes()
    with pytest.raises(InputError, match="output exists; pass --force"):
        write_interfaces(path, make_data([6], 1))
    assert path.read_bytes() == before
    write_interfaces(path, make_data([6], 1), force=True)
    assert read_interfaces(path)[0].n_points == 6


def test_failed_write_leaves_nothing(tmp_path):
    path = tmp_path / "f.h5"
    bad = make_data([5], 1)
    bad.points[2, 0] = np.nan
    with pytest.raises(InputError, match="NaN"):
        write_interfaces(path, bad)
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ validation on read


def test_not_a_file(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        read_interfaces(tmp_path / "missing.h5")
    with pytest.raises(InputError, match="not a file"):
        read_interfaces(tmp_path)


def test_not_hdf5(tmp_path):
    p = tmp_path / "f.h5"
    p.write_text("hello")
    with pytest.raises(InputError, match=r"f\.h5: not an HDF5 file"):
        read_meta(p)


def test_hdf5_of_another_format(tmp_path):
    p = tmp_path / "f.h5"
    with h5py.File(p, "w") as f:
        f.create_dataset("data", data=[1, 2, 3])
    with pytest.raises(InputError, match="not an interfacelab file"):
        read_meta(p)
    with h5py.File(p, "w") as f:
        f.attrs["format"] = "something-else"
    with pytest.raises(InputError, match="format 'something-else'"):
        read_meta(p)


def test_newer_format_version(tmp_path):
    p = tmp_path / "f.h5"
    write_interfaces(p, make_data([5], 1))
    with h5py.File(p, "a") as f:
        f.attrs["format_version"] = np.int64(3)
    with pytest.raises(InputError, match="format_version 3 is newer"):
        read_interfaces(p)


def test_missing_dataset_is_named(tmp_path):
    p = tmp_path / "f.h5"
    write_interfaces(p, make_data([5, 5], 1))
    with h5py.File(p, "a") as f:
        del f["interfaces/offsets"]
    with pytest.raises(InputError, match="dataset /interfaces/offsets is missing"):
        read_interfaces(p)


def test_inconsistent_shapes_are_named(tmp_path):
    p = tmp_path / "f.h5"
    write_interfaces(p, make_data([5, 5], 1))
    with h5py.File(p, "a") as f:
        del f["interfaces/period"]
        f["interfaces/period"] = np.ones(3)
    with pytest.raises(InputError, match="/interfaces/period has shape"):
        read_interfaces(p)


def test_nan_coordinates_in_file(tmp_path):
    p = tmp_path / "f.h5"
    write_interfaces(p, make_data([5, 5], 1))
    with h5py.File(p, "a") as f:
        f["interfaces/points"][7, 1] = np.nan
    with pytest.raises(InputError, match=r"NaN or infinite coordinates \(point 7, in polyline 1\)"):
        read_interfaces(p)

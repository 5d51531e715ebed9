"""benchmarks/paper_scale.py's interface_topology: the vertices per interface frame by
frame, their lasting changes (a vertex that appears for a frame and goes is a flicker), and
whether a system's runs sampled the interface topology (summary's topology_sampled)."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from tests.scripts import load_script


@pytest.fixture(scope="module")
def ps():
    return load_script("benchmarks/paper_scale.py", "paper_scale_topology")


def _interfaces(path, counts, times):
    """An interfaces file holding only what interface_topology reads: per frame and
    interface its number of vertices (counts: frames x interfaces)."""
    counts = np.asarray(counts)
    n_frames, n_ifc = counts.shape
    with h5py.File(path, "w") as f:
        g = f.create_group("interfaces")
        g["offsets"] = np.concatenate([[0], np.cumsum(counts.ravel())])
        g["frame"] = np.repeat(np.arange(n_frames), n_ifc)
        g["interface"] = np.tile(np.arange(n_ifc), n_frames)
        g["time"] = np.asarray(times, dtype=float)
    return path


def test_counts_changes_and_flickers(ps, tmp_path):
    # interface 0: 60 for 20 frames, one frame at 61 (a flicker), then 58 for good at
    # frame 30; interface 1: 54 throughout. Frames every 10 tau from t = 0.
    a = np.full(40, 60)
    a[10] = 61
    a[30:] = 58
    counts = np.stack([a, np.full(40, 54)], axis=1)
    f = _interfaces(tmp_path / "i.h5", counts, 10.0 * np.arange(40))
    t = ps.interface_topology(f)
    assert t["vertices_first"] == [60.0, 54.0]  # frames 0-9
    assert t["vertices_last"] == [58.0, 54.0]  # frames 30-39
    assert t["changes"] == 3  # 60 -> 61 -> 60 -> 58
    assert t["lasting_changes"] == 1  # only 60 -> 58 lasts
    assert t["flicker"] == pytest.approx(1 / 80)
    assert t["time_span"] == 390.0 and t["frames"] == 40
    assert t["lasting_changes_per_1000_tau"] == pytest.approx(1000 / 390)
    # t_min leaves the early frames out
    late = ps.interface_topology(f, t_min=200.0)
    assert late["frames"] == 20 and late["lasting_changes"] == 1
    assert late["vertices_first"] == [60.0, 54.0]


def test_topology_sampled_needs_enough_lasting_changes_in_every_start(ps):
    many = {"lasting_changes": ps.TOPOLOGY_SAMPLED}
    few = {"lasting_changes": ps.TOPOLOGY_SAMPLED - 1}
    both = {"flat": {"interface_topology": many}, "rough": {"interface_topology": many}}
    assert ps._topology_of(both)["topology_sampled"] is True
    one = {"flat": {"interface_topology": many}, "rough": {"interface_topology": few}}
    assert ps._topology_of(one)["topology_sampled"] is False
    old = {"flat": {"interface_topology": many}, "rough": {}}  # a record made before it
    assert ps._topology_of(old)["topology_sampled"] is None

"""benchmarks/paper_scale.py's swap_line_changes: the change of L_het (and of the number
of heterotypic edges) when two neighbouring cells of different types exchange types,
against a recomputation of the tessellation's L_het after the exchange."""

from __future__ import annotations

import numpy as np
import pytest

from interfacelab.models.delaunay import DelaunayState
from interfacelab.models.voronoi import VoronoiForces
from tests.scripts import load_script


@pytest.fixture(scope="module")
def ps():
    return load_script("benchmarks/paper_scale.py", "paper_scale_swaps")


def _het_state(pos, types, box):
    """(L_het, heterotypic edges) of the Voronoi tessellation, recomputed."""
    tri = DelaunayState(pos, box)
    model = VoronoiForces(len(pos), types, box)
    _, l_het = model.compute(pos, tri.triangles, tri.tri_nbr)
    cells, _, _ = model.heterotypic_edges()
    return l_het, len(cells), cells


@pytest.mark.parametrize("seed", [0, 1])
def test_every_swap_matches_a_recomputed_tessellation(ps, seed):
    box = 8.0
    rng = np.random.default_rng(seed)
    # a jittered lattice (no near-degenerate triangles) split into two strips
    g = (np.arange(8) + 0.5) * box / 8
    pos = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    pos = (pos + 0.25 * rng.standard_normal(pos.shape)) % box
    types = (pos[:, 1] > box / 2).astype(np.int64)
    dl, dn, l_het = ps.swap_line_changes(pos, types, box)
    l0, n0, cells = _het_state(pos, types, box)
    assert l_het == pytest.approx(l0, rel=1e-12)
    assert len(dl) == n0 > 10
    for (s, t), d, m in zip(cells, dl, dn, strict=True):
        swapped = types.copy()
        swapped[[s, t]] = swapped[[t, s]]
        l1, n1, _ = _het_state(pos, swapped, box)
        assert d == pytest.approx(l1 - l0, abs=1e-10)
        assert m == n1 - n0
    # a flat interface's swaps all lengthen it, by about two cell sides each
    assert dl.min() > 0


def test_swap_acceptance_is_a_log10_metropolis_probability(ps):
    dl = np.array([-0.5, 0.0, 0.01, 1.0])
    dn = np.array([-2, 0, 2, 4])
    log_p = ps.swap_acceptance(dl, dn, gamma_eff=1.0, kt=0.01)
    assert log_p[0] == 0.0 and log_p[1] == 0.0  # downhill, and no change
    expected = (-1.0 + np.log(4 / 6)) / np.log(10)
    assert log_p[2] == pytest.approx(expected)
    assert log_p[3] == pytest.approx((-100.0 + np.log(4 / 8)) / np.log(10))


def test_fig5_seeds_do_not_depend_on_which_models_are_run(ps):
    """A rerun of one model (``--models cellgpu --ratios 640``) gets the seeds of the
    committed runs, which were made with ``--models single cellgpu``."""
    args = ps.argparse.Namespace(
        figure="fig5", models=["single", "cellgpu"], ratios=None, length=28.0, time=6000.0,
        frame_time=10.0, dt=0.02, dt_guess=0.035, hmc_length=10, hmc_persistence=0.02,
        t1_length=0.1, relax_steps=2000, starts=["flat", "rough"], burn=1000.0,
        work=ps.Path("w"), data=ps.Path("d"), keep_trajectories=False, old_starts=False,
    )  # fmt: skip
    both = {(j["model"], round(j["gamma0"] / j["kt"]), j["start"]): j for j in ps.plan(args)}
    assert both[("single", 4, "flat")]["seed"] == 2001
    assert both[("cellgpu", 640, "flat")]["seed"] == 2021
    args.models, args.ratios, args.starts = ["cellgpu"], [640.0], ["flat"]
    (one,) = ps.plan(args)
    assert one == both[("cellgpu", 640, "flat")]

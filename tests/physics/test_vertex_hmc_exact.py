"""The vertex model's HMC (reversible T1s) samples what Brownian dynamics samples as dt -> 0.

HMC with reversible T1 moves samples exp(-E/kT) over networks (docs/vertex.md).  Brownian
dynamics with the paper's T1 rule (an edge shorter than 0.01 becomes one of 0.015) is not
a reversible chain, and is biased at any finite dt; as dt -> 0 and with a small threshold
its steady state should be the same ensemble.  Measured on a small sheet (N = 36,
kT = 0.02, p0 = 3.9, gamma0 = 0.1) from 8 networks equilibrated by HMC: <E>/N of HMC
against Brownian dynamics at dt = 0.01, 0.005 and 0.0025 extrapolated linearly to 0, seed
by seed (paired).  Measured when written: HMC 0.05635 +- 0.00014, BD -> 0 0.05658 +-
0.00018, difference 0.00023 +- 0.00017; BD at dt = 0.01 is 0.05749, 2% (6 sigma) high.
About 2 minutes on one core.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from interfacelab.models.vertex_dynamics import VertexSimulation
from interfacelab.models.vertex_network import vertex_network_from_points
from interfacelab.models.voronoi_dynamics import random_positions, strip_types

pytestmark = pytest.mark.physics

N, KT, P0, GAMMA0 = 36, 0.02, 3.9, 0.1
DTS = (0.01, 0.005, 0.0025)
T_SAMPLE = 3000.0  # tau of Brownian sampling per dt and seed


def _hmc_start(seed):
    box = math.sqrt(N)
    pos = random_positions(N, box, 7)
    sim = VertexSimulation(
        vertex_network_from_points(pos, box), strip_types(pos, box), dt=0.05, kt=KT, p0=P0,
        gamma0=GAMMA0, dynamics="hmc", hmc_length=10, hmc_friction=0.5, t1_length=0.3,
        seed=20 + seed,
    )  # fmt: skip
    sim.relax(300)
    sim.run(1500 * sim.hmc_length)
    return sim


def _mean_energy(sim, n_samples, stride):
    e = []
    for _ in range(n_samples):
        sim.run(stride)
        e.append(sim.energy / sim.n_cells)
    return float(np.mean(e))


def test_vertex_hmc_equals_brownian_extrapolated_to_zero_step():
    hmc, bd = [], []
    for seed in range(8):
        start = _hmc_start(seed)
        sim = copy.deepcopy(start)
        sim.t1_length = 0.1
        hmc.append(_mean_energy(sim, 600, 5 * sim.hmc_length))
        row = []
        for dt in DTS:
            b = VertexSimulation(
                copy.deepcopy(start.network), start.types, dt=dt, kt=KT, p0=P0, gamma0=GAMMA0,
                t1_length=0.01, seed=100 + seed, dynamics="brownian",
            )  # fmt: skip
            b.run(int(200 / dt))
            stride = int(round(1.0 / dt))
            row.append(_mean_energy(b, int(T_SAMPLE), stride))
        bd.append(row)
    bd = np.array(bd)  # (seeds, dts)
    design = np.vstack([np.ones(len(DTS)), DTS]).T
    zero = np.linalg.lstsq(design, bd.T, rcond=None)[0][0]  # dt -> 0, per seed
    diff = zero - np.array(hmc)
    err = diff.std(ddof=1) / math.sqrt(diff.size)
    biased = bd[:, 0] - np.array(hmc)
    print(f"HMC {np.mean(hmc):.5f}; BD {bd.mean(0)} -> 0: {zero.mean():.5f}; "
          f"difference {diff.mean():.5f} +- {err:.5f}")  # fmt: skip
    assert abs(diff.mean()) < 3.0 * err
    # Brownian dynamics at dt = 0.01 is measurably off: the comparison has the power to see
    assert biased.mean() > 4.0 * biased.std(ddof=1) / math.sqrt(biased.size)

"""The vertex model's HMC (reversible T1s) samples what Brownian dynamics samples as dt -> 0.

HMC with reversible T1 moves samples exp(-E/kT) over networks (docs/vertex.md).  Brownian
dynamics with the paper's T1 rule (an edge shorter than 0.01 becomes one of 0.015) is not
a reversible chain, and is biased at any finite dt; as dt -> 0 and with a small threshold
its steady state should be the same ensemble.  Measured on a small sheet (N = 36,
kT = 0.02, p0 = 3.9, gamma0 = 0.1) from 8 networks equilibrated by HMC: <E>/N, the
variance of the cell areas and the interface modes <|h_1|^2>, <|h_2|^2> (the tool's own
extraction and FFT on the sampled networks) of HMC against Brownian dynamics at dt = 0.01,
0.005 and 0.0025 extrapolated linearly to 0, seed by seed (paired; the error is the spread
over the seeds).  Measured when written (HMC; BD -> 0; difference in standard errors):
E/N 0.05635, 0.05658, 1.4; var A 0.004466, 0.004446, -1.4; |h_1|^2 0.0267, 0.0306, 2.1;
|h_2|^2 0.00921, 0.01005, 1.4.  BD at dt = 0.01 is 0.05749 in E/N, 2% (6 sigma) high.
About 2.5 minutes on one core.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from interfacelab.analysis.spectrum import compute_spectrum
from interfacelab.extract.snapshots import extract_vertex_frames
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


class _Samples:
    """Per-sample E/N and variance of the cell areas, and the frames for the interface modes."""

    def __init__(self):
        self.energy, self.area_var, self.frames = [], [], []

    def take(self, sim, keep_frame):
        self.energy.append(sim.energy / sim.n_cells)
        self.area_var.append(float(np.var(sim.model.areas)))
        if keep_frame:
            net = sim.network
            self.frames.append(
                (net.vertices.copy(), net.cell_vertices.copy(), net.cell_counts.copy())
            )

    def modes(self, types, box):
        """<|h_1|^2>, <|h_2|^2> over the kept frames, by the tool's own extraction and FFT."""
        width = max(f[1].shape[1] for f in self.frames)
        cv = np.full((len(self.frames), self.frames[0][1].shape[0], width), -1, dtype=np.int64)
        for i, f in enumerate(self.frames):
            cv[i, :, : f[1].shape[1]] = f[1]
        ifc, _ = extract_vertex_frames(
            np.stack([f[0] for f in self.frames]), cv, np.stack([f[2] for f in self.frames]),
            types, box, np.arange(len(self.frames), dtype=np.float64), width=False,
        )  # fmt: skip
        spec = compute_spectrum(ifc.points, ifc.offsets, ifc.period)
        return spec.hk2[:, :2].mean(axis=0)

    def means(self, types, box):
        """(E/N, var A, |h_1|^2, |h_2|^2), each the mean over this run."""
        return np.array([np.mean(self.energy), np.mean(self.area_var), *self.modes(types, box)])


def _sample(sim, n_samples, stride, frame_every):
    out = _Samples()
    for i in range(n_samples):
        sim.run(stride)
        out.take(sim, i % frame_every == 0)
    return out.means(sim.types, sim.network.box)


def _paired(name, zero, hmc):
    diff = zero - hmc
    err = diff.std(ddof=1) / math.sqrt(diff.size)
    print(f"{name}: HMC {hmc.mean():.5g}; BD -> 0: {zero.mean():.5g}; "
          f"difference {diff.mean():.3g} +- {err:.3g} ({diff.mean() / err:.2f} sigma)")  # fmt: skip
    return diff.mean(), err


def test_vertex_hmc_equals_brownian_extrapolated_to_zero_step():
    hmc, bd = [], []
    for seed in range(8):
        start = _hmc_start(seed)
        sim = copy.deepcopy(start)
        sim.t1_length = 0.1
        hmc.append(_sample(sim, 600, 5 * sim.hmc_length, 1))
        row = []
        for dt in DTS:
            b = VertexSimulation(
                copy.deepcopy(start.network), start.types, dt=dt, kt=KT, p0=P0, gamma0=GAMMA0,
                t1_length=0.01, seed=100 + seed, dynamics="brownian",
            )  # fmt: skip
            b.run(int(200 / dt))
            stride = int(round(1.0 / dt))
            row.append(_sample(b, int(T_SAMPLE), stride, 5))
        bd.append(row)
    bd = np.array(bd)  # (seeds, dts, observables)
    hmc = np.array(hmc)  # (seeds, observables)
    design = np.vstack([np.ones(len(DTS)), DTS]).T
    for k, name in enumerate(("E/N", "var A", "|h_1|^2", "|h_2|^2")):
        zero = np.linalg.lstsq(design, bd[:, :, k].T, rcond=None)[0][0]  # dt -> 0, per seed
        print(f"{name}: BD at dt = {DTS}: {bd[:, :, k].mean(0)}")
        diff, err = _paired(name, zero, hmc[:, k])
        assert abs(diff) < 3.0 * err, name
    # Brownian dynamics at dt = 0.01 is measurably off: the comparison has the power to see
    biased = bd[:, 0, 0] - hmc[:, 0]
    assert biased.mean() > 4.0 * biased.std(ddof=1) / math.sqrt(biased.size)

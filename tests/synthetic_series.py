"""Synthetic interface time series with known dynamics, for the correlation, equilibration
and approach-to-equilibrium tests.

Each Fourier mode of a periodic interface of length L is a complex Ornstein-Uhlenbeck
process with the capillary-wave variance ``<|h_k|^2> = B / (L q^2)`` (B = kT/gamma) and a
relaxation time ``tau_k = tau1 (q_1 / q_k)^p`` (p = 2: Brownian, overdamped; p = 1: a
momentum-conserving liquid).  Started from the stationary law, or flat (``h = 0``), when
the spectrum grows as ``B/(L q^2) (1 - exp(-2 t / tau_k))`` (the paper's Fig. 4a).
"""

from __future__ import annotations

import numpy as np


def ou_modes(n_modes, n_frames, dt, *, length, b, tau1, power=2.0, start="stationary", seed=0):
    """(n_frames, n_modes) complex h_k(t) and the (n_modes,) q, variance and tau."""
    rng = np.random.default_rng(seed)
    k = np.arange(1, n_modes + 1)
    q = 2 * np.pi * k / length
    var = b / (length * q**2)
    tau = tau1 * (q[0] / q) ** power
    decay = np.exp(-dt / tau)
    kick = np.sqrt(var * (1 - decay**2) / 2)
    h = np.empty((n_frames, n_modes), dtype=np.complex128)
    if start == "stationary":
        cur = np.sqrt(var / 2) * (rng.standard_normal(n_modes) + 1j * rng.standard_normal(n_modes))
    else:
        cur = np.zeros(n_modes, dtype=np.complex128)
    for i in range(n_frames):
        h[i] = cur
        noise = rng.standard_normal(n_modes) + 1j * rng.standard_normal(n_modes)
        cur = cur * decay + kick * noise
    return h, q, var, tau


def interface_rows(h, length, n_points, *, dt, x0=0.0, interface=0, t0=0.0):
    """Rows (frame, interface, time, y, x) of the interfaces h(y) = sum_k 2 Re(h_k e^{iqy})."""
    n_frames, n_modes = h.shape
    y = np.arange(n_points) * length / n_points
    q = 2 * np.pi * np.arange(1, n_modes + 1) / length
    x = x0 + 2 * np.real(h @ np.exp(1j * np.outer(q, y)))
    rows = []
    for f in range(n_frames):
        t = t0 + f * dt
        rows.extend((f, interface, t, float(yy), float(xx)) for yy, xx in zip(y, x[f], strict=True))
    return rows


def write_series_csv(path, rows) -> None:
    lines = ["frame,interface,time,y,x"]
    lines += [f"{f},{i},{t!r},{y!r},{x!r}" for f, i, t, y, x in rows]
    path.write_text("\n".join(lines) + "\n")

"""Pre-roughened starts of the two-population strips (``--initial-roughness A0``).

The cell models start from two strips of width L/2 (:func:`~interfacelab.models.
voronoi_dynamics.strip_types`: type 0 for x < L/2), whose two interfaces, at x = L/2 and
at x = 0 == L (periodic), are flat up to the cell-scale scatter of the random cell
centres.  Equilibrium is then approached from below only.  With ``A0 > 0`` each
interface instead carries capillary waves drawn from A0 times the spectrum of bare
capillary-wave theory at the run's gamma0 and kT (paper eq. 4, in the normalisation of
:mod:`interfacelab.analysis.spectrum`, ``|h_k|^2 = |FFT(h)_k / n|^2``)::

    <|h_k|^2> = A0 kT / (gamma0 L q_k^2),   q_k = 2 pi k / L,   k = 1 .. K,

so that a start with A0 above the sharpening factor A of the run approaches equilibrium
from above, and ``fit cwt`` on the initial frame of a long run gives A ~ A0 (the
low modes; the cell-scale scatter adds to every mode).  Modes run up to the cell scale,
``q_K <= pi`` (``K = floor(L / 2)``).

Each interface is

    h(y) = sum_k sqrt(2 S_k) (a_k cos(q_k y) - b_k sin(q_k y)),   S_k = <|h_k|^2>,

with ``a_k, b_k`` independent standard normals, so its complex Fourier amplitude
``c_k = sqrt(S_k / 2) (a_k + i b_k)`` has ``<|c_k|^2> = S_k`` and a uniform phase.  The
normals come from their own stream, ``numpy.random.default_rng(numpy.random.
SeedSequence([seed, INTERFACE_STREAM]))``, drawn as one ``(2, 2, K)`` array (interface:
the middle one at L/2, then the edge one at 0; coefficient: ``a``, then ``b``; mode k),
independent of the positions' stream ``default_rng(seed)``.

A cell is of type 0 when its centre lies between the edge interface and the middle one,
``h_edge(y) <= x < L/2 + h_mid(y)`` (modulo L), and of type 1 otherwise: with A0 = 0 these
are exactly today's flat strips.

This module is pure numpy; it raises :class:`~interfacelab.errors.InputError` for starts it
cannot build.
"""

from __future__ import annotations

import math

import numpy as np

from interfacelab.errors import InputError

__all__ = [
    "INTERFACE_STREAM",
    "InitialInterfaces",
    "capillary_interfaces",
    "cwt_mode_variance",
    "rough_strip_types",
]

#: Second word of the seed sequence of the interfaces' normals: ``SeedSequence([seed, this])``.
INTERFACE_STREAM = 0x494E4954  # "INIT"
#: Narrowest strip (in cell spacings) a roughened start may leave anywhere.
MIN_STRIP_WIDTH = 1.0


def cwt_mode_variance(box: float, a0: float, kt: float, gamma0: float) -> tuple:
    """The modes and their variance in bare capillary-wave theory times ``a0``.

    Parameters
    ----------
    box : float
        Period L of the interfaces (the box side sqrt(N)) [cell].
    a0 : float
        Amplitude A0 relative to capillary-wave theory (>= 0, dimensionless).
    kt, gamma0 : float
        Temperature [energy] and line tension [energy / cell], both > 0.

    Returns
    -------
    q : (K,) ndarray of float64
        ``q_k = 2 pi k / L``, ``k = 1 .. floor(L / 2)`` (so ``q_K <= pi``) [1 / cell].
    variance : (K,) ndarray of float64
        ``<|h_k|^2> = A0 kT / (gamma0 L q_k^2)`` (paper eq. 4) [cell^2].
    """
    box = float(box)
    k = np.arange(1, int(math.floor(box / 2.0 + 1e-9)) + 1, dtype=np.float64)
    q = 2.0 * np.pi * k / box
    return q, float(a0) * float(kt) / (float(gamma0) * box * q * q)


class InitialInterfaces:
    """The two drawn interfaces of a roughened start.

    Attributes
    ----------
    box : float
        Period L [cell].
    q : (K,) ndarray of float64
        Wavevectors of the modes [1 / cell].
    coefficients : (2, 2, K) ndarray of float64
        ``sqrt(2 S_k) a_k`` and ``sqrt(2 S_k) b_k`` of the middle (index 0) and the edge
        (index 1) interface [cell].
    """

    def __init__(self, box: float, q: np.ndarray, coefficients: np.ndarray):
        self.box = float(box)
        self.q = np.asarray(q, dtype=np.float64)
        self.coefficients = np.asarray(coefficients, dtype=np.float64)

    def heights(self, y) -> np.ndarray:
        """``(2, M)`` displacements ``h_mid(y)``, ``h_edge(y)`` at heights ``y`` (M,) [cell]."""
        y = np.asarray(y, dtype=np.float64)
        phase = np.outer(self.q, y)  # (K, M)
        cos, sin = np.cos(phase), np.sin(phase)
        a, b = self.coefficients[:, 0, :], self.coefficients[:, 1, :]
        return a @ cos - b @ sin

    def fourier_amplitudes(self) -> np.ndarray:
        """``(2, K)`` complex ``c_k = FFT(h)_k / n`` of the two interfaces (one-sided)."""
        a, b = self.coefficients[:, 0, :], self.coefficients[:, 1, :]
        return 0.5 * (a + 1j * b)


def capillary_interfaces(
    box: float, a0: float, kt: float, gamma0: float, seed: int
) -> InitialInterfaces:
    """Draw the two interfaces of a start at amplitude ``a0`` (module docstring).

    Parameters
    ----------
    box : float
        Period L [cell].
    a0 : float
        A0 >= 0; 0 gives flat interfaces (all coefficients 0, no draw).
    kt, gamma0 : float
        Temperature and line tension; both must be > 0 when ``a0 > 0``.
    seed : int
        The run's ``--seed``; the stream is ``SeedSequence([seed, INTERFACE_STREAM])``.

    Raises
    ------
    InputError
        ``a0 > 0`` with ``gamma0 = 0`` or ``kt = 0`` (no capillary-wave amplitude), naming
        ``--initial-roughness``.
    """
    a0 = float(a0)
    if a0 > 0 and not (float(gamma0) > 0 and float(kt) > 0):
        raise InputError(
            f"--initial-roughness {a0:g} needs --gamma0 > 0 and --kt > 0 (the capillary-wave "
            f"amplitude kT/gamma0 is undefined or 0 at gamma0 = {float(gamma0):g}, "
            f"kT = {float(kt):g}); use --initial-roughness 0",
            option="initial_roughness",
        )
    if a0 == 0:
        q = cwt_mode_variance(box, 0.0, 1.0, 1.0)[0]
        return InitialInterfaces(box, q, np.zeros((2, 2, q.size)))
    q, variance = cwt_mode_variance(box, a0, kt, gamma0)
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), INTERFACE_STREAM]))
    normals = rng.standard_normal((2, 2, q.size))
    return InitialInterfaces(box, q, np.sqrt(2.0 * variance) * normals)


def rough_strip_types(
    positions: np.ndarray, box: float, interfaces: InitialInterfaces
) -> np.ndarray:
    """Cell types of the two strips bounded by ``interfaces``.

    Parameters
    ----------
    positions : (N, 2) ndarray of float64
        Cell centres ``(x, y)`` in ``[0, box)^2`` [cell].
    box : float
        Box side L [cell].
    interfaces : InitialInterfaces
        From :func:`capillary_interfaces`.

    Returns
    -------
    (N,) ndarray of int64
        0 where ``h_edge(y) <= x < L/2 + h_mid(y)`` (modulo L), else 1; with flat
        interfaces identical to ``strip_types`` (type 1 for x >= L/2).

    Raises
    ------
    InputError
        The interfaces come closer than :data:`MIN_STRIP_WIDTH` somewhere (a strip would
        pinch off), naming ``--initial-roughness``.
    """
    p = np.asarray(positions, dtype=np.float64)
    box = float(box)
    if not np.any(interfaces.coefficients):
        return (p[:, 0] >= 0.5 * box).astype(np.int64)
    grid = np.linspace(0.0, box, 8 * max(int(math.ceil(box)), 1), endpoint=False)
    hg = interfaces.heights(grid)
    width = 0.5 * box + hg[0] - hg[1]  # the type-0 strip's width along x
    narrowest = min(float(width.min()), float(box - width.max()))
    if narrowest < MIN_STRIP_WIDTH:
        raise InputError(
            f"--initial-roughness: the drawn interfaces leave a strip {narrowest:.3g} cells "
            f"wide (at least {MIN_STRIP_WIDTH:g} needed in a box of side {box:.4g}); use a "
            "smaller --initial-roughness, a larger --gamma0 or --length, or a smaller --kt",
            option="initial_roughness",
        )
    h = interfaces.heights(p[:, 1])
    u = np.mod(p[:, 0] - h[1], box)
    return (u >= 0.5 * box + h[0] - h[1]).astype(np.int64)

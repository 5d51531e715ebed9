"""Result objects of the public API (:mod:`interfacelab.api`).

Every step returns one of these: the typed values of its output (interfaces, spectrum,
snapshots, fitted numbers) as attributes, and :meth:`Result.to_dict`, the dictionary that
the step's command prints with ``--json``.  A result can be passed to the next step
whether or not it was written to a file (``path`` is None when it was not).
"""

from __future__ import annotations

import copy
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from interfacelab.data import InterfaceData
from interfacelab.io.hdf5 import FileMeta, SpectrumData
from interfacelab.io.trajectory import Snapshots

__all__ = [
    "BridgeFit",
    "CWTFit",
    "Interfaces",
    "Result",
    "SharpeningFit",
    "Simulation",
    "Spectrum",
    "XiFit",
]


@dataclass(frozen=True, repr=False)
class Result:
    """What one step of the API returned.

    Attributes
    ----------
    path : pathlib.Path or None
        The file the step wrote (``output=``), or None when it kept its output in memory.
    summary : dict
        The command's ``--json`` dictionary (plain JSON values); see :meth:`to_dict`.

    Any key of ``summary`` also reads as an attribute (``fit.n_modes``,
    ``spectrum.tau_int``), as the plain JSON value; the typed attributes of each subclass
    (numpy arrays, tuples) take precedence.
    """

    path: Path | None
    summary: dict
    _image: bytes | None = field(default=None, compare=False)

    def to_dict(self) -> dict:
        """The command's ``--json`` output for the same inputs and options (a deep copy).

        Keys that name files (``output``, ``input``, ``plot``) hold the paths given, or
        None for what was kept in memory.
        """
        return copy.deepcopy(self.summary)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self.__dict__["summary"][name]
        except KeyError:
            raise AttributeError(f"{type(self).__name__} has no attribute {name!r}") from None

    def __dir__(self):
        return sorted({*super().__dir__(), *self.summary})

    def _where(self) -> str:
        return str(self.path) if self.path is not None else "in memory"

    def _details(self) -> str:
        return ""

    def __repr__(self) -> str:
        inner = self._details()
        return f"<{type(self).__name__} {inner + ', ' if inner else ''}{self._where()}>"

    def file_image(self) -> bytes | None:
        """The bytes of the file this result stands for, when it was kept in memory."""
        return self._image


def _pair(value) -> tuple[float, float] | None:
    if value is None:
        return None
    lo, hi = value
    return (np.nan if lo is None else float(lo), np.nan if hi is None else float(hi))


def _num(value) -> float:
    return np.nan if value is None else float(value)


@dataclass(frozen=True, repr=False)
class Simulation(Result):
    """A Voronoi or vertex run (``simulate voronoi``, ``simulate vertex``).

    Attributes
    ----------
    snapshots : interfacelab.io.trajectory.Snapshots
        Its frames: ``positions`` (F, N, 2) cell centres (Voronoi) or (F, V, 2) vertices
        (vertex model), in cell lengths; ``types`` (N,); ``box`` (the side, cell lengths);
        ``series["time"]`` (F,) in units of tau; ``parameters``.
    """

    snapshots: Snapshots | None = None

    @property
    def model(self) -> str:
        """``"voronoi"`` or ``"vertex"``."""
        return self.snapshots.model

    @property
    def positions(self) -> np.ndarray:
        """(F, N, 2) cell centres, or (F, V, 2) vertices, in cell lengths."""
        return self.snapshots.positions

    @property
    def time(self) -> np.ndarray:
        """(F,) times of the frames, in tau."""
        return self.snapshots.series["time"]

    @property
    def parameters(self) -> dict:
        """The run's parameters, as stored in ``/parameters``."""
        return self.snapshots.parameters

    def _details(self) -> str:
        s = self.snapshots
        return f"{s.model}, {s.positions.shape[0]} frames, box {s.box:.4g}"


@dataclass(frozen=True, repr=False)
class Interfaces(Result):
    """Interfaces (``extract``, ``simulate bridge``).

    Attributes
    ----------
    data : interfacelab.data.InterfaceData
        The polylines: ``points`` (P, 2) as (y, x) in ``data.units``, ``offsets``,
        ``frame``, ``interface``, ``period`` (NaN: open), ``time`` per frame.
    meta : interfacelab.io.hdf5.FileMeta
        Provenance and ``parameters`` (kT, gamma0, ... when recorded).
    """

    data: InterfaceData | None = None
    meta: FileMeta | None = None

    @property
    def parameters(self) -> dict:
        """The ``/parameters`` of the file (kT, gamma0, the model's parameters)."""
        return self.meta.parameters

    def _details(self) -> str:
        d = self.data
        return f"{d.n_frames} frames, {d.n_polylines} interfaces, {d.n_points} points in {d.units}"


@dataclass(frozen=True, repr=False)
class Spectrum(Result):
    """An interfacial spectrum (``spectrum``).

    Attributes
    ----------
    spectrum : interfacelab.io.hdf5.SpectrumData
        Everything the spectrum file holds: per-row ``hk2`` (R, K), ``w2``, the mean
        ``hk2_mean`` (K,) and its error, ``attrs``, optional ``extra`` datasets.
    meta : interfacelab.io.hdf5.FileMeta
        Provenance and ``parameters``.
    """

    spectrum: SpectrumData | None = None
    meta: FileMeta | None = None

    @property
    def q(self) -> np.ndarray:
        """(K,) wavenumbers 2 pi k / L, k = 1..n//2, in 1/``units``."""
        return self.spectrum.q

    @property
    def hk2(self) -> np.ndarray:
        """(K,) mean ``<|h_k|^2>`` over frames and interfaces, in ``units``^2."""
        return self.spectrum.hk2_mean

    @property
    def hk2_err(self) -> np.ndarray:
        """(K,) standard error of :attr:`hk2` (correlation-aware when the run has a time axis)."""
        return self.spectrum.hk2_err

    @property
    def length(self) -> float:
        """The span L of the sampled interfaces, in ``units``."""
        return self.spectrum.length

    @property
    def units(self) -> str:
        """The length unit (``cell``, ``px``, ``um``)."""
        return str(self.spectrum.attrs.get("units", ""))

    @property
    def parameters(self) -> dict:
        """The ``/parameters`` of the file (kT, gamma0, ... when recorded)."""
        return self.meta.parameters

    def _details(self) -> str:
        u = f" {self.units}" if self.units else ""
        return f"{self.q.size} modes, L = {self.length:.5g}{u}"


@dataclass(frozen=True, repr=False)
class CWTFit(Result):
    """A capillary-wave fit (``fit cwt``): ``L <|h_k|^2> = (kT/gamma_eff) / q^2``.

    Every key of the command's JSON reads as an attribute; these are typed.
    """

    @property
    def kt_over_gamma_eff(self) -> float:
        """kT/gamma_eff, in ``units`` (NaN when not fitted)."""
        return _num(self.summary.get("kt_over_gamma_eff"))

    @property
    def kt_over_gamma_eff_ci(self) -> tuple[float, float] | None:
        """Its 95 % confidence interval."""
        return _pair(self.summary.get("kt_over_gamma_eff_ci"))

    @property
    def A(self) -> float:  # noqa: N802 (the paper's name)
        """A = gamma0/gamma_eff (NaN without kT and gamma0)."""
        return _num(self.summary.get("A"))

    @property
    def A_ci(self) -> tuple[float, float] | None:  # noqa: N802
        """Its 95 % confidence interval (None without kT and gamma0)."""
        return _pair(self.summary.get("A_ci"))

    @property
    def q_range(self) -> tuple[float, float] | None:
        """The fitted window (q_min, q_max), in 1/``units``."""
        return _pair(self.summary.get("q_range"))

    @property
    def bracket(self) -> dict | None:
        """The bracket verdict against ``bracket=`` (``fit cwt --bracket``), else None."""
        return self.summary.get("bracket")

    def model(self, q) -> np.ndarray:
        """The fitted ``<|h_k|^2> = (kT/gamma_eff) / (L q^2)`` at ``q`` (1/``units``).

        Needs the fit of one spectrum (``length`` known); a joint fit has no single L.
        """
        length = self.summary.get("length")
        if length is None:
            raise ValueError("a joint fit has no single length L; rescale the spectra instead")
        q = np.asarray(q, dtype=np.float64)
        return self.kt_over_gamma_eff / (float(length) * q * q)

    def _details(self) -> str:
        if self.summary.get("A") is not None:
            lo, hi = self.A_ci
            return f"A = {self.A:.4g} [{lo:.4g}, {hi:.4g}], {self.summary.get('n_modes')} modes"
        ci = self.kt_over_gamma_eff_ci or (np.nan, np.nan)
        return (
            f"kT/gamma_eff = {self.kt_over_gamma_eff:.4g} [{ci[0]:.4g}, {ci[1]:.4g}], "
            f"{self.summary.get('n_modes')} modes"
        )

    def _where(self) -> str:
        return str(self.summary.get("input") or "in memory")


@dataclass(frozen=True, repr=False)
class BridgeFit(Result):
    """gamma_eff of Brownian bridges (``fit bridge``); the JSON keys read as attributes."""

    @property
    def gamma_eff(self) -> float:
        """gamma_eff = kT L / (3 <Var>), energy per length."""
        return _num(self.summary.get("gamma_eff"))

    @property
    def gamma_eff_ci(self) -> tuple[float, float] | None:
        """Its 95 % confidence interval."""
        return _pair(self.summary.get("gamma_eff_ci"))

    def _details(self) -> str:
        return f"gamma_eff = {self.gamma_eff:.4g}, {self.summary.get('n_samples')} bridges"

    def _where(self) -> str:
        return str(self.summary.get("input") or "in memory")


@dataclass(frozen=True, repr=False)
class XiFit(Result):
    """The approach to equilibrium (``fit xi``): xi per time window, ``xi = B t^alpha``."""

    @property
    def time(self) -> np.ndarray:
        """(W,) mid times of the windows, in ``time_units``."""
        return np.array([w["time"] for w in self.summary["windows"]], dtype=np.float64)

    @property
    def xi(self) -> np.ndarray:
        """(W,) the correlation length of each window (NaN where not fitted), in ``units``."""
        return np.array([_num(w.get("xi")) for w in self.summary["windows"]])

    @property
    def alpha(self) -> float:
        """The exponent of ``xi = B t^alpha`` (NaN when not fitted)."""
        return _num(self.summary.get("alpha"))

    @property
    def alpha_ci(self) -> tuple[float, float] | None:
        """Its 95 % confidence interval."""
        return _pair(self.summary.get("alpha_ci"))

    def _details(self) -> str:
        return f"{len(self.summary['windows'])} windows, alpha = {self.alpha:.4g}"

    def _where(self) -> str:
        return str(self.summary.get("input") or "in memory")


@dataclass(frozen=True, repr=False)
class SharpeningFit(Result):
    """The sharpening factor against gamma0/kT (``fit sharpening``): ``A = 1/(B1^2 x + B2)``."""

    @property
    def B1(self) -> float:  # noqa: N802 (the paper's name)
        """B1 (NaN when not fitted)."""
        return _num(self.summary.get("B1"))

    @property
    def B2(self) -> float:  # noqa: N802
        """B2 (NaN when not fitted)."""
        return _num(self.summary.get("B2"))

    def _details(self) -> str:
        return f"B1 = {self.B1:.4g}, B2 = {self.B2:.4g}, {len(self.summary['files'])} spectra"

    def _where(self) -> str:
        return "fit sharpening"


def as_path(value) -> Path | None:
    """``value`` as a Path when it names a file (str or os.PathLike), else None."""
    return Path(value) if isinstance(value, (str, os.PathLike)) else None

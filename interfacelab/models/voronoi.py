"""Voronoi model: energy and forces of cell centres in a periodic box.

Paper eq. 1, the energy of a confluent sheet whose cell shapes are the periodic Voronoi
tessellation of the cell centres r_i:

    E = sum_i [kA (a_i - a0)^2 + (p_i - p0)^2] + gamma0 sum_{heterotypic edges} l_ij,

each heterotypic Voronoi edge counted once (cellGPU's energy convention, no factor 1/2).
Forces are -grad E (``tension_convention="single"``), or -grad[E_quad + 2 gamma0 L_het]
(``"cellgpu"``), which is what cellGPU's Voronoi model applies (docs/voronoi.md,
"Energy and the two tension conventions").  The energy is reported both ways.

Two entry points:

:func:`evaluate`
    One configuration, validated, with a fresh periodic Delaunay triangulation; returns a
    frozen :class:`VoronoiEvaluation`.
:class:`VoronoiForces`
    Preallocated work arrays for the time stepper: ``compute(positions, triangles,
    tri_nbr)`` on a maintained triangulation, no allocation per call.

The kernels (:mod:`interfacelab.models._voronoi_kernels`) work per Delaunay triangle, in
:data:`N_CHUNKS` fixed chunks that gather per cell in a fixed order, so results are
identical bit for bit with any number of Numba threads, parallel or serial.  Their
geometry uses the edge-midpoint (cotangent) decomposition of each Voronoi cell, and takes
Voronoi-edge directions from the Delaunay edges: at a four-fold vertex, where two
circumcentres coincide, nothing is divided by a vanishing length.  For a
triangulation that is not Delaunay, an edge's length is the signed s_t + s_u (negative
where the circumcircle test fails), the smooth continuation of the Voronoi energy.

References
----------
D. Bi, X. Yang, M. C. Marchetti, M. L. Manning, "Motility-driven glass and jamming
transitions in biological tissues", Phys. Rev. X 6, 021011 (2016),
doi:10.1103/PhysRevX.6.021011 (appendix: forces through the circumcentre Jacobian).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from interfacelab.errors import InputError, InterfacelabError
from interfacelab.models import _voronoi_kernels as _k
from interfacelab.models.cells import check_cell_types
from interfacelab.parameters import TENSION_CONVENTIONS, VORONOI
from interfacelab.validation import require_positive

__all__ = [
    "N_CHUNKS",
    "PARALLEL_MIN_CELLS",
    "TENSION_CONVENTIONS",
    "VoronoiEvaluation",
    "VoronoiForces",
    "evaluate",
]

#: Number of chunks the triangles and cells are split into for the parallel kernels.
#: Results depend on it (summation order) but not on the number of Numba threads; at most
#: this many threads are used.
N_CHUNKS = 4

#: Below this many cells :class:`VoronoiForces` runs its kernels serially by default: the
#: parallel regions cost more than they save, and stall when the cores are oversubscribed.
PARALLEL_MIN_CELLS = 1000


@dataclass(frozen=True)
class VoronoiEvaluation:
    """Energy, forces and cell shapes of one Voronoi configuration.

    Attributes
    ----------
    energy : float
        E_single = E_quad + gamma0 L_het (paper eq. 1, each heterotypic edge once).
    energy_quad : float
        E_quad = sum_i kA (a_i - a0)^2 + (p_i - p0)^2.
    line_length : float
        L_het, total length of heterotypic Voronoi edges, each edge once.
    energy_double : float
        E_quad + 2 gamma0 L_het, the energy whose gradient cellGPU's Voronoi forces are.
    forces : (N, 2) ndarray of float64
        -grad E_single (``"single"``) or -grad E_double (``"cellgpu"``).
    areas, perimeters : (N,) ndarray of float64
        Voronoi cell areas a_i and perimeters p_i.
    tension_convention : str
        ``"single"`` or ``"cellgpu"``, the convention of ``forces``.
    """

    energy: float
    energy_quad: float
    line_length: float
    energy_double: float
    forces: np.ndarray
    areas: np.ndarray
    perimeters: np.ndarray
    tension_convention: str


# ---------------------------------------------------------------------------- validation


def _check_parameters(box, ka, a0, p0, gamma0, tension_convention):
    box = require_positive("box", box)
    ka, a0, p0, gamma0, tension_convention = (
        VORONOI[name].check(value)
        for name, value in (
            ("ka", ka),
            ("a0", a0),
            ("p0", p0),
            ("gamma0", gamma0),
            ("tension_convention", tension_convention),
        )
    )
    return box, ka, a0, p0, gamma0, tension_convention


def _check_positions(positions) -> np.ndarray:
    try:
        arr = np.asarray(positions, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(
            "`positions` must be an (N, 2) array of numbers", option="positions"
        ) from None
    if arr.ndim != 2:
        raise InputError(
            f"`positions` must be a 2-D (N, 2) array; got {arr.ndim} dimensions",
            option="positions",
        )
    if arr.shape[1] != 2:
        raise InputError(f"`positions` must have shape (N, 2); got {arr.shape}", option="positions")
    if not np.isfinite(arr).all():
        raise InputError("`positions` must be finite; got NaN or inf", option="positions")
    return arr


def _wrap_positions(arr: np.ndarray, box: float) -> np.ndarray:
    wrapped = np.mod(arr, box)
    wrapped[wrapped >= box] = 0.0  # -tiny % box rounds to box
    return np.ascontiguousarray(wrapped)


# ---------------------------------------------------------------------------- public API


class VoronoiForces:
    """Preallocated work arrays for the Voronoi energy and forces of N cells.

    Parameters
    ----------
    n_cells : int
        Number of cells N (the triangulation has T = 2 N triangles).
    types : (N,) array of int
        Cell types; an edge is heterotypic when the types of its two cells differ.
    box : float
        Side of the periodic square box.
    ka, a0, p0, gamma0 : float, optional
        Parameters of paper eq. 1 (area stiffness, preferred area, preferred perimeter,
        line tension per unit heterotypic length).
    tension_convention : {"single", "cellgpu"}, optional
        Forces from gamma0 (``"single"``) or 2 gamma0 (``"cellgpu"``) per unit length.
    parallel : bool, optional
        Run the kernels on Numba's threads (``prange`` over :data:`N_CHUNKS` chunks), or in
        one thread.  Default: parallel from :data:`PARALLEL_MIN_CELLS` cells on.  Results
        are the same bit for bit either way and with any number of threads.

    Attributes
    ----------
    forces : (N, 2) ndarray of float64
        Forces on the cells after :meth:`compute`.
    areas, perimeters : (N,) ndarray of float64
        Voronoi cell areas and perimeters after :meth:`compute`.
    circumcentres : (2N, 2) ndarray of float64
        Voronoi vertex of each triangle relative to its corner 0 (minimum image); the
        absolute, wrapped positions are :meth:`voronoi_vertices`.
    edge_half_lengths : (2N, 3) ndarray of float64
        s_tj, signed distance from the midpoint of the Delaunay edge opposite corner j to
        the circumcentre of t; the Voronoi edge dual to it has length s_tj + s_uj'.
    n_degenerate : int
        Number of degenerate (collinear, coincident or inverted) triangles met by the last
        :meth:`compute`; forces are meaningless where it is > 0.
    gamma_force : float
        Tension per unit heterotypic length that the forces use (gamma0 or 2 gamma0).

    Notes
    -----
    :meth:`compute` does not check its inputs: ``positions`` must be (N, 2) float64
    C-contiguous in [0, box) (any displacement below 1.5 box is taken by minimum image),
    ``triangles`` and ``tri_nbr`` (2N, 3) int64 C-contiguous, in the storage convention of
    :mod:`interfacelab.models.triangulation`.
    """

    def __init__(
        self,
        n_cells: int,
        types,
        box: float,
        *,
        ka: float = 1.0,
        a0: float = 1.0,
        p0: float = 4.0,
        gamma0: float = 0.0,
        tension_convention: str = "single",
        parallel: bool | None = None,
    ):
        if isinstance(n_cells, bool) or not isinstance(n_cells, int | np.integer) or n_cells < 3:
            raise InputError(
                f"`n_cells` must be an integer >= 3; got {n_cells!r}", option="n_cells"
            )
        n = int(n_cells)
        box, ka, a0, p0, gamma0, tension_convention = _check_parameters(
            box, ka, a0, p0, gamma0, tension_convention
        )
        self.n_cells = n
        self.types = check_cell_types(types, n).copy()
        self.box = box
        self.ka = ka
        self.a0 = a0
        self.p0 = p0
        self.gamma0 = gamma0
        self.tension_convention = tension_convention
        self.gamma_force = 2.0 * gamma0 if tension_convention == "cellgpu" else gamma0
        self.parallel = bool(n >= PARALLEL_MIN_CELLS if parallel is None else parallel)
        t = 2 * n
        c = N_CHUNKS
        self._geom = np.zeros((t, _k.N_GEOM))
        self.circumcentres = self._geom[:, _k.G_CX : _k.G_CY + 1]
        self._elen = np.zeros((t, 3))
        self.edge_half_lengths = np.zeros((t, 3))
        self._part_cell = np.zeros((c, n, 2))
        self._part_tri = np.zeros((c, 2))
        self._part_energy = np.zeros(c)
        self._coef = np.zeros((n, 2))
        self._part_force = np.zeros((c, n, 2))
        self.forces = np.zeros((n, 2))
        self.areas = np.zeros(n)
        self.perimeters = np.zeros(n)
        self._scalars = np.zeros(3)
        self._triangles: np.ndarray | None = None
        self.n_degenerate = 0

    def compute(
        self, positions: np.ndarray, triangles: np.ndarray, tri_nbr: np.ndarray
    ) -> tuple[float, float]:
        """Fill :attr:`forces`, :attr:`areas` and :attr:`perimeters`.

        Parameters
        ----------
        positions : (N, 2) ndarray of float64
            Cell centres in [0, box).
        triangles, tri_nbr : (2N, 3) ndarray of int64
            Counter-clockwise Delaunay triangles and their neighbours opposite each corner.

        Returns
        -------
        energy_quad : float
            sum_i kA (a_i - a0)^2 + (p_i - p0)^2.
        line_length : float
            L_het, heterotypic Voronoi edge length, each edge once.  The energy of paper
            eq. 1 is ``energy_quad + gamma0 * line_length``.

        Notes
        -----
        Also sets :attr:`n_degenerate`; with degenerate triangles the results are inf, nan
        or meaningless (the caller decides: rebuild the triangulation, or stop).
        """
        s = self._scalars
        _k._voronoi_compute(
            self.parallel,
            positions,
            self.box,
            triangles,
            tri_nbr,
            self.types,
            self.ka,
            self.a0,
            self.p0,
            self.gamma_force,
            self._geom,
            self._elen,
            self.edge_half_lengths,
            self._part_cell,
            self._part_tri,
            self._part_energy,
            self._coef,
            self._part_force,
            self.areas,
            self.perimeters,
            self.forces,
            s,
        )
        self._triangles = triangles
        self._tri_nbr = tri_nbr
        self._positions = positions
        self.n_degenerate = int(s[2])
        return float(s[0]), float(s[1])

    def energy(self, positions: np.ndarray, triangles: np.ndarray) -> tuple[float, float]:
        """(energy_quad, line_length), areas and perimeters, without the forces (cheaper).

        Same inputs as :meth:`compute` less ``tri_nbr``.  :attr:`forces` are left as they
        were; :meth:`voronoi_vertices` and :meth:`voronoi_edges` need a new :meth:`compute`.
        """
        s = self._scalars
        _k._voronoi_energy(
            self.parallel,
            positions,
            self.box,
            triangles,
            self.types,
            self.ka,
            self.a0,
            self.p0,
            self._geom,
            self._elen,
            self.edge_half_lengths,
            self._part_cell,
            self._part_tri,
            self._part_energy,
            self.areas,
            self.perimeters,
            self._coef,
            s,
        )
        self._triangles = None
        self.n_degenerate = int(s[2])
        return float(s[0]), float(s[1])

    def _require_computed(self):
        if self._triangles is None:
            raise InterfacelabError("call VoronoiForces.compute(...) first")

    def voronoi_vertices(self) -> np.ndarray:
        """(2N, 2) Voronoi vertices (circumcentres) of the last :meth:`compute`, in [0, box).

        Vertex t is the circumcentre of triangle t.  Uses the ``positions`` and
        ``triangles`` arrays passed to :meth:`compute` (kept by reference, not copied):
        call it before they are changed in place.
        """
        self._require_computed()
        h = self._positions[self._triangles[:, 0]] + self.circumcentres
        return np.mod(h, self.box)

    def voronoi_edges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every Voronoi edge of the last :meth:`compute` once (the triangulation arrays
        passed to it are kept by reference: call it before they are changed in place).

        Returns
        -------
        cells : (3N, 2) ndarray of int64
            The two cells (A, B) the edge separates; the Delaunay edge A -> B has triangle
            ``triangles[:, 0]`` on its left.
        triangles : (3N, 2) ndarray of int64
            The triangles (t, u), t < u, whose circumcentres are the edge's end points; the
            edge runs from vertex u to vertex t (see :meth:`voronoi_vertices`).
        lengths : (3N,) ndarray of float64
            Edge lengths (signed: negative only for a non-Delaunay edge).
        """
        self._require_computed()
        m = 3 * self.n_cells
        cells = np.empty((m, 2), dtype=np.int64)
        tris = np.empty((m, 2), dtype=np.int64)
        lengths = np.empty(m)
        k = _k._voronoi_edges(
            self._triangles, self._tri_nbr, self.edge_half_lengths, cells, tris, lengths
        )
        return cells[:k], tris[:k], lengths[:k]

    def heterotypic_edges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """As :meth:`voronoi_edges`, only the edges between cells of different type."""
        cells, tris, lengths = self.voronoi_edges()
        het = self.types[cells[:, 0]] != self.types[cells[:, 1]]
        return cells[het], tris[het], lengths[het]


def evaluate(
    positions,
    types,
    box: float,
    *,
    ka: float = 1.0,
    a0: float = 1.0,
    p0: float = 4.0,
    gamma0: float = 0.0,
    tension_convention: str = "single",
) -> VoronoiEvaluation:
    """Energy (paper eq. 1), forces, areas and perimeters of one Voronoi configuration.

    Parameters
    ----------
    positions : (N, 2) array_like of float
        Cell centres; wrapped into [0, box).
    types : (N,) array_like of int
        Cell types.
    box : float
        Side of the periodic square box (at least ~4 mean spacings, ``box >= 4 sqrt(box^2
        / N)``, for minimum-image triangles).
    ka : float, optional
        Area stiffness kA >= 0.
    a0 : float, optional
        Preferred area > 0.
    p0 : float, optional
        Preferred perimeter >= 0 (shape index p0 / sqrt(a0)).
    gamma0 : float, optional
        Line tension per unit length of heterotypic Voronoi edge.
    tension_convention : {"single", "cellgpu"}, optional
        ``"single"`` (default): forces = -grad(E_quad + gamma0 L_het).  ``"cellgpu"``:
        forces = -grad(E_quad + 2 gamma0 L_het), as cellGPU's Voronoi model.

    Returns
    -------
    VoronoiEvaluation
        ``energy`` (E_single), ``energy_quad``, ``line_length``, ``energy_double``,
        ``forces`` (N, 2), ``areas`` (N,), ``perimeters`` (N,), ``tension_convention``.

    Raises
    ------
    InputError
        For a bad argument (naming it), a box too small for the number of cells, or
        coincident / collinear points.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> g = np.arange(6) + 0.5
    >>> lattice = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    >>> pos = lattice + rng.uniform(-0.05, 0.05, lattice.shape)
    >>> types = (pos[:, 0] >= 3.0).astype(int)
    >>> ev = evaluate(pos, types, 6.0, gamma0=0.1)
    >>> ev.forces.shape, round(float(ev.areas.sum()), 10)
    ((36, 2), 36.0)
    >>> bool(abs(ev.energy - (ev.energy_quad + 0.1 * ev.line_length)) < 1e-12)
    True
    """
    pos = _check_positions(positions)
    n = pos.shape[0]
    typ = check_cell_types(types, n)
    box, ka, a0, p0, gamma0, tension_convention = _check_parameters(
        box, ka, a0, p0, gamma0, tension_convention
    )
    pos = _wrap_positions(pos, box)
    from interfacelab.models.triangulation import build_periodic_delaunay

    triangles, tri_nbr = build_periodic_delaunay(pos, box)
    model = VoronoiForces(
        n,
        typ,
        box,
        ka=ka,
        a0=a0,
        p0=p0,
        gamma0=gamma0,
        tension_convention=tension_convention,
    )
    e_quad, l_het = model.compute(pos, triangles, tri_nbr)
    if model.n_degenerate:
        raise InputError(
            f"`positions` give {model.n_degenerate} degenerate Delaunay triangle(s) "
            "(coincident or collinear points)",
            option="positions",
        )
    return VoronoiEvaluation(
        energy=e_quad + gamma0 * l_het,
        energy_quad=e_quad,
        line_length=l_het,
        energy_double=e_quad + 2.0 * gamma0 * l_het,
        forces=model.forces,
        areas=model.areas,
        perimeters=model.perimeters,
        tension_convention=tension_convention,
    )

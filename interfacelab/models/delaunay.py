"""A periodic Delaunay triangulation kept Delaunay across time steps by edge flips.

Each step of the Voronoi model moves the cell centres a little; :meth:`DelaunayState.repair`
then restores the Delaunay property with Lawson's algorithm (in-circle test of every edge,
flips of the failing ones, see :mod:`interfacelab.models._delaunay_kernels`).

When a point has jumped across an edge in one step (an inverted triangle: the flip that
would have come first in a continuous motion was missed), the points concerned are put
back at the positions of the last repair and their move is replayed in fractions of the
step, with local flips after each, until no triangle inverts.
Only if that fails too (a degenerate triangle, a non-convex failing quad, more than
``max_flips`` flips in one pass, or more than ``max_halvings`` halvings of the fraction)
is the triangulation rebuilt with
:func:`~interfacelab.models.triangulation.build_periodic_delaunay`, and counted.

The storage is that of :mod:`interfacelab.models.triangulation`; the arrays
``triangles`` and ``tri_nbr`` are updated in place (also by a rebuild), so views or
references to them held by force kernels stay valid.

Near-cocircular quads (the squares of a square lattice, four-fold Voronoi vertices) are
left as they are: an edge is flipped only when its in-circle determinant exceeds a
tolerance relative to the squared edge lengths (``INCIRCLE_TOL``), so both diagonals of a
cocircular quad count as Delaunay.

References
----------
C. L. Lawson, "Software for C1 surface interpolation", in Mathematical Software III,
ed. J. R. Rice (Academic Press, 1977), pp. 161-194.
"""

from __future__ import annotations

import numpy as np

from interfacelab.errors import InputError, InterfacelabError
from interfacelab.models import _delaunay_kernels as _k
from interfacelab.models.triangulation import build_periodic_delaunay, neighbours_from_triangles
from interfacelab.validation import require_positive

__all__ = ["DelaunayState", "TriangulationError", "INCIRCLE_TOL", "ORIENT_TOL"]

INCIRCLE_TOL = _k.INCIRCLE_TOL
ORIENT_TOL = _k.ORIENT_TOL

#: Relative size (in mean spacings) of the deterministic perturbation used to pick a
#: triangulation when the points are exactly degenerate (e.g. an exact square lattice,
#: on which the scipy build cannot choose the diagonals consistently across images).
TIE_BREAK_JITTER = 1e-7

#: Default cap on the flips of one repair pass, per point.
MAX_FLIPS_PER_POINT = 10

#: Default number of halvings of the replayed fraction of a step before a rebuild.
MAX_HALVINGS = 20

STATUS_NAMES = {
    _k.STATUS_OK: "ok",
    _k.STATUS_INVERTED: "inverted or degenerate triangle",
    _k.STATUS_NONCONVEX: "non-Delaunay edge with a non-convex quad",
    _k.STATUS_CORRUPT: "neighbour links inconsistent with the triangles",
    _k.STATUS_MAX_FLIPS: "too many flips",
}


class TriangulationError(InterfacelabError):
    """A valid periodic Delaunay triangulation could not be made (coincident points?)."""


def _as_positions(positions, name="positions") -> np.ndarray:
    try:
        pos = np.ascontiguousarray(positions, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"`{name}` must be an (N, 2) array of numbers") from None
    if pos.ndim != 2 or pos.shape[1] != 2:
        raise InputError(f"`{name}` must have shape (N, 2); got {pos.shape}", option=name)
    if not np.isfinite(pos).all():
        raise InputError(f"`{name}` must be finite", option=name)
    return pos


def _as_index_array(value, name: str, shape: tuple[int, int]) -> np.ndarray:
    arr = np.asarray(value)
    if arr.ndim != 2 or arr.shape != shape:
        raise InputError(f"`{name}` must have shape {shape}; got {arr.shape}", option=name)
    if arr.dtype.kind not in "iu":
        raise InputError(f"`{name}` must be an integer array; got dtype {arr.dtype}", option=name)
    return np.array(arr, dtype=np.int64, order="C", copy=True)


class DelaunayState:
    """Triangulation of N cells on the torus, with the scratch space to repair it.

    Parameters
    ----------
    positions : (N, 2) float64 ndarray
        Cell centres (any real coordinates; displacements are minimum images).
    box : float
        Side of the square periodic box.
    triangles : (2N, 3) int ndarray, optional
        A triangulation to start from (counter-clockwise); built if not given.  It need
        not be Delaunay: the first :meth:`repair` makes it so.
    tri_nbr : (2N, 3) int ndarray, optional
        Its neighbour triangles; derived from ``triangles`` if not given.
    max_flips : int, optional
        Cap on the flips of one repair pass (default ``10 N``); past it the call
        rebuilds instead.
    max_halvings : int, optional
        When a step inverts triangles, the move of the points concerned is replayed in
        fractions of the step, down to ``2 ** -max_halvings`` of it, before giving up and
        rebuilding (default 20; 0 rebuilds at once).

    Attributes
    ----------
    triangles : (2N, 3) int64 ndarray
        Counter-clockwise triangles of cell indices (updated in place).
    tri_nbr : (2N, 3) int64 ndarray
        ``tri_nbr[t, j]`` is the triangle across the edge opposite corner ``j`` of ``t``.
    n_flips : int
        Flips done since creation.
    n_rebuilds : int
        Rebuilds from scratch since creation (the initial build not counted).
    n_replays : int
        Repairs that replayed part of the move in fractions (an inverted triangle was
        fixed by flips without a rebuild).
    last_status : int
        Status of the last repair kernel call (0 when flips sufficed); see ``STATUS_NAMES``.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> pos = rng.random((400, 2)) * 20.0
    >>> state = DelaunayState(pos, 20.0)
    >>> pos = (pos + 0.01 * rng.standard_normal(pos.shape)) % 20.0
    >>> flips = state.repair(pos)
    >>> state.is_delaunay(pos)
    True
    """

    def __init__(
        self,
        positions,
        box: float,
        triangles=None,
        tri_nbr=None,
        *,
        max_flips: int | None = None,
        max_halvings: int = MAX_HALVINGS,
    ):
        pos = _as_positions(positions)
        self.box = require_positive("box", box)
        n = pos.shape[0]
        self.n_points = n
        if max_flips is None:
            max_flips = MAX_FLIPS_PER_POINT * n
        if int(max_flips) != max_flips or max_flips < 0:
            raise InputError(
                f"`max_flips` must be a non-negative integer; got {max_flips!r}", option="max_flips"
            )
        self.max_flips = int(max_flips)
        if int(max_halvings) != max_halvings or not 0 <= max_halvings <= 50:
            raise InputError(
                f"`max_halvings` must be an integer in [0, 50]; got {max_halvings!r}",
                option="max_halvings",
            )
        self.max_halvings = int(max_halvings)
        shape = (2 * n, 3)
        if triangles is None:
            if tri_nbr is not None:
                raise InputError("`tri_nbr` given without `triangles`", option="tri_nbr")
            tri, nbr = self._build(pos)
        else:
            tri = _as_index_array(triangles, "triangles", shape)
            if tri.min() < 0 or tri.max() >= n:
                raise InputError(
                    f"`triangles` must hold cell indices in [0, {n}); got "
                    f"[{tri.min()}, {tri.max()}]",
                    option="triangles",
                )
            nbr = (
                neighbours_from_triangles(tri)
                if tri_nbr is None
                else _as_index_array(tri_nbr, "tri_nbr", shape)
            )
            if _k._count_broken_links(tri, nbr, n):
                raise InputError(
                    "`tri_nbr` does not match `triangles` (every edge must be shared by its "
                    "two triangles in opposite directions)",
                    option="tri_nbr",
                )
        self.triangles = tri
        self.tri_nbr = nbr
        self._scratch = _k._scratch(n, shape[0])
        self._stack, self._in_stack = self._scratch[:2]
        self._previous = pos.copy()  # positions for which the triangulation is Delaunay
        self.n_flips = 0
        self.n_rebuilds = 0
        self.n_replays = 0
        self.last_status = _k.STATUS_OK

    # ------------------------------------------------------------------ public API

    def repair(self, positions) -> int:
        """Restore the Delaunay property after the points moved.

        Parameters
        ----------
        positions : (N, 2) float64 ndarray
            The new cell centres (normally wrapped into [0, box)); each point is taken to
            have moved by the minimum image of its displacement since the last call.  A
            C-contiguous float64 array is used as is: no allocation unless a rebuild is
            needed.

        Returns
        -------
        int
            Flips done in this call (including those before a rebuild, if one was
            needed).  A rebuild, when flips cannot succeed even on a replay of the move
            in fractions, is counted in ``n_rebuilds``, its cause kept in ``last_status``.
        """
        pos = self._positions(positions)
        stack, in_stack, work, vert_tri, moved, moved_flag = self._scratch
        flips, status, n_steps = _k._repair_path(
            self._previous,
            pos,
            self.box,
            self.triangles,
            self.tri_nbr,
            stack,
            in_stack,
            work,
            vert_tri,
            moved,
            moved_flag,
            self.max_flips,
            self.max_halvings,
        )
        self.n_flips += flips
        self.last_status = status
        if n_steps and status == _k.STATUS_OK:
            self.n_replays += 1
        if status != _k.STATUS_OK:
            self.rebuild(pos)
        return flips

    def rebuild(self, positions) -> None:
        """Replace the triangulation by a fresh Delaunay one (in place), counted in ``n_rebuilds``.

        Raises
        ------
        TriangulationError
            If no valid triangulation can be made (coincident points).
        """
        pos = self._positions(positions)
        tri, nbr = self._build(pos)
        self.triangles[...] = tri
        self.tri_nbr[...] = nbr
        self._previous[...] = pos
        self.n_rebuilds += 1

    def is_delaunay(self, positions) -> bool:
        """Full check: all triangles counter-clockwise, links consistent, every edge Delaunay.

        An edge is Delaunay when the opposite vertex of the neighbouring triangle is not
        inside the circumcircle by more than the in-circle tolerance.
        """
        inverted, failing, broken = _k._check(
            self._positions(positions), self.box, self.triangles, self.tri_nbr
        )
        return inverted == 0 and failing == 0 and broken == 0

    def check(self, positions) -> dict[str, int]:
        """Counts of inverted triangles, failing edge sides and broken links (for diagnostics)."""
        inverted, failing, broken = _k._check(
            self._positions(positions), self.box, self.triangles, self.tri_nbr
        )
        return {"inverted": int(inverted), "failing": int(failing), "broken": int(broken)}

    # ------------------------------------------------------------------ helpers

    def _positions(self, positions) -> np.ndarray:
        if (
            type(positions) is np.ndarray
            and positions.dtype == np.float64
            and positions.shape == (self.n_points, 2)
            and positions.flags.c_contiguous
        ):
            return positions
        pos = _as_positions(positions)
        if pos.shape[0] != self.n_points:
            raise InputError(
                f"`positions` must have shape ({self.n_points}, 2); got {pos.shape}",
                option="positions",
            )
        return pos

    def _build(self, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fresh Delaunay triangulation, made consistent with this module's predicates.

        scipy's triangulation is repaired once with the same in-circle tolerance.  When
        the points are exactly degenerate (cocircular across periodic images, as on an
        exact lattice) the scipy build can be inconsistent; the triangulation of a tiny
        deterministic perturbation of the points is then used and repaired on the true
        points, which is valid since the perturbation only decides ties.
        """
        box = self.box
        try:
            tri, nbr = build_periodic_delaunay(pos, box)
        except InputError as exc:
            spacing = box / np.sqrt(pos.shape[0])
            if box < 4.0 * spacing or pos.shape[0] < 9:
                raise
            rng = np.random.default_rng(0)
            jitter = TIE_BREAK_JITTER * spacing * rng.standard_normal(pos.shape)
            try:
                tri, nbr = build_periodic_delaunay((pos + jitter) % box, box)
            except InputError:
                raise TriangulationError(
                    f"no periodic Delaunay triangulation of the positions: {exc}"
                ) from None
        stack, in_stack = _k._scratch(pos.shape[0], tri.shape[0])[:2]
        _, status = _k._repair(pos, box, tri, nbr, stack, in_stack)
        if status != _k.STATUS_OK:
            raise TriangulationError(
                "the rebuilt triangulation cannot be made Delaunay "
                f"({STATUS_NAMES[status]}; coincident or collinear points?)"
            )
        return tri, nbr

"""Islands of the two cell types: cells cut off from their type's strip.

The two-population strips start with each type in one connected strip.  A
zero-temperature relaxation from random centres rearranges the tissue violently, and under
a line tension it can pinch a cell or two off the interface into the other type's strip.
Such an island can last a whole run (thousands of tau at kT = 0.005, gamma0/kT = 4-256,
and at kT = 0.001): it keeps its heterotypic perimeter (several cell sides of L_het) and
the interface the topology it left, and the small-scale spectrum then depends on the start
(docs/results.md, "Islands in the starts").  :func:`island_cells` finds them; the simulate
workflow re-types such a start on its relaxed positions (docs/voronoi.md, "Starts
without islands").

Pure numpy / scipy; no validation beyond shapes.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

__all__ = ["island_cells"]


def island_cells(cell_triples: np.ndarray, types: np.ndarray) -> np.ndarray:
    """The cells that are not in the largest connected cluster of their type.

    Parameters
    ----------
    cell_triples : (M, 3) int ndarray
        Triples of mutually adjacent cells: the Delaunay triangles of the Voronoi model
        (cell indices), or the three cells around each vertex of the vertex model.  Two
        cells are adjacent when they share an edge, i.e. appear in one triple.
    types : (N,) int ndarray
        Cell types (0 or 1).

    Returns
    -------
    (K,) int64 ndarray
        Sorted indices of the island cells (empty when each type is one cluster).
    """
    tri = np.asarray(cell_triples, dtype=np.int64)
    types = np.asarray(types, dtype=np.int64)
    n = types.shape[0]
    a = tri.ravel()
    b = tri[:, [1, 2, 0]].ravel()
    same = types[a] == types[b]
    graph = coo_matrix((np.ones(int(same.sum())), (a[same], b[same])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    out = []
    for t in (0, 1):
        cells = np.flatnonzero(types == t)
        if cells.size == 0:
            continue
        lab = label[cells]
        main = np.bincount(lab).argmax()
        out.append(cells[lab != main])
    return np.sort(np.concatenate(out)) if out else np.zeros(0, dtype=np.int64)

"""Per-cell arrays shared by the Voronoi and vertex models."""

from __future__ import annotations

import numpy as np

from interfacelab.errors import InputError

__all__ = ["check_cell_types"]


def check_cell_types(types, n: int) -> np.ndarray:
    """The cell types as an (n,) int64 array, checked: one integer (or bool) per cell.

    Parameters
    ----------
    types : (n,) array_like of int or bool
        Type (population) of each cell.
    n : int
        Number of cells.

    Raises
    ------
    InputError
        Naming ``types``: not 1-D, not n long, or not integers.
    """
    arr = np.asarray(types)
    if arr.ndim != 1:
        raise InputError(f"`types` must be a 1-D array; got {arr.ndim} dimensions", option="types")
    if arr.shape[0] != n:
        raise InputError(
            f"`types` must have shape ({n},), one per cell; got {arr.shape}", option="types"
        )
    if not (np.issubdtype(arr.dtype, np.integer) or arr.dtype == np.bool_):
        raise InputError(f"`types` must be integers; got dtype {arr.dtype}", option="types")
    return np.ascontiguousarray(arr, dtype=np.int64)

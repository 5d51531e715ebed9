"""Numba kernels of the image segmentation: one pass over the pixels each.

Plain arrays in, no validation (done by :mod:`interfacelab.extract.segment`).
"""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True, nogil=True)
def _classify_two(sa, sb, ta, tb, alo, ahi, blo, bhi, classes, field):  # pragma: no cover
    """Two-channel classes and boundary field.

    ``classes`` gets 1 where ``sa > ta`` (A), 2 where ``sb > tb`` (B), 0 elsewhere; a pixel
    above both goes to the brighter rescaled dye.  ``field`` is the fraction of A among
    the two rescaled dyes (each clipped at 0), ``A / (A + B)``.
    """
    h, w = sa.shape
    ia = np.float32(1.0 / (ahi - alo))
    ib = np.float32(1.0 / (bhi - blo))
    for i in range(h):
        for j in range(w):
            a = sa[i, j]
            b = sb[i, j]
            pa = (a - np.float32(alo)) * ia
            pb = (b - np.float32(blo)) * ib
            if pa < 0:
                pa = np.float32(0.0)
            if pb < 0:
                pb = np.float32(0.0)
            field[i, j] = pa / (pa + pb + np.float32(1e-6))
            in_a = a > ta
            in_b = b > tb
            if in_a and in_b:
                classes[i, j] = 1 if pa > pb else 2
            elif in_a:
                classes[i, j] = 1
            elif in_b:
                classes[i, j] = 2
            else:
                classes[i, j] = 0


@nb.njit(cache=True, nogil=True)
def _merge_small(classes, labels, n_labels, min_area, value, field):  # pragma: no cover
    """Reassign the pixels of the components smaller than ``min_area`` of one class.

    ``labels`` are connected-component labels of that class's mask (0 = not the class).
    ``value >= 0``: small components become class ``value``.  ``value < 0`` (holes of the
    empty class between two populations): each pixel becomes 1 if ``field > 0.5`` else 2.
    Returns the number of pixels reassigned.
    """
    h, w = classes.shape
    area = np.zeros(n_labels, dtype=np.int64)
    for i in range(h):
        for j in range(w):
            area[labels[i, j]] += 1
    small = area < min_area
    small[0] = False
    n = 0
    for i in range(h):
        for j in range(w):
            if small[labels[i, j]]:
                if value >= 0:
                    classes[i, j] = value
                elif field[i, j] > 0.5:
                    classes[i, j] = 1
                else:
                    classes[i, j] = 2
                n += 1
    return n

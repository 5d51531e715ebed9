"""Numba kernels of the image segmentation: one pass over the pixels each.

Plain arrays in, no validation (done by :mod:`interfacelab.extract.segment`).

*Block maps.*  The local level of a sheet's texture is estimated on a coarse grid of
``f x f`` pixel blocks: :func:`_accumulate_one` sums the signal and counts the pixels of
each block that lie in the tissue; the caller smooths those sums (a normalised
convolution, with OpenCV on the small grid) and interpolates the level back to pixels.
"""

from __future__ import annotations

import numba as nb
import numpy as np

_ZONE = 0.05  # _ratio_normal corrects the pixels with _ZONE < g < 1 - _ZONE
_PRESENT = 0.6  # ... and pa + pb >= _PRESENT (globally rescaled dyes)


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
def _accumulate_one(s, mask, f, total, count):  # pragma: no cover
    """Block sums of ``s`` and counts over the pixels where ``mask`` is nonzero."""
    h, w = s.shape
    for i in range(h):
        bi = i // f
        for j in range(w):
            if mask[i, j]:
                total[bi, j // f] += s[i, j]
                count[bi, j // f] += 1.0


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


@nb.njit(cache=True, nogil=True, inline="always")
def _sample(img, y, x):  # pragma: no cover
    h, w = img.shape
    if y < 0.0:
        y = 0.0
    if x < 0.0:
        x = 0.0
    if y > h - 1.0:
        y = h - 1.0
    if x > w - 1.0:
        x = w - 1.0
    i0 = int(y)
    j0 = int(x)
    i1 = min(i0 + 1, h - 1)
    j1 = min(j0 + 1, w - 1)
    du = y - i0
    dv = x - j0
    top = img[i0, j0] * (1.0 - dv) + img[i0, j1] * dv
    bot = img[i1, j0] * (1.0 - dv) + img[i1, j1] * dv
    return top * (1.0 - du) + bot * du


@nb.njit(cache=True, nogil=True)
def _ratio_normal(sa, sb, alo, ahi, blo, bhi, g, depth, field):  # pragma: no cover
    """Two-channel ratio with each dye rescaled by its own population's brightness there.

    ``g`` is the ratio of the globally rescaled dyes (:func:`_classify_two`) and ``field``
    a copy of it.  Near the boundary (``_ZONE < g < 1 - _ZONE``, where the two rescaled
    dyes add up to at least ``_PRESENT``: in empty substrate ``g`` is noise), the nearest
    boundary point is estimated by one linear step along the gradient of ``g``; the level
    of dye A is the mean of ``sa`` at ``depth``, ``2 depth`` and ``3 depth`` px from that
    point into A along the normal, likewise for B on the other side, and ``field``
    becomes ``pa / (pa + pb)`` with ``pa = (sa - alo) / (level_a - alo)``.  A level is kept
    above a fifth of the global one (samples that left the population: an empty gap, the
    frame's edge).  Sampling both dyes at the same distances from the boundary makes the
    blur of the edge cancel in the ratio, whatever its width, and gives the pixels on
    both sides of the edge the same levels.
    """
    h, w = sa.shape
    for i in range(1, h - 1):
        for j in range(1, w - 1):
            gv = g[i, j]
            if not (_ZONE < gv < 1.0 - _ZONE):
                continue
            if (sa[i, j] - alo) / (ahi - alo) + (sb[i, j] - blo) / (bhi - blo) < _PRESENT:
                continue  # empty: neither population's light, g is noise
            gy = 0.5 * (g[i + 1, j] - g[i - 1, j])
            gx = 0.5 * (g[i, j + 1] - g[i, j - 1])
            nrm = np.sqrt(gy * gy + gx * gx)
            if nrm <= 1e-6:
                continue
            # the boundary point nearest the pixel, by one linear step along the gradient:
            # every pixel near it reads the same samples, so the field stays monotonic
            delta = (gv - 0.5) / nrm
            delta = min(max(delta, -3.0), 3.0)
            gy /= nrm
            gx /= nrm
            by = i - delta * gy
            bx = j - delta * gx
            ta = 0.0
            tb = 0.0
            for k in range(1, 4):
                d = depth * k
                ta += _sample(sa, by + d * gy, bx + d * gx)
                tb += _sample(sb, by - d * gy, bx - d * gx)
            la = ta / 3.0
            lb = tb / 3.0
            la = max(la, alo + 0.2 * (ahi - alo))
            lb = max(lb, blo + 0.2 * (bhi - blo))
            pa = (sa[i, j] - alo) / max(la - alo, 1e-12)
            pb = (sb[i, j] - blo) / max(lb - blo, 1e-12)
            if pa < 0.0:
                pa = 0.0
            if pb < 0.0:
                pb = 0.0
            field[i, j] = pa / (pa + pb + 1e-6)

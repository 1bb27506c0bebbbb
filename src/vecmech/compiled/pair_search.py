"""The first-touch search of :mod:`vecmech.pair_roots`, compiled, over many candidate pairs.

The functions there are plain Python; :func:`numba.extending.register_jitable`
makes each callable from compiled code as it is, so the numpy driver's pair
search runs the one definition at compiled speed. On import, the disk cache of
this module is dropped if it was built from other definitions than today's
(:data:`COMPILED_FROM`, see :mod:`.numba_cache`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numba import njit
from numba.extending import register_jitable

from .. import pair_roots
from ..pair_roots import SINKS
from .numba_cache import drop_stale, files_stamp
from .roots import hermite as _hermite

__all__ = ["COMPILED_FROM", "SINKS", "overlapping_boxes", "touches"]

#: The sources compiled into these kernels besides this file.
COMPILED_FROM = ("../pair_roots.py", "../roots.py")


# The straight-line path of the search is compiled into its callers (the gas
# predicts contacts in its innermost loop); the general search stays a call
# (``forceinline=False`` said, since a callee otherwise takes its caller's).
_LINE_PATH = (pair_roots.gap, pair_roots._is_line, pair_roots._line_touch, pair_roots.first_touch)
for _inlined in _LINE_PATH:
    register_jitable(error_model="numpy", forceinline=True)(_inlined)
for _f in (
    pair_roots.scratch,
    pair_roots._gap_polynomial_into,
    pair_roots._bernstein_on,
    pair_roots._sign_changes,
    pair_roots._all_positive,
    pair_roots._bisect,
    pair_roots._subdivided_touch,
):
    register_jitable(error_model="numpy", forceinline=False)(_f)
_touch = register_jitable(error_model="numpy", forceinline=True)(pair_roots.touch)


@njit(cache=True, error_model="numpy")
def touches(first, second, reach, x0, v0, x1, v1, h):  # type: ignore[no-untyped-def]
    """The first touch of each candidate pair on the step's cubics.

    Parameters
    ----------
    first, second : ndarray of int, shape (m,)
        The pairs ``(i, j)``.
    reach : ndarray, shape (m,)
        ``r_i + r_j``.
    x0, v0, x1, v1 : ndarray, shape (n, d)
        The step's end states.
    h : float

    Returns
    -------
    ndarray, shape (m,)
        The fraction of the step, ``NO_TOUCH`` or ``SINKS``: see
        :func:`vecmech.pair_roots.touch`.
    """
    m = first.shape[0]
    d = x0.shape[1]
    out = np.empty(m)
    c = np.empty((d, 4))
    work = pair_roots.scratch()
    for p in range(m):
        i, j = first[p], second[p]
        for k in range(d):
            c0, c1, c2, c3 = _hermite(
                x0[j, k] - x0[i, k], v0[j, k] - v0[i, k], x1[j, k] - x1[i, k],
                v1[j, k] - v1[i, k], h,
            )  # fmt: skip
            c[k, 0], c[k, 1], c[k, 2], c[k, 3] = c0, c1, c2, c3
        out[p] = _touch(c, reach[p], work)
    return out


@njit(cache=True)
def overlapping_boxes(lo, hi):  # type: ignore[no-untyped-def]
    """The pairs of axis-aligned boxes that overlap, by sort and sweep along the
    first axis (sweep and prune).

    Parameters
    ----------
    lo, hi : ndarray, shape (m, d)
        The boxes' corners.

    Returns
    -------
    first, second : ndarray of int, shape (k,)
        Indices into the boxes, ``first < second``, in no set order.
    """
    m, d = lo.shape
    order = np.argsort(lo[:, 0], kind="mergesort")
    first = np.empty(max(16, 4 * m), np.int64)
    second = np.empty_like(first)
    k = 0
    for a in range(m):
        i = order[a]
        for b in range(a + 1, m):
            j = order[b]
            if lo[j, 0] > hi[i, 0]:
                break
            apart = False
            for ax in range(1, d):
                if lo[j, ax] > hi[i, ax] or lo[i, ax] > hi[j, ax]:
                    apart = True
                    break
            if apart:
                continue
            if k == first.shape[0]:
                first = np.concatenate((first, np.empty_like(first)))
                second = np.concatenate((second, np.empty_like(second)))
            first[k], second[k] = min(i, j), max(i, j)
            k += 1
    return first[:k], second[:k]


drop_stale(files_stamp(Path(__file__).parent, COMPILED_FROM), touches, overlapping_boxes)

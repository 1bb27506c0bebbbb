"""When two spheres first touch along a step: the search, defined once.

Over a step each particle follows its cubic Hermite interpolant (see
:mod:`vecmech.roots`), so the separation of a pair is a cubic ``p(s)`` in each
coordinate (``c (d, 4)``: the difference of the two particles' coefficients) and

    ``g(s) = |p(s)|² - R²``,  ``R = r_i + r_j``,

is a polynomial of degree six on ``s in [0, 1]``. Contact is the first ``s`` where
``g`` goes from positive to zero or below. A fast pair can pass through the other
sphere inside one step (``g`` dips below zero and comes back), so the ends alone
do not tell; the search does not sample either. It reads ``g`` in the Bernstein
basis on an interval: all coefficients positive means ``g > 0`` there (their
convex hull holds the curve), one sign change means exactly one root (Descartes'
rule for the Bernstein basis); anything else is halved, the left half first. The
bracket of the first root is then bisected to neighbouring floats on ``g``
evaluated from the cubics themselves (not the expanded polynomial), and the
point past the root is returned: a touch to within rounding, never an overlap of
more than that.

Plain scalar functions on small arrays, valid Python and valid numba alike: the
numpy driver's compiled pair loop (:mod:`vecmech.compiled.pair_search`) and the
compiled gas (:mod:`vecmech.kernels.gas`) call :func:`touch` on each candidate
pair; both compile these same functions.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "BERNSTEIN",
    "CLOSING",
    "NO_TOUCH",
    "SINKS",
    "TOUCH",
    "first_touch",
    "gap",
    "scratch",
    "touch",
]

#: ``first_touch`` returns this when the pair does not touch in the step.
NO_TOUCH = 2.0
#: Two spheres touch when their distance is within this fraction of ``r_i + r_j``
#: above it; a start closer than this below it is an overlap and refused.
TOUCH = 1e-9
#: What :func:`touch` gives a resting pair that the step takes into each other.
SINKS = -1.0
#: A touching pair approaches when ``sep · dv`` is below ``-CLOSING (|sep|² + |h dv|²)``.
CLOSING = 1e-12
#: Intervals narrower than this are not halved again (about 2**-50 of a step).
_NARROWEST = 2.0**-50
_DEPTH = 64  # the search's stack: two intervals per level of halving at most
#: The rows of :func:`scratch`.
_POWER, _SHIFTED, _BERN, _LOS, _HIS = 0, 1, 2, 3, 4

#: ``BERNSTEIN[i, k] = C(i, k) / C(6, k)``: power to Bernstein coefficients of degree 6.
BERNSTEIN = np.array(
    [[math.comb(i, k) / math.comb(6, k) if k <= i else 0.0 for k in range(7)] for i in range(7)]
)


def gap(c: Any, reach2: float, s: float) -> float:
    """``g(s) = |p(s)|² - R²`` from the cubics ``c (d, 4)`` (``reach2 = R²``)."""
    total = 0.0
    for k in range(c.shape[0]):
        p = c[k, 0] + s * (c[k, 1] + s * (c[k, 2] + s * c[k, 3]))
        total += p * p
    return total - reach2


def scratch() -> Any:
    """The search's working memory, shape ``(5, 64)``: rows :data:`_POWER`
    (``g``'s power coefficients), :data:`_SHIFTED` (them shifted to an interval),
    :data:`_BERN` (the Bernstein coefficients there), :data:`_LOS` and :data:`_HIS`
    (the stack of intervals still to look at). A caller that searches many pairs
    makes one and passes it to every :func:`touch`, so that compiled code that
    may not allocate (:mod:`vecmech.kernels.gas`) can search too."""
    return np.empty((5, _DEPTH))


def _gap_polynomial_into(c: Any, reach2: float, work: Any) -> None:
    """``g``'s power coefficients into row :data:`_POWER` of ``work``."""
    for i in range(7):
        work[_POWER, i] = 0.0
    for k in range(c.shape[0]):
        for i in range(4):
            for j in range(4):
                work[_POWER, i + j] += c[k, i] * c[k, j]
    work[_POWER, 0] -= reach2


def _bernstein_on(work: Any, lo: float, hi: float) -> None:
    """The Bernstein coefficients of ``g`` (row :data:`_POWER` of ``work``, power
    form on [0, 1]) restricted to ``[lo, hi]``, into row :data:`_BERN`: a Taylor
    shift to ``lo``, a scale by the width, then the change of basis."""
    for i in range(7):
        work[_SHIFTED, i] = work[_POWER, i]
    for i in range(6):  # q(s) <- q(s + lo), by repeated synthetic division
        for j in range(5, i - 1, -1):
            work[_SHIFTED, j] += lo * work[_SHIFTED, j + 1]
    w = hi - lo
    scale = 1.0
    for k in range(7):
        work[_SHIFTED, k] *= scale
        scale *= w
    for i in range(7):
        total = 0.0
        for k in range(i + 1):
            total += BERNSTEIN[i, k] * work[_SHIFTED, k]
        work[_BERN, i] = total


def _sign_changes(work: Any) -> int:
    """Sign changes along the Bernstein coefficients (row :data:`_BERN` of
    ``work``; zeros count as the lower side, as touching does)."""
    changes = 0
    above = work[_BERN, 0] > 0.0
    for i in range(1, 7):
        now = work[_BERN, i] > 0.0
        if now != above:
            changes += 1
            above = now
    return changes


def _all_positive(work: Any) -> bool:
    """Whether every Bernstein coefficient (row :data:`_BERN`) is positive."""
    for i in range(7):
        if not work[_BERN, i] > 0.0:
            return False
    return True


def _bisect(c: Any, reach2: float, lo: float, hi: float) -> float:
    """``g(lo) > 0 >= g(hi)``: narrow to neighbouring floats and return the point
    past the root (or a point where ``g`` is zero)."""
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if not (mid > lo and mid < hi):
            break
        gm = gap(c, reach2, mid)
        if gm > 0.0:
            lo = mid
        else:
            hi = mid
            if gm == 0.0:
                break
    return hi


def _is_line(c: Any) -> bool:
    """Whether the separation's cubics are straight lines (free flight)."""
    for k in range(c.shape[0]):
        if c[k, 2] != 0.0 or c[k, 3] != 0.0:
            return False
    return True


def _line_touch(c: Any, reach2: float) -> float:
    """:func:`first_touch` where the separation is a straight line and ``g`` a
    quadratic, ``A s² + 2 B s + C``: its first root ``C / (-B + sqrt(B² - AC))``
    (the form without cancellation), moved up by a few units in the last place
    until ``g`` there is not positive. :data:`NO_TOUCH` when the line misses;
    -1.0 when rounding leaves it undecided (a graze: the general search decides)."""
    A = 0.0
    B = 0.0
    C = -reach2
    for k in range(c.shape[0]):
        A += c[k, 1] * c[k, 1]
        B += c[k, 0] * c[k, 1]
        C += c[k, 0] * c[k, 0]
    disc = B * B - A * C
    if not (B < 0.0 and disc >= 0.0):
        return NO_TOUCH
    s = C / (-B + math.sqrt(disc))
    if s > 1.0:
        return NO_TOUCH
    for _ in range(8):
        if gap(c, reach2, s) <= 0.0:
            return s
        s = float(np.nextafter(s, 2.0))
    return -1.0


def first_touch(c: Any, reach2: float, work: Any) -> float:
    """The first fraction of the step at which the pair touches, or :data:`NO_TOUCH`.

    Parameters
    ----------
    c : ndarray, shape (d, 4)
        Cubic coefficients of the separation ``x_j - x_i`` in each coordinate.
    reach2 : float
        ``(r_i + r_j)²``.
    work : ndarray, shape (5, 64)
        The search's memory (:func:`scratch`).

    The caller gives only pairs apart at the start (``g(0) > 0``). The result
    ``s`` has ``g(s) <= 0`` as evaluated from the cubics. Straight lines (free
    flight) are solved as the quadratic they are (:func:`_line_touch`).
    """
    if _is_line(c):
        s = _line_touch(c, reach2)
        if s >= 0.0:
            return s
    return _subdivided_touch(c, reach2, work)


def _subdivided_touch(c: Any, reach2: float, work: Any) -> float:
    """:func:`first_touch` by halving ``[0, 1]`` on ``g``'s Bernstein coefficients."""
    _gap_polynomial_into(c, reach2, work)
    work[_LOS, 0], work[_HIS, 0] = 0.0, 1.0
    top = 1
    while top > 0:
        top -= 1
        lo, hi = float(work[_LOS, top]), float(work[_HIS, top])
        _bernstein_on(work, lo, hi)
        if _all_positive(work):
            continue  # g > 0 on the whole interval
        if gap(c, reach2, lo) <= 0.0:
            return lo  # (only past an interval found positive: a rounding-level touch)
        narrow = not (hi - lo > _NARROWEST)
        if (narrow or _sign_changes(work) == 1) and gap(c, reach2, hi) <= 0.0:
            return _bisect(c, reach2, lo, hi)
        if narrow or top + 2 > _DEPTH:
            continue  # a graze that does not reach R within rounding
        mid = 0.5 * (lo + hi)
        work[_LOS, top], work[_HIS, top] = mid, hi  # the right half waits under the left
        work[_LOS, top + 1], work[_HIS, top + 1] = lo, mid
        top += 2
    return NO_TOUCH


def touch(c: Any, reach: float, work: Any) -> float:
    """When a pair touches on the step, from any start: :func:`first_touch` for a
    pair apart at the start; a pair already touching (``g(0) <= 0``) touches at 0
    if it approaches (faster than :data:`CLOSING` of its rounding: an impulse
    leaves the closing speed zero to rounding, which must not count as a contact
    again); if not, it gets :data:`SINKS` where the cubics take it more than
    :data:`TOUCH` of its reach into each other within the step (a resting
    contact, which needs a contact force), else :data:`NO_TOUCH`.

    ``c (d, 4)``: the separation's cubics; ``reach``: ``r_i + r_j``; ``work``:
    the search's memory (:func:`scratch`)."""
    reach2 = reach * reach
    if gap(c, reach2, 0.0) > 0.0:
        return first_touch(c, reach2, work)
    closing = 0.0
    scale = 0.0
    for k in range(c.shape[0]):
        closing += c[k, 0] * c[k, 1]
        scale += c[k, 0] * c[k, 0] + c[k, 1] * c[k, 1]
    if closing < -CLOSING * scale:
        return 0.0
    deep = (reach * (1.0 - TOUCH)) ** 2
    return SINKS if first_touch(c, deep, work) < NO_TOUCH else NO_TOUCH

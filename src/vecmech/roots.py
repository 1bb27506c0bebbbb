"""Crossings of a step's cubic, defined once: the search and the root refiner.

Plain scalar functions of floats, valid Python and valid numba alike: the numpy
driver runs them in the interpreter for the rows that may cross in a step
(:func:`vecmech.events.transitions`), and the compiled lanes compile the same
functions (:mod:`vecmech.compiled.roots`, through
:func:`numba.extending.register_jitable`). Divisions are guarded, so a zero
denominator gives what the compiled arithmetic gives (a point outside the
bracket) instead of an exception.

``g(s) = c0 + c1 s + c2 s² + c3 s³`` on ``s in [0, 1]`` is the event function along
the step's cubic Hermite interpolant (:func:`vecmech.events.hermite_coefficients`).
Its turning points cut ``[0, 1]`` into up to three monotone pieces; a piece whose
ends lie on different sides holds one crossing, refined by :func:`refine`. A value
of exactly zero counts as the lower side for events and as the upper side for
walls (``zero_above``).
"""

from __future__ import annotations

import math
from typing import Any

__all__ = [
    "BRACKET", "UNRESOLVED", "cubic", "first_crossing", "hermite", "reach", "refine",
    "turning_points", "unresolved",
]  # fmt: skip

#: Brackets are refined until they are this narrow (2**-60), their ends are
#: neighbouring floats, or the cubic is exactly zero at a point on the new side:
#: a point on the new side within the cubic's rounding of the crossing.
BRACKET = 2.0**-60


def hermite(g0: Any, v0: Any, g1: Any, v1: Any, h: float) -> tuple[Any, Any, Any, Any]:
    """The power-basis coefficients ``(c0, c1, c2, c3)`` of the cubic Hermite
    interpolant on ``s in [0, 1]`` through the values ``g0``, ``g1`` and the time
    derivatives ``v0``, ``v1`` at a step's ends (step length ``h``); floats or
    arrays of one shape alike."""
    return (
        g0,
        h * v0,
        3.0 * (g1 - g0) - h * (2.0 * v0 + v1),
        2.0 * (g0 - g1) + h * (v0 + v1),
    )


#: A method's own step to a crossing found on the step's cubic that ends farther
#: from the plane than this fraction of how far the level moves in the step says
#: that the step does not resolve the motion: the crossing is the interpolant's,
#: not the method's, and the event is not reported.
UNRESOLVED = 0.25


def unresolved(g_re: float, g0: float, g1: float, v0: float, v1: float, h: float) -> float:
    """How far the method's step to a crossing ends from the plane (its level
    ``g_re``), as a fraction of the step's scale: the farther of the step's ends
    from the plane (levels ``g0``, ``g1``), plus how far the slower end's rate
    (``v0``, ``v1``; step ``h``) goes in a step. The step does not resolve the
    motion where this passes :data:`UNRESOLVED`. A resolved step gives rounding
    for a method exact on the forces, and the method's own error otherwise; an
    unstable one, whose end rate is the instability's, is not measured by it."""
    scale = max(abs(g0), abs(g1)) + h * min(abs(v0), abs(v1))
    return abs(g_re) / scale if scale > 0.0 else 0.0


def reach(h: float, v0: Any, v1: Any, g0: Any, g1: Any) -> Any:
    """How far the step's interpolant of ``g`` may go beyond ``[min(g0, g1),
    max(g0, g1)]``: on ``[0, 1]`` it is ``g0 H00 + g1 H01 + h v0 H10 + h v1 H11``
    with ``H00 + H01 = 1`` and ``|H10|, |H11| <= 4/27``, so within
    ``4/27 h (|v0| + |v1|)``. Returned with margins (0.15 > 4/27, and a relative
    one for rounding): a bound that lets a search skip the rows that cannot reach
    zero. Floats or arrays alike."""
    return 0.150000000001 * (h * (abs(v0) + abs(v1))) + 1e-12 * (abs(g0) + abs(g1))


def cubic(c0: float, c1: float, c2: float, c3: float, s: float) -> float:
    """``c0 + c1 s + c2 s² + c3 s³``, by Horner's rule."""
    return c0 + s * (c1 + s * (c2 + s * c3))


def turning_points(c1: float, c2: float, c3: float) -> tuple[float, float]:
    """The roots of ``g'(s)`` inside ``(0, 1)``, sorted, each 1.0 when absent.

    The quadratic's roots by the cancellation-free formula (``q = -(b +
    sign(b) sqrt(disc)) / 2``, roots ``q / a`` and ``c / q``); a quadratic
    coefficient below ``1e-14`` of the others is taken as zero (one root)."""
    a = 3.0 * c3
    b = 2.0 * c2
    cc = c1
    r1 = 1.0
    r2 = 1.0
    if abs(a) > 1e-14 * (abs(a) + abs(b) + abs(cc)):
        disc = b * b - 4.0 * a * cc
        if disc >= 0.0:
            q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
            r1 = q / a
            r2 = cc / q if q != 0.0 else 1.0
    elif b != 0.0:
        r1 = -cc / b
    if not (r1 > 0.0 and r1 < 1.0):
        r1 = 1.0
    if not (r2 > 0.0 and r2 < 1.0):
        r2 = 1.0
    if r2 < r1:
        return r2, r1
    return r1, r2


def _above(g: float, zero_above: bool) -> bool:
    return g >= 0.0 if zero_above else g > 0.0


def refine(
    c0: float,
    c1: float,
    c2: float,
    c3: float,
    lo: float,
    hi: float,
    flo: float,
    fhi: float,
    zero_above: bool,
) -> float:
    """Shrink the bracket ``[lo, hi]`` (``lo`` on the start side, ``hi`` on the
    other; ``flo``, ``fhi`` the cubic's values there) to :data:`BRACKET` and return
    ``hi``: a point on the new side at the crossing.

    The Illinois variant of regula falsi (Dowell & Jarratt, BIT 11, 1971): the
    secant through the bracket ends, with the value at an end that is kept twice
    in a row halved. When three steps have not halved the bracket the next one
    bisects, so it at least halves every four steps (at most 256 steps).

    A point where the cubic is exactly zero and that lies on the new side ends the
    bracket there: it is the crossing to within the cubic's own rounding. Without
    that stop the secant through a zero end returns that end, and the bracket
    closes by bisection alone, about 30 more steps that move the result by a few
    units in the last place at most. (Near a landing's root the evaluated cubic is
    exactly zero at many points: of a million one-step brackets of Euler-Cromer
    landings under gravity, 92% end this way, after 6 steps in the median (8 at
    the 90th percentile), against 10 in the median and 31 at the 90th percentile
    without the stop.)
    """
    start = _above(flo, zero_above)
    side = 0
    bis = False
    w3 = hi - lo  # the widths three and two steps back (w, below: one step back)
    w2 = w3
    for _ in range(256):
        w = hi - lo
        if not w > BRACKET:
            break
        mid = 0.5 * (lo + hi)
        x = mid if bis or fhi == flo else (lo * fhi - hi * flo) / (fhi - flo)
        if not (x > lo and x < hi):
            x = mid
            if not (x > lo and x < hi):  # the ends are neighbouring floats
                break
        fx = cubic(c0, c1, c2, c3, x)
        if _above(fx, zero_above) == start:  # x is on the start side: the new lo
            if side == -1:
                fhi = 0.5 * fhi
            lo, flo, side = x, fx, -1
        else:
            if side == 1:
                flo = 0.5 * flo
            hi, fhi, side = x, fx, 1
            if fx == 0.0:  # an exact zero on the new side ends the bracket
                break
        bis = hi - lo > 0.5 * w3
        w3, w2 = w2, w
    return hi


def first_crossing(
    c0: float,
    c1: float,
    c2: float,
    c3: float,
    g0: float,
    g1: float,
    zero_above: bool,
    down: bool,
    up: bool,
    piece: int,
) -> tuple[float, int, int]:
    """The first crossing of the watched directions on the monotone pieces from
    ``piece`` (0, 1 or 2) on: ``(s, direction, piece)``, direction -1 for down, +1
    for up; ``(-1.0, 0, 3)`` when there is none. ``g0``, ``g1`` are the exact end
    values (used instead of the cubic at 0 and 1)."""
    t1, t2 = turning_points(c1, c2, c3)
    ends = (0.0, t1, t2, 1.0)
    vals = (
        g0,
        g1 if t1 >= 1.0 else cubic(c0, c1, c2, c3, t1),
        g1 if t2 >= 1.0 else cubic(c0, c1, c2, c3, t2),
        g1,
    )
    for k in range(piece, 3):
        ga = _above(vals[k], zero_above)
        gb = _above(vals[k + 1], zero_above)
        if ga == gb or (ga and not down) or (not ga and not up):
            continue
        s = refine(c0, c1, c2, c3, ends[k], ends[k + 1], vals[k], vals[k + 1], zero_above)
        return s, (-1 if ga else 1), k
    return -1.0, 0, 3

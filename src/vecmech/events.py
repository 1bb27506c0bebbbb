"""Zero-crossing events and the step interpolant used to locate them.

An event is a function ``g`` of a particle's position whose sign change marks
a crossing; :class:`Plane` is ``g = x[axis] - value``. Over a step the
trajectory of each particle is represented by the cubic Hermite interpolant
through ``(x0, v0)`` and ``(x1, v1)``, which reproduces constant-acceleration
motion exactly. Crossings are found on each monotone piece of that cubic
(between its turning points), so two crossings inside one step are both seen,
and located to the last bit, or to a point where the cubic evaluates to exactly
zero (see :func:`_refine`). Zero counts as the lower side: a
crossing ``down`` goes from ``g > 0`` to ``g <= 0``, ``up`` the other way.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from .errors import ValidationError
from .system import System, check_finite

__all__ = ["Plane", "hermite_coefficients", "hermite_state", "transitions"]

FloatArray = NDArray[np.float64]
Direction = Literal["down", "up", "both"]
AXES = {"x": 0, "y": 1, "z": 2}


def hermite_coefficients(
    x0: FloatArray, v0: FloatArray, x1: FloatArray, v1: FloatArray, h: float
) -> FloatArray:
    """Power-basis coefficients of the cubic Hermite interpolant on ``s in [0, 1]``.

    Parameters
    ----------
    x0, v0, x1, v1 : ndarray, shape (...)
        End values and derivatives (w.r.t. time) of one component.
    h : float
        Step length.

    Returns
    -------
    ndarray, shape (..., 4)
        ``c`` with ``p(s) = c0 + c1 s + c2 s² + c3 s³``.
    """
    c0 = x0
    c1 = h * v0
    c2 = 3.0 * (x1 - x0) - h * (2.0 * v0 + v1)
    c3 = 2.0 * (x0 - x1) + h * (v0 + v1)
    return np.stack([c0, c1, c2, c3], axis=-1)


def hermite_state(
    x0: FloatArray, v0: FloatArray, x1: FloatArray, v1: FloatArray, h: float, s: float
) -> tuple[FloatArray, FloatArray]:
    """Interpolated position and velocity at fraction ``s`` of the step (any shape)."""
    c = hermite_coefficients(x0, v0, x1, v1, h)
    pos = c[..., 0] + s * (c[..., 1] + s * (c[..., 2] + s * c[..., 3]))
    vel = (c[..., 1] + s * (2.0 * c[..., 2] + 3.0 * s * c[..., 3])) / h
    return pos, vel


def _poly(c: FloatArray, s: FloatArray) -> FloatArray:
    return np.asarray(c[:, 0] + s * (c[:, 1] + s * (c[:, 2] + s * c[:, 3])))


def _turning_points(c: FloatArray) -> FloatArray:
    """Roots of ``p'(s)`` in (0, 1), shape (m, 2), padded with 1.0, sorted."""
    a = 3.0 * c[:, 3]
    b = 2.0 * c[:, 2]
    cc = c[:, 1]
    out = np.ones((c.shape[0], 2))
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.abs(a) + np.abs(b) + np.abs(cc)
        quad = np.abs(a) > 1e-14 * scale
        disc = b * b - 4.0 * a * cc
        sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
        q = -0.5 * (b + np.copysign(sq, b))
        r1 = np.where(quad, q / a, np.where(b != 0, -cc / b, np.nan))
        r2 = np.where(quad, cc / q, np.nan)
    for j, r in enumerate((r1, r2)):
        ok = np.isfinite(r) & (r > 0.0) & (r < 1.0)
        out[:, j] = np.where(ok, r, 1.0)
    out.sort(axis=1)
    return out


#: Brackets are refined until they are this narrow (2**-60), their ends are
#: neighbouring floats, or the cubic is exactly zero at a point on the new side:
#: a point on the new side within the cubic's rounding of the crossing.
BRACKET = 2.0**-60


def _refine(
    c: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    flo: FloatArray,
    fhi: FloatArray,
    start_above: NDArray[np.bool_],
    above: Callable[[FloatArray], NDArray[np.bool_]],
) -> FloatArray:
    """Shrink brackets ``[lo, hi]`` of the cubics ``c (m, 4)`` (``lo`` on the start
    side, ``hi`` on the other; ``flo``, ``fhi`` their values) to :data:`BRACKET`
    and return ``hi``, shape ``(m,)``.

    The Illinois variant of regula falsi (Dowell & Jarratt, BIT 11, 1971): the
    secant through the bracket ends, with the value at an end that is kept twice
    in a row halved. When three steps have not halved the bracket the next one
    bisects, so it at least halves every four steps (at most 256 steps).

    A point where the cubic is exactly zero and that lies on the new side (a
    zero counts as the side ``above(0.0)`` says) ends its bracket there: it is
    the crossing to within the cubic's own rounding. Without that stop the
    secant through a zero end returns that end, and the bracket closes by
    bisection alone, about 30 more steps that move the result by a few units in
    the last place at most. (Near a landing's root the evaluated cubic is
    exactly zero at many points: of a million one-step brackets of Euler-Cromer
    landings under gravity, 92% end this way, after 6 steps in the median (8 at
    the 90th percentile), against 10 in the median and 31 at the 90th
    percentile without the stop.)

    The compiled twin :func:`vecmech.kernels.lanes._refine` does the same
    arithmetic, row by row.
    """
    lo, hi, flo, fhi = lo.copy(), hi.copy(), flo.astype(float), fhi.astype(float)
    side = np.zeros(lo.shape, dtype=np.int64)
    bis = np.zeros(lo.shape, dtype=bool)
    live = np.ones(lo.shape, dtype=bool)
    w3 = hi - lo  # the widths three and two steps back (w, below: one step back)
    w2 = w3.copy()
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(256):
            w = hi - lo
            live &= w > BRACKET
            mid = 0.5 * (lo + hi)
            x = np.where(bis, mid, (lo * fhi - hi * flo) / (fhi - flo))
            x = np.where((x > lo) & (x < hi), x, mid)
            live &= (x > lo) & (x < hi)
            if not live.any():
                break
            fx = _poly(c, x)
            keep_lo = above(fx) == start_above  # x is on the start side: it is the new lo
            to_lo, to_hi = live & keep_lo, live & ~keep_lo
            fhi = np.where(to_lo & (side == -1), 0.5 * fhi, fhi)
            flo = np.where(to_hi & (side == 1), 0.5 * flo, flo)
            lo, flo = np.where(to_lo, x, lo), np.where(to_lo, fx, flo)
            hi, fhi = np.where(to_hi, x, hi), np.where(to_hi, fx, fhi)
            side = np.where(to_lo, -1, np.where(to_hi, 1, side))
            bis = np.where(live, hi - lo > 0.5 * w3, bis)
            w3, w2 = np.where(live, w2, w3), np.where(live, w, w2)
            live &= ~(to_hi & (fx == 0.0))  # an exact zero on the new side ends it
    return hi


def transitions(
    c: FloatArray,
    g0: FloatArray,
    g1: FloatArray,
    *,
    zero_above: bool,
    want_down: bool,
    want_up: bool,
) -> list[tuple[int, float, int]]:
    """All side changes of the cubics ``g(s)`` over ``s in [0, 1]``.

    Parameters
    ----------
    c : ndarray, shape (m, 4)
        Coefficients of ``g`` (already shifted so the threshold is zero).
    g0, g1 : ndarray, shape (m,)
        Exact end values (used instead of the polynomial at ``s = 0`` and ``1``).
    zero_above : bool
        Whether ``g = 0`` counts as the upper side (walls: being on the wall is
        inside) or the lower side (events).
    want_down, want_up : bool
        Which directions to report.

    Returns
    -------
    list of (row, s, direction)
        ``direction`` is -1 for down, +1 for up; sorted by row then ``s``. ``s``
        is a point on the new side at the crossing: the first such point to the
        last bit, or one where the cubic evaluates to exactly zero.
    """
    m = c.shape[0]
    if m == 0:
        return []
    tp = _turning_points(c)
    brk = np.empty((m, 4))
    brk[:, 0] = 0.0
    brk[:, 1:3] = tp
    brk[:, 3] = 1.0
    g = np.empty((m, 4))
    g[:, 0] = g0
    g[:, 1] = _poly(c, tp[:, 0])
    g[:, 2] = _poly(c, tp[:, 1])
    g[:, 3] = g1
    g[:, 1:3] = np.where(brk[:, 1:3] >= 1.0, g1[:, None], g[:, 1:3])

    def above(val: FloatArray) -> NDArray[np.bool_]:
        return np.asarray(val >= 0.0 if zero_above else val > 0.0)

    found: list[tuple[int, float, int]] = []
    for k in range(3):
        ga, gb = above(g[:, k]), above(g[:, k + 1])
        change = ga != gb
        if not want_down:
            change &= ~ga
        if not want_up:
            change &= ga
        rows = np.nonzero(change)[0]
        if rows.size == 0:
            continue
        lo = brk[rows, k].copy()
        hi = brk[rows, k + 1].copy()
        start_above = ga[rows]
        hi = _refine(c[rows], lo, hi, g[rows, k], g[rows, k + 1], start_above, above)
        for r, s, up in zip(rows, hi, ~start_above, strict=True):
            found.append((int(r), float(s), 1 if up else -1))
    found.sort()
    return found


@dataclass
class Plane:
    """Event: a particle's coordinate along ``axis`` crosses ``value``.

    Parameters
    ----------
    name : str
    axis : {"x", "y", "z"} or int
    value : float
        Position of the plane (m).
    direction : {"down", "up", "both"}
        ``down``: from above ``value`` to at or below it.
    terminal : bool
        End the whole run at the first crossing.
    freeze : bool
        Stop only the particle that crossed, where the event put it.
    locate : {"exact", "step"}
        ``exact`` locates the crossing inside the step; ``step`` is the chapter's
        rule: stop at the first step past the plane and report that step's state.
    particles : sequence of str, optional
        Watch these particles only (default: all).
    """

    name: str
    axis: str | int = "y"
    value: float = 0.0
    direction: Direction = "down"
    terminal: bool = False
    freeze: bool = False
    locate: Literal["exact", "step"] = "exact"
    particles: Sequence[str] | None = None
    axis_index: int = field(init=False, default=0)
    rows: NDArray[np.intp] = field(init=False, default_factory=lambda: np.zeros(0, np.intp))

    def bind(self, system: System, label: str = "events") -> None:
        """Check the event against ``system`` and resolve particle names."""
        if isinstance(self.axis, str):
            if self.axis not in AXES:
                raise ValidationError(
                    f"{label}.axis", f"must be 'x', 'y' or 'z', got {self.axis!r}"
                )
            ax = AXES[self.axis]
        else:
            ax = int(self.axis)
        if not 0 <= ax < system.d:
            raise ValidationError(
                f"{label}.axis",
                f"axis {self.axis!r} does not exist in {system.d} dimension(s)",
            )
        self.axis_index = ax
        self.value = check_finite(self.value, f"{label}.value")
        if self.direction not in ("down", "up", "both"):
            raise ValidationError(
                f"{label}.direction", f"must be 'down', 'up' or 'both', got {self.direction!r}"
            )
        if self.locate not in ("exact", "step"):
            raise ValidationError(
                f"{label}.locate", f"must be 'exact' or 'step', got {self.locate!r}"
            )
        if self.terminal and self.freeze:
            raise ValidationError(
                f"{label}.freeze", "an event is either terminal or freezing, not both"
            )
        self.rows = (
            np.arange(system.n, dtype=np.intp)
            if self.particles is None
            else system.indices(list(self.particles), f"{label}.particles")
        )

    @property
    def wants(self) -> tuple[bool, bool]:
        """(down, up) directions reported."""
        return self.direction in ("down", "both"), self.direction in ("up", "both")

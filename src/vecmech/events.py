"""Zero-crossing events and the step interpolant used to locate them.

An event is a function ``g`` of a particle's position whose sign change marks
a crossing; :class:`Plane` is ``g = n · x - value``, ``n`` a unit normal (an
axis, or any direction). Over a step the
trajectory of each particle is represented by the cubic Hermite interpolant
through ``(x0, v0)`` and ``(x1, v1)``, which reproduces constant-acceleration
motion exactly. Crossings are found on each monotone piece of that cubic
(between its turning points), so two crossings inside one step are both seen,
and located to the last bit, or to a point where the cubic evaluates to exactly
zero (see :mod:`vecmech.roots`). Zero counts as the lower side: a
crossing ``down`` goes from ``g > 0`` to ``g <= 0``, ``up`` the other way.

A method with a dense output of its own (IAS15's polynomial) is located on that
instead (:func:`dense_transitions`): its long steps are not cubics.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import ValidationError
from .roots import first_crossing, hermite
from .system import System, as_floats, check_finite

__all__ = ["Plane", "dense_transitions", "hermite_coefficients", "hermite_state", "transitions"]

FloatArray = NDArray[np.float64]
Direction = Literal["down", "up", "both"]
AXES = {"x": 0, "y": 1, "z": 2}


def hermite_coefficients(
    x0: FloatArray, v0: FloatArray, x1: FloatArray, v1: FloatArray, h: float
) -> FloatArray:
    """Power-basis coefficients of the cubic Hermite interpolant on ``s in [0, 1]``
    (:func:`vecmech.roots.hermite`, stacked).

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
    return np.stack(hermite(x0, v0, x1, v1, h), axis=-1)


def hermite_state(
    x0: FloatArray, v0: FloatArray, x1: FloatArray, v1: FloatArray, h: float, s: float
) -> tuple[FloatArray, FloatArray]:
    """Interpolated position and velocity at fraction ``s`` of the step (any shape)."""
    c = hermite_coefficients(x0, v0, x1, v1, h)
    pos = c[..., 0] + s * (c[..., 1] + s * (c[..., 2] + s * c[..., 3]))
    vel = (c[..., 1] + s * (2.0 * c[..., 2] + 3.0 * s * c[..., 3])) / h
    return pos, vel


def _may_cross(c: FloatArray, g0: FloatArray, g1: FloatArray) -> NDArray[np.intp]:
    """Rows whose cubic may reach both sides of zero on ``[0, 1]``: on it
    ``|g(s) - c0| <= |c1| + |c2| + |c3|``, so a row whose bounds (with its exact end
    values, and a margin for the cubic's rounding) stay on one side cannot cross."""
    with np.errstate(invalid="ignore"):
        spread = np.abs(c[:, 1]) + np.abs(c[:, 2]) + np.abs(c[:, 3])
        margin = 1e-12 * (np.abs(c[:, 0]) + spread) + 1e-300
        lo = np.minimum(np.minimum(g0, g1), c[:, 0] - spread)
        hi = np.maximum(np.maximum(g0, g1), c[:, 0] + spread)
        return np.nonzero((lo <= margin) & (hi >= -margin))[0]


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

    The rows that may cross (a cheap bound, for whole arrays) go to
    :func:`vecmech.roots.first_crossing`, the one definition of the search and
    the refiner, which the compiled lanes run too.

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
    rows = _may_cross(c, g0, g1)
    found: list[tuple[int, float, int]] = []
    for r, (c0, c1, c2, c3), a, b in zip(
        rows.tolist(), c[rows].tolist(), g0[rows].tolist(), g1[rows].tolist(), strict=True
    ):
        piece = 0
        while piece < 3:
            s, dirn, piece = first_crossing(
                c0, c1, c2, c3, a, b, zero_above, want_down, want_up, piece
            )
            if dirn == 0:
                break
            found.append((r, s, dirn))
            piece += 1
    return found


def _along(a: FloatArray, unit: FloatArray) -> FloatArray:
    """``a · unit`` over the last axis, summed component by component in order
    (the compiled lanes sum it so; a BLAS product may fuse or reorder)."""
    out = a[..., 0] * unit[0]
    for j in range(1, unit.shape[0]):
        out = out + a[..., j] * unit[j]
    return np.asarray(out)


def _unit_normal(normal: ArrayLike, d: int, label: str) -> tuple[FloatArray, int]:
    """The unit vector along ``normal`` and the axis it lies along (-1 if none):
    a normal along a positive axis is that axis exactly."""
    n = as_floats(normal, label)
    if n.shape != (d,):
        raise ValidationError(label, f"must be a vector of {d} numbers, got shape {n.shape}")
    if not np.all(np.isfinite(n)):
        raise ValidationError(label, f"must be finite numbers, got {n.tolist()}")
    length = float(np.linalg.norm(n))
    if not length > 0.0:
        raise ValidationError(label, "must not be the zero vector")
    along = np.nonzero(n)[0]
    if along.size == 1 and n[along[0]] > 0:
        return _axis_unit(d, int(along[0])), int(along[0])
    return n / length, -1


def _axis_unit(d: int, axis: int) -> FloatArray:
    """The unit vector along ``axis``, shape (d,)."""
    unit = np.zeros(d)
    unit[axis] = 1.0
    return unit


@dataclass
class Plane:
    """Event: a particle crosses a plane, ``g(x) = n · x - value`` changes sign.

    The plane is normal to a coordinate axis (``axis``, the default ``y``) or to
    any direction (``normal``): ``n`` is the unit vector along it, and ``value``
    the plane's signed distance from the origin along ``n`` (for an axis, the
    coordinate). "Up" is along ``n``: a ground sloping at angle ``a`` in 2-D is
    ``normal=[-sin a, cos a]``, ``value=0``.

    Parameters
    ----------
    name : str
    axis : {"x", "y", "z"} or int, optional
        The plane is normal to this axis (default ``y``; not with ``normal``).
    value : float
        Position of the plane (m).
    direction : {"down", "up", "both"}
        ``down``: from above ``value`` to at or below it (against ``n``).
    terminal : bool
        End the whole run at the first crossing.
    freeze : bool
        Stop only the particle that crossed, where the event put it.
    locate : {"exact", "step"}
        ``exact`` locates the crossing inside the step; ``step`` is the chapter's
        rule: stop at the first step past the plane and report that step's state.
    particles : sequence of str, optional
        Watch these particles only (default: all).
    normal : array_like, shape (d,), optional
        The plane's normal, any non-zero length (not with ``axis``). A normal
        along a positive axis is that axis's plane.
    """

    name: str
    axis: str | int | None = None
    value: float = 0.0
    direction: Direction = "down"
    terminal: bool = False
    freeze: bool = False
    locate: Literal["exact", "step"] = "exact"
    particles: Sequence[str] | None = None
    normal: ArrayLike | None = None
    #: The axis of a plane normal to one (``x[axis]`` is ``g + value``), or -1.
    axis_index: int = field(init=False, default=0)
    #: The unit normal ``n``, shape (d,).
    unit: FloatArray = field(init=False, default_factory=lambda: np.zeros(0))
    rows: NDArray[np.intp] = field(init=False, default_factory=lambda: np.zeros(0, np.intp))

    def bind(self, system: System, label: str = "events") -> None:
        """Check the event against ``system`` and resolve particle names."""
        if self.normal is None:
            self.axis_index = self._axis(system.d, label)
            self.unit = _axis_unit(system.d, self.axis_index)
        else:
            if self.axis is not None:
                raise ValidationError(f"{label}.normal", "give `axis` or `normal`, not both")
            self.unit, self.axis_index = _unit_normal(self.normal, system.d, f"{label}.normal")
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

    def _axis(self, d: int, label: str) -> int:
        axis = "y" if self.axis is None else self.axis
        if isinstance(axis, str):
            if axis not in AXES:
                raise ValidationError(f"{label}.axis", f"must be 'x', 'y' or 'z', got {axis!r}")
            ax = AXES[axis]
        else:
            ax = int(axis)
        if not 0 <= ax < d:
            raise ValidationError(
                f"{label}.axis", f"axis {axis!r} does not exist in {d} dimension(s)"
            )
        return ax

    def level(self, x: FloatArray) -> FloatArray:
        """``g = n · x - value`` for positions ``x (..., d)``, shape ``(...)``."""
        if self.axis_index >= 0:
            return np.asarray(x[..., self.axis_index] - self.value)
        return np.asarray(_along(x, self.unit) - self.value)

    def rate(self, v: FloatArray) -> FloatArray:
        """``dg/dt = n · v`` for velocities ``v (..., d)``, shape ``(...)``."""
        if self.axis_index >= 0:
            return np.asarray(v[..., self.axis_index])
        return _along(v, self.unit)

    def place(self, x: FloatArray) -> None:
        """Put the position ``x (d,)`` on the plane, in place: the coordinate set to
        ``value`` for an axis plane, the projection along ``n`` otherwise."""
        if self.axis_index >= 0:
            x[self.axis_index] = self.value
        else:
            x -= self.level(x) * self.unit

    @property
    def wants(self) -> tuple[bool, bool]:
        """(down, up) directions reported."""
        return self.direction in ("down", "both"), self.direction in ("up", "both")


#: The pieces a step is cut into to look for side changes on a dense output.
DENSE_SAMPLES = 16


def dense_transitions(
    level: Callable[[float], FloatArray],
    g0: FloatArray,
    g1: FloatArray,
    *,
    zero_above: bool,
    want_down: bool,
    want_up: bool,
) -> list[tuple[int, float, int]]:
    """The side changes of ``m`` levels along a method's own dense output, as
    :func:`transitions` gives them for cubics.

    The step is cut into :data:`DENSE_SAMPLES` equal pieces; a piece whose ends
    lie on different sides holds a crossing, which bisection narrows to adjacent
    floating-point fractions (the first one past the crossing is reported). Two
    crossings inside one piece cancel and are not seen.

    Parameters
    ----------
    level : callable
        ``level(s)``: the levels of the rows at fraction ``s``, shape ``(m,)``.
    g0, g1 : ndarray, shape (m,)
        Exact end values.
    zero_above, want_down, want_up : bool
        As for :func:`transitions`.

    Returns
    -------
    list of (row, s, direction)
        Sorted by row then ``s``.
    """
    fractions = np.linspace(0.0, 1.0, DENSE_SAMPLES + 1)
    levels = [g0, *(level(float(f)) for f in fractions[1:-1]), g1]
    above = [(g >= 0) if zero_above else (g > 0) for g in levels]
    out: list[tuple[int, float, int]] = []
    for k in range(DENSE_SAMPLES):
        for r in np.nonzero(above[k] != above[k + 1])[0]:
            down = bool(above[k][r])
            if (down and want_down) or (not down and want_up):
                s = _bisect(level, int(r), fractions[k], fractions[k + 1], down, zero_above)
                out.append((int(r), s, -1 if down else 1))
    return sorted(out)


def _bisect(
    level: Callable[[float], FloatArray],
    r: int,
    lo: float,
    hi: float,
    was_above: bool,
    zero_above: bool,
) -> float:
    """The first fraction past row ``r``'s crossing in ``[lo, hi]`` (``lo`` on the
    old side, ``hi`` on the new), to adjacent floating-point numbers."""
    for _ in range(64):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        g = float(level(mid)[r])
        if ((g >= 0) if zero_above else (g > 0)) == was_above:
            lo = mid
        else:
            hi = mid
    return float(hi)

"""Shapes a particle can be held on: a plane of any orientation, a sphere (a
circle in two dimensions) and a cylinder, in one registry (:data:`SHAPES`).

A shape is its signed distance ``d(x)`` (m), positive on the side its normal
points to ("outside"), its unit normal ``n(x) = ∇d`` and its bending
``vᵀ ∇²d v`` at a velocity ``v`` (m/s², what ``d''`` has beside the
acceleration's normal part). These three are all that a surface constraint
(:class:`vecmech.constraints.Surface`) needs of it; a new shape is a class
here and a line in :data:`SHAPES`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import SimulationError, ValidationError
from .system import check_positive, check_vector

__all__ = ["SHAPES", "Cylinder", "Plane", "Shape", "Sphere", "shape_from"]

FloatArray = NDArray[np.float64]


class Shape:
    """A surface in ``d`` dimensions: its signed distance, normal and bending.

    Subclasses set ``kind``, check their parameters in :meth:`bind` and give
    :meth:`distance`, :meth:`normal` and :meth:`bending` of one point ``x (d,)``.
    """

    kind: ClassVar[str] = ""
    #: Its parameters, in the constructor's order (the scenario table's keys).
    keys: ClassVar[tuple[str, ...]] = ()

    def bind(self, d: int, at: str) -> None:
        """Check the parameters in ``d`` dimensions; errors name ``at.<key>``."""
        raise NotImplementedError

    def distance(self, x: FloatArray) -> float:
        """The signed distance of ``x`` (m): positive outside."""
        raise NotImplementedError

    def normal(self, x: FloatArray) -> FloatArray:
        """The unit outward normal at (the foot of) ``x``, shape ``(d,)``."""
        raise NotImplementedError

    def bending(self, x: FloatArray, v: FloatArray) -> float:
        """``vᵀ ∇²d(x) v`` (m/s²); zero for a plane."""
        raise NotImplementedError

    def scale(self, x: FloatArray) -> float:
        """A length to measure the distance's rounding against (m), from the point ``x``."""
        return max(1.0, float(np.max(np.abs(x))))


class Plane(Shape):
    """The plane through ``point`` with outward ``normal`` (normalised if not unit;
    a zero normal is refused): ``d = n · (x - point)``. A line in two dimensions.

    Parameters
    ----------
    point : array_like, shape (d,)
        A point of the plane (m).
    normal : array_like, shape (d,)
        Its outward direction.
    """

    kind = "plane"
    keys = ("point", "normal")

    def __init__(self, point: ArrayLike, normal: ArrayLike) -> None:
        self.point, self.normal_in = point, normal
        self._p = self._n = np.zeros(0)

    def bind(self, d: int, at: str) -> None:
        self._p = check_vector(self.point, d, f"{at}.point")
        n = check_vector(self.normal_in, d, f"{at}.normal")
        size = math.sqrt(float(n @ n))
        if size == 0.0:
            raise ValidationError(f"{at}.normal", "must not be zero: it gives the outward side")
        self._n = n / size

    def distance(self, x: FloatArray) -> float:
        return float(self._n @ (x - self._p))

    def normal(self, x: FloatArray) -> FloatArray:
        return self._n

    def bending(self, x: FloatArray, v: FloatArray) -> float:
        return 0.0

    def scale(self, x: FloatArray) -> float:
        return max(super().scale(x), float(np.max(np.abs(self._p))))

    def __repr__(self) -> str:
        return f"Plane(point={self.point!r}, normal={self.normal_in!r})"


class _Round(Shape):
    """A shape at a distance ``radius`` from a centre (a point, or an axis):
    ``d = |r| - radius`` for ``r`` the point's offset from the centre across what
    the shape leaves free (:meth:`_across`: nothing for a sphere, the axis for a
    cylinder); its normal ``r̂`` and bending ``(|u|² - (r̂ · u)²) / |r|`` for the
    velocity's part ``u`` across it."""

    _r = math.nan

    def _origin(self) -> FloatArray:
        raise NotImplementedError

    def _across(self, u: FloatArray) -> FloatArray:
        return u

    def _offset(self, x: FloatArray) -> tuple[FloatArray, float]:
        return _off_axis(self._across(np.asarray(x - self._origin())))

    def distance(self, x: FloatArray) -> float:
        return self._offset(x)[1] - self._r

    def normal(self, x: FloatArray) -> FloatArray:
        return self._offset(x)[0]

    def bending(self, x: FloatArray, v: FloatArray) -> float:
        n, size = self._offset(x)
        u = self._across(v)
        along = float(n @ u)
        return (float(u @ u) - along * along) / size

    def scale(self, x: FloatArray) -> float:
        return max(self._r, float(np.max(np.abs(self._origin()))))


class Sphere(_Round):
    """The sphere of ``radius`` about ``center`` (a circle in two dimensions):
    ``d = |x - center| - radius``.

    Parameters
    ----------
    center : array_like, shape (d,)
        (m)
    radius : float
        Positive (m).
    """

    kind = "sphere"
    keys = ("center", "radius")

    def __init__(self, center: ArrayLike, radius: float) -> None:
        self.center, self.radius = center, radius
        self._c = np.zeros(0)

    def bind(self, d: int, at: str) -> None:
        self._c = check_vector(self.center, d, f"{at}.center")
        self._r = check_positive(self.radius, f"{at}.radius")

    def _origin(self) -> FloatArray:
        return self._c

    def __repr__(self) -> str:
        return f"Sphere(center={self.center!r}, radius={self.radius!r})"


class Cylinder(_Round):
    """The infinite circular cylinder of ``radius`` about the line through ``point``
    along ``axis`` (three dimensions only): ``d = |r⊥| - radius``, ``r⊥`` the part
    of ``x - point`` across the axis.

    Parameters
    ----------
    point : array_like, shape (3,)
        A point of the axis (m).
    axis : array_like, shape (3,)
        Its direction (normalised; zero refused).
    radius : float
        Positive (m).
    """

    kind = "cylinder"
    keys = ("point", "axis", "radius")

    def __init__(self, point: ArrayLike, axis: ArrayLike, radius: float) -> None:
        self.point, self.axis, self.radius = point, axis, radius
        self._p = self._a = np.zeros(0)

    def bind(self, d: int, at: str) -> None:
        if d != 3:
            raise ValidationError(
                f"{at}.kind", f"a cylinder needs 3 dimensions (dimensions = {d}); in 2 use a sphere"
            )
        self._p = check_vector(self.point, d, f"{at}.point")
        a = check_vector(self.axis, d, f"{at}.axis")
        size = math.sqrt(float(a @ a))
        if size == 0.0:
            raise ValidationError(f"{at}.axis", "must not be zero: it gives the axis' direction")
        self._a = a / size
        self._r = check_positive(self.radius, f"{at}.radius")

    def _origin(self) -> FloatArray:
        return self._p

    def _across(self, u: FloatArray) -> FloatArray:
        return np.asarray(u - (self._a @ u) * self._a)

    def __repr__(self) -> str:
        return f"Cylinder(point={self.point!r}, axis={self.axis!r}, radius={self.radius!r})"


def _off_axis(r: FloatArray) -> tuple[FloatArray, float]:
    """``r / |r|`` and ``|r|``; at the centre (or on the axis) the normal is undefined
    and the run fails."""
    size = math.sqrt(float(r @ r))
    if size == 0.0:
        raise SimulationError(
            "a particle reached the centre of its surface, where it has no normal",
            t=math.nan,
            step=-1,
            particle=None,
        )
    return r / size, size


#: The shapes by their scenario ``kind``.
SHAPES: dict[str, type[Shape]] = {"plane": Plane, "sphere": Sphere, "cylinder": Cylinder}


def shape_from(spec: Mapping[str, Any], at: str) -> Shape:
    """The shape a scenario's ``shape = {kind = ..., ...}`` table describes;
    a missing or unknown key is an error naming it."""
    kind = spec.get("kind")
    if kind not in SHAPES:
        raise ValidationError(
            f"{at}.kind", f"must be one of {', '.join(map(repr, SHAPES))}, got {kind!r}"
        )
    cls = SHAPES[kind]
    wanted = cls.keys
    extra = sorted(set(spec) - {"kind", *wanted})
    if extra:
        raise ValidationError(f"{at}.{extra[0]}", f"is not a key of a {kind} (its keys: "
                              f"{', '.join(wanted)})")  # fmt: skip
    for key in wanted:
        if spec.get(key) is None:
            raise ValidationError(f"{at}.{key}", f"a {kind} needs `{key}`")
    return cls(*(spec[key] for key in wanted))

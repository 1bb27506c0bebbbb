"""Drag through a medium that may move (wind): linear (Stokes) and quadratic, each
law written once for the numpy and the compiled executors."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from ..system import System, check_positive, check_vector
from .base import FieldForce, FloatArray, Key, SpecReader, padded

__all__ = ["LinearDrag", "QuadraticDrag"]


def linear_law(P: Any, vx: Any, vy: Any, vz: Any) -> tuple[Any, Any, Any]:
    """``-c b (v - w)``: ``P = (c, wx, wy, wz, b, -, -)``."""
    c, b = P[0], P[4]
    return c * (-b * (vx - P[1])), c * (-b * (vy - P[2])), c * (-b * (vz - P[3]))


def quadratic_law(P: Any, vx: Any, vy: Any, vz: Any) -> tuple[Any, Any, Any]:
    """``-c k |v - w| (v - w)``: ``P = (c, wx, wy, wz, k, -, -)``."""
    c, k = P[0], P[4]
    rx = vx - P[1]
    ry = vy - P[2]
    rz = vz - P[3]
    s = np.sqrt(rx * rx + ry * ry + rz * rz)
    return c * (-k * s * rx), c * (-k * s * ry), c * (-k * s * rz)


class _Drag(FieldForce):
    """A drag of coefficient ``coef`` relative to the medium's velocity ``wind``."""

    velocity_dependent = True
    symbol = ""
    #: How its timescale is computed, for :meth:`step_limit`'s message.
    timescale = ""

    def __init__(
        self,
        coef: float,
        wind: ArrayLike | None = None,
        name: str | None = None,
        particles: Sequence[str] | None = None,
    ) -> None:
        super().__init__(name, particles)
        setattr(self, self.symbol, check_positive(coef, self.symbol, allow_zero=True))
        self._wind_in = wind
        self.wind: FloatArray = np.zeros(0)

    @classmethod
    def from_spec(cls, spec: SpecReader, name: str | None, particles: list[str] | None) -> _Drag:
        return cls(spec.number(cls.symbol), spec.vector("wind"), name, particles)

    def _check(self, system: System, field: str) -> None:
        self.wind = (
            np.zeros(system.d)
            if self._wind_in is None
            else check_vector(self._wind_in, system.d, f"{field}.wind")
        )

    def params(self) -> tuple[float, float, float, float, float, float]:
        return (*padded(self.wind), float(getattr(self, self.symbol)), 0.0, 0.0)

    @property
    def dissipative(self) -> bool:
        return not np.any(self.wind)

    def step_limits(self, m: FloatArray, v: FloatArray) -> tuple[FloatArray, str]:
        rows = slice(None) if self._idx is None else self._idx
        rate = self._rates(v[:, rows] - self.wind) * self.coefficients(rows) / m[rows]
        fastest = np.max(rate, axis=1, initial=0.0)
        with np.errstate(divide="ignore"):
            return np.where(fastest > 0, 1.0 / fastest, math.inf), self.timescale

    def _rates(self, relative: FloatArray) -> FloatArray:
        """The drag's coefficient times what it grows with, per record and particle,
        for the velocities relative to the air ``(k, n, d)``: shape ``(k, n)``."""
        raise NotImplementedError


class LinearDrag(_Drag):
    """Linear (Stokes) drag ``F = -b (v - w)``.

    Parameters
    ----------
    b : float
        Drag coefficient (kg/s), non-negative.
    wind : array_like, shape (d,), optional
        Velocity of the medium (m/s); default at rest.
    """

    kind = "linear_drag"
    law = linear_law
    symbol = "b"
    timescale = "m / b"
    b: float
    keys: ClassVar[dict[str, Key]] = {
        "b": Key("linear_drag", required=True, doc="the drag coefficient b in F = -b (v - wind)"),
        "wind": Key("velocity", vector=True, doc="the air's velocity (default still air)"),
    }

    def __init__(
        self,
        b: float,
        wind: ArrayLike | None = None,
        name: str | None = None,
        particles: Sequence[str] | None = None,
    ) -> None:
        super().__init__(b, wind, name, particles)

    def _rates(self, relative: FloatArray) -> FloatArray:
        return np.full(relative.shape[:2], self.b)


class QuadraticDrag(_Drag):
    """Quadratic drag ``F = -c |v - w| (v - w)``.

    Parameters
    ----------
    c : float
        Coefficient (kg/m), non-negative; ``c = ½ ρ C_d A``.
    wind : array_like, shape (d,), optional
        Velocity of the medium (m/s).
    """

    kind = "quadratic_drag"
    law = quadratic_law
    symbol = "c"
    timescale = "m / (c |v|) at the fastest"
    c: float
    keys: ClassVar[dict[str, Key]] = {
        "c": Key(
            "quadratic_drag",
            required=True,
            doc="the drag coefficient c in F = -c |u| u, u = v - wind",
        ),
        "wind": Key("velocity", vector=True, doc="the air's velocity (default still air)"),
    }

    def __init__(
        self,
        c: float,
        wind: ArrayLike | None = None,
        name: str | None = None,
        particles: Sequence[str] | None = None,
    ) -> None:
        super().__init__(c, wind, name, particles)

    def _rates(self, relative: FloatArray) -> FloatArray:
        return np.asarray(self.c * np.sqrt(np.einsum("knd,knd->kn", relative, relative)))

"""Hooke springs, between two particles or from a particle to a fixed anchor,
with damping along the spring's axis."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from ..errors import SimulationError, ValidationError
from ..system import System, check_positive, check_vector, link_ends
from .base import FloatArray, Force, Key, SpecReader

__all__ = ["Spring"]


class Spring(Force):
    """Hooke spring between two particles, or from one particle to a fixed anchor.

    ``F_a = -[k (|r| - L) + c (v_rel · r̂)] r̂`` with ``r = x_a - x_b`` (or
    ``x_a - anchor``), ``v_rel = v_a - v_b``; the other end gets ``-F_a``.
    Potential ``½ k (|r| - L)²``; the damping term ``c`` acts along the spring axis
    and appears in the work ledger.

    Parameters
    ----------
    k : float
        Stiffness (N/m), non-negative.
    between : (str, str), optional
        The two particles joined.
    particle : str, optional
        With ``anchor``: the particle tied to a fixed point.
    anchor : array_like, shape (d,), optional
    rest_length : float
        Natural length ``L`` (m), non-negative.
    damping : float
        Damping coefficient ``c`` along the axis (kg/s), non-negative.
    """

    kind = "spring"
    conservative = True
    selectable = False
    keys: ClassVar[dict[str, Key]] = {
        "k": Key("stiffness", required=True, doc="the spring constant"),
        "between": Key("names", doc="the two particles it joins"),
        "particle": Key("name", doc="or the one particle it ties to anchor"),
        "anchor": Key("length", vector=True, doc="the fixed end"),
        "rest_length": Key("length", default=0.0, doc="its rest length"),
        "damping": Key("linear_drag", default=0.0, doc="its damping coefficient"),
    }

    @classmethod
    def from_spec(cls, spec: SpecReader, name: str | None, particles: list[str] | None) -> Spring:
        k = spec.number("k")
        rl = spec.number("rest_length")
        damp = spec.number("damping")
        between, particle, anchor = spec.get("between"), spec.get("particle"), spec.get("anchor")
        f = spec.field
        if between is not None:
            if particle is not None or anchor is not None:
                raise ValidationError(
                    f"{f}.between", "give `between = [a, b]` or `particle` + `anchor`, not both"
                )
            if len(between) != 2 or between[0] == between[1]:
                raise ValidationError(
                    f"{f}.between", f"must name two different particles, got {between}"
                )
            return cls(k, between, rest_length=rl, damping=damp, name=name)
        if particle is None or anchor is None:
            missing = (
                "between"
                if particle is None and anchor is None
                else ("particle" if particle is None else "anchor")
            )
            raise ValidationError(
                f"{f}.{missing}", "a spring needs `between = [a, b]` or `particle` and `anchor`"
            )
        return cls(
            k,
            particle=particle,
            anchor=spec.vector("anchor"),
            rest_length=rl,
            damping=damp,
            name=name,
        )

    def __init__(
        self,
        k: float,
        between: Sequence[str] | None = None,
        *,
        particle: str | None = None,
        anchor: ArrayLike | None = None,
        rest_length: float = 0.0,
        damping: float = 0.0,
        name: str | None = None,
    ) -> None:
        super().__init__(name, None)
        self.k = check_positive(k, "k", allow_zero=True)
        self.rest_length = check_positive(rest_length, "rest_length", allow_zero=True)
        self.damping = check_positive(damping, "damping", allow_zero=True)
        self.velocity_dependent = self.damping > 0
        self.ends = link_ends(between, particle, anchor, "spring")
        self._anchor_in = anchor
        self.anchor: FloatArray = np.zeros(0)
        self._ia = 0
        self._ib = -1

    def bind(self, system: System, field: str = "forces") -> None:
        self._d = system.d
        label = "between" if len(self.ends) == 2 else "particle"
        idx = system.indices(self.ends, f"{field}.{label}")
        self._ia = int(idx[0])
        self._ib = int(idx[1]) if len(idx) == 2 else -1
        if self._anchor_in is not None:
            self.anchor = check_vector(self._anchor_in, system.d, f"{field}.anchor")

    def _axis(self, x: FloatArray) -> tuple[FloatArray, float]:
        other = x[self._ib] if self._ib >= 0 else self.anchor
        r = x[self._ia] - other
        return r, float(np.sqrt(r @ r))

    def force(self, t: float, x: FloatArray, v: FloatArray, m: FloatArray) -> FloatArray:
        r, length = self._axis(x)
        out = np.zeros_like(x)
        if length == 0.0:
            if self.rest_length == 0.0:
                return out  # F = -k r is zero; with L = 0 damping has no axis either
            raise SimulationError(
                f"spring {self.name!r} has zero length, so its direction is undefined",
                t=t,
                step=-1,
                particle=None,
            )
        rhat = r / length
        vrel = v[self._ia] - (v[self._ib] if self._ib >= 0 else 0.0)
        f = -self._tension(length, float(vrel @ rhat)) * rhat
        out[self._ia] = f
        if self._ib >= 0:
            out[self._ib] = -f
        return out

    def _tension(self, length: float, closing: float) -> float:
        """The force's magnitude along the axis, pulling the ends together, at
        ``length`` (m) with the ends separating at ``closing`` (m/s)."""
        return self.k * (length - self.rest_length) + self.damping * closing

    def parts(self) -> list[Force]:
        """A damped spring is its spring and its damping, two lines in the ledger:
        the spring's work is its potential's change, the damping's (named
        ``"<name> damping"``) the energy it took."""
        if self.damping == 0.0:
            return [self]
        pair = len(self.ends) == 2
        between = self.ends if pair else None
        particle, anchor = (None, None) if pair else (self.ends[0], self._anchor_in)
        L = self.rest_length
        return [
            Spring(self.k, between, particle=particle, anchor=anchor, rest_length=L,
                   name=self.name),
            SpringDamping(self.damping, between, particle=particle, anchor=anchor,
                          rest_length=L, name=f"{self.name} damping"),
        ]  # fmt: skip

    def terms(self, n: int) -> float:
        return 1.0  # one pair, or a particle and its anchor

    def step_limits(self, m: FloatArray, v: FloatArray) -> tuple[FloatArray, str]:
        inverse = 1.0 / m[self._ia] + (1.0 / m[self._ib] if self._ib >= 0 else 0.0)
        omega = math.sqrt(self.k * inverse)
        return np.full(v.shape[0], 2.0 / omega if omega > 0 else math.inf), "2 / ω"

    def potential(self, x: FloatArray, m: FloatArray) -> float:
        _, length = self._axis(x)
        stretch = np.float64(length - self.rest_length)  # overflows to inf, not an error
        return float(0.5 * self.k * stretch * stretch)


class SpringDamping(Spring):
    """The damping of a damped :class:`Spring` alone, ``F_a = -c (v_rel · r̂) r̂``
    along the same axis: the part of the spring that a ledger books apart (see
    :meth:`Spring.parts`). It stores no energy, and only takes it."""

    kind = "spring_damping"
    conservative = False
    keys: ClassVar[dict[str, Key]] = {}

    def __init__(
        self,
        damping: float,
        between: Sequence[str] | None = None,
        *,
        particle: str | None = None,
        anchor: ArrayLike | None = None,
        rest_length: float = 0.0,
        name: str | None = None,
    ) -> None:
        super().__init__(
            0.0, between, particle=particle, anchor=anchor, rest_length=rest_length,
            damping=damping, name=name,
        )  # fmt: skip

    def _tension(self, length: float, closing: float) -> float:
        return self.damping * closing

    def parts(self) -> list[Force]:
        return [self]

    @property
    def dissipative(self) -> bool:
        return True

    def potential(self, x: FloatArray, m: FloatArray) -> float:
        return 0.0

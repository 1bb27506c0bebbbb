"""Uniform fields: gravity near a surface (``F = m g``) and a constant force (the
chapter's wind), each defined once here: law, potential, parameters, scenario keys."""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from ..system import System, as_floats, check_vector
from .base import FieldForce, FloatArray, Force, Key, SpecReader, padded

__all__ = ["Constant", "UniformGravity"]


class UniformGravity(Force):
    """Uniform field ``F = m g``; potential ``U = -Σ m g·x``.

    Parameters
    ----------
    g : array_like, shape (d,)
        Gravitational acceleration (m/s²), e.g. ``[0, -9.81]``.
    """

    kind = "uniform_gravity"
    conservative = True
    per_particle = True
    keys: ClassVar[dict[str, Key]] = {
        "g": Key("acceleration", vector=True, required=True, doc="the acceleration of gravity")
    }

    @classmethod
    def from_spec(
        cls, spec: SpecReader, name: str | None, particles: list[str] | None
    ) -> UniformGravity:
        return cls(spec.vector("g"), name, particles)  # type: ignore[arg-type]

    def __init__(
        self, g: ArrayLike, name: str | None = None, particles: Sequence[str] | None = None
    ) -> None:
        super().__init__(name, particles)
        self.g = as_floats(g, "g")

    def _check(self, system: System, field: str) -> None:
        self.g = check_vector(self.g, system.d, f"{field}.g")

    def _evaluate(self, t: float, x: FloatArray, v: FloatArray, m: FloatArray) -> FloatArray:
        # m[:, None] * g, a column at a time: numpy's broadcast over a last axis of
        # two or three entries is several times slower on large batches
        out = np.empty(x.shape)
        for k in range(x.shape[1]):
            np.multiply(m, self.g[k], out=out[:, k])
        return out

    def _potential(self, x: FloatArray, m: FloatArray) -> float:
        return float(-np.sum(m * (x @ self.g)))

    def potential_history(
        self, X: FloatArray, m: FloatArray, mx: FloatArray | None = None
    ) -> FloatArray:
        """The potential at each of ``k`` recorded states ``X (k, n, d)``, shape
        ``(k,)``: :meth:`potential` at each, the same bits (the same products, each
        state's sum over the particles taken as that of one state). ``mx``, the
        states' ``Σ m x`` it once took, is no longer read (deprecated)."""
        if mx is not None:
            warnings.warn(
                "potential_history no longer reads mx; call it as potential_history(X, m)",
                DeprecationWarning,
                stacklevel=2,
            )
        if self._idx is None:
            return np.asarray(-np.sum(m * (X @ self.g), axis=1))
        i = self._idx
        return np.asarray(-np.sum(m[i] * (X[:, i] @ self.g), axis=1))

    def particle_work(self, m: FloatArray, x0: FloatArray, x1: FloatArray) -> FloatArray:
        """Work on each particle from ``x0`` to ``x1 (n, d)``: ``m g·x1 - m g·x0``,
        shape ``(n,)`` (zero where the field does not act)."""
        out = np.zeros(len(m))
        i = slice(None) if self._idx is None else self._idx
        out[i] = m[i] * (x1[i] @ self.g) - m[i] * (x0[i] @ self.g)
        return out


def constant_law(P: Any, vx: Any, vy: Any, vz: Any) -> tuple[Any, Any, Any]:
    """``c F``: ``P = (c, Fx, Fy, Fz, -, -, -)``."""
    return P[0] * P[1], P[0] * P[2], P[0] * P[3]


class Constant(FieldForce):
    """The same force vector on every particle it acts on (the chapter's wind).

    Reported without a potential: its work appears in the ledger.

    Parameters
    ----------
    force : array_like, shape (d,)
        Force (N).
    """

    kind = "constant"
    law = constant_law
    reads_velocity = False
    keys: ClassVar[dict[str, Key]] = {
        "force": Key("force", vector=True, required=True, doc="the force on each particle")
    }

    @classmethod
    def from_spec(cls, spec: SpecReader, name: str | None, particles: list[str] | None) -> Constant:
        return cls(spec.vector("force"), name, particles)  # type: ignore[arg-type]

    def __init__(
        self, force: ArrayLike, name: str | None = None, particles: Sequence[str] | None = None
    ) -> None:
        super().__init__(name, particles)
        self.vector = as_floats(force, "force")

    def _check(self, system: System, field: str) -> None:
        self.vector = check_vector(self.vector, system.d, f"{field}.force")

    def params(self) -> tuple[float, float, float, float, float, float]:
        return (*padded(self.vector), 0.0, 0.0, 0.0)

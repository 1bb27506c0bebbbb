"""Pairwise Newtonian gravity with Plummer softening: direct summation, by the
compiled kernels of :mod:`vecmech.kernels.gravity` or a whole-array numpy
reference."""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar, Literal

import numpy as np

from ..errors import SimulationError, ValidationError
from ..system import System, check_positive
from .base import FloatArray, Force, Key, SpecReader

__all__ = ["NewtonianGravity", "gravity_numpy"]


class NewtonianGravity(Force):
    """Pairwise Newtonian gravity with Plummer softening.

    ``F_i = Σ_j G m_i m_j (x_j - x_i) / (|x_j - x_i|² + ε²)^{3/2}``; each pair is
    computed once and applied with opposite signs, so the total momentum is
    conserved to rounding. Potential ``-Σ_{i<j} G m_i m_j / sqrt(r² + ε²)``.

    Parameters
    ----------
    G : float
        Gravitational constant, positive (SI: 6.674e-11 m³/(kg s²)).
    softening : float
        Plummer softening length ε (m), non-negative.
    backend : {"auto", "numba", "numpy"}
        ``auto`` uses the compiled kernel.
    """

    kind = "newtonian_gravity"
    conservative = True
    keys: ClassVar[dict[str, Key]] = {
        "G": Key("gravitational_constant", default=6.6743e-11),
        "softening": Key("length", default=0.0),
    }

    @classmethod
    def from_spec(
        cls, spec: SpecReader, name: str | None, particles: list[str] | None
    ) -> NewtonianGravity:
        return cls(spec.number("G", zero_ok=False), spec.number("softening"), name, particles)

    def __init__(
        self,
        G: float = 6.6743e-11,
        softening: float = 0.0,
        name: str | None = None,
        particles: Sequence[str] | None = None,
        backend: Literal["auto", "numba", "numpy"] = "auto",
    ) -> None:
        super().__init__(name, particles)
        self.G = check_positive(G, "G")
        self.softening = check_positive(softening, "softening", allow_zero=True)
        if backend not in ("auto", "numba", "numpy"):
            raise ValidationError("backend", f"must be 'auto', 'numba' or 'numpy', got {backend!r}")
        self.backend = backend

    def _check(self, system: System, field: str) -> None:
        if self.softening > 0:
            return
        x = np.ascontiguousarray(system.x if self._idx is None else system.x[self._idx])
        names = system.names if self._idx is None else [system.names[i] for i in self._idx]
        if x.shape[0] < 2:
            return
        # numba, imported when pairwise gravity is first used
        from ..kernels import gravity as kernels

        _, met = kernels.gravity_forces(x, np.ones(x.shape[0]), 1.0, 0.0)
        if not met:
            return
        order = np.lexsort(x.T[::-1])  # coincident rows end up next to each other
        same = np.all(x[order[1:]] == x[order[:-1]], axis=1)
        k = int(np.argmax(same))
        i, j = sorted((int(order[k]), int(order[k + 1])))
        raise ValidationError(
            f"{field}.softening",
            f"particles {names[i]!r} and {names[j]!r} start at the same point, where "
            "gravity with zero softening is infinite; move them apart or set a positive "
            "softening",
        )

    def _evaluate(self, t: float, x: FloatArray, v: FloatArray, m: FloatArray) -> FloatArray:
        x = np.ascontiguousarray(x)
        if self.backend == "numpy":
            out, met = gravity_numpy(x, m, self.G, self.softening**2)
        else:
            from ..kernels import gravity as kernels

            out, met = kernels.gravity_forces(x, m, self.G, self.softening**2)
        if met:
            raise SimulationError(
                "two particles met at one point under gravity with zero softening",
                t=t,
                step=-1,
            )
        return out

    def _potential(self, x: FloatArray, m: FloatArray) -> float:
        if self.backend != "numpy":
            from ..kernels import gravity as kernels

            return kernels.gravity_potential(x, m, self.G, self.softening**2)
        n = x.shape[0]
        if n < 2:
            return 0.0
        iu, ju = np.triu_indices(n, 1)
        d = x[ju] - x[iu]
        r = np.sqrt(np.sum(d * d, axis=1) + self.softening**2)
        return float(-self.G * np.sum(m[iu] * m[ju] / r))


def gravity_numpy(x: FloatArray, m: FloatArray, G: float, eps2: float) -> tuple[FloatArray, bool]:
    """Reference direct sum in whole-array numpy, ``O(n²)`` memory; also whether two
    particles sit at zero softened distance (then the forces are not computed)."""
    n = x.shape[0]
    if n < 2:
        return np.zeros_like(x), False
    iu, ju = np.triu_indices(n, 1)
    d = x[ju] - x[iu]  # (p, d), from i to j
    r2 = np.sum(d * d, axis=1) + eps2
    if r2.min() == 0.0:
        return np.zeros_like(x), True
    inv3 = G / (r2 * np.sqrt(r2))
    pair = d * (m[iu] * m[ju] * inv3)[:, None]
    out = np.zeros_like(x)
    for k in range(x.shape[1]):
        out[:, k] = np.bincount(iu, pair[:, k], n) - np.bincount(ju, pair[:, k], n)
    return out, False

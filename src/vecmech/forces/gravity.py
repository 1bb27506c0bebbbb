"""Pairwise Newtonian gravity with Plummer softening: direct summation (the
compiled kernels of :mod:`vecmech.compiled.gravity`, or a whole-array numpy
reference), or a Barnes-Hut tree (:mod:`vecmech.compiled.tree`) for many bodies."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import ClassVar, Literal, cast

import numpy as np

from ..errors import SimulationError, ValidationError
from ..system import System, check_positive
from .base import FloatArray, Force, Key, SpecReader

__all__ = ["TREE_MIN_BODIES", "NewtonianGravity", "gravity_numpy"]

#: The terms a body sums in the tree, per factor of two in the bodies' number
#: (a cost estimate, see :meth:`NewtonianGravity.terms`).
TREE_TERMS = 30.0
#: From this many bodies ``method="auto"`` takes the tree: about where a force
#: evaluation by the tree (theta 0.5, quadrupoles) takes as long as the direct sum
#: on the 2-core machine of the benchmarks (row 11c and a finer sweep, Plummer
#: spheres, medians of 41: the tree 0.8x the direct sum's speed at 1,000 bodies,
#: 0.9-1.1x at 2,000, 1.0-1.2x at 2,500 and 3,000, 1.4x at 4,000, 3.7x at 16,000).
TREE_MIN_BODIES = 2500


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
        ``auto`` uses the compiled kernel (for the direct sum).
    method : {"direct", "tree", "auto"}
        ``direct`` sums every pair (exact to rounding); ``tree`` walks a Barnes-Hut
        octree (O(n log n), approximate: an RMS relative force error of about
        2.4e-4 at ``theta`` 0.5 with quadrupoles and 9e-4 with monopoles alone, on
        a Plummer sphere of 30,000 bodies); ``auto`` takes the tree from
        :data:`TREE_MIN_BODIES` bodies (the measured crossover). The energy
        diagnostics use the same approximation's potential. Momentum is conserved
        exactly by the direct sum only.
    theta : float
        The tree's opening angle, in (0, 1]: a cell of side ``s`` is taken whole
        from farther than ``s / theta`` (plus the offset of its centre of mass).
    order : {0, 2}
        The tree's multipoles: 0, monopoles; 2, with quadrupoles (the default).
    """

    kind = "newtonian_gravity"
    conservative = True
    keys: ClassVar[dict[str, Key]] = {
        "G": Key("gravitational_constant", default=6.6743e-11),
        "softening": Key("length", default=0.0),
        "method": Key("choice"),
        "theta": Key("dimensionless", default=0.5),
        "order": Key("dimensionless", default=2.0),
    }

    @classmethod
    def from_spec(
        cls, spec: SpecReader, name: str | None, particles: list[str] | None
    ) -> NewtonianGravity:
        method = spec.get("method") or "direct"  # (checked by the constructor)
        return cls(
            spec.number("G", zero_ok=False),
            spec.number("softening"),
            name,
            particles,
            method=cast(Literal["direct", "tree", "auto"], method),
            theta=spec.number("theta"),
            order=spec.number("order"),
            field=spec.field,
        )

    def __init__(
        self,
        G: float = 6.6743e-11,
        softening: float = 0.0,
        name: str | None = None,
        particles: Sequence[str] | None = None,
        backend: Literal["auto", "numba", "numpy"] = "auto",
        method: Literal["direct", "tree", "auto"] = "direct",
        theta: float = 0.5,
        order: float = 2,
        *,
        field: str = "",
    ) -> None:
        super().__init__(name, particles)
        at = f"{field}." if field else ""
        self.G = check_positive(G, "G")
        self.softening = check_positive(softening, "softening", allow_zero=True)
        if backend not in ("auto", "numba", "numpy"):
            raise ValidationError("backend", f"must be 'auto', 'numba' or 'numpy', got {backend!r}")
        self.backend = backend
        if method not in ("direct", "tree", "auto"):
            raise ValidationError(
                f"{at}method", f"must be 'direct', 'tree' or 'auto', got {method!r}"
            )
        self.method = method
        if not (isinstance(theta, (int, float)) and 0.0 < theta <= 1.0):
            raise ValidationError(f"{at}theta", f"must be a number in (0, 1], got {theta!r}")
        self.theta = float(theta)
        if order not in (0, 2):
            raise ValidationError(
                f"{at}order", f"must be 0 (monopoles) or 2 (quadrupoles), got {order!r}"
            )
        self.order = int(order)

    def terms(self, n: int) -> float:
        """Every pair directly; the tree, about ``TREE_TERMS log2(n)`` cells and
        bodies a body (Barnes & Hut 1986: a body meets O(log n) cells)."""
        if self.uses_tree(n):
            return TREE_TERMS * n * math.log2(max(n, 2))
        return 0.5 * n * max(n - 1, 1)

    def uses_tree(self, n: int) -> bool:
        """Whether ``n`` bodies are summed by the tree (else directly)."""
        return self.method == "tree" or (self.method == "auto" and n >= TREE_MIN_BODIES)

    def _check(self, system: System, field: str) -> None:
        if self.softening > 0:
            return
        x = np.ascontiguousarray(system.x if self._idx is None else system.x[self._idx])
        names = system.names if self._idx is None else [system.names[i] for i in self._idx]
        if x.shape[0] < 2:
            return
        order = np.lexsort(x.T[::-1])  # coincident rows end up next to each other
        same = np.all(x[order[1:]] == x[order[:-1]], axis=1)
        if not same.any():
            return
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
        if self.uses_tree(x.shape[0]):
            from ..compiled import tree

            out, met = tree.tree_forces(x, m, self.G, self.softening**2, self.theta, self.order)
        elif self.backend == "numpy":
            out, met = gravity_numpy(x, m, self.G, self.softening**2)
        else:
            from ..compiled import gravity as kernels

            out, met = kernels.gravity_forces(x, m, self.G, self.softening**2)
        if met:
            raise SimulationError(
                "two particles met at one point under gravity with zero softening",
                t=t,
                step=-1,
            )
        return out

    def _potential(self, x: FloatArray, m: FloatArray) -> float:
        if self.uses_tree(x.shape[0]):
            from ..compiled import tree

            eps2 = self.softening**2
            return tree.tree_potential(x, m, self.G, eps2, self.theta, self.order)
        if self.backend != "numpy":
            from ..compiled import gravity as kernels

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

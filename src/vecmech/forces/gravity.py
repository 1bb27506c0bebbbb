"""Pairwise Newtonian gravity with Plummer softening: the inverse-square pair law
of :mod:`.pairs` with the masses as weights and ``G`` as the coupling."""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar, Literal

import numpy as np

from ..system import check_positive
from .base import FloatArray, Key
from .pairs import TREE_MIN_BODIES, TREE_TERMS, InverseSquare, pair_sum_numpy

__all__ = ["TREE_MIN_BODIES", "TREE_TERMS", "NewtonianGravity", "gravity_numpy"]


class NewtonianGravity(InverseSquare):
    """Pairwise Newtonian gravity with Plummer softening.

    ``F_i = Σ_j G m_i m_j (x_j - x_i) / (|x_j - x_i|² + ε²)^{3/2}``; each pair is
    computed once and applied with opposite signs, so the total momentum is
    conserved to rounding. Potential ``-Σ_{i<j} G m_i m_j / sqrt(r² + ε²)``.

    Parameters
    ----------
    G : float
        Gravitational constant, positive (SI: 6.674e-11 m³/(kg s²)).
    softening, backend, method, theta, order
        As for every inverse-square law: see :class:`vecmech.forces.pairs.InverseSquare`
        (``method="auto"`` takes the tree from :data:`TREE_MIN_BODIES` bodies, the
        measured crossover).
    """

    kind = "newtonian_gravity"
    what = "gravity"
    constant_key = "G"
    keys: ClassVar[dict[str, Key]] = {
        "G": Key("gravitational_constant", default=6.6743e-11, doc="the constant of gravitation"),
        "softening": Key("length", default=0.0, doc="the softening length"),
        "method": Key("choice", doc="direct, tree or auto"),
        "theta": Key("dimensionless", default=0.5, doc="the tree's opening angle"),
        "order": Key("dimensionless", default=2.0, doc="the tree's multipole order, 0 or 2"),
    }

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
        self.G = check_positive(G, "G")
        parts = None if particles is None else list(particles)
        super().__init__(softening, name, parts, backend, method, theta, order, field=field)

    @property
    def coupling(self) -> float:
        return self.G

    def weights(self, m: FloatArray) -> FloatArray:
        return m


def gravity_numpy(x: FloatArray, m: FloatArray, G: float, eps2: float) -> tuple[FloatArray, bool]:
    """Reference direct sum of gravity in whole-array numpy (see
    :func:`vecmech.forces.pairs.pair_sum_numpy`)."""
    return pair_sum_numpy(x, np.asarray(m), G, eps2)

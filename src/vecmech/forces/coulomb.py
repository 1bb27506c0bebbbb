"""The Coulomb force between charged particles: the inverse-square pair law of
:mod:`.pairs` with the charges as weights and ``-k`` as the coupling (like
charges repel)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar, Literal

import numpy as np

from ..system import System, check_positive
from .base import FloatArray, Key
from .pairs import InverseSquare

__all__ = ["COULOMB_K", "Coulomb"]

#: The Coulomb constant ``1 / (4 π ε0)`` (N m²/C², CODATA 2018).
COULOMB_K = 8.9875517923e9


class Coulomb(InverseSquare):
    """The Coulomb force between the particles' charges, with Plummer softening.

    ``F_i = -Σ_j k q_i q_j (x_j - x_i) / (|x_j - x_i|² + ε²)^{3/2}``: like charges
    repel, unlike attract; each pair computed once, so the total momentum is
    conserved to rounding by the direct sum. Potential ``Σ_{i<j} k q_i q_j /
    sqrt(r² + ε²)``. The charges are the particles' ``charge`` (C).

    Parameters
    ----------
    k : float
        The Coulomb constant, positive (SI: 8.9875517923e9 N m²/C²); ``k_e`` in a
        scenario file (where ``k`` is a spring's stiffness).
    softening, backend, method, theta, order
        As for every inverse-square law (:class:`vecmech.forces.pairs.InverseSquare`);
        the tree takes charges of one sign only.
    """

    kind = "coulomb"
    what = "the Coulomb force"
    constant_key = "k_e"
    keys: ClassVar[dict[str, Key]] = {
        "k_e": Key(
            "coulomb_constant", default=COULOMB_K, doc="the Coulomb constant"
        ),  # (`k` is a spring's)
        "softening": Key("length", default=0.0, doc="the softening length"),
        "method": Key("choice", doc="direct, tree or auto"),
        "theta": Key("dimensionless", default=0.5, doc="the tree's opening angle"),
        "order": Key("dimensionless", default=2.0, doc="the tree's multipole order, 0 or 2"),
    }

    def __init__(
        self,
        k: float = COULOMB_K,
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
        self.k = check_positive(k, "k")
        self._q: FloatArray = np.zeros(0)
        parts = None if particles is None else list(particles)
        super().__init__(softening, name, parts, backend, method, theta, order, field=field)

    def _check(self, system: System, field: str) -> None:
        self._q = system.q.copy() if self._idx is None else system.q[self._idx]
        super()._check(system, field)

    @property
    def coupling(self) -> float:
        return -self.k

    def weights(self, m: FloatArray) -> FloatArray:
        return self._q

"""The inverse-square pair law, written once: ``F_i = C w_i Σ_j w_j (x_j - x_i) /
(|x_j - x_i|² + ε²)^{3/2}`` over every pair of the particles it acts on, with
potential ``-C Σ_{i<j} w_i w_j / sqrt(r² + ε²)``.

A pair law is its weights ``w`` (each particle's mass, or its charge) and its
coupling ``C`` (``G`` for gravity, which attracts; ``-k`` for the Coulomb force,
under which like charges repel): :class:`InverseSquare` sums it by the direct sum
of :mod:`vecmech.compiled.gravity` (each pair once, momentum to rounding) or by
the Barnes-Hut tree of :mod:`vecmech.compiled.tree` (weights of one sign), and
:mod:`.gravity` and :mod:`.coulomb` give only their weights, coupling and words.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar, Literal, cast

import numpy as np
from numpy.typing import ArrayLike

from ..errors import SimulationError, ValidationError
from ..system import System, check_positive
from .base import FloatArray, Force, SpecReader

__all__ = ["TREE_MIN_BODIES", "TREE_TERMS", "InverseSquare", "field_numpy", "pair_sum_numpy"]

#: The terms a body sums in the tree, per factor of two in the bodies' number
#: (a cost estimate, see :meth:`InverseSquare.terms`).
TREE_TERMS = 30.0
#: From this many bodies ``method="auto"`` takes the tree: about where a force
#: evaluation by the tree (theta 0.5, quadrupoles) takes as long as the direct sum
#: on the 2-core machine of the benchmarks (row 11c and a finer sweep, Plummer
#: spheres, medians of 41: the tree 0.8x the direct sum's speed at 1,000 bodies,
#: 0.9-1.1x at 2,000, 1.0-1.2x at 2,500 and 3,000, 1.4x at 4,000, 3.7x at 16,000).
TREE_MIN_BODIES = 2500


class InverseSquare(Force):
    """An inverse-square pair law with Plummer softening (see the module).

    Subclasses set ``kind``, :attr:`what` (its name in messages), and give
    :attr:`coupling` and :meth:`weights`.

    Parameters
    ----------
    softening : float
        Plummer softening length ε (m), non-negative.
    backend : {"auto", "numba", "numpy"}
        ``auto`` uses the compiled kernel (for the direct sum).
    method : {"direct", "tree", "auto"}
        ``direct`` sums every pair (exact to rounding); ``tree`` walks a Barnes-Hut
        octree (O(n log n), approximate: an RMS relative force error of about
        2.4e-4 at ``theta`` 0.5 with quadrupoles and 9e-4 with monopoles alone, on
        a Plummer sphere of 30,000 bodies; its weights must have one sign);
        ``auto`` takes the tree from :data:`TREE_MIN_BODIES` bodies where it may.
        The energy diagnostics use the same approximation's potential. Momentum is
        conserved exactly by the direct sum only.
    theta : float
        The tree's opening angle, in (0, 1].
    order : {0, 2}
        The tree's multipoles: 0, monopoles; 2, with quadrupoles (the default).
    """

    conservative = True
    #: The law's name in messages ("gravity").
    what = "the pair law"
    #: The scenario key of its constant (the constructor's first parameter).
    constant_key: ClassVar[str] = ""

    @classmethod
    def from_spec(
        cls, spec: SpecReader, name: str | None, particles: list[str] | None
    ) -> InverseSquare:
        method = spec.get("method") or "direct"  # (checked by the constructor)
        law: Any = cls  # (a law's constructor takes its constant first)
        return law(  # type: ignore[no-any-return]
            spec.number(cls.constant_key, zero_ok=False),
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
        softening: float = 0.0,
        name: str | None = None,
        particles: list[str] | None = None,
        backend: Literal["auto", "numba", "numpy"] = "auto",
        method: Literal["direct", "tree", "auto"] = "direct",
        theta: float = 0.5,
        order: float = 2,
        *,
        field: str = "",
    ) -> None:
        super().__init__(name, particles)
        at = f"{field}." if field else ""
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
        self._one_sign = True

    @property
    def coupling(self) -> float:
        """``C`` of the law (positive attracts)."""
        raise NotImplementedError

    def weights(self, m: FloatArray) -> FloatArray:
        """Each particle's weight ``w (n,)``, given the masses ``m (n,)`` of the
        particles it acts on."""
        raise NotImplementedError

    def terms(self, n: int) -> float:
        """Every pair directly; the tree, about ``TREE_TERMS log2(n)`` cells and
        bodies a body (Barnes & Hut 1986: a body meets O(log n) cells)."""
        if self.uses_tree(n):
            return TREE_TERMS * n * math.log2(max(n, 2))
        return 0.5 * n * max(n - 1, 1)

    def uses_tree(self, n: int) -> bool:
        """Whether ``n`` bodies are summed by the tree (else directly)."""
        tree = self.method == "tree" or (self.method == "auto" and n >= TREE_MIN_BODIES)
        return tree and self._one_sign

    def _check(self, system: System, field: str) -> None:
        w = self.weights(system.m if self._idx is None else system.m[self._idx])
        self._one_sign = bool(np.all(w > 0.0) or np.all(w < 0.0))
        if self.method == "tree" and not self._one_sign:
            raise ValidationError(
                f"{field}.method", f"the tree sums weights of one sign, none zero, and "
                f"{self.what} acts on others here: take method 'direct' (or 'auto')"
            )  # fmt: skip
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
            f"{self.what} with zero softening is infinite; move them apart or set a positive "
            "softening",
        )

    def _signed(self, m: FloatArray) -> tuple[FloatArray, float]:
        """The weights and the coupling as the tree takes them: weights of one sign
        made positive (the law is even in the weights: ``w_i w_j`` is unchanged)."""
        w = self.weights(m)
        return (-w if np.any(w < 0.0) else w), self.coupling

    def _evaluate(self, t: float, x: FloatArray, v: FloatArray, m: FloatArray) -> FloatArray:
        x = np.ascontiguousarray(x)
        eps2 = self.softening**2
        if self.uses_tree(x.shape[0]):
            from ..compiled import tree

            w, C = self._signed(m)
            out, met = tree.tree_forces(x, w, C, eps2, self.theta, self.order)
        elif self.backend == "numpy":
            out, met = pair_sum_numpy(x, self.weights(m), self.coupling, eps2)
        else:
            from ..compiled import gravity as kernels

            out, met = kernels.gravity_forces(x, self.weights(m), self.coupling, eps2)
        if met:
            raise SimulationError(
                f"two particles met at one point under {self.what} with zero softening",
                t=t,
                step=-1,
            )
        return out

    def field(self, x: FloatArray, m: FloatArray, points: ArrayLike) -> FloatArray:
        """The law's field at ``points (p, d)``: the force on a unit weight placed
        there (N/C for the Coulomb force, N/kg for gravity), from the particles it
        acts on at ``x (n, d)`` (masses ``m (n,)``), by the direct sum; NaN at a
        point where a particle sits and the softening is zero. The force is bound
        to its system (a run's, or :class:`vecmech.engine.Problem`'s)."""
        at = np.asarray(points, dtype=float)
        if at.ndim != 2 or at.shape[1] != x.shape[1] or not np.all(np.isfinite(at)):
            raise ValidationError("points", f"must be finite points of shape (p, {x.shape[1]})")
        rows = slice(None) if self._idx is None else self._idx
        return field_numpy(x[rows], self.weights(m[rows]), self.coupling, self.softening**2, at)

    def _potential(self, x: FloatArray, m: FloatArray) -> float:
        eps2 = self.softening**2
        if self.uses_tree(x.shape[0]):
            from ..compiled import tree

            w, C = self._signed(m)
            return tree.tree_potential(x, w, C, eps2, self.theta, self.order)
        w = self.weights(m)
        if self.backend != "numpy":
            from ..compiled import gravity as kernels

            return kernels.gravity_potential(x, w, self.coupling, eps2)
        n = x.shape[0]
        if n < 2:
            return 0.0
        iu, ju = np.triu_indices(n, 1)
        d = x[ju] - x[iu]
        r = np.sqrt(np.sum(d * d, axis=1) + eps2)
        return float(-self.coupling * np.sum(w[iu] * w[ju] / r))


def pair_sum_numpy(x: FloatArray, w: FloatArray, C: float, eps2: float) -> tuple[FloatArray, bool]:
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
    pair = _pair_forces(d, r2, w[iu] * w[ju], C)
    out = np.zeros_like(x)
    for k in range(x.shape[1]):
        out[:, k] = np.bincount(iu, pair[:, k], n) - np.bincount(ju, pair[:, k], n)
    return out, False


def _pair_forces(d: FloatArray, r2: FloatArray, ww: FloatArray, C: float) -> FloatArray:
    """The law for pairs ``(p,)``: the force ``(p, d)`` on the first of each pair,
    ``C w_i w_j d / r³``, from the displacements ``d`` to the second, their softened
    squared distances ``r2`` and the weights' products ``ww``."""
    return d * (ww * (C / (r2 * np.sqrt(r2))))[:, None]


def field_numpy(
    x: FloatArray, w: FloatArray, C: float, eps2: float, points: FloatArray
) -> FloatArray:
    """The force ``(p, d)`` on a unit weight at each of ``points (p, d)`` from weights
    ``w (n,)`` at ``x (n, d)``: NaN at a point where a weight sits unsoftened."""
    d = x[None, :, :] - points[:, None, :]  # (p, n, d), from the point to each weight
    r2 = np.sum(d * d, axis=2) + eps2
    with np.errstate(divide="ignore", invalid="ignore"):
        F = _pair_forces(d.reshape(-1, x.shape[1]), r2.ravel(), np.tile(w, len(points)), C)
    out: FloatArray = F.reshape(d.shape).sum(axis=1)
    out[np.any(r2 == 0.0, axis=1)] = np.nan
    return out

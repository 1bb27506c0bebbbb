"""Rods: particles held at a fixed distance from an anchor or from each other, and
the projections that hold them.

A :class:`Rod` is a massless rigid link of length ``L``: between a particle and a
fixed ``anchor`` (a pendulum), or between two particles (a dumbbell, a chain). Its
constraint is ``g = (|r|² - L²) / 2 = 0`` with ``r`` the particle's position less
the anchor's (or the first particle's less the second's), and its force is along
``r``: ``-λ r`` on the first end and ``+λ r`` on the second, ``λ r`` a tension
``T = λ L`` that pulls the ends together (negative: it pushes them apart).

The splitting methods hold rods by SHAKE and RATTLE (Ryckaert, Ciccotti &
Berendsen 1977; Andersen 1983), written once here for every splitting (a
composition of velocity-Verlet steps stays one, so Forest-Ruth keeps its order):

- after each drift ``x1 = x0 + c h v``, the positions are moved back onto every
  rod along the rods' directions at the drift's start, ``x1 += w μ r(x0)`` with
  ``w = 1/m`` (SHAKE: each rod's ``μ`` is the root of a quadratic, nearest zero;
  rods that share a particle are swept in turn until every one holds), and the
  velocities take the same change over ``c h``;
- at the end of the step, the velocities lose their components along the rods
  (RATTLE's second half: each rod's ends stop closing or separating), by the
  impulses that solve the rods' linear system at once.

The tension at a state is exact, from the state and the other forces
(:meth:`RodSet.tensions`): the ``λ`` that keeps ``g'' = 0``, the solution of
``Σ_j (G_k M⁻¹ G_jᵀ) λ_j = |v_rel,k|² + G_k M⁻¹ F``. The work a rod does is the
kinetic energy its projections changed, booked in the work ledger under its
name: zero to the method's error for a fixed anchor (the projections' changes
are of the step's order and do not accumulate), not zero where the rod's ends
move (it passes energy between them).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import SimulationError, ValidationError
from .system import System, check_positive, check_vector, link_ends

__all__ = ["HOLD_TOLERANCE", "Rod", "RodSet"]

FloatArray = NDArray[np.float64]

#: SHAKE holds a rod when ``|(|r|² - L²)| <= HOLD_TOLERANCE · L²``.
HOLD_TOLERANCE = 1e-14
#: Sweeps of the rods, at most, before a step whose rods cannot all hold fails.
MAX_SWEEPS = 500


class Rod:
    """A rigid massless link: ``particle`` at distance ``length`` from ``anchor``,
    or the two particles ``between`` at that distance from each other.

    Parameters
    ----------
    particle : str, optional
        With ``anchor``: the particle held.
    anchor : array_like, shape (d,), optional
        The fixed end (m).
    between : sequence of two str, optional
        Instead of ``particle`` and ``anchor``: the two ends.
    length : float, optional
        The distance held (m); default: the ends' distance at the start.
    name : str, optional
        Its name in the work ledger and the tensions; default ``"rod"``.
    """

    kind = "rod"

    def __init__(
        self,
        particle: str | None = None,
        anchor: ArrayLike | None = None,
        *,
        between: Sequence[str] | None = None,
        length: float | None = None,
        name: str | None = None,
    ) -> None:
        self.name = "rod" if name is None else str(name)
        self.ends = link_ends(between, particle, anchor, "rod")
        self.anchor = anchor
        self.length = None if length is None else check_positive(length, "length")

    def __repr__(self) -> str:
        ends = " - ".join(self.ends) if len(self.ends) == 2 else f"{self.ends[0]} - anchor"
        return f"Rod({self.name!r}: {ends}, length={self.length})"


class RodSet:
    """Every rod of a problem, bound to its system: the arrays the projections use.

    Attributes
    ----------
    names : list of str, length c
    first, second : ndarray of int, shape (c,)
        Each rod's ends (``second`` is -1 for an anchored rod).
    anchors : ndarray, shape (c, d)
        The anchored rods' anchors (zeros for the others).
    length : ndarray, shape (c,)
    """

    def __init__(self, rods: Sequence[Rod], system: System, field: str = "constraints") -> None:
        c, d = len(rods), system.d
        self.names = [rod.name for rod in rods]
        self.first = np.zeros(c, dtype=np.intp)
        self.second = np.full(c, -1, dtype=np.intp)
        self.anchors = np.zeros((c, d))
        for k, rod in enumerate(rods):
            at = f"{field}[{k}]"
            if len(rod.ends) == 2:
                idx = system.indices(rod.ends, f"{at}.between")
            else:
                try:
                    idx = system.indices(rod.ends, at)
                except ValidationError as exc:
                    raise ValidationError(f"{at}.particle", exc.reason) from None
            self.first[k] = idx[0]
            if len(idx) == 2:
                self.second[k] = idx[1]
            else:
                self.anchors[k] = check_vector(cast(ArrayLike, rod.anchor), d, f"{at}.anchor")
        self._w = 1.0 / system.m
        self._w_first = self._w[self.first]
        self._w_second = np.where(self.second >= 0, self._w[np.maximum(self.second, 0)], 0.0)
        self.length = self._lengths(rods, system, field)
        self._check_start(system, field)

    def __len__(self) -> int:
        return len(self.names)

    def _lengths(self, rods: Sequence[Rod], system: System, field: str) -> FloatArray:
        """Each rod's length: given, or the ends' distance at the start."""
        start = np.sqrt(np.sum(self.separations(system.x) ** 2, axis=1))
        out = np.empty(len(rods))
        for k, rod in enumerate(rods):
            length = start[k] if rod.length is None else rod.length
            if not length > 0:
                raise ValidationError(
                    f"{field}[{k}].length", "the rod's ends start at one point: give it a length"
                )
            if abs(start[k] - length) > 1e-9 * length:
                raise ValidationError(
                    f"{field}[{k}].length",
                    f"the rod's ends start {start[k]:.9g} m apart, not at its length "
                    f"{length:.9g} m: place them at that distance",
                )
            out[k] = length
        return out

    def _check_start(self, system: System, field: str) -> None:
        """The ends may not start closing or separating along the rod."""
        r = self.separations(system.x)
        u = self.relative(system.v)
        along = np.abs(np.sum(r * u, axis=1)) / self.length
        speed = np.sqrt(np.sum(u * u, axis=1))
        bad = np.flatnonzero(along > 1e-9 * np.maximum(speed, 1e-300))
        if bad.size:
            k = int(bad[0])
            raise ValidationError(
                f"{field}[{k}]",
                f"the ends of rod {self.names[k]!r} start moving along it at "
                f"{along[k]:.3g} m/s: a rod's ends may only move across it",
            )

    # -- geometry ------------------------------------------------------------------
    def separations(self, x: FloatArray) -> FloatArray:
        """Each rod's ``r``, first end less second (or anchor), shape ``(c, d)``."""
        other = np.where((self.second >= 0)[:, None], x[np.maximum(self.second, 0)], self.anchors)
        return np.asarray(x[self.first] - other)

    def relative(self, v: FloatArray) -> FloatArray:
        """Each rod's first end's velocity less its second's, shape ``(c, d)``."""
        other = np.where((self.second >= 0)[:, None], v[np.maximum(self.second, 0)], 0.0)
        return np.asarray(v[self.first] - other)

    # -- the projections -------------------------------------------------------------
    def shake(
        self, x0: FloatArray, x1: FloatArray, v: FloatArray, h: float
    ) -> tuple[FloatArray, FloatArray]:
        """Move the drift's end ``x1 (n, d)`` (from ``x0``, over ``h`` seconds) back
        onto every rod along the rods' directions at ``x0``, and the velocities
        ``v`` by the same change over ``h``; returns the new ``x1`` and ``v``."""
        x1, v = x1.copy(), v.copy()
        r0 = self.separations(x0)
        worst = math.inf
        for _ in range(MAX_SWEEPS):
            worst = 0.0
            for k in range(len(self)):
                r = self._separation(x1, k)
                g = float(r @ r) - self.length[k] ** 2
                worst = max(worst, abs(g) / self.length[k] ** 2)
                if abs(g) > HOLD_TOLERANCE * self.length[k] ** 2:
                    self._move(x1, v, k, self._shake_root(r, r0[k], g, k) * r0[k], h)
            if worst <= HOLD_TOLERANCE:
                return x1, v
        raise _failed(f"the rods cannot all hold (|r|² - L² still {worst:.2g} L² after "
                      f"{MAX_SWEEPS} sweeps): take a shorter step")  # fmt: skip

    def rattle(self, x: FloatArray, v: FloatArray) -> FloatArray:
        """The velocities ``v (n, d)`` at ``x`` less their components along the
        rods, so that each rod's ends neither close nor separate: the impulses
        ``ν`` solve ``A ν = (v_rel · r)`` (``A`` of :meth:`_coupling`), and a second
        solve takes the first's rounding."""
        v = v.copy()
        r = self.separations(x)
        A = self._coupling(r)
        for _ in range(2):
            along = np.sum(self.relative(v) * r, axis=1)
            self._push(v, -np.linalg.solve(A, along), r)
        return v

    def _push(self, v: FloatArray, nu: FloatArray, r: FloatArray) -> None:
        """Add each rod's impulse ``ν r`` (per unit mass: ``w ν r`` on its first
        end, ``-w ν r`` on its second) to the velocities ``v`` in place."""
        np.add.at(v, self.first, (self._w_first * nu)[:, None] * r)
        held = np.flatnonzero(self.second >= 0)
        np.add.at(v, self.second[held], -(self._w_second[held] * nu[held])[:, None] * r[held])

    # -- the forces ------------------------------------------------------------------
    def tensions(self, x: FloatArray, v: FloatArray, F: FloatArray) -> FloatArray:
        """Each rod's tension (N) at the state ``x, v (n, d)`` on the rods, under
        the other forces' total ``F (n, d)``, shape ``(c,)``: positive pulls the
        ends together."""
        return np.asarray(self._multipliers(x, v, F) * self.length)

    def forces(self, x: FloatArray, v: FloatArray, F: FloatArray) -> FloatArray:
        """Each rod's force on each particle at the state ``x, v (n, d)`` under the
        other forces' total ``F (n, d)``, shape ``(c, n, d)``: ``-λ r`` on its
        first end, ``+λ r`` on its second."""
        r = self.separations(x)
        lam = self._multipliers(x, v, F)
        c = len(self)
        out = np.zeros((c, *x.shape))
        out[np.arange(c), self.first] = -lam[:, None] * r
        held = np.flatnonzero(self.second >= 0)
        out[held, self.second[held]] = lam[held, None] * r[held]
        return out

    def _multipliers(self, x: FloatArray, v: FloatArray, F: FloatArray) -> FloatArray:
        """The ``λ (c,)`` that keep every rod's ``g'' = 0`` (see the module's text)."""
        r = self.separations(x)
        u = self.relative(v)
        a_free = F * self._w[:, None]
        other = np.where((self.second >= 0)[:, None], a_free[np.maximum(self.second, 0)], 0.0)
        rhs = np.sum(u * u, axis=1) + np.sum(r * (a_free[self.first] - other), axis=1)
        return np.asarray(np.linalg.solve(self._coupling(r), rhs))

    def _coupling(self, r: FloatArray) -> FloatArray:
        """``A_kj = Σ_p w_p G_kp · G_jp`` for the rods' gradients (``r`` at the first
        end, ``-r`` at the second), shape ``(c, c)``."""
        c = len(self)
        ends = [(self.first, 1.0, self._w_first), (self.second, -1.0, self._w_second)]
        A = np.zeros((c, c))
        for idx_k, s_k, w_k in ends:
            for idx_j, s_j, _ in ends:
                same = (idx_k[:, None] == idx_j[None, :]) & (idx_k[:, None] >= 0)
                A += np.where(same, s_k * s_j * w_k[:, None] * (r @ r.T), 0.0)
        return A

    # -- one rod ---------------------------------------------------------------------
    def _separation(self, x: FloatArray, k: int) -> FloatArray:
        j = self.second[k]
        return np.asarray(x[self.first[k]] - (x[j] if j >= 0 else self.anchors[k]))

    def _shake_root(self, r: FloatArray, r0: FloatArray, g: float, k: int) -> float:
        """The ``μ`` nearest zero with ``|r + W μ r0|² = L²`` (``W`` the ends'
        inverse masses' sum): ``A μ² + B μ + g = 0``."""
        W = self._w_first[k] + self._w_second[k]
        A = W * W * float(r0 @ r0)
        B = 2.0 * W * float(r @ r0)
        disc = B * B - 4.0 * A * g
        if not disc >= 0.0 or B == 0.0:
            raise _failed(f"rod {self.names[k]!r} cannot be held: the step turned it too "
                          "far (take a shorter step)")  # fmt: skip
        return float(-2.0 * g / (B + math.copysign(math.sqrt(disc), B)))

    def _move(
        self, x: FloatArray | None, v: FloatArray, k: int, push: FloatArray, h: float
    ) -> None:
        """Move rod ``k``'s first end by ``w push`` and its second by ``-w push``:
        the positions where given, the velocities by that over ``h``."""
        for idx, sign, w in ((self.first[k], 1.0, self._w_first[k]),
                             (self.second[k], -1.0, self._w_second[k])):  # fmt: skip
            if idx >= 0:
                if x is not None:
                    x[idx] += (sign * w) * push
                v[idx] += (sign * w / h) * push


def _failed(message: str) -> SimulationError:
    return SimulationError(message, t=math.nan, step=-1, particle=None)


def bound_rods(rods: Sequence[Any], system: System) -> RodSet | None:
    """The problem's rods bound to ``system`` (None without any); a duplicate
    name or something not a rod is an error naming the field."""
    if not rods:
        return None
    seen: set[str] = set()
    for k, rod in enumerate(rods):
        if not isinstance(rod, Rod):
            raise ValidationError(f"constraints[{k}]", f"must be a Rod, got {type(rod).__name__}")
        if rod.name in seen:
            raise ValidationError(
                f"constraints[{k}].name", f"duplicate constraint name {rod.name!r}"
            )
        seen.add(rod.name)
    return RodSet(rods, system)

"""The numpy driver's collisions: contacts between spheres (see :mod:`vecmech.collisions`).

:meth:`Pairs.hits` finds the pairs that touch within a step at the first touch of
their cubics: a swept-box search (sweep and prune over the boxes each particle's
interpolant stays in, :func:`vecmech.roots.reach`) narrows the pairs, and the
compiled first-touch search (:mod:`vecmech.compiled.pair_search`) runs on those.
:meth:`Pairs.resolve` applies the impulses at a contact instant, sweep after
sweep over the touching pairs that approach, and books the kinetic energy they
took (the driver books it in the ledger's ``collision_work``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..boundaries import settles
from ..collisions import (
    SMALL,
    TOUCH,
    Collisions,
    close_pairs,
    normal_impulse,
    overlapping_boxes,
    speed_changes,
)
from ..events import hermite_coefficients
from ..pair_roots import NO_TOUCH, SINKS, scratch, touch
from ..records import Collision
from ..roots import reach
from ..system import System
from .locate import Hit

__all__ = ["PairError", "Pairs"]

FloatArray = NDArray[np.float64]
#: Sweeps over the touching pairs at one instant before it counts as a runaway.
MAX_SWEEPS = 10_000
#: Sweeps of the resting pairs' projection after each step at most, and the
#: largest correction (relative to the reach, and in velocity to the normal
#: speed it removed) below which a sweep ends them.
HOLD_SWEEPS = 500
HOLD_TOLERANCE = 1e-13


class PairError(Exception):
    """Contacts that cannot be resolved; the driver fails the run with this message."""


class Pairs:
    """The collisions of one run: the pair search, the impulses, their log.

    Attributes
    ----------
    collisions : Collisions or None
    log : list of Collision
    """

    def __init__(self, collisions: Collisions | None, system: System) -> None:
        self.collisions = collisions
        self.m, self.r, self.names = system.m, system.r, system.names
        self.log: list[Collision] = []
        #: Pairs ``(i, j)``, ``i < j``, resting in contact.
        self.resting: set[tuple[int, int]] = set()

    def hits(
        self,
        x0: FloatArray,
        v0: FloatArray,
        x1: FloatArray,
        v1: FloatArray,
        h: float,
        live: NDArray[np.bool_],
    ) -> tuple[list[Hit], list[tuple[int, int]]]:
        """The first touch of each pair of ``live`` spheres that touch on the step
        from ``x0, v0`` to ``x1, v1 (n, d)`` of length ``h`` (``row < other``), and
        the pairs at rest in contact that the step takes into each other (they
        need a contact force: :meth:`hold`)."""
        if self.collisions is None:
            return [], []
        rows = self.collisions.rows[live[self.collisions.rows]]
        i, j = self._swept_pairs(rows, x0, v0, x1, v1, h)
        if self.resting and i.size:
            pairs = zip(i.tolist(), j.tolist(), strict=True)
            free = np.array([pair not in self.resting for pair in pairs], dtype=bool)
            i, j = i[free], j[free]
        if i.size == 0:
            return [], []
        s = _touches(i, j, self.r[i] + self.r[j], x0, v0, x1, v1, float(h))
        sinking = [(int(i[k]), int(j[k])) for k in np.nonzero(s == SINKS)[0]]
        found = np.nonzero((s >= 0.0) & (s < NO_TOUCH))[0]
        return [Hit(float(s[k]), 0, int(i[k]), other=int(j[k])) for k in found], sinking

    def _swept_pairs(
        self,
        rows: NDArray[np.intp],
        x0: FloatArray,
        v0: FloatArray,
        x1: FloatArray,
        v1: FloatArray,
        h: float,
    ) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        """The pairs among ``rows`` whose swept boxes overlap: each particle's
        interpolant stays within :func:`reach` of the box of its ends, grown by its
        radius. ``i < j``, each shape ``(m,)``."""
        empty = np.zeros(0, np.intp)
        if rows.size < 2:
            return empty, empty
        a0, a1, b0, b1 = x0[rows], x1[rows], v0[rows], v1[rows]
        grow = reach(h, b0, b1, a0, a1) + self.r[rows][:, None]
        p, q = overlapping_boxes(np.minimum(a0, a1) - grow, np.maximum(a0, a1) + grow)
        return rows[p], rows[q]

    def resolve(
        self,
        contact: list[Hit],
        x: FloatArray,
        v: FloatArray,
        w: FloatArray,
        a: FloatArray,
        dt: float,
        t: float,
    ) -> float:
        """Apply the impulses at a contact instant ``t`` to ``v (n, d)`` in place,
        at positions ``x (n, d)``: over the touching pairs and the ``contact``
        pairs, sweep after sweep in order, every pair that approaches, until none
        does (see :mod:`vecmech.collisions`); then the pairs whose bounce has
        converged under the accelerations ``a (n, d)`` come to rest in contact.
        ``w (n, d)``: inverse masses, zero along the axes a particle may not move
        (frozen, or resting on a wall). Returns the kinetic energy they changed (J)."""
        col = self._collisions()
        i, j, _ = close_pairs(x, self.r, _movable(col.rows, w), TOUCH)
        touching = set(zip(i.tolist(), j.tolist(), strict=True))
        pairs = sorted(touching | {(h.row, h.other) for h in contact})
        change = 0.0
        logged: dict[tuple[int, int], int] = {}
        for _ in range(MAX_SWEEPS):
            sweep = [self._impulse(p, q, x, v, w, col.between(p, q), t, logged) for p, q in pairs]
            applied = [c for c in sweep if c is not None]
            if not applied:
                return change + self._settle(sorted(logged), x, v, w, a, dt)
            change += sum(applied)
        raise PairError(f"the contacts at t = {t:.9g} s did not settle in {MAX_SWEEPS} sweeps")

    def _impulse(
        self,
        p: int,
        q: int,
        x: FloatArray,
        v: FloatArray,
        w: FloatArray,
        e: float,
        t: float,
        logged: dict[tuple[int, int], int],
    ) -> float | None:
        """The impulse between ``p`` and ``q`` if they approach: the kinetic energy
        it changed (J), or None if they do not approach (or neither can move along
        the normal). A pair's impulses at one instant are logged as one collision
        (``logged``: its entry in the log); a second one is the rounding left by
        the first (``e = 0``) or a chain's return."""
        n = _normal(x, p, q)
        u = float((v[q] - v[p]) @ n)
        wp, wq = w[p] * n, w[q] * n
        ep, eq = float(wp @ n), float(wq @ n)
        if not (u < 0.0 and ep + eq > 0.0):
            return None
        before = self._kinetic(v, p, q)
        J = float(normal_impulse(u, e, ep, eq))
        dvp, dvq = speed_changes(u, e, ep, eq)
        if ep > 0.0:
            v[p] -= (dvp / ep) * wp
        if eq > 0.0:
            v[q] += (dvq / eq) * wq
        k = logged.get((p, q))
        if k is None:
            logged[(p, q)] = len(self.log)
            self.log.append(Collision(float(t), self.names[p], self.names[q], J, tuple(n.tolist())))
        else:
            c = self.log[k]
            self.log[k] = Collision(c.t, c.first, c.second, c.impulse + J, c.normal)
        return self._kinetic(v, p, q) - before

    def _kinetic(self, v: FloatArray, p: int, q: int) -> float:
        return float(0.5 * (self.m[p] * (v[p] @ v[p]) + self.m[q] * (v[q] @ v[q])))

    def _settle(
        self,
        pairs: list[tuple[int, int]],
        x: FloatArray,
        v: FloatArray,
        w: FloatArray,
        a: FloatArray,
        dt: float,
    ) -> float:
        """Put the ``pairs`` whose bounce has converged (:func:`settles`: the forces
        press them together and the next bounce would last less than
        ``rest_fraction`` of ``dt``) at rest in contact; returns the kinetic
        energy that took (J)."""
        col = self._collisions()
        change = 0.0
        for p, q in pairs:
            n = _normal(x, p, q)
            u = float((v[q] - v[p]) @ n)
            if settles(u, _pressing(a, w, p, q, n), 0, col.rest_fraction, dt):
                before = self._kinetic(v, p, q)
                _project(p, q, x, v, w, n, self.r, positions=False)
                change += self._kinetic(v, p, q) - before
                self.resting.add((p, q))
        return change

    def settle_touching(
        self, x: FloatArray, v: FloatArray, w: FloatArray, a: FloatArray, dt: float
    ) -> float:
        """At the start: touching pairs at rest under forces that press them
        together rest in contact; returns the kinetic energy that took (J)."""
        if self.collisions is None:
            return 0.0
        i, j, _ = close_pairs(x, self.r, _movable(self.collisions.rows, w), TOUCH)
        return self._settle(list(zip(i.tolist(), j.tolist(), strict=True)), x, v, w, a, dt)

    def hold(self, x: FloatArray, v: FloatArray, w: FloatArray, force: FloatArray) -> float:
        """Keep the resting pairs at their distance with no normal relative
        velocity (``x, v (n, d)`` in place; a few sweeps, for stacks). Returns the
        energy that took (J): the kinetic energy it changed, less the work the
        forces ``force (n, d)`` do along its moves (a ball held on another under
        gravity loses nothing; a bounce stopped short loses its kinetic energy)."""
        if not self.resting:
            return 0.0
        rows = self.resting_rows()
        x0, ke0 = x[rows].copy(), self._kinetic_rows(v, rows)
        order = sorted(self.resting)
        for _ in range(HOLD_SWEEPS):  # (Gauss-Seidel: a stack converges geometrically)
            worst = max(_project(p, q, x, v, w, _normal(x, p, q), self.r, positions=True)
                        for p, q in order)  # fmt: skip
            if worst <= HOLD_TOLERANCE:
                break
        moved = float(np.sum(force[rows] * (x[rows] - x0)))
        return self._kinetic_rows(v, rows) - ke0 - moved

    def _kinetic_rows(self, v: FloatArray, rows: NDArray[np.intp]) -> float:
        return float(0.5 * np.sum(self.m[rows] * np.sum(v[rows] ** 2, axis=1)))

    def release(self, x: FloatArray, v: FloatArray, w: FloatArray, a: FloatArray) -> None:
        """Let go of resting pairs that the accelerations ``a (n, d)`` and their
        sliding pull apart: the normal relative acceleration plus the centripetal
        ``v_t² / |Δx|`` of their relative motion points apart."""
        for p, q in sorted(self.resting):
            n = _normal(x, p, q)
            rel = v[q] - v[p]
            u = float(rel @ n)
            slide = float(rel @ rel) - u * u
            dist = float(np.sqrt((x[q] - x[p]) @ (x[q] - x[p])))
            if _pressing(a, w, p, q, n) + slide / dist > 0.0:
                self.resting.discard((p, q))

    def resting_rows(self) -> NDArray[np.intp]:
        """The particles of resting pairs."""
        return np.asarray(sorted({k for pair in self.resting for k in pair}), dtype=np.intp)

    def _collisions(self) -> Collisions:
        if self.collisions is None:
            raise RuntimeError("no collisions in this run")
        return self.collisions

    def state(self) -> dict[str, Any]:
        return {
            "collisions": [c.as_dict() for c in self.log],
            "resting_pairs": [list(pair) for pair in sorted(self.resting)],
        }

    def restore(self, st: dict[str, Any]) -> None:
        # (a checkpoint written by an older version has none)
        self.log = [Collision.from_dict(c) for c in st.get("collisions", [])]
        self.resting = {(int(p), int(q)) for p, q in st.get("resting_pairs", [])}


def _touches(
    i: NDArray[np.intp],
    j: NDArray[np.intp],
    reach: FloatArray,
    x0: FloatArray,
    v0: FloatArray,
    x1: FloatArray,
    v1: FloatArray,
    h: float,
) -> FloatArray:
    """:func:`vecmech.pair_roots.touch` of each pair ``(i, j)`` on the step's cubics,
    shape ``(m,)``: in the interpreter for up to :data:`SMALL` / 4 pairs, by the
    compiled loop (:func:`vecmech.compiled.pair_search.touches`) for more."""
    if i.size > SMALL // 4:
        from ..compiled.pair_search import touches

        return np.asarray(touches(i, j, reach, x0, v0, x1, v1, h))
    c = hermite_coefficients(x0[j] - x0[i], v0[j] - v0[i], x1[j] - x1[i], v1[j] - v1[i], h)
    work = scratch()
    return np.array([touch(c[p], float(reach[p]), work) for p in range(i.size)])


def _movable(rows: NDArray[np.intp], w: FloatArray) -> NDArray[np.intp]:
    """The ``rows`` that may move along some axis (inverse masses ``w (n, d)``)."""
    return rows[np.any(w[rows] > 0, axis=1)]


def _normal(x: FloatArray, p: int, q: int) -> FloatArray:
    """The unit vector from ``p`` to ``q``, shape ``(d,)``."""
    sep = x[q] - x[p]
    return np.asarray(sep / np.sqrt(sep @ sep))


def _pressing(a: FloatArray, w: FloatArray, p: int, q: int, n: FloatArray) -> float:
    """The normal relative acceleration of ``p`` and ``q`` (negative: pressed
    together), counting only the axes each may move along."""
    return float(((a[q] * (w[q] > 0)) - (a[p] * (w[p] > 0))) @ n)


def _project(
    p: int,
    q: int,
    x: FloatArray,
    v: FloatArray,
    w: FloatArray,
    n: FloatArray,
    r: FloatArray,
    positions: bool,
) -> float:
    """Put ``p`` and ``q`` at their distance ``r_p + r_q`` along ``n`` (if
    ``positions``) and remove their normal relative velocity, each moved in
    proportion to its inverse masses ``w (n, d)`` (momentum kept along the axes
    both may move along). Returns the larger of the relative position
    correction (over the reach) and the velocity one (over the relative speed)."""
    wp, wq = w[p] * n, w[q] * n
    eff = float(wp @ n + wq @ n)
    if eff == 0.0:
        return 0.0
    reach = r[p] + r[q]
    gap = 0.0
    if positions:
        sep = x[q] - x[p]
        gap = float(np.sqrt(sep @ sep)) - reach
        x[p] += (gap / eff) * wp
        x[q] -= (gap / eff) * wq
    rel = v[q] - v[p]
    u = float(rel @ n)
    v[p] += (u / eff) * wp
    v[q] -= (u / eff) * wq
    speed = float(np.sqrt(rel @ rel))
    return float(max(abs(gap) / reach, abs(u) / speed if speed > 0.0 else 0.0))

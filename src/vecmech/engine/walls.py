"""The numpy driver's walls: contacts with a :class:`~vecmech.boundaries.Box`.

Exact contacts are found on the step's interpolant (:meth:`Walls.hits`) and
resolved at their instant (:meth:`Walls.reflect`: the normal velocity reflected
with the restitution, or, once the bounces of a Zeno cascade are shorter than a
fraction of a step, the particle put at rest on the wall). Resting particles are
held on their wall until the net force pulls them off (:meth:`Walls.hold`,
:meth:`Walls.release`). :meth:`Walls.clamp` is the chapter's rule instead: after
a whole step, back onto the wall and reflect.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..boundaries import Box, clamp_to_box, pulls_off, reflected, settles
from ..events import dense_transitions, hermite_coefficients, transitions
from ..integrators import DenseOutput
from ..records import Contact
from ..roots import reach
from .locate import Hit

__all__ = ["Walls"]

FloatArray = NDArray[np.float64]


class Walls:
    """The walls of one run and which particles rest on them.

    Attributes
    ----------
    box : Box or None
    resting : ndarray of int8, shape (n, d)
        ``-1`` free, ``0`` resting on the low wall of that axis, ``1`` on the high.
    log : list of Contact
    """

    def __init__(self, box: Box | None, n: int, d: int) -> None:
        self.box = box
        self.resting = np.full((n, d), -1, dtype=np.int8)
        self.log: list[Contact] = []

    @property
    def exact(self) -> bool:
        """Whether contacts are located exactly (else: clamped after each step)."""
        return self.box is not None and self.box.resolve == "exact"

    def held_rows(self) -> NDArray[np.bool_]:
        """Particles resting on some wall, shape ``(n,)``."""
        return np.asarray(np.any(self.resting >= 0, axis=1))

    def hold(self, x1: FloatArray, v1: FloatArray, rows: NDArray[np.intp] | None = None) -> bool:
        """Put resting particles back on their walls at rest (``x1, v1`` are the
        system's ``rows``, or all of it); True if any rests."""
        if self.box is None:
            return False
        resting = self._resting(rows)
        rp, rk = np.nonzero(resting >= 0)
        if not rp.size:
            return False
        side = resting[rp, rk]
        x1[rp, rk] = np.where(side == 0, self.box.lo[rk], self.box.hi[rk])
        v1[rp, rk] = 0.0
        return True

    def release(self, a: FloatArray) -> None:
        """Let go of resting particles whose acceleration ``a (n, d)`` points off the wall."""
        rp, rk = np.nonzero(self.resting >= 0)
        away = pulls_off(a[rp, rk], self.resting[rp, rk].astype(np.int64))
        self.resting[rp[away], rk[away]] = -1

    def hits(
        self,
        x0: FloatArray,
        v0: FloatArray,
        x1: FloatArray,
        v1: FloatArray,
        h: float,
        live: NDArray[np.bool_],
        dense: DenseOutput | None = None,
        rows: NDArray[np.intp] | None = None,
    ) -> list[Hit]:
        """Contacts of ``live`` particles on the step from ``x0, v0`` to ``x1, v1
        (n, d)`` of length ``h``, each at its fraction of the step (on the step's
        ``dense`` output where it has one, otherwise on the cubic). The arrays are
        the system's ``rows`` (all of it when None); a hit's row is theirs."""
        out: list[Hit] = []
        box = self.box
        if box is None:
            return out
        resting = self._resting(rows)
        if dense is not None:
            return self._dense_hits(box, x0, x1, live, dense, resting)
        near = _near_walls(box, x0, v0, x1, v1, h) & live[:, None, None]
        if not near.any():
            return out
        for k in range(x0.shape[1]):
            for side, wall in ((0, box.lo[k]), (1, box.hi[k])):
                if not math.isfinite(wall):
                    continue
                rows = np.nonzero(near[:, k, side] & (resting[:, k] != side))[0]
                if rows.size == 0:
                    continue
                sign = 1.0 if side == 0 else -1.0  # g >= 0 inside
                g0 = sign * (x0[rows, k] - wall)
                g1 = sign * (x1[rows, k] - wall)
                c = sign * hermite_coefficients(
                    x0[rows, k] - wall, v0[rows, k], x1[rows, k] - wall, v1[rows, k], h
                )
                crossings = transitions(c, g0, g1, zero_above=True, want_down=True, want_up=False)
                out += [Hit(s, 0, int(rows[r]), k, side) for r, s, _ in crossings]
        return out

    def _dense_hits(
        self,
        box: Box,
        x0: FloatArray,
        x1: FloatArray,
        live: NDArray[np.bool_],
        dense: DenseOutput,
        resting: NDArray[np.int8],
    ) -> list[Hit]:
        """:meth:`hits` on a dense output: every live particle not resting on the wall."""
        out: list[Hit] = []
        for k in range(x0.shape[1]):
            for side, wall in ((0, box.lo[k]), (1, box.hi[k])):
                if not math.isfinite(wall):
                    continue
                rows = np.nonzero(live & (resting[:, k] != side))[0]
                if rows.size == 0:
                    continue
                sign = 1.0 if side == 0 else -1.0  # g >= 0 inside

                def level(s: float, rows: NDArray[np.intp] = rows, k: int = k,
                          sign: float = sign, wall: float = wall) -> FloatArray:  # fmt: skip
                    return np.asarray(sign * (dense.position(s)[rows, k] - wall))

                g0, g1 = sign * (x0[rows, k] - wall), sign * (x1[rows, k] - wall)
                crossings = dense_transitions(
                    level, g0, g1, zero_above=True, want_down=True, want_up=False
                )
                out += [Hit(s, 0, int(rows[r]), k, side) for r, s, _ in crossings]
        return out

    def place(self, contact: list[Hit], xc: FloatArray) -> None:
        """Put the contacting particles exactly on their walls (``xc (n, d)``, in place)."""
        box = self._box()
        for hit in contact:
            xc[hit.row, hit.axis] = box.lo[hit.axis] if hit.side == 0 else box.hi[hit.axis]

    def reflect(
        self,
        contact: list[Hit],
        vc: FloatArray,
        a: FloatArray,
        dt: float,
        t: float,
        names: list[str],
        rows: NDArray[np.intp] | None = None,
    ) -> FloatArray:
        """Resolve simultaneous contacts at time ``t``: velocities ``vc (n, d)`` (of
        the system's ``rows``, or all of it) in place, given the accelerations
        ``a (n, d)`` there; logs each contact and returns the velocities before,
        shape ``(n, d)``."""
        box = self._box()
        before = vc.copy()
        e = box.restitution
        for hit in contact:
            vc[hit.row, hit.axis] = reflected(float(vc[hit.row, hit.axis]), e, hit.side)
        for hit in contact:
            r, k = hit.row, hit.axis
            if settles(float(vc[r, k]), float(a[r, k]), hit.side, box.rest_fraction, dt):
                vc[r, k] = 0.0  # the Zeno cascade has converged: rest on the wall
                self.resting[r if rows is None else rows[r], k] = hit.side
            self._log(t, names[r if rows is None else rows[r]], k, hit.side, before[r], vc[r])
        return before

    def clamp(
        self, x: FloatArray, v: FloatArray, frozen: NDArray[np.bool_], t: float, names: list[str]
    ) -> FloatArray | None:
        """The chapter's rule on ``x, v (n, d)`` (in place,
        :func:`~vecmech.boundaries.clamp_to_box`): particles past a wall are put on
        it and their normal velocity reflected. Returns the velocities before,
        shape ``(n, d)``, or None if no particle was past a wall."""
        box = self._box()
        n, d = x.shape
        past = np.nonzero(np.any((x < box.lo) | (x > box.hi), axis=1))[0]  # (the few to look at)
        if past.size == 0:
            return None
        before = np.empty_like(v)
        log_i, log_w = np.empty(n * d, dtype=np.int64), np.empty(n * d, dtype=np.int8)
        log_v = np.empty((n * d, 2, d))
        hits = clamp_to_box(box.lo, box.hi, box.restitution, x, v, past, frozen, before, log_i,
                            log_w, log_v)  # fmt: skip
        for r in range(hits):
            k, side = divmod(int(log_w[r]), 2)
            self._log(t, names[int(log_i[r])], k, side, log_v[r, 0], log_v[r, 1])
        return before if hits else None

    def _log(
        self, t: float, name: str, axis: int, side: int, before: FloatArray, after: FloatArray
    ) -> None:
        self.log.append(
            Contact(
                float(t),
                name,
                Box.wall_name(axis, side),
                tuple(map(float, before)),
                tuple(map(float, after)),
            )
        )

    def _resting(self, rows: NDArray[np.intp] | None) -> NDArray[np.int8]:
        """:attr:`resting` of the system's ``rows`` (all of it when None)."""
        return self.resting if rows is None else self.resting[rows]

    def _box(self) -> Box:
        if self.box is None:
            raise RuntimeError("no walls in this run")
        return self.box

    def state(self) -> dict[str, Any]:
        return {"resting": self.resting, "contacts": [c.as_dict() for c in self.log]}

    def restore(self, st: dict[str, Any]) -> None:
        self.resting = np.array(st["resting"], dtype=np.int8)
        self.log = [Contact.from_dict(c) for c in st["contacts"]]


def _near_walls(
    box: Box, x0: FloatArray, v0: FloatArray, x1: FloatArray, v1: FloatArray, h: float
) -> NDArray[np.bool_]:
    """Which particles may reach which wall within the step, shape ``(n, d, 2)`` (the
    last axis: low wall, high wall): a bound that skips the interpolant's search for
    the rest. Along an axis the step's cubic Hermite interpolant
    stays within :func:`vecmech.roots.reach` of ``[min(g0, g1), max(g0, g1)]``, so a
    particle whose distance to a wall at both ends is more than that cannot touch
    it (the compiled lanes flag their steps by the same bound). An infinite wall is
    never near."""
    out = np.empty((*x0.shape, 2), dtype=bool)
    with np.errstate(invalid="ignore"):
        for side, wall, sign in ((0, box.lo, 1.0), (1, box.hi, -1.0)):
            g0, g1 = sign * (x0 - wall), sign * (x1 - wall)
            close = np.minimum(g0, g1) <= reach(h, v0, v1, g0, g1)
            out[..., side] = close & np.isfinite(wall)
    return out

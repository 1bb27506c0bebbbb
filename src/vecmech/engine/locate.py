"""Where in a step things happen: exact event crossings and the step rule's crossings.

An exact event is a sign change of the plane's level ``g = n · x - value`` along
the step's cubic Hermite interpolant, found by the one refiner of
:mod:`vecmech.events` / :mod:`vecmech.roots`; a ``locate = "step"`` event fires
on the first whole step past the plane. Wall contacts are the same kind of
:class:`Hit` (see :mod:`.walls`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..events import Plane, dense_transitions, hermite_coefficients, transitions
from ..integrators import DenseOutput

__all__ = ["GRIP", "TAUT", "Hit", "event_hits", "sort_hits", "step_rule_crossings"]

FloatArray = NDArray[np.float64]


@dataclass
class Hit:
    """One crossing inside a step, at fraction ``s`` of it."""

    s: float
    kind: int  # 0 contact (a wall, or a pair with ``other``), 1 event, TAUT a string, GRIP friction
    row: int
    axis: int = 0
    side: int = 0
    event: int = -1
    direction: int = 0
    other: int = -1  # a contact between spheres: the second particle (``row < other``)


#: The :attr:`Hit.kind` of a string going slack or taut (:mod:`.slack`).
TAUT = 2
#: The :attr:`Hit.kind` of a particle on a rough surface stopping or starting to slip.
GRIP = 3


def sort_hits(hits: list[Hit]) -> list[Hit]:
    """In time order; at the same instant, contacts first."""
    return sorted(hits, key=lambda hh: (hh.s, hh.kind))


def event_hits(
    events: Sequence[Plane],
    x0: FloatArray,
    v0: FloatArray,
    x1: FloatArray,
    v1: FloatArray,
    h: float,
    live: NDArray[np.bool_],
    first: bool,
    dense: DenseOutput | None = None,
    system_rows: NDArray[np.intp] | None = None,
) -> list[Hit]:
    """Exact events' crossings by ``live (n,)`` particles on the step from ``x0, v0``
    to ``x1, v1 (n, d)`` of length ``h``; ``first``: the run's first step. With the
    step's ``dense`` output they are found on it, otherwise on the cubic. The
    arrays are the system's ``system_rows`` (all of it when None); a hit's row is
    theirs."""
    hits: list[Hit] = []
    for j, ev in enumerate(events):
        if ev.locate != "exact":
            continue
        watched = ev.rows if system_rows is None else np.flatnonzero(np.isin(system_rows, ev.rows))
        rows = watched[live[watched]]
        if rows.size == 0:
            continue
        g0, g1 = ev.level(x0[rows]), ev.level(x1[rows])
        down, up = ev.wants
        leaving = np.zeros(rows.shape)  # (+1, -1: on the plane at the start, moving up, down)
        if dense is not None:
            crossings, leaving = _dense_crossings(ev, rows, dense, g0, g1, first, down, up)
        else:
            c = hermite_coefficients(g0, ev.rate(v0[rows]), g1, ev.rate(v1[rows]), h)
            if first:
                g0, leaving = _start_side(g0, c)
            crossings = transitions(c, g0, g1, zero_above=False, want_down=down, want_up=up)
        for r, s, dirn in crossings:
            at_start = dirn == leaving[r]  # (its crossing of the plane it starts on: at t = 0)
            hits.append(Hit(0.0 if at_start else s, 1, int(rows[r]), ev.axis_index, event=j,
                            direction=dirn))  # fmt: skip
    return hits


def _dense_crossings(
    ev: Plane,
    rows: NDArray[np.intp],
    dense: DenseOutput,
    g0: FloatArray,
    g1: FloatArray,
    first: bool,
    down: bool,
    up: bool,
) -> tuple[list[tuple[int, float, int]], FloatArray]:
    """An event's crossings on the step's dense output (a particle starting on the
    plane counts as just above it, as on the cubic: :func:`_start_side`), and
    where each particle crosses at the start (-1: down; 0: not)."""

    def level(s: float) -> FloatArray:
        return np.asarray(ev.level(dense.position(s)[rows]))

    leaving = np.zeros(g0.shape)
    if first and np.any(g0 == 0.0):
        ahead = np.sign(level(2.0**-20))
        leaving = np.where(g0 == 0.0, np.minimum(ahead, 0.0), 0.0)
        g0 = np.where(g0 == 0.0, np.abs(ahead) * np.finfo(float).tiny, g0)
    crossings = dense_transitions(level, g0, g1, zero_above=False, want_down=down, want_up=up)
    return crossings, leaving


def step_rule_crossings(
    ev: Plane, x0: FloatArray, x1: FloatArray, live: NDArray[np.bool_], first: bool
) -> tuple[NDArray[np.intp], NDArray[np.bool_]]:
    """The ``live`` particles whose whole step ``x0 -> x1 (n, d)`` crossed ``ev`` in a
    wanted direction, and for each whether it ended above the plane."""
    rows = ev.rows[live[ev.rows]]
    g0, g1 = ev.level(x0[rows]), ev.level(x1[rows])
    down, up = ev.wants
    fired = np.zeros(rows.shape, dtype=bool)
    if down:
        fired |= (g0 > 0) & (g1 <= 0)
    if up:
        fired |= (g0 <= 0) & (g1 > 0)
    if first:  # a start on the plane is just above it (see _start_side)
        fired = np.where(g0 == 0, down & (g1 < 0), fired)
    return rows[fired], g1[fired] > 0


def _start_side(g0: FloatArray, c: FloatArray) -> tuple[FloatArray, FloatArray]:
    """At the very start, a particle exactly on an event plane that moves (its
    path's leading term) counts as just above it, on the side its normal points
    to: moving down from it is a downward crossing at t = 0 (a ball thrown down
    from the ground, or dropped on it, lands at once); moving up from it crosses
    nothing (a ball thrown up from the ground lands where it comes down). Returns
    the levels so placed and where each particle crosses at the start (-1: down;
    0: not)."""
    out = g0.copy()
    leaving = np.zeros(g0.shape)
    on = g0 == 0.0
    if on.any():
        lead = np.where(c[:, 1] != 0, c[:, 1], np.where(c[:, 2] != 0, c[:, 2], c[:, 3]))
        leaving[on] = np.minimum(np.sign(lead[on]), 0.0)
        out[on] = np.abs(np.sign(lead[on])) * np.finfo(float).tiny
    return out, leaving

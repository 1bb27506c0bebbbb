"""The compiled gas's Python side: which runs it takes, its inputs, its result.

A gas of hard spheres with no force, in a box with exact contacts, under a
fixed-step method (every method steps a straight line exactly) is stepped by
:mod:`vecmech.kernels.gas`, contact by contact, at compiled speed; the numpy
driver runs everything else with collisions. Calls to the kernel are bounded so
that progress is reported, a stop is honoured and the logs grow between them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..result import CollisionTable, Result
from ..system import Labels
from . import assemble
from .assemble import KernelRecords
from .problem import Problem
from .recorder import grown

__all__ = ["eligible", "run_gas", "worthwhile"]

FloatArray = NDArray[np.float64]
#: Below this many particles the numpy driver is about as quick (and loads nothing).
MIN_PARTICLES = 100
#: The record buffer starts no larger than this (bytes; it grows when full).
RECORD_BYTES = 256 * 2**20
#: Steps a kernel call takes at most (between two calls: progress, a stop).
STEPS_PER_CALL = 64


def eligible(problem: Problem) -> bool:
    """Whether a run is a gas the kernel steps: collisions, no force, no event, a
    box with exact contacts and no open side, a fixed-step method."""
    box = problem.boundary
    if problem.collisions is None or problem.forces.forces or problem.events:
        return False
    if box is None or box.resolve != "exact":
        return False
    if not (np.isfinite(box.lo).all() and np.isfinite(box.hi).all()):
        return False
    return not problem.integrator.adaptive


def worthwhile(problem: Problem) -> bool:
    """Whether the gas is large enough to be worth loading the kernel."""
    return problem.system.n >= MIN_PARTICLES


def run_gas(
    problem: Problem,
    progress: Callable[[float], None] | None = None,
    stop_requested: Callable[[], bool] | None = None,
) -> Result:
    """Run an eligible problem to its end (or to a stop: status ``interrupted``)."""
    from ..kernels import gas as k

    sysm = problem.system
    x, v = sysm.x.copy(), sysm.v.copy()
    col = problem.collisions
    box = problem.boundary
    if col is None or box is None:
        raise ValueError("run_gas needs a run that gas.eligible accepts (collisions and a box)")
    coll = np.zeros(sysm.n, dtype=np.bool_)
    coll[col.rows] = True
    every = min(problem.record_every, 2**62) if problem.record == "steps" else 0
    ends = (float(problem.dt), float(problem.t_end), float(problem.max_steps), every)
    buf = _Buffers(problem, every)
    clock, counters, energy = np.zeros(1), np.array([0, 1, 0, 0], np.int64), np.zeros(2)
    fixed = (k.axes(sysm.d), x, v, sysm.m, sysm.r, coll, box.lo, box.hi, box.restitution,
             (col.group, col.table), ends)  # fmt: skip
    advance: Any = k.advance  # (a numba dispatcher: its call is untyped)
    state = (clock, counters, energy, STEPS_PER_CALL)
    while True:
        code = int(advance(*fixed, buf.records.rec, buf.logs, *state))
        if code == k.DONE:
            return _assemble(problem, buf, counters, "completed")
        done = problem.fraction_done(float(clock[0]), int(counters[0]))
        buf.grow(counters, done if code == k.FULL else None)
        if code == k.FULL:
            continue  # (the run stopped inside a step, at a contact its logs had no room for)
        if progress is not None:
            progress(done)
        if stop_requested is not None and stop_requested():
            buf.records.keep_stop(counters, float(clock[0]), x, v, energy[0], energy[1])
            return _assemble(problem, buf, counters, "interrupted")


class _Buffers:
    """The kernel's records (``t (R,)``, ``x, v (R, n, d)``, the walls' and the
    collisions' work ``(R,)``: :class:`~.assemble.KernelRecords`) and its two logs,
    as long as the run needs at the rate so far (:meth:`grow`)."""

    def __init__(self, problem: Problem, every: int) -> None:
        n, d = problem.system.n, problem.system.d
        self.records = KernelRecords(problem, every, 2, RECORD_BYTES)
        size = 4 * n
        self.logs = (
            np.empty(size), np.empty(size, np.int64), np.empty(size, np.int8),
            np.empty((size, 2, d)),
            np.empty(size), np.empty(size, np.int64), np.empty(size, np.int64),
            np.empty(size), np.empty((size, d)),
        )  # fmt: skip

    def grow(self, counters: NDArray[np.int64], full: float | None) -> None:
        """Make room for a record row and, after a log filled with the fraction
        ``full`` of the run done, room for the whole run at the rate so far
        (with a quarter to spare; four to sixteen times the logs)."""
        self.records.make_room(int(counters[1]))
        if full is not None:
            factor = min(16, max(4, math.ceil(1.25 / max(full, 1e-9))))
            self.logs = tuple(grown(a, factor) for a in self.logs)  # type: ignore[assignment]


def _assemble(problem: Problem, buf: _Buffers, counters: NDArray[np.int64], status: str) -> Result:
    """The recorded states and logs as the run's Result."""
    steps, rows, nwall, ncoll = (int(c) for c in counters)
    t, X, V, walls, pairs = buf.records.rows(rows)
    names = problem.system.names
    wt, wp, ww, wv, ct, ci, cj, cJ, cn = buf.logs
    collisions = CollisionTable(
        ct[:ncoll], Labels(ci[:ncoll].astype(np.intp), names),
        Labels(cj[:ncoll].astype(np.intp), names), cJ[:ncoll], cn[:ncoll],
    )  # fmt: skip
    return assemble.build(
        problem,
        "compiled",
        t=t,
        x=X,
        v=V,
        potential=np.zeros(rows),
        status=status,
        steps=steps,
        nfev=0,
        contacts=assemble.contact_table(
            problem, wt[:nwall], wp[:nwall], ww[:nwall], wv[:nwall, 0], wv[:nwall, 1]
        ),
        boundary_history=walls,
        collisions=collisions,
        collision_history=pairs,
    )

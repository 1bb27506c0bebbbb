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

from ..boundaries import Box
from ..result import CollisionTable, ContactTable, Result
from ..system import Labels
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
    while True:
        code = int(advance(*fixed, buf.rec, buf.logs, clock, counters, energy, STEPS_PER_CALL))
        if code == k.DONE:
            return _assemble(problem, buf, counters, "completed")
        done = problem.fraction_done(float(clock[0]), int(counters[0]))
        buf.grow(counters, done if code == k.FULL else None)
        if code == k.FULL:
            continue  # (the run stopped inside a step, at a contact its logs had no room for)
        if progress is not None:
            progress(done)
        if stop_requested is not None and stop_requested():
            buf.last(clock, x, v, energy, counters)
            return _assemble(problem, buf, counters, "interrupted")


class _Buffers:
    """The kernel's records (``t (R,)``, ``x, v (R, n, d)``, the walls' and the
    collisions' work ``(R,)``) and its two logs; the records four times as long
    when full, the logs as long as the run needs at the rate so far (:meth:`grow`)."""

    def __init__(self, problem: Problem, every: int) -> None:
        sysm = problem.system
        n, d = sysm.n, sysm.d
        need = (math.ceil(problem.step_bound) // every if every else 0) + 2
        rows = min(need, max(16, RECORD_BYTES // (16 * n * d)))
        self.rec = (np.empty(rows), np.empty((rows, n, d)), np.empty((rows, n, d)),
                    np.zeros(rows), np.zeros(rows))  # fmt: skip
        self.rec[0][0], self.rec[1][0], self.rec[2][0] = 0.0, sysm.x, sysm.v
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
        if counters[1] + 1 >= self.rec[0].shape[0]:
            self.rec = tuple(grown(a) for a in self.rec)  # type: ignore[assignment]
        if full is not None:
            factor = min(16, max(4, math.ceil(1.25 / max(full, 1e-9))))
            self.logs = tuple(grown(a, factor) for a in self.logs)  # type: ignore[assignment]

    def last(
        self,
        clock: FloatArray,
        x: FloatArray,
        v: FloatArray,
        energy: FloatArray,
        counters: NDArray[np.int64],
    ) -> None:
        """Record the state a stopped run is in, unless it was just recorded."""
        r = int(counters[1])
        if self.rec[0][r - 1] != clock[0]:
            for a, now in zip(self.rec, (clock[0], x, v, energy[0], energy[1]), strict=True):
                a[r] = now
            counters[1] += 1


def _assemble(problem: Problem, buf: _Buffers, counters: NDArray[np.int64], status: str) -> Result:
    """The recorded states and logs as a Result with the driver's conventions."""
    steps, rows, nwall, ncoll = (int(c) for c in counters)
    t, X, V, walls, pairs = (a[:rows] for a in buf.rec)
    m = problem.system.m
    names = problem.system.names
    wt, wp, ww, wv, ct, ci, cj, cJ, cn = buf.logs
    wall_names = [Box.wall_name(k, side) for k in range(3) for side in (0, 1)]
    contacts = ContactTable(
        wt[:nwall], Labels(wp[:nwall].astype(np.intp), names),
        Labels(ww[:nwall].astype(np.intp), wall_names), wv[:nwall, 0], wv[:nwall, 1],
    )  # fmt: skip
    collisions = CollisionTable(
        ct[:ncoll], Labels(ci[:ncoll].astype(np.intp), names),
        Labels(cj[:ncoll].astype(np.intp), names), cJ[:ncoll], cn[:ncoll],
    )  # fmt: skip
    interrupted = status == "interrupted"
    return Result(
        t=t,
        x=X,
        v=V,
        kinetic=0.5 * np.sum(m * np.sum(V * V, axis=2), axis=1),
        potential=np.zeros(rows),
        names=list(names),
        m=m.copy(),
        method=problem.integrator.name,
        status=status,
        message=(
            f"interrupted at t = {float(t[-1]):.9g} s after {steps} steps"
            if interrupted
            else problem.end_message(steps, float(t[-1]))
        ),
        steps=steps,
        nfev=0,
        contacts=contacts,
        work_history=np.zeros((rows, 0)),
        work_names=[],
        boundary_history=walls,
        collisions=collisions,
        collision_history=pairs,
        engine="compiled",
    )

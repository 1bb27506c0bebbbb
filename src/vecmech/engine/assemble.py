"""The one Result builder: what a run recorded, whichever executor ran it, as a
:class:`~vecmech.result.Result`; and the record buffers of the compiled executors.

Every executor hands :func:`build` its recorded times and states and its logs;
the builder adds what is the same for all of them: the particles' names and
masses (copies), the method's name, the kinetic energy of each recorded state
(:func:`kinetic_history`: one sum, so every engine gives the same bits), the
work ledger's column names, and the walls' and the contacts' tables
(:func:`contact_table`). The end messages are :class:`~.problem.Problem`'s
(:meth:`~.problem.Problem.end_message`, :meth:`~.problem.Problem.terminal_message`,
:meth:`~.problem.Problem.interrupted_message`).

:class:`KernelRecords` is the compiled whole-system executor's and the gas's
record: preallocated rows that grow four times between the kernel's calls, and
the row of the state a stopped run stopped in.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..boundaries import Box
from ..records import Collision, Contact, Event
from ..result import ContactTable, Result
from ..system import Labels
from .problem import Problem
from .recorder import grown

__all__ = [
    "KernelRecords",
    "build",
    "contact_table",
    "kinetic_history",
    "wall_names",
]

FloatArray = NDArray[np.float64]


def kinetic_history(m: FloatArray, V: FloatArray) -> FloatArray:
    """The kinetic energy ``Σ ½ m |v|²`` (J) of each recorded state: ``m (n,)``,
    ``V (R, n, d)``; shape ``(R,)``. The one sum every executor's result uses
    (``|v|²`` of each particle, then the masses' weighted sum: one ``(R, n)``
    temporary, where ``m * V * V`` would take three of ``(R, n, d)``)."""
    return np.asarray(0.5 * (np.einsum("rnd,rnd->rn", V, V) @ m))


def wall_names() -> list[str]:
    """The names of a box's walls in the order of their codes ``2 axis + side``."""
    return [Box.wall_name(k, side) for k in range(3) for side in (0, 1)]


def contact_table(
    problem: Problem,
    t: FloatArray,
    particle: NDArray[Any],
    wall: NDArray[Any],
    before: FloatArray,
    after: FloatArray,
) -> ContactTable:
    """A compiled log of wall contacts as the result's table: times ``(L,)``, the
    particles' indices and the walls' codes ``(L,)``, the velocities before and
    after ``(L, d)``."""
    return ContactTable(
        t,
        Labels(np.asarray(particle, dtype=np.intp), problem.system.names),
        Labels(np.asarray(wall, dtype=np.intp), wall_names()),
        before,
        after,
    )


def build(
    problem: Problem,
    engine: str,
    *,
    t: FloatArray,
    x: FloatArray,
    v: FloatArray,
    potential: FloatArray,
    status: str,
    steps: int,
    nfev: int,
    work_history: FloatArray | None = None,
    boundary_history: FloatArray | None = None,
    events: Sequence[Event] | None = None,
    contacts: Sequence[Contact] | None = None,
    collisions: Sequence[Collision] | None = None,
    collision_history: FloatArray | None = None,
    message: str | None = None,
    **more: Any,
) -> Result:
    """The Result of a run of ``problem`` on ``engine`` (``"numpy"`` or
    ``"compiled"``) that recorded ``t (R,)`` and ``x, v (R, n, d)``, with the
    potential energy ``(R,)`` of each recorded state; ``more`` are the
    executor's own columns (``particle_work``, ``tension``, ...). The work
    ledger's columns are the problem's :attr:`~.problem.Problem.work_names`
    (``work_history`` zero without one). Without a ``message``, the run's is its
    end's (:meth:`~.problem.Problem.end_message`) or, ``status`` being
    ``"interrupted"``, its stop's (:meth:`~.problem.Problem.interrupted_message`)."""
    R = t.shape[0]
    sysm = problem.system
    if message is None:
        end = float(t[-1])
        message = (
            problem.interrupted_message(end, steps)
            if status == "interrupted"
            else problem.end_message(steps, end)
        )
    columns = list(problem.work_names)
    return Result(
        t=t,
        x=x,
        v=v,
        kinetic=kinetic_history(sysm.m, v),
        potential=potential,
        names=list(sysm.names),
        m=sysm.m.copy(),
        method=problem.integrator.name,
        status=status,
        message=message,
        steps=steps,
        nfev=nfev,
        events=[] if events is None else events,
        contacts=[] if contacts is None else contacts,
        collisions=[] if collisions is None else collisions,
        work_history=np.zeros((R, len(columns))) if work_history is None else work_history,
        work_names=columns,
        boundary_history=np.zeros(R) if boundary_history is None else boundary_history,
        collision_history=np.zeros(0) if collision_history is None else collision_history,
        engine=engine,
        **more,
    )


class KernelRecords:
    """Recorded rows a compiled kernel writes: ``t (R,)``, ``x, v (R, n, d)`` and
    ``extra`` cumulative energies ``(R,)`` each (the walls' work, the collisions'),
    row 0 the initial state.

    Parameters
    ----------
    problem : Problem
    every : int
        The record cadence in steps (0: the ends only).
    extra : int
        The energy columns after ``v``.
    byte_limit : int
        The most bytes of states the buffers start with (they grow when full).
    bound : float, optional
        The steps the run takes at most (default the problem's
        :attr:`~.problem.Problem.step_bound`).
    """

    def __init__(
        self, problem: Problem, every: int, extra: int, byte_limit: int, bound: float | None = None
    ) -> None:
        sysm = problem.system
        n, d = sysm.n, sysm.d
        steps = math.ceil(problem.step_bound if bound is None else bound)
        need = (steps // every if every else 0) + 2
        rows = min(need, max(16, byte_limit // (16 * n * d)))
        states = (np.empty(rows), np.empty((rows, n, d)), np.empty((rows, n, d)))
        self.rec: tuple[NDArray[Any], ...] = (*states, *(np.zeros(rows) for _ in range(extra)))
        self.rec[0][0], self.rec[1][0], self.rec[2][0] = 0.0, sysm.x, sysm.v

    def make_room(self, row: int) -> None:
        """Grow the buffers (four times) unless row ``row + 1`` fits."""
        if row + 1 >= self.rec[0].shape[0]:
            self.rec = tuple(grown(a) for a in self.rec)

    def keep_stop(self, counters: NDArray[np.int64], t: float, *state: Any) -> None:
        """Record the state ``(x, v, *energies)`` a stopped run is in at time ``t``
        as the row ``counters[1]`` (and count it), unless that time was just
        recorded; :meth:`make_room` made room for it."""
        r = int(counters[1])
        if self.rec[0][r - 1] != t:
            for a, now in zip(self.rec, (t, *state), strict=True):
                a[r] = now
            counters[1] += 1

    def rows(self, count: int) -> tuple[NDArray[Any], ...]:
        """The first ``count`` rows of each column (views)."""
        return tuple(a[:count] for a in self.rec)

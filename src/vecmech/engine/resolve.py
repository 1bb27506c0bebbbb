"""Phase 2 of the numpy driver's step: locate and resolve.

:class:`StepThrough` finishes a step of a :class:`~.driver.Run` from its trial:
the wall contacts, the contacts between spheres, the constraints' transitions
and the exact events on the step's interpolant, taken in time order. The system
is re-stepped to each with the integrator itself; the contact is resolved (or
the event logged, its particle frozen, the run ended) and the rest of the step
taken again from there, a :class:`_Segment` at a time. Particles that do not
interact (forces on each alone, no collisions, a fixed step) take their contacts
each by itself, so that one particle's contact never splits another's step: each
path is the bits of that particle alone.
"""

from __future__ import annotations

from dataclasses import replace
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..boundaries import MAX_SEGMENTS, same_instant
from ..events import Plane
from ..integrators import Dynamics, StepResult
from ..records import Contact, Event
from ..roots import UNRESOLVED, unresolved
from .locate import GRIP, TAUT, Hit, event_hits, sort_hits
from .pairs import PairError
from .slack import switch, transition_hits
from .trust import resolving_step

if TYPE_CHECKING:
    from .driver import Run

__all__ = ["StepThrough"]

FloatArray = NDArray[np.float64]


class StepThrough:
    """The locate-and-resolve phase of ``run``'s steps (see the module): it reads
    and moves the run's state, its walls, pairs, constraints, ledger and logs."""

    def __init__(self, run: Run) -> None:
        self.run = run

    def advance(self, h: float, F: FloatArray, trial: StepResult) -> tuple[FloatArray, bool]:
        """Finish a step of size ``h`` from the current state, given its trial: each
        contact and exact event inside it resolved in time order.

        Returns the per-force array at the new state and whether the run terminated.
        """
        run = self.run
        seg = _Segment(run.t, run.x, run.v, F, h, run.steps == 0, run.dyn)
        hits = None
        if self._rowwise and _finite(trial):
            hits = self._hits(seg, trial)
            if any(hit.kind == 0 for hit in hits):
                return self._advance_rows(seg, trial, hits), False
        x1, v1, F1, stop, carry = self._segments(seg, trial, hits)
        run.x, run.v, run.carry = x1, v1, carry
        return F1, stop

    @property
    def _rowwise(self) -> bool:
        """Whether each particle's contacts split its own step only: particles that
        do not interact (forces on each alone, no collisions), a fixed step and no
        terminal event. Then a particle's path does not depend on the others."""
        p = self.run.problem
        return (
            p.system.n > 1
            and p.independent
            and p.collisions is None
            and not p.integrator.adaptive
            and not any(ev.terminal for ev in p.events)
        )

    def _advance_rows(self, seg: _Segment, trial: StepResult, hits: list[Hit]) -> FloatArray:
        """:meth:`advance` for particles that do not interact, when some meet a wall
        in the step: the others keep the trial (their events resolved on it), and
        each of those particles takes its contacts by itself, as it would alone.
        Returns the per-force array at the new state."""
        run = self.run
        busy = sorted({hit.row for hit in hits if hit.kind == 0})
        quiet = np.ones(run.problem.system.n, dtype=bool)
        quiet[busy] = False
        held = run._held()
        seg_work = None if trial.work is None else trial.work.copy()
        logged = len(run.event_log), len(run.walls.log)
        for hit in hits:
            if hit.kind == 1 and quiet[hit.row] and not run.frozen[hit.row]:
                self._event(seg, hit, trial, held, seg_work)  # (none is terminal)
        x1, v1 = trial.x, trial.v
        F1 = trial.F1 if trial.F1 is not None else run._eval(seg.t + seg.h, x1, v1)
        run.ledger.add_step(
            seg.x[quiet], seg.F[:, quiet], x1[quiet], F1[:, quiet],
            None if seg_work is None else seg_work[:, quiet], held[quiet],
        )  # fmt: skip
        for r in busy:
            x1[r], v1[r], F1[:, r] = self._advance_alone(seg, r, trial, hits)
        run.event_log[logged[0] :] = sorted(run.event_log[logged[0] :], key=_time)
        run.walls.log[logged[1] :] = sorted(run.walls.log[logged[1] :], key=_time)
        run.x, run.v, run.carry = x1, v1, None
        return F1

    def _advance_alone(
        self, seg: _Segment, row: int, trial: StepResult, hits: list[Hit]
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Particle ``row``'s step from the start of ``seg``, taken by itself from
        its row of the system's ``trial`` and ``hits`` (the bits of its own trial:
        the forces act on each particle alone): its position and velocity at the
        end, shape ``(d,)``, and its per-force array there, shape ``(k, d)``."""
        run = self.run
        idx = np.array([row], dtype=np.intp)
        dyn = Dynamics(run.problem.forces, run.problem.system.m[idx], idx)
        one = _Segment(seg.t, seg.x[idx], seg.v[idx], seg.F[:, idx], seg.h, seg.first, dyn, idx)
        F1 = None if trial.F1 is None else trial.F1[:, idx]
        work = None if trial.work is None else trial.work[:, idx]
        own = StepResult(trial.x[idx], trial.v[idx], F1, work=work)
        x1, v1, F1, _, _ = self._segments(
            one, own, [replace(h, row=0) for h in hits if h.row == row]
        )
        return x1[0], v1[0], F1[:, 0]

    def _segments(
        self, seg: _Segment, trial: StepResult, hits: list[Hit] | None = None
    ) -> tuple[FloatArray, FloatArray, FloatArray, bool, FloatArray | None]:
        """The segments of a step from ``seg`` (its rows), given its trial (and its
        hits, if found already): each contact and exact event resolved in time order.

        Returns the state at the end, the per-force array there, whether a terminal
        event ended the run, and what the method carries to the next step.
        """
        run = self.run
        for segment in range(MAX_SEGMENTS):
            x1, v1 = trial.x, trial.v
            if not _finite(trial):
                # no contact or event is found on a NaN path: the step loop reports it
                return x1, v1, seg.F, False, None
            if segment and segment % 64 == 0:
                run._guard_time()  # a long contact cascade is bounded too
            held = seg.take(run._held())
            seg_work = None if trial.work is None else trial.work.copy()
            contact, ended = self._events_before_contact(seg, trial, held, seg_work, hits)
            hits = None
            if ended is not None:
                return run.x, run.v, ended, True, None
            if not contact:
                F1 = trial.F1
                if F1 is None:
                    F1 = run._eval(seg.t + seg.h, x1, v1, seg.dyn)
                motion = (seg.v, v1, seg.h)
                run.ledger.add_step(seg.x, seg.F, x1, F1, seg_work, held, motion)
                run.ledger.add_collisions(trial.held)
                return x1, v1, F1, False, trial.carry if segment == 0 else None
            self._contact(seg, contact, held)
            if seg.h <= 1e-14 * seg.h0:
                return seg.x, seg.v, seg.F, False, None
            trial = run._trial(seg.t, seg.x, seg.v, seg.h, seg.F, dyn=seg.dyn, rows=seg.rows)
        raise run._fail(f"more than {MAX_SEGMENTS} contacts inside one step")

    def _hits(self, seg: _Segment, trial: StepResult) -> list[Hit]:
        """Every contact and exact event on the segment's trial, in time order (rows
        of the segment's arrays)."""
        run = self.run
        live = seg.take(~run.frozen)
        x1, v1, dense = trial.x, trial.v, trial.dense
        walls, rows = run.walls, seg.rows
        hits = walls.hits(seg.x, seg.v, x1, v1, seg.h, live, dense, rows) if walls.exact else []
        if rows is None:
            hits += self._pair_hits(seg, trial, live)
        events = run.problem.events
        hits += event_hits(events, seg.x, seg.v, x1, v1, seg.h, live, seg.first, dense, rows)
        if run.held is not None and run._transitions:
            p = run.problem
            restep = partial(self._restep, seg)
            start = (seg.x, seg.v)
            hits += transition_hits(
                run.held, p.forces, p.system.m, seg.t, start, trial, seg.h, restep
            )
        return sort_hits(hits)

    def _pair_hits(self, seg: _Segment, trial: StepResult, live: NDArray[np.bool_]) -> list[Hit]:
        """The contacts between spheres on the trial; spheres at rest in contact
        that the trial takes into each other come to rest in contact first (the
        trial is held again, as a wall holds a ball resting on it)."""
        run = self.run
        pairs = run.pairs
        for _ in range(4):
            hits, sinking = pairs.hits(seg.x, seg.v, trial.x, trial.v, seg.h, live)
            if not sinking:
                return hits
            pairs.resting.update(sinking)
            trial.held += pairs.hold(trial.x, trial.v, run._inverse_masses(), seg.F.sum(axis=0))
            trial.F1, trial.carry, trial.dense = None, None, None
        a, b = (run.problem.system.names[k] for k in sinking[0])
        raise run._fail(f"particles {a!r} and {b!r} could not be held at rest in contact")

    def _events_before_contact(
        self,
        seg: _Segment,
        trial: StepResult,
        held: NDArray[np.bool_],
        seg_work: FloatArray | None,
        hits: list[Hit] | None = None,
    ) -> tuple[list[Hit], FloatArray | None]:
        """Resolve the exact events before the segment's first contact (among
        ``hits``, or those on the trial); returns the first contact's hits (all at
        its instant) and, if a terminal event ended the run, the per-force array at
        its state."""
        contact: list[Hit] = []
        for hit in self._hits(seg, trial) if hits is None else hits:
            if self.run.frozen[seg.row(hit.row)]:
                continue
            if contact:
                if hit.kind != 1 and hit.s <= same_instant(contact[0].s):
                    contact.append(hit)
                continue
            if hit.kind != 1:  # a contact, or a string's transition
                contact.append(hit)
                continue
            ended = self._event(seg, hit, trial, held, seg_work)
            if ended is not None:
                return contact, ended
        return contact, None

    def _event(
        self,
        seg: _Segment,
        hit: Hit,
        trial: StepResult,
        held: NDArray[np.bool_],
        seg_work: FloatArray | None,
    ) -> FloatArray | None:
        """Resolve one exact event inside the segment: log it, freeze its particle or
        end the run (returning the per-force array at the event)."""
        run = self.run
        ev = run.problem.events[hit.event]
        tau = hit.s * seg.h
        # Only the hit particle's row of a re-step to a non-terminal event is used;
        # unless that particle is held (it is not frozen, so: it rests on a wall), the
        # other rows need no holding (which costs O(n) a re-step, and there is one per
        # event), and with forces that act on each particle alone the particle is
        # advanced by itself (row j of the re-step is the hit particle's)
        own_row = not ev.terminal and not held[hit.row]
        if own_row and run.problem.independent:
            re = self._restep(seg, tau, hold=False, rows=[hit.row])
            j = 0
        else:
            re = self._restep(seg, tau, hold=not own_row)
            j = hit.row
        xe, ve = re.x, re.v
        row = seg.row(hit.row)
        self._check_resolved(ev, seg, trial, hit.row, float(ev.level(xe[j])), tau)
        ev.place(xe[j])
        run._log_event(hit.event, row, seg.t + tau, xe[j], ve[j], hit.direction)
        if ev.terminal:
            Fe = run._eval(seg.t + tau, xe, ve, seg.dyn)
            run.ledger.add_step(seg.x, seg.F, xe, Fe, re.work, held, (seg.v, ve, tau))
            run.ledger.add_collisions(re.held)
            run.t, run.x, run.v = seg.t + tau, xe, ve
            run._terminate(ev, row, seg.t + tau)
            return Fe
        if ev.freeze:
            run.frozen[row] = True
            trial.x[hit.row], trial.v[hit.row] = xe[j], ve[j]
            trial.F1 = None
            trial.carry = None
            if seg_work is not None and re.work is not None:
                seg_work[:, hit.row] = re.work[:, j]
        return None

    def _check_resolved(
        self, ev: Plane, seg: _Segment, trial: StepResult, i: int, g_re: float, tau: float
    ) -> None:
        """Fail the run where the method's own step to an event's crossing (on the
        segment's row ``i``) ends off the plane, at level ``g_re``, by more than
        :data:`~vecmech.roots.UNRESOLVED` of the level's motion over the segment:
        the crossing is the interpolant's, not the method's."""
        run = self.run
        x0, v0, x1, v1 = seg.x[i], seg.v[i], trial.x[i], trial.v[i]
        g0, g1 = float(ev.level(x0)), float(ev.level(x1))
        off = unresolved(g_re, g0, g1, float(ev.rate(v0)), float(ev.rate(v1)), seg.h)
        if off <= UNRESOLVED:
            return
        p = run.problem
        step = "the adaptive step" if p.integrator.adaptive else f"dt = {p.dt:.3g} s"
        raise run._fail(
            f"event {ev.name!r} is not resolved: the step's interpolant crosses the plane at "
            f"t = {seg.t + tau:.9g} s, where the method's own step ends {abs(g_re):.3g} m from "
            f"it ({off:.0%} of the step's scale, above {UNRESOLVED:.0%}); {step} is too long "
            f"for this motion: {self._shorter_step(seg, off)}",
            p.system.names[seg.row(i)],
        )

    def _shorter_step(self, seg: _Segment, off: float) -> str:
        """What step to take instead, where a step of ``seg.h`` left an event
        unresolved by ``off`` of its scale: below the forces' shortest timescale at
        the segment's start where one is shorter than the step; else the step scaled
        down in proportion (a first guess: the miss falls at least as fast as h)."""
        run = self.run
        v = seg.v
        if seg.rows is not None:  # (the forces read the whole system's rows)
            v = np.zeros((run.problem.system.n, seg.v.shape[1]))
            v[seg.rows] = seg.v
        limit, why = resolving_step(run.problem, v)
        if limit < seg.h:
            return f"take a step below {limit:.2g} s ({why}, at the step's start)"
        return f"take a step below about {seg.h * UNRESOLVED / off:.2g} s"

    def _contact(self, seg: _Segment, contact: list[Hit], held: NDArray[np.bool_]) -> None:
        """Re-step to the contacts' instant, resolve them (walls, then pairs) and
        move the segment's start there."""
        run = self.run
        tau = contact[0].s * seg.h
        re = self._restep(seg, tau)
        xc, vc = re.x, re.v
        on_walls = [hit for hit in contact if hit.kind == 0 and hit.other < 0]
        pairs = [hit for hit in contact if hit.kind == 0 and hit.other >= 0]
        strings = [hit for hit in contact if hit.kind in (TAUT, GRIP)]
        if on_walls:
            run.walls.place(on_walls, xc)
        Fpre = run._eval(seg.t + tau, xc, vc, seg.dyn)
        run.ledger.add_step(seg.x, seg.F, xc, Fpre, re.work, held, (seg.v, vc, tau))
        run.ledger.add_collisions(re.held)
        if on_walls:
            a = seg.dyn.accel(Fpre)
            t, dt = seg.t + tau, run.problem.dt
            before = run.walls.reflect(on_walls, vc, a, dt, t, run._names, seg.rows)
            run.ledger.add_reflections(seg.dyn.m, before, vc)
        if pairs:
            w, a = run._inverse_masses(), run.dyn.accel(Fpre)
            try:
                change = run.pairs.resolve(pairs, xc, vc, w, a, run.problem.dt, seg.t + tau)
            except PairError as err:
                raise run._fail(str(err)) from None
            run.ledger.add_collisions(change)
        tied, m = run.held, run.problem.system.m
        if strings and tied is not None:  # (a taut string's jerk changes vc)
            applied = Fpre[: len(run.problem.forces)].sum(axis=0)
            for hit in strings:
                name = run._names[hit.row]
                changes, event = switch(
                    tied, hit, seg.t + tau, xc, vc, m, name, applied, run.problem.dt
                )
                for row, work in changes:
                    run.ledger.add_constraint(row, work)
                run.event_log.append(event)
        again = seg.dyn.velocity_dependent or bool(strings)
        Fpost = run._eval(seg.t + tau, xc, vc, seg.dyn) if again else Fpre
        seg.move(xc, vc, Fpost, tau)

    def _restep(
        self, seg: _Segment, tau: float, hold: bool = True, rows: list[int] | None = None
    ) -> StepResult:
        """The segment's particles advanced by ``tau`` from its start with the
        integrator itself; with ``hold=False`` frozen and resting particles are not
        held (for a caller that reads only rows that are neither); with ``rows`` (of
        the segment's arrays; a per-particle force set, ``hold=False``) only those
        particles, by themselves: the result's rows are theirs, in that order."""
        run = self.run
        x, v, F = seg.x, seg.v, seg.F
        dyn, on = seg.dyn, seg.rows
        if rows is not None:
            idx = np.asarray(rows, dtype=np.intp)
            x, v, F = x[idx], v[idx], F[:, idx]
            on = idx if seg.rows is None else seg.rows[idx]
            dyn = Dynamics(run.problem.forces, run.problem.system.m[on], on)
        if tau <= 0.0:
            return StepResult(x.copy(), v.copy(), work=np.zeros((len(F), x.shape[0])))
        return run._trial(seg.t, x, v, tau, F, hold and rows is None, dyn, rows=on)


class _Segment:
    """The start of the part of a step not yet taken (after the contacts so far),
    for the system's particles ``rows`` (all of them when None), whose right-hand
    side is ``dyn``; ``h0`` is the whole step."""

    def __init__(
        self,
        t: float,
        x: FloatArray,
        v: FloatArray,
        F: FloatArray,
        h: float,
        first: bool,
        dyn: Dynamics,
        rows: NDArray[np.intp] | None = None,
    ) -> None:
        self.t, self.x, self.v, self.F, self.h, self.first = t, x, v, F, h, first
        self.h0, self.dyn, self.rows = h, dyn, rows

    def row(self, i: int) -> int:
        """The system's index of the segment's row ``i``."""
        return i if self.rows is None else int(self.rows[i])

    def take(self, a: NDArray[Any]) -> NDArray[Any]:
        """The segment's rows of a per-particle array (first axis)."""
        return a if self.rows is None else a[self.rows]

    def move(self, x: FloatArray, v: FloatArray, F: FloatArray, tau: float) -> None:
        """Start the rest of the step at time ``t + tau``, state ``x, v``, forces ``F``."""
        self.t, self.x, self.v, self.F = self.t + tau, x, v, F
        self.h -= tau
        self.first = False


def _finite(trial: StepResult) -> bool:
    """Whether a trial step's state is finite."""
    return bool(np.isfinite(trial.x).all() and np.isfinite(trial.v).all())


def _time(entry: Event | Contact) -> float:
    return entry.t

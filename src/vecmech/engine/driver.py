"""The numpy driver: a :class:`Run` of a :class:`~.problem.Problem`, one step at a time.

Each step reads as its phases, in this order:

1. **trial**: the integrator's step from the current state, with the forces at
   the start (reused from the step before); an adaptive method retries with a
   smaller step until its error estimate accepts.
2. **locate and resolve** (:class:`~.resolve.StepThrough`): wall contacts,
   contacts between spheres, the constraints' transitions and exact events on
   the step's interpolant, in time order, each resolved at its instant and the
   rest of the step taken again.
3. **guard the state**: a non-finite state ends the run at the last good one.
4. **walls by the chapter's rule** (``resolve = "clamp"``) and **step-rule events**.
5. **ledger and guards**: the work ledger took each (sub)step as it was made;
   the energy-error and wall-clock guards are checked.
6. **record**, progress, and the step hook.

:meth:`Run.state` and :meth:`Run.restore` carry everything the loop needs
through a checkpoint.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import SimulationError
from ..events import Plane
from ..integrators import Dynamics, StepResult
from ..integrators.control import COLLAPSED, retry_loop
from ..result import Event, Result
from . import assemble, free_body
from .ledger import Ledger
from .locate import step_rule_crossings
from .pairs import Pairs
from .problem import Problem
from .recorder import Recorder
from .resolve import StepThrough
from .slack import settle_at_start
from .trust import warnings_of
from .walls import Walls

__all__ = ["Run"]

FloatArray = NDArray[np.float64]
#: The record buffers start no larger than this many floats (they double if needed).
_RECORD_FLOATS = 4_000_000


class Run:
    """One run of ``problem`` on the numpy driver: :meth:`run` to the end, or
    :meth:`start` and :meth:`step` by hand.

    Parameters
    ----------
    problem : Problem
    progress : callable, optional
        Called now and then with the fraction done (0 to 1).
    step_hook : callable, optional
        Called with the run after every completed step; returning True stops the
        run cleanly (status ``interrupted``). The command line uses it for
        checkpoints, output chunks and Ctrl-C.

    Attributes
    ----------
    t : float
        Time now (s).
    steps : int
        Steps completed.
    x, v : ndarray, shape (n, d)
        State now.
    records : Recorder
        What was recorded so far.
    status, message : str
        How the run ended (``completed``, ``terminated``, ``interrupted``, ``failed``).
    """

    def __init__(
        self,
        problem: Problem,
        progress: Callable[[float], None] | None = None,
        step_hook: Callable[[Run], bool] | None = None,
    ) -> None:
        self.problem = p = problem
        n, d = p.system.n, p.system.d
        self.progress = progress
        self.step_hook = step_hook
        self.held = None if p.constraints is None else p.constraints.for_run()
        self.dyn = Dynamics(p.forces, p.system.m, constraints=self.held)
        self.t = 0.0
        self.steps = 0
        self.x, self.v = p.system.x, p.system.v  # the caller's arrays until start()
        self.F = np.zeros((max(len(p.forces), 1), n, d))
        self.h = p.dt
        #: what the method carried from the last step (IAS15's predictor), or None
        self.carry: FloatArray | None = None
        self.frozen = np.zeros(n, dtype=bool)
        self.walls = Walls(p.boundary, n, d)
        self.pairs = Pairs(p.collisions, p.system)
        self.ledger = Ledger(p)
        self.event_log: list[Event] = []
        self.status = "completed"
        self.message = ""
        self._nfev0 = p.forces.nfev
        self._started = False
        self._resumed = False
        self._wall_start = 0.0
        self._records: Recorder | None = None
        self._names = p.system.names
        self.through = StepThrough(self)

    # -- public ---------------------------------------------------------------------
    @property
    def records(self) -> Recorder:
        """The recorded rows so far (made on first use)."""
        if self._records is None:
            p = self.problem
            est = p.max_steps if not p.integrator.adaptive else 1000
            if math.isfinite(p.t_end) and not p.integrator.adaptive:
                est = min(est, math.ceil(min(p.t_end / p.dt, 1e18)) + 1)
            cap = 2 + (int(est) // p.record_every if math.isfinite(est) else 1000)
            n, d = p.system.n, p.system.d
            rows = min(cap, max(2, _RECORD_FLOATS // (n * d)))
            c = len(p.constraint_names)
            self._records = Recorder(n, d, len(p.work_names), rows, c)
        return self._records

    @property
    def nfev(self) -> int:
        """Force evaluations so far."""
        return self.problem.forces.nfev - self._nfev0

    @property
    def finished(self) -> bool:
        """Whether the run has reached its end (time, steps, an event or a failure)."""
        return self.status != "completed" or self._natural_end() is not None

    def run(self) -> Result:
        """Run to the end and return the result."""
        # Non-finite states are detected after every step and raised as SimulationError,
        # so numpy's floating-point warnings would only repeat that news.
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            return self._loop()

    def start(self) -> None:
        """Take the initial state (a copy of the system's), record it and evaluate
        the forces there; a restored run needs none of this."""
        if self._started or self._resumed:
            return
        self._started = True
        self.x, self.v = self.x.copy(), self.v.copy()
        self.F = self._eval(self.t, self.x, self.v)
        if self.held is not None and self._transitions:
            applied = self.F[: len(self.problem.forces)].sum(axis=0)
            if settle_at_start(self.held, self.x, self.v, applied):
                self.F = self._eval(self.t, self.x, self.v)  # (slack strings', stuck friction)
        self._record()
        self._release(self.F)
        if self.pairs.collisions is not None:  # spheres at rest, pressed together, rest
            w, a = self._inverse_masses(), self.dyn.accel(self.F)
            self.ledger.add_collisions(
                self.pairs.settle_touching(self.x, self.v, w, a, self.problem.dt)
            )
        self.h = self.problem.dt
        self._wall_start = time.monotonic()

    def step(self) -> bool:
        """Take one step, phase by phase, and record it if it is a recording step
        or the last; True when the run has ended (its ``status`` and ``message``
        say why; a run that has ended takes no more steps). Raises
        SimulationError on failure."""
        self.start()
        if self._ended():
            return True
        x0, v0, t0 = self.x, self.v, self.t
        h, trial = self._trial_phase()
        F, stop = self.through.advance(h, self.F, trial)
        if not stop:
            p = self.problem
            adaptive = p.integrator.adaptive
            self.t = t0 + h if adaptive else min((self.steps + 1) * p.dt, p.t_end)
        self.steps += 1
        self._check_finite(x0, v0, t0)
        if not stop and self.walls.box is not None and not self.walls.exact:
            F = self._clamp(F)
        if not stop:
            stop = self._step_rule_events(x0)
        self._release(F)
        self.F = F
        self._guards()
        ended = stop or self._ended()
        if ended or self._recording_step():
            self._record()
        return ended

    def result(self) -> Result:
        """What the run has recorded so far, as a Result."""
        rec = self.records
        p = self.problem
        held: dict[str, Any] = {}
        if p.constraints is not None:
            held = dict(
                constraint_names=p.constraint_names,
                constraint_forces=p.constraint_forces,
                tension=rec.column("tension"),
            )
        res = assemble.build(
            p,
            "numpy",
            t=rec.column("t"),
            x=rec.column("x"),
            v=rec.column("v"),
            potential=rec.column("potential"),
            status=self.status,
            message=self.message,
            steps=self.steps,
            nfev=self.nfev,
            events=list(self.event_log),
            contacts=list(self.walls.log),
            work_history=rec.column("work"),
            boundary_history=rec.column("boundary"),
            collisions=list(self.pairs.log),
            collision_history=rec.column("collision") if p.collisions else None,
            **held,
        )
        res.check_with(partial(warnings_of, p))
        free_body.attach(res, p)
        return res

    def stopped_at_start(self, message: str) -> Result:
        """The result of a run stopped before anything was kept: its initial state
        only, status ``interrupted``."""
        self.x, self.v = self.x.copy(), self.v.copy()
        self._record()
        self.status, self.message = "interrupted", message
        return self.result()

    def state(self) -> dict[str, Any]:
        """Everything the loop needs to go on exactly as if it had never stopped."""
        return {
            "t": self.t,
            "steps": self.steps,
            "h": self.h,
            "nfev": self.nfev,
            "x": self.x,
            "v": self.v,
            "F": self.F,
            "carry": np.zeros(0) if self.carry is None else self.carry,
            "frozen": self.frozen,
            "taut": np.zeros(0, bool) if self.held is None else self.held.active,
            "stuck": np.zeros(0, bool) if self.held is None else self.held.stuck,
            **self.walls.state(),
            **self.pairs.state(),
            **self.ledger.state(),
            **self.records.state(),
            "events": [e.as_dict() for e in self.event_log],
            "status": self.status,
            "message": self.message,
        }

    def restore(self, st: dict[str, Any]) -> None:
        """Put an unstarted run in a state saved by :meth:`state`."""
        p = self.problem
        self.t, self.steps, self.h = float(st["t"]), int(st["steps"]), float(st["h"])
        self._nfev0 = p.forces.nfev - int(st["nfev"])
        self.x, self.v, self.F = (np.array(st[k], dtype=float) for k in ("x", "v", "F"))
        carry = np.array(st.get("carry", ()), dtype=float)  # (older checkpoints: none)
        self.carry = carry if carry.size else None
        self.frozen = np.array(st["frozen"], dtype=bool)
        if self.held is not None:
            self.held.active = np.array(st.get("taut", self.held.active), dtype=bool)
            self.held.stuck = np.array(st.get("stuck", self.held.stuck), dtype=bool)
        self.walls.restore(st)
        self.pairs.restore(st)
        self.ledger.restore(st)
        c = len(p.constraint_names)
        self._records = Recorder.from_state(st, p.system.n, p.system.d, len(p.work_names), c)
        self.event_log = [Event.from_dict(e) for e in st["events"]]
        # (a checkpoint written by an older version has neither: it was running)
        self.status = str(st.get("status", "completed"))
        self.message = str(st.get("message", ""))
        self._resumed = True
        self._wall_start = time.monotonic()

    # -- the loop ---------------------------------------------------------------------
    def _loop(self) -> Result:
        resumed = self._resumed
        self.start()
        self._wall_start = time.monotonic()
        if self._ended():
            if not resumed:
                self.message = "nothing to do: t_end or max_steps already reached"
            return self.result()
        while not self.step():
            if self.progress is not None and self.steps % 256 == 0:
                self.progress(self.problem.fraction_done(self.t, self.steps))
            if self.step_hook is not None and self.step_hook(self):
                self.status = "interrupted"
                self.message = self.problem.interrupted_message(self.t, self.steps)
                if self.records.last_time() != self.t:
                    self._record()  # the state it stopped in
                break
        return self.result()

    def _recording_step(self) -> bool:
        p = self.problem
        return p.record == "steps" and self.steps % p.record_every == 0

    def _ended(self) -> bool:
        """Whether the run is at its end; sets the message of a natural end."""
        if self.status != "completed":
            return True
        message = self._natural_end()
        if message is None:
            return False
        self.message = message
        return True

    def _natural_end(self) -> str | None:
        """Why a running run ends now (every particle frozen, the steps, the time),
        or None while it goes on."""
        p = self.problem
        frozen = bool(self.steps and self.frozen.all())
        if frozen or self.steps >= p.max_steps or self.t >= p.t_end:
            return p.end_message(self.steps, self.t, frozen)
        return None

    # -- phase 1: the trial step --------------------------------------------------------
    def _trial_phase(self) -> tuple[float, StepResult]:
        """The step size and the integrator's trial step of that size."""
        p = self.problem
        if not p.integrator.adaptive:
            h = min((self.steps + 1) * p.dt, p.t_end) - self.t
            return h, self._trial(self.t, self.x, self.v, h, self.F, carry=self.carry)
        method = p.integrator
        h, code, after = _adaptive(self, min(self.h, p.t_end - self.t), self.t, p.dt)
        if code == COLLAPSED:
            raise self._fail(
                f"adaptive step size fell below {h:.3g} s: the problem is too stiff "
                f"or singular for {method.name} at these tolerances{method.collapse_hint}"
            )
        self.h = after
        return h, self._kept

    def _adaptive_trial(self, h: float) -> tuple[float, bool]:
        """An adaptive method's trial step of ``h`` from the current state (kept as
        ``_kept``): its scaled error, and False (it can always go on)."""
        self._kept = self._trial(self.t, self.x, self.v, h, self.F, carry=self.carry)
        return self._kept.error, False

    def _resize(self, h: float, error: float) -> float:
        return self.problem.integrator.next_step(h, error)

    def _trial(
        self,
        t: float,
        x: FloatArray,
        v: FloatArray,
        h: float,
        F: FloatArray,
        hold: bool = True,
        dyn: Dynamics | None = None,
        carry: FloatArray | None = None,
        rows: NDArray[np.intp] | None = None,
    ) -> StepResult:
        """The integrator's step of ``h`` from ``x, v`` (the rows ``rows`` of the
        system, or all of it), with held particles put back where they are held."""
        if self.held is not None and self.held.rough:
            self.held.aim(x, v)  # (friction's directions from the step's start)
        try:
            r = self.problem.integrator.step(
                self.dyn if dyn is None else dyn, t, x, v, h, F, carry=carry
            )
        except SimulationError as err:
            raise self._fail(str(err).split(" at t =")[0], err.particle) from err.__cause__
        if hold and self._constrain(r, x, v, F, rows):
            r.F1 = None
            r.carry = None  # (its compensated sums are of the state before the hold)
            r.dense = None  # (nor is the path of a held particle that)
        return r

    def _constrain(
        self,
        r: StepResult,
        x0: FloatArray,
        v0: FloatArray,
        F: FloatArray,
        rows: NDArray[np.intp] | None = None,
    ) -> bool:
        """Hold frozen particles, particles resting on walls and spheres resting on
        each other at the end of the step ``r`` from ``x0, v0`` (forces ``F`` at its
        start; the system's ``rows``, or all of it); True if anything changed."""
        x1, v1 = r.x, r.v
        changed = False
        pinned = self._pinned()
        frozen = pinned if rows is None else pinned[rows]
        if frozen.any():
            x1[frozen] = x0[frozen]
            v1[frozen] = v0[frozen]
            changed = True
        changed = self.walls.hold(x1, v1, rows) or changed
        if not self.pairs.resting or rows is not None:
            return changed
        r.held += self.pairs.hold(x1, v1, self._inverse_masses(), F.sum(axis=0))
        return True

    @property
    def _transitions(self) -> bool:
        """Whether the constraints can change how they hold (strings, rough surfaces)."""
        return self.held is not None and (self.held.unilateral or bool(self.held.rough))

    def _pinned(self) -> NDArray[np.bool_]:
        """The particles that keep their state through a step: the frozen ones, and
        those static friction holds at rest, shape ``(n,)``."""
        if self.held is None or not self.held.rough:
            return self.frozen
        return self.frozen | self.held.stuck_rows(self.frozen.shape[0])

    def _held(self) -> NDArray[np.bool_]:
        out = self._pinned().copy()
        if self.walls.box is not None:
            out |= self.walls.held_rows()
        out[self.pairs.resting_rows()] = True
        return out

    def _inverse_masses(self) -> FloatArray:
        """``1 / m`` per particle and axis, zero along the axes a particle may not
        move: all of a frozen one's, and the axis of a wall it rests on; shape (n, d)."""
        w = np.repeat(1.0 / self.problem.system.m[:, None], self.problem.system.d, axis=1)
        w[self.frozen] = 0.0
        if self.walls.box is not None:
            w[self.walls.resting >= 0] = 0.0
        return w

    def _terminate(self, ev: Plane, row: int, t: float) -> None:
        self.status = "terminated"
        self.message = self.problem.terminal_message(ev, self.problem.system.names[row], t)

    def _log_event(
        self, j: int, row: int, t: float, x: FloatArray, v: FloatArray, direction: int
    ) -> None:
        """Log event ``j`` of particle ``row`` at its state ``x``, ``v (d,)``."""
        self.event_log.append(
            Event(
                self.problem.events[j].name,
                float(t),
                self.problem.system.names[row],
                tuple(map(float, x)),
                tuple(map(float, v)),
                "up" if direction > 0 else "down",
            )
        )

    # -- phases 3 and 4: the state's guard, the clamp rule, step-rule events -----------------
    def _check_finite(self, x0: FloatArray, v0: FloatArray, t0: float) -> None:
        """A non-finite state fails the run, which keeps the last good one."""
        if math.isfinite(float(np.sum(self.x)) + float(np.sum(self.v))):
            return
        bad = ~(np.isfinite(self.x).all(axis=1) & np.isfinite(self.v).all(axis=1))
        if not bad.any():
            return
        name = self.problem.system.names[int(np.nonzero(bad)[0][0])]
        self.x, self.v, self.t = x0, v0, t0  # last good state
        self.steps -= 1
        raise self._fail("the state became non-finite (NaN or inf)", name)

    def _clamp(self, F: FloatArray) -> FloatArray:
        """The chapter's wall rule after a whole step: back onto the wall, reflect."""
        x, v = self.x.copy(), self.v.copy()
        before = self.walls.clamp(x, v, self.frozen, self.t, self.problem.system.names)
        if before is None:
            return F
        # Only the reflection's kinetic-energy change is the walls' doing; the position
        # jump is the rule's own error and shows in the residual.
        self.carry = None
        self.ledger.add_reflections(self.problem.system.m, before, v)
        self.x, self.v = x, v
        return self._eval(self.t, x, v)

    def _step_rule_events(self, x0: FloatArray) -> bool:
        first = self.steps == 1
        for j, ev in enumerate(self.problem.events):
            if ev.locate != "step":
                continue
            rows, above = step_rule_crossings(ev, x0, self.x, ~self.frozen, first)
            for r, up_side in zip(rows, above, strict=True):
                self._log_event(j, int(r), self.t, self.x[r], self.v[r], 1 if up_side else -1)
                if ev.freeze:
                    self.frozen[r] = True
            if ev.terminal and rows.size:
                self._terminate(ev, int(rows[0]), self.t)
                return True
        return False

    def _release(self, F: FloatArray) -> None:
        """Let go of resting particles whose net force pulls them off the wall, and
        of resting pairs that the forces and their sliding pull apart."""
        on_walls = self.walls.box is not None and np.any(self.walls.resting >= 0)
        if not (on_walls or self.pairs.resting):
            return
        a = self.dyn.accel(F)
        if on_walls:
            self.walls.release(a)
        if self.pairs.resting:
            self.pairs.release(self.x, self.v, self._inverse_masses(), a)

    # -- phase 5: the guards -----------------------------------------------------------
    def _guards(self) -> None:
        """The optional bounds on a run: numerical energy error and wall-clock time."""
        bound = self.problem.max_energy_error
        if bound is not None:
            rel = self._relative_energy_error()
            if rel > bound:
                self._record()
                raise self._fail(
                    f"numerical energy error |ΔKE − Σ work − walls| / scale = {rel:.3g} passed "
                    f"max_energy_error = {bound:.3g}"
                )
        self._guard_time()

    def _guard_time(self) -> None:
        timeout = self.problem.timeout
        if timeout is not None and time.monotonic() - self._wall_start > timeout:
            raise self._fail(f"wall-clock timeout of {timeout:.6g} s reached")

    def _relative_energy_error(self) -> float:
        ke, _, work = self._energies()
        rec = self.records
        ke0 = float(rec.kinetic[0])
        return self.ledger.relative_error(ke, work, ke0, ke0 + float(rec.potential[0]))

    # -- phase 6: the record -------------------------------------------------------------
    def _energies(self) -> tuple[float, FloatArray, FloatArray]:
        """The current kinetic energy (J), each force's potential and its work so far
        (shape (k,) each)."""
        p = self.problem
        ke = float(0.5 * np.sum(p.system.m * np.sum(self.v * self.v, axis=1)))
        U = np.asarray([self._potential(f) for f in p.forces.forces])
        if p.constraints is not None:
            U = np.concatenate([U, np.zeros(p.constraints.rows)])  # (a constraint stores none)
        return ke, U, self.ledger.work(U)

    def _record(self) -> None:
        ke, U, work = self._energies()
        pe = float(U.sum())
        led = self.ledger
        tension = None
        if self.held is not None:  # (a state gone non-finite has no tension)
            k = len(self.problem.forces)
            finite = bool(np.isfinite(self.x).all() and np.isfinite(self.v).all())
            tension = np.full(len(self.held), np.nan)
            if finite:
                tension = self.held.tensions(self.x, self.v, self.F[:k].sum(axis=0))
        self.records.append(
            self.t, self.x, self.v, ke, pe, work, led.boundary_work, led.collision_work, tension
        )
        if self.status != "failed" and not math.isfinite(ke + pe + work.sum()):
            m = self.problem.system.m
            each = m * np.sum(self.v * self.v, axis=1)
            worst = int(np.argmax(~np.isfinite(each))) if not np.isfinite(each).all() else None
            raise self._fail(
                f"the energy ledger is no longer finite (kinetic {ke:.3g} J, potential "
                f"{pe:.3g} J): masses, speeds or forces too large for float64",
                None if worst is None else self.problem.system.names[worst],
            )

    # -- evaluation and failure ------------------------------------------------------------
    def _potential(self, force: Any) -> float:
        try:
            return float(force.potential(self.x, self.problem.system.m))
        except SimulationError as err:
            raise self._fail(str(err).split(" at t =")[0], err.particle) from err.__cause__

    def _eval(
        self, t: float, x: FloatArray, v: FloatArray, dyn: Dynamics | None = None
    ) -> FloatArray:
        try:
            return (self.dyn if dyn is None else dyn).per_force(t, x, v)
        except SimulationError as err:
            raise self._fail(str(err).split(" at t =")[0], err.particle) from err.__cause__

    def _fail(self, message: str, particle: str | None = None) -> SimulationError:
        err = SimulationError(message, t=self.t, step=self.steps, particle=particle)
        if self.records.last_time() != self.t:
            self._record()
        self.status, self.message = "failed", str(err)
        err.result = self.result()
        return err


#: The one loop of an adaptive method's trial steps
#: (:func:`~vecmech.integrators.control.retry_loop`), over the driver's trial step
#: and its method's step-size rule.
_adaptive = retry_loop(Run._adaptive_trial, Run._resize)

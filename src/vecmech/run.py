"""The driver: one fixed phase order per step.

For each step: forces at the start (reused from the previous step when
possible) -> integrator trial step -> wall contacts and exact events located
on the step interpolant, in time order (the system is advanced to a contact
with the integrator itself, reflected, and the step finished) -> step-rule
events -> work ledger -> record.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal, cast

import numpy as np
from numpy.typing import NDArray

from .boundaries import Box
from .errors import SimulationError, ValidationError
from .events import Plane, hermite_coefficients, transitions
from .forces import Force, ForceSet
from .integrators import RK45, Dynamics, Integrator, StepResult, get_integrator
from .result import Contact, Event, Recorder, Result, energy_scale, relative_error
from .system import System, check_count, check_positive

__all__ = ["choose_engine", "execute", "prepare", "simulate"]

FloatArray = NDArray[np.float64]
_MAX_SEGMENTS = 100_000  # contacts inside one step before we call it a runaway
#: Steps that ``t_end / dt`` may imply without an explicit ``max_steps``.
MAX_IMPLIED_STEPS = 10**9


@dataclass
class _Hit:
    s: float
    kind: int  # 0 contact, 1 event
    row: int
    axis: int = 0
    side: int = 0
    event: int = -1
    direction: int = 0


def simulate(
    system: System,
    forces: Sequence[Force] = (),
    *,
    method: str | Integrator = "verlet",
    dt: float,
    t_end: float | None = None,
    max_steps: int | None = None,
    events: Sequence[Plane] = (),
    boundary: Box | None = None,
    record_every: int = 1,
    rtol: float = 1e-6,
    atol: float = 1e-9,
    progress: Callable[[float], None] | None = None,
    record: Literal["steps", "ends"] = "steps",
    engine: Literal["auto", "numpy", "compiled"] = "auto",
    max_energy_error: float | None = None,
    timeout: float | None = None,
    max_energy_drift: float | None = None,
) -> Result:
    """Integrate a system of point masses.

    Parameters
    ----------
    system : System
        Initial state; it is not modified.
    forces : sequence of Force
        Superposed forces.
    method : str or Integrator
        ``euler``, ``euler-cromer``, ``verlet``, ``rk4`` or ``rk45``.
    dt : float
        Step (s); for ``rk45`` the first trial step.
    t_end : float, optional
        End time (s). At least one of ``t_end`` and ``max_steps`` is required;
        the run completes at whichever comes first.
    max_steps : int, optional
    events : sequence of Plane
    boundary : Box, optional
    record_every : int
        Record every n-th step; the initial and final states are always recorded.
    rtol, atol : float
        Tolerances of ``rk45``.
    progress : callable, optional
        Called now and then with the fraction of the run done (0 to 1), for a
        progress bar; it must not raise.
    record : {"steps", "ends"}
        ``steps`` records every ``record_every``-th step; ``ends`` only the initial
        and final states (events and contacts are kept either way), so a large
        batch allocates no trajectory.
    max_energy_error : float, optional
        Stop with a :class:`SimulationError` as soon as the integrator's own
        energy error, ``|ΔKE − Σ work − boundary work|`` over the energy scale
        ``max(|E0|, largest kinetic energy so far)``, passes this (checked every
        step). Energy that drag, damping or walls really take is not an error and
        never trips it.
    max_energy_drift : float, optional
        The older name of ``max_energy_error`` (same meaning); give one of them.
    timeout : float, optional
        Wall-clock bound (s) on the run; passing it is a :class:`SimulationError`.
    engine : {"auto", "numpy", "compiled"}
        ``auto`` runs large batches of independent particles under fields (uniform
        gravity, constant, drag; freezing events) in one compiled loop, and
        everything else with the general driver; ``numpy`` always uses the general
        driver, ``compiled`` the compiled loop whenever the problem allows (the two
        agree to rounding; these are for checking one against the other).

    Returns
    -------
    Result

    Raises
    ------
    ValidationError
        Invalid input, before any step is taken.
    SimulationError
        A non-finite state or a step size collapse; ``err.result`` holds what was
        recorded up to the last good state.
    """
    if record not in ("steps", "ends"):
        raise ValidationError("record", f"must be 'steps' or 'ends', got {record!r}")
    if engine not in ("auto", "numpy", "compiled"):
        raise ValidationError("engine", f"must be 'auto', 'numpy' or 'compiled', got {engine!r}")
    run = prepare(
        system,
        forces,
        method=method,
        dt=dt,
        t_end=t_end,
        max_steps=max_steps,
        events=events,
        boundary=boundary,
        record_every=record_every,
        rtol=rtol,
        atol=atol,
        progress=progress,
        record=record,
        max_energy_error=max_energy_error,
        timeout=timeout,
        max_energy_drift=max_energy_drift,
    )
    return execute(run, engine)


def choose_engine(run: _Run, engine: Literal["auto", "numpy", "compiled"] = "auto") -> str:
    """Which executor runs a prepared run: ``"compiled"`` (the loop for independent
    particles under fields) or ``"numpy"`` (the general driver). The one rule, used
    by ``simulate``, the command line and sweeps: the compiled loop takes what it
    can (with ``engine="auto"``, only batches large enough to pay for it) and
    never a run with an energy guard or a timeout (it has no steps to watch)."""
    if engine == "numpy" or run.max_energy_error is not None or run.timeout is not None:
        return "numpy"
    from . import fan

    if fan.eligible(run) and (engine == "compiled" or fan.worthwhile(run)):
        return "compiled"
    return "numpy"


def execute(run: _Run, engine: Literal["auto", "numpy", "compiled"] = "auto") -> Result:
    """Run a prepared, unstarted run to its end on the executor :func:`choose_engine`
    picks; ``Result.engine`` says which ran."""
    if choose_engine(run, engine) == "compiled":
        from . import fan

        with np.errstate(over="ignore", invalid="ignore"):  # checked just below
            res = fan.run_fan(run)
        finite = np.isfinite(res.x[-1]).all() and np.isfinite(res.v[-1]).all()
        if finite and np.isfinite(res.kinetic).all() and np.isfinite(res.potential).all():
            if run.progress is not None:
                run.progress(1.0)
            return res
        # a state or an energy went non-finite: the general driver (run_fan left `run`
        # untouched) finds where and says so
    return run.run()


def prepare(
    system: System,
    forces: Sequence[Force] = (),
    *,
    method: str | Integrator = "verlet",
    dt: float,
    t_end: float | None = None,
    max_steps: int | None = None,
    events: Sequence[Plane] = (),
    boundary: Box | None = None,
    record_every: int = 1,
    rtol: float = 1e-6,
    atol: float = 1e-9,
    progress: Callable[[float], None] | None = None,
    record: Literal["steps", "ends"] = "steps",
    max_energy_error: float | None = None,
    timeout: float | None = None,
    max_energy_drift: float | None = None,
) -> _Run:
    """A validated run of the general driver, not started (for checkpointing tools)."""
    run = _Run(
        system, forces, method, dt, t_end, max_steps, events, boundary, record_every, rtol, atol
    )
    run.progress = progress
    run.record = record
    if max_energy_error is not None and max_energy_drift is not None:
        raise ValidationError(
            "max_energy_error", "give max_energy_error or its older name max_energy_drift, not both"
        )
    bound = max_energy_error if max_energy_drift is None else max_energy_drift
    label = "max_energy_error" if max_energy_drift is None else "max_energy_drift"
    for name, val in ((label, bound), ("timeout", timeout)):
        if val is not None:
            check_positive(val, name)
    run.max_energy_error = None if bound is None else float(bound)
    run.timeout = None if timeout is None else float(timeout)
    return run


class _Run:
    def __init__(
        self,
        system: System,
        forces: Sequence[Force],
        method: str | Integrator,
        dt: float,
        t_end: float | None,
        max_steps: int | None,
        events: Sequence[Plane],
        boundary: Box | None,
        record_every: int,
        rtol: float,
        atol: float,
    ) -> None:
        if not isinstance(system, System):
            raise ValidationError("system", f"must be a System, got {type(system).__name__}")
        if system.n == 0:
            raise ValidationError("particles", "the system is empty: add at least one particle")
        self.dt = check_positive(dt, "dt")
        if t_end is None and max_steps is None:
            raise ValidationError("t_end", "give `t_end`, `max_steps` or both")
        self.t_end = math.inf if t_end is None else check_positive(t_end, "t_end", allow_zero=True)
        self.max_steps = math.inf if max_steps is None else check_count(max_steps, "max_steps", 0)
        self.record_every = check_count(record_every, "record_every", 1)
        self.integ = get_integrator(method, rtol=rtol, atol=atol)
        if max_steps is None and not self.integ.adaptive:
            implied = self.t_end / self.dt
            if implied > MAX_IMPLIED_STEPS:
                raise ValidationError(
                    "dt",
                    f"t_end / dt is {implied:.3g} steps, more than {MAX_IMPLIED_STEPS:.0e}: "
                    "a larger dt, or an explicit max_steps to allow that many",
                )
        # x and v are the caller's arrays until the driver starts (and takes copies);
        # the compiled path only reads them
        self.sys = system._share()
        self.fs = ForceSet(forces, self.sys)
        self.dyn = Dynamics(self.fs, self.sys.m)
        self.events = list(events)
        for i, ev in enumerate(self.events):
            if not isinstance(ev, Plane):
                raise ValidationError(f"events[{i}]", f"must be a Plane, got {type(ev).__name__}")
            ev.bind(self.sys, f"events[{i}]")
        self.box = boundary
        if boundary is not None:
            if not isinstance(boundary, Box):
                raise ValidationError(
                    "boundary", f"must be a vecmech.Box, got {type(boundary).__name__}"
                )
            boundary.bind(self.sys)
        n, d = self.sys.n, self.sys.d
        self.t = 0.0
        self.x = self.sys.x
        self.v = self.sys.v
        self.frozen = np.zeros(n, dtype=bool)
        self.resting = np.full((n, d), -1, dtype=np.int8)
        # Work ledger. A conservative, velocity-independent force's work along any path
        # is exactly -ΔU (its path independence), so it is taken from its potential;
        # every other force is integrated step by step: Δx · (F_start + F_end) / 2.
        self.quad = np.asarray(
            [not (f.conservative and not f.velocity_dependent) for f in self.fs.forces], bool
        )
        self.quad_work = np.zeros(len(self.fs))
        with np.errstate(over="ignore", invalid="ignore"):
            self.U0 = np.asarray([f.potential(self.sys.x, self.sys.m) for f in self.fs.forces])
        for k in np.nonzero(~np.isfinite(self.U0))[0]:
            raise ValidationError(
                f"forces[{k}]",
                f"the potential energy of {self.fs.forces[k].name!r} at the start is not a "
                "finite number (are the positions or parameters too large?)",
            )
        self.boundary_work = 0.0
        self.event_log: list[Event] = []
        self.contact_log: list[Contact] = []
        self.steps = 0
        est = self.max_steps if not self.integ.adaptive else 1000
        if math.isfinite(self.t_end) and not self.integ.adaptive:
            est = min(est, math.ceil(min(self.t_end / self.dt, 1e18)) + 1)
        cap = 2 + (int(est) // self.record_every if math.isfinite(est) else 1000)
        # Preallocate, but start no larger than ~64 MB; the buffer doubles if needed.
        # (Made on first use: the compiled path records on its own.)
        self._rec_rows = min(cap, max(2, 4_000_000 // (n * d)))
        self._rec: Recorder | None = None
        self.status = "completed"
        self.progress: Callable[[float], None] | None = None
        self.record = "steps"
        # Called after every completed step with the run; returning True stops it
        # cleanly (status "interrupted"). The CLI uses it for checkpoints, output
        # chunks and Ctrl-C.
        self.step_hook: Callable[[_Run], bool] | None = None
        # Polled by the compiled executor (which has no step hook): True stops it.
        self.stop_requested: Callable[[], bool] | None = None
        self.max_energy_error: float | None = None
        self.max_kinetic = 0.0  # largest kinetic energy so far (the error guard's scale)
        self.timeout: float | None = None
        self._resumed = False
        self._wall_start = 0.0
        self.F = np.zeros((max(len(self.fs), 1), n, d))
        self.h = self.dt
        self.message = ""

    @property
    def rec(self) -> Recorder:
        """The general driver's record buffers."""
        if self._rec is None:
            self._rec = Recorder(self.sys.n, self.sys.d, len(self.fs), self._rec_rows)
        return self._rec

    # -- helpers ----------------------------------------------------------------
    def _energies(self) -> tuple[float, FloatArray, FloatArray]:
        """The current kinetic energy (J), each force's potential and its work so far
        (shape (k,) each): the conservative ones' work is ``U0 - U``."""
        ke = float(0.5 * np.sum(self.sys.m * np.sum(self.v * self.v, axis=1)))
        U = np.asarray([self._potential(f) for f in self.fs.forces])
        return ke, U, np.where(self.quad, self.quad_work, self.U0 - U)

    def _record(self) -> None:
        ke, U, work = self._energies()
        self.rec.append(self.t, self.x, self.v, ke, float(U.sum()), work, self.boundary_work)
        if self.status != "failed" and not math.isfinite(ke + float(U.sum()) + work.sum()):
            each = self.sys.m * np.sum(self.v * self.v, axis=1)
            worst = int(np.argmax(~np.isfinite(each))) if not np.isfinite(each).all() else None
            raise self._fail(
                f"the energy ledger is no longer finite (kinetic {ke:.3g} J, potential "
                f"{float(U.sum()):.3g} J): masses, speeds or forces too large for float64",
                None if worst is None else self.sys.names[worst],
            )

    def _potential(self, force: Force) -> float:
        try:
            return force.potential(self.x, self.sys.m)
        except SimulationError as err:
            raise self._fail(str(err).split(" at t =")[0], err.particle) from err.__cause__

    def _eval(self, t: float, x: FloatArray, v: FloatArray) -> FloatArray:
        try:
            return self.dyn.per_force(t, x, v)
        except SimulationError as err:
            raise self._fail(str(err).split(" at t =")[0], err.particle) from err.__cause__

    def _fail(self, message: str, particle: str | None = None) -> SimulationError:
        err = SimulationError(message, t=self.t, step=self.steps, particle=particle)
        if self.rec.size == 0 or self.rec.t[self.rec.size - 1] != self.t:
            self._record()
        self.status, self.message = "failed", str(err)
        err.result = self._result()
        return err

    def _constrain(self, x1: FloatArray, v1: FloatArray, x0: FloatArray, v0: FloatArray) -> bool:
        """Hold frozen particles and particles resting on walls; True if anything changed."""
        changed = False
        if self.frozen.any():
            x1[self.frozen] = x0[self.frozen]
            v1[self.frozen] = v0[self.frozen]
            changed = True
        if self.box is not None:
            rp, rk = np.nonzero(self.resting >= 0)
            if rp.size:
                side = self.resting[rp, rk]
                x1[rp, rk] = np.where(side == 0, self.box.lo[rk], self.box.hi[rk])
                v1[rp, rk] = 0.0
                changed = True
        return changed

    def _trial(
        self,
        t: float,
        x: FloatArray,
        v: FloatArray,
        h: float,
        F: FloatArray,
        hold: bool = True,
        dyn: Dynamics | None = None,
    ) -> StepResult:
        try:
            r = self.integ.step(self.dyn if dyn is None else dyn, t, x, v, h, F)
        except SimulationError as err:
            raise self._fail(str(err).split(" at t =")[0], err.particle) from err.__cause__
        if hold and self._constrain(r.x, r.v, x, v):
            r.F1 = None
        return r

    def _release(self, F: FloatArray) -> None:
        """Let go of resting particles whose net force pulls them off the wall."""
        if self.box is None or not np.any(self.resting >= 0):
            return
        a = self.dyn.accel(F)
        rp, rk = np.nonzero(self.resting >= 0)
        side = self.resting[rp, rk]
        away = np.where(side == 0, a[rp, rk] > 0, a[rp, rk] < 0)
        self.resting[rp[away], rk[away]] = -1

    def _ledger(
        self,
        x0: FloatArray,
        F0: FloatArray,
        x1: FloatArray,
        F1: FloatArray,
        work: FloatArray | None,
        held: NDArray[np.bool_],
    ) -> None:
        """Add one (sub)step to the work of the quadrature-ledger forces.

        ``work (k, n)`` is the integrator's own integral of ``F · v`` over the step
        (``None`` for methods without one); rows ``held`` by a constraint (frozen,
        or resting on a wall) and methods without their own integral use the
        trapezoid ``Δx · (F0 + F1) / 2``, exact for constant forces.
        """
        q = self.quad
        if not q.any():
            return
        trap = 0.5 * np.einsum("nd,knd->kn", x1 - x0, F0[q] + F1[q])
        if work is not None:
            trap = np.where(held[None, :], trap, work[q])
        self.quad_work[q] += trap.sum(axis=1)

    def _held(self) -> NDArray[np.bool_]:
        out = self.frozen.copy()
        if self.box is not None:
            out |= np.any(self.resting >= 0, axis=1)
        return out

    # -- location ---------------------------------------------------------------
    def _hits(
        self, x0: FloatArray, v0: FloatArray, x1: FloatArray, v1: FloatArray, h: float, first: bool
    ) -> list[_Hit]:
        hits: list[_Hit] = []
        live = ~self.frozen
        if self.box is not None and self.box.resolve == "exact":
            for k in range(self.sys.d):
                for side, wall in ((0, self.box.lo[k]), (1, self.box.hi[k])):
                    if not math.isfinite(wall):
                        continue
                    rows = np.nonzero(live & (self.resting[:, k] != side))[0]
                    if rows.size == 0:
                        continue
                    sign = 1.0 if side == 0 else -1.0  # g >= 0 inside
                    g0 = sign * (x0[rows, k] - wall)
                    g1 = sign * (x1[rows, k] - wall)
                    c = sign * hermite_coefficients(
                        x0[rows, k] - wall, v0[rows, k], x1[rows, k] - wall, v1[rows, k], h
                    )
                    for r, s, _ in transitions(
                        c, g0, g1, zero_above=True, want_down=True, want_up=False
                    ):
                        hits.append(_Hit(s, 0, int(rows[r]), k, side))
        for j, ev in enumerate(self.events):
            if ev.locate != "exact":
                continue
            rows = ev.rows[live[ev.rows]]
            if rows.size == 0:
                continue
            g0, g1 = ev.level(x0[rows]), ev.level(x1[rows])
            c = hermite_coefficients(g0, ev.rate(v0[rows]), g1, ev.rate(v1[rows]), h)
            if first:
                g0 = _start_side(g0, c)
            down, up = ev.wants
            for r, s, dirn in transitions(c, g0, g1, zero_above=False, want_down=down, want_up=up):
                hits.append(_Hit(s, 1, int(rows[r]), ev.axis_index, event=j, direction=dirn))
        hits.sort(key=lambda hh: (hh.s, hh.kind))
        return hits

    def _log_event(
        self, j: int, row: int, t: float, x: FloatArray, v: FloatArray, direction: int
    ) -> None:
        """Log event ``j`` of particle ``row`` at its state ``x``, ``v (d,)``."""
        self.event_log.append(
            Event(
                self.events[j].name,
                float(t),
                self.sys.names[row],
                tuple(map(float, x)),
                tuple(map(float, v)),
                "up" if direction > 0 else "down",
            )
        )

    # -- one step -----------------------------------------------------------------
    def _advance(self, h: float, F: FloatArray, trial: StepResult) -> tuple[FloatArray, bool]:
        """Finish a step of size ``h`` from the current state, given its trial.

        Returns the per-force array at the new state and whether the run terminated.
        """
        t0, x0, v0 = self.t, self.x, self.v
        xs, vs, Fs, ts = x0, v0, F, t0  # start of the current segment
        remaining = h
        first = self.steps == 0
        for segment in range(_MAX_SEGMENTS):
            x1, v1 = trial.x, trial.v
            if not (np.isfinite(x1).all() and np.isfinite(v1).all()):
                # no contact or event is found on a NaN path: the step loop reports it
                self.x, self.v = x1, v1
                return F, False
            if segment and segment % 64 == 0:
                self._guard_time()  # a long contact cascade is bounded too
            held = self._held()
            seg_work = None if trial.work is None else trial.work.copy()
            contact: list[_Hit] = []
            for hit in self._hits(xs, vs, x1, v1, remaining, first):
                if self.frozen[hit.row]:
                    continue
                if contact:
                    if hit.kind == 0 and hit.s <= contact[0].s * (1 + 1e-12) + 1e-15:
                        contact.append(hit)
                    continue
                if hit.kind == 0:
                    contact.append(hit)
                    continue
                ev = self.events[hit.event]
                tau = hit.s * remaining
                # Only the hit particle's row of a re-step to a non-terminal event is
                # used; unless that particle is held (it is not frozen, so: it rests
                # on a wall), the other rows need no holding (which costs O(n) a
                # re-step, and there is one per event), and with forces that act on
                # each particle alone the particle is advanced by itself (row j of
                # the re-step is the hit particle's)
                own_row = not ev.terminal and not held[hit.row]
                if own_row and self.fs.per_particle:
                    re = self._restep(ts, xs, vs, Fs, tau, hold=False, rows=[hit.row])
                    j = 0
                else:
                    re = self._restep(ts, xs, vs, Fs, tau, hold=not own_row)
                    j = hit.row
                xe, ve = re.x, re.v
                ev.place(xe[j])
                self._log_event(hit.event, hit.row, ts + tau, xe[j], ve[j], hit.direction)
                if ev.terminal:
                    Fe = self._eval(ts + tau, xe, ve)
                    self._ledger(xs, Fs, xe, Fe, re.work, held)
                    self.t, self.x, self.v = ts + tau, xe, ve
                    self.status = "terminated"
                    self.message = (
                        f"terminal event {ev.name!r} ({self.sys.names[hit.row]}) "
                        f"at t = {ts + tau:.9g} s"
                    )
                    return Fe, True
                if ev.freeze:
                    self.frozen[hit.row] = True
                    x1[hit.row], v1[hit.row] = xe[j], ve[j]
                    trial.F1 = None
                    if seg_work is not None and re.work is not None:
                        seg_work[:, hit.row] = re.work[:, j]
            if not contact:
                F1 = trial.F1 if trial.F1 is not None else self._eval(ts + remaining, x1, v1)
                self._ledger(xs, Fs, x1, F1, seg_work, held)
                self.x, self.v = x1, v1
                return F1, False
            box = cast(Box, self.box)  # contacts exist only with a box
            tau = contact[0].s * remaining
            re = self._restep(ts, xs, vs, Fs, tau)
            xc, vc = re.x, re.v
            for hit in contact:
                xc[hit.row, hit.axis] = box.lo[hit.axis] if hit.side == 0 else box.hi[hit.axis]
            Fpre = self._eval(ts + tau, xc, vc)
            self._ledger(xs, Fs, xc, Fpre, re.work, held)
            before = vc.copy()
            e = box.restitution
            for hit in contact:
                un = abs(vc[hit.row, hit.axis])
                vc[hit.row, hit.axis] = e * un if hit.side == 0 else -e * un
            a = self.dyn.accel(Fpre)
            for hit in contact:
                r, k = hit.row, hit.axis
                an = a[r, k] if hit.side == 0 else -a[r, k]  # > 0 pulls off the wall
                un = abs(vc[r, k])
                if an < 0 and 2.0 * un <= -an * box.rest_fraction * self.dt:
                    vc[r, k] = 0.0  # the Zeno cascade has converged: rest on the wall
                    self.resting[r, k] = hit.side
                self.contact_log.append(
                    Contact(
                        float(ts + tau),
                        self.sys.names[r],
                        Box.wall_name(k, hit.side),
                        tuple(map(float, before[r])),
                        tuple(map(float, vc[r])),
                    )
                )
            ke = np.sum(vc * vc, axis=1) - np.sum(before * before, axis=1)
            self.boundary_work += float(0.5 * np.sum(self.sys.m * ke))
            Fpost = self._eval(ts + tau, xc, vc) if self.dyn.velocity_dependent else Fpre
            xs, vs, Fs, ts = xc, vc, Fpost, ts + tau
            remaining -= tau
            first = False
            if remaining <= 1e-14 * h:
                self.x, self.v = xs, vs
                return Fs, False
            trial = self._trial(ts, xs, vs, remaining, Fs)
        raise self._fail(f"more than {_MAX_SEGMENTS} contacts inside one step")

    def _restep(
        self,
        t: float,
        x: FloatArray,
        v: FloatArray,
        F: FloatArray,
        tau: float,
        hold: bool = True,
        rows: list[int] | None = None,
    ) -> StepResult:
        """The whole system advanced by ``tau`` with the integrator itself; with
        ``hold=False`` frozen and resting particles are not held (for a caller that
        reads only rows that are neither); with ``rows`` (a per-particle force set,
        ``hold=False``) only those particles, by themselves: the result's rows are
        theirs, in that order."""
        dyn = self.dyn
        if rows is not None:
            idx = np.asarray(rows, dtype=np.intp)
            x, v, F = x[idx], v[idx], F[:, idx]
            dyn = Dynamics(self.fs, self.sys.m[idx], idx)
        if tau <= 0.0:
            return StepResult(x.copy(), v.copy(), work=np.zeros((len(F), x.shape[0])))
        return self._trial(t, x, v, tau, F, hold and rows is None, dyn)

    def _fraction(self) -> float:
        a = self.t / self.t_end if math.isfinite(self.t_end) and self.t_end > 0 else 0.0
        b = self.steps / self.max_steps if math.isfinite(self.max_steps) else 0.0
        return min(1.0, max(a, b))

    def _clamp(self, F: FloatArray) -> FloatArray:
        """The chapter's wall rule after a whole step: back onto the wall, reflect."""
        box = cast(Box, self.box)
        x, v = self.x.copy(), self.v.copy()
        before = v.copy()
        hit = False
        for k in range(self.sys.d):
            for side, wall in ((0, box.lo[k]), (1, box.hi[k])):
                out = np.nonzero((x[:, k] < wall) if side == 0 else (x[:, k] > wall))[0]
                out = out[~self.frozen[out]]
                for r in out:
                    hit = True
                    x[r, k] = wall
                    un = abs(v[r, k]) * box.restitution
                    v[r, k] = un if side == 0 else -un
                    self.contact_log.append(
                        Contact(
                            float(self.t),
                            self.sys.names[r],
                            Box.wall_name(k, side),
                            tuple(map(float, before[r])),
                            tuple(map(float, v[r])),
                        )
                    )
        if not hit:
            return F
        # Only the reflection's kinetic-energy change is the walls' doing; the position
        # jump is the rule's own error and shows in the residual.
        changed = np.any(v != before, axis=1)
        ke = np.sum(v[changed] ** 2, axis=1) - np.sum(before[changed] ** 2, axis=1)
        self.boundary_work += float(0.5 * np.sum(self.sys.m[changed] * ke))
        self.x, self.v = x, v
        return self._eval(self.t, x, v)

    def _step_rule_events(self, x0: FloatArray, x1: FloatArray, v1: FloatArray) -> bool:
        first = self.steps == 1
        for j, ev in enumerate(self.events):
            if ev.locate != "step":
                continue
            rows = ev.rows[~self.frozen[ev.rows]]
            g0, g1 = ev.level(x0[rows]), ev.level(x1[rows])
            down, up = ev.wants
            fired = np.zeros(rows.shape, dtype=bool)
            if down:
                fired |= (g0 > 0) & (g1 <= 0)
            if up:
                fired |= (g0 <= 0) & (g1 > 0)
            if first:
                fired &= g0 != 0
            for r, up_side in zip(rows[fired], g1[fired] > 0, strict=True):
                self._log_event(j, int(r), self.t, x1[r], v1[r], 1 if up_side else -1)
                if ev.freeze:
                    self.frozen[r] = True
            if ev.terminal and fired.any():
                self.status = "terminated"
                self.message = (
                    f"terminal event {ev.name!r} "
                    f"({self.sys.names[int(rows[fired][0])]}) at t = {self.t:.9g} s "
                    "(first step past the plane)"
                )
                return True
        return False

    # -- main loop ----------------------------------------------------------------
    def run(self) -> Result:
        # Non-finite states are detected after every step and raised as SimulationError,
        # so numpy's floating-point warnings would only repeat that news.
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            return self._loop()

    def _loop(self) -> Result:
        if not self._resumed:
            self.x, self.v = self.x.copy(), self.v.copy()  # the caller's until now
            self._record()
            self.F = self._eval(self.t, self.x, self.v)
            self._release(self.F)
            self.h = self.dt
        self._wall_start = time.monotonic()
        adaptive = isinstance(self.integ, RK45)
        rk = cast(RK45, self.integ)
        done = self.steps >= self.max_steps or self.t >= self.t_end
        if done and not self._resumed:
            self.message = "nothing to do: t_end or max_steps already reached"
        while not done:
            F = self.F
            if adaptive:
                h_try = min(self.h, self.t_end - self.t)
            else:
                t_next = min((self.steps + 1) * self.dt, self.t_end)
                h_try = t_next - self.t
            while True:
                trial = self._trial(self.t, self.x, self.v, h_try, F)
                if not adaptive:
                    break
                err = trial.error
                if math.isfinite(err) and err <= 1.0:
                    self.h = rk.next_step(h_try, err)
                    break
                h_try = rk.next_step(h_try, err if math.isfinite(err) else 1e10)
                if h_try < 1e-14 * max(abs(self.t), self.dt):
                    raise self._fail(
                        f"adaptive step size fell below {h_try:.3g} s: the problem is too stiff "
                        "or singular for rk45 at these tolerances"
                    )
            x_start, v_start, t_start = self.x, self.v, self.t
            t_target = self.t + h_try
            F, stop = self._advance(h_try, F, trial)
            if not stop:
                self.t = t_target if adaptive else min((self.steps + 1) * self.dt, self.t_end)
            self.steps += 1
            if not math.isfinite(float(np.sum(self.x)) + float(np.sum(self.v))):
                bad = ~(np.isfinite(self.x).all(axis=1) & np.isfinite(self.v).all(axis=1))
            else:
                bad = np.zeros(1, dtype=bool)
            if bad.any():
                name = self.sys.names[int(np.nonzero(bad)[0][0])]
                self.x, self.v, self.t = x_start, v_start, t_start  # last good state
                self.steps -= 1
                raise self._fail("the state became non-finite (NaN or inf)", name)
            if not stop and self.box is not None and self.box.resolve == "clamp":
                F = self._clamp(F)
            if not stop:
                stop = self._step_rule_events(x_start, self.x, self.v)
            self._release(F)
            self.F = F
            self._guards()
            if stop:
                break
            if self.frozen.all():
                self.message = "every particle was frozen by an event"
                break
            if self.steps >= self.max_steps:
                self.message = f"max_steps = {self.steps} reached at t = {self.t:.9g} s"
                break
            if self.t >= self.t_end:
                self.message = f"t_end = {self.t_end:.9g} s reached after {self.steps} steps"
                break
            if self.record == "steps" and self.steps % self.record_every == 0:
                self._record()
            if self.progress is not None and self.steps % 256 == 0:
                self.progress(self._fraction())
            if self.step_hook is not None and self.step_hook(self):
                self.status = "interrupted"
                self.message = f"interrupted at t = {self.t:.9g} s after {self.steps} steps"
                break
        if self.steps > 0 and not (self._resumed and self.rec.size and done):
            self._record()  # the final state; the loop leaves it unrecorded on every exit
        return self._result()

    def stopped_at_start(self, message: str) -> Result:
        """The result of a run stopped before anything was kept: its initial state
        only, status ``interrupted``."""
        self.x, self.v = self.x.copy(), self.v.copy()
        self._record()
        self.status, self.message = "interrupted", message
        return self._result()

    def _guards(self) -> None:
        """The optional bounds on a run: numerical energy error and wall-clock time."""
        if self.max_energy_error is not None:
            rel = self._relative_energy_error()
            if rel > self.max_energy_error:
                self._record()
                raise self._fail(
                    f"numerical energy error |ΔKE − Σ work − walls| / scale = {rel:.3g} passed "
                    f"max_energy_error = {self.max_energy_error:.3g}"
                )
        self._guard_time()

    def _guard_time(self) -> None:
        if self.timeout is not None and time.monotonic() - self._wall_start > self.timeout:
            raise self._fail(f"wall-clock timeout of {self.timeout:.6g} s reached")

    def _relative_energy_error(self) -> float:
        """The work-energy residual now over the energy scale (see ``Result``)."""
        ke, _, work = self._energies()
        ke0 = float(self.rec.kinetic[0])
        error = ke - ke0 - float(work.sum()) - self.boundary_work
        self.max_kinetic = max(self.max_kinetic, ke0, ke)
        e0 = ke0 + float(self.rec.potential[0])
        return relative_error(error, energy_scale(e0, self.max_kinetic))

    # -- checkpoint and resume ----------------------------------------------------
    def state(self) -> dict[str, Any]:
        """Everything the loop needs to go on exactly as if it had never stopped."""
        k = self.rec.size
        return {
            "t": self.t,
            "steps": self.steps,
            "h": self.h,
            "nfev": self.fs.nfev,
            "x": self.x,
            "v": self.v,
            "F": self.F,
            "frozen": self.frozen,
            "resting": self.resting,
            "quad_work": self.quad_work,
            "boundary_work": self.boundary_work,
            "max_kinetic": self.max_kinetic,
            "rec_t": self.rec.t[:k],
            "rec_x": self.rec.x[:k],
            "rec_v": self.rec.v[:k],
            "rec_kinetic": self.rec.kinetic[:k],
            "rec_potential": self.rec.potential[:k],
            "rec_work": self.rec.work[:k],
            "rec_boundary": self.rec.boundary[:k],
            "events": [e.as_dict() for e in self.event_log],
            "contacts": [c.as_dict() for c in self.contact_log],
        }

    def restore(self, st: dict[str, Any]) -> None:
        """Put the loop back in a state saved by :meth:`state`."""
        self.t, self.steps, self.h = float(st["t"]), int(st["steps"]), float(st["h"])
        self.fs.nfev = int(st["nfev"])
        self.x, self.v, self.F = (np.array(st[k], dtype=float) for k in ("x", "v", "F"))
        self.frozen = np.array(st["frozen"], dtype=bool)
        self.resting = np.array(st["resting"], dtype=np.int8)
        self.quad_work = np.array(st["quad_work"], dtype=float)
        self.boundary_work = float(st["boundary_work"])
        self.max_kinetic = float(st.get("max_kinetic", 0.0))
        k = len(st["rec_t"])
        self._rec = Recorder(self.sys.n, self.sys.d, len(self.fs), max(k, 2) * 2)
        for i in range(k):
            self.rec.append(
                float(st["rec_t"][i]),
                st["rec_x"][i],
                st["rec_v"][i],
                float(st["rec_kinetic"][i]),
                float(st["rec_potential"][i]),
                st["rec_work"][i],
                float(st["rec_boundary"][i]),
            )
        self.event_log = [Event.from_dict(e) for e in st["events"]]
        self.contact_log = [Contact.from_dict(c) for c in st["contacts"]]
        self._resumed = True

    def _result(self) -> Result:
        k = self.rec.size
        return Result(
            t=self.rec.t[:k].copy(),
            x=self.rec.x[:k].copy(),
            v=self.rec.v[:k].copy(),
            kinetic=self.rec.kinetic[:k].copy(),
            potential=self.rec.potential[:k].copy(),
            names=list(self.sys.names),
            m=self.sys.m.copy(),
            method=self.integ.name,
            status=self.status,
            message=self.message,
            steps=self.steps,
            nfev=self.fs.nfev,
            events=list(self.event_log),
            contacts=list(self.contact_log),
            work_history=self.rec.work[:k].copy(),
            work_names=list(self.fs.names),
            boundary_history=self.rec.boundary[:k].copy(),
            engine="numpy",
        )


def _start_side(g0: FloatArray, c: FloatArray) -> FloatArray:
    """At the very start, a particle exactly on an event plane counts as on the side
    it moves into, so nothing fires at t = 0."""
    out = g0.copy()
    on = g0 == 0.0
    if on.any():
        lead = np.where(c[:, 1] != 0, c[:, 1], np.where(c[:, 2] != 0, c[:, 2], c[:, 3]))
        out[on] = np.sign(lead[on]) * np.finfo(float).tiny
    return out

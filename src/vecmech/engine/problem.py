"""What to integrate: a validated, immutable description of one run (a :class:`Problem`).

Every check that can fail before a step is taken is made here, once, whichever
executor then runs the problem: the system, forces and integrator, the step and
the end, the events and walls (bound to the system), the record options and the
guards. Executors read a Problem; none of them changes it.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal, Required, TypedDict, Unpack

import numpy as np
from numpy.typing import NDArray

from ..boundaries import Box
from ..collisions import Collisions
from ..constraints import Constraint, ConstraintSet, bound_constraints
from ..errors import ValidationError
from ..events import Plane
from ..forces import Force, ForceSet, NewtonianGravity, UniformGravity
from ..integrators import IAS15, Integrator, get_integrator
from ..integrators.splitting import Splitting
from ..system import System, check_count, check_positive

__all__ = ["MAX_IMPLIED_STEPS", "Problem", "RunOptions"]

FloatArray = NDArray[np.float64]
#: Steps that ``t_end / dt`` may imply without an explicit ``max_steps``.
MAX_IMPLIED_STEPS = 10**9


class RunOptions(TypedDict, total=False):
    """A run's parameters beyond its system and forces: the one definition that
    :func:`vecmech.simulate`, :meth:`Problem.build` and the scenario builder share
    (a ``[simulation]`` table's keys are these names). Each is described under
    :func:`vecmech.simulate`; :meth:`Problem.build` checks them all, once."""

    method: str | Integrator
    dt: Required[float]
    t_end: float | None
    max_steps: int | None
    events: Sequence[Plane]
    boundary: Box | None
    collisions: Collisions | None
    constraints: Sequence[Constraint]
    record_every: int
    record: Literal["steps", "ends"]
    rtol: float
    atol: float
    epsilon: float
    max_energy_error: float | None
    max_energy_drift: float | None
    timeout: float | None


def _check_option_names(options: Mapping[str, Any]) -> None:
    """An unknown or missing parameter, as Python would say it, with a suggestion."""
    known = list(RunOptions.__annotations__)
    for name in options:
        if name not in known:
            close = difflib.get_close_matches(name, known, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise TypeError(f"unexpected keyword argument {name!r}{hint}")
    if "dt" not in options:
        raise TypeError("missing the keyword argument 'dt' (the step, s)")


@dataclass(frozen=True, eq=False)
class Problem:
    """One run's inputs, checked and bound together; build it with :meth:`build`.

    A problem can be run again (each :class:`~vecmech.engine.Run` starts from its
    initial state), one run at a time: runs count force evaluations on the
    problem's :class:`~vecmech.forces.ForceSet`, so two runs stepped in turn
    would count each other's.

    Attributes
    ----------
    system : System
        The initial state (the caller's arrays, read and never written).
    forces : ForceSet
        The superposed forces, bound to the system.
    integrator : Integrator
    dt : float
        Step (s); for an adaptive method the first trial step.
    t_end, max_steps : float
        The run ends at whichever comes first; ``inf`` where not given.
    events : tuple of Plane
        Bound to the system.
    boundary : Box or None
    collisions : Collisions or None
        Bound to the system.
    record_every : int
    record : {"steps", "ends"}
    max_energy_error, timeout : float or None
        The optional guards (see :func:`vecmech.simulate`).
    potential0 : ndarray, shape (k,), or (k + c,) with constraints
        Each force's potential energy at the start (J), finite (a constraint's is 0).
    constraints : ConstraintSet or None
        The rods and pulleys (:mod:`vecmech.constraints`), bound to the system.
    """

    system: System
    forces: ForceSet
    integrator: Integrator
    dt: float
    t_end: float
    max_steps: float
    events: tuple[Plane, ...]
    boundary: Box | None
    collisions: Collisions | None
    record_every: int
    record: Literal["steps", "ends"]
    max_energy_error: float | None
    timeout: float | None
    potential0: FloatArray
    constraints: ConstraintSet | None = None

    @classmethod
    def build(
        cls, system: System, forces: Sequence[Force] = (), **options: Unpack[RunOptions]
    ) -> Problem:
        """Check and bind a run's inputs (the parameters of :func:`vecmech.simulate`,
        :class:`RunOptions`).

        Raises
        ------
        ValidationError
            The first thing wrong, named by its field.
        TypeError
            A parameter that does not exist, or no ``dt``.
        """
        _check_option_names(options)
        method = options.get("method", "verlet")
        dt = options["dt"]
        events = options.get("events", ())
        boundary = options.get("boundary")
        collisions = options.get("collisions")
        record = options.get("record", "steps")
        max_energy_error = options.get("max_energy_error")
        timeout = options.get("timeout")
        constraints = options.get("constraints", ())
        if not isinstance(system, System):
            raise ValidationError("system", f"must be a System, got {type(system).__name__}")
        if system.n == 0:
            raise ValidationError("particles", "the system is empty: add at least one particle")
        if record not in ("steps", "ends"):
            raise ValidationError("record", f"must be 'steps' or 'ends', got {record!r}")
        dt = check_positive(dt, "dt")
        integrator = get_integrator(
            method,
            rtol=options.get("rtol", 1e-6),
            atol=options.get("atol", 1e-9),
            epsilon=options.get("epsilon", 1e-9),
        )
        t_stop, steps = _ends(options.get("t_end"), options.get("max_steps"), dt, integrator)
        every = check_count(options.get("record_every", 1), "record_every", 1)
        # the caller's arrays until an executor starts (the numpy driver takes copies)
        shared = system._share()
        force_set = ForceSet(forces, shared)
        if isinstance(integrator, IAS15):
            integrator = integrator.for_forces(_gravity_only(force_set))
        held = bound_constraints(constraints, shared)
        _check_constraints(held, integrator, events, boundary, collisions)
        return cls(
            system=shared,
            forces=force_set,
            integrator=integrator,
            dt=dt,
            t_end=t_stop,
            max_steps=steps,
            events=_bound_events(events, shared),
            boundary=_bound_box(boundary, shared),
            collisions=_bound_collisions(collisions, shared, integrator),
            record_every=every,
            record=record,
            max_energy_error=_energy_bound(max_energy_error, options.get("max_energy_drift")),
            timeout=None if timeout is None else check_positive(timeout, "timeout"),
            potential0=np.concatenate(  # (a rod stores no energy)
                [_start_potentials(force_set, shared), np.zeros(0 if held is None else held.rows)]
            ),
            constraints=held,
        )

    @property
    def independent(self) -> bool:
        """Whether each particle moves by itself: forces on each alone, and no rod
        joining it to another or holding it (collisions aside)."""
        return self.forces.per_particle and self.constraints is None

    @property
    def constraint_names(self) -> list[str]:
        """Each constraint's name (none without constraints)."""
        return [] if self.constraints is None else list(self.constraints.names)

    @property
    def constraint_forces(self) -> list[str]:
        """What each constraint's multiplier is: ``"tension"`` or ``"normal force"``."""
        return [] if self.constraints is None else [c.force_word for c in self.constraints.items]

    @property
    def work_names(self) -> list[str]:
        """The work ledger's columns: each force's name, then each constraint's,
        then each rough surface's friction's."""
        friction = [] if self.constraints is None else self.constraints.friction_names
        return [*self.forces.names, *self.constraint_names, *friction]

    @property
    def step_bound(self) -> float:
        """The steps the run takes at most: ``max_steps``, or else ``t_end / dt``
        (for an adaptive method, an estimate)."""
        return self.max_steps if math.isfinite(self.max_steps) else self.t_end / self.dt

    def fraction_done(self, t: float, steps: int) -> float:
        """How far a run at time ``t`` after ``steps`` steps is (0 to 1), by whichever
        of its ends it is nearer."""
        a = t / self.t_end if math.isfinite(self.t_end) and self.t_end > 0 else 0.0
        b = steps / self.max_steps if math.isfinite(self.max_steps) else 0.0
        return min(1.0, max(a, b))

    def end_message(self, steps: int, t: float, every_frozen: bool = False) -> str:
        """The message of a run that ended by itself at ``steps`` steps and time ``t``
        (``every_frozen``: every particle was frozen by an event). Every executor's
        end messages are these, :meth:`terminal_message` and
        :meth:`interrupted_message`."""
        if steps == 0:
            return "nothing to do: t_end or max_steps already reached"
        if every_frozen:
            return "every particle was frozen by an event"
        if steps >= self.max_steps:
            return f"max_steps = {steps} reached at t = {t:.9g} s"
        return f"t_end = {self.t_end:.9g} s reached after {steps} steps"

    @staticmethod
    def interrupted_message(t: float, steps: int) -> str:
        """The message of a run asked to stop at time ``t`` after ``steps`` steps."""
        return f"interrupted at t = {t:.9g} s after {steps} steps"

    @staticmethod
    def terminal_message(event: Plane, particle: str, t: float) -> str:
        """The message of a run that ``event`` of ``particle`` ended at time ``t``."""
        rule = " (first step past the plane)" if event.locate == "step" else ""
        return f"terminal event {event.name!r} ({particle}) at t = {t:.9g} s{rule}"

    @property
    def quadrature(self) -> NDArray[np.bool_]:
        """Which forces' work is integrated step by step, shape ``(k,)``.

        A conservative, velocity-independent force's work along any path is exactly
        ``-ΔU`` (its path independence), so it is taken from its potential; every
        other force's work is a quadrature of ``F · v`` over each step.
        """
        forces = [not (f.conservative and not f.velocity_dependent) for f in self.forces.forces]
        held = [True] * (0 if self.constraints is None else self.constraints.rows)
        return np.asarray(forces + held, bool)  # (a constraint's: its power's trapezoid)


def _ends(
    t_end: float | None, max_steps: int | None, dt: float, integrator: Integrator
) -> tuple[float, float]:
    if t_end is None and max_steps is None:
        raise ValidationError("t_end", "give `t_end`, `max_steps` or both")
    t_stop = math.inf if t_end is None else check_positive(t_end, "t_end", allow_zero=True)
    steps = math.inf if max_steps is None else float(check_count(max_steps, "max_steps", 0))
    if max_steps is None and not integrator.adaptive:
        implied = t_stop / dt
        if implied > MAX_IMPLIED_STEPS:
            raise ValidationError(
                "dt",
                f"t_end / dt is {implied:.3g} steps, more than {MAX_IMPLIED_STEPS:.0e}: "
                "a larger dt, or an explicit max_steps to allow that many",
            )
    return t_stop, steps


def _check_constraints(
    held: ConstraintSet | None,
    integrator: Integrator,
    events: Sequence[Plane],
    boundary: Box | None,
    collisions: Collisions | None,
) -> None:
    """What constraints may go with: the splitting methods (which hold them), no
    walls, no collisions and no freezing events (for now: neither rule knows them)."""
    if held is None:
        return
    if not isinstance(integrator, Splitting):
        raise ValidationError(
            "method",
            f"{integrator.name} cannot hold constraints: take euler-cromer, verlet or forest-ruth "
            "(the splitting methods, which hold them by SHAKE and RATTLE)",
        )
    if boundary is not None or collisions is not None:
        field = "boundary" if boundary is not None else "collisions"
        raise ValidationError(field, "constraints do not yet go with walls or collisions")
    for i, ev in enumerate(events):
        if ev.freeze:
            raise ValidationError(
                f"events[{i}].freeze", "a constrained run cannot freeze particles"
            )


def _bound_events(events: Sequence[Plane], system: System) -> tuple[Plane, ...]:
    out = tuple(events)
    for i, ev in enumerate(out):
        if not isinstance(ev, Plane):
            raise ValidationError(f"events[{i}]", f"must be a Plane, got {type(ev).__name__}")
        ev.bind(system, f"events[{i}]")
    return out


def _bound_box(boundary: Box | None, system: System) -> Box | None:
    if boundary is None:
        return None
    if not isinstance(boundary, Box):
        raise ValidationError("boundary", f"must be a vecmech.Box, got {type(boundary).__name__}")
    boundary.bind(system)
    return boundary


def _bound_collisions(
    collisions: Collisions | None, system: System, integrator: Integrator
) -> Collisions | None:
    if collisions is None:
        return None
    if not isinstance(collisions, Collisions):
        raise ValidationError(
            "collisions", f"must be a vecmech.Collisions, got {type(collisions).__name__}"
        )
    if integrator.name == "ias15":
        raise ValidationError(
            "method",
            "collisions are found on the cubic interpolant of each step, which does not "
            "follow ias15's long steps: use a fixed-step method or rk45",
        )
    collisions.bind(system)
    return collisions


def _energy_bound(bound: float | None, older: float | None) -> float | None:
    if bound is not None and older is not None:
        raise ValidationError(
            "max_energy_error", "give max_energy_error or its older name max_energy_drift, not both"
        )
    if older is not None:
        return check_positive(older, "max_energy_drift")
    return None if bound is None else check_positive(bound, "max_energy_error")


def _gravity_only(forces: ForceSet) -> bool:
    """Whether every force is gravity (mutual or uniform): where IAS15's ``"auto"``
    rule takes the particles' timescales too (:meth:`.IAS15.for_forces`)."""
    return all(isinstance(f, NewtonianGravity | UniformGravity) for f in forces.forces)


def _start_potentials(forces: ForceSet, system: System) -> FloatArray:
    with np.errstate(over="ignore", invalid="ignore"):
        u0 = np.asarray([f.potential(system.x, system.m) for f in forces.forces], dtype=float)
    for k in np.nonzero(~np.isfinite(u0))[0]:
        raise ValidationError(
            f"forces[{k}]",
            f"the potential energy of {forces.forces[k].name!r} at the start is not a "
            "finite number (are the positions or parameters too large?)",
        )
    return u0

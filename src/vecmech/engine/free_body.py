"""Free-body diagrams: every force on each particle at a recorded time, by name,
and the check that they account for its acceleration.

At a recorded state ``t, x, v`` the diagram holds each applied force
(evaluated again there), each constraint's force (``-λ G_p`` from the recorded
tension or normal force ``λ`` and the constraint's gradient) and, for a
particle resting on a wall of the box, the wall's normal force (what cancels
the other forces' push into it). Its sum is checked against ``m a``, ``a`` the
acceleration the run's dynamics gives at that state (the forces with the
constraints' multipliers solved afresh there, and no motion into a wall a
particle rests on): ``|ΣF - m a|`` is rounding when the diagram misses no force
and the recorded multipliers are the state's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import partial

import numpy as np
from numpy.typing import NDArray

from ..constraints import Constraint, ConstraintSet
from ..integrators import Dynamics
from ..result import Result
from .problem import Problem

__all__ = ["FreeBody", "attach", "force_history", "free_bodies"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class FreeBody:
    """One particle's forces at one recorded time.

    Attributes
    ----------
    particle : str
    t : float
        The recorded time (s).
    mass : float
        (kg)
    forces : dict of str to tuple of float, each of length d
        Each force on it by name (N): the applied forces, the constraints'
        (tension or normal force) and a wall's normal force (``"wall y-min"``)
        where it rests on one. Forces that do not act on it are left out.
    net : tuple of float, length d
        Their sum (N).
    acceleration : tuple of float, length d
        Its acceleration in the run's dynamics at that state (m/s²).
    residual : float
        ``|net - m a|`` (N): rounding when the diagram is complete; NaN for a
        particle an event has stopped.
    """

    particle: str
    t: float
    mass: float
    forces: dict[str, tuple[float, ...]]
    net: tuple[float, ...]
    acceleration: tuple[float, ...]
    residual: float

    @property
    def scale(self) -> float:
        """The largest force's magnitude (N), what ``residual`` is measured against."""
        return max((math.hypot(*f) for f in self.forces.values()), default=0.0)


def attach(result: Result, problem: Problem) -> None:
    """Let ``result`` draw its free-body diagrams (:meth:`Result.forces`) from
    ``problem`` (a partial, not a closure: a result is pickled to and from workers)."""
    result.set_free_bodies(partial(free_bodies, problem))


def free_bodies(problem: Problem, result: Result, k: int) -> dict[str, FreeBody]:
    """Every particle's :class:`FreeBody` at ``result``'s recorded row ``k``."""
    t, x, v, m = float(result.t[k]), result.x[k], result.v[k], problem.system.m
    held = _held_at(problem, result, k, t, x, v)
    named = _named_forces(problem, result, k, t, x, v, held)
    a = _acceleration(problem, t, x, v, held)
    stopped = _stopped(problem, result, t)
    out = {}
    for i, name in enumerate(result.names):
        acting = {f: tuple(map(float, F[i])) for f, F in named.items() if np.any(F[i] != 0.0)}
        net = np.sum([F[i] for F in named.values()], axis=0) if named else np.zeros(x.shape[1])
        residual = math.nan if name in stopped else float(np.linalg.norm(net - m[i] * a[i]))
        out[name] = FreeBody(name, t, float(m[i]), acting, tuple(map(float, net)),
                             tuple(map(float, a[i])), residual)  # fmt: skip
    return out


def force_history(result: Result) -> dict[str, FloatArray]:
    """Every force of ``result``'s free-body diagrams at every recorded time, by
    name, shape ``(k, n, d)`` each (zero where it does not act), and ``"net"``."""
    k, n, d = result.x.shape
    out: dict[str, FloatArray] = {}
    for row in range(k):
        for i, body in enumerate(result.forces(index=row).values()):
            for name, vector in [*body.forces.items(), ("net", body.net)]:
                out.setdefault(name, np.zeros((k, n, d)))[row, i] = vector
    return out


def _named_forces(
    problem: Problem,
    result: Result,
    k: int,
    t: float,
    x: FloatArray,
    v: FloatArray,
    held: ConstraintSet | None,
) -> dict[str, FloatArray]:
    """Each force's ``(n, d)`` on every particle at row ``k``, by name (``held``:
    the constraints as they held then, :func:`_held_at`)."""
    forces = problem.forces
    count = forces.nfev  # (a diagram is not an evaluation of the run)
    F = forces.evaluate(t, x, v, problem.system.m)[: len(forces)]
    forces.nfev = count
    out = dict(zip(forces.names, F, strict=True))
    if held is not None:
        lam = result.tension[k]
        for c, name, lam_c in zip(held.items, held.names, lam, strict=True):
            out[name] = _constraint_force(c, x, float(lam_c))
        applied = F.sum(axis=0)
        out.update(zip(held.friction_names, held.friction(x, v, applied, lam), strict=True))
    out.update(_wall_forces(problem, x, v, sum(out.values(), np.zeros_like(x))))
    return out


def _held_at(
    problem: Problem, result: Result, k: int, t: float, x: FloatArray, v: FloatArray
) -> ConstraintSet | None:
    """The problem's constraints as they held at row ``k``: those with a multiplier
    and every bilateral one; stuck, each rough surface whose particle is at rest
    where static friction holds it."""
    held = problem.constraints
    if held is None:
        return None
    held = held.for_run()
    lam = result.tension[k]
    held.active = np.array([lam[j] != 0.0 or not c.unilateral for j, c in enumerate(held.items)])
    if held.rough:
        forces = problem.forces
        count = forces.nfev
        applied = forces.evaluate(t, x, v, problem.system.m)[: len(forces)].sum(axis=0)
        forces.nfev = count
        held.stick_where_still(x, v, applied)
    return held


def _constraint_force(c: Constraint, x: FloatArray, lam: float) -> FloatArray:
    """``-λ G_p`` on each of constraint ``c``'s particles, shape ``(n, d)``."""
    out = np.zeros_like(x)
    if lam == 0.0:
        return out
    gi, gj = c.gradient(x)
    out[c.i] = -lam * gi
    if gj is not None:
        out[c.j] = -lam * gj
    return out


def _resting(problem: Problem, x: FloatArray, v: FloatArray, F: FloatArray) -> NDArray[np.int8]:
    """Which wall each particle rests on along each axis, shape ``(n, d)``: ``0``
    the low, ``1`` the high, ``-1`` none. A particle rests where it is on the wall
    exactly, still along its normal, and pressed into it by the forces ``F``."""
    out = np.full(x.shape, -1, dtype=np.int8)
    box = problem.boundary
    if box is None or box.resolve != "exact":
        return out
    still = v == 0.0
    out[(x == box.lo) & still & (F < 0.0)] = 0
    out[(x == box.hi) & still & (F > 0.0)] = 1
    return out


def _wall_forces(
    problem: Problem, x: FloatArray, v: FloatArray, F: FloatArray
) -> dict[str, FloatArray]:
    """The normal force of each wall a particle rests on, by the wall's name."""
    from ..boundaries import Box

    resting = _resting(problem, x, v, F)
    out: dict[str, FloatArray] = {}
    for i, k in zip(*np.nonzero(resting >= 0), strict=True):
        name = f"wall {Box.wall_name(int(k), int(resting[i, k]))}"
        out.setdefault(name, np.zeros_like(x))[i, k] = -F[i, k]
    return out


def _acceleration(
    problem: Problem, t: float, x: FloatArray, v: FloatArray, held: ConstraintSet | None
) -> FloatArray:
    """The run's acceleration at a recorded state, shape ``(n, d)``: its dynamics'
    (the constraints ``held`` as they held then, :func:`_held_at`), with no motion
    into a wall a particle rests on, and none of a particle static friction holds."""
    forces = problem.forces
    count = forces.nfev
    dynamics = Dynamics(forces, problem.system.m, constraints=held)
    per = dynamics.per_force(t, x, v)
    forces.nfev = count
    a = dynamics.accel(per)
    a[_resting(problem, x, v, per.sum(axis=0)) >= 0] = 0.0
    if held is not None:
        a[held.stuck_rows(x.shape[0])] = 0.0
    return a


def _stopped(problem: Problem, result: Result, t: float) -> set[str]:
    """The particles a freezing event has stopped by time ``t``."""
    freezing = {e.name for e in problem.events if getattr(e, "freeze", False)}
    return {e.particle for e in result.events if e.name in freezing and e.t <= t}

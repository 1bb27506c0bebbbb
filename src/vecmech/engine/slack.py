"""Where a constraint changes how it holds: the transitions' times inside a step,
the switch at each, and the strings that start slack.

A string (or a pulley, or a particle resting on a surface) that holds lets go
where its multiplier would turn negative; one that is slack holds again where
its level comes back to zero. On a rough surface, a sliding particle stops where
its velocity along the surface reverses, and one held at rest by static friction
starts to slip where the static limit ``mu_s |N|`` is passed. Each is found on
the method's own re-steps from the step's start: the tension (the string held),
the level ``|r| - L`` (slack), the sliding velocity along its direction at the
step's start, or the static margin ``mu_s |N| - |F_t|`` at the re-stepped state
is a function of the re-step's length whose root scipy's ``brentq`` brackets to
adjacent floats. A sign change inside a step that the step's end does not show (a
tension that dips below zero and recovers within one step, a slack string that
reaches its length and falls back) is not seen: take a shorter step for such
motion.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from ..constraints import ConstraintSet
from ..forces import ForceSet
from ..integrators import StepResult
from ..records import Event
from .locate import GRIP, TAUT, Hit

__all__ = ["settle_at_start", "switch", "transition_hits"]

FloatArray = NDArray[np.float64]


def transition_hits(
    held: ConstraintSet,
    forces: ForceSet,
    m: FloatArray,
    t: float,
    start: tuple[FloatArray, FloatArray],
    trial: StepResult,
    h: float,
    restep: Callable[[float], StepResult],
) -> list[Hit]:
    """The transitions of ``held``'s unilateral and rough constraints inside the
    step of ``h`` from time ``t`` and state ``start = (x0, v0)`` to ``trial``,
    located on ``restep(tau)``, the method's own step of ``tau`` from the step's
    start: one :class:`Hit` each, ``event`` the constraint's index; kind
    :data:`TAUT` (``direction`` +1 taut, -1 slack) or :data:`GRIP` (+1 slip,
    -1 stop)."""
    applied = None if trial.F1 is None else trial.F1[: len(forces)].sum(axis=0)
    if applied is None and (held.unilateral or held.rough):
        applied = forces.evaluate(t + h, trial.x, trial.v, m).sum(axis=0)
    out = _string_hits(held, forces, m, t, trial, h, restep, applied)
    return out + _grip_hits(held, forces, m, t, start, trial, h, restep, applied)


def _string_hits(
    held: ConstraintSet,
    forces: ForceSet,
    m: FloatArray,
    t: float,
    trial: StepResult,
    h: float,
    restep: Callable[[float], StepResult],
    applied: FloatArray | None,
) -> list[Hit]:
    """The strings' (and resting surfaces') slack and taut transitions."""
    strings = [k for k, c in enumerate(held.items) if c.unilateral]
    if not strings:
        return []
    tension = _tension(held, forces, m, t + h, trial.x, trial.v, applied)
    out = []
    for k in strings:
        c, taut = held.items[k], bool(held.active[k])
        if (tension[k] if taut else -c.level(trial.x)) >= 0.0:
            continue  # the step's end: still taut and pulling, or still slack

        def level(tau: float, k: int = k, taut: bool = taut) -> float:
            re = restep(tau)
            if taut:
                return float(_tension(held, forces, m, t + tau, re.x, re.v)[k])
            return -held.items[k].level(re.x)

        lo = 0.0 if taut else _inside(level, h)
        out.append(Hit(_root(level, h, lo) / h, TAUT, c.i, event=k, direction=-1 if taut else 1))
    return out


def _inside(level: Callable[[float], float], h: float) -> float:
    """Where in ``[0, h]`` a slack string that starts at its length (it has just
    rebounded, ``level`` not positive at 0) is deepest inside it: the taut crossing
    is searched for after that (0 for one that starts inside)."""
    if level(0.0) > 0.0:
        return 0.0
    from scipy.optimize import minimize_scalar

    deepest = minimize_scalar(lambda tau: -level(tau), bounds=(0.0, h), method="bounded",
                              options={"xatol": 1e-12 * h})  # fmt: skip
    return float(deepest.x) if level(float(deepest.x)) > 0.0 else 0.0


def _grip_hits(
    held: ConstraintSet,
    forces: ForceSet,
    m: FloatArray,
    t: float,
    start: tuple[FloatArray, FloatArray],
    trial: StepResult,
    h: float,
    restep: Callable[[float], StepResult],
    applied: FloatArray | None,
) -> list[Hit]:
    """The rough surfaces' stops (the sliding velocity reverses) and slips (the
    static margin turns negative)."""
    out = []
    for k in held.rough:
        if not held.active[k]:
            continue
        row = held.items[k].i
        if held.stuck[k]:
            assert applied is not None
            if held.static_margin(k, trial.x, trial.v, applied) >= 0.0:
                continue

            def margin(tau: float, k: int = k) -> float:
                re = restep(tau)
                F = forces.evaluate(t + tau, re.x, re.v, m).sum(axis=0)
                return held.static_margin(k, re.x, re.v, F)

            out.append(Hit(_root(margin, h) / h, GRIP, row, event=k, direction=1))
            continue
        d0 = held.sliding(k, *start)
        if not np.any(d0 != 0.0) or float(held.sliding(k, trial.x, trial.v) @ d0) > 0.0:
            continue  # (from rest, or still sliding the same way)

        def along(tau: float, k: int = k, d0: FloatArray = d0) -> float:
            re = restep(tau)
            return float(held.sliding(k, re.x, re.v) @ d0)

        out.append(Hit(_root(along, h) / h, GRIP, row, event=k, direction=-1))
    return out


def _tension(
    held: ConstraintSet,
    forces: ForceSet,
    m: FloatArray,
    t: float,
    x: FloatArray,
    v: FloatArray,
    applied: FloatArray | None = None,
) -> FloatArray:
    """The constraints' tensions at the state ``x, v`` at time ``t`` under the
    forces' total ``applied`` there (evaluated when not given), shape ``(c,)``."""
    if applied is None:
        applied = forces.evaluate(t, x, v, m).sum(axis=0)
    return held.tensions(x, v, applied)


def _root(f: Callable[[float], float], h: float, lo: float = 0.0) -> float:
    """The ``tau`` in ``[lo, h]`` where ``f`` (negative at ``h``) turns negative,
    on the negative side; ``lo`` where it is not positive there."""
    from scipy.optimize import brentq

    if not f(lo) > 0.0:
        return lo
    tau = float(brentq(f, lo, h, xtol=1e-15 * h, rtol=8.9e-16))
    return tau if f(tau) <= 0.0 else float(np.nextafter(tau, h))


def switch(
    held: ConstraintSet,
    hit: Hit,
    t: float,
    x: FloatArray,
    v: FloatArray,
    m: FloatArray,
    particle: str,
    applied: FloatArray,
    dt: float,
) -> tuple[list[tuple[int, float]], Event]:
    """Make ``hit``'s transition at time ``t``, state ``x, v (n, d)`` of particles
    of masses ``m (n,)`` under the applied forces' total ``applied (n, d)``; ``v``
    is changed in place (a taut string's jerk takes the ends' velocity along it, a
    landing's friction some of the sliding, a stop the rest). Returns the kinetic
    energy each changed (J) by its row among the constraints' per-force rows
    (:attr:`ConstraintSet.rows`: the string's work, the friction's), and the event
    to log for ``particle``; ``dt`` is the run's step (a rebound's scale)."""
    k, row = hit.event, hit.row
    changes: list[tuple[int, float]] = []
    if hit.kind == GRIP:
        word = _grip(held, k, x, v, m, applied, changes)
    else:
        taut = hit.direction > 0
        held.active[k] = taut
        word = held.items[k].transitions[int(taut)]
        if taut:
            before, arriving = _kinetic(m, v), v[held.items[k].i].copy()
            _jerk(held, k, x, v, m, applied, dt)
            changes.append((k, _kinetic(m, v) - before))
            if k in held.rough:
                _landing_friction(held, k, x, v, m, v[held.items[k].i] - arriving, applied,
                                  changes)  # fmt: skip
    event = Event(held.names[k], float(t), particle, tuple(map(float, x[row])),
                  tuple(map(float, v[row])), word)  # fmt: skip
    return changes, event


#: A string's rebound whose flight back to taut would last at most this fraction of
#: a step is taken as inelastic (the walls' rule for the Zeno cascade of ``e < 1``).
REBOUND_FRACTION = 1e-6


def _jerk(
    held: ConstraintSet,
    k: int,
    x: FloatArray,
    v: FloatArray,
    m: FloatArray,
    applied: FloatArray,
    dt: float,
) -> None:
    """Constraint ``k`` comes taut at ``x``: ``v (n, d)`` loses its rate along the
    constraints (RATTLE's projection) or, with restitution ``e``, has ``e`` of
    ``k``'s rate reversed, ``v + (1 + e) Δv`` (the projection is linear, so the
    other constraints keep ``ġ = 0``), and ``k`` goes slack again; unless the
    rebound's flight under the ``applied`` forces would be shorter than
    :data:`REBOUND_FRACTION` of ``dt``."""
    c = held.items[k]
    held_v = held.rattle(x, v)
    e = c.restitution
    if e > 0.0:
        rate = e * held.rate(c, x, v)  # the rebound's rate, reversed (m/s)
        pull = held.pull(c, x, held_v, applied / m[:, None])  # g'' while slack (m/s²)
        if not (pull > 0.0 and 2.0 * rate <= pull * REBOUND_FRACTION * dt):
            v += (1.0 + e) * (held_v - v)
            held.active[k] = False
            return
    v[:] = held_v


def _friction_row(held: ConstraintSet, k: int) -> int:
    """Rough constraint ``k``'s friction's row among the constraints' rows."""
    return len(held) + held.rough.index(k)


def _grip(
    held: ConstraintSet,
    k: int,
    x: FloatArray,
    v: FloatArray,
    m: FloatArray,
    applied: FloatArray,
    changes: list[tuple[int, float]],
) -> str:
    """A stop (the particle put at rest, then stuck where static friction holds
    it) or a slip (let go); the event's word."""
    if held.stuck[k]:
        held.stuck[k] = False
        return "slip"
    i = held.items[k].i
    before = _kinetic(m, v)
    v[i] = 0.0  # (its sliding speed is zero to rounding here)
    held.heading.pop(k, None)
    changes.append((_friction_row(held, k), _kinetic(m, v) - before))
    held.stuck[k] = held.static_margin(k, x, v, applied) >= 0.0
    return "stop"


def _landing_friction(
    held: ConstraintSet,
    k: int,
    x: FloatArray,
    v: FloatArray,
    m: FloatArray,
    normal: FloatArray,
    applied: FloatArray,
    changes: list[tuple[int, float]],
) -> None:
    """A landing's (or a bounce's) friction on rough surface ``k``: the tangential
    impulse ``mu_k`` times the normal one (``normal`` the velocity change the
    landing made, along the normal, shape ``(d,)``), at most the sliding momentum,
    so that it never reverses the sliding; a particle it stops on the surface
    sticks where static friction holds it (one it throws back into the air flies
    on with no sliding left)."""
    c = held.items[k]
    slide = held.sliding(k, x, v)
    speed = math.sqrt(float(slide @ slide))
    if speed == 0.0:
        return
    cut = min(c.mu_k * math.sqrt(float(normal @ normal)), speed)
    before = _kinetic(m, v)
    if cut < speed:
        v[c.i] = v[c.i] - (cut / speed) * slide
    else:  # (at rest on the surface, or thrown back with its normal velocity alone)
        v[c.i] = 0.0 if held.active[k] else v[c.i] - slide
    changes.append((_friction_row(held, k), _kinetic(m, v) - before))
    if cut == speed and held.active[k]:
        held.stuck[k] = held.static_margin(k, x, v, applied) >= 0.0


def _kinetic(m: FloatArray, v: FloatArray) -> float:
    return float(0.5 * np.sum(m * np.sum(v * v, axis=1)))


def settle_at_start(held: ConstraintSet, x: FloatArray, v: FloatArray, F: FloatArray) -> bool:
    """Let the strings that start taut but would push (``F (n, d)`` the forces'
    total at the start) start slack instead, one at a time, as those that remain
    change the tensions; then let the particles at rest on rough surfaces stick
    where static friction holds them. True when anything changed (no event: the
    run starts so)."""
    changed = False
    while True:
        T = held.tensions(x, v, F)
        pushing = [
            k for k, c in enumerate(held.items) if c.unilateral and held.active[k] and T[k] < 0
        ]
        if not pushing:
            break
        held.active[pushing[0]] = False
        changed = True
    held.stick_where_still(x, v, F)
    return changed or bool(held.stuck.any())

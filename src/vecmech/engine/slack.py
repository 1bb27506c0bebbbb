"""Where a string goes slack or comes taut: the transitions' times inside a step,
the switch at each, and the strings that start slack.

A string (or a pulley) that holds goes slack where its tension would turn
negative; one that is slack comes taut where its length is reached. Both are
found on the method's own re-steps from the step's start: the tension at the
re-stepped state (the string held), or the string's level ``|r| - L`` there (the
string slack), is a function of the re-step's length whose root scipy's
``brentq`` brackets to adjacent floats. A sign change inside a step that the
step's end does not show (a tension that dips below zero and recovers within
one step, a slack string that reaches its length and falls back) is not seen:
take a shorter step for such motion.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from ..constraints import ConstraintSet
from ..forces import ForceSet
from ..integrators import StepResult
from ..result import Event
from .locate import TAUT, Hit

__all__ = ["slacken_at_start", "switch", "transition_hits"]

FloatArray = NDArray[np.float64]


def transition_hits(
    held: ConstraintSet,
    forces: ForceSet,
    m: FloatArray,
    t: float,
    trial: StepResult,
    h: float,
    restep: Callable[[float], StepResult],
) -> list[Hit]:
    """The transitions of ``held``'s strings inside the step of ``h`` from time
    ``t`` to ``trial``: one :class:`Hit` each (kind :data:`TAUT`, ``event`` the
    constraint's index, ``direction`` +1 taut and -1 slack), located on
    ``restep(tau)``, the method's own step of ``tau`` from the step's start."""
    strings = [k for k, c in enumerate(held.items) if c.unilateral]
    if not strings:
        return []
    applied = None if trial.F1 is None else trial.F1[: len(forces)].sum(axis=0)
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

        out.append(Hit(_root(level, h) / h, TAUT, c.i, event=k, direction=-1 if taut else 1))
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


def _root(f: Callable[[float], float], h: float) -> float:
    """The ``tau`` in ``[0, h]`` where ``f`` (negative at ``h``) turns negative,
    on the negative side; 0 where it is not positive at 0."""
    from scipy.optimize import brentq

    if not f(0.0) > 0.0:
        return 0.0
    tau = float(brentq(f, 0.0, h, xtol=1e-15 * h, rtol=8.9e-16))
    return tau if f(tau) <= 0.0 else float(np.nextafter(tau, h))


def switch(
    held: ConstraintSet,
    hit: Hit,
    t: float,
    x: FloatArray,
    v: FloatArray,
    m: FloatArray,
    particle: str,
) -> tuple[float, Event]:
    """Turn ``hit``'s string slack or taut at time ``t``, state ``x, v (n, d)`` of
    particles of masses ``m (n,)``; ``v`` is changed in place by a taut string's
    jerk, which takes the ends' velocity along it. Returns the kinetic energy the
    jerk gave (J: the string's work) and the event to log for ``particle``."""
    k, taut = hit.event, hit.direction > 0
    held.active[k] = taut
    work = 0.0
    if taut:
        before = _kinetic(m, v)
        v[:] = held.rattle(x, v)
        work = _kinetic(m, v) - before
    row = hit.row
    event = Event(held.names[k], float(t), particle, tuple(map(float, x[row])),
                  tuple(map(float, v[row])), held.items[k].transitions[int(taut)])  # fmt: skip
    return work, event


def _kinetic(m: FloatArray, v: FloatArray) -> float:
    return float(0.5 * np.sum(m * np.sum(v * v, axis=1)))


def slacken_at_start(held: ConstraintSet, x: FloatArray, v: FloatArray, F: FloatArray) -> bool:
    """Let the strings that start taut but would push (``F (n, d)`` the forces'
    total at the start) start slack instead, one at a time, as those that remain
    change the tensions; True when any did (no event: the run starts so)."""
    changed = False
    while True:
        T = held.tensions(x, v, F)
        pushing = [
            k for k, c in enumerate(held.items) if c.unilateral and held.active[k] and T[k] < 0
        ]
        if not pushing:
            return changed
        held.active[pushing[0]] = False
        changed = True

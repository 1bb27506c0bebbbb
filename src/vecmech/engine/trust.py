"""Whether a run can be trusted: the checks behind :attr:`vecmech.Result.warnings`.

A run that ends without error can still be wrong: a step too long for a force's
timescale makes an explicit method unstable, and the numbers it prints are then
noise. Each check reads the finished result (and the problem it came from), so
every engine gets the same warnings:

- the numerical energy error (the work-energy residual, see
  :attr:`vecmech.Result.max_relative_energy_error`) above :data:`ENERGY_WARNING`
  of the energy scale;
- a dissipative force (a drag through still air) that did positive work;
- a fixed step longer than a force's own timescale
  (:meth:`vecmech.forces.Force.step_limits`: ``m / b`` for linear drag,
  ``m / (c |v|)`` for quadratic drag at the fastest speed of a record, ``2 / ω``
  for a spring, the stability limit of the explicit methods), at the first
  record where the step is too long (later ones may be the instability's own);
- a speed above the speed of light, where Newton's mechanics does not hold.

The energy guard (``max_energy_error``) is another thing: it stops a run; these
only say what is wrong with one that ran.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from ..result import Result
    from .problem import Problem

__all__ = ["ENERGY_WARNING", "SPEED_OF_LIGHT", "resolving_step", "warnings_of"]

FloatArray = NDArray[np.float64]

#: A numerical energy error above this fraction of the energy scale is a warning.
ENERGY_WARNING = 0.01
#: Positive work of a dissipative force above this fraction of the energy scale
#: (rounding stays far below it) is a warning.
DISSIPATION_WARNING = 1e-9
#: m/s, exact by the SI definition of the metre.
SPEED_OF_LIGHT = 299_792_458.0


def warnings_of(problem: Problem, result: Result) -> list[str]:
    """The warnings about ``result``, a run of ``problem``: short sentences, each
    saying what is wrong and what to change."""
    with np.errstate(over="ignore", invalid="ignore"):
        return [
            *_energy_error(result),
            *_dissipation(problem, result),
            *_long_steps(problem, result),
            *_faster_than_light(result),
        ]


def _energy_error(result: Result) -> list[str]:
    rel = result.max_relative_energy_error
    if not rel > ENERGY_WARNING:  # (NaN too: a failed run says so itself)
        return []
    return [
        f"the numerical energy error reached {_times(rel)} the energy scale (above "
        f"{ENERGY_WARNING:.0%}): take a smaller dt or a more accurate method to trust the "
        "energies"
    ]


def _dissipation(problem: Problem, result: Result) -> list[str]:
    scale = result.energy_scale
    out = []
    for force in problem.forces.forces:
        work = result.work.get(force.name, 0.0)
        if force.dissipative and work > DISSIPATION_WARNING * scale:
            out.append(
                f"{force.name!r} did {work:+.3g} J of work, but a dissipative force only "
                "takes energy: the method is unstable at this dt"
            )
    return out


def _long_steps(problem: Problem, result: Result) -> list[str]:
    if problem.integrator.adaptive or not result.v.size:
        return []
    dt = problem.dt
    out = []
    for force in problem.forces.forces:
        limits, rule = force.step_limits(result.m, result.v)
        over = np.flatnonzero(dt > limits)
        if over.size:
            limit = float(limits[over[0]])  # (later records may be the instability's own)
            out.append(
                f"dt = {dt:.3g} s is longer than the timescale of {force.name!r}, {rule} = "
                f"{limit:.3g} s: the steps do not resolve it; take dt below {limit:.2g} s"
            )
    return out


def resolving_step(problem: Problem, v: FloatArray) -> tuple[float, str]:
    """The longest fixed step that resolves every force of ``problem`` for its
    particles at velocities ``v (n, d)``, and what sets it (``"m / b of 'drag'"``);
    ``(inf, "")`` where no force has a timescale of its own."""
    best, why = math.inf, ""
    m = problem.system.m
    for force in problem.forces.forces:
        limits, rule = force.step_limits(m, v[None])
        limit = float(np.min(limits, initial=math.inf))
        if limit < best:
            best, why = limit, f"{rule} of {force.name!r}"
    return best, why


def _faster_than_light(result: Result) -> list[str]:
    if not result.v.size:
        return []
    fastest = float(np.sqrt(np.max(np.einsum("...d,...d->...", result.v, result.v))))
    if not fastest > SPEED_OF_LIGHT:
        return []
    return [
        f"a speed reached {fastest / SPEED_OF_LIGHT:.3g} times the speed of light, where "
        "Newton's mechanics does not hold"
    ]


def _times(rel: float) -> str:
    """``0.05`` as "5 % of", ``119`` as "119 times"."""
    return f"{rel:.3g} times" if rel >= 1 else f"{rel:.2%} of"

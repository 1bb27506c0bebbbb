"""Walls that particles bounce off.

:class:`Box` holds axis-aligned walls with a coefficient of restitution. The
executors find the contact time inside each step on the step interpolant (see
:mod:`vecmech.events`), advance to it with the integrator (the numpy driver the
whole system, the compiled per-particle executor the particle alone), reflect
the normal velocity ``v_n -> -e v_n`` there and finish the step.
A ball whose bounces become shorter than ``rest_fraction`` of a step (the
Zeno cascade of restitution < 1 converges in finite time) is set to rest on
the wall: its normal velocity is zero and its normal coordinate stays on the
wall for as long as the net force presses it there.

The contact rules (:func:`reflected`, :func:`settles`, :func:`pulls_off`, and
:func:`same_instant`, which contacts are simultaneous) are
plain arithmetic on floats or arrays, defined once: the numpy driver calls them,
and the compiled lanes compile the same functions (:mod:`vecmech.kernels.walls`).
So is the chapter's rule (``resolve = "clamp"``): :func:`clamp_to_box` after a
whole step, and :func:`reflection_work`, the kinetic energy it changed; the
driver runs them as Python on its arrays, the whole-system kernel
(:mod:`vecmech.kernels.bodies`) compiles them.
``side`` is 0 for a wall at a box's ``min``, 1 at its ``max``; ``1 - 2 side`` is
the direction into the box.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import ValidationError
from .system import System, as_floats, check_restitution

__all__ = [
    "MAX_SEGMENTS",
    "Box",
    "clamp_to_box",
    "pulls_off",
    "reflected",
    "reflection_work",
    "same_instant",
    "settles",
]

FloatArray = NDArray[np.float64]
AXIS_NAMES = "xyz"


#: Contacts inside one step before the step is called a runaway (every executor's bound).
MAX_SEGMENTS = 100_000


def same_instant(s: float) -> float:
    """The last fraction of a step that is still the instant ``s`` of a contact:
    the contacts up to it are resolved together (``s`` to a relative 1e-12, and
    1e-15 of a step)."""
    return s * (1 + 1e-12) + 1e-15


def reflected(u: Any, e: float, side: Any) -> Any:
    """The normal velocity ``u`` after a contact with restitution ``e``: ``e |u|``
    into the box."""
    return (e * abs(u)) * (1 - 2 * side)


def settles(u: Any, a: Any, side: Any, rest_fraction: float, dt: float) -> Any:
    """Whether a bounce has converged (the Zeno cascade of ``e < 1``): the net
    acceleration ``a`` presses the particle on the wall and the flight time
    ``2 |u| / |a|`` of the bounce that starts with normal speed ``|u|`` is at most
    ``rest_fraction`` of a step ``dt``."""
    inward = a * (1 - 2 * side)
    return (inward < 0) & (2.0 * abs(u) <= -inward * rest_fraction * dt)


def pulls_off(a: Any, side: Any) -> Any:
    """Whether the net acceleration ``a`` pulls a particle resting on the wall off it."""
    return a * (1 - 2 * side) > 0


def clamp_to_box(
    lo: Any, hi: Any, e: float, x: Any, v: Any, rows: Any, skip: Any, before: Any, log_i: Any,
    log_w: Any, log_v: Any, at: int = 0,
) -> int:  # fmt: skip
    """The chapter's wall rule on ``x, v (n, d)`` in place: axis by axis, the low
    wall ``lo[k]`` then the high ``hi[k]``, each of the particles ``rows`` (in
    increasing order; those that may be past a wall, or all) that is past it, but
    those ``skip (n,)`` marks, put on it and its normal velocity :func:`reflected`
    with restitution ``e``. ``before (n, d)`` gets the velocities before; each
    contact is logged in order from row ``at``, its particle in ``log_i``, its wall
    ``2 k + side`` in ``log_w`` and its velocities before and after in ``log_v (L,
    2, d)`` (room for ``n d``). Returns the number of contacts."""
    d = x.shape[1]
    before[:] = v
    hits = 0
    for k in range(d):
        for side in range(2):
            wall = lo[k] if side == 0 else hi[k]
            for i in rows:
                if skip[i] or not (x[i, k] < wall if side == 0 else x[i, k] > wall):
                    continue
                x[i, k] = wall
                v[i, k] = reflected(v[i, k], e, side)
                r = at + hits
                log_i[r], log_w[r] = i, 2 * k + side
                log_v[r, 0, :] = before[i]
                log_v[r, 1, :] = v[i]
                hits += 1
    return hits


def reflection_work(m: Any, before: Any, after: Any) -> float:
    """The kinetic energy (J) reflections changed: ``½ Σ m_i (|after_i|² -
    |before_i|²)`` over the particles whose velocity changed (``before, after (n,
    d)``, masses ``m (n,)``), summed in the particles' order."""
    n, d = before.shape
    work = 0.0
    for i in range(n):
        changed = False
        ke, kb = 0.0, 0.0
        for k in range(d):
            changed |= after[i, k] != before[i, k]
            ke += after[i, k] * after[i, k]
            kb += before[i, k] * before[i, k]
        if changed:
            work += m[i] * (ke - kb)
    return 0.5 * work


@dataclass
class Box:
    """An axis-aligned box ``min <= x <= max`` with restitution ``e`` in [0, 1].

    Parameters
    ----------
    min, max : array_like, shape (d,)
        Corners (m); ``-inf``/``inf`` leave a side open.
    restitution : float
        Ratio of normal speed after and before a contact; 1 is elastic.
    resolve : {"exact", "clamp"}
        ``exact`` resolves each contact at its time inside the step. ``clamp`` is
        the chapter's rule, kept to reproduce it: after a whole step, a particle
        beyond a wall is put back on it and its normal velocity reflected (the
        position jump and the late reflection make energy errors of their own).
    rest_fraction : float
        A bounce whose flight time would be below this fraction of ``dt`` ends in
        rest on the wall (``exact`` only).
    """

    min: ArrayLike
    max: ArrayLike
    restitution: float = 1.0
    resolve: str = "exact"
    rest_fraction: float = 1e-6
    lo: FloatArray = field(init=False, default_factory=lambda: np.zeros(0))
    hi: FloatArray = field(init=False, default_factory=lambda: np.zeros(0))

    def bind(self, system: System, label: str = "boundary") -> None:
        """Check the box against ``system``: shape, order, restitution, containment."""
        d = system.d
        lo = as_floats(self.min, f"{label}.min")
        hi = as_floats(self.max, f"{label}.max")
        if lo.shape != (d,):
            raise ValidationError(
                f"{label}.min", f"must be a vector of {d} numbers, got {lo.shape}"
            )
        if hi.shape != (d,):
            raise ValidationError(
                f"{label}.max", f"must be a vector of {d} numbers, got {hi.shape}"
            )
        if np.any(np.isnan(lo)) or np.any(np.isnan(hi)):
            raise ValidationError(label, "walls must not be NaN")
        if not np.all(lo < hi):
            raise ValidationError(
                f"{label}.max",
                f"must exceed `min` on every axis, got min={lo.tolist()}, max={hi.tolist()}",
            )
        self.restitution = check_restitution(self.restitution, f"{label}.restitution")
        if self.resolve not in ("exact", "clamp"):
            raise ValidationError(
                f"{label}.resolve", f"must be 'exact' or 'clamp', got {self.resolve!r}"
            )
        outside = np.nonzero(np.any((system.x < lo) | (system.x > hi), axis=1))[0]
        if outside.size:
            i = int(outside[0])
            raise ValidationError(
                f"{label}",
                f"particle {system.names[i]!r} at {system.x[i].tolist()} starts outside the box "
                f"min={lo.tolist()}, max={hi.tolist()}",
            )
        self.lo, self.hi = lo, hi

    @staticmethod
    def wall_name(axis: int, side: int) -> str:
        """``"y-min"`` for axis 1, side 0."""
        return f"{AXIS_NAMES[axis]}-{'min' if side == 0 else 'max'}"

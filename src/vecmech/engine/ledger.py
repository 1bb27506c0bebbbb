"""The numpy driver's work and energy ledger: what each force and the walls have done.

A conservative, velocity-independent force's work is ``U0 - U`` (exact along
any path); every other force's work is summed step by step, from the
integrator's own integral of ``F · v`` where it has one, else the trapezoid
``Δx · (F0 + F1) / 2``. The walls' work is the kinetic energy their reflections
changed, the collisions' work that of the impulses between spheres. The residual
``ΔKE - Σ work - walls - collisions`` is the integrator's own error.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..boundaries import reflection_work
from ..result import energy_scale, relative_error
from .problem import Problem

__all__ = ["Ledger"]

FloatArray = NDArray[np.float64]


class Ledger:
    """Running work totals of one run of ``problem``.

    Attributes
    ----------
    quad : ndarray of bool, shape (k,)
        The forces whose work is a step-by-step quadrature.
    quad_work : ndarray, shape (k,)
        Those forces' work so far (J; zero in the other entries).
    boundary_work : float
        The walls' work so far (J).
    collision_work : float
        The collisions' work so far (J).
    max_kinetic : float
        The largest kinetic energy seen (J), the error guard's scale.
    """

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        self.quad = problem.quadrature
        #: The forces' rows of :attr:`quad` alone (the constraints' work is their power's).
        self._quad_forces = self.quad.copy()
        k, held = len(problem.forces), problem.constraints
        # (the constraints' rows; a rough surface's friction, after them, is a force
        # along the motion, booked as the forces are)
        self._tail = slice(k, k + (0 if held is None else len(held)))
        self._quad_forces[self._tail] = False
        self.quad_work = np.zeros(len(problem.work_names))  # (forces, then constraints)
        self.boundary_work = 0.0
        self.collision_work = 0.0
        self.max_kinetic = 0.0

    def work(self, potentials: FloatArray) -> FloatArray:
        """Each force's work so far (J, shape ``(k,)``), given its potential now."""
        return np.where(self.quad, self.quad_work, self.problem.potential0 - potentials)

    def add_step(
        self,
        x0: FloatArray,
        F0: FloatArray,
        x1: FloatArray,
        F1: FloatArray,
        work: FloatArray | None,
        held: NDArray[np.bool_],
        motion: tuple[FloatArray, FloatArray, float] | None = None,
    ) -> None:
        """Add one (sub)step from ``x0`` to ``x1 (n, d)`` with per-force arrays
        ``F0, F1 (k, n, d)`` (with constraints, ``(k + c + f, n, d)``: theirs
        after the forces', then the rough surfaces' friction, booked as a force).

        ``work (k, n)`` is the integrator's own integral of ``F · v`` over the step
        (``None`` for methods without one); rows ``held`` by a constraint (frozen,
        or resting on a wall) and methods without their own integral use the
        trapezoid, exact for constant forces. A constraint's work is the trapezoid
        of its power, ``h (F0 · v0 + F1 · v1) / 2`` from ``motion = (v0, v1, h)``:
        its force is across the motion it allows at every state the method
        visits, where the displacement's trapezoid would book the chord's error.
        """
        q, tail = self._quad_forces, self._tail
        if q.any():
            trap = 0.5 * np.einsum("nd,knd->kn", x1 - x0, F0[q] + F1[q])
            if work is not None:
                trap = np.where(held[None, :], trap, work[q])
            self.quad_work[q] += trap.sum(axis=1)
        if motion is not None and self.problem.constraints is not None:
            v0, v1, h = motion
            power = np.einsum("knd,nd->k", F0[tail], v0) + np.einsum("knd,nd->k", F1[tail], v1)
            self.quad_work[tail] += 0.5 * h * power

    def add_reflections(self, m: FloatArray, before: FloatArray, after: FloatArray) -> None:
        """Book the kinetic energy that wall reflections changed: velocities
        ``before`` and ``after``, shape ``(r, d)``, of particles of masses ``m (r,)``
        (:func:`vecmech.boundaries.reflection_work`, as the compiled clamp books it,
        over the rows that changed: its loop is Python here)."""
        changed = np.any(after != before, axis=1)
        self.boundary_work += float(reflection_work(m[changed], before[changed], after[changed]))

    def add_constraint(self, k: int, change: float) -> None:
        """Book the kinetic energy (J) constraint ``k`` changed at once (a string's jerk)."""
        self.quad_work[len(self.problem.forces) + k] += change

    def add_collisions(self, change: float) -> None:
        """Book the kinetic energy (J) that impulses between spheres changed."""
        self.collision_work += change

    def relative_error(self, ke: float, work: FloatArray, ke0: float, e0: float) -> float:
        """The work-energy residual now over the energy scale (see ``Result``):
        kinetic energy ``ke`` and the forces' ``work (k,)`` now, the kinetic and
        total energy ``ke0``, ``e0`` at the start."""
        error = ke - ke0 - float(work.sum()) - self.boundary_work - self.collision_work
        self.max_kinetic = max(self.max_kinetic, ke0, ke)
        return relative_error(error, energy_scale(e0, self.max_kinetic))

    def state(self) -> dict[str, Any]:
        return {
            "quad_work": self.quad_work,
            "boundary_work": self.boundary_work,
            "collision_work": self.collision_work,
            "max_kinetic": self.max_kinetic,
        }

    def restore(self, st: dict[str, Any]) -> None:
        self.quad_work = np.array(st["quad_work"], dtype=float)
        self.boundary_work = float(st["boundary_work"])
        self.collision_work = float(st.get("collision_work", 0.0))
        self.max_kinetic = float(st.get("max_kinetic", 0.0))

"""The integrator protocol: :class:`Dynamics` (what a step sees), :class:`StepResult`
and :class:`Integrator`.

An integrator sees only a right-hand side (:class:`Dynamics`: per-force
contributions at a state) and advances ``(x, v)`` by one step ``h``. It declares
its ``order``, whether it is ``symplectic`` and whether it is ``adaptive``; the
force evaluations it makes are counted by the :class:`~vecmech.forces.ForceSet`.

Every step receives the per-force array ``F0`` at its starting state (the driver
evaluates it once and reuses it for the work ledger); a method that happens to
evaluate the forces exactly at the end state returns them as ``F1`` so the next
step need not evaluate them again.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import NDArray

from ..forces import ForceSet

if TYPE_CHECKING:
    from ..constraints import ConstraintSet

__all__ = ["DenseOutput", "Dynamics", "Integrator", "StepResult"]

FloatArray = NDArray[np.float64]


class Dynamics:
    """The right-hand side seen by integrators.

    Parameters
    ----------
    forces : ForceSet
    m : ndarray, shape (n,)
    rows : ndarray of int, shape (n,), optional
        For a few particles advanced by themselves (a :attr:`ForceSet.per_particle`
        force set): their indices in the system, whose rows the states are.
    constraints : ConstraintSet, optional
        What the step holds (the splitting methods hold it by projection);
        their forces, exact at each state, follow the forces' in the per-force
        arrays, so the kicks, the work ledger and the records take them as any.
    """

    def __init__(
        self,
        forces: ForceSet,
        m: FloatArray,
        rows: NDArray[np.intp] | None = None,
        constraints: ConstraintSet | None = None,
    ) -> None:
        self.forces = forces
        self.m = m
        self.rows = rows
        self.constraints = constraints
        self._inv_m: FloatArray | None = None
        self.velocity_dependent = forces.velocity_dependent

    @property
    def inv_m(self) -> FloatArray:
        """``1 / m`` as a column, shape ``(n, 1)`` (made on first use: the compiled
        path never needs it)."""
        if self._inv_m is None:
            self._inv_m = (1.0 / self.m)[:, None]
        return self._inv_m

    def per_force(self, t: float, x: FloatArray, v: FloatArray) -> FloatArray:
        """Per-force contributions at a state, shape ``(k, n, d)``; with constraints,
        each one's force after them, shape ``(k + c, n, d)``."""
        F = self.forces.evaluate(t, x, v, self.m, self.rows)
        if self.constraints is None:
            return F
        return np.concatenate([F, self.constraints.forces(x, v, F.sum(axis=0))])

    def accel(self, F: FloatArray, out: FloatArray | None = None) -> FloatArray:
        """Acceleration ``(n, d)`` from per-force contributions ``(k, n, d)``: the
        forces summed in list order, times ``1 / m`` (into ``out`` if given)."""
        if out is None:
            return np.asarray(F.sum(axis=0) * self.inv_m)
        np.add.reduce(F, axis=0, out=out)
        np.multiply(out, self.inv_m, out=out)
        return out

    @staticmethod
    def power(F: FloatArray, v: FloatArray) -> FloatArray:
        """Power of each force on each particle, ``F · v``, shape ``(k, n)``."""
        return np.asarray(np.einsum("knd,nd->kn", F, v))


class DenseOutput(Protocol):
    """A step's own continuous path, where a method has one (IAS15's polynomial)."""

    def position(self, s: float) -> FloatArray:
        """Every particle's position at fraction ``s`` of the step, shape ``(n, d)``."""
        ...


@dataclass
class StepResult:
    """One trial step.

    Attributes
    ----------
    x, v : ndarray, shape (n, d)
        State at the end of the step.
    F1 : ndarray, shape (k, n, d), or None
        Per-force contributions at exactly the end state, when the method computed them.
    error : float
        Scaled error norm (adaptive methods; accept when <= 1). 0 for fixed-step methods.
    work : ndarray, shape (k, n), or None
        Work of each force on each particle over the step, integrated by the method
        itself (the power ``F · v`` carried as one more equation, with the method's
        own weights), so that the work ledger is as accurate as the step. ``None``
        lets the driver use the trapezoid ``Δx · (F0 + F1) / 2``.
    carry : ndarray, or None
        What a method that carries state between steps (IAS15's predictor and
        compensated sums) hands to its next step; the driver passes it back with
        the next step from this end state, and drops it when anything else changed
        the state in between.
    dense : DenseOutput, or None
        The step's own path, on which events and contacts are then located
        instead of the cubic Hermite interpolant of its ends.
    held : float
        The energy (J) the driver's hold of spheres resting on each other took
        from the end state (booked as the collisions' work if the step is kept).
    """

    x: FloatArray
    v: FloatArray
    F1: FloatArray | None = None
    error: float = 0.0
    work: FloatArray | None = None
    carry: FloatArray | None = None
    dense: DenseOutput | None = None
    held: float = 0.0


class Integrator:
    """Base class. Subclasses set class data and implement :meth:`step`."""

    name = ""
    order = 0
    symplectic = False
    adaptive = False

    def step(
        self,
        dyn: Dynamics,
        t: float,
        x: FloatArray,
        v: FloatArray,
        h: float,
        F0: FloatArray,
        carry: FloatArray | None = None,
    ) -> StepResult:
        """Advance ``(x, v)`` from ``t`` to ``t + h``; ``F0`` are the forces at the
        start, ``carry`` what the step before handed on (see :class:`StepResult`;
        methods that carry nothing ignore it)."""
        raise NotImplementedError

    def next_step(self, h: float, error: float) -> float:
        """An adaptive method's next step size after a step of size ``h`` with
        scaled error ``error`` (accepted when at most 1)."""
        raise NotImplementedError

    @property
    def collapse_hint(self) -> str:
        """What to add when an adaptive method's step size collapses ("" by
        default): what in the method's own rule may have caused it."""
        return ""

    @property
    def scheme(self) -> object:
        """The method's data (a Runge-Kutta tableau, a splitting's coefficients),
        which every executor interprets; None for a method given as code only."""
        return None

    def evaluations(self, velocity_dependent: bool) -> int:
        """Force evaluations per accepted step, the driver's evaluation of the
        forces at the step's end included when the method does not return them."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}(order={self.order}, symplectic={self.symplectic})"

"""Time-stepping methods, separate from forces and from event handling.

An integrator sees only a right-hand side (:class:`Dynamics`: per-force
contributions at a state) and advances ``(x, v)`` by one step ``h``. It declares
its ``order``, whether it is ``symplectic`` and whether it is ``adaptive``; the
force evaluations it makes are counted by the :class:`~vecmech.forces.ForceSet`.

Every step receives the per-force array ``F0`` at its starting state (the driver
evaluates it once and reuses it for the work ledger); a method that happens to
evaluate the forces exactly at the end state returns them as ``F1`` so the next
step need not evaluate them again.

Names: ``euler`` (explicit), ``euler-cromer`` (semi-implicit Euler: new velocity
first, then position with it; the chapter's update), ``verlet`` (velocity
Verlet, kick-drift-kick), ``rk4`` (classical Runge-Kutta) and ``rk45``
(Dormand-Prince 5(4), adaptive, error per step controlled by ``rtol``/``atol``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .errors import ValidationError
from .forces import ForceSet

__all__ = [
    "RK4",
    "RK45",
    "Dynamics",
    "Euler",
    "EulerCromer",
    "Integrator",
    "StepResult",
    "VelocityVerlet",
    "get_integrator",
    "integrator_names",
]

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
    """

    def __init__(
        self, forces: ForceSet, m: FloatArray, rows: NDArray[np.intp] | None = None
    ) -> None:
        self.forces = forces
        self.m = m
        self.rows = rows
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
        """Per-force contributions at a state, shape ``(k, n, d)``."""
        return self.forces.evaluate(t, x, v, self.m, self.rows)

    def accel(self, F: FloatArray) -> FloatArray:
        """Acceleration ``(n, d)`` from per-force contributions ``(k, n, d)``."""
        return np.asarray(F.sum(axis=0) * self.inv_m)

    @staticmethod
    def power(F: FloatArray, v: FloatArray) -> FloatArray:
        """Power of each force on each particle, ``F · v``, shape ``(k, n)``."""
        return np.asarray(np.einsum("knd,nd->kn", F, v))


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
    """

    x: FloatArray
    v: FloatArray
    F1: FloatArray | None = None
    error: float = 0.0
    work: FloatArray | None = None


class Integrator:
    """Base class. Subclasses set class data and implement :meth:`step`."""

    name = ""
    order = 0
    symplectic = False
    adaptive = False

    def step(
        self, dyn: Dynamics, t: float, x: FloatArray, v: FloatArray, h: float, F0: FloatArray
    ) -> StepResult:
        """Advance ``(x, v)`` from ``t`` to ``t + h``; ``F0`` are the forces at the start."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}(order={self.order}, symplectic={self.symplectic})"


class Euler(Integrator):
    """Explicit (forward) Euler: ``x += v h``, then ``v += a h``, both from the old state."""

    name = "euler"
    order = 1

    def step(
        self, dyn: Dynamics, t: float, x: FloatArray, v: FloatArray, h: float, F0: FloatArray
    ) -> StepResult:
        # displacement h v0 under the start force: work F0 · Δx
        return StepResult(x + h * v, v + h * dyn.accel(F0), work=h * dyn.power(F0, v))


class EulerCromer(Integrator):
    """Semi-implicit (symplectic) Euler: ``v += a h``, then ``x += v_new h``.

    This is the chapter's update; first order, but it keeps the energy error of
    a conservative system bounded instead of growing.
    """

    name = "euler-cromer"
    order = 1
    symplectic = True

    def step(
        self, dyn: Dynamics, t: float, x: FloatArray, v: FloatArray, h: float, F0: FloatArray
    ) -> StepResult:
        v1 = v + h * dyn.accel(F0)
        return StepResult(x + h * v1, v1, work=h * dyn.power(F0, v1))  # F0 · Δx


class VelocityVerlet(Integrator):
    """Velocity Verlet (kick-drift-kick), second order, symplectic, one evaluation a step.

    With velocity-dependent forces (drag, damped springs) the closing kick needs
    a velocity at ``t + h`` before it is known. We evaluate the forces there with
    the explicit prediction ``v_half + ½ h a0`` (equal to ``v + h a0``); the error
    of that prediction is ``O(h²)`` and enters multiplied by ``h``, so the method
    stays second order. It costs a second evaluation, at the final state, which
    the next step reuses. (The method is then no longer exactly symplectic; with
    dissipative forces there is nothing to preserve.)
    """

    name = "verlet"
    order = 2
    symplectic = True

    def step(
        self, dyn: Dynamics, t: float, x: FloatArray, v: FloatArray, h: float, F0: FloatArray
    ) -> StepResult:
        a0 = dyn.accel(F0)
        v_half = v + 0.5 * h * a0
        x1 = x + h * v_half
        if dyn.velocity_dependent:
            F1 = dyn.per_force(t + h, x1, v_half + 0.5 * h * a0)
            return StepResult(x1, v_half + 0.5 * h * dyn.accel(F1))
        F1 = dyn.per_force(t + h, x1, v_half)  # velocity is not read
        return StepResult(x1, v_half + 0.5 * h * dyn.accel(F1), F1)


class RK4(Integrator):
    """Classical fourth-order Runge-Kutta on ``y = (x, v)``, four evaluations a step."""

    name = "rk4"
    order = 4

    def step(
        self, dyn: Dynamics, t: float, x: FloatArray, v: FloatArray, h: float, F0: FloatArray
    ) -> StepResult:
        a1 = dyn.accel(F0)
        x2, v2 = x + 0.5 * h * v, v + 0.5 * h * a1
        F2 = dyn.per_force(t + 0.5 * h, x2, v2)
        a2 = dyn.accel(F2)
        x3, v3 = x + 0.5 * h * v2, v + 0.5 * h * a2
        F3 = dyn.per_force(t + 0.5 * h, x3, v3)
        a3 = dyn.accel(F3)
        x4, v4 = x + h * v3, v + h * a3
        F4 = dyn.per_force(t + h, x4, v4)
        a4 = dyn.accel(F4)
        xn = x + (h / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4)
        vn = v + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        P = dyn.power
        work = (h / 6.0) * (P(F0, v) + 2.0 * P(F2, v2) + 2.0 * P(F3, v3) + P(F4, v4))
        return StepResult(xn, vn, work=work)


# Dormand & Prince (1980), "A family of embedded Runge-Kutta formulae",
# J. Comput. Appl. Math. 6(1), 19-26: the RK5(4)7M tableau.
_DP_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_DP_A = [
    [],
    [1 / 5],
    [3 / 40, 9 / 40],
    [44 / 45, -56 / 15, 32 / 9],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
]
_DP_E = np.array([71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40])


class RK45(Integrator):
    """Dormand-Prince 5(4): fifth-order solution, fourth-order embedded error estimate.

    The step is accepted when the RMS of ``err / (atol + rtol max(|y0|, |y1|))``
    over all components of ``(x, v)`` is at most 1. The seventh stage is the
    derivative at the new state (first same as last), so an accepted step costs
    six new evaluations.

    Parameters
    ----------
    rtol, atol : float
        Relative and absolute tolerances, positive.
    """

    name = "rk45"
    order = 5
    adaptive = True
    safety = 0.9
    min_factor = 0.2
    max_factor = 10.0

    def __init__(self, rtol: float = 1e-6, atol: float = 1e-9) -> None:
        for label, val in (("rtol", rtol), ("atol", atol)):
            if not (np.isfinite(val) and val > 0):
                raise ValidationError(label, f"must be a positive finite number, got {val}")
        self.rtol = float(rtol)
        self.atol = float(atol)

    def step(
        self, dyn: Dynamics, t: float, x: FloatArray, v: FloatArray, h: float, F0: FloatArray
    ) -> StepResult:
        kx: list[FloatArray] = [v]
        kv: list[FloatArray] = [dyn.accel(F0)]
        work = (h * _DP_A[6][0]) * dyn.power(F0, v)
        F = F0
        xs, vs = x, v
        for s in range(1, 7):
            xs = x.copy()
            vs = v.copy()
            for j, a in enumerate(_DP_A[s]):
                if a != 0.0:
                    xs += (h * a) * kx[j]
                    vs += (h * a) * kv[j]
            F = dyn.per_force(t + _DP_C[s] * h, xs, vs)
            kx.append(vs)
            kv.append(dyn.accel(F))
            if s < 6 and _DP_A[6][s] != 0.0:
                work += (h * _DP_A[6][s]) * dyn.power(F, vs)
        x1, v1 = xs, vs  # the last stage is the fifth-order solution
        ex = sum((h * e) * kx[j] for j, e in enumerate(_DP_E) if e != 0.0)
        ev = sum((h * e) * kv[j] for j, e in enumerate(_DP_E) if e != 0.0)
        sx = self.atol + self.rtol * np.maximum(np.abs(x), np.abs(x1))
        sv = self.atol + self.rtol * np.maximum(np.abs(v), np.abs(v1))
        size = x.size + v.size
        err = float(np.sqrt((np.sum((ex / sx) ** 2) + np.sum((ev / sv) ** 2)) / max(size, 1)))
        return StepResult(x1, v1, F, err, work)

    def next_step(self, h: float, error: float) -> float:
        """Step size to try next after a step of size ``h`` with scaled error ``error``."""
        if error == 0.0:
            return h * self.max_factor
        factor = self.safety * error ** (-1.0 / 5.0)
        if error > 1.0:
            factor = min(factor, 1.0)
        return float(h * min(self.max_factor, max(self.min_factor, factor)))


_REGISTRY: dict[str, type[Integrator]] = {
    cls.name: cls for cls in (Euler, EulerCromer, VelocityVerlet, RK4, RK45)
}


def integrator_names() -> list[str]:
    """Names accepted by :func:`get_integrator`."""
    return list(_REGISTRY)


def get_integrator(
    method: str | Integrator, *, rtol: float = 1e-6, atol: float = 1e-9
) -> Integrator:
    """Look an integrator up by name (``rtol``/``atol`` apply to ``rk45``)."""
    if isinstance(method, Integrator):
        return method
    cls = _REGISTRY.get(str(method))
    if cls is None:
        import difflib

        close = difflib.get_close_matches(str(method), list(_REGISTRY), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ValidationError(
            "method", f"unknown method {method!r}, expected one of {', '.join(_REGISTRY)}{hint}"
        )
    if cls is RK45:
        return RK45(rtol=rtol, atol=atol)
    return cls()

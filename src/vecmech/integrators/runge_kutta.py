"""Runge-Kutta methods as data: a tableau per method, one numpy stepper for all.

The stepper integrates ``y = (x, v)`` with ``y' = (v, a)`` through the tableau's
stages, and carries the power ``F · v`` of each force as one more equation with
the same weights, so the work ledger is as accurate as the step. Tableaux:
``euler`` (explicit), ``rk4`` (classical) and ``rk45`` (Dormand-Prince 5(4),
adaptive, whose step-size control is :class:`~.control.ErrorController`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ValidationError
from .base import Dynamics, FloatArray, Integrator, StepResult
from .control import ErrorController

__all__ = [
    "DOPRI5",
    "EULER",
    "RK4",
    "RK4_TABLEAU",
    "RK45",
    "Euler",
    "RungeKutta",
    "Tableau",
    "explicit_stages",
]


@dataclass(frozen=True)
class Tableau:
    """A Runge-Kutta method's coefficients (Butcher's ``c``, ``A``, ``b``).

    Attributes
    ----------
    c : tuple of float, length s
        Stage times, as fractions of the step.
    a : tuple of tuples
        Row ``i`` holds ``a_i0 .. a_i,i-1`` (row 0 is empty).
    b : tuple of float, length s
        Weights of the solution, scaled by ``denominator``: the solution is
        ``y + (h / denominator) Σ b_j k_j`` (small integer weights over one
        denominator, as the classical method is written). Ignored when ``fsal``.
    denominator : float
    fsal : bool
        First same as last: the last stage is at the solution (its row of ``a``
        holds the weights), so its forces start the next step.
    e : tuple of float, optional
        Weights of the embedded error estimate ``h Σ e_j k_j`` (adaptive methods).
    """

    c: tuple[float, ...]
    a: tuple[tuple[float, ...], ...]
    b: tuple[float, ...] = ()
    denominator: float = 1.0
    fsal: bool = False
    e: tuple[float, ...] | None = None

    @property
    def stages(self) -> int:
        return len(self.c)


EULER = Tableau(c=(0.0,), a=((),), b=(1.0,))
RK4_TABLEAU = Tableau(
    c=(0.0, 0.5, 0.5, 1.0),
    a=((), (0.5,), (0.0, 0.5), (0.0, 0.0, 1.0)),
    b=(1.0, 2.0, 2.0, 1.0),
    denominator=6.0,
)
# Dormand & Prince (1980), "A family of embedded Runge-Kutta formulae",
# J. Comput. Appl. Math. 6(1), 19-26: the RK5(4)7M tableau.
DOPRI5 = Tableau(
    c=(0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0),
    a=(
        (),
        (1 / 5,),
        (3 / 40, 9 / 40),
        (44 / 45, -56 / 15, 32 / 9),
        (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
        (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656),
        (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84),
    ),
    fsal=True,
    e=(71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40),
)


def explicit_stages(evaluate: Any, accel: Any, power: Any, copy: Any, kick: Any, scale: Any) -> Any:
    """The one interpreter of an explicit :class:`Tableau`, over an executor's
    operations: every executor's Runge-Kutta step is this function's, made with
    its own six (the numpy stepper's below; the compiled whole-system executor's in
    :mod:`vecmech.kernels.bodies`, which numba compiles).

    The operations, each in place:

    - ``evaluate(model, t, x, v, F)``: the forces at ``(t, x, v)`` into ``F``; True
      when they cannot be evaluated there (two bodies met);
    - ``accel(model, F, acc)``: the acceleration of the forces ``F``;
    - ``power(model, s, F, v)``: stage ``s``'s power ``F · v``, for the work ledger;
    - ``copy(y, z)``: ``y = z``; and on a position and a velocity together,
      ``kick(x, v, s, y, z)``: ``x, v = x + s y, v + s z``, and
      ``scale(x, v, s, y, z)``: ``x, v = s y, s z``.

    The step ``step(a, c, b, denominator, fsal, t, h, x, v, F, kx, kv, xs, vs,
    model)`` takes the state ``x, v (n, d)`` and the forces ``F`` at its start
    and leaves the end state there, and in ``F`` the forces of the last stage
    (with ``fsal``, those at the end state); ``a`` holds row ``i``'s ``a_i0 ..
    a_i,i-1`` (past them ignored), ``kx, kv (S, n, d)`` receive the stages'
    derivatives, ``xs, vs (n, d)`` are room for a stage state. A stage's state is
    ``y + Σ (h a_ij) k_j`` and the solution ``y + (h / denominator) Σ b_j k_j``,
    each sum one term at a time in order, zero coefficients skipped. Returns
    (evaluations, met).
    """

    def step(a, c, b, denominator, fsal, t, h, x, v, F, kx, kv, xs, vs, model):  # type: ignore[no-untyped-def]
        S = len(c)
        evals, met = 0, False
        copy(kx[0], v)
        accel(model, F, kv[0])
        power(model, 0, F, v)
        for s in range(1, S):
            row = a[s]
            copy(xs, x)
            copy(vs, v)
            for j in range(s):
                if row[j] != 0.0:
                    kick(xs, vs, h * row[j], kx[j], kv[j])
            met |= evaluate(model, t + c[s] * h, xs, vs, F)
            evals += 1
            copy(kx[s], vs)
            accel(model, F, kv[s])
            if not (fsal and s == S - 1):  # (the solution's power is not used)
                power(model, s, F, vs)
        if fsal:  # the last stage is the solution
            copy(x, xs)
            copy(v, vs)
            return evals, met
        started = False
        for j in range(S):  # Σ b_j k_j into xs, vs
            w = b[j]
            if w == 0.0:
                continue
            if started:
                kick(xs, vs, w, kx[j], kv[j])
            else:
                scale(xs, vs, w, kx[j], kv[j])
                started = True
        if started:
            kick(x, v, h / denominator, xs, vs)
        return evals, met

    return step


class _NumpyModel:
    """The numpy stepper's model: the dynamics, and each stage's power."""

    def __init__(self, dyn: Dynamics) -> None:
        self.dyn = dyn
        self.power: list[FloatArray] = []


def _evaluate(model: _NumpyModel, t: float, x: FloatArray, v: FloatArray, F: FloatArray) -> bool:
    F[...] = model.dyn.per_force(t, x, v)
    return False


def _accel(model: _NumpyModel, F: FloatArray, acc: FloatArray) -> None:
    model.dyn.accel(F, out=acc)


def _power(model: _NumpyModel, s: int, F: FloatArray, v: FloatArray) -> None:
    model.power.append(model.dyn.power(F, v))


def _copy(y: FloatArray, z: FloatArray) -> None:
    y[...] = z


def _kick(x: FloatArray, v: FloatArray, s: float, y: FloatArray, z: FloatArray) -> None:
    x += s * y
    v += s * z


def _scale(x: FloatArray, v: FloatArray, s: float, y: FloatArray, z: FloatArray) -> None:
    x[...] = s * y
    v[...] = s * z


_numpy_step = explicit_stages(_evaluate, _accel, _power, _copy, _kick, _scale)


class RungeKutta(Integrator):
    """The numpy stepper of every explicit Runge-Kutta :class:`Tableau`
    (:func:`explicit_stages` on numpy arrays)."""

    tableau: Tableau = EULER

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
        tab = self.tableau
        S = tab.stages
        model = _NumpyModel(dyn)
        x1, v1, F = x.copy(), v.copy(), F0.copy()
        kx, kv = np.empty((S, *x.shape)), np.empty((S, *x.shape))
        room = (kx, kv, np.empty_like(x), np.empty_like(x))
        _numpy_step(tab.a, tab.c, tab.b, tab.denominator, tab.fsal, t, h, x1, v1, F, *room, model)
        if tab.fsal:
            work = _sum_scaled(h, tab.a[-1], model.power)
            return StepResult(x1, v1, F, self._error(x, v, x1, v1, h, kx, kv), work)
        return StepResult(x1, v1, work=(h / tab.denominator) * _weighted(tab.b, model.power))

    @property
    def scheme(self) -> Tableau:
        return self.tableau

    def evaluations(self, velocity_dependent: bool) -> int:
        # one a stage; a first-same-as-last method's last stage is the next step's first
        return self.tableau.stages - (1 if self.tableau.fsal else 0)

    def _error(
        self,
        x: FloatArray,
        v: FloatArray,
        x1: FloatArray,
        v1: FloatArray,
        h: float,
        kx: FloatArray,
        kv: FloatArray,
    ) -> float:
        return 0.0


def _weighted(weights: tuple[float, ...], ks: list[FloatArray]) -> FloatArray:
    """``Σ w_j k_j`` over the non-zero weights, in order (a weight 1 multiplies
    nothing)."""
    acc: FloatArray | None = None
    for w, k in zip(weights, ks, strict=True):
        if w == 0.0:
            continue
        term = k if w == 1.0 else w * k
        acc = term if acc is None else acc + term
    return np.zeros_like(ks[0]) if acc is None else acc


def _sum_scaled(h: float, weights: tuple[float, ...], ks: list[FloatArray]) -> FloatArray:
    """``Σ (h w_j) k_j`` over the non-zero weights, in order."""
    acc: FloatArray | None = None
    for w, k in zip(weights, ks, strict=False):
        if w == 0.0:
            continue
        term = (h * w) * k
        acc = term if acc is None else acc + term
    return np.zeros_like(ks[0]) if acc is None else acc


class Euler(RungeKutta):
    """Explicit (forward) Euler: ``x += v h``, then ``v += a h``, both from the old state."""

    name = "euler"
    order = 1
    tableau = EULER


class RK4(RungeKutta):
    """Classical fourth-order Runge-Kutta on ``y = (x, v)``, four evaluations a step."""

    name = "rk4"
    order = 4
    tableau = RK4_TABLEAU


class RK45(RungeKutta):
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
    tableau = DOPRI5

    def __init__(self, rtol: float = 1e-6, atol: float = 1e-9) -> None:
        for label, val in (("rtol", rtol), ("atol", atol)):
            if not (np.isfinite(val) and val > 0):
                raise ValidationError(label, f"must be a positive finite number, got {val}")
        self.rtol = float(rtol)
        self.atol = float(atol)
        self.control = ErrorController(order=5)

    def _error(
        self,
        x: FloatArray,
        v: FloatArray,
        x1: FloatArray,
        v1: FloatArray,
        h: float,
        kx: FloatArray,
        kv: FloatArray,
    ) -> float:
        E = self.tableau.e or ()
        ex = sum((h * e) * kx[j] for j, e in enumerate(E) if e != 0.0)
        ev = sum((h * e) * kv[j] for j, e in enumerate(E) if e != 0.0)
        sx = self.atol + self.rtol * np.maximum(np.abs(x), np.abs(x1))
        sv = self.atol + self.rtol * np.maximum(np.abs(v), np.abs(v1))
        size = x.size + v.size
        return float(np.sqrt((np.sum((ex / sx) ** 2) + np.sum((ev / sv) ** 2)) / max(size, 1)))

    def next_step(self, h: float, error: float) -> float:
        """Step size to try next after a step of size ``h`` with scaled error ``error``."""
        return self.control.next_step(h, error)

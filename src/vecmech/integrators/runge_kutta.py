"""Runge-Kutta methods as data: a tableau per method, one numpy stepper for all.

The stepper integrates ``y = (x, v)`` with ``y' = (v, a)`` through the tableau's
stages, and carries the power ``F · v`` of each force as one more equation with
the same weights, so the work ledger is as accurate as the step. Tableaux:
``euler`` (explicit), ``rk4`` (classical) and ``rk45`` (Dormand-Prince 5(4),
adaptive, whose step-size control is :class:`~.control.ErrorController`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ValidationError
from .base import Dynamics, FloatArray, Integrator, StepResult
from .control import ErrorController

__all__ = ["DOPRI5", "EULER", "RK4", "RK4_TABLEAU", "RK45", "Euler", "RungeKutta", "Tableau"]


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


def _stage(base: FloatArray, h: float, row: tuple[float, ...], ks: list[FloatArray]) -> FloatArray:
    """``base + Σ (h a_j) k_j``, one term at a time in order."""
    out: FloatArray | None = None
    for a, k in zip(row, ks, strict=False):
        if a == 0.0:
            continue
        if out is None:
            out = base + (h * a) * k
        else:
            out += (h * a) * k
    return base.copy() if out is None else out


class RungeKutta(Integrator):
    """The numpy stepper of every explicit Runge-Kutta :class:`Tableau`."""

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
        kx: list[FloatArray] = [v]
        kv: list[FloatArray] = [dyn.accel(F0)]
        pw: list[FloatArray] = [dyn.power(F0, v)]
        F = F0
        xs, vs = x, v
        for s in range(1, tab.stages):
            xs = _stage(x, h, tab.a[s], kx)
            vs = _stage(v, h, tab.a[s], kv)
            F = dyn.per_force(t + tab.c[s] * h, xs, vs)
            kx.append(vs)
            kv.append(dyn.accel(F))
            if not (tab.fsal and s == tab.stages - 1):  # (the solution's power is not used)
                pw.append(dyn.power(F, vs))
        if tab.fsal:
            weights = tab.a[-1]
            work = _sum_scaled(h, weights, pw)
            return StepResult(xs, vs, F, self._error(x, v, xs, vs, h, kx, kv), work)
        scale = h / tab.denominator
        x1 = x + scale * _weighted(tab.b, kx)
        v1 = v + scale * _weighted(tab.b, kv)
        work = scale * _weighted(tab.b, pw)
        return StepResult(x1, v1, work=work)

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
        kx: list[FloatArray],
        kv: list[FloatArray],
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
        kx: list[FloatArray],
        kv: list[FloatArray],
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

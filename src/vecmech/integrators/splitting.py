"""Splitting (symplectic) methods as data: kick and drift coefficients, one numpy
stepper for all.

A step of size ``h`` alternates kicks ``v += b_i h a(x)`` and drifts
``x += a_i h v``: ``b_0, a_1, b_1, .., a_k, b_k``. Euler-Cromer is ``(1; 1; 0)``
(the chapter's update), velocity Verlet ``(½; 1; ½)``, and the fourth-order
method of Forest & Ruth (1990) and Yoshida (1990), three Verlet steps of
``θh, (1 - 2θ)h, θh`` with ``θ = 1 / (2 - 2^(1/3))``, is
``(θ/2; θ; (1-θ)/2; 1-2θ; (1-θ)/2; θ; θ/2)``. A kick at a zero coefficient is
skipped; the forces of a final kick are those at the end of the step and start
the next one. Where the dynamics hold constraints (:mod:`vecmech.constraints`), each
drift ends with SHAKE's projection and the step with RATTLE's.

With velocity-dependent forces a kick needs a velocity it does not know yet: the
forces are evaluated at the velocity predicted by the kick with the previous
acceleration (for Verlet ``v_half + ½ h a0``; second order), and the step's end
forces are evaluated again by the driver. (Such a step is no longer exactly
symplectic; with dissipation there is nothing to preserve.)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .base import Dynamics, FloatArray, Integrator, StepResult

__all__ = [
    "EulerCromer",
    "ForestRuth",
    "Splitting",
    "SplittingCoefficients",
    "VelocityVerlet",
    "kick_drift",
]


@dataclass(frozen=True)
class SplittingCoefficients:
    """Kick coefficients ``b_0 .. b_k`` and drift coefficients ``a_1 .. a_k``.

    Attributes
    ----------
    kicks : tuple of float, length k + 1
    drifts : tuple of float, length k
    work : {"kick", "trapezoid"}
        The work quadrature: ``"kick"``, each drift's velocity against the forces
        of the kick before it, ``Σ a_i h F_(i-1) · v_i`` (Euler-Cromer's
        ``F0 · Δx``); ``"trapezoid"``, the driver's ``Δx · (F0 + F1) / 2`` over
        the step.
    """

    kicks: tuple[float, ...]
    drifts: tuple[float, ...]
    work: Literal["kick", "trapezoid"] = "trapezoid"

    def __post_init__(self) -> None:
        if len(self.kicks) != len(self.drifts) + 1:
            raise ValueError("a splitting has one kick more than drifts")


_THETA = 1.0 / (2.0 - 2.0 ** (1.0 / 3.0))

EULER_CROMER = SplittingCoefficients(kicks=(1.0, 0.0), drifts=(1.0,), work="kick")
VERLET = SplittingCoefficients(kicks=(0.5, 0.5), drifts=(1.0,))
FOREST_RUTH = SplittingCoefficients(
    kicks=(_THETA / 2, (1 - _THETA) / 2, (1 - _THETA) / 2, _THETA / 2),
    drifts=(_THETA, 1 - 2 * _THETA, _THETA),
)


def kick_drift(evaluate: Any, accel: Any, kick: Any, drift: Any, book: Any, hold: Any) -> Any:
    """The one interpreter of :class:`SplittingCoefficients`, over an executor's
    operations: every executor's splitting step is this function's, made with its
    own six (the numpy stepper's below; the compiled whole-system executor's in
    :mod:`vecmech.kernels.bodies`, which numba compiles).

    The operations, each on the executor's ``model`` and in place:

    - ``evaluate(model, t, x, v, acc, s, F)``: the forces at ``(t, x, v + s acc)``
      (at ``v`` itself when ``s`` is 0) into ``F``; True when they cannot be
      evaluated there (two bodies met);
    - ``accel(model, F, acc)``: the acceleration of the forces ``F``;
    - ``kick(y, s, z)``: ``y = y + s z``;
    - ``drift(model, x, v, s)``: ``x = x + s v``, then back onto the constraints;
    - ``book(model, s, F, v, first)``: add (``first``: set) the ``"kick"``
      quadrature's work term ``s F · v``;
    - ``hold(model, x, v)``: the end state's velocity off the constraints.

    The step ``step(kicks, drifts, kick_work, predict, t, h, x, v, F, acc, model)``
    takes the state ``x, v (n, d)`` and the forces ``F`` at its start, and leaves
    the end state there, and in ``F`` the forces of the last kick (those at the
    end state, when the last kick is not zero and ``predict`` is False, the
    velocity being then not read); ``acc`` is room for an acceleration. ``predict``:
    the forces read the velocity, and a kick's forces are evaluated at the
    velocity the kick itself would give with the previous acceleration. Returns
    (evaluations, met).
    """

    def step(kicks, drifts, kick_work, predict, t, h, x, v, F, acc, model):  # type: ignore[no-untyped-def]
        evals, met = 0, False
        accel(model, F, acc)
        elapsed = 0.0
        for i in range(len(drifts)):
            a, b = drifts[i], kicks[i]
            if i > 0 and b != 0.0:  # the forces where this kick acts
                met |= evaluate(model, t + elapsed * h, x, v, acc, b * h if predict else 0.0, F)
                evals += 1
                accel(model, F, acc)
            if b != 0.0:
                kick(v, b * h, acc)
            drift(model, x, v, a * h)
            elapsed += a
            if kick_work:
                book(model, a * h, F, v, i == 0)
        b = kicks[len(kicks) - 1]
        if b != 0.0:
            met |= evaluate(model, t + h, x, v, acc, b * h if predict else 0.0, F)
            evals += 1
            accel(model, F, acc)
            kick(v, b * h, acc)
        hold(model, x, v)
        return evals, met

    return step


class _NumpyModel:
    """The numpy stepper's model: the dynamics, and the kick quadrature's work."""

    def __init__(self, dyn: Dynamics) -> None:
        self.dyn = dyn
        self.work: FloatArray | None = None


def _evaluate(model: _NumpyModel, t: float, x: FloatArray, v: FloatArray,
              acc: FloatArray, s: float, F: FloatArray) -> bool:  # fmt: skip
    F[...] = model.dyn.per_force(t, x, v + s * acc if s != 0.0 else v)
    return False


def _accel(model: _NumpyModel, F: FloatArray, acc: FloatArray) -> None:
    model.dyn.accel(F, out=acc)


def _kick(y: FloatArray, s: float, z: FloatArray) -> None:
    y += s * z


def _drift(model: _NumpyModel, x: FloatArray, v: FloatArray, s: float) -> None:
    held = model.dyn.constraints
    if held is None:
        x += s * v
        return
    x1, v[...] = held.shake(x, x + s * v, v, s)  # SHAKE: back onto the constraints
    x[...] = x1


def _book(model: _NumpyModel, s: float, F: FloatArray, v: FloatArray, first: bool) -> None:
    w = s * model.dyn.power(F, v)
    model.work = w if first or model.work is None else model.work + w


def _hold(model: _NumpyModel, x: FloatArray, v: FloatArray) -> None:
    held = model.dyn.constraints
    if held is not None:  # RATTLE: no motion along the constraints
        v[...] = held.rattle(x, v)


_numpy_step = kick_drift(_evaluate, _accel, _kick, _drift, _book, _hold)


class Splitting(Integrator):
    """The numpy stepper of every kick-drift :class:`SplittingCoefficients`
    (:func:`kick_drift` on numpy arrays)."""

    symplectic = True
    coefficients: SplittingCoefficients = VERLET

    @property
    def scheme(self) -> SplittingCoefficients:
        return self.coefficients

    def evaluations(self, velocity_dependent: bool) -> int:
        # a kick after the first needs the forces where it acts; with a last kick of
        # zero the driver evaluates the end forces, and with velocity-dependent forces
        # it evaluates them again at the end velocity
        kicks = self.coefficients.kicks
        n = sum(1 for b in kicks[1:] if b != 0.0)
        if kicks[-1] == 0.0:
            return n + 1
        return n + (1 if velocity_dependent else 0)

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
        co = self.coefficients
        model = _NumpyModel(dyn)
        x, v, F = x.copy(), v.copy(), F0.copy()
        veldep = dyn.velocity_dependent
        _numpy_step(co.kicks, co.drifts, co.work == "kick", veldep, t, h, x, v, F,
                    np.empty_like(x), model)  # fmt: skip
        end = co.kicks[-1] != 0.0 and not veldep  # (exact at the end only if they do not read v)
        return StepResult(x, v, F if end else None, work=model.work)


class EulerCromer(Splitting):
    """Semi-implicit (symplectic) Euler: ``v += a h``, then ``x += v_new h``.

    This is the chapter's update; first order, but it keeps the energy error of
    a conservative system bounded instead of growing.
    """

    name = "euler-cromer"
    order = 1
    coefficients = EULER_CROMER


class VelocityVerlet(Splitting):
    """Velocity Verlet (kick-drift-kick), second order, symplectic, one evaluation a
    step (two with velocity-dependent forces)."""

    name = "verlet"
    order = 2
    coefficients = VERLET


class ForestRuth(Splitting):
    """The fourth-order symplectic method of Forest & Ruth (Physica D 43, 105, 1990)
    and Yoshida (Phys. Lett. A 150, 262, 1990): three evaluations a step."""

    name = "forest-ruth"
    order = 4
    coefficients = FOREST_RUTH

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
from typing import Literal

from .base import Dynamics, FloatArray, Integrator, StepResult

__all__ = ["EulerCromer", "ForestRuth", "Splitting", "SplittingCoefficients", "VelocityVerlet"]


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


class Splitting(Integrator):
    """The numpy stepper of every kick-drift :class:`SplittingCoefficients`."""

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
        veldep = dyn.velocity_dependent
        held = dyn.constraints
        F, acc = F0, dyn.accel(F0)
        work: FloatArray | None = None
        elapsed = 0.0
        for i, a in enumerate(co.drifts):
            b = co.kicks[i]
            if i > 0 and b != 0.0:  # the forces where this kick acts
                vk = v + (b * h) * acc if veldep else v
                F = dyn.per_force(t + elapsed * h, x, vk)
                acc = dyn.accel(F)
            if b != 0.0:
                v = v + (b * h) * acc
            x1 = x + (a * h) * v
            if held is not None:  # SHAKE: back onto the constraints
                x1, v = held.shake(x, x1, v, a * h)
            x = x1
            elapsed += a
            if co.work == "kick":
                w = (a * h) * dyn.power(F, v)
                work = w if work is None else work + w
        b = co.kicks[-1]
        F1: FloatArray | None = None
        if b != 0.0:
            end = dyn.per_force(t + h, x, v + (b * h) * acc if veldep else v)
            v = v + (b * h) * dyn.accel(end)
            F1 = None if veldep else end  # (exact at the end only if they do not read v)
        if held is not None:  # RATTLE: no motion along the constraints
            v = held.rattle(x, v)
        return StepResult(x, v, F1, work=work)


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

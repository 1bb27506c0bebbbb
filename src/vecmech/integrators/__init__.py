"""Time-stepping methods, separate from forces and from event handling, and their
registry (name -> class).

Each method is data interpreted by one stepper: Runge-Kutta tableaux
(:mod:`.runge_kutta`: ``euler``, ``rk4``, ``rk45``) and kick-drift splittings
(:mod:`.splitting`: ``euler-cromer``, ``verlet``, ``forest-ruth``) and the
Gauss-Radau predictor-corrector (:mod:`.gauss_radau`: ``ias15``); step-size
control is :mod:`.control` (IAS15's own rule is in its module). Names:
``euler`` (explicit), ``euler-cromer``
(semi-implicit Euler: new velocity first, then position with it; the chapter's
update), ``verlet`` (velocity Verlet, kick-drift-kick), ``forest-ruth``
(fourth-order symplectic), ``rk4`` (classical Runge-Kutta) and ``rk45``
(Dormand-Prince 5(4), adaptive, error per step controlled by ``rtol``/``atol``)
and ``ias15`` (15th order, adaptive, its error per step near machine precision:
for long orbits and close encounters).
"""

from __future__ import annotations

from ..errors import ValidationError
from .base import DenseOutput, Dynamics, Integrator, StepResult
from .control import ErrorController
from .gauss_radau import IAS15, RadauControl, RadauScheme
from .runge_kutta import RK4, RK45, Euler, RungeKutta, Tableau
from .splitting import EulerCromer, ForestRuth, Splitting, SplittingCoefficients, VelocityVerlet

__all__ = [
    "IAS15",
    "RK4",
    "RK45",
    "DenseOutput",
    "Dynamics",
    "ErrorController",
    "Euler",
    "EulerCromer",
    "ForestRuth",
    "Integrator",
    "RadauControl",
    "RadauScheme",
    "RungeKutta",
    "Splitting",
    "SplittingCoefficients",
    "StepResult",
    "Tableau",
    "VelocityVerlet",
    "get_integrator",
    "integrator_names",
]

_REGISTRY: dict[str, type[Integrator]] = {
    cls.name: cls for cls in (Euler, EulerCromer, VelocityVerlet, ForestRuth, RK4, RK45, IAS15)
}


def integrator_names() -> list[str]:
    """Names accepted by :func:`get_integrator`."""
    return list(_REGISTRY)


def get_integrator(
    method: str | Integrator, *, rtol: float = 1e-6, atol: float = 1e-9, epsilon: float = 1e-9
) -> Integrator:
    """Look an integrator up by name (``rtol``/``atol`` apply to ``rk45``,
    ``epsilon`` to ``ias15``)."""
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
    if cls is IAS15:
        return IAS15(epsilon=epsilon)
    return cls()

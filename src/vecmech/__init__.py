"""vecmech: vector mechanics of point masses.

Forces as vectors and their superposition, work, power and torque, and the
simulation of point masses with honest integrators, exact event and contact
times, and a per-force work and energy ledger.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .boundaries import Box
    from .collisions import Collisions
    from .constraints import Pulley, Rod, String, Surface
    from .engine import Problem, Run, simulate
    from .errors import SimulationError, ValidationError
    from .events import Plane
    from .forces import (
        Constant,
        Coulomb,
        Custom,
        Force,
        ForceSet,
        LinearDrag,
        Lorentz,
        NewtonianGravity,
        QuadraticDrag,
        Spring,
        UniformGravity,
        constant,
        coulomb,
        custom,
        linear_drag,
        lorentz,
        newtonian_gravity,
        quadratic_drag,
        spring,
        uniform_gravity,
    )
    from .integrators import IAS15, get_integrator, integrator_names
    from .result import Collision, Contact, Event, Result
    from .system import ParticleView, System
    from .vectors import (
        acceleration,
        angle,
        component,
        kinetic_energy,
        magnitude,
        momentum,
        net_force,
        path_work,
        power,
        projection,
        torque,
        unit,
        work,
    )

# The public names, imported on first use (PEP 562): `import vecmech` and a plain
# `vecmech` command cost only what they use (numba alone takes 0.3 s to import).
_LAZY = {
    "Box": "boundaries",
    "Collisions": "collisions",
    "Pulley": "constraints",
    "Rod": "constraints",
    "String": "constraints",
    "Surface": "constraints",
    "SimulationError": "errors",
    "ValidationError": "errors",
    "Plane": "events",
    "Constant": "forces",
    "Coulomb": "forces",
    "coulomb": "forces",
    "lorentz": "forces",
    "Custom": "forces",
    "Force": "forces",
    "ForceSet": "forces",
    "LinearDrag": "forces",
    "Lorentz": "forces",
    "NewtonianGravity": "forces",
    "QuadraticDrag": "forces",
    "Spring": "forces",
    "UniformGravity": "forces",
    "constant": "forces",
    "custom": "forces",
    "linear_drag": "forces",
    "newtonian_gravity": "forces",
    "quadratic_drag": "forces",
    "spring": "forces",
    "uniform_gravity": "forces",
    "IAS15": "integrators",
    "get_integrator": "integrators",
    "integrator_names": "integrators",
    "Collision": "result",
    "Contact": "result",
    "Event": "result",
    "Result": "result",
    "Problem": "engine",
    "Run": "engine",
    "simulate": "engine",
    "ParticleView": "system",
    "System": "system",
    "acceleration": "vectors",
    "angle": "vectors",
    "component": "vectors",
    "kinetic_energy": "vectors",
    "magnitude": "vectors",
    "momentum": "vectors",
    "net_force": "vectors",
    "path_work": "vectors",
    "power": "vectors",
    "projection": "vectors",
    "torque": "vectors",
    "unit": "vectors",
    "work": "vectors",
}

__version__ = "0.2.0"

__all__ = [
    "IAS15",
    "Box",
    "Collision",
    "Collisions",
    "Constant",
    "Contact",
    "Coulomb",
    "Custom",
    "Event",
    "Force",
    "ForceSet",
    "LinearDrag",
    "Lorentz",
    "NewtonianGravity",
    "ParticleView",
    "Plane",
    "Problem",
    "Pulley",
    "QuadraticDrag",
    "Result",
    "Rod",
    "Run",
    "SimulationError",
    "Spring",
    "String",
    "Surface",
    "System",
    "UniformGravity",
    "ValidationError",
    "__version__",
    "acceleration",
    "angle",
    "component",
    "constant",
    "coulomb",
    "custom",
    "get_integrator",
    "integrator_names",
    "kinetic_energy",
    "linear_drag",
    "lorentz",
    "magnitude",
    "momentum",
    "net_force",
    "newtonian_gravity",
    "path_work",
    "power",
    "projection",
    "quadratic_drag",
    "simulate",
    "spring",
    "torque",
    "uniform_gravity",
    "unit",
    "work",
]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        try:  # a submodule, such as vecmech.kernels
            return importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError:
            raise AttributeError(f"module 'vecmech' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))

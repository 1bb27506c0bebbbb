"""vecmech: vector mechanics of point masses.

Forces as vectors and their superposition, work, power and torque, and the
simulation of point masses with honest integrators, exact event and contact
times, and a per-force work and energy ledger.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .boundaries import Box as Box
    from .collisions import Collisions as Collisions
    from .constraints import Pulley as Pulley
    from .constraints import Rod as Rod
    from .constraints import String as String
    from .constraints import Surface as Surface
    from .engine import Problem as Problem
    from .engine import Run as Run
    from .engine import simulate as simulate
    from .errors import SimulationError as SimulationError
    from .errors import ValidationError as ValidationError
    from .events import Plane as Plane
    from .forces import Constant as Constant
    from .forces import Coulomb as Coulomb
    from .forces import Custom as Custom
    from .forces import Force as Force
    from .forces import ForceSet as ForceSet
    from .forces import LinearDrag as LinearDrag
    from .forces import Lorentz as Lorentz
    from .forces import NewtonianGravity as NewtonianGravity
    from .forces import QuadraticDrag as QuadraticDrag
    from .forces import Spring as Spring
    from .forces import UniformGravity as UniformGravity
    from .forces import constant as constant
    from .forces import coulomb as coulomb
    from .forces import custom as custom
    from .forces import linear_drag as linear_drag
    from .forces import lorentz as lorentz
    from .forces import newtonian_gravity as newtonian_gravity
    from .forces import quadratic_drag as quadratic_drag
    from .forces import spring as spring
    from .forces import uniform_gravity as uniform_gravity
    from .integrators import IAS15 as IAS15
    from .integrators import get_integrator as get_integrator
    from .integrators import integrator_names as integrator_names
    from .result import Collision as Collision
    from .result import Contact as Contact
    from .result import Event as Event
    from .result import Result as Result
    from .system import ParticleView as ParticleView
    from .system import System as System
    from .vectors import acceleration as acceleration
    from .vectors import angle as angle
    from .vectors import component as component
    from .vectors import kinetic_energy as kinetic_energy
    from .vectors import magnitude as magnitude
    from .vectors import momentum as momentum
    from .vectors import net_force as net_force
    from .vectors import path_work as path_work
    from .vectors import power as power
    from .vectors import projection as projection
    from .vectors import torque as torque
    from .vectors import unit as unit
    from .vectors import work as work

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

# The one export list: the lazy names and the version. (The imports above name
# them again for type checkers, which cannot read a mapping; a test holds the two
# equal.)
__all__ = sorted([*_LAZY, "__version__"])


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

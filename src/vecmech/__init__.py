"""vecmech: vector mechanics of point masses.

Forces as vectors and their superposition, work, power and torque, and the
simulation of point masses with honest integrators, exact event and contact
times, and a per-force work and energy ledger.
"""

from __future__ import annotations

from .boundaries import Box
from .errors import SimulationError, ValidationError
from .events import Plane
from .forces import (
    Constant,
    Custom,
    Force,
    ForceSet,
    LinearDrag,
    NewtonianGravity,
    QuadraticDrag,
    Spring,
    UniformGravity,
    constant,
    custom,
    linear_drag,
    newtonian_gravity,
    quadratic_drag,
    spring,
    uniform_gravity,
)
from .integrators import get_integrator, integrator_names
from .result import Contact, Event, Result
from .run import simulate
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

__version__ = "0.1.0"

__all__ = [
    "Box",
    "Constant",
    "Contact",
    "Custom",
    "Event",
    "Force",
    "ForceSet",
    "LinearDrag",
    "NewtonianGravity",
    "ParticleView",
    "Plane",
    "QuadraticDrag",
    "Result",
    "SimulationError",
    "Spring",
    "System",
    "UniformGravity",
    "ValidationError",
    "__version__",
    "acceleration",
    "angle",
    "component",
    "constant",
    "custom",
    "get_integrator",
    "integrator_names",
    "kinetic_energy",
    "linear_drag",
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

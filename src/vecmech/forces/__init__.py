"""Forces, one module per family, and their registry (scenario ``kind`` -> class).

A new built-in force is one module that defines its class (its law, parameters,
potential if any, scenario keys and ``from_spec``) and one entry in
:data:`KINDS`; the scenario schema, the compiled executors' dispatch and the
sweeps read the registry.
"""

from __future__ import annotations

from .base import FieldForce, Force, ForceSet, Key, SpecReader
from .coulomb import Coulomb
from .custom import Custom
from .drag import LinearDrag, QuadraticDrag
from .fields import Constant, UniformGravity
from .gravity import NewtonianGravity
from .lorentz import Lorentz
from .springs import Spring

__all__ = [
    "KINDS",
    "Constant",
    "Coulomb",
    "Custom",
    "FieldForce",
    "Force",
    "ForceSet",
    "Key",
    "LinearDrag",
    "Lorentz",
    "NewtonianGravity",
    "QuadraticDrag",
    "SpecReader",
    "Spring",
    "UniformGravity",
    "constant",
    "coulomb",
    "custom",
    "field_code",
    "linear_drag",
    "lorentz",
    "newtonian_gravity",
    "quadratic_drag",
    "spring",
    "uniform_gravity",
]

#: Every built-in force by its scenario ``kind``.
KINDS: dict[str, type[Force]] = {
    cls.kind: cls
    for cls in (
        UniformGravity,
        Constant,
        LinearDrag,
        QuadraticDrag,
        Spring,
        NewtonianGravity,
        Lorentz,
        Coulomb,
    )
}

#: The field forces' laws by the small integer the compiled executors dispatch on
#: (0: no force).
FIELD_LAWS: dict[int, type[FieldForce]] = {
    code: cls
    for code, cls in enumerate((c for c in KINDS.values() if issubclass(c, FieldForce)), start=1)
}


def field_code(force: Force) -> int:
    """The compiled executors' code of a built-in field force; 0 for any other force."""
    for code, cls in FIELD_LAWS.items():
        if type(force) is cls:
            return code
    return 0


# Lower-case constructors, matching the scenario file's ``kind`` names.
uniform_gravity = UniformGravity
constant = Constant
linear_drag = LinearDrag
quadratic_drag = QuadraticDrag
spring = Spring
newtonian_gravity = NewtonianGravity
coulomb = Coulomb
lorentz = Lorentz
custom = Custom

"""The on-disk cache's freshness: a stamp of the definitions compiled into the kernels.

numba checks a cached kernel against its own source file only, but the lanes
compile definitions from elsewhere: the field laws (:mod:`vecmech.forces`,
through :mod:`.laws`) and the methods' schemes (:mod:`vecmech.integrators`,
through :mod:`.steppers`); and the whole-system loop of :mod:`.bodies` calls the
gravity kernels and a contact rule. :func:`drop_stale_cache` deletes a kernel's
cache built from other definitions than today's, before it is loaded (through
:mod:`vecmech.compiled.numba_cache`, whose :data:`BARE` is how the kernels' inner
functions are compiled). (Imports no numba.)
"""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Any

from ..compiled.numba_cache import BARE, drop_stale, files_stamp
from ..forces import FIELD_LAWS
from ..integrators import SplittingCoefficients, Tableau, get_integrator, integrator_names

__all__ = ["BARE", "definitions_stamp", "drop_stale_cache"]

#: The kernel modules whose code or constants the lanes compile in (numba's cache of the lanes does
#: not see them change either).
_INLINED = (
    "__init__.py",
    "laws.py",
    "steppers.py",
    "walls.py",
    "../compiled/roots.py",
    "../roots.py",
    "../boundaries.py",
)


def definitions_stamp(modules: tuple[str, ...] = _INLINED) -> str:
    """A digest of every field law's code and source, of every method's name, code
    and scheme (the methods given as a tableau or a splitting, which a stepper
    compiles), and of the kernel ``modules`` that compile them (paths from this
    folder): what the compiled kernels that dispatch on those codes were built
    from."""
    parts = []
    for code, cls in sorted(FIELD_LAWS.items()):
        parts.append(f"{code}:{cls.__qualname__}:{cls.reads_velocity}\n")
        parts.append(inspect.getsource(cls.law))
    for code, name in enumerate(integrator_names()):
        scheme = get_integrator(name).scheme
        if isinstance(scheme, (Tableau, SplittingCoefficients)):  # (what a stepper compiles)
            parts.append(f"{code}:{name}:{scheme!r}\n")
    return files_stamp(Path(__file__).parent, modules, "".join(parts))


def drop_stale_cache(*dispatchers: Any, modules: tuple[str, ...] = _INLINED) -> None:
    """Delete the on-disk cache of the modules of ``dispatchers`` (numba
    ``@njit(cache=True)`` functions) when it was built from other definitions
    than today's (:func:`definitions_stamp` of the ``modules`` compiled into them:
    see :func:`vecmech.compiled.numba_cache.drop_stale`), so that an edited law,
    method or callee does not run in its old compiled form."""
    drop_stale(definitions_stamp(modules), *dispatchers)

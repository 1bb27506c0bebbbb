"""The on-disk cache's freshness: a stamp of the definitions compiled into the kernels.

numba checks a cached kernel against its own source file only, but the lanes
compile definitions from elsewhere: the field laws (:mod:`vecmech.forces`,
through :mod:`.laws`) and the methods' schemes (:mod:`vecmech.integrators`,
through :mod:`.steppers`); and the whole-system loop of :mod:`.bodies` calls the
gravity kernels and a contact rule. :func:`drop_stale_cache` deletes a kernel's
cache built from other definitions than today's, before it is loaded; :data:`BARE`
is how their inner functions are compiled. (Imports no numba.)
"""

from __future__ import annotations

import hashlib
import inspect
from pathlib import Path
from typing import Any

from ..forces import FIELD_LAWS
from ..integrators import SplittingCoefficients, Tableau, get_integrator, integrator_names

__all__ = ["BARE", "definitions_stamp", "drop_stale_cache"]

#: How the kernels' inner functions that allocate nothing are compiled: cached, and
#: without numba's reference counting (``_nrt=False``), which otherwise makes an
#: atomic add and subtract for every array view they take or pass on (measured:
#: most of a gas kernel's call, a fifth of an IAS15 step's).
BARE: dict[str, Any] = {"cache": True, "error_model": "numpy", "_nrt": False}

#: The kernel modules whose code or constants the lanes compile in (numba's cache of the lanes does
#: not see them change either).
_INLINED = (
    "__init__.py",
    "laws.py",
    "steppers.py",
    "roots.py",
    "walls.py",
    "../roots.py",
    "../boundaries.py",
)


def definitions_stamp(modules: tuple[str, ...] = _INLINED) -> str:
    """A digest of every field law's code and source, of every method's name, code
    and scheme (the methods given as a tableau or a splitting, which a stepper
    compiles), and of the kernel ``modules`` that compile them (paths from this
    folder): what the compiled kernels that dispatch on those codes were built
    from."""
    h = hashlib.sha256()
    for code, cls in sorted(FIELD_LAWS.items()):
        h.update(f"{code}:{cls.__qualname__}:{cls.reads_velocity}\n".encode())
        h.update(inspect.getsource(cls.law).encode())
    for code, name in enumerate(integrator_names()):
        scheme = get_integrator(name).scheme
        if isinstance(scheme, (Tableau, SplittingCoefficients)):  # (what a stepper compiles)
            h.update(f"{code}:{name}:{scheme!r}\n".encode())
    for module in modules:
        h.update((Path(__file__).parent / module).read_bytes())
    return h.hexdigest()


def drop_stale_cache(*dispatchers: Any, modules: tuple[str, ...] = _INLINED) -> None:
    """Delete the on-disk cache of the modules of ``dispatchers`` (numba
    ``@njit(cache=True)`` functions; every cached function of their module, whose
    callees are compiled into them) when it was built from other definitions than
    today's (a stamp file beside the cache says which: :func:`definitions_stamp`
    of the ``modules`` compiled into them), so that an edited law, method or
    callee does not run in its old compiled form."""
    stamp = definitions_stamp(modules)
    for disp in dispatchers:
        cache = getattr(disp, "_cache", None)
        path = getattr(cache, "_cache_path", None)
        if path is None:
            continue
        module = disp.py_func.__module__.rsplit(".", 1)[-1]
        mark = Path(path) / f"{module}.stamp"
        try:
            if mark.exists() and mark.read_text() == stamp:
                continue
            for old in Path(path).glob(f"{module}.*-*.nb[ic]"):
                old.unlink(missing_ok=True)
            mark.write_text(stamp)
        except OSError:  # a read-only cache: numba then compiles in memory
            continue

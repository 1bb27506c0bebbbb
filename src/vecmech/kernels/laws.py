"""A field force's law reached in compiled code by its code, a compile-time constant.

``field_force(K, P, vx, vy, vz)`` is the law of the force whose code (see
:data:`vecmech.forces.FIELD_LAWS`) is the literal integer ``K``, and
``field_reads_velocity(K)`` whether that law reads the velocity. Both are
:func:`numba.extending.overload` s: the kind is resolved while the caller is
typed, and the law's own function, compiled here with ``@njit(inline="always")``,
is inlined there, so
the compiled code is straight-line per force and the callers keep their disk
cache (runtime closures would defeat it; ``generated_jit`` is deprecated).

A kernel cached on disk is not recompiled when only a law's module changes
(numba checks the kernel's own source file): :mod:`.cache` drops such a cache.
"""

from __future__ import annotations

from typing import Any

from numba import njit, types
from numba.core import errors
from numba.extending import overload

from ..forces import FIELD_LAWS

__all__ = ["field_force", "field_reads_velocity"]


def field_force(K: int, P: Any, vx: float, vy: float, vz: float) -> tuple[float, float, float]:
    """The force ``(fx, fy, fz)`` of the field law of code ``K`` (compiled code only)."""
    raise NotImplementedError("field_force is reached from compiled code only")


def field_reads_velocity(K: int) -> bool:
    """Whether the field law of code ``K`` reads the velocity (compiled code only)."""
    raise NotImplementedError("field_reads_velocity is reached from compiled code only")


def literal_code(K: Any) -> int:
    """The value of a literal integer type (a force code), while a caller is typed."""
    if not isinstance(K, types.IntegerLiteral):
        raise errors.RequireLiteralValue("the force code must be a compile-time constant")
    return int(K.literal_value)


# (the typing functions carry no annotations: numba compares their parameters with
# the implementations')
@overload(field_force, inline="always")
def _field_force(K, P, vx, vy, vz):  # type: ignore[no-untyped-def]
    code = literal_code(K)
    if code == 0:

        def none(K, P, vx, vy, vz):  # type: ignore[no-untyped-def]
            return 0.0, 0.0, 0.0

        return none
    law = njit(inline="always", error_model="numpy")(FIELD_LAWS[code].law)

    def impl(K, P, vx, vy, vz):  # type: ignore[no-untyped-def]
        return law(P, vx, vy, vz)

    return impl


@overload(field_reads_velocity, inline="always")
def _field_reads_velocity(K):  # type: ignore[no-untyped-def]
    code = literal_code(K)
    flag = code != 0 and FIELD_LAWS[code].reads_velocity

    def impl(K):  # type: ignore[no-untyped-def]
        return flag

    return impl

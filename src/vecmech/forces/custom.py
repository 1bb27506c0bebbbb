"""User-defined forces from Python callables (the Python API only)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..errors import SimulationError, ValidationError
from ..units import show
from .base import FloatArray, Force, ForceFn, PotentialFn

__all__ = ["Custom"]


class Custom(Force):
    """A user-defined force ``fn(t, x, v, m) -> (n, d)`` (Python API only).

    ``x``, ``v`` and ``m`` are the arrays of the particles the force acts on.

    Parameters
    ----------
    fn : callable
        ``fn(t, x (k, d), v (k, d), m (k,)) -> (k, d)``.
    potential : callable, optional
        ``potential(x (k, d), m (k,)) -> float``; makes the force conservative.
    velocity_dependent : bool
        Whether ``fn`` reads ``v`` (velocity Verlet then re-evaluates after the
        drift); default True, the safe choice.
    per_particle : bool
        Whether row ``i`` of ``fn``'s result depends on row ``i`` of ``x``, ``v``
        and ``m`` alone (no interaction, nothing indexed by position in the
        arrays); default False. Then ``fn`` may also be called with the rows of a
        few particles, and the driver advances a particle by itself to locate its
        event, where it otherwise re-steps the whole system: a fan of ``n``
        particles that each stop at an event then costs O(n) per step instead of
        O(n) per event.
    """

    kind = "custom"

    def __init__(
        self,
        fn: ForceFn,
        name: str | None = None,
        particles: Sequence[str] | None = None,
        *,
        potential: PotentialFn | None = None,
        velocity_dependent: bool = True,
        per_particle: bool = False,
    ) -> None:
        if not callable(fn):
            raise ValidationError("fn", "must be callable as fn(t, x, v, m)")
        if not isinstance(per_particle, bool):
            raise ValidationError("per_particle", f"must be True or False, got {per_particle!r}")
        super().__init__(name or getattr(fn, "__name__", "custom"), particles)
        self.fn = fn
        self.potential_fn = potential
        self.conservative = potential is not None
        self.velocity_dependent = velocity_dependent
        self.per_particle = per_particle

    def _evaluate(self, t: float, x: FloatArray, v: FloatArray, m: FloatArray) -> FloatArray:
        try:
            raw = np.asarray(self.fn(t, x, v, m))
        except Exception as exc:  # the user's code: say where, keep the cause
            raise SimulationError(
                f"custom force {self.name!r} raised {type(exc).__name__}: {show(str(exc))}",
                t=t,
                step=-1,
            ) from exc
        if raw.dtype.kind not in "biuf":
            raise SimulationError(
                f"custom force {self.name!r} returned {raw.dtype} values; it must return real "
                "numbers",
                t=t,
                step=-1,
            )
        out = raw.astype(np.float64, copy=False)
        if out.shape != x.shape:
            raise SimulationError(
                f"custom force {self.name!r} returned shape {out.shape}, expected {x.shape}",
                t=t,
                step=-1,
            )
        return out

    def _potential(self, x: FloatArray, m: FloatArray) -> float:
        if self.potential_fn is None:
            return 0.0
        try:
            return float(self.potential_fn(x, m))
        except Exception as exc:  # the user's code, or a value that is not a number
            raise SimulationError(
                f"custom potential of {self.name!r} raised {type(exc).__name__}: {show(str(exc))}",
                t=float("nan"),
                step=-1,
            ) from exc

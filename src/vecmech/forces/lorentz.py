"""The Lorentz force of uniform electric and magnetic fields on charged particles,
``F = q (E + v × B)``: the cross product made physical."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ValidationError
from ..system import System, as_floats, check_vector, components
from .base import FieldForce, FloatArray, Key, SpecReader, padded

__all__ = ["Lorentz"]


def lorentz_law(P: Any, vx: Any, vy: Any, vz: Any) -> tuple[Any, Any, Any]:
    """``q (E + v × B)``: ``P = (q, Ex, Ey, Ez, Bx, By, Bz)``."""
    q = P[0]
    return (
        q * (P[1] + (vy * P[6] - vz * P[5])),
        q * (P[2] + (vz * P[4] - vx * P[6])),
        q * (P[3] + (vx * P[5] - vy * P[4])),
    )


class Lorentz(FieldForce):
    """Uniform electric and magnetic fields acting on each particle's charge,
    ``F = q (E + v × B)``.

    The magnetic part is perpendicular to the velocity and does no work; the
    force's work (the electric part's) is integrated in the ledger.

    Parameters
    ----------
    E : array_like, shape (d,), optional
        Electric field (V/m); default zero.
    B : array_like, optional
        Magnetic field (T); default zero. Shape ``(3,)`` in 3-D; in 2-D one number,
        the component perpendicular to the plane (``B_z``), which keeps the motion
        in the plane; a 1-D system has no magnetic force.
    """

    kind = "lorentz"
    law = lorentz_law
    keys: ClassVar[dict[str, Key]] = {
        "E": Key("electric_field", vector=True, doc="the electric field (default none)"),
        "B": Key(
            "magnetic_field", vector=True, doc="the magnetic field: 3 components in 3-D, 1 in 2-D"
        ),
    }

    @classmethod
    def from_spec(cls, spec: SpecReader, name: str | None, particles: list[str] | None) -> Lorentz:
        B = spec.get("B")
        if B is not None:
            B = components(B, 3 if spec.d == 3 else 1, f"{spec.field}.B")
        return cls(spec.vector("E"), B, name, particles)

    def __init__(
        self,
        E: ArrayLike | None = None,
        B: ArrayLike | None = None,
        name: str | None = None,
        particles: Sequence[str] | None = None,
    ) -> None:
        super().__init__(name, particles)
        self._E_in = None if E is None else as_floats(E, "E")
        self._B_in = None if B is None else as_floats(B, "B")
        self.E: FloatArray = np.zeros(0)
        self.B: FloatArray = np.zeros(3)
        self._q: FloatArray = np.zeros(0)

    def _check(self, system: System, field: str) -> None:
        d = system.d
        self.E = np.zeros(d) if self._E_in is None else check_vector(self._E_in, d, f"{field}.E")
        self.B = np.zeros(3)
        if self._B_in is not None:
            B = np.atleast_1d(self._B_in)
            if d == 3:
                self.B = check_vector(B, 3, f"{field}.B")
            elif B.shape == (1,) and d == 2:
                self.B[2] = check_vector(B, 1, f"{field}.B")[0]
            elif np.any(B != 0):
                want = "one number, B_z" if d == 2 else "absent: a 1-D system has no magnetic force"
                raise ValidationError(f"{field}.B", f"in {d}-D must be {want}, got {B.tolist()}")
        self.velocity_dependent = bool(np.any(self.B != 0))
        self._q = system.q.copy()

    def params(self) -> tuple[float, float, float, float, float, float]:
        return (*padded(self.E), float(self.B[0]), float(self.B[1]), float(self.B[2]))

    def coefficients(self, rows: slice | NDArray[np.intp]) -> float | FloatArray:
        return self._q[rows]

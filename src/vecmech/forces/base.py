"""The force protocol: :class:`Force`, :class:`FieldForce` and :class:`ForceSet`.

A force is bound to a :class:`~vecmech.system.System` once (names resolved to
indices), then evaluated as ``force(t, x, v, m) -> (n, d)`` on whole arrays.
Conservative forces also give their potential energy ``potential(x, m)``; the
others (a constant wind, drag, custom callables without a potential) show up
in the work ledger instead. :class:`ForceSet` superposes them and keeps each
force's contribution separate, for the ledger.

Each built-in force lives in a module of its own and declares there, once, its
law, its parameters, its scenario keys (:class:`Key`) and how a scenario table
builds it (``from_spec``). A :class:`FieldForce` (a law of the particle's own
velocity) writes its law as one component-wise function: the numpy executor
calls it on whole columns, and the compiled executors compile the same function
and call it per lane (see :mod:`vecmech.kernels.laws`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ValidationError
from ..system import System, components, first_repeat

__all__ = ["FieldForce", "Force", "ForceSet", "Key", "SpecReader"]

FloatArray = NDArray[np.float64]
ForceFn = Callable[[float, FloatArray, FloatArray, FloatArray], ArrayLike]
PotentialFn = Callable[[FloatArray, FloatArray], float]


@dataclass(frozen=True)
class Key:
    """One key of a force's scenario table.

    Attributes
    ----------
    quantity : str
        The unit kind its values are converted with (a key of
        :data:`vecmech.units.DIMENSIONS`), ``"name"`` / ``"names"`` for particle
        names, or ``"choice"`` for a word (an option such as a method).
    vector : bool
        A list of components (one number otherwise).
    required : bool
    default : float or None
        The value of an omitted number (None: absent).
    doc : str
        What it means, in a few words (the scenario reference is made from it).
    """

    quantity: str
    vector: bool = False
    required: bool = False
    default: float | None = None
    doc: str = ""


def padded(vec: ArrayLike) -> tuple[float, float, float]:
    """A vector of 1-3 components as three floats, missing ones zero (the compiled
    executors' layout)."""
    out = [0.0, 0.0, 0.0]
    for k, val in enumerate(np.asarray(vec, dtype=float)):
        out[k] = float(val)
    return out[0], out[1], out[2]


class SpecReader:
    """A force's scenario table, its values already in SI units, read with checks
    that name the field (``forces[2].wind``)."""

    def __init__(self, values: Mapping[str, Any], d: int, field: str) -> None:
        self.values, self.d, self.field = values, d, field

    def get(self, key: str) -> Any:
        return self.values.get(key)

    def vector(self, key: str) -> FloatArray | None:
        """A vector of ``d`` components, or None when absent."""
        vals = self.values.get(key)
        return None if vals is None else components(vals, self.d, f"{self.field}.{key}")

    def number(self, key: str, zero_ok: bool = True) -> float:
        """A non-negative (with ``zero_ok=False``: positive) finite number."""
        val = self.values.get(key)
        if val is None or not np.isfinite(val) or val < 0 or (val == 0 and not zero_ok):
            what = "non-negative" if zero_ok else "positive"
            raise ValidationError(
                f"{self.field}.{key}", f"must be a {what} finite number, got {val}"
            )
        return float(val)


class Force:
    """Base class of all forces.

    Subclasses set ``kind``, ``velocity_dependent`` and ``conservative`` and
    implement :meth:`_evaluate` (on the selected particles) and, when
    conservative, :meth:`_potential`.

    Parameters
    ----------
    name : str, optional
        Label in the work ledger; defaults to ``kind``.
    particles : sequence of str, optional
        Act on these particles only (default: all).
    """

    kind = "force"
    velocity_dependent = False
    conservative = False
    #: Whether the force on a particle depends on that particle's own state alone
    #: (no interaction): then a single particle can be advanced by itself, as the
    #: driver does to locate that particle's event.
    per_particle = False
    #: The keys of its scenario table beyond ``kind``, ``name`` and ``particles``
    #: (empty: the force has no scenario kind, as :class:`Custom`).
    keys: ClassVar[dict[str, Key]] = {}
    #: Whether the scenario table may name the ``particles`` it acts on.
    selectable: ClassVar[bool] = True

    def parts(self) -> list[Force]:
        """The mechanisms this force is made of, each with its own line in the work
        ledger (a damped spring: its spring and its damping); itself for most."""
        return [self]

    @property
    def dissipative(self) -> bool:
        """Whether the force can only take energy (a drag through still air): its
        work is never positive in a run that resolves it."""
        return False

    def terms(self, n: int) -> float:
        """About how many terms one evaluation of this force sums for a system of
        ``n`` particles: its cost, by which a server bounds what a request may run.
        ``n`` (each particle alone) unless the force says otherwise; a force whose
        particles interact and that does not say is taken as summing every pair."""
        return float(n) if self.per_particle else 0.5 * n * max(n - 1, 1)

    def step_limits(self, m: FloatArray, v: FloatArray) -> tuple[FloatArray, str]:
        """The longest fixed step (s) that resolves this force for particles of
        masses ``m (n,)`` at each of the velocities ``v (k, n, d)`` a run recorded,
        shape ``(k,)``, and the rule it comes from (``"m / b"``); ``inf`` for a
        force with no timescale of its own."""
        return np.full(v.shape[0], math.inf), ""

    @classmethod
    def from_spec(cls, spec: SpecReader, name: str | None, particles: list[str] | None) -> Force:
        """Build the force from its scenario table."""
        raise NotImplementedError(f"{cls.__name__} has no scenario kind")

    def __init__(self, name: str | None = None, particles: Sequence[str] | None = None) -> None:
        self.name = name or self.kind
        self.particles = None if particles is None else [str(p) for p in particles]
        self._idx: NDArray[np.intp] | None = None
        self._d = 0

    # -- binding -----------------------------------------------------------------
    def bind(self, system: System, field: str = "forces") -> None:
        """Resolve particle names against ``system`` and check vector lengths."""
        self._d = system.d
        if self.particles is not None:
            self._idx = system.indices(self.particles, f"{field}.particles")
        self._check(system, field)

    def _check(self, system: System, field: str) -> None:
        """Check parameters against the bound system (vector lengths)."""

    # -- evaluation --------------------------------------------------------------
    def force(self, t: float, x: FloatArray, v: FloatArray, m: FloatArray) -> FloatArray:
        """Force on every particle, shape ``(n, d)`` (zero where it does not act).

        Parameters
        ----------
        t : float
        x, v : ndarray, shape (n, d)
        m : ndarray, shape (n,)
        """
        if self._idx is None:
            return self._evaluate(t, x, v, m)
        out = np.zeros_like(x)
        i = self._idx
        out[i] = self._evaluate(t, x[i], v[i], m[i])
        return out

    def force_rows(
        self, t: float, x: FloatArray, v: FloatArray, m: FloatArray, rows: NDArray[np.intp]
    ) -> FloatArray:
        """Force on the particles ``rows`` (system indices, shape ``(k,)``) from their
        own states ``x``, ``v (k, d)`` and masses ``m (k,)``, shape ``(k, d)``; for
        :attr:`per_particle` forces only."""
        if not self.per_particle:
            raise TypeError(f"{self.name!r} couples particles: it has no force_rows")
        if self._idx is None:
            return self._evaluate(t, x, v, m)
        on = np.isin(rows, self._idx)
        out = np.zeros_like(x)
        if on.any():
            out[on] = self._evaluate(t, x[on], v[on], m[on])
        return out

    def potential(self, x: FloatArray, m: FloatArray) -> float:
        """Potential energy (J) at positions ``x (n, d)``; 0 for non-conservative forces."""
        if not self.conservative:
            return 0.0
        if self._idx is None:
            return self._potential(x, m)
        return self._potential(x[self._idx], m[self._idx])

    def _evaluate(self, t: float, x: FloatArray, v: FloatArray, m: FloatArray) -> FloatArray:
        raise NotImplementedError

    def _potential(self, x: FloatArray, m: FloatArray) -> float:
        return 0.0

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r})"


class FieldForce(Force):
    """A force on each particle from that particle's own velocity alone (a field
    or a drag), ``F = c_i law(P, v)``, written once as :attr:`law`.

    Subclasses set :attr:`law`, a component-wise function ``law(P, vx, vy, vz) ->
    (fx, fy, fz)`` of floats or of whole columns (arithmetic and ``np.sqrt`` only),
    where ``P = (c, p0, .., p5)``: the particle's coefficient ``c`` (1 or a
    particle attribute such as its charge) and the force's six parameters
    (:meth:`params`, components padded with zeros). The numpy executor calls the
    law's Python form on columns; the compiled per-particle executor calls the
    compiled law per lane, so both run the same arithmetic. Missing components of
    ``v`` are zero, and the law must give zero force components along them.
    """

    per_particle = True
    #: ``law(P, vx, vy, vz) -> (fx, fy, fz)``.
    law: ClassVar[Callable[..., tuple[Any, Any, Any]]]
    #: Whether the law reads the velocity (the compiled steppers skip the
    #: re-evaluations a velocity-free law does not need).
    reads_velocity: ClassVar[bool] = True

    def params(self) -> tuple[float, float, float, float, float, float]:
        """The law's six parameters (after :meth:`bind`)."""
        raise NotImplementedError

    def coefficients(self, rows: slice | NDArray[np.intp]) -> float | FloatArray:
        """The coefficient ``c`` of the particles ``rows`` (system indices): a
        number for all, or one per row."""
        return 1.0

    def coefficient_column(self, n: int) -> FloatArray:
        """``c`` for every particle of the system, shape ``(n,)``, zero where the force
        does not act (the compiled executor's per-lane input)."""
        out = np.zeros(n)
        rows = slice(None) if self._idx is None else self._idx
        out[rows] = self.coefficients(rows)
        return out

    def _columns(self, v: FloatArray, rows: slice | NDArray[np.intp]) -> FloatArray:
        d = v.shape[1]
        P = (self.coefficients(rows), *self.params())
        f = type(self).law(P, v[:, 0], v[:, 1] if d > 1 else 0.0, v[:, 2] if d > 2 else 0.0)
        out = np.empty(v.shape)
        for k in range(d):
            out[:, k] = f[k]
        return out

    def force(self, t: float, x: FloatArray, v: FloatArray, m: FloatArray) -> FloatArray:
        if self._idx is None:
            return self._columns(v, slice(None))
        out = np.zeros_like(x)
        out[self._idx] = self._columns(v[self._idx], self._idx)
        return out

    def force_rows(
        self, t: float, x: FloatArray, v: FloatArray, m: FloatArray, rows: NDArray[np.intp]
    ) -> FloatArray:
        if self._idx is None:
            return self._columns(v, rows)
        on = np.isin(rows, self._idx)
        out = np.zeros_like(x)
        if on.any():
            out[on] = self._columns(v[on], rows[on])
        return out


class ForceSet:
    """Superposition of bound forces.

    ``evaluate`` returns each force's contribution, shape ``(k, n, d)``; the net
    force is their sum over the first axis. Every call is counted in ``nfev``.
    """

    def __init__(self, forces: Sequence[Force], system: System) -> None:
        if isinstance(forces, Force) or not isinstance(forces, Sequence):
            raise ValidationError(
                "forces", f"must be a list of Force objects, got {type(forces).__name__}"
            )
        for i, f in enumerate(forces):
            if not isinstance(f, Force):
                hint = " (wrap a function in vm.Custom(fn))" if callable(f) else ""
                raise ValidationError(
                    f"forces[{i}]", f"must be a Force, got {type(f).__name__}{hint}"
                )
        forces = [part for f in forces for part in f.parts()]
        names = [f.name for f in forces]
        repeat = first_repeat(names)
        if repeat is not None:
            raise ValidationError(
                f"forces[{repeat}].name", f"duplicate force name {names[repeat]!r}"
            )
        for i, f in enumerate(forces):
            f.bind(system, f"forces[{i}]")
        self.forces = list(forces)
        self.names = names
        self.velocity_dependent = any(f.velocity_dependent for f in forces)
        self.per_particle = all(f.per_particle for f in forces)
        self.nfev = 0

    def __len__(self) -> int:
        return len(self.forces)

    def evaluate(
        self,
        t: float,
        x: FloatArray,
        v: FloatArray,
        m: FloatArray,
        rows: NDArray[np.intp] | None = None,
    ) -> FloatArray:
        """Per-force contributions, shape ``(k, n, d)`` (``k`` = number of forces).
        With ``rows`` (system indices, shape ``(n,)``), ``x``, ``v`` and ``m`` are
        those particles' rows alone (:attr:`per_particle` force sets only)."""
        self.nfev += 1
        out = np.empty((max(len(self.forces), 1), *x.shape))
        if not self.forces:
            out[0] = 0.0
            return out
        for j, f in enumerate(self.forces):
            out[j] = f.force(t, x, v, m) if rows is None else f.force_rows(t, x, v, m, rows)
        return out

    def potential(self, x: FloatArray, m: FloatArray) -> float:
        """Total potential energy of the conservative forces (J)."""
        return float(sum(f.potential(x, m) for f in self.forces))

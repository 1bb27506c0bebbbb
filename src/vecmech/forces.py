"""Forces: pure functions of the state, each returning an ``(n, d)`` array.

A force is bound to a :class:`~vecmech.system.System` once (names resolved to
indices), then evaluated as ``force(t, x, v, m) -> (n, d)`` on whole arrays.
Conservative forces also give their potential energy ``potential(x, m)``; the
others (a constant wind, drag, custom callables without a potential) show up
in the work ledger instead. :class:`ForceSet` superposes them and keeps each
force's contribution separate, for the ledger.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import SimulationError, ValidationError
from .system import System, as_floats, check_positive, check_vector, first_repeat
from .units import show

__all__ = [
    "Constant",
    "Custom",
    "Force",
    "ForceSet",
    "LinearDrag",
    "NewtonianGravity",
    "QuadraticDrag",
    "Spring",
    "UniformGravity",
    "constant",
    "custom",
    "linear_drag",
    "newtonian_gravity",
    "quadratic_drag",
    "spring",
    "uniform_gravity",
]

FloatArray = NDArray[np.float64]
ForceFn = Callable[[float, FloatArray, FloatArray, FloatArray], ArrayLike]
PotentialFn = Callable[[FloatArray, FloatArray], float]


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


class UniformGravity(Force):
    """Uniform field ``F = m g``; potential ``U = -Σ m g·x``.

    Parameters
    ----------
    g : array_like, shape (d,)
        Gravitational acceleration (m/s²), e.g. ``[0, -9.81]``.
    """

    kind = "uniform_gravity"
    conservative = True
    per_particle = True

    def __init__(
        self, g: ArrayLike, name: str | None = None, particles: Sequence[str] | None = None
    ) -> None:
        super().__init__(name, particles)
        self.g = as_floats(g, "g")

    def _check(self, system: System, field: str) -> None:
        self.g = check_vector(self.g, system.d, f"{field}.g")

    def _evaluate(self, t: float, x: FloatArray, v: FloatArray, m: FloatArray) -> FloatArray:
        # m[:, None] * g, a column at a time: numpy's broadcast over a last axis of
        # two or three entries is several times slower on large batches
        out = np.empty(x.shape)
        for k in range(x.shape[1]):
            np.multiply(m, self.g[k], out=out[:, k])
        return out

    def _potential(self, x: FloatArray, m: FloatArray) -> float:
        return float(-np.sum(m * (x @ self.g)))


class Constant(Force):
    """The same force vector on every particle it acts on (the chapter's wind).

    Reported without a potential: its work appears in the ledger.

    Parameters
    ----------
    force : array_like, shape (d,)
        Force (N).
    """

    kind = "constant"
    per_particle = True

    def __init__(
        self, force: ArrayLike, name: str | None = None, particles: Sequence[str] | None = None
    ) -> None:
        super().__init__(name, particles)
        self.vector = as_floats(force, "force")

    def _check(self, system: System, field: str) -> None:
        self.vector = check_vector(self.vector, system.d, f"{field}.force")

    def _evaluate(self, t: float, x: FloatArray, v: FloatArray, m: FloatArray) -> FloatArray:
        return np.broadcast_to(self.vector, x.shape).copy()


class LinearDrag(Force):
    """Linear (Stokes) drag ``F = -b (v - w)``.

    Parameters
    ----------
    b : float
        Drag coefficient (kg/s), non-negative.
    wind : array_like, shape (d,), optional
        Velocity of the medium (m/s); default at rest.
    """

    kind = "linear_drag"
    velocity_dependent = True
    per_particle = True

    def __init__(
        self,
        b: float,
        wind: ArrayLike | None = None,
        name: str | None = None,
        particles: Sequence[str] | None = None,
    ) -> None:
        super().__init__(name, particles)
        self.b = check_positive(b, "b", allow_zero=True)
        self._wind_in = wind
        self.wind: FloatArray = np.zeros(0)

    def _check(self, system: System, field: str) -> None:
        self.wind = (
            np.zeros(system.d)
            if self._wind_in is None
            else check_vector(self._wind_in, system.d, f"{field}.wind")
        )

    def _evaluate(self, t: float, x: FloatArray, v: FloatArray, m: FloatArray) -> FloatArray:
        return -self.b * (v - self.wind)


class QuadraticDrag(Force):
    """Quadratic drag ``F = -c |v - w| (v - w)``.

    Parameters
    ----------
    c : float
        Coefficient (kg/m), non-negative; ``c = ½ ρ C_d A``.
    wind : array_like, shape (d,), optional
        Velocity of the medium (m/s).
    """

    kind = "quadratic_drag"
    velocity_dependent = True
    per_particle = True

    def __init__(
        self,
        c: float,
        wind: ArrayLike | None = None,
        name: str | None = None,
        particles: Sequence[str] | None = None,
    ) -> None:
        super().__init__(name, particles)
        self.c = check_positive(c, "c", allow_zero=True)
        self._wind_in = wind
        self.wind: FloatArray = np.zeros(0)

    def _check(self, system: System, field: str) -> None:
        self.wind = (
            np.zeros(system.d)
            if self._wind_in is None
            else check_vector(self._wind_in, system.d, f"{field}.wind")
        )

    def _evaluate(self, t: float, x: FloatArray, v: FloatArray, m: FloatArray) -> FloatArray:
        rel = v - self.wind
        speed = np.sqrt(np.sum(rel * rel, axis=1, keepdims=True))
        return np.asarray(-self.c * speed * rel)


class Spring(Force):
    """Hooke spring between two particles, or from one particle to a fixed anchor.

    ``F_a = -[k (|r| - L) + c (v_rel · r̂)] r̂`` with ``r = x_a - x_b`` (or
    ``x_a - anchor``), ``v_rel = v_a - v_b``; the other end gets ``-F_a``.
    Potential ``½ k (|r| - L)²``; the damping term ``c`` acts along the spring axis
    and appears in the work ledger.

    Parameters
    ----------
    k : float
        Stiffness (N/m), non-negative.
    between : (str, str), optional
        The two particles joined.
    particle : str, optional
        With ``anchor``: the particle tied to a fixed point.
    anchor : array_like, shape (d,), optional
    rest_length : float
        Natural length ``L`` (m), non-negative.
    damping : float
        Damping coefficient ``c`` along the axis (kg/s), non-negative.
    """

    kind = "spring"
    conservative = True

    def __init__(
        self,
        k: float,
        between: Sequence[str] | None = None,
        *,
        particle: str | None = None,
        anchor: ArrayLike | None = None,
        rest_length: float = 0.0,
        damping: float = 0.0,
        name: str | None = None,
    ) -> None:
        super().__init__(name, None)
        self.k = check_positive(k, "k", allow_zero=True)
        self.rest_length = check_positive(rest_length, "rest_length", allow_zero=True)
        self.damping = check_positive(damping, "damping", allow_zero=True)
        self.velocity_dependent = self.damping > 0
        if between is not None:
            if particle is not None or anchor is not None:
                raise ValidationError("between", "give either `between` or `particle` + `anchor`")
            ends = [str(s) for s in between]
            if len(ends) != 2 or ends[0] == ends[1]:
                raise ValidationError("between", f"must name two different particles, got {ends}")
            self.ends = ends
        elif particle is not None and anchor is not None:
            self.ends = [str(particle)]
        else:
            raise ValidationError(
                "between", "a spring needs `between = [a, b]` or `particle` and `anchor`"
            )
        self._anchor_in = anchor
        self.anchor: FloatArray = np.zeros(0)
        self._ia = 0
        self._ib = -1

    def bind(self, system: System, field: str = "forces") -> None:
        self._d = system.d
        label = "between" if len(self.ends) == 2 else "particle"
        idx = system.indices(self.ends, f"{field}.{label}")
        self._ia = int(idx[0])
        self._ib = int(idx[1]) if len(idx) == 2 else -1
        if self._anchor_in is not None:
            self.anchor = check_vector(self._anchor_in, system.d, f"{field}.anchor")

    def _axis(self, x: FloatArray) -> tuple[FloatArray, float]:
        other = x[self._ib] if self._ib >= 0 else self.anchor
        r = x[self._ia] - other
        return r, float(np.sqrt(r @ r))

    def force(self, t: float, x: FloatArray, v: FloatArray, m: FloatArray) -> FloatArray:
        r, length = self._axis(x)
        out = np.zeros_like(x)
        if length == 0.0:
            if self.rest_length == 0.0:
                return out  # F = -k r is zero; with L = 0 damping has no axis either
            raise SimulationError(
                f"spring {self.name!r} has zero length, so its direction is undefined",
                t=t,
                step=-1,
                particle=None,
            )
        rhat = r / length
        vrel = v[self._ia] - (v[self._ib] if self._ib >= 0 else 0.0)
        mag = self.k * (length - self.rest_length) + self.damping * float(vrel @ rhat)
        f = -mag * rhat
        out[self._ia] = f
        if self._ib >= 0:
            out[self._ib] = -f
        return out

    def potential(self, x: FloatArray, m: FloatArray) -> float:
        _, length = self._axis(x)
        stretch = np.float64(length - self.rest_length)  # overflows to inf, not an error
        return float(0.5 * self.k * stretch * stretch)


class NewtonianGravity(Force):
    """Pairwise Newtonian gravity with Plummer softening.

    ``F_i = Σ_j G m_i m_j (x_j - x_i) / (|x_j - x_i|² + ε²)^{3/2}``; each pair is
    computed once and applied with opposite signs, so the total momentum is
    conserved to rounding. Potential ``-Σ_{i<j} G m_i m_j / sqrt(r² + ε²)``.

    Parameters
    ----------
    G : float
        Gravitational constant, positive (SI: 6.674e-11 m³/(kg s²)).
    softening : float
        Plummer softening length ε (m), non-negative.
    backend : {"auto", "numba", "numpy"}
        ``auto`` uses the compiled kernel.
    """

    kind = "newtonian_gravity"
    conservative = True

    def __init__(
        self,
        G: float = 6.6743e-11,
        softening: float = 0.0,
        name: str | None = None,
        particles: Sequence[str] | None = None,
        backend: Literal["auto", "numba", "numpy"] = "auto",
    ) -> None:
        super().__init__(name, particles)
        self.G = check_positive(G, "G")
        self.softening = check_positive(softening, "softening", allow_zero=True)
        if backend not in ("auto", "numba", "numpy"):
            raise ValidationError("backend", f"must be 'auto', 'numba' or 'numpy', got {backend!r}")
        self.backend = backend

    def _check(self, system: System, field: str) -> None:
        if self.softening > 0:
            return
        x = np.ascontiguousarray(system.x if self._idx is None else system.x[self._idx])
        names = system.names if self._idx is None else [system.names[i] for i in self._idx]
        if x.shape[0] < 2:
            return
        from . import kernels  # numba, imported when pairwise gravity is first used

        _, met = kernels.gravity_forces(x, np.ones(x.shape[0]), 1.0, 0.0)
        if not met:
            return
        order = np.lexsort(x.T[::-1])  # coincident rows end up next to each other
        same = np.all(x[order[1:]] == x[order[:-1]], axis=1)
        k = int(np.argmax(same))
        i, j = sorted((int(order[k]), int(order[k + 1])))
        raise ValidationError(
            f"{field}.softening",
            f"particles {names[i]!r} and {names[j]!r} start at the same point, where "
            "gravity with zero softening is infinite; move them apart or set a positive "
            "softening",
        )

    def _evaluate(self, t: float, x: FloatArray, v: FloatArray, m: FloatArray) -> FloatArray:
        x = np.ascontiguousarray(x)
        if self.backend == "numpy":
            out, met = _gravity_numpy(x, m, self.G, self.softening**2)
        else:
            from . import kernels

            out, met = kernels.gravity_forces(x, m, self.G, self.softening**2)
        if met:
            raise SimulationError(
                "two particles met at one point under gravity with zero softening",
                t=t,
                step=-1,
            )
        return out

    def _potential(self, x: FloatArray, m: FloatArray) -> float:
        if self.backend != "numpy":
            from . import kernels

            return kernels.gravity_potential(x, m, self.G, self.softening**2)
        n = x.shape[0]
        if n < 2:
            return 0.0
        iu, ju = np.triu_indices(n, 1)
        d = x[ju] - x[iu]
        r = np.sqrt(np.sum(d * d, axis=1) + self.softening**2)
        return float(-self.G * np.sum(m[iu] * m[ju] / r))


def _gravity_numpy(x: FloatArray, m: FloatArray, G: float, eps2: float) -> tuple[FloatArray, bool]:
    """Reference direct sum in whole-array numpy, ``O(n²)`` memory; also whether two
    particles sit at zero softened distance (then the forces are not computed)."""
    n = x.shape[0]
    if n < 2:
        return np.zeros_like(x), False
    iu, ju = np.triu_indices(n, 1)
    d = x[ju] - x[iu]  # (p, d), from i to j
    r2 = np.sum(d * d, axis=1) + eps2
    if r2.min() == 0.0:
        return np.zeros_like(x), True
    inv3 = G / (r2 * np.sqrt(r2))
    pair = d * (m[iu] * m[ju] * inv3)[:, None]
    out = np.zeros_like(x)
    for k in range(x.shape[1]):
        out[:, k] = np.bincount(iu, pair[:, k], n) - np.bincount(ju, pair[:, k], n)
    return out, False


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


# Lower-case constructors, matching the scenario file's ``kind`` names.
uniform_gravity = UniformGravity
constant = Constant
linear_drag = LinearDrag
quadratic_drag = QuadraticDrag
spring = Spring
newtonian_gravity = NewtonianGravity
custom = Custom

"""The state of a system of point masses, kept as a struct of arrays.

A :class:`System` owns ``x (n, d)``, ``v (n, d)``, ``m (n,)`` and the particle
names. It is built particle by particle (:meth:`System.add_particle`) or in bulk
(:meth:`System.from_arrays`); :meth:`System.particle` gives a read-only view of
one particle for inspection. The integrators never touch these views: they work
on the arrays.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import TypeVar, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import ValidationError
from .units import show

__all__ = ["ParticleView", "System"]

FloatArray = NDArray[np.float64]
T = TypeVar("T")


def as_floats(value: object, field: str) -> FloatArray:
    """``value`` as a float array, or a ValidationError naming ``field``."""
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raise ValidationError(field, f"must be numbers, got {show(value)}") from None


def first_repeat(names: Iterable[object]) -> int | None:
    """The index of the first name that came before, or None when all differ."""
    seen: set[object] = set()
    for i, name in enumerate(names):
        if name in seen:
            return i
        seen.add(name)
    return None


def check_vector(value: ArrayLike, d: int, field: str) -> FloatArray:
    """Return ``value`` as a finite float vector of length ``d`` or raise."""
    arr = as_floats(value, field)
    if arr.shape != (d,):
        raise ValidationError(
            field, f"must be a vector of {d} numbers (dimensions = {d}), got {np.shape(value)}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValidationError(field, f"must contain only finite numbers, got {arr.tolist()}")
    return arr


def components(values: Sequence[float], d: int, field: str) -> FloatArray:
    """A scenario's list of ``d`` finite components as an array, or a ValidationError
    naming ``field`` (lengths are counted, as a file's reader sees them)."""
    if len(values) != d:
        raise ValidationError(
            field, f"must have {d} components (dimensions = {d}), got {len(values)}: {values}"
        )
    arr = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValidationError(field, f"must contain only finite numbers, got {values}")
    return arr


def link_ends(
    between: Sequence[str] | None, particle: str | None, anchor: object, what: str
) -> list[str]:
    """The particles a link (a spring, a rod; ``what``) joins: the two of
    ``between``, or ``particle`` alone (tied to ``anchor``); anything else is an
    error naming the field."""
    if between is not None:
        if particle is not None or anchor is not None:
            raise ValidationError("between", "give either `between` or `particle` + `anchor`")
        ends = [str(s) for s in between]
        if len(ends) != 2 or ends[0] == ends[1]:
            raise ValidationError("between", f"must name two different particles, got {ends}")
        return ends
    if particle is not None and anchor is not None:
        return [str(particle)]
    missing = (
        "anchor" if particle is not None else ("particle" if anchor is not None else "between")
    )
    raise ValidationError(missing, f"a {what} needs `between = [a, b]` or `particle` and `anchor`")


def check_positive(value: float, field: str, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a float if finite and positive (or zero) or raise."""
    try:
        f = float(value)
    except (TypeError, ValueError, OverflowError):
        raise ValidationError(field, f"must be a number, got {show(value)}") from None
    if not np.isfinite(f):
        raise ValidationError(field, f"must be a finite number, got {f}")
    if f < 0 or (f == 0 and not allow_zero):
        what = "non-negative" if allow_zero else "positive"
        raise ValidationError(field, f"must be {what}, got {f}")
    return f


def check_restitution(value: object, field: str) -> float:
    """Return a coefficient of restitution ``value`` as a float in [0, 1] or raise."""
    try:
        e = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise ValidationError(field, f"must be a number in [0, 1], got {value!r}") from None
    if not (0.0 <= e <= 1.0):
        raise ValidationError(field, f"must be in [0, 1], got {e}")
    return e


def check_count(value: object, field: str, minimum: int) -> int:
    """A whole number of at least ``minimum`` (a float with an integer value will do)."""
    if isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool):
        if isinstance(value, int | np.integer):
            if value >= minimum:
                return int(value)
        elif math.isfinite(value) and value == int(value) and value >= minimum:
            return int(value)
    what = "a non-negative" if minimum == 0 else "a positive"
    raise ValidationError(field, f"must be {what} whole number, got {show(value)}")


def check_finite(value: float, field: str) -> float:
    """Return ``value`` as a finite float or raise."""
    try:
        f = float(value)
    except (TypeError, ValueError, OverflowError):
        raise ValidationError(field, f"must be a number, got {show(value)}") from None
    if not np.isfinite(f):
        raise ValidationError(field, f"must be a finite number, got {f}")
    return f


@dataclass(frozen=True)
class ParticleView:
    """Read-only view of one particle of a :class:`System`.

    ``position`` and ``velocity`` are read-only views into the system arrays,
    shape ``(d,)``.
    """

    system: System
    index: int

    @property
    def name(self) -> str:
        return self.system.names[self.index]

    @property
    def mass(self) -> float:
        return float(self.system.m[self.index])

    @property
    def charge(self) -> float:
        return float(self.system.q[self.index])

    @property
    def radius(self) -> float:
        return float(self.system.r[self.index])

    @property
    def position(self) -> FloatArray:
        out: FloatArray = self.system.x[self.index]
        out.flags.writeable = False
        return out

    @property
    def velocity(self) -> FloatArray:
        out: FloatArray = self.system.v[self.index]
        out.flags.writeable = False
        return out

    def __repr__(self) -> str:
        return (
            f"ParticleView({self.name!r}, mass={self.mass}, "
            f"position={self.position.tolist()}, velocity={self.velocity.tolist()})"
        )


class Mapped(Sequence[T]):
    """``make(index[j])`` for each ``j``, made when read: a sequence over a million
    particles needs no million objects until someone asks."""

    def __init__(self, make: Callable[[int], T], index: range | NDArray[np.intp]) -> None:
        self._make, self._index = make, index

    def __len__(self) -> int:
        return len(self._index)

    @overload
    def __getitem__(self, j: int) -> T: ...
    @overload
    def __getitem__(self, j: slice) -> list[T]: ...
    def __getitem__(self, j: int | slice) -> T | list[T]:
        if isinstance(j, slice):
            return [self._make(int(i)) for i in self._index[j]]
        return self._make(int(self._index[j]))

    def __repr__(self) -> str:
        return repr(list(self))


class Labels(Mapped[str]):
    """Names by code, ``labels[codes[j]]``, made when read: a column of particle
    names over a million rows holds one integer a row (tables write it as a
    dictionary-encoded column)."""

    def __init__(self, codes: NDArray[np.intp], labels: Sequence[str]) -> None:
        super().__init__(labels.__getitem__, codes)
        self.codes, self.labels = codes, labels

    def dense(self) -> NDArray[np.object_]:
        """The names as an object array, shape (k,)."""
        return np.asarray(self.labels, dtype=object)[self.codes]


class System:
    """Point masses in ``d`` dimensions as a struct of arrays.

    Parameters
    ----------
    dimensions : int
        1, 2 or 3.

    Attributes
    ----------
    x : ndarray, shape (n, d)
        Positions (m).
    v : ndarray, shape (n, d)
        Velocities (m/s).
    m : ndarray, shape (n,)
        Masses (kg), positive.
    names : list of str, length n
        Unique particle names.
    q : ndarray, shape (n,)
        Electric charges (C), zero unless given; read by the Lorentz force.
    r : ndarray, shape (n,)
        Radii (m), zero unless given: a particle of radius zero is a point and
        collides with nothing (see :class:`vecmech.Collisions`).
    """

    def __init__(self, dimensions: int = 2) -> None:
        if dimensions not in (1, 2, 3):
            raise ValidationError("dimensions", f"must be 1, 2 or 3, got {dimensions!r}")
        self.d = int(dimensions)
        self.x: FloatArray = np.zeros((0, self.d))
        self.v: FloatArray = np.zeros((0, self.d))
        self.m: FloatArray = np.zeros(0)
        self.q: FloatArray = np.zeros(0)
        self.r: FloatArray = np.zeros(0)
        self.names: list[str] = []

    @property
    def n(self) -> int:
        """Number of particles."""
        return len(self.names)

    def __len__(self) -> int:
        return self.n

    def __iter__(self) -> Iterator[ParticleView]:
        return (ParticleView(self, i) for i in range(self.n))

    def __repr__(self) -> str:
        return f"System(dimensions={self.d}, n={self.n})"

    def add_particle(
        self,
        name: str | None = None,
        mass: float = 1.0,
        position: ArrayLike | None = None,
        velocity: ArrayLike | None = None,
        charge: float = 0.0,
        radius: float = 0.0,
    ) -> ParticleView:
        """Append one particle and return a view of it.

        ``position`` and ``velocity`` default to zero vectors of length ``d``; the
        name defaults to ``p<index>``; ``radius`` (m) makes it a sphere for
        collisions.
        """
        label = name if name is not None else f"p{self.n}"
        zero = np.zeros(self.d)
        pos = zero if position is None else check_vector(position, self.d, f"{label}.position")
        vel = zero if velocity is None else check_vector(velocity, self.d, f"{label}.velocity")
        mass_f = as_floats(mass, f"{label}.mass")
        if mass_f.shape != ():
            raise ValidationError(f"{label}.mass", f"must be one number, got shape {mass_f.shape}")
        q = as_floats(charge, f"{label}.charge")
        if q.shape != ():
            raise ValidationError(f"{label}.charge", f"must be one number, got shape {q.shape}")
        rad = as_floats(radius, f"{label}.radius")
        if rad.shape != ():
            raise ValidationError(f"{label}.radius", f"must be one number, got shape {rad.shape}")
        return self.add_particles(
            pos[None, :],
            vel[None, :],
            mass_f[None],
            names=None if name is None else [name],
            charge=q[None],
            radius=rad[None],
        )[0]

    def _append(
        self,
        x: ArrayLike,
        v: ArrayLike,
        m: ArrayLike,
        names: Sequence[str] | None = None,
        unique: bool = False,
        q: ArrayLike | None = None,
        r: ArrayLike | None = None,
    ) -> int:
        """Validate and append ``k`` particles; returns the index of the first.
        ``unique``: the caller has made sure that the names are new and distinct."""
        xa = as_floats(x, "position")
        k = xa.shape[0] if xa.ndim == 2 else -1
        if xa.ndim != 2 or xa.shape[1] != self.d:
            raise ValidationError(
                "position",
                f"must have shape (k, {self.d}) for dimensions = {self.d}, got {xa.shape}",
            )
        va = as_floats(v, "velocity")
        if va.shape != xa.shape:
            raise ValidationError("velocity", f"must have shape {xa.shape}, got {va.shape}")
        ma_in = as_floats(m, "mass")
        if ma_in.shape not in ((), (k,)):
            raise ValidationError(
                "mass", f"must be one number or {k} numbers (one a particle), got {ma_in.shape}"
            )
        ma = np.broadcast_to(ma_in, (k,)).copy()
        qa = np.zeros(k) if q is None else _charges(q, k)
        ra = np.zeros(k) if r is None else _radii(r, k)
        start = self.n
        if names is None:
            new_names = [f"p{start + i}" for i in range(k)]
        else:
            new_names = list(names) if unique else [str(s) for s in names]
            if len(new_names) != k:
                raise ValidationError("names", f"must have {k} entries, got {len(new_names)}")
        # checked in bulk; the first bad particle is reported, its position before
        # its velocity before its mass
        ok = np.isfinite(xa).all() and np.isfinite(va).all()
        if not (ok and np.isfinite(ma).all() and (ma > 0).all()):
            bad_x = np.asarray(~np.isfinite(xa).all(axis=1))
            bad_v = np.asarray(~np.isfinite(va).all(axis=1))
            bad = bad_x | bad_v | ~(np.isfinite(ma) & (ma > 0))
            i = int(np.argmax(bad))
            label = new_names[i]
            if bad_x[i]:
                raise ValidationError(f"{label}.position", "must contain only finite numbers")
            if bad_v[i]:
                raise ValidationError(f"{label}.velocity", "must contain only finite numbers")
            check_positive(ma[i], f"{label}.mass")
        # (generated names are unique, and can only clash with names already there)
        if not unique and (names is not None or self.names):
            repeat = first_repeat([*self.names, *new_names])
            if repeat is not None:
                label = new_names[repeat - len(self.names)]
                raise ValidationError("names", f"duplicate particle name {label!r}")
        self.x = np.concatenate([self.x, xa])
        self.v = np.concatenate([self.v, va])
        self.m = np.concatenate([self.m, ma])
        self.q = np.concatenate([self.q, qa])
        self.r = np.concatenate([self.r, ra])
        self.names.extend(new_names)
        return start

    def add_particles(
        self,
        x: ArrayLike,
        v: ArrayLike,
        m: ArrayLike,
        names: Sequence[str] | None = None,
        charge: ArrayLike | None = None,
        radius: ArrayLike | None = None,
    ) -> Sequence[ParticleView]:
        """Append ``k`` particles in bulk; returns views of them (made when read).

        Parameters
        ----------
        x, v : array_like, shape (k, d)
        m : array_like, shape (k,) or scalar
        names : sequence of str, length k, optional
        charge : array_like, shape (k,) or scalar, optional
            Electric charges (C); default zero.
        radius : array_like, shape (k,) or scalar, optional
            Radii (m), zero or positive; default zero (points).
        """
        start = self._append(x, v, m, names, q=charge, r=radius)
        return Mapped(lambda i: ParticleView(self, i), range(start, self.n))

    @classmethod
    def from_arrays(
        cls,
        x: ArrayLike,
        v: ArrayLike,
        m: ArrayLike,
        names: Sequence[str] | None = None,
        charge: ArrayLike | None = None,
        radius: ArrayLike | None = None,
    ) -> System:
        """Build a system from arrays ``x (n, d)``, ``v (n, d)``, ``m (n,)`` and
        optionally ``charge (n,)`` and ``radius (n,)``."""
        xa = np.asarray(x, dtype=np.float64)
        if xa.ndim != 2:
            raise ValidationError("position", f"must have shape (n, d), got {xa.shape}")
        s = cls(xa.shape[1])
        s._append(xa, v, m, names, q=charge, r=radius)
        return s

    def particle(self, key: str | int) -> ParticleView:
        """Read-only view of one particle, by name or index."""
        if isinstance(key, str):
            return ParticleView(self, self.index(key))
        if not -self.n <= key < self.n:
            raise IndexError(f"particle index {key} out of range for {self.n} particles")
        return ParticleView(self, key % self.n)

    def index(self, name: str) -> int:
        """Index of the particle called ``name``."""
        try:
            return self.names.index(name)
        except ValueError:
            raise ValidationError("particles", unknown_name(name, self.names)) from None

    def indices(self, names: Sequence[str], field: str) -> NDArray[np.intp]:
        """Indices of several particles; an unknown name raises naming ``field``.
        A long list is looked up in a dictionary of the names (a short one in the
        list itself, which costs less than building it for a million particles)."""
        find: Callable[[str], int | None] = _finder(self.names, len(names) > 32)
        out = []
        for j, nm in enumerate(names):
            i = find(nm)
            if i is None:
                raise ValidationError(f"{field}[{j}]", unknown_name(nm, self.names))
            out.append(i)
        return np.asarray(out, dtype=np.intp)

    def copy(self) -> System:
        """A deep copy."""
        s = self._share()
        s.x, s.v = self.x.copy(), self.v.copy()
        return s

    def _share(self) -> System:
        """A copy that shares this system's ``x`` and ``v`` arrays (a run reads them
        and never writes them) and has its own masses and names: a million-particle
        run need not copy its initial state before it copies it into its result."""
        s = System(self.d)
        s.x, s.v, s.m, s.names = self.x, self.v, self.m.copy(), list(self.names)
        s.q, s.r = self.q.copy(), self.r.copy()
        return s


def _finder(names: list[str], by_dict: bool) -> Callable[[str], int | None]:
    """A lookup of a name's (first) index in ``names``, None if absent."""
    if by_dict:
        index: dict[str, int] = {}
        for i, nm in enumerate(names):
            index.setdefault(nm, i)
        return index.get
    return lambda nm: names.index(nm) if nm in names else None


def _charges(q: ArrayLike, k: int) -> FloatArray:
    """``k`` finite charges from one number or ``k`` numbers."""
    qa = as_floats(q, "charge")
    if qa.shape not in ((), (k,)):
        raise ValidationError(
            "charge", f"must be one number or {k} numbers (one a particle), got {qa.shape}"
        )
    if not np.isfinite(qa).all():
        raise ValidationError("charge", "must contain only finite numbers")
    return np.broadcast_to(qa, (k,)).copy()


def _radii(r: ArrayLike, k: int) -> FloatArray:
    """``k`` finite, non-negative radii from one number or ``k`` numbers."""
    ra = as_floats(r, "radius")
    if ra.shape not in ((), (k,)):
        raise ValidationError(
            "radius", f"must be one number or {k} numbers (one a particle), got {ra.shape}"
        )
    if not (np.isfinite(ra).all() and (ra >= 0).all()):
        raise ValidationError("radius", "must contain only finite numbers >= 0")
    return np.broadcast_to(ra, (k,)).copy()


def unknown_name(name: str, known: Sequence[str]) -> str:
    """Message for an unknown particle name, with a suggestion when one is close."""
    import difflib

    close = difflib.get_close_matches(name, list(known), n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    shown = ", ".join(repr(k) for k in list(known)[:8]) + (", ..." if len(known) > 8 else "")
    return f"no particle named {name!r} (known: {shown}){hint}"

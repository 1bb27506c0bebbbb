"""The records a run keeps of what happened in it: each located event
(:class:`Event`), wall contact (:class:`Contact`) and collision between spheres
(:class:`Collision`), and their columnar tables for runs of many particles
(:class:`EventTable`, :class:`ContactTable`, :class:`CollisionTable`: sequences
of the same records, made on access); and the JSON-safe number helpers the
summary writes them with."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, overload

import numpy as np
from numpy.typing import NDArray

__all__ = ["Collision", "CollisionTable", "Contact", "ContactTable", "Event", "EventTable"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Event:
    """A located event: ``name``, time ``t`` (s), the particle, its state there."""

    name: str
    t: float
    particle: str
    position: tuple[float, ...]
    velocity: tuple[float, ...]
    direction: str

    @classmethod
    def from_dict(cls, e: dict[str, Any]) -> Event:
        """The event that :meth:`as_dict` wrote."""
        return cls(
            e["name"],
            e["t"],
            e["particle"],
            tuple(e["position"]),
            tuple(e["velocity"]),
            e.get("direction", ""),
        )

    def as_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "t": self.t,
            "particle": self.particle,
            "position": list(self.position),
            "velocity": list(self.velocity),
            "direction": self.direction,
        }


@dataclass(frozen=True)
class Contact:
    """A wall contact: time, particle, wall (``"y-min"``) and velocity before/after."""

    t: float
    particle: str
    wall: str
    velocity_before: tuple[float, ...]
    velocity_after: tuple[float, ...]

    @classmethod
    def from_dict(cls, c: dict[str, Any]) -> Contact:
        """The contact that :meth:`as_dict` wrote."""
        return cls(
            c["t"],
            c["particle"],
            c["wall"],
            tuple(c["velocity_before"]),
            tuple(c["velocity_after"]),
        )

    def as_dict(self) -> dict[str, Any]:
        return {
            "t": self.t,
            "particle": self.particle,
            "wall": self.wall,
            "velocity_before": list(self.velocity_before),
            "velocity_after": list(self.velocity_after),
        }


@dataclass(frozen=True)
class Collision:
    """A contact between two spheres: time ``t`` (s), the two particles, the normal
    impulse ``impulse`` (N s, on ``second`` along ``normal``, on ``first`` against
    it) and the unit ``normal`` from ``first`` to ``second`` there."""

    t: float
    first: str
    second: str
    impulse: float
    normal: tuple[float, ...]

    @classmethod
    def from_dict(cls, c: dict[str, Any]) -> Collision:
        """The collision that :meth:`as_dict` wrote."""
        return cls(c["t"], c["first"], c["second"], c["impulse"], tuple(c["normal"]))

    def as_dict(self) -> dict[str, Any]:
        return {
            "t": self.t,
            "first": self.first,
            "second": self.second,
            "impulse": self.impulse,
            "normal": list(self.normal),
        }


class EventTable(Sequence[Event]):
    """Events kept as arrays, turned into :class:`Event` objects only when read
    (a million-particle fan has a million landings).

    Parameters
    ----------
    name : str
        Event name (one event kind per table).
    t : ndarray, shape (k,)
    particles : sequence of str, length k
    x, v : ndarray, shape (k, d)
    direction : ndarray of int, shape (k,)
        +1 up, -1 down.

    :meth:`deferred` builds a table whose columns are computed when first read.
    """

    def __init__(
        self,
        name: str,
        t: FloatArray,
        particles: Sequence[str],
        x: FloatArray,
        v: FloatArray,
        direction: NDArray[np.int64],
    ) -> None:
        self.name = name
        self._n = int(t.shape[0])
        self._cols: _EventColumns | Callable[[], _EventColumns] = (t, particles, x, v, direction)

    @classmethod
    def deferred(cls, name: str, n: int, make: Callable[[], _EventColumns]) -> EventTable:
        """A table of ``n`` events whose columns ``make()`` returns, in the
        constructor's order, the first time any is read (a large batch's events
        are put in time order only if someone looks at them)."""
        tab = cls.__new__(cls)
        tab.name, tab._n, tab._cols = name, int(n), make
        return tab

    def _columns(self) -> _EventColumns:
        if callable(self._cols):
            self._cols = self._cols()
        return self._cols

    @property
    def t(self) -> FloatArray:
        """Event times, shape (k,), in order."""
        return self._columns()[0]

    @property
    def particles(self) -> Sequence[str]:
        """Particle names, length k."""
        return self._columns()[1]

    @property
    def x(self) -> FloatArray:
        """Positions at the events, shape (k, d)."""
        return self._columns()[2]

    @property
    def v(self) -> FloatArray:
        """Velocities at the events, shape (k, d)."""
        return self._columns()[3]

    @property
    def direction(self) -> NDArray[np.int64]:
        """+1 up, -1 down, shape (k,)."""
        return self._columns()[4]

    def __len__(self) -> int:
        return self._n

    @overload
    def __getitem__(self, i: int) -> Event: ...
    @overload
    def __getitem__(self, i: slice) -> list[Event]: ...
    def __getitem__(self, i: int | slice) -> Event | list[Event]:
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        j = range(len(self))[i]
        t, particles, x, v, direction = self._columns()
        return Event(
            self.name,
            float(t[j]),
            particles[j],
            tuple(map(float, x[j])),
            tuple(map(float, v[j])),
            "up" if direction[j] > 0 else "down",
        )


_EventColumns = tuple[FloatArray, Sequence[str], FloatArray, FloatArray, NDArray[np.int64]]


class CollisionTable(Sequence[Collision]):
    """Collisions kept as arrays, each turned into a :class:`Collision` only when
    read (a gas of ten thousand disks makes millions of them).

    Parameters
    ----------
    t : ndarray, shape (k,)
        Contact times, in order.
    first, second : sequence of str, length k
    impulse : ndarray, shape (k,)
    normal : ndarray, shape (k, d)
    """

    def __init__(
        self,
        t: FloatArray,
        first: Sequence[str],
        second: Sequence[str],
        impulse: FloatArray,
        normal: FloatArray,
    ) -> None:
        self.t, self.first, self.second = t, first, second
        self.impulse, self.normal = impulse, normal

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @overload
    def __getitem__(self, i: int) -> Collision: ...
    @overload
    def __getitem__(self, i: slice) -> list[Collision]: ...
    def __getitem__(self, i: int | slice) -> Collision | list[Collision]:
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        j = range(len(self))[i]
        return Collision(
            float(self.t[j]),
            self.first[j],
            self.second[j],
            float(self.impulse[j]),
            tuple(map(float, self.normal[j])),
        )


class ContactTable(Sequence[Contact]):
    """Wall contacts kept as arrays, each turned into a :class:`Contact` only when
    read (a box of ten thousand balls makes millions of contacts).

    Parameters
    ----------
    t : ndarray, shape (k,)
        Contact times, in order.
    particles : sequence of str, length k
    walls : sequence of str, length k
        Wall names (``"y-min"``).
    before, after : ndarray, shape (k, d)
        Velocities before and after each contact.
    """

    def __init__(
        self,
        t: FloatArray,
        particles: Sequence[str],
        walls: Sequence[str],
        before: FloatArray,
        after: FloatArray,
    ) -> None:
        self.t, self.particles, self.walls = t, particles, walls
        self.before, self.after = before, after

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @overload
    def __getitem__(self, i: int) -> Contact: ...
    @overload
    def __getitem__(self, i: slice) -> list[Contact]: ...
    def __getitem__(self, i: int | slice) -> Contact | list[Contact]:
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        j = range(len(self))[i]
        return Contact(
            float(self.t[j]),
            self.particles[j],
            self.walls[j],
            tuple(map(float, self.before[j])),
            tuple(map(float, self.after[j])),
        )


def _num(x: float) -> float | None:
    """JSON-safe float (NaN/inf become null)."""
    return float(x) if math.isfinite(x) else None


def _vec(a: FloatArray | float | None) -> Any:
    if a is None:
        return None
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 0:
        return _num(float(arr))
    return [_num(float(v)) for v in arr.ravel()]

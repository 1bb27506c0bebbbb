"""The numpy driver's record: preallocated rows of recorded states and energies.

Rows hold ``t``, ``x``, ``v (n, d)``, kinetic and potential energy, each force's
work ``(k,)``, the walls' work and the collisions', each constraint's tension
``(c,)``; the buffers grow by doubling when a run
(adaptive, or ended early) needs more rows than estimated. :meth:`state` and
:meth:`from_state` carry the recorded rows through a checkpoint.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["Recorder", "grown"]

FloatArray = NDArray[np.float64]
_COLUMNS = ("t", "x", "v", "kinetic", "potential", "work", "boundary", "collision", "tension")


class Recorder:
    """Recorded rows of one run.

    Parameters
    ----------
    n, d : int
        Particles and dimensions.
    nforces : int
        Forces in the work ledger.
    capacity : int
        Initial number of rows.
    nconstraints : int
        Constraints whose tensions are recorded.

    Attributes
    ----------
    size : int
        Rows recorded; the arrays' first ``size`` rows hold them.
    t, kinetic, potential, boundary, collision : ndarray, shape (capacity,)
    x, v : ndarray, shape (capacity, n, d)
    work : ndarray, shape (capacity, nforces)
    tension : ndarray, shape (capacity, nconstraints)
    """

    def __init__(self, n: int, d: int, nforces: int, capacity: int, nconstraints: int = 0) -> None:
        cap = max(int(capacity), 2)
        self.work = np.empty((cap, nforces))
        self.tension = np.empty((cap, nconstraints))
        self.boundary = np.empty(cap)
        self.collision = np.empty(cap)
        self.t = np.empty(cap)
        self.x = np.empty((cap, n, d))
        self.v = np.empty((cap, n, d))
        self.kinetic = np.empty(cap)
        self.potential = np.empty(cap)
        self.size = 0

    def _grow(self) -> None:
        for name in _COLUMNS:
            arr = getattr(self, name)
            new = np.empty((2 * arr.shape[0], *arr.shape[1:]))
            new[: self.size] = arr[: self.size]
            setattr(self, name, new)

    def append(
        self,
        t: float,
        x: FloatArray,
        v: FloatArray,
        ke: float,
        pe: float,
        work: FloatArray,
        boundary: float,
        collision: float = 0.0,
        tension: FloatArray | None = None,
    ) -> None:
        """Record one row: ``x, v (n, d)``, ``work (nforces,)``, ``tension
        (nconstraints,)``."""
        if self.size == self.t.shape[0]:
            self._grow()
        i = self.size
        self.t[i] = t
        self.x[i] = x
        self.v[i] = v
        self.kinetic[i] = ke
        self.potential[i] = pe
        self.work[i] = work
        self.boundary[i] = boundary
        self.collision[i] = collision
        self.tension[i] = 0.0 if tension is None else tension
        self.size += 1

    def last_time(self) -> float | None:
        """The time of the last recorded row (None before the first)."""
        return float(self.t[self.size - 1]) if self.size else None

    def column(self, name: str) -> NDArray[Any]:
        """A copy of the recorded rows of one column (``t``, ``x``, ``work``, ...)."""
        return np.array(getattr(self, name)[: self.size])

    def state(self) -> dict[str, Any]:
        """The recorded rows, as arrays named ``rec_<column>`` (views, not copies)."""
        return {f"rec_{name}": getattr(self, name)[: self.size] for name in _COLUMNS}

    @classmethod
    def from_state(
        cls, st: dict[str, Any], n: int, d: int, nforces: int, nconstraints: int = 0
    ) -> Recorder:
        """The recorder that :meth:`state` described, with room to go on."""
        k = len(st["rec_t"])
        rec = cls(n, d, nforces, max(k, 2) * 2, nconstraints)
        for name in _COLUMNS:
            if f"rec_{name}" in st:  # (older checkpoints have no collision column)
                getattr(rec, name)[:k] = np.asarray(st[f"rec_{name}"], dtype=float)
            else:
                getattr(rec, name)[:k] = 0.0
        rec.size = k
        return rec


def grown(a: NDArray[Any], factor: int = 4) -> NDArray[Any]:
    """``a`` in a buffer ``factor`` times as long (the rows past its own are zero):
    how the compiled executors' records and logs grow between their kernel calls."""
    out = np.zeros((factor * a.shape[0], *a.shape[1:]), dtype=a.dtype)
    out[: a.shape[0]] = a
    return out

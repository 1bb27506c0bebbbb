"""Contacts between particles: hard spheres (disks in 2-D, rods in 1-D).

:class:`Collisions` turns them on with a normal restitution ``e`` in [0, 1]
(one for all pairs, or one per pair of named groups). A
particle with a radius (``System.r``) is a sphere; a particle of radius zero is
a point and collides with nothing. The numpy driver finds each contact at its
exact time inside the step (the first touch of the pair's cubics,
:mod:`vecmech.pair_roots`), advances the system to it with the integrator,
applies the impulse and finishes the step, as for walls.

The contact law is plain arithmetic, defined once (:func:`normal_impulse`): with
``n`` the unit vector from ``i`` to ``j`` and ``u = (v_j - v_i) · n`` the normal
closing speed (negative when they approach), the impulse on ``j`` is ``J n``,
on ``i`` it is ``-J n``, with ``J = -(1 + e) u m_i m_j / (m_i + m_j)``: the
normal relative velocity becomes ``-e u``, momentum is kept, and the kinetic
energy falls by ``(1 - e²) u² m_i m_j / (2 (m_i + m_j))``, never rises. A
particle resting on a wall takes no impulse along the wall's normal (the wall
takes it): there its inverse mass is zero.

Spheres that come to rest on each other under a force that presses them
together (the Zeno cascade of ``e < 1``: a bounce shorter than ``rest_fraction``
of a step, by the walls' rule :func:`vecmech.boundaries.settles`) rest in
contact: the driver keeps them at their distance with no normal relative
velocity (moving each by its inverse mass, so a ball on a ball on the floor is
held by the floor), until the forces and the sliding pull them apart.

Contacts at one instant (a cradle, a break shot, a chain) are resolved one pair
at a time, sweep after sweep in a fixed order, over every pair that touches then
(to :data:`TOUCH` of its reach) and approaches, until none approaches: the
outcome is deterministic, each impulse takes energy or keeps it, and touching
particles at rest stay at rest.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import ValidationError
from .pair_roots import TOUCH
from .system import System, check_restitution

__all__ = [
    "SMALL",
    "TOUCH",
    "Collisions",
    "close_pairs",
    "normal_impulse",
    "overlapping_boxes",
    "speed_changes",
]

FloatArray = NDArray[np.float64]


def normal_impulse(u: Any, e: float, wi: Any, wj: Any) -> Any:
    """The normal impulse ``J`` (N s) of a contact with closing speed ``u < 0``
    and restitution ``e`` between inverse masses ``wi = 1 / m_i`` and ``wj``
    (along the normal: zero for a particle a wall holds there); floats or arrays."""
    return -(1.0 + e) * u / (wi + wj)


def speed_changes(u: Any, e: float, wi: Any, wj: Any) -> tuple[Any, Any]:
    """The normal speed changes of ``i`` (against ``n``) and ``j`` (along ``n``) of
    that impulse, ``J wi`` and ``J wj``, by the fractions ``wi / (wi + wj)``: equal
    masses exchange ``(1 + e) |u| / 2`` exactly (a cradle keeps its exact speeds),
    and a particle of inverse mass zero does not move."""
    k = -(1.0 + e) * u
    return k * (wi / (wi + wj)), k * (wj / (wi + wj))


@dataclass
class Collisions:
    """Hard-sphere contacts among the particles with a radius.

    Parameters
    ----------
    restitution : float
        ``e`` in [0, 1]: the ratio of the normal relative speed after a contact
        to that before; 1 is elastic, 0 makes the pair move together along ``n``.
    particles : sequence of str, optional
        Only these particles collide (with each other); default all that have a
        radius.
    rest_fraction : float
        A bounce between two spheres whose flight time would be below this
        fraction of ``dt`` ends in rest in contact (as on walls).
    groups : mapping of str to sequence of str, optional
        Named groups of colliding particles (a particle in one group at most),
        for ``pairs``.
    pairs : mapping of (str, str) to float, optional
        The restitution between two groups (the order of the two names does not
        matter; a group may be named twice, for its contacts among its own).
        Every other pair has ``restitution``.

    Examples
    --------
    Rubber balls that bounce less off each other than off steel ones::

        Collisions(0.9, groups={"steel": ["a", "b"], "rubber": ["c", "d"]},
                   pairs={("rubber", "rubber"): 0.5})
    """

    restitution: float = 1.0
    particles: Sequence[str] | None = None
    rest_fraction: float = 1e-6
    groups: Mapping[str, Sequence[str]] | None = None
    pairs: Mapping[tuple[str, str], float] | None = None
    #: Indices of the particles that collide, shape (c,) (set by :meth:`bind`).
    rows: NDArray[np.intp] = field(init=False, default_factory=lambda: np.zeros(0, np.intp))
    #: Each particle's group, shape (n,): 0 for none, ``k`` for the ``k``-th of
    #: ``groups`` (set by :meth:`bind`).
    group: NDArray[np.int64] = field(init=False, default_factory=lambda: np.zeros(0, np.int64))
    #: The restitution between groups, shape (g + 1, g + 1), symmetric; row and
    #: column 0 are the particles in no group (set by :meth:`bind`).
    table: FloatArray = field(init=False, default_factory=lambda: np.ones((1, 1)))

    def bind(self, system: System, label: str = "collisions") -> None:
        """Check the collisions against ``system``: restitution, names, groups, overlaps."""
        self.restitution = check_restitution(self.restitution, f"{label}.restitution")
        rest = self.rest_fraction
        if not (isinstance(rest, (int, float)) and math.isfinite(rest) and rest >= 0):
            raise ValidationError(
                f"{label}.rest_fraction", f"must be a finite number >= 0, got {rest!r}"
            )
        rows = (
            np.arange(system.n, dtype=np.intp)
            if self.particles is None
            else system.indices(list(self.particles), f"{label}.particles")
        )
        self.rows = rows[system.r[rows] > 0]
        if self.rows.size == 0:
            raise ValidationError(
                f"{label}",
                "no particle has a radius: give the particles that collide a radius > 0",
            )
        self.group, self.table = _group_table(self, system, label)
        _refuse_overlaps(system, self.rows, label)

    def between(self, i: int, j: int) -> float:
        """The restitution between particles ``i`` and ``j`` (after :meth:`bind`)."""
        return float(self.table[self.group[i], self.group[j]])


def _group_table(
    col: Collisions, system: System, label: str
) -> tuple[NDArray[np.int64], FloatArray]:
    """Each particle's group ``(n,)`` and the restitution between groups ``(g + 1,
    g + 1)`` from ``col.groups`` and ``col.pairs``."""
    groups = dict(col.groups or {})
    group = _group_of(groups, system, col.rows, label)
    table = np.full((len(groups) + 1, len(groups) + 1), col.restitution)
    index = {name: k for k, name in enumerate(groups, start=1)}
    seen: set[frozenset[str]] = set()
    for key, e in dict(col.pairs or {}).items():
        f = f"{label}.pairs[{key!r}]"
        if not (isinstance(key, tuple) and len(key) == 2):
            raise ValidationError(f, "a pair is two group names")
        for name in key:
            if name not in index:
                raise ValidationError(f, f"unknown group {name!r}: name one of {list(index)}")
        if frozenset(key) in seen:
            raise ValidationError(f, "this pair of groups is given twice")
        seen.add(frozenset(key))
        a, b = index[key[0]], index[key[1]]
        table[a, b] = table[b, a] = check_restitution(e, f)
    return group, table


def _group_of(
    groups: dict[str, Sequence[str]], system: System, rows: NDArray[np.intp], label: str
) -> NDArray[np.int64]:
    """Each particle's group ``(n,)``, 0 for none, ``k`` for the ``k``-th of
    ``groups``: every member one of the colliding ``rows``, in one group only."""
    group = np.zeros(system.n, np.int64)
    colliding = np.zeros(system.n, bool)
    colliding[rows] = True
    names = list(groups)
    for k, (name, members) in enumerate(groups.items(), start=1):
        f = f"{label}.groups.{name}"
        if isinstance(members, str) or not isinstance(members, Sequence):
            raise ValidationError(f, f"must be a list of particle names, got {members!r}")
        for m, row in enumerate(system.indices(list(members), f).tolist()):
            who = system.names[row]
            if not colliding[row]:
                why = f"it has no radius, or {label}.particles leaves it out"
                raise ValidationError(f"{f}[{m}]", f"{who!r} does not collide ({why})")
            if group[row] not in (0, k):
                other = names[group[row] - 1]
                raise ValidationError(f"{f}[{m}]", f"{who!r} is in group {other!r} already")
            group[row] = k
    return group


#: Up to this many spheres, pairs are found by numpy over all pairs (no compiled
#: kernel to load: a small run starts in a fraction of a second). Measured
#: (benchmark row 13c, two runs): at 64 spheres numpy's all pairs take 0.6-0.7
#: ms a call and the compiled sweep 15-16 µs, and loading the sweep costs a
#: fresh process 1.6 s, so numpy is the quicker for runs of up to 2,000-2,800
#: steps; at 128 spheres (1.5-2.2 ms a call) only up to 700-1,100.
SMALL = 64


def close_pairs(
    x: FloatArray, r: FloatArray, rows: NDArray[np.intp], slack: float
) -> tuple[NDArray[np.intp], NDArray[np.intp], FloatArray]:
    """The pairs among ``rows`` whose distance at ``x (n, d)`` is at most
    ``(r_i + r_j)(1 + slack)``: indices ``i < j`` (into ``x``), in order, and the
    distances, each shape ``(m,)``."""
    if rows.size < 2:
        empty = np.zeros(0, np.intp)
        return empty, empty, np.zeros(0)
    pts, grow = x[rows], (r[rows] * (1 + slack))[:, None]
    a, b = overlapping_boxes(pts - grow, pts + grow)
    i, j = rows[np.minimum(a, b)], rows[np.maximum(a, b)]
    dist = np.sqrt(np.sum((x[j] - x[i]) ** 2, axis=1))
    keep = dist <= (r[i] + r[j]) * (1 + slack)
    order = np.lexsort((j[keep], i[keep]))
    return i[keep][order], j[keep][order], dist[keep][order]


def overlapping_boxes(lo: FloatArray, hi: FloatArray) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """The pairs of axis-aligned boxes ``lo, hi (m, d)`` that overlap, ``first <
    second`` (in no set order): over all pairs with numpy up to :data:`SMALL`
    boxes, by the compiled sweep and prune (:mod:`vecmech.compiled.pair_search`) above."""
    m = lo.shape[0]
    if m > SMALL:
        from .compiled.pair_search import overlapping_boxes as sweep

        a, b = sweep(lo, hi)
        return a.astype(np.intp), b.astype(np.intp)
    a, b = np.triu_indices(m, 1)
    apart = np.any((lo[b] > hi[a]) | (lo[a] > hi[b]), axis=1)
    return a[~apart], b[~apart]


def _refuse_overlaps(system: System, rows: NDArray[np.intp], label: str) -> None:
    i, j, dist = close_pairs(system.x, system.r, rows, 0.0)
    over = dist < (system.r[i] + system.r[j]) * (1 - TOUCH)
    if over.any():
        k = int(np.argmax(over))
        a, b = system.names[int(i[k])], system.names[int(j[k])]
        raise ValidationError(
            label,
            f"particles {a!r} and {b!r} overlap at the start: their distance "
            f"{dist[k]:.6g} m is less than the sum of their radii "
            f"{system.r[i[k]] + system.r[j[k]]:.6g} m",
        )

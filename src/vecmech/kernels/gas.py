"""The compiled gas: hard spheres in free flight in a box, contact by contact inside each step.

With no force the path of every particle over a step is its straight line (the
step's cubic interpolant is that line, and every method steps it exactly), so
the numpy driver's step with exact contacts reduces to event-driven molecular
dynamics (Alder & Wainwright 1959; the cell scheme as in Rapaport, *The Art of
Molecular Dynamics Simulation*, 2004). Each particle's next event (a contact
with a sphere in its own or an adjacent cell, a wall, the crossing into another
cell) is a leaf of a tournament tree (a complete binary tree whose inner nodes
hold the earlier of their two children's events: Knuth, *The Art of Computer
Programming* 3, section 5.4.1), so a changed event replays one path of fixed
length to the root without a branch and no stale entries pile up; the earliest
is resolved and only the particles it changed predict again. A particle's pair
search reaches only to its own next wall contact or cell crossing, where it
predicts again, and a candidate is searched only if it may touch before the
earliest event found so far. Between events particles are advanced lazily
(each keeps the time its position is at). The calendar runs on across the
fixed steps; at a step's end the state is recorded (each particle where its
line has it) as the driver records it, and a kernel call ends with every
particle moved to its clock.
The inner functions are compiled into the event loop (``forceinline``), once
for each dimension of space (:func:`axes`: their loops over the axes are of a
known count and the state carries no padding), and the choices in the hottest
ones are made without branches, which the processor cannot predict for a gas.

The definitions are the driver's: the pair's first touch
(:func:`vecmech.pair_roots.touch`, on the line's coefficients), the impulse
(:func:`vecmech.collisions.speed_changes`) and the wall's rule
(:func:`vecmech.boundaries.reflected`). A wall contact puts the particle on
the wall (``(wall - x) / v`` is the line's crossing, as the cubic's is). Cells
are at least the largest diameter wide, so a pair in contact is always in
adjacent cells; a layer of empty cells around the box spares the search its
edge tests. A contact's time is reckoned from the particle's own clock on its
line, where the driver's is reckoned from the step's start on the step's cubic:
the same contacts, their times and the states agree to rounding (tested: 1e-13 s,
1e-12 of the box and of the fastest speed), not to the bit. Contacts at one
instant are taken one at a time in (time, particle) order; the driver sweeps
them in pair order, so the two agree where the order cannot matter (a head-on,
a cradle), not in a rack. On
import, the disk cache of this module is dropped if it was built from other
definitions than today's (:data:`COMPILED_FROM`, see :mod:`.cache`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numba.extending import register_jitable

from ..boundaries import reflected
from ..collisions import speed_changes
from ..compiled.pair_search import _touch
from ..pair_roots import NO_TOUCH, scratch
from .cache import BARE, drop_stale_cache
from .walls import MAX_SEGMENTS  # noqa: F401  (importing it makes the contact rules compilable)

__all__ = ["COMPILED_FROM", "DONE", "FULL", "MORE", "advance", "axes"]

#: The sources compiled into these kernels besides this file.
COMPILED_FROM = (
    "../compiled/pair_search.py",
    "../pair_roots.py",
    "../collisions.py",
    "../boundaries.py",
)

register_jitable(error_model="numpy")(speed_changes)

#: :func:`advance`'s outcomes: the run ended; call again; a log is full (grow it
#: and call again: the run goes on from the instant it stopped at).
DONE, MORE, FULL = 0, 1, 2
_NONE, _PAIR, _WALL, _CELL = 0, 1, 2, 3


def axes(d: int) -> np.ndarray:
    """The token of a ``d``-dimensional space that :func:`advance` takes: an array
    of ``d`` dimensions (its one value unused), so that the kernel is compiled
    once for each dimension and its loops over the axes (``ax.ndim``) have a
    count known when it is compiled."""
    return np.zeros((1,) * d)


@njit(forceinline=True, **BARE)
def _before(t, i, u, j):  # type: ignore[no-untyped-def]
    """Whether an event at ``t`` of particle ``i`` comes before one at ``u`` of ``j``
    (ties: the lower index), without a branch."""
    return (t < u) | ((t == u) & (i < j))


@njit(forceinline=True, **BARE)
def _update(i, t, tree):  # type: ignore[no-untyped-def]
    """Give particle ``i`` the event time ``t`` and replay its path to the root.

    The tree ``(winners, their times (2 P,))`` is a tournament over ``P`` leaves
    (a power of two, at least ``n``): leaf ``P + i`` is particle ``i``, each
    inner node ``k`` holds the earlier of its two children's events and node 1
    the earliest; the padding leaves hold particle ``n`` at ``inf``. A node
    keeps its winner's time beside it, so that the loads of a replay do not wait
    on each other."""
    win, wtime = tree
    k = win.shape[0] // 2 + i
    wtime[k] = t
    w, tw = i, t
    while k > 1:
        s = win[k ^ 1]
        ts = wtime[k ^ 1]
        earlier = _before(ts, s, tw, w)
        w = s if earlier else w
        tw = ts if earlier else tw
        k >>= 1
        win[k] = w
        wtime[k] = tw


@njit(cache=True)
def _new_tree(n):  # type: ignore[no-untyped-def]
    """An (unfilled) tree for ``n`` particles: winners and their times, ``(2 P,)``
    for the least power of two ``P`` of at least ``max(n, 2)`` leaves."""
    leaves = 1
    while leaves < max(n, 2):
        leaves *= 2
    return np.empty(2 * leaves, np.int64), np.empty(2 * leaves)


@njit(**BARE)
def _reset(tree, n):  # type: ignore[no-untyped-def]
    """Every one of the ``n`` particles' events at ``inf`` (ties: the lower index
    wins), the padding leaves' particle ``n``."""
    win, wtime = tree
    half = win.shape[0] // 2
    for k in range(half):
        win[half + k] = min(k, n)
        wtime[half + k] = math.inf
    for k in range(half - 1, 0, -1):
        win[k] = min(win[2 * k], win[2 * k + 1])
        wtime[k] = math.inf


@njit(cache=True)
def _grid(x, r, coll, lo, hi, g):  # type: ignore[no-untyped-def]
    """Cells at least the largest diameter wide (at most about four per sphere)
    along the ``d`` axes, with a layer of empty cells around them: fills ``nc``,
    ``size``, ``stride`` (d,) and the flat offsets of a cell's ``3**d``
    neighbours (itself included) in ``g``; returns the number of cells, the
    empty layer included."""
    nc, size, stride, offsets = g
    rmax = 0.0
    count = 0
    for i in range(x.shape[0]):
        if coll[i]:
            rmax = max(rmax, r[i])
            count += 1
    cap = max(64, 4 * count)
    d = lo.shape[0]
    total = 1
    for k in range(d):
        nc[k] = max(1, math.floor((hi[k] - lo[k]) / (2.0 * rmax * (1.0 + 1e-9))))
        total *= nc[k]
    while total > cap:
        total = 1
        for k in range(d):
            nc[k] = max(1, nc[k] // 2)
            total *= nc[k]
    s = 1
    for k in range(d):
        size[k] = (hi[k] - lo[k]) / nc[k]
        stride[k] = s
        s *= nc[k] + 2
    for o in range(3**d):
        q = o
        offsets[o] = 0
        for k in range(d):
            offsets[o] += (q % 3 - 1) * stride[k]
            q //= 3
    return s


@njit(forceinline=True, **BARE)
def _flat(ax, i, ck, stride):  # type: ignore[no-untyped-def]
    """The flat index of particle ``i``'s cell (its indices ``ck[i] (d,)``, counted
    inside the empty layer)."""
    flat = 0
    for k in range(ax.ndim):
        flat += (ck[i, k] + 1) * stride[k]
    return flat


@njit(forceinline=True, **BARE)
def _link(i, c, cells):  # type: ignore[no-untyped-def]
    """Put particle ``i`` first in cell ``c``'s list."""
    head, nxt, prv, cell, _ = cells
    cell[i] = c
    prv[i] = -1
    nxt[i] = head[c]
    if head[c] >= 0:
        prv[head[c]] = i
    head[c] = i


@njit(forceinline=True, **BARE)
def _unlink(i, cells):  # type: ignore[no-untyped-def]
    """Take particle ``i`` out of its cell's list."""
    head, nxt, prv, cell, _ = cells
    if prv[i] >= 0:
        nxt[prv[i]] = nxt[i]
    else:
        head[cell[i]] = nxt[i]
    if nxt[i] >= 0:
        prv[nxt[i]] = prv[i]


@njit(**BARE)
def _fill(ax, x, coll, lo, g, cells):  # type: ignore[no-untyped-def]
    """Every colliding particle into the cell its position is in."""
    nc, size, stride, _ = g
    head, _, _, _, cellk = cells
    for c in range(head.shape[0]):
        head[c] = -1
    for i in range(x.shape[0]):
        if coll[i]:
            for k in range(ax.ndim):
                c = math.floor((x[i, k] - lo[k]) / size[k])
                cellk[i, k] = min(max(c, 0), nc[k] - 1)
            _link(i, _flat(ax, i, cellk, stride), cells)


@njit(forceinline=True, **BARE)
def _may_touch(ax, i, j, now, horizon, within, x, v, r, tl, c):  # type: ignore[no-untyped-def]
    """Whether the pair may touch within ``within`` (a fraction) of ``horizon``
    from ``now``: a pair apart that separates, passes wider than its reach, or
    cannot close the gap in that time does not (necessary conditions on straight
    lines, with margins; the search decides the rest). Particle ``i`` is at
    ``now``, ``j`` at ``tl[j]``. Decided without branches. Leaves the pair's
    separation from ``now`` over ``horizon`` in ``c (d, 4)`` as the step's
    coefficients for the search (a line: its quadratic and cubic terms stay zero)."""
    dd = 0.0
    dv = 0.0
    vv = 0.0
    for k in range(ax.ndim):
        a = x[j, k] + v[j, k] * (now - tl[j]) - x[i, k]
        u = horizon * (v[j, k] - v[i, k])
        c[k, 0], c[k, 1] = a, u
        dd += a * a
        dv += a * u
        vv += u * u
    reach = (r[i] + r[j]) * (1.0 + 1e-6)
    reach2 = reach * reach
    touching = dd <= reach2  # (the search decides)
    closing = dv < 0.0
    narrow = dd * vv - dv * dv <= reach2 * vv  # its line passes within the reach
    gap = math.sqrt(dd) - reach
    reachable = vv * (within * within) >= gap * gap
    return touching | (closing & narrow & reachable)


@njit(forceinline=True, **BARE)
def _own_event(ax, i, now, x, v, coll, lo, hi, g, cellk):  # type: ignore[no-untyped-def]
    """Particle ``i``'s next wall contact or (if it collides) cell crossing, from
    its line (it is at ``now``): ``(time, kind, code)``, code 2 axis + side (a
    wall) or 2 axis + 1 up, 0 down (a crossing); the outermost cells reach the
    walls. Along each axis the wall, then the crossing; the earliest wins, the
    first found on a tie (chosen without branches)."""
    nc, size, _, _ = g
    best, kind, code = math.inf, _NONE, 0
    for k in range(ax.ndim):
        u = v[i, k]
        up, down = u > 0.0, u < 0.0
        moving = up | down
        tw = now + ((hi[k] if up else lo[k]) - x[i, k]) / u
        face = 2 * k + int(up)
        edge = lo[k] + (cellk[i, k] + int(up)) * size[k]
        tc = now + (edge - x[i, k]) / u
        inner = coll[i] & ((up & (cellk[i, k] < nc[k] - 1)) | (down & (cellk[i, k] > 0)))
        wall = moving & (tw < best)
        best = tw if wall else best
        kind = _WALL if wall else kind
        code = face if wall else code
        cross = inner & (tc < best)  # (inner: moving along the axis)
        best = max(tc, now) if cross else best
        kind = _CELL if cross else kind
        code = face if cross else code
    return best, kind, code


@njit(forceinline=True, **BARE)
def _predict(i, now, last, state, g, cells, ev, tree):  # type: ignore[no-untyped-def]
    """Particle ``i``'s next event up to ``last`` (it is at ``now``), put in the tree.

    Its pair contacts are searched only up to its own next wall contact or cell
    crossing (after which it predicts again), among the spheres in its own and
    the adjacent cells that may touch it before the earliest event found so far
    (:func:`_may_touch`). ``ev``: (kind, code, partner's count, the particles'
    counts of impulses, scratch ``(d, 4)``, the search's memory
    (:func:`vecmech.pair_roots.scratch`)); the event's time is the tree's."""
    ax, x, v, r, coll, tl, lo, hi = state
    ev_kind, ev_code, ev_ver, ncoll, c, work = ev
    head, nxt, _, cell, _ = cells
    offsets = g[3]
    best, kind, code = _own_event(ax, i, now, x, v, coll, lo, hi, g, cells[4])
    ver = 0
    horizon = min(best, last) - now
    if coll[i] and horizon > 0.0:
        within = 1.0
        base = cell[i]
        for o in range(offsets.shape[0]):
            j = head[base + offsets[o]]
            while j >= 0:
                if j != i and _may_touch(ax, i, j, now, horizon, within, x, v, r, tl, c):
                    s = _touch(c, r[i] + r[j], work)
                    if s >= 0.0 and s < NO_TOUCH:
                        tp = now + s * horizon
                        if tp < best:
                            best, kind, code, ver = max(tp, now), _PAIR, j, ncoll[j]
                            within = s  # (a later candidate must touch sooner)
                j = nxt[j]
    if best > last:
        best, kind = math.inf, _NONE
    ev_kind[i], ev_code[i], ev_ver[i] = kind, code, ver
    _update(i, best, tree)


@njit(forceinline=True, **BARE)
def _move(ax, i, t, x, v, tl):  # type: ignore[no-untyped-def]
    """Advance particle ``i`` along its line to time ``t``."""
    for k in range(ax.ndim):
        x[i, k] += v[i, k] * (t - tl[i])
    tl[i] = t


@njit(**BARE)
def _move_all(ax, t, x, v, tl):  # type: ignore[no-untyped-def]
    """Advance every particle along its line to time ``t``."""
    for i in range(x.shape[0]):
        _move(ax, i, t, x, v, tl)


@njit(forceinline=True, **BARE)
def _collide(ax, i, j, t, x, v, m, e, logs, counters, energy, ncoll):  # type: ignore[no-untyped-def]
    """The impulse between ``i`` and ``j`` (both at ``t``) if they approach, logged
    and booked (the caller made room in the log). ``e``: each particle's group
    ``(n,)`` and the restitution between groups ``(g + 1, g + 1)``."""
    _, _, _, _, ct, ci, cj, cJ, cn = logs
    sep = 0.0
    for k in range(ax.ndim):
        sep += (x[j, k] - x[i, k]) ** 2
    sep = math.sqrt(sep)
    u = 0.0
    for k in range(ax.ndim):
        u += (v[j, k] - v[i, k]) * ((x[j, k] - x[i, k]) / sep)
    if not u < 0.0:
        return
    q = counters[3]
    before = 0.0
    after = 0.0
    for k in range(ax.ndim):
        before += m[i] * v[i, k] ** 2 + m[j] * v[j, k] ** 2
    group, table = e
    # (one restitution for all: no loads of the two groups, which may miss the cache)
    ee = table[0, 0] if table.shape[0] == 1 else table[group[i], group[j]]
    dvi, dvj = speed_changes(u, ee, 1.0 / m[i], 1.0 / m[j])
    sign = 1.0 if i < j else -1.0  # (the log's normal runs from the first to the second)
    for k in range(ax.ndim):
        nk = (x[j, k] - x[i, k]) / sep
        v[i, k] -= dvi * nk
        v[j, k] += dvj * nk
        cn[q, k] = sign * nk
        after += m[i] * v[i, k] ** 2 + m[j] * v[j, k] ** 2
    ct[q], ci[q], cj[q] = t, min(i, j), max(i, j)
    cJ[q] = dvj * m[j]
    counters[3] += 1
    energy[1] += 0.5 * (after - before)
    ncoll[i] += 1
    ncoll[j] += 1


@njit(forceinline=True, **BARE)
def _bounce(i, code, t, x, v, m, lo, hi, ew, logs, counters, energy, ncoll):  # type: ignore[no-untyped-def]
    """Particle ``i`` (at ``t``) on the wall ``code`` (2 axis + side): put on it,
    reflected, logged and booked (the caller made room in the log)."""
    wt, wp, ww, wv, _, _, _, _, _ = logs
    k, side = code // 2, code % 2
    q = counters[2]
    d = wv.shape[2]
    for a in range(d):
        wv[q, 0, a] = v[i, a]
    x[i, k] = lo[k] if side == 0 else hi[k]
    u = v[i, k]
    v[i, k] = reflected(u, ew, side)
    for a in range(d):
        wv[q, 1, a] = v[i, a]
    wt[q], wp[q], ww[q] = t, i, code
    counters[2] += 1
    energy[0] += 0.5 * m[i] * (v[i, k] ** 2 - u * u)
    ncoll[i] += 1


@njit(forceinline=True, **BARE)
def _cross(ax, i, code, stride, cells):  # type: ignore[no-untyped-def]
    """Move particle ``i`` into the adjacent cell through face ``code`` (2 axis +
    1 upward, 0 downward)."""
    cellk = cells[4]
    k, up = code // 2, code % 2
    _unlink(i, cells)
    cellk[i, k] += 1 if up == 1 else -1
    _link(i, _flat(ax, i, cellk, stride), cells)


@njit(**BARE)
def _events_until(t1, last, state, m, ew, e, g, cells, ev, tree, logs, counters, energy):  # type: ignore[no-untyped-def]
    """Resolve every event up to ``t1``, earliest first. Returns -1.0, or the time
    of the contact a full log has no room for (nothing at it is done yet)."""
    ax, x, v, _, _, tl, lo, hi = state
    ev_kind, ev_code, ev_ver, ncoll, _, _ = ev
    win, wtime = tree
    while True:
        i = win[1]
        t = wtime[1]
        if not t <= t1:
            return -1.0
        kind, code = ev_kind[i], ev_code[i]
        stale = kind == _PAIR and ncoll[code] != ev_ver[i]  # the partner turned since
        if not stale and (
            (kind == _PAIR and counters[3] == logs[4].shape[0])
            or (kind == _WALL and counters[2] == logs[0].shape[0])
        ):
            return t
        _move(ax, i, t, x, v, tl)
        j = -1  # (a stale pair event is only predicted again)
        if kind == _PAIR and not stale:
            j = code
            _move(ax, j, t, x, v, tl)
            _collide(ax, i, j, t, x, v, m, e, logs, counters, energy, ncoll)
        elif kind == _WALL:
            _bounce(i, code, t, x, v, m, lo, hi, ew, logs, counters, energy, ncoll)
        elif kind == _CELL:
            _cross(ax, i, code, g[2], cells)
        for q in range(1 if j < 0 else 2):  # (one call site: the search is compiled inline)
            _predict(j if q == 1 else i, t, last, state, g, cells, ev, tree)


@njit(**BARE)
def _calendar(now, last, state, g, cells, ev, tree):  # type: ignore[no-untyped-def]
    """Every particle (all at ``now``) into its cell, its next event predicted, the tree built."""
    ax, x, _, _, coll, tl, lo, _ = state
    n = x.shape[0]
    for i in range(n):
        tl[i] = now
    _reset(tree, n)
    _fill(ax, x, coll, lo, g, cells)
    for i in range(n):
        _predict(i, now, last, state, g, cells, ev, tree)


@njit(**BARE)
def _record(t, x, v, tl, energy, records, counters):  # type: ignore[no-untyped-def]
    """A row of the records: every particle where its line has it at ``t``."""
    rec_t, rec_x, rec_v, rec_w, rec_c = records
    row = counters[1]
    rec_t[row] = t
    for i in range(x.shape[0]):
        for k in range(rec_x.shape[2]):
            rec_x[row, i, k] = x[i, k] + v[i, k] * (t - tl[i])
            rec_v[row, i, k] = v[i, k]
    rec_w[row] = energy[0]
    rec_c[row] = energy[1]
    counters[1] += 1


@njit(cache=True, error_model="numpy")
def advance(  # type: ignore[no-untyped-def]
    ax, x, v, m, r, coll, lo, hi, ew, e, ends, records, logs, clock, counters, energy, limit
):
    """Step the gas from ``clock[0]`` for at most ``limit`` steps.

    Parameters
    ----------
    ax : ndarray
        The space's token, :func:`axes` of ``d``.
    x, v : ndarray, shape (n, d)
        The state at ``clock[0]`` (in place).
    m, r : ndarray, shape (n,)
    coll : ndarray of bool, shape (n,)
        Which particles collide.
    lo, hi : ndarray, shape (d,)
        The box (finite).
    ew : float
        The walls' restitution.
    e : tuple
        The pairs' restitution: each particle's group ``(n,)`` (0: none) and the
        restitution between groups ``(g + 1, g + 1)`` (symmetric).
    ends : tuple
        ``(dt, t_end, max_steps, every)``: ``every`` 0 records the ends only.
    records : tuple
        ``t (R,)``, ``x, v (R, n, d)``, walls' and collisions' work ``(R,)``.
    logs : tuple
        Wall contacts ``t, particle, wall code (2 axis + side), velocities
        before and after (L, 2, d)``; collisions ``t, first, second, impulse
        (C,)`` and ``normal (C, d)``.
    clock : ndarray, shape (1,)
        The time now (inside a step after a full log).
    counters : ndarray of int, shape (4,)
        Steps, recorded rows, wall contacts and collisions so far.
    energy : ndarray, shape (2,)
        The walls' and the collisions' work so far (J).

    Returns
    -------
    int
        :data:`DONE`, :data:`MORE` (``limit`` steps taken, or the record buffer is
        full) or :data:`FULL` (a log is: the run stopped at the contact it has no
        room for, at ``clock[0]``).
    """
    dt, t_end, max_steps, every = ends
    n, d = x.shape
    if ax.ndim != d:
        raise ValueError("advance: the token of space has another dimension than the state")
    last = min(t_end, max_steps * dt)
    clocks = np.empty(n)  # (the time each particle's position is at)
    state = (ax, x, v, r, coll, clocks, lo, hi)
    g = (np.empty(d, np.int64), np.empty(d), np.empty(d, np.int64), np.empty(3**d, np.int64))
    ncells = _grid(x, r, coll, lo, hi, g)
    cells = (np.empty(ncells, np.int64), np.empty(n, np.int64), np.empty(n, np.int64),
             np.empty(n, np.int64), np.empty((n, d), np.int64))  # fmt: skip
    ev = (np.zeros(n, np.int64), np.zeros(n, np.int64), np.zeros(n, np.int64),
          np.zeros(n, np.int64), np.zeros((d, 4)), scratch())  # fmt: skip
    tree = _new_tree(n)
    _calendar(clock[0], last, state, g, cells, ev, tree)
    code = MORE
    for _ in range(limit):
        steps = counters[0]
        if steps >= max_steps or clock[0] >= t_end:
            code = DONE
            break
        if counters[1] + 1 > records[0].shape[0]:
            break
        t1 = min((steps + 1) * dt, t_end)
        stopped = _events_until(t1, last, state, m, ew, e, g, cells, ev, tree, logs, counters,
                                energy)  # fmt: skip
        if stopped >= 0.0:
            clock[0] = stopped
            code = FULL
            break
        counters[0] += 1
        clock[0] = t1
        final = counters[0] >= max_steps or t1 >= t_end
        if final or (every > 0 and counters[0] % every == 0):
            _record(t1, x, v, clocks, energy, records, counters)
    _move_all(ax, clock[0], x, v, clocks)
    return code


drop_stale_cache(advance, modules=COMPILED_FROM)

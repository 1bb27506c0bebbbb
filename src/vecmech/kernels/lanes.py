"""Compiled (numba) kernels of the independent-particle path (see :mod:`vecmech.engine.fan`).

Design: *lanes*. A chunk of particles is integrated ``LANES`` at a time; each lane
holds one particle, and one branch-free loop over the lanes (which the compiler
turns into SIMD instructions) advances each lane by up to ``BLOCK`` steps (see
:data:`vecmech.engine.fan.BLOCK`) with its state in registers. A lane stops at the start
of the first step that needs a closer look (a possible event crossing, its end),
or after a record step; a scalar pass then writes the record, or takes the
stopped lane's step again with the same arithmetic, finds the event (or takes
the step through its wall contacts, :mod:`.walls`, logging each), writes the
outputs, and refills a lane whose particle ended with the next particle of the
chunk. Nothing is compacted, and the lane table stays in the first-level cache.

The problem's shape (the method, the kinds of the forces that need a work
quadrature, the event rule) is passed as compile-time constants
(:func:`numba.literally`), so each combination gets its own straight-line code
with no inner loops over forces. Every particle has three components in the
kernel (unused ones stay zero, which adds exact zeros to every sum). Each
combination compiles in seconds to a minute the first time it is used and is
then cached on disk.

The step is the method's own data, unrolled by :mod:`.steppers` (the numpy
steppers' arithmetic term for term, no fused multiply-add, no reassociation);
the event search and the re-step to an event follow the general driver's:
results agree with the numpy path to rounding (positions and velocities to the
bit, in the tests' problems).

Force model per particle: ``F = FC + S1 + S2 + S3`` (summed in that order), where
``FC`` is the sum of the uniform-gravity forces and ``Sk`` are up to three *work
slots*: field forces (:class:`vecmech.forces.FieldForce`: a constant force, the
drags, the Lorentz force), whose work is integrated with the method's own
quadrature. A slot's kind is its force's code (0: absent); its law is the force
module's own, reached through :func:`vecmech.kernels.laws.field_force`, with the
lane's coefficient (1, or the particle's charge) and the run's six parameters.

Kept in a module of their own so that numba's on-disk cache survives edits to the
Python around them.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import literally, njit, prange  # type: ignore[attr-defined]
from numba.extending import overload
from numpy.typing import NDArray

from ..compiled.roots import first_crossing, hermite, reach, unresolved
from ..roots import UNRESOLVED
from . import BOX_RULE
from .laws import literal_code
from .steppers import evaluations, forces, step, trapezoid, uses_trapezoid
from .walls import LOG_FULL, RUNAWAY, release, wall_step

FloatArray = NDArray[np.float64]

LANES = 16
#: The flag word's value when a chunk's contact log is full (see
#: :mod:`vecmech.engine.fan`: records overflowing set 1, a request to stop 2).
_LOG_FULL = 3


@njit(cache=True, error_model="numpy", inline="always")
def _row_along(EV, ev_axis, ev_n, T, row, ln):  # type: ignore[no-untyped-def]
    """:func:`_along` of the lane table's three rows from ``row``."""
    return _along(EV, ev_axis, ev_n, T[row, ln], T[row + 1, ln], T[row + 2, ln])


@njit(cache=True, error_model="numpy")
def _place(EV, ev_axis, ev_value, ev_n, x, y, z):  # type: ignore[no-untyped-def]
    """The event position: ``(x, y, z)`` put on the plane as
    :meth:`vecmech.events.Plane.place` puts it (the axis's coordinate set to the
    plane's value, or the projection along an oblique normal)."""
    if EV >= 3:
        g = (x * ev_n[0] + y * ev_n[1] + z * ev_n[2]) - ev_value
        return x - g * ev_n[0], y - g * ev_n[1], z - g * ev_n[2]
    if ev_axis == 0:
        return ev_value, y, z
    if ev_axis == 1:
        return x, ev_value, z
    return x, y, ev_value


# Rows of a chunk's lane table (one array, so that the compiler sees that the rows
# do not overlap and vectorises the step loop): the lane's state (x, v), the end of
# a flagged step (x1, v1, taken again in the scalar pass), the gravity force, 1/m,
# the slot masks, the work up to the state and over the flagged step, steps
# taken, the step of the next record, whether the event watches the lane, whether
# the lane holds a particle, whether it stopped: 1 at the start of a flagged step
# (a possible event or contact, the end), 2 after a record step.
_X, _V, _X1, _V1, _FC, _ON, _W, _DW = 0, 3, 6, 9, 12, 15, 18, 21
_IM, _S, _NR, _WAT, _LIVE, _FLAG = 24, 25, 26, 27, 28, 29
# with walls: the wall each component rests on (-1: none; see .walls), whether any
# does, the walls' work up to the state, the force evaluations beyond one a step
_R, _HELD, _BW, _NF = 30, 33, 34, 35
_NROWS = 36


@njit(cache=True, error_model="numpy", inline="always")
def _load(d, ln, i, x0, v0, m, FCn, by_mass, ONn, ev_rows, T, ID, rec):  # type: ignore[no-untyped-def]
    """Put particle ``i`` into lane ``ln`` (``i < 0``: empty the lane). The gravity
    force is ``FCn[i]``, or with ``by_mass`` ``m[i] * FCn[0]`` (one field on every
    particle: the same product as the force's own)."""
    ID[ln] = i
    T[_S, ln] = 0.0
    T[_NR, ln] = rec if rec > 0 else math.inf
    T[_WAT, ln] = 1.0 if i >= 0 and ev_rows[i] else 0.0
    T[_LIVE, ln] = 1.0 if i >= 0 else 0.0
    T[_IM, ln] = 1.0 if i < 0 else 1.0 / m[i]
    T[_HELD, ln] = 0.0
    T[_BW, ln] = 0.0
    T[_NF, ln] = 0.0
    for k in range(3):
        T[_R + k, ln] = -1.0
        T[_W + k, ln] = 0.0
        T[_DW + k, ln] = 0.0
        T[_ON + k, ln] = ONn[k, i] if i >= 0 and k < ONn.shape[0] else 0.0
        T[_X + k, ln] = 0.0
        T[_V + k, ln] = 0.0
        T[_FC + k, ln] = 0.0
    if i >= 0:
        for j in range(d):
            T[_X + j, ln] = x0[i, j]
            T[_V + j, ln] = v0[i, j]
            T[_FC + j, ln] = m[i] * FCn[0, j] if by_mass else FCn[i, j]


@njit(cache=True, error_model="numpy", inline="always")
def _record(d, ns, ln, i, T, every, rec_x, rec_v, rec_w, chunk):  # type: ignore[no-untyped-def]
    """Write lane ``ln``'s state (particle ``i``, at a record step) to its record row
    and add the work of its ``ns`` slots (a compile-time constant) to the chunk's
    sum; False when that row would be the buffers' last (kept for the final
    state): the buffers are too short, run again."""
    rr = int(T[_S, ln]) // every
    if rr >= rec_x.shape[0] - 1:
        return False
    for j in range(d):
        rec_x[rr, i, j] = T[_X + j, ln]
        rec_v[rr, i, j] = T[_V + j, ln]
    for k in range(ns):
        rec_w[chunk, rr, k] += T[_W + k, ln]
    rec_w[chunk, rr, 3] += T[_BW, ln]
    T[_NR, ln] += every
    return True


@njit(cache=True, error_model="numpy", inline="always")
def _lane(T, ln, S):  # type: ignore[no-untyped-def]
    """Lane ``ln``'s force parameters ``(fc, im, P1, P2, P3)``: the gravity force (a
    3-tuple), ``1 / m``, and each slot's law parameters ``(c, p0, .., p5)``, from
    the lane's coefficients and the run's slot parameters ``S = ((p0, .., p5), ...)``."""
    return (
        (T[_FC, ln], T[_FC + 1, ln], T[_FC + 2, ln]),
        T[_IM, ln],
        (T[_ON, ln], S[0][0], S[0][1], S[0][2], S[0][3], S[0][4], S[0][5]),
        (T[_ON + 1, ln], S[1][0], S[1][1], S[1][2], S[1][3], S[1][4], S[1][5]),
        (T[_ON + 2, ln], S[2][0], S[2][1], S[2][2], S[2][3], S[2][4], S[2][5]),
    )


@njit(cache=True, error_model="numpy", forceinline=True)
def _along(EV, ev_axis, ev_n, x, y, z):  # type: ignore[no-untyped-def]
    """The component of ``(x, y, z)`` along the event plane's normal: the axis's
    (a select) for a plane normal to an axis (``EV`` 1, 2), ``n · (x, y, z)``,
    summed in order as :meth:`vecmech.events.Plane.level` sums it, for an oblique
    one (``EV`` 3, 4)."""
    if EV >= 3:
        return x * ev_n[0] + y * ev_n[1] + z * ev_n[2]
    return x if ev_axis == 0 else (y if ev_axis == 1 else z)


@njit(cache=True, error_model="numpy", forceinline=True)
def _near(h, xa, va, xb, vb, lo, hi):  # type: ignore[no-untyped-def]
    """Whether a component may reach its low or high wall on the step from ``xa,
    va`` to ``xb, vb``: :func:`vecmech.roots.reach`, the bound the numpy driver's walls
    search with (an infinite wall is never near)."""
    g0, g1 = xa - lo, xb - lo
    a = (min(g0, g1) <= reach(h, va, vb, g0, g1)) & (lo > -math.inf)
    g0, g1 = hi - xa, hi - xb
    return a | ((min(g0, g1) <= reach(h, va, vb, g0, g1)) & (hi < math.inf))


@njit(cache=True, error_model="numpy", forceinline=True)
def _sub(METHOD, K1, K2, K3, EV, q, st):  # type: ignore[no-untyped-def]
    """One step of a lane in the vector loop, on its state ``st = (x, y, z, vx, vy,
    vz, w1, w2, w3, s, stop, after)`` held in registers. A lane whose step is
    flagged (a possible event, the end) keeps the state at that step's start and
    sets ``stop``, and the scalar pass takes that step again, with the same
    arithmetic; a record step is taken and the lane stops after it (``stop`` and
    ``after``). A stopped lane keeps its state (selects, not branches). ``q``: the
    run's and the lane's parameters. (Compiled once and inlined by the compiler;
    numba's own inlining of eight copies would take minutes to compile.)"""
    (dt, t_end, max_steps, nr, ev_axis, ev_value, ev_n, ev_down, ev_up, wat,
     fc, im, P1, P2, P3, lo, hi, held) = q  # fmt: skip
    x, y, z, vx, vy, vz, w1, w2, w3, s, stop, after = st
    ts = min(s * dt, t_end)
    tn = min((s + 1.0) * dt, t_end)
    h = tn - ts
    r = step(METHOD, K1, K2, K3, h, x, y, z, vx, vy, vz, fc, im, P1, P2, P3)
    sn = s + 1.0
    f = (sn >= max_steps) | (tn >= t_end)
    if EV == BOX_RULE:
        # a wall within reach of the step (the bound the walls' search uses), or a
        # particle resting on one: the scalar pass takes the step through its contacts
        near = _near(h, x, vx, r[0], r[3], lo[0], hi[0]) | _near(h, y, vy, r[1], r[4], lo[1], hi[1])
        f = f | near | _near(h, z, vz, r[2], r[5], lo[2], hi[2]) | held
    elif EV > 0:
        # (the components are picked by selects, not by a computed index or
        # branches, so that the compiler can still vectorise the loop)
        xa = _along(EV, ev_axis, ev_n, x, y, z)
        xb = _along(EV, ev_axis, ev_n, r[0], r[1], r[2])
        g0 = xa - ev_value
        g1 = xb - ev_value
        if EV == 2 or EV == 4:
            # the step rule looks at the step's ends only
            # (a step from on the plane too: the scalar pass has the first step's rule)
            c = (ev_down & (g0 > 0.0) & (g1 <= 0.0)) | (ev_up & (g0 <= 0.0) & (g1 > 0.0))
            c = c | (ev_down & (g0 == 0.0))
        else:
            # Could the particle have crossed inside this step? A branch-free bound:
            # the step's cubic Hermite interpolant lies within e = reach(..) of
            # [min(g0, g1), max(g0, g1)]. A crossing either way needs it to reach
            # both sides: <= 0 somewhere and > 0 somewhere, so min(g0, g1) - e <= 0 <
            # max(g0, g1) + e. (This holds for a downward and an upward crossing
            # alike, and every event watches at least one direction.) The exact
            # test is the scalar pass's.
            va = _along(EV, ev_axis, ev_n, vx, vy, vz)
            vb = _along(EV, ev_axis, ev_n, r[3], r[4], r[5])
            e = reach(h, va, vb, g0, g1)
            c = (min(g0, g1) <= e) & (max(g0, g1) + e > 0.0)
        f = f | (c & wat)
    go = not (stop | f)
    x = r[0] if go else x
    y = r[1] if go else y
    z = r[2] if go else z
    vx = r[3] if go else vx
    vy = r[4] if go else vy
    vz = r[5] if go else vz
    # (a work slot that is absent adds nothing: its sum is not carried)
    if K1 > 0:
        w1 = w1 + r[6] if go else w1
    if K2 > 0:
        w2 = w2 + r[7] if go else w2
    if K3 > 0:
        w3 = w3 + r[8] if go else w3
    s = sn if go else s
    # a record step that needs nothing else is taken, and the lane stops after it
    rec = go & (sn == nr)
    after = after | rec
    stop = stop | f | rec
    return x, y, z, vx, vy, vz, w1, w2, w3, s, stop, after


@njit(cache=True, error_model="numpy")
def _chunk(METHOD, K1, K2, K3, EV, BLOCK, chunk, lo, hi, a):  # type: ignore[no-untyped-def]
    """Integrate particles ``lo .. hi - 1`` (chunk ``chunk``) to their ends, ``LANES`` at a time.

    ``EV``: 0 no event, 1 exact crossing, 2 the step rule (the first step end past
    the plane), of a plane normal to an axis; 3 and 4 the same for an oblique
    plane; 5 the walls of a box (``BOX``), contacts resolved exactly and logged to
    the chunk's part of ``log_*`` (a full part stops the run with ``full[0] = 3``).
    ``BLOCK``: steps per lane and pass of the vector loop, 1 to 8.
    Outputs are written at each particle's own index; an event ends its particle
    (see :func:`vecmech.engine.fan.eligible`), so its state is the particle's final state
    ``out_x``, ``out_v``, and only its time and direction are kept apart. ``a``
    holds the arrays and parameters, in the order unpacked below (see
    :func:`vecmech.engine.fan.run_fan`).
    ``nfev[chunk]``: the most force evaluations of a particle of the chunk.
    Record row ``k`` holds the state after step ``k * rec_every``, and
    ``rec_w[chunk, k]`` the chunk's work summed over its particles still running then;
    when a row would take the buffers' last row (kept for the final state) the
    chunk stops and sets ``full[0]``.
    """
    (x0, v0, m, FCn, by_mass, ONn, SP, dt, t_end, max_steps, ev_axis, ev_value, EVN,
     ev_down, ev_up, ev_rows, BOX, rec_every, rec_x, rec_v, rec_w, out_x, out_v, out_w,
     out_b, ev_t, ev_dir, steps, nfev, log_t, log_i, log_w, log_v, log_n, full) = a  # fmt: skip
    METHOD = literally(METHOD)
    K1 = literally(K1)
    K2 = literally(K2)
    K3 = literally(K3)
    EV = literally(EV)
    BLOCK = literally(BLOCK)
    L = LANES
    d = x0.shape[1]
    # the plane's unit normal (an array in ``a``: the parallel loop takes arrays and
    # scalars, not tuples)
    ev_n = (EVN[0], EVN[1], EVN[2])
    # the walls (BOX: lo, hi, restitution, rest fraction), and the chunk's part of
    # the contact log
    bl, bh = (BOX[0], BOX[1], BOX[2]), (BOX[3], BOX[4], BOX[5])
    box = (bl, bh, BOX[6], BOX[7], dt)
    run = (dt, t_end, ev_axis, ev_value, ev_n, ev_down, ev_up)
    per = log_t.shape[0] // log_n.shape[0]
    part = slice(chunk * per, (chunk + 1) * per)
    log = (log_t[part], log_i[part], log_w[part], log_v[part], log_n, np.zeros(6, np.int64))
    hs = np.empty(6)
    per_step = evaluations(METHOD, K1, K2, K3)
    NS = (1 if K1 > 0 else 0) + (1 if K2 > 0 else 0) + (1 if K3 > 0 else 0)
    T = np.zeros((_NROWS, L))
    ID = np.full(L, -1, dtype=np.int64)
    S = (
        (SP[0, 0], SP[0, 1], SP[0, 2], SP[0, 3], SP[0, 4], SP[0, 5]),
        (SP[1, 0], SP[1, 1], SP[1, 2], SP[1, 3], SP[1, 4], SP[1, 5]),
        (SP[2, 0], SP[2, 1], SP[2, 2], SP[2, 3], SP[2, 4], SP[2, 5]),
    )
    nxt = lo
    live = 0
    for ln in range(L):
        i = -1
        if nxt < hi:
            i = nxt
            nxt += 1
            live += 1
        _load(d, ln, i, x0, v0, m, FCn, by_mass, ONn, ev_rows, T, ID, rec_every)
    while live > 0:
        if full[0] != 0:  # another chunk overflowed, or the caller asks to stop
            return
        flag = False
        for ln in range(L):
            # BLOCK steps with the lane's state in registers, up to its first
            # flagged step
            live_ln = T[_LIVE, ln] > 0.0
            fc, im, P1, P2, P3 = _lane(T, ln, S)
            q = (
                dt, t_end, max_steps, T[_NR, ln], ev_axis, ev_value, ev_n, ev_down, ev_up,
                T[_WAT, ln] > 0.0, fc, im, P1, P2, P3, bl, bh, T[_HELD, ln] > 0.0,
            )  # fmt: skip
            # (``after`` starts as a False of type bool, not the literal False: the
            # first copy of the step then has the others' types, and _sub is
            # compiled once, not twice)
            st = (
                T[_X, ln], T[_X + 1, ln], T[_X + 2, ln], T[_V, ln], T[_V + 1, ln], T[_V + 2, ln],
                T[_W, ln], T[_W + 1, ln], T[_W + 2, ln], T[_S, ln],
                not live_ln, live_ln != live_ln,
            )  # fmt: skip
            # BLOCK copies of the step, written out (a loop would not be unrolled
            # for the larger steps, and the lanes would not be vectorised)
            st = _sub(METHOD, K1, K2, K3, EV, q, st)
            if BLOCK > 1:
                st = _sub(METHOD, K1, K2, K3, EV, q, st)
            if BLOCK > 2:
                st = _sub(METHOD, K1, K2, K3, EV, q, st)
            if BLOCK > 3:
                st = _sub(METHOD, K1, K2, K3, EV, q, st)
            if BLOCK > 4:
                st = _sub(METHOD, K1, K2, K3, EV, q, st)
            if BLOCK > 5:
                st = _sub(METHOD, K1, K2, K3, EV, q, st)
            if BLOCK > 6:
                st = _sub(METHOD, K1, K2, K3, EV, q, st)
            if BLOCK > 7:
                st = _sub(METHOD, K1, K2, K3, EV, q, st)
            T[_X, ln], T[_X + 1, ln], T[_X + 2, ln] = st[0], st[1], st[2]
            T[_V, ln], T[_V + 1, ln], T[_V + 2, ln] = st[3], st[4], st[5]
            T[_W, ln], T[_W + 1, ln], T[_W + 2, ln] = st[6], st[7], st[8]
            T[_S, ln] = st[9]
            ff = st[10] & live_ln
            T[_FLAG, ln] = (2.0 if st[11] else 1.0) if ff else 0.0
            flag |= ff
        # Lanes that stopped after a record step: the lane's state is the record.
        # (A loop of its own: with the records written in the loop below, the
        # chapter's record-every-step run took about twice as long.)
        step_again = False
        if flag:
            for ln in range(L):
                if T[_FLAG, ln] == 2.0:
                    if not _record(d, NS, ln, ID[ln], T, rec_every, rec_x, rec_v, rec_w, chunk):
                        full[0] = 1
                        return
                    T[_FLAG, ln] = 0.0
                else:
                    step_again |= T[_FLAG, ln] == 1.0
        if step_again:
            for ln in range(L):
                if T[_FLAG, ln] == 0.0:
                    continue
                i = ID[ln]
                if not _flagged(
                    METHOD, K1, K2, K3, EV, ln, i, T, S, run, box, m, log, hs, chunk, ev_t, ev_dir
                ):
                    full[0] = _LOG_FULL
                    return
                s1 = T[_S, ln]
                tn = min(s1 * dt, t_end)
                if T[_FLAG, ln] == 3.0 or s1 >= max_steps or tn >= t_end:
                    for j in range(d):
                        out_x[i, j] = T[_X1 + j, ln]
                        out_v[i, j] = T[_V1 + j, ln]
                    for k in range(out_w.shape[1]):
                        out_w[i, k] = T[_W + k, ln] + T[_DW + k, ln]
                    out_b[i] = T[_BW, ln]
                    steps[i] = int(s1)
                    nfev[chunk] = max(nfev[chunk], int(T[_NF, ln]) + 1 + per_step * int(s1))
                    # the lane takes the chunk's next particle
                    inext = -1
                    if nxt < hi:
                        inext = nxt
                        nxt += 1
                    else:
                        live -= 1
                    _load(d, ln, inext, x0, v0, m, FCn, by_mass, ONn, ev_rows, T, ID, rec_every)
                else:
                    # the step is taken: its end is the lane's state
                    for k in range(3):
                        T[_X + k, ln] = T[_X1 + k, ln]
                        T[_V + k, ln] = T[_V1 + k, ln]
                        T[_W + k, ln] += T[_DW + k, ln]
                        T[_DW + k, ln] = 0.0
                    # (a particle that ended is recorded by _fill_records)
                    if s1 == T[_NR, ln] and not _record(
                        d, NS, ln, i, T, rec_every, rec_x, rec_v, rec_w, chunk
                    ):
                        full[0] = 1
                        return
                T[_FLAG, ln] = 0.0


@njit(cache=True, error_model="numpy", forceinline=True)
def _flagged(METHOD, K1, K2, K3, EV, ln, i, T, S, run, box, m, log, hs, chunk, ev_t, ev_dir):  # type: ignore[no-untyped-def]
    """Take lane ``ln``'s flagged step (particle ``i``) again, from its start and
    with the vector loop's arithmetic, and resolve it: its end goes to the rows
    ``_X1``, ``_V1`` and its work to ``_DW`` (with walls, the work goes straight
    to ``_W`` and ``_BW``); the flag becomes 3 when an event ended the particle.
    False when the contact log is full (the run is repeated with a longer one)."""
    METHOD, K1, K2, K3, EV = (
        literally(METHOD), literally(K1), literally(K2), literally(K3), literally(EV),
    )  # fmt: skip
    dt, t_end = run[0], run[1]
    s1 = T[_S, ln] + 1.0
    ts = min((s1 - 1.0) * dt, t_end)
    h = min(s1 * dt, t_end) - ts
    T[_S, ln] = s1
    fc, im, P1, P2, P3 = _lane(T, ln, S)
    x = (T[_X, ln], T[_X + 1, ln], T[_X + 2, ln])
    v = (T[_V, ln], T[_V + 1, ln], T[_V + 2, ln])
    if EV == BOX_RULE:
        return in_box(EV, METHOD, K1, K2, K3, ln, i, T, S, h, ts, x, v, box, m, log, hs, chunk)
    r = step(METHOD, K1, K2, K3, h, x[0], x[1], x[2], v[0], v[1], v[2], fc, im, P1, P2, P3)
    for k in range(3):
        T[_X1 + k, ln] = r[k]
        T[_V1 + k, ln] = r[3 + k]
        T[_DW + k, ln] = r[6 + k]
    if EV > 0 and T[_WAT, ln] > 0.0:
        # (the output arrays are passed as arrays: stores into arrays that reached
        # here inside a tuple were lost)
        if _event(METHOD, K1, K2, K3, EV, ln, i, T, S, run, h, ts, ev_t, ev_dir):
            T[_FLAG, ln] = 3.0
    return True


@njit(cache=True, error_model="numpy", forceinline=True)
def _event(METHOD, K1, K2, K3, EV, ln, i, T, S, run, h, ts, ev_t, ev_dir):  # type: ignore[no-untyped-def]
    """Whether lane ``ln``'s event fires on its flagged step (of length ``h`` from
    ``ts``, taken to the rows ``_X1``, ``_V1``, ``_DW``); if it does, its time and
    direction go to ``ev_t[i]``, ``ev_dir[i]``, and with an exact crossing the
    rows hold the method's re-step to it, put on the plane."""
    METHOD, K1, K2, K3, EV = (
        literally(METHOD), literally(K1), literally(K2), literally(K3), literally(EV),
    )  # fmt: skip
    dt, t_end, ev_axis, ev_value, ev_n, ev_down, ev_up = run
    s1 = T[_S, ln]
    g0 = _row_along(EV, ev_axis, ev_n, T, _X, ln) - ev_value
    g1 = _row_along(EV, ev_axis, ev_n, T, _X1, ln) - ev_value
    if EV == 2 or EV == 4:
        fired = (ev_down and g0 > 0 and g1 <= 0) or (ev_up and g0 <= 0 and g1 > 0)
        if s1 == 1.0 and g0 == 0.0:  # (a start on the plane: locate.step_rule_crossings)
            fired = ev_down and g1 < 0
        if fired:
            ev_t[i] = min(s1 * dt, t_end)  # the step's end
            ev_dir[i] = 1 if g1 > 0 else -1
        return fired
    va = _row_along(EV, ev_axis, ev_n, T, _V, ln)
    vb = _row_along(EV, ev_axis, ev_n, T, _V1, ln)
    q0, q1, q2, q3 = hermite(g0, va, g1, vb, h)
    gs = g0
    leaving = 0  # (on the plane at the start: just above it, as locate._start_side)
    if s1 == 1.0 and g0 == 0.0:
        lead = q1 if q1 != 0 else (q2 if q2 != 0 else q3)
        gs = 2.2250738585072014e-308 if lead != 0 else 0.0
        leaving = -1 if lead < 0 else 0
    if (gs > 0.0) == (g1 > 0.0) and va * vb > 0.0:
        # no sign change at the ends: a crossing needs a turning point of the
        # cubic inside the step, below the plane
        if q3 == 0.0:
            return False
        sv = -q2 / (3.0 * q3)
        if not (sv > 0.0 and sv < 1.0) or (q1 - q2 * q2 / (3.0 * q3)) * q1 > 0.0:
            return False
    sstar, dirn, _ = first_crossing(q0, q1, q2, q3, gs, g1, False, ev_down, ev_up, 0)
    if dirn == 0:
        return False
    if dirn == leaving:
        sstar = 0.0  # (its crossing of the plane it starts on: at t = 0)
    # re-step to the event with the method itself
    fc, im, P1, P2, P3 = _lane(T, ln, S)
    tau = sstar * h
    xa = (T[_X, ln], T[_X + 1, ln], T[_X + 2, ln])
    vs = (T[_V, ln], T[_V + 1, ln], T[_V + 2, ln])
    e = (xa[0], xa[1], xa[2], vs[0], vs[1], vs[2], 0.0, 0.0, 0.0)
    if tau > 0.0:
        e = step(
            METHOD, K1, K2, K3, tau, xa[0], xa[1], xa[2], vs[0], vs[1], vs[2],
            fc, im, P1, P2, P3,
        )  # fmt: skip
    ex, ey, ez = _place(EV, ev_axis, ev_value, ev_n, e[0], e[1], e[2])
    if EV >= 3:
        g_re = e[0] * ev_n[0] + e[1] * ev_n[1] + e[2] * ev_n[2] - ev_value
    else:
        g_re = e[ev_axis] - ev_value
    if unresolved(g_re, g0, g1, va, vb, h) > UNRESOLVED:
        # the crossing is the interpolant's, not the method's: the run goes to the
        # driver, which says so (a non-finite end hands it over)
        ex = math.nan
    we = (e[6], e[7], e[8])
    if uses_trapezoid(METHOD) and tau > 0.0:
        # the trapezoid, to the event position itself
        Fa = forces(K1, K2, K3, P1, P2, P3, vs[0], vs[1], vs[2])
        Fb = forces(K1, K2, K3, P1, P2, P3, e[3], e[4], e[5])
        we = trapezoid(Fa, Fb, ex - xa[0], ey - xa[1], ez - xa[2])
    T[_X1, ln], T[_X1 + 1, ln], T[_X1 + 2, ln] = ex, ey, ez
    T[_V1, ln], T[_V1 + 1, ln], T[_V1 + 2, ln] = e[3], e[4], e[5]
    T[_DW, ln], T[_DW + 1, ln], T[_DW + 2, ln] = we[0], we[1], we[2]
    ev_t[i] = ts + tau
    ev_dir[i] = dirn
    T[_NF, ln] += evaluations(METHOD, K1, K2, K3)  # the re-step
    return True


def in_box(EV: int, METHOD: int, K1: int, K2: int, K3: int, *lane: Any) -> bool:
    """:func:`_walls` where the locate rule ``EV`` is the box's (compiled code only).

    numba prunes no branch on a literal's value, so a plain ``if EV == 5`` would
    type and compile the walls' kernels into every variant: a third of the compile
    time of a variant that has no walls. This overload reaches them only for the
    box's rule."""
    raise NotImplementedError("in_box is reached from compiled code only")


@overload(in_box, inline="always")
def _in_box(EV, METHOD, K1, K2, K3, ln, i, T, S, h, ts, x, v, box, m, log, hs, chunk):  # type: ignore[no-untyped-def]
    if literal_code(EV) != BOX_RULE:

        def never(EV, METHOD, K1, K2, K3, ln, i, T, S, h, ts, x, v, box, m, log, hs, chunk):  # type: ignore[no-untyped-def]
            return True

        return never

    def walls(EV, METHOD, K1, K2, K3, ln, i, T, S, h, ts, x, v, box, m, log, hs, chunk):  # type: ignore[no-untyped-def]
        return _walls(METHOD, K1, K2, K3, ln, i, T, S, h, ts, x, v, box, m, log, hs, chunk)

    return walls


@njit(cache=True, error_model="numpy")
def _walls(METHOD, K1, K2, K3, ln, i, T, S, h, ts, x, v, box, m, log, hs, chunk):  # type: ignore[no-untyped-def]
    """The flagged step of a lane in a box: :func:`.walls.wall_step`, then the
    lane's resting walls let go where the force pulls off them. False when the
    chunk's contact log is full."""
    METHOD, K1, K2, K3 = literally(METHOD), literally(K1), literally(K2), literally(K3)
    fc, im, P1, P2, P3 = _lane(T, ln, S)
    log_t, log_i, log_w, log_v, log_n, oj = log
    W = (T[_W, ln], T[_W + 1, ln], T[_W + 2, ln])
    R = (T[_R, ln], T[_R + 1, ln], T[_R + 2, ln])
    x1, v1, W, BW, R, extra, pos, outcome = wall_step(
        METHOD, K1, K2, K3, h, ts, x, v, W, T[_BW, ln], R, box, fc, im, m[i],
        (P1, P2, P3), i, (log_t, log_i, log_w, log_v), log_n[chunk], hs, oj,
    )  # fmt: skip
    if outcome == LOG_FULL:
        return False
    log_n[chunk] = pos
    if R[0] >= 0.0 or R[1] >= 0.0 or R[2] >= 0.0:
        R = release(K1, K2, K3, R, v1, fc, im, (P1, P2, P3))
    for k in range(3):
        T[_X1 + k, ln] = x1[k]
        T[_V1 + k, ln] = v1[k]
        T[_W + k, ln] = W[k]
        T[_DW + k, ln] = 0.0
        T[_R + k, ln] = R[k]
    T[_HELD, ln] = 1.0 if R[0] >= 0.0 or R[1] >= 0.0 or R[2] >= 0.0 else 0.0
    T[_BW, ln] = BW
    T[_NF, ln] += extra
    if outcome == RUNAWAY:  # a non-finite end hands the run to the driver, which says why
        T[_X1, ln] = math.nan
    return True


@njit(cache=True, error_model="numpy", nogil=True)
def _serial(METHOD, K1, K2, K3, EV, BLOCK, nchunks, a):  # type: ignore[no-untyped-def]
    """Every particle on this thread, as one chunk (``nchunks`` is not used)."""
    METHOD, K1, K2, K3 = literally(METHOD), literally(K1), literally(K2), literally(K3)
    EV, BLOCK = literally(EV), literally(BLOCK)
    # (chunk 0 from 0 as int64 values, not literal zeros: the very types
    # _parallel passes, so that both call one compiled _chunk)
    zero = np.int64(nchunks) * 0
    _chunk(METHOD, K1, K2, K3, EV, BLOCK, zero, zero, np.int64(a[0].shape[0]), a)


@njit(cache=True, error_model="numpy", parallel=True, nogil=True)
def _parallel(METHOD, K1, K2, K3, EV, BLOCK, nchunks, a):  # type: ignore[no-untyped-def]
    """The particles in ``nchunks`` contiguous chunks, run in parallel."""
    METHOD, K1, K2, K3 = literally(METHOD), literally(K1), literally(K2), literally(K3)
    EV, BLOCK = literally(EV), literally(BLOCK)
    n = np.int64(a[0].shape[0])
    per = (n + nchunks - 1) // nchunks
    for c in prange(nchunks):
        # (the chunk's index as an int64: numba types prange's index as uint64 in
        # one pass and int64 in another, which compiled _chunk twice)
        k = np.int64(c)
        _chunk(METHOD, K1, K2, K3, EV, BLOCK, k, k * per, min(n, (k + 1) * per), a)


@njit(cache=True, error_model="numpy")
def _fill_records(every, steps, out_x, out_v, out_w, out_b, rec_x, rec_v, rec_w, rows):  # type: ignore[no-untyped-def]
    """Record rows ``1 .. rows - 1`` at or past a particle's last step (row ``k``
    stands for step ``k * every``) hold its final state, as the general driver
    records a stopped particle; its final work (the slots' and the walls') joins
    those rows' sums in ``rec_w[0]``."""
    n, d = out_x.shape
    for i in range(n):
        k0 = max(1, (steps[i] + every - 1) // every)
        for k in range(k0, rows):
            for j in range(d):
                rec_x[k, i, j] = out_x[i, j]
                rec_v[k, i, j] = out_v[i, j]
            for q in range(out_w.shape[1]):
                rec_w[0, k, q] += out_w[i, q]
            rec_w[0, k, 3] += out_b[i]


@njit(cache=True, error_model="numpy")
def _colsum(a):  # type: ignore[no-untyped-def]
    """``a.sum(axis=0)`` for ``a (n, k)``, ``k <= 3``, row by row, padded with zeros
    to three entries."""
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    k = a.shape[1]
    for i in range(a.shape[0]):
        s0 += a[i, 0] if k > 0 else 0.0
        s1 += a[i, 1] if k > 1 else 0.0
        s2 += a[i, 2] if k > 2 else 0.0
    return np.array([s0, s1, s2])

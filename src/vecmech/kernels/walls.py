"""The compiled lanes' walls: one particle's step through its contacts with a box.

:func:`wall_step` is the numpy driver's step with exact wall contacts
(:meth:`vecmech.engine.Run.step`, :class:`vecmech.engine.walls.Walls`) for one
particle by itself: the trial step, the earliest wall crossing on the step's
interpolant, the re-step to it with the method itself, the reflection there (or
rest on the wall), and the rest of the step, until no contact is left. Its parts
are the definitions the numpy driver runs: the interpolant and its bound
(:func:`vecmech.roots.hermite`, :func:`vecmech.roots.reach`), the crossing search
(:func:`vecmech.roots.first_crossing`), the contact rules
(:func:`vecmech.boundaries.reflected`, :func:`~vecmech.boundaries.settles`,
:func:`~vecmech.boundaries.pulls_off`, :func:`~vecmech.boundaries.same_instant`,
registered here, and the bound :data:`~vecmech.boundaries.MAX_SEGMENTS`) and the method
(:mod:`.steppers`). A contact costs O(1): it never touches another particle.

Vectors are 3-tuples (the lanes' layout); ``R`` holds the wall each component
rests on (``0.0`` low, ``1.0`` high, ``-1.0`` none); ``box = (lo, hi, e,
rest_fraction, dt)`` with ``lo``, ``hi`` 3-tuples (``±inf`` for an open side or a
missing axis).
"""

from __future__ import annotations

import math

from numba import literally, njit  # type: ignore[attr-defined]
from numba.extending import register_jitable

from ..boundaries import MAX_SEGMENTS, pulls_off, reflected, same_instant, settles
from ..compiled.roots import first_crossing, hermite, reach
from .laws import field_reads_velocity
from .steppers import accel, evaluations, forces, step, trapezoid, uses_trapezoid

__all__ = ["MAX_SEGMENTS", "release", "wall_step"]

for _f in (pulls_off, reflected, same_instant, settles):
    register_jitable(error_model="numpy")(_f)
#: :func:`wall_step`'s outcomes: the step is done; the contact log is full; a runaway.
DONE, LOG_FULL, RUNAWAY = 0, 1, 2


@njit(cache=True, error_model="numpy", inline="always")
def _put(t, k, value):  # type: ignore[no-untyped-def]
    """The 3-tuple ``t`` with component ``k`` set to ``value``."""
    return (
        value if k == 0 else t[0],
        value if k == 1 else t[1],
        value if k == 2 else t[2],
    )


@njit(cache=True, error_model="numpy", inline="always")
def _hold(R, lo, hi, x, v):  # type: ignore[no-untyped-def]
    """``x, v`` with each resting component put back on its wall at rest."""
    for k in range(3):
        if R[k] >= 0.0:
            x = _put(x, k, lo[k] if R[k] == 0.0 else hi[k])
            v = _put(v, k, 0.0)
    return x, v


@njit(cache=True, error_model="numpy")
def _trial(METHOD, K1, K2, K3, h, x, v, R, lo, hi, fc, im, P1, P2, P3):  # type: ignore[no-untyped-def]
    """The method's step of length ``h`` from ``x, v``, resting components held:
    ``(x1, v1, w)``, ``w`` the slots' work by the method's own quadrature."""
    METHOD, K1, K2, K3 = literally(METHOD), literally(K1), literally(K2), literally(K3)
    r = step(METHOD, K1, K2, K3, h, x[0], x[1], x[2], v[0], v[1], v[2], fc, im, P1, P2, P3)
    x1, v1 = _hold(R, lo, hi, (r[0], r[1], r[2]), (r[3], r[4], r[5]))
    return x1, v1, (r[6], r[7], r[8])


@njit(cache=True, error_model="numpy")
def _first_contact(x, v, x1, v1, h, R, lo, hi, hs):  # type: ignore[no-untyped-def]
    """The fraction of the step at which the particle first reaches a wall it
    does not rest on (2.0: none); ``hs[2 k + side]`` gets each wall's first
    crossing (2.0: none), found as :meth:`vecmech.engine.walls.Walls.hits` finds it."""
    first = 2.0
    for k in range(3):
        for side in range(2):
            j = 2 * k + side
            hs[j] = 2.0
            wall = lo[k] if side == 0 else hi[k]
            if not math.isfinite(wall) or R[k] == side:
                continue
            sign = 1.0 - 2.0 * side  # g >= 0 inside
            g0 = sign * (x[k] - wall)
            g1 = sign * (x1[k] - wall)
            if not min(g0, g1) <= reach(h, v[k], v1[k], g0, g1):
                continue
            c0, c1, c2, c3 = hermite(x[k] - wall, v[k], x1[k] - wall, v1[k], h)
            s, dirn, _ = first_crossing(
                sign * c0, sign * c1, sign * c2, sign * c3, g0, g1, True, True, False, 0
            )
            if dirn != 0:
                hs[j] = s
                first = min(first, s)
    return first


@njit(cache=True, error_model="numpy")
def _order(hs, tol, oj):  # type: ignore[no-untyped-def]
    """The walls reached by ``tol`` (one instant), in time order (ties: wall
    order, as a stable sort of the driver's hits), into ``oj``; their count."""
    n = 0
    for j in range(6):
        if hs[j] <= tol:
            q = n
            while q > 0 and hs[oj[q - 1]] > hs[j]:
                oj[q] = oj[q - 1]
                q -= 1
            oj[q] = j
            n += 1
    return n


@njit(cache=True, error_model="numpy")
def _reflect(vc, a, R, e, rf, dt, t, i, oj, n, log, pos):  # type: ignore[no-untyped-def]
    """Resolve the ``n`` simultaneous contacts ``oj[:n]`` at time ``t`` as
    :meth:`vecmech.engine.walls.Walls.reflect` does (reflect each, then let each
    that settles rest), logging each to ``log`` from row ``pos``: ``(vc, R, pos)``,
    or ``pos = -1`` when the log is full."""
    log_t, log_i, log_w, log_v = log
    vb = vc
    for q in range(n):
        k = oj[q] // 2
        vc = _put(vc, k, reflected(vc[k], e, oj[q] % 2))
    for q in range(n):
        k, side = oj[q] // 2, oj[q] % 2
        if settles(vc[k], a[k], side, rf, dt):
            vc = _put(vc, k, 0.0)
            R = _put(R, k, float(side))
        if pos >= log_t.shape[0]:
            return vc, R, -1
        log_t[pos], log_i[pos], log_w[pos] = t, i, oj[q]
        for c in range(3):
            log_v[pos, 0, c] = vb[c]
            log_v[pos, 1, c] = vc[c]
        pos += 1
    return vc, R, pos


@njit(cache=True, error_model="numpy")
def _segment_work(METHOD, K1, K2, K3, held, P1, P2, P3, x0, v0, x1, v1, w):  # type: ignore[no-untyped-def]
    """The slots' work over a (sub)step from ``x0, v0`` to ``x1, v1`` as the
    driver's ledger books it: the method's own ``w``, or the trapezoid for a
    method without one or a particle held on a wall."""
    METHOD, K1, K2, K3 = literally(METHOD), literally(K1), literally(K2), literally(K3)
    if held or uses_trapezoid(METHOD):
        F0 = forces(K1, K2, K3, P1, P2, P3, v0[0], v0[1], v0[2])
        F1 = forces(K1, K2, K3, P1, P2, P3, v1[0], v1[1], v1[2])
        return trapezoid(F0, F1, x1[0] - x0[0], x1[1] - x0[1], x1[2] - x0[2])
    return w


@njit(cache=True, error_model="numpy", inline="always")
def _add(a, b):  # type: ignore[no-untyped-def]
    return a[0] + b[0], a[1] + b[1], a[2] + b[2]


@njit(cache=True, error_model="numpy")
def wall_step(METHOD, K1, K2, K3, h, t0, x, v, W, BW, R, box, fc, im, m, P, i, log, pos, hs, oj):  # type: ignore[no-untyped-def]
    """One step of length ``h`` from time ``t0`` and state ``x, v`` of particle
    ``i`` (mass ``m``, ``im = 1 / m``, gravity force ``fc``, slot parameters ``P =
    (P1, P2, P3)``), through its wall contacts.

    ``W`` (the slots' work) and ``BW`` (the walls' work) are the totals so far,
    added to segment by segment as the driver's ledger adds them. Contacts are
    written to ``log = (t (c,), particle (c,), wall (c,), velocity before and
    after (c, 2, 3))`` from row ``pos``; ``hs (6,)`` and ``oj (6,)`` are scratch.

    Returns ``(x1, v1, W, BW, R, extra, pos, outcome)``: the end state, the totals,
    the resting walls, the force evaluations beyond the step's own, the next log
    row, and :data:`DONE`, :data:`LOG_FULL` or :data:`RUNAWAY`.
    """
    METHOD, K1, K2, K3 = literally(METHOD), literally(K1), literally(K2), literally(K3)
    lo, hi, e, rf, dt = box
    P1, P2, P3 = P
    per = evaluations(METHOD, K1, K2, K3)
    veldep = field_reads_velocity(K1) or field_reads_velocity(K2) or field_reads_velocity(K3)
    extra = 0
    t, sh, sx, sv = t0, h, x, v
    x1, v1, w = _trial(METHOD, K1, K2, K3, sh, sx, sv, R, lo, hi, fc, im, P1, P2, P3)
    for _ in range(MAX_SEGMENTS):
        finite = True
        for k in range(3):
            finite = finite and math.isfinite(x1[k]) and math.isfinite(v1[k])
        if not finite:  # no contact is found on a NaN path: the caller reports it
            return x1, v1, W, BW, R, extra, pos, DONE
        held = R[0] >= 0.0 or R[1] >= 0.0 or R[2] >= 0.0
        s = _first_contact(sx, sv, x1, v1, sh, R, lo, hi, hs)
        if s > 1.0:
            W = _add(W, _segment_work(METHOD, K1, K2, K3, held, P1, P2, P3, sx, sv, x1, v1, w))
            # (a held end state is not the method's: its forces are evaluated again)
            return x1, v1, W, BW, R, extra + (1 if held else 0), pos, DONE
        # re-step to the contact with the method itself, put it on its walls
        tau = s * sh
        xc, vc, wc = sx, sv, (0.0, 0.0, 0.0)
        if tau > 0.0:
            xc, vc, wc = _trial(METHOD, K1, K2, K3, tau, sx, sv, R, lo, hi, fc, im, P1, P2, P3)
        n = _order(hs, same_instant(s), oj)
        for q in range(n):
            k = oj[q] // 2
            xc = _put(xc, k, lo[k] if oj[q] % 2 == 0 else hi[k])
        W = _add(W, _segment_work(METHOD, K1, K2, K3, held, P1, P2, P3, sx, sv, xc, vc, wc))
        a = accel(K1, K2, K3, fc, im, forces(K1, K2, K3, P1, P2, P3, vc[0], vc[1], vc[2]))
        vb = vc
        vc, R, pos = _reflect(vc, a, R, e, rf, dt, t + tau, i, oj, n, log, pos)
        if pos < 0:
            return x1, v1, W, BW, R, extra, pos, LOG_FULL
        ke = (vc[0] * vc[0] + vc[1] * vc[1] + vc[2] * vc[2]) - (
            vb[0] * vb[0] + vb[1] * vb[1] + vb[2] * vb[2]
        )
        BW = BW + 0.5 * (m * ke)
        # the re-step, the forces at the contact (and after it, if they read the
        # velocity), and the rest of the step
        extra += per + 1 + (1 if veldep else 0)
        t, sh, sx, sv = t + tau, sh - tau, xc, vc
        if sh <= 1e-14 * h:
            return sx, sv, W, BW, R, extra, pos, DONE
        x1, v1, w = _trial(METHOD, K1, K2, K3, sh, sx, sv, R, lo, hi, fc, im, P1, P2, P3)
        extra += per
    return x1, v1, W, BW, R, extra, pos, RUNAWAY


@njit(cache=True, error_model="numpy")
def release(K1, K2, K3, R, v, fc, im, P):  # type: ignore[no-untyped-def]
    """``R`` with the walls let go whose particle the net force at velocity ``v``
    pulls off (:meth:`vecmech.engine.walls.Walls.release`)."""
    K1, K2, K3 = literally(K1), literally(K2), literally(K3)
    P1, P2, P3 = P
    a = accel(K1, K2, K3, fc, im, forces(K1, K2, K3, P1, P2, P3, v[0], v[1], v[2]))
    for k in range(3):
        if R[k] >= 0.0 and pulls_off(a[k], int(R[k])):
            R = _put(R, k, -1.0)
    return R

"""Compiled (numba) kernels of the independent-particle path (see :mod:`vecmech.fan`).

Kept in a module of their own so that numba's on-disk cache survives edits to the
Python around them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@njit(cache=True, error_model="numpy", inline="always")
def _forces(
    x: FloatArray,
    v: FloatArray,
    m: float,
    kinds: NDArray[np.int64],
    vecs: FloatArray,
    scal: FloatArray,
    on: NDArray[np.bool_],
    F: FloatArray,
) -> None:
    nf, d = F.shape
    for k in range(nf):
        kind = kinds[k]
        if not on[k]:
            for j in range(d):
                F[k, j] = 0.0
        elif kind == 0:
            for j in range(d):
                F[k, j] = m * vecs[k, j]
        elif kind == 1:
            for j in range(d):
                F[k, j] = vecs[k, j]
        elif kind == 2:
            for j in range(d):
                F[k, j] = -scal[k] * (v[j] - vecs[k, j])
        else:
            s = 0.0
            for j in range(d):
                r = v[j] - vecs[k, j]
                s += r * r
            s = math.sqrt(s)
            for j in range(d):
                F[k, j] = -scal[k] * s * (v[j] - vecs[k, j])


@njit(cache=True, error_model="numpy", inline="always")
def _accel(F: FloatArray, invm: float, a: FloatArray) -> None:
    nf, d = F.shape
    for j in range(d):
        s = F[0, j]
        for k in range(1, nf):
            s += F[k, j]
        a[j] = s * invm


@njit(cache=True, error_model="numpy", inline="always")
def _power(F: FloatArray, v: FloatArray, scale: float, out: FloatArray) -> None:
    nf, d = F.shape
    for k in range(nf):
        s = 0.0
        for j in range(d):
            s += F[k, j] * v[j]
        out[k] += scale * s


@njit(cache=True, error_model="numpy")
def _step(
    method: int,
    x: FloatArray,
    v: FloatArray,
    F0: FloatArray,
    h: float,
    m: float,
    invm: float,
    kinds: NDArray[np.int64],
    vecs: FloatArray,
    scal: FloatArray,
    on: NDArray[np.bool_],
    veldep: bool,
    x1: FloatArray,
    v1: FloatArray,
    F1: FloatArray,
    work: FloatArray,
    tmp: FloatArray,
    F: FloatArray,
) -> int:
    """One step; returns 1 when ``work`` holds the method's own quadrature, 0 when the
    caller must use the trapezoid. ``F1`` is always the force at the end state.
    ``tmp (13, d)`` and ``F (nf, d)`` are scratch space."""
    nf, d = F0.shape
    a = tmp[0]
    _accel(F0, invm, a)
    for k in range(nf):
        work[k] = 0.0
    if method == 0:  # euler
        for j in range(d):
            x1[j] = x[j] + h * v[j]
            v1[j] = v[j] + h * a[j]
        _power(F0, v, h, work)
        _forces(x1, v1, m, kinds, vecs, scal, on, F1)
        return 1
    if method == 1:  # euler-cromer
        for j in range(d):
            v1[j] = v[j] + h * a[j]
            x1[j] = x[j] + h * v1[j]
        _power(F0, v1, h, work)
        _forces(x1, v1, m, kinds, vecs, scal, on, F1)
        return 1
    if method == 2:  # velocity verlet
        vh = tmp[1]
        for j in range(d):
            vh[j] = v[j] + 0.5 * h * a[j]
            x1[j] = x[j] + h * vh[j]
        a1 = tmp[2]
        if veldep:
            vp = tmp[3]
            for j in range(d):
                vp[j] = vh[j] + 0.5 * h * a[j]
            _forces(x1, vp, m, kinds, vecs, scal, on, F1)
            _accel(F1, invm, a1)
            for j in range(d):
                v1[j] = vh[j] + 0.5 * h * a1[j]
            _forces(x1, v1, m, kinds, vecs, scal, on, F1)
        else:
            _forces(x1, vh, m, kinds, vecs, scal, on, F1)
            _accel(F1, invm, a1)
            for j in range(d):
                v1[j] = vh[j] + 0.5 * h * a1[j]
        return 0
    # rk4
    x2, v2, x3, v3, x4, v4 = tmp[4], tmp[5], tmp[6], tmp[7], tmp[8], tmp[9]
    a2, a3, a4 = tmp[10], tmp[11], tmp[12]
    for j in range(d):
        x2[j] = x[j] + 0.5 * h * v[j]
        v2[j] = v[j] + 0.5 * h * a[j]
    _power(F0, v, h / 6.0, work)
    _forces(x2, v2, m, kinds, vecs, scal, on, F)
    _accel(F, invm, a2)
    _power(F, v2, h / 6.0 * 2.0, work)
    for j in range(d):
        x3[j] = x[j] + 0.5 * h * v2[j]
        v3[j] = v[j] + 0.5 * h * a2[j]
    _forces(x3, v3, m, kinds, vecs, scal, on, F)
    _accel(F, invm, a3)
    _power(F, v3, h / 6.0 * 2.0, work)
    for j in range(d):
        x4[j] = x[j] + h * v3[j]
        v4[j] = v[j] + h * a3[j]
    _forces(x4, v4, m, kinds, vecs, scal, on, F)
    _accel(F, invm, a4)
    _power(F, v4, h / 6.0, work)
    for j in range(d):
        x1[j] = x[j] + (h / 6.0) * (v[j] + 2.0 * v2[j] + 2.0 * v3[j] + v4[j])
        v1[j] = v[j] + (h / 6.0) * (a[j] + 2.0 * a2[j] + 2.0 * a3[j] + a4[j])
    _forces(x1, v1, m, kinds, vecs, scal, on, F1)
    return 1


@njit(cache=True, error_model="numpy", inline="always")
def _cubic(c0: float, c1: float, c2: float, c3: float, s: float) -> float:
    return c0 + s * (c1 + s * (c2 + s * c3))


@njit(cache=True, error_model="numpy")
def _crossing(
    c0: float, c1: float, c2: float, c3: float, g0: float, g1: float, down: bool, up: bool
) -> tuple[float, int]:
    """First side change of the cubic on [0, 1] (zero counts as below), as in
    :func:`vecmech.events.transitions`; (-1, 0) when none."""
    a = 3.0 * c3
    b = 2.0 * c2
    cc = c1
    r1 = 1.0
    r2 = 1.0
    scale = abs(a) + abs(b) + abs(cc)
    if abs(a) > 1e-14 * scale:
        disc = b * b - 4.0 * a * cc
        if disc >= 0:
            sq = math.sqrt(disc)
            q = -0.5 * (b + math.copysign(sq, b))
            r1 = q / a
            r2 = cc / q
    elif b != 0:
        r1 = -cc / b
    if not (r1 > 0.0 and r1 < 1.0):
        r1 = 1.0
    if not (r2 > 0.0 and r2 < 1.0):
        r2 = 1.0
    if r2 < r1:
        r1, r2 = r2, r1
    brk = (0.0, r1, r2, 1.0)
    gv = (
        g0,
        g1 if r1 >= 1.0 else _cubic(c0, c1, c2, c3, r1),
        g1 if r2 >= 1.0 else _cubic(c0, c1, c2, c3, r2),
        g1,
    )
    for k in range(3):
        ga = gv[k] > 0.0
        gb = gv[k + 1] > 0.0
        if ga == gb or (ga and not down) or ((not ga) and not up):
            continue
        lo = brk[k]
        hi = brk[k + 1]
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if (_cubic(c0, c1, c2, c3, mid) > 0.0) == ga:
                lo = mid
            else:
                hi = mid
        return hi, (-1 if ga else 1)
    return -1.0, 0


@njit(cache=True, error_model="numpy")
def _forces_b(
    x: FloatArray,
    v: FloatArray,
    m: FloatArray,
    kinds: NDArray[np.int64],
    vecs: FloatArray,
    scal: FloatArray,
    on: FloatArray,
    F: FloatArray,
    nb: int,
    tmp: FloatArray,
) -> None:
    """Per-force forces on a block, ``F (nf, d, B)``; loops run over particles innermost."""
    nf, d, _ = F.shape
    for k in range(nf):
        kind = kinds[k]
        if kind == 0:
            for j in range(d):
                g = vecs[k, j]
                for p in range(nb):
                    F[k, j, p] = on[k, p] * (m[p] * g)
        elif kind == 1:
            for j in range(d):
                c = vecs[k, j]
                for p in range(nb):
                    F[k, j, p] = on[k, p] * c
        elif kind == 2:
            b = scal[k]
            for j in range(d):
                w = vecs[k, j]
                for p in range(nb):
                    F[k, j, p] = on[k, p] * (-b * (v[j, p] - w))
        else:
            c = scal[k]
            for p in range(nb):
                tmp[p] = 0.0
            for j in range(d):
                w = vecs[k, j]
                for p in range(nb):
                    r = v[j, p] - w
                    tmp[p] += r * r
            for p in range(nb):
                tmp[p] = math.sqrt(tmp[p])
            for j in range(d):
                w = vecs[k, j]
                for p in range(nb):
                    F[k, j, p] = on[k, p] * (-c * tmp[p] * (v[j, p] - w))


@njit(cache=True, error_model="numpy")
def _accel_b(F: FloatArray, invm: FloatArray, a: FloatArray, nb: int) -> None:
    nf, d, _ = F.shape
    for j in range(d):
        for p in range(nb):
            a[j, p] = F[0, j, p]
        for k in range(1, nf):
            for p in range(nb):
                a[j, p] += F[k, j, p]
        for p in range(nb):
            a[j, p] *= invm[p]


@njit(cache=True, error_model="numpy")
def _power_b(
    F: FloatArray,
    v: FloatArray,
    scale: float,
    out: FloatArray,
    nb: int,
    tmp: FloatArray,
    quad: NDArray[np.bool_],
) -> None:
    nf, d, _ = F.shape
    for k in range(nf):
        if not quad[k]:
            continue
        for p in range(nb):
            tmp[p] = F[k, 0, p] * v[0, p]
        for j in range(1, d):
            for p in range(nb):
                tmp[p] += F[k, j, p] * v[j, p]
        for p in range(nb):
            out[k, p] += scale * tmp[p]


@njit(cache=True, error_model="numpy")
def _trap_b(
    x0: FloatArray,
    x1: FloatArray,
    F0: FloatArray,
    F1: FloatArray,
    out: FloatArray,
    nb: int,
    tmp: FloatArray,
    quad: NDArray[np.bool_],
) -> None:
    nf, d, _ = F0.shape
    for k in range(nf):
        if not quad[k]:
            continue
        for p in range(nb):
            tmp[p] = (x1[0, p] - x0[0, p]) * (F0[k, 0, p] + F1[k, 0, p])
        for j in range(1, d):
            for p in range(nb):
                tmp[p] += (x1[j, p] - x0[j, p]) * (F0[k, j, p] + F1[k, j, p])
        for p in range(nb):
            out[k, p] = 0.5 * tmp[p]


@njit(cache=True, error_model="numpy")
def _step_b(
    method: int,
    x: FloatArray,
    v: FloatArray,
    F0: FloatArray,
    h: float,
    m: FloatArray,
    invm: FloatArray,
    kinds: NDArray[np.int64],
    vecs: FloatArray,
    scal: FloatArray,
    on: FloatArray,
    veldep: bool,
    x1: FloatArray,
    v1: FloatArray,
    F1: FloatArray,
    work: FloatArray,
    S: FloatArray,
    F: FloatArray,
    tmp: FloatArray,
    nb: int,
    quad: NDArray[np.bool_],
) -> None:
    """One step of a block (the arithmetic of :func:`_step`, particle-innermost).

    ``work`` receives each force's work; ``S (13, d, B)``, ``F``, ``tmp`` are scratch.
    """
    nf, d, _ = F0.shape
    a = S[0]
    _accel_b(F0, invm, a, nb)
    for k in range(nf):
        if quad[k]:
            for p in range(nb):
                work[k, p] = 0.0
    if method == 0:
        for j in range(d):
            for p in range(nb):
                x1[j, p] = x[j, p] + h * v[j, p]
                v1[j, p] = v[j, p] + h * a[j, p]
        _power_b(F0, v, h, work, nb, tmp, quad)
        _forces_b(x1, v1, m, kinds, vecs, scal, on, F1, nb, tmp)
    elif method == 1:
        for j in range(d):
            for p in range(nb):
                v1[j, p] = v[j, p] + h * a[j, p]
                x1[j, p] = x[j, p] + h * v1[j, p]
        _power_b(F0, v1, h, work, nb, tmp, quad)
        _forces_b(x1, v1, m, kinds, vecs, scal, on, F1, nb, tmp)
    elif method == 2:
        vh, a1, vp = S[1], S[2], S[3]
        for j in range(d):
            for p in range(nb):
                vh[j, p] = v[j, p] + 0.5 * h * a[j, p]
                x1[j, p] = x[j, p] + h * vh[j, p]
        if veldep:
            for j in range(d):
                for p in range(nb):
                    vp[j, p] = vh[j, p] + 0.5 * h * a[j, p]
            _forces_b(x1, vp, m, kinds, vecs, scal, on, F1, nb, tmp)
            _accel_b(F1, invm, a1, nb)
            for j in range(d):
                for p in range(nb):
                    v1[j, p] = vh[j, p] + 0.5 * h * a1[j, p]
            _forces_b(x1, v1, m, kinds, vecs, scal, on, F1, nb, tmp)
        else:
            _forces_b(x1, vh, m, kinds, vecs, scal, on, F1, nb, tmp)
            _accel_b(F1, invm, a1, nb)
            for j in range(d):
                for p in range(nb):
                    v1[j, p] = vh[j, p] + 0.5 * h * a1[j, p]
        _trap_b(x, x1, F0, F1, work, nb, tmp, quad)
    else:
        x2, v2, x3, v3, x4, v4 = S[4], S[5], S[6], S[7], S[8], S[9]
        a2, a3, a4 = S[10], S[11], S[12]
        for j in range(d):
            for p in range(nb):
                x2[j, p] = x[j, p] + 0.5 * h * v[j, p]
                v2[j, p] = v[j, p] + 0.5 * h * a[j, p]
        _power_b(F0, v, h / 6.0, work, nb, tmp, quad)
        _forces_b(x2, v2, m, kinds, vecs, scal, on, F, nb, tmp)
        _accel_b(F, invm, a2, nb)
        _power_b(F, v2, h / 6.0 * 2.0, work, nb, tmp, quad)
        for j in range(d):
            for p in range(nb):
                x3[j, p] = x[j, p] + 0.5 * h * v2[j, p]
                v3[j, p] = v[j, p] + 0.5 * h * a2[j, p]
        _forces_b(x3, v3, m, kinds, vecs, scal, on, F, nb, tmp)
        _accel_b(F, invm, a3, nb)
        _power_b(F, v3, h / 6.0 * 2.0, work, nb, tmp, quad)
        for j in range(d):
            for p in range(nb):
                x4[j, p] = x[j, p] + h * v3[j, p]
                v4[j, p] = v[j, p] + h * a3[j, p]
        _forces_b(x4, v4, m, kinds, vecs, scal, on, F, nb, tmp)
        _accel_b(F, invm, a4, nb)
        _power_b(F, v4, h / 6.0, work, nb, tmp, quad)
        for j in range(d):
            for p in range(nb):
                x1[j, p] = x[j, p] + (h / 6.0) * (
                    v[j, p] + 2.0 * v2[j, p] + 2.0 * v3[j, p] + v4[j, p]
                )
                v1[j, p] = v[j, p] + (h / 6.0) * (
                    a[j, p] + 2.0 * a2[j, p] + 2.0 * a3[j, p] + a4[j, p]
                )
        _forces_b(x1, v1, m, kinds, vecs, scal, on, F1, nb, tmp)


BLOCK = 512


@njit(cache=True, error_model="numpy")
def _block(
    b: int,
    x0: FloatArray,
    v0: FloatArray,
    m: FloatArray,
    kinds: NDArray[np.int64],
    vecs: FloatArray,
    scal: FloatArray,
    mask: NDArray[np.bool_],
    veldep: bool,
    method: int,
    dt: float,
    t_end: float,
    max_steps: float,
    ev_on: bool,
    ev_axis: int,
    ev_value: float,
    ev_down: bool,
    ev_up: bool,
    ev_exact: bool,
    ev_rows: NDArray[np.bool_],
    quad: NDArray[np.bool_],
    rec_every: int,
    rec_x: FloatArray,
    rec_v: FloatArray,
    rec_w: FloatArray,
    out_x: FloatArray,
    out_v: FloatArray,
    out_w: FloatArray,
    ev_t: FloatArray,
    ev_x: FloatArray,
    ev_v: FloatArray,
    ev_dir: NDArray[np.int64],
    steps: NDArray[np.int64],
    nfev: NDArray[np.int64],
) -> None:
    """Integrate particles ``[b * BLOCK, (b + 1) * BLOCK)`` to their ends.

    The block's state is kept particle-innermost and compacted whenever particles
    freeze, so every pass runs over live particles only and vectorises.
    """
    n, d = x0.shape
    nf = kinds.shape[0]
    i0 = b * BLOCK
    nb = min(BLOCK, n - i0)
    idx = np.arange(i0, i0 + nb)
    x = np.empty((d, nb))
    v = np.empty((d, nb))
    for j in range(d):
        for p in range(nb):
            x[j, p] = x0[i0 + p, j]
            v[j, p] = v0[i0 + p, j]
    mm = m[i0 : i0 + nb].copy()
    invm = 1.0 / mm
    on = np.empty((nf, nb))
    for k in range(nf):
        for p in range(nb):
            on[k, p] = 1.0 if mask[k, i0 + p] else 0.0
    watch = np.zeros(nb, dtype=np.bool_)
    if ev_on:
        for p in range(nb):
            watch[p] = ev_rows[i0 + p]
    xo = np.empty((d, nb))
    vo = np.empty((d, nb))
    F = np.empty((nf, d, nb))
    Fo = np.empty((nf, d, nb))
    Fs = np.empty((nf, d, nb))
    work = np.zeros((nf, nb))
    wtot = np.zeros((nf, nb))
    S = np.empty((13, d, nb))
    tmp = np.empty(nb)
    # scalar scratch for re-steps to an event
    xs = np.empty(d)
    vs = np.empty(d)
    xe = np.empty(d)
    ve = np.empty(d)
    Fp = np.empty((nf, d))
    Fe = np.empty((nf, d))
    Fq = np.empty((nf, d))
    we = np.empty(nf)
    tq = np.empty((13, d))
    on1 = np.empty(nf, dtype=np.bool_)
    done = np.zeros(nb, dtype=np.bool_)
    cand = np.zeros(nb, dtype=np.int64)
    _forces_b(x, v, mm, kinds, vecs, scal, on, F, nb, tmp)
    per_step = 4 if method == 3 else (2 if (method == 2 and veldep) else 1)
    evals = 1
    s = 0
    t = 0.0
    ndone = 0  # frozen particles not yet compacted away (still integrated, ignored)
    while nb > ndone and s < max_steps and t < t_end:
        t_next = min((s + 1) * dt, t_end)
        h = t_next - t
        for j in range(d):
            for p in range(nb):
                xo[j, p] = x[j, p]
                vo[j, p] = v[j, p]
        for k in range(nf):
            for j in range(d):
                for p in range(nb):
                    Fo[k, j, p] = F[k, j, p]
        # the step reads the copies of the start state and writes the live arrays
        _step_b(
            method,
            xo,
            vo,
            Fo,
            h,
            mm,
            invm,
            kinds,
            vecs,
            scal,
            on,
            veldep,
            x,
            v,
            F,
            work,
            S,
            Fs,
            tmp,
            nb,
            quad,
        )
        evals += per_step
        if ev_on:
            # Branch-free, division-free pass: which particles could have crossed in
            # this step: a sign change at the ends, or a turning point of the step's
            # cubic inside it (conservative at the edges; the exact test follows).
            first = s == 0
            ncand = 0
            for p in range(nb):
                g0 = xo[ev_axis, p] - ev_value
                g1 = x[ev_axis, p] - ev_value
                va = vo[ev_axis, p]
                vb = v[ev_axis, p]
                c1 = h * va
                c2 = 3.0 * (g1 - g0) - h * (2.0 * va + vb)
                t3 = 3.0 * (2.0 * (g0 - g1) + h * (va + vb))
                inside = ((t3 > 0.0) & (c2 <= 0.0) & (-c2 <= t3)) | (
                    (t3 < 0.0) & (c2 >= 0.0) & (-c2 >= t3)
                )
                turns = inside & (t3 * (t3 * c1 - c2 * c2) * c1 <= 0.0)
                c = ((g0 > 0.0) != (g1 > 0.0)) | (va * vb <= 0.0) | turns | first
                cand[ncand] = p  # branch-free append of the candidates
                ncand += 1 if (c & watch[p] & (not done[p])) else 0
            for q in range(ncand):
                p = cand[q]
                g0 = xo[ev_axis, p] - ev_value
                g1 = x[ev_axis, p] - ev_value
                if not ev_exact:
                    fired = (ev_down and g0 > 0 and g1 <= 0) or (ev_up and g0 <= 0 and g1 > 0)
                    if s == 0 and g0 == 0.0:
                        fired = False
                    if fired:
                        i = idx[p]
                        ev_t[i] = t_next
                        ev_dir[i] = 1 if g1 > 0 else -1
                        for j in range(d):
                            ev_x[i, j] = x[j, p]
                            ev_v[i, j] = v[j, p]
                            out_x[i, j] = x[j, p]
                            out_v[i, j] = v[j, p]
                        for k in range(nf):
                            out_w[i, k] = wtot[k, p] + work[k, p]
                        steps[i] = s + 1
                        nfev[i] = evals
                        done[p] = True
                        ndone += 1
                    continue
                va = vo[ev_axis, p]
                vb = v[ev_axis, p]
                c0 = g0
                c1 = h * va
                c2 = 3.0 * (g1 - g0) - h * (2.0 * va + vb)
                c3 = 2.0 * (g0 - g1) + h * (va + vb)
                gs = g0
                if s == 0 and g0 == 0.0:
                    lead = c1 if c1 != 0 else (c2 if c2 != 0 else c3)
                    gs = math.copysign(2.2250738585072014e-308, lead) if lead != 0 else 0.0
                # A crossing needs a sign change at the ends or a turning point inside.
                if (gs > 0.0) == (g1 > 0.0) and va * vb > 0.0:
                    if c3 == 0.0:
                        continue
                    sv = -c2 / (3.0 * c3)
                    if not (sv > 0.0 and sv < 1.0) or (c1 - c2 * c2 / (3.0 * c3)) * c1 > 0.0:
                        continue
                sstar, dirn = _crossing(c0, c1, c2, c3, gs, g1, ev_down, ev_up)
                if dirn == 0:
                    continue
                tau = sstar * h
                for j in range(d):
                    xs[j] = xo[j, p]
                    vs[j] = vo[j, p]
                for k in range(nf):
                    on1[k] = on[k, p] > 0.0
                    for j in range(d):
                        Fp[k, j] = Fo[k, j, p]
                if tau > 0.0:
                    owne = _step(
                        method,
                        xs,
                        vs,
                        Fp,
                        tau,
                        mm[p],
                        invm[p],
                        kinds,
                        vecs,
                        scal,
                        on1,
                        veldep,
                        xe,
                        ve,
                        Fe,
                        we,
                        tq,
                        Fq,
                    )
                else:
                    owne = 1
                    for j in range(d):
                        xe[j] = xs[j]
                        ve[j] = vs[j]
                    for k in range(nf):
                        we[k] = 0.0
                        for j in range(d):
                            Fe[k, j] = Fp[k, j]
                evals += per_step
                xe[ev_axis] = ev_value
                if owne == 0:
                    for k in range(nf):
                        sk = 0.0
                        for j in range(d):
                            sk += (xe[j] - xs[j]) * (Fp[k, j] + Fe[k, j])
                        we[k] = 0.5 * sk
                i = idx[p]
                ev_t[i] = t + tau
                ev_dir[i] = dirn
                for j in range(d):
                    ev_x[i, j] = xe[j]
                    ev_v[i, j] = ve[j]
                    out_x[i, j] = xe[j]
                    out_v[i, j] = ve[j]
                for k in range(nf):
                    out_w[i, k] = wtot[k, p] + we[k]
                steps[i] = s + 1
                nfev[i] = evals
                done[p] = True
                ndone += 1
        for k in range(nf):
            if quad[k]:
                for p in range(nb):
                    wtot[k, p] += work[k, p]
        s += 1
        t = t_next
        # Compacting costs more than a step, so it waits until a quarter is frozen.
        if ndone > 0 and (4 * ndone >= nb or ndone == nb):
            q = 0
            for p in range(nb):
                if done[p]:
                    continue
                if q != p:
                    idx[q] = idx[p]
                    mm[q] = mm[p]
                    invm[q] = invm[p]
                    watch[q] = watch[p]
                    for j in range(d):
                        x[j, q] = x[j, p]
                        v[j, q] = v[j, p]
                    for k in range(nf):
                        on[k, q] = on[k, p]
                        wtot[k, q] = wtot[k, p]
                        for j in range(d):
                            F[k, j, q] = F[k, j, p]
                q += 1
            for p in range(nb):
                done[p] = False
            nb = q
            ndone = 0
        if rec_every > 0 and s % rec_every == 0 and s < max_steps and t < t_end:
            r = s // rec_every
            for p in range(nb):
                if done[p]:
                    continue
                i = idx[p]
                for j in range(d):
                    rec_x[r, i, j] = x[j, p]
                    rec_v[r, i, j] = v[j, p]
                for k in range(nf):
                    rec_w[r, i, k] = wtot[k, p]
    for p in range(nb):
        if done[p]:
            continue
        i = idx[p]
        for j in range(d):
            out_x[i, j] = x[j, p]
            out_v[i, j] = v[j, p]
        for k in range(nf):
            out_w[i, k] = wtot[k, p]
        steps[i] = s
        nfev[i] = evals


@njit(cache=True, error_model="numpy")
def _serial(nblocks: int, *args):  # type: ignore[no-untyped-def]
    for b in range(nblocks):
        _block(b, *args)


@njit(cache=True, error_model="numpy", parallel=True)
def _parallel(nblocks: int, *args):  # type: ignore[no-untyped-def]
    for b in prange(nblocks):
        _block(b, *args)

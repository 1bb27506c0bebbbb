"""IAS15 compiled, for a whole system stepped together: the Gauss-Radau
predictor-corrector of :mod:`vecmech.integrators.gauss_radau` under direct-sum
and uniform gravity.

:func:`advance` is :func:`vecmech.kernels.bodies.advance`'s counterpart for the
adaptive method: the same forces (``bodies._forces``, the gravity kernels the
numpy driver calls), the same records, the same resumable loop of calls and
return codes; and the step is the numpy stepper's, rule by rule: every rule on
the state (the position and velocity at a node, the divided differences, the
update of ``b``, the predictor, the compensated sums, the step-size rule and the
corrector's stop) is the function of :mod:`~vecmech.integrators.gauss_radau`
itself, compiled here (``register_jitable``) and called on one component at a
time, in the order the numpy stepper applies it to whole arrays. So a run here
and on the numpy driver agree to the last bit (tested).

The carried state (the last step's ``b`` as ``(n, d, 7)``, the compensations
``cs (2, n, d)`` of ``x`` and ``v``, and ``hs``: the next step to try, the last
step's size and whether there was one) lives in the caller's arrays.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numba.extending import register_jitable

from ..integrators import gauss_radau as gr
from ..integrators.control import ACCEPTED, STOPPED, retry_loop
from .bodies import DONE, MET, MORE, NONFINITE, _accel, _finite, _forces
from .cache import BARE

__all__ = ["COMPILED_FROM", "DONE", "FAILED", "MET", "MORE", "NONFINITE", "advance"]

#: The modules (beside this one) compiled into :func:`advance`, for
#: :func:`.cache.drop_stale_cache`.
COMPILED_FROM = (
    "bodies.py",
    "../compiled/gravity.py",
    "../integrators/gauss_radau.py",
    "../integrators/control.py",
)
#: What :func:`advance` returns when the step size collapsed (the driver then says so).
FAILED = 4

for _f in (
    gr.displacement,
    gr.velocity_change,
    gr.newton_coefficient,
    gr.update_b,
    gr.newton_from_b,
    gr.predict,
    gr.compensated_add,
    gr.compensated_sum,
    gr.scaled_error,
    gr.end_derivatives,
    gr.timescale2,
    gr.timescale_error,
    gr.next_step,
    gr.corrector_done,
):
    register_jitable(error_model="numpy")(_f)

_NODES = np.array(gr.RADAU_NODES)
#: The step-size rules' codes (``control[3]``).
_GLOBAL, _PRS23 = float(gr.RULES["global"]), float(gr.RULES["prs23"])


@njit(**BARE)
def _amax(a):  # type: ignore[no-untyped-def]
    n, d = a.shape
    out = 0.0
    for i in range(n):
        for c in range(d):
            out = max(out, abs(a[i, c]))
    return out


@njit(**BARE)
def _error(control, a0, B, a):  # type: ignore[no-untyped-def]
    """A step's scaled error by the rule ``control[3]`` (``gr.RULES``), as
    :meth:`~vecmech.integrators.gauss_radau.RadauControl.error` computes it."""
    epsilon, safety = control[0], control[1]
    n, d = a.shape
    glob = math.inf
    if control[3] != _PRS23:
        b6 = 0.0
        for i in range(n):
            for c in range(d):
                b6 = max(b6, abs(B[i, c, 6]))
        glob = gr.scaled_error(b6, _amax(a), epsilon, safety)
        if control[3] == _GLOBAL:
            return glob
    shortest = math.inf
    for i in range(n):
        y2, y3, y4 = 0.0, 0.0, 0.0
        for c in range(d):
            acc, jerk, snap = gr.end_derivatives(a0[i, c], B[i, c])
            y2, y3, y4 = y2 + acc * acc, y3 + jerk * jerk, y4 + snap * snap
        tau2 = gr.timescale2(y2, y3, y4)
        if tau2 > 0.0 and tau2 < shortest:
            shortest = tau2
    return min(gr.timescale_error(shortest, epsilon, safety), glob)


@njit(**BARE, forceinline=True)
def _at_node(model, node, t, h):  # type: ignore[no-untyped-def]
    """The positions at ``node`` of the step of ``h`` (the velocities are not
    needed: gravity does not read them), the forces and the acceleration there."""
    forces, x, v, F, a0, B, _, xs, a, _, cs = model
    kinds, G_, eps2, const, W, inv_m, xt = forces
    s = _NODES[node]
    n, d = x.shape
    for i in range(n):
        for c in range(d):
            dx = gr.displacement(v[i, c], a0[i, c], B[i, c], h, s)
            xs[i, c] = gr.compensated_sum(x[i, c], cs[0, i, c], dx)
    met = _forces(kinds, G_, eps2, const, xs, W, xt, F)
    _accel(F, inv_m, a)
    return met


@njit(**BARE, forceinline=True)
def _update(model, node):  # type: ignore[no-untyped-def]
    """Each component's divided difference at ``node``, its change, and ``b``."""
    a0, B, G, a, dg = model[4], model[5], model[6], model[8], model[9]
    n, d = a0.shape
    for i in range(n):
        for c in range(d):
            g = gr.newton_coefficient(node, a[i, c], a0[i, c], G[i, c])
            dg[i, c] = g - G[i, c, node - 1]
            G[i, c, node - 1] = g
            gr.update_b(node, dg[i, c], B[i, c])


@njit(**BARE, forceinline=True)
def _sizes(model):  # type: ignore[no-untyped-def]
    return _amax(model[9]), _amax(model[8])


#: The one corrector (:func:`vecmech.integrators.gauss_radau.corrector`), over this
#: kernel's operations on one component at a time.
_sweeps = njit(**BARE, forceinline=True)(gr.corrector(_at_node, _update, _sizes))


@njit(**BARE)
def _step(forces, control, x, v, F, a0, h, Bp, q, B, G, xs, a, dg, x1, v1, cs):  # type: ignore[no-untyped-def]
    """One trial step of size ``h`` from ``x, v (n, d)`` with the forces ``F`` there
    (``a0`` their acceleration), the last step's ``Bp`` predicted ``q`` times on
    (``q`` 0: no last step). The end state goes to ``x1, v1`` and the new
    compensations stay in ``cs`` only when accepted by the caller (this writes
    ``cs[0:2]`` copies into ``cs[2:4]``). Returns (scaled error, evaluations, met)."""
    n, d = x.shape
    for i in range(n):
        for c in range(d):
            if q > 0.0:
                gr.predict(Bp[i, c], q, B[i, c])
            else:
                B[i, c, :] = 0.0
            gr.newton_from_b(B[i, c], G[i, c])
    model = (forces, x, v, F, a0, B, G, xs, a, dg, cs)
    evals, met = _sweeps(model, 0.0, h)
    error = _error(control, a0, B, a)
    for i in range(n):
        for c in range(d):
            dx = gr.displacement(v[i, c], a0[i, c], B[i, c], h, 1.0)
            dv = gr.velocity_change(a0[i, c], B[i, c], h, 1.0)
            x1[i, c], cs[2, i, c] = gr.compensated_add(x[i, c], cs[0, i, c], dx)
            v1[i, c], cs[3, i, c] = gr.compensated_add(v[i, c], cs[1, i, c], dv)
    return error, evals, met


@njit(**BARE)
def _trial(model, h):  # type: ignore[no-untyped-def]
    """A trial step of size ``h`` (``model``: see :func:`_accepted`): its scaled
    error, and whether two bodies met; its evaluations added to ``tally[0]``."""
    forces, control, x, v, F, a0, Bp, cs, hs, scratch, tally = model
    B, Gn, xs, a, dg, x1, v1 = scratch
    q = h / hs[1] if hs[2] != 0.0 else 0.0
    error, evals, met = _step(forces, control, x, v, F, a0, h, Bp, q, B, Gn, xs, a, dg, x1, v1, cs)
    tally[0] += evals
    return error, met


@njit(**BARE)
def _resize(model, h, error):  # type: ignore[no-untyped-def]
    control = model[1]
    return gr.next_step(h, error, control[1], control[2])


#: The one loop of trial steps (:func:`vecmech.integrators.control.retry_loop`),
#: over this kernel's trial step and step-size rule.
_retry = njit(**BARE)(retry_loop(_trial, _resize))


@njit(**BARE)
def _accepted(forces, control, x, v, F, a0, t, t_end, dt, Bp, cs, hs, scratch, tally):  # type: ignore[no-untyped-def]
    """Trial steps from time ``t`` until one is accepted, as the driver takes them
    (:data:`_retry`): returns the step's size, :data:`MORE` (accepted: the end
    state in ``scratch``'s ``x1, v1``, the next step to try in ``hs[0]``) or
    :data:`MET` or :data:`FAILED`, and the evaluations made."""
    tally[0] = 0
    model = (forces, control, x, v, F, a0, Bp, cs, hs, scratch, tally)
    h, code, after = _retry(model, min(hs[0], t_end - t), t, dt)
    if code == ACCEPTED:
        hs[0] = after
        return h, MORE, tally[0]
    return h, (MET if code == STOPPED else FAILED), tally[0]


@njit(cache=True, error_model="numpy", nogil=True)
def advance(  # type: ignore[no-untyped-def]
    control,
    kinds,
    G,
    eps2,
    const,
    W,
    m,
    x,
    v,
    F,
    Bp,
    cs,
    hs,
    dt,
    t_end,
    max_steps,
    every,
    rec_t,
    rec_x,
    rec_v,
    clock,
    counters,
    limit,
):
    """Take up to ``limit`` accepted IAS15 steps from ``x, v (n, d)`` at time
    ``clock[0]`` with the forces ``F (k, n, d)`` there (evaluated here when
    ``counters[2]`` is 0), recording as :func:`vecmech.kernels.bodies.advance`
    does (``counters``: steps, rows, evaluations). ``control``: epsilon, safety,
    the most growth and the rule's code (``RadauControl.as_array``); ``Bp (n, d,
    7)``, ``cs (4, n, d)`` (the compensations in rows 0 and 1) and ``hs (3,)`` the
    carried state (see the module's docstring); the forces ``kinds, G, eps2,
    const, W`` and the masses ``m`` as there; a step size below
    :data:`~vecmech.integrators.control.STEP_FLOOR` ``max(|t|, dt)`` returns
    :data:`FAILED`, where the driver fails."""
    n, d = x.shape
    inv_m = 1.0 / m
    xt = np.zeros((3, n))
    forces = (kinds, G, eps2, const, W, inv_m, xt)
    B, Gn = np.empty((n, d, 7)), np.empty((n, d, 7))
    a0, a, dg = np.empty((n, d)), np.empty((n, d)), np.empty((n, d))
    xs, x1, v1 = np.empty((n, d)), np.empty((n, d)), np.empty((n, d))
    scratch = (B, Gn, xs, a, dg, x1, v1)
    tally = np.zeros(1, dtype=np.int64)
    steps, rows, nfev = counters[0], counters[1], counters[2]
    t = clock[0]
    code = MORE
    if nfev == 0:
        if _forces(kinds, G, eps2, const, x, W, xt, F):
            return MET
        nfev = 1
    for _ in range(limit):
        if steps >= max_steps or t >= t_end:
            code = DONE
            break
        if rows >= rec_t.shape[0]:
            break
        _accel(F, inv_m, a0)
        h, code, evals = _accepted(
            forces, control, x, v, F, a0, t, t_end, dt, Bp, cs, hs, scratch, tally
        )
        nfev += evals
        if code != MORE:
            break
        if not _finite(x1, v1):
            code = NONFINITE
            break
        x[:], v[:] = x1, v1
        Bp[:] = B
        cs[0], cs[1] = cs[2], cs[3]
        hs[1], hs[2] = h, 1.0
        met = _forces(kinds, G, eps2, const, x, W, xt, F)  # the end forces
        nfev += 1
        if met:
            code = MET
            break
        steps += 1
        t = t + h
        if steps >= max_steps or t >= t_end or (every > 0 and steps % every == 0):
            rec_t[rows] = t
            rec_x[rows] = x
            rec_v[rows] = v
            rows += 1
    counters[0], counters[1], counters[2] = steps, rows, nfev
    clock[0] = t
    return code

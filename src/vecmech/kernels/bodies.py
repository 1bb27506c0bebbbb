"""Coupled bodies, compiled: a whole system stepped together, its forces coupling them.

:func:`advance` takes up to ``limit`` steps of a fixed-step method on the whole
state ``x, v (n, d)`` under direct-sum gravity (:mod:`.gravity`'s kernels, the
ones the numpy driver calls) and constant forces (uniform gravity), recording
every ``every``-th step. The method is its scheme, read from arrays at run time:

- a splitting (``kind`` :data:`SPLIT`): the kick coefficients ``kicks (K+1,)`` and
  drift coefficients ``drifts (K,)`` of
  :class:`~vecmech.integrators.SplittingCoefficients`;
- a Runge-Kutta tableau (``kind`` :data:`RK`): ``A (S, S)`` (row ``s`` holds
  ``a_s0 .. a_s,s-1``, zero past them), the stage times ``c (S,)``, the weights
  ``b (S,)`` and their ``denominator`` (:class:`~vecmech.integrators.Tableau`, not
  first-same-as-last).

Each is stepped by the numpy driver's own interpreter
(:func:`~vecmech.integrators.splitting.kick_drift`,
:func:`~vecmech.integrators.runge_kutta.explicit_stages`), compiled here over this
executor's operations on its arrays.

With a box whose contacts follow the chapter's rule (``resolve = "clamp"``), a
particle past a wall after a step is put on it and its normal velocity reflected,
each contact logged and the kinetic energy it changed booked as the walls' work:
the driver's rule itself (:func:`vecmech.boundaries.clamp_to_box` and
:func:`~vecmech.boundaries.reflection_work`, compiled here).

The arithmetic is therefore the numpy steppers' term for term (the forces
summed in list order and multiplied by ``1 / m``), and a run here and on the
numpy driver agree to the last bit (the tests compare them). The forces are all
velocity-independent, so a step's end forces are those at its end position.

``advance`` is resumable: the state, the forces at it and the counters live in
the caller's arrays, so a long run is a loop of calls (between which the caller
reports progress and may stop) and a full record buffer is replaced by a larger
one. It returns :data:`DONE` (the run reached ``t_end`` or ``max_steps``),
:data:`MORE` (``limit`` steps taken, or the record buffer full), or, leaving the
state at the last good step, :data:`NONFINITE` (a state went NaN or infinite) or
:data:`MET` (two bodies at zero distance under unsoftened gravity); the caller
then runs the numpy driver, which says where.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba.extending import register_jitable
from numpy.typing import NDArray

from ..boundaries import clamp_to_box, reflection_work
from ..compiled.gravity import (
    ROWS_MIN_BODIES,
    _gravity_energy_serial,
    _gravity_pairs,
    _gravity_rows_serial,
)
from ..integrators.runge_kutta import explicit_stages
from ..integrators.splitting import kick_drift
from .cache import BARE
from .walls import MAX_SEGMENTS  # noqa: F401  (importing it makes the contact rules compilable)

__all__ = [
    "COMPILED_FROM",
    "CONST",
    "DONE",
    "MET",
    "MORE",
    "NONFINITE",
    "PAIR",
    "RK",
    "SPLIT",
    "advance",
]

FloatArray = NDArray[np.float64]

#: The modules (beside this one) whose code is compiled into this one's kernels,
#: for :func:`.cache.drop_stale_cache`: the gravity kernels, the contact rules and
#: the splitting and Runge-Kutta interpreters.
COMPILED_FROM = (
    "../compiled/gravity.py",
    "../boundaries.py",
    "../integrators/splitting.py",
    "../integrators/runge_kutta.py",
)
for _rule in (clamp_to_box, reflection_work):  # (the driver's own, compiled here)
    register_jitable(error_model="numpy")(_rule)
#: Scheme kinds.
SPLIT, RK = 0, 1
#: Force kinds: a constant force per particle, or pairwise gravity.
CONST, PAIR = 0, 1
#: What :func:`advance` returns.
DONE, MORE, NONFINITE, MET = 0, 1, 2, 3


@njit(**BARE)
def _forces(kinds, G, eps2, const, x, W, xt, F):  # type: ignore[no-untyped-def]
    """Each force's contribution at positions ``x (n, d)`` into ``F (k, n, d)``: a
    pair law as :meth:`vecmech.forces.pairs.InverseSquare.force` computes it, of
    coupling ``G[j]`` and weights ``W[j] (n,)`` (the masses for gravity, the charges
    for the Coulomb force; the pair kernel below :data:`ROWS_MIN_BODIES` bodies, the
    row kernel on ``xt (3, n)`` from there), or the constant ``const[j]``; True when
    two bodies meet under an unsoftened pair law."""
    n = x.shape[0]
    met = False
    for j in range(kinds.shape[0]):
        if kinds[j] == CONST:
            _copy(const[j], F[j])
        elif n < 2:
            F[j, :, :] = 0.0
        elif n < ROWS_MIN_BODIES:
            met |= _gravity_pairs(x, W[j], G[j], eps2[j], F[j]) > 0
        else:
            _pad(x, xt)
            zeros = _gravity_rows_serial(xt, W[j], G[j], eps2[j], F[j])
            met |= zeros > (n if eps2[j] == 0.0 else 0)
    return met


@njit(**BARE)
def _copy(src, dst):  # type: ignore[no-untyped-def]
    """``dst[:] = src`` for ``(n, d)`` arrays, element by element (a slice
    assignment may copy through a temporary, which needs an allocation)."""
    n, d = src.shape
    for i in range(n):
        for c in range(d):
            dst[i, c] = src[i, c]


@njit(**BARE)
def _pad(x, xt):  # type: ignore[no-untyped-def]
    """``x (n, d)`` into the row kernels' ``xt (3, n)``, missing components zero."""
    n, d = x.shape
    for k in range(3):
        for i in range(n):
            xt[k, i] = x[i, k] if k < d else 0.0


@njit(**BARE)
def _accel(F, inv_m, acc):  # type: ignore[no-untyped-def]
    """``acc = (F_0 + F_1 + ..) * (1 / m)``, the forces summed in list order."""
    k, n, d = F.shape
    for i in range(n):
        for c in range(d):
            s = F[0, i, c]
            for j in range(1, k):
                s = s + F[j, i, c]
            acc[i, c] = s * inv_m[i]


@njit(**BARE)
def _axpy(y, a, x):  # type: ignore[no-untyped-def]
    """``y = y + a x`` elementwise."""
    n, d = y.shape
    for i in range(n):
        for c in range(d):
            y[i, c] = y[i, c] + a * x[i, c]


@njit(**BARE, forceinline=True)
def _evaluate(model, t, x, v, acc, s, F):  # type: ignore[no-untyped-def]
    """The forces at ``x`` into ``F`` (they do not read the velocity): :func:`_forces`."""
    kinds, G, eps2, const, W, _, xt = model
    return _forces(kinds, G, eps2, const, x, W, xt, F)


@njit(**BARE, forceinline=True)
def _model_accel(model, F, acc):  # type: ignore[no-untyped-def]
    _accel(F, model[5], acc)


@njit(**BARE, forceinline=True)
def _drift(model, x, v, s):  # type: ignore[no-untyped-def]
    """``x = x + s v`` (nothing to hold)."""
    _axpy(x, s, v)


@njit(**BARE, forceinline=True)
def _no_work(model, s, F, v, first):  # type: ignore[no-untyped-def]
    """(The work of these forces is ``-ΔU``: no quadrature.)"""


@njit(**BARE, forceinline=True)
def _free(model, x, v):  # type: ignore[no-untyped-def]
    """(Nothing holds the velocity.)"""


#: The one splitting interpreter (:func:`vecmech.integrators.splitting.kick_drift`),
#: over this executor's operations.
_kick_drift = njit(**BARE, forceinline=True)(
    kick_drift(_evaluate, _model_accel, _axpy, _drift, _no_work, _free)
)


@njit(**BARE)
def _split_step(kicks, drifts, forces, h, x, v, F, acc):  # type: ignore[no-untyped-def]
    """One kick-drift step of size ``h`` in place (``F`` the forces at the start on
    entry, at the end on return); returns (evaluations, met)."""
    evals, met = _kick_drift(kicks, drifts, False, False, 0.0, h, x, v, F, acc, forces)
    if kicks[kicks.shape[0] - 1] == 0.0:  # the end forces (the last kick had none)
        met |= _evaluate(forces, 0.0, x, v, acc, 0.0, F)
        evals += 1
    return evals, met


@njit(**BARE, forceinline=True)
def _stage_evaluate(model, t, x, v, F):  # type: ignore[no-untyped-def]
    return _evaluate(model, t, x, v, x, 0.0, F)


@njit(**BARE, forceinline=True)
def _no_power(model, s, F, v):  # type: ignore[no-untyped-def]
    """(The work of these forces is ``-ΔU``: no quadrature.)"""


@njit(**BARE, forceinline=True)
def _set(y, z):  # type: ignore[no-untyped-def]
    """``y = z``."""
    _copy(z, y)


@njit(**BARE, forceinline=True)
def _axpy2(x, v, s, y, z):  # type: ignore[no-untyped-def]
    """``x, v = x + s y, v + s z`` elementwise."""
    n, d = x.shape
    for i in range(n):
        for c in range(d):
            x[i, c] = x[i, c] + s * y[i, c]
            v[i, c] = v[i, c] + s * z[i, c]


@njit(**BARE, forceinline=True)
def _scale2(x, v, s, y, z):  # type: ignore[no-untyped-def]
    """``x, v = s y, s z`` elementwise."""
    n, d = x.shape
    for i in range(n):
        for c in range(d):
            x[i, c] = s * y[i, c]
            v[i, c] = s * z[i, c]


#: The one Runge-Kutta interpreter (:func:`vecmech.integrators.runge_kutta.explicit_stages`),
#: over this executor's operations.
_stages = njit(**BARE, forceinline=True)(
    explicit_stages(_stage_evaluate, _model_accel, _no_power, _set, _axpy2, _scale2)
)


@njit(**BARE)
def _rk_step(A, c, b, denominator, forces, h, x, v, F, kx, kv, xs, vs):  # type: ignore[no-untyped-def]
    """One Runge-Kutta step of size ``h`` in place, stages ``kx, kv (S, n, d)``;
    ``F`` as in :func:`_split_step`. Returns (evaluations, met)."""
    evals, met = _stages(A, c, b, denominator, False, 0.0, h, x, v, F, kx, kv, xs, vs, forces)
    met |= _evaluate(forces, 0.0, x, v, x, 0.0, F)  # the end forces
    return evals + 1, met


@njit(**BARE)
def _finite(x, v):  # type: ignore[no-untyped-def]
    n, d = x.shape
    for i in range(n):
        for c in range(d):
            if not (np.isfinite(x[i, c]) and np.isfinite(v[i, c])):
                return False
    return True


@njit(cache=True, error_model="numpy", nogil=True)
def advance(  # type: ignore[no-untyped-def]
    kind,
    kicks,
    drifts,
    A,
    c,
    b,
    denominator,
    kinds,
    G,
    eps2,
    const,
    W,
    m,
    x,
    v,
    F,
    dt,
    t_end,
    max_steps,
    every,
    box,
    rec_t,
    rec_x,
    rec_v,
    rec_b,
    log_t,
    log_i,
    log_w,
    log_v,
    clock,
    counters,
    limit,
):
    """Take up to ``limit`` steps from the state ``x, v (n, d)`` at time ``clock[0]``
    with the forces ``F (k, n, d)`` there (evaluated here when ``counters[2]``, the
    evaluations so far, is 0), appending every ``every``-th state and the last to
    ``rec_t (R,)``, ``rec_x, rec_v (R, n, d)`` and the walls' work so far
    (``clock[1]``) to ``rec_b (R,)`` from row ``counters[1]``; ``counters[0]`` is
    the steps taken. ``every`` 0 records the end only. The forces: their
    ``kinds (k,)``, each pair law's coupling ``G`` and ``eps2 (k,)`` and weights
    ``W (k, n)``, each constant force ``const (k, n, d)`` (see :func:`_forces`);
    ``m (n,)`` the masses.

    ``box (8,)``: the low and the high walls (open sides infinite), the
    restitution, and 1 for the clamp rule (0: no walls). Its contacts go to the log
    from row ``counters[3]``: time, particle, wall (``2 axis + side``), velocity
    before and after ``log_v (L, 2, d)``. See the module's docstring for the return
    codes."""
    n, d = x.shape
    inv_m = 1.0 / m
    xt = np.zeros((3, n))
    forces = (kinds, G, eps2, const, W, inv_m, xt)
    S = b.shape[0]
    acc = np.empty((n, d))
    kx, kv = np.empty((S, n, d)), np.empty((S, n, d))
    xs, vs = np.empty((n, d)), np.empty((n, d))
    x0, v0, vb = np.empty((n, d)), np.empty((n, d)), np.empty((n, d))
    every_row, no_row = np.arange(n), np.zeros(n, dtype=np.bool_)  # (the clamp's, made once)
    steps, rows, nfev, ncont = counters[0], counters[1], counters[2], counters[3]
    t, walls = clock[0], clock[1]
    code = MORE
    if nfev == 0:
        if _forces(kinds, G, eps2, const, x, W, xt, F):
            return MET
        nfev = 1
    for _ in range(limit):
        if steps >= max_steps or t >= t_end:
            code = DONE
            break
        if rows >= rec_t.shape[0] or (box[7] != 0.0 and ncont + n * d > log_t.shape[0]):
            break
        t1 = min((steps + 1) * dt, t_end)
        h = t1 - t
        x0[:], v0[:] = x, v
        if kind == SPLIT:
            evals, met = _split_step(kicks, drifts, forces, h, x, v, F, acc)
        else:
            evals, met = _rk_step(A, c, b, denominator, forces, h, x, v, F, kx, kv, xs, vs)
        if met or not _finite(x, v):
            x[:], v[:] = x0, v0  # the last good state (the caller runs the driver)
            code = MET if met else NONFINITE
            break
        nfev += evals
        steps += 1
        t = t1
        if box[7] != 0.0:
            hits, work = _clamp(box, m, x, v, vb, every_row, no_row, t, ncont, log_t, log_i, log_w,
                                log_v)  # fmt: skip
            if hits:
                ncont += hits
                walls += work
                _forces(kinds, G, eps2, const, x, W, xt, F)  # at the clamped state
                nfev += 1
        if steps >= max_steps or t >= t_end or (every > 0 and steps % every == 0):
            rec_t[rows] = t
            rec_x[rows] = x
            rec_v[rows] = v
            rec_b[rows] = walls
            rows += 1
    counters[0], counters[1], counters[2], counters[3] = steps, rows, nfev, ncont
    clock[0], clock[1] = t, walls
    return code


@njit(cache=True, error_model="numpy")
def _any_past(box, x):  # type: ignore[no-untyped-def]
    """Whether a particle of ``x (n, d)`` is past a wall of ``box`` (the candidates
    the driver's clamp looks at, :meth:`vecmech.engine.walls.Walls.clamp`)."""
    n, d = x.shape
    for i in range(n):
        for k in range(d):
            if x[i, k] < box[k] or x[i, k] > box[3 + k]:
                return True
    return False


@njit(cache=True, error_model="numpy")
def _clamp(box, m, x, v, vb, every, none, t, ncont, log_t, log_i, log_w, log_v):  # type: ignore[no-untyped-def]
    """The chapter's wall rule in place, the driver's own
    (:func:`vecmech.boundaries.clamp_to_box` on the box's walls ``box[0:3]``,
    ``box[3:6]`` and restitution ``box[6]``, over ``every`` particle, ``none``
    skipped), each contact logged from row ``ncont`` (``vb (n, d)``: room for the
    velocities before). Returns the contacts and the kinetic energy they changed
    (J, :func:`vecmech.boundaries.reflection_work`)."""
    if not _any_past(box, x):  # (most steps: nothing to do, and nothing to call)
        return 0, 0.0
    hits = clamp_to_box(box[0:3], box[3:6], box[6], x, v, every, none, vb, log_i, log_w, log_v,
                        ncont)  # fmt: skip
    log_t[ncont : ncont + hits] = t
    return hits, reflection_work(m, vb, v)


@njit(cache=True, error_model="numpy")
def potential_rows(X, m, eps2, out):  # type: ignore[no-untyped-def]
    """The pair sums of :func:`.gravity.gravity_potential` at each recorded state
    ``X (R, n, d)`` into ``out (R, n)`` (its ``rows``; the caller sums each row as
    that function does)."""
    R, n = X.shape[0], X.shape[1]
    xt = np.zeros((3, n))
    for r in range(R):
        _pad(X[r], xt)
        _gravity_energy_serial(xt, m, eps2, out[r])

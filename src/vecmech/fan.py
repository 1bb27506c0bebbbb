"""Compiled path for independent particles under fields (the launch-fan family).

When every force is a field that acts on each particle alone (uniform gravity,
constant force, linear and quadratic drag), particles do not interact, so each
one is integrated to its end in one compiled loop, particle by particle, in
parallel over particles when the batch is large enough to pay for the threads.
The arithmetic is the general driver's, step for step: the same step times, the
same interpolant and root finding for events, the same re-step to the event,
the same work quadrature; results agree with the numpy path to rounding.

:func:`try_fan` is called by :func:`vecmech.simulate`; it returns ``None`` when
the problem is not of this family and the general driver runs instead.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numba
import numpy as np
from numpy.typing import NDArray

from .fan_kernels import BLOCK, _parallel, _serial
from .forces import Constant, LinearDrag, QuadraticDrag, UniformGravity
from .result import EventTable, Result

if TYPE_CHECKING:
    from .run import _Run

FloatArray = NDArray[np.float64]

# Parallel regions cost microseconds to milliseconds on small machines: below this
# many particle-steps the serial loop wins.
PARALLEL_MIN_WORK = 200_000
# The kernels take tens of seconds to compile the first time (then they are cached
# on disk), so small problems, where the numpy driver takes milliseconds, stay there.
MIN_PARTICLES = 256
MIN_WORK = 5_000_000

_KIND = {UniformGravity: 0, Constant: 1, LinearDrag: 2, QuadraticDrag: 3}
_METHOD = {"euler": 0, "euler-cromer": 1, "verlet": 2, "rk4": 3}


def worthwhile(run: _Run) -> bool:
    """Whether a batch is large enough to be worth the compiled loop."""
    steps = run.max_steps if math.isfinite(run.max_steps) else run.t_end / run.dt
    return run.sys.n >= MIN_PARTICLES or run.sys.n * steps >= MIN_WORK


def eligible(run: _Run) -> bool:
    """Whether a run is of the independent-particles-under-fields family."""
    if run.box is not None or run.integ.name not in _METHOD:
        return False
    if any(type(f) not in _KIND for f in run.fs.forces) or not run.fs.forces:
        return False
    if len(run.events) > 1:
        return False
    if run.events:
        ev = run.events[0]
        if not (ev.freeze or (ev.terminal and run.sys.n == 1)):
            return False
    return True


def run_fan(run: _Run, parallel: bool | None = None) -> Result:
    """Integrate an eligible run with the compiled per-particle loop."""
    sysm = run.sys
    n, d = sysm.n, sysm.d
    forces = run.fs.forces
    nf = len(forces)
    kinds = np.asarray([_KIND[type(f)] for f in forces], dtype=np.int64)
    vecs = np.zeros((nf, d))
    scal = np.zeros(nf)
    mask = np.zeros((nf, n), dtype=bool)
    for k, f in enumerate(forces):
        if isinstance(f, UniformGravity):
            vecs[k] = f.g
        elif isinstance(f, Constant):
            vecs[k] = f.vector
        elif isinstance(f, LinearDrag):
            vecs[k], scal[k] = f.wind, f.b
        elif isinstance(f, QuadraticDrag):
            vecs[k], scal[k] = f.wind, f.c
        mask[k] = True if f._idx is None else np.isin(np.arange(n), f._idx)
    veldep = bool(run.fs.velocity_dependent)
    ev = run.events[0] if run.events else None
    ev_rows = np.zeros(n, dtype=bool)
    if ev is not None:
        ev_rows[ev.rows] = True
    down, up = ev.wants if ev is not None else (False, False)
    rec_every = run.record_every if run.record == "steps" else 0
    max_steps = float(run.max_steps)
    t_end = float(run.t_end)
    if rec_every:
        cap_steps = max_steps if math.isfinite(max_steps) else math.ceil(t_end / run.dt)
        nrec_cap = int(cap_steps) // rec_every + 2
    else:
        nrec_cap = 1
    # The kernel's outputs, in its argument order (from rec_x to nfev).
    outputs = (
        np.zeros((nrec_cap, n, d)),  # rec_x
        np.zeros((nrec_cap, n, d)),  # rec_v
        np.zeros((nrec_cap, n, nf)),  # rec_w
        np.empty((n, d)),  # out_x
        np.empty((n, d)),  # out_v
        np.empty((n, nf)),  # out_w
        np.full(n, np.nan),  # ev_t
        np.full((n, d), np.nan),  # ev_x
        np.full((n, d), np.nan),  # ev_v
        np.zeros(n, dtype=np.int64),  # ev_dir
        np.zeros(n, dtype=np.int64),  # steps
        np.zeros(n, dtype=np.int64),  # nfev
    )
    x0 = np.ascontiguousarray(sysm.x)
    v0 = np.ascontiguousarray(sysm.v)
    args = (
        x0,
        v0,
        sysm.m,
        kinds,
        vecs,
        scal,
        mask,
        veldep,
        _METHOD[run.integ.name],
        float(run.dt),
        t_end,
        max_steps,
        ev is not None,
        ev.axis_index if ev else 0,
        float(ev.value) if ev else 0.0,
        down,
        up,
        bool(ev.locate == "exact") if ev else True,
        ev_rows,
        run.quad.copy(),
        rec_every,
        *outputs,
    )
    if parallel is None:
        est = n * (max_steps if math.isfinite(max_steps) else t_end / run.dt)
        parallel = numba.get_num_threads() > 1 and est >= PARALLEL_MIN_WORK
    nblocks = (n + BLOCK - 1) // BLOCK
    (_parallel if parallel else _serial)(nblocks, *args)
    return _assemble(run, rec_every, *outputs)


def _assemble(
    run: _Run,
    rec_every: int,
    *arrays: NDArray[Any],
) -> Result:
    """Turn the kernel's output arrays (in the kernel's argument order, from ``rec_x``
    to ``nfev``) into a Result with the general driver's conventions."""
    rec_x, rec_v, rec_w, out_x, out_v, out_w, ev_t, ev_x, ev_v, ev_dir, steps, nfev = arrays
    sysm = run.sys
    m = sysm.m
    U0_particles = _per_particle_potential(run, sysm.x)
    fired = ev_dir != 0
    S = int(steps.max())
    frozen_all = bool(run.events) and bool(fired.all())
    t_final = min(S * run.dt, run.t_end)
    if run.events and run.events[0].terminal:
        t_final = float(ev_t[0]) if fired[0] else t_final
    # recorded rows: 0, every rec_every-th step before the end, and the end
    rows = [0] + (
        [k for k in range(1, S // rec_every + 1) if k * rec_every < S] if rec_every else []
    )
    times = [0.0] + [min(k * rec_every * run.dt, run.t_end) for k in rows[1:]] + [t_final]
    k_tot = len(times)
    X = np.empty((k_tot, sysm.n, sysm.d))
    V = np.empty_like(X)
    W = np.zeros((k_tot, sysm.n, out_w.shape[1]))
    X[0], V[0] = sysm.x, sysm.v
    for r, k in enumerate(rows[1:], start=1):
        X[r], V[r], W[r] = rec_x[k], rec_v[k], rec_w[k]
        late = steps <= k * rec_every  # stopped by this record: it holds the final state
        X[r, late], V[r, late], W[r, late] = out_x[late], out_v[late], out_w[late]
    X[-1], V[-1], W[-1] = out_x, out_v, out_w
    ke = 0.5 * np.einsum("n,knd->k", m, V * V)
    U = np.stack([np.asarray([f.potential(X[r], m) for f in run.fs.forces]) for r in range(k_tot)])
    work = np.where(run.quad[None, :], W.sum(axis=1), run.U0[None, :] - U)
    order = np.nonzero(fired)[0]
    order = order[np.argsort(ev_t[order], kind="stable")]
    names = sysm.names
    events = EventTable(
        run.events[0].name if run.events else "",
        ev_t[order],
        [names[i] for i in order],
        ev_x[order],
        ev_v[order],
        ev_dir[order],
    )
    if run.events and run.events[0].terminal and fired.any():
        status = "terminated"
        message = f"terminal event {run.events[0].name!r} ({sysm.names[0]}) at t = {t_final:.9g} s"
    elif frozen_all:
        status, message = "completed", "every particle was frozen by an event"
    elif S >= run.max_steps:
        status, message = "completed", f"max_steps = {S} reached at t = {t_final:.9g} s"
    else:
        status, message = "completed", f"t_end = {run.t_end:.9g} s reached after {S} steps"
    if S == 0:
        message = "nothing to do: t_end or max_steps already reached"
        X, V, ke, U, work = X[:1], V[:1], ke[:1], U[:1], work[:1]
        times = times[:1]
    return Result(
        t=np.asarray(times),
        x=X,
        v=V,
        kinetic=np.asarray(ke),
        potential=U.sum(axis=1),
        names=list(sysm.names),
        m=m.copy(),
        method=run.integ.name,
        status=status,
        message=message,
        steps=S,
        nfev=int(nfev.max()),
        events=events,
        contacts=[],
        work_history=np.asarray(work),
        work_names=list(run.fs.names),
        boundary_history=np.zeros(len(times)),
        particle_work=np.where(
            run.quad[None, :], out_w, U0_particles - _per_particle_potential(run, out_x)
        ),
        particle_steps=steps.copy(),
    )


def _per_particle_potential(run: _Run, x: FloatArray) -> FloatArray:
    """Potential of each field force on each particle, shape (n, nforces)."""
    out = np.zeros((x.shape[0], len(run.fs.forces)))
    for k, f in enumerate(run.fs.forces):
        if isinstance(f, UniformGravity):
            sel = (
                np.ones(x.shape[0], bool)
                if f._idx is None
                else np.isin(np.arange(x.shape[0]), f._idx)
            )
            out[:, k] = np.where(sel, -run.sys.m * (x @ f.g), 0.0)
    return out

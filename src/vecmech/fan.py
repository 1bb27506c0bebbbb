"""Compiled path for independent particles under fields (the launch-fan family).

When every force is a field that acts on each particle alone (uniform gravity,
constant force, linear and quadratic drag), particles do not interact, so each
one is integrated to its end in one compiled loop, sixteen at a time in SIMD
lanes (see :mod:`vecmech.fan_kernels`), in parallel over chunks of particles when
the batch is large enough to pay for the threads.
The arithmetic is the general driver's, step for step: the same step times, the
same interpolant and root finding for events, the same re-step to the event,
the same work quadrature; results agree with the numpy path to rounding.

:func:`vecmech.simulate` calls :func:`run_fan` when :func:`eligible` (and, for
``engine="auto"``, :func:`worthwhile`) say so; otherwise the general driver runs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, overload

import numba
import numpy as np
from numpy.typing import NDArray

from .fan_kernels import _parallel, _serial
from .forces import Constant, LinearDrag, QuadraticDrag, UniformGravity
from .result import EventTable, Result

if TYPE_CHECKING:
    from .run import _Run

FloatArray = NDArray[np.float64]

# Parallel regions cost microseconds to milliseconds on small machines: below this
# many particle-steps the serial loop wins.
PARALLEL_MIN_WORK = 200_000
# Each kernel variant takes seconds to compile the first time (then it is cached on
# disk and loads in a fraction of a second), so the smallest problems, where the
# numpy driver takes milliseconds, stay there unless the variant is already loaded.
MIN_PARTICLES = 256
MIN_WORK = 100_000

_GRAVITY = UniformGravity
_SLOT = {Constant: 1, LinearDrag: 2, QuadraticDrag: 3}
_METHOD = {"euler": 0, "euler-cromer": 1, "verlet": 2, "rk4": 3}


def worthwhile(run: _Run) -> bool:
    """Whether a batch is large enough to be worth the compiled loop."""
    steps = run.max_steps if math.isfinite(run.max_steps) else run.t_end / run.dt
    return run.sys.n >= MIN_PARTICLES or run.sys.n * steps >= MIN_WORK or _loaded(run)


def _loaded(run: _Run) -> bool:
    """Whether this run's kernel variant is already loaded in this process."""
    lits = _variant(run)
    return lits is not None and ((False, *lits) in _ENTRY or (True, *lits) in _ENTRY)


def _variant(run: _Run) -> tuple[int, ...] | None:
    """The kernel's compile-time constants for this run (method, the three slot
    kinds, event rule), or None when the run does not fit the kernel."""
    lay = _layout(run.fs.forces)
    if lay is None or run.integ.name not in _METHOD:
        return None
    kinds = [_SLOT[type(run.fs.forces[k])] for k in lay[1]] + [0, 0, 0]
    ev = run.events[0] if run.events else None
    ev_kind = 0 if ev is None else (1 if ev.locate == "exact" else 2)
    return (_METHOD[run.integ.name], *kinds[:3], ev_kind)


def _layout(forces: list[Any]) -> tuple[list[int], list[int]] | None:
    """Indices of the gravity forces and of the work slots, or None when the forces
    do not fit the kernel's ``F = FC + S1 + S2 + S3`` (summed in list order)."""
    grav = [k for k, f in enumerate(forces) if type(f) is _GRAVITY]
    slots = [k for k, f in enumerate(forces) if type(f) in _SLOT]
    if not forces or len(grav) + len(slots) != len(forces) or len(slots) > 3:
        return None
    # the kernel adds the gravity forces first; the driver adds in list order, which is
    # the same sum when the gravities come first (or when there are only two terms)
    if len(forces) > 2 and grav and slots and max(grav) > min(slots):
        return None
    return grav, slots


def eligible(run: _Run) -> bool:
    """Whether a run is of the independent-particles-under-fields family."""
    if run.box is not None or run.integ.name not in _METHOD:
        return False
    if _layout(run.fs.forces) is None:
        return False
    if len(run.events) > 1:
        return False
    if run.events:
        ev = run.events[0]
        if not (ev.freeze or (ev.terminal and run.sys.n == 1)):
            return False
    return True


def _rows(f: Any) -> slice | NDArray[np.intp]:
    """The particles a bound force acts on, as an index."""
    return slice(None) if f._idx is None else f._idx


# Compiled entry points by (parallel, compile-time constants). The dispatcher finds
# a literal-specialised kernel by re-typing the call each time, which costs
# milliseconds; once a kernel exists its entry point is called directly. (The
# argument tuple always has the same types: run_fan builds every array itself.)
_ENTRY: dict[tuple[Any, ...], Any] = {}


def _launch(parallel: bool, lits: tuple[int, ...], nchunks: int, args: tuple[Any, ...]) -> None:
    kernel: Any = _parallel if parallel else _serial
    key = (parallel, *lits)
    fn = _ENTRY.get(key)
    if fn is not None:
        fn(*lits, nchunks, args)
        return
    kernel(*lits, nchunks, args)
    for sig, cres in kernel.overloads.items():
        if all(getattr(t, "literal_value", None) == v for t, v in zip(sig[:5], lits, strict=False)):
            _ENTRY[key] = cres.entry_point
            break


def run_fan(run: _Run, parallel: bool | None = None) -> Result:
    """Integrate an eligible run with the compiled per-particle loop."""
    sysm = run.sys
    n, d = sysm.n, sysm.d
    forces = run.fs.forces
    nf = len(forces)
    layout, lits = _layout(forces), _variant(run)
    if layout is None or lits is None:
        raise ValueError("run_fan needs a run that fan.eligible accepts")
    grav, slots = layout
    m = sysm.m
    # the gravity forces' sum, as the driver adds it (zero where a force does not act)
    fc = np.zeros((n, d))
    for i, k in enumerate(grav):
        g = forces[k].force(0.0, sysm.x, sysm.v, m)
        fc = g if i == 0 else fc + g
    on = np.zeros((3, n))
    sv = np.zeros((3, 3))  # three components always; unused ones zero
    sc = np.zeros(3)
    for q, k in enumerate(slots):
        f = forces[k]
        on[q, _rows(f)] = 1.0
        if isinstance(f, Constant):
            sv[q, :d] = f.vector
        elif isinstance(f, LinearDrag):
            sv[q, :d], sc[q] = f.wind, f.b
        elif isinstance(f, QuadraticDrag):
            sv[q, :d], sc[q] = f.wind, f.c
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
        nrec_cap, nrec_n = int(cap_steps) // rec_every + 2, n
    else:
        nrec_cap, nrec_n = 1, 1
    rec = (
        np.zeros((nrec_cap, nrec_n, d)),  # rec_x
        np.zeros((nrec_cap, nrec_n, d)),  # rec_v
        np.zeros((nrec_cap, nrec_n, 3)),  # rec_w, per slot
    )
    out = (
        np.empty((n, d)),  # out_x
        np.empty((n, d)),  # out_v
        np.empty((n, 3)),  # out_w, per slot
        np.full(n, np.nan),  # ev_t
        np.full((n, d), np.nan),  # ev_x
        np.full((n, d), np.nan),  # ev_v
        np.zeros(n, dtype=np.int64),  # ev_dir
        np.zeros(n, dtype=np.int64),  # steps
        np.zeros(n, dtype=np.int64),  # nfev
    )
    if parallel is None:
        est = n * (max_steps if math.isfinite(max_steps) else t_end / run.dt)
        parallel = numba.get_num_threads() > 1 and est >= PARALLEL_MIN_WORK
    nchunks = min(n, 8 * numba.get_num_threads()) if parallel else 1
    _launch(
        parallel,
        lits,
        nchunks,
        (
            np.ascontiguousarray(sysm.x),
            np.ascontiguousarray(sysm.v),
            m,
            fc,
            on,
            sv,
            sc,
            float(run.dt),
            t_end,
            max_steps,
            ev.axis_index if ev else 0,
            float(ev.value) if ev else 0.0,
            down,
            up,
            ev_rows,
            rec_every,
            *rec,
            *out,
        ),
    )
    # slot columns back to force columns
    rec_w = np.zeros((nrec_cap, nrec_n, nf))
    out_w = np.zeros((n, nf))
    rec_w[:, :, slots] = rec[2][:, :, : len(slots)]
    out_w[:, slots] = out[2][:, : len(slots)]
    return _assemble(run, rec_every, rec[0], rec[1], rec_w, out[0], out[1], out_w, *out[3:])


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
    # row r > 0 holds record rows[r], or the final state of particles stopped by then
    kk = np.asarray(rows[1:], dtype=np.int64)
    late = (steps[None, :] <= (kk * rec_every)[:, None])[:, :, None]  # (k, n, 1)
    X = np.concatenate(
        [sysm.x[None], np.where(late, out_x[None], rec_x[kk]), out_x[None]]
    )  # fmt: skip
    V = np.concatenate([sysm.v[None], np.where(late, out_v[None], rec_v[kk]), out_v[None]])
    W = np.concatenate(
        [np.zeros((1, *out_w.shape)), np.where(late, out_w[None], rec_w[kk]), out_w[None]]
    )  # fmt: skip
    ke = 0.5 * np.einsum("n,knd->k", m, V * V)
    U = np.zeros((k_tot, len(run.fs.forces)))
    for j, f in enumerate(run.fs.forces):
        if isinstance(f, UniformGravity):  # the only conservative force of this family
            sel = _rows(f)
            U[:, j] = -np.sum(m[sel] * (X[:, sel] @ f.g), axis=1)
    work = np.where(run.quad[None, :], W.sum(axis=1), run.U0[None, :] - U)
    order = np.nonzero(fired)[0]
    order = order[np.argsort(ev_t[order], kind="stable")]
    events = EventTable(
        run.events[0].name if run.events else "",
        ev_t[order],
        _Names(sysm.names, order),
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


class _Names(Sequence[str]):
    """``names[order[j]]``, looked up when read (a million events need no million
    strings until someone asks)."""

    def __init__(self, names: list[str], order: NDArray[np.intp]) -> None:
        self._names, self._order = names, order

    def __len__(self) -> int:
        return int(self._order.shape[0])

    @overload
    def __getitem__(self, j: int) -> str: ...
    @overload
    def __getitem__(self, j: slice) -> list[str]: ...
    def __getitem__(self, j: int | slice) -> str | list[str]:
        if isinstance(j, slice):
            return [self._names[i] for i in self._order[j]]
        return self._names[int(self._order[j])]


def _per_particle_potential(run: _Run, x: FloatArray) -> FloatArray:
    """Potential of each field force on each particle, shape (n, nforces)."""
    out = np.zeros((x.shape[0], len(run.fs.forces)))
    for k, f in enumerate(run.fs.forces):
        if isinstance(f, UniformGravity):
            sel = _rows(f)
            out[sel, k] = -run.sys.m[sel] * (x[sel] @ f.g)
    return out

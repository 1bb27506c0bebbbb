"""The compiled per-particle executor: independent particles under fields (the launch fan).

When every force acts on each particle alone (uniform gravity and the field
forces: constant force, linear and quadratic drag, the Lorentz force; at most
three field forces), particles do not interact, so each
one is integrated to its end in one compiled loop, sixteen at a time in SIMD
lanes (see :mod:`vecmech.kernels.lanes`), in parallel over chunks of particles when
the batch is large enough to pay for the threads. Each particle meets its own
event plane, or the walls of a box (:mod:`vecmech.kernels.walls`: each contact
at its exact time, O(1) a contact).
The arithmetic is the general driver's, step for step: the same step times, the
same interpolant and root finding for events and contacts, the same re-step to
them, the same work quadrature. A particle's path is the bits of the numpy
driver's run of the same system, and of that particle alone (the driver, too,
splits only a contacting particle's step at its contact); the work totals agree
to rounding (they are summed in another order).

:func:`vecmech.engine.choose_engine` picks it when :func:`eligible` (and, for
``engine="auto"``, :func:`worthwhile`) say so; otherwise the numpy driver runs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import partial
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from ..events import Plane
from ..forces import FieldForce, UniformGravity, field_code
from ..integrators import get_integrator, integrator_names
from ..kernels import BOX_RULE, stepper_runs
from ..result import ContactTable, EventTable, Result
from ..system import Labels
from . import assemble
from .problem import Problem
from .watch import watched

FloatArray = NDArray[np.float64]

# Parallel regions cost microseconds to milliseconds on small machines: below this
# many particle-steps the serial loop wins.
PARALLEL_MIN_WORK = 200_000
# Each kernel variant takes seconds to compile the first time (then it is cached on
# disk and loads in a fraction of a second), so the smallest problems, where the
# numpy driver takes milliseconds, stay there unless the variant is already loaded.
MIN_PARTICLES = 256
MIN_WORK = 100_000
# Record buffers: the first try holds at most this many bytes (and at least this
# many rows); a run that needs more rows runs again with four times as many. A
# run that overflows stops as soon as its first particles reach the last row, so
# a retry costs little; buffers sized by max_steps instead would cost their page
# faults and clearing in every short problem.
RECORD_BYTES = 1 << 20
RECORD_ROWS_MIN = 16

# Steps per lane per pass of the vector loop (the state stays in registers); a lane
# stops early at a flagged step or after a record step, so a run that records more
# often than every BLOCK steps computes a few steps a pass that it does not keep. A
# method of more than two force evaluations a step (rk4, forest-ruth) takes one step
# a pass: rk4's four stages in eight copies run out of registers (measured: about 10%
# slower than one step per pass, on a million launches with drag). The same number
# for every run of a method, however often it records, so that a run that records
# every step and one that records its ends share one compiled kernel. Measured on
# the 2-core benchmark machine, against 8 a pass (and one a pass for a run that
# recorded more often than every 64 steps): 200,000 launches with drag, verlet,
# ends only, the same time (314 and 318 ms); the chapter's launch experiment,
# recording every step, 0.76 ms where one a pass took 0.71 ms. (The kernel takes
# at most 8.)
BLOCK = 4

_GRAVITY = UniformGravity
# The contact log holds at least this many contacts, and this many a particle, at
# the first try; a run that makes more runs again with four times as many.
LOG_MIN, LOG_PER_PARTICLE = 4096, 16
#: The methods the compiled lanes run (every fixed-step method whose scheme the
#: compiled stepper interprets), by their codes there.
_METHOD = {
    name: code
    for code, name in enumerate(integrator_names())
    if stepper_runs(get_integrator(name).scheme)
}
METHODS = tuple(_METHOD)


def worthwhile(problem: Problem) -> bool:
    """Whether a batch is large enough to be worth the compiled loop."""
    steps = problem.step_bound
    n = problem.system.n
    return n >= MIN_PARTICLES or n * steps >= MIN_WORK or _loaded(problem)


def _loaded(problem: Problem) -> bool:
    """Whether this run's kernel variant is already loaded in this process."""
    lits = kernel_variant(problem)
    return lits is not None and ((False, *lits) in _ENTRY or (True, *lits) in _ENTRY)


def kernel_variant(problem: Problem) -> tuple[int, ...] | None:
    """The kernel's compile-time constants for this run (method, the three slot
    kinds, event rule, steps per lane and pass), or None when the run does not fit
    the kernel."""
    lay = _layout(problem.forces.forces)
    if lay is None or problem.integrator.name not in _METHOD:
        return None
    kinds = [field_code(problem.forces.forces[k]) for k in lay[1]] + [0, 0, 0]
    ev = problem.events[0] if problem.events else None
    ev_kind = 0 if ev is None else (1 if ev.locate == "exact" else 2)
    if ev is not None and ev.axis_index < 0:
        ev_kind += 2  # an oblique plane
    if problem.boundary is not None:
        ev_kind = BOX_RULE
    one = problem.integrator.evaluations(False) > 2
    return (_METHOD[problem.integrator.name], *kinds[:3], ev_kind, 1 if one else BLOCK)


def _layout(forces: list[Any]) -> tuple[list[int], list[int]] | None:
    """Indices of the gravity forces and of the work slots, or None when the forces
    do not fit the kernel's ``F = FC + S1 + S2 + S3`` (summed in list order)."""
    grav = [k for k, f in enumerate(forces) if type(f) is _GRAVITY]
    slots = [k for k, f in enumerate(forces) if field_code(f)]
    if not forces or len(grav) + len(slots) != len(forces) or len(slots) > 3:
        return None
    # the kernel adds the gravity forces first; the driver adds in list order, which is
    # the same sum when the gravities come first (or when there are only two terms)
    if len(forces) > 2 and grav and slots and max(grav) > min(slots):
        return None
    return grav, slots


def _walls(problem: Problem) -> FloatArray:
    """The box as the kernel reads it, shape (8,): the low and the high walls,
    padded to three axes with open sides, the restitution and the rest fraction."""
    box = problem.boundary
    out = np.array([-np.inf] * 3 + [np.inf] * 3 + [1.0, 0.0])
    if box is not None:
        d = problem.system.d
        out[:d], out[3 : 3 + d] = box.lo, box.hi
        out[6], out[7] = box.restitution, box.rest_fraction
    return out


def _normal(ev: Plane | None) -> FloatArray:
    """The event plane's unit normal, padded to three components, shape (3,)."""
    n = np.zeros(3)
    if ev is not None:
        n[: ev.unit.shape[0]] = ev.unit
    return n


def eligible(problem: Problem) -> bool:
    """Whether a run is of the independent-particles-under-fields family: forces
    that fit the kernel, a fixed-step method, and at most one event plane that
    freezes its particle (or ends a one-particle run), or else a box whose contacts
    are resolved exactly."""
    box = problem.boundary
    if box is not None and (box.resolve != "exact" or problem.events):
        return False
    if problem.collisions is not None:
        return False
    if problem.integrator.name not in _METHOD:
        return False
    if _layout(problem.forces.forces) is None:
        return False
    if len(problem.events) > 1:
        return False
    if problem.events:
        ev = problem.events[0]
        if not (ev.freeze or (ev.terminal and problem.system.n == 1)):
            return False
    return True


# Compiled entry points by (parallel, compile-time constants). The dispatcher finds
# a literal-specialised kernel by re-typing the call each time, which costs
# milliseconds; once a kernel exists its entry point is called directly. (The
# argument tuple always has the same types: run_fan builds every array itself.)
_ENTRY: dict[tuple[Any, ...], Any] = {}


def _launch(parallel: bool, lits: tuple[int, ...], nchunks: int, args: tuple[Any, ...]) -> None:
    from ..kernels.lanes import _parallel, _serial  # numba: imported when a fan first runs

    if not _ENTRY:  # the first launch in this process: a cache built from other definitions goes
        from ..kernels.cache import drop_stale_cache

        drop_stale_cache(_parallel, _serial)
    kernel: Any = _parallel if parallel else _serial
    key = (parallel, *lits)
    fn = _ENTRY.get(key)
    if fn is not None:
        fn(*lits, nchunks, args)
        return
    kernel(*lits, nchunks, args)
    from ..compiled.numba_cache import entry_point

    def literal(sig: Any) -> bool:
        return all(
            getattr(t, "literal_value", None) == v for t, v in zip(sig[:6], lits, strict=False)
        )

    found = entry_point(kernel, literal)
    if found is not None:
        _ENTRY[key] = found


#: Flag values of the kernel's ``full`` word: the record buffers overflowed (the run
#: is repeated with more rows), the caller asked it to stop, or the contact log
#: overflowed (the run is repeated with a longer one).
_OVERFLOW, _STOP, _LOG_FULL = 1, 2, 3


def _launch_watched(
    parallel: bool,
    lits: tuple[int, ...],
    nchunks: int,
    args: tuple[Any, ...],
    stop: Callable[[], bool],
) -> None:
    """``_launch`` on a worker thread (the kernels let go of the GIL), while this
    thread polls ``stop()`` and, when it says so, sets the kernel's flag word: each
    chunk returns at its next pass (a few microseconds)."""
    full = args[-1]

    def ask() -> None:
        full[0] = _STOP

    watched(partial(_launch, parallel, lits, nchunks, args), stop, on_stop=ask)


def _field_inputs(
    problem: Problem, grav: list[int], slots: list[int]
) -> tuple[FloatArray, bool, FloatArray, FloatArray]:
    """The kernel's force inputs: ``fc`` and ``by_mass``, the gravity forces' sum, as
    the driver adds it (zero where a force does not act), per particle, shape
    ``(n, d)``; or, for one field on every particle (or none), the field, shape
    ``(1, d)``, which the kernel multiplies by each mass as the force itself does;
    ``on (slots, n)``, the slots' coefficients (zero where a force does not act; the
    kernel reads zero past them), and ``sp (3, 6)``, their laws' parameters."""
    sysm = problem.system
    forces = problem.forces.forces
    n, d = sysm.n, sysm.d
    by_mass = len(grav) == 0 or (len(grav) == 1 and forces[grav[0]]._idx is None)
    fc = np.zeros((1, d))
    if by_mass and grav:
        fc[0] = cast(UniformGravity, forces[grav[0]]).g
    elif not by_mass:
        for i, k in enumerate(grav):
            g = forces[k].force(0.0, sysm.x, sysm.v, sysm.m)
            fc = g if i == 0 else fc + g
    on = np.zeros((len(slots), n))
    sp = np.zeros((3, 6))
    for q, k in enumerate(slots):
        f = cast(FieldForce, forces[k])
        on[q] = f.coefficient_column(n)
        sp[q] = f.params()
    return fc, by_mass, on, sp


def _event_inputs(problem: Problem) -> tuple[Plane | None, NDArray[np.bool_]]:
    """The event (at most one) and which particles it watches, shape ``(n,)``."""
    n = problem.system.n
    ev = problem.events[0] if problem.events else None
    if ev is not None and ev.particles is None:  # the event watches every particle
        return ev, np.ones(n, dtype=bool)
    ev_rows = np.zeros(n, dtype=bool)
    if ev is not None:
        ev_rows[ev.rows] = True
    return ev, ev_rows


def _buffers(
    n: int, d: int, rows: int, rec_every: int, nslots: int, nchunks: int
) -> tuple[tuple[Any, ...], tuple[FloatArray, FloatArray], tuple[Any, ...], NDArray[np.int64]]:
    """The kernel's output arrays: the record buffers ``rec_x, rec_v (rows, n, d)``
    and ``rec_w (nchunks, rows, 4)`` (the slots' work and the walls'); with
    record="ends" (``rec_every`` 0) ``ends``,
    the result's ``x, v (2, n, d)``, whose row 1 the kernel writes as ``out_x,
    out_v``; the per-particle outputs; and the flag word ``full (1,)``."""
    # not cleared: every row the result keeps is written (by the kernel, or by
    # _fill_records for particles that stopped), and the rest are never touched
    # (x and v in one block: one allocation, reused by the allocator when a loop
    # of small runs drops each result, where two were returned to the system)
    xv = np.empty((2, rows, n if rec_every else 1, d))
    rec = (xv[0], xv[1], np.zeros((nchunks, rows, 4)))  # rec_x, rec_v, rec_w (per chunk)
    # with record="ends" the final states go straight into the result's arrays
    k_ends = 0 if rec_every else n
    ends_xv = np.empty((2, 2, k_ends, d))  # x, v: (2, n, d) each, one block
    ends = (ends_xv[0], ends_xv[1])
    out = (
        ends[0][1] if not rec_every else np.empty((n, d)),  # out_x
        ends[1][1] if not rec_every else np.empty((n, d)),  # out_v
        np.empty((n, nslots)),  # out_w, per slot
        np.empty(n),  # out_b, the walls' work
        np.empty(n),  # ev_t (read only where ev_dir says an event fired)
        np.zeros(n, dtype=np.int8),  # ev_dir: +1 up, -1 down, 0 none
        np.zeros(n, dtype=np.int32),  # steps
        np.zeros(max(nchunks, 1), dtype=np.int64),  # nfev: the most per particle, per chunk
    )
    return rec, ends, out, np.zeros(1, dtype=np.int64)


def _contact_log(rows: int, nchunks: int) -> tuple[NDArray[Any], ...]:
    """The contact log, ``rows`` rows shared out evenly to the chunks: each
    contact's time, particle, wall (``2 axis + side``), and velocity before and
    after, shape ``(rows, 2, 3)``; and each chunk's count, shape ``(nchunks,)``."""
    return (
        np.empty(rows),
        np.empty(rows, dtype=np.int64),
        np.empty(rows, dtype=np.int8),
        np.empty((rows, 2, 3)),
        np.zeros(nchunks, dtype=np.int64),
    )


def run_fan(
    problem: Problem,
    parallel: bool | None = None,
    stop_requested: Callable[[], bool] | None = None,
) -> Result | None:
    """Integrate an eligible problem with the compiled per-particle loop.

    ``stop_requested``, polled every 20 ms, asks the loop to stop;
    it then returns None (a compiled batch keeps no state between its start and
    its end, so there is nothing to return but the initial state)."""
    import numba

    sysm = problem.system
    n, d = sysm.n, sysm.d
    forces = problem.forces.forces
    layout, lits = _layout(forces), kernel_variant(problem)
    if layout is None or lits is None:
        raise ValueError("run_fan needs a run that fan.eligible accepts")
    grav, slots = layout
    rec_every = problem.record_every if problem.record == "steps" else 0
    est_work = n * problem.step_bound
    if parallel is None:
        parallel = est_work >= PARALLEL_MIN_WORK and numba.get_num_threads() > 1
    nchunks = min(n, 8 * numba.get_num_threads()) if parallel else 1
    need, rows = _record_rows(problem, rec_every)
    log_rows = max(LOG_MIN, LOG_PER_PARTICLE * n) if problem.boundary is not None else nchunks
    inputs = _kernel_inputs(problem, grav, slots, rec_every)
    launch: Any = _launch
    if stop_requested is not None:
        launch = partial(_launch_watched, stop=stop_requested)
    while True:
        rec, ends, out, full = _buffers(n, d, rows, rec_every, len(slots), nchunks)
        log = _contact_log(log_rows, max(nchunks, 1))
        launch(parallel, lits, nchunks, (*inputs, *rec, *out, *log, full))
        if full[0] == _STOP:
            return None
        if full[0] == _LOG_FULL:
            log_rows *= 4
        elif full[0] == _OVERFLOW:
            # (`need` is enough by construction; past it, grow anyway rather than loop)
            rows = min(need, 4 * rows) if rows < need else 2 * rows
        else:
            break
    contacts = _contacts(problem, *log)
    return _assemble(problem, rec_every, slots, ends, contacts, *rec, *out)


def _record_rows(problem: Problem, rec_every: int) -> tuple[int, int]:
    """The record rows a run needs at most, and those of the first try (at most
    :data:`RECORD_BYTES` of states, at least :data:`RECORD_ROWS_MIN` rows)."""
    if not rec_every:
        return 1, 1
    n, d = problem.system.n, problem.system.d
    need = math.ceil(problem.step_bound) // rec_every + 2
    return need, min(need, max(RECORD_ROWS_MIN, RECORD_BYTES // (n * 16 * d)))


def _kernel_inputs(
    problem: Problem, grav: list[int], slots: list[int], rec_every: int
) -> tuple[Any, ...]:
    """The kernel's arguments before its output arrays, in its order (see
    :func:`vecmech.kernels.lanes._chunk`): the state, the forces, the steps, the
    event, the walls and the record interval."""
    sysm = problem.system
    fc, by_mass, on, sp = _field_inputs(problem, grav, slots)
    ev, ev_rows = _event_inputs(problem)
    down, up = ev.wants if ev is not None else (False, False)
    return (
        np.ascontiguousarray(sysm.x),
        np.ascontiguousarray(sysm.v),
        sysm.m,
        fc,
        by_mass,
        on,
        sp,
        float(problem.dt),
        float(problem.t_end),
        float(problem.max_steps),
        ev.axis_index if ev else 0,
        float(ev.value) if ev else 0.0,
        _normal(ev),
        down,
        up,
        ev_rows,
        _walls(problem),
        rec_every,
    )


def _contacts(
    problem: Problem,
    t: FloatArray,
    particle: NDArray[np.int64],
    wall: NDArray[np.int8],
    velocities: FloatArray,
    counts: NDArray[np.int64],
) -> ContactTable:
    """The chunks' contact logs (as :func:`_contact_log` lays them out) as one
    table in time order."""
    per = t.shape[0] // counts.shape[0]
    rows = np.concatenate([np.arange(c * per, c * per + k) for c, k in enumerate(counts)])
    rows = rows[np.argsort(t[rows], kind="stable")]
    d = problem.system.d
    return assemble.contact_table(
        problem, t[rows], particle[rows], wall[rows], velocities[rows, 0, :d],
        velocities[rows, 1, :d],
    )  # fmt: skip


def _assemble(
    problem: Problem,
    rec_every: int,
    slots: list[int],
    ends: tuple[FloatArray, FloatArray],
    contacts: ContactTable,
    *arrays: NDArray[Any],
) -> Result:
    """Turn the kernel's output arrays (in the kernel's argument order, from ``rec_x``
    to ``nfev``) into a Result with the general driver's conventions. The record
    buffers (or, with record="ends", ``ends``: ``x`` and ``v``, shape ``(2, n, d)``,
    whose row 1 the kernel wrote) become the result's arrays, with no copy."""
    from ..kernels.lanes import _fill_records

    rec_x, rec_v, rec_w, out_x, out_v, out_w, out_b, ev_t, ev_dir, steps, nfev = arrays
    sysm = problem.system
    nfired = int(np.count_nonzero(ev_dir))
    S = int(steps.max())
    t_final = min(S * problem.dt, problem.t_end)
    if problem.events and problem.events[0].terminal:
        t_final = float(ev_t[0]) if ev_dir[0] != 0 else t_final
    times = _record_times(problem, S, rec_every, t_final)
    k_tot = len(times)
    if rec_every:
        # a row at or past a particle's last step holds its final state
        rec_x[0], rec_v[0] = sysm.x, sysm.v
        _fill_records(rec_every, steps, out_x, out_v, out_w, out_b, rec_x, rec_v, rec_w, k_tot)
        X, V = rec_x[:k_tot], rec_v[:k_tot]
        walls = rec_w[:, :k_tot, 3].sum(axis=0)
    else:
        X, V = ends
        X[0], V[0] = sysm.x, sysm.v
        walls = np.array([0.0, float(np.sum(out_b))])
    U, work = _work_history(problem, slots, rec_every, rec_w, out_w, X)
    names = sysm.names

    def in_time_order() -> tuple[Any, ...]:
        order = np.nonzero(ev_dir)[0]
        order = order[np.argsort(ev_t[order], kind="stable")]
        particles = Labels(order, names)
        # (an event ends its particle: the event state is the final state)
        return ev_t[order], particles, out_x[order], out_v[order], ev_dir[order]

    ev = problem.events[0] if problem.events else None
    events = EventTable.deferred(ev.name if ev else "", nfired, in_time_order)
    status, message = _ending(problem, S, nfired, t_final)
    if S == 0:
        X, V, U, work, walls = X[:1], V[:1], U[:1], work[:1], walls[:1]
        times = times[:1]
    return assemble.build(
        problem,
        "compiled",
        t=times,
        x=X,
        v=V,
        potential=U.sum(axis=1),
        status=status,
        message=message,
        steps=S,
        nfev=int(nfev.max()),
        events=events,
        contacts=contacts,
        work_history=work,
        boundary_history=walls,
        particle_work=_particle_work(problem, slots, out_w, out_x),
        particle_steps=steps,
    )


def _record_times(problem: Problem, S: int, rec_every: int, t_final: float) -> FloatArray:
    """The recorded times, shape ``(k,)``: 0, every ``rec_every``-th step before the
    end, and the end (``S`` steps, at ``t_final``)."""
    mid = (S - 1) // rec_every if rec_every and S > 0 else 0
    times = np.empty(mid + 2)
    times[0] = 0.0
    times[1:-1] = np.minimum(np.arange(1, mid + 1) * rec_every * problem.dt, problem.t_end)
    times[-1] = t_final
    return times


def _work_history(
    problem: Problem,
    slots: list[int],
    rec_every: int,
    rec_w: FloatArray,
    out_w: FloatArray,
    X: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Each force's potential and work at the recorded rows ``X (k, n, d)``,
    summed over the particles, shape ``(k, forces)`` each: the slots' quadrature,
    and ``U0 - U`` for the gravity forces."""
    from ..kernels.lanes import _colsum

    k_tot, nf, ns = X.shape[0], len(problem.forces), len(slots)
    W = np.zeros((k_tot, nf))
    if ns:  # (a run of fields alone has no work slots)
        if rec_every:
            W[:, slots] = rec_w[:, :k_tot, :ns].sum(axis=0)
        else:
            W[1, slots] = _colsum(out_w)[:ns]
    U = np.zeros((k_tot, nf))
    m = problem.system.m
    for j, f in enumerate(problem.forces.forces):
        if isinstance(f, UniformGravity):  # the only conservative force of this family
            U[:, j] = f.potential_history(X, m)
    return U, np.where(problem.quadrature[None, :], W, problem.potential0[None, :] - U)


def _particle_work(
    problem: Problem, slots: list[int], out_w: FloatArray, out_x: FloatArray
) -> FloatArray:
    """Each particle's work by each force, shape ``(n, forces)``: the slots'
    quadrature, and ``-ΔU`` for the gravity forces."""
    sysm = problem.system
    pw = np.zeros((sysm.n, len(problem.forces)))
    if slots:
        pw[:, slots] = out_w[:, : len(slots)]
    for j, f in enumerate(problem.forces.forces):
        if isinstance(f, UniformGravity):
            pw[:, j] = f.particle_work(sysm.m, sysm.x, out_x)
    return pw


def _ending(problem: Problem, S: int, nfired: int, t_final: float) -> tuple[str, str]:
    """The status and message of a run of ``S`` steps in which ``nfired`` particles'
    events fired."""
    ev = problem.events[0] if problem.events else None
    if S and ev is not None and ev.terminal and nfired:
        return "terminated", problem.terminal_message(ev, problem.system.names[0], t_final)
    every_frozen = ev is not None and nfired == problem.system.n
    return "completed", problem.end_message(S, t_final, every_frozen)

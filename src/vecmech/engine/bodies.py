"""The compiled whole-system executor: a few bodies under their mutual gravity or
Coulomb force, or particles in a box by the chapter's clamp rule.

Where the per-particle executor (:mod:`.fan`) needs particles that do not
interact and contacts at their exact times, this one steps a whole system
together: a direct-sum pair law between the bodies (one or more
:class:`~vecmech.forces.NewtonianGravity` or :class:`~vecmech.forces.Coulomb`,
the one pair law of :mod:`vecmech.forces.pairs` with its weights and coupling)
and uniform gravity, with any
fixed-step method, and optionally a box whose walls follow the chapter's rule
(``resolve = "clamp"``: after each step), in one compiled loop
(:func:`vecmech.kernels.bodies.advance`); or, without a box, with IAS15
(:func:`vecmech.kernels.radau.advance`: its adaptive steps and carried state).
It is the numpy driver's arithmetic (the same gravity kernels, the methods' own
coefficients, the same step times and records), so the two agree to the last
bit in the states; the energies and the work ledger are computed from the
recorded states afterwards, as the driver computes them at each record.

With gravity between the bodies it takes up to :data:`MAX_BODIES` of them (from
there the driver's gravity runs in parallel, and its per-step overhead no longer
matters). No events, and no walls with exact contacts (those are the other
executors').
:func:`vecmech.engine.choose_engine` picks it when :func:`eligible` and, for
``engine="auto"``, :func:`worthwhile` say so.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from ..forces import Coulomb, NewtonianGravity, UniformGravity
from ..forces.pairs import InverseSquare
from ..integrators import IAS15, SplittingCoefficients, Tableau
from ..kernels import stepper_runs
from ..result import Result
from . import assemble
from .assemble import KernelRecords
from .problem import Problem
from .recorder import grown

__all__ = ["MAX_BODIES", "eligible", "run_bodies", "worthwhile"]

FloatArray = NDArray[np.float64]

#: The most bodies this executor takes: from ``compiled.gravity.PARALLEL_MIN_BODIES``
#: the driver's gravity is parallel (written out here: importing the kernels
#: imports numba, which choosing an engine must not wait for).
MAX_BODIES = 127
#: Below this many steps the numpy driver (about 0.15 ms a step for a few bodies)
#: is done before the kernel has loaded from numba's disk cache in a fresh process
#: (0.15 to 0.3 s more), unless it is loaded already.
MIN_STEPS = 2000
#: Pair interactions per call of the kernel: between calls progress is reported
#: and a request to stop is honoured (a few tens of milliseconds a call).
WORK_PER_CALL = 5_000_000
#: The record buffers start with at most this many bytes and grow by four.
RECORD_BYTES = 1 << 20

_loaded = False
_radau_loaded = False


def eligible(problem: Problem) -> bool:
    """Whether a run fits: a fixed-step method the compiled stepper interprets (or
    IAS15, without a box), no events, uniform gravity and pair laws (gravity, the
    Coulomb force) between all the bodies by the compiled direct sum (at most
    :data:`MAX_BODIES` of them; a law on its numpy backend, or the tree, is the
    driver's), and at least one of these two: such a law, or a box by the clamp
    rule."""
    forces = problem.forces.forces
    box = problem.boundary
    if problem.events or problem.collisions is not None:
        return False
    if box is not None and box.resolve != "clamp":
        return False
    radau = isinstance(problem.integrator, IAS15)
    if radau and box is not None:
        return False
    if not radau and (problem.integrator.adaptive or not stepper_runs(problem.integrator.scheme)):
        return False
    if not all(type(f) in (NewtonianGravity, Coulomb, UniformGravity) for f in forces):
        return False
    pair = [f for f in forces if isinstance(f, InverseSquare)]
    n = problem.system.n
    if any(f._idx is not None or f.uses_tree(n) or f.backend == "numpy" for f in pair):
        return False
    if pair and problem.system.n > MAX_BODIES:
        return False
    return bool(pair) or box is not None


def worthwhile(problem: Problem) -> bool:
    """Whether a run is long enough to be worth loading the kernel (IAS15 always
    is: the numpy driver takes milliseconds for each of its steps)."""
    return _loaded or problem.step_bound >= MIN_STEPS or isinstance(problem.integrator, IAS15)


def _scheme(problem: Problem) -> tuple[Any, ...]:
    """The method as the kernel reads it: kind, kicks, drifts, A, c, b, denominator."""
    from ..kernels import bodies as k

    sc = problem.integrator.scheme
    none = np.zeros(1)
    if isinstance(sc, SplittingCoefficients):
        return k.SPLIT, np.array(sc.kicks), np.array(sc.drifts), np.zeros((1, 1)), none, none, 1.0
    if not isinstance(sc, Tableau):  # (eligible() admits splittings and tableaus only)
        raise TypeError(f"the whole-system executor cannot step {type(sc).__name__}")
    S = sc.stages
    A = np.zeros((S, S))
    for s, row in enumerate(sc.a):
        A[s, : len(row)] = row
    return k.RK, none, none, A, np.array(sc.c), np.array(sc.b), float(sc.denominator)


def _force_inputs(problem: Problem) -> tuple[Any, ...]:
    """The forces as the kernel reads them: kinds, each pair law's coupling and ε²
    ``(k,)``, the constant forces ``(k, n, d)`` (uniform gravity, as the force
    computes it), and each pair law's weights ``(k, n)`` (the masses, or the
    charges)."""
    from ..kernels import bodies as k

    sysm = problem.system
    forces = problem.forces.forces  # (none: one constant force of zero)
    kinds = np.zeros(max(len(forces), 1), dtype=np.int64)
    G, eps2 = np.zeros(kinds.shape[0]), np.zeros(kinds.shape[0])
    const = np.zeros((kinds.shape[0], sysm.n, sysm.d))
    W = np.zeros((kinds.shape[0], sysm.n))
    for j, f in enumerate(forces):
        if isinstance(f, InverseSquare):
            kinds[j], G[j], eps2[j] = k.PAIR, f.coupling, f.softening**2
            W[j] = f.weights(sysm.m)
        else:
            const[j] = f.force(0.0, sysm.x, sysm.v, sysm.m)
    return kinds, G, eps2, const, W


def run_bodies(
    problem: Problem,
    progress: Callable[[float], None] | None = None,
    stop_requested: Callable[[], bool] | None = None,
) -> Result | str:
    """Run an eligible problem to its end. Asked to stop (``stop_requested`` is
    polled between the kernel's calls), it ends with status ``interrupted`` and what
    it recorded so far, the state it stopped in last. Returns ``"non-finite"`` when
    a state or an energy is not finite or two unsoftened bodies meet (the driver
    then says where)."""
    global _loaded
    from ..kernels import bodies as k

    if isinstance(problem.integrator, IAS15):
        return _run_radau(problem, progress, stop_requested)
    if not _loaded:  # the first run in this process: a cache built from other callees goes
        from ..kernels.cache import drop_stale_cache

        drop_stale_cache(k.advance, modules=k.COMPILED_FROM)
    x, v, F, every = _start(problem)
    buf = _Buffers(problem, every)
    clock, counters = np.zeros(2), np.array([0, 1, 0, 0], dtype=np.int64)
    fixed = (*_scheme(problem), *_force_inputs(problem), problem.system.m, x, v, F)
    ends = _ends(problem, every)
    limit = _limit(problem)
    box = _box(problem)
    advance: Any = k.advance  # (a numba dispatcher: its call is untyped)

    def call() -> int:
        global _loaded
        code = int(advance(*fixed, *ends, box, *buf.arrays(), clock, counters, limit))
        _loaded = True
        return code

    failed = (k.NONFINITE, k.MET)
    n, d = x.shape
    return _calls(problem, call, failed, k.DONE, buf, n * d, (x, v, clock, counters),
                  progress, stop_requested)  # fmt: skip


def _run_radau(
    problem: Problem,
    progress: Callable[[float], None] | None,
    stop_requested: Callable[[], bool] | None,
) -> Result | str:
    """:func:`run_bodies` for IAS15 (:func:`vecmech.kernels.radau.advance`)."""
    global _radau_loaded
    from ..kernels import radau as k

    if not _radau_loaded:
        from ..kernels.cache import drop_stale_cache

        drop_stale_cache(k.advance, modules=k.COMPILED_FROM)
    control = cast(IAS15, problem.integrator).control
    x, v, F, every = _start(problem)
    n, d = x.shape
    buf = _Buffers(problem, every, adaptive=True)
    clock, counters = np.zeros(2), np.array([0, 1, 0, 0], dtype=np.int64)
    carried = (np.zeros((n, d, 7)), np.zeros((4, n, d)), np.array([problem.dt, 0.0, 0.0]))
    fixed = (control.as_array(), *_force_inputs(problem), problem.system.m, x, v, F, *carried)
    ends = _ends(problem, every)
    limit = _limit(problem)
    advance: Any = k.advance  # (a numba dispatcher: its call is untyped)

    def call() -> int:
        global _radau_loaded
        code = int(advance(*fixed, *ends, *buf.records.rec[:3], clock, counters, limit))
        _radau_loaded = True
        return code

    failed = (k.NONFINITE, k.MET, k.FAILED)
    return _calls(problem, call, failed, k.DONE, buf, 0, (x, v, clock, counters),
                  progress, stop_requested)  # fmt: skip


def _start(problem: Problem) -> tuple[FloatArray, FloatArray, FloatArray, int]:
    """The kernels' state arrays: copies of ``x, v (n, d)``, room for the forces
    ``(k, n, d)``, and the record cadence (0: the ends only)."""
    sysm = problem.system
    F = np.empty((max(len(problem.forces), 1), sysm.n, sysm.d))
    every = min(problem.record_every, 2**62) if problem.record == "steps" else 0
    return sysm.x.copy(), sysm.v.copy(), F, every


def _ends(problem: Problem, every: int) -> tuple[float, float, float, int]:
    """``dt``, ``t_end``, ``max_steps`` and the record cadence, as the kernels read them."""
    return float(problem.dt), float(problem.t_end), float(problem.max_steps), every


def _limit(problem: Problem) -> int:
    """Steps per kernel call: about :data:`WORK_PER_CALL` pair interactions."""
    n = problem.system.n
    return max(16, WORK_PER_CALL // (problem.integrator.evaluations(False) * n * n))


def _calls(
    problem: Problem,
    call: Callable[[], int],
    failed: tuple[int, ...],
    done: int,
    buf: _Buffers,
    contacts: int,
    state: tuple[FloatArray, FloatArray, FloatArray, NDArray[np.int64]],
    progress: Callable[[float], None] | None,
    stop_requested: Callable[[], bool] | None,
) -> Result | str:
    """The loop of kernel calls: between them the buffers grow (room for a record
    row and ``contacts`` more contacts), progress is reported and a stop honoured."""
    x, v, clock, counters = state
    while True:
        code = call()
        if code in failed:
            return "non-finite"
        if code == done:
            return _assemble(problem, buf, counters)
        buf.grow(contacts, counters)
        if progress is not None:
            progress(problem.fraction_done(float(clock[0]), int(counters[0])))
        if stop_requested is not None and stop_requested():
            return _stopped(problem, buf, x, v, clock, counters)


class _Buffers:
    """The kernel's records, ``t (R,)``, ``x, v (R, n, d)`` and the walls' work
    ``(R,)`` (:class:`~.assemble.KernelRecords`), and its contact log, ``t,
    particle, wall (L,)``, velocities ``(L, 2, d)``, four times as long when the
    kernel finds it full."""

    def __init__(self, problem: Problem, every: int, adaptive: bool = False) -> None:
        n, d = problem.system.n, problem.system.d
        bound = 1000 if adaptive else None  # (adaptive: unknown)
        self.records = KernelRecords(problem, every, 1, RECORD_BYTES, bound)
        self.walls = problem.boundary is not None
        log = 4 * n * d if self.walls else 1
        self.log: list[NDArray[Any]] = [
            np.empty(log),
            np.empty(log, dtype=np.int64),
            np.empty(log, dtype=np.int8),
            np.empty((log, 2, d)),
        ]

    def arrays(self) -> list[NDArray[Any]]:
        return [*self.records.rec, *self.log]

    def grow(self, most: int, counters: NDArray[np.int64]) -> None:
        """Make room for a record row, and for ``most`` contacts in the log."""
        self.records.make_room(int(counters[1]))
        if self.walls and counters[3] + most > self.log[0].shape[0]:
            self.log = [grown(a) for a in self.log]


def _box(problem: Problem) -> FloatArray:
    """The box as the kernel reads it, shape (8,): the low and the high walls
    (padded to three axes with open sides), the restitution, and 1 (the clamp
    rule) or 0 (no box)."""
    out = np.array([-np.inf] * 3 + [np.inf] * 3 + [1.0, 0.0])
    box = problem.boundary
    if box is not None:
        d = problem.system.d
        out[:d], out[3 : 3 + d] = box.lo, box.hi
        out[6], out[7] = box.restitution, 1.0
    return out


def _stopped(
    problem: Problem,
    buf: _Buffers,
    x: FloatArray,
    v: FloatArray,
    clock: FloatArray,
    counters: NDArray[np.int64],
) -> Result | str:
    """The result of a run asked to stop: what it recorded, and the state it
    stopped in (there is room for it: the buffers were just grown)."""
    buf.records.keep_stop(counters, float(clock[0]), x, v, clock[1])
    return _assemble(problem, buf, counters, "interrupted")


def _potentials(problem: Problem, X: FloatArray) -> FloatArray:
    """Each force's potential at each recorded state ``X (R, n, d)``, shape ``(R, k)``,
    as the forces compute it."""
    from ..kernels import bodies as k

    m = problem.system.m
    forces = problem.forces.forces
    U = np.zeros((X.shape[0], len(forces)))
    for j, f in enumerate(forces):
        if isinstance(f, InverseSquare):
            rows = np.zeros((X.shape[0], X.shape[1]))
            if X.shape[1] > 1:
                k.potential_rows(X, np.ascontiguousarray(f.weights(m)), f.softening**2, rows)
            U[:, j] = -f.coupling * rows.sum(axis=1)
        else:
            if not isinstance(f, UniformGravity):  # (eligible() admits these two forces only)
                raise TypeError(f"the whole-system executor has no potential for {f.name!r}")
            U[:, j] = f.potential_history(X, m)
    return U


def _assemble(
    problem: Problem, buf: _Buffers, counters: NDArray[np.int64], status: str = "completed"
) -> Result | str:
    """The recorded states as the run's Result (``"non-finite"`` if an energy is not)."""
    steps, rows, nfev, ncont = (int(c) for c in counters)
    t, X, V, walls = buf.records.rows(rows)
    lt, particle, wall, velocities = (a[:ncont] for a in buf.log)
    U = _potentials(problem, X)
    pe = U.sum(axis=1)
    res = assemble.build(
        problem,
        "compiled",
        t=t,
        x=X,
        v=V,
        potential=pe,
        status=status,
        steps=steps,
        nfev=nfev,
        contacts=assemble.contact_table(
            problem, lt, particle, wall, velocities[:, 0], velocities[:, 1]
        ),
        work_history=problem.potential0[None, :] - U,
        boundary_history=walls,
    )
    if not (np.isfinite(res.kinetic).all() and np.isfinite(pe).all()):
        return "non-finite"
    return res

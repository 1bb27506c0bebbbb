"""The explorer's kernels compiled in the background, and what the pages are told
meanwhile.

On a machine that has not compiled them yet, the kernels of the pages' runs take
minutes to compile; :class:`WarmUp` compiles them in worker processes (shared out
in parts, see :func:`warm_kernels`), so the server goes on answering, then loads
them in its own process from the disk cache they wrote. Until it is done every
run takes the numpy engine, which gives the same answers (it waits for
no compiler, and takes tenths of a second where a kernel takes milliseconds), and
``GET /api/status`` says how far the warm-up is, which each page shows.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from functools import partial
from typing import Any, Literal

__all__ = ["PARTS", "WarmUp", "warm_kernels"]

#: The warm-up's kernels, shared out in this many parts.
PARTS = 4


def warm_kernels(part: int = 0, parts: int = 1) -> None:
    """Load (compiling them the first time on a machine) the compiled kernels of the
    pages' runs: one particle under gravity, with or without a wind force and a
    drag, by Verlet with an exact landing or by Euler-Cromer with the chapter's
    stop rule, recorded every step (the projectile page) or at the ends (the
    launch-angle page's sweeps); a ball in a box with exact contacts, by each
    of the bouncing-ball page's methods; and the orbits page's bodies under their
    mutual gravity (one kernel for every method and pair law: the charges page's
    Coulomb force runs on it too). Once a kernel is loaded, ``engine="auto"`` runs
    such a scenario on it (milliseconds instead of the numpy driver's tenths of
    a second); until then requests run on the numpy driver, with the same
    results. With ``parts``, only every ``parts``-th kernel from the ``part``-th
    (for workers side by side: ``vecmech warm``)."""
    for k, run in enumerate(_warm_runs()):
        if k % parts == part:
            run()


def _warm_runs() -> list[Callable[[], object]]:
    """One small run of each kernel :func:`warm_kernels` loads, not yet made."""
    import vecmech as vm
    from vecmech.engine import Problem, bodies, fan

    s = vm.System.from_arrays([[0.0, 0.0]], [[10.0, 10.0]], [1.0])
    drags: list[list[vm.Force]] = [[], [vm.LinearDrag(0.1)], [vm.QuadraticDrag(0.01)]]
    runs: tuple[tuple[str, Literal["exact", "step"], Literal["steps", "ends"]], ...] = (
        ("verlet", "exact", "steps"),
        ("euler-cromer", "step", "steps"),
        ("verlet", "exact", "ends"),
    )
    out: list[Callable[[], object]] = []
    kernels: set[tuple[int, ...] | None] = set()  # (the fan's kernel variants made so far)

    def once(problem: Problem) -> None:
        """Run ``problem`` on the per-particle kernels, unless its variant is made."""
        variant = fan.kernel_variant(problem)
        if variant not in kernels:
            kernels.add(variant)
            out.append(partial(fan.run_fan, problem, parallel=False))

    for method, locate, record in runs:
        ground = [vm.Plane("ground", "y", 0.0, "down", terminal=True, locate=locate)]
        for wind in ([], [vm.Constant([1.0, 0.0], name="wind")]):
            for drag in drags:
                forces = [vm.UniformGravity([0.0, -9.81]), *wind, *drag]
                problem = Problem.build(
                    s, forces, method=method, dt=0.01, max_steps=1000, events=ground, record=record
                )
                once(problem)
    box = vm.Box([-5.0, 0.0], [5.0, 8.0], restitution=0.85)
    for method in ("verlet", "euler-cromer", "rk4"):
        gravity = [vm.UniformGravity([0.0, -9.81])]
        once(Problem.build(s, gravity, method=method, dt=0.03, t_end=1.0, boundary=box))
    pair = vm.System.from_arrays([[0.0, 0.0], [1.0, 0.0]], [[0.0, 0.0], [0.0, 1.0]], [1.0, 0.1])
    problem = Problem.build(pair, [vm.NewtonianGravity(G=1.0)], dt=0.01, max_steps=10)
    out.append(partial(bodies.run_bodies, problem))
    return out


class WarmUp:
    """The explorer's kernels compiling in ``processes`` worker processes (see
    :func:`vecmech.workers.pool`), :data:`PARTS` parts in all.

    Attributes
    ----------
    done : int
        Parts finished.
    started : float or None
        When it started (``time.monotonic``), or None before :meth:`start`.
    """

    def __init__(self, processes: int | None = None) -> None:
        self.processes = processes
        self.done = 0
        self.started: float | None = None
        self._finished = threading.Event()
        self._failed = ""

    def start(self) -> None:
        """Start compiling on a daemon thread (which drives the workers)."""
        self.started = time.monotonic()
        threading.Thread(target=self._run, name="vecmech-warm", daemon=True).start()

    def _run(self) -> None:
        from ..workers import pool, unordered

        try:
            with pool(self.processes) as workers:
                share = partial(warm_kernels, parts=PARTS)
                each = unordered(workers, share, range(PARTS))
                for _ in each:
                    self.done += 1
            # and loaded here, from the disk cache the workers wrote: the kernels
            # ``engine="auto"`` takes are the ones this process has loaded
            warm_kernels(0, 1)
        except Exception as exc:  # the runs go on, on the numpy engine
            self._failed = f"{type(exc).__name__}: {exc}"
        finally:
            self._finished.set()

    @property
    def busy(self) -> bool:
        """Whether it has started and not yet ended."""
        return self.started is not None and not self._finished.is_set()

    def engine(self) -> Literal["auto", "numpy"]:
        """The engine a page's run takes now: the numpy engine while kernels compile."""
        return "numpy" if self.busy else "auto"

    def status(self) -> dict[str, Any]:
        """``GET /api/status``: whether it compiles, the parts done, the seconds
        so far and (once a part is done) about how many are left."""
        elapsed = 0.0 if self.started is None else time.monotonic() - self.started
        left = None
        if self.busy and self.done:
            left = elapsed / self.done * (PARTS - self.done)
        return {
            "compiling": self.busy,
            "parts_done": self.done,
            "parts": PARTS,
            "elapsed_s": round(elapsed, 1),
            "remaining_s": None if left is None else round(left, 1),
            "engine": self.engine(),
            "failed": self._failed,
        }

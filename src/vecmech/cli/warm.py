"""``vecmech warm``: the kernels of the demo and the explorer compiled (or loaded)
ahead of their first use, side by side in worker processes.

numba keeps what it compiles in its disk cache, so a machine compiles each kernel
once; this does it up front. Each task is a demo section's computation or a part
of the explorer's warm-up (:func:`vecmech.explorer.warmup.warm_kernels`): the
runs themselves, so that the list cannot drift from what they use.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from functools import partial

__all__ = ["tasks", "warm"]


def _demo(key: str) -> float:
    """Demo section ``key`` computed (in a worker); the seconds it took."""
    from ..demo import compute_section

    return compute_section(key)[1]


def _explorer(part: int) -> float:
    """Part ``part`` of the explorer's warm-up (in a worker); the seconds it took."""
    from ..explorer.warmup import PARTS, warm_kernels

    t0 = time.perf_counter()
    warm_kernels(part, PARTS)
    return time.perf_counter() - t0


def tasks(only: str | None = None) -> list[tuple[str, Callable[[], float]]]:
    """The warm-up's tasks, each a label and a call: the demo's sections (but for
    those that only read others), then the explorer's parts; ``only`` ``"demo"``
    or ``"explorer"`` keeps one of the two."""
    from ..demo.sections import READS_EARLIER, SECTIONS
    from ..explorer.warmup import PARTS

    out: list[tuple[str, Callable[[], float]]] = []
    if only in (None, "demo"):
        out += [
            (f"demo: {label}", partial(_demo, key))
            for key, label, _ in SECTIONS
            if key not in READS_EARLIER
        ]
    if only in (None, "explorer"):
        out += [(f"explorer: part {k + 1} of {PARTS}", partial(_explorer, k)) for k in range(PARTS)]
    return out


def _run(task: tuple[str, Callable[[], float]]) -> tuple[str, float]:
    label, call = task
    return label, call()


def warm(
    only: str | None = None, processes: int | None = None, say: Callable[[str], None] | None = None
) -> float:
    """Compile (or load) the kernels of :func:`tasks` side by side in ``processes``
    workers (see :func:`vecmech.workers.pool`); ``say`` gets a line as each task
    ends. Returns the seconds it took."""
    from ..workers import interruptible, pool, unordered

    def work() -> None:
        with pool(processes) as workers:
            done = unordered(workers, _run, tasks(only))
            for label, took in done:
                if say is not None:
                    say(f"  {label:<34} {took:6.1f} s")

    t0 = time.perf_counter()
    interruptible(work)
    return time.perf_counter() - t0


def main(only: str | None) -> int:
    """The command: a line a task, then the total."""

    def say(line: str) -> None:
        sys.stdout.write(line + "\n")
        sys.stdout.flush()

    took = warm(only, say=say)
    sys.stdout.write(
        f"compiled or loaded the kernels of the {only or 'demo and the explorer'} in "
        f"{took:.1f} s: later runs on this machine load them from numba's disk cache\n"
    )
    return 0

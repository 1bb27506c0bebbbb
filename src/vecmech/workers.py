"""Worker processes for work that runs side by side on the machine's cores.

The workers are spawned, not forked (numba's threads and matplotlib's state stay
in the parent), and leave Ctrl-C to the parent, which ends them: a block run
through :func:`interruptible` releases its pools (and their semaphores) before
the KeyboardInterrupt goes on.
"""

from __future__ import annotations

import gc
import os
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

__all__ = ["interruptible", "pool", "unordered"]

T = TypeVar("T")


def _worker_start() -> None:
    """A worker leaves Ctrl-C to the parent, and runs its kernels on one thread (the
    workers already take a core each: two threads each would share them out in
    time slices, which a parallel kernel's every step waits on)."""
    import signal

    import numba

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    numba.set_num_threads(1)


@contextmanager
def pool(processes: int | None = None) -> Iterator[Any]:
    """A ``multiprocessing`` pool of ``processes`` spawned workers (default: one a
    core, at most two), or None when that is fewer than two (do the work here).
    Leaving the block waits for the workers; an exception (Ctrl-C included)
    ends them first."""
    n = min(2, os.cpu_count() or 1) if processes is None else processes
    if n < 2:
        yield None
        return
    import multiprocessing

    workers = multiprocessing.get_context("spawn").Pool(n, initializer=_worker_start)
    try:
        yield workers
        workers.close()
    except BaseException:
        workers.terminate()  # the work still queued is not waited for
        raise
    finally:
        workers.join()


def unordered(workers: Any, fn: Callable[[Any], T], items: Iterable[Any]) -> Iterator[T]:
    """``fn`` of each of ``items``: in the pool's ``workers`` as each ends, or here,
    in order, when there is no pool (``workers`` None, see :func:`pool`)."""
    return map(fn, items) if workers is None else workers.imap_unordered(fn, items)


def interruptible(work: Callable[[], T]) -> T:
    """``work()``; on Ctrl-C the pools it made are released (their semaphores
    with them, not left to the exit, which warns of each) before the
    KeyboardInterrupt goes on."""
    try:
        return work()
    except KeyboardInterrupt:
        pass  # (the traceback, which holds the pools, goes here)
    gc.collect()
    raise KeyboardInterrupt

"""How many threads a parallel kernel may use now: the cores that other work leaves free.

A kernel that opens a parallel region every step (direct-sum gravity) waits at
the region's end for its slowest thread. On a machine whose cores are busy with
other processes, a thread that loses its core holds every step up by a scheduler
time slice: measured here, 2 threads took 15 ms a step at N = 250 where 1 thread
took 0.25 ms. So such kernels ask :func:`threads_now` first; it counts the
runnable tasks that are not this process's (``/proc/stat``, ``/proc/self/task``)
and leaves them their cores, at most every 0.25 s. Where ``/proc`` cannot be read
it allows every thread numba has.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

__all__ = ["threads_now"]

_RECHECK_S = 0.25
_last = {"at": -float("inf"), "free": 0}


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not Linux
        return os.cpu_count() or 1


def _runnable_system() -> int | None:
    """Tasks running or ready to run on the whole machine, this process's included."""
    try:
        for line in Path("/proc/stat").read_text().splitlines():
            if line.startswith("procs_running "):
                return int(line.split()[1])
    except (OSError, ValueError):
        return None
    return None


def _runnable_here() -> int:
    """This process's threads that are running or ready to run (the caller's included)."""
    count = 0
    try:
        tasks = list(Path("/proc/self/task").iterdir())
    except OSError:
        return 1
    for task in tasks:
        try:
            stat = (task / "stat").read_text()
        except OSError:
            continue  # the thread ended
        if stat[stat.rfind(")") + 2 : stat.rfind(")") + 3] == "R":
            count += 1
    return max(count, 1)


def free_cores() -> int:
    """Cores not taken by other processes' runnable tasks, at least 1 (cached 0.25 s)."""
    now = time.monotonic()
    if now - _last["at"] >= _RECHECK_S:
        cores = _cores()
        everyone = _runnable_system()
        others = 0 if everyone is None else max(everyone - _runnable_here(), 0)
        _last["at"], _last["free"] = now, max(1, cores - others)
    return int(_last["free"])


def threads_now(limit: int) -> int:
    """How many of ``limit`` threads a parallel kernel should use at this moment."""
    return max(1, min(limit, free_cores()))

"""Saying that a kernel compiles: the first run of a kernel on a machine compiles it
(seconds to a minute), later ones load it from the disk cache in a fraction of a
second.

:func:`announcing` listens to numba's compile events (its documented event API,
``numba.core.event``) and, when a compilation of one of vecmech's kernels has gone
on for :data:`AFTER` seconds, says so once, and says again when it ends. (numba also
starts a compilation for each call whose compile-time constants it must first
read, and abandons it at once: the delay keeps those, and loads from the cache,
silent.)
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from numba.core import event

__all__ = ["AFTER", "FAMILIES", "announcing", "compiling", "counting_compiles"]

#: Seconds a compilation goes on before it is announced.
AFTER = 1.0
#: What each kernel module compiles, as a user reads it.
FAMILIES = {
    "vecmech.kernels.lanes": "the per-particle kernels",
    "vecmech.kernels.bodies": "the whole-system kernels",
    "vecmech.kernels.radau": "the IAS15 kernels",
    "vecmech.kernels.gas": "the hard-sphere gas kernels",
    "vecmech.compiled.gravity": "the pairwise gravity kernels",
    "vecmech.compiled.tree": "the tree gravity kernels",
    "vecmech.compiled.pair_search": "the contact search",
}


class _Announcer(event.Listener):
    """Counts nested compile events; the outermost one of a vecmech kernel starts a
    timer that announces it."""

    def __init__(self, say: Callable[[str], None]) -> None:
        self.say = say
        self.depth = 0
        self.timer: threading.Timer | None = None
        self.started = 0.0
        self.told = False

    def on_start(self, ev: Any) -> None:
        self.depth += 1
        if self.depth > 1:
            return
        family = _family(ev)
        if family is None:
            return
        self.started, self.told = time.perf_counter(), False
        self.timer = threading.Timer(AFTER, self._tell, args=(family,))
        self.timer.daemon = True
        self.timer.start()

    def on_end(self, ev: Any) -> None:
        self.depth -= 1
        if self.depth > 0 or self.timer is None:
            return
        self.timer.cancel()
        self.timer = None
        if self.told:
            self.say(f"compiled in {time.perf_counter() - self.started:.1f} s")

    def _tell(self, family: str) -> None:
        self.told = True
        self.say(f"compiling {family}, once for this machine ...")


def _family(ev: Any) -> str | None:
    """The family of the kernel an event compiles, or None (not one of vecmech's)."""
    dispatcher = ev.data.get("dispatcher") if isinstance(ev.data, dict) else None
    module = getattr(getattr(dispatcher, "py_func", None), "__module__", "") or ""
    return FAMILIES.get(module)


@contextmanager
def announcing(say: Callable[[str], None]) -> Iterator[None]:
    """While the block runs, a compilation of one of vecmech's kernels that lasts
    more than :data:`AFTER` seconds is told to ``say`` (a line without its end:
    "compiling the per-particle kernels, once for this machine ...", then "compiled
    in 12.3 s")."""
    listener = _Announcer(say)
    events: Any = event  # (numba's functions carry no type hints)
    events.register("numba:compile", listener)
    try:
        yield
    finally:
        events.unregister("numba:compile", listener)
        if listener.timer is not None:
            listener.timer.cancel()


class _Depth(event.Listener):
    """How many compilations are under way now, in any thread."""

    def __init__(self) -> None:
        self.depth = 0

    def on_start(self, ev: Any) -> None:
        self.depth += 1

    def on_end(self, ev: Any) -> None:
        self.depth = max(self.depth - 1, 0)


_depth = _Depth()


@contextmanager
def counting_compiles() -> Iterator[None]:
    """While the block runs, :func:`compiling` says whether numba compiles (a
    compilation that started before the block is not seen)."""
    events: Any = event  # (numba's functions carry no type hints)
    _depth.depth = 0
    events.register("numba:compile", _depth)
    try:
        yield
    finally:
        events.unregister("numba:compile", _depth)


def compiling() -> bool:
    """Whether numba is compiling now (inside :func:`counting_compiles`)."""
    return _depth.depth > 0

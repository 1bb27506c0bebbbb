"""Calls that a stop request need not wait for: a compiled call on a worker thread,
while the caller's thread polls the request.

A compiled kernel lets go of the GIL while it runs, and the first call of one on a
machine compiles it (seconds to minutes), so a run that can be stopped (the command
line's Ctrl-C) makes its compiled calls through :func:`watched`.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import TypeVar

__all__ = ["watched"]

T = TypeVar("T")


def watched(
    call: Callable[[], T],
    stop: Callable[[], bool],
    *,
    on_stop: Callable[[], None] | None = None,
    grace: float | None = None,
    abandon: Callable[[], bool] | None = None,
    poll: float = 0.02,
) -> tuple[bool, T | None]:
    """``call()`` on a worker thread while this thread polls ``stop()`` every
    ``poll`` seconds.

    At the first stop request ``on_stop()`` is called (to ask the call to end
    early), then the call is waited for ``grace`` seconds (None: to its end); past
    them it is left running when ``abandon()`` says so (without ``abandon``: at
    once), and waited for while it does not. Returns ``(True, result)`` when the
    call ended, or ``(False, None)`` when it was left running: its result is
    dropped, and its thread (a daemon) does not keep the process alive. An
    exception raised by the call is raised here.
    """
    out: list[T] = []
    failure: list[BaseException] = []

    def work() -> None:
        try:
            out.append(call())
        except BaseException as exc:  # re-raised on the caller's thread
            failure.append(exc)

    worker = threading.Thread(target=work, name="vecmech-watched", daemon=True)
    worker.start()
    while worker.is_alive() and not stop():
        worker.join(poll)
    if worker.is_alive():
        if on_stop is not None:
            on_stop()
        worker.join(grace)
        while worker.is_alive() and abandon is not None and not abandon():
            worker.join(poll)
    if failure:
        raise failure[0]
    if worker.is_alive():
        return False, None
    return True, out[0]

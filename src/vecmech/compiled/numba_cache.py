"""numba's own attributes, reached from this module alone: the disk cache of a
compiled function, its compiled entry points, and the flag that compiles a
function without reference counting. A numba release that renames them fails
this module's test (``tests/test_cold_start.py``), not a run. (Imports no numba.)
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from pathlib import Path
from typing import Any

__all__ = ["BARE", "COUNTED", "cache_folder", "drop_stale", "entry_point", "files_stamp"]

#: How the kernels' inner functions that allocate nothing are compiled: cached, and
#: without numba's reference counting (``_nrt=False``), which otherwise makes an
#: atomic add and subtract for every array view they take or pass on (measured:
#: most of a gas kernel's call, a fifth of an IAS15 step's).
BARE: dict[str, Any] = {"cache": True, "error_model": "numpy", "_nrt": False}
#: Reference counting on, said explicitly: a function that allocates, called from
#: functions compiled :data:`BARE`, whose setting numba would otherwise pass on to it.
COUNTED: dict[str, Any] = {"_nrt": True}


def cache_folder(dispatcher: Any) -> Path | None:
    """The folder of a ``@njit(cache=True)`` function's disk cache (None without one)."""
    cache = getattr(dispatcher, "_cache", None)
    path = getattr(cache, "_cache_path", None)
    return None if path is None else Path(path)


def entry_point(dispatcher: Any, matches: Any) -> Any:
    """The compiled entry point of ``dispatcher``'s first signature for which
    ``matches(signature)`` holds (a plain call that skips numba's type dispatch);
    None if there is none."""
    for signature, compiled in dispatcher.overloads.items():
        if matches(signature):
            return compiled.entry_point
    return None


def files_stamp(folder: Path, modules: Iterable[str], extra: str = "") -> str:
    """A digest of the files ``modules`` (paths from ``folder``) and of ``extra``."""
    h = hashlib.sha256(extra.encode())
    for module in modules:
        h.update((folder / module).read_bytes())
    return h.hexdigest()


def drop_stale(stamp: str, *dispatchers: Any) -> None:
    """Delete the on-disk cache of the modules of ``dispatchers`` (every cached
    function of their module, whose callees are compiled into them) when it was
    built from other definitions than ``stamp`` says (a stamp file beside the
    cache keeps the last), so that an edited callee does not run in its old
    compiled form."""
    for disp in dispatchers:
        path = cache_folder(disp)
        if path is None:
            continue
        module = disp.py_func.__module__.rsplit(".", 1)[-1]
        mark = path / f"{module}.stamp"
        try:
            if mark.exists() and mark.read_text() == stamp:
                continue
            for old in path.glob(f"{module}.*-*.nb[ic]"):
                old.unlink(missing_ok=True)
            mark.write_text(stamp)
        except OSError:  # a read-only cache: numba then compiles in memory
            continue

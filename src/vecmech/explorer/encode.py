"""The explorer's answers as JSON bytes, numpy arrays written a block at a time.

Writing floats as JSON text costs about a microsecond each, and the C encoder
holds the interpreter's lock for the whole of one call: a 200,000-point answer
written in one call kept every other thread, the event loop's among them, waiting
for a second or more. Here an array is written in blocks of about :data:`BLOCK`
numbers, each one short call, so the other threads run between the blocks. A
non-finite number (a failed run's last rows) is written as null.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np

__all__ = ["BLOCK", "encode"]

#: Numbers written by one call of the encoder.
BLOCK = 2048

_dumps = partial(json.dumps, ensure_ascii=False, allow_nan=False, separators=(",", ":"))


def encode(value: Any) -> bytes:
    """``value`` (dicts, lists, numbers, strings, None and numpy arrays) as UTF-8 JSON."""
    parts: list[str] = []
    _write(value, parts.append)
    return "".join(parts).encode("utf-8")


def _write(value: Any, out: Callable[[str], None]) -> None:
    if isinstance(value, np.ndarray):
        _write_array(value, out)
    elif isinstance(value, dict):
        out("{")
        for i, (key, item) in enumerate(value.items()):
            out(("," if i else "") + _dumps(str(key)) + ":")
            _write(item, out)
        out("}")
    elif isinstance(value, (list, tuple)) and any(_nested(item) for item in value):
        out("[")
        for i, item in enumerate(value):
            if i:
                out(",")
            _write(item, out)
        out("]")
    else:
        out(_dumps(value))


def _nested(value: Any) -> bool:
    return isinstance(value, (np.ndarray, dict, list, tuple))


def _write_array(a: np.ndarray, out: Callable[[str], None]) -> None:
    """An array of any shape as nested lists, its first axis a block of rows at a time."""
    a = np.asarray(a, dtype=float)
    if a.ndim == 0:
        out(_dumps(_plain(a)))
        return
    rows = max(1, BLOCK // max(1, a[0].size)) if len(a) else 1
    out("[")
    for start in range(0, len(a), rows):
        block = _dumps(_plain(a[start : start + rows]))
        out(("," if start else "") + block[1:-1])
    out("]")


def _plain(a: np.ndarray) -> Any:
    """The array as nested lists, non-finite numbers as None."""
    if np.isfinite(a).all():
        return a.tolist()
    out = a.astype(object)
    out[~np.isfinite(a)] = None
    return out.tolist()

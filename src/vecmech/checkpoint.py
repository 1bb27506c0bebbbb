"""Checkpoints: self-describing, checksummed snapshots of a run, and resuming from them.

A checkpoint is ``DIR/checkpoints/ckpt-<step>.npz`` (the driver's whole state:
arrays, the recorded rows so far, the event and contact logs) with a metadata
record inside it (the scenario's text, the output options, the versions, how
many bytes of the trajectory file were complete) and ``ckpt-<step>.sha256``
beside it. Loading checks the digest; a truncated or corrupted checkpoint is
reported and the newest good one is used instead. The two newest are kept.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import platform
import sys
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__
from .errors import ValidationError

__all__ = ["load_latest", "write_checkpoint"]

_ARRAYS = (
    "x",
    "v",
    "F",
    "carry",
    "frozen",
    "taut",
    "stuck",
    "resting",
    "quad_work",
    "rec_t",
    "rec_x",
    "rec_v",
    "rec_kinetic",
    "rec_potential",
    "rec_work",
    "rec_boundary",
    "rec_collision",
    "rec_tension",
)
_KEEP = 2


def _versions() -> dict[str, str]:
    import numba

    return {
        "vecmech": __version__,
        "numpy": np.__version__,
        "numba": numba.__version__,
        "python": platform.python_version(),
    }


def write_checkpoint(directory: Path, state: dict[str, Any], meta: dict[str, Any]) -> Path:
    """Write one checkpoint atomically and drop all but the newest two."""
    ck = directory / "checkpoints"
    ck.mkdir(parents=True, exist_ok=True)
    scalars = {k: v for k, v in state.items() if k not in _ARRAYS}
    record = {"meta": meta, "state": scalars, "versions": _versions()}
    buf = io.BytesIO()
    arrays: dict[str, Any] = {k: np.asarray(state[k]) for k in _ARRAYS}
    arrays["record"] = np.frombuffer(json.dumps(record).encode(), dtype=np.uint8)
    np.savez(buf, **arrays)
    data = buf.getvalue()
    name = f"ckpt-{int(state['steps']):012d}"
    path = ck / f"{name}.npz"
    tmp = ck / f".{name}.npz.tmp"
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    digest = hashlib.sha256(data).hexdigest()
    (ck / f".{name}.sha256.tmp").write_text(digest + "\n")
    os.replace(ck / f".{name}.sha256.tmp", ck / f"{name}.sha256")
    for old in sorted(ck.glob("ckpt-*.npz"))[:-_KEEP]:
        old.unlink(missing_ok=True)
        old.with_suffix(".sha256").unlink(missing_ok=True)
    return path


def _read(path: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    data = path.read_bytes()
    want = path.with_suffix(".sha256")
    if not want.exists():
        raise ValueError("its checksum file is missing")
    if hashlib.sha256(data).hexdigest() != want.read_text().strip():
        raise ValueError("checksum mismatch (truncated or corrupted)")
    with np.load(io.BytesIO(data)) as z:
        record = json.loads(bytes(z["record"]).decode())
        state = {k: z[k] for k in _ARRAYS if k in z.files}  # (older: no carry, collision)
    state.update(record["state"])
    return state, record["meta"]


def load_latest(directory: Path) -> tuple[dict[str, Any], dict[str, Any], Path]:
    """The newest checkpoint that passes its checksum: ``(state, meta, path)``.

    Bad ones are reported on stderr and skipped; none at all is a ValidationError.
    """
    paths = sorted((directory / "checkpoints").glob("ckpt-*.npz"), reverse=True)
    for p in paths:
        try:
            state, meta = _read(p)
        except (OSError, ValueError, KeyError) as exc:
            sys.stderr.write(
                f"vecmech: checkpoint {p.name} is unusable ({exc}); trying an older one\n"
            )
            continue
        return state, meta, p
    raise ValidationError("DIR", f"no usable checkpoint in {str(directory)!r}")

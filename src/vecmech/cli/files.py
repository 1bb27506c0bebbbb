"""The run directory: its lock, refusing to write over another run's files, atomic
writes, the tables and the figure."""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

from ..errors import ValidationError


def to_json(data: Any) -> str:
    """Strict JSON (a number that is not finite is written as null)."""
    return json.dumps(_finite(data), indent=2, allow_nan=False) + "\n"


def _finite(data: Any) -> Any:
    if isinstance(data, float):
        return data if math.isfinite(data) else None
    if isinstance(data, dict):
        return {k: _finite(v) for k, v in data.items()}
    if isinstance(data, list | tuple):
        return [_finite(v) for v in data]
    return data


def lock(out: Path) -> None:
    """Lock the run directory ``out`` for this process (one writer at a time; another
    vecmech holding it is an error naming its pid) until the command ends, when
    :func:`release` removes the lock file."""
    import fcntl

    path = out / _LOCK
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, _file_mode())
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(fd, 32).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise ValidationError(
                "--out", f"{str(out)!r} is being written by another vecmech (pid {holder})"
            ) from None
        if _still_there(fd, path):
            break
        os.close(fd)  # its holder removed the file as we took it: lock the new one
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()}\n".encode())
    _HELD.append((fd, path))


def _still_there(fd: int, path: Path) -> bool:
    """Whether ``path`` is still the file open as ``fd``."""
    try:
        return os.stat(path).st_ino == os.fstat(fd).st_ino
    except FileNotFoundError:
        return False


def claim(out: Path, force: bool) -> None:
    """Take ``out`` for a new run: create it and lock it; a directory that holds
    anything is refused without ``force``, which clears a previous run's files."""
    held = occupied(out)
    out.mkdir(parents=True, exist_ok=True)
    lock(out)
    if held and not force:
        release()
        raise refusal(out)
    if force:
        import shutil

        for stale in _RUN_FILES:
            (out / stale).unlink(missing_ok=True)
        shutil.rmtree(out / "checkpoints", ignore_errors=True)


def occupied(out: Path) -> bool:
    """Whether ``out`` holds anything (its lock file aside); an error if it is a file."""
    if out.exists() and not out.is_dir():
        raise ValidationError("--out", f"{str(out)!r} exists and is not a directory")
    return out.is_dir() and any(p.name != _LOCK for p in out.iterdir())


def refusal(out: Path) -> ValidationError:
    return ValidationError(
        "--out", f"{str(out)!r} already holds files; pass --force to write over them"
    )


_LOCK = ".vecmech.lock"


#: The lock files this command holds (descriptor, path), released when it ends.
_HELD: list[tuple[int, Path]] = []


def release() -> None:
    """Let go of the run directories this command holds, removing their lock files
    (while still holding them: a second vecmech that opened one first sees it gone)."""
    while _HELD:
        fd, path = _HELD.pop()
        if _still_there(fd, path):
            path.unlink(missing_ok=True)
        os.close(fd)


_RUN_FILES = (
    *(f"{t}.{fmt}" for t in ("trajectory", "particles", "events") for fmt in ("csv", "parquet")),
    "trajectory.npz",
    "summary.json",
    "ledger.csv",
    "figures.png",
)


def _file_mode() -> int:
    """The mode a plainly created file gets here: 0o666 less the umask."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def write_atomic(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, _file_mode())  # mkstemp's 0600 would survive the rename
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _write_trajectory(out: Path, result: Any, fmt: str = "csv") -> Path:
    from ..tables import write_table

    out.mkdir(parents=True, exist_ok=True)
    if fmt == "npz":
        result.to_npz(out / "trajectory.npz")
        return out / "trajectory.npz"
    return write_table(out / "trajectory", result.columns(), fmt)


def write_tables(out: Path, result: Any, fmt: str, trajectory: bool) -> dict[str, str]:
    """The trajectory (unless it was streamed), and the ``particles`` and ``events``
    tables (and ``collisions``, in a run with them) beside it (CSV unless Parquet
    was asked for), written side by side (pyarrow lets go of the GIL); returns
    their file names by table."""
    from concurrent.futures import ThreadPoolExecutor

    from ..tables import collision_columns, event_columns, particle_columns, write_table

    kind = "parquet" if fmt == "parquet" else "csv"
    jobs = {
        "particles": lambda: write_table(out / "particles", particle_columns(result), kind),
        "events": lambda: write_table(out / "events", event_columns(result), kind),
    }
    if result.collision_history.size:
        cols = collision_columns(result)
        jobs["collisions"] = lambda: write_table(out / "collisions", cols, kind)
    if trajectory:
        jobs = {"trajectory": lambda: _write_trajectory(out, result, fmt), **jobs}
    with ThreadPoolExecutor(max_workers=len(jobs)) as pool:
        done = {name: pool.submit(job) for name, job in jobs.items()}
        return {name: fut.result().name for name, fut in done.items()}


def plot_run(result: Any, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .. import plot

    fig = plot.standard(result)
    fig.savefig(out / "figures.png", dpi=100)
    plt.close(fig)

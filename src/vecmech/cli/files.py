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


def write_tables(
    out: Path, result: Any, fmt: str, trajectory: bool, forces: bool = False
) -> dict[str, str]:
    """The trajectory (unless it was streamed), and the ``particles`` and ``events``
    tables (and ``collisions``, in a run with them; ``forces``, the free-body
    diagrams, when asked) beside it (CSV unless Parquet was asked for), written
    side by side (pyarrow lets go of the GIL); returns their file names by table."""
    from concurrent.futures import ThreadPoolExecutor

    from ..tables import (
        collision_columns,
        event_columns,
        force_columns,
        particle_columns,
        write_table,
    )

    kind = "parquet" if fmt == "parquet" else "csv"
    jobs = {
        "particles": lambda: write_table(out / "particles", particle_columns(result), kind),
        "events": lambda: write_table(out / "events", event_columns(result), kind),
    }
    if result.collision_history.size:
        cols = collision_columns(result)
        jobs["collisions"] = lambda: write_table(out / "collisions", cols, kind)
    if forces:
        table = force_columns(result)
        jobs["forces"] = lambda: write_table(out / "forces", table, kind)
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


def read_free_body(out: Path, particle: str, at: float) -> Any:
    """``particle``'s free-body diagram at the recorded time nearest ``at`` from the
    forces table of the run in ``out`` (a :class:`~vecmech.engine.free_body.FreeBody`
    whose mass and acceleration, not in the table, are NaN)."""
    import pandas as pd

    from ..engine.free_body import FreeBody

    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    name = summary.get("tables", {}).get("forces")
    if name is None:
        raise ValidationError("--free-body", f"{out} has no forces table: run it with --forces")
    path = out / name
    table = pd.read_parquet(path) if path.suffix == ".parquet" else pd.read_csv(path)
    rows = table[table["particle"] == particle]
    if rows.empty:
        raise ValidationError("--free-body", f"no particle {particle!r} in the run")
    times = rows["t"].to_numpy()
    if not (math.isfinite(at) and times.min() - 1e-12 <= at <= times.max() + 1e-12):
        raise ValidationError(
            "--at", f"must be within the run, {times.min():g} to {times.max():.9g} s, got {at}"
        )
    t = float(times[abs(times - at).argmin()])
    rows = rows[rows["t"] == t]
    axes = [c for c in ("Fx", "Fy", "Fz") if c in rows]
    vectors = {str(r["force"]): tuple(float(r[a]) for a in axes) for _, r in rows.iterrows()}
    net = vectors.pop("net")
    nan = (math.nan,) * len(axes)
    return FreeBody(particle, t, math.nan, vectors, net, nan, float(rows["residual"].iloc[0]))


def plot_free_body(body: Any, out: Path) -> Path:
    """Draw ``body`` into ``out/free-body-<particle>-<t>.png``; returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .. import plot

    fig, ax = plt.subplots(figsize=(6.4, 5.6), layout="constrained")
    plot.free_body(body, ax=ax)
    path = out / f"free-body-{body.particle}-{body.t:.6g}s.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path

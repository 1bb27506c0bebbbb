"""Columnar output tables of a run: the trajectory, one row per particle, one per event.

Tables are dicts of equal-length columns (numpy arrays, or lists of names) and
are written with pyarrow: CSV with every float in its shortest round-trip form
(``float(text)`` gives the same bits back), or Parquet. pyarrow writes a million
rows in well under a second where pandas' ``to_csv`` takes several.

- :func:`particle_columns`: ``particle, mass, x.., vx..`` at the end of the run,
  then ``steps`` and ``work:<force>`` where the run knows them per particle.
- :func:`event_columns`: ``event, particle, t, x.., vx.., direction``, one row per
  event occurrence, in time order.
- :func:`force_columns`: ``t, particle, force, Fx.., residual``, one row per
  force on each particle at each recorded time (the free-body diagrams), then
  one ``net`` row.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .system import Labels

if TYPE_CHECKING:
    from .result import Result

__all__ = ["event_columns", "force_columns", "particle_columns", "write_csv", "write_table"]

Columns = Mapping[str, NDArray[Any] | Sequence[Any]]


# The names of the last labels converted: a run's names serve its trajectory,
# particle and event tables, and a million of them take a while to convert and check.
_LAST: list[Any] = [None, None, False]


def _dictionary(labels: Sequence[str]) -> tuple[Any, bool]:
    """``labels`` as a pyarrow string array, and whether none of them needs quotes."""
    if _LAST[0] is not labels:
        _LAST[:] = [labels, _strings(labels), _safe(labels)]
    return _LAST[1], bool(_LAST[2])


def _safe(texts: Sequence[Any]) -> bool:
    """Whether no text holds a comma, a quote or a line break."""
    joined = "\0".join(map(str, texts))
    return not any(c in joined for c in ',"\n\r')


# Arrays are handed to pyarrow as buffers: its converters of numpy arrays and
# lists import pandas (0.2 s), which nothing here needs.
def _numbers(values: NDArray[Any]) -> Any:
    import pyarrow as pa

    kind = {"f": (np.float64, pa.float64()), "b": (np.bool_, None)}.get(values.dtype.kind)
    if kind is None:
        kind = (np.int64, pa.int64())
    dtype, arrow = kind
    if arrow is None:  # booleans as integers 0 and 1
        dtype, arrow = np.int64, pa.int64()
    data: NDArray[Any] = np.ascontiguousarray(values, dtype=dtype)
    return pa.Array.from_buffers(arrow, len(data), [None, pa.py_buffer(data)])


def _strings(texts: Sequence[Any]) -> Any:
    import pyarrow as pa

    encoded = [str(t).encode() for t in texts]
    offsets = np.zeros(len(encoded) + 1, dtype=np.int64)
    np.cumsum([len(e) for e in encoded], out=offsets[1:])
    buffers = [None, pa.py_buffer(offsets), pa.py_buffer(b"".join(encoded))]
    return pa.Array.from_buffers(pa.large_string(), len(encoded), buffers)


def _arrow(columns: Columns) -> tuple[Any, bool]:
    """The table in pyarrow, and whether no value in it needs quotes in CSV."""
    import pyarrow as pa

    plain = True
    arrays = []
    for v in columns.values():
        if isinstance(v, Labels):
            names, safe = _dictionary(v.labels)
            codes = np.ascontiguousarray(v.codes, dtype=np.int32)
            index = pa.Array.from_buffers(pa.int32(), len(codes), [None, pa.py_buffer(codes)])
            arrays.append(pa.DictionaryArray.from_arrays(index, names))
        elif isinstance(v, np.ndarray) and v.dtype.kind in "biuf":
            arrays.append(_numbers(v))
            safe = True
        else:
            texts = list(v)
            arrays.append(_strings(texts))
            safe = _safe(texts)
        plain = plain and safe
    return pa.Table.from_arrays(arrays, names=list(columns)), plain


def write_csv(target: str | Path | IO[bytes], columns: Columns, *, header: bool = True) -> None:
    """Write ``columns`` as CSV to a path or a binary file (appending to an open file
    writes only rows, with ``header=False``). Text is quoted only where it holds a
    comma, a quote or a line break; floats are in shortest round-trip form."""
    import pyarrow.csv as pacsv

    if isinstance(target, str | Path):
        with open(target, "wb") as fh:
            write_csv(fh, columns, header=header)
        return
    if header:  # pyarrow would quote every name
        line = io.StringIO()
        csv.writer(line, lineterminator="\n").writerow(list(columns))
        target.write(line.getvalue().encode())
    if len(next(iter(columns.values()), ())):
        table, plain = _arrow(columns)
        quoting = "none" if plain else "needed"
        options = pacsv.WriteOptions(include_header=False, quoting_style=quoting)
        pacsv.write_csv(table, target, write_options=options)


def write_table(path: Path, columns: Columns, fmt: str = "csv") -> Path:
    """Write a table as ``path`` with the suffix of ``fmt`` (``csv`` or ``parquet``)."""
    out = path.with_suffix(f".{fmt}")
    if fmt == "parquet":
        import pyarrow.parquet as pq

        pq.write_table(_arrow(columns)[0], out)
    else:
        write_csv(out, columns)
    return out


def _axes(d: int) -> str:
    return "xyz"[:d]


def force_columns(result: Result) -> dict[str, NDArray[Any] | Sequence[Any]]:
    """The free-body diagrams (:meth:`Result.forces`) of every particle at every
    recorded time, one row per force acting, then a ``net`` row: time (s),
    particle, force, its components (N) and the diagram's check ``|ΣF - m a|`` (N)."""
    t, particle, force, F, residual = [], [], [], [], []
    for k in range(result.t.shape[0]):
        for body in result.forces(index=k).values():
            for name, vector in [*body.forces.items(), ("net", body.net)]:
                t.append(body.t)
                particle.append(body.particle)
                force.append(name)
                F.append(vector)
                residual.append(body.residual)
    components = np.asarray(F, dtype=float).reshape(-1, result.d)
    cols: dict[str, NDArray[Any] | Sequence[Any]] = {
        "t": np.asarray(t, dtype=float), "particle": particle, "force": force,
    }  # fmt: skip
    for j, a in enumerate(_axes(result.d)):
        cols[f"F{a}"] = components[:, j]
    cols["residual"] = np.asarray(residual, dtype=float)
    return cols


def particle_columns(result: Result) -> dict[str, NDArray[Any] | Sequence[Any]]:
    """One row per particle at the end of the run: name, mass (kg), position (m),
    velocity (m/s); with per-particle bookkeeping (compiled runs of independent
    particles) also ``steps`` and each force's work ``work:<force>`` (J)."""
    cols: dict[str, NDArray[Any] | Sequence[Any]] = {
        "particle": Labels(np.arange(len(result.names)), result.names),
        "mass": result.m,
    }
    for j, a in enumerate(_axes(result.d)):
        cols[a] = result.x[-1, :, j]
    for j, a in enumerate(_axes(result.d)):
        cols[f"v{a}"] = result.v[-1, :, j]
    if result.particle_steps is not None:
        cols["steps"] = np.asarray(result.particle_steps)
    if result.particle_work is not None:
        for k, name in enumerate(result.work_names):
            cols[f"work:{name}"] = result.particle_work[:, k]
    return cols


def collision_columns(result: Result) -> dict[str, NDArray[Any] | Sequence[Any]]:
    """One row per contact between spheres: time (s), the two particles, the normal
    impulse (N s) and the unit normal from the first to the second."""
    from .records import CollisionTable

    d = result.d
    col = result.collisions
    if isinstance(col, CollisionTable):
        t, first, second, J, normal = col.t, col.first, col.second, col.impulse, col.normal
    else:
        t = np.asarray([c.t for c in col], dtype=float)
        first, second = [c.first for c in col], [c.second for c in col]
        J = np.asarray([c.impulse for c in col], dtype=float)
        normal = np.asarray([c.normal for c in col], dtype=float).reshape(-1, d)
    cols: dict[str, NDArray[Any] | Sequence[Any]] = {
        "t": t,
        "first": first,
        "second": second,
        "impulse": J,
    }
    for j, a in enumerate(_axes(d)):
        cols[f"n{a}"] = normal[:, j]
    return cols


def event_columns(result: Result) -> dict[str, NDArray[Any] | Sequence[Any]]:
    """One row per event occurrence: event name, particle, time (s), position (m),
    velocity (m/s), direction (``up``/``down``)."""
    from .records import EventTable

    d = result.d
    events = result.events
    if isinstance(events, EventTable):
        n = len(events)
        names: Sequence[str] = Labels(np.zeros(n, dtype=np.intp), [events.name])
        particles = events.particles
        t, x, v = events.t, events.x, events.v
        up = events.direction > 0
    else:
        names = [e.name for e in events]
        particles = [e.particle for e in events]
        t = np.asarray([e.t for e in events], dtype=float)
        x = np.asarray([e.position for e in events], dtype=float).reshape(-1, d)
        v = np.asarray([e.velocity for e in events], dtype=float).reshape(-1, d)
        up = np.asarray([e.direction == "up" for e in events], dtype=bool)
    direction = Labels(up.astype(np.intp), ["down", "up"])
    cols: dict[str, NDArray[Any] | Sequence[Any]] = {
        "event": names,
        "particle": particles,
        "t": t,
    }
    for j, a in enumerate(_axes(d)):
        cols[a] = x[:, j]
    for j, a in enumerate(_axes(d)):
        cols[f"v{a}"] = v[:, j]
    cols["direction"] = direction
    return cols

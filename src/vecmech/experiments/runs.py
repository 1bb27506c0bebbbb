"""A sweep's runs and their metrics: one run, a chunk of runs (a Dask task), or the
whole sweep as one compiled batch of independent particles."""

from __future__ import annotations

import copy
import difflib
import math
import re
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from typing import Any, Literal

import numpy as np

from ..engine import Problem
from ..errors import SimulationError, ValidationError
from ..result import Result, energy_scale, relative_error
from ..scenario import Scenario
from .grid import apply_values

Metric = Callable[[Result], float]


METRICS = (
    "status",
    "error",
    "t_final",
    "range",
    "flight_time",
    "apex_height",
    "final_energy",
    "energy_change",
    "energy_error",
)


#: The SI unit of each built-in metric (``""``: a label or a ratio).
_UNITS = {
    "t_final": "s", "range": "m", "flight_time": "s", "apex_height": "m",
    "final_energy": "J", "energy_change": "J", "work": "J", "event_t": "s", "event_x": "m",
}  # fmt: skip


def metric_unit(name: str) -> str:
    """The SI unit of a built-in metric's column (``"work:gravity"``: ``"J"``), or
    ``""`` for a label, a ratio or the user's own."""
    return _UNITS.get(name.split(":")[0] if ":" in name else name, "")


_PARTICLE_KEYS = {"mass", "position", "velocity", "speed", "angle"}

#: What ``sweep(..., metrics=...)`` takes: the user's own by name, or a list of
#: built-in metrics' names and callables (each named by its ``__name__``).
Metrics = Mapping[str, Metric] | Sequence[str | Metric]


def user_metrics(
    metrics: Metrics | None, forces: Sequence[str], events: Sequence[str]
) -> dict[str, Metric]:
    """The user's own metrics by name, from ``metrics``; a built-in metric's name
    (those of :data:`METRICS`, ``work:<force>``, ``event_t:<event>``,
    ``event_x:<event>`` for the scenario's ``forces`` and ``events``) is checked
    and adds nothing: the built-in metrics are in every row."""
    if metrics is None:
        return {}
    if isinstance(metrics, Mapping):
        for name, fn in metrics.items():
            if not callable(fn):
                raise ValidationError(f"metrics[{name!r}]", "must be a callable fn(result)")
        return dict(metrics)
    if isinstance(metrics, str):
        metrics = [metrics]
    known = [*METRICS, *(f"work:{f}" for f in forces)]
    known += [f"event_{c}:{e}" for e in events for c in "tx"]
    out: dict[str, Metric] = {}
    for i, m in enumerate(metrics):
        if isinstance(m, str):
            if m not in known:
                close = difflib.get_close_matches(m, known, n=1)
                hint = f"did you mean {close[0]!r}?" if close else f"one of {', '.join(known)}"
                raise ValidationError(f"metrics[{i}]", f"unknown metric {m!r}; {hint}")
        elif callable(m) and getattr(m, "__name__", "<lambda>") != "<lambda>":
            out[m.__name__] = m
        else:
            raise ValidationError(
                f"metrics[{i}]",
                "must be a metric's name or a named function (a lambda has no name: "
                "give metrics={name: fn})",
            )
    return out


# -- metrics ------------------------------------------------------------------------------
def _metrics(result: Result, extra: Mapping[str, Metric]) -> dict[str, Any]:
    """The metrics of a one-run result (its first particle's), and the user's own."""
    first = [e for e in result.events if e.particle == result.names[0]]
    row = _row(
        result.status,
        float(result.t[-1]),
        result.x[:, 0],
        result.kinetic,
        result.total_energy,
        result.work,
        result.work_residual,
        first,
    )
    for name, fn in extra.items():
        row[name] = float(fn(result))
    return row


def _row(
    status: str,
    t_final: float,
    x: np.ndarray,
    ke: np.ndarray,
    total: np.ndarray,
    work: Mapping[str, float],
    residual: float,
    events: Sequence[Any],
) -> dict[str, Any]:
    """One run's row of the built-in metrics, from its particle's positions ``x (k, d)``,
    kinetic and total energy ``(k,)`` at the recorded times, each force's work, the
    work-energy residual at the end (J) and the particle's events in time order."""
    up = 1 if x.shape[1] >= 2 else 0
    row: dict[str, Any] = {
        "status": status,
        "error": "",
        "t_final": float(t_final),
        "range": float(x[-1, 0] - x[0, 0]),
        "flight_time": events[0].t if events else math.nan,
        "apex_height": float(x[:, up].max()),
        "final_energy": float(total[-1]),
        "energy_change": float(total[-1] - total[0]),
        "energy_error": relative_error(residual, energy_scale(float(total[0]), float(ke.max()))),
    }
    for name, w in work.items():
        row[f"work:{name}"] = float(w)
    for e in events:
        row.setdefault(f"event_t:{e.name}", e.t)
        row.setdefault(f"event_x:{e.name}", e.position[0])
    return row


class Stopped(Exception):
    """A sweep stopped on request before its end (see :func:`stopping`)."""


#: The stop request of the sweep running in this context (its thread), if any.
_STOP: ContextVar[Callable[[], bool] | None] = ContextVar("vecmech_sweep_stop", default=None)


@contextmanager
def stopping(stop: Callable[[], bool] | None) -> Iterator[None]:
    """While the block runs, the runs of a sweep made in this thread poll ``stop``
    (between runs, and inside each run as ``execute``'s ``stop_requested``) and
    raise :class:`Stopped` once it says so."""
    token = _STOP.set(stop)
    try:
        yield
    finally:
        _STOP.reset(token)


def _execute(problem: Problem, engine: Literal["auto", "compiled", "numpy"] = "auto") -> Result:
    """``execute(problem)``, stopped (:class:`Stopped`) when the sweep is asked to stop."""
    from ..engine import execute

    stop = _STOP.get()
    if stop is not None and stop():
        raise Stopped
    if stop is None:
        return execute(problem, engine=engine)
    result = execute(problem, engine=engine, stop_requested=stop, step_hook=lambda _run: stop())
    if result.status == "interrupted" and stop():
        raise Stopped
    return result


def run_one(data: dict[str, Any], extra: Mapping[str, Metric]) -> dict[str, Any]:
    try:
        result = _execute(Scenario.from_dict(data).build().problem)
    except (ValidationError, SimulationError) as exc:
        return {"status": "failed", "error": str(exc)}
    return _metrics(result, extra)


def run_chunk(
    base: dict[str, Any],
    paths: list[str],
    points: list[tuple[int, list[Any]]],
    extra: Mapping[str, Metric],
) -> list[dict[str, Any]]:
    """A chunk of runs on a worker: one row per ``(index, values)``."""
    rows = []
    for index, values in points:
        try:
            data = apply_values(base, paths, values)
        except ValidationError as exc:
            rows.append({"run": index, "status": "failed", "error": str(exc)})
            continue
        rows.append({"run": index, **run_one(data, extra)})
    return rows


# -- the compiled batch for the launch family ---------------------------------------------
def batchable(base: dict[str, Any], paths: Sequence[str], first: Problem) -> bool:
    """Whether the runs can go as independent particles of one system to the compiled
    executor: one particle, only its initial state swept, nothing that couples the
    runs, and the engine rule's own yes for the first run's problem."""
    if len(base.get("particles", [])) != 1 or base.get("launches") or base.get("boundary"):
        return False
    name = str(base["particles"][0].get("name", "p0"))
    for p in paths:
        parts = p.split(".")
        if len(parts) != 3 or parts[0] != "particles" or parts[1] not in (name, "0"):
            return False
        if re.sub(r"\[\d+\]$", "", parts[2]) not in _PARTICLE_KEYS:
            return False
    if any("particles" in f for f in base.get("forces", [])):
        return False
    from ..engine import choose_engine

    # (a terminal event of the one particle becomes a freezing event of each in the batch)
    return choose_engine(first, "compiled") == "compiled"


def run_batch(
    base: dict[str, Any],
    paths: list[str],
    grid: list[list[Any]],
    engine: Literal["compiled", "numpy"] = "compiled",
) -> list[dict[str, Any]]:
    """All runs as independent particles of one system: one compiled fan run (or,
    with ``engine="numpy"``, one run of the numpy driver: the same results)."""
    data = copy.deepcopy(base)
    proto = data["particles"][0]
    name = str(proto.get("name", "p0"))
    parts = []
    for i, values in enumerate(grid):
        one = apply_values(
            {"particles": [copy.deepcopy(proto)]},
            [p.replace(f"particles.{name}.", "particles.0.", 1) for p in paths],
            values,
        )["particles"][0]
        one["name"] = f"run[{i}]"
        parts.append(one)
    data["particles"] = parts
    for ev in data.get("events", []):
        if ev.get("terminal"):  # one particle: ending the run is freezing it
            ev["terminal"], ev["freeze"] = False, True
    setup = Scenario.from_dict(data).build()
    result = _execute(setup.problem, engine=engine)
    m = setup.system.m
    forces = setup.forces
    first_event: dict[str, Any] = {}
    e: Any
    for e in result.events:
        first_event.setdefault(e.particle, e)
    per_work = result.particle_work
    per_steps = result.particle_steps
    terminal = bool(base.get("events")) and bool(base["events"][0].get("terminal"))
    dt = float(setup.options["dt"])
    t_end = setup.options["t_end"]
    rows = []
    for i in range(len(grid)):
        e = first_event.get(f"run[{i}]")
        if terminal and e is not None:
            status, t_final = "terminated", e.t
        else:
            status = "completed"
            steps = int(per_steps[i]) if per_steps is not None else result.steps
            t_final = min(steps * dt, t_end if t_end is not None else math.inf)
        ke = 0.5 * m[i] * np.sum(result.v[:, i] ** 2, axis=1)
        tot = ke + _field_potential(forces, result.x[:, i], m[i])
        work = per_work[i] if per_work is not None else np.full(len(forces), math.nan)
        residual = float(ke[-1] - ke[0] - work.sum())
        named = {f.name: float(work[k]) for k, f in enumerate(forces)}
        events = [] if e is None else [e]
        row = _row(status, t_final, result.x[:, i], ke, tot, named, residual, events)
        rows.append({"run": i, **row})
    return rows


def _field_potential(forces: Sequence[Any], x: np.ndarray, m: float) -> np.ndarray:
    """Potential energy over time of one particle under field forces (uniform gravity)."""
    from ..forces import UniformGravity

    out = np.zeros(x.shape[0])
    for f in forces:
        if isinstance(f, UniformGravity):  # (acting on every particle: batches name none)
            out += f.potential_history(x[:, None, :], np.array([m]))
    return out

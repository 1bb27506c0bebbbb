"""The run summary: a Result as plain JSON-ready data (``vecmech run --json``,
``summary.json``), listing particles, events and contacts one by one up to
:data:`SUMMARY_ROWS` of each and aggregating more (a count, and the minimum,
median and maximum of each number), so a million shots make a page, not a
million entries."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .records import CollisionTable, ContactTable, Event, EventTable, _num, _vec

if TYPE_CHECKING:
    from .result import Result

__all__ = ["SUMMARY_ROWS", "aggregate_events", "aggregate_particles", "summarize"]

#: Above this many particles (events, contacts) a summary carries aggregates of them.
SUMMARY_ROWS = 1000


def _spread(values: Any) -> dict[str, Any]:
    """``{min, median, max}`` of numbers ``(k,)`` or of each column of ``(k, d)``."""
    a = np.asarray(values, dtype=float)
    if a.shape[0] == 0:
        return {"min": None, "median": None, "max": None}
    return {
        "min": _vec(np.min(a, axis=0)),
        "median": _vec(np.median(a, axis=0)),
        "max": _vec(np.max(a, axis=0)),
    }


def aggregate_particles(result: Result) -> dict[str, Any]:
    """The summary's account of many particles: their count, total mass, and the
    min, median and max of the mass and of each final coordinate."""
    return {
        "count": len(result.names),
        "mass": {**_spread(result.m), "total": _num(float(result.m.sum()))},
        "position": _spread(result.x[-1]),
        "velocity": _spread(result.v[-1]),
    }


def aggregate_events(events: Sequence[Event]) -> dict[str, Any]:
    """The summary's account of many events: their count and, for each event name,
    its count and the min, median and max of its times and of each coordinate."""
    if isinstance(events, EventTable):
        tables = [(events.name, events.t, events.x)]
    else:
        by_name: dict[str, list[Event]] = {}
        for e in events:
            by_name.setdefault(e.name, []).append(e)
        tables = [
            (nm, np.asarray([e.t for e in evs]), np.asarray([e.position for e in evs]))
            for nm, evs in by_name.items()
        ]
    return {
        "count": len(events),
        "by_event": {
            nm: {"count": int(t.shape[0]), "t": _spread(t), "position": _spread(x)}
            for nm, t, x in tables
        },
    }


def summarize(result: Result) -> dict[str, Any]:
    """The summary of ``result``; ``summarized`` names the lists given as aggregates
    (the whole tables are written by ``vecmech run --out``: ``particles.csv``,
    ``events.csv``). Non-finite numbers are ``null``."""
    with np.errstate(over="ignore", invalid="ignore"):
        return _summary(result)


def _summary(result: Result) -> dict[str, Any]:
    ends = [0, -1]
    p = result.momentum(ends)
    am = result.angular_momentum(ends)
    lists = {"particles": _particles(result), "events": _events(result)}
    lists["contacts"] = _contacts(result)
    if result.collision_history.size:
        lists["collisions"] = _collisions(result)
    return {
        "summarized": [name for name, (_, many) in lists.items() if many],
        "status": result.status,
        "message": result.message,
        "t": _num(float(result.t[-1])),
        "steps": result.steps,
        "nfev": result.nfev,
        "method": result.method,
        "engine": result.engine,
        "recorded_points": int(result.t.shape[0]),
        **{name: value for name, (value, _) in lists.items()},
        "energy": _energy(result),
        "momentum": {"initial": _vec(p[0]), "final": _vec(p[-1])},
        "angular_momentum": (
            None if am is None else {"initial": _vec(am[0]), "final": _vec(am[-1])}
        ),
        "work": {k: _num(w) for k, w in result.work.items()},
        "boundary_work": _num(result.boundary_work),
        **_collision_work(result),
        "work_residual": _num(result.work_residual),
        **_tensions(result),
        "warnings": list(result.warnings),
    }


def _tensions(result: Result) -> dict[str, Any]:
    """Each constraint's tension or normal force (N, ``force`` says which): at the
    start, the end, its least and its most."""
    if not result.constraint_names:
        return {}
    T = result.tension
    return {
        "tension": {
            name: {
                "force": result.constraint_force(k),
                "initial": _num(T[0, k]),
                "final": _num(T[-1, k]),
                "min": _num(np.nanmin(T[:, k])),
                "max": _num(np.nanmax(T[:, k])),
            }
            for k, name in enumerate(result.constraint_names)
        }
    }


def _particles(result: Result) -> tuple[Any, bool]:
    """The particles listed (or aggregated, past SUMMARY_ROWS) and which it was."""
    if len(result.names) > SUMMARY_ROWS:
        return aggregate_particles(result), True
    listed = [
        {
            "name": nm,
            "mass": float(result.m[i]),
            "position": _vec(result.x[-1, i]),
            "velocity": _vec(result.v[-1, i]),
        }
        for i, nm in enumerate(result.names)
    ]
    return listed, False


def _events(result: Result) -> tuple[Any, bool]:
    if len(result.events) > SUMMARY_ROWS:
        return aggregate_events(result.events), True
    return [e.as_dict() for e in result.events], False


def _contacts(result: Result) -> tuple[Any, bool]:
    contacts = result.contacts
    if len(contacts) > SUMMARY_ROWS:
        t = contacts.t if isinstance(contacts, ContactTable) else [c.t for c in contacts]
        return {"count": len(contacts), "t": _spread(t)}, True
    return [c.as_dict() for c in result.contacts], False


def _collision_work(result: Result) -> dict[str, Any]:
    """``collision_work``, in a run with collisions only."""
    return {"collision_work": _num(result.collision_work)} if result.collision_history.size else {}


def _collisions(result: Result) -> tuple[Any, bool]:
    collisions = result.collisions
    if len(collisions) > SUMMARY_ROWS:
        t = collisions.t if isinstance(collisions, CollisionTable) else [c.t for c in collisions]
        return {"count": len(collisions), "t": _spread(t)}, True
    return [c.as_dict() for c in collisions], False


def _energy(result: Result) -> dict[str, Any]:
    """The energies at the ends, their change, and the integrator's error apart."""
    total = result.total_energy
    return {
        "kinetic": {"initial": _num(result.kinetic[0]), "final": _num(result.kinetic[-1])},
        "potential": {"initial": _num(result.potential[0]), "final": _num(result.potential[-1])},
        "total": {"initial": _num(total[0]), "final": _num(total[-1])},
        "change": _num(result.energy_change),
        "numerical_error": {
            "max": _num(result.max_energy_error),
            "final": _num(result.work_residual),
            "scale": _num(result.energy_scale),
            "max_relative": _num(result.max_relative_energy_error),
        },
    }

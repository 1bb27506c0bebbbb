"""The explorer's JSON API, as plain functions of a request's JSON body.

Each handler takes the decoded body and returns ``(status, payload)``, the
payload JSON values and numpy arrays (written as nested lists by
:mod:`.encode`): the server (:mod:`.app`) only moves bytes. A scenario arrives as TOML text and is
validated exactly as ``vecmech run`` validates a file; a bad one is a 422 whose
``error`` names the field with the command line's message. Requests past the
:class:`Limits` are refused with a 4xx that names the limit, before anything
runs. Nothing here touches the file system.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..engine import Engine, Problem, execute
from ..errors import SimulationError, ValidationError
from ..result import Result
from ..scenario import Scenario
from ..summary import summarize

__all__ = [
    "LIMITS",
    "Limits",
    "Stop",
    "handle_run",
    "handle_sweep",
    "handle_validate",
    "handle_vectors",
    "run_terms",
]

Reply = tuple[int, dict[str, Any]]


@dataclass(frozen=True)
class Limits:
    """What one request may ask for.

    Attributes
    ----------
    body_bytes : int
        Size of a request body.
    particles : int
        Particles of a scenario.
    steps : int
        Steps of a run: ``max_steps``, or ``t_end / dt``.
    points : int
        Recorded values sent back: recorded times × particles.
    runs : int
        Runs of a sweep.
    terms : float
        The work a request may ask for: the force terms its runs sum (steps ×
        force evaluations a step × each force's terms an evaluation,
        :meth:`vecmech.forces.Force.terms`: a particle each for a field, every
        pair for direct gravity), a particle a step more for walls and
        collisions. The counts above bound what is sent back; this bounds the
        computing (2,000 bodies under direct gravity for 1,000 steps pass it).
    seconds : float
        Wall-clock time a run request may take; past it the run stops, and the
        answer says so (status ``interrupted``), as when its page goes away.
    """

    body_bytes: int = 256 * 1024
    particles: int = 2000
    steps: int = 200_000
    points: int = 200_000
    runs: int = 400
    terms: float = 2.5e9
    seconds: float = 30.0


LIMITS = Limits()


def _error(status: int, field: str, message: str) -> Reply:
    return status, {"error": {"field": field, "message": message}}


def _scenario(body: Any) -> Scenario:
    """The scenario of a request body ``{"scenario": "<TOML text>"}``."""
    if not isinstance(body, dict) or not isinstance(body.get("scenario"), str):
        raise ValidationError("scenario", 'the body must be {"scenario": "<TOML text>"}')
    return Scenario.from_string(body["scenario"], "scenario")


def _steps(problem: Problem) -> float:
    """The steps a run may take: ``max_steps``, or ``t_end / dt``."""
    if math.isfinite(problem.max_steps):
        return float(problem.max_steps)
    return problem.t_end / problem.dt if math.isfinite(problem.t_end) else math.inf


def run_terms(problem: Problem) -> float:
    """About how many force terms a run of ``problem`` sums (see :attr:`Limits.terms`)."""
    n = problem.system.n
    forces = problem.forces.forces
    evaluations = problem.integrator.evaluations(any(f.velocity_dependent for f in forces))
    contacts = n if problem.boundary is not None or problem.collisions is not None else 0
    return _steps(problem) * (evaluations * sum(f.terms(n) for f in forces) + contacts)


def _check_size(
    problem: Problem, limits: Limits, trajectory: bool = True, runs: int = 1
) -> Reply | None:
    """A 413 naming the limit a scenario's ``runs`` would pass (the recorded
    values only when its ``trajectory`` is sent back), or None."""
    n = problem.system.n
    if n > limits.particles:
        return _error(413, "limits.particles", f"{n} particles; at most {limits.particles}")
    steps = _steps(problem)
    if steps > limits.steps:
        return _error(413, "limits.steps", f"about {steps:.4g} steps; at most {limits.steps}")
    terms = runs * run_terms(problem)
    if terms > limits.terms:
        return _error(
            413,
            "limits.terms",
            f"about {terms:.3g} force terms (steps × evaluations × particles, or pairs for "
            f"a force between them); at most {limits.terms:.3g}: fewer bodies or steps",
        )
    points = _recorded_points(problem)
    if trajectory and points > limits.points:
        return _error(
            413,
            "limits.points",
            f"about {points:.4g} recorded values (times × particles); at most "
            f'{limits.points}: record every more steps, or record = "ends"',
        )
    return None


class Stop:
    """Whether a request's run should stop, polled by the run (see
    :func:`vecmech.engine.execute`): its wall-clock limit of ``seconds`` has
    passed, or its client went away (:meth:`client_gone`). ``reason`` says which."""

    def __init__(self, seconds: float) -> None:
        self.seconds, self.reason = seconds, ""
        self._deadline = time.monotonic() + seconds
        self._gone = threading.Event()

    def client_gone(self) -> None:
        """The client closed its connection: nobody waits for the answer."""
        self._gone.set()

    def __call__(self) -> bool:
        if self._gone.is_set():
            self.reason = "the page that asked for it went away"
        elif time.monotonic() > self._deadline:
            self.reason = f"the limit of {self.seconds:g} s a request (limits.seconds)"
        return bool(self.reason)


#: The trajectory's arrays, each of which a run request may ask for alone.
TRAJECTORY_FIELDS = (
    "t",
    "x",
    "v",
    "kinetic",
    "potential",
    "work",
    "boundary_work",
    "momentum",
    "tension",
    "forces",
)
#: The recorded points times particles past which a run's free-body forces
#: (``"forces"``) are not sent (each is made again from the state).
MAX_FORCE_POINTS = 20_000


def _fields(body: dict[str, Any]) -> tuple[str, ...]:
    """The trajectory arrays a run request asks for (``"fields": [...]``; all of
    them but ``forces``, made again from each state, when it does not say)."""
    asked = body.get("fields")
    if asked is None:
        return tuple(f for f in TRAJECTORY_FIELDS if f != "forces")
    if not isinstance(asked, list) or not all(isinstance(f, str) for f in asked):
        raise ValidationError("fields", "must be a list of the trajectory's array names")
    for f in asked:
        if f not in TRAJECTORY_FIELDS:
            raise ValidationError(
                "fields", f"unknown trajectory field {f!r}; one of {', '.join(TRAJECTORY_FIELDS)}"
            )
    return tuple(asked)


def _trajectory(result: Result, fields: tuple[str, ...] = TRAJECTORY_FIELDS) -> dict[str, Any]:
    """The recorded trajectory: the particles' names and the ``fields`` (arrays) of
    ``t (k,)``, ``x, v (k, n, d)``, the energies ``(k,)``, each force's work
    ``(k,)`` and the walls', the total momentum ``(k, d)``, each rod's tension
    ``(k, c)``, the free-body forces by name ``(k, n, d)`` each (``forces``, for
    runs of at most :data:`MAX_FORCE_POINTS` points times particles). (Writing floats as
    JSON text costs about a microsecond each: a page asks for what it draws.)"""
    attribute = {"boundary_work": "boundary_history"}
    out: dict[str, Any] = {"names": list(result.names)}
    for f in fields:
        if f == "work":
            work = result.work_history
            out[f] = {k: work[:, j] for j, k in enumerate(result.work_names)}
        elif f == "momentum":
            out[f] = result.momentum()
        elif f == "tension":
            out[f] = result.tension if result.constraint_names else np.zeros((len(result.t), 0))
        elif f == "forces":
            out[f] = _forces(result)
        else:
            out[f] = np.asarray(getattr(result, attribute.get(f, f)), dtype=float)
    return out


def _forces(result: Result) -> dict[str, Any]:
    """The free-body forces by name, ``(k, n, d)`` each (see :meth:`Result.forces`)."""
    _check_force_points(result.x.shape[0] * result.x.shape[1], "has")
    from ..engine.free_body import force_history

    return force_history(result)


def _check_force_points(points: float, verb: str) -> None:
    """Refuse ``forces`` for a run of ``points`` recorded points times particles
    past :data:`MAX_FORCE_POINTS` (``verb``: what the message says the run does)."""
    if points > MAX_FORCE_POINTS:
        raise ValidationError(
            "fields", f"`forces` is sent for at most {MAX_FORCE_POINTS:,} recorded points "
            f"times particles, this run {verb} {points:,.0f}: record fewer (record_every)"
        )  # fmt: skip


def _recorded_points(problem: Problem) -> float:
    """At most how many points times particles a run of ``problem`` records."""
    rows = _steps(problem) / problem.record_every + 2 if problem.record == "steps" else 2
    return rows * problem.system.n


#: The points and the recorded times at most at which a run's pair laws' field is
#: sent, and the pair terms (points x particles x times) its computing may take.
MAX_FIELD_POINTS = 2000
MAX_FIELD_RECORDS = 200
MAX_FIELD_TERMS = 10_000_000


def _field_points(body: dict[str, Any], problem: Problem) -> tuple[np.ndarray, int] | None:
    """The points ``(p, d)`` and the number of recorded times of ``"field":
    {"points": [[x, y], ...], "records": r}`` (r 40 when not given), or None."""
    asked = body.get("field")
    if asked is None:
        return None
    if not isinstance(asked, dict) or set(asked) - {"points", "records"}:
        raise ValidationError("field", 'must be {"points": [[x, y], ...], "records": r}')
    d = problem.system.d
    try:
        points = np.array(asked.get("points"), dtype=float)
    except (TypeError, ValueError):
        points = np.zeros((0, 0))
    if points.ndim != 2 or points.shape[1] != d or not 1 <= len(points) <= MAX_FIELD_POINTS:
        raise ValidationError(
            "field.points", f"must be 1 to {MAX_FIELD_POINTS} points of {d} numbers each"
        )
    if not np.all(np.isfinite(points)):
        raise ValidationError("field.points", "must be finite numbers")
    records = asked.get("records", 40)
    if isinstance(records, bool) or not isinstance(records, int):
        raise ValidationError("field.records", "must be a whole number")
    if not 1 <= records <= MAX_FIELD_RECORDS:
        raise ValidationError("field.records", f"must be 1 to {MAX_FIELD_RECORDS}")
    terms = len(points) * problem.system.n * records
    if terms > MAX_FIELD_TERMS:
        raise ValidationError(
            "field", f"points x particles x records is {terms:,}, more than the "
            f"{MAX_FIELD_TERMS:,} a request may ask for: ask for fewer points or records"
        )  # fmt: skip
    return points, records


def _field(problem: Problem, result: Result, points: np.ndarray, records: int) -> dict[str, Any]:
    """Each pair law's field at ``points`` (:meth:`InverseSquare.field`) at
    ``records`` recorded times spread over the run: ``{"index": (r,), "values":
    {name: (r, p, d)}}``, ``index`` the recorded rows."""
    from ..forces.pairs import InverseSquare

    k = len(result.t)
    rows = np.unique(np.linspace(0, k - 1, min(records, k)).round().astype(int))
    laws = [(n, f) for n, f in zip(problem.forces.names, problem.forces.forces, strict=True)
            if isinstance(f, InverseSquare)]  # fmt: skip
    m = problem.system.m
    values = {n: np.array([f.field(result.x[r], m, points) for r in rows]) for n, f in laws}
    return {"index": np.asarray(rows, dtype=float), "values": values}


def handle_validate(body: Any, limits: Limits = LIMITS) -> Reply:
    """``POST /api/validate``: 200 ``{"ok": true, "particles": n, "dimensions": d}``,
    or 422 with the field-named error."""
    try:
        problem = _scenario(body).build().problem
        refused = _check_size(problem, limits)
    except ValidationError as exc:
        return _error(422, exc.field, exc.reason)
    if refused is not None:
        return refused
    system = problem.system
    return 200, {"ok": True, "particles": system.n, "dimensions": system.d}


def handle_run(
    body: Any, limits: Limits = LIMITS, engine: Engine = "auto", stop: Stop | None = None
) -> Reply:
    """``POST /api/run``: 200 ``{"summary": {...}, "trajectory": {...}}`` (the
    summary is ``vecmech run``'s ``summary.json``; the trajectory holds the arrays
    of :data:`TRAJECTORY_FIELDS` that ``"fields"`` names, all without it); 422 for a
    bad scenario or an unknown field; a run
    that fails answers 200 with its summary (status ``failed``) and what was
    recorded before the failure. ``engine``: where it runs (see
    :func:`vecmech.engine.execute`); ``stop``: polled by the run, which ends
    (status ``interrupted``, its message saying why) when it says so; by
    default, at :attr:`Limits.seconds`."""
    stop = stop or Stop(limits.seconds)
    try:
        setup = _scenario(body).build()  # (built once: checked, then run)
        fields = _fields(body)
        field_points = _field_points(body, setup.problem)
        if "forces" in fields:  # (refused before it runs where the bound says so)
            _check_force_points(_recorded_points(setup.problem), "would record about")
        refused = _check_size(setup.problem, limits)
        if refused is not None:
            return refused
        try:
            result = execute(
                setup.problem, engine, stop_requested=stop, step_hook=lambda _run: stop()
            )
        except SimulationError as err:
            if not isinstance(err.result, Result):
                raise
            result = err.result
    except ValidationError as exc:
        return _error(422, exc.field, exc.reason)
    if result.status == "interrupted" and stop.reason:
        result.message = f"stopped at {stop.reason}: {result.message}"
    try:
        trajectory = _trajectory(result, fields)
    except ValidationError as exc:
        return _error(422, exc.field, exc.reason)
    if field_points is not None:
        trajectory["field"] = _field(setup.problem, result, *field_points)
    return 200, {"summary": summarize(result), "trajectory": trajectory}


def handle_sweep(
    body: Any, limits: Limits = LIMITS, engine: Engine = "auto", stop: Stop | None = None
) -> Reply:
    """``POST /api/sweep``: ``{"scenario": TOML, "parameters": {path: spec}}``
    (the command line's ``--param path=spec``) and optionally ``"maximize"`` or
    ``"minimize"``: a metric, refined past the grid as ``vecmech sweep`` does;
    run in this process (a batch on the numpy driver with ``engine="numpy"``).
    200 ``{"columns": [...], "rows": [[...], ...], "optimum": {...} or null}``,
    one row per run. ``stop`` (by default at :attr:`Limits.seconds`) ends it: 503
    naming ``limits.seconds``, or the page that went away."""
    from ..experiments.runs import Stopped
    from ..sweep import parse_spec, sweep

    stop = stop or Stop(limits.seconds)
    try:
        scenario = _scenario(body)
        params = body.get("parameters")
        if not isinstance(params, dict) or not params:
            raise ValidationError("parameters", "must map scenario paths to value specs")
        runs = 1
        for path, spec in params.items():
            if not isinstance(spec, str):
                raise ValidationError(f"parameters.{path}", "must be a spec string, like 5:85:81")
            runs *= len(parse_spec(spec))
        if runs > limits.runs:
            return _error(413, "limits.runs", f"{runs} runs; at most {limits.runs}")
        # (the sweep builds its own runs; this build is the limits' check only)
        refused = _check_size(scenario.build().problem, limits, trajectory=False, runs=runs)
        if refused is not None:
            return refused
        goal = {k: body[k] for k in ("maximize", "minimize") if body.get(k) is not None}
        for k, metric in goal.items():
            if not isinstance(metric, str):
                raise ValidationError(k, "must be the name of a metric, like range")
        df = sweep(
            scenario, params, client="serial", engine="numpy" if engine == "numpy" else "auto",
            stop=stop, **goal,
        )  # fmt: skip
    except ValidationError as exc:
        return _error(422, exc.field, exc.reason)
    except Stopped:
        return _error(503, "limits.seconds", f"the sweep stopped at {stop.reason}")
    columns = [str(c) for c in df.columns]
    rows = [[_cell(v) for v in row] for row in df.itertuples(index=False)]
    return 200, {"columns": columns, "rows": rows, "optimum": _plain(df.attrs.get("optimum"))}


def _plain(v: Any) -> Any:
    """Nested dicts and lists of numbers as JSON (non-finite numbers as null)."""
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return _cell(v)


#: The most force vectors a vectors request may hold.
MAX_VECTORS = 16


def _plane_vectors(body: dict[str, Any], key: str, count: int | None = None) -> np.ndarray:
    """``body[key]``: one 2-D vector (``count`` None) or a list of them, finite."""
    a = np.asarray(body.get(key), dtype=float) if body.get(key) is not None else None
    want = (2,) if count is None else (len(a) if a is not None and a.ndim == 2 else -1, 2)
    if a is None or a.shape != want or not np.isfinite(a).all():
        shape = "[x, y]" if count is None else "a list of [x, y]"
        raise ValidationError(key, f"must be {shape} of finite numbers")
    return a


def handle_vectors(body: Any, limits: Limits = LIMITS) -> Reply:
    """``POST /api/vectors``: the chapter's vector operations on plane vectors,
    ``{"forces": [[Fx, Fy], ...], "displacement": [dx, dy], "r": [rx, ry]}``:
    the net force (superposition), each force's and the net force's work along
    the displacement, the net force's component and projection on it, and the
    torque ``r × F`` of each force and of the net force about the origin, by
    :mod:`vecmech.vectors`."""
    try:
        if not isinstance(body, dict):
            raise ValidationError("", "the body must be a JSON object")
        try:
            forces = _plane_vectors(body, "forces", count=1)
            d = _plane_vectors(body, "displacement")
            r = _plane_vectors(body, "r")
        except (TypeError, ValueError) as exc:
            if isinstance(exc, ValidationError):
                raise
            raise ValidationError("", "vectors must be lists of numbers") from None
        if not 1 <= len(forces) <= MAX_VECTORS:
            raise ValidationError("forces", f"must hold 1 to {MAX_VECTORS} vectors")
        with np.errstate(all="ignore"):
            answer = _vector_answer(forces, d, r)
        numbers = [v for v in answer.values() if v is not None]
        if not np.isfinite(np.hstack([np.ravel(np.asarray(v, float)) for v in numbers])).all():
            raise ValidationError(
                "", "the vectors are too large: their products pass float64's range (1.8e308)"
            )
        return 200, answer
    except ValidationError as exc:
        return _error(422, exc.field, exc.reason)


def _vector_answer(forces: np.ndarray, d: np.ndarray, r: np.ndarray) -> dict[str, Any]:
    """:func:`handle_vectors`'s numbers for ``forces (k, 2)``, ``d`` and ``r (2,)``."""
    from .. import vectors as vec

    net = vec.net_force(forces)
    moved = bool(np.any(d != 0))
    try:
        along = (float(vec.component(net, d)), vec.projection(net, d)) if moved else None
    except ValueError:  # a displacement too small for its length to be a float
        raise ValidationError("displacement", "is too small to have a direction") from None
    return {
        "net": net,
        "magnitude": float(vec.magnitude(net)),
        "work": vec.work(forces, d),
        "net_work": float(vec.work(net, d)),
        "component": None if along is None else along[0],
        "projection": None if along is None else along[1],
        "torque": vec.torque(np.broadcast_to(r, forces.shape), forces),
        "net_torque": float(vec.torque(r, net)),
    }


def _cell(v: Any) -> Any:
    """A data frame cell as JSON (non-finite numbers as null)."""
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(v) else None
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v if isinstance(v, (str, int, bool)) or v is None else str(v)


def limits_dict(limits: Limits = LIMITS) -> dict[str, float]:
    """The limits as JSON (``GET /api/limits``)."""
    return asdict(limits)

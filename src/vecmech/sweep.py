"""Parameter sweeps and optimisation over scenarios, local or on a Dask cluster.

A sweep sets numbers inside a scenario (addressed by paths such as
``particles.ball.angle``, ``forces.wind.force[0]``, ``boundary.restitution``,
``simulation.dt``) over a grid (or zipped lists), runs every point and returns one
row per run: the parameters, then the metrics.

Metrics (all SI):

``status``, ``error``
    ``completed``/``terminated``/``failed`` and, for a failed run, its message.
``t_final``
    Simulated time at the end (s).
``range``
    Horizontal distance of the first particle, ``x_end - x_start`` (m).
``flight_time``
    Time of the first particle's first event (s); NaN without one.
``apex_height``
    Largest recorded height of the first particle (y in 2-D and 3-D, x in 1-D) (m).
``final_energy``, ``energy_change``, ``energy_error``
    Total energy at the end (J); its change over the run (J: what drag, damping
    and walls took, plus the integrator's error); and the integrator's own
    error at the end, ``|ΔKE − Σ work − boundary work|`` over the energy scale
    ``max(|E0|, largest recorded kinetic energy)`` (dimensionless).
``work:<force>``, ``event_t:<event>``, ``event_x:<event>``
    Work of each force (J); time (s) and first coordinate (m) of the first
    particle's first crossing of each event.

Users add their own with ``metrics={"name": fn}``, ``fn(result) -> float``.

Execution: a sweep of one particle under fields, varying only that particle, is
turned into one system of many independent particles and run in the compiled
fan loop (one batch, not thousands of tasks). Everything else runs as chunks of
runs on Dask: an embedded ``LocalCluster`` by default, or any ``Client``.
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import itertools
import json
import math
import os
import re
import shutil
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .engine import Problem
from .errors import SimulationError, ValidationError
from .result import Result, energy_scale, relative_error
from .scenario import Scenario

__all__ = ["METRICS", "parse_spec", "sweep"]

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
_PARTICLE_KEYS = {"mass", "position", "velocity", "speed", "angle"}
_ARRAYS = ("particles", "launches", "forces", "events")
_TOKEN = re.compile(r"^([A-Za-z_][\w-]*|\d+)((?:\[\d+\])*)$")


# -- parameters ---------------------------------------------------------------------------
def parse_spec(spec: str) -> list[Any]:
    """``start:stop:count`` (inclusive; units allowed, ``5deg:85deg:81``) or a comma list.

    Values with units come back as quantity strings for the scenario to convert.
    """
    text = spec.strip()
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise ValidationError("--param", f"a range is start:stop:count, got {spec!r}")
        try:
            count = int(parts[2])
        except ValueError:
            raise ValidationError(
                "--param", f"count must be an integer, got {parts[2]!r}"
            ) from None
        if count < 1:
            raise ValidationError("--param", f"count must be at least 1, got {count}")
        (a, ua), (b, ub) = (_split_unit(p) for p in parts[:2])
        if ua != ub and ua and ub:
            from .units import _registry

            try:
                b = float(_registry().Quantity(b, ub).to(ua).magnitude)
            except Exception as exc:
                raise ValidationError("--param", f"{spec!r}: {exc}") from None
        unit = ua or ub
        vals = np.linspace(a, b, count)
        return [f"{float(v)!r} {unit}" if unit else float(v) for v in vals]
    out: list[Any] = []
    for piece in text.split(","):
        v, u = _split_unit(piece)
        out.append(f"{v!r} {u}" if u else v)
    if not out:
        raise ValidationError("--param", f"no values in {spec!r}")
    return out


def _split_unit(text: str) -> tuple[float, str]:
    m = re.match(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$", text)
    if not m:
        raise ValidationError("--param", f"cannot read a number from {text!r}")
    return float(m.group(1)), m.group(2)


def _locate(data: dict[str, Any], path: str) -> tuple[Any, Any]:
    """(container, key) of the number at ``path`` inside a scenario dict."""
    tokens = path.split(".")
    node: Any = data
    where = ""
    i = 0
    while i < len(tokens):
        m = _TOKEN.match(tokens[i])
        if not m:
            raise ValidationError(path, f"cannot read path component {tokens[i]!r}")
        key, idx = m.group(1), [int(j) for j in re.findall(r"\[(\d+)\]", m.group(2))]
        if isinstance(node, dict) and where == "" and key in _ARRAYS:
            items = node.get(key, [])
            if i + 1 >= len(tokens):
                raise ValidationError(path, f"name one of the {key} after {key!r}")
            sel = tokens[i + 1]
            names = [str(it.get("name", it.get("kind", ""))) for it in items]
            if sel.isdigit() and int(sel) < len(items):
                node = items[int(sel)]
            elif sel in names:
                node = items[names.index(sel)]
            else:
                close = difflib.get_close_matches(sel, names, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise ValidationError(path, f"no {key[:-1]} named {sel!r}{hint}")
            where = f"{key}.{sel}"
            i += 2
            continue
        if not isinstance(node, dict):
            raise ValidationError(path, f"{where or 'the scenario'} has no key {key!r}")
        if i == len(tokens) - 1:
            if not idx:
                return node, key
            if key not in node or not isinstance(node[key], list):
                raise ValidationError(path, f"{where or key} has no list {key!r}")
            lst = node[key]
            for j in idx[:-1]:
                lst = lst[j]
            if idx[-1] >= len(lst):
                raise ValidationError(path, f"index {idx[-1]} out of range for {key!r}")
            return lst, idx[-1]
        if key not in node:
            close = difflib.get_close_matches(key, list(node), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValidationError(path, f"{where or 'the scenario'} has no {key!r}{hint}")
        node = node[key]
        where = f"{where}.{key}" if where else key
        i += 1
    raise ValidationError(path, "the path names a table, not a number")


def _apply(base: dict[str, Any], paths: Sequence[str], values: Sequence[Any]) -> dict[str, Any]:
    data = copy.deepcopy(base)
    for path, val in zip(paths, values, strict=True):
        node, key = _locate(data, path)
        node[key] = val
    return data


# -- metrics ------------------------------------------------------------------------------
def _metrics(result: Result, extra: Mapping[str, Metric]) -> dict[str, Any]:
    up = 1 if result.d >= 2 else 0
    first = [e for e in result.events if e.particle == result.names[0]]
    row: dict[str, Any] = {
        "status": result.status,
        "error": "",
        "t_final": float(result.t[-1]),
        "range": float(result.x[-1, 0, 0] - result.x[0, 0, 0]),
        "flight_time": first[0].t if first else math.nan,
        "apex_height": float(result.x[:, 0, up].max()),
        "final_energy": float(result.total_energy[-1]),
        "energy_change": result.energy_change,
        "energy_error": relative_error(result.work_residual, result.energy_scale),
    }
    for name, w in result.work.items():
        row[f"work:{name}"] = w
    for e in first:
        row.setdefault(f"event_t:{e.name}", e.t)
        row.setdefault(f"event_x:{e.name}", e.position[0])
    for name, fn in extra.items():
        row[name] = float(fn(result))
    return row


def _run_one(data: dict[str, Any], extra: Mapping[str, Metric]) -> dict[str, Any]:
    try:
        result = Scenario.from_dict(data).run()
    except (ValidationError, SimulationError) as exc:
        return {"status": "failed", "error": str(exc)}
    return _metrics(result, extra)


def _run_chunk(
    base: dict[str, Any],
    paths: list[str],
    points: list[tuple[int, list[Any]]],
    extra: Mapping[str, Metric],
) -> list[dict[str, Any]]:
    """A chunk of runs on a worker: one row per ``(index, values)``."""
    rows = []
    for index, values in points:
        try:
            data = _apply(base, paths, values)
        except ValidationError as exc:
            rows.append({"run": index, "status": "failed", "error": str(exc)})
            continue
        rows.append({"run": index, **_run_one(data, extra)})
    return rows


# -- the compiled batch for the launch family ---------------------------------------------
def _batchable(base: dict[str, Any], paths: Sequence[str], first: Problem) -> bool:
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
    from .engine import choose_engine

    # (a terminal event of the one particle becomes a freezing event of each in the batch)
    return choose_engine(first, "compiled") == "compiled"


def _run_batch(
    base: dict[str, Any], paths: list[str], grid: list[list[Any]]
) -> list[dict[str, Any]]:
    """All runs as independent particles of one system: one compiled fan run."""
    data = copy.deepcopy(base)
    proto = data["particles"][0]
    name = str(proto.get("name", "p0"))
    parts = []
    for i, values in enumerate(grid):
        one = _apply(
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
    from .engine import execute

    setup = Scenario.from_dict(data).build()
    result = execute(setup.problem, engine="compiled")
    m = setup.system.m
    forces = setup.forces
    up = 1 if result.d >= 2 else 0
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
        row: dict[str, Any] = {
            "run": i,
            "status": status,
            "error": "",
            "t_final": float(t_final),
            "range": float(result.x[-1, i, 0] - result.x[0, i, 0]),
            "flight_time": e.t if e is not None else math.nan,
            "apex_height": float(result.x[:, i, up].max()),
            "final_energy": float(tot[-1]),
            "energy_change": float(tot[-1] - tot[0]),
            "energy_error": relative_error(residual, energy_scale(tot[0], float(ke.max()))),
        }
        for k, f in enumerate(forces):
            row[f"work:{f.name}"] = float(work[k])
        if e is not None:
            row[f"event_t:{e.name}"] = e.t
            row[f"event_x:{e.name}"] = e.position[0]
        rows.append(row)
    return rows


def _field_potential(forces: Sequence[Any], x: np.ndarray, m: float) -> np.ndarray:
    """Potential energy over time of one particle under field forces (uniform gravity)."""
    from .forces import UniformGravity

    out = np.zeros(x.shape[0])
    for f in forces:
        if isinstance(f, UniformGravity):  # (acting on every particle: batches name none)
            out += f.potential_history(x[:, None, :], np.array([m]), m * x)
    return out


# -- the sweep ----------------------------------------------------------------------------
def _grid(params: Mapping[str, Sequence[Any]], zipped: bool) -> list[list[Any]]:
    lists = [list(v) for v in params.values()]
    if zipped:
        if len({len(v) for v in lists}) > 1:
            raise ValidationError(
                "--zip",
                "zipped parameters need lists of equal length, got "
                + ", ".join(str(len(v)) for v in lists),
            )
        return [list(t) for t in zip(*lists, strict=True)]
    return [list(t) for t in itertools.product(*lists)]


def _base_dict(scenario: Scenario | str | Path | Mapping[str, Any]) -> dict[str, Any]:
    import tomllib

    if isinstance(scenario, Scenario):
        return copy.deepcopy(scenario.data)
    if isinstance(scenario, Mapping):
        return copy.deepcopy(dict(scenario))
    text = Path(scenario).read_text(encoding="utf-8")
    return tomllib.loads(text)


def _connect(client: Any, scheduler: str | None) -> tuple[Any, Any, bool]:
    """(client, cluster-to-close, whether we own the client) for the task mode."""
    from dask.distributed import Client, LocalCluster

    if client is not None:
        return client, None, False
    address = scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS")
    if address:
        return Client(address), None, True
    cluster = LocalCluster(
        n_workers=os.cpu_count() or 1, threads_per_worker=1, processes=True, dashboard_address=None
    )
    return Client(cluster), cluster, True


def sweep(
    scenario: Scenario | str | Path | Mapping[str, Any],
    params: Mapping[str, Sequence[Any] | str],
    *,
    metrics: Mapping[str, Metric] | None = None,
    client: Any = None,
    scheduler: str | None = None,
    zipped: bool = False,
    maximize: str | None = None,
    minimize: str | None = None,
    out: str | Path | None = None,
    chunk_size: int | None = None,
    batch: bool = True,
    progress: Callable[[int, int], None] | None = None,
    force: bool = False,
) -> Any:
    """Run a scenario over a grid of parameters; one row per run (a pandas DataFrame).

    Parameters
    ----------
    scenario : Scenario, path, or dict
        The base scenario (a ``Scenario`` keeps the dict it was read from).
    params : mapping of path to values
        Each value a list (numbers or quantity strings) or a SPEC string
        ``start:stop:count`` / comma list (see :func:`parse_spec`).
    metrics : mapping of name to callable, optional
        Extra metrics ``fn(result) -> float``, computed for every run.
    client : dask.distributed.Client, "serial", or None
        Where the runs go: ``None`` starts an embedded ``LocalCluster`` (or uses
        ``scheduler`` / ``DASK_SCHEDULER_ADDRESS``), ``"serial"`` runs them in this
        process.
    zipped : bool
        Pair the parameter lists instead of taking their grid.
    maximize, minimize : str, optional
        A metric to optimise: the best grid point is refined with a bounded scalar
        optimiser (one parameter) or Nelder-Mead (several), in this process. The
        optimum is in ``df.attrs["optimum"]`` (and ``sweep.json``).
    out : path, optional
        Directory for ``runs.parquet``, ``runs.csv``, ``sweep.json`` and
        ``sweep.png``; results are written in chunks as they complete, and a
        sweep restarted with the same ``out`` skips the runs already done. The
        directory records what it holds (``sweep-manifest.json``: the scenario's
        content hash, the parameters, the metrics, the version); only the
        identical sweep resumes there, anything else is a ``ValidationError``
        unless ``force``.
    chunk_size : int, optional
        Runs per task (default: about four tasks per worker, at least 1).
    batch : bool
        Allow turning a one-particle sweep under fields into one compiled batch.
    progress : callable, optional
        ``progress(done, total)`` as runs complete.
    force : bool
        Discard the results of another sweep in ``out`` and start afresh.

    The frame's ``attrs`` say ``mode`` (``batch``, ``serial`` or ``dask``),
    ``computed`` (runs done by this call) and ``skipped`` (runs reused from ``out``).
    """

    base = _base_dict(scenario)
    spec = {k: (parse_spec(v) if isinstance(v, str) else list(v)) for k, v in params.items()}
    if not spec:
        raise ValidationError("--param", "give at least one parameter to sweep")
    paths = list(spec)
    for p in paths:
        _locate(base, p)  # every path must exist before anything runs
    grid = _grid(spec, zipped)
    first = Scenario.from_dict(_apply(base, paths, grid[0])).build()  # the scenario must be valid
    extra = dict(metrics or {})
    target = maximize or minimize
    if maximize and minimize:
        raise ValidationError("--maximize", "give --maximize or --minimize, not both")
    outdir = Path(out) if out is not None else None
    done_rows: list[dict[str, Any]] = []
    if outdir is not None:
        manifest = _manifest(base, spec, zipped, extra, len(grid))
        done_rows = _claim(outdir, manifest, force)
    done_idx = {int(r["run"]) for r in done_rows}
    todo = [i for i in range(len(grid)) if i not in done_idx]
    started = time.perf_counter()
    mode = "serial" if client == "serial" else "dask"
    rows = list(done_rows)
    if todo and batch and not extra and _batchable(base, paths, first.problem):
        mode = "batch"
        new = _run_batch(base, paths, [grid[i] for i in todo])
        for r, i in zip(new, todo, strict=True):
            r["run"] = i
        _write_chunk(outdir, new)
        rows += new
        if progress:
            progress(len(grid), len(grid))
    elif todo and client == "serial":
        for i in todo:
            new = _run_chunk(base, paths, [(i, grid[i])], extra)
            _write_chunk(outdir, new)
            rows += new
            if progress:
                progress(len(rows), len(grid))
    elif todo:
        from dask.distributed import as_completed

        cl, cluster, own = _connect(client, scheduler)
        try:
            workers = max(len(cl.scheduler_info().get("workers", {})), 1)
            size = chunk_size or max(1, math.ceil(len(todo) / (4 * workers)))
            chunks = [todo[k : k + size] for k in range(0, len(todo), size)]
            base_f = base  # small: shipped with each task (a scattered copy can be reused across
            # sweeps by content key and released under a later one)
            futures = [
                cl.submit(_run_chunk, base_f, paths, [(i, grid[i]) for i in ch], extra, pure=False)
                for ch in chunks
            ]
            for fut in as_completed(futures):
                new = fut.result()
                _write_chunk(outdir, new)
                rows += new
                if progress:
                    progress(len(rows), len(grid))
        finally:
            if own:
                cl.close()
            if cluster is not None:
                cluster.close()
    elapsed = time.perf_counter() - started
    df = _frame(rows, paths, grid)
    df.attrs["mode"] = mode
    df.attrs["elapsed_s"] = elapsed
    df.attrs["skipped"] = len(done_idx)
    df.attrs["computed"] = len(todo)
    optimum = None
    if target is not None:
        if target not in df.columns:
            close = difflib.get_close_matches(target, list(df.columns), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValidationError(
                "--maximize" if maximize else "--minimize", f"no metric named {target!r}{hint}"
            )
        optimum = _optimise(
            base, paths, spec, df, target, sign=-1.0 if maximize else 1.0, extra=extra
        )
        df.attrs["optimum"] = optimum
    if outdir is not None:
        _finish(outdir, df, paths, spec, optimum, mode, elapsed, zipped, target, len(done_idx))
    return df


def _frame(rows: list[dict[str, Any]], paths: list[str], grid: list[list[Any]]) -> Any:
    import pandas as pd

    rows = sorted(rows, key=lambda r: int(r["run"]))
    out = []
    for r in rows:
        vals = grid[int(r["run"])]
        out.append(
            {
                "run": int(r["run"]),
                **{p: _si(p, v) for p, v in zip(paths, vals, strict=True)},
                **{k: v for k, v in r.items() if k != "run"},
            }
        )
    df = pd.DataFrame(out)
    return df


def _si(path: str, value: Any) -> float:
    """A parameter value in SI (angles in degrees are kept in degrees for reading)."""
    if isinstance(value, str):
        v, unit = _split_unit(value)
        if unit in ("deg", "degree", "degrees"):
            return v
        from .units import _registry

        return float(_registry().Quantity(value).to_base_units().magnitude)
    return float(value)


def _value(template: Any, x: float) -> Any:
    if isinstance(template, str):
        _, unit = _split_unit(template)
        return f"{x!r} {unit}" if unit else x
    return x


def _optimise(
    base: dict[str, Any],
    paths: list[str],
    spec: Mapping[str, list[Any]],
    df: Any,
    target: str,
    sign: float,
    extra: Mapping[str, Metric],
) -> dict[str, Any]:
    """Refine the best grid point of ``target`` (sign -1 maximises)."""
    from scipy.optimize import minimize, minimize_scalar

    ok = df[df["status"] != "failed"]
    if ok.empty:
        raise SimulationError("every run of the sweep failed; nothing to optimise", t=0.0, step=0)
    best = ok.loc[(sign * ok[target]).idxmin()]
    templates = [spec[p][0] for p in paths]
    evals = 0

    def f(xs: Sequence[float]) -> float:
        nonlocal evals
        evals += 1
        vals = [_value(tp, float(x)) for tp, x in zip(templates, xs, strict=True)]
        row = _run_one(_apply(base, paths, vals), extra)
        v = row.get(target, math.nan)
        return sign * float(v) if row.get("status") != "failed" and np.isfinite(v) else math.inf

    axes = [np.unique(np.asarray(df[p], dtype=float)) for p in paths]
    x0 = [float(best[p]) for p in paths]
    if len(paths) == 1:
        ax = axes[0]
        k = int(np.searchsorted(ax, x0[0]))
        lo = ax[max(k - 1, 0)]
        hi = ax[min(k + 1, len(ax) - 1)]
        if lo == hi:
            xs, val = x0, sign * float(best[target])
        else:
            res = minimize_scalar(
                lambda x: f([x]),
                bounds=(lo, hi),
                method="bounded",
                options={"xatol": 1e-10 * max(1.0, abs(x0[0]))},
            )
            xs, val = [float(res.x)], float(res.fun)
        method = "bounded scalar (Brent)"
    else:
        steps = [
            float(np.min(np.diff(a))) if len(a) > 1 else 0.1 * max(1.0, abs(x))
            for a, x in zip(axes, x0, strict=True)
        ]
        # Nelder-Mead inside the swept box: the grid says where the answer is sought.
        bounds = [(float(a.min()), float(a.max())) for a in axes]
        simplex = [list(x0)]
        for i, (x, st, (lo, hi)) in enumerate(zip(x0, steps, bounds, strict=True)):
            vertex = list(x0)
            vertex[i] = x + st if x + st <= hi else max(x - st, lo)  # step inwards
            simplex.append(vertex)
        res = minimize(
            f,
            x0,
            method="Nelder-Mead",
            bounds=bounds,
            options={"initial_simplex": simplex, "xatol": 1e-8, "fatol": 1e-12, "maxiter": 200},
        )
        xs, val = [float(v) for v in res.x], float(res.fun)
        method = "Nelder-Mead"
    return {
        "metric": target,
        "goal": "maximize" if sign < 0 else "minimize",
        "params": dict(zip(paths, xs, strict=True)),
        "value": sign * val,
        "grid_best": {p: float(best[p]) for p in paths},
        "grid_best_value": float(best[target]),
        "evaluations": evals,
        "method": method,
    }


# -- output -------------------------------------------------------------------------------
_MANIFEST = "sweep-manifest.json"
_OUTPUTS = ("runs.parquet", "runs.csv", "sweep.json", "sweep.png", _MANIFEST)


def _manifest(
    base: Mapping[str, Any],
    spec: Mapping[str, list[Any]],
    zipped: bool,
    extra: Mapping[str, Metric],
    runs: int,
) -> dict[str, Any]:
    """What a sweep directory holds: enough to tell one sweep from any other."""
    from . import __version__

    canonical = json.dumps(base, sort_keys=True, default=str).encode()
    return {
        "vecmech": __version__,
        "scenario_sha256": hashlib.sha256(canonical).hexdigest(),
        "params": {p: [str(v) for v in vals] for p, vals in spec.items()},
        "zipped": zipped,
        "metrics": sorted(extra),
        "runs": runs,
    }


def _claim(outdir: Path, manifest: dict[str, Any], force: bool) -> list[dict[str, Any]]:
    """Take ``outdir`` for this sweep; return the rows of an identical earlier one.

    A directory holding another sweep (or anything else) is refused unless
    ``force``, which removes what a sweep writes there and starts afresh.
    """
    path = outdir / _MANIFEST
    if force and outdir.is_dir():
        shutil.rmtree(outdir / "chunks", ignore_errors=True)
        for name in _OUTPUTS:
            (outdir / name).unlink(missing_ok=True)
    if outdir.exists() and not outdir.is_dir():
        raise ValidationError("--out", f"{str(outdir)!r} exists and is not a directory")
    if path.exists():
        try:
            held = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            held = {}
        differs = [k for k in manifest if held.get(k) != manifest[k]]
        if differs:
            what = {"scenario_sha256": "the scenario"}.get(differs[0], differs[0])
            raise ValidationError(
                "--out",
                f"{str(outdir)!r} holds a different sweep ({what} differs); pass --force "
                "to start afresh there, or choose another --out",
            )
        return _read_chunks(outdir)
    if not force and outdir.is_dir() and any(outdir.iterdir()):
        raise ValidationError(
            "--out",
            f"{str(outdir)!r} is not empty and holds no sweep of this kind; pass --force to "
            "start afresh there, or choose another --out",
        )
    outdir.mkdir(parents=True, exist_ok=True)
    tmp = outdir / f".{_MANIFEST}.tmp"
    tmp.write_text(json.dumps(manifest, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, path)
    return []


def _write_chunk(outdir: Path | None, rows: list[dict[str, Any]]) -> None:
    if outdir is None or not rows:
        return
    chunks = outdir / "chunks"
    chunks.mkdir(exist_ok=True)
    idx = sorted(int(r["run"]) for r in rows)
    name = f"runs-{idx[0]:09d}-{idx[-1]:09d}-{len(idx)}.json"
    tmp = chunks / f".{name}.tmp"
    tmp.write_text(json.dumps(rows, default=float))
    os.replace(tmp, chunks / name)


def _read_chunks(outdir: Path) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    for p in sorted((outdir / "chunks").glob("runs-*.json")):
        try:
            rows += json.loads(p.read_text())
        except (OSError, ValueError):
            continue  # a chunk cut short by a kill: those runs are done again
    seen: set[int] = set()
    out = []
    for r in rows:
        if int(r["run"]) not in seen:
            seen.add(int(r["run"]))
            out.append(r)
    return out


def _finish(
    outdir: Path,
    df: Any,
    paths: list[str],
    spec: Mapping[str, list[Any]],
    optimum: dict[str, Any] | None,
    mode: str,
    elapsed: float,
    zipped: bool,
    target: str | None,
    skipped: int = 0,
) -> None:
    try:
        df.to_parquet(outdir / "runs.parquet", index=False)
    except ImportError:
        pass  # pyarrow missing: CSV only
    df.to_csv(outdir / "runs.csv", index=False)
    meta = {
        "params": {p: [str(v) for v in spec[p]] for p in paths},
        "zipped": zipped,
        "runs": len(df),
        "failed": int((df["status"] == "failed").sum()),
        "mode": mode,
        "elapsed_s": elapsed,
        "skipped_already_done": skipped,
        "optimum": optimum,
    }
    (outdir / ".sweep.json.tmp").write_text(json.dumps(meta, indent=2, default=float) + "\n")
    os.replace(outdir / ".sweep.json.tmp", outdir / "sweep.json")
    _figure(outdir, df, paths, target or "range", optimum)


_UNITS = {
    "mass": "kg", "position": "m", "velocity": "m/s", "speed": "m/s", "angle": "deg",
    "dt": "s", "t_end": "s", "timeout": "s", "g": "m/s²", "force": "N", "b": "kg/s",
    "c": "kg/m", "k": "N/m", "damping": "kg/s", "rest_length": "m", "softening": "m",
    "G": "m³/(kg·s²)", "value": "m", "wind": "m/s", "anchor": "m", "min": "m", "max": "m",
    "t_final": "s", "range": "m", "flight_time": "s", "apex_height": "m", "final_energy": "J",
    "energy_change": "J", "work": "J", "event_t": "s", "event_x": "m",
}  # fmt: skip


def _label(name: str) -> str:
    """An axis label with the SI unit of a swept path or a metric (as the rows hold it)."""
    key = re.sub(r"\[\d+\]$", "", name.split(".")[-1]).split(":")[0]
    unit = _UNITS.get(key)
    return f"{name} ({unit})" if unit else name


def _norm(values: np.ndarray) -> Any:
    """A log colour scale for values spanning more than two decades, else linear."""
    from matplotlib.colors import LogNorm, SymLogNorm

    v = values[np.isfinite(values)]
    if v.size == 0 or np.all(v == 0):
        return None
    mag = np.abs(v[v != 0])
    if mag.max() / mag.min() <= 100:
        return None
    if np.all(v > 0):
        return LogNorm(vmin=float(v.min()), vmax=float(v.max()))
    return SymLogNorm(linthresh=float(mag.min()), vmin=float(v.min()), vmax=float(v.max()))


def _figure(
    outdir: Path, df: Any, paths: list[str], metric: str, optimum: dict[str, Any] | None
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if metric not in df.columns:
        return
    fig, ax = plt.subplots(figsize=(7, 4.8), layout="constrained")
    if len(paths) == 1:
        d = df.sort_values(paths[0])
        ax.plot(d[paths[0]], d[metric], "o-", ms=3, lw=1.5, label=metric)
        if optimum:
            ax.axvline(
                optimum["params"][paths[0]],
                color="tab:red",
                ls="--",
                label=f"optimum {optimum['params'][paths[0]]:.6g}",
            )
        vals = np.asarray(d[metric], float)
        if _norm(vals) is not None:
            ax.set_yscale("log" if np.all(vals[np.isfinite(vals)] > 0) else "symlog")
        ax.set_xlabel(_label(paths[0]))
        ax.set_ylabel(_label(metric))
        ax.legend(fontsize=8)
    else:
        piv = df.pivot_table(index=paths[1], columns=paths[0], values=metric)
        grid = piv.to_numpy(float)
        im = ax.pcolormesh(
            piv.columns.to_numpy(float),
            piv.index.to_numpy(float),
            grid,
            shading="auto",
            norm=_norm(grid.ravel()),
        )
        fig.colorbar(im, ax=ax, label=_label(metric))
        ax.set_xlabel(_label(paths[0]))
        ax.set_ylabel(_label(paths[1]))
        if optimum:
            ax.plot(optimum["params"][paths[0]], optimum["params"][paths[1]], "r*", ms=12)
    ax.set_title(f"{metric} over the sweep")
    fig.savefig(outdir / "sweep.png", dpi=100)
    plt.close(fig)

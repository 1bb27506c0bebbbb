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

import difflib
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from ..errors import ValidationError
from ..scenario import Scenario
from .grid import apply_values, base_dict, locate, make_grid, parse_spec
from .optimise import optimise_metric
from .runs import Metric, Metrics, batchable, run_batch, run_chunk, stopping, user_metrics
from .store import claim, finish, frame, make_manifest, previous_mode, write_chunk


def _connect(client: Any, scheduler: str | None) -> tuple[Any, Any, bool]:
    """(client, cluster-to-close, whether we own the client) for the task mode."""
    from dask.distributed import Client, LocalCluster

    if client is not None:
        return client, None, False
    address = scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS")
    if address:
        return Client(address), None, True
    # (``dashboard_address=None`` would mean dask's default port, 8787, which a second
    # cluster on the machine finds taken; ":0" is any free port)
    cluster = LocalCluster(
        n_workers=os.cpu_count() or 1, threads_per_worker=1, processes=True, dashboard_address=":0"
    )
    return Client(cluster), cluster, True


#: What a new local Dask cluster costs before it pays (s): its processes, vecmech
#: imported in each, the results sent back. Measured on a 2-core machine, 12 runs
#: of the damped spring: 5.9-6.1 s on a new cluster against 6.4-9.1 s in this
#: process, about 2 s of overhead beside half the serial time.
CLUSTER_START_S = 2.0


@dataclass
class _Job:
    """What the runs of a sweep share, and the rows they have made so far."""

    base: dict[str, Any]
    paths: list[str]
    grid: list[Any]
    extra: dict[str, Metric]
    outdir: Path | None
    rows: list[dict[str, Any]]
    progress: Callable[[int, int], None] | None
    done: set[int] = field(default_factory=set)

    def keep(self, new: list[dict[str, Any]]) -> None:
        """Write finished rows, keep them, and say how far the sweep is."""
        write_chunk(self.outdir, new)
        self.rows += new
        self.done.update(int(r["run"]) for r in new)
        if self.progress:
            self.progress(len(self.rows), len(self.grid))


def _serially(job: _Job, todo: Sequence[int]) -> None:
    """The runs ``todo`` one after another in this process."""
    for i in todo:
        job.keep(run_chunk(job.base, job.paths, [(i, job.grid[i])], job.extra))


def _small_for_a_cluster(job: _Job, todo: list[int], client: Any, scheduler: str | None) -> bool:
    """Whether a sweep that would start its own cluster is better run here: its
    first run is run here and timed, and the rest would take less time here than
    on a cluster of one worker a core (:data:`CLUSTER_START_S` more, shared out)."""
    if client is not None or scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS"):
        return False
    started = time.perf_counter()
    _serially(job, todo[:1])
    rest = (time.perf_counter() - started) * (len(todo) - 1)
    workers = os.cpu_count() or 1
    return workers < 2 or rest < CLUSTER_START_S * workers / (workers - 1)


def _on_dask(
    job: _Job, todo: list[int], client: Any, scheduler: str | None, chunk_size: int | None
) -> None:
    """The runs ``todo`` as chunks of runs on Dask (the client, or a cluster of its own)."""
    from dask.distributed import as_completed

    cl, cluster, own = _connect(client, scheduler)
    try:
        workers = max(len(cl.scheduler_info().get("workers", {})), 1)
        size = chunk_size or max(1, math.ceil(len(todo) / (4 * workers)))
        chunks = [todo[k : k + size] for k in range(0, len(todo), size)]
        # (the base is small: shipped with each task; a scattered copy can be reused
        # across sweeps by content key and released under a later one)
        tasks = [[(i, job.grid[i]) for i in ch] for ch in chunks]
        futures = [
            cl.submit(run_chunk, job.base, job.paths, t, job.extra, pure=False) for t in tasks
        ]
        for fut in as_completed(futures):
            job.keep(fut.result())
    finally:
        if own:
            cl.close()
        if cluster is not None:
            cluster.close()


def sweep(
    scenario: Scenario | str | Path | Mapping[str, Any],
    params: Mapping[str, Sequence[Any] | str],
    *,
    metrics: Metrics | None = None,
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
    engine: Literal["auto", "numpy"] = "auto",
    stop: Callable[[], bool] | None = None,
) -> Any:
    """Run a scenario over a grid of parameters; one row per run (a pandas DataFrame).

    Parameters
    ----------
    scenario : Scenario, path, or dict
        The base scenario (a ``Scenario`` keeps the dict it was read from).
    params : mapping of path to values
        Each value a list (numbers or quantity strings) or a SPEC string
        ``start:stop:count`` / comma list (see :func:`parse_spec`).
    metrics : mapping of name to callable, or list of names and callables, optional
        Extra metrics ``fn(result) -> float``, computed for every run (a function
        in a list is named by its ``__name__``). A built-in metric's name is
        checked (an unknown one is a ``ValidationError`` with a did-you-mean) and
        adds nothing: the built-in metrics are in every row.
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
    engine : {"auto", "numpy"}
        Where a batch runs: ``"auto"`` compiled, ``"numpy"`` on the numpy driver
        (the same results, without waiting for a kernel to compile).
    stop : callable, optional
        Polled between runs and inside each (in this process): once it returns
        True the sweep ends with :class:`vecmech.experiments.runs.Stopped`.

    The frame's ``attrs`` say ``mode`` (``batch``, ``serial`` or ``dask``),
    ``computed`` (runs done by this call) and ``skipped`` (runs reused from ``out``).
    """

    with stopping(stop):  # (the runs poll it: see runs.stopping)
        base = base_dict(scenario)
        spec = {k: (parse_spec(v) if isinstance(v, str) else list(v)) for k, v in params.items()}
        if not spec:
            raise ValidationError("params", "give at least one parameter to sweep")
        paths = list(spec)
        for p in paths:
            locate(base, p)  # every path must exist before anything runs
        grid = make_grid(spec, zipped)
        first = Scenario.from_dict(
            apply_values(base, paths, grid[0])
        ).build()  # the scenario must be valid
        problem = first.problem
        extra = user_metrics(metrics, problem.forces.names, [e.name for e in problem.events])
        target = maximize or minimize
        if maximize and minimize:
            raise ValidationError("maximize", "give maximize or minimize, not both")
        outdir = Path(out) if out is not None else None
        done_rows: list[dict[str, Any]] = []
        if outdir is not None:
            manifest = make_manifest(base, spec, zipped, extra, len(grid))
            done_rows = claim(outdir, manifest, force)
        done_idx = {int(r["run"]) for r in done_rows}
        todo = [i for i in range(len(grid)) if i not in done_idx]
        started = time.perf_counter()
        mode = "serial" if client == "serial" else "dask"
        if not todo:  # (a finished sweep, read back: it ran as it said then)
            mode = previous_mode(outdir) or mode
        rows = list(done_rows)
        if todo and batch and not extra and batchable(base, paths, first.problem):
            mode = "batch"
            new = run_batch(
                base, paths, [grid[i] for i in todo], "numpy" if engine == "numpy" else "compiled"
            )
            for r, i in zip(new, todo, strict=True):
                r["run"] = i
            write_chunk(outdir, new)
            rows += new
            if progress:
                progress(len(grid), len(grid))
        elif todo:
            job = _Job(base, paths, grid, extra, outdir, rows, progress)
            if client == "serial" or _small_for_a_cluster(job, todo, client, scheduler):
                mode = "serial"
                _serially(job, [i for i in todo if i not in job.done])
            else:
                _on_dask(job, [i for i in todo if i not in job.done], client, scheduler, chunk_size)
        elapsed = time.perf_counter() - started
        df = frame(rows, paths, grid)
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
                    "maximize" if maximize else "minimize", f"no metric named {target!r}{hint}"
                )
            optimum = optimise_metric(
                base, paths, spec, df, target, sign=-1.0 if maximize else 1.0, extra=extra
            )
            df.attrs["optimum"] = optimum
        if outdir is not None:
            finish(outdir, df, paths, spec, optimum, mode, elapsed, zipped, target, len(done_idx))
        return df

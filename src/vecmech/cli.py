"""The ``vecmech`` command: a thin shell over the Python API.

Exit status: 0 on success (a terminal event is a success), 1 when the
simulation fails, 2 on an invalid scenario or invalid arguments (one line on
stderr, nothing on stdout, no files written).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path
from typing import Any, NoReturn

from . import __version__
from .errors import SimulationError, ValidationError

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"vecmech: error: {message} (see `vecmech --help`)\n")
        raise SystemExit(2)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="vecmech", description="Vector mechanics of point masses.")
    p.add_argument("--version", action="version", version=f"vecmech {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    _add_run(sub)
    _add_sweep(sub)
    _add_others(sub)
    return p


def _add_run(sub: Any) -> None:
    """``vecmech run`` and ``vecmech resume``."""
    r = sub.add_parser("run", help="run a scenario file")
    r.add_argument("file", help="scenario TOML file, or a built-in example's name")
    r.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    r.add_argument(
        "--out", metavar="DIR", help="write summary.json, ledger.csv and the trajectory to DIR"
    )
    r.add_argument(
        "--format",
        choices=("csv", "parquet", "npz"),
        default="csv",
        help="format of the trajectory and the particle and event tables (default csv)",
    )
    r.add_argument("--plot", action="store_true", help="also draw the standard figures in DIR")
    r.add_argument("--force", action="store_true", help="allow writing into an existing run DIR")
    r.add_argument(
        "--quiet", action="store_true", help="no progress bar (the summary is still printed)"
    )
    r.add_argument(
        "--checkpoint-every",
        metavar="N|TIME",
        help='write a checkpoint every N steps, or every simulated TIME such as "10 s"',
    )

    rs = sub.add_parser("resume", help="finish a checkpointed run in DIR")
    rs.add_argument("dir", help="the run's --out directory")
    rs.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    rs.add_argument("--quiet", action="store_true", help="no progress bar")


def _add_sweep(sub: Any) -> None:
    sw = sub.add_parser("sweep", help="run a scenario over a grid of parameters")
    sw.add_argument("file", help="scenario TOML file, or a built-in example's name")
    sw.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="PATH=SPEC",
        help="e.g. particles.ball.angle=5deg:85deg:81 or simulation.dt=0.01,0.02",
    )
    sw.add_argument("--zip", action="store_true", help="pair the parameter lists")
    g = sw.add_mutually_exclusive_group()
    g.add_argument("--maximize", metavar="METRIC", help="refine the best grid point of METRIC")
    g.add_argument("--minimize", metavar="METRIC", help="refine the lowest grid point")
    sw.add_argument("--out", metavar="DIR", help="write runs.parquet, runs.csv, sweep.json")
    sw.add_argument(
        "--force",
        action="store_true",
        help="discard another sweep's results in DIR and start afresh",
    )
    sw.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="a running Dask scheduler (default: $DASK_SCHEDULER_ADDRESS, or an "
        "embedded local cluster)",
    )
    sw.add_argument("--serial", action="store_true", help="run every point in this process")
    sw.add_argument("--chunk-size", type=int, metavar="N", help="runs per Dask task")
    sw.add_argument("--json", action="store_true", help="print sweep.json's content on stdout")
    sw.add_argument("--quiet", action="store_true", help="no progress bar")


def _add_others(sub: Any) -> None:
    """``vecmech plot``, ``demo`` and ``examples``."""
    pl = sub.add_parser("plot", help="draw the standard figures of a `run --out` directory")
    pl.add_argument("dir", help="run directory")

    dm = sub.add_parser("demo", help="the chapter end to end: figures, animations, a page")
    dm.add_argument(
        "--out",
        metavar="DIR",
        default="vecmech-demo",
        help="output directory (default ./vecmech-demo)",
    )
    dm.add_argument("--force", action="store_true", help="allow writing into an existing DIR")
    dm.add_argument(
        "--quiet", action="store_true", help="no progress lines (the table is still printed)"
    )

    e = sub.add_parser("examples", help="list the built-in scenarios, or print one as TOML")
    e.add_argument("name", nargs="?", help="scenario to print")


def _scenario_file(arg: str) -> str:
    """The scenario file ``arg`` names: a path, or the name of a built-in example."""
    if Path(arg).exists():
        return arg
    from .examples import example_names, example_path

    if arg in example_names():
        return example_path(arg)
    if not arg.endswith(".toml") and "/" not in arg:
        raise ValidationError(
            "",
            f"no scenario file {arg!r} and no built-in example of that name (see "
            "`vecmech examples`)",
        )
    return arg


def _json(data: Any) -> str:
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


def _lock(out: Path) -> None:
    """Lock the run directory ``out`` for this process (one writer at a time; another
    vecmech holding it is an error naming its pid) until the command ends."""
    import fcntl

    fd = os.open(out / _LOCK, os.O_RDWR | os.O_CREAT, _file_mode())
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.read(fd, 32).decode(errors="replace").strip() or "?"
        os.close(fd)
        raise ValidationError(
            "--out", f"{str(out)!r} is being written by another vecmech (pid {holder})"
        ) from None
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()}\n".encode())
    _HELD.append(fd)


def _claim(out: Path, force: bool) -> None:
    """Take ``out`` for a new run: create it and lock it; a directory that holds
    anything is refused without ``force``, which clears a previous run's files."""
    held = _occupied(out)
    out.mkdir(parents=True, exist_ok=True)
    _lock(out)
    if held and not force:
        _release()
        raise _refusal(out)
    if force:
        import shutil

        for stale in _RUN_FILES:
            (out / stale).unlink(missing_ok=True)
        shutil.rmtree(out / "checkpoints", ignore_errors=True)


def _occupied(out: Path) -> bool:
    """Whether ``out`` holds anything (its lock file aside); an error if it is a file."""
    if out.exists() and not out.is_dir():
        raise ValidationError("--out", f"{str(out)!r} exists and is not a directory")
    return out.is_dir() and any(p.name != _LOCK for p in out.iterdir())


def _refusal(out: Path) -> ValidationError:
    return ValidationError(
        "--out", f"{str(out)!r} already holds files; pass --force to write over them"
    )


_LOCK = ".vecmech.lock"
_HELD: list[int] = []  # the run directories this command holds, released when it ends


def _release() -> None:
    while _HELD:
        os.close(_HELD.pop())


_RUN_FILES = (
    *(f"{t}.{fmt}" for t in ("trajectory", "particles", "events") for fmt in ("csv", "parquet")),
    "trajectory.npz",
    "summary.json",
    "ledger.csv",
    "figures.png",
)


def _fail(message: str, code: int) -> int:
    sys.stderr.write(f"vecmech: error: {message}\n")
    return code


def _file_mode() -> int:
    """The mode a plainly created file gets here: 0o666 less the umask."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _write_atomic(path: Path, text: str) -> None:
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
    from .tables import write_table

    out.mkdir(parents=True, exist_ok=True)
    if fmt == "npz":
        result.to_npz(out / "trajectory.npz")
        return out / "trajectory.npz"
    return write_table(out / "trajectory", result.columns(), fmt)


def _write_tables(out: Path, result: Any, fmt: str, trajectory: bool) -> dict[str, str]:
    """The trajectory (unless it was streamed), and the ``particles`` and ``events``
    tables beside it (CSV unless Parquet was asked for), written side by side
    (pyarrow lets go of the GIL); returns their file names by table."""
    from concurrent.futures import ThreadPoolExecutor

    from .tables import event_columns, particle_columns, write_table

    kind = "parquet" if fmt == "parquet" else "csv"
    jobs = {
        "particles": lambda: write_table(out / "particles", particle_columns(result), kind),
        "events": lambda: write_table(out / "events", event_columns(result), kind),
    }
    if trajectory:
        jobs = {"trajectory": lambda: _write_trajectory(out, result, fmt), **jobs}
    with ThreadPoolExecutor(max_workers=len(jobs)) as pool:
        done = {name: pool.submit(job) for name, job in jobs.items()}
        return {name: fut.result().name for name, fut in done.items()}


class _Progress:
    """A progress bar on stderr, only when stderr is a terminal."""

    def __init__(self, enabled: bool) -> None:
        self.bar: Any = None
        if enabled and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(
                total=1000,
                unit="‰",
                leave=False,
                file=sys.stderr,
                bar_format="{l_bar}{bar}| {elapsed}<{remaining}",
            )

    def __call__(self, fraction: float) -> None:
        if self.bar is not None:
            self.bar.update(int(1000 * fraction) - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, list):
        return "(" + ", ".join(_fmt(x) for x in v) + ")"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def _print_summary(s: dict[str, Any]) -> None:
    w = sys.stdout.write
    w(f"{s['status']}: {s['message']}\n")
    w(
        f"  method {s['method']} ({s['engine']} engine), {s['steps']} steps, "
        f"{s['nfev']} force evaluations, {s['recorded_points']} recorded points, "
        f"t = {_fmt(s['t'])} s\n"
    )
    _print_particles(s["particles"])
    en = s["energy"]
    parts = [
        f"{key} {_fmt(en[key]['initial'])} -> {_fmt(en[key]['final'])}"
        for key in ("kinetic", "potential", "total")
    ]
    w(f"  energy (J): {', '.join(parts)} (change {_fmt(en['change'])})\n")
    err = en["numerical_error"]
    w(
        f"  numerical energy error (J): max {_fmt(err['max'])}, final {_fmt(err['final'])}; "
        f"{_fmt(err['max_relative'])} of the energy scale {_fmt(err['scale'])}\n"
    )
    works = ", ".join(f"{k} {_fmt(v)}" for k, v in s["work"].items()) or "no forces"
    w(f"  work (J): {works}; walls {_fmt(s['boundary_work'])}\n")
    _print_events(s["events"])
    contacts = s["contacts"]
    if isinstance(contacts, dict):
        w(f"  {contacts['count']} wall contacts, last at t = {_fmt(contacts['t']['max'])} s\n")
    elif contacts:
        w(f"  {len(contacts)} wall contacts, last at t = {_fmt(contacts[-1]['t'])} s\n")


def _print_particles(parts: Any) -> None:
    w = sys.stdout.write
    if isinstance(parts, dict):  # a summarised many
        pos, vel = parts["position"], parts["velocity"]
        w(
            f"  {parts['count']} particles, final x from {_fmt(pos['min'])} to "
            f"{_fmt(pos['max'])} m (median {_fmt(pos['median'])}), v from "
            f"{_fmt(vel['min'])} to {_fmt(vel['max'])} m/s\n"
        )
        return
    shown = parts[:10]
    width = max(len(p["name"]) for p in shown)
    for p in shown:
        w(f"  {p['name']:<{width}}  x = {_fmt(p['position'])} m   v = {_fmt(p['velocity'])} m/s\n")
    if len(parts) > len(shown):
        w(f"  ... and {len(parts) - len(shown)} more particles\n")


def _print_events(events: Any) -> None:
    w = sys.stdout.write
    if isinstance(events, dict):  # a summarised many
        for name, ev in events["by_event"].items():
            t = ev["t"]
            w(
                f"  event {name}: {ev['count']} times, t from {_fmt(t['min'])} to "
                f"{_fmt(t['max'])} s (median {_fmt(t['median'])})\n"
            )
        return
    for ev in events[:10]:
        w(
            f"  event {ev['name']} ({ev['particle']}, {ev['direction']}) at t = {_fmt(ev['t'])} s, "
            f"x = {_fmt(ev['position'])} m\n"
        )
    if len(events) > 10:
        w(f"  ... and {len(events) - 10} more events\n")


class _Session:
    """Output of one run as it goes: trajectory chunks, checkpoints, Ctrl-C.

    With a CSV trajectory, recorded rows are appended in chunks while the run goes,
    so a killed run leaves every completed chunk readable; checkpoints (optional)
    make it resumable; Ctrl-C stops at the next step boundary.
    """

    CHUNK = 512  # recorded rows per appended chunk

    def __init__(
        self, out: Path | None, fmt: str, scenario_text: str, every: tuple[str, float] | None
    ) -> None:
        self.out, self.fmt, self.text, self.every = out, fmt, scenario_text, every
        self.rows = 0  # recorded instants already in trajectory.csv
        self.next_t = every[1] if every and every[0] == "time" else math.inf
        self.interrupted = False
        self.stream = out is not None and fmt == "csv"

    def start(
        self, problem: Any, records: Any = None, resume_meta: dict[str, Any] | None = None
    ) -> None:
        """Make the output directory and start the streamed trajectory (with the
        restored ``records`` when resuming)."""
        if self.out is None:
            return
        self.out.mkdir(parents=True, exist_ok=True)
        if resume_meta is not None:
            self.next_t = float(resume_meta["next_t"])
        if not self.stream:
            return
        import numpy as np

        from .result import trajectory_columns
        from .tables import write_csv

        names = problem.system.names
        empty = np.zeros((0, problem.system.n, problem.system.d))
        write_csv(
            self.out / "trajectory.csv",
            trajectory_columns(names, np.zeros(0), empty, empty),
        )
        self.rows = 0
        if resume_meta is not None:
            # The checkpoint holds every recorded row: the trajectory is written again
            # from it, so a file cut short, spliced or deleted since does not matter.
            rows = int(resume_meta["rows"])
            self.flush(names, records.t[:rows], records.x[:rows], records.v[:rows])

    def flush(self, names: list[str], t: Any, x: Any, v: Any) -> None:
        """Append recorded rows ``[self.rows, len(t))`` to the CSV trajectory."""
        from .result import trajectory_columns
        from .tables import write_csv

        if not self.stream or self.out is None or len(t) <= self.rows:
            return
        sl = slice(self.rows, len(t))
        with open(self.out / "trajectory.csv", "ab") as fh:
            write_csv(fh, trajectory_columns(names, t[sl], x[sl], v[sl]), header=False)
            fh.flush()
            os.fsync(fh.fileno())
        self.rows = len(t)

    def _flush_run(self, run: Any) -> None:
        rec = run.records
        k = rec.size
        self.flush(run.problem.system.names, rec.t[:k], rec.x[:k], rec.v[:k])

    def checkpoint(self, run: Any) -> None:
        from .checkpoint import write_checkpoint

        if self.out is None:
            return
        self._flush_run(run)
        meta = {
            "scenario": self.text,
            "format": self.fmt,
            "every": self.every,
            "rows": self.rows,  # resume writes these again from the checkpoint's records
            "next_t": self.next_t,
        }
        write_checkpoint(self.out, run.state(), meta)

    def stop_requested(self) -> bool:
        """Whether a stop signal came (polled by the compiled executor)."""
        return self.interrupted

    def hook(self, run: Any) -> bool:
        if run.records.size - self.rows >= self.CHUNK:
            self._flush_run(run)
        if self.every is not None:
            kind, val = self.every
            due = run.steps % int(val) == 0 if kind == "steps" else run.t >= self.next_t
            if due:
                while kind == "time" and self.next_t <= run.t:
                    self.next_t += val
                self.checkpoint(run)
        if self.interrupted and self.every is not None:
            self.checkpoint(run)  # resumable from exactly here
        return self.interrupted

    def finish(self, result: Any) -> dict[str, Any]:
        """Write the run's files (with ``--out``); returns the summary, which names
        the tables it wrote."""
        from .tables import write_csv

        summary: dict[str, Any] = result.summary()
        if self.out is None:
            return summary
        tables = {}
        if self.stream:
            self.flush(result.names, result.t, result.x, result.v)
            tables["trajectory"] = "trajectory.csv"
        tables.update(_write_tables(self.out, result, self.fmt, trajectory=not self.stream))
        write_csv(self.out / "ledger.csv", result.ledger_columns())
        summary["tables"] = {**tables, "ledger": "ledger.csv"}
        _write_atomic(self.out / "summary.json", _json(summary))
        return summary


def _parse_every(text: str | None) -> tuple[str, float] | None:
    if text is None:
        return None
    from .units import to_si

    if not text.strip().isdigit():
        try:
            dt = to_si(text, "time")
        except ValueError as exc:
            raise ValidationError(
                "--checkpoint-every",
                f'{exc}; give a number of steps or a simulated time such as "10 s"',
            ) from None
        if not (math.isfinite(dt) and dt > 0):
            raise ValidationError("--checkpoint-every", f"must be a positive time, got {text!r}")
        return ("time", dt)
    n = int(text)
    if n < 1:
        raise ValidationError("--checkpoint-every", f"must be a positive number of steps, got {n}")
    return ("steps", float(n))


_STOP_SIGNALS = ("SIGINT", "SIGTERM", "SIGHUP")


def _execute(session: _Session, go: Callable[..., Any], args: argparse.Namespace) -> int:
    """Run to the end (or a stop signal, or failure) and write and print what there is.

    SIGINT, SIGTERM and SIGHUP stop the run at the next step boundary (the compiled
    loop within 50 ms); what was computed is written, then the exit status is
    128 + the signal's number. A signal that comes once the run is over changes
    nothing: the files are written in full and a finished run exits 0.
    """
    import signal

    import numpy as np

    caught: list[int] = []

    def on_signal(signum: int, frame: Any) -> None:
        caught.append(signum)
        session.interrupted = True

    previous = {}
    for name in _STOP_SIGNALS:
        if hasattr(signal, name):
            sig = getattr(signal, name)
            previous[sig] = signal.signal(sig, on_signal)
    bar = _Progress(not (args.quiet or args.json))
    try:
        with np.errstate(all="ignore"):  # a failing run says so in one line
            return _finish_run(session, partial(go, bar), args, bar, caught)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _finish_run(
    session: _Session, go: Callable[[], Any], args: argparse.Namespace, bar: Any, caught: list[int]
) -> int:
    try:
        result = go()
    except SimulationError as exc:
        if exc.result is not None:
            session.finish(exc.result)
        return _fail(f"simulation failed: {exc}", 1)
    finally:
        bar.close()
    summary = session.finish(result)
    out = session.out
    if out is not None and getattr(args, "plot", False):
        _plot_run(result, out)
    if args.json:
        sys.stdout.write(_json(summary))
    else:
        _print_summary(summary)
        if out is not None:
            files = ", ".join(["summary.json", *summary["tables"].values()])
            sys.stdout.write(f"  wrote {files} to {out}\n")
            if getattr(args, "plot", False):
                sys.stdout.write(f"  drew {out / 'figures.png'}\n")
    if result.status == "interrupted":
        sys.stderr.write(f"vecmech: {result.message}\n")
        return 128 + (caught[0] if caught else 2)
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from .scenario import Scenario

    out = Path(args.out) if args.out else None
    if args.plot and out is None:
        return _fail("--plot needs --out DIR to write the figures into", 2)
    if args.checkpoint_every is not None and out is None:
        return _fail("--checkpoint-every needs --out DIR to write checkpoints into", 2)
    try:
        every = _parse_every(args.checkpoint_every)
        args.file = _scenario_file(args.file)
        scenario = Scenario.from_file(args.file)
        problem = scenario.build().problem
        if out is not None:
            _claim(out, args.force)
    except ValidationError as exc:
        return _fail(str(exc), 2)
    from .engine import Run, choose_engine, execute

    session = _Session(out, args.format, Path(args.file).read_text(encoding="utf-8"), every)
    if every is None and choose_engine(problem) == "compiled":
        session.stream = False  # one compiled loop: it has no steps to write as it goes
        session.start(problem)

        def fast(bar: Any) -> Any:
            return execute(problem, progress=bar, stop_requested=session.stop_requested)

        return _execute(session, fast, args)
    run = Run(problem, step_hook=session.hook)
    session.start(problem)
    return _execute(session, partial(_drive, run), args)


def _drive(run: Any, bar: Any) -> Any:
    """Run the numpy driver with a progress bar."""
    run.progress = bar
    return run.run()


def _cmd_sweep(args: argparse.Namespace) -> int:
    from .sweep import sweep

    params: dict[str, str] = {}
    for item in args.param:
        if "=" not in item:
            return _fail(f"--param needs PATH=SPEC, got {item!r}", 2)
        path, spec = item.split("=", 1)
        params[path.strip()] = spec
    if not params:
        return _fail("give at least one --param PATH=SPEC", 2)
    if args.chunk_size is not None and args.chunk_size < 1:
        return _fail(f"--chunk-size must be a positive integer, got {args.chunk_size}", 2)
    bar: Any = None
    if not (args.quiet or args.json) and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=0, unit="run", leave=False, file=sys.stderr)

    def progress(done: int, total: int) -> None:
        if bar is not None:
            bar.total = total
            bar.update(done - bar.n)

    try:
        df = sweep(
            _scenario_file(args.file),
            params,
            zipped=args.zip,
            maximize=args.maximize,
            minimize=args.minimize,
            out=args.out,
            scheduler=args.scheduler,
            client="serial" if args.serial else None,
            chunk_size=args.chunk_size,
            progress=progress,
            force=args.force,
        )
    except ValidationError as exc:
        return _fail(str(exc), 2)
    except SimulationError as exc:
        return _fail(f"sweep failed: {exc}", 1)
    except OSError as exc:
        return _fail(f"{exc}", 2)
    finally:
        if bar is not None:
            bar.close()
    info = {
        "runs": len(df),
        "computed": df.attrs.get("computed", len(df)),
        "reused": df.attrs.get("skipped", 0),
        "failed": int((df["status"] == "failed").sum()),
        "mode": df.attrs.get("mode"),
        "optimum": df.attrs.get("optimum"),
    }
    if args.json:
        sys.stdout.write(json.dumps(info, indent=2, default=float) + "\n")
        return 0
    reused = f", {info['reused']} reused from {args.out}" if info["reused"] else ""
    sys.stdout.write(
        f"{info['runs']} runs: {info['computed']} computed ({info['mode']}){reused}, "
        f"{info['failed']} failed\n"
    )
    target = args.maximize or args.minimize
    wanted = [*params, *([target] if target else ["range", "flight_time", "apex_height"])]
    cols = [c for c in dict.fromkeys([*wanted, "status"]) if c in df.columns]
    sys.stdout.write(df[cols].head(10).to_string(index=False) + "\n")
    opt = info["optimum"]
    if opt:
        where = ", ".join(f"{k} = {v:.9g}" for k, v in opt["params"].items())
        sys.stdout.write(
            f"{opt['goal']} {opt['metric']}: {opt['value']:.9g} at {where} "
            f"({opt['evaluations']} evaluations, {opt['method']})\n"
        )
    if args.out:
        sys.stdout.write(f"wrote {args.out}/runs.parquet, runs.csv, sweep.json, sweep.png\n")
    return 0


def _cmd_resume(args: argparse.Namespace) -> int:
    from .checkpoint import load_latest
    from .scenario import Scenario

    out = Path(args.dir)
    try:
        if not out.is_dir():
            raise ValidationError("DIR", f"no run directory {str(out)!r}")
        _lock(out)
        state, meta, _ = load_latest(out)
        scenario = Scenario.from_string(meta["scenario"], str(out))
        from .engine import Run

        problem = scenario.build().problem
    except ValidationError as exc:
        return _fail(str(exc), 2)
    run = Run(problem)
    run.restore(state)
    every = tuple(meta["every"]) if meta["every"] else None
    session = _Session(out, meta["format"], meta["scenario"], every)
    run.step_hook = session.hook
    session.start(problem, records=run.records, resume_meta=meta)
    return _execute(session, partial(_drive, run), args)


def _plot_run(result: Any, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import plot

    fig = plot.standard(result)
    fig.savefig(out / "figures.png", dpi=100)
    plt.close(fig)


def _cmd_plot(args: argparse.Namespace) -> int:
    from .result import load_run

    try:
        result = load_run(args.dir)
    except (OSError, ValueError, KeyError) as exc:
        return _fail(f"cannot read run directory {args.dir!r}: {exc}", 2)
    _plot_run(result, Path(args.dir))
    sys.stdout.write(f"drew {Path(args.dir) / 'figures.png'}\n")
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    out = Path(args.out)
    if _occupied(out) and not args.force:
        raise _refusal(out)  # (main says it in one line, exit 2)
    from .demo import run_demo

    run_demo(out, quiet=args.quiet)
    return 0


def _cmd_examples(args: argparse.Namespace) -> int:
    from .examples import describe, example_names, example_text

    if args.name is None:
        for name in example_names():
            sys.stdout.write(f"{name:<18} {describe(name)}\n")
        return 0
    if args.name not in example_names():
        return _fail(f"no example named {args.name!r}; known: {', '.join(example_names())}", 2)
    sys.stdout.write(example_text(args.name))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``vecmech`` command; returns the exit status."""
    args = _parser().parse_args(argv)
    try:
        commands = {
            "run": _cmd_run,
            "resume": _cmd_resume,
            "sweep": _cmd_sweep,
            "plot": _cmd_plot,
            "demo": _cmd_demo,
            "examples": _cmd_examples,
        }
        return commands[args.command](args)
    except BrokenPipeError:  # output piped into `head` and the like
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:  # before a run started, or while the demo draws
        sys.stderr.write("vecmech: interrupted\n")
        return 130
    except ValidationError as exc:
        return _fail(str(exc), 2)
    except OSError as exc:  # a read-only or full disk, a file where a directory goes
        where = f" ({exc.filename})" if exc.filename else ""
        return _fail(f"{exc.strerror or exc}{where}", 1)
    except MemoryError:
        return _fail('out of memory: a smaller problem, or record = "ends"', 1)
    finally:
        _release()


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

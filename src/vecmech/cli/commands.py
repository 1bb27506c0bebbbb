"""The subcommands: ``run``, ``resume``, ``sweep``, ``plot``, ``demo``, ``warm``, ``examples``,
``serve``."""

from __future__ import annotations

import argparse
import json
import sys
from functools import partial
from pathlib import Path
from typing import Any

from ..errors import SimulationError, ValidationError
from .files import claim, lock, occupied, plot_run, refusal
from .printing import compile_notes, fail
from .session import Session, drive, execute_run, parse_every, stop_signals


def _scenario_file(arg: str) -> str:
    """The scenario file ``arg`` names: a path, or the name of a built-in example."""
    if Path(arg).exists():
        return arg
    from ..examples import example_names, example_path

    if arg in example_names():
        return example_path(arg)
    if not arg.endswith(".toml") and "/" not in arg:
        raise ValidationError(
            "",
            f"no scenario file {arg!r} and no built-in example of that name (see "
            "`vecmech examples`)",
        )
    return arg


def cmd_run(args: argparse.Namespace) -> int:
    with stop_signals() as caught:
        return _run(args, caught)


def _run(args: argparse.Namespace, caught: list[int]) -> int:
    from ..scenario import Scenario

    out = Path(args.out) if args.out else None
    if args.plot and out is None:
        return fail("--plot needs --out DIR to write the figures into", 2)
    if args.checkpoint_every is not None and out is None:
        return fail("--checkpoint-every needs --out DIR to write checkpoints into", 2)
    if args.forces and out is None:
        return fail("--forces needs --out DIR to write the forces table into", 2)
    try:
        every = parse_every(args.checkpoint_every)
        args.file = _scenario_file(args.file)
        scenario = Scenario.from_file(args.file)
        problem = scenario.build().problem
        if out is not None:
            claim(out, args.force)
    except ValidationError as exc:
        return fail(str(exc), 2)
    from ..engine import Run, choose_engine, execute

    text = Path(args.file).read_text(encoding="utf-8")
    session = Session(out, args.format, text, every, caught)
    session.forces = args.forces
    if every is None and choose_engine(problem) == "compiled":
        session.stream = False  # one compiled loop: it has no steps to write as it goes
        session.start(problem)

        def fast(bar: Any) -> Any:
            with compile_notes(args.quiet):
                return execute(problem, progress=bar, stop_requested=session.stop_requested)

        return execute_run(session, fast, args)
    run = Run(problem, step_hook=session.hook)
    session.start(problem)
    return execute_run(session, partial(drive, run), args)


def cmd_sweep(args: argparse.Namespace) -> int:
    from ..sweep import sweep

    params: dict[str, str] = {}
    for item in args.param:
        if "=" not in item:
            return fail(f"--param needs PATH=SPEC, got {item!r}", 2)
        path, spec = item.split("=", 1)
        params[path.strip()] = spec
    if not params:
        return fail("give at least one --param PATH=SPEC", 2)
    if args.chunk_size is not None and args.chunk_size < 1:
        return fail(f"--chunk-size must be a positive integer, got {args.chunk_size}", 2)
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
        return fail(_as_flags(exc), 2)
    except SimulationError as exc:
        return fail(f"sweep failed: {exc}", 1)
    except OSError as exc:
        return fail(f"{exc}", 2)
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
    table = df[cols].head(10).rename(columns=_with_unit)
    sys.stdout.write(table.to_string(index=False) + "\n")
    if info["optimum"]:
        _print_optimum(info["optimum"])
    if args.out:
        sys.stdout.write(f"wrote {args.out}/runs.parquet, runs.csv, sweep.json, sweep.png\n")
    return 0


def cmd_resume(args: argparse.Namespace) -> int:
    with stop_signals() as caught:
        return _resume(args, caught)


def _resume(args: argparse.Namespace, caught: list[int]) -> int:
    from ..checkpoint import load_latest
    from ..scenario import Scenario

    out = Path(args.dir)
    try:
        if not out.is_dir():
            raise ValidationError("DIR", f"no run directory {str(out)!r}")
        lock(out)
        state, meta, _ = load_latest(out)
        scenario = Scenario.from_string(meta["scenario"], str(out))
        from ..engine import Run

        problem = scenario.build().problem
    except ValidationError as exc:
        return fail(str(exc), 2)
    run = Run(problem)
    run.restore(state)
    every = tuple(meta["every"]) if meta["every"] else None
    session = Session(out, meta["format"], meta["scenario"], every, caught)
    run.step_hook = session.hook
    session.start(problem, records=run.records, resume_meta=meta)
    return execute_run(session, partial(drive, run), args)


def cmd_plot(args: argparse.Namespace) -> int:
    from ..result import load_run

    try:
        result = load_run(args.dir)
    except (OSError, ValueError, KeyError) as exc:
        return fail(f"cannot read run directory {args.dir!r}: {exc}", 2)
    if args.free_body is not None:
        return _plot_free_body(Path(args.dir), args.free_body, args.at)
    if args.at is not None:
        return fail("--at goes with --free-body PARTICLE", 2)
    plot_run(result, Path(args.dir))
    sys.stdout.write(f"drew {Path(args.dir) / 'figures.png'}\n")
    return 0


def _plot_free_body(out: Path, particle: str, at: float | None) -> int:
    """``vecmech plot DIR --free-body PARTICLE --at T``: the diagram from the forces table."""
    from .files import plot_free_body, read_free_body

    if at is None:
        return fail("--free-body needs --at T, a time of the run (s)", 2)
    try:
        body = read_free_body(out, particle, at)
    except ValidationError as exc:
        return fail(str(exc), 2)
    path = plot_free_body(body, out)
    sys.stdout.write(f"drew {path}\n")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    out = Path(args.out)
    if occupied(out) and not args.force:
        raise refusal(out)  # (main says it in one line, exit 2)
    from ..demo import run_demo

    run_demo(out, quiet=args.quiet)
    return 0


def cmd_warm(args: argparse.Namespace) -> int:
    from .warm import main

    return main(args.only)


def cmd_examples(args: argparse.Namespace) -> int:
    from ..examples import describe, example_names, example_text

    if args.name is None:
        for name in example_names():
            sys.stdout.write(f"{name:<18} {describe(name)}\n")
        return 0
    if args.name not in example_names():
        return fail(f"no example named {args.name!r}; known: {', '.join(example_names())}", 2)
    sys.stdout.write(example_text(args.name))
    return 0


def cmd_serve(args: argparse.Namespace) -> int:
    from ..explorer.server import serve

    def say(line: str) -> None:
        sys.stderr.write(line + "\n")
        sys.stderr.flush()

    try:
        serve(args.host, args.port, open_browser=not args.no_browser, say=say)
    except KeyboardInterrupt:
        pass
    return 0


def _print_optimum(opt: dict[str, Any]) -> None:
    """The line of a sweep's optimum: the metric's value, with its unit, and where."""
    from ..experiments import metric_unit

    where = ", ".join(f"{k} = {v:.9g}" for k, v in opt["params"].items())
    unit = metric_unit(opt["metric"])
    sys.stdout.write(
        f"{opt['goal']} {opt['metric']}: {opt['value']:.9g}{' ' + unit if unit else ''} "
        f"at {where} ({opt['evaluations']} evaluations, {opt['method']})\n"
    )


def _with_unit(column: str) -> str:
    """A printed table's heading: a metric with its SI unit, ``range (m)``."""
    from ..experiments import metric_unit

    unit = metric_unit(column)
    return f"{column} ({unit})" if unit else column


#: The sweep's parameters that the command line spells as flags, as an error's
#: field and in its message.
_FIELDS = {
    "params": "--param", "zipped": "--zip", "maximize": "--maximize",
    "minimize": "--minimize", "out": "--out",
}  # fmt: skip
_PHRASES = {
    "force=True": "--force",
    "another out": "another --out",
    "maximize or minimize": "--maximize or --minimize",
}


def _as_flags(exc: ValidationError) -> str:
    """A sweep's error as the command line says it: its parameters as the flags
    that set them (``maximize`` as ``--maximize``)."""
    reason = exc.reason
    for phrase, flags in _PHRASES.items():
        reason = reason.replace(phrase, flags)
    field = _FIELDS.get(exc.field, exc.field)
    return f"{field}: {reason}" if field else reason

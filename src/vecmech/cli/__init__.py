"""The ``vecmech`` command: a thin shell over the Python API (its parser and ``main``).

Exit status: 0 on success (a terminal event is a success), 1 when the
simulation fails, 2 on an invalid scenario or invalid arguments (one line on
stderr, nothing on stdout, no files written). The subcommands are in
:mod:`.commands`; a run's outputs as it goes in :mod:`.session`; the run
directory's files in :mod:`.files`; what is printed in :mod:`.printing`.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

from .. import __version__
from ..errors import ValidationError
from .commands import (
    cmd_demo,
    cmd_examples,
    cmd_plot,
    cmd_resume,
    cmd_run,
    cmd_serve,
    cmd_sweep,
    cmd_warm,
)
from .files import release
from .printing import fail

__all__ = ["build_parser", "entry", "main"]

#: Whether :func:`main` caught a Ctrl-C that came as a KeyboardInterrupt (before a
#: run had its own handlers: while loading, or while the demo draws).
_interrupted = False


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"vecmech: error: {message} (see `vecmech --help`)\n")
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    """The command line's parser: every command, its arguments and their help (the
    documentation's command-line reference is made from it)."""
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
    r.add_argument(
        "--strict", action="store_true", help="exit 1 when the run has warnings (see the summary)"
    )
    r.add_argument(
        "--forces",
        action="store_true",
        help="also write the forces table: every force on each particle at each recorded time",
    )

    rs = sub.add_parser("resume", help="finish a checkpointed run in DIR")
    rs.add_argument("dir", help="the run's --out directory")
    rs.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    rs.add_argument("--quiet", action="store_true", help="no progress bar")
    rs.add_argument(
        "--strict", action="store_true", help="exit 1 when the run has warnings (see the summary)"
    )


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
    pl.add_argument(
        "--free-body",
        metavar="PARTICLE",
        help="draw PARTICLE's free-body diagram instead (the run written with --forces)",
    )
    pl.add_argument("--at", type=float, metavar="T", help="the diagram's time (s): the nearest")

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

    w = sub.add_parser(
        "warm", help="compile the kernels of the demo and the explorer now, once for this machine"
    )
    w.add_argument(
        "--only", choices=("demo", "explorer"), help="the kernels of one of the two only"
    )

    e = sub.add_parser("examples", help="list the built-in scenarios, or print one as TOML")
    e.add_argument("name", nargs="?", help="scenario to print")

    sv = sub.add_parser("serve", help="the explorer: the chapter live in a browser")
    sv.add_argument(
        "--port", type=int, default=8000, help="port to listen on (default 8000; 0: any free port)"
    )
    sv.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to listen on (default 127.0.0.1: this machine only)",
    )
    sv.add_argument("--no-browser", action="store_true", help="do not open a browser")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``vecmech`` command; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        commands = {
            "run": cmd_run,
            "resume": cmd_resume,
            "sweep": cmd_sweep,
            "plot": cmd_plot,
            "demo": cmd_demo,
            "examples": cmd_examples,
            "serve": cmd_serve,
            "warm": cmd_warm,
        }
        return commands[args.command](args)
    except BrokenPipeError:  # output piped into `head` and the like
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:  # before a run started, or while the demo draws
        global _interrupted
        _interrupted = True
        sys.stderr.write("vecmech: interrupted\n")
        return 130
    except ValidationError as exc:
        return fail(str(exc), 2)
    except OSError as exc:  # a read-only or full disk, a file where a directory goes
        where = f" ({exc.filename})" if exc.filename else ""
        return fail(f"{exc.strerror or exc}{where}", 1)
    except MemoryError:
        return fail('out of memory: a smaller problem, or record = "ends"', 1)
    finally:
        release()


def entry() -> NoReturn:
    """The process's entry (the ``vecmech`` command and ``python -m vecmech``):
    :func:`main`'s exit status as the process's.

    When a KeyboardInterrupt that :func:`main` caught had passed through code
    that CPython ran on behalf of a C caller (an import, say), CPython still
    counts it unhandled and ends the process by SIGINT at exit; so after such a
    Ctrl-C the streams are flushed and the process exits with the status itself
    (nothing else is open then: no run had started).
    """
    status = main()
    if _interrupted:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    raise SystemExit(status)


if __name__ == "__main__":  # pragma: no cover
    entry()

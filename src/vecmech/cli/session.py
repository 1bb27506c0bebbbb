"""One run's outputs as it goes: trajectory chunks, checkpoints, stop signals, the final files."""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import partial
from pathlib import Path
from typing import Any

from ..errors import SimulationError, ValidationError
from .files import plot_run, to_json, write_atomic, write_tables
from .printing import Progress, fail, plural, print_summary


class Session:
    """Output of one run as it goes: trajectory chunks, checkpoints, Ctrl-C.

    With a CSV trajectory, recorded rows are appended in chunks while the run goes,
    so a killed run leaves every completed chunk readable; checkpoints (optional)
    make it resumable; Ctrl-C stops at the next step boundary.
    """

    CHUNK = 512  # recorded rows per appended chunk

    def __init__(
        self,
        out: Path | None,
        fmt: str,
        scenario_text: str,
        every: tuple[str, float] | None,
        caught: list[int] | None = None,
    ) -> None:
        self.out, self.fmt, self.text, self.every = out, fmt, scenario_text, every
        self.rows = 0  # recorded instants already in trajectory.csv
        self.next_t = every[1] if every and every[0] == "time" else math.inf
        #: the stop signals caught so far (see :func:`stop_signals`)
        self.caught: list[int] = [] if caught is None else caught
        self.stream = out is not None and fmt == "csv"
        #: whether to write the free-body diagrams' table (``--forces``)
        self.forces = False

    @property
    def interrupted(self) -> bool:
        """Whether a stop signal came."""
        return bool(self.caught)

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

        from ..result import trajectory_columns
        from ..tables import write_csv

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
        from ..result import trajectory_columns
        from ..tables import write_csv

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
        from ..checkpoint import write_checkpoint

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
        from ..tables import write_csv

        summary: dict[str, Any] = result.summary()
        if self.out is None:
            return summary
        tables = {}
        if self.stream:
            self.flush(result.names, result.t, result.x, result.v)
            tables["trajectory"] = "trajectory.csv"
        tables.update(
            write_tables(self.out, result, self.fmt, trajectory=not self.stream, forces=self.forces)
        )
        write_csv(self.out / "ledger.csv", result.ledger_columns())
        summary["tables"] = {**tables, "ledger": "ledger.csv"}
        write_atomic(self.out / "summary.json", to_json(summary))
        return summary


def parse_every(text: str | None) -> tuple[str, float] | None:
    if text is None:
        return None
    from ..units import to_si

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


@contextmanager
def stop_signals() -> Iterator[list[int]]:
    """SIGINT, SIGTERM and SIGHUP, while the block runs, append their number to the
    list it yields instead of ending the process: a run polls it (its
    :class:`Session`'s ``caught``) and stops at its next step boundary (a
    compiled run within 20 ms of its poll, and a kernel still compiling is not
    waited for). Installed before the scenario is read, so a signal at any moment
    of a run stops it alike."""
    import signal

    caught: list[int] = []

    def on_signal(signum: int, frame: Any) -> None:
        caught.append(signum)

    previous = {}
    for name in _STOP_SIGNALS:
        if hasattr(signal, name):
            sig = getattr(signal, name)
            previous[sig] = signal.signal(sig, on_signal)
    try:
        yield caught
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def execute_run(session: Session, go: Callable[..., Any], args: argparse.Namespace) -> int:
    """Run to the end (or a stop signal, or failure) and write and print what there is.

    A stop signal (see :func:`stop_signals`) stops the run; what was computed is
    written, then the exit status is 128 + the signal's number. A signal that
    comes once the run is over changes nothing: the files are written in full and
    a finished run exits 0.
    """
    import numpy as np

    bar = Progress(not (args.quiet or args.json))
    with np.errstate(all="ignore"):  # a failing run says so in one line
        return _finish_run(session, partial(go, bar), args, bar)


def _finish_run(session: Session, go: Callable[[], Any], args: argparse.Namespace, bar: Any) -> int:
    try:
        result = go()
    except SimulationError as exc:
        if exc.result is not None:
            session.finish(exc.result)
        return fail(f"simulation failed: {exc}", 1)
    finally:
        bar.close()
    summary = session.finish(result)
    out = session.out
    if out is not None and getattr(args, "plot", False):
        plot_run(result, out)
    if args.json:
        sys.stdout.write(to_json(summary))
    else:
        print_summary(summary)
        if out is not None:
            files = ", ".join(["summary.json", *summary["tables"].values()])
            sys.stdout.write(f"  wrote {files} to {out}\n")
            if getattr(args, "plot", False):
                sys.stdout.write(f"  drew {out / 'figures.png'}\n")
    for warning in summary["warnings"]:
        sys.stderr.write(f"vecmech: warning: {warning}\n")
    if result.status == "interrupted":
        sys.stderr.write(f"vecmech: {result.message}\n")
        return 128 + (session.caught[0] if session.caught else 2)
    if summary["warnings"] and getattr(args, "strict", False):
        return fail(f"--strict: the run has {plural(len(summary['warnings']), 'warning')}", 1)
    return 0


def drive(run: Any, bar: Any) -> Any:
    """Run the numpy driver with a progress bar."""
    run.progress = bar
    return run.run()

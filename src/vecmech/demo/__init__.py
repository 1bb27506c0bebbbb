"""``vecmech demo``: the chapter "Vectors in physics", end to end, with the library.

Every section of the chapter is recomputed through the public API, beside what
the chapter's method gives and what an exact treatment gives
(:mod:`.sections`, on the problems of :mod:`.problems`); :mod:`.figures` draws
them and :mod:`.page` writes the rest. The output directory receives PNG
figures, four GIF animations, ``summary.json`` with every number printed, and
``index.html``, a page that shows it all offline.
"""

from __future__ import annotations

import sys
import time
from functools import partial
from pathlib import Path
from typing import Any

from ..workers import interruptible, pool
from .sections import CHAPTER, READS_EARLIER, SECTIONS, Section

__all__ = ["CHAPTER", "compute_section", "run_demo"]


def run_demo(
    out: str | Path = "vecmech-demo", *, quiet: bool = False, processes: int | None = None
) -> dict[str, Any]:
    """Run the whole chapter demo into ``out``; returns the summary dict.

    The sections are computed in ``processes`` worker processes (default: one a
    core, at most two; 1 computes them all here), which also compile their kernels
    side by side on a machine that has none cached; this process draws each
    section's figures, in the chapter's order, as its data arrives. Prints a line
    per section as it goes (not with ``quiet``): the time of its computation and
    of its figures. Then the table of the chapter's numbers beside vecmech's and
    what was written.
    """
    import matplotlib

    from .figures import ANIMATIONS
    from .page import table, write

    matplotlib.use("Agg")
    start = time.perf_counter()
    path = Path(out)
    path.mkdir(parents=True, exist_ok=True)
    done, figures = interruptible(partial(_sections, path, quiet, processes))
    summary: dict[str, Any] = {}
    rows = []
    for sec in done.values():
        summary.update(sec.summary)
        rows += sec.rows
    elapsed = time.perf_counter() - start
    write(path, summary, rows, figures, elapsed)
    if not quiet:
        sys.stdout.write("\n")
    sys.stdout.write(table(rows) + "\n")
    sys.stdout.write(
        f"\nwrote {len(figures)} figures, {len(ANIMATIONS)} animations, summary.json and "
        f"index.html to {path} "
        f"in {elapsed:.1f} s\n"
    )
    return summary


def _sections(
    path: Path, quiet: bool, processes: int | None
) -> tuple[dict[str, Section], list[Any]]:
    """Every section computed (in the workers, but for those that read earlier
    ones) and its figures drawn into ``path``, in the chapter's order."""
    from .figures import FIGURES

    done: dict[str, Section] = {}
    figures = []
    with pool(processes) as workers:
        pending = {
            key: workers.apply_async(compute_section, (key,))
            for key, _, _ in SECTIONS
            if workers is not None and key not in READS_EARLIER
        }
        for key, label, compute in SECTIONS:
            t0 = time.perf_counter()
            if key in pending:
                done[key], took = pending[key].get()
            else:
                done[key] = compute(done)
                took = time.perf_counter() - t0
            t1 = time.perf_counter()
            figures += FIGURES[key](done[key].data, path)
            if not quiet:
                drawn = time.perf_counter() - t1
                sys.stdout.write(f"  {label:<18} {took:5.1f} s, figures {drawn:4.1f} s\n")
                sys.stdout.flush()
    return done, figures


def compute_section(key: str) -> tuple[Section, float]:
    """Section ``key`` computed (in a worker process), and the seconds it took."""
    t0 = time.perf_counter()
    compute = next(fn for k, _, fn in SECTIONS if k == key)
    return compute({}), time.perf_counter() - t0

"""The demo's outputs besides the figures: ``summary.json``, the offline page
``index.html`` and the text table printed at the end."""

from __future__ import annotations

import html
import json
from pathlib import Path
from typing import Any

from .figures import ANIMATIONS, Figure
from .sections import CHAPTER, Row

__all__ = ["page", "table", "write"]

_HEADER: Row = ("quantity", "chapter", "vecmech", "exact")


def write(
    out: Path, summary: dict[str, Any], rows: list[Row], figures: list[Figure], elapsed: float
) -> dict[str, Any]:
    """Complete ``summary`` with the table and the file lists, and write
    ``summary.json`` (atomically) and ``index.html`` into ``out``; returns it."""
    summary["chapter_printed"] = CHAPTER
    summary["table"] = [
        {"quantity": q, "chapter": c, "vecmech": o, "exact": e} for q, c, o, e in rows
    ]
    summary["figures"] = [f for f, _, _ in figures]
    summary["animations"] = list(ANIMATIONS)
    summary["elapsed_s"] = elapsed
    tmp = out / ".summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2, default=float) + "\n")
    tmp.replace(out / "summary.json")
    (out / "index.html").write_text(page(rows, figures))
    return summary


def page(rows: list[Row], figures: list[Figure]) -> str:
    """The offline page: the table, the animations, every figure."""
    e = html.escape
    lines = "\n".join(
        f"<tr><td>{e(q)}</td><td>{e(c)}</td><td>{e(o)}</td><td>{e(x)}</td></tr>"
        for q, c, o, x in rows
    )
    figs = "\n".join(
        f'<figure><h2>{e(t)}</h2><img src="{e(f)}" alt="{e(t)}"><figcaption>{e(c)}'
        "</figcaption></figure>"
        for f, t, c in figures
    )
    gifs = "\n".join(
        f'<figure><img src="{g}" alt="{g}"><figcaption>{g}</figcaption></figure>'
        for g in ANIMATIONS
    )
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<title>vecmech: Vectors in physics, end to end</title>
<style>
body {{ font-family: sans-serif; max-width: 1200px; margin: 2em auto; padding: 0 1em; }}
table {{ border-collapse: collapse; margin: 1em 0; }}
td, th {{ border: 1px solid #bbb; padding: 4px 10px; text-align: left; }}
th {{ background: #eee; }}
img {{ max-width: 100%; border: 1px solid #ddd; }}
.gifs {{ display: flex; gap: 1em; flex-wrap: wrap; }}
.gifs img {{ width: 360px; }}
</style></head><body>
<h1>Vectors in physics, end to end</h1>
<p>Every number below was computed by vecmech. "Chapter" is what the chapter prints, with its
method (Euler-Cromer, stop at the first step below ground); "vecmech" is the same method
run by the library; "exact" is an exactly located event with velocity Verlet, an optimiser,
or the closed form.</p>
<table><tr><th>quantity</th><th>chapter</th><th>vecmech</th><th>exact</th></tr>
{lines}
</table>
<h2>Animations</h2>
<div class="gifs">{gifs}</div>
{figs}
<p>All numbers: <a href="summary.json">summary.json</a>.</p>
</body></html>
"""


def table(rows: list[Row]) -> str:
    """The table as aligned text columns, with a rule under the header."""
    every = [_HEADER, *rows]
    widths = [max(len(r[i]) for r in every) for i in range(4)]
    lines = []
    for r in every:
        lines.append("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip())
        if r is _HEADER:
            lines.append("  ".join("-" * w for w in widths))
    return "\n".join(lines)

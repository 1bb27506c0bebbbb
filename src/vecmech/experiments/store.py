"""A sweep's output directory: its manifest, the chunks written as runs finish (so a
stopped sweep resumes), and the final tables."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..errors import ValidationError
from .figure import draw_figure
from .grid import si_value
from .runs import Metric


def frame(rows: list[dict[str, Any]], paths: list[str], grid: list[list[Any]]) -> Any:
    import pandas as pd

    rows = sorted(rows, key=lambda r: int(r["run"]))
    out = []
    for r in rows:
        vals = grid[int(r["run"])]
        out.append(
            {
                "run": int(r["run"]),
                **{p: si_value(p, v) for p, v in zip(paths, vals, strict=True)},
                **{k: v for k, v in r.items() if k != "run"},
            }
        )
    df = pd.DataFrame(out)
    return df


# -- output -------------------------------------------------------------------------------
_MANIFEST = "sweep-manifest.json"


_OUTPUTS = ("runs.parquet", "runs.csv", "sweep.json", "sweep.png", _MANIFEST)


def make_manifest(
    base: Mapping[str, Any],
    spec: Mapping[str, list[Any]],
    zipped: bool,
    extra: Mapping[str, Metric],
    runs: int,
) -> dict[str, Any]:
    """What a sweep directory holds: enough to tell one sweep from any other."""
    from .. import __version__

    canonical = json.dumps(base, sort_keys=True, default=str).encode()
    return {
        "vecmech": __version__,
        "scenario_sha256": hashlib.sha256(canonical).hexdigest(),
        "params": {p: [str(v) for v in vals] for p, vals in spec.items()},
        "zipped": zipped,
        "metrics": sorted(extra),
        "runs": runs,
    }


def previous_mode(outdir: Path | None) -> str | None:
    """How the sweep in ``outdir`` ran (``batch``, ``serial``, ``dask``), if it says."""
    try:
        meta = json.loads((outdir / "sweep.json").read_text(encoding="utf-8")) if outdir else {}
    except (OSError, ValueError):
        return None
    mode = meta.get("mode") if isinstance(meta, dict) else None
    return mode if isinstance(mode, str) else None


def claim(outdir: Path, manifest: dict[str, Any], force: bool) -> list[dict[str, Any]]:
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
        raise ValidationError("out", f"{str(outdir)!r} exists and is not a directory")
    if path.exists():
        try:
            held = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            held = {}
        differs = [k for k in manifest if held.get(k) != manifest[k]]
        if differs:
            what = {"scenario_sha256": "the scenario"}.get(differs[0], differs[0])
            raise ValidationError(
                "out",
                f"{str(outdir)!r} holds a different sweep ({what} differs); pass force=True "
                "to start afresh there, or choose another out",
            )
        return _read_chunks(outdir)
    if not force and outdir.is_dir() and any(outdir.iterdir()):
        raise ValidationError(
            "out",
            f"{str(outdir)!r} is not empty and holds no sweep of this kind; pass force=True to "
            "start afresh there, or choose another out",
        )
    outdir.mkdir(parents=True, exist_ok=True)
    tmp = outdir / f".{_MANIFEST}.tmp"
    tmp.write_text(json.dumps(manifest, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, path)
    return []


def write_chunk(outdir: Path | None, rows: list[dict[str, Any]]) -> None:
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


def finish(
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
    draw_figure(outdir, df, paths, target or "range", optimum)

"""A sweep's figure: the metric against the swept parameters."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from ..plot import legend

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


def draw_figure(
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
        legend(ax)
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

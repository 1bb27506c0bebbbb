"""Optimising a metric over one swept parameter (a bounded scalar search, SciPy)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import SimulationError
from .grid import apply_values, value_like
from .runs import Metric, run_one


def optimise_metric(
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
        vals = [value_like(tp, float(x)) for tp, x in zip(templates, xs, strict=True)]
        row = run_one(apply_values(base, paths, vals), extra)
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

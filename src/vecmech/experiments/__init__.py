"""Experiments over many runs: parameter sweeps and optimisation, local or on Dask.

:func:`sweep` (in :mod:`.sweep`) sets numbers inside a scenario over a grid
(:mod:`.grid`), runs every point (:mod:`.runs`: as one compiled batch where the
engine rule allows, else chunks of runs, serially or on Dask), writes its
output directory as it goes (:mod:`.store`), optimises a metric
(:mod:`.optimise`) and draws its figure (:mod:`.figure`). ``vecmech.sweep`` is
the same API at its first path.
"""

from __future__ import annotations

from .grid import parse_spec
from .runs import METRICS, Metric, metric_unit
from .sweep import sweep

__all__ = ["METRICS", "Metric", "metric_unit", "parse_spec", "sweep"]

"""Parameter sweeps at their public path: :func:`sweep` and :func:`parse_spec` of
:mod:`vecmech.experiments` (where they are written)."""

from __future__ import annotations

from .experiments import METRICS, Metric, parse_spec, sweep

__all__ = ["METRICS", "Metric", "parse_spec", "sweep"]

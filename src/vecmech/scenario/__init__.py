"""Scenario files: TOML, validated in full before anything runs.

:mod:`.schema` holds the file's tables and keys (pydantic models, every number
a plain SI number or a quantity string with units); :mod:`.build` reads a file
into a :class:`Scenario` and builds from it the objects the Python API takes,
and the :class:`~vecmech.engine.Problem`.
"""

from __future__ import annotations

from .build import MAX_SHOTS, Scenario, Setup, load
from .schema import ScenarioSpec

__all__ = ["MAX_SHOTS", "Scenario", "ScenarioSpec", "Setup", "load"]

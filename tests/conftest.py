"""Shared helpers for the test suite."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from vecmech.examples import example_path


@pytest.fixture
def example():
    """Path of a built-in example scenario by name."""
    return lambda name: Path(example_path(name))


class Warming:
    """A stand-in for the explorer's warm-up that says it is compiling until its
    ``compiling`` is set to False (it compiles nothing)."""

    def __init__(self) -> None:
        self.compiling = True

    def engine(self) -> str:
        return "numpy" if self.compiling else "auto"

    def status(self) -> dict[str, object]:
        return {"compiling": self.compiling, "parts_done": 1, "parts": 4, "elapsed_s": 30.0,
                "remaining_s": 90.0, "engine": self.engine(), "failed": ""}  # fmt: skip


@pytest.fixture
def warming():
    """A :class:`Warming` warm-up, compiling."""
    return Warming()


@pytest.fixture(autouse=True)
def _close_figures():
    """Every figure a test drew is closed after it (where pyplot was imported)."""
    yield
    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")

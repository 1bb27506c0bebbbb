"""Shared helpers for the test suite, and the order its files start in."""

from __future__ import annotations

from pathlib import Path

import pytest

from vecmech.examples import example_path

#: The files that compile the most kernel variants on an empty kernel cache
#: (minutes each on two cores), heaviest first. They are collected first, so that
#: the workers (``--dist loadfile``: a file a worker, in collection order) start
#: on them side by side rather than one after the other at the end.
HEAVY_FIRST = ("test_fan_walls.py", "test_fan.py", "test_sweep.py", "test_cli_scale.py")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    rank = {name: k for k, name in enumerate(HEAVY_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # (stable)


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

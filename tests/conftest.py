"""Shared helpers for the test suite."""

from __future__ import annotations

from pathlib import Path

import pytest

from vecmech.examples import example_path


@pytest.fixture
def example():
    """Path of a built-in example scenario by name."""
    return lambda name: Path(example_path(name))

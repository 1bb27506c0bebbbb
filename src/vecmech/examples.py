"""Built-in example scenarios, shipped as TOML files inside the package."""

from __future__ import annotations

from importlib import resources

__all__ = ["describe", "example_names", "example_path", "example_text"]


def _dir() -> resources.abc.Traversable:
    return resources.files("vecmech") / "scenarios"


def example_names() -> list[str]:
    """Names of the built-in scenarios, sorted."""
    return sorted(
        p.name.removesuffix(".toml") for p in _dir().iterdir() if p.name.endswith(".toml")
    )


def example_text(name: str) -> str:
    """The TOML text of one built-in scenario."""
    if name not in example_names():
        raise KeyError(f"no example named {name!r}; known: {', '.join(example_names())}")
    return (_dir() / f"{name}.toml").read_text(encoding="utf-8")


def example_path(name: str) -> str:
    """Filesystem path of one built-in scenario (for ``vecmech run``)."""
    example_text(name)
    return str(_dir() / f"{name}.toml")


def describe(name: str) -> str:
    """The first comment line of a scenario: what it shows."""
    first = example_text(name).splitlines()[0]
    return first.lstrip("# ").strip()

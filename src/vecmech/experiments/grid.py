"""A sweep's parameters: paths into a scenario, value specs, and the grid of values."""

from __future__ import annotations

import copy
import difflib
import itertools
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ValidationError
from ..scenario import Scenario

_ARRAYS = ("particles", "launches", "forces", "events")


_TOKEN = re.compile(r"^([A-Za-z_][\w-]*|\d+)((?:\[\d+\])*)$")


# -- parameters ---------------------------------------------------------------------------
def parse_spec(spec: str) -> list[Any]:
    """``start:stop:count`` (inclusive; units allowed, ``5deg:85deg:81``) or a comma list.

    Values with units come back as quantity strings for the scenario to convert.
    """
    text = spec.strip()
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise ValidationError("params", f"a range is start:stop:count, got {spec!r}")
        try:
            count = int(parts[2])
        except ValueError:
            raise ValidationError("params", f"count must be an integer, got {parts[2]!r}") from None
        if count < 1:
            raise ValidationError("params", f"count must be at least 1, got {count}")
        (a, ua), (b, ub) = (_split_unit(p) for p in parts[:2])
        if ua != ub and ua and ub:
            from ..units import _registry

            try:
                b = float(_registry().Quantity(b, ub).to(ua).magnitude)
            except Exception as exc:
                raise ValidationError("params", f"{spec!r}: {exc}") from None
        unit = ua or ub
        vals = np.linspace(a, b, count)
        return [f"{float(v)!r} {unit}" if unit else float(v) for v in vals]
    out: list[Any] = []
    for piece in text.split(","):
        v, u = _split_unit(piece)
        out.append(f"{v!r} {u}" if u else v)
    if not out:
        raise ValidationError("params", f"no values in {spec!r}")
    return out


def _split_unit(text: str) -> tuple[float, str]:
    m = re.match(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$", text)
    if not m:
        raise ValidationError("params", f"cannot read a number from {text!r}")
    return float(m.group(1)), m.group(2)


def locate(data: dict[str, Any], path: str) -> tuple[Any, Any]:
    """(container, key) of the number at ``path`` inside a scenario dict."""
    tokens = path.split(".")
    node: Any = data
    where = ""
    i = 0
    while i < len(tokens):
        m = _TOKEN.match(tokens[i])
        if not m:
            raise ValidationError(path, f"cannot read path component {tokens[i]!r}")
        key, idx = m.group(1), [int(j) for j in re.findall(r"\[(\d+)\]", m.group(2))]
        if isinstance(node, dict) and where == "" and key in _ARRAYS:
            items = node.get(key, [])
            if i + 1 >= len(tokens):
                raise ValidationError(path, f"name one of the {key} after {key!r}")
            sel = tokens[i + 1]
            names = [str(it.get("name", it.get("kind", ""))) for it in items]
            if sel.isdigit() and int(sel) < len(items):
                node = items[int(sel)]
            elif sel in names:
                node = items[names.index(sel)]
            else:
                close = difflib.get_close_matches(sel, names, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise ValidationError(path, f"no {key[:-1]} named {sel!r}{hint}")
            where = f"{key}.{sel}"
            i += 2
            continue
        if not isinstance(node, dict):
            raise ValidationError(path, f"{where or 'the scenario'} has no key {key!r}")
        if i == len(tokens) - 1:
            if not idx:
                return node, key
            if key not in node or not isinstance(node[key], list):
                raise ValidationError(path, f"{where or key} has no list {key!r}")
            lst = node[key]
            for j in idx[:-1]:
                lst = lst[j]
            if idx[-1] >= len(lst):
                raise ValidationError(path, f"index {idx[-1]} out of range for {key!r}")
            return lst, idx[-1]
        if key not in node:
            close = difflib.get_close_matches(key, list(node), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValidationError(path, f"{where or 'the scenario'} has no {key!r}{hint}")
        node = node[key]
        where = f"{where}.{key}" if where else key
        i += 1
    raise ValidationError(path, "the path names a table, not a number")


def apply_values(
    base: dict[str, Any], paths: Sequence[str], values: Sequence[Any]
) -> dict[str, Any]:
    """A copy of ``base`` with each of ``paths`` set to its value."""
    data = copy.deepcopy(base)
    for path, val in zip(paths, values, strict=True):
        node, key = locate(data, path)
        node[key] = val
    return data


# -- the sweep ----------------------------------------------------------------------------
def make_grid(params: Mapping[str, Sequence[Any]], zipped: bool) -> list[list[Any]]:
    lists = [list(v) for v in params.values()]
    if zipped:
        if len({len(v) for v in lists}) > 1:
            raise ValidationError(
                "zipped",
                "zipped parameters need lists of equal length, got "
                + ", ".join(str(len(v)) for v in lists),
            )
        return [list(t) for t in zip(*lists, strict=True)]
    return [list(t) for t in itertools.product(*lists)]


def base_dict(scenario: Scenario | str | Path | Mapping[str, Any]) -> dict[str, Any]:
    import tomllib

    if isinstance(scenario, Scenario):
        return copy.deepcopy(scenario.data)
    if isinstance(scenario, Mapping):
        return copy.deepcopy(dict(scenario))
    text = Path(scenario).read_text(encoding="utf-8")
    return tomllib.loads(text)


def si_value(path: str, value: Any) -> float:
    """A parameter value in SI (angles in degrees are kept in degrees for reading)."""
    if isinstance(value, str):
        v, unit = _split_unit(value)
        if unit in ("deg", "degree", "degrees"):
            return v
        from ..units import _registry

        return float(_registry().Quantity(value).to_base_units().magnitude)
    return float(value)


def value_like(template: Any, x: float) -> Any:
    if isinstance(template, str):
        _, unit = _split_unit(template)
        return f"{x!r} {unit}" if unit else x
    return x

"""The scenario file reference, made from the schema itself: every table and key,
its value, default and meaning (:mod:`.schema`, and each force kind's :class:`Key`
in :data:`vecmech.forces.KINDS`), as Markdown for the documentation.

Nothing here is written by hand, so the reference cannot drift from what a file
may say: a key without a description fails the test suite.
"""

from __future__ import annotations

import types
import typing
from typing import Any, Literal, Union

from pydantic import BaseModel

from ..forces import KINDS, Key
from ..units import DIMENSIONS
from .schema import (
    BoundarySpec,
    CollisionsSpec,
    ConstraintSpec,
    EventSpec,
    GasSpec,
    LaunchSpec,
    PairSpec,
    ParticleSpec,
    RangeSpec,
    ShapeSpec,
    SimulationSpec,
    _Quantity,
)

__all__ = ["TABLES", "force_rows", "markdown", "table_rows"]

#: The tables of a scenario file, in the reference's order: (heading, model).
TABLES: tuple[tuple[str, type[BaseModel]], ...] = (
    ("[simulation]", SimulationSpec),
    ("[[particles]]", ParticleSpec),
    ("[[launches]]", LaunchSpec),
    ("a range: {from, to, count}", RangeSpec),
    ("[[gas]]", GasSpec),
    ("[[events]]", EventSpec),
    ("[boundary]", BoundarySpec),
    ("[collisions]", CollisionsSpec),
    ("[[collisions.pairs]]", PairSpec),
    ("[[constraints]]", ConstraintSpec),
    ("a surface's shape = {kind, ...}", ShapeSpec),
)


def _unit(kind: str, plural: bool = False) -> str:
    if kind == "angle":
        return "angles with a unit" if plural else "an angle with a unit"
    noun = "numbers" if plural else "a number"
    si = DIMENSIONS[kind][1]
    return noun if si == "1" else f"{noun} in {si}"


def _toml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    return repr(value)


def _value(annotation: Any, metadata: Any = (), plural: bool = False) -> str:
    """A type annotation of the schema (with a field's metadata) in words."""
    for meta in metadata:
        func = getattr(meta, "func", None)
        if isinstance(func, _Quantity):
            return _unit(func.kind, plural)
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin is typing.Annotated:
        return _value(args[0], annotation.__metadata__, plural)
    if origin in (Union, types.UnionType):
        parts = [_value(a, plural=plural) for a in args if a is not type(None)]
        return " or ".join(dict.fromkeys(parts))
    if origin is Literal:
        return ", ".join(f"`{_toml(a)}`" for a in args)
    if origin is list:
        return f"a list of {_value(args[0], plural=True)}"
    if origin is dict:
        return "a table of name lists"
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return "tables" if plural else "a table"
    names = {str: "string", int: "integer", float: "number", bool: "true or false"}
    word = names.get(annotation, "value")
    if word == "true or false":
        return word
    return f"{word}s" if plural else f"an {word}" if word == "integer" else f"a {word}"


def _default(field: Any) -> str:
    if field.is_required():
        return "required"
    if field.default is None or field.default == []:
        return ""
    return f"`{_toml(field.default)}`"


def table_rows(model: type[BaseModel]) -> list[tuple[str, str, str, str]]:
    """``(key, value, default, meaning)`` for each key of a schema table."""
    rows = []
    for name, field in model.model_fields.items():
        rows.append(
            (
                field.alias or name,
                _value(field.annotation, field.metadata),
                _default(field),
                field.description or "",
            )
        )
    return rows


def _key_value(key: Key) -> str:
    if key.quantity == "name":
        return "a particle name"
    if key.quantity == "names":
        return "two particle names"
    if key.quantity == "choice":
        return "a word"
    return f"a vector of {_unit(key.quantity, plural=True)}" if key.vector else _unit(key.quantity)


def force_rows(kind: str) -> list[tuple[str, str, str, str]]:
    """``(key, value, default, meaning)`` for each key of a ``[[forces]]`` kind."""
    cls = KINDS[kind]
    rows = [("name", "a string", "", "its name in the work ledger (default: the kind)")]
    if cls.selectable:
        rows.append(("particles", "a list of strings", "", "only these particles (default: all)"))
    for name, key in cls.keys.items():
        default = "" if key.default is None else f"`{_toml(key.default)}`"
        if key.required:
            default = "required"
        rows.append((name, _key_value(key), default, key.doc))
    return rows


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


def _sentence(doc: str) -> str:
    doc = " ".join(doc.split())
    return doc[:1].upper() + doc[1:]


def _table(rows: list[tuple[str, str, str, str]]) -> list[str]:
    out = ["| key | value | default | meaning |", "|---|---|---|---|"]
    out += [f"| `{k}` | {_cell(v)} | {d} | {_cell(m)} |" for k, v, d, m in rows]
    return out


def markdown() -> str:
    """The whole reference, one section a table and one a force kind."""
    out = [
        "Every number may be a plain number in SI units or a string with units",
        '(`"15 m/s"`, `"45 deg"`); an angle needs its unit. Unknown keys are refused',
        "with a suggestion.",
        "",
    ]
    for heading, model in TABLES:
        doc = (model.__doc__ or "").strip()
        if doc.startswith("``"):  # "``[table]``: what it is"
            doc = doc.split(": ", 1)[1]
        out += [f"## `{heading}`", "", _sentence(doc), "", *_table(table_rows(model)), ""]
    out += ["## `[[forces]]`", "", "Each force table has a `kind`; its other keys follow it.", ""]
    for kind, cls in KINDS.items():
        doc = (cls.__doc__ or "").strip().split("\n\n")[0].replace("\n", " ")
        out += [f'### `kind = "{kind}"`', "", doc, ""]
        out += [*_table(force_rows(kind)), ""]
    return "\n".join(out)

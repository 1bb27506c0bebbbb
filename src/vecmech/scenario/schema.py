"""The scenario schema: every table and key of a scenario file, as pydantic models.

Every number may be a plain SI number or a quantity string with units (see
:mod:`vecmech.units`); the force tables are made from the force registry
(:data:`vecmech.forces.KINDS`). Pydantic's errors become one
:class:`~vecmech.errors.ValidationError` naming the field.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Annotated, Any, Literal

import pydantic
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    model_validator,
)

from ..errors import ValidationError
from ..forces import KINDS, Key
from ..integrators import integrator_names
from ..units import show, to_si


def _conv(kind: str) -> Callable[[Any], float]:
    def convert(value: Any) -> float:
        return to_si(value, kind)

    return convert


Mass = Annotated[float, BeforeValidator(_conv("mass"))]


Length = Annotated[float, BeforeValidator(_conv("length"))]


Time = Annotated[float, BeforeValidator(_conv("time"))]


Velocity = Annotated[float, BeforeValidator(_conv("velocity"))]


Angle = Annotated[float, BeforeValidator(_conv("angle"))]


Number = Annotated[float, BeforeValidator(_conv("dimensionless"))]


class _Strict(BaseModel):
    """Rejects unknown keys with a suggestion."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True)

    @classmethod
    def _allowed(cls, data: Mapping[str, Any]) -> list[str]:
        out = []
        for name, f in cls.model_fields.items():
            out.append(f.alias or name)
        return out

    @model_validator(mode="before")
    @classmethod
    def _check_keys(cls, data: Any) -> Any:
        if not isinstance(data, Mapping):
            raise ValueError(f"expected a table, got {type(data).__name__} {show(data)}")
        allowed = cls._allowed(data)
        for key in data:
            if key not in allowed:
                close = difflib.get_close_matches(str(key), allowed, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise ValueError(
                    f"unknown key {show(key)}{hint} (valid keys: {', '.join(allowed)})"
                )
        return data


class SimulationSpec(_Strict):
    dimensions: Literal[1, 2, 3] = 2
    method: str = "verlet"
    dt: Time
    t_end: Time | None = None
    max_steps: int | None = Field(default=None, ge=0)
    rtol: Number = 1e-6
    atol: Number = 1e-9
    epsilon: Number = 1e-9
    record_every: int = Field(default=1, ge=1)
    record: Literal["steps", "ends"] = "steps"
    max_energy_error: Number | None = None
    max_energy_drift: Number | None = None  # the older name of max_energy_error
    timeout: Time | None = None

    @model_validator(mode="after")
    def _check(self) -> SimulationSpec:
        if self.method not in integrator_names():
            close = difflib.get_close_matches(self.method, integrator_names(), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValueError(
                f"method: unknown method {self.method!r}, expected one of "
                f"{', '.join(integrator_names())}{hint}"
            )
        if not (math.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"dt: must be a positive finite number of seconds, got {self.dt}")
        if self.t_end is None and self.max_steps is None:
            raise ValueError("t_end: give `t_end`, `max_steps` or both")
        if self.t_end is not None and not (math.isfinite(self.t_end) and self.t_end >= 0):
            raise ValueError(f"t_end: must be a non-negative finite time, got {self.t_end}")
        if self.max_energy_error is not None and self.max_energy_drift is not None:
            raise ValueError(
                "max_energy_error: give max_energy_error or its older name max_energy_drift, "
                "not both"
            )
        for name in ("rtol", "atol", "epsilon", "max_energy_error", "max_energy_drift", "timeout"):
            val = getattr(self, name)
            if val is not None and not (math.isfinite(val) and val > 0):
                raise ValueError(f"{name}: must be a positive finite number, got {val}")
        return self


class ParticleSpec(_Strict):
    name: str | None = None
    mass: Mass
    charge: Annotated[float, BeforeValidator(_conv("charge"))] = 0.0
    radius: Length = 0.0
    position: list[Length] | None = None
    velocity: list[Velocity] | None = None
    speed: Velocity | None = None
    angle: Angle | None = None


class RangeSpec(_Strict):
    from_: Any = Field(alias="from")
    to: Any
    count: int = Field(ge=1)


def _one_or_range(value: Any) -> str:
    return "range" if isinstance(value, Mapping) else "value"


def _or_range(kind: Any) -> Any:
    """A number (a quantity of ``kind``) or a ``{from, to, count}`` table: a table is
    checked as a range only, so its errors name its own keys."""
    return Annotated[
        Annotated[kind, Tag("value")] | Annotated[RangeSpec, Tag("range")],
        Discriminator(_one_or_range),
    ]


class LaunchSpec(_Strict):
    name: str = "shot"
    mass: Mass
    radius: Length = 0.0
    position: list[Length] | None = None
    speed: _or_range(Velocity)  # type: ignore[valid-type]
    angle: _or_range(Angle)  # type: ignore[valid-type]


class GasSpec(_Strict):
    name: str = "disk"
    count: int = Field(ge=1, le=10**7)
    packing: Number
    mass: Mass
    speed: Velocity
    seed: int = Field(default=0, ge=0)


class _ForceTable(_Strict):
    kind: str
    name: str | None = None
    particles: list[str] | None = None

    @classmethod
    def _allowed(cls, data: Mapping[str, Any]) -> list[str]:
        kind = data.get("kind")
        if not isinstance(kind, str) or kind not in KINDS:
            kinds = ", ".join(KINDS)
            close = difflib.get_close_matches(str(kind), list(KINDS), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValueError(
                f"kind: unknown force kind {show(kind)}, expected one of {kinds}{hint}"
            )
        cls_ = KINDS[kind]
        common = {"kind", "name"} | ({"particles"} if cls_.selectable else set())
        missing = sorted(k for k, key in cls_.keys.items() if key.required and k not in data)
        if missing:
            raise ValueError(f"{missing[0]}: is required for a {kind} force")
        return sorted(common | set(cls_.keys))


def _key_field(key: Key) -> tuple[Any, Any]:
    """The pydantic field of a force's scenario key: its type and default."""
    if key.quantity == "name":
        return str | None, None
    if key.quantity == "names":
        return list[str] | None, None
    if key.quantity == "choice":
        return str | None, None
    number = Annotated[float, BeforeValidator(_conv(key.quantity))]
    if key.vector:
        return list[number] | None, None
    if key.default is not None:
        return number, key.default
    return number | None, None


def _force_spec() -> type[_ForceTable]:
    """The schema of a ``[[forces]]`` table: the keys of every registered force (a key
    two forces share must mean the same quantity)."""
    fields: dict[str, tuple[Any, Any]] = {}
    seen: dict[str, Key] = {}
    for cls_ in KINDS.values():
        for name, key in cls_.keys.items():
            if name in seen and (seen[name].quantity, seen[name].vector) != (
                key.quantity,
                key.vector,
            ):
                raise TypeError(f"force key {name!r} is declared as two quantities")
            seen[name] = key
            fields.setdefault(name, _key_field(key))
    return pydantic.create_model("ForceSpec", __base__=_ForceTable, **fields)  # type: ignore[call-overload, no-any-return]


if TYPE_CHECKING:
    ForceSpec = _ForceTable
else:
    ForceSpec = _force_spec()


class EventSpec(_Strict):
    name: str
    kind: Literal["plane"] = "plane"
    axis: Literal["x", "y", "z"] | None = None
    normal: list[Number] | None = None
    value: Length = 0.0
    direction: Literal["down", "up", "both"] = "down"
    terminal: bool = False
    freeze: bool = False
    locate: Literal["exact", "step"] = "exact"
    particles: list[str] | None = None


class BoundarySpec(_Strict):
    kind: Literal["box"] = "box"
    min: list[Length]
    max: list[Length]
    restitution: Number = 1.0
    resolve: Literal["exact", "clamp"] = "exact"


class PairSpec(_Strict):
    groups: list[str] = Field(min_length=2, max_length=2)
    restitution: Number


class CollisionsSpec(_Strict):
    restitution: Number = 1.0
    particles: list[str] | None = None
    rest_fraction: Number = 1e-6
    groups: dict[str, list[str]] | None = None
    pairs: list[PairSpec] = []


class ShapeSpec(_Strict):
    """A surface's shape (:mod:`vecmech.shapes`): its keys by kind."""

    kind: Literal["plane", "sphere", "cylinder"]
    point: list[Length] | None = None
    normal: list[float] | None = None
    center: list[Length] | None = None
    axis: list[float] | None = None
    radius: Length | None = None


class ConstraintSpec(_Strict):
    kind: Literal["rod", "string", "pulley", "surface"]
    name: str | None = None
    particle: str | None = None
    anchor: list[Length] | None = None
    between: list[str] | None = None
    point: list[Length] | None = None
    length: Length | None = None
    shape: ShapeSpec | None = None
    side: Literal["outside", "inside"] | None = None
    unilateral: bool | None = None
    mu_s: float | None = None
    mu_k: float | None = None


class ScenarioSpec(_Strict):
    simulation: SimulationSpec
    particles: list[ParticleSpec] = []
    launches: list[LaunchSpec] = []
    gas: list[GasSpec] = []
    forces: list[ForceSpec] = []
    events: list[EventSpec] = []
    boundary: BoundarySpec | None = None
    collisions: CollisionsSpec | None = None
    constraints: list[ConstraintSpec] = []


def _loc(loc: tuple[int | str, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in ("function-after", "function-before", "function-plain", "value", "range"):
            continue  # validator wrappers and the tags of a number-or-range
        elif str(part).startswith(("float", "int", "list", "str", "bool", "RangeSpec")):
            continue  # union member tags
        else:
            out += ("." if out else "") + str(part)
    return out


def _from_pydantic(exc: pydantic.ValidationError) -> ValidationError:
    errs = exc.errors()
    # Prefer errors raised by our own validators, then the first one.
    errs.sort(key=lambda e: 0 if e["type"] == "value_error" else 1)
    e = errs[0]
    field = _loc(tuple(e["loc"]))
    msg = str(e["msg"]).removeprefix("Value error, ")
    if e["type"] == "missing":
        msg = "is required"
    elif e["type"] == "extra_forbidden":
        msg = "unknown key"
    if (
        ": " in msg
        and msg.split(": ", 1)[0].replace("_", "").isalnum()
        and " " not in msg.split(": ", 1)[0]
    ):
        sub, msg = msg.split(": ", 1)
        field = f"{field}.{sub}" if field else sub
    more = len(errs) - 1
    if more:
        msg += f" (and {more} more problem{'s' if more > 1 else ''})"
    return ValidationError(field, msg)

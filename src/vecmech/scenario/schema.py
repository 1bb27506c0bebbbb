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


class _Quantity:
    """The validator of a number of one unit kind (a key of
    :data:`vecmech.units.DIMENSIONS`): a plain SI number or a quantity string."""

    def __init__(self, kind: str) -> None:
        self.kind = kind

    def __call__(self, value: Any) -> float:
        return to_si(value, self.kind)


def _conv(kind: str) -> Callable[[Any], float]:
    return _Quantity(kind)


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
    """``[simulation]``: the space, the method, the step and the end."""

    dimensions: Literal[1, 2, 3] = Field(2, description="the dimension of space")
    method: str = Field(
        "verlet",
        description="the integrator: euler, euler-cromer, verlet, forest-ruth, rk4, rk45 or ias15",
    )
    dt: Time = Field(description="the step (the first step of an adaptive method)")
    t_end: Time | None = Field(None, description="the end time; give it, max_steps or both")
    max_steps: int | None = Field(default=None, ge=0, description="the most steps to take")
    rtol: Number = Field(1e-6, description="rk45's relative tolerance")
    atol: Number = Field(1e-9, description="rk45's absolute tolerance")
    epsilon: Number = Field(1e-9, description="ias15's step-size parameter")
    record_every: int = Field(
        default=1, ge=1, description="record every n-th step (the first and last always)"
    )
    record: Literal["steps", "ends"] = Field(
        "steps", description="'ends' keeps only the initial and final states"
    )
    max_energy_error: Number | None = Field(
        None, description="stop when the numerical energy error passes this fraction of the scale"
    )
    max_energy_drift: Number | None = Field(None, description="the older name of max_energy_error")
    timeout: Time | None = Field(None, description="stop after this much wall-clock time")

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
    """``[[particles]]``: one point mass."""

    name: str | None = Field(None, description="its name (default: p0, p1, ...)")
    mass: Mass = Field(description="its mass, positive")
    charge: Annotated[float, BeforeValidator(_conv("charge"))] = Field(
        0.0, description="its charge, read by the lorentz and coulomb forces"
    )
    radius: Length = Field(0.0, description="a sphere's radius for [collisions] (0: a point)")
    position: list[Length] | None = Field(None, description="its position (default: the origin)")
    velocity: list[Velocity] | None = Field(None, description="its velocity (or speed and angle)")
    speed: Velocity | None = Field(None, description="its speed, with angle (2-D)")
    angle: Angle | None = Field(None, description="its direction from the x axis, with speed")


class RangeSpec(_Strict):
    """A range of values, ``{from, to, count}`` (inclusive, evenly spaced)."""

    from_: Any = Field(alias="from", description="the first value (a number of the key's unit)")
    to: Any = Field(description="the last value (a number of the key's unit)")
    count: int = Field(ge=1, description="how many values")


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
    """``[[launches]]``: a fan of independent projectiles, ``name[0]``, ``name[1]``, ..."""

    name: str = Field("shot", description="the stem of the shots' names")
    mass: Mass = Field(description="each shot's mass")
    radius: Length = Field(0.0, description="each shot's radius")
    position: list[Length] | None = Field(None, description="the launch point")
    speed: _or_range(Velocity) = Field(  # type: ignore[valid-type]
        description="a speed, or a range {from, to, count}"
    )
    angle: _or_range(Angle) = Field(  # type: ignore[valid-type]
        description="an angle, or a range {from, to, count}"
    )


class GasSpec(_Strict):
    """``[[gas]]``: disks on a grid filling the ``[boundary]`` box (2-D)."""

    name: str = Field("disk", description="the stem of the disks' names")
    count: int = Field(ge=1, le=10**7, description="how many disks")
    packing: Number = Field(description="the disks' area over the box's")
    mass: Mass = Field(description="each disk's mass")
    speed: Velocity = Field(description="each disk's speed, in a random direction")
    seed: int = Field(default=0, ge=0, description="the seed of the directions")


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
    """``[[events]]``: a plane whose crossings are events."""

    name: str = Field(description="its name in the events")
    kind: Literal["plane"] = Field("plane", description="the kind of event")
    axis: Literal["x", "y", "z"] | None = Field(None, description="the plane's normal axis")
    normal: list[Number] | None = Field(None, description="or its normal, of any direction")
    value: Length = Field(0.0, description="where the plane lies along the axis or normal")
    direction: Literal["down", "up", "both"] = Field("down", description="which crossings count")
    terminal: bool = Field(False, description="the first crossing ends the run")
    freeze: bool = Field(False, description="a crossing stops that particle only")
    locate: Literal["exact", "step"] = Field(
        "exact", description="exact: inside the step; step: the chapter's rule"
    )
    particles: list[str] | None = Field(None, description="only these particles (default: all)")


class BoundarySpec(_Strict):
    """``[boundary]``: an axis-aligned box that the particles bounce inside."""

    kind: Literal["box"] = Field("box", description="the kind of boundary")
    min: list[Length] = Field(description="the lower corner")
    max: list[Length] = Field(description="the upper corner")
    restitution: Number = Field(1.0, description="the walls' restitution, in [0, 1]")
    resolve: Literal["exact", "clamp"] = Field(
        "exact", description="exact contacts, or the chapter's clamp rule"
    )


class PairSpec(_Strict):
    """``[[collisions.pairs]]``: the restitution between two groups."""

    groups: list[str] = Field(min_length=2, max_length=2, description="two group names")
    restitution: Number = Field(description="their restitution, in [0, 1]")


class CollisionsSpec(_Strict):
    """``[collisions]``: contacts between the particles that have a radius."""

    restitution: Number = Field(1.0, description="the normal restitution, in [0, 1]")
    particles: list[str] | None = Field(
        None, description="only these collide (a [[gas]] name: its disks)"
    )
    rest_fraction: Number = Field(
        1e-6, description="a bounce shorter than this fraction of dt ends at rest"
    )
    groups: dict[str, list[str]] | None = Field(
        None, description="named groups of particles, for [[collisions.pairs]]"
    )
    pairs: list[PairSpec] = Field([], description="the restitution of pairs of groups")


class ShapeSpec(_Strict):
    """A surface's shape (:mod:`vecmech.shapes`): its keys by kind."""

    kind: Literal["plane", "sphere", "cylinder"] = Field(description="the kind of shape")
    point: list[Length] | None = Field(None, description="a plane's point, a cylinder's")
    normal: list[float] | None = Field(None, description="a plane's outward normal")
    center: list[Length] | None = Field(None, description="a sphere's centre")
    axis: list[float] | None = Field(None, description="a cylinder's axis")
    radius: Length | None = Field(None, description="a sphere's or cylinder's radius")


class ConstraintSpec(_Strict):
    """``[[constraints]]``: a rod, string, pulley or surface."""

    kind: Literal["rod", "string", "pulley", "surface"] = Field(
        description="the kind of constraint"
    )
    name: str | None = Field(None, description="its name in the ledger and the tensions")
    particle: str | None = Field(None, description="the particle it holds (with anchor)")
    anchor: list[Length] | None = Field(None, description="a rod's or string's fixed end")
    between: list[str] | None = Field(None, description="or the two particles it joins")
    point: list[Length] | None = Field(None, description="a pulley's fixed point")
    length: Length | None = Field(None, description="its length (default: the starting one)")
    restitution: Number | None = Field(
        None,
        description="a string's or pulley's jerk, a unilateral surface's landing: "
        "0 inelastic (default) to 1",
    )
    shape: ShapeSpec | None = Field(None, description="a surface's shape")
    side: Literal["outside", "inside"] | None = Field(
        None, description="the side of the surface the particle is on (default outside)"
    )
    unilateral: bool | None = Field(
        None, description="the particle may leave the surface (default false)"
    )
    mu_s: float | None = Field(None, description="a surface's static friction coefficient")
    mu_k: float | None = Field(
        None, description="its kinetic coefficient, at most mu_s (default mu_s)"
    )


class ScenarioSpec(_Strict):
    """A whole scenario file."""

    simulation: SimulationSpec = Field(description="the space, the method, the step and the end")
    particles: list[ParticleSpec] = Field([], description="point masses")
    launches: list[LaunchSpec] = Field([], description="fans of independent projectiles")
    gas: list[GasSpec] = Field([], description="gases of hard disks")
    forces: list[ForceSpec] = Field([], description="the forces, by kind")
    events: list[EventSpec] = Field([], description="planes whose crossings are events")
    boundary: BoundarySpec | None = Field(None, description="a box of walls")
    collisions: CollisionsSpec | None = Field(None, description="contacts between spheres")
    constraints: list[ConstraintSpec] = Field([], description="rods, strings, pulleys, surfaces")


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

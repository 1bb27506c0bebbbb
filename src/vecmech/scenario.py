"""Scenario files: TOML, validated in full before anything runs.

The schema is written with pydantic; every number may be a plain SI number or a
quantity string with units (see :mod:`vecmech.units`). Every problem is reported
as a :class:`~vecmech.errors.ValidationError` naming the field, for example
``particles[2].mass: must be positive, got -1.0``. A loaded scenario builds the
same objects the Python API takes, so ``Scenario.run()`` and ``simulate(...)``
give the same :class:`~vecmech.result.Result`.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

import numpy as np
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

from .boundaries import Box
from .engine import Problem, Run, execute
from .errors import ValidationError
from .events import Plane
from .forces import KINDS, Force, Key, SpecReader
from .integrators import integrator_names
from .result import Result
from .system import System, components, first_repeat
from .units import show, to_si

__all__ = ["Scenario", "Setup", "load"]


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
        for name in ("rtol", "atol", "max_energy_error", "max_energy_drift", "timeout"):
            val = getattr(self, name)
            if val is not None and not (math.isfinite(val) and val > 0):
                raise ValueError(f"{name}: must be a positive finite number, got {val}")
        return self


class ParticleSpec(_Strict):
    name: str | None = None
    mass: Mass
    charge: Annotated[float, BeforeValidator(_conv("charge"))] = 0.0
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
    position: list[Length] | None = None
    speed: _or_range(Velocity)  # type: ignore[valid-type]
    angle: _or_range(Angle)  # type: ignore[valid-type]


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


class ScenarioSpec(_Strict):
    simulation: SimulationSpec
    particles: list[ParticleSpec] = []
    launches: list[LaunchSpec] = []
    forces: list[ForceSpec] = []
    events: list[EventSpec] = []
    boundary: BoundarySpec | None = None


@dataclass
class Setup:
    """Everything a scenario describes, as Python API objects."""

    system: System
    forces: list[Force]
    events: list[Plane]
    boundary: Box | None
    options: dict[str, Any]
    #: The validated problem (the system, forces, events and walls above, bound).
    problem: Problem = field(repr=False)

    def prepare(self) -> Run:
        """A fresh, unstarted run of the numpy driver (for checkpointing tools)."""
        return Run(self.problem)

    def run(self, progress: Callable[[float], None] | None = None) -> Result:
        """Run it, as ``simulate(system, forces, events=..., boundary=..., **options)``."""
        return execute(self.problem, progress=progress)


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


def _vector(values: list[float] | None, d: int, field: str, default: float = 0.0) -> np.ndarray:
    return np.full(d, default) if values is None else components(values, d, field)


def _direction(speeds: np.ndarray, angles: np.ndarray, d: int, field: str) -> np.ndarray:
    """Velocities ``(ns * na, d)`` in the x-y plane of every speed ``(ns,)`` with every
    angle ``(na,)``, speeds outermost. Cosines and sines are taken with :mod:`math`
    one angle at a time, so a grid gives the same bits as one shot at a time."""
    if d == 1:
        raise ValidationError(
            field, "speed and angle need at least 2 dimensions; give `velocity` instead"
        )
    cos = np.asarray([math.cos(a) for a in angles])
    sin = np.asarray([math.sin(a) for a in angles])
    out = np.zeros((speeds.size * angles.size, d))
    out[:, 0] = (speeds[:, None] * cos[None, :]).ravel()
    out[:, 1] = (speeds[:, None] * sin[None, :]).ravel()
    if not np.isfinite(out).all():
        raise ValidationError(field.rsplit(".", 1)[0] + ".speed", "must give a finite velocity")
    return out


def _range(spec: float | RangeSpec, kind: str, field: str) -> np.ndarray:
    """The values of a launch's speed or angle: one number, or a ``{from, to, count}``
    range (inclusive), each bound checked under its own name."""
    if not isinstance(spec, RangeSpec):
        if not math.isfinite(spec):
            raise ValidationError(field, f"must be a finite number, got {spec}")
        return np.asarray([spec])
    bounds = []
    for key, raw in (("from", spec.from_), ("to", spec.to)):
        try:
            val = to_si(raw, kind)
        except ValueError as exc:
            raise ValidationError(f"{field}.{key}", str(exc)) from None
        if not math.isfinite(val):
            raise ValidationError(f"{field}.{key}", f"must be a finite number, got {raw!r}")
        bounds.append(val)
    return np.linspace(bounds[0], bounds[1], spec.count)


class Scenario:
    """A validated scenario.

    Build one with :meth:`from_file`, :meth:`from_string` or :meth:`from_dict`;
    :meth:`build` turns it into Python API objects and :meth:`run` runs it.
    """

    def __init__(
        self, spec: ScenarioSpec, source: str = "<dict>", data: Mapping[str, Any] | None = None
    ) -> None:
        self.spec = spec
        self.source = source
        #: The plain data the scenario was read from (what sweeps edit).
        self.data: dict[str, Any] = (
            dict(data) if data is not None else spec.model_dump(by_alias=True, exclude_none=True)
        )
        # The whole scenario is checked here, before any run; the first build() hands
        # these objects out (a large scenario is built once per run, not twice)
        self._setup: Setup | None = self._build()

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "<dict>") -> Scenario:
        try:
            spec = ScenarioSpec.model_validate(dict(data))
        except pydantic.ValidationError as exc:
            raise _from_pydantic(exc) from None
        return cls(spec, source, data)

    @classmethod
    def from_string(cls, text: str, source: str = "<string>") -> Scenario:
        try:
            data = tomllib.loads(text.removeprefix("\ufeff"))  # a byte-order mark is no statement
        except tomllib.TOMLDecodeError as exc:
            raise ValidationError("", f"{source}: not valid TOML: {exc}") from None
        except RecursionError:
            raise ValidationError("", f"{source}: not valid TOML: nested too deeply") from None
        return cls.from_dict(data, source)

    @classmethod
    def from_file(cls, path: str | Path) -> Scenario:
        p = Path(path)
        try:
            text = p.read_text(encoding="utf-8")
        except OSError as exc:
            raise ValidationError("", f"cannot read scenario {str(p)!r}: {exc.strerror}") from None
        except UnicodeDecodeError:
            raise ValidationError("", f"scenario {str(p)!r} is not UTF-8 text") from None
        return cls.from_string(text, str(p))

    def build(self) -> Setup:
        """Fresh Python API objects for this scenario (the first call returns those the
        scenario was validated with; no one else holds them)."""
        if self._setup is not None:
            setup, self._setup = self._setup, None
            return setup
        return self._build()

    def run(self) -> Result:
        """Run the scenario."""
        return self.build().run()

    def prepare(self) -> Run:
        """A fresh, validated, unstarted run of the numpy driver (for checkpointing)."""
        return self.build().prepare()

    def _build(self) -> Setup:
        spec = self.spec
        sim = spec.simulation
        d = sim.dimensions
        system = _system(spec, d)
        forces: list[Force] = []
        kinds = [fs.kind for fs in spec.forces]
        for i, fs in enumerate(spec.forces):
            force = _make_force(fs, d, f"forces[{i}]")
            if fs.name is None and kinds.count(fs.kind) > 1:
                force.name = f"{fs.kind}_{kinds[:i].count(fs.kind) + 1}"
            forces.append(force)
        events = [
            Plane(
                e.name,
                e.axis,
                e.value,
                e.direction,
                e.terminal,
                e.freeze,
                e.locate,
                e.particles,
                e.normal,
            )
            for e in spec.events
        ]
        repeat = first_repeat(e.name for e in spec.events)
        if repeat is not None:
            name = spec.events[repeat].name
            raise ValidationError(f"events[{repeat}].name", f"duplicate event name {show(name)}")
        box = None
        if spec.boundary is not None:
            b = spec.boundary
            box = Box(
                _vector(b.min, d, "boundary.min"),
                _vector(b.max, d, "boundary.max"),
                b.restitution,
                b.resolve,
            )
        options: dict[str, Any] = {
            "method": sim.method,
            "dt": sim.dt,
            "t_end": sim.t_end,
            "max_steps": sim.max_steps,
            "record_every": sim.record_every,
            "record": sim.record,
            "max_energy_error": sim.max_energy_error,
            "max_energy_drift": sim.max_energy_drift,
            "timeout": sim.timeout,
            "rtol": sim.rtol,
            "atol": sim.atol,
        }
        # Bind everything now so that every error surfaces before a run.
        problem = Problem.build(system, forces, events=events, boundary=box, **options)
        return Setup(system, forces, events, box, options, problem)


#: The most shots one ``[[launches]]`` grid may make (each takes 40 bytes or more).
MAX_SHOTS = 10**8


def _particle_velocity(p: ParticleSpec, d: int, f: str) -> np.ndarray:
    """The velocity of one ``[[particles]]`` entry, errors named by the field written."""
    if p.velocity is not None:
        if p.speed is not None or p.angle is not None:
            raise ValidationError(f"{f}.velocity", "give `velocity` or `speed` + `angle`, not both")
        return _vector(p.velocity, d, f"{f}.velocity")
    if p.speed is None and p.angle is None:
        return np.zeros(d)
    if p.speed is None or p.angle is None:
        missing = "speed" if p.speed is None else "angle"
        raise ValidationError(f"{f}.{missing}", "`speed` and `angle` go together")
    for key, val in (("speed", p.speed), ("angle", p.angle)):
        if not math.isfinite(val):
            raise ValidationError(f"{f}.{key}", f"must be a finite number, got {val}")
    velocity: np.ndarray = _direction(np.asarray([p.speed]), np.asarray([p.angle]), d, f"{f}.angle")
    return np.asarray(velocity[0])


def _launch_rows(ln: LaunchSpec, d: int, f: str) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Positions and velocities ``(k, d)`` and names of one ``[[launches]]`` grid:
    every speed with every angle, speeds outermost, built as whole arrays."""
    pos = _vector(ln.position, d, f"{f}.position")
    if not (math.isfinite(ln.mass) and ln.mass > 0):
        raise ValidationError(f"{f}.mass", f"must be a positive finite mass, got {ln.mass}")
    shots = _shots(ln)
    if shots > MAX_SHOTS:
        raise ValidationError(
            f"{f}.speed", f"speed count x angle count is {shots} shots, more than {MAX_SHOTS:.0e}"
        )
    speeds = _range(ln.speed, "velocity", f"{f}.speed")
    angles = _range(ln.angle, "angle", f"{f}.angle")
    v = _direction(speeds, angles, d, f"{f}.angle")
    x = np.broadcast_to(pos, v.shape)
    return x, v, [f"{ln.name}[{j}]" for j in range(v.shape[0])]


def _system(spec: ScenarioSpec, d: int) -> System:
    """The scenario's particles and launches as one System, in file order."""
    xs: list[np.ndarray] = []
    vs: list[np.ndarray] = []
    ms: list[np.ndarray] = []
    qs: list[np.ndarray] = []
    names: list[str] = []
    for i, p in enumerate(spec.particles):
        f = f"particles[{i}]"
        pos = _vector(p.position, d, f"{f}.position")
        vel = _particle_velocity(p, d, f)
        if not (math.isfinite(p.mass) and p.mass > 0):
            raise ValidationError(f"{f}.mass", f"must be a positive finite mass, got {p.mass}")
        xs.append(pos[None, :])
        vs.append(vel[None, :])
        ms.append(np.asarray([p.mass]))
        qs.append(np.asarray([p.charge]))
        names.append(p.name if p.name is not None else f"p{i}")
    for i, ln in enumerate(spec.launches):
        x, v, launch_names = _launch_rows(ln, d, f"launches[{i}]")
        xs.append(x)
        vs.append(v)
        ms.append(np.full(len(launch_names), ln.mass))
        qs.append(np.zeros(len(launch_names)))
        names += launch_names
    if not names:
        raise ValidationError(
            "particles",
            "the scenario has no particles: add a [[particles]] or [[launches]] table",
        )
    _check_unique(spec, names[: len(spec.particles)])
    system = System(d)
    system._append(
        np.concatenate(xs), np.concatenate(vs), np.concatenate(ms), names, True, np.concatenate(qs)
    )
    return system


def _check_unique(spec: ScenarioSpec, particle_names: list[str]) -> None:
    """Every name distinct, in O(particles + launches): a launch's generated names
    ``name[j]`` differ from each other, so only the written names, the launches' own
    names and written names of the form ``name[j]`` can clash."""
    i = first_repeat(particle_names)
    if i is not None:
        raise ValidationError("particles", f"duplicate particle name {particle_names[i]!r}")
    i = first_repeat(ln.name for ln in spec.launches)
    if i is not None:
        name = spec.launches[i].name
        raise ValidationError(f"launches[{i}].name", f"duplicate launch name {name!r}")
    launches = {ln.name: _shots(ln) for ln in spec.launches}
    for nm in particle_names:
        base, _, rest = nm.rpartition("[")
        if base in launches and rest.endswith("]") and rest[:-1].isdigit():
            if str(int(rest[:-1])) == rest[:-1] and int(rest[:-1]) < launches[base]:
                raise ValidationError("particles", f"duplicate particle name {nm!r}")


def _shots(ln: LaunchSpec) -> int:
    """How many shots a launch grid makes: speeds times angles."""
    return _count(ln.speed) * _count(ln.angle)


def _count(spec: float | RangeSpec) -> int:
    return spec.count if isinstance(spec, RangeSpec) else 1


def _make_force(fs: _ForceTable, d: int, f: str) -> Force:
    cls_ = KINDS[fs.kind]
    values = {k: getattr(fs, k) for k in cls_.keys}
    return cls_.from_spec(SpecReader(values, d, f), fs.name, fs.particles)


def load(path: str | Path) -> Scenario:
    """Read and validate a scenario file."""
    return Scenario.from_file(path)

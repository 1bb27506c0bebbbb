"""A validated scenario and what it builds: the API objects and the Problem.

Every problem is reported as a :class:`~vecmech.errors.ValidationError` naming
the field, for example ``particles[2].mass: must be positive, got -1.0``. A
loaded scenario builds the same objects the Python API takes, so
``Scenario.run()`` and ``simulate(...)`` give the same
:class:`~vecmech.result.Result`.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pydantic

from ..boundaries import Box
from ..collisions import Collisions
from ..constraints import Constraint, Pulley, Rod, String, Surface
from ..engine import Problem, Run, execute
from ..errors import ValidationError
from ..events import Plane
from ..forces import KINDS, Force, SpecReader
from ..result import Result
from ..shapes import shape_from
from ..system import System, components, first_repeat
from ..units import show, to_si
from .schema import (
    CollisionsSpec,
    ConstraintSpec,
    GasSpec,
    LaunchSpec,
    ParticleSpec,
    RangeSpec,
    ScenarioSpec,
    SimulationSpec,
    _ForceTable,
    _from_pydantic,
)


@dataclass
class Setup:
    """Everything a scenario describes, as Python API objects."""

    system: System
    forces: list[Force]
    events: list[Plane]
    boundary: Box | None
    collisions: Collisions | None
    options: dict[str, Any]
    #: The validated problem (the system, forces, events, walls and collisions above, bound).
    problem: Problem = field(repr=False)

    def prepare(self) -> Run:
        """A fresh, unstarted run of the numpy driver (for checkpointing tools)."""
        return Run(self.problem)

    def run(self, progress: Callable[[float], None] | None = None) -> Result:
        """Run it, as ``simulate(system, forces, events=..., boundary=...,
        collisions=..., **options)``."""
        return execute(self.problem, progress=progress)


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
        collisions = None
        if spec.collisions is not None:
            c = spec.collisions
            collisions = _collisions(c, spec)
        # [simulation]'s keys are the run's options by the same names (but the
        # dimension of space, which the system has)
        options: dict[str, Any] = {
            key: getattr(sim, key) for key in SimulationSpec.model_fields if key != "dimensions"
        }
        options["constraints"] = _constraints(spec, d)
        # Bind everything now so that every error surfaces before a run.
        problem = Problem.build(
            system, forces, events=events, boundary=box, collisions=collisions, **options
        )
        return Setup(system, forces, events, box, collisions, options, problem)


def _constraints(spec: ScenarioSpec, d: int) -> list[Constraint]:
    """The ``[[constraints]]`` tables as rods and pulleys (named by their kind,
    then ``<kind>_2``, ... where a table gives no name); each error names its
    table's field."""
    out: list[Constraint] = []
    for k, c in enumerate(spec.constraints):
        at = f"constraints[{k}]"
        earlier = sum(1 for other in spec.constraints[:k] if other.kind == c.kind)
        name = c.name or (c.kind if earlier == 0 else f"{c.kind}_{earlier + 1}")
        try:
            out.append(_constraint(c, d, at, name))
        except ValidationError as exc:
            field = exc.field if exc.field.startswith(at) else f"{at}.{exc.field}"
            raise ValidationError(field, exc.reason) from None
    return out


def _constraint(c: ConstraintSpec, d: int, at: str, name: str) -> Constraint:
    """One ``[[constraints]]`` table's constraint."""
    if c.kind == "surface":
        return _surface(c, at, name)
    for key in ("shape", "side", "unilateral", "mu_s", "mu_k"):
        if getattr(c, key) is not None:
            raise ValidationError(key, f"is a surface's key, not a {c.kind}'s")
    if c.kind == "pulley":
        if c.particle is not None or c.anchor is not None:
            raise ValidationError("between", "a pulley joins `between = [a, b]` over its `point`")
        if c.between is None or c.point is None:
            missing = "between" if c.between is None else "point"
            raise ValidationError(missing, "a pulley needs `between = [a, b]` and `point`")
        e = c.restitution or 0.0
        point = _vector(c.point, d, f"{at}.point")
        return Pulley(c.between, point, length=c.length, restitution=e, name=name)
    if c.point is not None:
        raise ValidationError("point", f"a {c.kind} has an `anchor` (or `between`), not a `point`")
    anchor = None if c.anchor is None else _vector(c.anchor, d, f"{at}.anchor")
    if c.kind == "string":
        e = c.restitution or 0.0
        return String(c.particle, anchor, between=c.between, length=c.length, restitution=e,
                      name=name)  # fmt: skip
    if c.restitution is not None:
        raise ValidationError(
            "restitution", "is a string's, a pulley's or a unilateral surface's key, not a rod's"
        )
    return Rod(c.particle, anchor, between=c.between, length=c.length, name=name)


def _surface(c: ConstraintSpec, at: str, name: str) -> Surface:
    """A ``kind = "surface"`` table's constraint: ``particle`` on its ``shape``."""
    for key in ("anchor", "between", "point", "length"):
        if getattr(c, key) is not None:
            raise ValidationError(key, "a surface holds one `particle` on its `shape`")
    if c.particle is None or c.shape is None:
        missing = "particle" if c.particle is None else "shape"
        raise ValidationError(missing, "a surface needs `particle` and `shape = {kind = ...}`")
    shape = shape_from(c.shape.model_dump(exclude_none=True), f"{at}.shape")
    return Surface(c.particle, shape, side=c.side or "outside", unilateral=bool(c.unilateral),
                   name=name, mu_s=c.mu_s or 0.0, mu_k=c.mu_k,
                   restitution=c.restitution or 0.0)  # fmt: skip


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
    return x, v, _members(ln.name, v.shape[0])


def _members(name: str, count: int) -> list[str]:
    """The names of a ``[[launches]]`` or ``[[gas]]`` table's particles: ``name[0]``,
    ``name[1]``, ..."""
    return [f"{name}[{j}]" for j in range(count)]


def _system(spec: ScenarioSpec, d: int) -> System:
    """The scenario's particles and launches as one System, in file order."""
    xs: list[np.ndarray] = []
    vs: list[np.ndarray] = []
    ms: list[np.ndarray] = []
    qs: list[np.ndarray] = []
    rs: list[np.ndarray] = []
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
        rs.append(np.asarray([_radius(p.radius, f)]))
        names.append(p.name if p.name is not None else f"p{i}")
    for i, ln in enumerate(spec.launches):
        x, v, launch_names = _launch_rows(ln, d, f"launches[{i}]")
        xs.append(x)
        vs.append(v)
        ms.append(np.full(len(launch_names), ln.mass))
        qs.append(np.zeros(len(launch_names)))
        rs.append(np.full(len(launch_names), _radius(ln.radius, f"launches[{i}]")))
        names += launch_names
    for i, gs in enumerate(spec.gas):
        gas = _gas(gs, spec, d, f"gas[{i}]")
        xs.append(gas.x)
        vs.append(gas.v)
        ms.append(gas.m)
        qs.append(np.zeros(gas.n))
        rs.append(gas.r)
        names += gas.names
    if not names:
        raise ValidationError(
            "particles",
            "the scenario has no particles: add a [[particles]], [[launches]] or [[gas]] table",
        )
    _check_unique(spec, names[: len(spec.particles)])
    system = System(d)
    x, v, m, q, r = (np.concatenate(a) for a in (xs, vs, ms, qs, rs))
    system._append(x, v, m, names, True, q, r)
    return system


def _gas(gs: GasSpec, spec: ScenarioSpec, d: int, f: str) -> System:
    """One ``[[gas]]`` table's disks, on a grid filling the ``[boundary]`` box."""
    from ..spheres import disk_gas

    box = spec.boundary
    if d != 2:
        raise ValidationError(f"{f}", "a gas of disks needs dimensions = 2")
    if box is None:
        raise ValidationError(f"{f}", "a gas fills the box: add a [boundary] table")
    lo, hi = _vector(box.min, d, "boundary.min"), _vector(box.max, d, "boundary.max")
    if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
        raise ValidationError(f"{f}", "a gas fills the box: give [boundary] finite min and max")
    for key, val in (("mass", gs.mass), ("speed", gs.speed)):
        if not (math.isfinite(val) and val > 0):
            raise ValidationError(f"{f}.{key}", f"must be a positive finite number, got {val}")
    try:
        gas = disk_gas(gs.count, gs.packing, ((lo[0], lo[1]), (hi[0], hi[1])), gs.speed,
                       gs.seed, gs.mass, gs.name)  # fmt: skip
    except ValueError as err:
        raise ValidationError(f"{f}.packing", str(err)) from None
    gas.names = _members(gs.name, gas.n)
    return gas


def _collisions(c: CollisionsSpec, spec: ScenarioSpec) -> Collisions:
    """The ``[collisions]`` table: in ``particles`` and the groups, a name is a
    particle's or a ``[[gas]]`` table's (all its disks)."""
    disks = {t.name: _members(t.name, t.count) for t in spec.gas}

    def expanded(names: list[str]) -> list[str]:
        return [p for nm in names for p in disks.get(nm, [nm])]

    groups = {name: expanded(members) for name, members in (c.groups or {}).items()}
    pairs: dict[tuple[str, str], float] = {}
    for k, ps in enumerate(c.pairs):
        key = (ps.groups[0], ps.groups[1])
        if key in pairs or key[::-1] in pairs:
            raise ValidationError(f"collisions.pairs[{k}].groups", "this pair is given twice")
        pairs[key] = ps.restitution
    particles = None if c.particles is None else expanded(c.particles)
    return Collisions(c.restitution, particles, c.rest_fraction, groups, pairs)


def _radius(value: float, f: str) -> float:
    if not (math.isfinite(value) and value >= 0):
        raise ValidationError(f"{f}.radius", f"must be a finite length >= 0, got {value}")
    return value


def _check_unique(spec: ScenarioSpec, particle_names: list[str]) -> None:
    """Every name distinct, in O(particles + launches): a launch's (or a gas's)
    generated names ``name[j]`` differ from each other, so only the written names,
    the launches' and gases' own names and written names of the form ``name[j]``
    can clash."""
    i = first_repeat(particle_names)
    if i is not None:
        raise ValidationError("particles", f"duplicate particle name {particle_names[i]!r}")
    groups = [*((f"launches[{i}]", ln.name) for i, ln in enumerate(spec.launches)),
              *((f"gas[{i}]", gs.name) for i, gs in enumerate(spec.gas))]  # fmt: skip
    i = first_repeat(name for _, name in groups)
    if i is not None:
        where, name = groups[i]
        raise ValidationError(f"{where}.name", f"duplicate launch or gas name {name!r}")
    launches = {ln.name: _shots(ln) for ln in spec.launches}
    launches.update({gs.name: gs.count for gs in spec.gas})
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

"""The outcome of a run: recorded states, diagnostics, export (the records of
events, contacts and collisions are :mod:`vecmech.records`'s)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .errors import ValidationError
from .records import (
    Collision,
    CollisionTable,
    Contact,
    ContactTable,
    Event,
    EventTable,
)

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "Collision",
    "CollisionTable",
    "Contact",
    "ContactTable",
    "Event",
    "EventTable",
    "Result",
    "load_run",
]

FloatArray = NDArray[np.float64]


def trajectory_columns(
    names: Sequence[str], t: FloatArray, x: FloatArray, v: FloatArray
) -> dict[str, Any]:
    """Long-format columns ``t, particle, x[, y[, z]], vx[, vy[, vz]]``: one row per
    recorded time per particle, for ``t (k,)`` and ``x, v (k, n, d)``; the names are
    :class:`~vecmech.system.Labels`."""
    from .system import Labels

    k, n, d = x.shape
    cols: dict[str, Any] = {
        "t": np.repeat(t, n),
        "particle": Labels(np.tile(np.arange(n), k), names),
    }
    for j, a in enumerate("xyz"[:d]):
        cols[a] = x[:, :, j].ravel()
    for j, a in enumerate("xyz"[:d]):
        cols[f"v{a}"] = v[:, :, j].ravel()
    return cols


def energy_scale(initial_total: float, max_kinetic: float) -> float:
    """The energy scale (J) that numerical energy errors are measured against:
    ``max(|E_initial|, largest kinetic energy reached)``."""
    return max(abs(initial_total), abs(max_kinetic))


def relative_error(error: float, scale: float) -> float:
    """``|error| / scale``; 0 for no error on a zero scale, inf for one."""
    if scale > 0.0:
        return abs(error) / scale
    return 0.0 if error == 0.0 else math.inf


@dataclass(repr=False)
class Result:
    """What a run produced.

    Attributes
    ----------
    t : ndarray, shape (k,)
        Recorded times (s): the start, every ``record_every``-th step, the end.
    x, v : ndarray, shape (k, n, d)
        Recorded positions (m) and velocities (m/s).
    kinetic, potential : ndarray, shape (k,)
        Energies (J) at the recorded times.
    names : list of str, length n
    m : ndarray, shape (n,)
    status : {"completed", "terminated", "failed"}
    message : str
    steps : int
        Completed steps (contacts and events split steps but do not add any).
    nfev : int
        Force evaluations (each evaluates every force once).
    method : str
    events, contacts : list
        (On the compiled path ``events`` is an :class:`EventTable` built when
        first read, from the run's final states: with ``record="ends"`` those are
        ``x[-1]`` and ``v[-1]``, so read the events before changing those arrays
        in place.)
    work_history : ndarray, shape (k, nforces)
        Cumulative work (J) of each force at the recorded times, along the path
        the integrator took: ``-ΔU`` for conservative velocity-independent forces
        (exact, by path independence); for the others, step by step, by the
        method's own quadrature of the power ``F · v``: ``F_start · Δx`` for the
        Euler methods, the trapezoid ``Δx · (F_start + F_end) / 2`` for Verlet and
        Forest-Ruth, the stage weights for rk4 and rk45, the Gauss-Radau weights
        for ias15 (exact for a constant force, of the method's order otherwise).
    work_names : list of str
        The columns of ``work_history``: the forces' names, then the rods'
        (:mod:`vecmech.constraints`); ``work`` is its last row.
    boundary_history : ndarray, shape (k,)
        Cumulative kinetic energy change (J) at wall contacts at the recorded
        times (zero for restitution 1); ``boundary_work`` is its last value.
    collisions : list of Collision
        Contacts between spheres, in time order (see :class:`vecmech.Collisions`).
    collision_history : ndarray, shape (k,)
        Cumulative kinetic energy change (J) at those contacts at the recorded
        times (zero when elastic, up to rounding), or empty for a run without
        collisions; ``collision_work`` is its last value.
    particle_work : ndarray, shape (n, nforces), or None
        Work of each force on each particle (independent-particle runs only).
    particle_steps : ndarray of int, shape (n,), or None
        Steps each particle took before it stopped (independent-particle runs only).
    engine : {"numpy", "compiled"}
        The executor that ran it (see :func:`vecmech.engine.choose_engine`).
    constraint_names : list of str
        The constraints' names (empty without constraints), the columns of ``tension``.
    constraint_forces : list of str
        What each column of ``tension`` is: ``"tension"`` (a rod, string or
        pulley) or ``"normal force"`` (a surface).
    tension : ndarray, shape (k, c)
        Each constraint's multiplier (N) at the recorded times: a rod's tension,
        positive when it pulls its ends together, or a surface's normal force,
        positive when it pushes; exact at each state, under the forces there.
    warnings : list of str
        What makes the result untrustworthy, if anything (see
        :mod:`vecmech.engine.trust`); made when first read.
    """

    t: FloatArray
    x: FloatArray
    v: FloatArray
    kinetic: FloatArray
    potential: FloatArray
    names: list[str]
    m: FloatArray
    method: str
    status: str = "completed"
    message: str = ""
    steps: int = 0
    nfev: int = 0
    events: Sequence[Event] = field(default_factory=list)
    contacts: Sequence[Contact] = field(default_factory=list)
    work_history: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))
    work_names: list[str] = field(default_factory=list)
    boundary_history: FloatArray = field(default_factory=lambda: np.zeros(0))
    collisions: Sequence[Collision] = field(default_factory=list)
    collision_history: FloatArray = field(default_factory=lambda: np.zeros(0))
    particle_work: FloatArray | None = None
    particle_steps: NDArray[np.integer[Any]] | None = None
    engine: str = "numpy"
    constraint_names: list[str] = field(default_factory=list)
    constraint_forces: list[str] = field(default_factory=list)
    tension: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))
    _checks: Callable[[Result], list[str]] | None = field(default=None, repr=False)
    _warnings: list[str] | None = field(default=None, repr=False)
    _free_bodies: Callable[[Result, int], dict[str, Any]] | None = field(default=None, repr=False)

    def set_free_bodies(self, make: Callable[[Result, int], dict[str, Any]]) -> None:
        """Let ``make(result, k)`` give the free-body diagrams at recorded row ``k``
        (see :meth:`forces`)."""
        self._free_bodies = make

    def forces(self, t: float | None = None, *, index: int | None = None) -> dict[str, Any]:
        """Each particle's free-body diagram at a recorded time: every force on it by
        name, their sum and the check against its acceleration
        (:class:`vecmech.engine.free_body.FreeBody`, by particle name).

        Parameters
        ----------
        t : float, optional
            A time within the run (s): the recorded time nearest it is taken.
        index : int, optional
            Instead of ``t``: a recorded row (negative counts from the end).
        """
        if self._free_bodies is None:
            raise ValidationError(
                "forces", "this result was read from files: the forces are known to the run "
                "that made it (run it again, or write them with `vecmech run --forces`)"
            )  # fmt: skip
        return self._free_bodies(self, self._row(t, index))

    def _row(self, t: float | None, index: int | None) -> int:
        """The recorded row of time ``t`` (the nearest) or of ``index``."""
        k = self.t.shape[0]
        if (t is None) == (index is None):
            raise ValidationError("t", "give a time `t` or an `index`, one of them")
        if index is not None:
            if not -k <= index < k:
                raise ValidationError(
                    "index", f"must be a recorded row, -{k} to {k - 1}, got {index}"
                )
            return int(index % k)
        assert t is not None
        t0, t1 = float(self.t[0]), float(self.t[-1])
        slack = 1e-12 * max(1.0, abs(t0), abs(t1))
        if not (math.isfinite(t) and t0 - slack <= t <= t1 + slack):
            raise ValidationError("t", f"must be within the run, {t0:g} to {t1:.9g} s, got {t}")
        return int(np.argmin(np.abs(self.t - t)))

    def check_with(self, checks: Callable[[Result], list[str]]) -> None:
        """Let ``checks(result)`` make :attr:`warnings` (when first read)."""
        self._checks, self._warnings = checks, None

    @property
    def warnings(self) -> list[str]:
        """What makes this result untrustworthy (short sentences), if anything."""
        if self._warnings is None:
            self._warnings = [] if self._checks is None else self._checks(self)
        return self._warnings

    def __repr__(self) -> str:
        """A short account: status, time span, steps, particles, events (no arrays)."""
        n = len(self.names)
        shown = ", ".join(self.names[:3]) + (", ..." if n > 3 else "")
        t0, t1 = (float(self.t[0]), float(self.t[-1])) if self.t.size else (0.0, 0.0)
        return (
            f"<Result {self.status}: t = {t0:g} to {t1:.9g} s, {self.steps} steps "
            f"({self.method}), {n} particle{'s' if n != 1 else ''} ({shown}), "
            f"{len(self.events)} events, {len(self.contacts)} contacts, "
            f"{self.t.shape[0]} recorded points>"
        )

    @property
    def boundary_work(self) -> float:
        """Kinetic energy change (J) at wall contacts up to the final state."""
        return float(self.boundary_history[-1]) if self.boundary_history.size else 0.0

    @property
    def collision_work(self) -> float:
        """Kinetic energy change (J) at contacts between spheres up to the final state."""
        return float(self.collision_history[-1]) if self.collision_history.size else 0.0

    @property
    def _contact_history(self) -> FloatArray:
        """Walls' and collisions' energy change at the recorded times, shape (k,)."""
        if self.collision_history.size:
            return np.asarray(self.boundary_history + self.collision_history)
        return self.boundary_history

    @property
    def work(self) -> dict[str, float]:
        """Work (J) done by each force from the start to the final state."""
        if self.work_history.shape[0] == 0:
            return {nm: 0.0 for nm in self.work_names}
        return {nm: float(w) for nm, w in zip(self.work_names, self.work_history[-1], strict=True)}

    @property
    def d(self) -> int:
        return int(self.x.shape[2])

    @property
    def total_energy(self) -> FloatArray:
        """Kinetic plus potential energy, shape (k,)."""
        return np.asarray(self.kinetic + self.potential)

    @property
    def work_residual(self) -> float:
        """``ΔKE − Σ work − boundary work − collision work`` (J) at the end: the
        integrator's own energy error (:attr:`energy_error` at the final state)."""
        dke = float(self.kinetic[-1] - self.kinetic[0])
        return dke - float(sum(self.work.values())) - self.boundary_work - self.collision_work

    @property
    def energy_change(self) -> float:
        """``E_final − E_initial`` (J): the energy that the forces that are not in the
        potential (drag, wind, damping) and the walls really took or gave, plus the
        integrator's error. Physics, not an error by itself."""
        e = self.total_energy
        return float(e[-1] - e[0])

    @property
    def energy_error(self) -> FloatArray:
        """The work-energy theorem's residual ``ΔKE − Σ work − boundary work −
        collision work`` (J) at each recorded time, shape (k,): the integrator's own
        energy error, whatever the forces, walls and collisions did."""
        return np.asarray(
            self.kinetic - self.kinetic[0] - self.work_history.sum(axis=1) - self._contact_history
        )

    @property
    def energy_scale(self) -> float:
        """The scale (J) of :attr:`max_relative_energy_error`: the larger of
        ``|E_initial|`` and the largest kinetic energy recorded."""
        return energy_scale(float(self.total_energy[0]), float(np.max(self.kinetic)))

    @property
    def max_energy_error(self) -> float:
        """``max |energy_error|`` (J) over the recorded times."""
        err = self.energy_error
        return float(np.max(np.abs(err))) if err.size else 0.0

    @property
    def max_relative_energy_error(self) -> float:
        """:attr:`max_energy_error` over :attr:`energy_scale`; the integrator's
        error, never the energy that drag, damping or walls took."""
        return relative_error(self.max_energy_error, self.energy_scale)

    @property
    def max_relative_drift(self) -> float:
        """``max |E − E0| / |E0|`` over recorded states (``/ KE0`` when ``E0 = 0``).

        This counts physics too (energy taken by drag or walls): for the
        integrator's error alone read :attr:`max_relative_energy_error`."""
        e = self.total_energy
        scale = abs(float(e[0]))
        if scale == 0.0:
            scale = abs(float(self.kinetic[0]))
        if scale == 0.0:
            return 0.0 if np.all(e == e[0]) else math.inf
        return float(np.max(np.abs(e - e[0])) / scale)

    def momentum(self, rows: slice | list[int] = slice(None)) -> FloatArray:
        """Total linear momentum at recorded times (or those ``rows``), shape (k, d)."""
        return np.asarray(np.einsum("n,knd->kd", self.m, self.v[rows]))

    def angular_momentum(self, rows: slice | list[int] = slice(None)) -> FloatArray | None:
        """Total angular momentum about the origin at recorded times (or those
        ``rows``): (k, 3) in 3-D, (k,) z in 2-D, None in 1-D."""
        if self.d == 1:
            return None
        x = self.x[rows]
        mv = self.m[None, :, None] * self.v[rows]
        if self.d == 2:
            return np.asarray(np.sum(x[..., 0] * mv[..., 1] - x[..., 1] * mv[..., 0], axis=1))
        return np.asarray(np.sum(np.cross(x, mv), axis=1))

    def center_of_mass(self) -> FloatArray:
        """Centre of mass at recorded times, shape (k, d)."""
        return np.asarray(np.einsum("n,knd->kd", self.m, self.x) / self.m.sum())

    def particle(self, name: str) -> tuple[FloatArray, FloatArray]:
        """Recorded ``(x (k, d), v (k, d))`` of one particle."""
        i = self.names.index(name)
        return self.x[:, i], self.v[:, i]

    # -- summary and export -----------------------------------------------------
    def summary(self) -> dict[str, Any]:
        """The run summary as plain JSON-ready data (the CLI's ``--json``): see
        :func:`vecmech.summary.summarize`, which lists up to 1,000 particles,
        events and contacts and aggregates more."""
        from .summary import summarize

        return summarize(self)

    def columns(self) -> dict[str, Any]:
        """Long-format columns ``t, particle, x[, y[, z]], vx[, vy[, vz]]``."""
        return trajectory_columns(self.names, self.t, self.x, self.v)

    def ledger(self) -> pd.DataFrame:
        """Energy and work over the recorded times, one row per time: the columns of
        :meth:`ledger_columns` as a pandas DataFrame."""
        import pandas as pd

        return pd.DataFrame(self.ledger_columns())

    def ledger_columns(self) -> dict[str, FloatArray]:
        """Energy and work over the recorded times, each column shape (k,).

        ``t, kinetic, potential, total``, then ``work:<force>`` for each force,
        ``boundary`` (and ``collision``, in a run with collisions),
        ``energy_change`` (``E − E0``: physics and error) and ``numerical_error``
        (``ΔKE − Σ work − boundary − collision``: the integrator's error alone), in
        J (``t`` in s); then ``tension:<name>`` for each rod, string or pulley and
        ``normal_force:<name>`` for each surface (N).
        """
        cols: dict[str, FloatArray] = {
            "t": self.t,
            "kinetic": self.kinetic,
            "potential": self.potential,
            "total": self.total_energy,
        }
        for j, nm in enumerate(self.work_names):
            cols[f"work:{nm}"] = self.work_history[:, j]
        cols["boundary"] = self.boundary_history
        if self.collision_history.size:
            cols["collision"] = self.collision_history
        cols["energy_change"] = self.total_energy - self.total_energy[0]
        cols["numerical_error"] = self.energy_error
        for j, nm in enumerate(self.constraint_names):
            cols[f"{_column_word(self.constraint_force(j))}:{nm}"] = self.tension[:, j]
        return cols

    def constraint_force(self, k: int) -> str:
        """What constraint ``k``'s column of ``tension`` is (``"tension"`` when not said)."""
        return self.constraint_forces[k] if k < len(self.constraint_forces) else "tension"

    def to_dataframe(self) -> pd.DataFrame:
        """The trajectory as a long pandas DataFrame (one row per time per particle)."""
        import pandas as pd

        from .system import Labels

        cols = {k: v.dense() if isinstance(v, Labels) else v for k, v in self.columns().items()}
        return pd.DataFrame(cols)

    def to_csv(self, path: str | Path) -> None:
        """Write the trajectory as CSV, floats in shortest round-trip form."""
        from .tables import write_csv

        write_csv(path, self.columns())

    def to_npz(self, path: str | Path) -> None:
        """Write arrays ``t, x, v, m, names, kinetic, potential`` to a NumPy ``.npz``."""
        np.savez(
            path,
            t=self.t,
            x=self.x,
            v=self.v,
            m=self.m,
            names=np.asarray(self.names),
            kinetic=self.kinetic,
            potential=self.potential,
        )


def _read_table(d: Path, summary: dict[str, Any], name: str) -> pd.DataFrame:
    import pandas as pd

    file = d / summary.get("tables", {}).get(name, f"{name}.csv")
    return pd.read_parquet(file) if file.suffix == ".parquet" else pd.read_csv(file)


def _read_particles(d: Path, summary: dict[str, Any]) -> tuple[list[str], FloatArray]:
    """Names and masses: from the summary, or from the table it names when it holds
    only aggregates of them."""
    if isinstance(summary["particles"], dict):
        parts = _read_table(d, summary, "particles")
        return [str(nm) for nm in parts["particle"]], parts["mass"].to_numpy(float)
    names = [p["name"] for p in summary["particles"]]
    return names, np.asarray([p["mass"] for p in summary["particles"]], dtype=float)


def _read_events(d: Path, summary: dict[str, Any]) -> list[Event]:
    if not isinstance(summary["events"], dict):
        return [Event.from_dict(e) for e in summary["events"]]
    table = _read_table(d, summary, "events")
    axes = [a for a in "xyz" if a in table.columns]
    return [
        Event.from_dict(
            {
                "name": str(row["event"]),
                "t": float(row["t"]),
                "particle": str(row["particle"]),
                "position": [float(row[a]) for a in axes],
                "velocity": [float(row[f"v{a}"]) for a in axes],
                "direction": row["direction"],
            }
        )
        for row in table.to_dict("records")
    ]


def _read_collisions(summary: dict[str, Any]) -> list[Collision]:
    """The collisions the summary lists (none where it gives only their count)."""
    listed = summary.get("collisions", [])
    return [Collision.from_dict(c) for c in listed] if isinstance(listed, list) else []


def _read_trajectory(d: Path, n: int) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``t (k,)``, ``x`` and ``v (k, n, d)`` from the trajectory file, whichever format."""
    import pandas as pd

    if (d / "trajectory.npz").exists():
        with np.load(d / "trajectory.npz") as z:
            return z["t"], z["x"], z["v"]
    src = d / "trajectory.parquet"
    df = pd.read_parquet(src) if src.exists() else pd.read_csv(d / "trajectory.csv")
    axes = [a for a in "xyz" if a in df.columns]
    k = len(df) // n
    x = df[axes].to_numpy().reshape(k, n, len(axes))
    v = df[[f"v{a}" for a in axes]].to_numpy().reshape(k, n, len(axes))
    return df["t"].to_numpy()[::n], x, v


#: The ledger file's column prefix for each constraint force, and back.
_COLUMN_WORDS = {"tension": "tension", "normal force": "normal_force"}
_FORCE_WORDS = {v: k for k, v in _COLUMN_WORDS.items()}


def _column_word(force: str) -> str:
    return _COLUMN_WORDS[force]


def load_run(directory: str | Path) -> Result:
    """Read a ``vecmech run --out`` directory back into a :class:`Result`.

    Reads ``summary.json``, ``ledger.csv`` and ``trajectory.csv`` (or ``.npz``,
    ``.parquet``), and the particle and event tables where the summary holds
    aggregates of them (contacts are then not read back: only their count and
    times are kept).
    """
    import json

    import pandas as pd

    d = Path(directory)
    summary = json.loads((d / "summary.json").read_text(encoding="utf-8"))
    names, m = _read_particles(d, summary)
    t, x, v = _read_trajectory(d, len(names))
    contacts = summary["contacts"] if isinstance(summary["contacts"], list) else []
    led = pd.read_csv(d / "ledger.csv")
    work_cols = [c for c in led.columns if c.startswith("work:")]
    tension_cols = [c for c in led.columns if c.split(":")[0] in _COLUMN_WORDS.values()]
    return Result(
        t=np.asarray(t, float),
        x=np.asarray(x, float),
        v=np.asarray(v, float),
        kinetic=led["kinetic"].to_numpy(),
        potential=led["potential"].to_numpy(),
        names=names,
        m=m,
        method=summary["method"],
        status=summary["status"],
        message=summary["message"],
        steps=summary["steps"],
        nfev=summary["nfev"],
        events=_read_events(d, summary),
        contacts=[Contact.from_dict(c) for c in contacts],
        work_history=led[work_cols].to_numpy(),
        work_names=[c[5:] for c in work_cols],
        boundary_history=led["boundary"].to_numpy(),
        collisions=_read_collisions(summary),
        collision_history=led["collision"].to_numpy() if "collision" in led else np.zeros(0),
        engine=summary.get("engine", "numpy"),
        constraint_names=[c.split(":", 1)[1] for c in tension_cols],
        constraint_forces=[_FORCE_WORDS[c.split(":")[0]] for c in tension_cols],
        tension=led[tension_cols].to_numpy() if tension_cols else np.zeros((0, 0)),
    )

"""The demo's sections: each recomputes one part of the chapter and returns its
numbers (for ``summary.json`` and the table) and the data its figures draw. No
plotting here (see :mod:`.figures`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import analytic
from .. import vectors as vec
from ..engine import simulate
from ..examples import example_path
from ..forces import UniformGravity
from ..integrators import get_integrator
from ..result import Result
from ..scenario import Scenario
from ..system import System
from . import problems
from .problems import G

__all__ = ["CHAPTER", "READS_EARLIER", "SECTIONS", "Row", "Section"]

#: The numbers the chapter prints, at the precision it prints them.
CHAPTER: dict[str, Any] = {
    "trajectory_points": 49,
    "max_height_m": "7.04",
    "max_height_at_x_m": "9.98",
    "final_kinetic_energy_J": "108.95",
    "wind_work_J": "10.34",
    "best_angle_deg": "45.5",
    "best_range_m": "22.92",
    "work_straight_J": "15.0000",
    "work_via_C_J": "15.0000",
    "work_random_J": "15.0000",
}

#: A line of the table: quantity, the chapter's value, vecmech's, the exact one.
Row = tuple[str, str, str, str]


@dataclass
class Section:
    """One section's results.

    Attributes
    ----------
    summary : dict
        Top-level entries of ``summary.json``.
    rows : list of Row
        Lines of the table.
    data : dict
        What the section's figures draw (results, arrays).
    """

    summary: dict[str, Any]
    rows: list[Row] = field(default_factory=list)
    data: dict[str, Any] = field(default_factory=dict)


def _fixed(x: Any, nd: int) -> str:
    return f"{x:.{nd}f}"


def superposition(done: dict[str, Section]) -> Section:
    """Forces tip to tail, their net force, and work as a projection."""
    F = np.array([[3.0, 1.0], [-1.0, 2.5], [0.5, -1.5]])
    net = vec.net_force(F)
    Fw, d = np.array([4.0, 2.0]), np.array([3.0, 0.5])
    summary = {
        "superposition": {
            "forces_N": F.tolist(),
            "net_force_N": net.tolist(),
            "net_force_magnitude_N": float(vec.magnitude(net)),
        },
        "work_projection": {
            "force_N": Fw.tolist(),
            "displacement_m": d.tolist(),
            "work_J": float(vec.work(Fw, d)),
            "angle_deg": float(vec.angle(Fw, d, degrees=True)),
            "component_along_d_N": float(vec.component(Fw, d)),
        },
    }
    return Section(summary, data={"forces": F, "force": Fw, "displacement": d})


def projectile(done: dict[str, Section]) -> Section:
    """The chapter's projectile beside exactly located landings and the closed form."""
    chap = Scenario.from_file(example_path("projectile")).run()
    traj = chap.x[:, 0]
    i = int(np.argmax(traj[:, 1]))
    exact_ec = problems.projectile("euler-cromer", "exact")
    exact_v = problems.projectile("verlet", "exact")
    rk45 = problems.projectile("rk45", "exact")
    T = 2 * 12.0 / G
    X = 8.0 * T + 0.5 * 0.5 * T**2
    ch = {
        "trajectory_points": len(chap.t),
        "max_height_m": float(traj[i, 1]),
        "max_height_at_x_m": float(traj[i, 0]),
        "final_kinetic_energy_J": float(chap.kinetic[-1]),
        "wind_work_J": chap.work["wind"],
        "energy_change_J": chap.energy_change,
        "numerical_energy_error_J": chap.work_residual,
    }
    summary = {
        "projectile": {
            "chapter_method": ch,
            "exact_landing": {
                "euler_cromer": {"t_s": exact_ec.t[-1], "range_m": exact_ec.x[-1, 0, 0]},
                "verlet": {
                    "t_s": exact_v.t[-1],
                    "range_m": exact_v.x[-1, 0, 0],
                    "energy_change_J": exact_v.energy_change,
                    "numerical_energy_error_J": exact_v.work_residual,
                },
                "rk45": {"t_s": rk45.t[-1], "range_m": rk45.x[-1, 0, 0], "steps": rk45.steps},
                "closed_form": {"t_s": T, "range_m": X},
            },
        }
    }
    rows: list[Row] = [
        ("projectile: trajectory points", str(CHAPTER["trajectory_points"]), str(len(chap.t)), "-"),
        (
            "projectile: max height (m)",
            CHAPTER["max_height_m"],
            _fixed(traj[i, 1], 2),
            _fixed(12.0**2 / (2 * G), 4),
        ),
        ("projectile: at x (m)", CHAPTER["max_height_at_x_m"], _fixed(traj[i, 0], 2), "-"),
        (
            "projectile: final KE (J)",
            CHAPTER["final_kinetic_energy_J"],
            _fixed(chap.kinetic[-1], 2),
            _fixed(exact_v.kinetic[-1], 4),
        ),
        (
            "projectile: work by wind (J)",
            CHAPTER["wind_work_J"],
            _fixed(chap.work["wind"], 2),
            _fixed(0.5 * X, 4),
        ),
        ("projectile: landing x (m)", "-", _fixed(traj[-1, 0], 2), _fixed(X, 4)),
        (
            "projectile: energy change (J)",
            "-",
            _fixed(chap.energy_change, 2),
            _fixed(exact_v.energy_change, 4),
        ),
        ("projectile: numerical energy error (J)", "-", _fixed(chap.work_residual, 2), "0"),
    ]
    return Section(summary, rows, {"chapter": chap, "verlet": exact_v})


def launch(done: dict[str, Section]) -> Section:
    """The launch-angle experiment on the chapter's grid, without and with wind,
    beside an optimiser on the exact range and the closed form."""
    angles = np.linspace(5, 85, 80)
    out: dict[str, Any] = {}
    ranges = {}
    best = {}
    rows: list[Row] = []
    for label, wind in (("no wind", 0.0), ("wind 2 N", 2.0)):
        r = problems.fan(15.0, wind, angles)
        k = int(np.argmax(r))
        opt_deg, opt_range, calls = problems.optimum(15.0, wind)
        closed = math.degrees(analytic.best_launch_angle(G, wind / 1.0))
        ranges[f"{label} (chapter grid, step rule)"] = r
        th = np.radians(angles)
        ranges[f"{label}, exact range"] = (2 * 15.0**2 / G) * (
            np.sin(th) * np.cos(th) + (wind / G) * np.sin(th) ** 2
        )
        best[f"{label}: exact optimum"] = opt_deg
        out[label.replace(" ", "_")] = {
            "wind_N": wind,
            "grid_best_angle_deg": float(angles[k]),
            "grid_best_range_m": float(r[k]),
            "exact_best_angle_deg": opt_deg,
            "exact_best_range_m": opt_range,
            "optimizer_evaluations": calls,
            "closed_form_best_angle_deg": closed,
        }
        if wind == 0.0:
            rows += [
                (
                    "launch: best angle, grid (deg)",
                    CHAPTER["best_angle_deg"],
                    _fixed(angles[k], 1),
                    _fixed(opt_deg, 6),
                ),
                (
                    "launch: best range (m)",
                    CHAPTER["best_range_m"],
                    _fixed(r[k], 2),
                    _fixed(15.0**2 / G, 4),
                ),
            ]
        else:
            rows.append(
                (
                    "launch with 2 N wind: best angle (deg)",
                    "-",
                    _fixed(angles[k], 1),
                    _fixed(opt_deg, 6),
                )
            )
    return Section({"launch": out}, rows, {"angles": angles, "ranges": ranges, "best": best})


def paths(done: dict[str, Section]) -> Section:
    """A constant force's work along three paths from A to B."""
    F = np.array([3.0, 1.5])
    A, B, C = np.array([0.0, 0.0]), np.array([4.0, 2.0]), np.array([1.0, 3.0])
    rng = np.random.default_rng(42)
    way = np.vstack([A, rng.uniform(0, 4, (8, 2)), B])
    routes = {"straight": np.vstack([A, B]), "via C": np.vstack([A, C, B]), "random waypoints": way}
    works = {k: vec.path_work(F, p) for k, p in routes.items()}
    summary = {
        "work_paths": {
            "force_N": F.tolist(),
            **{k.replace(" ", "_") + "_J": w for k, w in works.items()},
        }
    }
    exact = _fixed(float(F @ (B - A)), 4)
    rows: list[Row] = [
        (label, CHAPTER[key], _fixed(works[route], 4), exact)
        for route, label, key in (
            ("straight", "work: straight (J)", "work_straight_J"),
            ("via C", "work: via C (J)", "work_via_C_J"),
            ("random waypoints", "work: random waypoints (J)", "work_random_J"),
        )
    ]
    return Section(summary, rows, {"force": F, "paths": routes})


def two_body(done: dict[str, Section]) -> Section:
    """Two bodies under mutual gravity: total momentum and energy."""
    r = Scenario.from_file(example_path("two-body")).run()
    p = r.momentum()
    drift = float(np.max(np.linalg.norm(p - p[0], axis=1)))
    summary = {
        "two_body": {
            "steps": r.steps,
            "momentum_initial": p[0].tolist(),
            "momentum_max_change": drift,
            "energy_max_relative_numerical_error": r.max_relative_energy_error,
        }
    }
    rows: list[Row] = [("two-body: max change of total momentum", "conserved", f"{drift:.1e}", "0")]
    return Section(summary, rows, {"result": r})


def bounce(done: dict[str, Section]) -> Section:
    """The bouncing ball: the chapter's clamp rule beside exactly resolved contacts."""
    runs: dict[float, dict[str, Result]] = {}
    for e in (0.85, 1.0):
        runs[e] = {
            "chapter: Euler-Cromer, clamp": problems.ball("clamp", "euler-cromer", e),
            "Euler-Cromer, exact contacts": problems.ball("exact", "euler-cromer", e),
            "Verlet, exact contacts": problems.ball("exact", "verlet", e),
        }
    summary = {
        "bouncing_ball": {
            str(e): {
                label: {
                    "contacts": len(r.contacts),
                    "energy_initial_J": float(r.total_energy[0]),
                    "energy_final_J": float(r.total_energy[-1]),
                    "boundary_work_J": r.boundary_work,
                    "energy_change_J": r.energy_change,
                    "numerical_error_J": r.work_residual,
                    "max_numerical_error_J": r.max_energy_error,
                }
                for label, r in runs[e].items()
            }
            for e in runs
        }
    }
    rows: list[Row] = [
        (
            f"ball, e = 1, {label}: energy lost, all numerical (J)",
            "-",
            f"{r.total_energy[0] - r.total_energy[-1]:.3g}",
            "0",
        )
        for label, r in runs[1.0].items()
    ]
    return Section(summary, rows, {"runs": runs})


METHODS = ["euler", "euler-cromer", "verlet", "forest-ruth", "rk4"]


def _oscillator_error(t_end: float) -> Any:
    exact_x, exact_v = analytic.harmonic_oscillator(np.array([t_end]), 1.0, 0.0, 1.0)

    def err(r: Result) -> float:
        return float(abs(r.x[-1, 0, 0] - exact_x[0]) + abs(r.v[-1, 0, 0] - exact_v[0]))

    return err


def integrators(done: dict[str, Section]) -> Section:
    """The methods on a harmonic oscillator: energy error over 20 periods and the
    measured order of each, beside its declared order (IAS15's energy error
    beside them; its order is past what a step-size sweep can resolve above
    round-off)."""
    declared = {m: get_integrator(m).order for m in [*METHODS, "rk45", "ias15"]}
    long = {m: problems.oscillator(m, 0.05, 20 * 2 * math.pi) for m in METHODS}
    long["rk45"] = problems.oscillator("rk45", 0.05, 20 * 2 * math.pi, rtol=1e-8, atol=1e-11)
    long["ias15"] = problems.oscillator("ias15", 0.05, 20 * 2 * math.pi)
    dts = np.array([0.04, 0.02, 0.01, 0.005])
    t_end = 2.0
    err = _oscillator_error(t_end)
    errors = {m: [err(problems.oscillator(m, h, t_end)) for h in dts] for m in METHODS}
    orders = {m: float(np.polyfit(np.log(dts), np.log(errors[m]), 1)[0]) for m in METHODS}
    tols = [1e-5, 1e-6, 1e-7, 1e-8]
    rk = [problems.oscillator("rk45", 0.05, t_end, rtol=tol, atol=tol * 1e-3) for tol in tols]
    mean_dt = np.array([t_end / r.steps for r in rk])
    rk_err = [err(r) for r in rk]
    orders["rk45"] = float(np.polyfit(np.log(mean_dt), np.log(rk_err), 1)[0])
    summary = {
        "integrators": {
            "scenario": "harmonic oscillator, m = 1 kg, k = 1 N/m, x0 = 1 m",
            "measured_order": orders,
            "declared_order": declared,
            "max_relative_energy_error_20_periods": {
                m: r.max_relative_energy_error for m, r in long.items()
            },
            "force_evaluations_20_periods": {m: r.nfev for m, r in long.items()},
        }
    }
    rows: list[Row] = [
        (f"order of {m}", "-", f"{orders[m]:.2f}", str(declared[m])) for m in [*METHODS, "rk45"]
    ]
    rows.append(
        (
            "ias15: max energy error, 20 periods",
            "-",
            f"{long['ias15'].max_relative_energy_error:.1e}",
            "0",
        )
    )
    data = {
        "long": long,
        "dts": dts,
        "errors": errors,
        "orders": orders,
        "rk45_mean_dt": mean_dt,
        "rk45_errors": rk_err,
    }
    return Section(summary, rows, data)


def _medium_1() -> tuple[dict[str, Any], float]:
    """A fall from (0, 5) m at (2, 0) m/s to the ground, by two methods: each
    one's positions and its largest error against the parabola."""
    s = System(2)
    s.add_particle("p", 1.0, [0.0, 5.0], [2.0, 0.0])
    t_hit = analytic.landing(5.0, 0.0, G)
    runs = {}
    for method in ("euler-cromer", "verlet"):
        r = simulate(s, [UniformGravity([0.0, -G])], method=method, dt=0.05, t_end=t_hit)
        xa, _ = analytic.constant_acceleration(r.t, [0.0, 5.0], [2.0, 0.0], [0.0, -G])
        runs[method] = (r.x[:, 0], float(np.max(np.linalg.norm(r.x[:, 0] - xa, axis=1))))
    return runs, t_hit


def exercises(done: dict[str, Section]) -> Section:
    """The chapter's exercises, easy to hard."""
    F = vec.net_force([[2.0, 3.0], [-1.0, 4.0], [0.0, -5.0]])
    a = vec.acceleration(F, 2.0)
    Fw, d = np.array([5.0, 2.0, -1.0]), np.array([3.0, 0.0, 4.0])
    W = float(vec.work(Fw, d))
    Wz = float(Fw[2] * d[2])
    tau = vec.torque([0.3, 0.0, 0.0], [0.0, 50.0, 0.0])
    runs, t_hit = _medium_1()
    tt = np.linspace(0, t_hit, 200)
    parabola, _ = analytic.constant_acceleration(tt, [0.0, 5.0], [2.0, 0.0], [0.0, -G])
    summary = {
        "exercises": {
            "easy_1": {
                "net_force_N": F.tolist(),
                "magnitude_N": float(vec.magnitude(F)),
                "acceleration_m_s2": a.tolist(),
            },
            "easy_2": {
                "work_J": W,
                "z_part_J": Wz,
                "z_part_sign": "negative" if Wz < 0 else "positive",
            },
            "medium_1": {
                "max_error_m": {m: e for m, (_, e) in runs.items()},
                "landing_time_s": t_hit,
            },
            "medium_2": {
                "torque_Nm": tau.tolist(),
                "magnitude_Nm": float(vec.magnitude(tau)),
                "turns": "counter-clockwise seen from +z (the torque points along +z)",
            },
            "hard": {
                "momentum_max_change": done["two_body"].summary["two_body"]["momentum_max_change"]
            },
        }
    }
    rows: list[Row] = [
        (
            "easy 1: net force (N), |F|, a (m/s²)",
            "-",
            f"({F[0]:g}, {F[1]:g}), {float(vec.magnitude(F)):.4f}, ({a[0]:g}, {a[1]:g})",
            "-",
        ),
        ("easy 2: work (J), z part (J)", "-", f"{W:g}, {Wz:g} (negative)", "-"),
        (
            "medium 2: torque (N·m)",
            "-",
            f"({tau[0]:g}, {tau[1]:g}, {tau[2]:g}), |τ| = {float(vec.magnitude(tau)):g}",
            "-",
        ),
    ]
    return Section(summary, rows, {"medium_1": runs, "parabola": parabola})


def clusters(done: dict[str, Section]) -> Section:
    """Beyond the chapter, many bodies by tree gravity: a cold uniform sphere
    collapsing at the free-fall time, and a Plummer sphere staying in virial
    equilibrium."""
    from ..clusters import cold_sphere, free_fall_time, plummer, plummer_crossing_time
    from ..forces import NewtonianGravity

    n = 3000
    tff, tc = free_fall_time(), plummer_crossing_time()
    tree = NewtonianGravity(G=1.0, softening=0.01, method="tree")
    cold = simulate(cold_sphere(n, seed=5), [tree], dt=tff / 400, t_end=1.3 * tff, record_every=4)
    t_collapse = float(cold.t[np.argmin(cold.potential)])
    soft = NewtonianGravity(G=1.0, softening=0.05, method="tree", theta=0.6)
    eq = simulate(plummer(n, seed=4), [soft], dt=tc / 25, t_end=10 * tc, record_every=5)
    ratio = 2 * eq.kinetic / np.abs(eq.potential)
    summary = {
        "clusters": {
            "bodies": n,
            "free_fall_time": tff,
            "collapse_time": t_collapse,
            "crossing_time": tc,
            "virial_ratio_min": float(ratio.min()),
            "virial_ratio_max": float(ratio.max()),
        }
    }
    rows: list[Row] = [
        (
            f"cold sphere ({n} bodies): collapse / free-fall time",
            "-",
            f"{t_collapse / tff:.3f}",
            "1",
        ),
        (
            "Plummer sphere: 2K/|W| over 10 crossing times",
            "-",
            f"{ratio.min():.3f} to {ratio.max():.3f}",
            "1",
        ),
    ]
    return Section(summary, rows, {"cold": cold, "plummer": eq, "tff": tff, "tc": tc})


def collisions(done: dict[str, Section]) -> Section:
    """Beyond the chapter, spheres that collide: Newton's cradle, a break shot on a
    table with cushions, and gases of hard disks (the compiled gas): their speeds
    relax to the 2-D Maxwell (Rayleigh) distribution, and their pressure follows
    the hard-disk equation of state."""
    from scipy import stats

    from .. import spheres
    from ..boundaries import Box
    from ..collisions import Collisions

    cradle = simulate(spheres.cradle(), [], dt=0.01, t_end=1.5, collisions=Collisions(1.0))
    table = Box([0, 0], list(spheres.TABLE), restitution=0.9)
    shot = simulate(
        spheres.break_shot(), [], dt=0.01, t_end=3.0, boundary=table, collisions=Collisions(0.95)
    )
    square, elastic = Box([0, 0], [1, 1]), Collisions(1.0)
    n = 2000
    start = spheres.disk_gas(n, 0.2, seed=2)
    gas = simulate(start, [], dt=0.01, t_end=1.0, boundary=square, collisions=elastic,
                   record_every=2)  # fmt: skip
    sigma = float(np.sqrt(np.mean(np.sum(gas.v[0] ** 2, axis=1)) / 2))
    speeds = np.linalg.norm(gas.v[-1], axis=1)
    p_value = float(stats.kstest(speeds, stats.rayleigh(scale=sigma).cdf).pvalue)
    eos = []
    for eta in (0.1, 0.2, 0.3, 0.4, 0.5):
        start = spheres.disk_gas(n, eta, seed=3)
        run = simulate(start, [], dt=0.01, t_end=0.6, boundary=square, collisions=elastic,
                       record="ends")  # fmt: skip
        packing = spheres.packing_with_walls(start, (0, 0), (1, 1))
        z = spheres.compressibility(run, start.r, 0.2)
        eos.append((packing, z, spheres.henderson(packing)))
    out = cradle.v[-1, :, 0]
    summary = {
        "collisions": {
            "cradle_velocities_out": out.tolist(),
            "break_shot_collisions": len(shot.collisions),
            "break_shot_cushion_contacts": len(shot.contacts),
            "break_shot_collision_work": shot.collision_work,
            "break_shot_work_residual": shot.work_residual,
            "gas_disks": n,
            "gas_collisions_per_disk": 2 * len(gas.collisions) / n,
            "gas_rayleigh_ks_p": p_value,
            "equation_of_state": [{"packing": eta, "Z": z, "henderson": h} for eta, z, h in eos],
        }
    }
    rows: list[Row] = [
        (
            "Newton's cradle: velocities out (m/s)",
            "-",
            ", ".join(f"{round(u, 12) + 0.0:.3g}" for u in out),
            "0, 0, 0, 0, 1",
        ),
        (
            "break shot: |ΔKE − cushions − collisions| (J)",
            "-",
            f"{abs(shot.work_residual):.2g}",
            "0",
        ),
        (
            f"hard-disk gas ({n}): speeds against Rayleigh, KS p",
            "-",
            f"{p_value:.2f} after {2 * len(gas.collisions) / n:.0f} contacts a disk",
            "> 0.01",
        ),
        *(
            (f"hard disks at packing {eta:.3f}: PV / NkT", "-", f"{z:.3f}", f"{h:.3f} (Henderson)")
            for eta, z, h in eos
        ),
    ]
    data = {"cradle": cradle, "shot": shot, "gas": gas, "sigma": sigma, "eos": eos,
            "radii": start.r}  # fmt: skip
    return Section(summary, rows, data)


#: The sections in the page's order: (key, progress label, function). A section
#: reads the sections before it from ``done`` (the exercises' hard one is the
#: two-body run).
#: The sections that read an earlier section's results (the demo computes them
#: in its own process, after those).
READS_EARLIER = frozenset({"exercises"})

SECTIONS = (
    ("superposition", "forces and work", superposition),
    ("projectile", "projectile", projectile),
    ("launch", "launch angle", launch),
    ("paths", "work along paths", paths),
    ("two_body", "two-body", two_body),
    ("bounce", "bouncing ball", bounce),
    ("integrators", "integrators", integrators),
    ("exercises", "exercises", exercises),
    ("clusters", "many bodies", clusters),
    ("collisions", "collisions", collisions),
)

"""``vecmech demo``: the chapter "Vectors in physics", end to end, with the library.

Every section of the chapter is recomputed through the public API, beside what
the chapter's method gives and what an exact treatment gives. The output
directory receives PNG figures, three GIF animations, ``summary.json`` with
every number printed, and ``index.html``, a page that shows it all offline.
"""

from __future__ import annotations

import html
import json
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal

import numpy as np

from . import analytic
from . import vectors as vec
from .boundaries import Box
from .events import Plane
from .examples import example_path
from .forces import Constant, Force, Spring, UniformGravity
from .integrators import get_integrator
from .result import Result
from .run import simulate
from .scenario import Scenario
from .system import System

__all__ = ["CHAPTER", "run_demo"]

G = 9.81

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


def _launch(
    deg: float, speed: float, wind: float, method: str, dt: float, locate: Literal["exact", "step"]
) -> Result:
    s = System(2)
    th = math.radians(deg)
    s.add_particle("shot", 1.0, [0.0, 0.0], [speed * math.cos(th), speed * math.sin(th)])
    forces: list[Force] = [UniformGravity([0.0, -G], name="gravity")]
    if wind:
        forces.append(Constant([wind, 0.0], name="wind"))
    return simulate(
        s,
        forces,
        method=method,
        dt=dt,
        max_steps=100_000,
        events=[Plane("ground", "y", 0.0, "down", terminal=True, locate=locate)],
    )


def _fan(speed: float, wind: float, angles_deg: np.ndarray) -> np.ndarray:
    """The chapter's experiment as one system: every angle at once, frozen on landing."""
    s = System(2)
    th = np.radians(angles_deg)
    v = speed * np.stack([np.cos(th), np.sin(th)], axis=1)
    s.add_particles(np.zeros_like(v), v, np.ones(len(th)), [f"shot[{i}]" for i in range(len(th))])
    forces: list[Force] = [UniformGravity([0.0, -G], name="gravity")]
    if wind:
        forces.append(Constant([wind, 0.0], name="wind"))
    r = simulate(
        s,
        forces,
        method="euler-cromer",
        dt=0.02,
        max_steps=2000,
        events=[Plane("ground", "y", 0.0, "down", freeze=True, locate="step")],
    )
    return np.asarray(r.x[-1, :, 0])


def _optimum(speed: float, wind: float) -> tuple[float, float, int]:
    """Best angle (deg) by a bounded scalar optimiser on the exactly located range."""
    from scipy.optimize import minimize_scalar

    calls = 0

    def neg_range(deg: float) -> float:
        nonlocal calls
        calls += 1
        return -float(_launch(deg, speed, wind, "verlet", 0.02, "exact").x[-1, 0, 0])

    opt = minimize_scalar(neg_range, bounds=(20.0, 70.0), method="bounded", options={"xatol": 1e-9})
    return float(opt.x), float(-opt.fun), calls


def _ball(resolve: str, method: str, e: float) -> Result:
    s = System(2)
    s.add_particle("ball", 1.0, [0.0, 5.0], [3.5, 4.0])
    return simulate(
        s,
        [UniformGravity([0.0, -G], name="gravity")],
        method=method,
        dt=0.03,
        max_steps=600,
        boundary=Box([-5.0, 0.0], [5.0, 8.0], e, resolve),
    )


def _oscillator(method: str, dt: float, t_end: float, **kw: Any) -> Result:
    s = System(1)
    s.add_particle("bob", 1.0, [1.0], [0.0])
    return simulate(
        s,
        [Spring(1.0, particle="bob", anchor=[0.0], name="spring")],
        method=method,
        dt=dt,
        t_end=t_end,
        **kw,
    )


def _fixed(x: Any, nd: int) -> str:
    return f"{x:.{nd}f}"


class _Demo:
    def __init__(self, out: Path, log: Callable[[str], None]) -> None:
        self.out = out
        self.log = log
        self.summary: dict[str, Any] = {}
        self.figures: list[tuple[str, str, str]] = []  # file, title, caption
        self.rows: list[tuple[str, str, str, str]] = []  # quantity, chapter, ours, exact

    def save(self, fig: Any, name: str, title: str, caption: str) -> None:
        import matplotlib.pyplot as plt

        fig.savefig(self.out / name, dpi=110)
        plt.close(fig)
        self.figures.append((name, title, caption))

    # -- sections ---------------------------------------------------------------
    def superposition(self) -> None:
        import matplotlib.pyplot as plt

        from . import plot

        F = np.array([[3.0, 1.0], [-1.0, 2.5], [0.5, -1.5]])
        net = vec.net_force(F)
        Fw, d = np.array([4.0, 2.0]), np.array([3.0, 0.5])
        W = float(vec.work(Fw, d))
        theta = float(vec.angle(Fw, d, degrees=True))
        comp = float(vec.component(Fw, d))
        fig, axs = plt.subplots(1, 2, figsize=(13, 5.2), layout="constrained")
        plot.forces(F, ax=axs[0])
        plot.work_projection(Fw, d, ax=axs[1])
        self.save(
            fig,
            "01-superposition.png",
            "Forces as vectors",
            "Three forces tip to tail and their net force; work as the projection of F on d.",
        )
        self.summary["superposition"] = {
            "forces_N": F.tolist(),
            "net_force_N": net.tolist(),
            "net_force_magnitude_N": float(vec.magnitude(net)),
        }
        self.summary["work_projection"] = {
            "force_N": Fw.tolist(),
            "displacement_m": d.tolist(),
            "work_J": W,
            "angle_deg": theta,
            "component_along_d_N": comp,
        }

    def projectile(self) -> None:
        import matplotlib.pyplot as plt

        from . import plot

        chap = Scenario.from_file(example_path("projectile")).run()
        traj = chap.x[:, 0]
        i = int(np.argmax(traj[:, 1]))
        exact_ec = self._projectile("euler-cromer", "exact")
        exact_v = self._projectile("verlet", "exact")
        rk45 = self._projectile("rk45", "exact")
        T = 2 * 12.0 / G
        X = 8.0 * T + 0.5 * 0.5 * T**2
        fig, axs = plt.subplots(1, 2, figsize=(13, 5), layout="constrained")
        plot.trajectory(chap, ax=axs[0])
        axs[0].plot(
            *exact_v.x[-1, 0],
            "*",
            color="gold",
            ms=14,
            mec="k",
            label=f"exact landing x = {exact_v.x[-1, 0, 0]:.3f} m",
        )
        axs[0].axhline(0, color="k", lw=0.8)
        axs[0].legend(fontsize=8, loc="upper left")
        axs[0].set_title("Projectile under gravity and wind (chapter: Euler-Cromer, dt 0.05 s)")
        axs[1].plot(chap.t, chap.kinetic, color="tab:purple", lw=2, label="Euler-Cromer (chapter)")
        axs[1].plot(
            exact_v.t,
            exact_v.kinetic,
            "--",
            color="k",
            lw=1.4,
            label="velocity Verlet (exact for constant forces)",
        )
        axs[1].set_xlabel("t (s)")
        axs[1].set_ylabel("kinetic energy (J)")
        axs[1].set_title("KE = ½ m|v|² over time: drops to the apex, rises on the way down")
        axs[1].legend(fontsize=8)
        self.save(
            fig,
            "02-projectile.png",
            "Projectile under gravity and wind",
            "The chapter's run with velocity arrows, and kinetic energy over time.",
        )
        plot.animate(exact_v, self.out / "projectile.gif", title="projectile")
        ch = {
            "trajectory_points": len(chap.t),
            "max_height_m": float(traj[i, 1]),
            "max_height_at_x_m": float(traj[i, 0]),
            "final_kinetic_energy_J": float(chap.kinetic[-1]),
            "wind_work_J": chap.work["wind"],
            "energy_change_J": chap.energy_change,
            "numerical_energy_error_J": chap.work_residual,
        }
        self.summary["projectile"] = {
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
        self.rows += [
            (
                "projectile: trajectory points",
                str(CHAPTER["trajectory_points"]),
                str(len(chap.t)),
                "-",
            ),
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
            (
                "projectile: numerical energy error (J)",
                "-",
                _fixed(chap.work_residual, 2),
                "0",
            ),
        ]

    @staticmethod
    def _projectile(method: str, locate: Literal["exact", "step"]) -> Result:
        s = System(2)
        s.add_particle("ball", 1.0, [0.0, 0.0], [8.0, 12.0])
        forces = [UniformGravity([0.0, -G], name="gravity"), Constant([0.5, 0.0], name="wind")]
        return simulate(
            s,
            forces,
            method=method,
            dt=0.05,
            max_steps=10_000,
            rtol=1e-10,
            atol=1e-12,
            events=[Plane("ground", "y", 0.0, "down", terminal=True, locate=locate)],
        )

    def launch(self) -> None:
        from . import plot

        angles = np.linspace(5, 85, 80)
        out: dict[str, Any] = {}
        ranges = {}
        best = {}
        for label, wind in (("no wind", 0.0), ("wind 2 N", 2.0)):
            r = _fan(15.0, wind, angles)
            k = int(np.argmax(r))
            opt_deg, opt_range, calls = _optimum(15.0, wind)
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
                self.rows += [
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
                self.rows.append(
                    (
                        "launch with 2 N wind: best angle (deg)",
                        "-",
                        _fixed(angles[k], 1),
                        _fixed(opt_deg, 6),
                    )
                )
        ax = plot.launch_ranges(angles, ranges, best=best)
        ax.set_title("Launch angle experiment at 15 m/s (1 kg)")
        self.save(
            ax.figure,
            "03-launch-angle.png",
            "The launch-angle experiment",
            "Range against angle on the chapter's grid, without and with a 2 N wind; the "
            "dashed lines are the optima found by a scalar optimiser on the exact range.",
        )
        self.summary["launch"] = out

    def paths(self) -> None:
        from . import plot

        F = np.array([3.0, 1.5])
        A, B, C = np.array([0.0, 0.0]), np.array([4.0, 2.0]), np.array([1.0, 3.0])
        rng = np.random.default_rng(42)
        way = np.vstack([A, rng.uniform(0, 4, (8, 2)), B])
        paths = {
            "straight": np.vstack([A, B]),
            "via C": np.vstack([A, C, B]),
            "random waypoints": way,
        }
        works = {k: vec.path_work(F, p) for k, p in paths.items()}
        ax = plot.work_paths(F, paths)
        self.save(
            ax.figure,
            "04-work-paths.png",
            "Work along three paths",
            "A constant force does the same work on every path from A to B.",
        )
        self.summary["work_paths"] = {
            "force_N": F.tolist(),
            **{k.replace(" ", "_") + "_J": w for k, w in works.items()},
        }
        for key, label in (
            ("straight", "work: straight (J)"),
            ("via C", "work: via C (J)"),
            ("random waypoints", "work: random waypoints (J)"),
        ):
            ck = {
                "straight": "work_straight_J",
                "via C": "work_via_C_J",
                "random waypoints": "work_random_J",
            }[key]
            self.rows.append(
                (label, CHAPTER[ck], _fixed(works[key], 4), _fixed(float(F @ (B - A)), 4))
            )

    def two_body(self) -> None:
        import matplotlib.pyplot as plt

        from . import plot

        r = Scenario.from_file(example_path("two-body")).run()
        p = r.momentum()
        fig, axs = plt.subplots(1, 3, figsize=(17, 4.8), layout="constrained")
        plot.trajectory(r, ax=axs[0], arrows=12)
        axs[0].set_aspect("equal", adjustable="box")
        axs[0].set_title("Two bodies under mutual gravity (G = 1), 500 verlet steps")
        plot.momentum(r, ax=axs[1])
        plot.energy(r, ax=axs[2])
        self.save(
            fig,
            "05-two-body.png",
            "Two-body gravity (the hard exercise)",
            "Both trajectories, the total momentum (conserved to rounding) and the energy.",
        )
        plot.animate(r, self.out / "two-body.gif", title="two-body")
        drift = float(np.max(np.linalg.norm(p - p[0], axis=1)))
        self.summary["two_body"] = {
            "steps": r.steps,
            "momentum_initial": p[0].tolist(),
            "momentum_max_change": drift,
            "energy_max_relative_numerical_error": r.max_relative_energy_error,
        }
        self.rows.append(
            ("two-body: max change of total momentum", "conserved", f"{drift:.1e}", "0")
        )

    def bounce(self) -> None:
        import matplotlib.pyplot as plt

        from . import plot

        runs = {}
        for e in (0.85, 1.0):
            runs[e] = {
                "chapter: Euler-Cromer, clamp": _ball("clamp", "euler-cromer", e),
                "Euler-Cromer, exact contacts": _ball("exact", "euler-cromer", e),
                "Verlet, exact contacts": _ball("exact", "verlet", e),
            }
        fig, axs = plt.subplots(1, 3, figsize=(18, 5), layout="constrained")
        best = runs[0.85]["Verlet, exact contacts"]
        plot.speed_trajectory(
            best,
            box=([-5.0, 0.0], [5.0, 8.0]),
            ax=axs[0],
            title=f"Verlet, exact contacts: {len(best.contacts)} bounces, e = 0.85",
        )
        for ax, e in zip(axs[1:], (0.85, 1.0), strict=True):
            for n, (label, r) in enumerate(runs[e].items()):
                ax.plot(
                    r.t,
                    r.total_energy,
                    lw=1.6,
                    color=plot.COLORS[n],
                    label=f"{label}: walls {r.boundary_work:.2f} J, "
                    f"numerical {r.work_residual:.2f} J",
                )
            ax.set_xlabel("t (s)")
            ax.set_ylabel("total energy (J)")
            ax.set_title(
                f"Energy, restitution {e}"
                + (" (elastic: any loss is numerical)" if e == 1.0 else " (the chapter's)")
            )
            ax.legend(fontsize=7)
        self.save(
            fig,
            "06-bouncing-ball.png",
            "The bouncing ball",
            "The ball coloured by speed, and its energy under the chapter's clamp rule "
            "beside exactly resolved contacts. The ledger splits each loss into the walls' "
            "share (restitution) and the numerical share (integrator and contact rule).",
        )
        plot.animate(
            best,
            self.out / "bouncing-ball.gif",
            box=([-5.0, 0.0], [5.0, 8.0]),
            title="bouncing ball",
        )
        self.summary["bouncing_ball"] = {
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
        for label, r in runs[1.0].items():
            self.rows.append(
                (
                    f"ball, e = 1, {label}: energy lost, all numerical (J)",
                    "-",
                    f"{r.total_energy[0] - r.total_energy[-1]:.3g}",
                    "0",
                )
            )

    def integrators(self) -> None:
        import matplotlib.pyplot as plt

        from . import plot

        methods = ["euler", "euler-cromer", "verlet", "forest-ruth", "rk4"]
        declared = {m: get_integrator(m).order for m in [*methods, "rk45"]}
        long = {m: _oscillator(m, 0.05, 20 * 2 * math.pi) for m in methods}
        long["rk45"] = _oscillator("rk45", 0.05, 20 * 2 * math.pi, rtol=1e-8, atol=1e-11)
        dts = np.array([0.04, 0.02, 0.01, 0.005])
        t_end = 2.0
        exact_x, exact_v = analytic.harmonic_oscillator(np.array([t_end]), 1.0, 0.0, 1.0)

        def err(r: Result) -> float:
            return float(abs(r.x[-1, 0, 0] - exact_x[0]) + abs(r.v[-1, 0, 0] - exact_v[0]))

        errors: dict[str, list[float]] = {
            m: [err(_oscillator(m, h, t_end)) for h in dts] for m in methods
        }
        orders = {m: float(np.polyfit(np.log(dts), np.log(errors[m]), 1)[0]) for m in methods}
        tols = [1e-5, 1e-6, 1e-7, 1e-8]
        rk = [_oscillator("rk45", 0.05, t_end, rtol=tol, atol=tol * 1e-3) for tol in tols]
        mean_dt = np.array([t_end / r.steps for r in rk])
        rk_err = [err(r) for r in rk]
        orders["rk45"] = float(np.polyfit(np.log(mean_dt), np.log(rk_err), 1)[0])
        fig, axs = plt.subplots(1, 2, figsize=(14, 5), layout="constrained")
        plot.energy_error(long, ax=axs[0])
        axs[0].set_title("Harmonic oscillator, dt 0.05 s, 20 periods: energy error")
        plot.convergence(dts, errors, orders=orders, ax=axs[1])
        axs[1].loglog(
            mean_dt,
            rk_err,
            "o-",
            color=plot.COLORS[len(methods)],
            lw=1.6,
            label=f"rk45 (mean step), order {orders['rk45']:.2f}",
        )
        axs[1].legend(fontsize=8)
        axs[1].set_title("Error at t = 2 s against step size, with fitted orders")
        self.save(
            fig,
            "07-integrators.png",
            "Integrators compared",
            "Energy error over 20 periods (Euler grows, the symplectic methods stay "
            "bounded, rk4 drifts slowly) and the measured order of each method.",
        )
        self.summary["integrators"] = {
            "scenario": "harmonic oscillator, m = 1 kg, k = 1 N/m, x0 = 1 m",
            "measured_order": orders,
            "declared_order": declared,
            "max_relative_energy_error_20_periods": {
                m: r.max_relative_energy_error for m, r in long.items()
            },
            "force_evaluations_20_periods": {m: r.nfev for m, r in long.items()},
        }
        for m in [*methods, "rk45"]:
            self.rows.append(
                (
                    f"order of {m}",
                    "-",
                    f"{orders[m]:.2f}",
                    str(declared[m]),
                )
            )

    def exercises(self) -> None:
        import matplotlib.pyplot as plt

        F = vec.net_force([[2.0, 3.0], [-1.0, 4.0], [0.0, -5.0]])
        a = vec.acceleration(F, 2.0)
        Fw, d = np.array([5.0, 2.0, -1.0]), np.array([3.0, 0.0, 4.0])
        W = float(vec.work(Fw, d))
        Wz = float(Fw[2] * d[2])
        tau = vec.torque([0.3, 0.0, 0.0], [0.0, 50.0, 0.0])
        # medium 1: from (0, 5) m at (2, 0) m/s under gravity, to the ground
        s = System(2)
        s.add_particle("p", 1.0, [0.0, 5.0], [2.0, 0.0])
        t_hit = analytic.landing(5.0, 0.0, G)
        fig, ax = plt.subplots(figsize=(7, 4.8), layout="constrained")
        med = {}
        for method, style in (("euler-cromer", "o"), ("verlet", "s")):
            r = simulate(s, [UniformGravity([0.0, -G])], method=method, dt=0.05, t_end=t_hit)
            xa, _ = analytic.constant_acceleration(r.t, [0.0, 5.0], [2.0, 0.0], [0.0, -G])
            med[method] = float(np.max(np.linalg.norm(r.x[:, 0] - xa, axis=1)))
            ax.plot(
                r.x[:, 0, 0],
                r.x[:, 0, 1],
                style,
                ms=4,
                mfc="none",
                label=f"{method}, dt 0.05 s: max error {med[method]:.2g} m",
            )
        tt = np.linspace(0, t_hit, 200)
        xa, _ = analytic.constant_acceleration(tt, [0.0, 5.0], [2.0, 0.0], [0.0, -G])
        ax.plot(
            xa[:, 0], xa[:, 1], "k-", lw=1.5, label=r"analytic $x_0 + v_0 t + \frac{1}{2} a t^2$"
        )
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title("Medium 1: simulated against analytic")
        ax.legend(fontsize=8)
        self.save(
            fig,
            "08-medium-1.png",
            "Exercise medium 1",
            "A fall from (0, 5) m at 2 m/s: Euler-Cromer against velocity Verlet and the "
            "analytic parabola.",
        )
        self.summary["exercises"] = {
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
            "medium_1": {"max_error_m": med, "landing_time_s": t_hit},
            "medium_2": {
                "torque_Nm": tau.tolist(),
                "magnitude_Nm": float(vec.magnitude(tau)),
                "turns": "counter-clockwise seen from +z (the torque points along +z)",
            },
            "hard": {"momentum_max_change": self.summary["two_body"]["momentum_max_change"]},
        }
        self.rows += [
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

    # -- output -----------------------------------------------------------------
    def write(self, elapsed: float) -> None:
        self.summary["chapter_printed"] = CHAPTER
        self.summary["table"] = [
            {"quantity": q, "chapter": c, "vecmech": o, "exact": e} for q, c, o, e in self.rows
        ]
        self.summary["figures"] = [f for f, _, _ in self.figures]
        self.summary["animations"] = ["projectile.gif", "bouncing-ball.gif", "two-body.gif"]
        self.summary["elapsed_s"] = elapsed
        tmp = self.out / ".summary.json.tmp"
        tmp.write_text(json.dumps(self.summary, indent=2, default=float) + "\n")
        tmp.replace(self.out / "summary.json")
        (self.out / "index.html").write_text(self.page())

    def page(self) -> str:
        e = html.escape
        rows = "\n".join(
            f"<tr><td>{e(q)}</td><td>{e(c)}</td><td>{e(o)}</td><td>{e(x)}</td></tr>"
            for q, c, o, x in self.rows
        )
        figs = "\n".join(
            f'<figure><h2>{e(t)}</h2><img src="{e(f)}" alt="{e(t)}"><figcaption>{e(c)}'
            "</figcaption></figure>"
            for f, t, c in self.figures
        )
        gifs = "\n".join(
            f'<figure><img src="{g}" alt="{g}"><figcaption>{g}</figcaption></figure>'
            for g in ("projectile.gif", "bouncing-ball.gif", "two-body.gif")
        )
        return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<title>vecmech: Vectors in physics, end to end</title>
<style>
body {{ font-family: sans-serif; max-width: 1200px; margin: 2em auto; padding: 0 1em; }}
table {{ border-collapse: collapse; margin: 1em 0; }}
td, th {{ border: 1px solid #bbb; padding: 4px 10px; text-align: left; }}
th {{ background: #eee; }}
img {{ max-width: 100%; border: 1px solid #ddd; }}
.gifs {{ display: flex; gap: 1em; flex-wrap: wrap; }}
.gifs img {{ width: 360px; }}
</style></head><body>
<h1>Vectors in physics, end to end</h1>
<p>Every number below was computed by vecmech. "Chapter" is what the chapter prints, with its
method (Euler-Cromer, stop at the first step below ground); "vecmech" is the same method
run by the library; "exact" is an exactly located event with velocity Verlet, an optimiser,
or the closed form.</p>
<table><tr><th>quantity</th><th>chapter</th><th>vecmech</th><th>exact</th></tr>
{rows}
</table>
<h2>Animations</h2>
<div class="gifs">{gifs}</div>
{figs}
<p>All numbers: <a href="summary.json">summary.json</a>.</p>
</body></html>
"""

    def table(self) -> str:
        widths = [
            max(len(r[i]) for r in [("quantity", "chapter", "vecmech", "exact"), *self.rows])
            for i in range(4)
        ]
        lines = []
        for r in [("quantity", "chapter", "vecmech", "exact"), *self.rows]:
            lines.append("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip())
            if r[0] == "quantity":
                lines.append("  ".join("-" * w for w in widths))
        return "\n".join(lines)


def run_demo(out: str | Path = "vecmech-demo", *, quiet: bool = False) -> dict[str, Any]:
    """Run the whole chapter demo into ``out``; returns the summary dict.

    Prints a line per section as it goes (not with ``quiet``), then the table of
    the chapter's numbers beside vecmech's and what was written.
    """
    import matplotlib

    matplotlib.use("Agg")
    start = time.perf_counter()
    path = Path(out)
    path.mkdir(parents=True, exist_ok=True)

    def log(msg: str) -> None:
        sys.stdout.write(msg + "\n")

    def progress(msg: str) -> None:
        if not quiet:
            log(msg)

    d = _Demo(path, progress)
    for name, step in (
        ("forces and work", d.superposition),
        ("projectile", d.projectile),
        ("launch angle", d.launch),
        ("work along paths", d.paths),
        ("two-body", d.two_body),
        ("bouncing ball", d.bounce),
        ("integrators", d.integrators),
        ("exercises", d.exercises),
    ):
        t0 = time.perf_counter()
        step()
        progress(f"  {name:<18} {time.perf_counter() - t0:5.1f} s")
    elapsed = time.perf_counter() - start
    d.write(elapsed)
    progress("")
    log(d.table())
    log(
        f"\nwrote {len(d.figures)} figures, 3 animations, summary.json and index.html to {path} "
        f"in {elapsed:.1f} s"
    )
    return d.summary

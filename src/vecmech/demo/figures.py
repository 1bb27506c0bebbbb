"""The demo's figures and animations, drawn from each section's data
(:mod:`.sections`) with :mod:`vecmech.plot`; matplotlib is imported here only."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from .. import plot

__all__ = ["ANIMATIONS", "FIGURES", "Figure"]

#: A figure on the page: file name, title, caption.
Figure = tuple[str, str, str]

#: The animations, in the page's order.
ANIMATIONS = ("projectile.gif", "bouncing-ball.gif", "two-body.gif", "hard-disks.gif")

BOX = ([-5.0, 0.0], [5.0, 8.0])

#: The unit system of the many-body figures, named on each panel that uses it.
NBODY_UNITS = "N-body units: G = M = R = 1"


def _save(fig: Any, out: Path, name: str, title: str, caption: str) -> Figure:
    import matplotlib.pyplot as plt

    fig.savefig(out / name, dpi=110)
    plt.close(fig)
    return name, title, caption


def superposition(data: dict[str, Any], out: Path) -> list[Figure]:
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(1, 2, figsize=(13, 5.2), layout="constrained")
    plot.forces(data["forces"], ax=axs[0])
    plot.work_projection(data["force"], data["displacement"], ax=axs[1])
    caption = "Three forces tip to tail and their net force; work as the projection of F on d."
    return [_save(fig, out, "01-superposition.png", "Forces as vectors", caption)]


def projectile(data: dict[str, Any], out: Path) -> list[Figure]:
    import matplotlib.pyplot as plt

    chap, exact_v = data["chapter"], data["verlet"]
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
    plot.legend(axs[0])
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
    plot.legend(axs[1])
    figure = _save(
        fig,
        out,
        "02-projectile.png",
        "Projectile under gravity and wind",
        "The chapter's run with velocity arrows, and kinetic energy over time.",
    )
    plot.animate(exact_v, out / "projectile.gif", title="projectile")
    return [figure]


def launch(data: dict[str, Any], out: Path) -> list[Figure]:
    ax = plot.launch_ranges(data["angles"], data["ranges"], best=data["best"])
    ax.set_title("Launch angle experiment at 15 m/s (1 kg)")
    caption = (
        "Range against angle on the chapter's grid, without and with a 2 N wind; the "
        "dashed lines are the optima found by a scalar optimiser on the exact range."
    )
    return [_save(ax.figure, out, "03-launch-angle.png", "The launch-angle experiment", caption)]


def paths(data: dict[str, Any], out: Path) -> list[Figure]:
    ax = plot.work_paths(data["force"], data["paths"])
    caption = "A constant force does the same work on every path from A to B."
    return [_save(ax.figure, out, "04-work-paths.png", "Work along three paths", caption)]


def two_body(data: dict[str, Any], out: Path) -> list[Figure]:
    import matplotlib.pyplot as plt

    r = data["result"]
    fig, axs = plt.subplots(1, 3, figsize=(17, 4.8), layout="constrained")
    plot.trajectory(r, ax=axs[0], arrows=12)
    axs[0].set_aspect("equal", adjustable="box")
    axs[0].set_title("Two bodies, mutual gravity (G = 1 m³/(kg·s²)),\n500 verlet steps")
    plot.momentum(r, ax=axs[1])
    plot.energy(r, ax=axs[2])
    figure = _save(
        fig,
        out,
        "05-two-body.png",
        "Two-body gravity (the hard exercise)",
        "Both trajectories, the total momentum (conserved to rounding) and the energy.",
    )
    plot.animate(r, out / "two-body.gif", title="two-body")
    return [figure]


def bounce(data: dict[str, Any], out: Path) -> list[Figure]:
    import matplotlib.pyplot as plt

    runs = data["runs"]
    fig, axs = plt.subplots(1, 3, figsize=(18, 5), layout="constrained")
    best = runs[0.85]["Verlet, exact contacts"]
    plot.speed_trajectory(
        best,
        box=BOX,
        ax=axs[0],
        title=f"Verlet, exact contacts:\n{len(best.contacts)} bounces, e = 0.85",
    )
    for ax, e in zip(axs[1:], (0.85, 1.0), strict=True):
        for n, (label, r) in enumerate(runs[e].items()):
            ax.plot(
                r.t,
                r.total_energy,
                lw=1.6,
                color=plot.COLORS[n],
                label=f"{label}: walls {r.boundary_work:.2f} J, numerical {r.work_residual:.2f} J",
            )
        ax.set_xlabel("t (s)")
        ax.set_ylabel("total energy (J)")
        ax.set_title(
            f"Energy, restitution {e}"
            + (" (elastic: any loss is numerical)" if e == 1.0 else " (the chapter's)")
        )
        plot.legend(ax)
    figure = _save(
        fig,
        out,
        "06-bouncing-ball.png",
        "The bouncing ball",
        "The ball coloured by speed, and its energy under the chapter's clamp rule "
        "beside exactly resolved contacts. The ledger splits each loss into the walls' "
        "share (restitution) and the numerical share (integrator and contact rule).",
    )
    plot.animate(best, out / "bouncing-ball.gif", box=BOX, title="bouncing ball")
    return [figure]


def integrators(data: dict[str, Any], out: Path) -> list[Figure]:
    import matplotlib.pyplot as plt

    orders = data["orders"]
    fig, axs = plt.subplots(1, 2, figsize=(14, 5), layout="constrained")
    plot.energy_error(data["long"], ax=axs[0])
    axs[0].set_title("Harmonic oscillator, dt 0.05 s, 20 periods: energy error")
    plot.convergence(data["dts"], data["errors"], orders=orders, ax=axs[1])
    axs[1].loglog(
        data["rk45_mean_dt"],
        data["rk45_errors"],
        "o-",
        color=plot.COLORS[len(data["errors"])],
        lw=1.6,
        label=f"rk45 (mean step), order {orders['rk45']:.2f}",
    )
    plot.legend(axs[1])
    axs[1].set_title("Error at t = 2 s against step size, with fitted orders")
    caption = (
        "Energy error over 20 periods (Euler grows, the symplectic methods stay "
        "bounded, rk4 drifts slowly, rk45 at rtol 1e-8 drifts, ias15 stays at "
        "round-off) and the measured order of each fixed-step method and rk45."
    )
    return [_save(fig, out, "07-integrators.png", "Integrators compared", caption)]


def exercises(data: dict[str, Any], out: Path) -> list[Figure]:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.8), layout="constrained")
    for (method, (x, err)), style in zip(data["medium_1"].items(), ("o", "s"), strict=True):
        ax.plot(
            x[:, 0],
            x[:, 1],
            style,
            ms=4,
            mfc="none",
            label=f"{method}, dt 0.05 s: max error {err:.2g} m",
        )
    xa = data["parabola"]
    ax.plot(xa[:, 0], xa[:, 1], "k-", lw=1.5, label=r"analytic $x_0 + v_0 t + \frac{1}{2} a t^2$")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("Medium 1: simulated against analytic")
    plot.legend(ax)
    caption = (
        "A fall from (0, 5) m at 2 m/s: Euler-Cromer against velocity Verlet and the "
        "analytic parabola."
    )
    return [_save(fig, out, "08-medium-1.png", "Exercise medium 1", caption)]


def clusters(data: dict[str, Any], out: Path) -> list[Figure]:
    import matplotlib.pyplot as plt
    import numpy as np

    cold, eq, tff, tc = data["cold"], data["plummer"], data["tff"], data["tc"]
    fig, axs = plt.subplots(1, 3, figsize=(17, 4.8), layout="constrained")
    r = np.linalg.norm(cold.x - np.average(cold.x, axis=1, weights=cold.m)[:, None], axis=2)
    for q in (0.1, 0.5, 0.9):
        axs[0].plot(cold.t / tff, np.quantile(r, q, axis=1), label=f"{q:.0%} of the mass")
    axs[0].axvline(1.0, color="k", ls="--", lw=1, label="free-fall time")
    axs[0].set(xlabel="t / free-fall time", ylabel="radius (R)", yscale="log")
    axs[0].set_title(f"A cold uniform sphere collapses ({NBODY_UNITS})")
    plot.legend(axs[0])
    k = int(np.argmin(cold.potential))
    for row, label in ((0, "t = 0"), (k, f"t = {cold.t[k] / tff:.2f} free-fall times")):
        axs[1].scatter(cold.x[row, :, 0], cold.x[row, :, 1], s=1, label=label)
    axs[1].set(xlabel="x (R)", ylabel="y (R)", aspect="equal")
    axs[1].set_title("The sphere at the start and at its collapse")
    plot.legend(axs[1])
    for handle in axs[1].get_legend().legend_handles:
        handle.set_sizes([30.0])
    axs[2].plot(eq.t / tc, 2 * eq.kinetic / np.abs(eq.potential))
    axs[2].axhline(1.0, color="k", ls="--", lw=1)
    axs[2].set(xlabel="t / crossing time", ylabel="2K / |W| (dimensionless)", ylim=(0.8, 1.2))
    axs[2].set_title("A Plummer sphere stays in virial equilibrium")
    caption = (
        f"{cold.x.shape[1]} bodies under tree gravity (Barnes-Hut, theta 0.5 and 0.6, "
        "quadrupoles), in N-body units: G, the total mass M and the starting radius R "
        "(Plummer's scale radius) are 1. The collapse comes at the free-fall time "
        "(pi/2) sqrt(R^3 / (2 G M)); a Plummer sphere keeps 2K/|W| near 1."
    )
    return [_save(fig, out, "09-many-bodies.png", "Many bodies: tree gravity", caption)]


def collisions(data: dict[str, Any], out: Path) -> list[Figure]:
    import matplotlib.pyplot as plt
    import numpy as np

    from ..spheres import TABLE, henderson

    cradle, shot, gas, sigma = data["cradle"], data["shot"], data["gas"], data["sigma"]
    fig, axs = plt.subplots(1, 4, figsize=(22, 4.8), layout="constrained")
    for k, name in enumerate(cradle.names):
        axs[0].plot(cradle.t, cradle.v[:, k, 0], label=name)
    axs[0].set(xlabel="t (s)", ylabel="v_x (m/s)")
    axs[0].set_title("Newton's cradle: the velocity passes down the row")
    plot.legend(axs[0])
    for k in range(shot.x.shape[1]):
        axs[1].plot(shot.x[:, k, 0], shot.x[:, k, 1], lw=1)
        axs[1].plot(*shot.x[-1, k], "o", ms=5)
    axs[1].set(xlim=(0, TABLE[0]), ylim=(0, TABLE[1]), aspect="equal", xlabel="x (m)")
    axs[1].set_title(f"A break shot: {len(shot.collisions)} collisions in 3 s")
    speeds = np.linalg.norm(gas.v[-1], axis=1)
    axs[2].hist(speeds, bins=30, density=True, alpha=0.6, label="speeds at the end")
    u = np.linspace(0, speeds.max() * 1.1, 200)
    axs[2].plot(u, u / sigma**2 * np.exp(-(u**2) / (2 * sigma**2)), "k-", label="Rayleigh")
    axs[2].axvline(np.linalg.norm(gas.v[0], axis=1).mean(), color="r", ls="--", label="the start")
    axs[2].set(xlabel="speed (m/s)", ylabel="density")
    axs[2].set_title(f"{gas.x.shape[1]} hard disks: speeds relax to Rayleigh")
    plot.legend(axs[2])
    eta = np.linspace(0.02, 0.55, 100)
    axs[3].plot(eta, [henderson(e) for e in eta], "k-", label="Henderson (1975)")
    axs[3].plot([p for p, _, _ in data["eos"]], [z for _, z, _ in data["eos"]], "o",
                label="the collisions' virial")  # fmt: skip
    axs[3].set(xlabel="packing fraction", ylabel="PV / NkT")
    axs[3].set_title("The hard-disk equation of state")
    plot.legend(axs[3])
    caption = (
        "Contacts between spheres at their exact times: five elastic balls pass the "
        "velocity on; 15 racked balls broken by the cue ball (restitution 0.95, "
        "cushions 0.9); 2,000 disks that all start at one speed; the pressure of "
        "2,000 disks from their collisions at five packing fractions (the disks' area "
        "over the box grown by a radius: the walls stop their centres)."
    )
    saved = _save(fig, out, "10-collisions.png", "Collisions", caption)
    plot.animate_disks(gas, out / "hard-disks.gif", data["radii"], ((0, 0), (1, 1)),
                       title="2,000 hard disks")  # fmt: skip
    return [saved]


#: Each section's figures, by the section's key.
FIGURES: dict[str, Callable[[dict[str, Any], Path], list[Figure]]] = {
    "superposition": superposition,
    "projectile": projectile,
    "launch": launch,
    "paths": paths,
    "two_body": two_body,
    "bounce": bounce,
    "integrators": integrators,
    "exercises": exercises,
    "clusters": clusters,
    "collisions": collisions,
}

"""Figures: each one call that takes a Result (or plain vectors) and returns matplotlib Axes.

Every function accepts ``ax=`` to draw into an existing Axes; without it a new
figure is made with pyplot, so the figures show inline in a Jupyter notebook.
matplotlib is imported here only, and only when a figure is asked for.
Subscripts are written in mathtext (``$F_1$``), which every font can draw.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .result import Result

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "animate",
    "animate_disks",
    "convergence",
    "energy",
    "energy_error",
    "forces",
    "launch_ranges",
    "momentum",
    "speed_trajectory",
    "standard",
    "tension",
    "trajectory",
    "work_ledger",
    "work_paths",
    "work_projection",
]

FloatArray = NDArray[np.float64]
COLORS = [
    "tab:red", "tab:green", "tab:blue", "tab:orange", "tab:purple",
    "tab:brown", "tab:pink", "tab:gray", "tab:olive", "tab:cyan",
]  # fmt: skip
#: Past the colours, lines of a figure differ by their style.
LINESTYLES = ["-", "--", ":", "-."]


def _style(n: int) -> dict[str, str]:
    """The ``n``-th line of a figure: no two of its first 40 look alike."""
    return {"color": COLORS[n % len(COLORS)], "linestyle": LINESTYLES[n // len(COLORS) % 4]}


#: Variations below this fraction of a figure's scale are rounding: drawn as
#: nothing, never magnified into a trend.
ROUNDING = 1e-12


def _hold_rounding(ax: Axes, scale: float) -> None:
    """Keep a linear axis from magnifying rounding: where every line drawn on it
    varies by less than :data:`ROUNDING` of ``scale``, the y range is ``±5 %`` of
    the scale about them; and no offset is taken off the tick labels."""
    ax.ticklabel_format(axis="y", useOffset=False)
    lines = [np.asarray(ln.get_ydata(), dtype=float).ravel() for ln in ax.get_lines()]
    values = np.concatenate(lines) if lines else np.zeros(0)
    values = values[np.isfinite(values)]
    if not values.size or not scale > 0:
        return
    lo, hi = float(values.min()), float(values.max())
    if hi - lo < ROUNDING * scale:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - 0.05 * scale, mid + 0.05 * scale)


#: How far below its axes a legend starts (points): past the tick labels and the
#: x label, so the legend never sits on the data or on the axis' words.
LEGEND_DROP = 42.0


#: Labels longer than this (characters) are listed in one column, not two.
LEGEND_SHORT = 32


def legend(ax: Axes, *, columns: int = 2, fontsize: float = 8) -> None:
    """Give ``ax`` its legend off the data: centred below the axes, under the x
    label, in up to ``columns`` columns (one where a label is long), since a legend
    inside the frame hides what it names. The figure's constrained layout makes
    room for it."""
    from matplotlib.transforms import ScaledTranslation

    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return
    if max(len(label) for label in labels) > LEGEND_SHORT:
        columns = 1
    drop = ScaledTranslation(0.0, -LEGEND_DROP / 72.0, ax.figure.dpi_scale_trans)
    ax.legend(
        loc="upper center",
        bbox_to_anchor=(0.5, 0.0),
        bbox_transform=ax.transAxes + drop,
        ncol=min(columns, len(handles)),
        fontsize=fontsize,
        borderaxespad=0.0,
    )


def _axes(ax: Axes | None, size: tuple[float, float] = (6.4, 4.8)) -> Axes:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, new = plt.subplots(figsize=size, layout="constrained")
    return new


def _arrow(
    ax: Axes, start: ArrayLike, end: ArrayLike, color: str, lw: float = 2.0, style: str = "-"
) -> None:
    ax.annotate(
        "",
        xy=tuple(np.asarray(end, float)),
        xytext=tuple(np.asarray(start, float)),
        arrowprops={
            "arrowstyle": "-|>",
            "color": color,
            "lw": lw,
            "linestyle": style,
            "shrinkA": 0,
            "shrinkB": 0,
            "mutation_scale": 14,
        },
    )


def _fit(ax: Axes, points: FloatArray, pad: float = 0.15) -> None:
    lo, hi = points.min(axis=0), points.max(axis=0)
    span = np.maximum(hi - lo, 1e-9)
    ax.set_xlim(lo[0] - pad * span[0], hi[0] + pad * span[0])
    ax.set_ylim(lo[1] - pad * span[1], hi[1] + pad * span[1])


def forces(
    vectors: ArrayLike,
    labels: Sequence[str] | None = None,
    *,
    unit: str = "N",
    ax: Axes | None = None,
) -> Axes:
    """Superposition: the forces tip to tail and their net force.

    Parameters
    ----------
    vectors : array_like, shape (k, 2)
    labels : sequence of str, optional
        Mathtext labels; default ``$F_1$``, ``$F_2$``, ...
    """
    from .vectors import magnitude, net_force

    F = np.asarray(vectors, dtype=float)
    ax = _axes(ax)
    labels = list(labels) if labels else [f"$F_{{{i + 1}}}$" for i in range(len(F))]
    net = net_force(F)
    tip = np.zeros(2)
    pts = [tip.copy()]
    for i, f in enumerate(F):
        c = COLORS[i % len(COLORS)]
        _arrow(ax, [0, 0], f, c, 1.2, "--")  # from the origin, faint
        _arrow(ax, tip, tip + f, c, 2.2)  # tip to tail
        mid = tip + 0.5 * f
        ax.annotate(labels[i], mid, color=c, fontsize=12, xytext=(6, 6), textcoords="offset points")
        ax.plot([], [], color=c, lw=2.2, label=f"{labels[i]} = ({f[0]:g}, {f[1]:g}) {unit}")
        tip = tip + f
        pts += [tip.copy(), f]
    _arrow(ax, [0, 0], net, "black", 3.0)
    ax.plot(
        [],
        [],
        color="black",
        lw=3,
        label=(
            f"$F_{{net}}$ = ({net[0]:.2f}, {net[1]:.2f}) {unit}, |$F_{{net}}$| = "
            f"{float(magnitude(net)):.2f} {unit}"
        ),
    )
    ax.plot(0, 0, "ko", ms=7)
    _fit(ax, np.asarray(pts))
    ax.set_aspect("equal", adjustable="box")
    ax.axhline(0, color="k", lw=0.5)
    ax.axvline(0, color="k", lw=0.5)
    ax.set_xlabel(f"$F_x$ ({unit})")
    ax.set_ylabel(f"$F_y$ ({unit})")
    ax.set_title(
        "Force superposition: $F_{net} = " + " + ".join(lab.strip("$") for lab in labels) + "$"
    )
    legend(ax)
    return ax


def free_body(
    result: Result | Any, particle: str | None = None, t: float | None = None,
    *, ax: Axes | None = None,
) -> Axes:  # fmt: skip
    """A particle's free-body diagram: each force on it as an arrow from the
    particle, to one scale, labelled with its name and magnitude, and the net
    force (dashed); the title gives ``|ΣF - m a|``, the check that no force is
    missing. In three dimensions the x-y projection is drawn.

    Parameters
    ----------
    result : Result or FreeBody
        A run (with ``particle`` and ``t``: see :meth:`Result.forces`), or one
        diagram already made.
    particle : str, optional
    t : float, optional
        A recorded time (s): the nearest is taken.
    """
    body = result.forces(t)[str(particle)] if isinstance(result, Result) else result
    ax = _axes(ax, (6.4, 5.6))
    entries = [*body.forces.items(), ("net force", body.net)]
    vectors = [_in_plane(F) for _, F in entries]
    for n, ((name, F), vec) in enumerate(zip(entries, vectors, strict=True)):
        net = name == "net force"
        color = "black" if net else _style(n)["color"]
        _arrow(ax, [0.0, 0.0], vec, color, 3.0 if net else 2.2, "--" if net else "-")
        size = float(np.linalg.norm(np.asarray(F, float)))
        ax.plot([], [], color=color, lw=2.2, linestyle="--" if net else "-",
                label=f"{name}: {size:.4g} N")  # fmt: skip
        if size > 0.0:
            tip = (float(vec[0]), float(vec[1]))
            ax.annotate(name, tip, color=color, fontsize=10, xytext=(4, 4),
                        textcoords="offset points")  # fmt: skip
    ax.plot(0.0, 0.0, "ko", ms=8)
    points = np.asarray([[0.0, 0.0], *vectors])
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    half = 0.65 * max(float(np.max(np.ptp(points, axis=0))), 1e-300)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_aspect("equal", adjustable="box")
    ax.axhline(0, color="k", lw=0.5)
    ax.axvline(0, color="k", lw=0.5)
    ax.set_xlabel("$F_x$ (N)")
    ax.set_ylabel("$F_y$ (N)")
    check = "" if not np.isfinite(body.residual) else f"; |ΣF − m a| = {body.residual:.2g} N"
    ax.set_title(f"Forces on {body.particle} at t = {body.t:.6g} s{check}")
    legend(ax)
    return ax


def _in_plane(F: Sequence[float]) -> FloatArray:
    """A force's arrow on the page, shape ``(2,)``: along x in one dimension, its
    x-y projection in three."""
    out = np.zeros(2)
    out[: min(len(F), 2)] = np.asarray(F, float)[:2]
    return out


def work_projection(force: ArrayLike, displacement: ArrayLike, *, ax: Axes | None = None) -> Axes:
    """Work as a projection: F, d, the component of F along d, W and the angle (2-D)."""
    from .vectors import angle, component, projection, work

    F = np.asarray(force, dtype=float)
    d = np.asarray(displacement, dtype=float)
    ax = _axes(ax)
    W = float(work(F, d))
    th = float(angle(F, d, degrees=True))
    comp = float(component(F, d))
    P = projection(F, d)
    _arrow(ax, [0, 0], d, "tab:blue", 2.5)
    _arrow(ax, [0, 0], F, "tab:red", 2.5)
    _arrow(ax, [0, 0], P, "tab:orange", 2.0, "--")
    ax.plot([F[0], P[0]], [F[1], P[1]], "k:", lw=1)
    ax.plot([], [], color="tab:red", lw=2.5, label=f"F = ({F[0]:g}, {F[1]:g}) N")
    ax.plot([], [], color="tab:blue", lw=2.5, label=f"d = ({d[0]:g}, {d[1]:g}) m")
    ax.plot(
        [],
        [],
        color="tab:orange",
        lw=2,
        ls="--",
        label=r"component of F along d: $F\cdot\hat{d}$ = " + f"{comp:.2f} N",
    )
    ax.text(
        0.03,
        0.97,
        f"W = F·d = {W:.1f} J\nθ = {th:.1f}°",
        transform=ax.transAxes,
        va="top",
        fontsize=11,
        bbox={"boxstyle": "round", "fc": "lightyellow", "alpha": 0.9},
    )
    _fit(ax, np.vstack([np.zeros(2), F, d, P]))
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (N or m)")
    ax.set_ylabel("y (N or m)")
    ax.set_title("Work = F · d: only the component along d counts")
    legend(ax)
    return ax


_LABELLED = 12  # paths named one by one in the legend; past this, one entry for all
_ARROWS_SHOWN = 240  # velocity arrows drawn at most, shared out among the paths


def _rows(result: Result, particles: Sequence[str] | None) -> list[int]:
    if particles is None:
        return list(range(len(result.names)))
    return [result.names.index(p) for p in particles]


def _nice(value: float) -> float:
    """A round number (1, 2 or 5 times a power of ten) at or below ``value > 0``."""
    power = 10.0 ** np.floor(np.log10(value))
    return float(max(m for m in (1.0, 2.0, 5.0) if m * power <= value * (1 + 1e-12)) * power)


def trajectory(
    result: Result,
    particles: Sequence[str] | None = None,
    *,
    arrows: int = 10,
    ax: Axes | None = None,
) -> Axes:
    """Paths with velocity arrows (x-y plane; position against time in 1-D).

    Every particle is drawn (or those named in ``particles``); up to 12 are named
    in the legend, more are counted there. The velocity arrows of all paths share
    one scale, shown by a key: the longest is an eighth of the picture, and a slow
    body's arrow is short.
    ``arrows`` is the number of arrows per path, shared out when there are many.
    """
    from matplotlib.collections import LineCollection

    ax = _axes(ax)
    rows = _rows(result, particles)
    if result.d == 1:
        for n, i in enumerate(rows):
            ax.plot(result.t, result.x[:, i, 0], lw=1.8, label=_path_label(result, rows, n))
        ax.set_xlabel("t (s)")
        ax.set_ylabel("x (m)")
        ax.set_title(f"Position over time ({len(rows)} particles)")
        legend(ax)
        return ax
    x = result.x[:, rows, :2]  # (k, p, 2)
    v = result.v[:, rows, :2]
    colors = [COLORS[n % len(COLORS)] for n in range(len(rows))]
    lw = 1.8 if len(rows) <= _LABELLED else 0.8
    ax.add_collection(LineCollection(list(np.swapaxes(x, 0, 1)), colors=colors, linewidths=lw))
    if len(rows) <= _LABELLED:
        for n in range(len(rows)):
            ax.plot([], [], "-", color=colors[n], lw=lw, label=_path_label(result, rows, n))
    else:
        ax.plot([], [], "-", color="tab:gray", lw=lw, label=f"{len(rows)} paths")
    ax.scatter(x[0, :, 0], x[0, :, 1], c=colors, marker="o", s=36 if len(rows) <= 50 else 6)
    ax.scatter(x[-1, :, 0], x[-1, :, 1], c=colors, marker="s", s=36 if len(rows) <= 50 else 6)
    per_path = max(1, min(arrows, _ARROWS_SHOWN // max(len(rows), 1)))
    skip = max(len(result.t) // per_path, 1)
    _velocity_arrows(ax, x[::skip], v[::skip], colors)
    ax.set_aspect("equal", adjustable="datalim")  # angles as they are: a 32° bounce looks 32°
    ax.autoscale_view()
    ax.plot([], [], "ko", ms=6, label="start")
    ax.plot([], [], "ks", ms=6, label="end")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"Trajectory ({result.method}), velocity arrows")
    legend(ax)
    return ax


def _path_label(result: Result, rows: Sequence[int], n: int) -> str:
    return f"{result.names[rows[n]]} path" if len(rows) <= _LABELLED else ""


def _velocity_arrows(ax: Axes, x: FloatArray, v: FloatArray, colors: Sequence[str]) -> None:
    """Arrows ``v (k, p, 2)`` at ``x (k, p, 2)``, one scale for all, with a key."""
    speed = np.linalg.norm(v, axis=2)
    vmax = float(np.max(speed[np.isfinite(speed)], initial=0.0))
    if vmax == 0.0:
        return
    span = float(np.max(np.ptp(x.reshape(-1, 2), axis=0)))
    span = span if span > 0 else 1.0
    scale = vmax / (span / 8)  # speed per unit of arrow length in data units
    cols = np.tile(np.asarray(colors, dtype=object), x.shape[0])
    q = ax.quiver(
        x[..., 0].ravel(),
        x[..., 1].ravel(),
        v[..., 0].ravel(),
        v[..., 1].ravel(),
        color=list(cols),
        alpha=0.55,
        angles="xy",
        scale_units="xy",
        scale=scale,
        width=0.004,
        label="velocity (arrows, one scale)",
    )
    ref = _nice(vmax)
    ax.quiverkey(q, 0.9, 0.04, ref, f"{ref:g} m/s", labelpos="W", coordinates="axes")


def energy(result: Result, *, ax: Axes | None = None) -> Axes:
    """Kinetic, potential and total energy over time."""
    ax = _axes(ax)
    ax.plot(result.t, result.kinetic, lw=1.8, label="kinetic")
    if np.any(result.potential != 0):
        ax.plot(result.t, result.potential, lw=1.8, label="potential")
    ax.plot(result.t, result.total_energy, "k", lw=2.2, label="total")
    _hold_rounding(ax, result.energy_scale)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("energy (J)")
    ax.set_title(
        f"Energy: change {result.energy_change:.3g} J, "
        f"numerical error {result.max_relative_energy_error:.2g} of scale"
    )
    legend(ax)
    return ax


def work_ledger(result: Result, *, ax: Axes | None = None) -> Axes:
    """The work-energy theorem over time: ΔKE, each force's work, walls, and the
    integrator's numerical error (what is left over)."""
    ax = _axes(ax)
    led = result.ledger()
    ax.plot(led["t"], led["kinetic"] - led["kinetic"].iloc[0], "k", lw=2.4, label="ΔKE")
    for name in result.work_names:
        ax.plot(led["t"], led[f"work:{name}"], lw=1.6, label=f"work by {name}")
    terms = ["Σ work"]
    if np.any(led["boundary"] != 0):
        ax.plot(led["t"], led["boundary"], lw=1.6, label="walls (restitution)")
        terms.append("walls")
    if "collision" in led and np.any(led["collision"] != 0):
        ax.plot(led["t"], led["collision"], lw=1.6, label="collisions (restitution)")
        terms.append("collisions")
    error, label = (
        led["numerical_error"],
        f"numerical error (integrator): {result.work_residual:.3g} J",
    )
    if np.all(np.abs(error) < ROUNDING * result.energy_scale):
        error, label = 0.0 * error, f"numerical error: below {ROUNDING:.0e} of the energy scale"
    ax.plot(led["t"], error, "--", color="tab:gray", lw=1.6, label=label)
    _hold_rounding(ax, result.energy_scale)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("work, energy (J)")
    ax.set_title(f"Work ledger: ΔKE = {' + '.join(terms)} + numerical error")
    legend(ax)
    return ax


def momentum(result: Result, *, ax: Axes | None = None) -> Axes:
    """Components of the total linear momentum over time."""
    ax = _axes(ax)
    p = result.momentum()
    for k in range(result.d):
        ax.plot(result.t, p[:, k], lw=1.8, label=f"$p_{'xyz'[k]}$")
    # the scale: the largest sum of the particles' momenta' sizes, Σ m |v|
    speeds = np.linalg.norm(result.v, axis=2)
    _hold_rounding(ax, float(np.max(speeds @ result.m, initial=0.0)))
    ax.set_xlabel("t (s)")
    ax.set_ylabel("total momentum (kg·m/s)")
    spread = float(np.max(np.abs(p - p[0]))) if len(p) else 0.0
    ax.set_title(f"Total momentum (max change {spread:.2g} kg·m/s)")
    legend(ax)
    return ax


def tension(result: Result, *, ax: Axes | None = None) -> Axes:
    """Each constraint's force over time: a rod's tension (positive: it pulls its
    ends together), a surface's normal force (positive: it pushes)."""
    ax = _axes(ax)
    words = [result.constraint_force(n) for n in range(len(result.constraint_names))]
    for n, name in enumerate(result.constraint_names):
        style = _style(n)
        ax.plot(result.t, result.tension[:, n], style["linestyle"], color=style["color"], lw=1.8,
                label=f"{words[n]} of {name}")  # fmt: skip
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("t (s)")
    named = " and ".join(dict.fromkeys(words))
    ax.set_ylabel(f"{named} (N)")
    pushes = "normal force" in words
    ax.set_title(f"{named[0].upper()}{named[1:]} (a string pulls, a surface pushes)" if pushes
                 else "Tension (positive pulls, negative pushes)")  # fmt: skip
    legend(ax)
    return ax


def standard(result: Result) -> Figure:
    """Trajectory, energy with work ledger, and momentum side by side; a run with
    rods adds their tensions."""
    import matplotlib.pyplot as plt

    panels = 5 if result.constraint_names else 4
    fig, axs = plt.subplots(1, panels, figsize=(5 * panels, 4.8), layout="constrained")
    trajectory(result, ax=axs[0])
    energy(result, ax=axs[1])
    work_ledger(result, ax=axs[2])
    momentum(result, ax=axs[3])
    if result.constraint_names:
        tension(result, ax=axs[4])
    return fig


def launch_ranges(
    angles_deg: ArrayLike,
    ranges: Mapping[str, ArrayLike],
    *,
    best: Mapping[str, float] | None = None,
    ax: Axes | None = None,
) -> Axes:
    """Range against launch angle for one or more settings, with the best angles marked."""
    ax = _axes(ax)
    a = np.asarray(angles_deg, float)
    for n, (label, r) in enumerate(ranges.items()):
        c = COLORS[(n + 2) % len(COLORS)]
        rr = np.asarray(r, float)
        exact = "exact" in label
        ax.plot(a, rr, ":" if exact else "-", color=c, lw=1.4 if exact else 2, label=label)
        if not exact:
            i = int(np.argmax(rr))
            ax.plot(a[i], rr[i], "o", color=c, ms=6)
    for n, (label, angle) in enumerate((best or {}).items()):
        ax.axvline(
            angle, color=COLORS[n % len(COLORS)], ls="--", lw=1.2, label=f"{label}: {angle:.4f}°"
        )
    ax.set_xlabel("launch angle (deg)")
    ax.set_ylabel("range (m)")
    ax.set_title("Range against launch angle")
    legend(ax)
    return ax


def work_paths(force: ArrayLike, paths: Mapping[str, ArrayLike], *, ax: Axes | None = None) -> Axes:
    """Paths between two points, each labelled with the work a constant force does on it."""
    from .vectors import path_work

    ax = _axes(ax, size=(6.4, 7.0))
    F = np.asarray(force, float)
    pts = []
    for n, (label, p) in enumerate(paths.items()):
        pp = np.asarray(p, float)
        pts.append(pp)
        ax.plot(
            pp[:, 0],
            pp[:, 1],
            "o-",
            color=COLORS[(n + 2) % len(COLORS)],
            lw=1.8,
            ms=4,
            label=f"{label}: W = {path_work(F, pp):.4f} J",
        )
    allp = np.vstack(pts)
    a, b = allp[0], np.asarray(next(iter(paths.values())), float)[-1]
    ax.annotate("A", a, xytext=(6, -14), textcoords="offset points", fontsize=12)
    ax.annotate("B", b, xytext=(6, 6), textcoords="offset points", fontsize=12)
    corner = allp.min(axis=0)
    span = allp.max(axis=0) - corner
    scale = 0.25 * float(np.max(span)) / float(np.linalg.norm(F))
    _arrow(ax, corner + 0.05 * span, corner + 0.05 * span + scale * F, "tab:red", 2.5)
    ax.plot([], [], color="tab:red", lw=2.5, label=f"F = ({F[0]:g}, {F[1]:g}) N (constant)")
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("Work of a constant force does not depend on the path")
    ax.margins(0.08)  # room for the A and B labels inside the frame
    legend(ax, columns=1)
    return ax


def speed_trajectory(
    result: Result,
    particle: int | str = 0,
    *,
    box: tuple[ArrayLike, ArrayLike] | None = None,
    title: str | None = None,
    ax: Axes | None = None,
) -> Axes:
    """A 2-D path coloured by speed, inside its box if given (``(min, max)``)."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    ax = _axes(ax)
    i = result.names.index(particle) if isinstance(particle, str) else int(particle)
    x = result.x[:, i]
    speed = np.linalg.norm(result.v[:, i], axis=1)
    sc = ax.scatter(x[:, 0], x[:, 1], c=speed, cmap="viridis", s=5)
    plt.colorbar(sc, ax=ax, label="speed (m/s)")
    if box is not None:
        lo, hi = (np.asarray(b, float) for b in box)
        ax.add_patch(
            Rectangle(
                (lo[0], lo[1]),
                hi[0] - lo[0],
                hi[1] - lo[1],
                fill=False,
                ec="tab:blue",
                lw=2,
                label="box",
            )
        )
        ax.set_xlim(lo[0] - 0.5, hi[0] + 0.5)
        ax.set_ylim(lo[1] - 0.5, hi[1] + 0.5)
        legend(ax)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or f"Path coloured by speed, {len(result.contacts)} contacts")
    return ax


def energy_error(results: Mapping[str, Result], *, ax: Axes | None = None) -> Axes:
    """Relative energy error ``|E - E0| / |E0|`` against time for several runs (log scale)."""
    ax = _axes(ax)
    for n, (label, r) in enumerate(results.items()):
        e = r.total_energy
        rel = np.abs(e - e[0]) / abs(e[0])
        ax.semilogy(
            r.t[1:],
            np.maximum(rel[1:], 1e-17),
            lw=1.4,
            **_style(n),
            label=f"{label} ({r.nfev} force evals)",
        )
    ax.set_xlabel("t (s)")
    ax.set_ylabel(r"relative energy error $|E - E_0| / |E_0|$ (dimensionless)")
    ax.set_title("Energy error against time")
    legend(ax)
    return ax


def convergence(
    dts: ArrayLike,
    errors: Mapping[str, ArrayLike],
    *,
    orders: Mapping[str, float] | None = None,
    ax: Axes | None = None,
) -> Axes:
    """Error against step size on log-log axes, with the fitted orders in the legend."""
    ax = _axes(ax)
    h = np.asarray(dts, float)
    for n, (label, err) in enumerate(errors.items()):
        extra = f", order {orders[label]:.2f}" if orders and label in orders else ""
        ax.loglog(
            h,
            np.asarray(err, float),
            marker="o",
            **_style(n),
            lw=1.6,
            label=f"{label}{extra}",
        )
    ax.set_xlabel("step dt (s)")
    ax.set_ylabel("error at t_end, |Δx| / (1 m) + |Δv| / (1 m/s)")
    ax.set_title("Error against step size")
    legend(ax)
    return ax


def animate(
    result: Result,
    path: str | Path,
    *,
    box: tuple[ArrayLike, ArrayLike] | None = None,
    frames: int = 60,
    fps: int = 20,
    title: str = "",
) -> Path:
    """Write a GIF of the particles moving (x-y plane), with fading trails.

    Returns the path written.
    """
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    out = Path(path)
    idx = np.unique(np.linspace(0, len(result.t) - 1, frames).astype(int))
    x = (
        result.x[:, :, :2]
        if result.d >= 2
        else np.stack([result.x[:, :, 0], np.zeros_like(result.x[:, :, 0])], axis=-1)
    )
    fig, ax = plt.subplots(figsize=(5, 4), layout="constrained")
    if box is not None:
        lo, hi = (np.asarray(b, float) for b in box)
        ax.add_patch(
            Rectangle((lo[0], lo[1]), hi[0] - lo[0], hi[1] - lo[1], fill=False, ec="tab:blue", lw=2)
        )
        pts = np.vstack([lo[:2], hi[:2]])
    else:
        pts = x.reshape(-1, 2)
    _fit(ax, pts, 0.08)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    n = x.shape[1]
    trails = [
        ax.plot([], [], "-", lw=1, color=COLORS[i % len(COLORS)], alpha=0.6)[0] for i in range(n)
    ]
    dots = ax.scatter(
        x[0, :, 0], x[0, :, 1], c=[COLORS[i % len(COLORS)] for i in range(n)], s=40, zorder=3
    )
    label = ax.set_title(title)

    def draw(k: int) -> None:
        j = idx[k]
        for i, tr in enumerate(trails):
            tr.set_data(x[: j + 1, i, 0], x[: j + 1, i, 1])
        dots.set_offsets(x[j])
        label.set_text(f"{title}  t = {result.t[j]:.2f} s")

    _write_gif(fig, [*trails, dots, label], draw, len(idx), fps, out)
    return out


def animate_disks(
    result: Result,
    path: str | Path,
    radii: ArrayLike,
    box: tuple[ArrayLike, ArrayLike],
    *,
    frames: int = 60,
    fps: int = 15,
    title: str = "",
) -> Path:
    """Write a GIF of disks of their true size (radii ``(n,)``) moving in a 2-D
    ``box`` (its corners), coloured by speed. Returns the path written."""
    import matplotlib.pyplot as plt
    from matplotlib.collections import EllipseCollection

    out = Path(path)
    idx = np.unique(np.linspace(0, len(result.t) - 1, frames).astype(int))
    lo, hi = (np.asarray(b, float) for b in box)
    size = 2 * np.asarray(radii, float)
    speed = np.linalg.norm(result.v, axis=2)
    fig, ax = plt.subplots(figsize=(4.5, 4.5), layout="constrained")
    ax.set(xlim=(lo[0], hi[0]), ylim=(lo[1], hi[1]), aspect="equal", xticks=[], yticks=[])
    disks = EllipseCollection(size, size, np.zeros_like(size), units="xy",
                              offsets=result.x[0, :, :2], offset_transform=ax.transData,
                              cmap="viridis")  # fmt: skip
    disks.set_array(speed[0])
    disks.set_clim(0.0, float(np.quantile(speed, 0.99)))
    ax.add_collection(disks)
    fig.colorbar(disks, ax=ax, label="speed (m/s)", shrink=0.8)
    label = ax.set_title(title)

    def draw(k: int) -> None:
        j = idx[k]
        disks.set_offsets(result.x[j, :, :2])
        disks.set_array(speed[j])
        label.set_text(f"{title}  t = {result.t[j]:.2f} s")

    _write_gif(fig, [disks, label], draw, len(idx), fps, out)
    return out


def _write_gif(
    fig: Figure, moving: list[Any], draw: Callable[[int], None], count: int, fps: int, out: Path
) -> None:
    """Write ``count`` frames of ``fig`` to the GIF ``out`` and close the figure.

    The still parts are laid out and drawn once; each frame, ``draw(k)`` updates the
    ``moving`` artists, which alone are drawn again over the still background
    (matplotlib's own writers redraw and lay out the whole figure every frame,
    which made the demo's four animations take most of its warm run).
    """
    import matplotlib.pyplot as plt
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    canvas: Any = FigureCanvasAgg(fig)  # (its drawing methods carry no type hints)
    for artist in moving:
        artist.set_animated(True)
    draw(0)
    canvas.draw()  # the layout and the still parts (animated artists are left out)
    fig.set_layout_engine("none")  # the layout stays as it is now
    background = canvas.copy_from_bbox(fig.bbox)
    frames = []
    for k in range(count):
        draw(k)
        canvas.restore_region(background)
        for artist in moving:
            fig.draw_artist(artist)
        frames.append(Image.fromarray(np.asarray(canvas.buffer_rgba()).copy()))
    plt.close(fig)
    frames[0].save(out, save_all=True, append_images=frames[1:], duration=int(1000 / fps), loop=0)

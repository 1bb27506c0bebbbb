"""Plotting API: every figure is one call, returns Axes/Figure, labelled with units."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")


import matplotlib.pyplot as plt
import numpy as np
import pytest

import vecmech as vm
from vecmech import plot
from vecmech.examples import example_path
from vecmech.scenario import Scenario


@pytest.fixture
def ball():
    s = vm.System(2)
    s.add_particle("ball", 1.0, [0.0, 5.0], [3.5, 4.0])
    return vm.simulate(
        s,
        [vm.UniformGravity([0, -9.81], name="gravity"), vm.Constant([0.5, 0], name="wind")],
        method="verlet",
        dt=0.03,
        t_end=6.0,
        boundary=vm.Box([-5, 0], [5, 8], 0.9),
    )


def labelled(ax, legend=True):
    assert ax.get_xlabel() and ax.get_ylabel() and ax.get_title()
    assert "(" in ax.get_xlabel() and "(" in ax.get_ylabel()  # units
    if legend:
        assert ax.get_legend() is not None
        assert legend_off_the_data(ax)
    return True


def legend_off_the_data(ax):
    """The legend overlaps neither the frame (the data) nor the x axis' ticks and label."""
    ax.figure.canvas.draw()
    box = ax.get_legend().get_window_extent()
    frame = ax.get_window_extent()
    words = ax.xaxis.get_tightbbox()
    assert not box.overlaps(frame), (box, frame)
    assert not box.overlaps(words), (box, words)
    return True


def test_result_figures(ball):
    for fn in (plot.trajectory, plot.energy, plot.work_ledger, plot.momentum):
        assert labelled(fn(ball))
    ax = plot.speed_trajectory(ball, box=([-5, 0], [5, 8]))
    assert labelled(ax)
    fig = plot.standard(ball)
    assert len(fig.axes) == 4
    assert all(legend_off_the_data(ax) for ax in fig.axes)


def test_vector_figures():
    assert labelled(plot.forces([[3, 1], [-1, 2.5], [0.5, -1.5]]))
    assert labelled(plot.work_projection([4, 2], [3, 0.5]))
    assert labelled(
        plot.work_paths([3, 1.5], {"straight": [[0, 0], [4, 2]], "via C": [[0, 0], [1, 3], [4, 2]]})
    )
    a = np.linspace(5, 85, 10)
    assert labelled(plot.launch_ranges(a, {"r": np.sin(np.radians(2 * a))}, best={"b": 45.0}))


def test_comparison_figures(ball):
    assert labelled(plot.energy_error({"verlet": ball}))
    assert labelled(plot.convergence([0.1, 0.05], {"x": [1e-2, 2.5e-3]}, orders={"x": 2.0}))


def test_draws_into_given_axes(ball):
    _fig, ax = plt.subplots()
    assert plot.energy(ball, ax=ax) is ax


def test_one_dimensional_trajectory():
    s = vm.System(1)
    s.add_particle("p", 1.0, [1.0], [0.0])
    r = vm.simulate(s, [vm.Spring(1.0, particle="p", anchor=[0.0])], dt=0.1, t_end=2)
    assert plot.trajectory(r).get_xlabel() == "t (s)"


def test_animation(tmp_path, ball):
    from PIL import Image

    path = plot.animate(ball, tmp_path / "b.gif", box=([-5, 0], [5, 8]), frames=12)
    with Image.open(path) as im:
        assert im.n_frames == 12


def test_animation_frames_keep_the_still_parts_and_move(tmp_path, ball):
    """Every frame shows the box and the axes (drawn once, under each frame), and
    the ball is somewhere else in the first and the last frame."""
    from PIL import Image

    path = plot.animate(ball, tmp_path / "b.gif", box=([-5, 0], [5, 8]), frames=12)
    frames = []
    with Image.open(path) as im:
        for k in range(im.n_frames):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB"), dtype=int))
    blue = [((f[..., 2] > 120) & (f[..., 0] < 80)).sum() for f in frames]  # the box's edges
    assert min(blue) > 500 and max(blue) - min(blue) < 0.1 * min(blue)
    ink = [(f.sum(axis=2) < 300).sum() for f in frames]  # axis labels and ticks
    assert min(ink) > 200
    assert np.abs(frames[0] - frames[-1]).sum() > 1000  # the ball moved


def test_a_trajectory_keeps_its_angles_and_the_ledger_names_every_term():
    # two balls meet head-on in a box: the walls and the collision each take energy
    s = vm.System.from_arrays(
        [[-1.0, 1.0], [1.0, 1.0]], [[2.0, 0.5], [-2.0, 0.5]], [1.0, 1.0], radius=[0.1, 0.1]
    )
    r = vm.simulate(
        s, [], method="verlet", dt=0.01, t_end=5.0, boundary=vm.Box([-3, 0], [3, 2], 0.5),
        collisions=vm.Collisions(restitution=0.5),
    )  # fmt: skip
    assert r.collision_work < 0 and r.boundary_work < 0
    ax = plot.trajectory(r)
    assert ax.get_aspect() == 1.0
    ax = plot.work_ledger(r)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "walls (restitution)" in labels and "collisions (restitution)" in labels
    assert ax.get_title() == "Work ledger: ΔKE = Σ work + walls + collisions + numerical error"


def test_a_damped_spring_books_its_spring_and_its_damping_apart():
    s = vm.System.from_arrays([[1.0]], [[0.0]], [1.0])
    spring = vm.Spring(4.0, particle=s.names[0], anchor=[0.0], damping=0.4)
    r = vm.simulate(s, [spring], method="rk4", dt=0.01, t_end=20.0)
    assert r.work_names == ["spring", "spring damping"]
    # the spring gave back what it stored (2 J less what is left), the damping took it
    assert r.work["spring"] == pytest.approx(2.0 - float(r.potential[-1]), abs=1e-12)
    assert r.work["spring damping"] == pytest.approx(r.energy_change, abs=1e-7)
    assert r.work["spring damping"] < -1.99
    assert "spring damping" in r.summary()["work"]


def test_no_two_lines_of_a_comparison_look_alike(ball):
    runs = {f"run {k}": ball for k in range(12)}
    ax = plot.energy_error(runs)
    looks = {(line.get_color(), line.get_linestyle()) for line in ax.get_lines()}
    assert len(looks) == 12
    assert "(1)" not in ax.get_ylabel()


def test_rounding_is_drawn_as_nothing_not_as_a_trend():
    # a free 1 kg particle at 1 m/s, its energy given a 3e-13 J drift: the size of
    # the rounding that was drawn as a steep trend under an offset label
    s = vm.System.from_arrays([[0.0, 0.0]], [[1.0, 0.0]], [1.0])
    r = vm.simulate(s, [], method="verlet", dt=0.01, t_end=1.0)
    r.kinetic = r.kinetic + 3e-13 * r.t
    ax = plot.energy(r)
    lo, hi = ax.get_ylim()
    assert hi - lo >= 0.09 * r.energy_scale  # not 3e-13 J
    ax = plot.work_ledger(r)
    error = next(ln for ln in ax.get_lines() if ln.get_label().startswith("numerical error"))
    assert "below 1e-12 of the energy scale" in error.get_label()
    assert np.all(error.get_ydata() == 0.0)


def test_momentum_conserved_to_rounding_is_drawn_flat():
    # two bodies whose total momentum wanders by ~1e-16 kg·m/s (the two-body
    # example's): drawn over ±5 % of the momenta's scale, not as a trend
    r = Scenario.from_file(example_path("two-body")).run()
    p = r.momentum()
    assert 0 < np.max(np.abs(p - p[0])) < 1e-12
    ax = plot.momentum(r)
    lo, hi = ax.get_ylim()
    scale = float(np.max(np.linalg.norm(r.v, axis=2) @ r.m))
    assert hi - lo >= 0.09 * scale
    assert ax.yaxis.get_major_formatter().get_offset() == ""


def test_a_run_with_rods_draws_their_tension():
    r = Scenario.from_file(example_path("pendulum")).run()
    fig = plot.standard(r)
    assert len(fig.axes) == 5
    ax = fig.axes[4]
    assert labelled(ax) and ax.get_ylabel() == "tension (N)"
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() == "tension of rod"]
    np.testing.assert_array_equal(line.get_ydata(), r.tension[:, 0])
    ledger = plot.work_ledger(r)
    assert "work by rod" in [ln.get_label() for ln in ledger.get_lines()]


def test_trajectory_draws_every_particle_of_a_fan():
    from vecmech.scenario import Scenario

    r = Scenario.from_file(example_path("launch-fan")).run()
    assert len(r.names) == 80
    ax = plot.trajectory(r)
    (paths,) = ax.collections[:1]
    assert len(paths.get_segments()) == 80
    np.testing.assert_array_equal(paths.get_segments()[79], r.x[:, 79, :2])


def test_velocity_arrows_share_one_scale_with_a_key():
    from vecmech.scenario import Scenario

    r = Scenario.from_file(example_path("kepler")).run()
    ax = plot.trajectory(r)
    (q,) = [c for c in ax.collections if isinstance(c, matplotlib.quiver.Quiver)]
    speeds = np.hypot(q.U, q.V)
    sun = r.names.index("sun")
    # one scale: arrow length in data units is speed / scale for every arrow
    assert q.scale_units == "xy" and q.scale > 0
    n = len(r.names)
    assert speeds.reshape(-1, n)[:, sun].max() < 1e-6 * speeds.max()
    keys = [a for a in ax.get_children() if isinstance(a, matplotlib.quiver.QuiverKey)]
    assert len(keys) == 1 and "m/s" in keys[0].text.get_text()

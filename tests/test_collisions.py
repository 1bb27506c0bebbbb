"""Contacts between spheres: closed forms, simultaneous contacts, a gas, refusals."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

import vecmech as vm
from texts import HEAD_ON
from vecmech import spheres
from vecmech.pair_roots import NO_TOUCH, first_touch, scratch
from vecmech.roots import hermite


def head_on(m1: float, m2: float, e: float, dt: float) -> vm.Result:
    """Rods of radius 0.1 at +-5 m/s with a gap of 1.83 m between their surfaces."""
    s = vm.System(1)
    s.add_particle("a", m1, [0.0], [5.0], radius=0.1)
    s.add_particle("b", m2, [2.03], [-5.0], radius=0.1)
    return vm.simulate(s, [], dt=dt, t_end=3.0, collisions=vm.Collisions(e))


def closed_form(m1: float, m2: float, e: float, u1: float, u2: float) -> tuple[float, float]:
    """Final velocities of a head-on contact with restitution ``e``."""
    p = m1 * u1 + m2 * u2
    return (p - m2 * e * (u1 - u2)) / (m1 + m2), (p + m1 * e * (u1 - u2)) / (m1 + m2)


@pytest.mark.parametrize("dt", [0.01, 0.3])
@pytest.mark.parametrize("e", [0.0, 0.5, 1.0])
@pytest.mark.parametrize("masses", [(1.0, 3.0), (2.0, 2.0), (5.0, 0.5)])
def test_head_on_closed_form(dt: float, e: float, masses: tuple[float, float]) -> None:
    r = head_on(*masses, e, dt)
    want = closed_form(*masses, e, 5.0, -5.0)
    np.testing.assert_allclose(r.v[-1, :, 0], want, rtol=0, atol=1e-12)
    assert len(r.collisions) == 1
    assert abs(r.collisions[0].t - 0.183) <= 1e-12  # 1.83 m closed at 10 m/s
    m = np.asarray(masses)
    assert abs(np.sum(m * r.v[-1, :, 0]) - np.sum(m * r.v[0, :, 0])) <= 1e-12
    assert abs(r.work_residual) <= 1e-12
    lost = 0.5 * (1 - e * e) * (m[0] * m[1] / m.sum()) * 100.0
    assert r.collision_work == pytest.approx(-lost, abs=1e-11)


def test_the_issue_targets() -> None:
    """m = 1 and 3 at +-5 m/s: -10 and 0 m/s elastic, -6.25 and -1.25 at e = 0.5."""
    for dt in (0.01, 0.3):
        np.testing.assert_allclose(head_on(1, 3, 1.0, dt).v[-1, :, 0], [-10, 0], atol=1e-12)
        np.testing.assert_allclose(head_on(1, 3, 0.5, dt).v[-1, :, 0], [-6.25, -1.25], atol=1e-12)


def test_pass_through_inside_one_step_is_caught() -> None:
    """At dt = 1 s the rods would cross each other inside one step (the ends show
    no overlap at all): the contact is still found, at its time."""
    r = head_on(1.0, 3.0, 1.0, 1.0)
    assert len(r.collisions) == 1 and abs(r.collisions[0].t - 0.183) <= 1e-12
    np.testing.assert_allclose(r.v[-1, :, 0], [-10, 0], atol=1e-12)


def contact_time(dx: np.ndarray, dv: np.ndarray, reach: float) -> float:
    """The first root of ``|dx + t dv| = reach``."""
    a, b, c = dv @ dv, 2 * dx @ dv, dx @ dx - reach * reach
    return float((-b - np.sqrt(b * b - 4 * a * c)) / (2 * a))


@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("e", [0.3, 1.0])
def test_oblique_contact_bookkeeping(d: int, e: float) -> None:
    rng = np.random.default_rng(d)
    x = np.zeros((2, d))
    x[1] = [1.0, 0.12, -0.05][:d]
    v = np.zeros((2, d))
    v[0] = [2.0, 0.3, 0.1][:d]
    v[1] = [-1.0, -0.2, 0.25][:d]
    m = np.array([1.5, 0.7])
    radii = np.array([0.1, 0.15])
    s = vm.System.from_arrays(x, v, m, names=["a", "b"], radius=radii)
    r = vm.simulate(s, [], dt=0.07, t_end=1.0, collisions=vm.Collisions(e))
    # by hand: the contact time, the normal there, the impulse along it
    tc = contact_time(x[1] - x[0], v[1] - v[0], radii.sum())
    n = (x[1] - x[0] + tc * (v[1] - v[0])) / radii.sum()
    u = (v[1] - v[0]) @ n
    J = -(1 + e) * u * m[0] * m[1] / m.sum()
    want = np.array([v[0] - J / m[0] * n, v[1] + J / m[1] * n])
    assert len(r.collisions) == 1
    c = r.collisions[0]
    assert abs(c.t - tc) <= 1e-12
    np.testing.assert_allclose(c.normal, n, atol=1e-12)
    assert c.impulse == pytest.approx(J, abs=1e-12)
    np.testing.assert_allclose(r.v[-1], want, atol=1e-12)
    # the tangential relative velocity is untouched
    rel0, rel1 = v[1] - v[0], r.v[-1, 1] - r.v[-1, 0]
    np.testing.assert_allclose(rel1 - (rel1 @ n) * n, rel0 - (rel0 @ n) * n, atol=1e-12)
    np.testing.assert_allclose(m @ r.v[-1], m @ v, atol=1e-13)
    lost = 0.5 * (1 - e * e) * (m[0] * m[1] / m.sum()) * u * u
    assert r.collision_work == pytest.approx(-lost, abs=1e-12)
    assert abs(r.work_residual) <= 1e-12
    del rng


def cradle(moving_from: str, gap: float = 0.0) -> vm.Result:
    """Five touching balls; the first (or last) one swings in at 1 m/s."""
    s = vm.System(2)
    for k in range(5):
        s.add_particle(f"b{k}", 0.2, [0.1 * k, 0.0], radius=0.05)
    x, v = s.x.copy(), s.v.copy()
    x[1:] += gap * np.arange(1, 5)[:, None] * np.array([1.0, 0.0])
    end = 0 if moving_from == "left" else 4
    x[end, 0] += -0.3 if end == 0 else 0.3
    v[end, 0] = 1.0 if end == 0 else -1.0
    s = vm.System.from_arrays(x, v, 0.2, names=s.names, radius=0.05)
    return vm.simulate(s, [], dt=0.01, t_end=1.0, collisions=vm.Collisions(1.0))


@pytest.mark.parametrize("side", ["left", "right"])
def test_newtons_cradle(side: str) -> None:
    r = cradle(side)
    want = [0, 0, 0, 0, 1.0] if side == "left" else [-1.0, 0, 0, 0, 0]
    assert r.v[-1, :, 0].tolist() == want  # equal masses exchange exact speeds
    np.testing.assert_allclose(r.v[-1, :, 1], 0.0, atol=0)
    assert len(r.collisions) == 4
    assert r.kinetic[-1] <= r.kinetic[0] * (1 + 1e-15)


def test_cradle_with_tiny_gaps_is_the_same() -> None:
    np.testing.assert_allclose(cradle("left", 1e-12).v[-1, :, 0], [0, 0, 0, 0, 1.0], atol=1e-12)


def test_chain_at_rest_stays_at_rest() -> None:
    s = vm.System(2)
    for k in range(4):
        s.add_particle(f"b{k}", 1.0, [0.2 * k, 0.0], radius=0.1)
    r = vm.simulate(s, [], dt=0.05, t_end=1.0, collisions=vm.Collisions(0.5))
    assert len(r.collisions) == 0
    assert np.all(r.x[-1] == r.x[0]) and np.all(r.v[-1] == 0)


def test_break_shot_keeps_momentum_and_never_creates_energy() -> None:
    s = spheres.break_shot()
    r = vm.simulate(s, [], dt=0.01, t_end=0.6, collisions=vm.Collisions(1.0))
    m = r.m[:, None]
    np.testing.assert_allclose((m * r.v[-1]).sum(axis=0), (m * r.v[0]).sum(axis=0), atol=1e-12)
    assert len(r.collisions) >= 15
    ke = r.kinetic
    assert abs(ke[-1] - ke[0]) <= 1e-12 * ke[0]
    assert abs(r.work_residual) <= 1e-12 * ke[0]
    moved = np.linalg.norm(r.x[-1] - r.x[0], axis=1) > 1e-3
    assert moved.sum() >= 10  # the rack breaks


def random_gas(n: int, box: float, radius: float, seed: int) -> vm.System:
    """Disks on a grid (no overlaps), every speed 1 m/s in a random direction."""
    rng = np.random.default_rng(seed)
    side = int(np.ceil(np.sqrt(n)))
    grid = (np.arange(side) + 0.5) / side * box
    gx, gy = np.meshgrid(grid, grid)
    x = np.c_[gx.ravel(), gy.ravel()][:n]
    angle = rng.uniform(0, 2 * np.pi, n)
    return vm.System.from_arrays(x, np.c_[np.cos(angle), np.sin(angle)], 1.0, radius=radius)


def worst_overlap(r: vm.Result, radius: float) -> float:
    """The largest overlap of any pair at any recorded time, in radii."""
    from vecmech.collisions import close_pairs

    rows = np.arange(r.x.shape[1])
    worst = 0.0
    for k in range(r.t.size):
        _, _, dist = close_pairs(r.x[k], np.full(rows.size, radius), rows, 0.0)
        if dist.size:
            worst = max(worst, float((2 * radius - dist).max()) / radius)
    return worst


def test_gas_in_a_box_keeps_energy_and_never_overlaps() -> None:
    radius = 0.012
    s = random_gas(150, 1.0, radius, seed=3)
    box = vm.Box([0, 0], [1, 1])
    r = vm.simulate(s, [], dt=0.01, t_end=1.5, boundary=box, collisions=vm.Collisions(1.0))
    assert len(r.collisions) > 500
    assert abs(r.kinetic[-1] - r.kinetic[0]) <= 1e-12 * r.kinetic[0]
    assert r.max_relative_energy_error <= 1e-12
    assert worst_overlap(r, radius) <= 1e-9
    inside = (r.x >= 0) & (r.x <= 1)
    assert inside.all()


def test_free_cloud_keeps_momentum() -> None:
    """A dense cloud with random velocities, no walls: momentum to rounding."""
    rng = np.random.default_rng(5)
    s = random_gas(64, 1.0, 0.05, seed=5)
    v = rng.normal(size=s.v.shape)
    m = rng.uniform(0.5, 2.0, s.n)
    s = vm.System.from_arrays(s.x, v, m, radius=0.05)
    r = vm.simulate(s, [], dt=0.02, t_end=1.0, collisions=vm.Collisions(0.8))
    assert len(r.collisions) > 30
    p0, p1 = m @ r.v[0], m @ r.v[-1]
    np.testing.assert_allclose(p1, p0, atol=1e-13 * np.abs(m[:, None] * v).sum())
    assert r.collision_work < 0
    assert abs(r.work_residual) <= 1e-12 * r.kinetic[0]


def test_speeds_relax_to_rayleigh() -> None:
    """Every disk starts at 1 m/s; after about 20 contacts a disk the speeds follow
    the 2-D Maxwell (Rayleigh) distribution with ``sigma^2 = <v^2> / 2``: a
    Kolmogorov-Smirnov test at the 1% level, on the speeds at four times far apart."""
    s = random_gas(200, 1.0, 0.02, seed=11)
    box = vm.Box([0, 0], [1, 1])
    r = vm.simulate(
        s, [], dt=0.01, t_end=2.0, boundary=box, collisions=vm.Collisions(1.0), record_every=50
    )
    per_disk = 2 * len(r.collisions) / s.n
    assert per_disk >= 20
    sigma = np.sqrt(np.mean(np.sum(r.v[0] ** 2, axis=1)) / 2)
    speeds = np.linalg.norm(r.v[-1], axis=1)
    assert stats.kstest(speeds, stats.rayleigh(scale=sigma).cdf).pvalue > 0.01
    # the start (all at one speed) is far from it
    start = np.linalg.norm(r.v[0], axis=1)
    assert stats.kstest(start, stats.rayleigh(scale=sigma).cdf).pvalue < 1e-10


def test_rk45_and_walls_together() -> None:
    s = vm.System(2)
    s.add_particle("a", 1.0, [0.2, 0.5], [3.0, 0.4], radius=0.05)
    s.add_particle("b", 2.0, [0.8, 0.55], [-1.0, 0.0], radius=0.08)
    box = vm.Box([0, 0], [1, 1], restitution=1.0)
    r = vm.simulate(
        s, [], method="rk45", dt=0.01, t_end=3.0, boundary=box, collisions=vm.Collisions(1.0)
    )
    assert len(r.collisions) >= 2 and len(r.contacts) >= 2
    assert abs(r.kinetic[-1] - r.kinetic[0]) <= 1e-12 * r.kinetic[0]
    assert worst_overlap_pair(r) >= -1e-9


def worst_overlap_pair(r: vm.Result) -> float:
    """``min (d - R) / R`` over the recorded times for the two particles a and b."""
    d = np.linalg.norm(r.x[:, 1] - r.x[:, 0], axis=1)
    return float(((d - 0.13) / 0.13).min())


def test_points_and_other_groups_do_not_collide() -> None:
    s = vm.System(1)
    s.add_particle("a", 1.0, [0.0], [1.0], radius=0.1)
    s.add_particle("ghost", 1.0, [0.5], [0.0], radius=0.1)
    s.add_particle("b", 1.0, [1.0], [0.0], radius=0.1)
    s.add_particle("point", 1.0, [2.0], [0.0])
    r = vm.simulate(
        s, [], dt=0.05, t_end=3.0, collisions=vm.Collisions(1.0, particles=["a", "b", "point"])
    )
    assert [(c.first, c.second) for c in r.collisions] == [("a", "b")]
    np.testing.assert_allclose(r.v[-1, :, 0], [0, 0, 1.0, 0], atol=1e-12)


def test_start_overlap_is_refused_naming_both() -> None:
    s = vm.System(2)
    s.add_particle("left", 1.0, [0.0, 0.0], radius=0.1)
    s.add_particle("right", 1.0, [0.15, 0.0], radius=0.1)
    with pytest.raises(vm.ValidationError, match="'left' and 'right' overlap"):
        vm.simulate(s, [], dt=0.1, t_end=1.0, collisions=vm.Collisions())


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"restitution": 1.5}, "restitution"),
        ({"restitution": "x"}, "restitution"),
        ({"rest_fraction": -1.0}, "rest_fraction"),
        ({"rest_fraction": float("nan")}, "rest_fraction"),
    ],
)
def test_bad_collisions_are_refused(kwargs: dict[str, object], match: str) -> None:
    s = vm.System(1)
    s.add_particle("a", 1.0, [0.0], radius=0.1)
    with pytest.raises(vm.ValidationError, match=match):
        vm.simulate(s, [], dt=0.1, t_end=1.0, collisions=vm.Collisions(**kwargs))  # type: ignore[arg-type]


def test_no_radius_ias15_and_bad_radius_are_refused() -> None:
    s = vm.System(1)
    s.add_particle("a", 1.0, [0.0])
    with pytest.raises(vm.ValidationError, match="radius"):
        vm.simulate(s, [], dt=0.1, t_end=1.0, collisions=vm.Collisions())
    with pytest.raises(vm.ValidationError, match="radius"):
        s.add_particle("b", 1.0, [1.0], radius=-1.0)
    t = vm.System(1)
    t.add_particle("a", 1.0, [0.0], radius=0.1)
    with pytest.raises(vm.ValidationError, match="ias15"):
        vm.simulate(t, [], method="ias15", dt=0.1, t_end=1.0, collisions=vm.Collisions())


GRAVITY = [vm.UniformGravity([0, -9.81])]


def stack_run(top_y: float, e: float = 0.5, t_end: float = 3.0) -> vm.Result:
    """A ball resting on the floor (the walls stop centres: its centre at y = 0)
    and another above it, dropped from ``top_y`` (0.2: touching)."""
    s = vm.System(2)
    s.add_particle("low", 1.0, [0.0, 0.0], radius=0.1)
    s.add_particle("top", 1.0, [0.0, top_y], radius=0.1)
    box = vm.Box([-1, 0], [1, 2], restitution=0.5)
    return vm.simulate(s, GRAVITY, dt=0.01, t_end=t_end, boundary=box, collisions=vm.Collisions(e))


def test_a_dropped_ball_comes_to_rest_on_another() -> None:
    """The Zeno cascade of bounces (e = 0.5) converges, the ball rests on the
    other, which rests on the floor: no sinking, no stall, the ledger closed."""
    r = stack_run(0.6)
    assert r.status == "completed"
    assert len(r.collisions) >= 5
    d = np.linalg.norm(r.x[:, 1] - r.x[:, 0], axis=1)
    assert d.min() >= 0.2 * (1 - 1e-9)  # never into each other
    assert abs(d[-1] - 0.2) <= 1e-12
    assert np.all(r.v[-1] == 0.0) and r.x[-1].tolist() == [[0.0, 0.0], [0.0, 0.2]]
    assert abs(r.work_residual) <= 1e-12 * r.energy_scale
    assert r.collision_work < 0 and r.boundary_work <= 0


def test_a_stack_placed_at_rest_stays() -> None:
    s = vm.System(2)
    for k in range(3):
        s.add_particle(f"b{k}", 1.0 + k, [0.0, 0.2 * k], radius=0.1)
    box = vm.Box([-1, 0], [1, 2], restitution=0.5)
    r = vm.simulate(s, GRAVITY, dt=0.01, t_end=2.0, boundary=box, collisions=vm.Collisions(0.5))
    assert r.status == "completed" and len(r.collisions) == 0
    np.testing.assert_allclose(r.x[-1], r.x[0], atol=1e-15)
    np.testing.assert_allclose(r.v[-1], 0.0, atol=1e-14)
    assert abs(r.work_residual) <= 1e-12 * r.energy_scale


@pytest.mark.parametrize(("dt", "within"), [(1e-3, 0.02), (2.5e-4, 0.006)])
def test_a_ball_slides_off_a_fixed_ball_where_the_contact_force_vanishes(
    dt: float, within: float
) -> None:
    """A ball nudged off the top of a fixed ball (a mass of 1e12 kg resting on the
    floor) slides on it and leaves it where the contact force vanishes: cos(angle)
    = 2/3 for a frictionless start from rest at the top. The hold is first order
    in the step: the angle converges as the step shrinks."""
    s = vm.System(2)
    s.add_particle("fixed", 1e12, [0.0, 0.0], radius=0.1)
    s.add_particle("ball", 1.0, [0.0, 0.2], [1e-3, 0.0], radius=0.1)
    box = vm.Box([-2, 0], [2, 2], restitution=0.5)
    r = vm.simulate(s, GRAVITY, dt=dt, t_end=1.6, boundary=box, collisions=vm.Collisions(0.5),
                    record_every=max(1, round(1e-3 / dt)))  # fmt: skip
    rel = r.x[:, 1] - r.x[:, 0]
    dist = np.linalg.norm(rel, axis=1)
    assert np.all(dist >= 0.2 * (1 - 1e-12))  # never into it
    off = np.nonzero(dist > 0.2 * (1 + 1e-12))[0]  # (held on the surface until then)
    assert off.size, "it never left"
    k = off[0]
    assert abs(rel[k, 1] / dist[k] - 2 / 3) <= within
    assert dist[-1] > 0.25  # and it is gone


def test_first_touch_finds_a_graze_and_misses_a_near_miss() -> None:
    def line(y: float) -> np.ndarray:
        x0, v = np.array([2.0, y]), np.array([-4.0, 0.0])
        return np.stack(hermite(x0, v, x0 + v, v, 1.0), axis=-1)

    s = first_touch(line(0.2 - 1e-7), 0.04, scratch())
    assert s < NO_TOUCH
    assert abs(s - (2.0 - np.sqrt(0.04 - (0.2 - 1e-7) ** 2)) / 4.0) <= 1e-12
    assert first_touch(line(0.2 + 1e-7), 0.04, scratch()) == NO_TOUCH


def test_scenario_file_with_radius_and_collisions(tmp_path: object) -> None:
    from pathlib import Path

    text = HEAD_ON
    from vecmech.scenario import Scenario

    r = Scenario.from_string(text).run()
    np.testing.assert_allclose(r.v[-1, :, 0], [-6.25, -1.25], atol=1e-12)
    bad = text.replace('radius = "10 cm"', 'radius = "-1 cm"')
    with pytest.raises(vm.ValidationError, match=r"particles\[0\]\.radius"):
        Scenario.from_string(bad).run()
    assert isinstance(tmp_path, Path)


def test_the_break_shot_example_is_the_demos_break_shot() -> None:
    """``vecmech run break-shot`` is ``spheres.break_shot()`` on the demo's table:
    the same contacts and the same end, and the rack's energy only goes down."""
    from vecmech.examples import example_path
    from vecmech.scenario import Scenario

    r = Scenario.from_file(example_path("break-shot")).run()
    table = vm.Box([0, 0], list(spheres.TABLE), restitution=0.9)
    want = vm.simulate(spheres.break_shot(), [], dt=0.01, t_end=3.0, boundary=table,
                       collisions=vm.Collisions(0.95))  # fmt: skip
    assert len(r.collisions) == len(want.collisions) > 15
    assert len(r.contacts) == len(want.contacts) > 0
    np.testing.assert_allclose(r.x[-1], want.x[-1], rtol=0, atol=1e-12)
    assert r.collision_work < 0 and r.boundary_work < 0
    assert abs(r.work_residual) <= 1e-12 * r.kinetic[0]

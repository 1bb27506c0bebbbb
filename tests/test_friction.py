"""Coulomb friction on surfaces: a block held on a 30° incline, sliding down it,
launched up it, a block on a spring on a rough floor, a ball landing on a rough
floor; the ledger, the free-body diagram, the scenario keys and bad input
(m = 1 kg, g = 9.81 m/s²)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import vecmech as vm
from vecmech.examples import example_path
from vecmech.scenario import Scenario
from vecmech.shapes import Plane

G = 9.81
ALPHA = math.radians(30)
UP = np.array([math.cos(ALPHA), math.sin(ALPHA)])  # up the incline
NORMAL = [-math.sin(ALPHA), math.cos(ALPHA)]
GRAVITY = vm.UniformGravity([0.0, -G], name="gravity")


def _incline(speed, mu_s, mu_k, t_end, method="verlet", dt=1e-3, events=()):
    s = vm.System(2)
    s.add_particle("block", 1.0, [0.0, 0.0], list(speed * UP))
    ramp = vm.Surface("block", Plane([0.0, 0.0], NORMAL), name="ramp", mu_s=mu_s, mu_k=mu_k)
    return vm.simulate(s, [GRAVITY], method=method, dt=dt, t_end=t_end, constraints=[ramp],
                       events=events)  # fmt: skip


@pytest.mark.parametrize("degrees", [10, 23])
@pytest.mark.parametrize("method", ["euler-cromer", "verlet", "forest-ruth"])
def test_no_block_that_static_friction_can_hold_creeps(method, degrees):
    # (the forces on it cancel to rounding, not to zero: it is held, not balanced)
    a = math.radians(degrees)
    s = vm.System(2)
    s.add_particle("block", 1.0, [0.0, 0.0], [0.0, 0.0])
    ramp = vm.Surface("block", Plane([0.0, 0.0], [-math.sin(a), math.cos(a)]), mu_s=0.6)
    r = vm.simulate(s, [GRAVITY], method=method, dt=1e-2, t_end=50.0, constraints=[ramp])
    assert r.steps == 5000 and np.all(r.x == 0.0) and np.all(r.v == 0.0)


@pytest.mark.parametrize("method", ["euler-cromer", "verlet", "forest-ruth"])
def test_a_block_static_friction_can_hold_stays_put_to_the_bit(method):
    r = _incline(0.0, 0.6, 0.6, 10.0, method=method, dt=1e-3)  # 10,000 steps
    assert r.steps == 10_000 and not r.events
    assert np.all(r.x == 0.0) and np.all(r.v == 0.0)
    assert r.work == {"gravity": 0.0, "ramp": 0.0, "ramp friction": 0.0}
    body = r.forces(t=r.t[-1])["block"]
    N, friction = np.asarray(body.forces["ramp"]), np.asarray(body.forces["ramp friction"])
    assert np.linalg.norm(N) == pytest.approx(G * math.cos(ALPHA), rel=1e-12)  # 8.495709 N
    assert r.tension[-1, 0] == pytest.approx(8.495709211, rel=1e-9)
    assert float(friction @ UP) == pytest.approx(G * math.sin(ALPHA), rel=1e-12)  # 4.905 N
    assert body.residual <= 1e-15 and body.acceleration == (0.0, 0.0)


def test_a_block_static_friction_cannot_hold_slides_down_at_the_kinetic_rate():
    r = _incline(0.0, 0.3, 0.2, 1.0)
    a = G * (math.sin(ALPHA) - 0.2 * math.cos(ALPHA))
    assert a == pytest.approx(3.205858, abs=1e-6)
    np.testing.assert_allclose(-(r.x[:, 0] @ UP), 0.5 * a * r.t**2, rtol=1e-12, atol=1e-15)
    work = r.work["ramp friction"]
    assert work == pytest.approx(-0.2 * G * math.cos(ALPHA) * 0.5 * a, rel=1e-12)
    assert abs(r.work_residual) < 1e-12 * r.energy_scale


def test_a_block_launched_up_a_rough_incline_stops_and_slides_back_past_its_start():
    r = Scenario.from_file(example_path("ramp")).run()
    stop, start = r.events
    assert (stop.name, stop.direction) == ("ramp", "stop")
    up = G * (math.sin(ALPHA) + 0.2 * math.cos(ALPHA))  # the deceleration going up
    assert stop.t == pytest.approx(5 / up, abs=1e-9)
    assert stop.t == pytest.approx(0.7571006, abs=1e-7)
    assert float(np.asarray(stop.position) @ UP) == pytest.approx(1.8927516, abs=1e-7)
    assert stop.velocity == (0.0, 0.0)
    assert start.name == "start"
    assert np.linalg.norm(start.velocity) == pytest.approx(3.4836455, abs=1e-7)
    assert r.work["ramp friction"] == pytest.approx(-6.4321069, abs=1e-7)
    assert abs(r.work["ramp"]) < 1e-12 and abs(r.work_residual) < 1e-12 * r.energy_scale
    # the closed forms, to 1e-9: up v0² / (2 a_up), back down at a_down over that
    # distance, friction mu_k m g cos α over both ways
    distance = 25 / (2 * up)
    down = G * (math.sin(ALPHA) - 0.2 * math.cos(ALPHA))
    assert float(np.asarray(stop.position) @ UP) == pytest.approx(distance, abs=1e-9)
    assert np.linalg.norm(start.velocity) == pytest.approx(math.sqrt(2 * down * distance), abs=1e-9)
    heat = 0.2 * G * math.cos(ALPHA) * 2 * distance
    assert r.work["ramp friction"] == pytest.approx(-heat, abs=1e-9)


def test_a_block_on_a_spring_on_a_rough_floor_loses_the_same_amplitude_each_half_swing():
    # each half swing lasts π sqrt(m/k) and ends 2 mu m g / k nearer the middle; it
    # sticks at the first end where k |x| <= mu_s m g
    k, mu, a0 = 10.0, 0.1, 1.0
    delta = mu * G / k
    s = vm.System(2)
    s.add_particle("block", 1.0, [a0, 0.0], [0.0, 0.0])
    spring = vm.Spring(k, particle="block", anchor=[-2.0, 0.0], rest_length=2.0, name="spring")
    floor = vm.Surface("block", Plane([0.0, 0.0], [0.0, 1.0]), name="floor", mu_s=mu)
    r = vm.simulate(s, [GRAVITY, spring], method="forest-ruth", dt=1e-3, t_end=7.0,
                    constraints=[floor])  # fmt: skip
    half = math.pi * math.sqrt(1.0 / k)
    ends = [a0 - 2 * n * delta for n in range(1, 6)]  # 0.8038, ..., 0.019
    assert ends[3] > delta >= ends[4]  # it sticks at the fifth end
    stops = [e for e in r.events if e.direction == "stop"]
    assert len(stops) == 5
    for n, e in enumerate(stops, start=1):
        assert e.t == pytest.approx(n * half, abs=1e-9)
        assert e.position[0] == pytest.approx((-1) ** n * ends[n - 1], abs=1e-9)
    after = r.t > stops[-1].t
    assert np.all(r.x[after, 0, 0] == stops[-1].position[0]) and np.all(r.v[after] == 0.0)
    # the energy the spring lost went to friction: mu m g times the distance slid
    slid = a0 + 2 * sum(ends[:4]) + ends[4]
    assert r.work["floor friction"] == pytest.approx(-mu * G * slid, rel=1e-9)


@pytest.mark.parametrize(("mu", "after"), [(0.3, 0.7), (2.0, 0.0)])
def test_a_ball_landing_at_45_degrees_on_a_rough_floor_keeps_what_friction_leaves(mu, after):
    # it lands at speed u both ways; the floor takes the normal u, and friction at
    # most mu u of the sliding: (1 - mu) u, or none of it where mu >= 1 (then it sticks)
    u = math.sqrt(2 * G)
    s = vm.System(2)
    s.add_particle("ball", 1.0, [0.0, 1.0], [u, 0.0])
    floor = vm.Surface("ball", Plane([0.0, 0.0], [0.0, 1.0]), unilateral=True, name="floor",
                       mu_s=mu)  # fmt: skip
    r = vm.simulate(s, [GRAVITY], method="verlet", dt=1e-2, t_end=2.0, constraints=[floor])
    land = r.events[0]
    assert land.direction == "land" and land.t == pytest.approx(math.sqrt(2 / G), abs=1e-12)
    np.testing.assert_allclose(land.velocity, [after * u, 0.0], atol=1e-12)
    assert r.work["floor"] == pytest.approx(-0.5 * u**2, rel=1e-12)
    landing_friction = -0.5 * u**2 * (1 - after**2)
    if after:  # then kinetic friction mu m g slows it until it stops at (after u)² / (2 mu g)
        stop = r.events[1]
        assert stop.direction == "stop"
        assert stop.t - land.t == pytest.approx(after * u / (mu * G), abs=1e-9)
    else:
        assert len(r.events) == 1 and np.all(r.v[r.t > land.t] == 0.0)
        assert r.work["floor friction"] == pytest.approx(landing_friction, rel=1e-12)


def _bounced(mu, e=0.5, t_end=1.0):
    # a ball thrown level from 1 m lands at 45° on a rough floor that throws it back
    u = math.sqrt(2 * G)
    s = vm.System(2)
    s.add_particle("ball", 1.0, [0.0, 1.0], [u, 0.0])
    floor = vm.Surface("ball", Plane([0.0, 0.0], [0.0, 1.0]), unilateral=True, name="floor",
                       mu_s=mu, restitution=e)  # fmt: skip
    r = vm.simulate(s, [GRAVITY], method="verlet", dt=1e-2, t_end=t_end, constraints=[floor])
    return r, u


@pytest.mark.parametrize(("mu", "after"), [(0.2, 0.7), (1.0, 0.0)])
def test_a_ball_bouncing_at_45_degrees_off_a_rough_floor_keeps_what_friction_leaves(mu, after):
    # the floor reverses e of the normal speed u: a normal impulse (1 + e) u, and
    # friction takes mu (1 + e) u of the sliding, or all of it (then it bounces
    # straight up, and lands again where it left)
    e = 0.5
    r, u = _bounced(mu, e)
    first, second = r.events[:2]
    t1 = math.sqrt(2 / G)
    assert first.direction == "land" and first.t == pytest.approx(t1, abs=1e-12)
    np.testing.assert_allclose(first.velocity, [after * u, e * u], atol=1e-12)
    assert second.t - first.t == pytest.approx(2 * e * u / G, abs=1e-12)
    assert second.position[0] == pytest.approx(2.0 + after * u * (2 * e * u / G), abs=1e-12)
    # the second bounce: normal impulse (1 + e) e u, friction mu times that
    left = max(after * u - mu * (1 + e) * e * u, 0.0)
    np.testing.assert_allclose(second.velocity, [left, e * e * u], atol=1e-12)
    heat = 0.5 * (u**2 - left**2)
    assert r.work["floor friction"] == pytest.approx(-heat, rel=1e-12)
    # the normal impulses took (1 - e²) of the normal kinetic energy at each landing
    # (two before t = 1 s)
    normal = 0.5 * u**2 * (1 - e**2) * (1 + e**2)
    assert r.work["floor"] == pytest.approx(-normal, rel=1e-12)
    assert abs(r.work_residual) < 1e-12 * r.energy_scale


def test_a_ball_bouncing_on_a_rough_floor_comes_to_rest_and_stays():
    # the bounces of e < 1 end (their Zeno limit), then it slides to a stop
    r, u = _bounced(0.2, 0.5, t_end=4.0)
    words = [ev.direction for ev in r.events]
    assert words[-1] == "stop" and set(words[:-1]) == {"land"}
    stop = r.events[-1]
    after = r.t > stop.t
    assert np.all(r.x[after] == np.asarray(stop.position)) and np.all(r.v[after] == 0.0)
    assert abs(stop.position[1]) < 1e-15
    assert r.work["floor friction"] + r.work["floor"] == pytest.approx(-0.5 * u**2 - G, rel=1e-12)


def test_a_force_that_grows_past_the_static_limit_starts_the_block_at_that_time():
    # a horizontal pull F = 2 t N on a block on a rough floor (mu_s 0.5, mu_k 0.3)
    # starts it at t = mu_s m g / 2
    s = vm.System(2)
    s.add_particle("block", 1.0, [0.0, 0.0], [0.0, 0.0])
    pull = vm.Custom(lambda t, x, v, m: np.array([[2.0 * t, 0.0]]), name="pull")
    floor = vm.Surface("block", Plane([0.0, 0.0], [0.0, 1.0]), name="floor", mu_s=0.5, mu_k=0.3)
    r = vm.simulate(s, [GRAVITY, pull], method="verlet", dt=1e-2, t_end=4.0, constraints=[floor])
    (slip,) = r.events
    assert slip.direction == "slip" and slip.t == pytest.approx(0.5 * G / 2, abs=1e-12)
    before = r.t <= slip.t
    assert np.all(r.x[before] == 0.0)
    assert r.x[-1, 0, 0] > 0.0


def test_the_free_body_diagram_of_a_sliding_block_has_kinetic_friction_against_its_motion():
    r = _incline(0.0, 0.3, 0.2, 1.0)
    body = r.forces(t=0.5)["block"]
    friction = np.asarray(body.forces["ramp friction"])
    assert float(friction @ UP) == pytest.approx(0.2 * G * math.cos(ALPHA), rel=1e-12)
    assert body.residual <= 1e-12 * body.scale


def test_a_run_resumed_while_the_block_is_stuck_gives_the_same_bits():
    from vecmech.engine import Problem, Run

    s = vm.System(2)
    s.add_particle("block", 1.0, [0.0, 0.0], list(2.0 * UP))
    ramp = vm.Surface("block", Plane([0.0, 0.0], NORMAL), name="ramp", mu_s=0.7, mu_k=0.5)
    problem = Problem.build(s, [GRAVITY], method="verlet", dt=1e-2, t_end=1.0,
                            constraints=[ramp])  # fmt: skip
    whole = Run(problem).run()
    assert [e.direction for e in whole.events] == ["stop"]
    first = Run(problem)
    first.start()
    while first.t < 0.8:
        first.step()
    saved = first.state()
    assert saved["stuck"].tolist() == [True]
    second = Run(problem)
    second.restore(saved)
    resumed = second.run()
    np.testing.assert_array_equal(resumed.x, whole.x)
    np.testing.assert_array_equal(resumed.v, whole.v)


@pytest.mark.parametrize(
    ("keys", "field", "words"),
    [
        ("mu_s = 0.2\nmu_k = 0.3", "constraints[0].mu_k", "at most mu_s"),
        ("mu_s = -0.1", "constraints[0].mu_s", ""),
    ],
)
def test_bad_friction_is_a_one_line_error_naming_the_field(keys, field, words):
    text = f"""
[simulation]
dimensions = 2
method = "verlet"
dt = 0.01
t_end = 0.1
[[particles]]
name = "block"
mass = 1.0
position = [0.0, 0.0]
[[constraints]]
kind = "surface"
particle = "block"
shape = {{ kind = "plane", point = [0.0, 0.0], normal = [0.0, 1.0] }}
{keys}
"""
    with pytest.raises(vm.ValidationError) as info:
        Scenario.from_string(text).run()
    assert info.value.field == field and words in info.value.reason


def test_friction_on_a_particle_another_constraint_holds_too_is_refused():
    s = vm.System(2)
    s.add_particle("bob", 1.0, [1.0, 0.0], [0.0, 0.0])
    rod = vm.Rod("bob", [0.0, 0.0])
    floor = vm.Surface("bob", Plane([0.0, 0.0], [0.0, 1.0]), mu_s=0.2)
    with pytest.raises(vm.ValidationError, match="also held by rod") as info:
        vm.simulate(s, [GRAVITY], dt=1e-3, t_end=0.1, constraints=[rod, floor])
    assert info.value.field == "constraints[1].mu_s"

"""The box boundary: exact contacts, energy at restitution 1, coming to rest below 1."""

from __future__ import annotations

import math

import numpy as np
import pytest

import vecmech as vm

G = 9.81


def box_run(e, t_end, method="verlet", dt=0.03, x0=(0.0, 5.0), v0=(3.5, 4.0)):
    s = vm.System(2)
    s.add_particle("ball", 1.0, x0, v0)
    return vm.simulate(
        s,
        [vm.UniformGravity([0, -G])],
        method=method,
        dt=dt,
        t_end=t_end,
        boundary=vm.Box([-5.0, 0.0], [5.0, 8.0], restitution=e),
    )


def test_restitution_one_conserves_energy_through_100_bounces():
    r = box_run(1.0, t_end=130.0)
    assert len(r.contacts) >= 100
    e = r.total_energy
    assert np.max(np.abs(e - e[0])) / e[0] < 1e-10
    assert abs(r.work_residual) < 1e-9
    assert abs(r.boundary_work) < 1e-9
    # the ball never leaves the box
    assert np.all(r.x[:, 0, 0] >= -5) and np.all(r.x[:, 0, 0] <= 5)
    assert np.all(r.x[:, 0, 1] >= 0) and np.all(r.x[:, 0, 1] <= 8)


def test_contact_times_are_exact():
    # dropped from rest at 5 m: floor at t = sqrt(2 h / g), then every 2 sqrt(2 h / g)
    r = box_run(1.0, t_end=5.0, x0=(0.0, 5.0), v0=(0.0, 0.0), dt=0.07)
    t1 = math.sqrt(2 * 5.0 / G)
    want = t1 + 2 * t1 * np.arange(len(r.contacts))
    np.testing.assert_allclose([c.t for c in r.contacts], want, rtol=1e-12)
    assert all(c.wall == "y-min" for c in r.contacts)
    c = r.contacts[0]
    assert c.velocity_after[1] == pytest.approx(-c.velocity_before[1], rel=1e-15)


def test_ball_with_restitution_comes_to_rest_at_the_zeno_limit():
    e = 0.8
    r = box_run(e, t_end=30.0, x0=(0.0, 5.0), v0=(0.0, 0.0), dt=0.01)
    assert np.all(np.isfinite(r.x)) and np.all(r.x[:, 0, 1] >= 0.0)
    floor = [c for c in r.contacts if c.wall == "y-min"]
    # bounce times converge geometrically to t1 + 2 t1 e / (1 - e)
    t1 = math.sqrt(2 * 5.0 / G)
    t_inf = t1 + 2 * t1 * e / (1 - e)
    assert floor[-1].t == pytest.approx(t_inf, rel=1e-6)
    assert floor[-1].velocity_after[1] == 0.0  # at rest
    assert len(floor) < 200  # not a "contact" every step
    # at rest on the floor from then on, with no energy left
    late = r.t > t_inf + 0.1
    assert np.all(r.x[late, 0, 1] == 0.0) and np.all(r.v[late, 0, 1] == 0.0)
    assert r.total_energy[-1] == pytest.approx(0.0, abs=1e-9)
    # the lost energy is accounted to the walls, not to the integrator
    assert r.boundary_work == pytest.approx(-G * 5.0, rel=1e-9)
    assert abs(r.work_residual) < 1e-9


def test_resting_ball_slides_and_still_bounces_off_side_walls():
    r = box_run(0.5, t_end=20.0, x0=(0.0, 1.0), v0=(2.0, 0.0), dt=0.02)
    walls = {c.wall for c in r.contacts}
    assert {"y-min", "x-max", "x-min"} <= walls
    assert np.all(r.x[:, 0, 0] >= -5) and np.all(r.x[:, 0, 0] <= 5)


def test_spring_lifts_a_resting_ball_off_the_floor():
    s = vm.System(2)
    s.add_particle("ball", 1.0, [0.0, 0.0], [0.0, 0.0])
    grav = vm.UniformGravity([0, -G])
    # a spring to an anchor 2 m up with k = 20 N/m pulls up with 40 N > 9.81 N
    spring = vm.Spring(20.0, particle="ball", anchor=[0.0, 2.0])
    r = vm.simulate(
        s,
        [grav, spring],
        method="verlet",
        dt=0.01,
        t_end=1.0,
        boundary=vm.Box([-5.0, 0.0], [5.0, 8.0], restitution=0.5),
    )
    assert r.x[-1, 0, 1] > 0.5


def test_box_validation():
    s = vm.System(2)
    s.add_particle("ball", 1.0, [0.0, 9.0], [0.0, 0.0])
    with pytest.raises(vm.ValidationError, match="outside the box"):
        vm.simulate(s, [], dt=0.1, t_end=1, boundary=vm.Box([-5, 0], [5, 8]))
    s = vm.System(2)
    s.add_particle("ball", 1.0, [0.0, 1.0], [0.0, 0.0])
    for e in (-0.1, 1.5):
        with pytest.raises(vm.ValidationError, match="restitution"):
            vm.simulate(s, [], dt=0.1, t_end=1, boundary=vm.Box([-5, 0], [5, 8], e))
    with pytest.raises(vm.ValidationError, match=r"boundary\.max"):
        vm.simulate(s, [], dt=0.1, t_end=1, boundary=vm.Box([-5, 0], [-6, 8]))


def test_an_event_on_a_ball_resting_on_the_floor_finds_it_on_the_floor():
    # the ball comes to rest on the floor near x = 2.7 and slides on at 2 m/s; a
    # plane at x = 4.01 (inside a step) is crossed while it rests: the re-step to
    # the event holds it on the floor
    s = vm.System(2)
    s.add_particle("ball", 1.0, [0.0, 1.0], [2.0, 0.0])
    r = vm.simulate(
        s,
        [vm.UniformGravity([0, -G])],
        method="verlet",
        dt=0.02,
        t_end=4.0,
        boundary=vm.Box([-5.0, 0.0], [5.0, 8.0], restitution=0.5),
        events=[vm.Plane("line", "x", 4.01, "up")],
    )
    assert len(r.events) == 1
    e = r.events[0]
    assert e.position == (4.01, 0.0)
    assert e.velocity == (2.0, 0.0)
    assert e.t == pytest.approx(2.005, rel=1e-12)

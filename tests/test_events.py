"""Zero-crossing events: exact location, direction, terminal, freeze, the step rule."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import vecmech as vm
from vecmech.examples import example_text
from vecmech.scenario import Scenario

G = 9.81


def ball(y0=0.0, vy=10.0, vx=1.0):
    s = vm.System(2)
    s.add_particle("b", 1.0, [0.0, y0], [vx, vy])
    return s


def test_starting_on_the_plane_moving_up_fires_nothing_at_t0():
    r = vm.simulate(
        ball(),
        [vm.UniformGravity([0, -G])],
        method="verlet",
        dt=0.1,
        t_end=5.0,
        events=[vm.Plane("ground", "y", 0.0, "both")],
    )
    ts = [e.t for e in r.events]
    assert len(ts) == 1  # only the landing
    assert ts[0] == pytest.approx(2 * 10.0 / G, rel=1e-12)
    assert r.events[0].direction == "down"


def test_up_and_down_crossings_of_a_raised_plane():
    # y(t) = 10 t - g t²/2 crosses y = 3 at two times
    disc = math.sqrt(100 - 2 * G * 3)
    t_up, t_down = (10 - disc) / G, (10 + disc) / G
    for direction, want in (("up", [t_up]), ("down", [t_down]), ("both", [t_up, t_down])):
        r = vm.simulate(
            ball(),
            [vm.UniformGravity([0, -G])],
            method="rk4",
            dt=0.05,
            t_end=3.0,
            events=[vm.Plane("h3", "y", 3.0, direction)],
        )
        np.testing.assert_allclose([e.t for e in r.events], want, rtol=1e-12)
        for e in r.events:
            assert e.position[1] == 3.0


def test_two_crossings_inside_one_step_are_both_found():
    # a hop above y = 0.1 that lasts less than one step of 1 s
    s = ball(y0=0.0, vy=2.0)
    r = vm.simulate(
        s,
        [vm.UniformGravity([0, -G])],
        method="verlet",
        dt=1.0,
        max_steps=1,
        events=[vm.Plane("bar", "y", 0.1, "both")],
    )
    disc = math.sqrt(4 - 2 * G * 0.1)
    np.testing.assert_allclose(
        [e.t for e in r.events], [(2 - disc) / G, (2 + disc) / G], rtol=1e-12
    )
    assert [e.direction for e in r.events] == ["up", "down"]


def test_freeze_stops_each_particle_where_it_lands():
    s = vm.System(2)
    for i, speed in enumerate((5.0, 10.0, 20.0)):
        s.add_particle(f"p{i}", 1.0, [0.0, 0.0], [speed, speed])
    r = vm.simulate(
        s,
        [vm.UniformGravity([0, -G])],
        method="verlet",
        dt=0.01,
        t_end=100.0,
        events=[vm.Plane("ground", "y", 0.0, "down", freeze=True)],
    )
    assert r.message.startswith("every particle was frozen")
    assert r.t[-1] == pytest.approx(2 * 20.0 / G, abs=0.011)  # ends at the step of the last
    for i, speed in enumerate((5.0, 10.0, 20.0)):
        T = 2 * speed / G
        assert r.events[i].t == pytest.approx(T, rel=1e-12)
        np.testing.assert_allclose(r.x[-1, i], [speed * T, 0.0], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(r.v[-1, i], [speed, -speed], rtol=1e-12)


def test_terminal_event_state_is_the_final_state_and_nothing_past_it():
    r = vm.simulate(
        ball(),
        [vm.UniformGravity([0, -G])],
        method="rk4",
        dt=0.3,
        t_end=10,
        events=[vm.Plane("ground", "y", 0.0, terminal=True)],
    )
    assert r.status == "terminated"
    assert r.x[-1, 0, 1] == 0.0
    assert np.all(r.x[:, 0, 1] >= 0.0)
    assert r.t[-1] == r.events[0].t


def test_step_rule_reports_the_first_step_past_the_plane():
    r = vm.simulate(
        ball(),
        [vm.UniformGravity([0, -G])],
        method="euler-cromer",
        dt=0.1,
        t_end=10,
        events=[vm.Plane("ground", "y", 0.0, terminal=True, locate="step")],
    )
    assert r.x[-1, 0, 1] < 0.0 <= r.x[-2, 0, 1]
    assert r.t[-1] == pytest.approx(round(r.t[-1] / 0.1) * 0.1)
    assert r.events[0].t == r.t[-1]


def test_event_on_some_particles_only():
    s = vm.System(2)
    s.add_particle("a", 1.0, [0, 0], [1, 5])
    s.add_particle("b", 1.0, [0, 0], [1, 8])
    r = vm.simulate(
        s,
        [vm.UniformGravity([0, -G])],
        method="verlet",
        dt=0.05,
        t_end=2.5,
        events=[vm.Plane("ground", "y", 0.0, particles=["b"])],
    )
    assert [e.particle for e in r.events] == ["b"]


def test_event_validation():
    s = ball()
    with pytest.raises(vm.ValidationError, match=r"events\[0\].axis"):
        vm.simulate(s, [], dt=0.1, t_end=1, events=[vm.Plane("e", "z")])
    with pytest.raises(vm.ValidationError, match=r"events\[0\].direction"):
        vm.simulate(s, [], dt=0.1, t_end=1, events=[vm.Plane("e", "y", direction="sideways")])
    with pytest.raises(vm.ValidationError, match=r"events\[0\].particles\[0\]"):
        vm.simulate(s, [], dt=0.1, t_end=1, events=[vm.Plane("e", "y", particles=["nobody"])])


def _monotone_brackets(m=20000, seed=0):
    from vecmech.roots import cubic, turning_points

    rng = np.random.default_rng(seed)
    c = rng.normal(size=(m, 4)) * rng.choice([1e-3, 1.0, 1e3], size=(m, 1))
    f0 = np.array([cubic(*row, 0.0) for row in c.tolist()])
    f1 = np.array([cubic(*row, 1.0) for row in c.tolist()])
    tp = np.array([turning_points(*row[1:]) for row in c.tolist()])
    ok = ((f0 > 0) != (f1 > 0)) & (tp[:, 0] >= 1.0)
    return c[ok], f0[ok], f1[ok]


def _poly(c, s):
    return c[:, 0] + s * (c[:, 1] + s * (c[:, 2] + s * c[:, 3]))


def test_bracket_refinement_finds_the_crossing_to_rounding_and_the_kernel_agrees():
    from vecmech.compiled import roots as compiled
    from vecmech.roots import refine

    c, f0, f1 = _monotone_brackets()
    assert len(c) > 4000
    start = f0 > 0
    k = len(c)
    s = np.array([refine(*c[j].tolist(), 0.0, 1.0, f0[j], f1[j], False) for j in range(k)])
    assert np.all((_poly(c, s) > 0) != start)  # on the new side
    # against plain bisection to 2**-60 (the refinement it replaced)
    lo, hi = np.zeros(k), np.ones(k)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        same = (_poly(c, mid) > 0) == start
        lo, hi = np.where(same, mid, lo), np.where(same, hi, mid)
    assert np.max(np.abs(s - hi)) < 2e-15
    # the interpreter and the compiled lanes run one definition, to the bit
    got = np.array([compiled.refine(*c[j], 0.0, 1.0, f0[j], f1[j], False) for j in range(k)])
    np.testing.assert_array_equal(got, s)


def test_the_crossing_search_is_one_definition_for_both_executors():
    """The compiled search finds the same crossings as the interpreted one, on
    cubics with two turning points in the step, for events and for walls."""
    from vecmech.compiled import roots as compiled
    from vecmech.roots import first_crossing

    rng = np.random.default_rng(4)
    c = rng.normal(size=(3000, 4))
    c[:, 0] *= 0.1  # near zero: many rows cross, some twice
    for zero_above in (False, True):
        for j in range(len(c)):
            row = c[j].tolist()
            g0, g1 = row[0], sum(row)
            a = first_crossing(*row, g0, g1, zero_above, True, True, 0)
            b = compiled.first_crossing(*row, g0, g1, zero_above, True, True, 0)
            assert a == b


def test_landing_on_a_slope_by_a_plane_of_any_normal():
    """A shot from the foot of a slope at angle a lands back on it after
    ``2 v0 sin(th - a) / (g cos a)``, at ``2 v0² sin(th - a) cos(th) / (g cos² a)``
    along it (velocity Verlet and the cubic interpolant are exact for a parabola)."""
    a, th, v0, g = math.radians(20.0), math.radians(55.0), 12.0, 9.81
    s = vm.System(2)
    s.add_particle("shot", 1.0, [0.0, 0.0], [v0 * math.cos(th), v0 * math.sin(th)])
    slope = vm.Plane("slope", normal=[-math.sin(a), math.cos(a)], direction="down", terminal=True)
    for engine in ("numpy", "compiled"):
        r = vm.simulate(
            s, [vm.UniformGravity([0.0, -g])], dt=0.01, t_end=10.0, events=[slope], engine=engine
        )
        assert r.status == "terminated" and len(r.events) == 1
        assert r.engine == engine
        t_land = 2 * v0 * math.sin(th - a) / (g * math.cos(a))
        along = 2 * v0**2 * math.sin(th - a) * math.cos(th) / (g * math.cos(a) ** 2)
        ev = r.events[0]
        assert ev.t == pytest.approx(t_land, rel=1e-12)
        assert ev.direction == "down"
        x = np.array(ev.position)
        assert abs(x @ slope.unit) < 1e-12  # on the plane
        np.testing.assert_allclose(x, along * np.array([math.cos(a), math.sin(a)]), rtol=1e-11)


def test_a_normal_along_an_axis_is_that_axis_plane_to_the_bit():
    s = vm.System(2)
    ang = np.linspace(0.3, 1.2, 30)
    s.add_particles(np.zeros((30, 2)), np.c_[15 * np.cos(ang), 15 * np.sin(ang)], 1.0)
    forces = [vm.UniformGravity([0.0, -9.81]), vm.LinearDrag(0.05)]
    kw = {"dt": 0.02, "t_end": 5.0, "method": "rk4", "engine": "numpy"}
    runs = [
        vm.simulate(s, forces, events=[vm.Plane("ground", freeze=True, **where)], **kw)
        for where in ({"axis": "y"}, {"normal": [0.0, 2.5]})
    ]
    np.testing.assert_array_equal(runs[0].x, runs[1].x)
    assert [e.t for e in runs[0].events] == [e.t for e in runs[1].events]


def test_an_oblique_plane_watches_both_ways_and_reports_the_side():
    """A particle moving along +x through the plane x + y = 1 (n = (1, 1)/√2)
    crosses it upward; the step rule reports the step past it, on the upper side."""
    s = vm.System(2)
    s.add_particle("p", 1.0, [0.0, 0.0], [1.0, 0.0])
    n = [1.0, 1.0]
    value = 1.0 / math.sqrt(2.0)
    exact = vm.Plane("line", normal=n, value=value, direction="both")
    step = vm.Plane("line", normal=n, value=value, direction="up", locate="step", terminal=True)
    r = vm.simulate(s, [], dt=0.3, t_end=2.0, events=[exact])
    assert [(e.direction, e.t) for e in r.events] == [("up", pytest.approx(1.0, rel=1e-12))]
    r = vm.simulate(s, [], dt=0.3, t_end=2.0, events=[step])
    assert r.events[0].direction == "up" and r.events[0].t == pytest.approx(1.2)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"normal": [0.0, 0.0]}, "zero vector"),
        ({"normal": [1.0, 0.0, 0.0]}, "vector of 2 numbers"),
        ({"normal": [1.0, math.nan]}, "finite"),
        ({"axis": "x", "normal": [1.0, 1.0]}, "not both"),
    ],
)
def test_plane_normal_validation(kw, match):
    s = ball()
    with pytest.raises(vm.ValidationError, match=r"events\[0\]\.normal.*" + match):
        vm.simulate(s, [], dt=0.1, t_end=1, events=[vm.Plane("e", **kw)])


def test_a_scenario_plane_with_a_normal():
    text = """
[simulation]
dimensions = 2
dt = 0.01
t_end = 10.0
[[particles]]
name = "shot"
mass = 1.0
position = [0.0, 0.0]
velocity = [5.0, 5.0]
[[forces]]
kind = "uniform_gravity"
g = [0.0, -9.81]
[[events]]
name = "slope"
normal = [-1.0, 2.0]
value = "0 m"
terminal = true
"""
    from vecmech.scenario import Scenario

    r = Scenario.from_string(text).run()
    assert r.status == "terminated"
    x = np.array(r.events[0].position)
    assert abs(-x[0] + 2 * x[1]) < 1e-12 and x[0] > 0
    bad = text.replace('name = "slope"', 'name = "slope"\naxis = "y"')
    with pytest.raises(vm.ValidationError, match=r"events\[0\]\.normal"):
        Scenario.from_string(bad).run()


def _ping_pong(n, seed=0):
    """``n`` 2.7 g balls thrown from 1 m at about 10 m/s, under quadratic drag."""
    rng = np.random.default_rng(seed)
    angle = rng.uniform(0.6, 0.9, n)
    v = 10.0 * np.column_stack([np.cos(angle), np.sin(angle)])
    return vm.System.from_arrays(np.column_stack([np.zeros(n), np.ones(n)]), v, np.full(n, 2.7e-3))


def _thrown(system, dt, engine, terminal):
    forces = [vm.UniformGravity([0.0, -G]), vm.QuadraticDrag(0.01)]
    ground = vm.Plane("ground", "y", 0.0, "down", terminal=terminal, freeze=not terminal)
    return vm.simulate(
        system, forces, method="verlet", dt=dt, t_end=3.0, events=[ground], engine=engine,
        record="ends",
    )  # fmt: skip


def test_a_crossing_the_method_does_not_make_is_not_an_event():
    # m / (c |v|) = 27 ms: at dt = 100 ms Verlet is unstable, and the first step's
    # cubic dips below the ground between two ends above it (1 m and 0.35 m, the
    # end rising at 96 m/s); the method's own step to that crossing ends 1.07 m up
    with pytest.raises(vm.SimulationError, match=r"event 'ground' is not resolved: .* ends "
                       r"1.07 m from it .*; dt = 0.1 s is too long") as err:  # fmt: skip
        _thrown(_ping_pong(1), 0.1, "numpy", terminal=True)
    assert err.value.particle == "p0"
    # the message names the step that resolves it: the drag's timescale at the start
    rule = r"\(m / \(c \|v\|\) at the fastest of 'quadratic_drag', at the step's start\)"
    suggested = re.search(r"take a step below ([0-9.e-]+) s " + rule, str(err.value))
    assert suggested, str(err.value)
    landed = _thrown(_ping_pong(1), 0.99 * float(suggested.group(1)), "numpy", terminal=True)
    assert landed.status == "terminated" and landed.x[-1, 0, 1] == 0.0
    assert landed.work["quadratic_drag"] < 0  # stable: the drag takes energy


def test_every_engine_refuses_the_unresolved_crossing_alike():
    balls = _ping_pong(300)
    with pytest.raises(vm.SimulationError) as numpy:
        _thrown(balls, 0.1, "numpy", terminal=False)
    with pytest.raises(vm.SimulationError) as fast:
        _thrown(balls, 0.1, "auto", terminal=False)
    assert str(fast.value) == str(numpy.value) and "is not resolved" in str(numpy.value)
    a, b = (_thrown(balls, 1e-3, engine, terminal=False) for engine in ("auto", "numpy"))
    assert (a.engine, b.engine) == ("compiled", "numpy")
    np.testing.assert_array_equal(a.x, b.x)
    assert len(a.events) == len(b.events) == 300


@pytest.mark.parametrize("engine", ["numpy", "compiled"])
@pytest.mark.parametrize("velocity", [[5.0, -3.0], [0.0, 0.0]])
def test_a_ball_that_starts_on_the_ground_moving_into_it_lands_at_t_0(engine, velocity):
    # (thrown down, or dropped from rest under gravity: the ground is crossed at once)
    s = vm.System(2)
    s.add_particle("ball", 1.0, [0.0, 0.0], velocity)
    ground = vm.Plane("ground", "y", 0.0, "down", terminal=True)
    r = vm.simulate(s, [vm.UniformGravity([0.0, -9.81])], method="verlet", dt=0.01, t_end=3.0,
                    events=[ground], engine=engine)  # fmt: skip
    assert r.engine == engine and r.status == "terminated"
    (landing,) = r.events
    assert (landing.t, landing.position, landing.velocity) == (0.0, (0.0, 0.0), tuple(velocity))
    # the chapter's rule stops at the first step's end past the plane
    step_rule = vm.Plane("ground", "y", 0.0, "down", terminal=True, locate="step")
    r = vm.simulate(s, [vm.UniformGravity([0.0, -9.81])], method="verlet", dt=0.01, t_end=3.0,
                    events=[step_rule], engine=engine)  # fmt: skip
    assert r.steps == 1 and r.events[0].t == 0.01 and r.events[0].position[1] < 0.0


def test_duplicate_event_names_are_refused():
    text = example_text("projectile")
    ev = text[text.index("[[events]]") :]
    with pytest.raises(vm.ValidationError, match=r"events\[1\]\.name: duplicate event"):
        Scenario.from_string(text + "\n" + ev)

"""Rods: the pendulum's period, tension and order, a dumbbell and a chain held at
their lengths, the ledger, and the errors of bad input (g = 9.81 m/s², m = 1 kg,
L = 1 m)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import ellipk

import vecmech as vm
from vecmech.examples import example_path, example_text
from vecmech.scenario import Scenario
from vecmech.shapes import Plane

G, L = 9.81, 1.0
T0 = 2 * math.pi * math.sqrt(L / G)


def _pendulum(degrees, dt, method="forest-ruth", t_end=3.0, events=(), **kw):
    a = math.radians(degrees)
    s = vm.System(2)
    s.add_particle("bob", 1.0, [L * math.sin(a), -L * math.cos(a)], [0.0, 0.0])
    rod = vm.Rod("bob", [0.0, 0.0], name="rod")
    gravity = vm.UniformGravity([0.0, -G], name="gravity")
    return vm.simulate(
        s, [gravity], method=method, dt=dt, t_end=t_end, constraints=[rod], events=events, **kw
    )


@pytest.mark.parametrize(("degrees", "ratio"), [(30, 1.0174087976), (90, 1.1803405990),
                                                (170, 2.4393627197)])  # fmt: skip
def test_the_period_from_events_is_the_elliptic_integrals(degrees, ratio):
    exact = 4 * math.sqrt(L / G) * ellipk(math.sin(math.radians(degrees) / 2) ** 2)
    assert exact / T0 == pytest.approx(ratio, abs=1e-10)  # (the reference values)
    vertical = vm.Plane("vertical", "x", 0.0, "both")
    r = _pendulum(degrees, 1e-3, t_end=1.6 * exact, events=[vertical])
    t = [e.t for e in r.events]
    assert len(t) == 3
    assert 2 * (t[2] - t[1]) == pytest.approx(exact, rel=1e-9)
    assert 2 * (t[1] - t[0]) == pytest.approx(exact, rel=1e-9)


def test_the_rod_holds_its_length_and_does_no_work():
    r = _pendulum(90, 1e-3, method="verlet")
    assert r.engine == "numpy" and r.work_names == ["gravity", "rod"]
    assert np.max(np.abs(np.linalg.norm(r.x[:, 0], axis=1) - L)) < 1e-12
    along = np.abs(np.einsum("kd,kd->k", r.x[:, 0], r.v[:, 0]))  # the bob moves across the rod
    assert np.all(along <= 1e-14 * np.linalg.norm(r.v[:, 0], axis=1) * L)
    # the rod's force is across the bob's motion at every state: its work is rounding,
    # and the ledger's numerical error is the method's energy error alone
    assert abs(r.work["rod"]) < 1e-12 * r.energy_scale
    assert r.work_residual == pytest.approx(r.total_energy[-1] - r.total_energy[0], abs=1e-12)
    assert 1e-6 < abs(r.work_residual) < 1e-4  # verlet's error at dt 1 ms


def test_the_tension_is_the_energy_laws():
    # from rest at 90°: T = m g (3 cos θ - 2 cos θ0) = 3 m g cos θ, and 3 m g at the bottom
    r = _pendulum(90, 1e-3)
    cos = -r.x[:, 0, 1] / L
    np.testing.assert_allclose(r.tension[:, 0], 3 * G * cos, rtol=0, atol=1e-8 * G)
    assert r.constraint_names == ["rod"]
    assert np.max(r.tension) == pytest.approx(3 * G, rel=1e-5)  # (the record nearest the bottom)
    assert r.ledger()["tension:rod"].to_numpy() == pytest.approx(r.tension[:, 0])


@pytest.mark.parametrize(("method", "order"), [("verlet", 2), ("forest-ruth", 4)])
def test_each_method_keeps_its_order_with_a_rod(method, order):
    ref = _pendulum(90, 1e-4, method, t_end=1.0).x[-1, 0]
    dts = [0.02, 0.01, 0.005]
    errors = [np.linalg.norm(_pendulum(90, dt, method, t_end=1.0).x[-1, 0] - ref) for dt in dts]
    fitted = np.polyfit(np.log(dts), np.log(errors), 1)[0]
    assert fitted == pytest.approx(order, abs=0.1)


def test_the_energy_error_stays_bounded_over_many_periods():
    r = _pendulum(60, 0.01, method="verlet", t_end=100 * T0, record_every=5)
    error = np.abs(r.total_energy - r.total_energy[0])
    tenth = len(error) // 10
    assert np.max(error[-tenth:]) < 1.5 * np.max(error[:tenth])  # no drift
    assert np.max(np.abs(np.linalg.norm(r.x[:, 0], axis=1) - L)) < 1e-12


def test_a_thrown_dumbbell_turns_about_its_centre_which_falls_as_a_point():
    s = vm.System(2)
    s.add_particle("a", 1.0, [0.0, 0.0], [2.0, 7.0])
    s.add_particle("b", 3.0, [0.6, 0.8], [2.0 - 4.0 * 0.8, 7.0 + 4.0 * 0.6])  # across the rod
    r = vm.simulate(s, [vm.UniformGravity([0.0, -G])], method="forest-ruth", dt=1e-3, t_end=1.0,
                    constraints=[vm.Rod(between=["a", "b"])])  # fmt: skip
    m = np.array([1.0, 3.0])
    centre = np.einsum("i,kid->kd", m, r.x) / 4
    c0, u0 = centre[0], (np.array([2.0, 7.0]) + 3 * np.array([2.0 - 3.2, 7.0 + 2.4])) / 4
    exact = c0 + u0 * r.t[:, None] + 0.5 * np.array([0.0, -G]) * r.t[:, None] ** 2
    np.testing.assert_allclose(centre, exact, rtol=0, atol=1e-12)
    sep = np.linalg.norm(r.x[:, 1] - r.x[:, 0], axis=1)
    assert np.max(np.abs(sep - 1.0)) < 1e-12
    rel = r.x - centre[:, None]
    vrel = r.v - np.einsum("i,kid->kd", m, r.v)[:, None] / 4
    spin = np.einsum("i,ki->k", m, rel[..., 0] * vrel[..., 1] - rel[..., 1] * vrel[..., 0])
    assert np.ptp(spin) < 1e-12 * abs(spin[0])  # gravity exerts no torque about the centre
    assert abs(r.work["rod"]) < 1e-12 * r.energy_scale


def test_a_chain_of_rods_holds_every_link():
    s = vm.System(2)
    for i in range(4):
        s.add_particle(f"p{i}", 1.0, [0.5 * (i + 1), 0.0], [0.0, 0.0])
    rods = [vm.Rod("p0", [0.0, 0.0], name="top")]
    rods += [vm.Rod(between=[f"p{i}", f"p{i + 1}"], name=f"link{i}") for i in range(3)]
    r = vm.simulate(s, [vm.UniformGravity([0.0, -G])], method="verlet", dt=1e-3, t_end=2.0,
                    constraints=rods)  # fmt: skip
    ends = np.concatenate([np.zeros((len(r.t), 1, 2)), r.x], axis=1)
    links = np.linalg.norm(np.diff(ends, axis=1), axis=2)
    assert np.max(np.abs(links - 0.5)) < 1e-12
    moving = np.concatenate([np.zeros((len(r.t), 1, 2)), r.v], axis=1)
    along = np.einsum("knd,knd->kn", np.diff(ends, axis=1), np.diff(moving, axis=1))
    assert np.max(np.abs(along)) < 1e-13 * np.max(np.abs(r.v))
    assert r.max_relative_energy_error < 1e-2
    assert r.tension.shape == (len(r.t), 4) and np.all(r.tension[-1] != 0)


def _hanging_chain(n, link):
    """``n`` particles of 1 kg in a straight horizontal chain of rods ``link`` long,
    its first rod pinned at the origin: the worst start for one-at-a-time SHAKE
    (every gradient parallel)."""
    s = vm.System(2)
    for i in range(n):
        s.add_particle(f"p{i}", 1.0, [link * (i + 1), 0.0], [0.0, 0.0])
    rods = [vm.Rod("p0", [0.0, 0.0], name="pin")]
    rods += [vm.Rod(between=[f"p{i}", f"p{i + 1}"], name=f"link{i}") for i in range(n - 1)]
    return s, rods


@pytest.mark.parametrize(("n", "steps"), [(10, 2000), (100, 100), (1000, 5)])
def test_a_long_straight_chain_falls_with_every_link_held(n, steps):
    # 10 rods failed here once, SHAKE's sweeps converging by 3 % a sweep; the
    # constraints are now solved together by Newton's method (sparse above 64)
    s, rods = _hanging_chain(n, 0.1)
    r = vm.simulate(s, [vm.UniformGravity([0.0, -G])], method="verlet", dt=1e-3,
                    max_steps=steps, constraints=rods)  # fmt: skip
    ends = np.concatenate([np.zeros((len(r.t), 1, 2)), r.x], axis=1)
    links = np.linalg.norm(np.diff(ends, axis=1), axis=2)
    assert np.max(np.abs(links - 0.1)) < 1e-12 * max(1.0, 0.1 * n)
    assert r.x[-1, :, 1].mean() < r.x[0, :, 1].mean()  # it swings down
    assert r.max_relative_energy_error < 1e-3


def test_every_engine_gives_the_numpy_drivers_bits():
    a, b = (_pendulum(45, 1e-2, engine=engine) for engine in ("auto", "compiled"))
    assert a.engine == b.engine == "numpy"
    np.testing.assert_array_equal(a.x, b.x)


def test_the_pendulum_example_runs_from_its_scenario_file():
    r = Scenario.from_file(example_path("pendulum")).run()
    assert [e.name for e in r.events] == ["vertical"] * 4
    exact = 4 * math.sqrt(L / G) * ellipk(0.5)
    assert 2 * (r.events[2].t - r.events[1].t) == pytest.approx(exact, rel=1e-9)


def _scenario(constraint, method="verlet"):
    return f"""
[simulation]
dimensions = 2
method = "{method}"
dt = 0.01
max_steps = 10
[[particles]]
name = "bob"
mass = 1.0
position = [1.0, 0.0]
velocity = [0.0, 0.0]
[[particles]]
name = "two"
mass = 1.0
position = [1.0, 0.0]
velocity = [0.0, 0.0]
[[constraints]]
kind = "rod"
{constraint}
"""


@pytest.mark.parametrize(
    ("constraint", "method", "field", "words"),
    [
        ('particle = "bob"\nanchor = [0, 0]', "rk4", "method", "euler-cromer, verlet or forest"),
        ('particle = "bob"\nanchor = [0, 0]\nlength = "2 m"', "verlet",
         "constraints[0].length", "start 1 m apart, not at its length 2 m"),
        ('between = ["bob", "two"]', "verlet", "constraints[0].length", "start at one point"),
        ('particle = "nobody"\nanchor = [0, 0]', "verlet", "constraints[0].particle", "nobody"),
        ('particle = "bob"', "verlet", "constraints[0].anchor", "`particle` and `anchor`"),
        ('between = ["bob"]', "verlet", "constraints[0].between", "two different particles"),
        ('particle = "bob"\nanchor = [0, 0]\nlength = -1', "verlet",
         "constraints[0].length", "positive"),
    ],
)  # fmt: skip
def test_bad_rods_are_one_line_errors_naming_the_field(constraint, method, field, words):
    with pytest.raises(vm.ValidationError) as err:
        Scenario.from_string(_scenario(constraint, method))
    assert err.value.field == field and words in err.value.reason, str(err.value)


def test_a_rod_whose_ends_start_moving_along_it_is_refused():
    s = vm.System(2)
    s.add_particle("bob", 1.0, [1.0, 0.0], [0.5, 1.0])
    with pytest.raises(vm.ValidationError, match=r"start moving along it at 0\.5 m/s"):
        vm.simulate(s, [], dt=0.01, max_steps=5, constraints=[vm.Rod("bob", [0.0, 0.0])])
    s = vm.System(2)
    s.add_particle("bob", 1.0, [1.0, 0.0], [0.0, 1.0])
    with pytest.raises(vm.ValidationError, match="walls"):
        vm.simulate(s, [], dt=0.01, max_steps=5, boundary=vm.Box([-2, -2], [2, 2]),
                    constraints=[vm.Rod("bob", [0.0, 0.0])])  # fmt: skip


def test_a_run_with_rods_resumed_from_its_state_gives_the_same_bits():
    problem = Scenario.from_file(example_path("pendulum")).build().problem
    whole = vm.Run(problem).run()
    first = vm.Run(problem)
    for _ in range(1234):
        first.step()
    resumed = vm.Run(problem)
    resumed.restore(first.state())
    rest = resumed.run()
    np.testing.assert_array_equal(rest.x, whole.x)
    np.testing.assert_array_equal(rest.tension, whole.tension)
    assert rest.work == whole.work and len(rest.events) == len(whole.events) == 4


def _atwood(method="verlet", t_end=0.8, offset=0.0, dt=1e-3):
    s = vm.System(2)
    s.add_particle("heavy", 2.0, [-offset, -1.0], [0.0, 0.0])
    s.add_particle("light", 1.0, [offset, -2.0], [0.0, 0.0])
    pulley = vm.Pulley(["heavy", "light"], [0.0, 0.0], name="string")
    return vm.simulate(s, [vm.UniformGravity([0.0, -G], name="gravity")], method=method,
                       dt=dt, t_end=t_end, constraints=[pulley])  # fmt: skip


def test_an_atwood_machine_accelerates_at_a_third_of_g_under_13_08_newtons():
    r = _atwood()
    # 2 kg against 1 kg: a = g (m1 - m2) / (m1 + m2) = g/3, T = 2 m1 m2 g / (m1 + m2) = 4g/3
    np.testing.assert_allclose(r.x[:, 0, 1], -1.0 - (G / 6) * r.t**2, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(r.x[:, 1, 1], -2.0 + (G / 6) * r.t**2, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(r.tension[:, 0], 4 * G / 3, rtol=1e-12)
    assert 4 * G / 3 == pytest.approx(13.08)
    assert abs(r.work["string"]) < 1e-12 * r.energy_scale


def test_a_swinging_atwood_machine_keeps_its_string():
    r = _atwood("forest-ruth", t_end=1.5, offset=0.3)
    arms = np.linalg.norm(r.x, axis=2).sum(axis=1)
    assert np.max(np.abs(arms - arms[0])) < 1e-12
    # the energy error is forest-ruth's own: 16 times smaller at half the step
    finer = _atwood("forest-ruth", t_end=1.5, offset=0.3, dt=5e-4)
    ratio = r.max_relative_energy_error / finer.max_relative_energy_error
    assert r.max_relative_energy_error < 2e-6 and 12 < ratio < 20
    assert np.all(r.tension[:, 0] > 0)  # (taut throughout: a string going slack is not yet)
    # the tension is what the light body's acceleration says: m (a - g) = -T r̂
    a = np.gradient(finer.v[:, 1], finer.t, axis=0)
    pull = 1.0 * (a - np.array([0.0, -G]))
    r_hat = finer.x[:, 1] / np.linalg.norm(finer.x[:, 1], axis=1)[:, None]
    inner = slice(5, -5)  # (one-sided differences at the ends)
    np.testing.assert_allclose(-np.einsum("kd,kd->k", pull, r_hat)[inner],
                               finer.tension[inner, 0], rtol=2e-3)  # fmt: skip


@pytest.mark.parametrize(
    ("table", "field", "words"),
    [
        ('between = ["bob", "two"]', "constraints[0].point", "`between = [a, b]` and `point`"),
        ('particle = "bob"\npoint = [0, 1]', "constraints[0].between", "over its `point`"),
    ],
)
def test_bad_pulleys_are_one_line_errors_naming_the_field(table, field, words):
    text = _scenario(table).replace('kind = "rod"', 'kind = "pulley"')
    with pytest.raises(vm.ValidationError) as err:
        Scenario.from_string(text)
    assert err.value.field == field and words in err.value.reason, str(err.value)


def _whirled(v0_squared, method="forest-ruth", t_end=2.0, dt=1e-3):
    s = vm.System(2)
    s.add_particle("bob", 1.0, [0.0, -L], [math.sqrt(v0_squared), 0.0])
    string = vm.String("bob", [0.0, 0.0], name="string")
    gravity = vm.UniformGravity([0.0, -G], name="gravity")
    return vm.simulate(s, [gravity], method=method, dt=dt, t_end=t_end, constraints=[string])


def test_a_string_whirled_too_slowly_goes_slack_and_comes_taut_where_the_parabola_says():
    # from the bottom at v0² = 3.5 g L: the tension m v²/L + m g cos θ (θ from the
    # bottom, v² = v0² - 2 g L (1 - cos θ)) reaches zero at cos θ = (2 g L - v0²) / (3 g L)
    v0_squared = 3.5 * G * L
    r = _whirled(v0_squared)
    slack, taut = r.events
    assert (slack.name, slack.direction, taut.direction) == ("string", "slack", "taut")
    cos_slack = (2 * G * L - v0_squared) / (3 * G * L)
    assert -slack.position[1] / L == pytest.approx(cos_slack, abs=1e-8)
    # then free flight from the closed-form state, until the string's length is reached
    theta = math.acos(cos_slack)
    p0 = L * np.array([math.sin(theta), -math.cos(theta)])
    u0 = math.sqrt(v0_squared - 2 * G * L * (1 - cos_slack)) * np.array(
        [cos_slack, math.sin(theta)]
    )
    np.testing.assert_allclose(slack.velocity, u0, atol=1e-8)

    def flight(t):
        return p0 + u0 * t + 0.5 * np.array([0.0, -G]) * t**2

    from scipy.optimize import brentq

    # (the flight leaves the circle at third order: bracket the return, not the start)
    tau = brentq(lambda t: np.linalg.norm(flight(t)) - L, 0.1, 2.0, xtol=1e-15)
    assert taut.t - slack.t == pytest.approx(tau, abs=1e-8)
    np.testing.assert_allclose(taut.position, flight(tau), atol=1e-8)
    # the jerk takes the velocity along the string: that energy is the string's work
    u_end = u0 + np.array([0.0, -G]) * tau
    radial = float(u_end @ flight(tau)) / L
    assert r.work["string"] == pytest.approx(-0.5 * radial**2, rel=1e-6)
    assert abs(float(np.asarray(taut.velocity) @ np.asarray(taut.position))) < 1e-12
    assert abs(r.work_residual) < 1e-6 * r.energy_scale
    assert np.max(np.linalg.norm(r.x[:, 0], axis=1)) <= L * (1 + 1e-12)
    slack_rows = (r.t > slack.t) & (r.t < taut.t)
    assert slack_rows.any() and np.all(r.tension[slack_rows, 0] == 0.0)
    assert np.all(r.tension[~slack_rows, 0] >= 0.0)


def test_a_string_that_starts_slack_comes_taut_at_the_free_fall_time():
    s = vm.System(2)
    s.add_particle("ball", 1.0, [0.6, 0.0], [0.0, 0.0])
    r = vm.simulate(s, [vm.UniformGravity([0.0, -G])], method="verlet", dt=1e-2, t_end=1.0,
                    constraints=[vm.String("ball", [0.0, 0.0], length=1.0)])  # fmt: skip
    (taut,) = r.events
    assert taut.direction == "taut" and taut.t == pytest.approx(math.sqrt(1.6 / G), abs=1e-12)
    np.testing.assert_allclose(taut.position, [0.6, -0.8], atol=1e-12)
    # the jerk leaves the velocity across the string: 0.6 of the fall's speed
    speed = math.sqrt(2 * G * 0.8)
    assert np.linalg.norm(taut.velocity) == pytest.approx(0.6 * speed, rel=1e-12)
    assert r.work["string"] == pytest.approx(-0.5 * (0.8 * speed) ** 2, rel=1e-12)


def test_a_string_that_starts_beyond_its_length_is_refused():
    with pytest.raises(vm.ValidationError) as err:
        Scenario.from_string(_scenario('particle = "bob"\nanchor = [0, 0]\nlength = 0.5')
                             .replace('kind = "rod"', 'kind = "string"'))  # fmt: skip
    assert err.value.field == "constraints[0].length"
    assert "beyond its length 0.5 m" in err.value.reason


def test_a_run_resumed_while_its_string_is_slack_gives_the_same_bits():
    s = vm.System(2)
    s.add_particle("bob", 1.0, [0.0, -L], [math.sqrt(3.5 * G * L), 0.0])
    problem = vm.Problem.build(s, [vm.UniformGravity([0.0, -G])], method="verlet", dt=1e-3,
                               t_end=1.5, constraints=[vm.String("bob", [0.0, 0.0])])  # fmt: skip
    whole = vm.Run(problem).run()
    first = vm.Run(problem)
    for _ in range(700):  # slack from 0.48 s to 1.26 s
        first.step()
    assert first.held is not None and not first.held.active[0]
    resumed = vm.Run(problem)
    resumed.restore(first.state())
    rest = resumed.run()
    np.testing.assert_array_equal(rest.x, whole.x)
    assert [e.t for e in rest.events] == [e.t for e in whole.events]


def test_constraints_that_repeat_each_other_are_refused_naming_the_second():
    s = vm.System(2)
    s.add_particle("a", 1.0, [0.0, 0.0], [0.0, 1.0])
    s.add_particle("b", 1.0, [1.0, 0.0], [0.0, 0.0])
    twins = [vm.Rod(between=["a", "b"], name="one"), vm.Rod(between=["a", "b"], name="two")]
    with pytest.raises(vm.ValidationError, match=r"constraints\[1\]: rod 'two' holds a motion"):
        vm.simulate(s, [], dt=0.01, max_steps=5, constraints=twins)
    # two planes through the same line hold one motion too
    floor = vm.shapes.Plane([0.0, 0.0], [0.0, 1.0])
    same = [vm.Surface("b", floor, name="f"), vm.Surface("b", floor, name="g")]
    with pytest.raises(vm.ValidationError, match=r"constraints\[1\]: surface 'g'"):
        vm.simulate(s, [], dt=0.01, max_steps=5, constraints=same)
    # (a coupling that turns singular during a run still fails it with a message)
    from vecmech.constraints import _solve

    with pytest.raises(vm.SimulationError, match="not independent"):
        _solve(np.ones((2, 2)), np.ones(2))


def test_a_pendulum_far_from_the_origin_is_held_as_one_at_it():
    # (its level's rounding is of its coordinates, 1e4 m: SHAKE's tolerance follows them)
    far = np.array([1e4, -5e3])
    s = vm.System(2)
    s.add_particle("bob", 1.0, list(far + np.array([L, 0.0])), [0.0, 0.0])
    rod = vm.Rod("bob", far, name="rod")
    r = vm.simulate(s, [vm.UniformGravity([0.0, -G])], method="verlet", dt=1e-3, t_end=2.0,
                    constraints=[rod])  # fmt: skip
    assert r.status == "completed"
    near = _pendulum(90, 1e-3, method="verlet", t_end=2.0)
    np.testing.assert_allclose(r.x[:, 0] - far, near.x[:, 0], atol=1e-9)


def _dropped_on_a_string(restitution, t_end=3.0):
    """A 1 kg ball released 0.2 m below the anchor of a 1 m string: it falls 0.8 m
    free, then the string jerks it."""
    s = vm.System(2)
    s.add_particle("ball", 1.0, [0.0, -0.2], [0.0, 0.0])
    string = vm.String("ball", [0.0, 0.0], length=1.0, restitution=restitution, name="string")
    return vm.simulate(s, [vm.UniformGravity([0.0, -G])], method="verlet", dt=1e-3,
                       t_end=t_end, constraints=[string])  # fmt: skip


def test_a_string_with_restitution_throws_the_ball_back_and_its_bounces_end():
    e = 0.5
    r = _dropped_on_a_string(e)
    t1, v1 = math.sqrt(2 * 0.8 / G), math.sqrt(2 * G * 0.8)
    taut = [ev for ev in r.events if ev.direction == "taut"]
    # each rebound flies e times as fast, so 2 e^k v1 / g until the next jerk
    want = [t1, t1 + 2 * e * v1 / G, t1 + 2 * e * v1 / G + 2 * e * e * v1 / G]
    assert [ev.t for ev in taut[:3]] == pytest.approx(want, rel=1e-12)
    assert taut[0].velocity == pytest.approx((0.0, e * v1), rel=1e-12)
    # the rebounds' flights shrink to the Zeno limit, where the ball comes to hang
    limit = t1 + 2 * e * v1 / G / (1 - e)
    assert taut[-1].t == pytest.approx(limit, rel=1e-8) and len(taut) > 10
    assert np.all(np.diff([ev.t for ev in taut]) > 0.0)
    assert r.x[-1, 0] == pytest.approx([0.0, -1.0], abs=1e-12) and np.all(r.v[-1] == 0.0)
    # the string took all the kinetic energy the fall gave (its work, the ledger's)
    assert r.work["string"] == pytest.approx(-0.5 * v1 * v1, rel=1e-12)
    assert abs(r.work_residual) < 1e-12 * r.energy_scale


def test_an_elastic_string_keeps_the_energy_through_its_jerks():
    r = _dropped_on_a_string(1.0, t_end=2.0)
    taut = [ev for ev in r.events if ev.direction == "taut"]
    period = 2 * math.sqrt(2 * G * 0.8) / G
    assert np.diff([ev.t for ev in taut]) == pytest.approx([period] * (len(taut) - 1), rel=1e-12)
    assert abs(r.work["string"]) < 1e-12 * r.energy_scale


def test_restitution_is_a_string_s_pulley_s_or_unilateral_surface_s_and_between_0_and_1():
    with pytest.raises(vm.ValidationError, match="restitution"):
        vm.String("ball", [0.0, 0.0], restitution=1.5)
    floor = Plane([0.0, 0.0], [0.0, 1.0])
    with pytest.raises(vm.ValidationError, match="restitution: goes with a unilateral surface"):
        vm.Surface("ball", floor, restitution=0.5)
    assert vm.Surface("ball", floor, unilateral=True, restitution=0.5).restitution == 0.5
    dome = example_text("dome").replace("unilateral = true", "unilateral = true\nrestitution = 0.5")
    assert Scenario.from_string(dome).build().problem.constraints.items[0].restitution == 0.5
    bead = example_text("dome").replace("unilateral = true", "restitution = 0.5")
    with pytest.raises(vm.ValidationError, match=r"constraints\[0\]\.restitution: goes with a uni"):
        Scenario.from_string(bead)
    base = example_text("pendulum")
    with pytest.raises(vm.ValidationError, match=r"constraints\[0\]\.restitution: is a string"):
        Scenario.from_string(base.replace('length = "1 m"', 'length = "1 m"\nrestitution = 0.5'))
    text = example_text("whirled-string").replace(
        'length = "1 m"', 'length = "1 m"\nrestitution = 0.3'
    )
    assert Scenario.from_string(text).build().problem.constraints.items[0].restitution == 0.3

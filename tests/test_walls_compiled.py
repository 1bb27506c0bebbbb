"""Balls in a box on the compiled per-particle executor: each particle through its
own contacts, as the numpy driver takes that particle by itself."""

from __future__ import annotations

import numpy as np
import pytest

import vecmech as vm
from vecmech.engine import Problem, fan


def balls(n, d, seed=0):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-3.5, 3.5, (n, d))
    x[:, d - 1] = rng.uniform(0.5, 6.0, n)
    v = rng.normal(0.0, 4.0, (n, d))
    return vm.System.from_arrays(x, v, rng.uniform(0.5, 2.0, n))


def box(d, e):
    lo, hi = np.full(d, -4.0), np.full(d, 4.0)
    lo[d - 1], hi[d - 1] = 0.0, 7.0
    return vm.Box(lo, hi, restitution=e)


def gravity(d, drag):
    g = np.zeros(d)
    g[d - 1] = -9.81
    out = [vm.UniformGravity(g, name="gravity")]
    if drag:
        out += [vm.LinearDrag(0.05, wind=np.full(d, 0.3)), vm.QuadraticDrag(0.01)]
    return out


def one(s, i):
    return vm.System.from_arrays(
        s.x[i : i + 1], s.v[i : i + 1], s.m[i : i + 1], [s.names[i]], s.q[i : i + 1]
    )


def check_against_single_runs(s, forces, boxf, min_contacts=2, **kw):
    """The compiled run of every ball against the numpy driver's run of each ball
    alone: states at every record, contacts, and each force's and the walls' work."""
    r = vm.simulate(s, forces, boundary=boxf(), engine="compiled", **kw)
    assert r.engine == "compiled"
    contacts = 0
    work = np.zeros_like(r.work_history)
    walls = np.zeros_like(r.boundary_history)
    for i in range(s.n):
        ri = vm.simulate(one(s, i), forces, boundary=boxf(), engine="numpy", **kw)
        np.testing.assert_array_equal(r.t, ri.t)
        np.testing.assert_array_equal(r.x[:, i], ri.x[:, 0])
        np.testing.assert_array_equal(r.v[:, i], ri.v[:, 0])
        mine = [c for c in r.contacts if c.particle == s.names[i]]
        assert mine == list(ri.contacts)
        contacts += len(ri.contacts)
        work += ri.work_history
        walls += ri.boundary_history
        assert r.particle_steps[i] == ri.steps
    assert len(r.contacts) == contacts >= min_contacts * s.n
    assert np.all(np.diff(r.contacts.t) >= 0)  # in time order
    scale = np.abs(work).max() + np.abs(walls).max()
    np.testing.assert_allclose(r.work_history, work, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(r.boundary_history, walls, rtol=0, atol=1e-12 * scale)
    return r


@pytest.mark.parametrize("method", fan.METHODS)
def test_each_ball_in_the_box_is_its_own_numpy_run(method):
    # drag (velocity-dependent forces) with every method; e = 0.8 and four seconds:
    # balls bounce off every wall, a few come to rest on the floor
    s = balls(10, 2)
    check_against_single_runs(
        s, gravity(2, drag=method != "euler"), lambda: box(2, 0.8),
        method=method, dt=0.01, t_end=4.0, record_every=7,
    )  # fmt: skip


def test_balls_come_to_rest_in_3d_corners_as_on_their_own():
    # e = 0.4: Zeno cascades end in rest on the floor, and balls sliding into walls
    # rest against them too; recorded at every step (one step a pass in the lanes)
    s = balls(12, 3, seed=3)
    r = check_against_single_runs(
        s, gravity(3, drag=False), lambda: box(3, 0.4),
        method="verlet", dt=0.02, t_end=6.0, record_every=1,
    )  # fmt: skip
    floor = r.x[-1, :, 2] == 0.0
    assert floor.sum() >= 6 and np.all(r.v[-1, floor, 2] == 0.0)  # resting, held exactly


def test_a_ball_resting_on_the_floor_is_let_go_when_the_force_pulls_it_up():
    # a charged ball slides on the floor under gravity and a magnetic field: B_y
    # turns its velocity round in the floor's plane, and the vertical force
    # -q v_x B_z presses it down while v_x > 0 and pulls it up (more than its
    # weight) once v_x < -1.2 m/s
    s = vm.System.from_arrays([[0.0, 0.0, 0.0]], [[3.0, 0.0, 0.0]], [1.0], charge=[1.0])
    forces = [vm.UniformGravity([0.0, -9.81, 0.0]), vm.Lorentz(B=[0.0, 2.0, 8.0])]

    def boxf():
        return vm.Box([-50.0, 0.0, -5.0], [50.0, 50.0, 5.0], restitution=0.5)

    r = check_against_single_runs(
        s, forces, boxf, method="rk4", dt=0.005, t_end=2.0, record_every=10, min_contacts=1
    )
    y = r.x[:, 0, 1]
    rests = np.nonzero(y == 0.0)[0]
    assert rests.size > 10 and y[rests[-1] + 1 :].max() > 0.1  # it rests, then lifts off


@pytest.mark.parametrize("parallel", [False, True])
def test_a_contact_log_that_runs_out_is_grown_and_the_run_repeated(monkeypatch, parallel):
    s = balls(64, 2, seed=4)
    kw = dict(method="verlet", dt=0.01, t_end=3.0, record="ends")
    problem = Problem.build(s, gravity(2, drag=False), boundary=box(2, 0.9), **kw)
    want = fan.run_fan(problem, parallel=parallel)
    monkeypatch.setattr(fan, "LOG_MIN", 8)
    monkeypatch.setattr(fan, "LOG_PER_PARTICLE", 0)
    got = fan.run_fan(problem, parallel=parallel)
    assert len(got.contacts) == len(want.contacts) > 100
    assert list(got.contacts) == list(want.contacts)
    np.testing.assert_array_equal(got.x, want.x)
    assert got.boundary_work == want.boundary_work


def test_parallel_box_run_equals_serial_run():
    s = balls(300, 2, seed=5)
    problem = Problem.build(
        s, gravity(2, drag=True), method="rk4", dt=0.01, t_end=2.0, boundary=box(2, 0.7),
        record_every=20,
    )  # fmt: skip
    a = fan.run_fan(problem, parallel=False)
    b = fan.run_fan(problem, parallel=True)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.v, b.v)
    assert list(a.contacts) == list(b.contacts)
    np.testing.assert_allclose(a.boundary_history, b.boundary_history, rtol=1e-12)


def test_compiled_nfev_counts_each_contacts_re_step():
    # elastic, no gravity: no rest; verlet takes one evaluation a step, and a contact
    # adds the re-step, the forces at the contact, and the rest of the step
    s = vm.System.from_arrays([[0.0, 1.0]], [[3.0, 0.0]], [1.0])
    problem = Problem.build(
        s, [vm.Constant([0.0, 0.0])], method="verlet", dt=0.1, t_end=10.0,
        boundary=vm.Box([-1.0, 0.0], [1.0, 2.0]), record="ends",
    )  # fmt: skip
    r = fan.run_fan(problem)
    assert len(r.contacts) == 15  # 30 m at 3 m/s over a 2 m box, starting in the middle
    assert r.nfev == 1 + 100 + 3 * 15
    numpy = vm.simulate(s, problem.forces.forces, method="verlet", dt=0.1, t_end=10.0,
                        boundary=vm.Box([-1.0, 0.0], [1.0, 2.0]), engine="numpy")  # fmt: skip
    assert numpy.nfev == r.nfev


def test_which_box_runs_the_compiled_executor_takes():
    s = balls(4, 2)
    base = dict(method="verlet", dt=0.01, t_end=1.0)
    forces = gravity(2, drag=False)
    assert fan.eligible(Problem.build(s, forces, boundary=box(2, 0.9), **base))
    clamp = vm.Box([-4.0, 0.0], [4.0, 7.0], resolve="clamp")
    assert not fan.eligible(Problem.build(s, forces, boundary=clamp, **base))
    ev = [vm.Plane("floor", "y", 0.5, "down", freeze=True)]
    assert not fan.eligible(Problem.build(s, forces, boundary=box(2, 0.9), events=ev, **base))
    big = balls(fan.MIN_PARTICLES, 2)
    r = vm.simulate(big, forces, boundary=box(2, 0.9), record="ends", **base)
    assert r.engine == "compiled" and len(r.contacts) > 0

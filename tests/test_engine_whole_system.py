"""The compiled whole-system executor: bodies under their mutual gravity, and
particles in a box by the chapter's clamp rule, against the numpy driver."""

from __future__ import annotations

import numpy as np
import pytest

import vecmech as vm
from vecmech.engine import Problem, bodies, choose_engine

METHODS = ["euler", "euler-cromer", "verlet", "forest-ruth", "rk4"]


def cluster(n, d, seed=0):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, d))
    v = 0.3 * rng.normal(size=(n, d))
    return vm.System.from_arrays(x, v, rng.uniform(0.5, 2.0, n))


def down(d):
    g = np.zeros(d)
    g[d - 1] = -9.81
    return g


def both(system, forces, **kw):
    a = vm.simulate(system, forces, engine="numpy", **kw)
    b = vm.simulate(system, forces, engine="compiled", **kw)
    assert (a.engine, b.engine) == ("numpy", "compiled")
    return a, b


def assert_same_run(a, b):
    """The states to the bit; the energies and the ledger to rounding."""
    np.testing.assert_array_equal(a.t, b.t)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.v, b.v)
    assert (a.steps, a.nfev, a.status, a.message) == (b.steps, b.nfev, b.status, b.message)
    scale = np.max(np.abs(a.kinetic)) + np.max(np.abs(a.potential))
    for name in ("kinetic", "potential", "work_history", "boundary_history"):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=0, atol=1e-13 * scale)
    assert list(a.contacts) == list(b.contacts)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize(
    ("n", "d", "field"),
    [(2, 2, False), (3, 3, True), (5, 1, False), (40, 3, True)],  # 40: the row kernel
)
def test_gravity_runs_equal_the_drivers(method, n, d, field):
    forces = [vm.NewtonianGravity(G=1.0, softening=0.01)]
    if field:
        forces.append(vm.UniformGravity(down(d) / 9.81))
    a, b = both(cluster(n, d), forces, method=method, dt=0.01, t_end=1.005, record_every=7)
    assert_same_run(a, b)
    assert a.t[-1] == 1.005  # the last step is cut to t_end, and recorded


def charged(n, d, seed=1):
    """A cluster whose bodies carry charges of both signs (C)."""
    rng = np.random.default_rng(seed)
    s = vm.System(d)
    for i in range(n):
        x, v, q = rng.normal(size=d), 0.3 * rng.normal(size=d), rng.choice([-1e-5, 1e-5])
        s.add_particle(f"q{i}", rng.uniform(0.5, 2.0), x, v, charge=float(q))
    return s


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize(("n", "d"), [(2, 2), (4, 3), (40, 2)])  # 40: the row kernel
def test_coulomb_runs_equal_the_drivers(method, n, d):
    """The Coulomb force is the pair law with the charges as weights: the same
    kernels, the same bits, gravity beside it or not."""
    forces = [vm.Coulomb(softening=0.05), vm.NewtonianGravity(G=1.0, softening=0.01)]
    a, b = both(charged(n, d), forces, method=method, dt=0.01, t_end=0.505, record_every=5)
    assert_same_run(a, b)
    assert a.potential[0] != 0.0


def test_ias15_with_the_coulomb_force_equals_the_drivers():
    a, b = both(charged(3, 2), [vm.Coulomb(softening=0.05)], method="ias15", dt=0.01, t_end=1.0)
    assert_same_run(a, b)


def test_a_pair_law_on_its_numpy_backend_stays_on_the_driver():
    """(its own numpy sum rounds otherwise than the kernels: it is the driver's)"""
    for law in (vm.Coulomb(backend="numpy"), vm.NewtonianGravity(backend="numpy")):
        problem = Problem.build(charged(3, 2), [law], dt=0.01, t_end=1.0)
        assert not bodies.eligible(problem) and choose_engine(problem, "compiled") == "numpy"


@pytest.mark.parametrize("record", ["steps", "ends"])
def test_records_grow_and_ends_only(record, monkeypatch):
    monkeypatch.setattr(bodies, "RECORD_BYTES", 1)  # 16 rows, then four times as many
    grav = [vm.NewtonianGravity(G=1.0, softening=0.05)]
    a, b = both(cluster(3, 2), grav, dt=0.01, max_steps=700, record=record)
    assert_same_run(a, b)
    assert b.t.shape == ((701,) if record == "steps" else (2,))


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize(("n", "d"), [(1, 2), (7, 3), (60, 2)])  # 60: many contacts a step
def test_clamp_rule_equals_the_drivers(method, n, d):
    rng = np.random.default_rng(n)
    x, v = rng.uniform(0.2, 0.8, (n, d)), 6 * rng.normal(size=(n, d))
    s = vm.System.from_arrays(x, v, np.ones(n))
    box = vm.Box(np.zeros(d), np.ones(d), restitution=0.8, resolve="clamp")
    kw = {"method": method, "dt": 0.003, "t_end": 3.0, "record_every": 5, "boundary": box}
    a, b = both(s, [vm.UniformGravity(down(d))], **kw)
    assert_same_run(a, b)
    # one rule and one sum for the walls' work (boundaries.clamp_to_box and
    # reflection_work): the same bits on both
    np.testing.assert_array_equal(a.boundary_history, b.boundary_history)
    assert len(b.contacts) > 4 * n * d  # past the first contact log, which grew
    # each reflection's kinetic-energy change is the walls' work (a particle past two
    # walls in one step logs two contacts, the second's "after" is the final velocity)
    last = {(k.t, k.particle): k for k in b.contacts}
    dke = 0.5 * sum(
        float(np.sum(np.square(k.velocity_after)) - np.sum(np.square(k.velocity_before)))
        for k in last.values()
    )
    assert b.boundary_history[-1] == pytest.approx(dke, rel=1e-12, abs=1e-12)
    assert b.boundary_history[-1] < 0  # e = 0.8 takes energy


def test_clamp_without_forces_keeps_the_speed():
    s = vm.System.from_arrays([[0.5, 0.5]], [[3.0, 1.7]], [1.0])
    box = vm.Box([0.0, 0.0], [1.0, 1.0], restitution=1.0, resolve="clamp")
    a, b = both(s, [], dt=0.01, t_end=3.0, boundary=box)
    assert_same_run(a, b)
    np.testing.assert_allclose(np.abs(b.v[-1, 0]), [3.0, 1.7], rtol=1e-15)


def test_two_body_circular_orbit_closes():
    # equal masses 1 at distance 1 (G = 1): each circles the centre at v = sqrt(1/2)
    w = np.sqrt(0.5)
    s = vm.System.from_arrays([[-0.5, 0.0], [0.5, 0.0]], [[0.0, -w], [0.0, w]], [1.0, 1.0])
    period = 2 * np.pi * 0.5 / w
    grav = [vm.NewtonianGravity(G=1.0)]
    r = vm.simulate(s, grav, method="rk4", dt=period / 4000, t_end=period, engine="compiled")
    assert r.engine == "compiled"
    np.testing.assert_allclose(r.x[-1], s.x, atol=1e-9)
    e = r.kinetic + r.potential
    assert np.max(np.abs(e - e[0])) < 1e-12 * abs(e[0])
    np.testing.assert_allclose(r.work_history[:, 0], r.kinetic - r.kinetic[0], atol=1e-12)


def test_stopped_run_keeps_what_it_recorded(monkeypatch):
    monkeypatch.setattr(bodies, "WORK_PER_CALL", 1)  # 16 steps a call
    grav = [vm.NewtonianGravity(G=1.0, softening=0.05)]
    problem = Problem.build(cluster(2, 2), grav, dt=0.01, max_steps=1000, record_every=5)
    seen: list[float] = []
    res = bodies.run_bodies(problem, progress=seen.append, stop_requested=lambda: len(seen) >= 3)
    assert isinstance(res, vm.Result)
    assert res.status == "interrupted" and res.steps == 48
    assert res.message == "interrupted at t = 0.48 s after 48 steps"
    assert res.t[-1] == pytest.approx(0.48) and res.t[-2] == pytest.approx(0.45)
    assert seen == pytest.approx([0.016, 0.032, 0.048])
    full = vm.simulate(cluster(2, 2), grav, dt=0.01, max_steps=48, record_every=5, engine="numpy")
    np.testing.assert_array_equal(res.x, full.x)


def test_bodies_meeting_fail_as_on_the_driver():
    # Euler-Cromer, dt = 2: each body is pulled at 1/4 and lands on the centre
    s = vm.System.from_arrays([[-1.0], [1.0]], [[0.0], [0.0]], [1.0, 1.0])
    grav = [vm.NewtonianGravity(G=1.0)]
    with pytest.raises(vm.SimulationError, match="met at one point") as err:
        vm.simulate(s, grav, method="euler-cromer", dt=2.0, max_steps=5, engine="compiled")
    assert err.value.result.engine == "numpy"  # the driver found where


def test_the_bodies_limit_is_where_the_drivers_gravity_turns_parallel():
    from vecmech.compiled.gravity import PARALLEL_MIN_BODIES

    assert bodies.MAX_BODIES == PARALLEL_MIN_BODIES - 1


def test_engine_rule():
    grav = [vm.NewtonianGravity(G=1.0)]

    def engine(system=None, forces=grav, **kw):
        kw = {"dt": 0.01, "max_steps": 10, **kw}
        return choose_engine(Problem.build(system or cluster(3, 2), forces, **kw), "compiled")

    assert engine() == "compiled"
    assert engine(method="rk45") == "numpy"
    assert engine(events=[vm.Plane("floor", "y", -5.0, "down")]) == "numpy"
    assert engine(system=cluster(bodies.MAX_BODIES + 1, 2)) == "numpy"
    some = [vm.NewtonianGravity(G=1.0, particles=["p0", "p1"])]
    assert engine(forces=some) == "numpy"
    assert engine(forces=[*grav, vm.LinearDrag(0.1)]) == "numpy"
    exact = vm.Box([-9.0, -9.0], [9.0, 9.0])
    assert engine(boundary=exact) == "numpy"
    clamp = vm.Box([-9.0, -9.0], [9.0, 9.0], resolve="clamp")
    assert engine(boundary=clamp) == "compiled"
    # auto: short runs stay on the driver until the kernel is loaded in the process
    monkeypatch = pytest.MonkeyPatch()
    with monkeypatch.context() as mp:
        mp.setattr(bodies, "_loaded", False)
        short = Problem.build(cluster(3, 2), grav, dt=0.01, max_steps=10)
        long = Problem.build(cluster(3, 2), grav, dt=0.01, max_steps=bodies.MIN_STEPS)
        assert (choose_engine(short), choose_engine(long)) == ("numpy", "compiled")

"""The Lorentz force F = q (E + v x B) against its closed forms, on both executors."""

from __future__ import annotations

import math

import numpy as np
import pytest

import vecmech as vm
from vecmech.scenario import Scenario

M, Q, B, V = 1.5, 2.0, 0.5, 3.0
RADIUS = M * V / (abs(Q) * B)  # m v_perp / (|q| B) = 4.5 m
PERIOD = 2 * math.pi * M / (abs(Q) * B)  # 2 pi m / (|q| B)


def ion(n=1, velocity=(V, 0.0), charge=Q):
    s = vm.System(2)
    s.add_particles(np.zeros((n, 2)), np.tile(velocity, (n, 1)), M, charge=charge)
    return s


@pytest.mark.parametrize("engine", ["numpy", "compiled"])
def test_cyclotron_radius_and_period(engine):
    s = ion()
    steps = 4000
    r = vm.simulate(
        s, [vm.Lorentz(B=[B])], dt=PERIOD / steps, t_end=PERIOD, method="rk4", engine=engine
    )
    assert r.engine == engine
    # q > 0, B along +z, v along +x: the force q v x B points along -y, so the
    # centre of the circle is at (0, -R)
    dist = np.linalg.norm(r.x[:, 0] - [0.0, -RADIUS], axis=1)
    assert np.max(np.abs(dist - RADIUS)) < 1e-9 * RADIUS
    assert np.linalg.norm(r.x[-1, 0]) < 1e-9 * RADIUS  # back at the start after one period
    # a quarter period in: at (R, -R), moving along -y
    q = steps // 4
    np.testing.assert_allclose(r.x[q, 0], [RADIUS, -RADIUS], atol=1e-9)
    np.testing.assert_allclose(r.v[q, 0], [0.0, -V], atol=1e-9)


def test_a_negative_charge_turns_the_other_way():
    r = vm.simulate(ion(charge=-Q), [vm.Lorentz(B=[B])], dt=PERIOD / 400, t_end=PERIOD / 4)
    np.testing.assert_allclose(r.x[-1, 0], [RADIUS, RADIUS], rtol=1e-4)


def test_cyclotron_in_3d_keeps_the_parallel_velocity():
    Bv = np.array([0.0, 0.3, 0.4])  # |B| = 0.5
    bhat = Bv / np.linalg.norm(Bv)
    v0 = np.array([V, 0.0, 0.0]) + 1.2 * bhat  # perpendicular part V, parallel 1.2
    s = vm.System(3)
    s.add_particle("ion", M, [0.0, 0.0, 0.0], v0, charge=Q)
    r = vm.simulate(s, [vm.Lorentz(B=Bv)], dt=PERIOD / 2000, t_end=PERIOD, method="rk4")
    v = r.v[:, 0]
    np.testing.assert_allclose(v @ bhat, 1.2, rtol=1e-10)
    vperp = v - np.outer(v @ bhat, bhat)
    np.testing.assert_allclose(np.linalg.norm(vperp, axis=1), V, rtol=1e-10)
    # one period later the particle has moved along B only, by v_par * T
    np.testing.assert_allclose(r.x[-1, 0], 1.2 * PERIOD * bhat, atol=1e-8)


@pytest.mark.parametrize("engine", ["numpy", "compiled"])
def test_e_cross_b_drift(engine):
    E = np.array([0.0, 0.8])  # V/m; with B along z the drift E x B / B^2 is along +x
    drift = np.array([E[1] * B, -E[0] * B]) / B**2
    periods = 5
    steps = 1000 * periods
    r = vm.simulate(
        ion(velocity=(0.0, 0.0)),
        [vm.Lorentz(E=E, B=[B])],
        dt=PERIOD / 1000,
        t_end=periods * PERIOD,
        method="rk4",
        engine=engine,
    )
    assert r.steps == steps
    # a particle starting at rest moves on a cycloid: back at rest after each period,
    # displaced by the drift velocity times the time
    np.testing.assert_allclose(r.v[-1, 0], [0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(r.x[-1, 0], drift * periods * PERIOD, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(r.x[:, 0].mean(axis=0)[1], (r.x[:, 0, 1].max()) / 2, rtol=1e-3)


@pytest.mark.parametrize(
    ("method", "engine"),
    [(m, e) for m in ("euler", "rk4") for e in ("numpy", "compiled")] + [("rk45", "numpy")],
)
def test_the_magnetic_force_does_no_work(method, engine):
    n = 5
    s = vm.System(3)
    rng = np.random.default_rng(3)
    s.add_particles(rng.normal(size=(n, 3)), rng.normal(size=(n, 3)), M, charge=rng.normal(size=n))
    r = vm.simulate(
        s, [vm.Lorentz(B=[0.2, -0.1, 0.7])], dt=0.01, t_end=3.0, method=method, engine=engine
    )
    scale = float(r.kinetic.max())
    # each of these methods integrates the power F(v_s) . v_s at its own stage
    # velocities, and (v x B) . v is zero to rounding
    assert np.max(np.abs(r.work_history[:, 0])) < 1e-13 * scale
    if engine == "compiled":  # (the compiled executor also keeps each particle's work)
        assert np.max(np.abs(r.particle_work[:, 0])) < 1e-13 * scale


def test_the_splitting_methods_book_magnetic_work_of_order_dt():
    """Euler-Cromer's F0 . dx and Verlet's trapezoid do not keep v x B work-free: the
    ledger entry is the method's own error, shrinking with dt."""
    errs = []
    for dt in (0.02, 0.01):
        r = vm.simulate(ion(), [vm.Lorentz(B=[B])], dt=dt, t_end=PERIOD, method="euler-cromer")
        errs.append(np.max(np.abs(r.work_history[:, 0])))
    assert errs[0] > 1e-6
    assert 1.6 < errs[0] / errs[1] < 2.4  # first order


def test_compiled_equals_numpy_on_a_fan_with_gravity_and_drag():
    n = 300
    s = vm.System(2)
    ang = np.linspace(0.2, 1.3, n)
    s.add_particles(
        np.zeros((n, 2)), np.c_[20 * np.cos(ang), 20 * np.sin(ang)], 0.5,
        charge=np.linspace(-1, 1, n),
    )  # fmt: skip
    forces = [
        vm.UniformGravity([0, -9.81]),
        vm.Lorentz(E=[0.5, 0.0], B=[0.3]),
        vm.QuadraticDrag(0.01),
    ]
    ground = [vm.Plane("ground", freeze=True)]
    out = {}
    for engine in ("numpy", "compiled"):
        out[engine] = vm.simulate(
            s, forces, dt=0.01, t_end=4.0, method="verlet", events=ground, engine=engine
        )
    a, b = out["numpy"], out["compiled"]
    np.testing.assert_allclose(b.x, a.x, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(b.work_history, a.work_history, rtol=1e-11, atol=1e-11)
    assert len(b.events) == len(a.events) > 0


SCENARIO = """
[simulation]
dt = "{dt} s"
t_end = "{t_end} s"
method = "rk4"

[[particles]]
name = "ion"
mass = "1.5 kg"
charge = "2 C"
velocity = ["3 m/s", "0 m/s"]

[[forces]]
kind = "lorentz"
B = ["500 mT"]
"""


def test_a_scenario_with_charge_and_units():
    text = SCENARIO.format(dt=PERIOD / 1000, t_end=PERIOD / 2)
    r = Scenario.from_string(text).run()
    np.testing.assert_allclose(r.x[-1, 0], [0.0, -2 * RADIUS], atol=1e-8)


def test_an_uncharged_particle_feels_nothing():
    r = vm.simulate(ion(charge=0.0), [vm.Lorentz(E=[1.0, 1.0], B=[B])], dt=0.1, t_end=1.0)
    np.testing.assert_allclose(r.x[-1, 0], [V * 1.0, 0.0])


def test_lorentz_acts_only_on_the_particles_named():
    s = vm.System(2)
    s.add_particle("a", M, [0, 0], [V, 0], charge=Q)
    s.add_particle("b", M, [0, 0], [V, 0], charge=Q)
    r = vm.simulate(s, [vm.Lorentz(B=[B], particles=["b"])], dt=0.01, t_end=1.0, method="rk4")
    np.testing.assert_allclose(r.x[-1, 0], [V, 0.0])
    assert r.x[-1, 1, 1] < -0.1


@pytest.mark.parametrize(
    ("table", "field", "match"),
    [
        ("E = [1, 2, 3]", "forces[0].E", "must have 2 components"),
        ("B = [1, 2]", "forces[0].B", "must have 1 components"),
        ('B = ["1 m"]', "forces[0].B[0]", "wrong dimension"),
        ('E = ["2 V"]', "forces[0].E[0]", "wrong dimension"),
    ],
)
def test_scenario_errors_name_the_field(table, field, match):
    text = SCENARIO.format(dt=0.01, t_end=0.1).replace('B = ["500 mT"]', table)
    with pytest.raises(vm.ValidationError, match=match) as info:
        Scenario.from_string(text)
    assert info.value.field == field


def test_a_bad_charge_is_refused():
    text = SCENARIO.format(dt=0.01, t_end=0.1).replace('"2 C"', '"2 kg"')
    with pytest.raises(vm.ValidationError, match="wrong dimension") as info:
        Scenario.from_string(text)
    assert info.value.field == "particles[0].charge"
    s = vm.System(2)
    with pytest.raises(vm.ValidationError, match="finite"):
        s.add_particle("p", 1.0, charge=float("nan"))


def test_b_in_1d_is_refused():
    s = vm.System(1)
    s.add_particle("p", 1.0, charge=1.0)
    with pytest.raises(vm.ValidationError, match="no magnetic force"):
        vm.simulate(s, [vm.Lorentz(B=[1.0])], dt=0.1, t_end=1.0)

"""Forces: closed forms, conservation laws, compiled vs numpy paths, potentials."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import vecmech as vm
from helpers import one
from vecmech.compiled.gravity import gravity_forces
from vecmech.forces.gravity import gravity_numpy as _gravity_numpy

G = 9.81


def test_linear_drag_closed_form_with_wind():
    # m v' = -b (v - w) + m g: v = v_inf + (v0 - v_inf) exp(-b t / m), v_inf = w + m g / b
    m, b = 2.0, 0.8
    w = np.array([3.0, 0.0])
    g = np.array([0.0, -G])
    v0 = np.array([1.0, 10.0])
    s = vm.System(2)
    s.add_particle("p", m, [0.0, 0.0], v0)
    r = vm.simulate(
        s, [vm.UniformGravity(g), vm.LinearDrag(b, wind=w)], method="rk4", dt=0.01, t_end=3.0
    )
    v_inf = w + m * g / b
    tau = m / b
    t = r.t[:, None]
    v_exact = v_inf + (v0 - v_inf) * np.exp(-t / tau)
    x_exact = v_inf * t + (v0 - v_inf) * tau * (1 - np.exp(-t / tau))
    np.testing.assert_allclose(r.v[:, 0], v_exact, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(r.x[:, 0], x_exact, rtol=1e-9, atol=1e-9)
    # the drag's work is the energy lost: residual is rk4's own (tiny) error
    assert r.work["linear_drag"] < 0
    assert abs(r.work_residual) < 1e-6


def test_quadratic_drag_terminal_fall():
    m, c = 1.5, 0.3
    vt = math.sqrt(m * G / c)
    s = vm.System(1)
    s.add_particle("p", m, [100.0], [0.0])
    r = vm.simulate(
        s, [vm.UniformGravity([-G]), vm.QuadraticDrag(c)], method="rk4", dt=0.005, t_end=4.0
    )
    np.testing.assert_allclose(r.v[:, 0, 0], -vt * np.tanh(G * r.t / vt), rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(
        r.x[:, 0, 0], 100.0 - vt**2 / G * np.log(np.cosh(G * r.t / vt)), rtol=1e-9
    )


def test_damped_spring_closed_form(example):
    from vecmech.scenario import Scenario

    r = Scenario.from_file(example("damped-spring")).run()
    m, k, c = 1.0, 4.0, 0.4
    gamma = c / (2 * m)
    wd = math.sqrt(k / m - gamma**2)
    x = np.exp(-gamma * r.t) * (np.cos(wd * r.t) + gamma / wd * np.sin(wd * r.t))
    np.testing.assert_allclose(r.x[:, 0, 0], x, atol=1e-8)
    # the energy lost equals minus the work of the damped spring's dissipative part
    assert r.total_energy[-1] < 0.01 * r.total_energy[0]
    assert abs(r.work_residual) < 1e-6


def test_spring_between_particles_conserves_momentum_and_energy():
    s = vm.System(3)
    s.add_particle("a", 1.0, [0.0, 0.0, 0.0], [0.0, 1.0, 0.2])
    s.add_particle("b", 3.0, [1.5, 0.2, 0.0], [0.0, -0.5, 0.0])
    f = vm.Spring(10.0, ["a", "b"], rest_length=1.0)
    r = vm.simulate(s, [f], method="verlet", dt=1e-3, t_end=5.0)
    p = r.momentum()
    np.testing.assert_allclose(p, np.broadcast_to(p[0], p.shape), rtol=0, atol=1e-13)
    assert r.max_relative_drift < 1e-4
    assert f.potential(s.x, s.m) == pytest.approx(0.5 * 10.0 * (math.hypot(1.5, 0.2) - 1) ** 2)


def random_cluster(n, d, seed=1):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, d))
    v = 0.3 * rng.normal(size=(n, d))
    m = rng.uniform(0.5, 2.0, n)
    return vm.System.from_arrays(x, v, m)


@pytest.mark.parametrize("d", [1, 2, 3])
def test_compiled_and_numpy_gravity_agree(d):
    s = random_cluster(50, d)
    eps2 = 0.1**2
    fa, ra = gravity_forces(s.x, s.m, 1.0, eps2)
    fb, rb = _gravity_numpy(s.x, s.m, 1.0, eps2)
    scale = np.max(np.abs(fb))
    np.testing.assert_allclose(fa, fb, rtol=1e-12, atol=1e-12 * scale)
    assert ra is rb is False
    # and whole runs agree too
    runs = [
        vm.simulate(
            s, [vm.NewtonianGravity(1.0, 0.1, backend=bk)], method="rk4", dt=1e-3, max_steps=20
        )
        for bk in ("numba", "numpy")
    ]
    np.testing.assert_allclose(runs[0].x, runs[1].x, rtol=1e-12, atol=1e-12)


def test_gravity_conserves_momentum_and_angular_momentum():
    s = random_cluster(8, 3, seed=4)
    r = vm.simulate(
        s,
        [vm.NewtonianGravity(1.0, softening=0.05)],
        method="verlet",
        dt=1e-3,
        max_steps=2000,
        record_every=100,
    )
    p = r.momentum()
    L = r.angular_momentum()
    np.testing.assert_allclose(p, np.broadcast_to(p[0], p.shape), rtol=0, atol=1e-13)
    np.testing.assert_allclose(L, np.broadcast_to(L[0], L.shape), rtol=0, atol=1e-12)
    com = r.center_of_mass()
    np.testing.assert_allclose(com[-1], com[0] + p[0] / s.m.sum() * r.t[-1], atol=1e-11)


def test_gravity_potential_and_force_against_two_body_formula():
    s = vm.System(3)
    s.add_particle("a", 2.0, [0.0, 0.0, 0.0])
    s.add_particle("b", 3.0, [0.0, 4.0, 3.0])
    f = vm.NewtonianGravity(G=1.5)
    f.bind(s)
    F = f.force(0.0, s.x, s.v, s.m)
    np.testing.assert_allclose(F[0], 1.5 * 6 / 25 * np.array([0, 0.8, 0.6]), rtol=1e-15)
    np.testing.assert_array_equal(F[1], -F[0])
    assert f.potential(s.x, s.m) == pytest.approx(-1.5 * 6 / 5)


def test_coincident_bodies_without_softening_are_rejected():
    s = vm.System(2)
    s.add_particle("a", 1.0, [1.0, 1.0])
    s.add_particle("b", 1.0, [1.0, 1.0])
    with pytest.raises(vm.ValidationError, match=r"forces\[0\].softening.*'a' and 'b'"):
        vm.simulate(s, [vm.NewtonianGravity(1.0)], dt=0.1, t_end=1.0)
    # with softening they may share a point
    vm.simulate(s, [vm.NewtonianGravity(1.0, softening=0.1)], dt=0.1, t_end=1.0)


def test_bodies_meeting_without_softening_is_a_simulation_error():
    s = vm.System(1)
    s.add_particle("a", 1.0, [-1.0])
    s.add_particle("b", 1.0, [1.0])
    f = vm.NewtonianGravity(1.0)
    f.bind(s)
    with pytest.raises(vm.SimulationError, match=r"one point"):
        f.force(0.0, np.zeros((2, 1)), np.zeros((2, 1)), s.m)


@pytest.mark.parametrize("n", [5, 40, 300])  # pairwise, serial rows, parallel rows
@pytest.mark.parametrize("d", [1, 2, 3])
def test_every_gravity_kernel_reports_two_bodies_at_one_point(n, d):
    from vecmech.compiled import gravity as kernels

    assert 5 < kernels.ROWS_MIN_BODIES <= 40 < kernels.PARALLEL_MIN_BODIES <= 300
    s = random_cluster(n, d, seed=n)
    x = s.x.copy()
    f, met = gravity_forces(x, s.m, 1.0, 0.0)
    assert not met and np.all(np.isfinite(f))
    x[n - 1] = x[n // 2]
    f, met = gravity_forces(x, s.m, 1.0, 0.0)
    assert met
    # only that pair is left out of the sum: a third body feels the two as one body of
    # their summed mass, and each of the two feels all the others
    keep, k = np.arange(n) != n - 1, n // 2
    merged = s.m[keep].copy()
    merged[k] += s.m[n - 1]
    ref, _ = _gravity_numpy(x[keep], merged, 1.0, 0.0)
    others = np.arange(n - 1) != k
    np.testing.assert_allclose(f[:-1][others], ref[others], rtol=1e-11, atol=1e-12)
    ref, _ = _gravity_numpy(x[keep], s.m[keep], 1.0, 0.0)
    np.testing.assert_allclose(f[k], ref[k], rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(f[n - 1], ref[k] * s.m[n - 1] / s.m[k], rtol=1e-11, atol=1e-12)
    # softened, the same point is allowed and the forces stay finite
    f, met = gravity_forces(x, s.m, 1.0, 1e-4)
    assert not met and np.all(np.isfinite(f))


def test_non_finite_state_stops_the_run_and_keeps_what_came_before():
    def blows_up(t, x, v, m):
        return np.full_like(x, np.inf if t > 0.5 else 1.0)

    s = vm.System(2)
    s.add_particle("p", 1.0, [0.0, 0.0])
    with pytest.raises(vm.SimulationError, match=r"non-finite.*t = 0.6 s.*'p'") as info:
        vm.simulate(s, [vm.Custom(blows_up)], method="euler", dt=0.1, t_end=2.0)
    res = info.value.result
    assert res.status == "failed"
    assert np.all(np.isfinite(res.x)) and res.t[-1] == pytest.approx(0.6)


def test_force_on_named_particles_only():
    s = vm.System(2)
    s.add_particle("a", 1.0, [0, 0], [0, 0])
    s.add_particle("b", 1.0, [0, 0], [0, 0])
    r = vm.simulate(
        s, [vm.Constant([1.0, 0.0], particles=["b"])], method="verlet", dt=0.1, t_end=1.0
    )
    np.testing.assert_allclose(r.x[-1, 0], [0, 0])
    np.testing.assert_allclose(r.x[-1, 1], [0.5, 0], rtol=1e-12)


def test_custom_force_with_potential():
    def harmonic(t, x, v, m):
        return -4.0 * x

    def pot(x, m):
        return float(2.0 * np.sum(x * x))

    s = vm.System(2)
    s.add_particle("p", 1.0, [1.0, 0.0], [0.0, 2.0])
    f = vm.Custom(harmonic, potential=pot, velocity_dependent=False)
    r = vm.simulate(s, [f], method="rk4", dt=1e-3, t_end=math.pi)  # one period
    np.testing.assert_allclose(r.x[-1, 0], [1.0, 0.0], atol=1e-9)
    assert r.max_relative_drift < 1e-9
    assert r.work["harmonic"] == pytest.approx(pot(s.x, s.m) - pot(r.x[-1], s.m))
    bad = vm.Custom(lambda t, x, v, m: np.zeros(3))
    with pytest.raises(vm.SimulationError, match="shape"):
        vm.simulate(s, [bad], dt=0.1, t_end=1.0)


@pytest.mark.parametrize("d", [2, 3])
def test_parallel_row_kernel_agrees_with_pairwise_and_numpy(d):
    from vecmech.compiled.gravity import PARALLEL_MIN_BODIES, _gravity_pairs

    s = random_cluster(PARALLEL_MIN_BODIES + 10, d, seed=7)
    eps2 = 1e-3**2
    fa, _ = gravity_forces(s.x, s.m, 1.0, eps2)  # the parallel one at this size
    fb = np.empty_like(s.x)
    _gravity_pairs(s.x, s.m, 1.0, eps2, fb)
    fc, _ = _gravity_numpy(s.x, s.m, 1.0, eps2)
    scale = np.max(np.abs(fc))
    np.testing.assert_allclose(fa, fc, rtol=1e-12, atol=1e-13 * scale)
    np.testing.assert_allclose(fb, fc, rtol=1e-12, atol=1e-13 * scale)
    # momentum: reaction symmetry holds to rounding in the sum
    assert np.abs(fa.sum(axis=0)).max() < 1e-12 * scale * len(s.m)


def test_compiled_gravity_potential_agrees_with_numpy():
    s = random_cluster(60, 3, seed=9)
    a, b = (vm.NewtonianGravity(1.3, 0.01, backend=k) for k in ("auto", "numpy"))
    for f in (a, b):
        f.bind(s)
    assert a.potential(s.x, s.m) == pytest.approx(b.potential(s.x, s.m), rel=1e-13)


@pytest.mark.parametrize(
    "bad, field",
    [
        ({"x": (1, 0, np.nan), "v": (0, 1, np.inf)}, "p0.velocity"),
        ({"x": (0, 0, np.nan), "v": (0, 0, np.inf)}, "p0.position"),
        ({"m": (0, -1.0), "v": (1, 0, np.nan)}, "p0.mass"),
        ({"m": (2, 0.0)}, "p2.mass"),
    ],
)
def test_bulk_validation_reports_the_first_bad_particle(bad, field):
    x, v, m = np.zeros((4, 2)), np.zeros((4, 2)), np.ones(4)
    arrays = {"x": x, "v": v, "m": m}
    for key, (i, *rest) in bad.items():
        if key == "m":
            m[i] = rest[0]
        else:
            arrays[key][i, rest[0]] = rest[1]
    with pytest.raises(vm.ValidationError) as err:
        vm.System.from_arrays(x, v, m)
    assert err.value.field == field


@pytest.mark.parametrize("method", ["euler-cromer", "verlet", "rk4", "rk45"])
def test_a_per_particle_custom_force_advances_each_particle_alone_to_its_event(method):
    # a wind that grows with height, on every particle but one: declared per
    # particle, each freezing particle is re-stepped to its event by itself (the
    # force is called with that particle's row); the results are the same as with
    # the whole system re-stepped for each event
    calls: list[int] = []

    def wind(t, x, v, m):
        calls.append(len(x))
        out = np.zeros_like(x)
        out[:, 0] = 0.3 * x[:, 1] * m - 0.02 * v[:, 0]
        return out

    rng = np.random.default_rng(5)
    n = 30
    ang = rng.uniform(0.2, 1.4, n)
    v = 12.0 * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    s = vm.System.from_arrays(np.zeros((n, 2)), v, rng.uniform(0.5, 2.0, n))
    names = s.names[1:]
    ev = [vm.Plane("ground", "y", 0.0, "down", freeze=True)]
    out = {}
    for per in (False, True):
        forces = [vm.UniformGravity([0, -G]), vm.Custom(wind, particles=names, per_particle=per)]
        calls.clear()
        out[per] = vm.simulate(s, forces, method=method, dt=0.02, t_end=5.0, events=ev)
        if method != "euler-cromer":  # (euler-cromer's re-step evaluates no force)
            assert (1 in calls) == per
    a, b = out[False], out[True]
    assert len(a.events) == n
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.v, b.v)
    assert [(e.particle, e.t, e.position, e.velocity) for e in a.events] == [
        (e.particle, e.t, e.position, e.velocity) for e in b.events
    ]
    assert a.work == b.work
    assert a.nfev == b.nfev


def test_per_particle_must_be_a_bool_and_coupling_forces_have_no_rows():
    with pytest.raises(vm.ValidationError, match="per_particle"):
        vm.Custom(lambda t, x, v, m: x, per_particle="yes")  # type: ignore[arg-type]
    s = vm.System(2)
    s.add_particle("a", 1.0, [0, 0], [0, 0])
    s.add_particle("b", 1.0, [1, 0], [0, 0])
    spring = vm.Spring(1.0, between=["a", "b"])
    spring.bind(s)
    with pytest.raises(TypeError, match="couples particles"):
        spring.force_rows(0.0, s.x[:1], s.v[:1], s.m[:1], np.array([0]))


coords = st.floats(-5, 5, allow_nan=False)


def test_a_custom_potential_that_is_not_a_number_is_refused():
    nan = vm.Custom(lambda t, x, v, m: 0 * x, potential=lambda x, m: math.nan, name="u")
    with pytest.raises(vm.ValidationError, match="potential energy of 'u'"):
        vm.simulate(one(), [nan], dt=0.1, t_end=1)

    def later(x, m):
        return math.nan if x[0, 0] > 0.35 else 0.0

    with pytest.raises(vm.SimulationError, match="no longer finite") as err:
        vm.simulate(one(), [vm.Custom(lambda t, x, v, m: 0 * x, potential=later)], dt=0.1, t_end=1)
    assert err.value.result.status == "failed"


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(st.tuples(coords, coords, coords, st.floats(0.1, 10)), min_size=2, max_size=6),
    st.sampled_from(["verlet", "rk4", "euler-cromer"]),
)
def test_pairwise_forces_keep_total_momentum(bodies, method):
    x = np.array([b[:3] for b in bodies])
    m = np.array([b[3] for b in bodies])
    assume(np.linalg.norm(x[0] - x[1]) > 0.1)  # the spring needs a direction
    s = vm.System.from_arrays(x, np.zeros_like(x), m)
    forces = [
        vm.NewtonianGravity(1.0, softening=0.5),
        vm.Spring(2.0, [s.names[0], s.names[1]], rest_length=1.0, damping=0.1),
    ]
    r = vm.simulate(s, forces, method=method, dt=1e-3, max_steps=200, record_every=50)
    p = r.momentum()
    scale = float(np.sum(m)) * max(1.0, float(np.abs(r.v).max()))
    assert np.abs(p - p[0]).max() <= 1e-12 * scale


def test_a_uniform_fields_potential_history_is_each_states_potential_to_the_bit():
    rng = np.random.default_rng(7)
    X, m = rng.normal(size=(5, 1000, 3)) * 50.0, rng.uniform(0.5, 2.0, 1000)
    s = vm.System.from_arrays(X[0], np.zeros((1000, 3)), m)
    for f in (vm.UniformGravity([0.3, -9.81, 1.0]),
              vm.UniformGravity([0.0, -9.81, 0.0], particles=["p3", "p9", "p500"])):  # fmt: skip
        f.bind(s)
        each = [f.potential(X[r], m) for r in range(5)]
        np.testing.assert_array_equal(f.potential_history(X, m), each)
        with pytest.warns(DeprecationWarning, match="no longer reads mx"):
            np.testing.assert_array_equal(f.potential_history(X, m, np.zeros((5, 3))), each)

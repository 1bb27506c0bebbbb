"""Vector operations: the chapter's sections 1-4 and exercises."""

from __future__ import annotations

import numpy as np
import pytest

import vecmech as vm


def test_easy_1_net_force_and_acceleration():
    F = vm.net_force([[2.0, 3.0], [-1.0, 4.0], [0.0, -5.0]])
    np.testing.assert_array_equal(F, [1.0, 2.0])
    assert vm.magnitude(F) == pytest.approx(np.sqrt(5.0), rel=1e-15)
    np.testing.assert_allclose(vm.acceleration(F, 2.0), [0.5, 1.0], rtol=1e-15)


def test_easy_2_work_and_sign_of_z_part():
    F = np.array([5.0, 2.0, -1.0])
    d = np.array([3.0, 0.0, 4.0])
    assert vm.work(F, d) == 11.0
    z_part = vm.work(F * [0, 0, 1], d)
    assert z_part == -4.0  # the force does negative work along z


def test_medium_2_wrench_torque():
    tau = vm.torque([0.3, 0.0, 0.0], [0.0, 50.0, 0.0])
    np.testing.assert_allclose(tau, [0.0, 0.0, 15.0], rtol=1e-15)
    assert vm.magnitude(tau) == pytest.approx(15.0)
    # +z: counter-clockwise seen from +z (the bolt loosens with a right-hand thread)
    assert tau[2] > 0


def test_torque_2d_gives_z_component():
    assert vm.torque([0.3, 0.0], [0.0, 50.0]) == pytest.approx(15.0)
    assert vm.torque([0.0, 1.0], [1.0, 0.0]) == pytest.approx(-1.0)
    with pytest.raises(ValueError, match="2-D or 3-D"):
        vm.torque([1.0], [1.0])


def test_chapter_work_projection_panel():
    F = np.array([4.0, 2.0])
    d = np.array([3.0, 0.5])
    assert vm.work(F, d) == pytest.approx(13.0)
    theta = vm.angle(F, d, degrees=True)
    expected = np.degrees(np.arccos(13.0 / (np.hypot(4, 2) * np.hypot(3, 0.5))))
    assert theta == pytest.approx(expected, rel=1e-12)
    comp = vm.component(F, d)
    proj = vm.projection(F, d)
    assert comp == pytest.approx(13.0 / np.hypot(3, 0.5))
    np.testing.assert_allclose(vm.magnitude(proj), comp)
    assert vm.torque(proj, d) == pytest.approx(0.0, abs=1e-14)  # parallel to d
    assert vm.work(F - proj, d) == pytest.approx(0.0, abs=1e-13)  # the rest does no work


def test_work_path_independence_three_paths():
    F = np.array([3.0, 1.5])
    A, B, C = np.array([0.0, 0.0]), np.array([4.0, 2.0]), np.array([1.0, 3.0])
    rng = np.random.default_rng(42)
    waypoints = np.vstack([A, rng.uniform(0, 4, (8, 2)), B])
    for path in ([A, B], [A, C, B], waypoints):
        assert vm.path_work(F, path) == pytest.approx(15.0, abs=1e-12)
    assert f"{vm.path_work(F, waypoints):.4f}" == "15.0000"


def test_path_work_sampled_field_is_trapezoidal():
    # F(x) = (x, 0) along the x axis from 0 to 2: exact work 2 J, linear field
    path = np.column_stack([np.linspace(0, 2, 5), np.zeros(5)])
    field = np.column_stack([path[:, 0], np.zeros(5)])
    assert vm.path_work(field, path) == pytest.approx(2.0, rel=1e-14)
    with pytest.raises(ValueError, match="shape of `path`"):
        vm.path_work(field[:3], path)


def test_power_kinetic_energy_momentum_broadcast():
    F = np.ones((4, 3))
    v = np.arange(12.0).reshape(4, 3)
    np.testing.assert_allclose(vm.power(F, v), v.sum(axis=1))
    m = np.array([1.0, 2.0, 3.0, 4.0])
    np.testing.assert_allclose(vm.kinetic_energy(m, v), 0.5 * m * (v**2).sum(axis=1))
    np.testing.assert_allclose(vm.momentum(m, v), m[:, None] * v)


def test_angle_is_accurate_for_nearly_parallel_vectors():
    a = np.array([1.0, 0.0])
    b = np.array([1.0, 1e-9])
    assert vm.angle(a, b) == pytest.approx(1e-9, rel=1e-6)
    assert vm.angle([1.0, 0.0], [-1.0, 0.0]) == pytest.approx(np.pi)


@pytest.mark.parametrize(
    "fn",
    [
        vm.unit,
        lambda z: vm.angle(z, [1.0, 0.0]),
        lambda z: vm.component([1.0, 0.0], z),
        lambda z: vm.projection([1.0, 0.0], z),
    ],
)
def test_zero_vector_direction_is_a_value_error(fn):
    with pytest.raises(ValueError, match="zero vector"):
        fn(np.zeros(2))


def test_bad_inputs():
    with pytest.raises(ValueError, match="finite"):
        vm.work([np.nan, 1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="same number of components"):
        vm.work([1.0, 1.0], [1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="mass"):
        vm.acceleration([1.0, 1.0], 0.0)
    with pytest.raises(ValueError, match="scalar"):
        vm.magnitude(3.0)

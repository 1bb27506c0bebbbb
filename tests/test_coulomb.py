"""The Coulomb force: Rutherford scattering against its closed form, momentum,
like charges repelling, the potential, the tree for charges of one sign, the
scenario kind and the errors of bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

import vecmech as vm
from vecmech.scenario import Scenario

K, M_LIGHT, M_HEAVY = 1.0, 1.0, 1000.0


def _scatter(b_over_b0, distance=1e10):
    """A light charge (1 kg, 1 C) off a heavy one (1000 kg, 1 C) in their centre of
    mass frame at relative speed 1 m/s and impact parameter ``b_over_b0`` times
    ``b0 = k q Q / (μ v²)``, from and to ``distance`` times ``b0``."""
    mu = M_LIGHT * M_HEAVY / (M_LIGHT + M_HEAVY)
    b0 = K / mu
    r, u = np.array([-distance * b0, b_over_b0 * b0]), np.array([1.0, 0.0])
    share = M_HEAVY / (M_LIGHT + M_HEAVY)
    s = vm.System(2)
    s.add_particle("light", M_LIGHT, list(share * r), list(share * u), charge=1.0)
    s.add_particle("heavy", M_HEAVY, list((share - 1) * r), list((share - 1) * u), charge=1.0)
    result = vm.simulate(s, [vm.Coulomb(K)], method="ias15", dt=1.0, t_end=2 * distance * b0,
                         record="ends")  # fmt: skip
    return s, result


@pytest.mark.parametrize(("b_over_b0", "degrees"), [(1.0, 90.0), (2.0, 53.130102)])
def test_rutherford_scattering_turns_the_relative_velocity_by_2_atan_b0_over_b(b_over_b0, degrees):
    s, r = _scatter(b_over_b0)
    exact = math.degrees(2 * math.atan(1 / b_over_b0))
    assert exact == pytest.approx(degrees, abs=5e-7)
    rel = r.v[-1, 0] - r.v[-1, 1]
    turned = math.degrees(math.atan2(rel[1], rel[0]))
    assert turned == pytest.approx(exact, abs=1e-6)
    # each pair once, with opposite signs: the total momentum to rounding
    p0, p1 = s.m @ s.v, r.m @ r.v[-1]
    np.testing.assert_allclose(p1, p0, atol=1e-15)


def test_like_charges_repel_and_unlike_ones_attract_by_k_q1_q2_over_r_squared():
    k = 8.9875517923e9
    for q2, sign in ((2e-6, 1.0), (-2e-6, -1.0)):
        s = vm.System(2)
        s.add_particle("a", 1.0, [0.0, 0.0], [0.0, 0.0], charge=1e-6)
        s.add_particle("b", 1.0, [0.3, 0.0], [0.0, 0.0], charge=q2)
        force = vm.Coulomb()
        force.bind(s)
        F = force.force(0.0, s.x, s.v, s.m)
        size = k * 1e-6 * 2e-6 / 0.3**2  # 0.19972 N
        np.testing.assert_allclose(F, [[-sign * size, 0.0], [sign * size, 0.0]], rtol=1e-14)
        assert force.potential(s.x, s.m) == pytest.approx(k * 1e-6 * q2 / 0.3, rel=1e-14)


def test_two_charges_flung_apart_keep_their_energy_as_the_method_promises():
    s = vm.System(2)
    s.add_particle("a", 1.0, [-0.5, 0.0], [0.0, 0.2], charge=1.0)
    s.add_particle("b", 2.0, [0.5, 0.0], [0.0, -0.1], charge=1.0)
    r = vm.simulate(s, [vm.Coulomb(1.0)], method="forest-ruth", dt=1e-3, t_end=5.0)
    assert r.total_energy[0] == pytest.approx(0.5 * 0.04 + 0.5 * 2 * 0.01 + 1.0, rel=1e-15)
    assert abs(r.work_residual) < 1e-10 * r.energy_scale
    assert np.linalg.norm(r.x[-1, 1] - r.x[-1, 0]) > 4.0  # (they fly apart)


def test_the_tree_sums_charges_of_one_sign_and_refuses_mixed_ones():
    rng = np.random.default_rng(3)
    n = 400
    x = rng.normal(size=(n, 3))
    s = vm.System(3)
    s.add_particles(x, np.zeros((n, 3)), np.ones(n), charge=-np.full(n, 1e-3))
    direct, tree = vm.Coulomb(softening=0.01), vm.Coulomb(softening=0.01, method="tree")
    for f in (direct, tree):
        f.bind(s)
    Fd, Ft = (f.force(0.0, s.x, s.v, s.m) for f in (direct, tree))
    err = np.linalg.norm(Ft - Fd, axis=1) / np.linalg.norm(Fd, axis=1)
    assert np.sqrt(np.mean(err**2)) < 1e-3
    assert tree.potential(s.x, s.m) == pytest.approx(direct.potential(s.x, s.m), rel=1e-4)
    mixed = vm.System(3)
    mixed.add_particles(x, np.zeros((n, 3)), np.ones(n), charge=np.where(x[:, 0] > 0, 1.0, -1.0))
    with pytest.raises(vm.ValidationError, match="one sign") as info:
        vm.Coulomb(method="tree").bind(mixed, "forces[0]")
    assert info.value.field == "forces[0].method"


def test_the_scenario_kind_reads_the_constant_in_units_and_the_charges():
    text = """
[simulation]
dimensions = 2
method = "verlet"
dt = "1 ms"
t_end = "0.1 s"
[[particles]]
name = "a"
mass = "1 g"
charge = "1 uC"
position = [0.0, 0.0]
[[particles]]
name = "b"
mass = "1 g"
charge = "1 uC"
position = ["30 cm", 0.0]
[[forces]]
kind = "coulomb"
k_e = "8.9875517923e9 N m^2/C^2"
"""
    r = Scenario.from_string(text).run()
    # each starts pushed away at k q² / r² / m = 0.0999 N / 1 g
    a = 8.9875517923e9 * 1e-12 / 0.09 / 1e-3
    assert r.x[1, 1, 0] - 0.3 == pytest.approx(0.5 * a * 1e-6, rel=1e-3)
    assert r.x[1, 0, 0] == pytest.approx(-0.5 * a * 1e-6, rel=1e-3)
    default = Scenario.from_string(text.replace('k_e = "8.9875517923e9 N m^2/C^2"', "")).run()
    np.testing.assert_array_equal(default.x, r.x)


def test_charges_that_start_at_one_point_are_refused_naming_the_softening():
    s = vm.System(2)
    s.add_particle("a", 1.0, [0.0, 0.0], [0.0, 0.0], charge=1.0)
    s.add_particle("b", 1.0, [0.0, 0.0], [0.0, 0.0], charge=1.0)
    with pytest.raises(vm.ValidationError, match="the Coulomb force with zero softening") as info:
        vm.simulate(s, [vm.Coulomb()], dt=1e-3, t_end=0.1)
    assert info.value.field == "forces[0].softening"


def test_the_field_is_the_force_on_a_unit_charge_and_points_away_from_a_positive_one():
    s = vm.System(2)
    s.add_particle("a", 1.0, [0.0, 0.0], [0.0, 0.0], charge=2e-6)
    s.add_particle("b", 1.0, [1.0, 0.0], [0.0, 0.0], charge=-1e-6)
    law = vm.Coulomb(softening=0.0)
    vm.Problem.build(s, [law], dt=0.1, t_end=0.1)  # (binds the law to the charges)
    points = np.array([[0.0, 2.0], [0.5, 0.0], [1.0, 0.0]])
    E = law.field(s.x, s.m, points)
    k = 8.9875517923e9  # N m²/C² (CODATA 2018)

    def closed(p):  # k q (p - x) / |p - x|³, summed over both charges
        out = np.zeros(2)
        for x, q in (([0.0, 0.0], 2e-6), ([1.0, 0.0], -1e-6)):
            r = p - np.array(x)
            out += k * q * r / np.linalg.norm(r) ** 3
        return out

    assert E[0] == pytest.approx(closed(points[0]), rel=1e-14)
    assert E[1] == pytest.approx(closed(points[1]), rel=1e-14)
    assert E[1][0] > 0  # from a toward b: away from +, toward -
    assert np.all(np.isnan(E[2]))  # on b itself, unsoftened
    # the same law as the force: a 1 C test charge added feels q_test E
    s.add_particle("test", 1.0, list(points[0]), [0.0, 0.0], charge=1e-12)
    probe = vm.Coulomb(softening=0.0)
    vm.Problem.build(s, [probe], dt=0.1, t_end=0.1)
    F = probe.force(0.0, s.x, s.v, s.m)[2]
    assert F == pytest.approx(1e-12 * E[0], rel=1e-9)

"""Tree gravity (Barnes-Hut): its force error against the direct sum, and the
dynamics of self-gravitating spheres run with it."""

from __future__ import annotations

import numpy as np
import pytest

import vecmech as vm
from vecmech.clusters import (
    cold_sphere,
    free_fall_time,
    plummer,
    plummer_crossing_time,
)
from vecmech.compiled.gravity import gravity_forces, gravity_potential
from vecmech.compiled.tree import tree_forces, tree_potential
from vecmech.forces.gravity import TREE_MIN_BODIES
from vecmech.scenario import Scenario


def rms_error(F, ref):
    rel = np.linalg.norm(F - ref, axis=1) / np.linalg.norm(ref, axis=1)
    return float(np.sqrt(np.mean(rel**2)))


@pytest.fixture(scope="module")
def sphere():
    s = plummer(30_000, seed=1)
    ref, _ = gravity_forces(np.ascontiguousarray(s.x), s.m, 1.0, 0.0)
    return s, ref


@pytest.mark.parametrize(("order", "bound"), [(0, 1.5e-3), (2, 3e-4)])
def test_force_error_on_a_plummer_sphere(sphere, order, bound):
    # (measured: 7.5e-4 and 1.8e-4; pytreegrav 1.5.0 gives 9.8e-4 and 2.3e-4 here)
    s, ref = sphere
    F, met = tree_forces(s.x, s.m, 1.0, 0.0, 0.5, order)
    assert not met
    err = rms_error(F, ref)
    assert err <= bound
    assert err >= bound / 20  # an approximation, not the direct sum under another name


def test_the_error_shrinks_with_theta_and_the_tree_sums_every_body(sphere):
    s, ref = sphere
    errs = [rms_error(tree_forces(s.x, s.m, 1.0, 0.0, th, 2)[0], ref) for th in (0.7, 0.4, 0.1)]
    assert errs[0] > errs[1] > errs[2] and errs[2] < 1e-6
    # a small theta comes close to the direct sum in 2-D too (a quadtree in effect)
    flat = vm.System.from_arrays(s.x[:3000, :2], s.v[:3000, :2], s.m[:3000])
    F2, _ = tree_forces(flat.x, flat.m, 2.0, 1e-4, 0.05, 2)
    ref2, _ = gravity_forces(np.ascontiguousarray(flat.x), flat.m, 2.0, 1e-4)
    assert rms_error(F2, ref2) < 1e-6


def test_potential_agrees_with_the_direct_sum(sphere):
    s, _ = sphere
    x = np.ascontiguousarray(s.x[:8000])
    m = s.m[:8000]
    exact = gravity_potential(x, m, 1.0, 1e-4)
    for order, bound in ((0, 1e-3), (2, 2e-4)):
        approx = tree_potential(x, m, 1.0, 1e-4, 0.5, order)
        assert abs(approx / exact - 1) < bound


def test_plummer_sphere_stays_in_virial_equilibrium():
    n = 10_000
    s = plummer(n, seed=4)
    tc = plummer_crossing_time()
    grav = vm.NewtonianGravity(G=1.0, softening=0.05, method="tree", theta=0.6)
    r = vm.simulate(s, [grav], dt=tc / 40, t_end=10 * tc, record_every=40)
    ratio = 2 * r.kinetic / np.abs(r.potential)
    assert np.all(np.abs(ratio - 1) < 0.05), ratio
    e = r.kinetic + r.potential
    assert np.max(np.abs(e / e[0] - 1)) < 0.01


def test_cold_sphere_collapses_at_the_free_fall_time():
    s = cold_sphere(5000, seed=5)
    tff = free_fall_time()
    grav = vm.NewtonianGravity(G=1.0, softening=0.01, method="tree")
    r = vm.simulate(s, [grav], method="verlet", dt=tff / 400, t_end=1.3 * tff, record_every=4)
    # the collapse: the potential energy deepest (the bodies most concentrated)
    t_collapse = r.t[np.argmin(r.potential)]
    assert abs(t_collapse / tff - 1) < 0.05, (t_collapse, tff)


def test_tree_in_a_scenario_file():
    text = """
[simulation]
dimensions = 2
dt = 0.01
max_steps = 5

[[particles]]
name = "a"
mass = 1.0
position = [0.0, 0.0]

[[particles]]
name = "b"
mass = 1.0
position = [1.0, 0.0]

[[forces]]
kind = "newtonian_gravity"
G = 1.0
method = "tree"
theta = 0.3
order = 0
"""
    setup = Scenario.from_string(text).build()
    g = setup.forces[0]
    assert (g.method, g.theta, g.order) == ("tree", 0.3, 0)
    r = setup.run()
    assert r.engine == "numpy"  # (the tree is the driver's)
    direct = Scenario.from_string(text.replace('method = "tree"', 'method = "direct"')).run()
    np.testing.assert_allclose(r.x, direct.x, rtol=0, atol=1e-15)  # two bodies: exact
    for key, bad, word in (("method", '"fast"', "'direct'"), ("theta", "1.5", "(0, 1]")):
        wrong = text.replace(
            f"{key} = " + ('"tree"' if key == "method" else "0.3"), f"{key} = {bad}"
        )
        with pytest.raises(vm.ValidationError) as err:
            Scenario.from_string(wrong).build()
        assert err.value.field == f"forces[0].{key}" and word in str(err.value)
    with pytest.raises(vm.ValidationError, match="order"):
        Scenario.from_string(text.replace("order = 0", "order = 1")).build()


def test_auto_takes_the_tree_from_the_crossover():
    g = vm.NewtonianGravity(method="auto")
    assert not g.uses_tree(TREE_MIN_BODIES - 1) and g.uses_tree(TREE_MIN_BODIES)
    assert not vm.NewtonianGravity().uses_tree(10**6)  # direct unless asked


def test_coincident_bodies_without_softening_are_refused():
    s = vm.System.from_arrays([[0.0, 0.0], [1.0, 1.0], [0.0, 0.0]], np.zeros((3, 2)), np.ones(3))
    with pytest.raises(vm.ValidationError, match="'p0' and 'p2' start at the same point"):
        vm.simulate(s, [vm.NewtonianGravity(method="tree")], dt=0.1, max_steps=1)

"""The engine is a speed choice: every engine that accepts a problem gives the same
bits, and a particle's path does not depend on particles it does not touch."""

from __future__ import annotations

import numpy as np

import vecmech as vm


def _balls_in_a_big_box(n, seed=1):
    rng = np.random.default_rng(seed)
    x = np.column_stack([rng.uniform(-9.0, 9.0, n), rng.uniform(1.0, 19.0, n)])
    v = rng.normal(0.0, 5.0, (n, 2))
    return vm.System.from_arrays(x, v, rng.uniform(0.5, 2.0, n))


def _alone(s, i):
    return vm.System.from_arrays(s.x[i : i + 1], s.v[i : i + 1], s.m[i : i + 1], [s.names[i]])


def test_300_balls_in_a_box_give_the_same_bits_on_every_engine_and_alone():
    # e = 0.9 walls, gravity and drag, verlet: hundreds of contacts, each of which
    # once split every ball's step on the numpy driver
    s = _balls_in_a_big_box(300)

    def run(system, engine):
        forces = [
            vm.UniformGravity([0.0, -9.81], name="gravity"),
            vm.LinearDrag(0.05, wind=[0.3, 0.3]),
            vm.QuadraticDrag(0.01),
        ]
        box = vm.Box([-10.0, 0.0], [10.0, 20.0], restitution=0.9)
        kw = dict(method="verlet", dt=0.01, t_end=4.0, record_every=7)
        return vm.simulate(system, forces, boundary=box, engine=engine, **kw)

    fast, numpy = run(s, "auto"), run(s, "numpy")
    assert (fast.engine, numpy.engine) == ("compiled", "numpy")
    assert len(numpy.contacts) > 300
    np.testing.assert_array_equal(fast.t, numpy.t)
    np.testing.assert_array_equal(fast.x, numpy.x)
    np.testing.assert_array_equal(fast.v, numpy.v)
    assert list(fast.contacts) == list(numpy.contacts)
    for i in (17, 42):
        alone = run(_alone(s, i), "numpy")
        assert len(alone.contacts) >= 1
        np.testing.assert_array_equal(numpy.x[:, i], alone.x[:, 0])
        np.testing.assert_array_equal(numpy.v[:, i], alone.v[:, 0])
        assert [c for c in numpy.contacts if c.particle == s.names[i]] == list(alone.contacts)

"""The engine is a speed choice: every engine that accepts a problem gives the same
bits, and a particle's path does not depend on particles it does not touch."""

from __future__ import annotations

import numpy as np
import pytest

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
    np.testing.assert_array_equal(fast.kinetic, numpy.kinetic)
    np.testing.assert_array_equal(fast.potential, numpy.potential)
    # gravity's work is -ΔU, the same bits; the drags' and the walls' are sums over
    # 300 particles' steps, taken in another order (each particle's, then over them)
    np.testing.assert_array_equal(fast.work_history[:, 0], numpy.work_history[:, 0])
    np.testing.assert_allclose(fast.work_history, numpy.work_history, rtol=1e-13, atol=0)
    np.testing.assert_allclose(fast.boundary_history, numpy.boundary_history, rtol=1e-13)
    assert list(fast.contacts) == list(numpy.contacts)
    for i in (17, 42):
        alone = run(_alone(s, i), "numpy")
        assert len(alone.contacts) >= 1
        np.testing.assert_array_equal(numpy.x[:, i], alone.x[:, 0])
        np.testing.assert_array_equal(numpy.v[:, i], alone.v[:, 0])
        assert [c for c in numpy.contacts if c.particle == s.names[i]] == list(alone.contacts)


def _example_scenarios():
    from importlib.resources import files

    return sorted(p.name for p in files("vecmech").joinpath("scenarios").iterdir())


#: Larger examples take the numpy driver minutes (the 2,000-disk gas).
_NUMPY_MAX_PARTICLES = 500


def _compiled_executor(name):
    from vecmech.engine.executors import _compiled_executor
    from vecmech.scenario import load

    problem = load(_scenario_path(name)).build().problem
    if problem.system.n > _NUMPY_MAX_PARTICLES:
        return None
    return _compiled_executor(problem, "compiled")


def _scenario_path(name):
    from importlib.resources import files

    return str(files("vecmech").joinpath("scenarios", name))


def _cases():
    out = []
    for name in _example_scenarios():
        executor = _compiled_executor(name)
        if executor is None:
            continue
        marks = []
        if executor == "gas":
            marks = [pytest.mark.xfail(strict=True, reason=_GAS_ORDER)]
        out.append(pytest.param(name, marks=marks, id=f"{name}-{executor}"))
    return out


#: The compiled gas takes the contacts of one instant one at a time in (time,
#: particle) order, where the numpy driver sweeps them in pair order: a rack of
#: touching balls breaks differently (and its contact times differ in the last
#: bits anyway: see the test of its bound below).
_GAS_ORDER = "simultaneous contacts are taken in another order by the compiled gas"


@pytest.mark.parametrize("name", _cases())
def test_each_example_scenario_gives_the_same_bits_on_every_engine(name):
    from vecmech.engine import execute
    from vecmech.scenario import load

    numpy = execute(load(_scenario_path(name)).build().problem, engine="numpy")
    fast = execute(load(_scenario_path(name)).build().problem, engine="compiled")
    assert (numpy.engine, fast.engine) == ("numpy", "compiled")
    for key in ("t", "x", "v"):
        np.testing.assert_array_equal(getattr(fast, key), getattr(numpy, key), err_msg=key)
    assert (fast.status, fast.message, fast.steps) == (numpy.status, numpy.message, numpy.steps)
    assert list(fast.events) == list(numpy.events)
    assert list(fast.contacts) == list(numpy.contacts)
    assert list(fast.collisions) == list(numpy.collisions)
    for key in ("kinetic", "potential", "work_history", "boundary_history"):
        np.testing.assert_array_equal(getattr(fast, key), getattr(numpy, key), err_msg=key)


def _benchmark_problems():
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "benchmarks" / "scenarios"
    return sorted(p.name for p in root.glob("*.toml"))


def _shrunk(name, count=12, steps=400):
    """A benchmark scenario with at most ``count`` of each generated group and
    ``steps`` steps (the numpy driver takes minutes at full size)."""
    import tomllib
    from pathlib import Path

    from vecmech.scenario import Scenario

    def shrink(node):
        if isinstance(node, dict):
            return {k: (min(v, count) if k == "count" and isinstance(v, int) else shrink(v))
                    for k, v in node.items()}  # fmt: skip
        return [shrink(v) for v in node] if isinstance(node, list) else node

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "scenarios" / name
    data = shrink(tomllib.loads(path.read_text()))
    data["simulation"]["max_steps"] = min(data["simulation"].get("max_steps", steps), steps)
    return Scenario.from_dict(data, str(path)).build().problem


@pytest.mark.parametrize("name", [n for n in _benchmark_problems() if not n.startswith("gas")])
def test_each_benchmark_problem_shrunk_gives_the_same_bits_on_every_engine(name):
    from vecmech.engine import execute

    problem = _shrunk(name)
    numpy, fast = execute(problem, engine="numpy"), execute(_shrunk(name), engine="compiled")
    assert (numpy.engine, fast.engine) == ("numpy", "compiled")
    for key in ("t", "x", "v", "kinetic", "potential"):
        np.testing.assert_array_equal(getattr(fast, key), getattr(numpy, key), err_msg=key)
    # the work by -ΔU is the same bits; a quadrature's work and the walls' are sums
    # over many particles' steps in another order (each particle's first)
    exact = ~problem.quadrature
    np.testing.assert_array_equal(fast.work_history[:, exact], numpy.work_history[:, exact])
    np.testing.assert_allclose(fast.work_history, numpy.work_history, rtol=1e-13, atol=0)
    np.testing.assert_allclose(fast.boundary_history, numpy.boundary_history, rtol=1e-13)
    assert (fast.status, fast.message, fast.steps) == (numpy.status, numpy.message, numpy.steps)
    assert list(fast.events) == list(numpy.events)
    assert list(fast.contacts) == list(numpy.contacts)


def test_the_compiled_gas_agrees_with_the_driver_to_its_stated_bound():
    # the gas reckons each contact's time from the particle's own clock on its
    # line, the driver from the step's start on the step's cubic: the same
    # contacts in the same order, their times to 1e-13 s and the states to 1e-12
    # of the box's size and of the largest speed
    from vecmech.engine import execute

    numpy = execute(_shrunk("gas-10k.toml"), engine="numpy")
    fast = execute(_shrunk("gas-10k.toml"), engine="compiled")
    assert (numpy.engine, fast.engine) == ("numpy", "compiled")
    walls, pairs = list(numpy.contacts), list(numpy.collisions)
    assert len(walls) > 10 and len(pairs) > 10
    assert [(c.particle, c.wall) for c in fast.contacts] == [(c.particle, c.wall) for c in walls]
    assert [(c.first, c.second) for c in fast.collisions] == [(c.first, c.second) for c in pairs]
    times = [(a.t, b.t) for a, b in zip(fast.contacts, walls, strict=True)]
    times += [(a.t, b.t) for a, b in zip(fast.collisions, pairs, strict=True)]
    assert max(abs(a - b) for a, b in times) <= 1e-13
    np.testing.assert_array_equal(fast.t, numpy.t)
    np.testing.assert_allclose(fast.x, numpy.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.v, numpy.v, rtol=0, atol=1e-12 * np.abs(numpy.v).max())
    np.testing.assert_allclose(fast.kinetic, numpy.kinetic, rtol=1e-13)

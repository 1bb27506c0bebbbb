"""The compiled path for independent particles agrees with the general numpy driver."""

from __future__ import annotations

import numpy as np
import pytest

import vecmech as vm
from vecmech.engine import Problem, fan


def launches(n, d, seed=0):
    rng = np.random.default_rng(seed)
    v = np.zeros((n, d))
    ang = rng.uniform(0.1, 1.45, n)
    speed = rng.uniform(5, 25, n)
    if d == 1:
        v[:, 0] = speed
    else:
        v[:, 0] = speed * np.cos(ang)
        v[:, 1] = speed * np.sin(ang)
    if d == 3:
        v[:, 2] = rng.uniform(-2, 2, n)
    return vm.System.from_arrays(np.zeros((n, d)), v, rng.uniform(0.5, 2.0, n))


def fields(d, drag):
    up = d - 1 if d < 3 else 1
    g = np.zeros(d)
    g[up] = -9.81
    out = [vm.UniformGravity(g, name="gravity")]
    if drag:
        w = np.full(d, 0.3)
        out += [
            vm.Constant(np.full(d, 0.2), name="wind"),
            vm.LinearDrag(0.05, wind=w),
            vm.QuadraticDrag(0.01, wind=w),
        ]
    return out, "xyz"[up]


@pytest.mark.parametrize("d", [1, 2, 3])
@pytest.mark.parametrize("method", fan.METHODS)
@pytest.mark.parametrize("locate", ["exact", "step"])
@pytest.mark.parametrize("every", [5, 64])
def test_compiled_equals_numpy(d, method, locate, every):
    # fan.BLOCK steps per lane and pass (but for rk4 and forest-ruth), where lanes
    # stop inside a block at possible events, and at record steps (every=5; every=64:
    # at a block's end)
    s = launches(40, d)
    forces, axis = fields(d, drag=(method != "euler"))
    ev = [vm.Plane("ground", axis, 0.0, "down", freeze=True, locate=locate)]
    kw = dict(method=method, dt=0.02, max_steps=3000, events=ev, record_every=every)
    a = vm.simulate(s, forces, engine="compiled", **kw)
    b = vm.simulate(s, forces, engine="numpy", **kw)
    problem = Problem.build(
        s, forces, method=method, dt=0.02, max_steps=3000, events=ev, record_every=every
    )
    assert fan.eligible(problem)
    one = method in ("rk4", "forest-ruth")
    assert fan.kernel_variant(problem)[-1] == (1 if one else fan.BLOCK)
    assert a.x.shape == b.x.shape and a.steps == b.steps and a.message == b.message
    # one scheme, two executors: the same positions and velocities, to the bit
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.v, b.v)
    np.testing.assert_allclose([e.t for e in a.events], [e.t for e in b.events], rtol=1e-12)
    assert [e.particle for e in a.events] == [e.particle for e in b.events]
    for attr in ("position", "velocity"):
        np.testing.assert_allclose(
            [getattr(e, attr) for e in a.events],
            [getattr(e, attr) for e in b.events],
            rtol=1e-12,
            atol=1e-12,
        )
    for k, w in b.work.items():
        assert a.work[k] == pytest.approx(w, rel=1e-12, abs=1e-9)
    assert a.work_residual == pytest.approx(b.work_residual, rel=1e-9, abs=1e-8)


@pytest.mark.parametrize("d", [2, 3])
def test_compiled_equals_numpy_with_gravity_on_some_particles(d):
    # two fields, one on named particles only: the kernel takes the gravity force
    # per particle (one field on every particle is scaled by each mass in the kernel)
    s = launches(40, d, seed=3)
    forces, axis = fields(d, drag=True)
    g = forces[0].g
    some = vm.UniformGravity(0.5 * g, name="extra", particles=[f"p{i}" for i in range(0, 40, 3)])
    forces = [some, *forces]
    ev = [vm.Plane("ground", axis, 0.0, "down", freeze=True)]
    kw = dict(method="verlet", dt=0.02, max_steps=3000, events=ev, record_every=64)
    problem = Problem.build(
        s, forces, method="verlet", dt=0.02, max_steps=3000, events=ev, record_every=64
    )
    assert fan.eligible(problem)
    a = vm.simulate(s, forces, engine="compiled", **kw)
    b = vm.simulate(s, forces, engine="numpy", **kw)
    assert a.steps == b.steps
    np.testing.assert_allclose(a.x, b.x, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(a.v, b.v, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose([e.t for e in a.events], [e.t for e in b.events], rtol=1e-12)
    np.testing.assert_allclose(
        [e.position for e in a.events], [e.position for e in b.events], rtol=1e-12, atol=1e-12
    )
    for k, w in b.work.items():
        assert a.work[k] == pytest.approx(w, rel=1e-12, abs=1e-9)
    # each particle's work, summed, is the ledger's
    for j, name in enumerate(a.work_names):
        assert a.particle_work[:, j].sum() == pytest.approx(b.work[name], rel=1e-9, abs=1e-9)


def test_compiled_equals_numpy_with_an_event_on_some_particles():
    s = launches(40, 2, seed=4)
    forces, axis = fields(2, drag=True)
    watched = [f"p{i}" for i in range(1, 40, 2)]
    ev = [vm.Plane("ground", axis, 0.0, "down", freeze=True, particles=watched)]
    kw = dict(method="verlet", dt=0.02, max_steps=400, events=ev, record_every=64)
    a = vm.simulate(s, forces, engine="compiled", **kw)
    b = vm.simulate(s, forces, engine="numpy", **kw)
    assert sorted(e.particle for e in a.events) == sorted(watched)
    assert [e.particle for e in a.events] == [e.particle for e in b.events]
    np.testing.assert_allclose([e.t for e in a.events], [e.t for e in b.events], rtol=1e-12)
    np.testing.assert_allclose(a.x, b.x, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(a.v, b.v, rtol=1e-12, atol=1e-12)
    assert (a.x[-1, 0::2, 1] < 0.0).all()  # the others fall through the plane


def test_exact_landing_times_unchanged_on_the_compiled_path():
    n = 50
    ang = np.radians(np.linspace(10, 80, n))
    v = 15.0 * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    s = vm.System.from_arrays(np.zeros((n, 2)), v, np.ones(n))
    r = vm.simulate(
        s,
        [vm.UniformGravity([0, -9.81])],
        method="verlet",
        dt=0.02,
        max_steps=10_000,
        record="ends",
        events=[vm.Plane("ground", "y", 0.0, "down", freeze=True)],
    )
    T = 2 * v[:, 1] / 9.81
    got = np.empty(n)
    for e in r.events:
        got[int(e.particle[1:])] = e.t
    np.testing.assert_allclose(got, T, rtol=1e-12)
    np.testing.assert_allclose(r.x[-1, :, 0], v[:, 0] * T, rtol=1e-12)
    assert r.x.shape[0] == 2  # record="ends": no trajectory kept


def test_parallel_run_equals_serial_run():
    s = launches(3000, 2, seed=3)
    forces, axis = fields(2, drag=True)
    ev = [vm.Plane("ground", axis, 0.0, "down", freeze=True)]
    out = []
    for par in (False, True):
        problem = Problem.build(
            s, forces, method="rk4", dt=0.01, max_steps=5000, events=ev, record="ends"
        )
        out.append(fan.run_fan(problem, parallel=par))
    np.testing.assert_array_equal(out[0].x, out[1].x)
    np.testing.assert_array_equal(out[0].v, out[1].v)
    assert [e.t for e in out[0].events] == [e.t for e in out[1].events]


def test_not_eligible_falls_back_to_the_general_driver():
    s = launches(3, 2)
    problem = Problem.build(s, [vm.NewtonianGravity(1.0, 0.1)], method="verlet", dt=0.01, t_end=1.0)
    assert not fan.eligible(problem)
    problem = Problem.build(s, [vm.UniformGravity([0, -9.81])], method="rk45", dt=0.01, t_end=1.0)
    assert not fan.eligible(problem)


def test_non_finite_state_on_the_compiled_path_is_reported_by_the_general_driver():
    # finite at the start; the first step's drag takes the kinetic energy past float64
    s = vm.System.from_arrays(np.zeros((300, 2)), np.full((300, 2), 1e150), np.ones(300))
    with pytest.raises(vm.SimulationError, match=r"no longer finite.*step 1.*'p0'"):
        vm.simulate(
            s, [vm.QuadraticDrag(1.0)], method="euler", dt=0.1, max_steps=5, engine="compiled"
        )


@pytest.mark.parametrize("method, y0", [("euler-cromer", 0.01), ("rk4", 0.01), ("rk4", 0.048)])
def test_dip_below_the_plane_inside_one_step_is_found_on_the_compiled_path(method, y0):
    # Moving down at 10 m/s 1 cm above the ground under a strong upward force: the
    # step ends above the ground, but its interpolant dips below it inside the step.
    # With rk4 (exact here) from 4.8 cm the step is symmetric, v goes from -10 to
    # +10 m/s and the dip is y0 - h v / 4 = -2 mm: the bound on the interpolant
    # must hold with its sharp constant (4/27 per tangent term; 0.1 misses it).
    n = 20
    x = np.zeros((n, 2))
    x[:, 1] = y0
    v = np.zeros((n, 2))
    v[:, 0] = np.linspace(1.0, 2.0, n)
    v[:, 1] = -10.0
    s = vm.System.from_arrays(x, v, np.ones(n))
    forces = [vm.Constant([0.0, 1000.0], name="push")]
    ev = [vm.Plane("ground", "y", 0.0, "down", freeze=True)]
    kw = dict(method=method, dt=0.02, max_steps=5, events=ev, record="ends")
    a = vm.simulate(s, forces, engine="compiled", **kw)
    b = vm.simulate(s, forces, engine="numpy", **kw)
    one = vm.simulate(s, forces, method=method, dt=0.02, max_steps=1, engine="numpy")
    assert (one.x[-1, :, 1] > 0.0).all()  # no step end is below the ground
    assert len(b.events) == n and all(e.t < 0.02 for e in b.events)
    assert len(a.events) == n
    np.testing.assert_allclose([e.t for e in a.events], [e.t for e in b.events], rtol=1e-12)
    np.testing.assert_allclose(a.x[-1], b.x[-1], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("parallel", [False, True])
def test_record_buffers_that_run_out_are_grown_and_the_run_repeated(monkeypatch, parallel):
    s = launches(200, 2, seed=5)
    s.x[:3, 1], s.v[:3, 1] = 0.01, -1.0  # these land in the first step, before any record
    forces, axis = fields(2, drag=True)
    ev = [vm.Plane("ground", axis, 0.0, "down", freeze=True)]
    kw = dict(method="rk4", dt=0.01, max_steps=5000, events=ev, record_every=3)
    b = vm.simulate(s, forces, engine="numpy", **kw)
    calls = []
    launch = fan._launch
    # (argument 18 of the kernel: rec_x)
    monkeypatch.setattr(fan, "_launch", lambda *a: calls.append(a[3][18].shape) or launch(*a))
    monkeypatch.setattr(fan, "RECORD_BYTES", 0)
    monkeypatch.setattr(fan, "RECORD_ROWS_MIN", 4)
    problem = Problem.build(
        s, forces, method="rk4", dt=0.01, max_steps=5000, events=ev, record_every=3
    )
    a = fan.run_fan(problem, parallel=parallel)
    # 4 rows, then 16, 64, 256: the longest flight takes 448 steps, 151 rows of 3 steps
    assert [c[0] for c in calls] == [4, 16, 64, 256]
    assert a.x.shape == b.x.shape == (b.t.size, 200, 2) and a.steps == b.steps
    np.testing.assert_array_equal(a.t, b.t)
    np.testing.assert_allclose(a.x, b.x, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(a.v, b.v, rtol=1e-12, atol=1e-12)
    for k, w in b.work.items():
        assert a.work[k] == pytest.approx(w, rel=1e-12, abs=1e-9)
    np.testing.assert_allclose(a.work_history, b.work_history, rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(a.kinetic, b.kinetic, rtol=1e-12)


def test_compiled_events_are_put_in_time_order_when_first_read():
    s = launches(300, 2, seed=8)
    forces, axis = fields(2, drag=False)
    ev = [vm.Plane("ground", axis, 0.0, "down", freeze=True)]
    r = vm.simulate(s, forces, method="verlet", dt=0.02, max_steps=3000, events=ev, record="ends")
    tab = r.events
    assert callable(tab._cols) and len(tab) == 300  # counted, not yet sorted
    assert np.all(np.diff(tab.t) >= 0) and not callable(tab._cols)
    i = np.array([int(p[1:]) for p in tab.particles])
    assert sorted(i) == list(range(300))
    # each row is that particle's own landing: at the ground, moving down, when the
    # particle's step count says it stopped
    np.testing.assert_array_equal(tab.x[:, 1], 0.0)
    assert np.all(tab.v[:, 1] < 0) and np.all(tab.direction == -1)
    np.testing.assert_allclose(tab.x[:, 0], r.x[-1, i, 0], rtol=0, atol=0)
    assert np.all(np.ceil(tab.t / 0.02 - 1e-9) == r.particle_steps[i])


@pytest.mark.parametrize(
    ("method", "per_step"), [("euler-cromer", 1), ("verlet", 1), ("forest-ruth", 3), ("rk4", 4)]
)
def test_compiled_nfev_is_the_most_force_evaluations_of_one_particle(method, per_step):
    assert vm.get_integrator(method).evaluations(False) == per_step
    s = launches(200, 2, seed=5)
    forces, axis = fields(2, drag=False)
    ev = [vm.Plane("ground", axis, 0.0, "down", freeze=True)]
    for parallel in (False, True):
        problem = Problem.build(
            s, forces, method=method, dt=0.02, max_steps=3000, events=ev, record="ends"
        )
        r = fan.run_fan(problem, parallel=parallel)
        assert len(r.events) == 200  # every particle lands: one re-step to its event each
        # the initial evaluation, per_step per step, and per_step for the re-step
        assert r.nfev == 1 + per_step * int(r.particle_steps.max()) + per_step


@pytest.mark.parametrize("engine", ["numpy", "compiled"])
@pytest.mark.parametrize("record", ["steps", "ends"])
def test_a_run_neither_changes_nor_shares_the_callers_state(engine, record):
    # a run reads the caller's x and v without copying them first (the driver takes
    # its own copies when it starts); the result must own all of its arrays
    s = launches(40, 2, seed=7)
    x0, v0, m0 = s.x.copy(), s.v.copy(), s.m.copy()
    forces, axis = fields(2, drag=True)
    ev = [vm.Plane("ground", axis, 0.0, "down", freeze=True)]
    kw = dict(method="verlet", dt=0.02, max_steps=3000, events=ev, record_every=64)
    r = vm.simulate(s, forces, record=record, engine=engine, **kw)
    np.testing.assert_array_equal(s.x, x0)
    np.testing.assert_array_equal(s.v, v0)
    np.testing.assert_array_equal(s.m, m0)
    for a in (r.x, r.v, r.m):
        for b in (s.x, s.v, s.m):
            assert not np.shares_memory(a, b)
    s.x[:], s.v[:], s.m[:] = 99.0, 99.0, 99.0  # later changes to the system stay out
    np.testing.assert_array_equal(r.x[0], x0)
    np.testing.assert_array_equal(r.v[0], v0)
    np.testing.assert_array_equal(r.m, m0)


def test_a_kernel_cache_built_from_other_definitions_is_dropped(tmp_path, monkeypatch):
    """numba checks a cached kernel against its own file only: the lanes' cached
    functions, which inline the field laws and the methods' schemes, are dropped
    from the disk cache when one of those changes."""
    from types import SimpleNamespace

    from vecmech.integrators import ForestRuth, SplittingCoefficients
    from vecmech.kernels.cache import definitions_stamp, drop_stale_cache

    def fake(name):
        return SimpleNamespace(
            _cache=SimpleNamespace(_cache_path=str(tmp_path)),
            py_func=SimpleNamespace(__module__="vecmech.kernels.lanes"),
            __name__=name,
        )

    lanes = ("lanes._serial-9.py311.nbi", "lanes._serial-9.py311.1.nbc", "lanes._chunk-3.py311.nbi")

    def cached():
        for f in lanes:
            (tmp_path / f).write_bytes(b"x")

    other = tmp_path / "gravity._pair-3.py311.nbi"
    other.write_bytes(b"x")
    cached()
    drop_stale_cache(fake("_serial"))  # no stamp yet: built from unknown definitions
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "gravity._pair-3.py311.nbi",
        "lanes.stamp",
    ]
    assert (tmp_path / "lanes.stamp").read_text() == definitions_stamp()
    cached()
    drop_stale_cache(fake("_serial"))  # the same definitions: kept
    assert all((tmp_path / f).exists() for f in lanes)
    (tmp_path / "lanes.stamp").write_text("an older law")
    drop_stale_cache(fake("_serial"))
    assert not any((tmp_path / f).exists() for f in lanes)
    assert other.exists()
    # a method's scheme is part of the stamp
    stamp = definitions_stamp()
    monkeypatch.setattr(ForestRuth, "coefficients", SplittingCoefficients((0.5, 0.5), (1.0,)))
    assert definitions_stamp() != stamp


@pytest.mark.parametrize("locate", ["exact", "step"])
def test_compiled_equals_numpy_on_an_oblique_plane(locate):
    """A plane of any normal: the lanes take its level and its event position
    with the numpy driver's arithmetic."""
    s = launches(60, 3, seed=2)
    forces, _ = fields(3, drag=True)
    slope = vm.Plane(
        "slope", normal=[-0.3, 1.0, 0.2], value=-0.5, freeze=True, direction="down", locate=locate
    )
    kw = dict(method="verlet", dt=0.02, max_steps=3000, events=[slope], record_every=64)
    a = vm.simulate(s, forces, engine="compiled", **kw)
    b = vm.simulate(s, forces, engine="numpy", **kw)
    assert a.engine == "compiled" and b.engine == "numpy"
    assert len(b.events) == 60
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.v, b.v)
    ta = sorted((e.particle, e.t, e.position) for e in a.events)
    tb = sorted((e.particle, e.t, e.position) for e in b.events)
    assert ta == tb

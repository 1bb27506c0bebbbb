"""The compiled gas: spheres in free flight in a box, event by event (``engine/gas.py``).

It runs the driver's definitions (the first touch, the impulse, the wall rule), so
closed forms hold to the same bits or rounding, and a gas keeps its energy, never
overlaps, relaxes to Maxwell's speeds and has the hard-disk equation of state.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

import vecmech as vm
from vecmech import spheres
from vecmech.collisions import close_pairs
from vecmech.engine import Problem, choose_engine

BOX = vm.Box([0, 0], [1, 1])


@pytest.mark.parametrize("dt", [0.01, 0.3])
@pytest.mark.parametrize("e", [0.0, 0.5, 1.0])
def test_head_on_closed_form_compiled(dt: float, e: float) -> None:
    s = vm.System(1)
    s.add_particle("a", 1.0, [0.0], [5.0], radius=0.1)
    s.add_particle("b", 3.0, [2.03], [-5.0], radius=0.1)
    r = vm.simulate(
        s, [], dt=dt, t_end=0.6, boundary=vm.Box([-20], [20]), collisions=vm.Collisions(e),
        engine="compiled",
    )  # fmt: skip
    assert r.engine == "compiled"
    p = 5.0 - 15.0
    want = [(p - 3 * e * 10) / 4, (p + e * 10) / 4]
    np.testing.assert_allclose(r.v[-1, :, 0], want, rtol=0, atol=1e-12)
    assert len(r.collisions) == 1 and abs(r.collisions[0].t - 0.183) <= 1e-12
    assert abs(r.work_residual) <= 1e-12


def test_cradle_compiled_is_exact() -> None:
    big = vm.Box([-5, -5], [5, 5])
    r = vm.simulate(
        spheres.cradle(), [], dt=0.01, t_end=1.5, boundary=big, collisions=vm.Collisions(1.0),
        engine="compiled",
    )  # fmt: skip
    assert r.engine == "compiled"
    assert r.v[-1, :, 0].tolist() == [0, 0, 0, 0, 1.0]
    assert len(r.collisions) == 4


def test_the_two_executors_find_the_same_first_contacts() -> None:
    g = spheres.disk_gas(150, 0.25, seed=4)
    kw = {"dt": 0.01, "t_end": 0.2, "boundary": BOX, "collisions": vm.Collisions(1.0)}
    a = vm.simulate(g, [], engine="numpy", **kw)  # type: ignore[arg-type]
    b = vm.simulate(g, [], engine="compiled", **kw)  # type: ignore[arg-type]
    assert b.engine == "compiled" and a.engine == "numpy"
    k = 30
    assert len(a.collisions) > k and len(b.collisions) > k
    for ca, cb in zip(a.collisions[:k], b.collisions[:k], strict=True):
        assert (ca.first, ca.second) == (cb.first, cb.second)
        assert abs(ca.t - cb.t) <= 1e-9 and abs(ca.impulse - cb.impulse) <= 1e-9
    np.testing.assert_allclose(a.x[1], b.x[1], atol=1e-9)  # after the first step


def test_the_step_does_not_change_the_gas() -> None:
    """The calendar runs on across the fixed steps: within one kernel call (fewer
    than 64 steps) the step's length changes no contact, to the bit."""
    g = spheres.disk_gas(500, 0.3, seed=11)
    runs = [
        vm.simulate(g, [], dt=dt, t_end=0.03, boundary=BOX, collisions=vm.Collisions(1.0),
                    record="ends")
        for dt in (0.03, 0.001, 0.0005)
    ]  # fmt: skip
    assert all(r.engine == "compiled" for r in runs) and [r.steps for r in runs] == [1, 30, 60]
    first = runs[0].collisions
    assert len(first) > 100
    for r in runs[1:]:
        assert np.array_equal(np.asarray(r.collisions.t), np.asarray(first.t))  # type: ignore[attr-defined]
        assert np.array_equal(np.asarray(r.collisions.impulse), np.asarray(first.impulse))  # type: ignore[attr-defined]
        assert np.array_equal(r.x[-1], runs[0].x[-1]) and np.array_equal(r.v[-1], runs[0].v[-1])


def test_spheres_in_a_cube_compiled_as_by_the_driver() -> None:
    """3-D: 125 spheres in a cube find the driver's first contacts and keep the
    energy and the momentum of a free cloud."""
    side = (np.arange(5) + 0.5) / 5
    x = np.stack(np.meshgrid(side, side, side), axis=-1).reshape(-1, 3)
    v = np.random.default_rng(2).normal(size=x.shape)
    v -= v.mean(axis=0)
    cloud = vm.System.from_arrays(x, v, np.ones(len(x)), radius=np.full(len(x), 0.06))
    kw = {"dt": 0.01, "t_end": 0.15, "boundary": vm.Box([0, 0, 0], [1, 1, 1]),
          "collisions": vm.Collisions(1.0)}  # fmt: skip
    a = vm.simulate(cloud, [], engine="numpy", **kw)  # type: ignore[arg-type]
    b = vm.simulate(cloud, [], engine="compiled", **kw)  # type: ignore[arg-type]
    assert b.engine == "compiled" and a.engine == "numpy"
    k = 20
    assert len(a.collisions) > k and len(b.collisions) > k and len(b.contacts) >= 5
    for ca, cb in zip(a.collisions[:k], b.collisions[:k], strict=True):
        assert (ca.first, ca.second) == (cb.first, cb.second)
        assert abs(ca.t - cb.t) <= 1e-9 and abs(ca.impulse - cb.impulse) <= 1e-9
    for wa, wb in zip(a.contacts[:5], b.contacts[:5], strict=True):
        assert (wa.particle, wa.wall) == (wb.particle, wb.wall) and abs(wa.t - wb.t) <= 1e-9
    assert ((b.x >= 0) & (b.x <= 1)).all()
    assert abs(b.kinetic[-1] / b.kinetic[0] - 1) <= 1e-13


def test_a_thousand_disks_over_1e5_contacts() -> None:
    """The issue's target: 1,000 elastic disks, 1e5 contacts, energy to 1e-12
    relative, no pair ever overlapping by more than 1e-9 of a radius at any
    recorded time (and every disk in the box)."""
    g = spheres.disk_gas(1000, 0.3, seed=7)
    r = vm.simulate(g, [], dt=0.01, t_end=3.0, boundary=BOX, collisions=vm.Collisions(1.0),
                    record_every=10)  # fmt: skip
    assert r.engine == "compiled"
    assert len(r.collisions) >= 100_000
    assert abs(r.kinetic[-1] - r.kinetic[0]) <= 1e-12 * r.kinetic[0]
    assert r.max_relative_energy_error <= 1e-12
    radius = float(g.r[0])
    rows = np.arange(g.n)
    for k in range(r.t.size):
        _, _, dist = close_pairs(r.x[k], g.r, rows, 0.0)
        assert dist.size == 0 or (2 * radius - dist).max() <= 1e-9 * radius
    assert ((r.x >= 0) & (r.x <= 1)).all()
    t = np.asarray(r.collisions.t)  # type: ignore[attr-defined]
    assert np.all(np.diff(t) >= 0)


def test_free_cloud_keeps_momentum_compiled() -> None:
    rng = np.random.default_rng(9)
    g = spheres.disk_gas(400, 0.4, seed=9)
    m = rng.uniform(0.5, 2.0, g.n)
    v = rng.normal(size=g.v.shape)
    cloud = vm.System.from_arrays(g.x, v, m, radius=g.r)
    far = vm.Box([-100, -100], [100, 100])
    r = vm.simulate(cloud, [], dt=0.01, t_end=0.5, boundary=far, collisions=vm.Collisions(0.7))
    assert r.engine == "compiled" and len(r.contacts) == 0
    assert len(r.collisions) > 500
    scale = np.abs(m[:, None] * v).sum()
    np.testing.assert_allclose(m @ r.v[-1], m @ r.v[0], atol=1e-14 * scale)
    assert r.collision_work < 0 and abs(r.work_residual) <= 1e-12 * r.kinetic[0]


def test_speeds_relax_to_rayleigh_compiled() -> None:
    """2,000 disks all at 1 m/s: after 20 contacts a disk the speeds pass a
    Kolmogorov-Smirnov test against Rayleigh at the 1% level (and the start fails it)."""
    g = spheres.disk_gas(2000, 0.2, seed=5)
    r = vm.simulate(g, [], dt=0.01, t_end=0.8, boundary=BOX, collisions=vm.Collisions(1.0),
                    record="ends")  # fmt: skip
    assert 2 * len(r.collisions) / g.n >= 20
    sigma = np.sqrt(np.mean(np.sum(r.v[0] ** 2, axis=1)) / 2)
    rayleigh = stats.rayleigh(scale=sigma).cdf
    assert stats.kstest(np.linalg.norm(r.v[-1], axis=1), rayleigh).pvalue > 0.01
    assert stats.kstest(np.linalg.norm(r.v[0], axis=1), rayleigh).pvalue < 1e-10


def test_hard_disk_equation_of_state() -> None:
    """At packing 0.3 the pressure, from the collisions' virial and from the
    walls' impulses, is Henderson's ``Z = (1 + eta^2/8) / (1 - eta)^2`` within 3%
    (measured: within 1%)."""
    eta, n, t0, t1 = 0.3, 3000, 0.2, 0.6
    g = spheres.disk_gas(n, eta, seed=3)
    r = vm.simulate(g, [], dt=0.01, t_end=t1, boundary=BOX, collisions=vm.Collisions(1.0),
                    record="ends")  # fmt: skip
    kT = r.kinetic[0] / n  # (2-D: the kinetic energy is N kT)
    col = r.collisions
    late = np.asarray(col.t) >= t0  # type: ignore[attr-defined]
    virial = np.sum(np.asarray(col.impulse)[late]) * 2 * g.r[0] / (2 * (t1 - t0))  # type: ignore[attr-defined]
    z_virial = (n * kT + virial) / (n * kT)
    walls = r.contacts
    hit = np.asarray(walls.t) >= t0  # type: ignore[attr-defined]
    push = np.abs(walls.after[hit] - walls.before[hit]).sum()  # type: ignore[attr-defined]
    z_walls = push / (4 * (t1 - t0)) / (n * kT)
    # (the walls stop the disks' centres, so their material reaches a box grown by
    # a radius on each side: that is the packing the equation of state is read at)
    eta_walls = n * np.pi * g.r[0] ** 2 / (1 + 2 * g.r[0]) ** 2
    henderson = (1 + eta_walls**2 / 8) / (1 - eta_walls) ** 2
    assert abs(z_virial / henderson - 1) <= 0.03
    assert abs(z_walls / henderson - 1) <= 0.03
    assert spheres.compressibility(r, g.r, t0) == pytest.approx(z_virial, rel=1e-12)
    assert spheres.packing_with_walls(g, (0, 0), (1, 1)) == pytest.approx(eta_walls, rel=1e-12)
    assert spheres.henderson(eta_walls) == pytest.approx(henderson, rel=1e-15)


def test_which_runs_take_the_gas() -> None:
    g = spheres.disk_gas(200, 0.2)
    kw = {"dt": 0.01, "t_end": 0.1, "collisions": vm.Collisions(1.0)}
    assert choose_engine(Problem.build(g, [], boundary=BOX, **kw)) == "compiled"  # type: ignore[arg-type]
    small = spheres.disk_gas(20, 0.2)
    assert choose_engine(Problem.build(small, [], boundary=BOX, **kw)) == "numpy"  # type: ignore[arg-type]
    down = [vm.UniformGravity([0, -9.81])]
    assert choose_engine(Problem.build(g, down, boundary=BOX, **kw)) == "numpy"  # type: ignore[arg-type]
    open_box = vm.Box([0, 0], [1, np.inf])
    assert choose_engine(Problem.build(g, [], boundary=open_box, **kw)) == "numpy"  # type: ignore[arg-type]
    assert choose_engine(Problem.build(g, [], **kw)) == "numpy"  # type: ignore[arg-type]


def test_a_stopped_gas_keeps_what_it_did() -> None:
    from vecmech.engine.executors import execute

    g = spheres.disk_gas(300, 0.2, seed=1)
    p = Problem.build(g, [], dt=0.001, t_end=5.0, boundary=BOX, collisions=vm.Collisions(1.0))
    calls = []

    def stop() -> bool:
        calls.append(1)
        return len(calls) >= 2

    r = execute(p, stop_requested=stop)
    assert r.status == "interrupted" and 0 < r.t[-1] < 5.0
    assert r.steps == round(r.t[-1] / 0.001)
    assert r.message == f"interrupted at t = {r.t[-1]:.9g} s after {r.steps} steps"
    assert abs(r.kinetic[-1] - r.kinetic[0]) <= 1e-12 * r.kinetic[0]


@pytest.mark.parametrize("n", [2, 7, 64, 1000])
def test_the_event_tree_gives_the_earliest_event_lowest_index_first(n: int) -> None:
    from vecmech.kernels.gas import _new_tree, _reset, _update

    win, wtime = _new_tree(n)
    _reset((win, wtime), n)
    leaves = win.shape[0] // 2
    times = np.full(n, np.inf)
    rng = np.random.default_rng(n)
    for _ in range(20 * n):  # (coarse times: many ties, which go to the lower index)
        i = int(rng.integers(n))
        times[i] = float(rng.integers(8)) if rng.random() < 0.9 else np.inf
        _update(i, times[i], (win, wtime))
        first = int(np.lexsort((np.arange(n), times))[0])
        assert win[1] == first and wtime[1] == times.min()
        assert wtime[leaves + i] == times[i]


def test_the_candidate_filter_never_drops_a_touch() -> None:
    from vecmech.kernels.gas import _may_touch, axes
    from vecmech.pair_roots import NO_TOUCH, scratch, touch

    rng = np.random.default_rng(3)
    work = scratch()
    kept = passed = 0
    ax = axes(2)
    for _ in range(20_000):
        x = np.zeros((2, 2))
        v = np.zeros((2, 2))
        x[1] = rng.normal(0.0, 0.3, 2)
        v[:] = rng.normal(0.0, 1.0, (2, 2))
        r = rng.uniform(0.05, 0.15, 2)
        if np.linalg.norm(x[1] - x[0]) <= r.sum():
            continue
        horizon, within = rng.uniform(0.01, 1.0), rng.uniform(0.0, 1.0)
        c = np.zeros((2, 4))
        c[:, 0], c[:, 1] = x[1] - x[0], horizon * (v[1] - v[0])
        s = touch(c, r.sum(), work)
        touches = 0.0 <= s <= within and s < NO_TOUCH
        tl = np.zeros(2)
        line = np.zeros((2, 4))
        may = _may_touch(ax, 0, 1, 0.0, horizon, within, x, v, r, tl, line)
        assert may or not touches
        assert np.array_equal(line, c)  # (it leaves the search the pair's line)
        kept += touches
        passed += may
    assert kept > 500 and passed < 0.5 * 20_000  # (it also drops most pairs)


def test_a_full_log_grows_to_the_rate_so_far() -> None:
    from vecmech.engine.gas import _Buffers

    g = spheres.disk_gas(200, 0.2, seed=1)
    p = Problem.build(g, [], dt=0.01, t_end=1.0, boundary=BOX, collisions=vm.Collisions(1.0))
    buf = _Buffers(p, 0)
    size = buf.logs[4].shape[0]
    counters = np.array([0, 1, 0, size], np.int64)
    buf.grow(counters, 0.1)  # (filled a tenth of the way: the run needs ten logs, 12.5 with room)
    assert buf.logs[4].shape[0] == 13 * size and buf.logs[0].shape[0] == 13 * size
    buf.grow(counters, 0.9)
    assert buf.logs[4].shape[0] == 4 * 13 * size  # (at least four times)
    buf.grow(counters, 1e-6)
    assert buf.logs[4].shape[0] == 16 * 4 * 13 * size  # (at most sixteen)


GAS_FILE = """
[simulation]
dimensions = 2
dt = "10 ms"
t_end = "0.1 s"

[[gas]]
name = "disk"
count = 300
packing = 0.2
mass = "2 g"
speed = "3 m/s"
seed = 4

[boundary]
kind = "box"
min = ["-1 m", "0 m"]
max = ["1 m", "50 cm"]

[collisions]
restitution = 1.0
"""


def test_a_gas_table_fills_the_box() -> None:
    from vecmech.scenario import Scenario

    setup = Scenario.from_string(GAS_FILE).build()
    s = setup.problem.system
    assert s.n == 300 and s.names[0] == "disk[0]" and s.names[-1] == "disk[299]"
    area = np.pi * np.sum(s.r**2)
    assert area / (2.0 * 0.5) == pytest.approx(0.2, rel=1e-12)
    assert np.all(s.m == 0.002)
    assert np.all((s.x[:, 0] > -1) & (s.x[:, 0] < 1) & (s.x[:, 1] > 0) & (s.x[:, 1] < 0.5))
    np.testing.assert_allclose(s.v.mean(axis=0), 0.0, atol=1e-14)
    r = setup.run()
    assert r.engine == "compiled" and len(r.collisions) > 0


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (("[boundary]", "[nothing]"), "gas"),
        (("dimensions = 2", "dimensions = 3"), "dimensions = 2"),
        (("packing = 0.2", "packing = 0.9"), r"gas\[0\]\.packing"),
        (("count = 300", "count = 0"), "count"),
        (
            (
                "[collisions]",
                '[[launches]]\nname = "disk"\nmass = 1\nspeed = 1\nangle = "1 deg"\n'
                "position = [0, 0.1]\n[collisions]",
            ),
            "duplicate launch or gas name 'disk'",
        ),
    ],
)
def test_bad_gas_tables_are_refused(edit: tuple[str, str], match: str) -> None:
    from vecmech.scenario import Scenario

    text = GAS_FILE.replace(*edit)
    if edit[0] == "[boundary]":
        text = text.split("[nothing]")[0] + "[collisions]\nrestitution = 1.0\n"
    with pytest.raises(vm.ValidationError, match=match):
        Scenario.from_string(text).build()


def test_the_kernel_refuses_a_token_of_another_dimension() -> None:
    from vecmech.engine.gas import _Buffers
    from vecmech.kernels import gas as k

    g = spheres.disk_gas(100, 0.2, seed=1)
    p = Problem.build(g, [], dt=0.01, t_end=0.05, boundary=BOX, collisions=vm.Collisions(1.0))
    buf = _Buffers(p, 0)
    coll = np.ones(g.n, np.bool_)
    ends = (0.01, 0.05, 5.0, 0)
    e = (np.zeros(g.n, np.int64), np.ones((1, 1)))  # (no groups: restitution 1)
    fixed = (g.x.copy(), g.v.copy(), g.m, g.r, coll, BOX.lo, BOX.hi, 1.0, e, ends)
    clock, counters, energy = np.zeros(1), np.array([0, 1, 0, 0], np.int64), np.zeros(2)
    state = (buf.records.rec, buf.logs, clock, counters, energy, 64)
    with pytest.raises(ValueError, match="another dimension"):
        k.advance(k.axes(3), *fixed, *state)
    assert k.advance(k.axes(2), *fixed, *state) == k.DONE
    assert counters[0] == 5 and abs(clock[0] - 0.05) <= 1e-15

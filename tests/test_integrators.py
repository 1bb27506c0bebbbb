"""Integrators: measured order, long-time energy behaviour, reversibility, bookkeeping."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import vecmech as vm


def oscillator():
    s = vm.System(1)
    s.add_particle("bob", 1.0, [1.0], [0.0])
    return s, [vm.Spring(1.0, particle="bob", anchor=[0.0])]


def fitted_order(method, dts, t_end=2.0):
    s, forces = oscillator()
    errs = []
    for dt in dts:
        r = vm.simulate(s, forces, method=method, dt=dt, t_end=t_end)
        errs.append(abs(r.x[-1, 0, 0] - math.cos(t_end)) + abs(r.v[-1, 0, 0] + math.sin(t_end)))
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    return slope, errs


@pytest.mark.parametrize(
    ("method", "order"),
    [("euler", 1), ("euler-cromer", 1), ("verlet", 2), ("forest-ruth", 4), ("rk4", 4)],
)
def test_measured_order_on_harmonic_oscillator(method, order):
    dts = [0.04, 0.02, 0.01, 0.005]
    slope, errs = fitted_order(method, dts)
    assert min(errs) > 1e-12  # away from the round-off floor
    assert slope == pytest.approx(order, abs=0.15)
    assert vm.get_integrator(method).order == order


def test_declared_properties():
    assert vm.get_integrator("euler-cromer").symplectic
    assert vm.get_integrator("verlet").symplectic
    assert not vm.get_integrator("euler").symplectic
    assert not vm.get_integrator("rk4").symplectic
    rk45 = vm.get_integrator("rk45")
    assert rk45.adaptive and rk45.order == 5
    with pytest.raises(ValueError, match="did you mean 'verlet'"):
        vm.get_integrator("verlett")


def test_rk45_error_follows_tolerance():
    s, forces = oscillator()
    errs = []
    for rtol in (1e-6, 1e-8, 1e-10):
        r = vm.simulate(s, forces, method="rk45", dt=0.1, t_end=10.0, rtol=rtol, atol=rtol * 1e-3)
        errs.append(abs(r.x[-1, 0, 0] - math.cos(10.0)))
        assert r.t[-1] == 10.0
    assert errs[0] > 30 * errs[1] > 30 * 30 * errs[2] * 0.1
    assert errs[2] < 1e-8


def kepler(e=0.3):
    # G = M = 1, a = 1: period 2π; start at pericentre
    s = vm.System(2)
    s.add_particle("sun", 1.0, [0.0, 0.0], [0.0, 0.0])
    rp = 1.0 - e
    s.add_particle("planet", 1e-9, [rp, 0.0], [0.0, math.sqrt((1 + e) / rp)])
    return s, [vm.NewtonianGravity(G=1.0)]


def window_drift(r, frac=0.05):
    e = r.total_energy
    rel = np.abs(e - e[0]) / abs(e[0])
    k = max(int(len(rel) * frac), 1)
    return rel[:k].max(), rel[-k:].max()


def test_symplectic_energy_error_stays_bounded_over_1000_orbits_rk4_drifts():
    s, forces = kepler()
    P = 2 * math.pi
    common = dict(dt=P / 60, t_end=1000 * P, record_every=30)
    early_v, late_v = window_drift(vm.simulate(s, forces, method="verlet", **common))
    early_r, late_r = window_drift(vm.simulate(s, forces, method="rk4", **common))
    # verlet: the error oscillates with the orbit but does not grow
    assert late_v < 1.5 * early_v
    assert late_v < 1e-2
    # rk4: a secular drift, growing with time
    assert late_r > 20 * early_r


def test_forest_ruth_energy_error_is_bounded_over_1000_orbits():
    s, forces = kepler()
    P = 2 * math.pi
    common = dict(dt=P / 60, t_end=1000 * P, record_every=30)
    early, late = window_drift(vm.simulate(s, forces, method="forest-ruth", **common))
    early_v, _ = window_drift(vm.simulate(s, forces, method="verlet", **common))
    assert late < 1.5 * early  # no secular growth over 1000 orbits
    assert late < early_v / 20  # and far below verlet's at the same step (27x here)


def test_forest_ruth_is_time_reversible_and_takes_three_evaluations_a_step():
    s, forces = kepler(e=0.5)
    fwd = vm.simulate(s, forces, method="forest-ruth", dt=0.01, max_steps=2000)
    assert fwd.nfev == 3 * 2000 + 1
    back = vm.System.from_arrays(fwd.x[-1], -fwd.v[-1], s.m, s.names)
    r = vm.simulate(back, forces, method="forest-ruth", dt=0.01, max_steps=2000)
    np.testing.assert_allclose(r.x[-1], s.x, atol=1e-11)
    np.testing.assert_allclose(-r.v[-1], s.v, atol=1e-10)


def test_the_methods_are_data():
    from vecmech.integrators import RK4, ForestRuth, VelocityVerlet

    fr = ForestRuth.coefficients
    assert sum(fr.kicks) == pytest.approx(1.0, abs=1e-15)
    assert sum(fr.drifts) == pytest.approx(1.0, abs=1e-15)
    assert VelocityVerlet.coefficients.kicks == (0.5, 0.5)
    tab = RK4.tableau
    assert sum(tab.b) / tab.denominator == 1.0
    # each stage time is the sum of its row (the tableau is consistent)
    for c, row in zip(tab.c, tab.a, strict=True):
        assert sum(row) == pytest.approx(c)


def test_verlet_is_time_reversible():
    s, forces = kepler(e=0.5)
    fwd = vm.simulate(s, forces, method="verlet", dt=0.01, max_steps=2000)
    back = vm.System.from_arrays(fwd.x[-1], -fwd.v[-1], s.m, s.names)
    r = vm.simulate(back, forces, method="verlet", dt=0.01, max_steps=2000)
    np.testing.assert_allclose(r.x[-1], s.x, atol=1e-11)
    np.testing.assert_allclose(-r.v[-1], s.v, atol=1e-10)


def test_force_evaluation_counts():
    s, forces = oscillator()
    n = 100
    assert vm.simulate(s, forces, method="verlet", dt=0.01, max_steps=n).nfev == n + 1
    assert vm.simulate(s, forces, method="euler-cromer", dt=0.01, max_steps=n).nfev == n + 1
    assert vm.simulate(s, forces, method="rk4", dt=0.01, max_steps=n).nfev == 4 * n + 1
    drag = [*forces, vm.LinearDrag(0.1)]
    assert vm.simulate(s, drag, method="verlet", dt=0.01, max_steps=n).nfev == 2 * n + 1
    r = vm.simulate(s, forces, method="rk45", dt=0.01, t_end=1.0)
    assert r.nfev >= 6 * r.steps + 1


@pytest.mark.parametrize("method", ["euler", "euler-cromer", "verlet", "forest-ruth", "rk4"])
@pytest.mark.parametrize("drag", [False, True])
def test_declared_evaluations_are_the_drivers_count(method, drag):
    """``Integrator.evaluations`` (which the compiled executor reports) is what the
    numpy driver counts: its first evaluation, then that many a step."""
    s, forces = oscillator()
    if drag:
        forces = [*forces, vm.LinearDrag(0.1)]
    n = 50
    per_step = vm.get_integrator(method).evaluations(drag)
    assert vm.simulate(s, forces, method=method, dt=0.01, max_steps=n).nfev == per_step * n + 1


def test_verlet_with_drag_is_second_order():
    # v' = -b v / m from v0: exact v = v0 exp(-b t / m), x = x0 + v0 m/b (1 - exp(-b t/m))
    s = vm.System(1)
    s.add_particle("p", 2.0, [0.0], [3.0])
    b = 0.7
    errs = []
    dts = [0.04, 0.02, 0.01]
    for dt in dts:
        r = vm.simulate(s, [vm.LinearDrag(b)], method="verlet", dt=dt, t_end=2.0)
        exact = 3.0 * math.exp(-b * 2.0 / 2.0)
        errs.append(abs(r.v[-1, 0, 0] - exact))
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert slope == pytest.approx(2.0, abs=0.15)


@settings(max_examples=8, deadline=None)
@given(st.floats(0.0, 0.6), st.floats(0.5, 2.0), st.sampled_from(["verlet", "euler-cromer"]))
def test_symplectic_energy_error_stays_bounded_on_random_kepler_orbits(e, a, method):
    rp = a * (1 - e)
    vp = math.sqrt((1 + e) / rp)
    P = 2 * math.pi * a**1.5
    s = vm.System(2)
    s.add_particle("sun", 1.0)
    s.add_particle("p", 1e-9, [rp, 0.0], [0.0, vp])
    dt = P / (300 if method == "verlet" else 1500) * (1 - e) ** 1.5
    r = vm.simulate(
        s, [vm.NewtonianGravity(1.0)], method=method, dt=dt, t_end=10 * P, record_every=25
    )
    rel = np.abs(r.total_energy - r.total_energy[0]) / abs(r.total_energy[0])
    k = len(rel) // 4
    assert rel[-k:].max() <= 2.0 * rel[:k].max() + 1e-12  # no secular growth
    assert rel.max() < 0.2


def _scripted_trials(errors):
    """A trial step whose scaled errors are ``errors`` in turn (None: it cannot go
    on), and a step-size rule that halves a rejected step and doubles an accepted one."""
    it = iter(errors)

    def trial(model, h):
        model.append(h)
        e = next(it)
        return (0.0, True) if e is None else (e, False)

    def resize(model, h, error):
        return 2.0 * h if error <= 1.0 else 0.5 * h

    return trial, resize


@pytest.mark.parametrize(
    ("errors", "code", "sizes", "after"),
    [
        ([0.5], "ACCEPTED", [1.0], 2.0),
        ([3.0, math.nan, 0.9], "ACCEPTED", [1.0, 0.5, 0.25], 0.5),
        ([2.0, None], "STOPPED", [1.0, 0.5], 0.5),
    ],
)
def test_the_retry_loop_retries_rejected_steps_smaller(errors, code, sizes, after):
    from vecmech.integrators import control

    tried: list[float] = []
    accept = control.retry_loop(*_scripted_trials(errors))
    h, got, nxt = accept(tried, 1.0, 0.0, 0.1)
    assert (got, tried, h, nxt) == (getattr(control, code), sizes, sizes[-1], after)


def test_the_retry_loop_says_when_the_step_collapsed():
    from vecmech.integrators import control

    tried: list[float] = []
    accept = control.retry_loop(*_scripted_trials([math.inf] * 100))
    h, code, _ = accept(tried, 1.0, 10.0, 0.1)
    assert code == control.COLLAPSED
    assert h < control.STEP_FLOOR * 10.0 <= tried[-1]  # (the last tried was above it)


def test_a_collapsing_step_fails_alike_on_every_engine():
    import re

    # a head-on fall of two point masses: IAS15's steps shrink to nothing at contact
    s = vm.System.from_arrays([[-1.0, 0.0], [1.0, 0.0]], [[0.0, 0.0], [0.0, 0.0]], [1.0, 1.0])
    messages = []
    for engine in ("numpy", "compiled"):
        with pytest.raises(vm.SimulationError, match="adaptive step size fell below") as err:
            vm.simulate(s, [vm.NewtonianGravity(G=1.0)], method="ias15", dt=0.01, t_end=5.0,
                        engine=engine)  # fmt: skip
        messages.append(str(err.value))
    assert messages[0] == messages[1]
    # at the fall's closed-form time, pi / 2 sqrt(r0^3 / (2 G M)), r0 = 2, M = 2
    t = float(re.search(r"at t = ([0-9.]+) s", messages[0]).group(1))
    assert abs(t - math.pi / 2 * math.sqrt(8.0 / 4.0)) < 1e-7

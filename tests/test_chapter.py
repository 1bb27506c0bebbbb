"""The chapter's printed numbers and exercises, from scenario files and the Python API."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import vecmech as vm
from vecmech.scenario import Scenario

G = 9.81


def chapter_projectile_api(locate="step", method="euler-cromer"):
    s = vm.System(2)
    s.add_particle("ball", 1.0, [0.0, 0.0], [8.0, 12.0])
    forces = [vm.UniformGravity([0.0, -G], name="gravity"), vm.Constant([0.5, 0.0], name="wind")]
    ground = vm.Plane("ground", "y", 0.0, "down", terminal=True, locate=locate)
    return vm.simulate(s, forces, method=method, dt=0.05, max_steps=120, events=[ground])


def check_chapter_numbers(r):
    traj = r.x[:, 0, :]
    assert len(r.t) == 49
    i = int(np.argmax(traj[:, 1]))
    assert f"{traj[i, 1]:.2f}" == "7.04"
    assert f"{traj[i, 0]:.2f}" == "9.98"
    assert f"{r.kinetic[-1]:.2f}" == "108.95"
    assert f"{r.work['wind']:.2f}" == "10.34"
    # the chapter's "work by wind": F · (x_end - x_start)
    assert r.work["wind"] == pytest.approx(0.5 * (traj[-1, 0] - traj[0, 0]), rel=1e-13)
    assert r.status == "terminated"


def test_projectile_numbers_from_python_api():
    check_chapter_numbers(chapter_projectile_api())


def test_projectile_numbers_from_scenario_file(example):
    r = Scenario.from_file(example("projectile")).run()
    check_chapter_numbers(r)
    # the Python API and the file give the same summary
    assert r.summary() == chapter_projectile_api().summary()


def test_projectile_work_residual_is_the_euler_cromer_energy_error():
    r = chapter_projectile_api()
    # ΔKE - W: Euler-Cromer's own error, -m |a|² dt² / 2 per step under constant forces
    a2 = G**2 + 0.5**2
    assert r.work_residual == pytest.approx(-48 * a2 * 0.05**2 / 2, rel=1e-9)
    assert abs(r.work_residual) == pytest.approx(5.8, abs=0.05)
    exact = chapter_projectile_api(locate="exact", method="verlet")
    assert abs(exact.work_residual) < 1e-12


def test_exact_landing_matches_closed_form():
    r = chapter_projectile_api(locate="exact", method="verlet")
    # x(t) = v0x t + ½ (w/m) t², y(t) = v0y t - ½ g t²
    T = 2 * 12.0 / G
    X = 8.0 * T + 0.25 * T**2
    assert r.t[-1] == pytest.approx(T, rel=1e-12)
    np.testing.assert_allclose(r.x[-1, 0], [X, 0.0], rtol=1e-12, atol=1e-12)
    ev = r.events[0]
    assert ev.t == r.t[-1] and ev.position == (r.x[-1, 0, 0], 0.0)


def test_launch_fan_step_rule_gives_chapter_answer(example):
    r = Scenario.from_file(example("launch-fan")).run()
    angles = np.linspace(5, 85, 80)
    ranges = r.x[-1, :, 0]
    best = int(np.argmax(ranges))
    assert f"{angles[best]:.1f}" == "45.5"
    assert f"{ranges[best]:.2f}" == "22.92"
    assert len(r.events) == 80 and all(e.name == "ground" for e in r.events)


def exact_range(deg, wind=0.0, speed=15.0):
    s = vm.System(2)
    th = math.radians(deg)
    s.add_particle("shot", 1.0, [0.0, 0.0], [speed * math.cos(th), speed * math.sin(th)])
    forces = [vm.UniformGravity([0.0, -G])]
    if wind:
        forces.append(vm.Constant([wind, 0.0]))
    r = vm.simulate(
        s,
        forces,
        method="verlet",
        dt=0.02,
        max_steps=10_000,
        events=[vm.Plane("ground", "y", 0.0, "down", terminal=True)],
    )
    return r.x[-1, 0, 0]


def test_best_angle_without_wind_is_45_degrees():
    opt = minimize_scalar(
        lambda a: -exact_range(a), bounds=(30, 60), method="bounded", options={"xatol": 1e-9}
    )
    assert opt.x == pytest.approx(45.0, abs=1e-6)
    assert -opt.fun == pytest.approx(15.0**2 / G, rel=1e-12)


def test_best_angle_with_wind_matches_closed_form():
    w = 2.0  # N on 1 kg: range (2v²/g)(sin θ cos θ + (w/g) sin² θ), best tan 2θ = -g/w
    best = math.degrees(0.5 * (math.pi - math.atan(G / w)))
    opt = minimize_scalar(
        lambda a: -exact_range(a, wind=w),
        bounds=(30, 70),
        method="bounded",
        options={"xatol": 1e-9},
    )
    assert opt.x == pytest.approx(best, abs=1e-5)


def test_medium_1_trajectory_matches_analytic_solution():
    s = vm.System(2)
    s.add_particle("p", 1.0, [0.0, 5.0], [2.0, 0.0])
    t_end = math.sqrt(2 * 5.0 / G)
    errs = {}
    for method in ("verlet", "euler-cromer"):
        for dt in (0.01, 0.005):
            r = vm.simulate(s, [vm.UniformGravity([0.0, -G])], method=method, dt=dt, t_end=t_end)
            exact = np.stack([2.0 * r.t, 5.0 - 0.5 * G * r.t**2], axis=1)
            errs[method, dt] = np.max(np.abs(r.x[:, 0] - exact))
    assert errs["verlet", 0.01] < 1e-12
    # Euler-Cromer is first order: halving dt halves the error
    assert errs["euler-cromer", 0.01] / errs["euler-cromer", 0.005] == pytest.approx(2.0, rel=0.05)


def test_hard_two_body_momentum_is_conserved(example):
    r = Scenario.from_file(example("two-body")).run()
    assert r.steps == 500
    p = r.momentum()
    scale = np.max(np.abs(r.m[:, None] * r.v[0]))
    assert np.max(np.abs(p - p[0])) < 1e-14 * scale * 10
    # and the bodies really moved: the planet orbited through a large angle
    x = r.x[:, 1] - r.x[:, 0]
    turned = np.unwrap(np.arctan2(x[:, 1], x[:, 0]))
    assert abs(turned[-1] - turned[0]) > 2 * np.pi

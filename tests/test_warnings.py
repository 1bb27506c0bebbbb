"""Warnings: a run that cannot be trusted says so, on every engine, and --strict
makes that an error."""

from __future__ import annotations

import json

import numpy as np

import vecmech as vm
from vecmech.cli import main
from vecmech.scenario import Scenario

# A 2.7 g ping-pong ball under quadratic drag with a step far too long for the drag
# (m / (c v) is 27 ms at 10 m/s): Verlet is unstable and the drag gives energy.
PING_PONG = """
[simulation]
dimensions = 2
method = "verlet"
dt = "{dt}"
t_end = "0.2 s"

[[particles]]
name = "ball"
mass = "2.7 g"
position = [0.0, 1.0]
speed = "{speed}"
angle = "45 deg"

[[forces]]
kind = "uniform_gravity"
g = [0.0, -9.81]

[[forces]]
kind = "quadratic_drag"
c = 0.01
"""


def ping_pong(dt="100 ms", speed="10 m/s"):
    return Scenario.from_string(PING_PONG.format(dt=dt, speed=speed)).run()


def test_a_step_too_long_for_the_drag_warns_of_each_symptom():
    r = ping_pong()
    assert r.status == "completed"
    energy, dissipation, step = r.warnings
    assert "numerical energy error reached" in energy
    assert "'quadratic_drag' did +" in dissipation
    assert "dt = 0.1 s is longer than the timescale of 'quadratic_drag'" in step
    assert "take dt below 0.027 s" in step  # m / (c |v|) = 2.7e-3 / (0.01 * 10)


def test_a_resolved_run_has_no_warnings():
    assert ping_pong(dt="1 ms").warnings == []
    assert Scenario.from_file(_example("launch")).run().warnings == []


def test_a_speed_above_the_speed_of_light_is_a_warning():
    text = PING_PONG.format(dt="1 ms", speed="5 parsecs/fortnight")  # pint reads it
    r = Scenario.from_string(text.split('[[forces]]\nkind = "quadratic')[0]).run()
    assert r.warnings == ["a speed reached 425 times the speed of light, where Newton's "
                          "mechanics does not hold"]  # fmt: skip


def test_a_drag_with_wind_may_do_positive_work():
    s = vm.System.from_arrays([[0.0, 0.0]], [[0.0, 0.0]], [1.0])
    r = vm.simulate(s, [vm.LinearDrag(0.5, wind=[2.0, 0.0])], dt=0.01, t_end=2.0)
    assert r.work["linear_drag"] > 0.1
    assert r.warnings == []


def test_a_spring_stiffer_than_the_step_is_a_warning():
    # omega = sqrt(k / m) = 100 rad/s: Verlet is stable for dt < 2 / omega = 20 ms
    s = vm.System.from_arrays([[0.1, 0.0]], [[0.0, 0.0]], [1.0])
    spring = vm.Spring(1e4, particle=s.names[0], anchor=[0.0, 0.0])
    ok = vm.simulate(s, [spring], method="verlet", dt=0.019, t_end=1.0)
    assert not any("timescale" in w for w in ok.warnings)
    bad = vm.simulate(s, [spring], method="verlet", dt=0.021, t_end=1.0)
    assert any("timescale of 'spring', 2 / ω = 0.02 s" in w for w in bad.warnings)


def test_every_engine_gives_the_same_warnings():
    rng = np.random.default_rng(3)
    n = 300
    s = vm.System.from_arrays(
        np.zeros((n, 2)), rng.normal(0.0, 10.0, (n, 2)), rng.uniform(0.002, 0.003, n)
    )

    def run(engine):
        forces = [vm.UniformGravity([0.0, -9.81]), vm.QuadraticDrag(0.01)]
        return vm.simulate(s, forces, method="verlet", dt=0.1, t_end=0.2, engine=engine,
                           record="ends")  # fmt: skip

    fast, numpy = run("auto"), run("numpy")
    assert fast.engine == "compiled"
    assert len(numpy.warnings) >= 3
    assert fast.warnings[1:] == numpy.warnings[1:]
    # (the energy error's figure is a sum over particles: equal to rounding)
    assert fast.warnings[0][:40] == numpy.warnings[0][:40]


def test_warnings_are_printed_written_and_strict_fails(tmp_path, capsys):
    path = tmp_path / "ping.toml"
    path.write_text(PING_PONG.format(dt="100 ms", speed="10 m/s"))
    assert main(["run", str(path), "--out", str(tmp_path / "run"), "--quiet"]) == 0
    err = capsys.readouterr().err
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert len(summary["warnings"]) == 3
    assert err.count("vecmech: warning: ") == 3
    assert main(["run", str(path), "--strict", "--quiet"]) == 1
    assert "--strict: the run has 3 warnings" in capsys.readouterr().err
    path.write_text(PING_PONG.format(dt="1 ms", speed="10 m/s"))
    assert main(["run", str(path), "--strict", "--quiet"]) == 0


def _example(name):
    from importlib.resources import files

    return str(files("vecmech").joinpath("scenarios", f"{name}.toml"))

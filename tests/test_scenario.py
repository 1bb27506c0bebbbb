"""Scenario files: units, validation that names the field, parity with the Python API."""

from __future__ import annotations

import math

import numpy as np
import pytest

import vecmech as vm
from vecmech.examples import example_names, example_text
from vecmech.scenario import Scenario
from vecmech.units import to_si

BASE = """
[simulation]
dimensions = 2
method = "verlet"
dt = 0.01
t_end = 1.0

[[particles]]
name = "a"
mass = 1.0
position = [0.0, 0.0]
velocity = [1.0, 1.0]

[[particles]]
name = "b"
mass = 2.0
position = [1.0, 0.0]

[[forces]]
kind = "uniform_gravity"
g = [0.0, -9.81]
"""


def test_units_are_converted_to_si():
    assert to_si("15 m/s", "velocity") == 15.0
    assert to_si("54 km/h", "velocity") == pytest.approx(15.0)
    assert to_si("45 deg", "angle") == pytest.approx(math.pi / 4)
    assert to_si("50 ms", "time") == pytest.approx(0.05)
    assert to_si("1 g", "mass") == pytest.approx(1e-3)
    assert to_si("2 lbf", "force") == pytest.approx(8.896443230521, rel=1e-9)
    assert to_si(3, "length") == 3.0
    with pytest.raises(ValueError, match="wrong dimension"):
        to_si("3 kg", "length")
    with pytest.raises(ValueError, match='"45 deg"'):
        to_si(45, "angle")


def test_scenario_with_units_equals_plain_si():
    text = BASE.replace("dt = 0.01", 'dt = "10 ms"').replace("mass = 2.0", 'mass = "2000 g"')
    text = text.replace(
        "velocity = [1.0, 1.0]", 'speed = "1.4142135623730951 m/s"\nangle = "45 deg"'
    )
    a = Scenario.from_string(text).run()
    b = Scenario.from_string(BASE).run()
    np.testing.assert_allclose(a.x, b.x, rtol=1e-14, atol=1e-15)


def test_scenario_and_python_api_give_the_same_result():
    r_file = Scenario.from_string(BASE).run()
    s = vm.System(2)
    s.add_particle("a", 1.0, [0.0, 0.0], [1.0, 1.0])
    s.add_particle("b", 2.0, [1.0, 0.0])
    r_api = vm.simulate(s, [vm.UniformGravity([0.0, -9.81])], method="verlet", dt=0.01, t_end=1.0)
    assert r_file.summary() == r_api.summary()
    np.testing.assert_array_equal(r_file.x, r_api.x)


def test_launch_grid_is_speed_major():
    text = (
        BASE
        + """
[[launches]]
name = "shot"
mass = 1.0
speed = { from = "10 m/s", to = "20 m/s", count = 2 }
angle = { from = "30 deg", to = "60 deg", count = 3 }
"""
    )
    setup = Scenario.from_string(text).build()
    names = setup.system.names[2:]
    assert names == [f"shot[{i}]" for i in range(6)]
    v = setup.system.v[2:]
    speeds = np.hypot(v[:, 0], v[:, 1])
    np.testing.assert_allclose(speeds, [10, 10, 10, 20, 20, 20])
    np.testing.assert_allclose(np.degrees(np.arctan2(v[:, 1], v[:, 0])), [30, 45, 60] * 2)


BAD = {
    "particles[1].mass": BASE.replace("mass = 2.0", "mass = -2.0"),
    "particles[1].mass ": BASE.replace("mass = 2.0", "mass = 0"),
    "particles[1].position": BASE.replace("position = [1.0, 0.0]", "position = [nan, 0.0]"),
    "particles[0].velocity": BASE.replace("velocity = [1.0, 1.0]", "velocity = [inf, 1.0]"),
    "simulation.dt": BASE.replace("dt = 0.01", "dt = 0"),
    "simulation.dt ": BASE.replace("dt = 0.01", "dt = -0.1"),
    "simulation.t_end": BASE.replace("t_end = 1.0", "t_end = -1.0"),
    "forces[0].g": BASE.replace("g = [0.0, -9.81]", "g = [0.0, nan]"),
    "particles[1].position ": BASE.replace("position = [1.0, 0.0]", "position = [1.0, 0, 3]"),
    "boundary.restitution": BASE + "[boundary]\nmin=[-5,-5]\nmax=[5,5]\nrestitution=1.5\n",
    "boundary": BASE + "[boundary]\nmin=[-5,0.5]\nmax=[5,5]\n",
    "forces[1].softening": BASE.replace("position = [1.0, 0.0]", "position = [0.0, 0.0]")
    + '[[forces]]\nkind="newtonian_gravity"\nG=1\n',
    "forces[1].between[1]": BASE + '[[forces]]\nkind="spring"\nk=1\nbetween=["a","c"]\n',
    "events[0].particles[0]": BASE + '[[events]]\nname="e"\nparticles=["zz"]\n',
    "forces[1].k": BASE + '[[forces]]\nkind="spring"\nk=-1\nbetween=["a","b"]\n',
    "simulation.rtol": BASE.replace("t_end = 1.0", "t_end = 1.0\nrtol = nan"),
}


@pytest.mark.parametrize("field", list(BAD))
def test_bad_values_name_the_field(field):
    with pytest.raises(vm.ValidationError) as info:
        Scenario.from_string(BAD[field])
    assert info.value.field == field.strip()
    assert str(info.value).startswith(field.strip() + ": ")


def test_unknown_keys_suggest_the_right_one():
    with pytest.raises(
        vm.ValidationError,
        match=r"particles\[1\]: unknown key 'masss'; "
        r"did you mean 'mass'\?",
    ):
        Scenario.from_string(BASE.replace("mass = 2.0", "masss = 2.0"))
    with pytest.raises(vm.ValidationError, match="did you mean 'simulation'"):
        Scenario.from_string(BASE + "[simulaton]\n")
    with pytest.raises(vm.ValidationError, match=r"forces\[0\]: unknown key 'k'"):
        Scenario.from_string(BASE.replace("g = [0.0, -9.81]", "g = [0.0, -9.81]\nk = 3"))
    with pytest.raises(vm.ValidationError, match="did you mean 'uniform_gravity'"):
        Scenario.from_string(BASE.replace('"uniform_gravity"', '"uniform_gravty"'))
    with pytest.raises(vm.ValidationError, match="did you mean 'verlet'"):
        Scenario.from_string(BASE.replace('"verlet"', '"verlt"'))


def test_wrong_units_and_bare_angles():
    with pytest.raises(vm.ValidationError, match=r"particles\[1\].mass: .*wrong dimension"):
        Scenario.from_string(BASE.replace("mass = 2.0", 'mass = "2 m/s"'))
    with pytest.raises(vm.ValidationError, match=r'particles\[0\].angle: .*"45 deg"'):
        Scenario.from_string(BASE.replace("velocity = [1.0, 1.0]", "speed = 3.0\nangle = 45"))
    with pytest.raises(vm.ValidationError, match=r"simulation.dt: .*wrong dimension"):
        Scenario.from_string(BASE.replace("dt = 0.01", 'dt = "1 m"'))


def test_missing_and_empty():
    with pytest.raises(vm.ValidationError, match="no particles"):
        Scenario.from_string("[simulation]\ndt = 0.1\nt_end = 1\n")
    with pytest.raises(vm.ValidationError, match="t_end"):
        Scenario.from_string(BASE.replace("t_end = 1.0", ""))
    with pytest.raises(vm.ValidationError, match=r"forces\[0\].g: is required"):
        Scenario.from_string(BASE.replace("g = [0.0, -9.81]", ""))
    with pytest.raises(vm.ValidationError, match="not valid TOML"):
        Scenario.from_string(BASE + "\n= = =")


@pytest.mark.parametrize("name", example_names())
def test_every_example_is_valid(name):
    Scenario.from_string(example_text(name), name)


def test_at_least_the_promised_examples_exist():
    want = {
        "projectile",
        "launch-fan",
        "two-body",
        "bouncing-ball",
        "kepler",
        "damped-spring",
        "spring-pendulum",
        "pythagorean",
        "newtons-cradle",
        "break-shot",
        "hard-disk-gas",
    }
    assert want <= set(example_names())

"""Scenario files: units, validation that names the field (fuzzed files too),
parity with the Python API."""

from __future__ import annotations

import copy
import json
import math
import tomllib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import vecmech as vm
from helpers import cli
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


def test_every_force_kind_constraint_and_shape_has_an_example():
    import tomllib

    from vecmech.forces import KINDS
    from vecmech.shapes import SHAPES

    forces, constraints, shapes = set(), set(), set()
    for name in example_names():
        data = tomllib.loads(example_text(name))
        forces |= {f["kind"] for f in data.get("forces", [])}
        constraints |= {c["kind"] for c in data.get("constraints", [])}
        shapes |= {c["shape"]["kind"] for c in data.get("constraints", []) if "shape" in c}
    assert forces == set(KINDS)
    assert constraints == {"rod", "string", "pulley", "surface"}
    assert shapes == set(SHAPES)


ROOTS = {
    "simulation",
    "particles",
    "launches",
    "gas",
    "forces",
    "events",
    "boundary",
    "collisions",
    "constraints",
}


WEIRD = [
    10**400, -(10**400), 1e308, -1e308, 5e-324, 0, -1, 2**63, True, None, 3.5,
    "nan", "inf", "5 kg**1000", "(((", "1e999 m", "", "x", "45 deg", "1 m/s", "1e-300 s",
    [], {}, [[[[1]]]], [1e308, 1e308], ["nan", 1], [1, 2, 3, 4],
    {"from": "5 deg", "to": "nan deg", "count": 3}, {"from": 1, "count": 0},
    {"from": 1, "to": 2, "count": 10**12}, {"x": 1},
]  # fmt: skip


def leaves(node, path=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from leaves(v, (*path, k))
    elif isinstance(node, list) and node and isinstance(node[0], dict):
        for i, v in enumerate(node):
            yield from leaves(v, (*path, i))
    else:
        yield path


def mutate(data, path, how, value):
    node = data
    for p in path[:-1]:
        node = node[p]
    if how == "set":
        node[path[-1]] = copy.deepcopy(value)
    elif how == "delete":
        del node[path[-1]]
    else:
        node["bogus_key"] = 1


def cheap(sc: Scenario) -> bool:
    """Whether a scenario runs in well under a second (the fuzz test runs those)."""
    sim = sc.spec.simulation
    steps = sim.max_steps if sim.max_steps is not None else (sim.t_end or 0) / sim.dt
    n = len(sc.spec.particles) + sum(1 for _ in sc.spec.launches) * 100
    return steps * max(n, 1) < 2e4


PIECES = [
    "[simulation]\n",
    "dimensions = 2\n",
    'method = "verlet"\n',
    "dt = 0.1\n",
    "t_end = 1\n",
    "[[particles]]\n",
    'name = "a"\n',
    "mass = 1\n",
    "position = [0, 0]\n",
    "velocity = [1, 2]\n",
    "[[forces]]\n",
    'kind = "uniform_gravity"\n',
    "g = [0, -9.81]\n",
    '[[events]]\nname = "e"\n',
    "[boundary]\nmin = [-1, -1]\nmax = [1, 1]\n",
    'speed = "3 m/s"\n',
    'angle = "x deg"\n',
    "mass = -1\n",
    "= 3\n",
    "[[launches]]\n",
    'kind = "spring"\n',
    "k = 1\n",
    'between = ["a", "a"]\n',
    "restitution = 2\n",
    "dt = nan\n",
    "dimensions = 7\n",
    'axis = "q"\n',
    "\x00",
    "[simulation]]\n",
]


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
@given(
    st.sampled_from(example_names()),
    st.lists(
        st.tuples(
            st.integers(0, 10**6), st.sampled_from(["set", "set", "set", "delete", "add"]),
            st.sampled_from(WEIRD),
        ),
        min_size=1,
        max_size=3,
    ),
)  # fmt: skip
def test_a_mutated_example_gives_a_result_or_an_error_naming_a_real_field(name, edits):
    data = tomllib.loads(example_text(name))
    for pick, how, value in edits:
        paths = list(leaves(data))
        if not paths:
            break
        mutate(data, paths[pick % len(paths)], how, value)
    try:
        sc = Scenario.from_dict(data)
    except vm.ValidationError as err:
        root = err.field.split(".")[0].split("[")[0]
        assert root in ROOTS, err
        assert "\n" not in str(err) and len(str(err)) < 600
        return
    if cheap(sc):
        try:
            r = sc.run()
        except vm.SimulationError as err:
            assert err.result is not None
            return
        assert r.status in ("completed", "terminated")
        json.dumps(r.summary(), allow_nan=False)


def test_a_step_count_nobody_could_wait_for_is_refused_up_front(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(example_text("bouncing-ball").replace('dt = "0.03 s"', "dt = 1e-300"))
    r = cli("run", f)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.count("\n") == 1 and "1.8e+301 steps" in r.stderr and "max_steps" in r.stderr


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ('mass = "1 kg"', "mass = 1" + "0" * 400, "particles[0].mass"),
        ('mass = "1 kg"', 'mass = "5 kg**1000"', "particles[0].mass"),
        ('mass = "1 kg"', 'mass = "((("', "particles[0].mass"),
        ('kind = "uniform_gravity"', "kind = []", "forces[0].kind"),
        ("[[forces]]", "deep = " + "[" * 3000 + "]" * 3000 + "\n[[forces]]", ""),
    ],
)
def test_malformed_numbers_and_documents_are_one_line_exit_2(tmp_path, old, new, field):
    text = example_text("projectile")
    assert old in text
    f = tmp_path / "s.toml"
    f.write_text(text.replace(old, new, 1))
    r = cli("run", f, "--out", tmp_path / "o")
    assert r.returncode == 2 and r.stdout == "" and "Traceback" not in r.stderr
    assert r.stderr.count("\n") == 1 and len(r.stderr) < 600
    assert r.stderr.startswith(f"vecmech: error: {field}"), r.stderr
    assert not (tmp_path / "o").exists()


def test_a_launch_grid_far_too_large_is_refused():
    text = example_text("launch-fan").replace("count = 80", "count = 1000000000000")
    with pytest.raises(vm.ValidationError, match=r"launches\[0\]\.speed: .*shots"):
        Scenario.from_string(text)


def test_a_byte_order_mark_is_not_a_statement():
    sc = Scenario.from_string("\ufeff" + example_text("projectile"))
    assert sc.build().system.names == ["ball"]


def test_a_spring_missing_its_anchor_is_named_so():
    text = """
[simulation]
dt = 0.01
t_end = 1
[[particles]]
name = "a"
mass = 1
[[forces]]
kind = "spring"
k = 1
particle = "a"
"""
    with pytest.raises(vm.ValidationError) as err:
        Scenario.from_string(text)
    assert err.value.field == "forces[0].anchor"


def test_range_table_errors_name_the_range_key():
    text = example_text("launch-fan")
    for bad, field in (
        ("count = 80", "count = 0"),
        ("count = 80", "count = 2.5"),
    ):
        with pytest.raises(vm.ValidationError) as err:
            Scenario.from_string(text.replace(bad, field))
        assert err.value.field == "launches[0].angle.count", err.value
    with pytest.raises(vm.ValidationError) as err:
        Scenario.from_string(text.replace('to = "85 deg", ', ""))
    assert err.value.field == "launches[0].angle.to"


@settings(max_examples=300, deadline=None)
@given(st.lists(st.sampled_from(PIECES), max_size=20), st.text(max_size=30))
def test_loader_raises_only_its_own_validation_error(pieces, noise):
    text = "".join(pieces) + noise
    try:
        Scenario.from_string(text)
    except vm.ValidationError:
        pass

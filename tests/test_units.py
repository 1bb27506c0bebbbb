"""Units: the common forms are read from vecmech's own table to the same bits as pint,
without importing pint; everything else still goes to pint."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from vecmech import units

CASES = {
    "mass": ["kg", "g", "mg", "t", "ug"],
    "length": ["m", "mm", "cm", "km", "nm", "um"],
    "time": ["s", "ms", "us", "ns", "min", "h"],
    "velocity": ["m/s", "km/h", "km/s", "mm/s", "cm/s"],
    "acceleration": ["m/s^2", "m/s**2", "cm/s^2"],
    "force": ["N", "kN", "mN", "kg*m/s^2", "kg m/s^2"],
    "linear_drag": ["kg/s", "g/s"],
    "quadratic_drag": ["kg/m", "g/m"],
    "stiffness": ["N/m", "kN/m", "N/mm"],
    "angle": ["deg", "rad", "mrad"],
}


@pytest.mark.parametrize("kind", list(CASES))
def test_the_table_gives_the_same_bits_as_pint(kind):
    rng = np.random.default_rng(len(kind))
    mags = [float(v) for v in rng.uniform(-1e3, 1e3, 40)]
    mags += [float(v) for v in 10 ** rng.uniform(-12, 12, 40)] + [0.0, 1.0, 45.0, 0.05, 9.81]
    reg = units._registry()
    for unit in CASES[kind]:
        for mag in mags:
            text = f"{mag!r} {unit}"
            fast = units._simple_si(text, kind)
            assert fast is not None, text
            q = reg.Quantity(text)
            ref = q.to("radian").magnitude if kind == "angle" else q.to_base_units().magnitude
            assert fast == float(ref), text


def test_uncommon_forms_and_every_error_go_to_pint():
    for text, kind in (
        ("2 lbf", "force"),
        ("1 m^3/(kg s^2)", "gravitational_constant"),
        ("3 ft", "length"),
        ("5 kg", "length"),  # the wrong dimension: pint words the error
        ("1 m/s/s", "acceleration"),
        ("45", "angle"),
    ):
        assert units._simple_si(text, kind) is None, text
    with pytest.raises(ValueError, match="wrong dimension"):
        units.to_si("5 kg", "length")
    assert units.to_si("2 lbf", "force") == pytest.approx(8.896443230521, rel=1e-9)


def test_a_scenario_with_common_units_does_not_import_pint():
    code = (
        "import sys\n"
        "from vecmech.examples import example_path\n"
        "from vecmech.scenario import Scenario\n"
        "Scenario.from_file(example_path('bouncing-ball')).run()\n"
        "print('pint' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"

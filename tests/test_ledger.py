"""Energy reporting: the physical energy change apart from the integrator's error."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import vecmech as vm
from vecmech.cli import main
from vecmech.examples import example_path, example_text
from vecmech.scenario import Scenario


def with_guard(name: str, bound: float, key: str = "max_energy_error") -> Scenario:
    text = example_text(name)
    return Scenario.from_string(text.replace("[simulation]", f"[simulation]\n{key} = {bound}"))


@pytest.mark.parametrize("name", ["bouncing-ball", "damped-spring", "projectile"])
def test_energy_taken_by_walls_damping_and_wind_is_not_numerical_error(name):
    r = Scenario.from_file(example_path(name)).run()
    # the change is what the walls, the damping or the wind did, plus the error
    if name == "bouncing-ball":  # gravity is in the potential: the walls took the rest
        done = r.boundary_work
    elif name == "projectile":
        done = r.work["wind"]
    else:  # the spring's damping took all but the last 0.03 % of the 2 J
        done = -2.0 * (1 - 3e-4)
    assert r.energy_change == pytest.approx(done + r.work_residual, abs=1e-3)
    assert abs(done) > 0.09 * r.energy_scale  # they really took or gave energy
    assert r.energy_error[-1] == pytest.approx(r.work_residual, abs=1e-12)
    if name == "projectile":  # the chapter's Euler-Cromer: -m|a|^2 dt^2 / 2 a step
        assert r.max_energy_error == pytest.approx(48 * (0.5**2 + 9.81**2) * 0.05**2 / 2, rel=1e-9)
    else:
        assert r.max_relative_energy_error < 1e-6


@pytest.mark.parametrize("key", ["max_energy_error", "max_energy_drift"])
@pytest.mark.parametrize("name", ["bouncing-ball", "damped-spring"])
def test_the_guard_lets_a_correct_dissipative_run_finish(name, key):
    r = with_guard(name, 0.1, key).run()
    assert r.status == "completed" and r.message.startswith("t_end")


def test_the_guard_still_stops_a_run_whose_integrator_fails():
    # explicit Euler on the undamped spring gains energy every step
    text = example_text("damped-spring")
    text = text.replace('method = "rk4"', 'method = "euler"').replace('"0.4 kg/s"', "0.0")
    sc = Scenario.from_string(text.replace("[simulation]", "[simulation]\nmax_energy_error = 0.05"))
    with pytest.raises(vm.SimulationError, match="numerical energy error") as err:
        sc.run()
    assert 0 < err.value.t < 20


def test_both_names_of_the_guard_are_refused_together():
    text = example_text("bouncing-ball").replace(
        "[simulation]", "[simulation]\nmax_energy_error = 1\nmax_energy_drift = 1"
    )
    with pytest.raises(vm.ValidationError, match="not both"):
        Scenario.from_string(text)
    s = vm.System(1)
    s.add_particle("a", 1.0, [0.0], [1.0])
    with pytest.raises(vm.ValidationError, match="not both"):
        vm.simulate(s, dt=0.1, t_end=1, max_energy_error=1, max_energy_drift=1)


def test_summary_reports_change_and_numerical_error_apart(capsys):
    assert main(["run", str(example_path("damped-spring")), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    en = s["energy"]
    assert set(en["total"]) == {"initial", "final"} and "kinetic" in en and "potential" in en
    assert "max_relative_drift" not in en
    assert en["change"] == pytest.approx(en["total"]["final"] - en["total"]["initial"])
    assert en["change"] < -1.9  # damping took nearly all of the 2 J
    err = en["numerical_error"]
    assert err["final"] == s["work_residual"]
    assert err["scale"] == pytest.approx(2.0)
    assert 0 <= err["max_relative"] < 1e-6
    assert math.isclose(err["max_relative"], err["max"] / err["scale"])


def test_ledger_has_energy_change_and_numerical_error_columns():
    r = Scenario.from_file(example_path("bouncing-ball")).run()
    led = r.ledger()
    assert "residual" not in led.columns
    np.testing.assert_allclose(led["energy_change"], r.total_energy - r.total_energy[0])
    np.testing.assert_allclose(led["numerical_error"], r.energy_error)
    assert led["numerical_error"].abs().max() == pytest.approx(r.max_energy_error)
    assert led["boundary"].iloc[-1] < -0.9 * r.total_energy[0]  # the walls took it

"""Run guards: the energy-error bound, the wall-clock timeout, non-finite states and
forces that fail, each stopping a run with a message and what it computed."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import vecmech as vm
from helpers import cli, one
from texts import BOX_1D
from vecmech.examples import example_text


def test_the_timeout_bounds_a_contact_cascade_inside_one_step(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(BOX_1D.format(extra='timeout = "0.3 s"', v=1e7, forces=""))
    r = cli("run", f, "--out", tmp_path / "o", timeout=60)
    assert r.returncode == 1 and "timeout" in r.stderr and "step 0" in r.stderr
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["status"] == "failed" and s["steps"] == 0  # it stopped inside the first step


def test_a_state_that_turns_nan_inside_a_step_in_a_box_fails_at_once(tmp_path):
    f = tmp_path / "s.toml"
    forces = '[[forces]]\nkind = "quadratic_drag"\nc = 1e308'
    f.write_text(BOX_1D.format(extra="", v=3.0, forces=forces))
    r = cli("run", f, timeout=60)
    assert r.returncode == 1 and "non-finite" in r.stderr and r.stderr.count("\n") == 1


def test_energies_past_float_range_are_refused_not_reported_as_null(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(example_text("bouncing-ball").replace('mass = "1 kg"', "mass = 1e308"))
    r = cli("run", f, "--json", "--out", tmp_path / "o")
    assert r.returncode == 2 and r.stdout == "" and r.stderr.count("\n") == 1
    assert "potential energy of 'gravity'" in r.stderr and not (tmp_path / "o").exists()


def test_a_custom_force_that_fails_is_a_simulation_error_with_the_result():
    def bad(t, x, v, m):
        if t > 0.25:
            raise ZeroDivisionError("boom")
        return np.zeros_like(x)

    with pytest.raises(vm.SimulationError, match="raised ZeroDivisionError") as err:
        vm.simulate(one(), [vm.Custom(bad, name="bad")], dt=0.1, t_end=1)
    assert isinstance(err.value.__cause__, ZeroDivisionError)
    assert err.value.result.status == "failed"
    assert err.value.result.t[-1] == pytest.approx(0.2)  # the last good state
    with pytest.raises(vm.SimulationError, match="complex"):
        vm.simulate(one(), [vm.Custom(lambda t, x, v, m: x * 1j)], dt=0.1, t_end=1)


def test_energy_drift_guard_catches_an_unbinding_rk4_orbit(tmp_path):
    e, P = 0.9, 2 * math.pi
    rp = 1 - e
    text = f"""
[simulation]
dimensions = 2
method = "rk4"
dt = {P / 50}
t_end = {1000 * P}
record_every = 100
max_energy_drift = 0.1
[[particles]]
name = "sun"
mass = 1.0
[[particles]]
name = "planet"
mass = 1e-9
position = [{rp}, 0.0]
velocity = [0.0, {math.sqrt((1 + e) / rp)}]
[[forces]]
kind = "newtonian_gravity"
G = 1.0
"""
    f = tmp_path / "k.toml"
    f.write_text(text)
    r = cli("run", f, "--out", tmp_path / "o")
    assert r.returncode == 1
    assert "numerical energy error" in r.stderr and "t = " in r.stderr
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["status"] == "failed" and s["t"] < 1000 * P


def test_wall_clock_timeout():
    s = vm.System(2)
    s.add_particle("a", 1.0, [0, 0], [1, 0])
    with pytest.raises(vm.SimulationError, match="timeout"):
        vm.simulate(
            s,
            [vm.LinearDrag(0.1)],
            method="rk4",
            dt=1e-6,
            t_end=1e3,
            timeout=0.2,
            record_every=10**6,
        )

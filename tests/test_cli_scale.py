"""The command line at scale: scenario building in O(n), the particle and event tables,
summaries that aggregate past a size, and fields named as the user wrote them."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pandas as pd
import pytest

import vecmech as vm
from vecmech.cli import main
from vecmech.scenario import Scenario
from vecmech.summary import SUMMARY_ROWS

FAN = """
[simulation]
dimensions = 2
method = "rk4"
dt = "10 ms"
max_steps = 2000
record = "ends"

[[particles]]
name = "ball"
mass = 2.0
speed = "12 m/s"
angle = "30 deg"

[[launches]]
name = "shot"
mass = "1 kg"
position = [0.0, 1.0]
speed = {{ from = "5 m/s", to = "25 m/s", count = {ns} }}
angle = {{ from = "5 deg", to = "85 deg", count = {na} }}

[[forces]]
kind = "uniform_gravity"
name = "gravity"
g = [0.0, -9.81]

[[forces]]
kind = "quadratic_drag"
name = "drag"
c = 0.005

[[events]]
name = "ground"
axis = "y"
freeze = true
"""


def fan(ns: int, na: int) -> Scenario:
    return Scenario.from_string(FAN.format(ns=ns, na=na))


def test_a_launch_grid_is_the_same_to_the_bit_as_shot_by_shot():
    sc = fan(7, 5)
    setup = sc.build()
    speeds = np.linspace(5.0, 25.0, 7)
    angles = np.linspace(math.radians(5), math.radians(85), 5)
    s = vm.System(2)
    s.add_particle("ball", 2.0, [0, 0], [12 * math.cos(math.pi / 6), 12 * math.sin(math.pi / 6)])
    j = 0
    for sp in speeds:
        for an in angles:
            s.add_particle(f"shot[{j}]", 1.0, [0, 1], [sp * math.cos(an), sp * math.sin(an)])
            j += 1
    np.testing.assert_array_equal(setup.system.x, s.x)
    np.testing.assert_array_equal(setup.system.v, s.v)
    assert setup.system.names == s.names
    forces = [vm.UniformGravity([0, -9.81], name="gravity"), vm.QuadraticDrag(0.005, name="drag")]
    ev = [vm.Plane("ground", "y", 0.0, freeze=True)]
    ours = setup.run()
    api = vm.simulate(s, forces, method="rk4", dt=0.01, max_steps=2000, events=ev, record="ends")
    np.testing.assert_array_equal(ours.x, api.x)
    np.testing.assert_array_equal(ours.v, api.v)
    assert [e.t for e in ours.events] == [e.t for e in api.events]


def test_a_200_000_shot_grid_builds_and_validates_once():
    calls = {"n": 0}
    real = Scenario._build

    def counting(self):
        calls["n"] += 1
        return real(self)

    Scenario._build = counting
    try:
        setup = fan(400, 500).build()
    finally:
        Scenario._build = real
    assert calls["n"] == 1  # validated and built in one go, handed out by build()
    assert setup.system.n == 200_001
    assert setup.system.names[-1] == "shot[199999]"
    assert setup.prepare() is not None


def test_duplicate_names_are_found_without_comparing_every_pair():
    text = FAN.format(ns=3, na=3)
    clash = text.replace('name = "ball"', 'name = "shot[8]"')
    with pytest.raises(vm.ValidationError, match=r"particles: duplicate particle name 'shot\[8\]'"):
        Scenario.from_string(clash)
    Scenario.from_string(text.replace('name = "ball"', 'name = "shot[9]"'))  # past the grid
    Scenario.from_string(text.replace('name = "ball"', 'name = "shot[08]"'))  # another name
    twice = text + text[text.index("[[launches]]") : text.index("[[forces]]")]
    with pytest.raises(vm.ValidationError, match=r"launches\[1\]\.name: duplicate launch"):
        Scenario.from_string(twice)


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (('speed = "12 m/s"', "speed = nan"), "particles[0].speed"),
        (('angle = "30 deg"', 'angle = "nan deg"'), "particles[0].angle"),
        (('from = "5 m/s"', 'from = "nan m/s"'), "launches[0].speed.from"),
        (('to = "85 deg"', 'to = "inf deg"'), "launches[0].angle.to"),
    ],
)
def test_a_non_finite_number_is_named_by_the_field_written(edit, field):
    text = FAN.format(ns=2, na=2).replace(*edit)
    with pytest.raises(vm.ValidationError) as err:
        Scenario.from_string(text)
    assert err.value.field == field


def read(path):
    with open(path, newline="") as fh:
        return list(csv.reader(fh))


def test_out_writes_particle_and_event_tables(tmp_path):
    f = tmp_path / "fan.toml"
    f.write_text(FAN.format(ns=30, na=40))
    out = tmp_path / "o"
    assert main(["run", str(f), "--out", str(out), "--quiet", "--json"]) == 0
    parts = pd.read_csv(out / "particles.csv")
    assert list(parts.columns) == [
        "particle", "mass", "x", "y", "vx", "vy", "steps", "work:gravity", "work:drag"
    ]  # fmt: skip
    assert len(parts) == 1201 and parts["particle"].iloc[0] == "ball"
    r = Scenario.from_string(FAN.format(ns=30, na=40)).run()
    np.testing.assert_array_equal(parts[["x", "y"]].to_numpy(), r.x[-1])
    np.testing.assert_array_equal(parts["steps"].to_numpy(), r.particle_steps)
    np.testing.assert_array_equal(parts["work:drag"].to_numpy(), r.particle_work[:, 1])
    events = pd.read_csv(out / "events.csv")
    assert list(events.columns) == ["event", "particle", "t", "x", "y", "vx", "vy", "direction"]
    assert len(events) == len(r.events) == 1201
    np.testing.assert_array_equal(events["t"].to_numpy(), r.events.t)
    assert set(events["direction"]) == {"down"} and set(events["event"]) == {"ground"}
    assert list(events["particle"]) == list(r.events.particles)
    # the header is plain CSV; names are not quoted unless they must be
    assert read(out / "events.csv")[0][0] == "event"
    assert (out / "events.csv").read_text().splitlines()[1].startswith("ground,")


def test_a_name_with_a_comma_is_quoted_and_reads_back(tmp_path):
    f = tmp_path / "one.toml"
    f.write_text(FAN.format(ns=1, na=1).replace('name = "ball"', 'name = "ball, red"'))
    assert main(["run", str(f), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    parts = pd.read_csv(tmp_path / "o" / "particles.csv")
    assert parts["particle"].iloc[0] == "ball, red"
    traj = pd.read_csv(tmp_path / "o" / "trajectory.csv")
    assert traj["particle"].iloc[0] == "ball, red"


def test_json_lists_small_runs_and_aggregates_large_ones(tmp_path, capsys):
    small, large = tmp_path / "s.toml", tmp_path / "l.toml"
    small.write_text(FAN.format(ns=10, na=10))
    large.write_text(FAN.format(ns=50, na=40))  # 2001 particles > SUMMARY_ROWS
    assert main(["run", str(small), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["summarized"] == [] and len(s["particles"]) == 101 and len(s["events"]) == 101
    assert main(["run", str(large), "--json", "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    s = json.loads(out)
    assert 2001 > SUMMARY_ROWS and s["summarized"] == ["particles", "events"]
    assert s["particles"]["count"] == 2001 and s["events"]["count"] == 2001
    r = Scenario.from_string(FAN.format(ns=50, na=40)).run()
    ground = s["events"]["by_event"]["ground"]
    assert ground["count"] == 2001
    assert ground["t"]["min"] == float(np.min(r.events.t))
    assert ground["t"]["median"] == float(np.median(r.events.t))
    assert s["particles"]["position"]["max"] == [float(v) for v in r.x[-1].max(axis=0)]
    assert s["tables"]["particles"] == "particles.csv" and s["tables"]["events"] == "events.csv"
    assert len(out) < 20_000  # not one entry per particle
    assert s == json.loads((tmp_path / "o" / "summary.json").read_text())


def test_the_result_says_which_engine_ran_it():
    big = fan(20, 20)
    r = big.run()
    assert r.engine == "compiled" and r.summary()["engine"] == "compiled"
    guarded = Scenario.from_string(
        FAN.format(ns=20, na=20).replace("[simulation]", "[simulation]\nmax_energy_error = 0.5")
    ).run()
    assert guarded.engine == "numpy"  # the compiled loop has no steps to watch
    np.testing.assert_array_equal(guarded.x[-1], r.x[-1])


def test_plot_reads_a_summarised_run_back_from_its_tables(tmp_path):
    from vecmech.result import load_run

    f = tmp_path / "l.toml"
    f.write_text(FAN.format(ns=50, na=40).replace('record = "ends"', "record_every = 50"))
    out = tmp_path / "o"
    assert main(["run", str(f), "--out", str(out), "--quiet"]) == 0
    back = load_run(out)
    r = Scenario.from_string(f.read_text()).run()
    assert back.names == r.names and len(back.events) == len(r.events) == 2001
    np.testing.assert_array_equal(back.x, r.x)
    assert [e.t for e in back.events] == [float(t) for t in r.events.t]
    assert main(["plot", str(out)]) == 0 and (out / "figures.png").exists()

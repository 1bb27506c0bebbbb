"""Trust: bounded runs, checkpoint and resume, crash-safe output, determinism, fuzzing."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import vecmech as vm
from texts import LONG
from vecmech.cli import main
from vecmech.scenario import Scenario


def cli(*args, **kw):
    return subprocess.run(
        [sys.executable, "-m", "vecmech", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=600,
        **kw,
    )


@pytest.mark.parametrize("method", ["euler", "euler-cromer", "verlet", "rk4", "rk45"])
def test_stopped_and_resumed_run_is_bit_identical(method):
    sc = Scenario.from_string(LONG.format(method=method, t_end=8.0))
    full = sc.prepare().run()
    first = sc.prepare()
    saved = {}

    def stop_at_137(run):
        if run.steps == 137:
            saved.update(run.state())
            return True
        return False

    first.step_hook = stop_at_137
    part = first.run()
    assert part.status == "interrupted" and part.steps == 137
    second = sc.prepare()
    second.restore(saved)
    done = second.run()
    assert done.summary() == full.summary()
    np.testing.assert_array_equal(done.x, full.x)
    np.testing.assert_array_equal(done.t, full.t)


def wait_for(path_glob, root, timeout=120):
    end = time.time() + timeout
    while time.time() < end:
        if list(Path(root).glob(path_glob)):
            return True
        time.sleep(0.05)
    return False


def test_sigkill_leaves_readable_chunks_and_resume_matches(tmp_path):
    scen = tmp_path / "long.toml"
    scen.write_text(LONG.format(method="rk45", t_end=600.0))
    ref = tmp_path / "ref"
    assert cli("run", scen, "--out", ref, "--checkpoint-every", 200, "--quiet").returncode == 0
    out = tmp_path / "killed"
    p = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "vecmech",
            "run",
            str(scen),
            "--out",
            str(out),
            "--checkpoint-every",
            "200",
            "--quiet",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    assert wait_for("checkpoints/ckpt-*.sha256", out)
    time.sleep(0.3)
    p.send_signal(signal.SIGKILL)
    p.wait()
    assert not (out / "summary.json").exists()  # it really died mid-way
    lines = (out / "trajectory.csv").read_text().splitlines()
    assert len(lines) > 100
    assert all(line.count(",") == 5 for line in lines[:-1])  # every completed row readable
    r = cli("resume", out, "--quiet")
    assert r.returncode == 0, r.stderr
    for name in ("trajectory.csv", "summary.json", "ledger.csv"):
        assert (out / name).read_bytes() == (ref / name).read_bytes(), name


@pytest.mark.parametrize("damage", ["truncate", "zero"])
def test_damaged_checkpoint_is_detected_and_the_last_good_one_used(tmp_path, damage):
    scen = tmp_path / "s.toml"
    scen.write_text(LONG.format(method="verlet", t_end=6.0))
    ref, out = tmp_path / "ref", tmp_path / "out"
    assert main(["run", str(scen), "--out", str(ref), "--quiet"]) == 0
    # interrupt after the run wrote checkpoints: run it in-process and stop via the hook
    sc = Scenario.from_file(scen)
    from vecmech.cli.session import Session

    run = sc.build().prepare()
    session = Session(out, "csv", scen.read_text(), ("steps", 100.0))
    session.start(run.problem)
    run.step_hook = lambda r: session.hook(r) or r.steps == 450
    run.run()
    cks = sorted((out / "checkpoints").glob("ckpt-*.npz"))
    assert [c.name for c in cks] == ["ckpt-000000000300.npz", "ckpt-000000000400.npz"]
    data = cks[-1].read_bytes()
    if damage == "truncate":
        cks[-1].write_bytes(data[:-100])
    else:
        cks[-1].write_bytes(data[:200] + bytes(len(data) - 200))
    r = cli("resume", out, "--quiet")
    assert r.returncode == 0
    assert "ckpt-000000000400.npz is unusable" in r.stderr and "checksum" in r.stderr
    assert (out / "trajectory.csv").read_bytes() == (ref / "trajectory.csv").read_bytes()
    # (the reference may have run on a compiled executor, the resumed run is the driver's)
    a, b = (json.loads((d / "summary.json").read_text()) for d in (out, ref))
    for s in (a, b):
        s.pop("engine")
    assert a == b


def test_no_checkpoint_is_a_clear_error(tmp_path):
    r = cli("resume", tmp_path)
    assert r.returncode == 2 and "no usable checkpoint" in r.stderr


def test_sigint_stops_cleanly_with_status_130(tmp_path):
    scen = tmp_path / "long.toml"
    scen.write_text(LONG.format(method="rk45", t_end=1e6))
    out = tmp_path / "o"
    p = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "vecmech",
            "run",
            str(scen),
            "--out",
            str(out),
            "--checkpoint-every",
            "500",
            "--quiet",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert wait_for("checkpoints/ckpt-*.sha256", out)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130
    assert "interrupted" in err and "Traceback" not in err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted"
    lines = (out / "trajectory.csv").read_text().splitlines()
    assert len(lines) - 1 == 2 * s["recorded_points"]  # two particles a row each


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


def test_same_scenario_gives_byte_identical_output(tmp_path, example):
    for k in (1, 2):
        assert (
            main(
                ["run", str(example("bouncing-ball")), "--out", str(tmp_path / f"r{k}"), "--quiet"]
            )
            == 0
        )
    for name in ("summary.json", "trajectory.csv", "ledger.csv"):
        assert (tmp_path / "r1" / name).read_bytes() == (tmp_path / "r2" / name).read_bytes()


def test_recording_cadence_never_changes_the_trajectory():
    base = LONG.format(method="verlet", t_end=5.0)
    a = Scenario.from_string(base.replace("record_every = 3", "record_every = 1")).run()
    b = Scenario.from_string(base.replace("record_every = 3", "record_every = 7")).run()
    assert a.steps == b.steps == 500 and len(b.t) == 73
    np.testing.assert_array_equal(a.x[:-1:7], b.x[:-1])
    np.testing.assert_array_equal(a.x[-1], b.x[-1])
    assert a.work == b.work


BAD_CLI = {
    "negative mass": ('mass = "1 kg"', "mass = -1"),
    "nan velocity": ("velocity = [8.0, 12.0]", "velocity = [nan, 12.0]"),
    "dt zero": ('dt = "0.05 s"', "dt = 0"),
    "unknown key": ('mass = "1 kg"', 'mass = "1 kg"\ncolour = "red"'),
    "wrong unit": ('mass = "1 kg"', 'mass = "1 m"'),
    "bad wind": ("force = [0.5, 0.0]", "force = [0.5]"),
}


@pytest.mark.parametrize("case", list(BAD_CLI))
def test_bad_input_writes_nothing(tmp_path, example, case):
    old, new = BAD_CLI[case]
    text = example("projectile").read_text()
    assert old in text
    f = tmp_path / "bad.toml"
    f.write_text(text.replace(old, new))
    r = cli("run", f, "--out", tmp_path / "o", "--checkpoint-every", "10")
    assert r.returncode == 2 and r.stdout == "" and r.stderr.count("\n") == 1
    assert not (tmp_path / "o").exists()


# -- properties ------------------------------------------------------------------------

coords = st.floats(-5, 5, allow_nan=False)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(st.tuples(coords, coords, coords, st.floats(0.1, 10)), min_size=2, max_size=6),
    st.sampled_from(["verlet", "rk4", "euler-cromer"]),
)
def test_pairwise_forces_keep_total_momentum(bodies, method):
    x = np.array([b[:3] for b in bodies])
    m = np.array([b[3] for b in bodies])
    assume(np.linalg.norm(x[0] - x[1]) > 0.1)  # the spring needs a direction
    s = vm.System.from_arrays(x, np.zeros_like(x), m)
    forces = [
        vm.NewtonianGravity(1.0, softening=0.5),
        vm.Spring(2.0, [s.names[0], s.names[1]], rest_length=1.0, damping=0.1),
    ]
    r = vm.simulate(s, forces, method=method, dt=1e-3, max_steps=200, record_every=50)
    p = r.momentum()
    scale = float(np.sum(m)) * max(1.0, float(np.abs(r.v).max()))
    assert np.abs(p - p[0]).max() <= 1e-12 * scale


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


@settings(max_examples=300, deadline=None)
@given(st.lists(st.sampled_from(PIECES), max_size=20), st.text(max_size=30))
def test_loader_raises_only_its_own_validation_error(pieces, noise):
    text = "".join(pieces) + noise
    try:
        Scenario.from_string(text)
    except vm.ValidationError:
        pass

"""Hardening: what a fuzzing campaign broke. Every malformed input ends in a result or a
one-line error naming a real field; no hang, no traceback, strict JSON, one writer per
run directory, stop signals honoured everywhere (the compiled loop too)."""

from __future__ import annotations

import copy
import fcntl
import json
import math
import os
import signal
import subprocess
import sys
import time
import tomllib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import vecmech as vm
from texts import LONG
from vecmech.cli import main
from vecmech.examples import example_names, example_text
from vecmech.scenario import Scenario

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


def cli(*args, timeout=120, **kw):
    return subprocess.run(
        [sys.executable, "-m", "vecmech", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        **kw,
    )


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


# -- hangs --------------------------------------------------------------------------------
def test_a_step_count_nobody_could_wait_for_is_refused_up_front(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(example_text("bouncing-ball").replace('dt = "0.03 s"', "dt = 1e-300"))
    r = cli("run", f)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.count("\n") == 1 and "1.8e+301 steps" in r.stderr and "max_steps" in r.stderr


BOX_1D = """
[simulation]
dimensions = 1
method = "verlet"
dt = 0.01
t_end = 10
{extra}
[[particles]]
name = "ball"
mass = 1
position = [1.0]
velocity = [{v}]
{forces}
[boundary]
min = [0.0]
max = [2.0]
"""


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


SLOW_FAN = """
[simulation]
dimensions = 2
method = "euler-cromer"
dt = 1e-9
max_steps = 10000000000
record = "ends"
[[launches]]
name = "shot"
mass = 1
speed = 15.0
angle = { from = "5 deg", to = "85 deg", count = 80 }
[[forces]]
kind = "uniform_gravity"
g = [0.0, -9.81]
[[events]]
name = "ground"
axis = "y"
freeze = true
"""


def _default_signals():
    # a child of a background job inherits SIGINT ignored, and Python then keeps
    # it ignored until vecmech installs its handler: give the child the defaults
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, signal.SIG_DFL)


def popen(args, env=None):
    return subprocess.Popen(
        [sys.executable, "-m", "vecmech", *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_default_signals,
        env=env,
    )


def catching_sigint(p, timeout=60.0):
    """Wait until the child has its own SIGINT handler (Python installs one as it
    starts; before that the default action kills it), as a user's Ctrl-C finds a
    started program. Linux: the caught-signals mask in /proc."""
    end = time.monotonic() + timeout
    while time.monotonic() < end and p.poll() is None:
        try:
            with open(f"/proc/{p.pid}/status") as f:
                caught = next(int(ln.split()[1], 16) for ln in f if ln.startswith("SigCgt:"))
        except (OSError, StopIteration):
            caught = 0
        if caught & (1 << (signal.SIGINT - 1)):
            return
        time.sleep(0.01)


def finish(p, timeout=240):
    """The stopped process's stderr; a process still running after ``timeout``
    seconds (the runs would take hours: a stop that does not work) is killed."""
    try:
        return p.communicate(timeout=timeout)[1]
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()


def start(args, out):
    p = popen(args)
    end = time.time() + 120
    while time.time() < end and not (out / ".vecmech.lock").exists():
        time.sleep(0.05)
    time.sleep(1.0)  # into the run
    return p


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_stop_signal_stops_the_compiled_loop(tmp_path, sig):
    f = tmp_path / "fan.toml"
    f.write_text(SLOW_FAN)
    out = tmp_path / "o"
    p = start(["run", f, "--out", out, "--quiet"], out)
    p.send_signal(sig)
    err = finish(p)  # (a kernel compiled cold can take a minute on a busy machine)
    assert p.returncode == 128 + sig and "Traceback" not in err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and s["steps"] == 0


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_sigterm_and_sighup_stop_like_sigint(tmp_path, sig):
    f = tmp_path / "long.toml"
    f.write_text(LONG.format(method="rk45", t_end=1e6))
    out = tmp_path / "o"
    p = start(["run", f, "--out", out, "--checkpoint-every", 500, "--quiet"], out)
    p.send_signal(sig)
    err = finish(p)
    assert p.returncode == 128 + sig and "Traceback" not in err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted"
    assert list((out / "checkpoints").glob("ckpt-*.npz"))  # resumable from there


def test_sigint_while_the_kernel_compiles_stops_the_run(tmp_path, example):
    """A short launch fan on an empty kernel cache: a Ctrl-C during the kernel's
    compilation (seconds) stops the run there, with the initial state, where the
    run would otherwise go on to finish once compiled."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "kernels")}
    out = tmp_path / "o"
    p = popen(["run", example("launch-fan"), "--out", out, "--quiet"], env)
    end = time.time() + 120
    while time.time() < end and not (out / ".vecmech.lock").exists():
        time.sleep(0.05)
    time.sleep(0.5)  # the kernel takes seconds to compile here
    p.send_signal(signal.SIGINT)
    err = finish(p)
    assert p.returncode == 130 and "Traceback" not in err
    assert "while its kernel was compiling" in err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and s["steps"] == 0


def test_sigint_while_loading_is_one_line(tmp_path):
    big = tmp_path / "big.toml"
    big.write_text(SLOW_FAN.replace("count = 80", "count = 3000000"))
    p = popen(["run", big])
    catching_sigint(p)
    time.sleep(0.4)
    p.send_signal(signal.SIGINT)
    err = finish(p)
    assert p.returncode == 130 and "Traceback" not in err and err.count("\n") <= 1


# -- tracebacks ---------------------------------------------------------------------------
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


def test_an_out_that_cannot_be_a_directory_is_one_line(tmp_path):
    (tmp_path / "file").write_text("x")
    r = cli("run", "projectile", "--out", tmp_path / "file")
    assert r.returncode == 2 and "not a directory" in r.stderr and r.stderr.count("\n") == 1
    r = cli("run", "projectile", "--out", "/dev/null/o")  # an I/O fault: exit 1
    assert r.returncode == 1 and "Traceback" not in r.stderr and r.stderr.count("\n") == 1


def test_a_byte_order_mark_is_not_a_statement():
    sc = Scenario.from_string("\ufeff" + example_text("projectile"))
    assert sc.build().system.names == ["ball"]


# -- output -------------------------------------------------------------------------------
def strict(text):
    def refuse(token):
        raise ValueError(f"not JSON: {token}")

    return json.loads(text, parse_constant=refuse)


def test_energies_past_float_range_are_refused_not_reported_as_null(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(example_text("bouncing-ball").replace('mass = "1 kg"', "mass = 1e308"))
    r = cli("run", f, "--json", "--out", tmp_path / "o")
    assert r.returncode == 2 and r.stdout == "" and r.stderr.count("\n") == 1
    assert "potential energy of 'gravity'" in r.stderr and not (tmp_path / "o").exists()


def test_json_is_strict_when_a_run_fails_with_huge_numbers(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(example_text("projectile").replace('dt = "0.05 s"', "dt = 1e308"))
    r = cli("run", f, "--json", "--out", tmp_path / "o")
    summary = strict((tmp_path / "o" / "summary.json").read_text())
    assert summary["status"] in ("failed", "terminated", "completed")
    if r.returncode == 0:
        strict(r.stdout)
        assert summary["energy"]["total"]["final"] is not None
    else:
        assert r.returncode == 1 and r.stderr.count("\n") == 1
        assert summary["status"] == "failed"


def test_one_writer_per_run_directory(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    with open(out / ".vecmech.lock", "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        fh.write("4242\n")
        fh.flush()
        r = cli("run", "projectile", "--out", out, "--force")
    assert r.returncode == 2 and "another vecmech (pid 4242)" in r.stderr
    assert sorted(p.name for p in out.iterdir()) == [".vecmech.lock"]


def test_the_lock_file_goes_when_the_run_ends(tmp_path):
    out = tmp_path / "o"
    assert main(["run", "projectile", "--out", str(out), "--quiet"]) == 0
    assert (out / "summary.json").exists() and not (out / ".vecmech.lock").exists()
    assert main(["run", "projectile", "--out", str(out), "--quiet"]) == 2  # still refused
    assert main(["run", "projectile", "--out", str(out), "--quiet", "--force"]) == 0
    assert not (out / ".vecmech.lock").exists()


def test_a_killed_resumable_directory_is_not_overwritten_without_force(tmp_path):
    out = tmp_path / "o"
    (out / "checkpoints").mkdir(parents=True)
    (out / "trajectory.csv").write_text("t,particle,x\n")
    r = cli("run", "projectile", "--out", out)
    assert r.returncode == 2 and "--force" in r.stderr
    assert (out / "trajectory.csv").read_text() == "t,particle,x\n"
    assert cli("run", "projectile", "--out", out, "--force").returncode == 0
    assert not (out / "checkpoints").exists()


@pytest.mark.parametrize("damage", ["shorten", "delete", "splice"])
def test_resume_rebuilds_a_damaged_trajectory_from_the_checkpoint(tmp_path, damage):
    f = tmp_path / "long.toml"
    f.write_text(LONG.format(method="rk45", t_end=300.0))
    ref = tmp_path / "ref"
    assert cli("run", f, "--out", ref, "--quiet").returncode == 0
    out = tmp_path / "o"
    p = start(["run", f, "--out", out, "--checkpoint-every", 300, "--quiet"], out)
    end = time.time() + 60
    while time.time() < end and not list((out / "checkpoints").glob("ckpt-*.sha256")):
        time.sleep(0.05)
    p.send_signal(signal.SIGKILL)
    p.communicate()
    traj = out / "trajectory.csv"
    if damage == "shorten":
        traj.write_bytes(traj.read_bytes()[: len(traj.read_bytes()) // 3])
    elif damage == "delete":
        traj.unlink()
    else:
        traj.write_bytes(traj.read_bytes() + b"0,sun,1,2,3,4\n" * 50)
    r = cli("resume", out, "--quiet")
    assert r.returncode == 0, r.stderr
    assert traj.read_bytes() == (ref / "trajectory.csv").read_bytes()
    assert b"\x00" not in traj.read_bytes()


def test_a_failing_run_prints_one_line_and_no_warnings(tmp_path):
    f = tmp_path / "s.toml"
    forces = '[[forces]]\nkind = "quadratic_drag"\nc = 1e300'
    f.write_text(BOX_1D.format(extra="", v=3.0, forces=forces).replace("[boundary]", "[x]"))
    f.write_text(f.read_text().split("[x]")[0])
    r = cli("run", f)
    assert r.returncode == 1
    assert r.stderr.count("\n") == 1 and "Warning" not in r.stderr, r.stderr


# -- the Python API -----------------------------------------------------------------------
def one():
    s = vm.System(2)
    s.add_particle("a", 1.0, [0, 0], [1, 0])
    return s


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: vm.System(2).add_particle("a", mass="1 kg"), "a.mass"),
        (lambda: vm.System(2).add_particle("a", mass=[1, 2]), "a.mass"),
        (lambda: vm.System(2).add_particle("a", 1.0, position=["x", "y"]), "a.position"),
        (lambda: vm.System.from_arrays(np.zeros((3, 2)), np.zeros((3, 2)), np.ones(2)), "mass"),
        (lambda: vm.UniformGravity("down"), "g"),
        (lambda: vm.simulate(one(), dt=0.1, t_end=1, boundary=vm.Box([-1, -1], [9, 9], "x")),
         "boundary.restitution"),
        (lambda: vm.simulate(one(), dt=0.1, max_steps=math.nan), "max_steps"),
        (lambda: vm.simulate(one(), dt=0.1, t_end=1, record_every=math.nan), "record_every"),
        (lambda: vm.simulate(one(), dt=0.1, max_steps=math.inf), "max_steps"),
        (lambda: vm.simulate(one(), dt=5e-324, t_end=1), "dt"),
        (lambda: vm.simulate(one(), None, dt=0.1, t_end=1), "forces"),
        (lambda: vm.simulate(one(), [lambda t, x, v, m: x], dt=0.1, t_end=1), "forces[0]"),
        (lambda: vm.simulate(one(), dt=0.1, t_end=1, boundary={"min": [0, 0]}), "boundary"),
    ],
)  # fmt: skip
def test_api_misuse_is_a_validation_error(call, field):
    with pytest.raises(vm.ValidationError) as err:
        call()
    assert err.value.field == field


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


def test_a_custom_potential_that_is_not_a_number_is_refused():
    nan = vm.Custom(lambda t, x, v, m: 0 * x, potential=lambda x, m: math.nan, name="u")
    with pytest.raises(vm.ValidationError, match="potential energy of 'u'"):
        vm.simulate(one(), [nan], dt=0.1, t_end=1)

    def later(x, m):
        return math.nan if x[0, 0] > 0.35 else 0.0

    with pytest.raises(vm.SimulationError, match="no longer finite") as err:
        vm.simulate(one(), [vm.Custom(lambda t, x, v, m: 0 * x, potential=later)], dt=0.1, t_end=1)
    assert err.value.result.status == "failed"


def test_duplicate_event_names_are_refused():
    text = example_text("projectile")
    ev = text[text.index("[[events]]") :]
    with pytest.raises(vm.ValidationError, match=r"events\[1\]\.name: duplicate event"):
        Scenario.from_string(text + "\n" + ev)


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

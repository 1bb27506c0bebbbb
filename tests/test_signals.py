"""Stop signals: Ctrl-C, SIGTERM and SIGHUP end a run cleanly at any moment (while
loading, compiling or stepping), with the exit status 128 + the signal."""

from __future__ import annotations

import json
import os
import signal
import time

import pytest

from helpers import catching_sigint, finish, popen, start, wait_for
from texts import LONG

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


def test_sigint_stops_cleanly_with_status_130(tmp_path):
    scen = tmp_path / "long.toml"
    scen.write_text(LONG.format(method="rk45", t_end=1e6))
    out = tmp_path / "o"
    p = popen(["run", scen, "--out", out, "--checkpoint-every", 500, "--quiet"])
    assert wait_for("checkpoints/ckpt-*.sha256", out)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130
    assert "interrupted" in err and "Traceback" not in err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted"
    lines = (out / "trajectory.csv").read_text().splitlines()
    assert len(lines) - 1 == 2 * s["recorded_points"]  # two particles a row each

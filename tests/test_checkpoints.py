"""Checkpoints and resume: bit-identical resumes, damaged checkpoints, crash-safe
trajectories, and run directories a resume may not overwrite."""

from __future__ import annotations

import json
import signal
import time

import numpy as np
import pytest

from helpers import cli, popen, start, wait_for
from texts import LONG
from vecmech.cli import main
from vecmech.scenario import Scenario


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


def test_sigkill_leaves_readable_chunks_and_resume_matches(tmp_path):
    scen = tmp_path / "long.toml"
    scen.write_text(LONG.format(method="rk45", t_end=600.0))
    ref = tmp_path / "ref"
    assert cli("run", scen, "--out", ref, "--checkpoint-every", 200, "--quiet").returncode == 0
    out = tmp_path / "killed"
    p = popen(["run", scen, "--out", out, "--checkpoint-every", 200, "--quiet"])
    assert wait_for("checkpoints/ckpt-*.sha256", out)
    time.sleep(0.3)
    p.send_signal(signal.SIGKILL)
    p.communicate()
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

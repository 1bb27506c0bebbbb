"""The `vecmech` command: output contract, exit status, files, one writer per run
directory, and bad input that writes nothing."""

from __future__ import annotations

import csv
import fcntl
import json
import os
import stat
import subprocess
import sys

import numpy as np
import pytest

from helpers import cli
from texts import BOX_1D
from vecmech.cli import main
from vecmech.examples import example_text


def run_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "vecmech", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_run_json_summary_has_the_contract_keys(example):
    p = run_cli("run", example("projectile"), "--json")
    assert p.returncode == 0, p.stderr
    s = json.loads(p.stdout)
    for key in (
        "status",
        "message",
        "t",
        "steps",
        "nfev",
        "method",
        "recorded_points",
        "particles",
        "events",
        "contacts",
        "energy",
        "momentum",
        "angular_momentum",
        "work",
        "work_residual",
    ):
        assert key in s
    assert s["status"] == "terminated"
    assert s["recorded_points"] == 49
    assert round(s["energy"]["kinetic"]["final"], 2) == 108.95
    assert round(s["work"]["wind"], 2) == 10.34
    assert s["particles"][0]["name"] == "ball"
    ev = s["events"][0]
    assert set(ev) >= {"name", "t", "particle", "position", "velocity"}
    assert isinstance(s["angular_momentum"]["final"], float)  # a scalar z in 2-D


def test_run_out_writes_summary_and_trajectory(tmp_path, example):
    out = tmp_path / "run"
    assert main(["run", str(example("bouncing-ball")), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    with open(out / "trajectory.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "particle", "x", "y", "vx", "vy"]
    assert len(rows) - 1 == summary["recorded_points"]
    last = rows[-1]
    # full precision: the last row is exactly the final state of the summary
    assert [float(v) for v in last[2:4]] == summary["particles"][0]["position"]
    assert summary["contacts"] and {
        "t",
        "particle",
        "wall",
        "velocity_before",
        "velocity_after",
    } <= set(summary["contacts"][0])
    # a second run into the same directory is refused unless --force
    assert main(["run", str(example("bouncing-ball")), "--out", str(out)]) == 2
    assert main(["run", str(example("bouncing-ball")), "--out", str(out), "--force"]) == 0


def test_record_every_and_one_dimension(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text("""
[simulation]
dimensions = 1
method = "rk4"
dt = 0.1
t_end = 1.05
record_every = 3
[[particles]]
name = "p"
mass = 1
position = [0]
velocity = [1]
""")
    p = run_cli("run", f, "--json", "--out", tmp_path / "o")
    s = json.loads(p.stdout)
    # t = 0, steps 3, 6, 9, and the final (shortened) step 11 at t = 1.05
    assert s["recorded_points"] == 5
    assert s["t"] == pytest.approx(1.05)
    assert s["angular_momentum"] is None
    header = (tmp_path / "o" / "trajectory.csv").read_text().splitlines()[0]
    assert header == "t,particle,x,vx"


def test_invalid_scenario_is_one_line_exit_2_nothing_written(tmp_path, example):
    f = tmp_path / "bad.toml"
    f.write_text(example("projectile").read_text().replace('mass = "1 kg"', "mass = -1"))
    out = tmp_path / "out"
    p = run_cli("run", f, "--json", "--out", out)
    assert p.returncode == 2
    assert p.stdout == ""
    assert p.stderr.count("\n") == 1 and "particles[0].mass" in p.stderr
    assert "Traceback" not in p.stderr
    assert not out.exists()


def test_bad_arguments_are_one_line_exit_2(tmp_path):
    p = run_cli("run")
    assert p.returncode == 2 and p.stderr.count("\n") == 1
    p = run_cli("run", tmp_path / "missing.toml")
    assert p.returncode == 2 and "cannot read" in p.stderr and p.stderr.count("\n") == 1


def test_simulation_failure_is_exit_1(tmp_path):
    f = tmp_path / "blowup.toml"
    # unsoftened head-on fall: the bodies meet exactly and the state turns non-finite
    f.write_text("""
[simulation]
dimensions = 1
method = "euler"
dt = 0.25
max_steps = 100
[[particles]]
name = "a"
mass = 1
position = [-1]
velocity = [2]
[[particles]]
name = "b"
mass = 1
position = [1]
velocity = [-2]
[[forces]]
kind = "spring"
k = 0
between = ["a", "b"]
rest_length = 1
""")
    out = tmp_path / "o"
    p = run_cli("run", f, "--out", out)
    assert p.returncode == 1
    assert "simulation failed" in p.stderr and "zero length" in p.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed"


def test_examples_list_and_print(capsys):
    assert main(["examples"]) == 0
    listing = capsys.readouterr().out.splitlines()
    assert len(listing) >= 8 and any(line.startswith("projectile") for line in listing)
    assert main(["examples", "kepler"]) == 0
    assert "[simulation]" in capsys.readouterr().out
    assert main(["examples", "nope"]) == 2


def test_printed_summary(capsys, example):
    assert main(["run", str(example("launch-fan"))]) == 0
    out = capsys.readouterr().out
    assert "every particle was frozen" in out and "more particles" in out
    error = out.split("numerical energy error (J): ")[1]
    assert np.isfinite(float(error.split("final ")[1].split(";")[0]))


@pytest.mark.parametrize("fmt", ["csv", "npz", "parquet"])
def test_formats_round_trip_through_plot(tmp_path, example, fmt):
    from vecmech.result import load_run
    from vecmech.scenario import Scenario

    out = tmp_path / fmt
    assert (
        main(["run", str(example("two-body")), "--out", str(out), "--format", fmt, "--quiet"]) == 0
    )
    assert (out / f"trajectory.{fmt}").exists() and (out / "ledger.csv").exists()
    back = load_run(out)
    ref = Scenario.from_file(example("two-body")).run()
    np.testing.assert_array_equal(back.x, ref.x)
    np.testing.assert_array_equal(back.t, ref.t)
    assert back.work == pytest.approx(ref.work, rel=1e-15)
    assert back.work_residual == pytest.approx(ref.work_residual, rel=1e-12, abs=1e-15)
    assert main(["plot", str(out)]) == 0
    assert (out / "figures.png").stat().st_size > 10_000


def test_run_plot_in_one_go(tmp_path, example):
    out = tmp_path / "o"
    p = run_cli("run", example("bouncing-ball"), "--out", out, "--plot")
    assert p.returncode == 0, p.stderr
    assert (out / "figures.png").exists()
    assert main(["run", str(example("bouncing-ball")), "--plot"]) == 2  # needs --out


def test_no_progress_bar_when_piped(example):
    p = run_cli("run", example("kepler"))
    # (on a machine where the kernel is not compiled yet, the two lines that say so)
    notes = ("vecmech: compiling the whole-system kernels", "vecmech: compiled in ")
    assert p.returncode == 0
    assert all(line.startswith(notes) for line in p.stderr.splitlines())


def test_rounding_is_printed_as_zero_and_counts_agree_with_their_nouns(capsys):
    # the cradle's first ball ends at -3e-19 m and at rest, to rounding
    assert main(["run", "newtons-cradle", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "ball1  x = (0, 0) m   v = (0, 0) m/s" in out
    assert "ball5  x = (0.56, 0) m   v = (1, 0) m/s" in out
    assert "4 collisions, last at" in out
    assert main(["run", "bouncing-ball", "--quiet"]) == 0
    assert " wall contacts, last at" in capsys.readouterr().out


def strict(text):
    def refuse(token):
        raise ValueError(f"not JSON: {token}")

    return json.loads(text, parse_constant=refuse)


BAD_CLI = {
    "negative mass": ('mass = "1 kg"', "mass = -1"),
    "nan velocity": ("velocity = [8.0, 12.0]", "velocity = [nan, 12.0]"),
    "dt zero": ('dt = "0.05 s"', "dt = 0"),
    "unknown key": ('mass = "1 kg"', 'mass = "1 kg"\ncolour = "red"'),
    "wrong unit": ('mass = "1 kg"', 'mass = "1 m"'),
    "bad wind": ("force = [0.5, 0.0]", "force = [0.5]"),
}


def test_summary_json_has_the_mode_of_every_other_output(tmp_path, example):
    out = tmp_path / "o"
    old = os.umask(0o022)
    try:
        assert main(["run", str(example("projectile")), "--out", str(out), "--quiet"]) == 0
    finally:
        os.umask(old)
    modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in out.iterdir() if p.is_file()}
    assert modes["summary.json"] == 0o644
    assert set(modes.values()) == {0o644}, modes


def test_run_accepts_a_built_in_example_name(capsys):
    assert main(["run", "projectile", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["recorded_points"] == 49
    assert main(["run", "projectil"]) == 2
    assert "vecmech examples" in capsys.readouterr().err


def test_an_out_that_cannot_be_a_directory_is_one_line(tmp_path):
    (tmp_path / "file").write_text("x")
    r = cli("run", "projectile", "--out", tmp_path / "file")
    assert r.returncode == 2 and "not a directory" in r.stderr and r.stderr.count("\n") == 1
    r = cli("run", "projectile", "--out", "/dev/null/o")  # an I/O fault: exit 1
    assert r.returncode == 1 and "Traceback" not in r.stderr and r.stderr.count("\n") == 1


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


def test_a_failing_run_prints_one_line_and_no_warnings(tmp_path):
    f = tmp_path / "s.toml"
    forces = '[[forces]]\nkind = "quadratic_drag"\nc = 1e300'
    f.write_text(BOX_1D.format(extra="", v=3.0, forces=forces).replace("[boundary]", "[x]"))
    f.write_text(f.read_text().split("[x]")[0])
    r = cli("run", f)
    assert r.returncode == 1
    assert r.stderr.count("\n") == 1 and "Warning" not in r.stderr, r.stderr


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

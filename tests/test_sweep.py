"""Sweeps: batch equals per-run, optima, Dask clusters equal serial, restart skips."""

from __future__ import annotations

import json
import math
import socket
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

import vecmech as vm
from vecmech.cli import main
from vecmech.sweep import parse_spec, sweep

G = 9.81

LAUNCH = {
    "simulation": {"dimensions": 2, "method": "verlet", "dt": 0.02, "max_steps": 10000},
    "particles": [
        {"name": "ball", "mass": 1.0, "position": [0.0, 0.0], "speed": "15 m/s", "angle": "45 deg"}
    ],
    "forces": [
        {"kind": "uniform_gravity", "name": "gravity", "g": [0.0, -G]},
        {"kind": "constant", "name": "wind", "force": [0.0, 0.0]},
    ],
    "events": [
        {"name": "ground", "axis": "y", "value": 0.0, "direction": "down", "terminal": True}
    ],
}

SPRING = """
[simulation]
dimensions = 1
method = "rk4"
dt = 0.01
t_end = 5.0
record_every = 50
[[particles]]
name = "bob"
mass = 1.0
position = [1.0]
[[forces]]
kind = "spring"
name = "spring"
particle = "bob"
anchor = [0.0]
k = 4.0
damping = 0.1
"""


def same(a, b):
    cols = sorted(set(a.columns) | set(b.columns))
    pd.testing.assert_frame_equal(
        a.reindex(columns=cols), b.reindex(columns=cols), check_exact=False, rtol=1e-12, atol=1e-12
    )


def test_parse_spec():
    assert parse_spec("1:3:3") == [1.0, 2.0, 3.0]
    assert parse_spec("5deg:85deg:3") == ["5.0 deg", "45.0 deg", "85.0 deg"]
    assert parse_spec("0.1, 0.2") == [0.1, 0.2]
    assert parse_spec("10 ms,20 ms") == ["10.0 ms", "20.0 ms"]
    with pytest.raises(vm.ValidationError, match="count"):
        parse_spec("1:2:x")


def test_launch_sweep_batch_equals_runs_one_by_one():
    params = {"particles.ball.angle": "5deg:85deg:17", "particles.ball.speed": "10:20:3"}
    batch = sweep(LAUNCH, params)
    assert batch.attrs["mode"] == "batch" and len(batch) == 51
    one_by_one = sweep(LAUNCH, params, client="serial", batch=False)
    assert one_by_one.attrs["mode"] == "serial"
    same(batch, one_by_one)
    # and each row is the plain run of that scenario
    row = batch.iloc[7]
    s = vm.System(2)
    th = math.radians(row["particles.ball.angle"])
    sp = row["particles.ball.speed"]
    s.add_particle("ball", 1.0, [0, 0], [sp * math.cos(th), sp * math.sin(th)])
    r = vm.simulate(
        s,
        [vm.UniformGravity([0, -G])],
        method="verlet",
        dt=0.02,
        max_steps=10000,
        events=[vm.Plane("ground", "y", 0.0, terminal=True)],
    )
    assert row["range"] == pytest.approx(r.x[-1, 0, 0], rel=1e-14)
    assert row["flight_time"] == pytest.approx(r.t[-1], rel=1e-14)


def test_no_wind_optimum_is_45_degrees():
    df = sweep(LAUNCH, {"particles.ball.angle": "5deg:85deg:81"}, maximize="range")
    opt = df.attrs["optimum"]
    assert opt["params"]["particles.ball.angle"] == pytest.approx(45.0, abs=1e-6)
    assert opt["grid_best"]["particles.ball.angle"] == 45.0
    assert opt["value"] == pytest.approx(15.0**2 / G, rel=1e-12)
    assert opt["evaluations"] > 0


def test_windy_optimum_matches_the_closed_form():
    base = json.loads(json.dumps(LAUNCH))
    base["forces"][1]["force"] = [2.0, 0.0]
    df = sweep(base, {"particles.ball.angle": "5deg:85deg:81"}, maximize="range")
    best = math.degrees(0.5 * (math.pi - math.atan(G / 2.0)))
    assert df.attrs["optimum"]["params"]["particles.ball.angle"] == pytest.approx(best, abs=1e-6)


def test_two_parameters_with_nelder_mead(tmp_path):
    base = json.loads(json.dumps(LAUNCH))
    df = sweep(
        base,
        {"particles.ball.angle": "30deg:60deg:7", "forces.wind.force[0]": "0:2:3"},
        minimize="flight_time",
        client="serial",
        out=tmp_path,
    )
    opt = df.attrs["optimum"]
    assert opt["method"] == "Nelder-Mead"
    # the shortest flight in the box: the flattest angle (any wind)
    assert opt["params"]["particles.ball.angle"] == pytest.approx(30.0, abs=1e-4)
    assert opt["value"] == pytest.approx(2 * 15 * 0.5 / G, rel=1e-6)
    assert (tmp_path / "sweep.png").stat().st_size > 5000
    meta = json.loads((tmp_path / "sweep.json").read_text())
    assert meta["runs"] == 21 and meta["optimum"]["metric"] == "flight_time"


def test_failed_run_is_a_row_not_a_lost_sweep(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(SPRING)
    df = sweep(f, {"forces.spring.damping": [0.1, -1.0, 0.2]}, client="serial")
    assert list(df["status"]) == ["completed", "failed", "completed"]
    assert "damping" in df.loc[1, "error"]


def test_bad_paths_name_the_problem(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(SPRING)
    with pytest.raises(vm.ValidationError, match="did you mean 'spring'"):
        sweep(f, {"forces.sprng.k": [1.0]}, client="serial")
    with pytest.raises(vm.ValidationError, match="did you mean 'damping'"):
        sweep(f, {"forces.spring.dampng": [1.0]}, client="serial")


def test_local_cluster_of_two_processes_equals_serial(tmp_path):
    from dask.distributed import Client, LocalCluster

    f = tmp_path / "s.toml"
    f.write_text(SPRING)
    params = {"forces.spring.damping": "0:1:9", "forces.spring.k": "1,4"}
    serial = sweep(f, params, client="serial")
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
        ) as cluster,
        Client(cluster) as client,
    ):
        dist = sweep(f, params, client=client, chunk_size=3)
    assert dist.attrs["mode"] == "dask"
    same(serial, dist)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_real_scheduler_and_two_workers_equal_serial(tmp_path):
    from dask.distributed import Client

    f = tmp_path / "s.toml"
    f.write_text(SPRING)
    params = {"forces.spring.damping": "0:1:6"}
    serial = sweep(f, params, client="serial")
    port = free_port()
    addr = f"tcp://127.0.0.1:{port}"
    procs = [
        subprocess.Popen(
            [
                sys.executable,
                "-m",
                "distributed.cli.dask_scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                str(port),
                "--dashboard-address",
                ":0",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    ]
    try:
        time.sleep(2)
        for _ in range(2):
            procs.append(
                subprocess.Popen(
                    [
                        sys.executable,
                        "-m",
                        "distributed.cli.dask_worker",
                        addr,
                        "--nworkers",
                        "1",
                        "--nthreads",
                        "1",
                        "--dashboard-address",
                        ":0",
                        "--host",
                        "127.0.0.1",
                    ],
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                )
            )
        with Client(addr, timeout=60) as c:
            c.wait_for_workers(2, timeout=120)
            assert len(c.scheduler_info()["workers"]) == 2
        remote = sweep(f, params, scheduler=addr, chunk_size=2)
        assert remote.attrs["mode"] == "dask"
        same(serial, remote)
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            p.wait(timeout=30)


def test_killed_sweep_restarts_where_it_stopped(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(SPRING)  # (40 runs of about 0.2 s: the kill comes seconds before the end)
    out = tmp_path / "out"
    p = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "vecmech",
            "sweep",
            str(f),
            "--param",
            "forces.spring.damping=0:1:40",
            "--serial",
            "--out",
            str(out),
            "--quiet",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    end = time.time() + 120
    while time.time() < end and len(list((out / "chunks").glob("runs-*.json"))) < 5:
        time.sleep(0.05)
    p.kill()
    p.wait()
    done = len(list((out / "chunks").glob("runs-*.json")))
    assert 5 <= done < 40 and not (out / "sweep.json").exists()
    df = sweep(f, {"forces.spring.damping": "0:1:40"}, client="serial", out=out)
    assert df.attrs["skipped"] >= done - 1 and len(df) == 40
    fresh = sweep(f, {"forces.spring.damping": "0:1:40"}, client="serial")
    same(df, fresh)
    assert json.loads((out / "sweep.json").read_text())["skipped_already_done"] >= 5


def test_cli_sweep_writes_outputs(tmp_path, capsys):
    from vecmech.cli import main

    f = tmp_path / "l.toml"
    f.write_text("""
[simulation]
dimensions = 2
method = "verlet"
dt = 0.02
max_steps = 10000
[[particles]]
name = "ball"
mass = 1.0
speed = "15 m/s"
angle = "45 deg"
[[forces]]
kind = "uniform_gravity"
g = [0.0, -9.81]
[[events]]
name = "ground"
axis = "y"
terminal = true
""")
    assert (
        main(
            [
                "sweep",
                str(f),
                "--param",
                "particles.ball.angle=5deg:85deg:9",
                "--maximize",
                "range",
                "--out",
                str(tmp_path / "o"),
                "--quiet",
            ]
        )
        == 0
    )
    printed = capsys.readouterr().out
    assert " range (m) " in printed and "maximize range: 2" in printed
    assert printed.split("maximize range: ")[1].split(" at ")[0].endswith(" m")
    runs = pd.read_csv(tmp_path / "o" / "runs.csv")
    assert len(runs) == 9 and np.all(runs["status"] == "terminated")
    assert (tmp_path / "o" / "runs.parquet").exists()
    assert main(["sweep", str(f), "--param", "nope.x=1"]) == 2


def test_metrics_take_names_and_named_functions(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(SPRING)
    params = {"forces.spring.damping": [0.1, 0.2]}

    def peak(result):
        return float(np.abs(result.x[:, 0, 0]).max())

    plain = sweep(f, params, client="serial")
    named = sweep(f, params, client="serial", metrics=["energy_error", "t_final", peak])
    same(plain, named.drop(columns="peak"))
    assert np.all(named["peak"] > 0)
    with pytest.raises(vm.ValidationError, match=r"metrics\[1\]: unknown metric 'flight_tme'; "
                       "did you mean 'flight_time'"):  # fmt: skip
        sweep(f, params, client="serial", metrics=["range", "flight_tme"])
    with pytest.raises(vm.ValidationError, match=r"metrics\[0\]: .*a lambda has no name"):
        sweep(f, params, client="serial", metrics=[lambda r: 1.0])


def test_a_small_sweep_that_cannot_batch_runs_here_not_on_a_new_cluster(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(SPRING)
    df = sweep(f, {"forces.spring.damping": [0.1, 0.2, 0.3]})
    assert df.attrs["mode"] == "serial" and len(df) == 3
    same(df, sweep(f, {"forces.spring.damping": [0.1, 0.2, 0.3]}, client="serial"))


def test_a_finished_sweep_read_back_names_how_it_ran(tmp_path):
    out = tmp_path / "out"
    params = {"particles.ball.angle": "30deg:60deg:4"}
    first = sweep(LAUNCH, params, out=out)
    again = sweep(LAUNCH, params, out=out)
    assert first.attrs["mode"] == again.attrs["mode"] == "batch"
    assert again.attrs["computed"] == 0


def test_the_library_names_its_parameters_and_the_command_line_its_flags(capsys):
    from vecmech.cli import main

    with pytest.raises(vm.ValidationError, match=r"^maximize: give maximize or minimize, not"):
        sweep(LAUNCH, {"particles.ball.angle": ["30 deg"]}, maximize="range", minimize="range")
    with pytest.raises(vm.ValidationError, match=r"^params: a range is start:stop:count"):
        sweep(LAUNCH, {"particles.ball.angle": "1:2"})
    args = ["sweep", "launch", "--param", "particles.ball.angle=1:2", "--quiet"]
    assert main(args) == 2
    assert "--param: a range is start:stop:count" in capsys.readouterr().err


def test_a_sweep_resumes_only_into_its_own_directory(tmp_path, capsys):
    out = tmp_path / "s"
    first = sweep(LAUNCH, {"particles.ball.angle": "5deg:85deg:9"}, client="serial", out=out)
    assert first.attrs["computed"] == 9 and first.attrs["skipped"] == 0
    again = sweep(LAUNCH, {"particles.ball.angle": "5deg:85deg:9"}, client="serial", out=out)
    assert again.attrs["computed"] == 0 and again.attrs["skipped"] == 9
    pd.testing.assert_frame_equal(first, again)
    # other values, another count, another scenario: each refused, nothing touched
    for params, base in (
        ({"particles.ball.angle": "20deg:60deg:9"}, LAUNCH),
        ({"particles.ball.angle": "10deg:80deg:8"}, LAUNCH),
        (
            {"particles.ball.angle": "5deg:85deg:9"},
            {**LAUNCH, "simulation": {**LAUNCH["simulation"], "dt": 0.01}},
        ),
    ):
        with pytest.raises(vm.ValidationError, match=r"^out: .*different sweep.*force=True"):
            sweep(base, params, client="serial", out=out)  # (the library's own names)
    # force=True starts the new sweep afresh, with the right labels and optimum
    fresh = sweep(
        LAUNCH, {"particles.ball.angle": "20deg:60deg:9"}, client="serial", out=out, force=True
    )
    assert fresh.attrs["computed"] == 9 and fresh.attrs["skipped"] == 0
    alone = sweep(LAUNCH, {"particles.ball.angle": "20deg:60deg:9"}, client="serial")
    pd.testing.assert_frame_equal(fresh, alone)


def test_cli_sweep_refuses_another_sweep_and_counts_what_it_reused(tmp_path, capsys):
    f = tmp_path / "l.toml"
    f.write_text(
        "[simulation]\ndimensions = 2\nmethod = 'verlet'\ndt = 0.02\nmax_steps = 10000\n"
        "[[particles]]\nname = 'ball'\nmass = 1.0\nspeed = '15 m/s'\nangle = '45 deg'\n"
        "[[forces]]\nkind = 'uniform_gravity'\ng = [0.0, -9.81]\n"
        "[[events]]\nname = 'ground'\naxis = 'y'\nterminal = true\n"
    )
    out = str(tmp_path / "o")
    args = ["sweep", str(f), "--out", out, "--quiet", "--maximize", "range"]
    assert main([*args, "--param", "particles.ball.angle=5deg:85deg:9"]) == 0
    assert "9 runs: 9 computed" in capsys.readouterr().out
    assert main([*args, "--param", "particles.ball.angle=5deg:85deg:9"]) == 0
    assert "0 computed" in (text := capsys.readouterr().out) and "9 reused" in text
    assert main([*args, "--param", "particles.ball.angle=20deg:60deg:9"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "different sweep" in err and "--force" in err
    assert main([*args, "--param", "particles.ball.angle=10deg:80deg:8"]) == 2
    capsys.readouterr()
    assert main([*args, "--param", "particles.ball.angle=20deg:60deg:41", "--force"]) == 0
    opt = json.loads((tmp_path / "o" / "sweep.json").read_text())["optimum"]
    assert opt["params"]["particles.ball.angle"] == pytest.approx(45.0, abs=1e-4)


def test_a_sweep_will_not_take_over_a_directory_that_holds_something_else(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    with pytest.raises(vm.ValidationError, match="not empty"):
        sweep(LAUNCH, {"particles.ball.angle": ["30 deg", "60 deg"]}, client="serial", out=out)
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]

"""What a new user meets first: sweeps that resume only themselves, file modes, the demo's
output directory, built-in names on the command line, plots of every particle, a short repr."""

from __future__ import annotations

import json
import os
import stat

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

import vecmech as vm
from vecmech import plot
from vecmech.cli import main
from vecmech.examples import example_path
from vecmech.sweep import sweep

LAUNCH = {
    "simulation": {"dimensions": 2, "method": "verlet", "dt": 0.02, "max_steps": 10000},
    "particles": [{"name": "ball", "mass": 1.0, "speed": "15 m/s", "angle": "45 deg"}],
    "forces": [{"kind": "uniform_gravity", "name": "gravity", "g": [0.0, -9.81]}],
    "events": [{"name": "ground", "axis": "y", "value": 0.0, "terminal": True}],
}


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


# -- sweeps resume only the identical sweep ----------------------------------------------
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


# -- files and directories ------------------------------------------------------------------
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


def test_demo_refuses_an_existing_directory_without_force(tmp_path, capsys):
    out = tmp_path / "demo"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    assert main(["demo", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--force" in err
    assert [p.name for p in out.iterdir()] == ["keep.txt"]


def test_run_accepts_a_built_in_example_name(capsys):
    assert main(["run", "projectile", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["recorded_points"] == 49
    assert main(["run", "projectil"]) == 2
    assert "vecmech examples" in capsys.readouterr().err


# -- plots and the repr -----------------------------------------------------------------------
def test_trajectory_draws_every_particle_of_a_fan():
    from vecmech.scenario import Scenario

    r = Scenario.from_file(example_path("launch-fan")).run()
    assert len(r.names) == 80
    ax = plot.trajectory(r)
    (paths,) = ax.collections[:1]
    assert len(paths.get_segments()) == 80
    np.testing.assert_array_equal(paths.get_segments()[79], r.x[:, 79, :2])


def test_velocity_arrows_share_one_scale_with_a_key():
    from vecmech.scenario import Scenario

    r = Scenario.from_file(example_path("kepler")).run()
    ax = plot.trajectory(r)
    (q,) = [c for c in ax.collections if isinstance(c, matplotlib.quiver.Quiver)]
    speeds = np.hypot(q.U, q.V)
    sun = r.names.index("sun")
    # one scale: arrow length in data units is speed / scale for every arrow
    assert q.scale_units == "xy" and q.scale > 0
    n = len(r.names)
    assert speeds.reshape(-1, n)[:, sun].max() < 1e-6 * speeds.max()
    keys = [a for a in ax.get_children() if isinstance(a, matplotlib.quiver.QuiverKey)]
    assert len(keys) == 1 and "m/s" in keys[0].text.get_text()


def test_result_repr_is_short():
    from vecmech.scenario import Scenario

    r = Scenario.from_file(example_path("launch-fan")).run()
    text = repr(r)
    assert len(text) < 300 and "\n" not in text
    assert text.startswith("<Result completed") and "80 particles" in text
    assert "80 events" in text and f"{r.steps} steps" in text

"""`vecmech demo`: every figure, the animations, summary.json against the chapter and the
closed forms, and a page that references only files that exist."""

from __future__ import annotations

import json
import math
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from PIL import Image

from vecmech.cli import main

G = 9.81


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    env = {**os.environ, "PYTHONWARNINGS": "error", "MPLBACKEND": "Agg"}
    p = subprocess.run(
        [sys.executable, "-W", "error", "-m", "vecmech", "demo", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
    )
    assert p.returncode == 0, p.stderr
    return out, p


def test_demo_prints_a_table_and_no_warnings(demo):
    _, p = demo
    assert p.stderr == ""  # no warnings, no log noise
    assert "quantity" in p.stdout and "108.95" in p.stdout and "45.5" in p.stdout


def test_figures_are_real_pictures(demo):
    out, _ = demo
    summary = json.loads((out / "summary.json").read_text())
    assert len(summary["figures"]) >= 8
    for name in summary["figures"]:
        img = np.asarray(Image.open(out / name).convert("L"), dtype=float)
        assert img.shape[0] > 300 and img.shape[1] > 500, name
        assert img.std() > 10, f"{name} looks blank"
        assert (img < 128).mean() > 0.005, f"{name} has almost no ink"


def test_four_animations(demo):
    out, _ = demo
    for name in ("projectile.gif", "bouncing-ball.gif", "two-body.gif", "hard-disks.gif"):
        with Image.open(out / name) as im:
            assert im.n_frames >= 20, name
            assert im.size[0] > 200


def test_summary_has_the_chapter_numbers(demo):
    out, _ = demo
    s = json.loads((out / "summary.json").read_text())
    ch = s["projectile"]["chapter_method"]
    assert ch["trajectory_points"] == 49
    assert f"{ch['max_height_m']:.2f}" == "7.04"
    assert f"{ch['max_height_at_x_m']:.2f}" == "9.98"
    assert f"{ch['final_kinetic_energy_J']:.2f}" == "108.95"
    assert f"{ch['wind_work_J']:.2f}" == "10.34"
    nw = s["launch"]["no_wind"]
    assert f"{nw['grid_best_angle_deg']:.1f}" == "45.5"
    assert f"{nw['grid_best_range_m']:.2f}" == "22.92"
    for key in ("straight_J", "via_C_J", "random_waypoints_J"):
        assert f"{s['work_paths'][key]:.4f}" == "15.0000"


def test_summary_exact_numbers_equal_closed_forms(demo):
    out, _ = demo
    s = json.loads((out / "summary.json").read_text())
    ex = s["projectile"]["exact_landing"]
    T = 2 * 12.0 / G
    assert ex["closed_form"]["t_s"] == pytest.approx(T, rel=1e-15)
    assert ex["verlet"]["t_s"] == pytest.approx(T, rel=1e-12)
    assert ex["verlet"]["range_m"] == pytest.approx(8 * T + 0.25 * T**2, rel=1e-12)
    assert ex["rk45"]["range_m"] == pytest.approx(8 * T + 0.25 * T**2, rel=1e-9)
    assert s["launch"]["no_wind"]["exact_best_angle_deg"] == pytest.approx(45.0, abs=1e-6)
    assert s["launch"]["no_wind"]["exact_best_range_m"] == pytest.approx(15**2 / G, rel=1e-12)
    w = s["launch"]["wind_2_N"]
    assert w["closed_form_best_angle_deg"] == pytest.approx(
        math.degrees(0.5 * (math.pi - math.atan(G / 2.0))), rel=1e-14
    )
    assert w["exact_best_angle_deg"] == pytest.approx(w["closed_form_best_angle_deg"], abs=1e-5)
    ex = s["exercises"]
    assert ex["easy_1"]["net_force_N"] == [1.0, 2.0]
    assert ex["easy_2"]["work_J"] == 11.0 and ex["easy_2"]["z_part_sign"] == "negative"
    assert ex["medium_2"]["torque_Nm"] == [0.0, 0.0, 15.0]
    assert ex["medium_1"]["max_error_m"]["verlet"] < 1e-12
    assert ex["hard"]["momentum_max_change"] < 1e-14
    orders = s["integrators"]["measured_order"]
    for m, o in {"euler": 1, "euler-cromer": 1, "verlet": 2, "forest-ruth": 4, "rk4": 4}.items():
        assert orders[m] == pytest.approx(o, abs=0.1)
    elastic = s["bouncing_ball"]["1.0"]["Verlet, exact contacts"]
    assert abs(elastic["energy_final_J"] - elastic["energy_initial_J"]) < 1e-10


def test_page_references_only_files_that_exist(demo):
    out, _ = demo
    page = (out / "index.html").read_text()
    refs = re.findall(r'(?:src|href)="([^"]+)"', page)
    assert len(refs) >= 12
    for ref in refs:
        assert (out / ref).is_file(), ref
    s = json.loads((out / "summary.json").read_text())
    for name in s["figures"] + s["animations"]:
        assert name in refs
    assert "108.95" in page and "22.92" in page


def test_readme_figure_exists():
    from pathlib import Path

    root = Path(__file__).parent.parent
    readme = (root / "README.md").read_text()
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", readme)
    assert images
    for img in images:
        assert (root / img).is_file(), img


def test_sections_compute_without_drawing():
    """A section returns its numbers and the data of its figures; plotting is the
    figures module's, so computing a section imports no matplotlib."""
    code = (
        "import sys\n"
        "from vecmech.demo import sections\n"
        "done = {}\n"
        "for key in ('superposition', 'paths', 'two_body', 'exercises'):\n"
        "    done[key] = dict((k, f) for k, _, f in sections.SECTIONS)[key](done)\n"
        "assert 'matplotlib' not in sys.modules, 'a section imported matplotlib'\n"
        "ex = done['exercises']\n"
        "assert ex.summary['exercises']['hard']['momentum_max_change'] == "
        "done['two_body'].summary['two_body']['momentum_max_change']\n"
        "assert set(ex.data) == {'medium_1', 'parabola'} and len(ex.rows) == 3\n"
        "print('ok')\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "ok"


def test_collisions_section(demo):
    """The cradle passes the velocity down the row, the break shot's ledger closes,
    the gas's speeds pass a Kolmogorov-Smirnov test against Rayleigh."""
    out, p = demo
    c = json.loads((out / "summary.json").read_text())["collisions"]
    np.testing.assert_allclose(c["cradle_velocities_out"], [0, 0, 0, 0, 1.0], atol=1e-12)
    assert c["break_shot_collisions"] >= 15 and c["break_shot_cushion_contacts"] >= 5
    assert c["break_shot_collision_work"] < 0
    assert abs(c["break_shot_work_residual"]) <= 1e-12
    assert c["gas_collisions_per_disk"] >= 20 and c["gas_rayleigh_ks_p"] > 0.01
    for point in c["equation_of_state"]:  # (measured: within 1%)
        assert abs(point["Z"] / point["henderson"] - 1) <= 0.03, point
    assert "Newton's cradle" in p.stdout
    assert (out / "10-collisions.png").exists()


def test_ctrl_c_ends_the_demo_and_its_workers(tmp_path):
    """Ctrl-C (SIGINT to the whole process group, as a terminal sends it) while the
    workers compute: exit 130 with one line, and no worker process left behind."""
    p = subprocess.Popen(
        [sys.executable, "-m", "vecmech", "demo", "--out", str(tmp_path / "d")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert "forces and work" in p.stdout.readline()  # the workers are running
    os.killpg(p.pid, signal.SIGINT)
    try:
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    assert p.returncode == 130 and err == "vecmech: interrupted\n"
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        try:
            os.killpg(p.pid, 0)  # someone of the demo's group is still there
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        os.killpg(p.pid, signal.SIGKILL)
        pytest.fail("a worker outlived the demo")


def test_demo_refuses_an_existing_directory_without_force(tmp_path, capsys):
    out = tmp_path / "demo"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    assert main(["demo", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--force" in err
    assert [p.name for p in out.iterdir()] == ["keep.txt"]

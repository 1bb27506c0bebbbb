"""Free-body diagrams: every force on a particle at a recorded time, by name, that
accounts for its acceleration; the figure, the forces table and the command line."""

from __future__ import annotations

import math

import numpy as np
import pytest

import vecmech as vm
from vecmech.cli import main
from vecmech.engine import free_body
from vecmech.examples import example_names, example_path
from vecmech.scenario import Scenario

G = 9.81


def _worst(result, rows=None):
    """The largest ``|ΣF - m a|`` over the force scale at the recorded ``rows``."""
    worst = 0.0
    for k in range(result.t.shape[0]) if rows is None else rows:
        for body in result.forces(index=int(k)).values():
            if body.scale > 0.0 and not math.isnan(body.residual):
                worst = max(worst, body.residual / body.scale)
    return worst


@pytest.mark.parametrize("name", example_names())
def test_every_example_s_forces_account_for_its_accelerations(name):
    r = Scenario.from_file(example_path(name)).run()
    rows = np.unique(np.linspace(0, r.t.shape[0] - 1, 60).astype(int))
    assert _worst(r, rows) <= 1e-12


def test_a_force_left_off_the_diagram_shows_in_its_check(monkeypatch):
    # the ball rests on the floor at the end: without the wall's force the diagram
    # is short of m g, and without the rod's the pendulum of its tension
    ball = Scenario.from_file(example_path("bouncing-ball")).run()
    pendulum = Scenario.from_file(example_path("pendulum")).run()
    monkeypatch.setattr(free_body, "_wall_forces", lambda *args: {})
    assert ball.forces(index=-1)["ball"].residual == pytest.approx(G, rel=1e-12)
    monkeypatch.setattr(free_body, "_constraint_force", lambda c, x, lam: np.zeros_like(x))
    assert _worst(pendulum) > 0.5


def test_a_ball_resting_on_the_floor_has_the_floor_s_push_against_its_weight():
    r = Scenario.from_file(example_path("bouncing-ball")).run()
    body = r.forces(t=r.t[-1])["ball"]
    assert body.forces == {"gravity": (0.0, -G), "wall y-min": (0.0, G)}
    assert body.net == (0.0, 0.0) and body.acceleration == (0.0, 0.0)
    assert body.residual == 0.0 and body.scale == G


def test_the_pendulum_s_rod_pulls_along_it_with_its_tension():
    r = Scenario.from_file(example_path("pendulum")).run()
    k = r.t.shape[0] // 3
    body = r.forces(index=k)["bob"]
    assert set(body.forces) == {"gravity", "rod"}
    rod = np.asarray(body.forces["rod"])
    x = r.x[k, 0]
    assert np.linalg.norm(rod) == pytest.approx(r.tension[k, 0], rel=1e-12)
    assert float(rod @ x) == pytest.approx(-np.linalg.norm(rod) * np.linalg.norm(x), rel=1e-12)
    np.testing.assert_allclose(body.net, np.add(body.forces["gravity"], rod), rtol=1e-15)


def test_the_atwood_machine_s_string_pulls_both_masses_up_by_13_08_newtons():
    r = Scenario.from_file(example_path("atwood")).run()
    bodies = r.forces(t=0.4)
    for name in ("heavy", "light"):
        np.testing.assert_allclose(bodies[name].forces["string"], [0.0, 4 * G / 3], rtol=1e-12)
    np.testing.assert_allclose(bodies["heavy"].acceleration, [0.0, -G / 3], rtol=1e-12)


def test_a_result_pickled_to_another_process_still_draws_its_diagrams():
    import pickle

    r = Scenario.from_file(example_path("ramp")).run()
    back = pickle.loads(pickle.dumps(r))
    assert back.forces(index=5) == r.forces(index=5)


def test_a_forces_time_or_row_outside_the_run_is_an_error_naming_it():
    r = Scenario.from_file(example_path("projectile")).run()
    with pytest.raises(vm.ValidationError) as info:
        r.forces(t=r.t[-1] + 1.0)
    assert info.value.field == "t" and "within the run" in info.value.reason
    with pytest.raises(vm.ValidationError) as info:
        r.forces(index=r.t.shape[0])
    assert info.value.field == "index"
    with pytest.raises(vm.ValidationError):
        r.forces(0.0, index=0)
    assert r.forces(t=0.0) == r.forces(index=0)


def test_the_figure_draws_each_force_and_the_net_force():
    import matplotlib

    matplotlib.use("Agg")
    from vecmech import plot

    r = Scenario.from_file(example_path("pendulum")).run()
    ax = plot.free_body(r, "bob", 0.5)
    arrows = [a for a in ax.texts if a.arrow_patch is not None]
    assert len(arrows) == 3  # gravity, rod, net
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels[0] == "gravity: 9.81 N" and labels[-1].startswith("net force: ")
    assert "|ΣF − m a| = 0 N" in ax.get_title()


def test_run_forces_writes_the_table_and_plot_draws_a_diagram_from_it(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "bouncing-ball", "--out", str(out), "--forces", "--quiet"]) == 0
    import pandas as pd

    table = pd.read_csv(out / "forces.csv")
    last = table[table["t"] == table["t"].max()]
    assert list(last["force"]) == ["gravity", "wall y-min", "net"]
    assert list(last["Fy"]) == [-G, G, 0.0] and (table["residual"] <= 1e-12 * G).all()
    capsys.readouterr()
    assert main(["plot", str(out), "--free-body", "ball", "--at", "18"]) == 0
    assert (out / "free-body-ball-18s.png").stat().st_size > 10_000
    assert "free-body-ball-18s.png" in capsys.readouterr().out
    assert main(["plot", str(out), "--free-body", "ghost", "--at", "1"]) == 2
    assert "no particle 'ghost'" in capsys.readouterr().err


def test_a_diagram_needs_the_forces_table_and_a_time(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "projectile", "--out", str(out), "--quiet"]) == 0
    capsys.readouterr()
    assert main(["plot", str(out), "--free-body", "ball", "--at", "0"]) == 2
    assert "run it with --forces" in capsys.readouterr().err
    assert main(["plot", str(out), "--free-body", "ball"]) == 2
    assert main(["run", "projectile", "--forces", "--quiet"]) == 2
    assert "--forces needs --out" in capsys.readouterr().err

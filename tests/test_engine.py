"""The engine's public pieces: a Problem is validated once and can be run again;
a Run steps by hand exactly as it runs to the end; the executor choice; misuse of
the API refused by name; the recording cadence never changes a path."""

from __future__ import annotations

import math

import numpy as np
import pytest

import vecmech as vm
from helpers import one
from texts import LONG
from vecmech.engine import Problem, Run, choose_engine, execute
from vecmech.examples import example_path
from vecmech.scenario import Scenario


def bouncing(record_every=3, **kw):
    s = vm.System(2)
    s.add_particle("a", 1.0, [0.0, 1.0], [0.7, 0.0])
    s.add_particle("b", 2.0, [0.5, 2.0], [-0.3, 1.0])
    return Problem.build(
        s,
        [vm.UniformGravity([0, -9.81]), vm.LinearDrag(0.05)],
        method="verlet",
        dt=0.01,
        t_end=3.0,
        boundary=vm.Box([-1.0, 0.0], [1.0, 5.0], restitution=0.8),
        events=[vm.Plane("apex", "y", 1.5, direction="down")],
        record_every=record_every,
        **kw,
    )


def same(a, b):
    for name in ("t", "x", "v", "kinetic", "potential", "work_history", "boundary_history"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.summary() == b.summary()
    assert [c.as_dict() for c in a.contacts] == [c.as_dict() for c in b.contacts]


def test_stepping_by_hand_is_running_to_the_end():
    p = bouncing(record_every=7)  # 300 steps: the last is not a recording step
    whole = Run(p).run()
    run = Run(p)
    taken = 0
    while not run.step():
        taken += 1
    by_hand = run.result()
    assert taken + 1 == by_hand.steps == 300
    assert len(by_hand.contacts) > 3 and len(by_hand.events) > 0
    same(whole, by_hand)
    # rows: the start, every 7th step, and the end
    np.testing.assert_allclose(by_hand.t, [*np.arange(0, 300, 7) * 0.01, 3.0], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(by_hand.x[-1], run.x)
    # a run that has ended takes no more steps
    assert run.step() and run.steps == 300


def test_a_problem_runs_again_to_the_same_result():
    p = bouncing()
    first, second = Run(p).run(), Run(p).run()
    same(first, second)
    assert first.nfev == second.nfev > 0
    again = vm.simulate(
        p.system,
        p.forces.forces,
        method="verlet",
        dt=0.01,
        t_end=3.0,
        boundary=p.boundary,
        events=list(p.events),
        record_every=3,
    )
    same(first, again)


def test_a_restored_run_goes_on_from_its_state_and_an_ended_one_stays_ended():
    p = bouncing(record_every=1)
    whole = Run(p).run()
    first = Run(p)
    for _ in range(120):
        first.step()
    second = Run(p)
    second.restore(first.state())
    same(whole, second.run())
    # a run ended by a terminal event, restored, takes no step past it
    s = vm.System(2)
    s.add_particle("a", 1.0, [0.0, 1.0], [0.7, 0.0])
    landing = Problem.build(
        s,
        [vm.UniformGravity([0, -9.81])],
        dt=0.01,
        t_end=3.0,
        events=[vm.Plane("low", "y", 0.2, direction="down", terminal=True)],
    )
    finished = Run(landing)
    assert finished.run().status == "terminated" and finished.steps < 300
    again = Run(landing)
    again.restore(finished.state())
    assert again.step() and again.steps == finished.steps
    assert again.result().status == "terminated"


def test_an_interrupted_run_keeps_the_state_it_stopped_in_once():
    p = bouncing(record_every=1)
    run = Run(p, step_hook=lambda r: r.steps == 5)
    res = run.run()
    assert res.status == "interrupted" and res.steps == 5
    np.testing.assert_allclose(res.t, np.arange(6) * 0.01, rtol=0, atol=1e-15)


@pytest.mark.parametrize(
    ("kw", "field"),
    [
        ({"dt": -1.0}, "dt"),
        ({"record": "often"}, "record"),
        ({"t_end": None, "max_steps": None}, "t_end"),
        ({"max_energy_error": 0.1, "max_energy_drift": 0.1}, "max_energy_error"),
        ({"timeout": 0.0}, "timeout"),
        ({"events": ["ground"]}, "events[0]"),
    ],
)
def test_a_problem_names_the_field_it_rejects(kw, field):
    s = vm.System(2)
    s.add_particle("a", 1.0, [0.0, 1.0], [1.0, 0.0])
    args = {"method": "verlet", "dt": 0.01, "t_end": 1.0, **kw}
    with pytest.raises(vm.ValidationError) as err:
        Problem.build(s, [vm.UniformGravity([0, -9.81])], **args)
    assert err.value.field == field


def test_the_engine_rule_and_what_the_result_says():
    s = vm.System(2)
    for i in range(3):
        s.add_particle(f"p{i}", 1.0, [0.0, 0.0], [1.0 + i, 2.0])
    p = Problem.build(s, [vm.UniformGravity([0, -9.81])], method="verlet", dt=0.01, t_end=0.5)
    assert choose_engine(p, "numpy") == "numpy"
    assert choose_engine(p, "compiled") == "compiled"
    assert choose_engine(p) == "numpy"  # three particles: not worth a compile
    guarded = Problem.build(
        s, [vm.UniformGravity([0, -9.81])], method="verlet", dt=0.01, t_end=0.5, timeout=60
    )
    assert choose_engine(guarded, "compiled") == "numpy"  # it has no steps to watch
    assert execute(p, "numpy").engine == "numpy"
    with pytest.raises(vm.ValidationError) as err:
        choose_engine(p, "gpu")
    assert err.value.field == "engine"


def test_the_public_names():
    assert vm.Problem is Problem and vm.Run is Run


def test_the_bound_that_skips_far_particles_drops_no_wall_contact(monkeypatch):
    from vecmech.engine import walls as walls_mod

    rng = np.random.default_rng(5)
    n, h = 20_000, 0.01
    s = vm.System.from_arrays(np.full((n, 2), 0.5), np.zeros((n, 2)), np.ones(n))
    box = vm.Box([0.0, 0.0], [1.0, 1.0])
    box.bind(s)
    # ends within a few millimetres of a wall, velocities of 1 m/s: steps that dip
    # through a wall and come back out, steps that end outside, and steps that miss
    far = rng.random((n, 2)) < 0.5  # near the high wall, else the low one
    x0, x1 = (np.where(far, 1.0 - g, g) for g in rng.uniform(-0.001, 0.004, (2, n, 2)))
    v0, v1 = rng.normal(0, 1, (n, 2)), rng.normal(0, 1, (n, 2))
    live = np.ones(n, dtype=bool)
    w = walls_mod.Walls(box, n, 2)
    found = [(hit.s, hit.row, hit.axis, hit.side) for hit in w.hits(x0, v0, x1, v1, h, live)]
    monkeypatch.setattr(walls_mod, "_near_walls", lambda *a: np.ones((n, 2, 2), dtype=bool))
    every = [(hit.s, hit.row, hit.axis, hit.side) for hit in w.hits(x0, v0, x1, v1, h, live)]
    assert len(every) > 1000
    # contacts of steps whose ends are both inside: the interpolant dipped through
    inside = [(r, k, side) for _, r, k, side in every if 0 < x0[r, k] < 1 and 0 < x1[r, k] < 1]
    assert len(inside) > 50
    assert found == every


def test_finished_says_what_step_will_say():
    run = Run(bouncing())
    assert not run.finished
    while not run.step():
        assert not run.finished
    assert run.finished and run.message.startswith("t_end = 3 s reached")


def test_result_repr_is_short():
    from vecmech.scenario import Scenario

    r = Scenario.from_file(example_path("launch-fan")).run()
    text = repr(r)
    assert len(text) < 300 and "\n" not in text
    assert text.startswith("<Result completed") and "80 particles" in text
    assert "80 events" in text and f"{r.steps} steps" in text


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


def test_recording_cadence_never_changes_the_trajectory():
    base = LONG.format(method="verlet", t_end=5.0)
    a = Scenario.from_string(base.replace("record_every = 3", "record_every = 1")).run()
    b = Scenario.from_string(base.replace("record_every = 3", "record_every = 7")).run()
    assert a.steps == b.steps == 500 and len(b.t) == 73
    np.testing.assert_array_equal(a.x[:-1:7], b.x[:-1])
    np.testing.assert_array_equal(a.x[-1], b.x[-1])
    assert a.work == b.work


def test_simulate_problem_build_and_scenario_files_share_one_parameter_set():
    from vecmech.engine.problem import RunOptions
    from vecmech.scenario.schema import SimulationSpec

    assert set(SimulationSpec.model_fields) - {"dimensions"} <= set(RunOptions.__annotations__)
    with pytest.raises(TypeError, match="'t_ned'; did you mean 't_end'"):
        vm.simulate(one(), dt=0.1, t_ned=1.0)
    with pytest.raises(TypeError, match="'dt'"):
        vm.Problem.build(one(), t_end=1.0)
    options = dict(method="rk4", dt=0.1, t_end=1.0, record_every=2)
    a = vm.simulate(one(), [vm.UniformGravity([0, -9.81])], **options)
    b = execute(vm.Problem.build(one(), [vm.UniformGravity([0, -9.81])], **options))
    np.testing.assert_array_equal(a.x, b.x)

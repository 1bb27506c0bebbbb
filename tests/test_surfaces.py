"""Surfaces: a bead leaving a dome at cos θ = 2/3, a bead on a wire, a block on an
incline, a ball landing on a floor, a cylinder, the normal force in the records,
the summary and the files, and the errors of bad input (g = 9.81 m/s², m = 1 kg)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import vecmech as vm
from vecmech.examples import example_path
from vecmech.scenario import Scenario
from vecmech.shapes import Cylinder, Plane, Sphere

G = 9.81
GRAVITY_2D = vm.UniformGravity([0.0, -G], name="gravity")


def _bead(position, velocity=(0.0, 0.0)):
    s = vm.System(len(position))
    s.add_particle("bead", 1.0, list(position), list(velocity))
    return s


def _dome(theta0=0.0, nudge=0.0, dt=1e-3, t_end=2.0, method="forest-ruth"):
    """A bead from angle ``theta0`` off the top of a unit dome, at speed ``nudge``."""
    s = _bead([math.sin(theta0), math.cos(theta0)], [nudge, 0.0])
    dome = vm.Surface("bead", Sphere([0.0, 0.0], 1.0), unilateral=True, name="dome")
    return vm.simulate(s, [GRAVITY_2D], method=method, dt=dt, t_end=t_end, constraints=[dome])


def test_a_bead_nudged_off_the_top_of_a_dome_leaves_at_two_thirds():
    # energy: v² = u² + 2 g R (1 - cos θ); it leaves where N = m g cos θ - m v²/R = 0,
    # at cos θ = (2 + u²/(g R)) / 3: 2/3 + 3.4e-12 for a nudge of u = 1e-5 m/s
    r = _dome(nudge=1e-5, dt=2e-3, t_end=5.0)
    (leave,) = r.events
    assert (leave.name, leave.direction, leave.particle) == ("dome", "leave", "bead")
    assert leave.position[1] == pytest.approx(2 / 3, abs=1e-9)
    assert np.hypot(*leave.position) == pytest.approx(1.0, abs=1e-12)


def test_the_dome_holds_the_bead_until_it_leaves_and_its_force_is_the_energy_laws():
    theta0 = 0.05
    r = Scenario.from_file(example_path("dome")).run()
    (leave,) = r.events
    assert leave.position[1] == pytest.approx(2 / 3 * math.cos(theta0), abs=1e-12)
    on = r.t < leave.t
    radius = np.linalg.norm(r.x[:, 0], axis=1)
    assert np.max(np.abs(radius[on] - 1.0)) < 1e-12
    assert np.all(radius[~on] > 1.0)  # (it falls clear of the dome)
    # N = m g (3 cos θ - 2 cos θ0) on the dome, 0 off it
    cos = r.x[:, 0, 1] / radius
    N = r.tension[:, 0]
    np.testing.assert_allclose(N[on], G * (3 * cos[on] - 2 * math.cos(theta0)), atol=1e-9)
    assert np.all(N[~on] == 0.0)
    assert r.constraint_forces == ["normal force"]
    assert abs(r.work["dome"]) < 1e-12 * r.energy_scale


def test_verlet_places_the_departure_at_second_order():
    want = 2 / 3 * math.cos(0.05)
    errors = [abs(_dome(0.05, dt=dt, method="verlet").events[0].position[1] - want)
              for dt in (1e-3, 5e-4)]  # fmt: skip
    assert math.log2(errors[0] / errors[1]) == pytest.approx(2.0, abs=0.1)


def test_a_bead_on_a_circular_wire_is_a_pendulum_on_a_rod_to_the_bit():
    start = [math.sin(1.0), -math.cos(1.0)]
    wire = vm.Surface("bead", Sphere([0.0, 0.0], 1.0), side="inside", name="wire")
    rod = vm.Rod("bead", [0.0, 0.0], name="wire")
    on_wire, on_rod = (
        vm.simulate(_bead(start), [GRAVITY_2D], dt=1e-3, t_end=1.0, constraints=[c])
        for c in (wire, rod)
    )
    for key in ("t", "x", "v", "tension"):
        np.testing.assert_array_equal(getattr(on_wire, key), getattr(on_rod, key))
    # (inside the wire the normal force points to the centre: the rod's tension)
    assert on_wire.tension[0, 0] == pytest.approx(G * math.cos(1.0), rel=1e-12)


def test_a_bead_on_a_frictionless_incline_slides_at_g_sin_alpha():
    alpha = math.radians(30)
    down = np.array([math.cos(alpha), -math.sin(alpha)])
    ramp = vm.Surface("bead", Plane([0.0, 0.0], [math.sin(alpha), math.cos(alpha)]), name="ramp")
    r = vm.simulate(_bead([0.0, 0.0]), [GRAVITY_2D], method="verlet", dt=1e-2, t_end=1.0,
                    constraints=[ramp])  # fmt: skip
    s = r.x[:, 0] @ down
    np.testing.assert_allclose(s, 0.5 * G * math.sin(alpha) * r.t**2, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(r.x[:, 0] @ [math.sin(alpha), math.cos(alpha)], 0.0, atol=1e-14)
    np.testing.assert_allclose(r.tension[:, 0], G * math.cos(alpha), rtol=1e-12)


def test_a_ball_dropped_on_a_floor_lands_at_the_free_fall_time_and_rests_there():
    floor = vm.Surface("bead", Plane([0.0, 0.0], [0.0, 1.0]), unilateral=True, name="floor")
    r = vm.simulate(_bead([0.0, 2.0], [0.5, 0.0]), [GRAVITY_2D], method="verlet", dt=1e-2,
                    t_end=1.5, constraints=[floor])  # fmt: skip
    (land,) = r.events
    assert land.direction == "land" and land.t == pytest.approx(math.sqrt(4 / G), abs=1e-12)
    np.testing.assert_allclose(land.position, [0.5 * land.t, 0.0], atol=1e-12)
    np.testing.assert_allclose(land.velocity, [0.5, 0.0], atol=1e-12)  # the landing takes v_y
    assert r.work["floor"] == pytest.approx(-G * 2.0, rel=1e-12)  # all the fall's energy
    after = r.t > land.t
    np.testing.assert_allclose(r.x[after, 0, 1], 0.0, atol=1e-15)
    np.testing.assert_allclose(r.tension[after, 0], G, rtol=1e-12)
    assert np.all(r.tension[~after, 0] == 0.0)


def test_a_bead_sliding_off_a_cylinder_along_its_axis_leaves_as_off_a_circle():
    # the motion along the axis is free: it leaves at cos θ = (2/3) cos θ0 whatever v_z
    theta0 = 0.05
    s = _bead([math.sin(theta0), math.cos(theta0), 0.0], [0.0, 0.0, 3.0])
    log = vm.Surface("bead", Cylinder([0.0, 0.0, 5.0], [0.0, 0.0, 2.0], 1.0), unilateral=True)
    r = vm.simulate(s, [vm.UniformGravity([0.0, -G, 0.0])], method="forest-ruth", dt=1e-3,
                    t_end=1.5, constraints=[log])  # fmt: skip
    (leave,) = r.events
    assert leave.name == "surface" and leave.direction == "leave"
    assert leave.position[1] == pytest.approx(2 / 3 * math.cos(theta0), abs=1e-12)
    assert leave.position[2] == pytest.approx(3.0 * leave.t, rel=1e-12)


def test_the_summary_and_the_files_name_the_normal_force(tmp_path, capsys):
    from vecmech.cli import main
    from vecmech.result import load_run
    from vecmech.summary import summarize

    r = Scenario.from_file(example_path("dome")).run()
    entry = summarize(r)["tension"]["dome"]
    assert entry["force"] == "normal force" and entry["final"] == 0.0
    assert "normal_force:dome" in r.ledger_columns()
    assert main(["run", example_path("dome"), "--out", str(tmp_path)]) == 0
    assert "normal force of dome (N): 9.79774 -> 0" in capsys.readouterr().out
    back = load_run(tmp_path)
    assert back.constraint_names == ["dome"] and back.constraint_forces == ["normal force"]
    np.testing.assert_allclose(back.tension, r.tension, rtol=1e-15)


@pytest.mark.parametrize(
    ("table", "field", "words"),
    [
        ('particle = "bead"', "constraints[0].shape", "needs `particle` and `shape"),
        ('shape = { kind = "sphere", center = [0.0, 0.0], radius = "1 m" }',
         "constraints[0].particle", "needs `particle`"),
        ('particle = "bead"\nshape = { kind = "cone", center = [0.0, 0.0] }',
         "constraints[0].shape.kind", "sphere"),
        ('particle = "bead"\nshape = { kind = "cylinder", point = [0.0, 0.0], axis = [1.0, 0.0], '
         'radius = "1 m" }', "constraints[0].shape.kind", "3 dimensions"),
        ('particle = "bead"\nshape = { kind = "plane", point = [0.0, 0.0], normal = [0.0, 0.0] }',
         "constraints[0].shape.normal", "must not be zero"),
        ('particle = "bead"\nshape = { kind = "sphere", center = [0.0, 0.0] }',
         "constraints[0].shape.radius", "needs `radius`"),
        ('particle = "bead"\nshape = { kind = "sphere", center = [0.0, 0.0], radius = "2 m" }',
         "constraints[0].particle", "starts 1 m inside the sphere"),
        ('particle = "bead"\nanchor = [0.0, 0.0]\nshape = { kind = "plane", point = [0.0, 0.0], '
         'normal = [0.0, 1.0] }', "constraints[0].anchor", "one `particle`"),
        ('particle = "ghost"\nshape = { kind = "plane", point = [0.0, 1.0], normal = [0.0, 1.0] }',
         "constraints[0].particle", "ghost"),
        ('particle = "bead"\nside = "above"\nshape = { kind = "plane", point = [0.0, 1.0], '
         'normal = [0.0, 1.0] }', "constraints[0].side", "outside"),
    ],
)  # fmt: skip
def test_bad_surfaces_are_one_line_errors_naming_the_field(table, field, words):
    text = f"""
[simulation]
dimensions = 2
method = "verlet"
dt = 0.01
t_end = 0.1
[[particles]]
name = "bead"
mass = 1.0
position = [0.0, 1.0]
[[constraints]]
kind = "surface"
{table}
"""
    with pytest.raises(vm.ValidationError) as info:
        Scenario.from_string(text).run()
    assert info.value.field == field
    assert words in info.value.reason and "\n" not in str(info.value)


def test_a_surface_key_on_a_rod_is_refused():
    text = """
[simulation]
dimensions = 2
method = "verlet"
dt = 0.01
t_end = 0.1
[[particles]]
name = "bob"
mass = 1.0
position = [0.0, -1.0]
[[constraints]]
kind = "rod"
particle = "bob"
anchor = [0.0, 0.0]
unilateral = true
"""
    with pytest.raises(vm.ValidationError) as info:
        Scenario.from_string(text).run()
    assert info.value.field == "constraints[0].unilateral"


def test_a_bead_that_starts_moving_off_its_wire_is_refused():
    wire = vm.Surface("bead", Sphere([0.0, 0.0], 1.0), side="inside")
    with pytest.raises(vm.ValidationError, match="moving across surface 'surface'"):
        vm.simulate(_bead([0.0, -1.0], [0.0, 0.5]), [GRAVITY_2D], dt=1e-3, t_end=0.1,
                    constraints=[wire])  # fmt: skip

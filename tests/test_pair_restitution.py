"""Restitution per pair of groups (``Collisions(groups=..., pairs=...)``): both
executors use each pair's own value, in Python and in scenario files, and refuse
groups and pairs that cannot be meant."""

from __future__ import annotations

import numpy as np
import pytest

import vecmech as vm
from texts import HEAD_ON
from vecmech import spheres
from vecmech.scenario import Scenario

ENGINES = ["numpy", "compiled"]


def three_head_ons() -> vm.System:
    """Three head-on pairs of rods far apart (radius 0.1, masses 1 and 3, +-5 m/s,
    a gap of 1.83 m): rubber on rubber, steel on steel, rubber on steel."""
    s = vm.System(1)
    for k, (left, right) in enumerate([("r1", "r2"), ("s1", "s2"), ("r3", "s3")]):
        s.add_particle(left, 1.0, [10.0 * k], [5.0], radius=0.1)
        s.add_particle(right, 3.0, [10.0 * k + 2.03], [-5.0], radius=0.1)
    return s


GROUPS = {"rubber": ["r1", "r2", "r3"], "steel": ["s1", "s2", "s3"]}


def after(e: float) -> list[float]:
    """The closed form of each head-on: masses 1 and 3 at +5 and -5 m/s."""
    return [(-10.0 - 30.0 * e) / 4, (-10.0 + 10.0 * e) / 4]


@pytest.mark.parametrize("engine", ENGINES)
def test_each_pair_of_groups_bounces_with_its_own_restitution(engine: str) -> None:
    col = vm.Collisions(
        0.9, groups=GROUPS, pairs={("rubber", "rubber"): 0.5, ("steel", "rubber"): 0.0}
    )
    r = vm.simulate(three_head_ons(), [], dt=0.3, t_end=0.6, boundary=vm.Box([-5], [40]),
                    collisions=col, engine=engine)  # fmt: skip
    assert r.engine == engine
    want = after(0.5) + after(0.9) + after(0.0)  # (steel on steel: not listed, the default)
    np.testing.assert_allclose(r.v[-1, :, 0], want, rtol=0, atol=1e-12)
    assert len(r.collisions) == 3
    assert abs(r.work_residual) <= 1e-12


def mixed_gas() -> tuple[vm.System, dict[str, list[str]]]:
    """400 equal disks at packing 0.25, every other one in group A, the rest in B."""
    g = spheres.disk_gas(400, 0.25, seed=7)
    return g, {"A": g.names[0::2], "B": g.names[1::2]}


@pytest.mark.parametrize("engine", ENGINES)
def test_a_mixed_gas_loses_what_each_contacts_own_restitution_takes(engine: str) -> None:
    """The energy the contacts took equals the sum over the logged contacts of
    ``(1 - e) J² / (2 mu (1 + e))`` with each pair's own ``e`` (``mu = m / 2``)."""
    g, groups = mixed_gas()
    table = {("A", "A"): 1.0, ("A", "B"): 0.6, ("B", "B"): 0.8}
    col = vm.Collisions(1.0, groups=groups, pairs=table)
    t_end = 0.1 if engine == "numpy" else 0.4
    r = vm.simulate(g, [], dt=0.01, t_end=t_end, boundary=vm.Box([0, 0], [1, 1]), collisions=col,
                    record="ends", engine=engine)  # fmt: skip
    assert r.engine == engine
    index = {name: k for k, name in enumerate(g.names)}
    kinds = set()
    lost = 0.0
    for c in r.collisions:
        a, b = ("A" if index[c.first] % 2 == 0 else "B"), ("A" if index[c.second] % 2 == 0 else "B")
        e = table[(min(a, b), max(a, b))]
        kinds.add((min(a, b), max(a, b)))
        lost += (1 - e) * c.impulse**2 / (2 * 0.5 * (1 + e))
    assert kinds == set(table)  # every pair of groups met
    assert len(r.collisions) > 300
    assert abs(-r.collision_work - lost) <= 1e-9 * lost
    assert abs(r.work_residual) <= 1e-12 * r.kinetic[0]


def test_the_two_executors_agree_on_a_mixed_gas() -> None:
    g, groups = mixed_gas()
    col = {"groups": groups, "pairs": {("A", "B"): 0.3, ("B", "B"): 0.7}}
    kw = {"dt": 0.01, "t_end": 0.05, "boundary": vm.Box([0, 0], [1, 1])}
    a = vm.simulate(g, [], engine="numpy", collisions=vm.Collisions(0.9, **col), **kw)  # type: ignore[arg-type]
    b = vm.simulate(g, [], engine="compiled", collisions=vm.Collisions(0.9, **col), **kw)  # type: ignore[arg-type]
    k = 40
    assert len(a.collisions) > k and len(b.collisions) > k
    for ca, cb in zip(a.collisions[:k], b.collisions[:k], strict=True):
        assert (ca.first, ca.second) == (cb.first, cb.second)
        assert abs(ca.t - cb.t) <= 1e-12 and abs(ca.impulse - cb.impulse) <= 1e-9


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"groups": {"A": ["nobody"]}}, r"groups\.A\[0\].*nobody"),
        ({"groups": {"A": "r1"}}, r"groups\.A.*list of particle names"),
        ({"groups": {"A": ["r1"], "B": ["r2", "r1"]}}, r"groups\.B\[1\].*'r1' is in group 'A'"),
        ({"groups": {"A": ["point"]}}, r"'point' does not collide"),
        ({"groups": {"A": ["r1"]}, "pairs": {("A", "C"): 0.5}}, r"unknown group 'C'"),
        ({"groups": {"A": ["r1"]}, "pairs": {("A", "A"): 1.5}}, r"pairs.*must be in \[0, 1\]"),
        ({"groups": {"A": ["r1"]}, "pairs": {("A",): 0.5}}, r"two group names"),
        (
            {"groups": {"A": ["r1"], "B": ["r2"]}, "pairs": {("A", "B"): 0.5, ("B", "A"): 0.4}},
            r"given twice",
        ),
    ],
)
def test_bad_groups_and_pairs_are_refused(kwargs: dict[str, object], match: str) -> None:
    s = three_head_ons()
    s.add_particle("point", 1.0, [-3.0])
    with pytest.raises(vm.ValidationError, match=match):
        vm.simulate(s, [], dt=0.1, t_end=1.0, collisions=vm.Collisions(0.9, **kwargs))  # type: ignore[arg-type]


SCENARIO = (
    HEAD_ON.replace("restitution = 0.5\n", "restitution = 1.0\n")
    + """
[collisions.groups]
left = ["a"]
right = ["b"]

[[collisions.pairs]]
groups = ["right", "left"]
restitution = 0.5
"""
)

GAS = """
[simulation]
dimensions = 2
dt = "0.01 s"
t_end = "0.5 s"
record = "ends"

[boundary]
min = ["0 m", "0 m"]
max = ["1 m", "1 m"]

[[particles]]
name = "ball"
mass = "1 kg"
radius = "3 cm"
position = ["0.5 m", "0.5 m"]

[[gas]]
name = "disk"
count = 99
packing = 0.25
mass = "1 kg"
speed = "1 m/s"

[collisions]
restitution = 0.9

[collisions.groups]
disks = ["disk"]
"""


def test_a_scenario_names_groups_and_their_pairs() -> None:
    r = Scenario.from_string(SCENARIO).run()
    np.testing.assert_allclose(r.v[-1, :, 0], after(0.5), rtol=0, atol=1e-12)


def test_a_gas_tables_name_is_a_group_of_all_its_disks() -> None:
    text = GAS + '[[collisions.pairs]]\ngroups = ["disks", "disks"]\nrestitution = 0.5\n'
    setup = Scenario.from_string(text).build()
    col = setup.collisions
    assert col is not None
    assert col.group.tolist() == [0] + [1] * 99
    r = setup.run()
    assert r.engine == "compiled"
    lost = 0.0
    for c in r.collisions:
        e = 0.9 if "ball" in (c.first, c.second) else 0.5
        lost += (1 - e) * c.impulse**2 / (2 * 0.5 * (1 + e))
    assert len(r.collisions) > 100
    assert abs(-r.collision_work - lost) <= 1e-9 * lost


def test_collisions_particles_may_name_a_gas_table() -> None:
    text = GAS.replace('[collisions.groups]\ndisks = ["disk"]\n', 'particles = ["disk"]\n')
    setup = Scenario.from_string(text).build()
    assert setup.collisions is not None and setup.collisions.rows.tolist() == list(range(1, 100))
    r = setup.run()
    assert len(r.collisions) > 100 and all("ball" not in (c.first, c.second) for c in r.collisions)
    hit = Scenario.from_string(GAS).run().collisions  # (with the ball: it is hit)
    assert any("ball" in (c.first, c.second) for c in hit)


TWICE = 'restitution = 0.5\n[[collisions.pairs]]\ngroups = ["left", "right"]\nrestitution = 0.2\n'


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (('groups = ["right", "left"]', 'groups = ["right"]'), r"collisions\.pairs\[0\]\.groups"),
        (('groups = ["right", "left"]', 'groups = ["right", "up"]'), r"unknown group 'up'"),
        (('left = ["a"]', 'left = ["c"]'), r"collisions\.groups\.left\[0\]"),
        (("restitution = 0.5\n", TWICE), r"collisions\.pairs\[1\]\.groups.*given twice"),
        (("restitution = 0.5\n", "restitution = 2\n"), r"collisions\.pairs.*must be in \[0, 1\]"),
    ],
)
def test_a_scenario_with_bad_groups_is_refused(edit: tuple[str, str], match: str) -> None:
    with pytest.raises(vm.ValidationError, match=match):
        Scenario.from_string(SCENARIO.replace(*edit)).build()


def test_a_long_group_with_an_unknown_name_is_refused_at_its_place() -> None:
    g, groups = mixed_gas()
    groups["A"] = [*groups["A"][:50], "nobody", *groups["A"][50:]]
    with pytest.raises(vm.ValidationError, match=r"collisions\.groups\.A\[50\].*nobody"):
        vm.Collisions(groups=groups).bind(g)
    assert g.indices(groups["B"], "B").tolist() == list(range(1, 400, 2))

"""The house rules a reader relies on: one export list, one version, a scenario
reference that covers every key."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import vecmech
from vecmech.forces import KINDS
from vecmech.scenario import reference
from vecmech.scenario.schema import ScenarioSpec

ROOT = Path(__file__).resolve().parents[1]


def _type_checking_names() -> set[str]:
    tree = ast.parse((ROOT / "src/vecmech/__init__.py").read_text())
    for node in tree.body:
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING":
            return {
                a.name for imp in node.body if isinstance(imp, ast.ImportFrom) for a in imp.names
            }
    raise AssertionError("no TYPE_CHECKING block in vecmech/__init__.py")


def test_the_export_lists_name_the_same_things():
    lazy = set(vecmech._LAZY)
    assert set(vecmech.__all__) == lazy | {"__version__"}
    assert _type_checking_names() == lazy
    for name in lazy:
        assert getattr(vecmech, name) is not None


def test_every_force_class_has_its_lower_case_alias():
    for name in vecmech.__all__:
        obj = getattr(vecmech, name)
        if isinstance(obj, type) and getattr(obj, "kind", None) in KINDS:
            assert getattr(vecmech, obj.kind) is obj, name


def test_the_version_is_the_newest_release_of_the_changelog():
    text = (ROOT / "CHANGELOG.md").read_text()
    releases = re.findall(r"^## \[(\d+\.\d+\.\d+)\] - (\d{4}-\d\d-\d\d)$", text, re.M)
    assert releases, "the changelog names no released version"
    assert releases[0][0] == vecmech.__version__
    assert [r[1] for r in releases] == sorted((r[1] for r in releases), reverse=True)
    out = subprocess.run(
        [sys.executable, "-m", "vecmech", "--version"], capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == f"vecmech {vecmech.__version__}"


def _models(model, seen):
    if model in seen:
        return
    seen.add(model)
    for field in model.model_fields.values():
        for sub in _submodels(field.annotation):
            _models(sub, seen)


def _submodels(annotation):
    from pydantic import BaseModel

    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        yield annotation
    for arg in getattr(annotation, "__args__", ()):
        yield from _submodels(arg)


def test_the_scenario_reference_covers_every_table_and_key():
    seen: set = set()
    _models(ScenarioSpec, seen)
    seen.discard(ScenarioSpec)
    documented = {model for _, model in reference.TABLES}
    forces = {m for m in seen if m.__name__ == "ForceSpec"}
    assert seen - forces == documented
    text = reference.markdown()
    for _, model in reference.TABLES:
        for key, value, _default, meaning in reference.table_rows(model):
            assert meaning, f"{model.__name__}.{key} has no description"
            assert (value and value != "a value") or key in ("from", "to"), (model, key)
            assert f"| `{key}` |" in text
    for kind in KINDS:
        assert f'`kind = "{kind}"`' in text
        for key, _value, _default, meaning in reference.force_rows(kind):
            assert meaning, f"force {kind}.{key} has no description"


def test_the_reference_states_units_and_defaults():
    rows = {k: (v, d) for k, v, d, _ in reference.table_rows(reference.SimulationSpec)}
    assert rows["dt"] == ("a number in s", "required")
    assert rows["method"][1] == '`"verlet"`'
    drag = {k: (v, d) for k, v, d, _ in reference.force_rows("quadratic_drag")}
    assert drag["c"] == ("a number in kg/m", "required")
    assert drag["wind"][0] == "a vector of numbers in m/s"

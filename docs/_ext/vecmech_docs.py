"""Directives that make reference pages from the code and the measurements, so
that they cannot drift: the scenario format (from the schema), the command line
(from its parser) and the performance tables (from ``benchmarks/results/``)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective

ROOT = Path(__file__).resolve().parents[2]


def _parse_markdown(directive: SphinxDirective, text: str) -> list[nodes.Node]:
    """Markdown text parsed in place, as if the page held it."""
    container = nodes.section()
    container.document = directive.state.document
    lines = StringList(text.splitlines(), source="generated")
    directive.state.nested_parse(lines, 0, container)
    return list(container.children)


class ScenarioReference(SphinxDirective):
    """Every table and key of a scenario file (:mod:`vecmech.scenario.reference`)."""

    def run(self) -> list[nodes.Node]:
        from vecmech.scenario.reference import markdown

        return _parse_markdown(self, markdown())


def _subcommands(parser: argparse.ArgumentParser) -> list[tuple[str, argparse.ArgumentParser]]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return list(action.choices.items())
    return []


class CommandLine(SphinxDirective):
    """``vecmech --help`` and each command's help, from the parser itself."""

    def run(self) -> list[nodes.Node]:
        from vecmech.cli import build_parser

        parser = build_parser()
        out: list[nodes.Node] = [nodes.literal_block(text=_help(parser))]
        for name, sub in _subcommands(parser):
            out.append(nodes.rubric(text=f"vecmech {name}"))
            out.append(nodes.literal_block(text=_help(sub)))
        return out


def _help(parser: argparse.ArgumentParser) -> str:
    import os

    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "88"
    try:
        return parser.format_help()
    finally:
        if old is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = old


def _rows_of_text(path: Path) -> tuple[dict[str, Any], list[tuple[str, str]], list[str]]:
    machine: dict[str, Any] = {}
    rows, notes = [], []
    for line in path.read_text().splitlines():
        if line.startswith("machine:"):
            machine = json.loads(line.removeprefix("machine:"))
        elif line.startswith("#"):
            notes.append(line.lstrip("# ").strip())
        elif line.strip():
            label, _, rest = line.partition(" ")
            rows.append((label, " ".join(rest.split())))
    return machine, rows, notes


def _machine(machine: dict[str, Any]) -> str:
    parts = [f"{machine.get('processor', '?')}, {machine.get('cores', '?')} cores"]
    parts += [f"{k} {machine[k]}" for k in ("python", "numpy", "numba", "vecmech") if k in machine]
    parts += [f"{k} {machine[k]}" for k in ("rebound", "pytreegrav") if k in machine]
    return "; ".join(parts)


class BenchmarkTables(SphinxDirective):
    """One table per results file of ``benchmarks/results/`` (or of the one file
    named): each row as measured, with the machine it was measured on."""

    optional_arguments = 1

    def run(self) -> list[nodes.Node]:
        out: list[nodes.Node] = []
        folder = ROOT / "benchmarks" / "results"
        files = [folder / self.arguments[0]] if self.arguments else sorted(folder.glob("*.txt"))
        for path in files:
            self.env.note_dependency(str(path))
            machine, rows, notes = _rows_of_text(path)
            out.append(nodes.rubric(text=f"benchmarks/results/{path.name}"))
            out.append(nodes.paragraph(text=f"Machine: {_machine(machine)}."))
            out += [nodes.paragraph(text=note) for note in notes]
            out.append(_table(rows))
        return out


def _table(rows: list[tuple[str, str]]) -> nodes.table:
    table = nodes.table()
    group = nodes.tgroup(cols=2)
    table += group
    group += nodes.colspec(colwidth=8)
    group += nodes.colspec(colwidth=92)
    head = nodes.thead()
    group += head
    head += _row(("row", "measured (median [min-max], and ratios)"))
    body = nodes.tbody()
    group += body
    for row in rows:
        body += _row(row)
    return table


def _row(cells: tuple[str, str]) -> nodes.row:
    row = nodes.row()
    for text in cells:
        entry = nodes.entry()
        entry += nodes.paragraph(text=text)
        row += entry
    return row


class Integrators(SphinxDirective):
    """The integrators by name, with the properties each declares."""

    def run(self) -> list[nodes.Node]:
        from vecmech.integrators import get_integrator, integrator_names

        rows = ["| method | order | symplectic | adaptive |", "|---|---|---|---|"]
        for name in integrator_names():
            m = get_integrator(name)
            yes = {True: "yes", False: "no"}
            rows.append(f"| `{name}` | {m.order} | {yes[m.symplectic]} | {yes[m.adaptive]} |")
        return _parse_markdown(self, "\n".join(rows))


def setup(app: Any) -> dict[str, Any]:
    app.add_directive("vecmech-scenario-reference", ScenarioReference)
    app.add_directive("vecmech-command-line", CommandLine)
    app.add_directive("vecmech-benchmarks", BenchmarkTables)
    app.add_directive("vecmech-integrators", Integrators)
    return {"parallel_read_safe": True, "version": "1"}

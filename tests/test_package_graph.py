"""The package graph: what each package.xml declares, what its code imports, what the README
draws. No runtime package depends on the simulator (a robot installs the controller without
it)."""

from __future__ import annotations

import ast
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = sorted(p.parent.name for p in ROOT.glob("pneumatic_joint_*/package.xml"))
SIMULATOR = "pneumatic_joint_sim"
#: Packages that assemble the stack for a run and may therefore need the simulator.
ASSEMBLY = {SIMULATOR, "pneumatic_joint_bringup"}


def declared(package: str, tags: tuple[str, ...] = ("depend", "exec_depend")) -> set[str]:
    """The project packages ``package``'s package.xml depends on with one of ``tags``.

    The default tags are those of the runtime graph (what the README draws).
    """
    root = ET.parse(ROOT / package / "package.xml").getroot()
    names = {e.text.strip() for e in root if e.tag in tags and e.text}
    return names & set(PACKAGES)


def imported(package: str) -> set[str]:
    """The project packages the Python sources of ``package`` import (at any depth)."""
    found = set()
    for path in (ROOT / package / package).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                found.add(node.module.split(".")[0])
            elif isinstance(node, ast.Import):
                found.update(alias.name.split(".")[0] for alias in node.names)
    return (found & set(PACKAGES)) - {package}


def readme_edges() -> set[tuple[str, str]]:
    """The edges of the README's package graph (a Mermaid block of ``a --> b & c`` lines)."""
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```mermaid\ngraph [^\n]*\n((?:.*\n)*?)```", text)
    assert block, "README.md has no Mermaid package graph"
    edges = set()
    for line in block[1].splitlines():
        source, arrow, targets = line.partition("-->")
        assert arrow, f"not an edge: {line!r}"
        edges |= {(source.strip(), t.strip()) for t in targets.split("&")}
    return edges


def test_the_packages_are_the_expected_ones():
    assert {"pneumatic_joint_description", "pneumatic_joint_runtime", "pneumatic_joint_recorder",
            SIMULATOR, "pneumatic_joint_control", "pneumatic_joint_ilc", "pneumatic_joint_msgs",
            "pneumatic_joint_bringup"} == set(PACKAGES)


@pytest.mark.parametrize("package", sorted(set(PACKAGES) - ASSEMBLY))
def test_no_runtime_package_depends_on_the_simulator(package):
    assert SIMULATOR not in declared(package, ("depend", "exec_depend", "test_depend"))
    assert SIMULATOR not in imported(package)
    assert SIMULATOR not in (ROOT / package / "package.xml").read_text()


@pytest.mark.parametrize("package", PACKAGES)
def test_every_imported_project_package_is_declared(package):
    assert imported(package) <= declared(package), \
        f"{package} imports {sorted(imported(package) - declared(package))} undeclared"


def test_the_readme_graph_is_the_declared_graph():
    edges = {(p, d) for p in PACKAGES for d in declared(p)}
    assert readme_edges() == edges

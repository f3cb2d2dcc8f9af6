"""The rules of shared/DESIGN.md on what may import what, checked on every module's syntax tree
(imports inside functions count too)."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("vsl", "symbolic", "sim", "pddl_templates")


def modules():
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            yield path.relative_to(ROOT)


def imported(path: Path) -> set[str]:
    """The top-level packages (and ``sim.experiments``) a module imports."""
    tree = ast.parse((ROOT / path).read_text(encoding="utf-8"))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        else:
            continue
        for name in names:
            out.add(name.split(".")[0])
            if name.startswith("sim.experiments"):
                out.add("sim.experiments")
    return out


def test_the_rules_see_every_module_and_its_imports():
    found = {str(p): imported(p) for p in modules()}
    assert "vsl/executive.py" in found and "sim/experiments/episode.py" in found
    assert "symbolic" in found["sim/experiments/episode.py"] and "pybullet" in found["sim/world.py"]
    assert "sim" in found["vsl/cli.py"]


@pytest.mark.parametrize("path", [p for p in modules() if p.parts[0] == "vsl" and p.name != "cli.py"], ids=str)
def test_the_core_imports_neither_the_simulator_nor_the_bridge(path):
    assert not imported(path) & {"sim", "symbolic", "pybullet"}, path


@pytest.mark.parametrize("path", [p for p in modules() if p.parts[0] == "symbolic"], ids=str)
def test_the_bridge_never_imports_the_simulator(path):
    assert not imported(path) & {"sim", "pybullet"}, path


@pytest.mark.parametrize("path", [p for p in modules() if p.parts[0] == "sim" and p.parts[1] != "experiments"],
                         ids=str)
def test_the_simulated_world_does_not_plan(path):
    assert not imported(path) & {"symbolic", "sim.experiments"}, path


def test_only_the_harness_and_the_command_line_wire_the_packages_together():
    both = sorted(str(p) for p in modules() if {"sim", "symbolic"} <= imported(p) or
                  (p.parts[0] != "sim" and "sim" in imported(p)))
    assert all(p == "vsl/cli.py" or p.startswith("sim/experiments/") for p in both), both
    assert "vsl/cli.py" in both


def test_only_the_simulator_imports_pybullet():
    assert all(p.parts[0] == "sim" for p in modules() if "pybullet" in imported(p))


def test_modules_and_functions_stay_small():
    """DESIGN.md: a file does one thing; no module over 400 lines, no function of 80 lines or more."""
    big, long = [], []
    for path in modules():
        text = (ROOT / path).read_text(encoding="utf-8")
        if len(text.splitlines()) > 400:
            big.append(f"{path}: {len(text.splitlines())} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.end_lineno - node.lineno + 1 >= 80:
                long.append(f"{path}:{node.lineno} {node.name} ({node.end_lineno - node.lineno + 1} lines)")
    assert not big and not long, big + long

"""The rules of docs/design.md on what may import what, checked on every module's syntax tree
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
    assert "vsl/execution/executive.py" in found and "sim/experiments/episode.py" in found
    assert "symbolic" in found["sim/experiments/episode.py"] and "pybullet" in found["sim/world.py"]
    assert "sim" in found["vsl/cli/run.py"]


@pytest.mark.parametrize("path", [p for p in modules() if p.parts[0] == "vsl" and p.parts[1] != "cli"], ids=str)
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
    assert all(p.startswith(("vsl/cli/", "sim/experiments/")) for p in both), both
    assert "vsl/cli/run.py" in both


def test_only_the_simulator_imports_pybullet():
    assert all(p.parts[0] == "sim" for p in modules() if "pybullet" in imported(p))


def test_modules_and_functions_stay_small():
    """docs/design.md: a file does one thing; no module over 400 lines, no function of 80 lines or more."""
    big, long = [], []
    for path in modules():
        text = (ROOT / path).read_text(encoding="utf-8")
        if len(text.splitlines()) > 400:
            big.append(f"{path}: {len(text.splitlines())} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.end_lineno - node.lineno + 1 >= 80:
                long.append(f"{path}:{node.lineno} {node.name} ({node.end_lineno - node.lineno + 1} lines)")
    assert not big and not long, big + long


# The layers of vsl/, bottom to top (docs/design.md): a module imports only from its own layer and
# those below it; pictures and execution are peers that do not import each other.
LAYERS = {"errors": 0, "tolerances": 0, "io": 0, "paths": 0, "geometry": 0, "records": 0, "provenance": 0,
          "camera": 1, "perception": 2, "learning": 3, "pictures": 4, "execution": 4,
          "settings": 5, "__init__": 5, "cli": 6, "__main__": 6}


def vsl_layer_imports(source: str) -> set[str]:
    """The layers of ``vsl`` that a module's source imports (``vsl`` alone is the package's API, layer 5)."""
    out = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [f"vsl.{a.name}" for a in node.names] if node.module == "vsl" else [node.module]
        else:
            continue
        for name in names:
            parts = name.split(".")
            if parts[0] == "vsl":
                out.add(parts[1] if len(parts) > 1 and parts[1] in LAYERS else "__init__")  # vsl.X: X's layer
    return out


def test_every_module_of_vsl_sits_in_a_known_layer():
    assert {p.parts[1].removesuffix(".py") for p in modules() if p.parts[0] == "vsl"} <= set(LAYERS)


def layer_breaches(layer: str, source: str) -> list[str]:
    return sorted(them for them in vsl_layer_imports(source)
                  if LAYERS[them] > LAYERS[layer] or (LAYERS[them] == LAYERS[layer] == 4 and them != layer))


@pytest.mark.parametrize("path", [p for p in modules() if p.parts[0] == "vsl"], ids=str)
def test_a_layer_imports_only_its_own_and_those_below(path):
    mine = path.parts[1].removesuffix(".py")
    wrong = layer_breaches(mine, (ROOT / path).read_text(encoding="utf-8"))
    assert not wrong, f"{path} ({mine}, layer {LAYERS[mine]}) imports {wrong}"


def test_the_layer_rule_sees_a_breach():
    assert layer_breaches("perception", "def f():\n    from vsl.execution.executive import look\n") == ["execution"]
    assert layer_breaches("camera", "import vsl\n") == ["__init__"]
    assert layer_breaches("pictures", "from vsl.execution import replay\n") == ["execution"]
    assert layer_breaches("execution", "from vsl.learning.task import LearnedTask\nfrom vsl import errors\n") == []

"""docs/task-files.md against the reader: its example is a task the tutor can perform, its error
lines are the reader's, and every key, pattern, relation, turn-taking and variant the code knows is
on the page."""

import ast
import re
import tomllib
from pathlib import Path

import pytest

from sim.experiments.variants import VARIANTS
from sim.taskfile import parse_task
from sim.taskspec import CAPABILITIES, RELATIONS, TURNS
from sim.textures import PATTERNS
from vsl.errors import TaskFileError

ROOT = Path(__file__).resolve().parents[1]
PAGE = (ROOT / "docs" / "task-files.md").read_text(encoding="utf-8")


def blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", PAGE, re.S)


EXAMPLE = blocks("toml")[0]


def allowed_keys() -> set[str]:
    """Every key the reader accepts: the sets it passes to ``unknown_keys``."""
    keys = set()
    for module in ("sim/taskfile.py", "sim/taskreader.py"):
        for node in ast.walk(ast.parse((ROOT / module).read_text(encoding="utf-8"))):
            if isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "unknown_keys":
                keys |= {e.value for e in node.args[0].elts}
    return keys


def test_the_example_is_a_valid_task_and_every_toml_block_is_toml():
    task = parse_task(EXAMPLE, "block-and-cube.toml")
    assert task.name == "block-and-cube" and len(task.demo_operations) == 2
    for block in blocks("toml"):
        tomllib.loads(block)


def test_the_error_lines_on_the_page_are_the_readers():
    shown = [line for line in PAGE.splitlines() if line.startswith("vsl: error: my-task.toml: ")]
    edits = [("box = [0.07, 0.04, 0.03]", "box = [0.07, 0.04]"), ("symmetry_deg = 180", "symmetry_deg = 400"),
             ('{ object = "block", on = "tray" }', '{ object = "block", on = "trays" }')]
    assert len(shown) == len(edits)
    for line, (old, new) in zip(shown, edits):
        assert old in EXAMPLE
        with pytest.raises(TaskFileError) as e:
            parse_task(EXAMPLE.replace(old, new, 1), "my-task.toml")
        assert f"vsl: error: {e.value}" == line


def test_every_key_and_every_value_the_code_knows_is_on_the_page():
    keys = allowed_keys()
    assert {"symmetry_deg", "side_color", "gap", "classify", "yaw_tol_deg", "dynamic"} <= keys
    missing = sorted(k for k in keys if f"`{k}`" not in PAGE and f"{k} =" not in PAGE)
    assert not missing, missing
    for values in (CAPABILITIES, RELATIONS, TURNS, PATTERNS):
        assert all(f"`{v}`" in PAGE for v in values), values
    assert all(f"| `{v}` |" in PAGE for v in VARIANTS)


def test_the_example_is_demonstrated_to_its_own_success():
    from sim.experiments.task_check import try_task

    trial = try_task(parse_task(EXAMPLE, "block-and-cube.toml"))
    assert trial.ok, trial.problems
    assert trial.score.success and len(trial.score.checks) == 2


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["direct", "symbolic"])
def test_the_example_is_reproduced_in_both_modes(mode):
    from sim.experiments.episode import EpisodeConfig, run_episode

    episode = run_episode(parse_task(EXAMPLE, "block-and-cube.toml"), EpisodeConfig(mode=mode, seed=0))
    assert episode.success, episode.score.to_dict()

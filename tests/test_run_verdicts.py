"""What `vsl run` says at the end: a failed episode is a failure (its steps, then `FAILURE: <relation>:
<why>`, exit 3), not an error; pictures only where asked; an edited problem judged on ground truth."""

import json
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from sim.experiments.episode import EpisodeConfig, _demonstrate
from sim.experiments.user_goal import bodies_of_symbols, judge_goal
from sim.taskfile import load_task
from sim.world import SimWorld
from vsl.cli.text import verdict_line


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "vsl", *args], capture_output=True, text=True, cwd=cwd)


def test_an_object_missing_from_the_world_is_a_failed_episode_in_both_modes(tmp_path):
    r = run("run", "alphabet-ordering", "--mode", "direct", "--variant", "object-missing", "--seed", "0", cwd=tmp_path)
    assert r.returncode == 3, r.stderr
    assert "Traceback" not in r.stderr and "vsl: error" not in r.stderr
    lines = r.stdout.rstrip().splitlines()
    assert any(line.startswith("  step 1: FAIL") and "no match in the world" in line for line in lines)
    assert lines[-1].startswith("FAILURE: near ") and "mm off" in lines[-1]  # the first relation that fails, and why
    assert "--pictures DIR draws what step 1 saw" in r.stdout
    assert list(tmp_path.iterdir()) == []  # no pictures without --pictures
    pictures = tmp_path / "pictures"
    r = run("run", "alphabet-ordering", "--variant", "object-missing", "--seed", "0", "--pictures", str(pictures),
            cwd=tmp_path)
    assert r.returncode == 3, r.stderr
    last = r.stdout.strip().splitlines()[-1]
    assert last.startswith("FAILURE: ") and "the goal names orange-block, which the robot cannot see" in last
    assert (pictures / "before_after.png").is_file()


def _result(success, relations, message="", steps=(), edited=None):
    out = {"success": success, "score": {"relations": relations}, "reproduction": {"message": message},
           "operations": [{"step": k, "reason": reason} for k, reason in steps]}
    if edited is not None:
        out["edited_goal"] = edited
    return out


def test_the_verdict_names_the_first_relation_that_fails_and_why():
    rel = [{"relation": "on", "object": "small", "reference": "base3", "holds": True, "why": ""},
           {"relation": "on", "object": "large", "reference": "base3", "holds": False, "why": "12.0 mm off"},
           {"relation": "on", "object": "medium", "reference": "large", "holds": False, "why": "9.0 mm off"}]
    line = verdict_line(_result(False, rel, "operation 2: no match", steps=[(1, ""), (2, "operation 2: no match")]))
    assert line == "FAILURE: on large base3: 12.0 mm off (and 1 more); the robot stopped at step 2"
    assert verdict_line(_result(True, rel[:1])) == "SUCCESS (judged on ground truth)"
    edited = [{"fact": ["at1", "a", "b"], "holds": None, "why": "belief"},
              {"fact": ["on", "a", "c"], "holds": False, "why": "big rests on table"}]
    assert verdict_line(_result(False, [], edited=edited)) == "FAILURE: (on a c): big rests on table"


@pytest.fixture(scope="module")
def hanoi_world():
    task = load_task("tower-of-hanoi")
    landmarks = _demonstrate(task, EpisodeConfig(seed=0)).landmarks
    world = SimWorld.create(task, with_robot=False)
    world.lay_out_demonstration(np.random.default_rng([0, 1]))
    yield task, landmarks, world
    world.close()


def test_an_edited_goal_is_judged_on_the_bodies_its_symbols_stand_for(hanoi_world):
    task, landmarks, world = hanoi_world
    first = task.demo_operations[0].object  # the body the tutor moved first
    names = {first: first}
    # a learned object of operation 1, a landmark learned where base1 lay, and one learned nowhere
    base1 = landmarks["base1"]
    square = np.array([[base1[0] + dx, base1[1] + dy] for dx, dy in ((-.05, -.04), (.05, -.04), (.05, .04),
                                                                        (-.05, .04))])
    instances = [SimpleNamespace(name="blue-bar", kind="object", operations=(1,), polygon=None),
                 SimpleNamespace(name="pad-a", kind="landmark", operations=(), polygon=square),
                 SimpleNamespace(name="pad-x", kind="landmark", operations=(), polygon=square + 0.5)]
    names = bodies_of_symbols(instances, task, landmarks)
    assert names["blue-bar"] == first and names["pad-a"] == "base1" and "pad-x" not in names
    under = next(p.on for p in task.demo_start if getattr(p, "object", None) == first)  # where it lies at the start
    names["under"] = under
    checks = {c.fact: c for c in judge_goal(world.scene, {("on", "blue-bar", "under"), ("on", "blue-bar", "pad-x"),
                                                          ("on", "blue-bar", "table"), ("at1", "blue-bar", "pad-a")},
                                            names)}
    assert checks[("on", "blue-bar", "under")].holds is True
    assert checks[("on", "blue-bar", "table")].holds is False and under in checks[("on", "blue-bar", "table")].why
    assert checks[("on", "blue-bar", "pad-x")].holds is None  # stands for no body: left to the belief
    assert checks[("at1", "blue-bar", "pad-a")].holds is None


@pytest.mark.slow
def test_run_with_an_edited_problem_is_judged_on_ground_truth(hanoi_demo, tmp_path):
    out = tmp_path / "pddl"
    r = run("pddl", str(hanoi_demo), "--world", str(hanoi_demo / "op01_pre.png"), "--world-depth",
            str(hanoi_demo / "op01_pre_depth.png"), "--out", str(out), "--json", str(tmp_path / "p.json"))
    assert r.returncode == 0, r.stderr
    goal = json.loads((tmp_path / "p.json").read_text())["goal"]
    text = (out / "problem.pddl").read_text()
    start = text.index("(:goal")
    one = next(g for g in goal if g.startswith("on "))
    (tmp_path / "edited.pddl").write_text(text[:start] + f"(:goal (and ({one})))\n)\n")
    r = run("run", "tower-of-hanoi", "--problem", str(tmp_path / "edited.pddl"), "--json", str(tmp_path / "r.json"))
    assert "Traceback" not in r.stderr
    result = json.loads((tmp_path / "r.json").read_text())
    assert [c["fact"] for c in result["edited_goal"]] == [one.split()]
    assert (r.returncode == 0) == result["success"] == bool(result["edited_goal"][0]["holds"])
    assert "the edited goal on ground truth" in r.stdout

"""More objects than demonstrated: a three-disk demonstration reproduced with four and five disks.

The extra disks were never in the demonstration; the robot finds them in the height map
and its size-ordered goal takes them in. Perception and planning are checked on the
rendered start world; the full runs with the arm are marked slow."""

import numpy as np
import pytest

from sim.experiments.episode import EpisodeConfig, _world, demonstrate, resolve, run_episode
from sim.taskfile import load_task
from symbolic.bridge import problem_for
from symbolic.learn import build_model
from symbolic.pddl import write_pddl
from symbolic.perceive import UNSEEN, perceive, world_goal
from symbolic.planning import PlanStatus, plan
from vsl.calibrators import FiducialCalibrator
from vsl.interaction import look
from vsl.learning import learn


@pytest.fixture(scope="module")
def hanoi_model():
    task = load_task("tower-of-hanoi")
    demo = demonstrate(task, EpisodeConfig(seed=0))
    learned = learn(demo)
    return task, learned, build_model(learned)


@pytest.mark.parametrize("variant,disks,moves", [("four-disks", 4, 15), ("five-disks", 5, 31)])
def test_unseen_disks_are_found_and_the_plan_has_the_optimal_length(hanoi_model, tmp_path, variant, disks, moves):
    task, learned, model = hanoi_model
    judged, _, _ = resolve(task, variant)
    config = EpisodeConfig(seed=1, variant=variant)
    with _world(judged, config) as world:
        view = look(world, FiducialCalibrator(world.scene.fiducials), learned.views[0].canvas)
        truth = {n: world.scene.pose(n) for n in ("xlarge", "large", "medium", "small", "tiny")}
    seen = perceive(view, model)
    stack = [t for t in seen.things.values() if t.kind == "object"]
    assert len(stack) == disks
    unseen = sorted((t for t in stack if t.type == UNSEEN), key=lambda t: -t.area)
    assert len(unseen) == disks - 3
    # the largest unseen one is the extra-large disk at the bottom, 12 cm long, where it lies
    assert abs(unseen[0].size[0] - 0.12) < 0.008
    assert np.linalg.norm(unseen[0].centre - [truth["xlarge"].x, truth["xlarge"].y]) < 0.01
    goal = world_goal(model, seen)
    assert len(goal) == disks and all(a[0] == "on" for a in goal)
    paths = write_pddl(tmp_path, model.domain, problem_for(model, seen, goal))
    result = plan(paths, "fast-downward-opt", 60)
    assert result.status is PlanStatus.SOLVED and result.length == moves


@pytest.mark.slow
@pytest.mark.parametrize("variant,moves", [("four-disks", 15), ("five-disks", 31)])
def test_more_disks_than_shown_are_stacked_with_the_arm(variant, moves):
    r = run_episode(load_task("tower-of-hanoi"), EpisodeConfig(mode="symbolic", seed=0, variant=variant)).to_dict()
    assert r["success"], r["score"]
    assert r["reproduction"]["plans"][0]["length"] == moves
    sizes = {"tiny": 1, "small": 2, "medium": 3, "large": 4, "xlarge": 5}
    for step in r["operations"]:  # ground truth: never a larger disk on a smaller one
        t = step["truth"]
        assert t["support"] not in sizes or sizes[t["moved"]] < sizes[t["support"]], step

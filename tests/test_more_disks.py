"""More objects than demonstrated: a three-disk demonstration reproduced with four and five disks.

The extra disks were never in the demonstration; the robot finds them in the height map
and its size-ordered goal takes them in. Perception and planning are checked on the
rendered start world; a disk hidden under others is tracked through a whole solution, each
move made by the robot's own placement (a hand puts the disk there, no arm); the full runs
with the arm are marked slow."""

import numpy as np
import pytest

from sim.experiments.episode import EpisodeConfig, _world, demonstrate, resolve, run_episode
from sim.scoring import support_of
from sim.taskfile import load_task
from symbolic import core
from symbolic.bridge import placement, problem_for
from symbolic.learn import build_model
from symbolic.pddl import write_pddl
from symbolic.perceive import UNSEEN, perceive, world_goal
from symbolic.planning import PlanStatus, plan
from vsl.camera.calibrators import FiducialCalibrator
from vsl.geometry import Pose
from vsl.execution.interaction import look
from vsl.learning.task import learn

DISKS = ("xlarge", "large", "medium", "small", "tiny")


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


def _bodies(seen, scene) -> dict[str, str]:
    """Which body each perceived thing is, on ground truth: the one nearest in place and height."""
    bodies = [n for n, b in scene.bodies.items() if b.kind != "fiducial" and abs(scene.pose(n).x) < 0.5]
    out = {}
    for t in seen.things.values():
        cost = {n: np.linalg.norm(t.centre - [scene.pose(n).x, scene.pose(n).y]) + 3 * abs(t.top - scene.top_z(n))
                for n in bodies}
        out[t.name] = min(cost, key=cost.get)
    assert len(set(out.values())) == len(out), out
    return out


def _solve_by_hand(hanoi_model, tmp_path, variant, seed):
    """Plan on the start world, then make every move where the robot means to put the disk (a
    millimetre or two off, as an arm would) and look again, checking after each move that
    every disk the robot perceives rests on what it truly rests on, the hidden ones too."""
    task, learned, model = hanoi_model
    judged, _, _ = resolve(task, variant)
    rng = np.random.default_rng(7)
    with _world(judged, EpisodeConfig(seed=seed, variant=variant)) as world:
        scene, calibrator = world.scene, FiducialCalibrator(world.scene.fiducials)
        seen = perceive(look(world, calibrator, learned.views[0].canvas), model)
        body = _bodies(seen, scene)
        goal = world_goal(model, seen)
        result = plan(write_pddl(tmp_path, model.domain, problem_for(model, seen, goal)), "fast-downward-opt", 60)
        assert result.status is PlanStatus.SOLVED
        for k, (name, args) in enumerate(result.actions, 1):
            obj, target = placement(model, seen, core.instantiate(model.domain.schema(name), args))
            under = body[args[-1]]
            x, y = target.centre + rng.normal(0, 0.001, 2)
            scene.set_pose(body[obj.name], Pose(float(x), float(y), scene.top_z(under) + 0.0105, target.yaw))
            scene.settle()
            seen = perceive(look(world, calibrator, learned.views[0].canvas), model, seen, moved={obj.name: target})
            on = {a[1]: a[2] for a in seen.atoms if a[0] == "on"}
            assert set(on) == {n for n, b in body.items() if b in DISKS}, (k, name, args, on)  # none lost, none new
            for n, support in on.items():
                assert body.get(support, support) == support_of(scene, body[n]), (k, name, args, n, support)
        assert core.goal_reached(seen.atoms, goal)
        return result.length, {body[n]: support_of(scene, body[n]) for n in on}


def test_a_disk_hidden_under_others_is_tracked_through_the_four_disk_solution(hanoi_model, tmp_path):
    # in this world, perception of each view on its own loses the disk that was never shown
    length, final = _solve_by_hand(hanoi_model, tmp_path, "four-disks", seed=4)
    assert length == 15
    assert final == {"xlarge": "base2", "large": "xlarge", "medium": "large", "small": "medium"}


def test_two_disks_never_shown_are_tracked_through_the_five_disk_solution(hanoi_model, tmp_path):
    length, final = _solve_by_hand(hanoi_model, tmp_path, "five-disks", seed=4)
    assert length == 31
    assert final == {"xlarge": "base2", "large": "xlarge", "medium": "large", "small": "medium", "tiny": "small"}


def test_a_disk_never_shown_is_judged_as_the_top_of_the_stack_where_the_robot_saw_it():
    """Ground truth for a step on a disk the demonstration never had: of the stack where the robot
    saw it, the disk it can pick up (the top one), not whichever lies nearest in the plane."""
    from sim.experiments.judge import judge_step
    from vsl.execution.executive import Intent, Step
    from vsl.geometry import PickPlace
    from vsl.records import ExecutionReport

    task = load_task("tower-of-hanoi")
    judged, _, _ = resolve(task, "five-disks")
    with _world(judged, EpisodeConfig(seed=0, variant="five-disks")) as world:
        scene = world.scene
        before = {n: scene.pose(n) for n, b in scene.bodies.items() if b.kind != "fiducial"}
        tiny, base = before["tiny"], before["base2"]
        scene.set_pose("tiny", Pose(base.x, base.y, scene.top_z("base2") + 0.0105, base.yaw))
        scene.settle()
        # seen a few millimetres off the stack's centre, nearer in the plane to another disk of it
        seen = min((before[n] for n in DISKS[:-1]), key=lambda q: np.hypot(q.x - tiny.x, q.y - tiny.y))
        xy = (tiny.x + 2 * (seen.x - tiny.x) + 1e-4, tiny.y + 2 * (seen.y - tiny.y))
        intent = Intent("unseen2", xy, "on", "teal-pad", (base.x, base.y))
        step = Step(1, "a step", intent, PickPlace(Pose(*xy, 0.0, 0.0), Pose(base.x, base.y, 0.0, 0.0), 0.05),
                    ExecutionReport(True), True, "", 0.0, 0.0)
        verdict = judge_step(scene, judged, step, {"moved": "tiny"}, before)
        assert verdict.succeeded and verdict.expected["objects"] == ["tiny"], verdict

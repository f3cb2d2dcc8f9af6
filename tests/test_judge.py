"""Ground truth on one step, the same for both modes: the right object, and the relation it was meant to make."""

import pytest

from sim.experiments.episode import EpisodeConfig, _world
from sim.experiments.judge import judge_step
from sim.taskfile import load_task
from vsl.execution.executive import Intent, Step
from vsl.geometry import PickPlace, Pose
from vsl.records import ExecutionReport


@pytest.fixture()
def hanoi():
    task = load_task("tower-of-hanoi")
    with _world(task, EpisodeConfig(seed=0)) as world:
        yield task, world.scene


def poses(scene):
    return {n: scene.pose(n) for n, b in scene.bodies.items() if b.kind != "fiducial"}


def step(intent, place=(0.0, 0.0)):
    command = PickPlace(Pose(0.0, 0.0, 0.0, 0.0), Pose(place[0], place[1], 0.0, 0.0), 0.05)
    return Step(1, "a step", intent, command, ExecutionReport(True), True, "", 0.0, 0.0)


def test_a_step_that_repeats_a_demonstrated_operation_is_judged_as_that_operation(hanoi):
    task, scene = hanoi
    first = task.demo_operations[0]
    before = poses(scene)
    scene.apply(first)
    intent = Intent("blue-bar", (0.0, 0.0), "on", "teal-pad", None, (1,), 1)
    verdict = judge_step(scene, task, step(intent), {"moved": first.object}, before)
    assert verdict.succeeded, verdict
    assert verdict.check.xy_error < 0.002 and verdict.support == first.on
    # the same place reached by another object: the wrong object moved
    wrong = judge_step(scene, task, step(intent), {"moved": "medium"}, before)
    assert not wrong.succeeded and "moved medium instead of small" in wrong.reason


def test_a_planner_move_no_demonstration_made_is_judged_by_what_the_object_rests_on(hanoi):
    task, scene = hanoi
    before = poses(scene)
    first = task.demo_operations[0]  # the small disk onto a base
    scene.apply(first)
    on = before[first.on]
    other = next(n for n in ("base1", "base2", "base3") if n != first.on)
    right = Intent("blue-bar", (0.0, 0.0), "on", "some-pad", (on.x, on.y), (1,), 0)
    wrong = Intent("blue-bar", (0.0, 0.0), "on", "some-pad", (before[other].x, before[other].y), (1,), 0)
    assert judge_step(scene, task, step(right), {"moved": "small"}, before).succeeded
    verdict = judge_step(scene, task, step(wrong), {"moved": "small"}, before)
    assert not verdict.succeeded and f"rests on {first.on}, not on {other}" in verdict.reason


def test_a_placement_next_to_something_is_judged_by_where_the_object_lies(hanoi):
    task, scene = hanoi
    before = poses(scene)
    scene.apply(task.demo_operations[0])
    now = scene.pose("small")
    intent = Intent("blue-bar", (0.0, 0.0), "at1", "orange-pad", None, (1,), 0)
    assert judge_step(scene, task, step(intent, (now.x, now.y)), {"moved": "small"}, before).succeeded
    far = judge_step(scene, task, step(intent, (now.x + 0.05, now.y)), {"moved": "small"}, before)
    assert not far.succeeded and "50.0 mm from where it was put" in far.reason


def test_nothing_executed_or_nothing_moved_is_a_failure(hanoi):
    task, scene = hanoi
    intent = Intent("blue-bar", (0.0, 0.0), "on", "teal-pad", None, (1,), 1)
    stuck = Step(1, "a step", None, None, None, False, "not in view", 0.0, 0.0)
    assert not judge_step(scene, task, stuck, None, {}).succeeded
    verdict = judge_step(scene, task, step(intent), {"moved": None}, poses(scene))
    assert not verdict.succeeded and verdict.reason == "nothing moved"


def test_an_object_reference_is_the_object_not_the_base_under_it(hanoi):
    task, scene = hanoi
    for placement in task.demo_operations[:3]:  # the small disk ends on the medium one, which is on a base
        before = poses(scene)
        scene.apply(placement)
    third = task.demo_operations[2]
    medium = before[third.on]
    ops = tuple(k + 1 for k, p in enumerate(task.demo_operations) if p.object == third.on)
    intent = Intent("blue-bar", (0.0, 0.0), "on", "green-bar", (medium.x, medium.y), (1,), 0, "object", ops)
    verdict = judge_step(scene, task, step(intent), {"moved": third.object}, before)
    assert verdict.succeeded, verdict
    assert verdict.expected["reference"] == third.on


@pytest.fixture()
def two_stacks():
    task = load_task("two-stacks")
    with _world(task, EpisodeConfig(seed=0)) as world:
        yield task, world.scene


@pytest.mark.parametrize("turn_deg, holds", [(0.0, True), (180.0, True), (90.0, False), (8.0, False)])
def test_a_thing_on_a_half_turn_symmetric_support_may_face_either_of_its_ends(two_stacks, turn_deg, holds):
    # the striped block (symmetry 180 deg) cannot be told from its half-turn, so neither can the
    # letter tile's two ways of lying on it; the tile itself (symmetry 360) must still be turned right
    import math

    from sim.scoring import check_relation
    from sim.taskspec import SuccessRelation

    task, scene = two_stacks
    rel = next(r for r in task.success if r.object == "tile")
    assert rel.reference == "block" and scene.bodies["block"].symmetry == pytest.approx(math.pi)
    block = Pose(0.10, 0.05, scene.bodies["block"].shape.height / 2, math.radians(30.0))
    scene.set_pose("block", block)
    dx, dy, dyaw = rel.offset
    yaw = block.yaw + math.radians(turn_deg)
    c, s = math.cos(yaw), math.sin(yaw)
    z = scene.top_z("block") + scene.bodies["tile"].shape.height / 2
    scene.set_pose("tile", Pose(block.x + c * dx - s * dy, block.y + s * dx + c * dy, z, yaw + dyaw))
    check = check_relation(scene, SuccessRelation("on", "tile", "block", rel.offset), task.scoring)
    assert check.holds is holds, check.why
    assert check.xy_error < 1e-3

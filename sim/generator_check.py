"""The check every generated task passes before it is written (:mod:`sim.generator`).

The task is laid out in the simulator as episode seed 0 lays it out, once at the
demonstration's start and once at the reproduction's, and the tutor performs the
demonstrated operations in each layout. A task passes when, in both:

- every pick and every place, and the points above them at the arm's hover height, are
  within the arm's reach with the hand pointing down (closing along either axis of the
  object);
- no place overlaps anything but what its object rests on (by
  :data:`OVERLAP_GAP`), nor, in reproduction, where any other object lies at the start
  (so that the operations can be done in any order the planner chooses);
- every object stays where it was put (within :data:`STAYS_MM` and :data:`STAYS_DEG`,
  and flat);
- the task's own success relations hold at the end, judged on ground truth.
"""

from __future__ import annotations

import math

import numpy as np

from sim.generator_draw import convex_hull, separated
from sim.scoring import score_task, support_of
from sim.taskfile import parse_task
from sim.taskspec import Placement, TaskSpec
from sim.world import SimWorld
from vsl.errors import VslError
from vsl.geometry import Pose, angle_difference

OVERLAP_GAP = 0.004  # m
STAYS_MM = 3.0
STAYS_DEG = 2.0
MAX_TILT_DEG = 2.0


def check_task_text(text: str, name: str) -> list[str]:
    """The problems of the task file ``text`` (empty: it passes)."""
    return check_task(parse_task(text, name))


def check_task(task: TaskSpec, seed: int = 0) -> list[str]:
    problems: list[str] = []
    with SimWorld.create(task, with_robot=True) as world:
        for label, key, start in (("demonstration", 1, task.demo_start), ("reproduction", 2, task.repro_start)):
            try:
                world.scene.lay_out(start, np.random.default_rng([seed, key]))
            except VslError as e:
                problems.append(f"{label}: {e}")
                continue
            problems += [f"{label}: {p}" for p in _perform(world, task, label == "reproduction")]
            if problems:
                break
            score = score_task(world.scene, task)
            if not score.success:
                problems.append(f"{label}: the tutor's operations do not reach the task's success: "
                                + "; ".join(f"{c.object} {c.relation} {c.reference}: {c.why}"
                                            for c in score.checks if not c.holds))
    return problems


def _chain(scene, name: str) -> set[str]:
    """``name`` and what it rests on, down to the table (ground truth)."""
    out: set[str] = set()
    while name != "table" and name not in out:
        out.add(name)
        name = support_of(scene, name)
    return out


def _hull(scene, name: str, pose: Pose | None = None) -> np.ndarray:
    return convex_hull(scene.footprint(name, pose))


def _perform(world: SimWorld, task: TaskSpec, against_starts: bool) -> list[str]:
    scene = world.scene
    starts = {o.name: _hull(scene, o.name) for o in task.objects}
    for op in task.demo_operations:
        target = scene.target_pose(op)
        poly = _hull(scene, op.object, target)
        under = _chain(scene, op.on) if op.on else set()
        for name, body in scene.bodies.items():
            if body.kind == "fiducial" or name == op.object or name in under:
                continue
            if not separated(poly, _hull(scene, name), OVERLAP_GAP):
                return [f"{op.object}'s place overlaps {name}"]
            if against_starts and name in starts and not separated(poly, starts[name], OVERLAP_GAP):
                return [f"{op.object}'s place overlaps where {name} lies at the start"]
        for what, pose in (("pick", scene.pose(op.object)), ("place", target)):
            if not _reachable(world.robot, pose):
                return [f"{op.object}'s {what} at ({1000 * pose.x:.0f}, {1000 * pose.y:.0f}, "
                        f"{1000 * pose.z:.0f}) mm is out of the arm's reach"]
        scene.apply(op)
        moved = _stays(scene, op, target)
        if moved:
            return [moved]
    return []


def _stays(scene, op: Placement, target: Pose) -> str:
    now = scene.pose(op.object)
    body = scene.bodies[op.object]
    xy = 1000 * now.distance_xy(target)
    turn = math.degrees(abs(angle_difference(now.yaw, target.yaw, body.symmetry)))
    tilt = math.degrees(scene.tilt(op.object))
    if xy > STAYS_MM or turn > STAYS_DEG or tilt > MAX_TILT_DEG or abs(now.z - target.z) > 0.003:
        return (f"{op.object} does not stay where it was put ({xy:.1f} mm, {turn:.1f} deg off, "
                f"tilted {tilt:.1f} deg, {1000 * (now.z - target.z):+.1f} mm in height)")
    return ""


def _reachable(robot, pose: Pose) -> bool:
    """Whether the hand reaches ``pose`` and the point above it, closing along either axis."""
    hover = robot.config.hover_height
    for turn in (0.0, math.pi / 2, math.pi, 3 * math.pi / 2):
        yaw = pose.yaw + turn
        if all(robot.configuration_for(Pose(pose.x, pose.y, z, yaw)) is not None
               for z in (pose.z, pose.z + hover)):
            return True
    return False


__all__ = ["OVERLAP_GAP", "check_task", "check_task_text"]

"""Every step of both modes judged alike on ground truth: did the right object move, and does
the relation the step was meant to make hold?

The robot states what a step means in its own terms (:class:`vsl.execution.executive.Intent`): the
thing it moves, the demonstrated operations that moved that thing, the relation and the
reference (with where it saw them). Judging maps those onto the simulator's bodies:

* the right object: one of the bodies the demonstrated operations moved (any of its
  look-alikes); for an object the demonstration never had, the body nearest to where the
  robot saw it;
* the relation: a step that repeats a demonstrated operation is checked as that operation
  (:func:`sim.scoring.check_placement`, the same check as the final score); any other
  ``on`` step by what the moved body rests on (the body nearest to where the robot saw the
  reference, or one of its look-alikes); any other placement by whether the body lies where
  the arm was told to put it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.scene import Scene
from sim.scoring import RelationCheck, check_placement, pose_dict, support_of
from sim.taskspec import TaskSpec
from vsl.execution.executive import Step
from vsl.geometry import Pose


@dataclass(frozen=True)
class Verdict:
    """Ground truth on one step."""

    succeeded: bool
    reason: str  # why not, if not
    expected: dict  # the object (bodies that count), the relation, the reference
    moved: str | None = None
    support: str | None = None
    pose: Pose | None = None
    check: RelationCheck | None = None

    def to_dict(self) -> dict:
        d = {"succeeded": self.succeeded, "expected": self.expected}
        if self.reason:
            d["truth_reason"] = self.reason
        if self.moved is not None or self.pose is not None:
            d["truth"] = {"moved": self.moved, "support": self.support,
                          "pose": pose_dict(self.pose) if self.pose is not None else None}
            if self.check is not None:
                d["truth"].update(position_error_mm=1000 * self.check.xy_error,
                                  yaw_error_deg=math.degrees(self.check.yaw_error),
                                  z_error_mm=1000 * self.check.z_error)
        return d


def _nearest(poses: dict[str, Pose], xy: tuple[float, float] | None, names, stacked: float = 0.015) -> str | None:
    """The body nearest to where the robot saw it; of a stack there (bodies within ``stacked`` of
    that place), the top one: the robot only picks up, or puts onto, what has nothing on it."""
    names = [n for n in names if n in poses]
    if xy is None or not names:
        return None
    d = {n: math.hypot(poses[n].x - xy[0], poses[n].y - xy[1]) for n in names}
    here = min(d.values()) + stacked
    return max((n for n in names if d[n] <= here), key=lambda n: poses[n].z)


def _groups(task: TaskSpec, operations) -> set[str]:
    """The bodies (with their look-alikes) that the demonstrated ``operations`` moved."""
    out: set[str] = set()
    for k in operations:
        if 1 <= k <= len(task.demo_operations):
            out.update(task.group_of(task.demo_operations[k - 1].object))
    return out


def _reference(scene: Scene, task: TaskSpec, intent, before: dict[str, Pose], moved: str) -> tuple[str, ...]:
    """The bodies that count as the reference the robot meant: the learned object it names (and its
    look-alikes), else the body of the reference's kind nearest to where the robot saw it."""
    if intent.reference_kind == "table" or intent.reference == "table":
        return ("table",)
    named = _groups(task, intent.reference_operations)
    if named:
        return tuple(sorted(named))
    kind = "object" if intent.reference_kind == "object" else "landmark"
    bodies = [n for n in before if n != moved and scene.bodies[n].kind == kind]
    near = _nearest(before, intent.reference_xy, bodies)
    return task.group_of(near) if near else ()


def judge_step(scene: Scene, task: TaskSpec, step: Step, truth: dict | None, before: dict[str, Pose]) -> Verdict:
    """The verdict on ``step`` right after it; ``truth`` is the world's ground-truth log entry of
    its command (None if nothing was executed), ``before`` every body's pose before it."""
    intent = step.intent
    if intent is None or truth is None:
        return Verdict(False, step.reason or "nothing was executed", {})
    objects = [o.name for o in task.objects]
    group = _groups(task, intent.object_operations)
    if not group:  # an object the demonstration never had: the one where the robot saw it
        nearest = _nearest(before, intent.object_xy, objects)
        group.update(task.group_of(nearest) if nearest else ())
    expected = {"objects": sorted(group), "relation": intent.relation, "reference": intent.reference}
    moved = truth["moved"]
    if moved is None:
        return Verdict(False, "nothing moved", expected)
    support = support_of(scene, moved)
    pose = scene.pose(moved)  # as it is now: a person may have put it back already
    base = dict(expected=expected, moved=moved, support=support, pose=pose)
    if moved not in group:
        return Verdict(False, f"moved {moved} instead of {' or '.join(sorted(group))}", **base)
    if intent.operation and 1 <= intent.operation <= len(task.demo_operations):
        placement = task.demo_operations[intent.operation - 1]
        check = check_placement(scene, placement, task.scoring, task, moved)
        expected["reference"] = placement.on or placement.near or "table"
        return Verdict(check.holds, check.why if not check.holds else "", check=check, **base)
    if intent.relation == "on":
        want = _reference(scene, task, intent, before, moved)
        expected["reference"] = " or ".join(want) if want else intent.reference
        holds = support in want
        return Verdict(holds, "" if holds else f"{moved} rests on {support}, not on {expected['reference']}", **base)
    place = np.array([step.command.place.x, step.command.place.y])
    off = float(np.hypot(pose.x - place[0], pose.y - place[1]))
    holds = off <= task.scoring.xy_tol
    return Verdict(holds, "" if holds else f"{moved} lies {1000 * off:.1f} mm from where it was put", **base)


__all__ = ["Verdict", "judge_step"]

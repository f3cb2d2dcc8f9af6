"""Part II of Algorithm 4.7: reproduce learned operations in a new world by direct replay.

For each learned operation, in the demonstrated order (or, in classification mode,
the operation whose pre-pick observation matches the world best), the robot looks at
the world, finds the best match of the pre-pick observation (where the object is and
by how much it is turned, ``theta_pick``) and of the pre-place observation (where it
goes, ``theta_place``), turns them into a :class:`~vsl.geometry.PickPlace` command and
has the world execute it. Grounding one operation is :func:`ground`; it needs nothing
but a view of the world, so the symbolic planner uses it too.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, Iterable

import numpy as np

from vsl.calibration import Calibration, Canvas
from vsl.errors import VslError
from vsl.geometry import PickPlace, Pose, wrap_angle
from vsl.interaction import WaitParams, look, wait_for_change
from vsl.learning import LearnedOperation, LearnedTask
from vsl.matching import Match, MatchParams, NotFoundError, find_best_match
from vsl.view import TopView
from vsl.world import ExecutionReport, Snapshot, World

Calibrator = Callable[[Snapshot], Calibration]
Progress = Callable[[int, int, str], None]


@dataclass(frozen=True)
class GraspParams:
    place_clearance: float = 0.002  # release the object this far above its support (m)
    max_grasp_depth: float = 0.015  # grasp at most this far below the object's top (m)
    finger_reach: float = 0.035  # how far beyond the object's side the open fingers come down (m)
    finger_gap: float = 0.014  # the fingers open this much wider than the object on each side (m)


def finger_obstacle(view: TopView, centre: np.ndarray, closing_yaw: float, half_width: float,
                    reach: float) -> float:
    """Highest surface (m) under the two open fingers when the hand closes along ``closing_yaw``."""
    if view.height is None:
        return 0.0
    d = np.array([math.cos(closing_yaw), math.sin(closing_yaw)])
    n = np.array([-d[1], d[0]])
    r = np.linspace(half_width + 0.006, half_width + reach, 4)
    k = np.array([-0.008, 0.0, 0.008])
    pts = [np.asarray(centre) + side * ri * d + ki * n for side in (-1.0, 1.0) for ri in r for ki in k]
    return float(view.heights_at(np.array(pts), iterations=2).max())


def choose_grasp_axis(view: TopView, size: tuple[float, float], obj_xy: np.ndarray, obj_yaw: float,
                      place_xy: np.ndarray, turn: float, grasp: GraspParams) -> float:
    """The gripper yaw at the pick: across the object's width, or for a square-ish object the
    one of its two axes with the more room for the fingers at the pick and at the place
    (section 4.4.4: the object's bounding box decides the more convenient axis)."""
    length, width = size
    options = [obj_yaw + math.pi / 2]
    if length < 1.15 * width:
        options.append(obj_yaw)
    if len(options) == 1 or view.height is None:
        return options[0]

    def blocked(yaw: float) -> float:
        half = (length if abs(wrap_angle(yaw - obj_yaw)) < math.pi / 4 else width) / 2
        return max(finger_obstacle(view, obj_xy, yaw, half, grasp.finger_reach),
                   finger_obstacle(view, place_xy, yaw + turn, half, grasp.finger_reach))

    return min(options, key=blocked)


@dataclass(frozen=True, eq=False)
class GroundedAction:
    """One learned operation grounded in a world view: where the object is, where it goes."""

    operation: int
    object_pose: Pose  # the object now: x, y, top height, long-axis yaw
    target_pose: Pose  # the object after the place: x, y, top height, yaw
    command: PickPlace
    pick_match: Match
    place_match: Match
    perception_s: float

    def to_dict(self) -> dict:
        return {"operation": self.operation, "pick": self.object_pose.to_dict(), "place": self.target_pose.to_dict(),
                "theta_pick_deg": math.degrees(self.pick_match.theta),
                "theta_place_deg": math.degrees(self.place_match.theta),
                "pick_inliers": self.pick_match.inliers, "place_inliers": self.place_match.inliers,
                "pick_frame": self.pick_match.frame, "place_frame": self.place_match.frame,
                "pick_candidates": _candidates(self.pick_match),
                "place_candidates": _candidates(self.place_match),
                "perception_s": self.perception_s}


def _candidates(m: Match) -> list[dict]:
    return [{"method": c.method, "inliers": c.inliers, "score": c.score, "chosen": c is m.candidate}
            for c in m.candidates]


def ground(op: LearnedOperation, view: TopView, match: MatchParams | None = None,
           grasp: GraspParams | None = None, pick_match: Match | None = None,
           placed: Iterable[np.ndarray] = ()) -> GroundedAction:
    """Find operation ``op``'s object and place in ``view`` and build the arm command; the
    object is not one of those at ``placed`` (what the robot has already put in place)."""
    t0 = time.perf_counter()
    grasp = grasp or GraspParams()
    if pick_match is None:
        pick_match = find_best_match(view, op.pre_observation, match, what=f"{op.name}: the object to pick",
                                     avoid=tuple(placed))
    place_match = find_best_match(view, op.post_observation, match, what=f"{op.name}: the place")
    obj_yaw = wrap_angle(op.pick.yaw + pick_match.theta)
    target_yaw = wrap_angle(op.place.yaw + place_match.theta)
    top = view.height_at(pick_match.point) if view.height is not None else op.pick.top
    support = view.height_at(place_match.point) if view.height is not None else op.place.top - op.thickness
    obj = Pose(float(pick_match.point[0]), float(pick_match.point[1]), top, obj_yaw)
    target = Pose(float(place_match.point[0]), float(place_match.point[1]), support + op.thickness, target_yaw)
    command = pick_place_command(view, obj, target, op.pick.size, op.thickness, grasp)
    return GroundedAction(op.index, obj, target, command, pick_match, place_match, time.perf_counter() - t0)


def pick_place_command(view: TopView, obj: Pose, target: Pose, size: tuple[float, float], thickness: float,
                       grasp: GraspParams | None = None) -> PickPlace:
    """The arm command that moves an object seen at ``obj`` (centre, top height ``z``, long-axis
    yaw) so that it ends at ``target`` (centre, top height, yaw): the grasp in the middle of its
    height, across the axis with room for the fingers, the hand turned by the object's turn."""
    grasp = grasp or GraspParams()
    grip = min(thickness / 2, grasp.max_grasp_depth)
    turn = wrap_angle(target.yaw - obj.yaw)
    obj_xy, target_xy = np.array([obj.x, obj.y]), np.array([target.x, target.y])
    gripper = choose_grasp_axis(view, size, obj_xy, obj.yaw, target_xy, turn, grasp)
    across = size[0] if abs(wrap_angle(gripper - obj.yaw)) < math.pi / 4 or \
        abs(wrap_angle(gripper - obj.yaw)) > 3 * math.pi / 4 else size[1]
    return PickPlace(Pose(obj.x, obj.y, obj.z - grip, gripper),
                     Pose(target.x, target.y, target.z - grip + grasp.place_clearance, gripper + turn),
                     opening=across + 2 * grasp.finger_gap)


@dataclass(frozen=True)
class StepResult:
    operation: int
    ok: bool
    reason: str
    grounded: GroundedAction | None
    report: ExecutionReport | None
    perception_s: float
    execution_s: float
    view: TopView | None = field(default=None, repr=False, compare=False)  # what the robot saw, for pictures
    missing: object | None = field(default=None, repr=False, compare=False)  # the observation not found

    def to_dict(self) -> dict:
        d = {"operation": self.operation, "ok": self.ok, "reason": self.reason}
        if self.grounded is not None:
            d.update(self.grounded.to_dict())
            d["matching_s"] = d.pop("perception_s")
        d.update(perception_s=self.perception_s, execution_s=self.execution_s)
        if self.report is not None:
            d["arm"] = {"ok": self.report.ok, "reason": self.report.reason,
                        "grasp_force": self.report.grasp_force, "sim_time_s": self.report.duration_s}
        return d


@dataclass(frozen=True)
class ReproductionResult:
    mode: str
    steps: tuple[StepResult, ...]
    seconds: float
    tutor_operations: tuple[int, ...] = ()  # learned operations the robot saw the tutor do
    waits: int = 0  # turns the robot waited for (and saw) a change in the world

    @property
    def completed(self) -> bool:
        return all(s.ok for s in self.steps)

    def to_dict(self) -> dict:
        return {"mode": self.mode, "completed": self.completed, "seconds": self.seconds,
                "tutor_operations": list(self.tutor_operations), "waits": self.waits,
                "steps": [s.to_dict() for s in self.steps]}


def reproduce_direct(world: World, learned: LearnedTask, calibrator: Calibrator,
                     match: MatchParams | None = None, grasp: GraspParams | None = None,
                     classify: bool = False, stop_on_failure: bool = True,
                     progress: Progress | None = None, turns: str = "none",
                     wait: WaitParams | None = None) -> ReproductionResult:
    """Replay the learned policy in ``world`` (Algorithm 4.7, lines 13–17).

    With ``classify`` the robot does not follow the demonstrated order: at each turn it
    searches the pre-pick observations not used yet for the best match in the world
    (section 4.5.2, animals versus machines).

    The robot remembers where it has put things. An operation that in the demonstration
    took an object no earlier operation had touched does not pick one of those (a roof
    already on its house looks like any other roof); one that moved an object again may.

    With ``turns`` "alternate" the robot takes turns with a person: before each of its
    operations it waits until it sees the world change (:func:`vsl.interaction.wait_for_change`);
    operations whose object it then finds at its place were done by the person and are
    skipped. With "tutor-first" it waits once, then works alone.
    """
    t0 = time.perf_counter()
    canvas = learned.views[0].canvas
    pending = list(learned.operations)
    steps: list[StepResult] = []
    total = len(pending)
    placed: dict[int, np.ndarray] = {}  # operation -> where the robot put its object
    waiting = turns in ("tutor-first", "alternate")
    reference: TopView | None = None
    tutor_ops: list[int] = []
    waits = 0
    while pending:
        if waiting:
            if reference is None:
                reference = look(world, calibrator, canvas)
            turn = wait_for_change(world, calibrator, canvas, reference, wait)
            if turn is None:
                break  # nobody acts any more
            waits += 1
            view_t = time.perf_counter()
            view = turn.view
            view.features()
            for op in [o for o in pending if _done_already(o, view, match, tuple(placed.values()))]:
                pending.remove(op)
                tutor_ops.append(op.index)
            waiting = turns == "alternate"
            if not pending:
                break
        else:
            snap = world.observe()
            view_t = time.perf_counter()  # perception: from the new image to poses and angles
            view = TopView.from_snapshot(snap, calibrator(snap), canvas)
            view.features()
        if classify:
            try:
                op, pick_m = _classify(view, pending, match, tuple(placed.values()))
            except NotFoundError as e:
                steps.append(StepResult(0, False, str(e), None, None, time.perf_counter() - view_t, 0.0, view))
                if stop_on_failure and not waiting:
                    break
                reference = view  # nothing it knows in view: wait for the next change
                continue
        else:
            op, pick_m = pending[0], None
        pending.remove(op)
        again = learned.picked_from(op)
        if again is not None:
            placed.pop(again, None)
        try:
            g = ground(op, view, match, grasp, pick_match=pick_m, placed=tuple(placed.values()))
        except NotFoundError as e:
            missing = op.post_observation if "the place" in str(e) else op.pre_observation
            steps.append(StepResult(op.index, False, str(e), None, None, time.perf_counter() - view_t, 0.0,
                                    view, missing))
            if stop_on_failure:
                break
            continue
        perception = time.perf_counter() - view_t
        e0 = time.perf_counter()
        report = world.execute(g.command)
        if report.ok:
            placed[op.index] = np.array([g.target_pose.x, g.target_pose.y, g.target_pose.z])
        steps.append(StepResult(op.index, report.ok, report.reason, g, report, perception,
                                time.perf_counter() - e0, view))
        if progress is not None:
            progress(len(steps), total, f"operation {op.index}")
        if not report.ok and stop_on_failure:
            break
        if waiting:
            reference = look(world, calibrator, canvas)  # the world after the robot's own turn
    return ReproductionResult("direct", tuple(steps), time.perf_counter() - t0, tuple(tutor_ops), waits)


def _done_already(op: LearnedOperation, view: TopView, match: MatchParams | None,
                  placed: tuple[np.ndarray, ...]) -> bool:
    """Whether ``op``'s object is already at its place in ``view`` (someone else did it)."""
    try:
        obj = find_best_match(view, op.pre_observation, match, what=f"{op.name}: the object", avoid=placed)
        place = find_best_match(view, op.post_observation, match, what=f"{op.name}: the place")
    except NotFoundError:
        return False
    return bool(np.linalg.norm(obj.point - place.point) < 0.015)


def _classify(view: TopView, pending: Iterable[LearnedOperation], match: MatchParams | None,
              placed: tuple[np.ndarray, ...] = ()) -> tuple[LearnedOperation, Match | None]:
    best: tuple[float, LearnedOperation, Match | None] | None = None
    for op in pending:
        try:
            m = find_best_match(view, op.pre_observation, match, what=f"{op.name}: the object to pick",
                                avoid=placed)
        except NotFoundError:
            continue
        if best is None or m.candidate.score > best[0]:
            best = (m.candidate.score, op, m)
    if best is None:
        raise NotFoundError("classification: none of the learned objects is in view")
    return best[1], best[2]

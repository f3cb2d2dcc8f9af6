"""Grounding: from what the robot sees to one arm command (Algorithm 4.7, lines 14-16).

A learned operation is grounded by finding the best match of its pre-pick observation
(where the object is and by how much it is turned, ``theta_pick``) and of its pre-place
observation (where it goes, ``theta_place``) in the current view (:func:`ground`); any
pose pair becomes a :class:`~vsl.geometry.PickPlace` command by :func:`pick_place_command`,
which the symbolic planner's steps use too.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, Iterable, Sequence

import numpy as np

from vsl.geometry import PickPlace, Pose, wrap_angle
from vsl.learning.task import LearnedOperation
from vsl.perception.candidates import Candidate
from vsl.perception.footprints import inside_grown
from vsl.perception.matching import Match, MatchParams, find_best_match
from vsl.perception.view import TopView


@dataclass(frozen=True)
class GraspParams:
    place_clearance: float = 0.002  # release the object this far above its support (m)
    max_grasp_depth: float = 0.015  # grasp at most this far below the object's top (m)
    grip_share_without_depth: float = 0.33  # without depth, grasp this share of the thickness below the top (else half)
    finger_reach: float = 0.035  # how far beyond the object's side the open fingers come down (m)
    finger_gap: float = 0.014  # the fingers open this much wider than the object on each side (m)
    finger_clearance: float = 0.006  # room is looked for from this far beyond the object's side (m) ...
    finger_spread: float = 0.008  # ... across the finger's width, this far either side of its middle (m)
    square_aspect: float = 1.15  # an object this close to square may be grasped along either axis
    hand_half_length: float = 0.11  # the hand's body reaches this far either side along the closing axis (m) ...
    hand_half_width: float = 0.04  # ... and this far across it (m) ...
    hand_above_grasp: float = 0.035  # ... its underside this far above the grasp point (m)


Known = Sequence[tuple[np.ndarray, float]]  # things the robot knows stand there: (corners, true x, y), top


def surface_heights(view: TopView, pts: np.ndarray, known: Known = ()) -> np.ndarray:
    """Heights of the surface at true table points: the view's, or without depth the highest
    of the ``known`` things over each point (0: the table)."""
    if view.height is not None:
        return view.heights_at(pts, iterations=2)
    out = np.zeros(len(pts))
    for corners, top in known:
        out = np.where(inside_grown(np.asarray(corners, float), pts, 0.0), np.maximum(out, top), out)
    return out


def finger_obstacle(view: TopView, centre: np.ndarray, closing_yaw: float, half_width: float,
                    grasp: "GraspParams", known: Known = ()) -> float:
    """Highest surface (m) under the two open fingers when the hand closes along ``closing_yaw``."""
    if view.height is None and not known:
        return 0.0
    d = np.array([math.cos(closing_yaw), math.sin(closing_yaw)])
    n = np.array([-d[1], d[0]])
    r = np.linspace(half_width + grasp.finger_clearance, half_width + grasp.finger_reach, 4)
    k = np.array([-grasp.finger_spread, 0.0, grasp.finger_spread])
    pts = [np.asarray(centre) + side * ri * d + ki * n for side in (-1.0, 1.0) for ri in r for ki in k]
    return float(surface_heights(view, np.array(pts), known).max())


def hand_obstacle(view: TopView, centre: np.ndarray, closing_yaw: float, grasp: "GraspParams",
                  known: Known = ()) -> float:
    """Highest surface (m) under the hand's body when it closes along ``closing_yaw`` at ``centre``."""
    if view.height is None and not known:
        return 0.0
    d = np.array([math.cos(closing_yaw), math.sin(closing_yaw)])
    n = np.array([-d[1], d[0]])
    a = np.linspace(-grasp.hand_half_length, grasp.hand_half_length, 11)
    b = np.linspace(-grasp.hand_half_width, grasp.hand_half_width, 3)
    pts = np.asarray(centre) + a[:, None, None] * d + b[None, :, None] * n
    return float(surface_heights(view, pts.reshape(-1, 2), known).max())


def choose_grasp_axis(view: TopView, size: tuple[float, float], obj_xy: np.ndarray, obj_yaw: float,
                      place_xy: np.ndarray, turn: float, grasp: GraspParams,
                      grasp_heights: tuple[float, float] | None = None, known: Known = ()) -> float:
    """The gripper yaw at the pick: across the object's width, or for a square-ish object the
    one of its two axes with the more room for the fingers at the pick and at the place
    (section 4.4.4: the object's bounding box decides the more convenient axis). With the
    grasp heights at the pick and the place, an axis along which the hand's body would meet
    something standing higher than its underside (a tall tower beside the object) is avoided
    first. Without depth the ``known`` things stand in for the view's heights."""
    length, width = size
    options = [obj_yaw + math.pi / 2]
    if length < grasp.square_aspect * width:
        options.append(obj_yaw)
    if len(options) == 1 or (view.height is None and not known):
        return options[0]

    def blocked(yaw: float) -> tuple[bool, float]:
        half = (length if abs(wrap_angle(yaw - obj_yaw)) < math.pi / 4 else width) / 2
        fingers = max(finger_obstacle(view, obj_xy, yaw, half, grasp, known),
                      finger_obstacle(view, place_xy, yaw + turn, half, grasp, known))
        if grasp_heights is None:
            return False, fingers
        hand = max(hand_obstacle(view, obj_xy, yaw, grasp, known) - grasp_heights[0],
                   hand_obstacle(view, place_xy, yaw + turn, grasp, known) - grasp_heights[1])
        return hand > grasp.hand_above_grasp, fingers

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
           placed: Iterable[np.ndarray] = (), consistent: Callable[[Candidate], bool] | None = None
           ) -> GroundedAction:
    """Find operation ``op``'s object and place in ``view`` and build the arm command; the
    object is not one of those at ``placed`` (what the robot has already put in place), and the
    place's reference is one that ``consistent`` accepts, where it accepts any."""
    t0 = time.perf_counter()
    grasp = grasp or GraspParams()
    if pick_match is None:
        pick_match = find_best_match(view, op.pre_observation, match, what=f"{op.name}: the object to pick",
                                     avoid=tuple(placed))
    place_match = find_best_match(view, op.post_observation, match, what=f"{op.name}: the place",
                                  consistent=consistent)
    obj_yaw = wrap_angle(op.pick.yaw + pick_match.theta)
    target_yaw = wrap_angle(op.place.yaw + place_match.theta)
    top = view.height_at(pick_match.point) if view.height is not None else op.pick.top
    support = view.height_at(place_match.point) if view.height is not None else op.place.top - op.thickness
    obj = Pose(float(pick_match.point[0]), float(pick_match.point[1]), top, obj_yaw)
    target = Pose(float(place_match.point[0]), float(place_match.point[1]), support + op.thickness, target_yaw)
    side = max(op.pick.size) / 2  # what the robot put down, as big as this object, stands there
    known = [(np.asarray(q[:2]) + side * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]), float(q[2]))
             for q in placed if len(q) > 2]
    command = pick_place_command(view, obj, target, op.pick.size, op.thickness, grasp, known)
    return GroundedAction(op.index, obj, target, command, pick_match, place_match, time.perf_counter() - t0)


def pick_place_command(view: TopView, obj: Pose, target: Pose, size: tuple[float, float], thickness: float,
                       grasp: GraspParams | None = None, known: Known = ()) -> PickPlace:
    """The arm command that moves an object seen at ``obj`` (centre, top height ``z``, long-axis
    yaw) so that it ends at ``target`` (centre, top height, yaw): the grasp in the middle of its
    height (a third of the way down without depth), across the axis with room for the fingers, the
    hand turned by the object's turn; without depth, clear of the ``known`` things."""
    grasp = grasp or GraspParams()
    # without depth, heights are known to a few millimetres: grasp higher up, clear of what lies under
    share = 0.5 if view.height is not None else grasp.grip_share_without_depth
    grip = min(thickness * share, grasp.max_grasp_depth)
    turn = wrap_angle(target.yaw - obj.yaw)
    obj_xy, target_xy = np.array([obj.x, obj.y]), np.array([target.x, target.y])
    gripper = choose_grasp_axis(view, size, obj_xy, obj.yaw, target_xy, turn, grasp,
                                (obj.z - grip, target.z - grip + grasp.place_clearance), known)
    across = size[0] if abs(wrap_angle(gripper - obj.yaw)) < math.pi / 4 or \
        abs(wrap_angle(gripper - obj.yaw)) > 3 * math.pi / 4 else size[1]
    # without depth the top may be lower than believed (a thickness learned too great): the arm may
    # grasp again lower, down to where its bottom is believed to be
    reach = 0.0 if view.height is not None else max(0.0, thickness - grip)
    return PickPlace(Pose(obj.x, obj.y, obj.z - grip, gripper),
                     Pose(target.x, target.y, target.z - grip + grasp.place_clearance, gripper + turn),
                     opening=across + 2 * grasp.finger_gap, reach_below=reach)


__all__ = ["GraspParams", "GroundedAction", "choose_grasp_axis", "finger_obstacle", "ground", "hand_obstacle",
           "pick_place_command"]

"""Planning a whole pick-and-place command before the arm moves: the yaw representatives of
pick and place, comfortable joint configurations at the key points (multi-start IK on
:mod:`sim.kinematics`), the vertical lifts and descents from them, and the transfers
rest -> above pick -> above place -> rest, cheapest working combination first. Built on the
joint-space motions of :mod:`sim.motion`; nothing here moves the simulated arm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vsl.geometry import Pose
from vsl.trajectory import PickPlaceTrajectory, Segment, TrajectoryParams, pick_and_place_trajectory
from sim.arm import Abort, ArmConfig, hand_rotation
from sim.kinematics import PandaKinematics
from sim.motion import MotionPlanner, Plan, reversed_plan


@dataclass
class Choice:
    """A fully planned command: trajectory with the chosen yaws and every motion's joint plan."""

    traj: PickPlaceTrajectory
    lift: Plan
    descend: Plan
    to_pick: Plan
    to_place: Plan
    rise: Plan
    lower: Plan
    to_rest: Plan
    cost: float


class CommandPlanner:
    """Plans commands for the arm whose base stands at ``base``, with ``kinematics`` and the
    tunables ``config``; the motions themselves come from ``motion``."""

    def __init__(self, kinematics: PandaKinematics, config: ArmConfig, base: Pose, motion: MotionPlanner):
        self.kinematics = kinematics
        self.config = config
        self.base = base
        self.motion = motion

    # -- choosing yaws and key configurations -----------------------------------------------
    def seeds(self, pose: Pose) -> list[np.ndarray]:
        dx, dy = pose.x - self.base.x, pose.y - self.base.y
        c, s = math.cos(self.base.yaw), math.sin(self.base.yaw)
        q1 = math.atan2(-s * dx + c * dy, c * dx + s * dy)
        seeds = []

        def add(q2: float, q3: float, q4: float, q5: float, q6: float, flip: float = 0.0) -> None:
            a1 = q1 - 0.9 * q3
            a7 = math.remainder(self.base.yaw + a1 - math.pi / 4 - pose.yaw + flip, 2 * math.pi)
            seeds.append(np.array([a1, q2, q3, q4, q5, q6, a7]))

        # Elbow up over the table, with the elbow swung to either side.
        for q3, q5 in ((0.0, 0.0), (-0.9, -0.9), (0.9, 0.9), (-0.6, 0.6), (0.6, -0.6)):
            for q2, q4, q6 in ((0.3, -2.2, 2.5), (0.6, -2.7, 3.2), (-0.3, -2.6, 2.0)):
                add(q2, q3, q4, q5, q6)
        # Close to the base: folded arm with the wrist turned over.
        for q3, q5, q6 in ((0.3, 1.8, 3.25), (1.0, 2.5, 3.55), (1.3, 2.3, 3.6)):
            for sign in (1.0, -1.0):
                for flip in (0.0, math.pi):
                    add(0.3, sign * q3, -2.72, sign * q5, q6, flip)
        return seeds

    def configuration_cost(self, q: np.ndarray, prefer: np.ndarray | None) -> float:
        kin = self.kinematics
        margin = np.minimum(q - kin.lower, kin.upper - q)
        cost = 20.0 * float(np.sum(np.maximum(0.0, 0.4 - margin) ** 2))
        cost += 0.1 * float(q[2] ** 2 + q[4] ** 2)
        if prefer is not None:
            cost += 0.02 * float(np.sum((q - prefer) ** 2))
        return cost

    def key_configurations(self, pose: Pose, prefer: np.ndarray | None = None,
                           count: int = 3) -> list[np.ndarray]:
        """Up to ``count`` distinct joint configurations reaching ``pose``, best first (multi-start IK)."""
        position = np.array([pose.x, pose.y, pose.z])
        q, pos_err, rot_err = self.kinematics.solve_many(position, hand_rotation(pose.yaw),
                                                         np.array(self.seeds(pose)))
        good = [q[i] for i in range(len(q)) if pos_err[i] < 1e-5 and rot_err[i] < 1e-5]
        good.sort(key=lambda v: self.configuration_cost(v, prefer))
        out: list[np.ndarray] = []
        for v in good:
            if all(np.max(np.abs(v - w)) > 0.1 for w in out):
                out.append(v)
            if len(out) == count:
                break
        return out

    def key_configuration(self, pose: Pose, prefer: np.ndarray | None = None) -> np.ndarray | None:
        """The most comfortable joint configuration reaching ``pose``, or None."""
        found = self.key_configurations(pose, prefer, count=1)
        return found[0] if found else None

    def plan_command(self, pick: Pose, place: Pose, params: TrajectoryParams, q_now: np.ndarray,
                     rest_joints: tuple[float, ...], rest_pose: Pose) -> Choice:
        """Choose yaw representatives and joint configurations, and plan every motion.

        The arm starts at the joints ``q_now`` and returns to ``rest_joints``, where the
        grasp point is at ``rest_pose``.

        A parallel gripper's yaw only matters modulo pi, and the arm's redundancy
        allows several configurations at each point. For every representative of the
        pick and place yaws, the vertical lifts from a few comfortable configurations
        at the grasp (release) point to the hover pose are planned; the combinations
        are then tried cheapest first -- configuration costs plus ``yaw_turn_weight``
        times the wrist's total turning 0 -> pick -> place -> 0 -- until the three
        transfers (rest -> pick, pick -> place, place -> rest) plan too. Raises
        :class:`Abort` when nothing works.
        """
        cfg = self.config
        rest = np.array(rest_joints)

        def candidates(low: Pose, prefer: np.ndarray) -> list[tuple[float, float, Plan]]:
            out = []
            for k in range(-2, 3):
                a = low.yaw + k * math.pi
                if abs(a) > math.pi + 0.5:
                    continue
                at = Pose(low.x, low.y, low.z, a)
                for lift in self.vertical_plans(at, low.z + cfg.hover_height, prefer):
                    out.append((a, self.configuration_cost(lift.q[-1], prefer), lift))
            return out

        picks = candidates(pick, rest)
        if not picks:
            raise Abort(f"IK did not reach the pick ({pick.x:.3f}, {pick.y:.3f}, {pick.z:.3f}) "
                        f"with the hand pointing down")
        places = candidates(place, min(picks, key=lambda c: c[1])[2].q[-1])
        if not places:
            raise Abort(f"IK did not reach the place ({place.x:.3f}, {place.y:.3f}, {place.z:.3f}) "
                        f"with the hand pointing down")
        combos = []
        for i, (a, cost_a, _) in enumerate(picks):
            for j, (b, cost_b, _) in enumerate(places):
                if not cfg.half_turn_symmetric and round((b - place.yaw - a + pick.yaw) / math.pi) % 2:
                    continue
                combos.append((cost_a + cost_b + cfg.yaw_turn_weight * (abs(a) + abs(b - a) + abs(b)), i, j))
        combos.sort()
        to_pick: dict[int, tuple[Plan, Plan] | None] = {}
        failure = "no yaw representative fits the wrist"
        for cost, i, j in combos[: cfg.max_plan_attempts]:
            a, _, lift_i = picks[i]
            b, _, rise_j = places[j]
            traj = pick_and_place_trajectory(rest_pose, Pose(pick.x, pick.y, pick.z, a),
                                             Pose(place.x, place.y, place.z, b), params,
                                             approach_height=cfg.hover_height)
            try:
                if i not in to_pick:
                    to_pick[i] = None
                    to_pick[i] = self.approach(traj.to_pick, q_now, lift_i, traj.pick, "pick")
                if to_pick[i] is None:
                    continue
                approach, descend = to_pick[i]
                transfer, lower = self.approach(traj.to_place, descend.start, rise_j, traj.place, "place")
                lift = reversed_plan(descend, "lift from the pick", traj.pick_hover)
                rise = reversed_plan(lower, "lift from the place", traj.place_hover)
                home = self.motion.plan_segment(traj.to_rest, rise.q[-1], rest, settle=True)
            except Abort as failed:
                failure = failed.reason
                continue
            return Choice(traj, lift, descend, approach, transfer, rise, lower, home, cost)
        raise Abort(failure)

    def approach(self, seg: Segment, q_start: np.ndarray, lift: Plan, low: Pose, what: str) -> tuple[Plan, Plan]:
        """Plan a transfer ending above ``low`` and the vertical descent to ``low``.

        The transfer's null space is steered towards the top of ``lift`` (a lift known
        to work from a comfortable configuration at ``low``); the descent then starts
        wherever the transfer ended, its null space free or steered towards the bottom
        of ``lift``. If neither works, the transfer instead turns the arm exactly into
        the top of ``lift`` and descends along ``lift`` backwards.
        """
        name = f"descent to the {what}"
        transfer = self.motion.plan_segment(seg, q_start, lift.q[-1])
        for goal in (None, lift.start):
            try:
                descend = self.motion.plan_vertical(name, seg.end, low.z, transfer.q[-1], goal)
                return transfer, Plan(name, transfer.q[-1].copy(), descend.q, low)
            except Abort:
                pass
        transfer = self.motion.plan_segment(seg, q_start, lift.q[-1], settle=True)
        return transfer, reversed_plan(lift, name, low)

    def vertical_plans(self, low: Pose, z_up: float, prefer: np.ndarray | None) -> list[Plan]:
        """Plans lifting the hand from ``low`` to ``z_up``, one per comfortable configuration at ``low``.

        Each lift is steered towards the nearest comfortable configuration at the top;
        if no configuration at ``low`` lifts cleanly, descents from the top ones are
        tried instead (the lift is then that path backwards).
        """
        up = low.with_z(z_up)
        lows = self.key_configurations(low, prefer)
        ups = self.key_configurations(up, prefer if not lows else lows[0])
        plans: list[Plan] = []
        for q in lows:
            goal = min(ups, key=lambda v: float(np.sum((v - q) ** 2))) if ups else None
            for target in (None, goal):
                try:
                    plans.append(self.motion.plan_vertical("lift", low, z_up, q, target))
                    break
                except Abort:
                    continue
        if plans:
            return plans
        for q in ups:
            try:
                plans.append(reversed_plan(self.motion.plan_vertical("descent", up, low.z, q, None), "lift", up))
            except Abort:
                continue
        return plans

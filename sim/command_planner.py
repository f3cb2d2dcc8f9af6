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
from vsl.execution.trajectory import PickPlaceTrajectory, Segment, TrajectoryParams, pick_and_place_trajectory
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
        return self.key_configurations_many([pose], [prefer], count)[0]

    def key_configurations_many(self, poses: list[Pose], prefers: list[np.ndarray | None],
                                count: int = 3) -> list[list[np.ndarray]]:
        """:meth:`key_configurations` of each pose (with its ``prefer``), the multi-start IK of
        all of them in one batch (each row solved as it is alone)."""
        if not poses:
            return []
        seeds = [np.array(self.seeds(pose)) for pose in poses]
        positions = np.concatenate([np.repeat([[pose.x, pose.y, pose.z]], len(s), axis=0)
                                    for pose, s in zip(poses, seeds)])
        rotations = np.concatenate([np.repeat(hand_rotation(pose.yaw)[None], len(s), axis=0)
                                    for pose, s in zip(poses, seeds)])
        q, pos_err, rot_err = self.kinematics.solve_many(positions, rotations, np.concatenate(seeds))
        found, first = [], 0
        for s, prefer in zip(seeds, prefers):
            rows = range(first, first + len(s))
            first += len(s)
            good = [q[i] for i in rows if pos_err[i] < 1e-5 and rot_err[i] < 1e-5]
            good.sort(key=lambda v: self.configuration_cost(v, prefer))
            out: list[np.ndarray] = []
            for v in good:
                if all(np.max(np.abs(v - w)) > 0.1 for w in out):
                    out.append(v)
                if len(out) == count:
                    break
            found.append(out)
        return found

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
            yaws = [low.yaw + k * math.pi for k in range(-2, 3)]
            yaws = [a for a in yaws if abs(a) <= math.pi + 0.5]
            ats = [Pose(low.x, low.y, low.z, a) for a in yaws]
            lifts = self.vertical_plans_many(ats, low.z + cfg.hover_height, prefer)
            return [(a, self.configuration_cost(lift.q[-1], prefer), lift) for a, found in zip(yaws, lifts)
                    for lift in found]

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

    def vertical_plans_many(self, lows: list[Pose], z_up: float, prefer: np.ndarray | None) -> list[list[Plan]]:
        """For each of ``lows``, the plans lifting the hand from it to ``z_up``, one per comfortable
        configuration there. Each lift is steered towards the nearest comfortable configuration at
        the top; if no configuration at a low pose lifts cleanly, descents from the top ones are
        tried instead (the lift is then that path backwards). The lifts of all of them are planned
        together (:meth:`sim.motion.MotionPlanner.plan_verticals`): first each free, then, for those
        that did not plan, each steered towards its goal."""
        founds = self.key_configurations_many(lows, [prefer] * len(lows))
        lifts: list[Plan | Abort] = self.motion.plan_verticals(
            "lift", [(lows[i], z_up, q, None) for i, found in enumerate(founds) for q in found])
        tries = [(i, q) for i, found in enumerate(founds) for q in found]
        # the top configurations, needed only where a lift did not plan free (or none was found)
        stuck = sorted({i for (i, _), lift in zip(tries, lifts) if isinstance(lift, Abort)} |
                       {i for i, found in enumerate(founds) if not found})
        tops: dict[int, list[np.ndarray]] = dict(zip(stuck, self.key_configurations_many(
            [lows[i].with_z(z_up) for i in stuck], [prefer if not founds[i] else founds[i][0] for i in stuck])))
        again = []
        for k, ((i, q), lift) in enumerate(zip(tries, lifts)):
            if isinstance(lift, Abort) and tops[i]:
                again.append((k, min(tops[i], key=lambda v: float(np.sum((v - q) ** 2)))))
        steered = self.motion.plan_verticals("lift", [(lows[tries[k][0]], z_up, tries[k][1], goal)
                                                      for k, goal in again])
        for (k, _), lift in zip(again, steered):
            lifts[k] = lift
        out: list[list[Plan]] = [[] for _ in lows]
        for (i, _), lift in zip(tries, lifts):
            if not isinstance(lift, Abort):
                out[i].append(lift)
        for i, low in enumerate(lows):
            if out[i]:
                continue
            up = low.with_z(z_up)
            for q in tops[i]:
                try:
                    out[i].append(reversed_plan(self.motion.plan_vertical("descent", up, low.z, q, None), "lift", up))
                except Abort:
                    continue
        return out

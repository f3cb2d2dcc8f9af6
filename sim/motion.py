"""Joint-space motions of the arm, planned before it moves: Cartesian paths (segments of a
:mod:`vsl.execution.trajectory` and vertical moves) turned into joint targets for every control step by
the inverse kinematics of :mod:`sim.kinematics`, slowed down to the joint speed limit, and
planned motions re-timed, retraced, shortened or reversed. Pure computation: nothing here
moves the simulated arm (that is :mod:`sim.drive`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from vsl.geometry import Pose
from vsl.execution.trajectory import Segment, cubic_time_scaling
from sim.arm import Abort, ArmConfig, hand_rotation
from sim.kinematics import PandaKinematics


@dataclass
class Plan:
    """Joint targets of one motion, one row per control step, and the poses they reach."""

    name: str
    start: np.ndarray
    q: np.ndarray
    end: Pose


def reversed_plan(plan: Plan, name: str, end: Pose) -> Plan:
    """The same joint path backwards (for the vertical moves, symmetric in time)."""
    rows = np.vstack([plan.q[-2::-1], plan.start[None, :]])
    return Plan(name, plan.q[-1].copy(), rows, end)


def cfg_stride(config: ArmConfig) -> int:
    return max(1, config.ik_stride)


class MotionPlanner:
    """Plans the arm's motions with ``kinematics`` and the tunables ``config``, in control
    steps of ``dt`` seconds (the physics client's time step)."""

    def __init__(self, kinematics: PandaKinematics, config: ArmConfig, dt: float):
        self.kinematics = kinematics
        self.config = config
        self.dt = dt

    # -- planning -----------------------------------------------------------------------------
    def plan(self, name: str, pose_at: Callable[[float], Pose], duration: float, q_start: np.ndarray,
             q_end: np.ndarray | None, settle: bool = False, tolerance: float | None = None,
             stride: int | None = None) -> Plan:
        """Joint targets for every control step of ``pose_at`` over ``duration``.

        With ``q_end``, the null space is steered from ``q_start`` towards ``q_end``
        along the cubic time scaling; with ``settle`` the arm then keeps the final pose
        while its redundant joint turns exactly onto ``q_end``. Without ``q_end``, the
        null space only keeps the joints off their limits. The result is slowed down where a joint
        would exceed ``max_joint_speed``. Raises :class:`Abort` if the IK cannot
        follow the path within ``tolerance`` (default ``plan_tolerance``; and a
        5 rad per metre of it, within 1 to 3 degrees, in orientation) or misses the end pose.
        The IK is solved every ``stride`` control steps (default ``ik_stride``).
        """
        cfg = self.config
        kin = self.kinematics
        knots = self._knots(duration, stride)
        q = np.array(q_start, dtype=float)
        solved = [q]
        worst = 0.0
        worst_yaw = 0.0
        for k in knots:
            t = min(k * self.dt, duration)
            target = pose_at(t)
            if q_end is None:
                posture = q
            else:
                posture = q_start + (q_end - q_start) * float(cubic_time_scaling(t, duration))
            sol = kin.solve(np.array([target.x, target.y, target.z]), hand_rotation(target.yaw), q,
                            iterations=cfg.ik_iterations_per_step, damping=cfg.ik_damping, posture=posture)
            q = sol.q
            solved.append(q)
            worst = max(worst, sol.position_error)
            worst_yaw = max(worst_yaw, sol.rotation_error)
        end = pose_at(duration)
        position, rotation = np.array([end.x, end.y, end.z]), hand_rotation(end.yaw)
        if q_end is not None and settle:
            # Self-motion at the final pose until the redundant joint sits on q_end.
            for _ in range(200):
                if float(np.max(np.abs(q - q_end))) < 1e-3:
                    break
                q = kin.solve(position, rotation, q, iterations=1, damping=cfg.ik_damping, posture=q_end).q
                knots.append(knots[-1] + cfg_stride(cfg))
                solved.append(q)
            if float(np.max(np.abs(q - q_end))) > 1e-3:
                raise Abort(f"IK did not reach the {name}: the arm cannot turn into the planned "
                            f"configuration at ({end.x:.3f}, {end.y:.3f}, {end.z:.3f})")
            solved[-1] = np.array(q_end, dtype=float)
        else:
            solved[-1] = kin.solve(position, rotation, q, iterations=6, damping=cfg.ik_damping * 0.1).q
        final = kin.solve(position, rotation, solved[-1], iterations=0)
        failure = self._failure(name, end, worst, worst_yaw, final.position_error, final.rotation_error, tolerance)
        if failure is not None:
            raise failure
        return self._plan_of(name, q_start, knots, np.array(solved), end)

    def plan_many(self, name: str, targets_at: Callable[[float], list[Pose]], duration: float,
                  q_starts: np.ndarray, q_ends: np.ndarray | None,
                  tolerance: float | None = None) -> list[Plan | Abort]:
        """:meth:`plan` (without ``settle``) for several paths of one ``duration`` at once:
        ``targets_at(t)`` gives each path's pose at ``t``, ``q_starts`` and ``q_ends`` (or None)
        one row per path. Each path is planned bit for bit as :meth:`plan` plans it alone (in
        lockstep, with :meth:`~sim.kinematics.PandaKinematics.solve_batch`); a path that cannot
        be followed has its :class:`Abort` in its place."""
        cfg = self.config
        kin = self.kinematics
        knots = self._knots(duration)
        starts = np.array(q_starts, dtype=float)
        ends = None if q_ends is None else np.array(q_ends, dtype=float)
        q = starts.copy()
        solved = [q]
        worst = np.zeros(len(q))
        worst_yaw = np.zeros(len(q))

        def aim(t: float) -> tuple[list[Pose], np.ndarray, np.ndarray]:
            targets = targets_at(t)
            return (targets, np.array([[g.x, g.y, g.z] for g in targets]),
                    np.array([hand_rotation(g.yaw) for g in targets]))
        for k in knots:
            t = min(k * self.dt, duration)
            _, positions, rotations = aim(t)
            postures = q if ends is None else starts + (ends - starts) * float(cubic_time_scaling(t, duration))
            q, position_error, rotation_error = kin.solve_batch(positions, rotations, q,
                                                                iterations=cfg.ik_iterations_per_step,
                                                                damping=cfg.ik_damping, postures=postures)
            solved.append(q)
            # max(worst, error), as Python's max keeps the first of equals (and of NaN)
            worst = np.where(position_error > worst, position_error, worst)
            worst_yaw = np.where(rotation_error > worst_yaw, rotation_error, worst_yaw)
        ends_at, positions, rotations = aim(duration)
        solved[-1], _, _ = kin.solve_batch(positions, rotations, q, iterations=6, damping=cfg.ik_damping * 0.1)
        _, final_position, final_rotation = kin.solve_batch(positions, rotations, solved[-1], iterations=0)
        table = np.array(solved)
        out: list[Plan | Abort] = []
        for i, end in enumerate(ends_at):
            failure = self._failure(name, end, float(worst[i]), float(worst_yaw[i]), float(final_position[i]),
                                    float(final_rotation[i]), tolerance)
            out.append(failure if failure is not None else self._plan_of(name, starts[i], knots, table[:, i], end))
        return out

    def _knots(self, duration: float, stride: int | None = None) -> list[int]:
        """The control steps at which the IK is solved (every ``stride``-th, default ``ik_stride``,
        and the last)."""
        n = max(1, int(math.ceil(duration / self.dt)))
        stride = cfg_stride(self.config) if stride is None else max(1, stride)
        return sorted(set(range(stride, n, stride)) | {n})

    def _failure(self, name: str, end: Pose, worst: float, worst_yaw: float, final_position: float,
                 final_rotation: float, tolerance: float | None) -> Abort | None:
        """Why a planned path does not do: the IK strayed more than ``tolerance`` (default
        ``plan_tolerance``; and a 5 rad per metre of it, within 1 to 3 degrees, in orientation)
        off the path, or misses its end pose; None if it does."""
        cfg = self.config
        tol = cfg.plan_tolerance if tolerance is None else tolerance
        if (worst > tol or worst_yaw > max(math.radians(1.0), min(math.radians(3.0), 5.0 * tol))
                or final_position > cfg.plan_tolerance or final_rotation > math.radians(0.5)):
            return Abort(f"IK did not reach the {name} (up to {worst * 1000:.1f} mm, "
                         f"{math.degrees(worst_yaw):.1f} deg off the path ending at "
                         f"({end.x:.3f}, {end.y:.3f}, {end.z:.3f}))")
        return None

    def _plan_of(self, name: str, q_start: np.ndarray, knots: list[int], table: np.ndarray, end: Pose) -> Plan:
        """Joint targets for every control step, linear between the joints ``table`` solved at the knots."""
        steps = np.arange(1, knots[-1] + 1)
        rows = np.stack([np.interp(steps, [0] + knots, table[:, j]) for j in range(self.kinematics.dof)], axis=1)
        return Plan(name, np.array(q_start, dtype=float), self.slowed(np.asarray(q_start, dtype=float), rows),
                    end)

    def slowed(self, q_start: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Stretch a joint path in time, keeping its profile, so no joint exceeds ``max_joint_speed``."""
        path = np.vstack([q_start[None, :], rows])
        speed = float(np.max(np.abs(np.diff(path, axis=0)))) / self.dt
        factor = speed / self.config.max_joint_speed
        if factor <= 1.0:
            return rows
        n = len(rows)
        m = int(math.ceil(n * factor))
        u = np.arange(1, m + 1) * (n / m)
        idx = np.arange(n + 1)
        return np.stack([np.interp(u, idx, path[:, j]) for j in range(path.shape[1])], axis=1)

    def plan_segment(self, seg: Segment, q_start: np.ndarray, q_end: np.ndarray | None,
                     settle: bool = False) -> Plan:
        label = {"to_pick": "pick approach", "to_place": "place approach", "to_rest": "rest pose"}.get(seg.name,
                                                                                                     seg.name)
        # the poses at the times the IK is solved, evaluated in one go (the same numbers as one by one)
        stride = self.config.transfer_ik_stride
        times = [min(k * self.dt, seg.duration) for k in self._knots(seg.duration, stride)] + [seg.duration]
        table = {t: Pose(float(x), float(y), float(z), float(yaw)) for t, (_, x, y, z, yaw)
                 in zip(times, seg.sample(np.array(times)).tolist())}

        def pose_at(t: float) -> Pose:
            found = table.get(t)
            return found if found is not None else seg.at(t).pose()
        return self.plan(label, pose_at, seg.duration, q_start, q_end, settle, self.config.transfer_tolerance, stride)

    def plan_vertical(self, name: str, start: Pose, z_end: float, q_start: np.ndarray,
                      q_end: np.ndarray | None = None, settle: bool = False) -> Plan:
        dz = z_end - start.z
        duration = self.vertical_duration(dz)

        def pose_at(t: float) -> Pose:
            return start.with_z(start.z + dz * float(cubic_time_scaling(t, duration)))
        return self.plan(name, pose_at, duration, q_start, q_end, settle)

    def vertical_duration(self, dz: float) -> float:
        return max(0.2, 1.5 * abs(dz) / self.config.vertical_speed)

    def plan_verticals(self, name: str, moves: list[tuple[Pose, float, np.ndarray, np.ndarray | None]]
                       ) -> list[Plan | Abort]:
        """:meth:`plan_vertical` (without ``settle``) for each ``(start, z_end, q_start, q_end)``,
        bit for bit, those of one duration (and all with or all without ``q_end``) planned
        together by :meth:`plan_many`; a move that cannot be planned has its :class:`Abort`."""
        out: list[Plan | Abort | None] = [None] * len(moves)
        groups: dict[tuple[float, bool], list[int]] = {}
        for i, (start, z_end, _, q_end) in enumerate(moves):
            groups.setdefault((self.vertical_duration(z_end - start.z), q_end is None), []).append(i)
        for (duration, free), which in groups.items():
            starts = [moves[i][0] for i in which]
            rises = [moves[i][1] - moves[i][0].z for i in which]

            def targets_at(t: float, starts=starts, rises=rises, duration=duration) -> list[Pose]:
                s = float(cubic_time_scaling(t, duration))
                return [start.with_z(start.z + dz * s) for start, dz in zip(starts, rises)]
            ends = None if free else np.array([moves[i][3] for i in which])
            planned = self.plan_many(name, targets_at, duration, np.array([moves[i][2] for i in which]), ends)
            for i, result in zip(which, planned):
                out[i] = result
        return out  # type: ignore[return-value]

    # -- re-timing, retracing, shortening ---------------------------------------------------------
    def resampled(self, name: str, path: np.ndarray, end: Pose) -> Plan:
        """A joint path (first row = where the arm is) re-timed with the cubic time scaling."""
        kin = self.kinematics
        ends = [kin.pose(path[0]), kin.pose(path[-1])]
        dz = abs(ends[1].z - ends[0].z)
        duration = max(0.2, 1.5 * dz / self.config.vertical_speed)
        n = max(1, int(math.ceil(duration / self.dt)))
        u = cubic_time_scaling(np.arange(1, n + 1) * self.dt, duration) * (len(path) - 1)
        idx = np.arange(len(path))
        rows = np.stack([np.interp(u, idx, path[:, j]) for j in range(kin.dof)], axis=1)
        return Plan(name, path[0].copy(), rows, end)

    def retrace(self, q_now: np.ndarray, plan: Plan, stop: int, name: str, end: Pose) -> Plan:
        """From where the arm is (``q_now``) back along the first ``stop + 1`` steps of ``plan`` to its start."""
        path = np.vstack([q_now[None, :], plan.q[stop::-1], plan.start[None, :]])
        return self.resampled(name, path, end)

    def shortened(self, plan: Plan, z_end: float) -> Plan:
        """The part of the vertical ``plan`` above ``z_end``, re-timed to stop there."""
        zs = np.array([self.kinematics.fk(q)[0][2] for q in plan.q])
        last = int(np.argmax(zs <= z_end)) if np.any(zs <= z_end) else len(zs) - 1
        path = np.vstack([plan.start[None, :], plan.q[: last + 1]])
        return self.resampled(plan.name, path, plan.end.with_z(float(zs[last])))

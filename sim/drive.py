"""Driving the simulated arm: joint position control of the seven arm joints, one control
step at a time, through planned motions (:mod:`sim.motion`) with an optional stop on contact,
settling at their end poses and measuring the hand. Every step it drives goes through
:meth:`ArmDrive.step`, which keeps the simulated time.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
import pybullet as p

from vsl.geometry import Pose, angle_difference
from vsl.execution.trajectory import cubic_time_scaling
from sim.arm import ARM_JOINTS, GRASP_LINK, Abort, ArmConfig
from sim.kinematics import PandaKinematics
from sim.motion import Plan


_JOINTS = list(ARM_JOINTS)


class ArmDrive:
    """Joint position control of the arm ``body`` through PyBullet client ``client``, in control
    steps of ``dt`` seconds, starting from the commanded joints ``q_cmd``.

    ``q_cmd`` holds the joint targets last commanded, ``trail`` the distinct targets driven
    through since it was last reset, ``sim_time`` the simulated time stepped so far.
    """

    def __init__(self, client: int, body: int, config: ArmConfig, kinematics: PandaKinematics, dt: float,
                 q_cmd: np.ndarray):
        self.client = client
        self.body = body
        self.config = config
        self.kinematics = kinematics
        self.dt = dt
        self.q_cmd = np.array(q_cmd, dtype=float)
        self.trail: list[np.ndarray] = []
        self.sim_time = 0.0
        self._forces = list(config.arm_max_forces)
        self._kp = [config.position_gain] * len(ARM_JOINTS)
        self._kd = [config.velocity_gain] * len(ARM_JOINTS)
        self._sent: tuple[list, list] | None = None  # the motor command last sent, while it stands
        #: called with the hand's poses at the start and the end of each planned motion before
        #: the arm drives it (the world's chance to let what rests sleep: :mod:`sim.resting`)
        self.before_motion: Callable[[Pose, Pose], None] | None = None

    # -- state ------------------------------------------------------------------------
    def hand_pose(self) -> Pose:
        """Current pose of the grasp point (link 11); yaw is the closing direction."""
        state = p.getLinkState(self.body, GRASP_LINK, computeForwardKinematics=True, physicsClientId=self.client)
        pos, m = state[4], p.getMatrixFromQuaternion(state[5])
        # Column 1 of the rotation matrix is the hand's y axis, the closing direction.
        return Pose(float(pos[0]), float(pos[1]), float(pos[2]), math.atan2(m[4], m[1]))

    def joint_positions(self) -> tuple[float, ...]:
        """Current angles of the seven arm joints."""
        states = p.getJointStates(self.body, list(ARM_JOINTS), physicsClientId=self.client)
        return tuple(float(s[0]) for s in states)

    def step(self, n: int = 1) -> None:
        """Advance the simulation ``n`` steps (the motors keep their last commands)."""
        for _ in range(n):
            p.stepSimulation(physicsClientId=self.client)
            self.sim_time += self.dt

    # -- driving -------------------------------------------------------------------------------
    def command(self, targets: np.ndarray, velocities: np.ndarray) -> None:
        """Joint position control towards ``targets`` at ``velocities``. The motors keep a command
        until the next one, so the same command again (the arm holding still) is not sent again."""
        sent = (np.asarray(targets, dtype=float).tolist(), np.asarray(velocities, dtype=float).tolist())
        if sent == self._sent:
            return
        p.setJointMotorControlArray(
            self.body, _JOINTS, p.POSITION_CONTROL, targetPositions=sent[0], targetVelocities=sent[1],
            forces=self._forces, positionGains=self._kp, velocityGains=self._kd, physicsClientId=self.client)
        self._sent = sent

    def forget_command(self) -> None:
        """Send the next command whatever it is (the joints were reset or a state restored)."""
        self._sent = None

    def drive(self, q: np.ndarray) -> None:
        if q is self.q_cmd:  # hold: no change, no velocity
            self.command(q, np.zeros(len(_JOINTS)))
            self.step()
            return
        change = q - self.q_cmd
        velocities = change / self.dt
        if float(np.abs(change).max()) > 1e-9:
            self.trail.append(np.array(q, dtype=float))
        self.q_cmd = np.array(q, dtype=float)
        self.command(self.q_cmd, velocities)
        self.step()

    def hold(self, duration: float) -> None:
        for _ in range(max(1, int(math.ceil(duration / self.dt)))):
            self.drive(self.q_cmd)

    def run(self, plan: Plan, guard: Callable[[], bool] | None = None) -> int | None:
        """Drive through ``plan``; return the step at which ``guard`` fired, or None.

        After the last step (or the guard), hold until the hand is within
        ``settle_tolerance`` of the commanded pose; farther than ``reach_tolerance``
        after ``settle_time`` aborts.
        """
        fired = None
        if self.before_motion is not None:
            self.before_motion(self.kinematics.pose(plan.start), plan.end)
        for k, (q, targets, velocities, moves) in enumerate(self._commands(plan.q)):
            # drive(q), with the plan's commands prepared in one go
            if moves:
                self.trail.append(q.copy())
            self.q_cmd = q.copy()
            if (targets, velocities) != self._sent:
                p.setJointMotorControlArray(
                    self.body, _JOINTS, p.POSITION_CONTROL, targetPositions=targets, targetVelocities=velocities,
                    forces=self._forces, positionGains=self._kp, velocityGains=self._kd, physicsClientId=self.client)
                self._sent = (targets, velocities)
            p.stepSimulation(physicsClientId=self.client)
            self.sim_time += self.dt
            if guard is not None and guard():
                fired = k
                # Stop where the arm is, not where it was told to be: holding the
                # commanded joints would press on by the tracking lag.
                self.q_cmd = np.array(self.joint_positions())
                self.trail.append(self.q_cmd.copy())
                self.hold(self.config.touch_settle_time)
                break
        target = plan.end if fired is None else self.kinematics.pose(self.q_cmd)
        cfg = self.config
        err, yaw_err = self.errors(target)
        for _ in range(max(1, int(math.ceil(cfg.settle_time / self.dt)))):
            if err < cfg.settle_tolerance and yaw_err < cfg.yaw_tolerance / 2:
                break
            self.drive(self.q_cmd)
            err, yaw_err = self.errors(target)
        if err > cfg.reach_tolerance or yaw_err > cfg.yaw_tolerance:
            raise Abort(f"IK did not reach the {plan.name}: the hand is {err * 1000:.1f} mm and "
                        f"{math.degrees(yaw_err):.1f} deg away")
        return fired

    def _commands(self, rows: np.ndarray):
        """What :meth:`drive` sends for each row of ``rows`` in turn, from ``q_cmd`` on: the row,
        its targets and velocities as lists, and whether it moves (the same numbers, in one go)."""
        rows = np.asarray(rows, dtype=float)
        if not len(rows):
            return zip((), (), (), ())
        change = np.diff(rows, axis=0, prepend=self.q_cmd[None, :])
        moves = (np.abs(change).max(axis=1) > 1e-9).tolist()
        return zip(rows, rows.tolist(), (change / self.dt).tolist(), moves)

    def errors(self, target: Pose) -> tuple[float, float]:
        h = self.hand_pose()
        return (math.dist((h.x, h.y, h.z), (target.x, target.y, target.z)),
                abs(angle_difference(h.yaw, target.yaw, math.pi)))

    def joint_move(self, goal: np.ndarray) -> None:
        """Drive to ``goal`` in joint space with a cubic profile (nothing if already there)."""
        start = self.q_cmd.copy()
        spread = float(np.max(np.abs(goal - start)))
        if spread < 1e-6:
            return
        n = max(1, int(math.ceil(max(0.1, 1.5 * spread / self.config.max_joint_speed) / self.dt)))
        for k in range(1, n + 1):
            self.drive(start + (goal - start) * float(cubic_time_scaling(k, n)))
        self.hold(0.1)

"""The Franka Panda of the simulated tabletop: trajectories, inverse kinematics, grasping.

:class:`Panda` carries out :class:`vsl.geometry.PickPlace` commands the way section
4.4 of the VSL chapter describes: a trajectory from :mod:`vsl.trajectory` (rest ->
above pick -> above place -> rest), followed with inverse kinematics and joint
position control, and a force-threshold grasp (section 4.4.4): open the fingers
above the object, descend vertically, close until both fingers push with more than a
threshold force, lift, carry, descend, open, lift, go home. The object is held by
friction only; nothing is teleported and no constraint stands in for the grasp.

Conventions
-----------
* Positions are in the table frame (metres, table top at ``z = 0``).
* ``Pose.z`` of a pick or place is the height of the grasp point: the centre of the
  finger pads, i.e. PyBullet's ``panda_grasptarget`` link, which sits
  :data:`FINGERTIP_BELOW_GRASP_POINT` above the fingertips. For a box resting on a
  support, use the middle of the box's height.
* **Gripper yaw.** The hand always points straight down. Its yaw ``psi`` is the
  direction along which the fingers close: they close along the table direction
  ``(cos psi, sin psi)``. So ``psi = 0`` closes the fingers along the table's **x**
  axis and ``psi = pi/2`` along its y axis. To grasp a box across its local y axis
  (object yaw ``phi``, local x axis at ``phi``), use ``psi = phi + pi/2``;
  :func:`gripper_yaw_for_box` picks the narrower side for you. A parallel gripper is
  unchanged by a half-turn, so ``psi`` only matters modulo ``pi``: the arm chooses
  the representatives of the pick and place yaws that keep the wrist in range and
  turn it least. The held object therefore turns by ``place.yaw - pick.yaw`` modulo
  ``pi`` — exact for boxes and anything else with a half-turn symmetry.
* The rest pose has the hand above the robot's base, outside the camera's view of
  the workspace: grasp point at about ``(0, -0.32, 0.40)`` with yaw 0 (fingers
  closing along x, so the hand's long side runs along x and stays clear of
  ``y > -0.28``).

What the scene must provide
---------------------------
A static table whose top is the plane ``z = 0`` (the fingertips are kept
:attr:`ArmConfig.min_table_clearance` above it), gravity ``-9.81`` along z and the
default 1/240 s time step (other steps work; durations are in seconds). Objects
should have masses of about 0.05-0.2 kg and a lateral friction of about 1.0 (the
arm sets the finger pads to :attr:`ArmConfig.finger_friction`, 1.8 by default; Bullet
combines the two by multiplication) and a small spinning friction (~0.002 or more).
Objects must be narrower than the fully open hand (0.08 m) across the grasp axis.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pybullet as p
import pybullet_data

from vsl.geometry import PickPlace, Pose, angle_difference
from vsl.trajectory import Segment, TrajectoryParams, cubic_time_scaling, pick_and_place_trajectory
from vsl.world import ExecutionReport

#: Joint indices of the seven arm joints, the two finger joints and the grasp-point link.
ARM_JOINTS: tuple[int, ...] = (0, 1, 2, 3, 4, 5, 6)
FINGER_JOINTS: tuple[int, int] = (9, 10)
HAND_LINK: int = 8
GRASP_LINK: int = 11
#: Height of the grasp point (``panda_grasptarget``) above the fingertips, metres.
FINGERTIP_BELOW_GRASP_POINT: float = 0.00725
#: Fully open finger travel per finger (joint limit), metres.
FINGER_TRAVEL: float = 0.04

_LOWER = (-2.9671, -1.8326, -2.9671, -3.1416, -2.9671, -0.0873, -2.9671, 0.0, 0.0)
_UPPER = (2.9671, 1.8326, 2.9671, 0.0, 2.9671, 3.8223, 2.9671, 0.04, 0.04)


def gripper_yaw_for_box(object_yaw: float, size_x: float, size_y: float) -> float:
    """Gripper yaw that closes the fingers across the narrower side of a box.

    ``size_x`` and ``size_y`` are the box's extents along its local x and y axes;
    ``object_yaw`` is the direction of its local x axis on the table.
    """
    return object_yaw + math.pi / 2 if size_y <= size_x else object_yaw


@dataclass(frozen=True)
class ArmConfig:
    """Tunables of the arm. Forces in N (N m for revolute joints), speeds in m/s, times in s."""

    # Grasp (section 4.4.4).
    grasp_force_threshold: float = 12.0    # both fingers must push harder than this
    grip_force: float = 25.0               # motor force limit of each finger while closing/holding
    finger_close_speed: float = 0.06       # per finger
    finger_open_speed: float = 0.15        # per finger
    min_grasp_opening: float = 0.006       # gap below which the fingers count as closed on nothing
    release_time: float = 0.25
    finger_friction: float = 1.8           # lateral friction of the finger pads
    finger_spinning_friction: float = 0.05
    finger_coupling_force: float = 100.0   # strength of the finger gear coupling
    # Arm.
    arm_max_forces: tuple[float, ...] = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
    position_gain: float = 0.25
    velocity_gain: float = 1.0
    rest_joints: tuple[float, ...] = (0.0, -1.6151, 0.0, -2.8314, 0.0, 1.2163, math.pi / 4)
    # Motion.
    hover_height: float = 0.08             # approach height above pick and place
    vertical_speed: float = 0.15           # peak speed of the vertical descents and lifts
    min_table_clearance: float = 0.002     # fingertips never go lower above z = 0
    settle_tolerance: float = 0.0015       # m; stop settling once this close
    settle_time: float = 0.3               # at most this long per key point
    reach_tolerance: float = 0.006         # m; farther than this at a key point is an IK failure
    yaw_tolerance: float = math.radians(3.0)
    # Gripper yaw window (rad) the wrist can follow anywhere in the workspace.
    yaw_min: float = -1.45
    yaw_max: float = 2.95
    half_turn_symmetric: bool = True       # yaw only matters modulo pi (parallel gripper)
    ik_iterations: int = 20
    posture_pull: float = 0.05             # share of the way to the rest joints the IK null space aims
    # Identification of the table (never counted as the grasped object).
    table_z: float = 0.0


@dataclass
class _Motion:
    """Result of one tracked motion."""

    completed: bool
    error: float
    yaw_error: float
    stopped_at: Pose | None = None


class Panda:
    """A Franka Panda on the table's edge, driven through PyBullet client ``client``.

    The arm is loaded with a fixed base and reset to its rest configuration. Joint
    states are reset only here and in :meth:`reset_to_rest`; :meth:`execute` moves
    the arm with motors alone.
    """

    def __init__(self, client: int, base: Pose = Pose(0.0, -0.42, 0.0, math.pi / 2),
                 config: ArmConfig | None = None):
        self.client = client
        self.base = base
        self.config = config if config is not None else ArmConfig()
        urdf = os.path.join(pybullet_data.getDataPath(), "franka_panda", "panda.urdf")
        self.body = p.loadURDF(urdf, [base.x, base.y, base.z],
                               p.getQuaternionFromEuler([0.0, 0.0, base.yaw]),
                               useFixedBase=True, physicsClientId=client)
        # The real hand couples its fingers mechanically; a gear constraint does the same here,
        # so the fingers move symmetrically and centre what they grasp.
        self._gear = p.createConstraint(self.body, FINGER_JOINTS[0], self.body, FINGER_JOINTS[1],
                                        jointType=p.JOINT_GEAR, jointAxis=[1, 0, 0],
                                        parentFramePosition=[0, 0, 0], childFramePosition=[0, 0, 0],
                                        physicsClientId=client)
        p.changeConstraint(self._gear, gearRatio=-1, erp=0.1, maxForce=self.config.finger_coupling_force,
                           physicsClientId=client)
        for link in FINGER_JOINTS:
            p.changeDynamics(self.body, link, lateralFriction=self.config.finger_friction,
                             spinningFriction=self.config.finger_spinning_friction,
                             physicsClientId=client)
        self._dt = float(p.getPhysicsEngineParameters(physicsClientId=client)["fixedTimeStep"])
        self._null_rest = list(self.config.rest_joints) + [FINGER_TRAVEL, FINGER_TRAVEL]
        self._ranges = [u - l for l, u in zip(_LOWER, _UPPER)]
        self._last_targets: list[float] = list(self.config.rest_joints)
        self.reset_to_rest()
        self._rest_pose = self.hand_pose()

    # -- state --------------------------------------------------------------------
    def reset_to_rest(self) -> None:
        """Put the arm at its rest configuration with the fingers open (resets joint states)."""
        c = self.client
        for j, q in zip(ARM_JOINTS, self.config.rest_joints):
            p.resetJointState(self.body, j, q, 0.0, physicsClientId=c)
        for j in FINGER_JOINTS:
            p.resetJointState(self.body, j, FINGER_TRAVEL, 0.0, physicsClientId=c)
        self._last_targets = list(self.config.rest_joints)
        self._command_arm(list(self.config.rest_joints), [0.0] * len(ARM_JOINTS))
        self._open_fingers()

    @property
    def rest_pose(self) -> Pose:
        """Pose of the grasp point at rest."""
        return self._rest_pose

    def hand_pose(self) -> Pose:
        """Current pose of the grasp point; yaw is the closing direction (see module doc)."""
        state = p.getLinkState(self.body, GRASP_LINK, computeForwardKinematics=True, physicsClientId=self.client)
        pos, orn = state[4], state[5]
        m = p.getMatrixFromQuaternion(orn)
        # Column 1 of the rotation matrix is the hand's y axis, the closing direction.
        yaw = math.atan2(m[4], m[1])
        return Pose(float(pos[0]), float(pos[1]), float(pos[2]), float(yaw))

    def finger_opening(self) -> float:
        """Gap between the finger pads in metres (0.08 fully open)."""
        states = p.getJointStates(self.body, list(FINGER_JOINTS), physicsClientId=self.client)
        return float(states[0][0] + states[1][0])

    def finger_forces(self) -> tuple[float, float]:
        """Magnitude of the force each finger motor applied during the last step (N)."""
        states = p.getJointStates(self.body, list(FINGER_JOINTS), physicsClientId=self.client)
        return abs(float(states[0][3])), abs(float(states[1][3]))

    def step(self, n: int = 1) -> None:
        """Advance the simulation ``n`` steps."""
        for _ in range(n):
            p.stepSimulation(physicsClientId=self.client)

    # -- execution -----------------------------------------------------------------
    def execute(self, command: PickPlace, params: TrajectoryParams | None = None) -> ExecutionReport:
        """Pick at ``command.pick`` and place at ``command.place``; report failure, never raise for it."""
        start_wall = time.perf_counter()
        start_sim = self._sim_time = 0.0
        report = self._execute(command, params if params is not None else TrajectoryParams())
        wall = time.perf_counter() - start_wall
        details = dict(report.details)
        details["wall_time_s"] = wall
        return ExecutionReport(report.ok, report.reason, report.grasp_force, self._sim_time - start_sim, details)

    def _execute(self, command: PickPlace, params: TrajectoryParams) -> ExecutionReport:
        cfg = self.config
        yaws = self.choose_yaws(command.pick.yaw, command.place.yaw)
        if yaws is None:
            return ExecutionReport(False, f"IK did not reach: yaws {command.pick.yaw:.3f}, {command.place.yaw:.3f} "
                                          f"outside the wrist range")
        pick_yaw, place_yaw = yaws
        lowest = cfg.table_z + FINGERTIP_BELOW_GRASP_POINT + cfg.min_table_clearance
        pick = Pose(command.pick.x, command.pick.y, max(command.pick.z, lowest), pick_yaw)
        place = Pose(command.place.x, command.place.y, max(command.place.z, lowest), place_yaw)
        traj = pick_and_place_trajectory(self.rest_pose, pick, place, params, approach_height=cfg.hover_height)
        details: dict = {"pick_yaw": pick_yaw, "place_yaw": place_yaw}

        # Rest -> above the pick, opening the fingers on the way.
        self._open_fingers()
        m = self._follow_segment(traj.to_pick)
        if not m.completed:
            return self._abort(f"IK did not reach the pick approach ({m.error * 1000:.1f} mm, "
                               f"{math.degrees(m.yaw_error):.1f} deg)", details)
        # Descend vertically, stopping if the fingers touch anything.
        m = self._vertical(traj.pick_hover, pick.z, guard=self._fingers_touch)
        z_grasp = m.stopped_at.z if m.stopped_at is not None else pick.z
        if m.stopped_at is None and not m.completed:
            return self._abort(f"IK did not reach the pick point ({m.error * 1000:.1f} mm)", details)
        details["grasp_height_offset"] = z_grasp - pick.z
        # Close until both fingers push harder than the threshold.
        ok, force, reason = self._close_fingers()
        details["grasp_opening"] = self.finger_opening()
        if not ok:
            return self._abort(reason, details, lift_from=traj.pick_hover.with_z(z_grasp))
        held = self._held_body()
        details["held_body"] = held
        # Lift, carry, descend.
        hover_pick = traj.pick_hover
        m = self._vertical(hover_pick.with_z(z_grasp), hover_pick.z)
        if not self._still_holding(held):
            return self._abort("object slipped while lifting", details, force)
        m = self._follow_segment(traj.to_place)
        if not m.completed:
            return self._abort(f"IK did not reach the place approach ({m.error * 1000:.1f} mm, "
                               f"{math.degrees(m.yaw_error):.1f} deg)", details, force)
        if not self._still_holding(held):
            return self._abort("object slipped while carrying", details, force)
        z_release = place.z + (z_grasp - pick.z)
        m = self._vertical(traj.place_hover, z_release, guard=lambda: self._touches_other(held))
        if m.stopped_at is None and not m.completed:
            return self._abort(f"IK did not reach the place point ({m.error * 1000:.1f} mm)", details, force)
        release = m.stopped_at if m.stopped_at is not None else traj.place_hover.with_z(z_release)
        details["release_height_offset"] = release.z - place.z
        # Release and go home.
        self._open_fingers()
        self._hold(release, cfg.release_time)
        self._vertical(release, traj.place_hover.z)
        m = self._follow_segment(traj.to_rest)
        self._settle_joints(list(cfg.rest_joints))
        if not m.completed:
            return ExecutionReport(False, f"IK did not reach the rest pose ({m.error * 1000:.1f} mm)", force,
                                   details=details)
        return ExecutionReport(True, "", force, details=details)

    def choose_yaws(self, pick_yaw: float, place_yaw: float) -> tuple[float, float] | None:
        """Representatives of the pick and place yaws inside the wrist's window.

        Adds multiples of pi (half-turns of the symmetric gripper) so that the whole
        rotation 0 -> pick -> place -> 0 stays within ``[yaw_min, yaw_max]`` with the
        least turning. Without ``half_turn_symmetric`` the turn between pick and
        place is kept modulo 2 pi. Returns None if no choice fits.
        """
        cfg = self.config
        best: tuple[float, tuple[float, float]] | None = None
        for k in range(-3, 4):
            a = pick_yaw + k * math.pi
            for j in range(-4, 5):
                if not cfg.half_turn_symmetric and (j - k) % 2:
                    continue
                b = place_yaw + j * math.pi
                lo, hi = min(0.0, a, b), max(0.0, a, b)
                if lo < cfg.yaw_min or hi > cfg.yaw_max:
                    continue
                cost = abs(a) + abs(b - a) + abs(b)
                if best is None or cost < best[0] - 1e-9:
                    best = (cost, (a, b))
        return None if best is None else best[1]

    # -- motion primitives ------------------------------------------------------------
    def _orientation(self, yaw: float) -> list[float]:
        # Hand z down, hand y (closing direction) along (cos yaw, sin yaw).
        return list(p.getQuaternionFromEuler([math.pi, 0.0, yaw + math.pi / 2]))

    def _arm_positions(self) -> list[float]:
        states = p.getJointStates(self.body, list(ARM_JOINTS), physicsClientId=self.client)
        return [float(s[0]) for s in states]

    def _posture(self) -> list[float]:
        """Null-space rest poses for the IK: the current joints nudged towards the rest joints.

        Pulling fully towards fixed rest poses biases PyBullet's solution by millimetres;
        pulling not at all lets the redundant joint drift. A small nudge does neither.
        """
        a = self.config.posture_pull
        q = [c + a * (r - c) for c, r in zip(self._arm_positions(), self.config.rest_joints)]
        return q + [FINGER_TRAVEL, FINGER_TRAVEL]

    def _ik(self, pose: Pose) -> list[float]:
        q = p.calculateInverseKinematics(
            self.body, GRASP_LINK, [pose.x, pose.y, pose.z], self._orientation(pose.yaw),
            lowerLimits=list(_LOWER), upperLimits=list(_UPPER), jointRanges=self._ranges,
            restPoses=self._posture(), maxNumIterations=self.config.ik_iterations,
            residualThreshold=1e-6, physicsClientId=self.client)
        return [float(v) for v in q[: len(ARM_JOINTS)]]

    def _command_arm(self, targets: list[float], velocities: list[float]) -> None:
        cfg = self.config
        p.setJointMotorControlArray(
            self.body, list(ARM_JOINTS), p.POSITION_CONTROL, targetPositions=targets,
            targetVelocities=velocities, forces=list(cfg.arm_max_forces),
            positionGains=[cfg.position_gain] * len(ARM_JOINTS),
            velocityGains=[cfg.velocity_gain] * len(ARM_JOINTS), physicsClientId=self.client)

    def _track_step(self, pose: Pose) -> None:
        targets = self._ik(pose)
        velocities = [(a - b) / self._dt for a, b in zip(targets, self._last_targets)]
        self._last_targets = targets
        self._command_arm(targets, velocities)
        p.stepSimulation(physicsClientId=self.client)
        self._sim_time += self._dt

    def _errors(self, target: Pose) -> tuple[float, float]:
        h = self.hand_pose()
        err = math.dist((h.x, h.y, h.z), (target.x, target.y, target.z))
        yaw_err = abs(angle_difference(h.yaw, target.yaw, math.pi))
        return err, yaw_err

    def _follow(self, pose_at: Callable[[float], Pose], duration: float,
                guard: Callable[[], bool] | None = None) -> _Motion:
        n = max(1, int(math.ceil(duration / self._dt)))
        for k in range(1, n + 1):
            target = pose_at(min(k * self._dt, duration))
            self._track_step(target)
            if guard is not None and guard():
                here = self.hand_pose()
                stop = Pose(target.x, target.y, here.z, target.yaw)
                self._hold(stop, self.config.settle_time / 2)
                err, yaw_err = self._errors(stop)
                return _Motion(False, err, yaw_err, stopped_at=stop)
        return self._settle(pose_at(duration))

    def _settle(self, target: Pose) -> _Motion:
        cfg = self.config
        n = max(1, int(math.ceil(cfg.settle_time / self._dt)))
        err, yaw_err = self._errors(target)
        for _ in range(n):
            if err < cfg.settle_tolerance and yaw_err < cfg.yaw_tolerance / 3:
                break
            self._track_step(target)
            err, yaw_err = self._errors(target)
        ok = err <= cfg.reach_tolerance and yaw_err <= cfg.yaw_tolerance
        return _Motion(ok, err, yaw_err)

    def _hold(self, target: Pose, duration: float) -> None:
        for _ in range(max(1, int(math.ceil(duration / self._dt)))):
            self._track_step(target)

    def _follow_segment(self, seg: Segment) -> _Motion:
        def pose_at(t: float) -> Pose:
            return seg.at(t).pose()
        return self._follow(pose_at, seg.duration)

    def _vertical(self, start: Pose, z_end: float, guard: Callable[[], bool] | None = None) -> _Motion:
        dz = z_end - start.z
        duration = max(0.15, 1.5 * abs(dz) / self.config.vertical_speed)

        def pose_at(t: float) -> Pose:
            return start.with_z(start.z + dz * float(cubic_time_scaling(t, duration)))
        return self._follow(pose_at, duration, guard)

    def _settle_joints(self, targets: list[float]) -> None:
        """Drive the arm to ``targets`` in joint space (short final move to the exact rest)."""
        start = self._arm_positions()
        spread = max(abs(a - b) for a, b in zip(start, targets))
        n = max(1, int(math.ceil(max(0.2, 1.5 * spread / 1.0) / self._dt)))
        for k in range(1, n + 1):
            s = float(cubic_time_scaling(k / n, 1.0))
            q = [a + (b - a) * s for a, b in zip(start, targets)]
            self._last_targets = q
            self._command_arm(q, [0.0] * len(ARM_JOINTS))
            p.stepSimulation(physicsClientId=self.client)
            self._sim_time += self._dt

    # -- fingers ---------------------------------------------------------------------
    def _open_fingers(self) -> None:
        cfg = self.config
        for j in FINGER_JOINTS:
            p.setJointMotorControl2(self.body, j, p.POSITION_CONTROL, targetPosition=FINGER_TRAVEL,
                                    force=cfg.grip_force, maxVelocity=cfg.finger_open_speed,
                                    physicsClientId=self.client)

    def _squeeze(self) -> None:
        cfg = self.config
        for j in FINGER_JOINTS:
            p.setJointMotorControl2(self.body, j, p.VELOCITY_CONTROL, targetVelocity=-cfg.finger_close_speed,
                                    force=cfg.grip_force, physicsClientId=self.client)

    def _close_fingers(self) -> tuple[bool, float, str]:
        """Close until both finger forces pass the threshold; (ok, force, reason)."""
        cfg = self.config
        hold = self.hand_pose()
        self._squeeze()
        n = int(math.ceil((FINGER_TRAVEL / cfg.finger_close_speed + 0.3) / self._dt))
        for _ in range(n):
            self._track_step(hold)
            opening = self.finger_opening()
            if opening < cfg.min_grasp_opening:
                return False, 0.0, "no grasp: fingers closed without contact"
            f1, f2 = self.finger_forces()
            if min(f1, f2) >= cfg.grasp_force_threshold:
                # Let the squeeze settle, then check the fingers really hold something.
                self._hold(hold, 0.05)
                if self.finger_opening() < cfg.min_grasp_opening:
                    return False, 0.0, "no grasp: fingers closed without contact"
                if self._held_body() is None:
                    return False, 0.0, "no grasp: no object between the fingers"
                return True, float(min(self.finger_forces())), ""
        if self.finger_opening() < cfg.min_grasp_opening or self._held_body() is None:
            return False, 0.0, "no grasp: fingers closed without contact"
        return False, 0.0, "no grasp: finger force stayed below the threshold"

    # -- touch ----------------------------------------------------------------------
    def _finger_contacts(self, link: int) -> dict[int, float]:
        """Normal force per other body touching finger ``link``."""
        out: dict[int, float] = {}
        for cp in p.getContactPoints(bodyA=self.body, linkIndexA=link, physicsClientId=self.client):
            other = cp[2]
            if other != self.body:
                out[other] = out.get(other, 0.0) + float(cp[9])
        return out

    def _fingers_touch(self) -> bool:
        return any(self._finger_contacts(link) for link in FINGER_JOINTS + (HAND_LINK,))

    def _held_body(self) -> int | None:
        left, right = (self._finger_contacts(link) for link in FINGER_JOINTS)
        common = [b for b in left if b in right and left[b] > 0.5 and right[b] > 0.5]
        if not common:
            return None
        return max(common, key=lambda b: left[b] + right[b])

    def _still_holding(self, held: int | None) -> bool:
        if held is None or self.finger_opening() < self.config.min_grasp_opening:
            return False
        left, right = (self._finger_contacts(link) for link in FINGER_JOINTS)
        return left.get(held, 0.0) > 0.5 and right.get(held, 0.0) > 0.5

    def _touches_other(self, held: int | None) -> bool:
        if held is None:
            return self._fingers_touch()
        for cp in p.getContactPoints(bodyA=held, physicsClientId=self.client):
            if cp[2] != self.body and cp[9] > 0.05:
                return True
        return False

    def _abort(self, reason: str, details: dict, force: float = 0.0, lift_from: Pose | None = None) -> ExecutionReport:
        """Open, back off upwards, return to rest; report ``reason``."""
        self._open_fingers()
        here = lift_from if lift_from is not None else self.hand_pose()
        self._hold(here, self.config.release_time)
        up = max(here.z + self.config.hover_height, here.z)
        self._vertical(here, up)
        back = pick_and_place_trajectory(self.rest_pose, here, here).to_rest
        self._follow_segment(
            Segment(back.name, here.with_z(up), back.end, back.duration, back.lift_height, back.curvature,
                    back.accel_fraction, (), back.xy_slopes))
        self._settle_joints(list(self.config.rest_joints))
        return ExecutionReport(False, reason, force, details=details)

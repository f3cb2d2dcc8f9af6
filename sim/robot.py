"""The Franka Panda of the simulated tabletop: trajectories, grasping (kinematics: :mod:`sim.kinematics`).

:class:`Panda` carries out :class:`vsl.geometry.PickPlace` commands the way section
4.4 of the VSL chapter describes: a Cartesian trajectory from :mod:`vsl.execution.trajectory`
(rest -> above pick -> above place -> rest), turned into joint targets by inverse
kinematics at every control step and driven with joint position control, and a
force-threshold grasp (section 4.4.4): open the fingers above the object, descend
vertically, close until both fingers push harder than a threshold, lift, carry,
descend, open, lift, go home. The object is held by friction only; nothing is
teleported, joint states are never reset during execution and no constraint stands
in for the grasp (the only constraint is the hand's own finger coupling).

:class:`Panda` composes the parts: :mod:`sim.arm` (joint and link indices, hand
orientation, :class:`ArmConfig`), :mod:`sim.command_planner` (planning a whole command) on
:mod:`sim.motion` (joint-space motions), :mod:`sim.drive` (joint position control of
the arm) and :mod:`sim.grasping` (the fingers and touch).

Conventions
-----------
* Positions are in the table frame (metres, table top at ``z = 0``).
* ``Pose.z`` of a pick or place is the height of the grasp point: the centre of the
  finger pads, i.e. PyBullet's ``panda_grasptarget`` link (link 11), which sits
  :data:`~sim.arm.FINGERTIP_BELOW_GRASP_POINT` above the fingertips. For a box resting on a
  support, use the middle of the box's height (at the place: support top plus half
  the height). The arm grasps :attr:`ArmConfig.grasp_raise` higher than asked, so the
  fingertips stay clear of what the object rests on, never takes the fingertips
  lower than :attr:`ArmConfig.min_table_clearance` above the table, and stops a
  descent as soon as the fingers (at the pick) or the held object (at the place)
  touch anything. At the place it keeps descending up to
  :attr:`ArmConfig.place_overtravel` below the release point until the object
  touches, then lets go, so the object is set down rather than dropped.
* **Gripper yaw.** The hand always points straight down. Its yaw ``psi`` is the
  direction along which the fingers close (the hand's local y axis): they close
  along the table direction ``(cos psi, sin psi)``. So ``psi = 0`` closes the
  fingers along the table's **x** axis and ``psi = pi/2`` along its y axis. To
  grasp a box across its local y axis (object yaw ``phi``, local x axis pointing at
  ``phi``), use ``psi = phi + pi/2``; :func:`~sim.arm.gripper_yaw_for_box` picks the narrower
  side for you. To turn the object to yaw ``phi'``, place with
  ``psi' = psi + (phi' - phi)``.
* A parallel gripper is unchanged by a half-turn, so ``psi`` only matters modulo
  ``pi``: the arm chooses the representatives of the pick and place yaws that its
  wrist reaches comfortably and that turn it least. The held object therefore turns
  by ``place.yaw - pick.yaw`` modulo ``pi``, which is exact for boxes and anything
  else with a half-turn symmetry (set ``ArmConfig.half_turn_symmetric = False`` to
  keep the turn exact modulo ``2 pi``).
* Rest: the hand hangs above the robot's base, outside the camera's view of the
  workspace, grasp point at :attr:`ArmConfig.rest_position` = ``(0, -0.32, 0.45)``
  with yaw 0. The fingers close along x there, so the hand's long side runs along x
  and the whole hand stays behind ``y = -0.28``; it is below ``z = 0.6``.

Inverse kinematics and planning
-------------------------------
The arm's chain is read from the URDF and solved in numpy: damped least squares on
the grasp point's position and orientation, the redundant seventh degree of freedom
steered through the exact null space of the task Jacobian, joint limits enforced.
(PyBullet's ``calculateInverseKinematics`` is not used: with null-space rest poses
its solutions are off by millimetres, without them the redundant joints drift into
odd configurations between commands, and it can only start from the simulated joint
state.) Close to the base the hand-down constraint admits only a folded arm with the
wrist turned over, so a command is planned completely before the arm moves: for
both yaw representatives at pick and place, comfortable configurations come from a
multi-start IK and vertical lifts are planned from them; then the transfers
(rest -> above pick -> above place -> rest) are planned at every control step, the
cheapest combination that works wins. An unreachable command is reported without
moving. Planned motions are slowed down wherever a joint would exceed
:attr:`ArmConfig.max_joint_speed`.

Reports
-------
:meth:`Panda.execute` never raises for a failed command; the
:class:`vsl.records.ExecutionReport` says why: ``"IK did not reach ..."`` (the command
cannot be planned, in which case the arm has not moved, or the hand ended up off a
key point), ``"no grasp: ..."`` (the fingers closed on nothing or did not reach the
force threshold) or ``"object slipped ..."``. After a failure the hand opens and
the arm returns to rest. ``grasp_force`` is the smaller finger force when the grasp
closed, ``duration_s`` the simulated time; ``details`` holds the yaws used
(``pick_yaw``, ``place_yaw``), ``grasp_opening``, the height offsets of grasp and
release, ``releases`` (how many times the hand let go before the thing was off both
pads: more than 1 when it had wedged between them) and ``wall_time_s``.

What the scene must provide
---------------------------
A static table whose top is the plane ``z = 0``, gravity ``-9.81`` along z and
PyBullet's default 1/240 s time step (other steps work; durations are in seconds).
Objects should weigh about 0.05-0.2 kg and have a lateral friction of about 1.0 (the
arm sets its finger pads to :attr:`ArmConfig.finger_friction`, 1.8; Bullet multiplies
the two) and a small spinning friction (0.002 or more). Objects must be narrower
than the open hand (0.08 m) across the grasp axis and at least
:attr:`ArmConfig.min_grasp_opening` wide. The pads are 18 mm tall, so objects
shorter than about 15 mm are held by less pad.

Reach: with the base at its default pose the whole workspace x in [-0.30, 0.30],
y in [-0.22, 0.22] is reachable with the hand pointing down except grasp points
right in front of the base at the near edge (about |x| < 0.05 for y < -0.18 and
|x| < 0.15 for y < -0.21, i.e. closer than about 0.25 m to the base axis, a little
more for grasp points high up on stacks); commands there are reported as "IK did
not reach". Keep objects' grasp points out of that strip.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pybullet as p
import pybullet_data

from vsl.paths import native
from vsl.errors import VslError
from vsl.geometry import PickPlace, Pose
from vsl.execution.trajectory import TrajectoryParams, pick_and_place_trajectory
from vsl.records import ExecutionReport
from sim.arm import ARM_JOINTS, FINGER_JOINTS, FINGER_TRAVEL, FINGERTIP_BELOW_GRASP_POINT, Abort, ArmConfig
from sim.drive import ArmDrive
from sim.grasping import Gripper
from sim.kinematics import PandaKinematics
from sim.motion import MotionPlanner, Plan
from sim.command_planner import CommandPlanner


@dataclass
class _Run:
    details: dict = field(default_factory=dict)
    force: float = 0.0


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
        self.kinematics = PandaKinematics(urdf, base)
        self.body = p.loadURDF(native(urdf, "PyBullet"), [base.x, base.y, base.z], p.getQuaternionFromEuler([0.0, 0.0, base.yaw]),
                               useFixedBase=True, physicsClientId=client)
        # The gripper couples the fingers, as the real hand's gear does, and sets up the pads.
        self._gripper = Gripper(client, self.body, self.config)
        dt = float(p.getPhysicsEngineParameters(physicsClientId=client)["fixedTimeStep"])
        self._motion = MotionPlanner(self.kinematics, self.config, dt)
        self._planner = CommandPlanner(self.kinematics, self.config, base, self._motion)
        rest = Pose(*self.config.rest_position, 0.0)
        q_rest = self._planner.key_configuration(rest)
        if q_rest is None:
            raise VslError(f"Panda: the rest position {self.config.rest_position} is out of reach")
        self.rest_joints: tuple[float, ...] = tuple(float(v) for v in q_rest)
        self._rest_pose = self.kinematics.pose(q_rest)
        self._arm = ArmDrive(client, self.body, self.config, self.kinematics, dt, np.array(self.rest_joints))
        self.reset_to_rest()

    # -- state ------------------------------------------------------------------------
    def reset_to_rest(self) -> None:
        """Put the arm at its rest configuration with the fingers open (resets joint states)."""
        for j, q in zip(ARM_JOINTS, self.rest_joints):
            p.resetJointState(self.body, j, q, 0.0, physicsClientId=self.client)
        for j in FINGER_JOINTS:
            p.resetJointState(self.body, j, FINGER_TRAVEL, 0.0, physicsClientId=self.client)
        self._arm.q_cmd = np.array(self.rest_joints)
        self._arm.forget_command()
        self._arm.command(self._arm.q_cmd, np.zeros(len(ARM_JOINTS)))
        self._gripper.open()

    @property
    def before_motion(self) -> Callable[[Pose, Pose], None] | None:
        """Called with the hand's poses at the start and the end of each planned motion before
        the arm drives it."""
        return self._arm.before_motion

    @before_motion.setter
    def before_motion(self, hook: Callable[[Pose, Pose], None] | None) -> None:
        self._arm.before_motion = hook

    @property
    def rest_pose(self) -> Pose:
        """Pose of the grasp point at rest."""
        return self._rest_pose

    def hand_pose(self) -> Pose:
        """Current pose of the grasp point (link 11); yaw is the closing direction."""
        return self._arm.hand_pose()

    def joint_positions(self) -> tuple[float, ...]:
        """Current angles of the seven arm joints."""
        return self._arm.joint_positions()

    def finger_opening(self) -> float:
        """Gap between the finger pads in metres (0.08 fully open)."""
        return self._gripper.opening()

    def step(self, n: int = 1) -> None:
        """Advance the simulation ``n`` steps (the motors keep their last commands)."""
        self._arm.step(n)

    def configuration_for(self, pose: Pose) -> tuple[float, ...] | None:
        """A comfortable arm configuration putting the grasp point at ``pose`` (hand
        pointing down, closing along ``pose.yaw``), or None if out of reach. Pure
        kinematics: nothing moves."""
        q = self._planner.key_configuration(pose)
        return None if q is None else tuple(float(v) for v in q)

    # -- execution ----------------------------------------------------------------------
    def execute(self, command: PickPlace, params: TrajectoryParams | None = None) -> ExecutionReport:
        """Pick at ``command.pick`` and place at ``command.place``; report failure, never raise for it.

        ``duration_s`` of the report is simulated time; ``details["wall_time_s"]`` the
        wall time spent.
        """
        wall0 = time.perf_counter()
        sim0 = self._arm.sim_time
        run = _Run()
        self._return_to_rest()
        self._arm.trail = [self._arm.q_cmd.copy()]
        try:
            self._pick_and_place(command, params if params is not None else TrajectoryParams(), run)
            ok, reason = True, ""
        except Abort as failure:
            ok, reason = False, failure.reason
            run.force = failure.force
            if failure.moved:
                self._retreat()
        run.details["wall_time_s"] = time.perf_counter() - wall0
        return ExecutionReport(ok, reason, run.force, self._arm.sim_time - sim0, run.details)

    def _close_lower(self, command: PickPlace, pick: Pose, grasp: Pose, lift: Plan, lowest: float, hover: Pose,
                     run: _Run) -> tuple[Pose, Plan]:
        """Close the fingers at ``grasp``; where they close on nothing and ``command.reach_below``
        allows, open them, go down that far (stopping where the fingers touch) and close again:
        the object's top is lower than believed, and it is held low, as it stands, not by a
        sliver of its top. Returns where it grasped and the lift from there to ``hover``."""
        try:
            run.force = self._gripper.close(self._arm)
            return grasp, lift
        except Abort as failure:
            here = self.kinematics.pose(self._arm.q_cmd)
            floor = max(pick.z - command.reach_below, lowest)
            if "closed without contact" not in failure.reason or here.z - floor < 1e-3:
                raise
        self._gripper.open(command.opening)
        self._arm.hold(FINGER_TRAVEL / self.config.finger_open_speed + 0.1)
        down = self._motion.plan_vertical("grasp lower", here, floor, self._arm.q_cmd)
        stop = self._arm.run(down, guard=self._gripper.fingers_touch)
        run.details["grasped_again_lower"] = True
        run.force = self._gripper.close(self._arm)
        back = np.vstack([self._arm.q_cmd[None, :], (down.q if stop is None else down.q[: stop + 1])[::-1], lift.q])
        return self.kinematics.pose(self._arm.q_cmd), self._motion.resampled("lift from the pick", back, hover)

    def _pick_and_place(self, command: PickPlace, params: TrajectoryParams, run: _Run) -> None:
        cfg = self.config
        lowest = cfg.table_z + FINGERTIP_BELOW_GRASP_POINT + cfg.min_table_clearance
        pick = command.pick.with_z(max(command.pick.z + cfg.grasp_raise, lowest))
        raised = pick.z - command.pick.z
        # Release where asked (as much higher as the grasp was), but descend up to
        # place_overtravel further until the object touches its support.
        release_z = max(command.place.z + raised, lowest)
        place = command.place.with_z(max(release_z - cfg.place_overtravel, lowest))
        # Plan everything first: an unreachable command must not move the arm.
        try:
            choice = self._planner.plan_command(pick, place, params, self._arm.q_cmd, self.rest_joints,
                                                self.rest_pose)
        except Abort as failure:
            failure.moved = False
            raise
        traj = choice.traj
        pick, place = traj.pick, traj.place
        run.details.update(pick_yaw=pick.yaw, place_yaw=place.yaw)
        lift, descend, to_pick = choice.lift, choice.descend, choice.to_pick
        to_place, rise, lower, to_rest = choice.to_place, choice.rise, choice.lower, choice.to_rest

        # Rest -> above the pick, opening the fingers on the way (only as wide as asked).
        self._gripper.open(command.opening)
        self._arm.run(to_pick)
        # Descend, stopping early if the fingers touch anything.
        stop = self._arm.run(descend, guard=self._gripper.fingers_touch)
        grasp = descend.end
        if stop is not None:
            grasp = self.kinematics.pose(self._arm.q_cmd)
            lift = self._motion.retrace(self._arm.q_cmd, descend, stop, "lift from the pick", traj.pick_hover)
        # Close until both fingers push harder than the threshold (lower again, where allowed).
        grasp, lift = self._close_lower(command, pick, grasp, lift, lowest, traj.pick_hover, run)
        run.details["grasp_height_offset"] = grasp.z - pick.z
        held = self._gripper.held_body()
        run.details.update(grasp_opening=self.finger_opening(), grasp_force=run.force)
        # Lift, carry, descend to the place (as high above it as the grasp was above the pick).
        self._arm.run(lift)
        if not self._gripper.still_holding(held):
            raise Abort("object slipped while lifting", run.force)
        self._arm.run(to_place)  # plans chain exactly: each starts where the previous one ends
        if not self._gripper.still_holding(held):
            raise Abort("object slipped while carrying", run.force)
        if grasp.z - pick.z > 1e-6:
            lower = self._motion.shortened(lower, place.z + (grasp.z - pick.z))
        stop = self._arm.run(lower, guard=lambda: self._gripper.touches_other(held))
        release = lower.end
        below = pick.z - grasp.z  # grasped this much lower than asked: it hangs as much higher
        if stop is None and below > 1e-6:
            deeper = self._motion.plan_vertical("lower the object further", self.kinematics.pose(self._arm.q_cmd),
                                                max(lower.end.z - below, lowest), self._arm.q_cmd)
            stop_deeper = self._arm.run(deeper, guard=lambda: self._gripper.touches_other(held))
            path = deeper.q if stop_deeper is None else deeper.q[: stop_deeper + 1]
            lower = self._motion.resampled(lower.name, np.vstack([lower.start[None, :], lower.q, path]),
                                           self.kinematics.pose(self._arm.q_cmd))
            stop = None if stop_deeper is None else len(lower.q) - 1
        if stop is not None and cfg.touch_backoff > 0.0:
            # Unload the support: stopping on contact leaves the arm pressing a little,
            # and a pressed object jumps when the pads let go.
            here = self.kinematics.pose(self._arm.q_cmd)
            self._arm.run(self._motion.plan_vertical("release point", here, here.z + cfg.touch_backoff,
                                                     self._arm.q_cmd))
        if stop is not None or abs(grasp.z - pick.z) > 1e-6:
            release = self.kinematics.pose(self._arm.q_cmd)
            rise = self._motion.retrace(self._arm.q_cmd, lower, len(lower.q) - 1 if stop is None else stop,
                                        "lift from the place", traj.place_hover)
        run.details["release_height_offset"] = release.z - release_z
        if not self._gripper.still_holding(held):
            raise Abort("object slipped before the release", run.force)
        # Release, lift, go home.
        run.details["releases"] = self._gripper.release(self._arm, command.opening)
        self._arm.run(rise)
        self._gripper.open(command.opening)
        self._arm.run(to_rest)

    # -- returning to rest ------------------------------------------------------------------------
    def _return_to_rest(self) -> None:
        """Start from the measured joints; if they are not at rest (say, after the scene
        restored a saved state), drive there in joint space first."""
        self._arm.q_cmd = np.array(self._arm.joint_positions())
        self._arm.forget_command()  # (the scene may have restored a saved state)
        self._arm.joint_move(np.array(self.rest_joints))
        self._gripper.open()

    def _retreat(self) -> None:
        """After a failure: open, back off upwards and return to rest (never raises).

        Prefers a planned vertical lift and the Cartesian way home; if those cannot be
        planned, retraces the joint path this command came along, backwards.
        """
        self._gripper.open()
        self._arm.hold(self.config.release_time)
        here = self.kinematics.pose(self._arm.q_cmd)
        rest = np.array(self.rest_joints)
        try:
            up = self._motion.plan_vertical("retreat", here, here.z + self.config.hover_height, self._arm.q_cmd)
            seg = pick_and_place_trajectory(self.rest_pose, up.end, up.end).to_rest
            home = self._motion.plan_segment(seg, up.q[-1], rest, settle=True)
            self._arm.run(up)
            self._arm.run(home)
        except Abort:
            trail = np.array(self._arm.trail[::-1])
            for q in trail[1:]:
                self._arm.drive(q)
        # Finish exactly at the rest configuration (a no-op unless something went wrong).
        self._arm.joint_move(rest)

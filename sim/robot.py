"""The Franka Panda of the simulated tabletop: trajectories, grasping (kinematics: :mod:`sim.kinematics`).

:class:`Panda` carries out :class:`vsl.geometry.PickPlace` commands the way section
4.4 of the VSL chapter describes: a Cartesian trajectory from :mod:`vsl.trajectory`
(rest -> above pick -> above place -> rest), turned into joint targets by inverse
kinematics at every control step and driven with joint position control, and a
force-threshold grasp (section 4.4.4): open the fingers above the object, descend
vertically, close until both fingers push harder than a threshold, lift, carry,
descend, open, lift, go home. The object is held by friction only; nothing is
teleported, joint states are never reset during execution and no constraint stands
in for the grasp (the only constraint is the hand's own finger coupling).

Conventions
-----------
* Positions are in the table frame (metres, table top at ``z = 0``).
* ``Pose.z`` of a pick or place is the height of the grasp point: the centre of the
  finger pads, i.e. PyBullet's ``panda_grasptarget`` link (link 11), which sits
  :data:`FINGERTIP_BELOW_GRASP_POINT` above the fingertips. For a box resting on a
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
  ``phi``), use ``psi = phi + pi/2``; :func:`gripper_yaw_for_box` picks the narrower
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
:class:`vsl.world.ExecutionReport` says why: ``"IK did not reach ..."`` (the command
cannot be planned, in which case the arm has not moved, or the hand ended up off a
key point), ``"no grasp: ..."`` (the fingers closed on nothing or did not reach the
force threshold) or ``"object slipped ..."``. After a failure the hand opens and
the arm returns to rest. ``grasp_force`` is the smaller finger force when the grasp
closed, ``duration_s`` the simulated time; ``details`` holds the yaws used
(``pick_yaw``, ``place_yaw``), ``grasp_opening``, the height offsets of grasp and
release and ``wall_time_s``.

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

from vsl.errors import VslError
from vsl.geometry import PickPlace, Pose, angle_difference
from vsl.trajectory import (PickPlaceTrajectory, Segment, TrajectoryParams, cubic_time_scaling,
                            pick_and_place_trajectory)
from vsl.world import ExecutionReport
from sim.kinematics import IkSolution, PandaKinematics  # noqa: F401  (IkSolution: part of this module's API)

#: Joint indices of the seven arm joints and the two finger joints; link indices of
#: the hand and of the grasp point (``panda_grasptarget``).
ARM_JOINTS: tuple[int, ...] = (0, 1, 2, 3, 4, 5, 6)
FINGER_JOINTS: tuple[int, int] = (9, 10)
HAND_LINK: int = 8
GRASP_LINK: int = 11
#: Height of the grasp point above the fingertips (m).
FINGERTIP_BELOW_GRASP_POINT: float = 0.00725
#: Travel of each finger (joint limit), m; the open hand is twice this wide.
FINGER_TRAVEL: float = 0.04

#: Hand orientation at yaw 0: local z down, local y (closing direction) along table x.
_HAND_DOWN = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def hand_rotation(yaw: float) -> np.ndarray:
    """Rotation matrix of the hand pointing down with closing direction ``(cos yaw, sin yaw)``."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ _HAND_DOWN


def gripper_yaw_for_box(object_yaw: float, size_x: float, size_y: float) -> float:
    """Gripper yaw that closes the fingers across the narrower side of a box.

    ``size_x`` and ``size_y`` are the box's extents along its local x and y axes;
    ``object_yaw`` is the direction of its local x axis on the table.
    """
    return object_yaw + math.pi / 2 if size_y <= size_x else object_yaw


# -- configuration ---------------------------------------------------------------------------
@dataclass(frozen=True)
class ArmConfig:
    """Tunables of the arm. Lengths in m, forces in N (N m on revolute joints), speeds in
    m/s (rad/s on revolute joints), times in s. The simulation step is read from the
    physics client; all durations are converted with it."""

    # Grasp (section 4.4.4).
    grasp_force_threshold: float = 12.0     # both finger motors must push harder than this
    grip_force: float = 25.0                # force limit of each finger motor while closing and holding
    finger_close_speed: float = 0.06        # per finger
    finger_open_speed: float = 0.15         # per finger
    min_grasp_opening: float = 0.006        # a gap below this means the fingers closed on nothing
    finger_friction: float = 1.8            # lateral friction of the finger pads
    finger_spinning_friction: float = 0.05
    finger_friction_anchor: bool = True     # friction anchors on the pads (as in the URDF): steadier holding
    finger_coupling_force: float = 100.0    # strength of the gear coupling the two fingers
    # Release.
    release_force: float = 2.0              # the squeeze is eased down to this before the pads back off
    open_force: float = 50.0                # force limit of each finger motor while opening (the Panda
                                            # hand gives 70 N): a pad wedged against a slanted face frees
    release_ease_time: float = 0.1
    release_speed: float = 0.05             # per finger, while backing the pads off the object
    release_clearance: float = 0.008        # per finger, backed off slowly before opening fully
    release_time: float = 0.25              # time given to open the hand after a failure
    # Arm drive.
    arm_max_forces: tuple[float, ...] = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
    position_gain: float = 0.25
    velocity_gain: float = 1.0
    max_joint_speed: float = 1.5            # planned motions are slowed down to respect it
    # Motion.
    rest_position: tuple[float, float, float] = (0.0, -0.32, 0.45)
    hover_height: float = 0.08              # approach height above pick and place
    vertical_speed: float = 0.15            # peak speed of the vertical descents and lifts
    table_z: float = 0.0
    min_table_clearance: float = 0.002      # the fingertips never go lower above the table
    grasp_raise: float = 0.003              # grasp this much above the commanded point
    place_overtravel: float = 0.004         # descend up to this far below the release point until contact
    touch_settle_time: float = 0.1          # hold this long after a descent stopped on contact
    touch_backoff: float = 0.0005           # then back off this far before letting go
    settle_tolerance: float = 0.001         # stop settling at a key point once this close
    settle_time: float = 0.3                # settle at most this long at a key point
    reach_tolerance: float = 0.005          # farther than this from a key point is a failure
    yaw_tolerance: float = math.radians(2.0)
    half_turn_symmetric: bool = True        # a yaw only matters modulo pi (parallel gripper)
    # Inverse kinematics and planning.
    ik_iterations_per_step: int = 1
    ik_stride: int = 2                      # solve every this many control steps, interpolate between
    ik_damping: float = 0.01
    plan_tolerance: float = 0.001           # largest IK error on vertical moves and at key points
    transfer_tolerance: float = 0.02        # largest IK error accepted mid-air on the transfers
    yaw_turn_weight: float = 0.3            # cost per radian of wrist turning when choosing yaws
    max_plan_attempts: int = 12             # yaw/configuration combinations tried before giving up

    def __post_init__(self) -> None:
        if not 0.0 < self.grasp_force_threshold < self.grip_force:
            raise VslError(f"ArmConfig: grasp_force_threshold ({self.grasp_force_threshold}) must be positive "
                           f"and below grip_force ({self.grip_force})")
        if len(self.arm_max_forces) != len(ARM_JOINTS):
            raise VslError(f"ArmConfig.arm_max_forces needs {len(ARM_JOINTS)} values, got {len(self.arm_max_forces)}")
        if self.hover_height <= 0.0 or self.vertical_speed <= 0.0 or self.max_joint_speed <= 0.0:
            raise VslError("ArmConfig: hover_height, vertical_speed and max_joint_speed must be positive")


@dataclass
class _Plan:
    """Joint targets of one motion, one row per control step, and the poses they reach."""

    name: str
    start: np.ndarray
    q: np.ndarray
    end: Pose


@dataclass
class _Choice:
    """A fully planned command: trajectory with the chosen yaws and every motion's joint plan."""

    traj: PickPlaceTrajectory
    lift: _Plan
    descend: _Plan
    to_pick: _Plan
    to_place: _Plan
    rise: _Plan
    lower: _Plan
    to_rest: _Plan
    cost: float


class _Abort(Exception):
    """Internal: carry a failure reason out of the execution sequence."""

    def __init__(self, reason: str, force: float = 0.0):
        super().__init__(reason)
        self.reason = reason
        self.force = force
        self.moved = True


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
        self.body = p.loadURDF(urdf, [base.x, base.y, base.z], p.getQuaternionFromEuler([0.0, 0.0, base.yaw]),
                               useFixedBase=True, physicsClientId=client)
        # The real hand couples its fingers mechanically; a gear constraint does the same
        # here, so the fingers move symmetrically and centre what they grasp.
        gear = p.createConstraint(self.body, FINGER_JOINTS[0], self.body, FINGER_JOINTS[1],
                                  jointType=p.JOINT_GEAR, jointAxis=[1, 0, 0],
                                  parentFramePosition=[0, 0, 0], childFramePosition=[0, 0, 0],
                                  physicsClientId=client)
        p.changeConstraint(gear, gearRatio=-1, erp=0.1, maxForce=self.config.finger_coupling_force,
                           physicsClientId=client)
        for link in FINGER_JOINTS:
            p.changeDynamics(self.body, link, lateralFriction=self.config.finger_friction,
                             spinningFriction=self.config.finger_spinning_friction,
                             frictionAnchor=self.config.finger_friction_anchor, physicsClientId=client)
        self._dt = float(p.getPhysicsEngineParameters(physicsClientId=client)["fixedTimeStep"])
        rest = Pose(*self.config.rest_position, 0.0)
        q_rest = self._key_configuration(rest)
        if q_rest is None:
            raise VslError(f"Panda: the rest position {self.config.rest_position} is out of reach")
        self.rest_joints: tuple[float, ...] = tuple(float(v) for v in q_rest)
        self._rest_pose = self.kinematics.pose(q_rest)
        self._q_cmd = np.array(self.rest_joints)
        self._trail: list[np.ndarray] = []
        self._sim_time = 0.0
        self.reset_to_rest()

    # -- state ------------------------------------------------------------------------
    def reset_to_rest(self) -> None:
        """Put the arm at its rest configuration with the fingers open (resets joint states)."""
        for j, q in zip(ARM_JOINTS, self.rest_joints):
            p.resetJointState(self.body, j, q, 0.0, physicsClientId=self.client)
        for j in FINGER_JOINTS:
            p.resetJointState(self.body, j, FINGER_TRAVEL, 0.0, physicsClientId=self.client)
        self._q_cmd = np.array(self.rest_joints)
        self._command_arm(self._q_cmd, np.zeros(len(ARM_JOINTS)))
        self._open_fingers()

    @property
    def rest_pose(self) -> Pose:
        """Pose of the grasp point at rest."""
        return self._rest_pose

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

    def finger_opening(self) -> float:
        """Gap between the finger pads in metres (0.08 fully open)."""
        states = p.getJointStates(self.body, list(FINGER_JOINTS), physicsClientId=self.client)
        return float(states[0][0] + states[1][0])

    def finger_forces(self) -> tuple[float, float]:
        """Magnitude of the force each finger motor applied during the last step (N)."""
        states = p.getJointStates(self.body, list(FINGER_JOINTS), physicsClientId=self.client)
        return abs(float(states[0][3])), abs(float(states[1][3]))

    def step(self, n: int = 1) -> None:
        """Advance the simulation ``n`` steps (the motors keep their last commands)."""
        for _ in range(n):
            p.stepSimulation(physicsClientId=self.client)
            self._sim_time += self._dt

    # -- execution ----------------------------------------------------------------------
    def execute(self, command: PickPlace, params: TrajectoryParams | None = None) -> ExecutionReport:
        """Pick at ``command.pick`` and place at ``command.place``; report failure, never raise for it.

        ``duration_s`` of the report is simulated time; ``details["wall_time_s"]`` the
        wall time spent.
        """
        wall0 = time.perf_counter()
        sim0 = self._sim_time
        run = _Run()
        self._return_to_rest()
        self._trail = [self._q_cmd.copy()]
        try:
            self._pick_and_place(command, params if params is not None else TrajectoryParams(), run)
            ok, reason = True, ""
        except _Abort as failure:
            ok, reason = False, failure.reason
            run.force = failure.force
            if failure.moved:
                self._retreat()
        run.details["wall_time_s"] = time.perf_counter() - wall0
        return ExecutionReport(ok, reason, run.force, self._sim_time - sim0, run.details)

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
            choice = self._plan_command(pick, place, params)
        except _Abort as failure:
            failure.moved = False
            raise
        traj = choice.traj
        pick, place = traj.pick, traj.place
        run.details.update(pick_yaw=pick.yaw, place_yaw=place.yaw)
        lift, descend, to_pick = choice.lift, choice.descend, choice.to_pick
        to_place, rise, lower, to_rest = choice.to_place, choice.rise, choice.lower, choice.to_rest

        # Rest -> above the pick, opening the fingers on the way (only as wide as asked).
        self._opening = command.opening
        self._open_fingers(command.opening)
        self._run(to_pick)
        # Descend, stopping early if the fingers touch anything.
        stop = self._run(descend, guard=self._fingers_touch)
        grasp = descend.end
        if stop is not None:
            grasp = self.kinematics.pose(self._q_cmd)
            lift = self._retrace(descend, stop, "lift from the pick", traj.pick_hover)
        run.details["grasp_height_offset"] = grasp.z - pick.z
        # Close until both fingers push harder than the threshold.
        run.force = self._close_fingers()
        held = self._held_body()
        run.details.update(grasp_opening=self.finger_opening(), grasp_force=run.force)
        # Lift, carry, descend to the place (as high above it as the grasp was above the pick).
        self._run(lift)
        if not self._still_holding(held):
            raise _Abort("object slipped while lifting", run.force)
        self._run(to_place)  # plans chain exactly: each starts where the previous one ends
        if not self._still_holding(held):
            raise _Abort("object slipped while carrying", run.force)
        if grasp.z - pick.z > 1e-6:
            lower = self._shortened(lower, place.z + (grasp.z - pick.z))
        stop = self._run(lower, guard=lambda: self._touches_other(held))
        release = lower.end
        if stop is not None and cfg.touch_backoff > 0.0:
            # Unload the support: stopping on contact leaves the arm pressing a little,
            # and a pressed object jumps when the pads let go.
            here = self.kinematics.pose(self._q_cmd)
            self._run(self._plan_vertical("release point", here, here.z + cfg.touch_backoff, self._q_cmd))
        if stop is not None or grasp.z - pick.z > 1e-6:
            release = self.kinematics.pose(self._q_cmd)
            rise = self._retrace(lower, len(lower.q) - 1 if stop is None else stop, "lift from the place",
                                 traj.place_hover)
        run.details["release_height_offset"] = release.z - release_z
        if not self._still_holding(held):
            raise _Abort("object slipped before the release", run.force)
        # Release, lift, go home.
        self._release()
        self._run(rise)
        self._run(to_rest)

    # -- choosing yaws and key configurations -----------------------------------------------
    def _seeds(self, pose: Pose) -> list[np.ndarray]:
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

    def _configuration_cost(self, q: np.ndarray, prefer: np.ndarray | None) -> float:
        kin = self.kinematics
        margin = np.minimum(q - kin.lower, kin.upper - q)
        cost = 20.0 * float(np.sum(np.maximum(0.0, 0.4 - margin) ** 2))
        cost += 0.1 * float(q[2] ** 2 + q[4] ** 2)
        if prefer is not None:
            cost += 0.02 * float(np.sum((q - prefer) ** 2))
        return cost

    def _key_configurations(self, pose: Pose, prefer: np.ndarray | None = None,
                            count: int = 3) -> list[np.ndarray]:
        """Up to ``count`` distinct joint configurations reaching ``pose``, best first (multi-start IK)."""
        position = np.array([pose.x, pose.y, pose.z])
        q, pos_err, rot_err = self.kinematics.solve_many(position, hand_rotation(pose.yaw),
                                                         np.array(self._seeds(pose)))
        good = [q[i] for i in range(len(q)) if pos_err[i] < 1e-5 and rot_err[i] < 1e-5]
        good.sort(key=lambda v: self._configuration_cost(v, prefer))
        out: list[np.ndarray] = []
        for v in good:
            if all(np.max(np.abs(v - w)) > 0.1 for w in out):
                out.append(v)
            if len(out) == count:
                break
        return out

    def configuration_for(self, pose: Pose) -> tuple[float, ...] | None:
        """A comfortable arm configuration putting the grasp point at ``pose`` (hand
        pointing down, closing along ``pose.yaw``), or None if out of reach. Pure
        kinematics: nothing moves."""
        q = self._key_configuration(pose)
        return None if q is None else tuple(float(v) for v in q)

    def _key_configuration(self, pose: Pose, prefer: np.ndarray | None = None) -> np.ndarray | None:
        """The most comfortable joint configuration reaching ``pose``, or None."""
        found = self._key_configurations(pose, prefer, count=1)
        return found[0] if found else None

    def _plan_command(self, pick: Pose, place: Pose, params: TrajectoryParams) -> _Choice:
        """Choose yaw representatives and joint configurations, and plan every motion.

        A parallel gripper's yaw only matters modulo pi, and the arm's redundancy
        allows several configurations at each point. For every representative of the
        pick and place yaws, the vertical lifts from a few comfortable configurations
        at the grasp (release) point to the hover pose are planned; the combinations
        are then tried cheapest first -- configuration costs plus ``yaw_turn_weight``
        times the wrist's total turning 0 -> pick -> place -> 0 -- until the three
        transfers (rest -> pick, pick -> place, place -> rest) plan too. Raises
        :class:`_Abort` when nothing works.
        """
        cfg = self.config
        rest = np.array(self.rest_joints)

        def candidates(low: Pose, prefer: np.ndarray) -> list[tuple[float, float, _Plan]]:
            out = []
            for k in range(-2, 3):
                a = low.yaw + k * math.pi
                if abs(a) > math.pi + 0.5:
                    continue
                at = Pose(low.x, low.y, low.z, a)
                for lift in self._vertical_plans(at, low.z + cfg.hover_height, prefer):
                    out.append((a, self._configuration_cost(lift.q[-1], prefer), lift))
            return out

        picks = candidates(pick, rest)
        if not picks:
            raise _Abort(f"IK did not reach the pick ({pick.x:.3f}, {pick.y:.3f}, {pick.z:.3f}) "
                         f"with the hand pointing down")
        places = candidates(place, min(picks, key=lambda c: c[1])[2].q[-1])
        if not places:
            raise _Abort(f"IK did not reach the place ({place.x:.3f}, {place.y:.3f}, {place.z:.3f}) "
                         f"with the hand pointing down")
        combos = []
        for i, (a, cost_a, _) in enumerate(picks):
            for j, (b, cost_b, _) in enumerate(places):
                if not cfg.half_turn_symmetric and round((b - place.yaw - a + pick.yaw) / math.pi) % 2:
                    continue
                combos.append((cost_a + cost_b + cfg.yaw_turn_weight * (abs(a) + abs(b - a) + abs(b)), i, j))
        combos.sort()
        to_pick: dict[int, tuple[_Plan, _Plan] | None] = {}
        failure = "no yaw representative fits the wrist"
        for cost, i, j in combos[: cfg.max_plan_attempts]:
            a, _, lift_i = picks[i]
            b, _, rise_j = places[j]
            traj = pick_and_place_trajectory(self.rest_pose, Pose(pick.x, pick.y, pick.z, a),
                                             Pose(place.x, place.y, place.z, b), params,
                                             approach_height=cfg.hover_height)
            try:
                if i not in to_pick:
                    to_pick[i] = None
                    to_pick[i] = self._approach(traj.to_pick, self._q_cmd, lift_i, traj.pick, "pick")
                if to_pick[i] is None:
                    continue
                approach, descend = to_pick[i]
                transfer, lower = self._approach(traj.to_place, descend.start, rise_j, traj.place, "place")
                lift = self._reversed(descend, "lift from the pick", traj.pick_hover)
                rise = self._reversed(lower, "lift from the place", traj.place_hover)
                home = self._plan_segment(traj.to_rest, rise.q[-1], rest, settle=True)
            except _Abort as failed:
                failure = failed.reason
                continue
            return _Choice(traj, lift, descend, approach, transfer, rise, lower, home, cost)
        raise _Abort(failure)

    def _approach(self, seg: Segment, q_start: np.ndarray, lift: _Plan, low: Pose, what: str) -> tuple[_Plan, _Plan]:
        """Plan a transfer ending above ``low`` and the vertical descent to ``low``.

        The transfer's null space is steered towards the top of ``lift`` (a lift known
        to work from a comfortable configuration at ``low``); the descent then starts
        wherever the transfer ended, its null space free or steered towards the bottom
        of ``lift``. If neither works, the transfer instead turns the arm exactly into
        the top of ``lift`` and descends along ``lift`` backwards.
        """
        name = f"descent to the {what}"
        transfer = self._plan_segment(seg, q_start, lift.q[-1])
        for goal in (None, lift.start):
            try:
                descend = self._plan_vertical(name, seg.end, low.z, transfer.q[-1], goal)
                return transfer, _Plan(name, transfer.q[-1].copy(), descend.q, low)
            except _Abort:
                pass
        transfer = self._plan_segment(seg, q_start, lift.q[-1], settle=True)
        return transfer, self._reversed(lift, name, low)

    def _vertical_plans(self, low: Pose, z_up: float, prefer: np.ndarray | None) -> list[_Plan]:
        """Plans lifting the hand from ``low`` to ``z_up``, one per comfortable configuration at ``low``.

        Each lift is steered towards the nearest comfortable configuration at the top;
        if no configuration at ``low`` lifts cleanly, descents from the top ones are
        tried instead (the lift is then that path backwards).
        """
        up = low.with_z(z_up)
        lows = self._key_configurations(low, prefer)
        ups = self._key_configurations(up, prefer if not lows else lows[0])
        plans: list[_Plan] = []
        for q in lows:
            goal = min(ups, key=lambda v: float(np.sum((v - q) ** 2))) if ups else None
            for target in (None, goal):
                try:
                    plans.append(self._plan_vertical("lift", low, z_up, q, target))
                    break
                except _Abort:
                    continue
        if plans:
            return plans
        for q in ups:
            try:
                plans.append(self._reversed(self._plan_vertical("descent", up, low.z, q, None), "lift", up))
            except _Abort:
                continue
        return plans

    def _resampled(self, name: str, path: np.ndarray, end: Pose) -> _Plan:
        """A joint path (first row = where the arm is) re-timed with the cubic time scaling."""
        kin = self.kinematics
        ends = [kin.pose(path[0]), kin.pose(path[-1])]
        dz = abs(ends[1].z - ends[0].z)
        duration = max(0.2, 1.5 * dz / self.config.vertical_speed)
        n = max(1, int(math.ceil(duration / self._dt)))
        u = cubic_time_scaling(np.arange(1, n + 1) * self._dt, duration) * (len(path) - 1)
        idx = np.arange(len(path))
        rows = np.stack([np.interp(u, idx, path[:, j]) for j in range(kin.dof)], axis=1)
        return _Plan(name, path[0].copy(), rows, end)

    def _retrace(self, plan: _Plan, stop: int, name: str, end: Pose) -> _Plan:
        """From where the arm is back along the first ``stop + 1`` steps of ``plan`` to its start."""
        path = np.vstack([self._q_cmd[None, :], plan.q[stop::-1], plan.start[None, :]])
        return self._resampled(name, path, end)

    def _shortened(self, plan: _Plan, z_end: float) -> _Plan:
        """The part of the vertical ``plan`` above ``z_end``, re-timed to stop there."""
        zs = np.array([self.kinematics.fk(q)[0][2] for q in plan.q])
        last = int(np.argmax(zs <= z_end)) if np.any(zs <= z_end) else len(zs) - 1
        path = np.vstack([plan.start[None, :], plan.q[: last + 1]])
        return self._resampled(plan.name, path, plan.end.with_z(float(zs[last])))

    @staticmethod
    def _reversed(plan: _Plan, name: str, end: Pose) -> _Plan:
        """The same joint path backwards (for the vertical moves, symmetric in time)."""
        rows = np.vstack([plan.q[-2::-1], plan.start[None, :]])
        return _Plan(name, plan.q[-1].copy(), rows, end)

    # -- planning -----------------------------------------------------------------------------
    def _plan(self, name: str, pose_at: Callable[[float], Pose], duration: float, q_start: np.ndarray,
              q_end: np.ndarray | None, settle: bool = False, tolerance: float | None = None) -> _Plan:
        """Joint targets for every control step of ``pose_at`` over ``duration``.

        With ``q_end``, the null space is steered from ``q_start`` towards ``q_end``
        along the cubic time scaling; with ``settle`` the arm then keeps the final pose
        while its redundant joint turns exactly onto ``q_end``. Without ``q_end``, the
        null space only keeps the joints off their limits. The result is slowed down where a joint
        would exceed ``max_joint_speed``. Raises :class:`_Abort` if the IK cannot
        follow the path within ``tolerance`` (default ``plan_tolerance``; and a
        5 rad per metre of it, within 1 to 3 degrees, in orientation) or misses the end pose.
        """
        cfg = self.config
        kin = self.kinematics
        n = max(1, int(math.ceil(duration / self._dt)))
        stride = max(1, cfg.ik_stride)
        q = np.array(q_start, dtype=float)
        knots = sorted(set(range(stride, n, stride)) | {n})
        solved = [q]
        worst = 0.0
        worst_yaw = 0.0
        for k in knots:
            t = min(k * self._dt, duration)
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
                knots.append(knots[-1] + stride)
                solved.append(q)
            if float(np.max(np.abs(q - q_end))) > 1e-3:
                raise _Abort(f"IK did not reach the {name}: the arm cannot turn into the planned "
                             f"configuration at ({end.x:.3f}, {end.y:.3f}, {end.z:.3f})")
            solved[-1] = np.array(q_end, dtype=float)
        else:
            solved[-1] = kin.solve(position, rotation, q, iterations=6, damping=cfg.ik_damping * 0.1).q
        final = kin.solve(position, rotation, solved[-1], iterations=0)
        tol = cfg.plan_tolerance if tolerance is None else tolerance
        if (worst > tol or worst_yaw > max(math.radians(1.0), min(math.radians(3.0), 5.0 * tol))
                or final.position_error > cfg.plan_tolerance or final.rotation_error > math.radians(0.5)):
            raise _Abort(f"IK did not reach the {name} (up to {worst * 1000:.1f} mm, "
                         f"{math.degrees(worst_yaw):.1f} deg off the path ending at "
                         f"({end.x:.3f}, {end.y:.3f}, {end.z:.3f}))")
        # Joint targets for every control step, linear between the solved knots.
        steps = np.arange(1, knots[-1] + 1)
        table = np.array(solved)
        rows = np.stack([np.interp(steps, [0] + knots, table[:, j]) for j in range(kin.dof)], axis=1)
        return _Plan(name, np.array(q_start, dtype=float), self._slowed(np.asarray(q_start, dtype=float), rows),
                     end)

    def _slowed(self, q_start: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Stretch a joint path in time, keeping its profile, so no joint exceeds ``max_joint_speed``."""
        path = np.vstack([q_start[None, :], rows])
        speed = float(np.max(np.abs(np.diff(path, axis=0)))) / self._dt
        factor = speed / self.config.max_joint_speed
        if factor <= 1.0:
            return rows
        n = len(rows)
        m = int(math.ceil(n * factor))
        u = np.arange(1, m + 1) * (n / m)
        idx = np.arange(n + 1)
        return np.stack([np.interp(u, idx, path[:, j]) for j in range(path.shape[1])], axis=1)

    def _plan_segment(self, seg: Segment, q_start: np.ndarray, q_end: np.ndarray | None,
                      settle: bool = False) -> _Plan:
        label = {"to_pick": "pick approach", "to_place": "place approach", "to_rest": "rest pose"}.get(seg.name,
                                                                                                     seg.name)

        def pose_at(t: float) -> Pose:
            return seg.at(t).pose()
        return self._plan(label, pose_at, seg.duration, q_start, q_end, settle, self.config.transfer_tolerance)

    def _plan_vertical(self, name: str, start: Pose, z_end: float, q_start: np.ndarray,
                       q_end: np.ndarray | None = None, settle: bool = False) -> _Plan:
        dz = z_end - start.z
        duration = max(0.2, 1.5 * abs(dz) / self.config.vertical_speed)

        def pose_at(t: float) -> Pose:
            return start.with_z(start.z + dz * float(cubic_time_scaling(t, duration)))
        return self._plan(name, pose_at, duration, q_start, q_end, settle)

    # -- driving -------------------------------------------------------------------------------
    def _command_arm(self, targets: np.ndarray, velocities: np.ndarray) -> None:
        cfg = self.config
        p.setJointMotorControlArray(
            self.body, list(ARM_JOINTS), p.POSITION_CONTROL, targetPositions=[float(v) for v in targets],
            targetVelocities=[float(v) for v in velocities], forces=list(cfg.arm_max_forces),
            positionGains=[cfg.position_gain] * len(ARM_JOINTS),
            velocityGains=[cfg.velocity_gain] * len(ARM_JOINTS), physicsClientId=self.client)

    def _drive(self, q: np.ndarray) -> None:
        velocities = (q - self._q_cmd) / self._dt
        if float(np.max(np.abs(q - self._q_cmd))) > 1e-9:
            self._trail.append(np.array(q, dtype=float))
        self._q_cmd = np.array(q, dtype=float)
        self._command_arm(self._q_cmd, velocities)
        self.step()

    def _hold(self, duration: float) -> None:
        for _ in range(max(1, int(math.ceil(duration / self._dt)))):
            self._drive(self._q_cmd)

    def _run(self, plan: _Plan, guard: Callable[[], bool] | None = None) -> int | None:
        """Drive through ``plan``; return the step at which ``guard`` fired, or None.

        After the last step (or the guard), hold until the hand is within
        ``settle_tolerance`` of the commanded pose; farther than ``reach_tolerance``
        after ``settle_time`` aborts.
        """
        fired = None
        for k, q in enumerate(plan.q):
            self._drive(q)
            if guard is not None and guard():
                fired = k
                # Stop where the arm is, not where it was told to be: holding the
                # commanded joints would press on by the tracking lag.
                self._q_cmd = np.array(self.joint_positions())
                self._trail.append(self._q_cmd.copy())
                self._hold(self.config.touch_settle_time)
                break
        target = plan.end if fired is None else self.kinematics.pose(self._q_cmd)
        cfg = self.config
        err, yaw_err = self._errors(target)
        for _ in range(max(1, int(math.ceil(cfg.settle_time / self._dt)))):
            if err < cfg.settle_tolerance and yaw_err < cfg.yaw_tolerance / 2:
                break
            self._drive(self._q_cmd)
            err, yaw_err = self._errors(target)
        if err > cfg.reach_tolerance or yaw_err > cfg.yaw_tolerance:
            raise _Abort(f"IK did not reach the {plan.name}: the hand is {err * 1000:.1f} mm and "
                         f"{math.degrees(yaw_err):.1f} deg away")
        return fired

    def _errors(self, target: Pose) -> tuple[float, float]:
        h = self.hand_pose()
        return (math.dist((h.x, h.y, h.z), (target.x, target.y, target.z)),
                abs(angle_difference(h.yaw, target.yaw, math.pi)))

    def _return_to_rest(self) -> None:
        """Start from the measured joints; if they are not at rest (say, after the scene
        restored a saved state), drive there in joint space first."""
        self._q_cmd = np.array(self.joint_positions())
        self._joint_move(np.array(self.rest_joints))
        self._open_fingers()

    def _joint_move(self, goal: np.ndarray) -> None:
        """Drive to ``goal`` in joint space with a cubic profile (nothing if already there)."""
        start = self._q_cmd.copy()
        spread = float(np.max(np.abs(goal - start)))
        if spread < 1e-6:
            return
        n = max(1, int(math.ceil(max(0.1, 1.5 * spread / self.config.max_joint_speed) / self._dt)))
        for k in range(1, n + 1):
            self._drive(start + (goal - start) * float(cubic_time_scaling(k, n)))
        self._hold(0.1)

    def _retreat(self) -> None:
        """After a failure: open, back off upwards and return to rest (never raises).

        Prefers a planned vertical lift and the Cartesian way home; if those cannot be
        planned, retraces the joint path this command came along, backwards.
        """
        self._open_fingers()
        self._hold(self.config.release_time)
        here = self.kinematics.pose(self._q_cmd)
        rest = np.array(self.rest_joints)
        try:
            up = self._plan_vertical("retreat", here, here.z + self.config.hover_height, self._q_cmd)
            seg = pick_and_place_trajectory(self.rest_pose, up.end, up.end).to_rest
            home = self._plan_segment(seg, up.q[-1], rest, settle=True)
            self._run(up)
            self._run(home)
        except _Abort:
            trail = np.array(self._trail[::-1])
            for q in trail[1:]:
                self._drive(q)
        # Finish exactly at the rest configuration (a no-op unless something went wrong).
        self._joint_move(rest)

    # -- fingers --------------------------------------------------------------------------------
    def _open_fingers(self, width: float | None = None) -> None:
        """Open to a finger gap of ``width`` metres (fully if None or wider than the hand opens)."""
        cfg = self.config
        target = FINGER_TRAVEL if width is None else float(np.clip(width / 2, 0.005, FINGER_TRAVEL))
        for j in FINGER_JOINTS:
            p.setJointMotorControl2(self.body, j, p.POSITION_CONTROL, targetPosition=target,
                                    force=cfg.open_force, maxVelocity=cfg.finger_open_speed,
                                    physicsClientId=self.client)

    def _release(self) -> None:
        """Let go gently: ease the squeeze off, back the pads away slowly, then open fully.

        Snapping a squeezed grip open can flick the object sideways by millimetres.
        """
        cfg = self.config
        n = max(1, int(math.ceil(cfg.release_ease_time / self._dt)))
        for k in range(1, n + 1):
            force = cfg.grip_force + (cfg.release_force - cfg.grip_force) * k / n
            for j in FINGER_JOINTS:
                p.setJointMotorControl2(self.body, j, p.VELOCITY_CONTROL, targetVelocity=-cfg.finger_close_speed,
                                        force=force, physicsClientId=self.client)
            self._drive(self._q_cmd)
        clear = min(FINGER_TRAVEL, 0.5 * self.finger_opening() + cfg.release_clearance)
        for j in FINGER_JOINTS:
            p.setJointMotorControl2(self.body, j, p.POSITION_CONTROL, targetPosition=clear, force=cfg.open_force,
                                    maxVelocity=cfg.release_speed, physicsClientId=self.client)
        self._hold(max(0.05, cfg.release_clearance / cfg.release_speed))
        width = getattr(self, "_opening", None)
        self._open_fingers(width)
        # rise only once the pads are off the object, or it comes up with the hand
        wanted = min(2 * FINGER_TRAVEL if width is None else width, 2 * FINGER_TRAVEL) - 0.004
        for _ in range(int(math.ceil(cfg.release_time / self._dt))):
            if self.finger_opening() >= min(wanted, 2 * clear):
                break
            self._drive(self._q_cmd)

    def _squeeze(self) -> None:
        cfg = self.config
        for j in FINGER_JOINTS:
            p.setJointMotorControl2(self.body, j, p.VELOCITY_CONTROL, targetVelocity=-cfg.finger_close_speed,
                                    force=cfg.grip_force, physicsClientId=self.client)

    def _close_fingers(self) -> float:
        """Close until both finger motors push harder than the threshold; return that force.

        The motors keep squeezing with ``grip_force`` afterwards (the hold). Raises
        :class:`_Abort` with a "no grasp" reason if the fingers close on nothing.
        """
        cfg = self.config
        self._squeeze()
        n = int(math.ceil((FINGER_TRAVEL / cfg.finger_close_speed + 0.3) / self._dt))
        for _ in range(n):
            self._drive(self._q_cmd)
            if self.finger_opening() < cfg.min_grasp_opening:
                raise _Abort("no grasp: fingers closed without contact")
            if min(self.finger_forces()) >= cfg.grasp_force_threshold:
                self._hold(0.05)
                if self.finger_opening() < cfg.min_grasp_opening:
                    raise _Abort("no grasp: fingers closed without contact")
                if self._held_body() is None:
                    raise _Abort("no grasp: the fingers push but hold nothing between them")
                return float(min(self.finger_forces()))
        if self.finger_opening() < cfg.min_grasp_opening or self._held_body() is None:
            raise _Abort("no grasp: fingers closed without contact")
        raise _Abort("no grasp: the finger force stayed below the threshold")

    # -- touch ----------------------------------------------------------------------------------
    def _link_contacts(self, link: int) -> dict[int, float]:
        """Total normal force per other body touching ``link``."""
        out: dict[int, float] = {}
        for cp in p.getContactPoints(bodyA=self.body, linkIndexA=link, physicsClientId=self.client):
            if cp[2] != self.body:
                out[cp[2]] = out.get(cp[2], 0.0) + float(cp[9])
        return out

    def _fingers_touch(self) -> bool:
        return any(self._link_contacts(link) for link in FINGER_JOINTS + (HAND_LINK,))

    def _held_body(self) -> int | None:
        left, right = (self._link_contacts(link) for link in FINGER_JOINTS)
        common = [b for b in left if b in right and left[b] > 0.5 and right[b] > 0.5]
        return max(common, key=lambda b: left[b] + right[b]) if common else None

    def _still_holding(self, held: int | None) -> bool:
        if held is None or self.finger_opening() < self.config.min_grasp_opening:
            return False
        left, right = (self._link_contacts(link) for link in FINGER_JOINTS)
        return left.get(held, 0.0) > 0.5 and right.get(held, 0.0) > 0.5

    def _touches_other(self, held: int | None) -> bool:
        """Whether the held body rests on or bumps into anything but the hand."""
        if held is None:
            return self._fingers_touch()
        return any(cp[2] != self.body and cp[9] > 0.05
                   for cp in p.getContactPoints(bodyA=held, physicsClientId=self.client))

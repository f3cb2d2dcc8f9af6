"""Fixed facts and tunables of the simulated Franka Panda: joint and link indices, the
hand-down orientation, :class:`ArmConfig`, and :class:`Abort`, the failure that the
planning, driving and grasping code carries out of a command (see :mod:`sim.robot`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from vsl.errors import VslError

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
    """Rotation matrix of the hand pointing down with closing direction ``(cos yaw, sin yaw)``
    (read-only: the planner asks for the same yaw all along a vertical move, and gets it kept)."""
    yaw = float(yaw)
    return _hand_rotation(yaw, math.copysign(1.0, yaw))  # (-0.0 and 0.0 are kept apart)


@lru_cache(maxsize=4096)
def _hand_rotation(yaw: float, sign: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    out = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ _HAND_DOWN
    out.setflags(write=False)
    return out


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
    release_clearance: float = 0.008        # per finger, backed off slowly at the place; the hand opens
                                            # to the command's width once it has risen
    release_time: float = 0.25              # time given for the pads to come off before rising (and to
                                            # open the hand after a failure)
    release_attempts: int = 3               # a thing still pinched after letting go is squeezed square
                                            # between the pads and let go again, this often in all
    reseat_time: float = 0.2                # how long that squeeze lasts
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
    transfer_ik_stride: int = 4             # the same on the transfers mid-air, whose path tolerance is
                                            # 20 times looser: there the hand keeps within 0.3 mm of its
                                            # path (0.1 mm every 2 steps), in under half the time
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
        if self.release_attempts < 1:
            raise VslError(f"ArmConfig.release_attempts must be at least 1, got {self.release_attempts}")


class Abort(Exception):
    """Internal: carry a failure reason out of the execution sequence."""

    def __init__(self, reason: str, force: float = 0.0):
        super().__init__(reason)
        self.reason = reason
        self.force = force
        self.moved = True


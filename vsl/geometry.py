"""Small value objects for poses on and above the table.

Table frame: metres, origin at the centre of the workspace, ``z`` up from the table
surface, ``yaw`` in radians about the table normal (counter-clockwise seen from above).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


def wrap_angle(a: float) -> float:
    """Wrap an angle in radians to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def angle_difference(a: float, b: float, period: float = 2.0 * math.pi) -> float:
    """Smallest signed difference ``a - b`` modulo ``period`` (radians)."""
    d = (a - b + period / 2.0) % period - period / 2.0
    return d


@dataclass(frozen=True)
class Pose:
    """A pose on or above the table: position in metres, yaw in radians."""

    x: float
    y: float
    z: float = 0.0
    yaw: float = 0.0

    @property
    def yaw_deg(self) -> float:
        return math.degrees(self.yaw)

    def distance_xy(self, other: "Pose") -> float:
        return math.hypot(self.x - other.x, self.y - other.y)

    def with_z(self, z: float) -> "Pose":
        return Pose(self.x, self.y, z, self.yaw)

    def to_dict(self) -> dict:
        return {"x": self.x, "y": self.y, "z": self.z, "theta_deg": self.yaw_deg}

    @classmethod
    def from_dict(cls, d: dict) -> "Pose":
        return cls(float(d["x"]), float(d["y"]), float(d.get("z", 0.0)), math.radians(float(d.get("theta_deg", 0.0))))


@dataclass(frozen=True)
class PickPlace:
    """One grounded pick-and-place command for the arm.

    ``pick`` is the gripper pose at the grasp (x, y of the grasp centre, z of the
    fingertips' centre, yaw of the gripper); ``place`` is the gripper pose at release.
    The hand is kept perpendicular to the table throughout. ``opening`` (metres, optional)
    is how wide the fingers open around the object before the grasp and after the
    release, so that they do not come down on its neighbours; ``None`` opens them fully.
    ``reach_below`` (metres) is how much lower the object's top may be than ``pick`` says
    (without depth its height is known only so well): where the fingers close on nothing,
    the arm opens them, goes lower and closes again, at most that far down, and sets the
    object down as much lower at the place.
    """

    pick: Pose
    place: Pose
    opening: float | None = None
    reach_below: float = 0.0  # where the fingers close on nothing at ``pick``, grasp again as low as this below it

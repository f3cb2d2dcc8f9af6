"""The tutor's hand and arm: a visible body that the camera films, not the robot's arm.

Two visual-only bodies (nothing collides with them): the hand (a palm, four fingers and a
thumb, skin-coloured) and the forearm in a sleeve, a long bar from the wrist back through
the shoulder. The shoulder stands beyond the far edge of the table, opposite the robot, above
it and outside the camera's view, so that wherever the hand is the arm reaches it from
outside the image, as a person's does. Only the tutor's script (:mod:`sim.tutor`) moves them;
between motions they are parked far from the camera.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as p

SKIN = (0.87, 0.69, 0.59, 1.0)
SLEEVE = (0.18, 0.22, 0.45, 1.0)
SHOULDER = (0.05, 0.68, 0.36)  # beyond the far edge of the table (y = 0.55), 36 cm up
PARKED = (0.0, 3.0, -2.0)  # far below and behind everything the camera sees
FOREARM_LENGTH = 1.2  # from the wrist back through the shoulder
PALM_TO_WRIST = 0.05


@dataclass(frozen=True)
class HandPose:
    """Where the palm's centre is (table frame, metres) and, seen from above, which way the fingers point."""

    x: float
    y: float
    z: float
    heading: float


class TutorHand:
    """The hand and forearm bodies in PyBullet ``client``; :meth:`put` places them, :meth:`park` hides them."""

    def __init__(self, client: int, shoulder: tuple[float, float, float] = SHOULDER,
                 skin: tuple = SKIN, sleeve: tuple = SLEEVE):
        self.client, self.shoulder = client, np.asarray(shoulder, float)
        fingers = [(0.075, y) for y in (-0.027, -0.009, 0.009, 0.027)]
        thumb = p.getQuaternionFromEuler([0, 0, math.radians(40)])
        shapes = [p.GEOM_BOX] * 6
        half = [[0.045, 0.04, 0.012]] + [[0.035, 0.0075, 0.008]] * 4 + [[0.03, 0.009, 0.009]]
        where = [[0, 0, 0]] + [[x, y, -0.002] for x, y in fingers] + [[0.03, 0.05, -0.002]]
        turns = [[0, 0, 0, 1]] * 5 + [list(thumb)]
        vis = p.createVisualShapeArray(shapes, halfExtents=half, rgbaColors=[list(skin)] * 6,
                                       visualFramePositions=where, visualFrameOrientations=turns, physicsClientId=client)
        self.hand = p.createMultiBody(0, -1, vis, list(PARKED), physicsClientId=client)
        arm = p.createVisualShape(p.GEOM_BOX, halfExtents=[FOREARM_LENGTH / 2, 0.038, 0.032], rgbaColor=list(sleeve),
                                  visualFramePosition=[-FOREARM_LENGTH / 2, 0, 0], physicsClientId=client)
        self.forearm = p.createMultiBody(0, -1, arm, list(PARKED), physicsClientId=client)
        self.pose: HandPose | None = None

    def heading_to(self, x: float, y: float) -> float:
        """The way a hand at (x, y) points, coming from the shoulder."""
        return math.atan2(y - self.shoulder[1], x - self.shoulder[0])

    def outside(self, x: float, y: float) -> HandPose:
        """Where the hand is before it reaches for (x, y) and after it left: near the shoulder."""
        s = self.shoulder
        return HandPose(s[0] + 0.1 * (x - s[0]), s[1] + 0.1 * (y - s[1]) - 0.02, s[2] - 0.04, self.heading_to(x, y))

    def put(self, pose: HandPose) -> None:
        c, s = math.cos(pose.heading), math.sin(pose.heading)
        p.resetBasePositionAndOrientation(self.hand, [pose.x, pose.y, pose.z],
                                          p.getQuaternionFromEuler([0, 0, pose.heading]), physicsClientId=self.client)
        wrist = np.array([pose.x - PALM_TO_WRIST * c, pose.y - PALM_TO_WRIST * s, pose.z + 0.004])
        d = wrist - self.shoulder
        d /= np.linalg.norm(d)
        pitch = math.asin(float(np.clip(-d[2], -1.0, 1.0)))
        yaw = math.atan2(d[1], d[0])
        p.resetBasePositionAndOrientation(self.forearm, wrist.tolist(), p.getQuaternionFromEuler([0, pitch, yaw]),
                                          physicsClientId=self.client)
        self.pose = pose

    def park(self) -> None:
        for body in (self.hand, self.forearm):
            p.resetBasePositionAndOrientation(body, list(PARKED), [0, 0, 0, 1], physicsClientId=self.client)
        self.pose = None

"""Things at rest sleep while the arm works, and are woken when it is done.

A resting object's contacts cost most of a physics step (Hanoi's three bars at rest take
three quarters of one), though nothing moves. Before each of the arm's motions,
:meth:`Resting.update` puts to sleep (PyBullet leaves a sleeping body out of the physics
until something awake touches it) every object that is at rest, touches nothing that is
moving or held, and is out of the hand's way: not within ``radius`` of where the motion
starts or ends with the hand lower than ``reach`` above the object's top. So a transfer at
hover height lets everything sleep but what the hand holds, and a descent, a grasp or a lift
keeps awake what is around it. Every other object is kept awake, and may not fall asleep
during the motion. After the command :meth:`Resting.wake` wakes them all, so that outside the
arm's commands (the tutor's hand, settling, scoring) every body is simulated as always.

Bullet's own test for sleep is loose (under about 0.2 m/s for two seconds), so it is left
nothing to decide: what this module puts to sleep is still (``tol``), and what it keeps awake
cannot sleep. (A sleeper that the arm bumps into wakes, as any body does.)
"""

from __future__ import annotations

import math
from typing import Callable, Iterable

import pybullet as p

from vsl.geometry import Pose

_SLEEP = p.ACTIVATION_STATE_ENABLE_SLEEPING | p.ACTIVATION_STATE_SLEEP
_AWAKE = p.ACTIVATION_STATE_DISABLE_SLEEPING | p.ACTIVATION_STATE_WAKE_UP


class Resting:
    """Sleep and wake for the dynamic bodies ``bodies()`` of PyBullet client ``client``;
    ``robot`` is the arm's body (what it touches is held, so awake)."""

    def __init__(self, client: int, bodies: Callable[[], Iterable[int]], robot: int,
                 radius: float = 0.2, reach: float = 0.06, tol: float = 1e-3):
        self.client = client
        self.bodies = bodies
        self.robot = robot
        self.radius = radius
        self.reach = reach
        self.tol = tol
        self.sleeping: set[int] = set()

    def _moving(self, body: int) -> bool:
        v, w = p.getBaseVelocity(body, physicsClientId=self.client)
        return math.hypot(*v) > self.tol or math.hypot(*w) > 10 * self.tol

    def _in_the_way(self, body: int, ends: tuple[Pose, ...]) -> bool:
        x, y, _ = p.getBasePositionAndOrientation(body, physicsClientId=self.client)[0]
        top = p.getAABB(body, physicsClientId=self.client)[1][2]
        return any(math.hypot(x - e.x, y - e.y) < self.radius and e.z < top + self.reach for e in ends)

    def awake_set(self, start: Pose, end: Pose) -> set[int]:
        """The bodies to keep awake for a motion of the hand from ``start`` to ``end``: the
        moving, those in the hand's way, those the arm touches, and whatever touches any of these."""
        bodies = set(self.bodies())
        awake = {body for body in bodies if self._moving(body) or self._in_the_way(body, (start, end))}
        touching = {(c[1], c[2]) for c in p.getContactPoints(physicsClientId=self.client)}
        awake |= {b for a, b in touching if a == self.robot and b in bodies}
        awake |= {a for a, b in touching if b == self.robot and a in bodies}
        grown = True
        while grown:
            more = {b for a, b in touching if a in awake and b in bodies} | \
                   {a for a, b in touching if b in awake and a in bodies}
            grown = not more <= awake
            awake |= more
        return awake

    def update(self, start: Pose, end: Pose) -> None:
        """Before a motion of the hand from ``start`` to ``end``: sleep what rests out of its way,
        wake the rest."""
        awake = self.awake_set(start, end)
        for body in set(self.bodies()):
            if body in awake:
                if body in self.sleeping:
                    p.changeDynamics(body, -1, activationState=_AWAKE, physicsClientId=self.client)
                    self.sleeping.discard(body)
            else:
                p.changeDynamics(body, -1, activationState=_SLEEP, physicsClientId=self.client)
                self.sleeping.add(body)

    def wake(self) -> None:
        """Wake every sleeper, and let none fall asleep again."""
        for body in self.sleeping:
            p.changeDynamics(body, -1, activationState=_AWAKE, physicsClientId=self.client)
        self.sleeping.clear()

"""The Panda hand: the finger coupling and pads, opening, the force-threshold grasp (close
until both fingers push harder than a threshold, section 4.4.4), the gentle release, and
touch sensing from contact points (what the fingers touch, which body they hold). While the
fingers move, the arm holds its commanded joints through an :class:`sim.drive.ArmDrive`.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as p

from sim.arm import FINGER_JOINTS, FINGER_TRAVEL, HAND_LINK, Abort, ArmConfig
from sim.drive import ArmDrive


class Gripper:
    """The fingers of the arm ``body`` in PyBullet client ``client``, with the tunables ``config``.

    Creating it couples the two fingers and sets up the finger pads.
    """

    def __init__(self, client: int, body: int, config: ArmConfig):
        self.client = client
        self.body = body
        self.config = config
        # The real hand couples its fingers mechanically; a gear constraint does the same
        # here, so the fingers move symmetrically and centre what they grasp.
        gear = p.createConstraint(self.body, FINGER_JOINTS[0], self.body, FINGER_JOINTS[1],
                                  jointType=p.JOINT_GEAR, jointAxis=[1, 0, 0],
                                  parentFramePosition=[0, 0, 0], childFramePosition=[0, 0, 0],
                                  physicsClientId=self.client)
        p.changeConstraint(gear, gearRatio=-1, erp=0.1, maxForce=config.finger_coupling_force,
                           physicsClientId=self.client)
        for link in FINGER_JOINTS:
            p.changeDynamics(self.body, link, lateralFriction=config.finger_friction,
                             spinningFriction=config.finger_spinning_friction,
                             frictionAnchor=config.finger_friction_anchor, physicsClientId=self.client)

    # -- state ------------------------------------------------------------------------
    def opening(self) -> float:
        """Gap between the finger pads in metres (0.08 fully open)."""
        states = p.getJointStates(self.body, list(FINGER_JOINTS), physicsClientId=self.client)
        return float(states[0][0] + states[1][0])

    def forces(self) -> tuple[float, float]:
        """Magnitude of the force each finger motor applied during the last step (N)."""
        states = p.getJointStates(self.body, list(FINGER_JOINTS), physicsClientId=self.client)
        return abs(float(states[0][3])), abs(float(states[1][3]))

    # -- fingers --------------------------------------------------------------------------------
    def open(self, width: float | None = None) -> None:
        """Open to a finger gap of ``width`` metres (fully if None or wider than the hand opens)."""
        cfg = self.config
        target = FINGER_TRAVEL if width is None else float(np.clip(width / 2, 0.005, FINGER_TRAVEL))
        for j in FINGER_JOINTS:
            p.setJointMotorControl2(self.body, j, p.POSITION_CONTROL, targetPosition=target,
                                    force=cfg.open_force, maxVelocity=cfg.finger_open_speed,
                                    physicsClientId=self.client)

    def release(self, arm: ArmDrive, width: float | None = None) -> int:
        """Let go (:meth:`let_go`); a thing still pinched between both pads after that is
        squeezed again, which turns a box square to the pads, and let go again, up to
        :attr:`ArmConfig.release_attempts` times in all. Returns how many times it let go.

        A tall box held near its top can turn a few degrees about the vertical while the
        pads back off and wedge across them, corner to corner: the pads stall and the box
        rises with the hand (a 50 mm block carried off its plate and dropped on the way).
        """
        cfg = self.config  # (ArmConfig keeps release_attempts at 1 or more)
        attempt = 1
        self.let_go(arm, width)
        while attempt < cfg.release_attempts and self.held_body() is not None:
            self.squeeze()
            arm.hold(cfg.reseat_time)
            self.let_go(arm, width)
            attempt += 1
        return attempt

    def let_go(self, arm: ArmDrive, width: float | None = None) -> None:
        """Let go gently: ease the squeeze off and back the pads away slowly, only so far that
        they are off the object.

        Snapping a squeezed grip open can flick the object sideways by millimetres, and
        opening wide at the place pushes what stands beside the object (a roof put 27 mm
        from its house had the house pushed 3-5 mm by a finger); the hand opens wider once
        it has risen. The pads never open past ``width`` (a finger gap, as :meth:`open`), the
        opening the grasp was planned for. ``arm`` holds its joints meanwhile.
        """
        cfg = self.config
        n = max(1, int(math.ceil(cfg.release_ease_time / arm.dt)))
        for k in range(1, n + 1):
            force = cfg.grip_force + (cfg.release_force - cfg.grip_force) * k / n
            for j in FINGER_JOINTS:
                p.setJointMotorControl2(self.body, j, p.VELOCITY_CONTROL, targetVelocity=-cfg.finger_close_speed,
                                        force=force, physicsClientId=self.client)
            arm.drive(arm.q_cmd)
        # (the pads closed from ``width`` onto the object: backing them off to it never squeezes)
        widest = FINGER_TRAVEL if width is None else float(np.clip(width / 2, 0.005, FINGER_TRAVEL))
        clear = min(widest, 0.5 * self.opening() + cfg.release_clearance)
        for j in FINGER_JOINTS:
            p.setJointMotorControl2(self.body, j, p.POSITION_CONTROL, targetPosition=clear, force=cfg.open_force,
                                    maxVelocity=cfg.release_speed, physicsClientId=self.client)
        arm.hold(max(0.05, cfg.release_clearance / cfg.release_speed))
        # rise only once the pads are off the object, or it comes up with the hand
        for _ in range(int(math.ceil(cfg.release_time / arm.dt))):
            if self.opening() >= 2 * clear - 0.004:
                break
            arm.drive(arm.q_cmd)

    def squeeze(self) -> None:
        cfg = self.config
        for j in FINGER_JOINTS:
            p.setJointMotorControl2(self.body, j, p.VELOCITY_CONTROL, targetVelocity=-cfg.finger_close_speed,
                                    force=cfg.grip_force, physicsClientId=self.client)

    def close(self, arm: ArmDrive) -> float:
        """Close until both finger motors push harder than the threshold; return that force.

        The motors keep squeezing with ``grip_force`` afterwards (the hold). Raises
        :class:`Abort` with a "no grasp" reason if the fingers close on nothing. ``arm``
        holds its joints meanwhile.
        """
        cfg = self.config
        self.squeeze()
        n = int(math.ceil((FINGER_TRAVEL / cfg.finger_close_speed + 0.3) / arm.dt))
        for _ in range(n):
            arm.drive(arm.q_cmd)
            if self.opening() < cfg.min_grasp_opening:
                raise Abort("no grasp: fingers closed without contact")
            if min(self.forces()) >= cfg.grasp_force_threshold:
                arm.hold(0.05)
                if self.opening() < cfg.min_grasp_opening:
                    raise Abort("no grasp: fingers closed without contact")
                if self.held_body() is None:
                    raise Abort("no grasp: the fingers push but hold nothing between them")
                return float(min(self.forces()))
        if self.opening() < cfg.min_grasp_opening or self.held_body() is None:
            raise Abort("no grasp: fingers closed without contact")
        raise Abort("no grasp: the finger force stayed below the threshold")

    # -- touch ----------------------------------------------------------------------------------
    def link_contacts(self, link: int) -> dict[int, float]:
        """Total normal force per other body touching ``link``."""
        out: dict[int, float] = {}
        for cp in p.getContactPoints(bodyA=self.body, linkIndexA=link, physicsClientId=self.client):
            if cp[2] != self.body:
                out[cp[2]] = out.get(cp[2], 0.0) + float(cp[9])
        return out

    def fingers_touch(self) -> bool:
        return any(self.link_contacts(link) for link in FINGER_JOINTS + (HAND_LINK,))

    def held_body(self) -> int | None:
        left, right = (self.link_contacts(link) for link in FINGER_JOINTS)
        common = [b for b in left if b in right and left[b] > 0.5 and right[b] > 0.5]
        return max(common, key=lambda b: left[b] + right[b]) if common else None

    def still_holding(self, held: int | None) -> bool:
        if held is None or self.opening() < self.config.min_grasp_opening:
            return False
        left, right = (self.link_contacts(link) for link in FINGER_JOINTS)
        return left.get(held, 0.0) > 0.5 and right.get(held, 0.0) > 0.5

    def touches_other(self, held: int | None) -> bool:
        """Whether the held body rests on or bumps into anything but the hand."""
        if held is None:
            return self.fingers_touch()
        return any(cp[2] != self.body and cp[9] > 0.05
                   for cp in p.getContactPoints(bodyA=held, physicsClientId=self.client))

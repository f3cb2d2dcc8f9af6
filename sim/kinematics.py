"""Kinematics of the Franka Panda's arm, read from its URDF: forward kinematics and a
damped least-squares inverse kinematics, batched over many seeds, in pure numpy.

The simulated arm (:mod:`sim.robot`) drives the joints; this module only computes.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from vsl.errors import VslError
from vsl.geometry import Pose

_EYE4 = np.eye(4)
_EYE4.setflags(write=False)
_EYE6 = np.eye(6)


def _rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _transform(rotation: np.ndarray, translation) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = rotation
    t[:3, 3] = translation
    return t


@dataclass(frozen=True)
class IkSolution:
    """Joint angles and how far their grasp point is from the target (m, rad)."""

    q: np.ndarray
    position_error: float
    rotation_error: float


class PandaKinematics:
    """Forward and inverse kinematics of the arm's chain, read from the URDF.

    Every revolute joint of the Panda turns about its local z axis; the chain runs
    from ``panda_link0`` through the seven arm joints to ``panda_grasptarget``.
    """

    def __init__(self, urdf: str, base: Pose, base_link: str = "panda_link0",
                 tip_link: str = "panda_grasptarget"):
        root = ET.parse(urdf).getroot()
        by_child = {j.find("child").get("link"): j for j in root.findall("joint")}
        chain = []
        link = tip_link
        while link != base_link:
            if link not in by_child:
                raise VslError(f"{urdf}: no joint chain from {base_link!r} to {tip_link!r}")
            joint = by_child[link]
            chain.append(joint)
            link = joint.find("parent").get("link")
        chain.reverse()
        pending = _transform(_rpy_matrix(0.0, 0.0, base.yaw), [base.x, base.y, base.z])
        origins, lower, upper = [], [], []
        for joint in chain:
            o = joint.find("origin")
            xyz = [float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()]
            rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
            local = _transform(_rpy_matrix(*rpy), xyz)
            if joint.get("type") == "fixed":
                pending = pending @ local
                continue
            axis = [float(v) for v in joint.find("axis").get("xyz").split()]
            if joint.get("type") != "revolute" or not np.allclose(axis, [0.0, 0.0, 1.0]):
                raise VslError(f"{urdf}: joint {joint.get('name')!r} is not a revolute joint about z")
            limit = joint.find("limit")
            origins.append(pending @ local)
            pending = np.eye(4)
            lower.append(float(limit.get("lower")))
            upper.append(float(limit.get("upper")))
        self._origins = origins
        self._tip = pending
        self.lower = np.array(lower)
        self.upper = np.array(upper)
        self.dof = len(origins)
        self._last_chain: tuple[bytes, tuple[np.ndarray, np.ndarray, np.ndarray]] | None = None
        self._last_chain_many: tuple[bytes, tuple[np.ndarray, np.ndarray, np.ndarray]] | None = None
        self._limits: dict[float, tuple[np.ndarray, ...]] = {}

    def _chain(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tip transform, joint axes and joint origins at ``q``; the last ones are kept, as
        the IK asks again for the joints it has just solved (the result is read, never written)."""
        key = q.tobytes()
        if self._last_chain is not None and self._last_chain[0] == key:
            return self._last_chain[1]
        t = _EYE4
        frames = np.empty((self.dof, 3, 2))  # each joint's axis and origin
        turns = np.array([[(c := math.cos(v)), -(s := math.sin(v)), s, c] for v in q.tolist()])
        for i, origin in enumerate(self._origins):
            t = t @ origin
            frames[i] = t[:3, 2:]
            # the joint's turn about its z axis: x, y <- c x + s y, -s x + c y
            t[:3, :2] = t[:3, :1] * turns[i, :2] + t[:3, 1:2] * turns[i, 2:]
        out = (t @ self._tip, frames[:, :, 0], frames[:, :, 1])
        self._last_chain = (key, out)
        return out

    def fk(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Position (3,) and rotation matrix (3, 3) of the grasp point at joints ``q``."""
        t, _, _ = self._chain(np.asarray(q, dtype=float))
        return t[:3, 3].copy(), t[:3, :3].copy()

    def pose(self, q) -> Pose:
        """Grasp-point pose at ``q``; yaw is the closing direction (hand y axis)."""
        pos, rot = self.fk(q)
        return Pose(float(pos[0]), float(pos[1]), float(pos[2]), math.atan2(rot[1, 1], rot[0, 1]))

    @staticmethod
    def _rotation_error(current: np.ndarray, target: np.ndarray) -> np.ndarray:
        """Half the sum of ``current[:, i] x target[:, i]``: the small rotation taking current to target."""
        m = target @ current.T
        return 0.5 * np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])

    def solve_many(self, position: np.ndarray, rotation: np.ndarray, seeds: np.ndarray, iterations: int = 30,
                   damping: float = 0.03, margin: float = 0.05) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Damped least squares from many seeds at once, shape (S, dof).

        Returns the solutions and their position and rotation errors, each (S,).
        The damping is lowered over the iterations for a precise finish.
        """
        q = np.array(seeds, dtype=float)
        lo, hi = self.lower + margin, self.upper - margin
        for it in range(iterations):
            lam = damping if it < iterations - 6 else damping * 0.1
            t, axes, points = self._chain_many(q)
            tip = t[:, :3, 3]
            e = np.empty((len(q), 6))
            e[:, :3] = position - tip
            e[:, 3:] = self._rotation_error_many(t[:, :3, :3], rotation)
            arm = tip[:, None, :] - points
            jac = np.empty((len(q), 6, self.dof))
            jac[:, :3] = np.cross(axes, arm).transpose(0, 2, 1)
            jac[:, 3:] = axes.transpose(0, 2, 1)
            a = jac @ jac.transpose(0, 2, 1) + (lam * lam) * np.eye(6)
            dq = (jac.transpose(0, 2, 1) @ np.linalg.solve(a, e[:, :, None]))[:, :, 0]
            q = np.clip(q + dq, lo, hi)
        t, _, _ = self._chain_many(q)
        pos_err = np.linalg.norm(position - t[:, :3, 3], axis=1)
        rot_err = np.linalg.norm(self._rotation_error_many(t[:, :3, :3], rotation), axis=1)
        return q, pos_err, rot_err

    def _chain_many(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`_chain` for each row of ``q`` (N, dof), bit for bit; the last ones kept likewise."""
        key = q.tobytes()
        if self._last_chain_many is not None and self._last_chain_many[0] == key:
            return self._last_chain_many[1]
        n = len(q)
        t = np.broadcast_to(_EYE4, (n, 4, 4))
        frames = np.empty((n, self.dof, 3, 2))
        c, s = np.cos(q), np.sin(q)
        cos_sin, sin_cos = np.stack([c, -s], axis=-1)[:, :, None, :], np.stack([s, c], axis=-1)[:, :, None, :]
        for i, origin in enumerate(self._origins):
            t = t @ origin
            frames[:, i] = t[:, :3, 2:]
            t[:, :3, :2] = t[:, :3, :1] * cos_sin[:, i] + t[:, :3, 1:2] * sin_cos[:, i]
        out = (t @ self._tip, frames[..., 0], frames[..., 1])
        self._last_chain_many = (key, out)
        return out

    @staticmethod
    def _rotation_error_many(current: np.ndarray, target: np.ndarray) -> np.ndarray:
        m = target @ current.transpose(0, 2, 1)
        return 0.5 * np.stack([m[:, 2, 1] - m[:, 1, 2], m[:, 0, 2] - m[:, 2, 0], m[:, 1, 0] - m[:, 0, 1]], axis=1)

    def solve(self, position: np.ndarray, rotation: np.ndarray, q0, iterations: int = 2,
              damping: float = 0.01, posture: np.ndarray | None = None, posture_gain: float = 0.5,
              margin: float = 0.05, max_posture_step: float = 0.02) -> IkSolution:
        """Damped least squares from ``q0``; ``posture`` steers the null space.

        The posture pull is projected into the null space of the task Jacobian, so it
        does not bias the grasp point, and limited to ``max_posture_step`` rad per
        iteration; joints are kept ``margin`` inside their limits and pushed away from
        them when closer than 0.3 rad.
        """
        q = np.array(q0, dtype=float)
        lo, hi, lo_push, hi_push = self._margins(margin)
        damp = damping * damping * _EYE6
        e = np.empty(6)
        jac = np.empty((6, self.dof))
        for _ in range(iterations):
            t, axes, points = self._chain(q)
            tip = t[:3, 3]
            e[:3] = position - tip
            e[3:] = self._rotation_error(t[:3, :3], rotation)
            arm = tip - points
            jac[0] = axes[:, 1] * arm[:, 2] - axes[:, 2] * arm[:, 1]
            jac[1] = axes[:, 2] * arm[:, 0] - axes[:, 0] * arm[:, 2]
            jac[2] = axes[:, 0] * arm[:, 1] - axes[:, 1] * arm[:, 0]
            jac[3:] = axes.T
            pinv = jac.T @ np.linalg.inv(jac @ jac.T + damp)
            dq = pinv @ e
            if posture is not None:
                pull = posture - q
                pull += np.where(q < lo_push, lo_push - q, 0.0) + np.where(q > hi_push, hi_push - q, 0.0)
                if pull.any():  # (no pull: no step, and no need to project it)
                    # Exact projector onto the null space of the task Jacobian (from its SVD), so
                    # the posture pull cannot leak into the grasp point's motion.
                    _, sv, vt = np.linalg.svd(jac)
                    rows = vt[: int(np.sum(sv > 1e-6 * sv[0]))]
                    step = posture_gain * (pull - rows.T @ (rows @ pull))
                    size = float(np.max(np.abs(step)))
                    if size > max_posture_step:
                        step *= max_posture_step / size
                    dq += step
            q = np.minimum(np.maximum(q + dq, lo), hi)
        t, _, _ = self._chain(q)
        d = position - t[:3, 3]
        r = self._rotation_error(t[:3, :3], rotation)
        # the norms as numpy computes a vector's: sqrt(x . x)
        return IkSolution(q, math.sqrt(d.dot(d)), math.sqrt(r.dot(r)))

    def _margins(self, margin: float) -> tuple[np.ndarray, ...]:
        """The joint limits ``margin`` inside, and where the push away from them starts (0.3 rad further in)."""
        found = self._limits.get(margin)
        if found is None:
            lo, hi = self.lower + margin, self.upper - margin
            found = self._limits[margin] = (lo, hi, lo + 0.3, hi - 0.3)
        return found

    def solve_batch(self, positions: np.ndarray, rotations: np.ndarray, q0: np.ndarray, iterations: int = 2,
                    damping: float = 0.01, postures: np.ndarray | None = None, posture_gain: float = 0.5,
                    margin: float = 0.05, max_posture_step: float = 0.02) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`solve` for many targets at once: positions (N, 3), rotations (N, 3, 3), start
        joints (N, dof) and postures (N, dof) or None. Row ``i`` of the result is bit for bit what
        :meth:`solve` gives for row ``i`` alone (the same floating-point operations, batched).
        Returns the joints (N, dof) and the position and rotation errors (N,)."""
        q = np.array(q0, dtype=float)
        n = len(q)
        lo, hi = self.lower + margin, self.upper - margin
        damp = damping * damping * np.eye(6)
        for _ in range(iterations):
            t, axes, points = self._chain_many(q)
            tip = t[:, :3, 3]
            e = np.empty((n, 6))
            e[:, :3] = positions - tip
            e[:, 3:] = self._rotation_error_many(t[:, :3, :3], rotations)
            arm = tip[:, None, :] - points
            jac = np.empty((n, 6, self.dof))
            jac[:, 0] = axes[:, :, 1] * arm[:, :, 2] - axes[:, :, 2] * arm[:, :, 1]
            jac[:, 1] = axes[:, :, 2] * arm[:, :, 0] - axes[:, :, 0] * arm[:, :, 2]
            jac[:, 2] = axes[:, :, 0] * arm[:, :, 1] - axes[:, :, 1] * arm[:, :, 0]
            jac[:, 3:] = axes.transpose(0, 2, 1)
            jt = jac.transpose(0, 2, 1)
            dq = (jt @ np.linalg.inv(jac @ jt + damp) @ e[:, :, None])[:, :, 0]
            if postures is not None:
                dq += self._posture_steps(jac, postures - q, q, lo, hi, posture_gain, max_posture_step)
            q = np.clip(q + dq, lo, hi)
        t, _, _ = self._chain_many(q)
        d = positions - t[:, :3, 3]
        r = self._rotation_error_many(t[:, :3, :3], rotations)
        # sqrt(x . x) row by row, as numpy's norm of one vector computes it
        return q, np.sqrt((d[:, None, :] @ d[:, :, None])[:, 0, 0]), np.sqrt((r[:, None, :] @ r[:, :, None])[:, 0, 0])

    @staticmethod
    def _posture_steps(jac: np.ndarray, pull: np.ndarray, q: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                       gain: float, max_step: float) -> np.ndarray:
        """:meth:`solve`'s null-space posture step, for a batch of Jacobians (N, 6, dof)."""
        pull = pull + np.where(q < lo + 0.3, lo + 0.3 - q, 0.0) + np.where(q > hi - 0.3, hi - 0.3 - q, 0.0)
        step = np.zeros_like(pull)
        pulled = np.flatnonzero(pull.any(axis=1))  # (no pull: no step, and no need to project it)
        if not len(pulled):
            return step
        _, sv, vt = np.linalg.svd(jac[pulled])
        ranks = np.sum(sv > 1e-6 * sv[:, :1], axis=1)
        for rank in np.unique(ranks):
            which = pulled[ranks == rank]
            rows = vt[ranks == rank, :rank]
            part = pull[which]
            step[which] = gain * (part - (rows.transpose(0, 2, 1) @ (rows @ part[:, :, None]))[:, :, 0])
        size = np.max(np.abs(step), axis=1)
        big = size > max_step
        step[big] *= (max_step / size[big])[:, None]
        return step

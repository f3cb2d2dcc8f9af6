"""The camera above the table: a pinhole RGB-D sensor, tilted from the table normal.

PyBullet's projection takes a vertical field of view; the intrinsics follow from it:
``fy = fx = (H / 2) / tan(fov / 2)`` and the principal point at the image centre in
OpenCV's pixel-centre convention, ``cx = W / 2 - 0.5``, ``cy = H / 2 - 0.5``. Depth is
returned as metric distance along the optical axis, the usual RGB-D convention.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pybullet as p

from vsl.records import Intrinsics, Snapshot


@dataclass(frozen=True)
class CameraSpec:
    """Where the camera is and how it sees.

    The eye lies at ``distance`` from ``target`` on a ray tilted ``tilt_deg`` from the
    table normal towards the azimuth ``azimuth_deg`` (0 = towards +x). Image "up" is
    the table's +y direction as far as the tilt allows.
    """

    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    distance: float = 0.95
    tilt_deg: float = 15.0
    azimuth_deg: float = 0.0
    roll_deg: float = 0.0
    fov_deg: float = 38.0
    width: int = 1280
    height: int = 960
    near: float = 0.1
    far: float = 2.5
    light_direction: tuple[float, float, float] = (0.3, 0.2, 1.0)
    light_color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    ambient: float = 0.75
    diffuse: float = 0.35
    specular: float = 0.0

    @property
    def eye(self) -> np.ndarray:
        t, a = math.radians(self.tilt_deg), math.radians(self.azimuth_deg)
        d = np.array([math.sin(t) * math.cos(a), math.sin(t) * math.sin(a), math.cos(t)])
        return np.asarray(self.target, float) + self.distance * d

    @property
    def up(self) -> np.ndarray:
        fwd = np.asarray(self.target, float) - self.eye
        fwd /= np.linalg.norm(fwd)
        up = np.array([0.0, 1.0, 0.0])
        up = up - fwd * float(up @ fwd)
        up /= np.linalg.norm(up)
        if self.roll_deg:
            r = math.radians(self.roll_deg)
            side = np.cross(fwd, up)
            up = math.cos(r) * up + math.sin(r) * side
        return up

    def intrinsics(self) -> Intrinsics:
        f = (self.height / 2.0) / math.tan(math.radians(self.fov_deg) / 2.0)
        return Intrinsics(f, f, self.width / 2.0 - 0.5, self.height / 2.0 - 0.5, self.width, self.height)

    def with_resolution(self, width: int, height: int) -> "CameraSpec":
        return replace(self, width=width, height=height)

    def moved(self, dx: float = 0.0, dy: float = 0.0, dtilt_deg: float = 0.0, dazimuth_deg: float = 0.0,
              droll_deg: float = 0.0) -> "CameraSpec":
        """The camera moved: the target shifted by (dx, dy), tilt, azimuth and roll changed."""
        tx, ty, tz = self.target
        return replace(self, target=(tx + dx, ty + dy, tz), tilt_deg=self.tilt_deg + dtilt_deg,
                       azimuth_deg=self.azimuth_deg + dazimuth_deg, roll_deg=self.roll_deg + droll_deg)


def render(spec: CameraSpec, client: int) -> Snapshot:
    """Render RGB and metric depth from ``spec`` in the PyBullet ``client``."""
    return snapshot(spec, *camera_image(spec, client))


def camera_image(spec: CameraSpec, client: int) -> tuple[np.ndarray, np.ndarray]:
    """The renderer's colour image (H, W, 3) uint8 and its depth buffer (H, W) in [0, 1]."""
    rgba, z = camera_buffers(spec, client)
    return rgba[:, :, :3].copy(), z


def camera_buffers(spec: CameraSpec, client: int, segmentation: bool = False):
    """The renderer's own buffers: colour with alpha (H, W, 4) uint8 and depth (H, W) in [0, 1],
    and with ``segmentation`` the body seen at each pixel (H, W), -1 for none."""
    view = p.computeViewMatrix(spec.eye.tolist(), list(spec.target), spec.up.tolist(), physicsClientId=client)
    proj = p.computeProjectionMatrixFOV(spec.fov_deg, spec.width / spec.height, spec.near, spec.far,
                                        physicsClientId=client)
    _, _, rgba, zbuf, seg = p.getCameraImage(
        spec.width, spec.height, view, proj, renderer=p.ER_TINY_RENDERER, shadow=0,
        lightDirection=list(spec.light_direction), lightColor=list(spec.light_color),
        lightAmbientCoeff=spec.ambient, lightDiffuseCoeff=spec.diffuse, lightSpecularCoeff=spec.specular,
        flags=0 if segmentation else p.ER_NO_SEGMENTATION_MASK, physicsClientId=client)
    out = (np.asarray(rgba, np.uint8).reshape(spec.height, spec.width, 4),
           np.asarray(zbuf, np.float32).reshape(spec.height, spec.width))
    return out + (np.asarray(seg, np.int32).reshape(spec.height, spec.width),) if segmentation else out


def snapshot(spec: CameraSpec, rgb: np.ndarray, z: np.ndarray) -> Snapshot:
    """The frame of a colour image and depth buffer from ``spec``: depth in metres along the
    optical axis (0 where nothing was hit)."""
    return Snapshot(rgb=rgb, depth=metric_depth(spec, z), intrinsics=spec.intrinsics())


def metric_depth(spec: CameraSpec, z: np.ndarray) -> np.ndarray:
    """Depth buffer values (any shape) as metres along the optical axis, 0 where nothing was hit."""
    n, f = spec.near, spec.far
    depth = (f * n / (f - (f - n) * z)).astype(np.float32)
    depth[z >= 1.0] = 0.0
    return depth


def project(spec: CameraSpec, points: np.ndarray) -> np.ndarray:
    """Ground-truth pixel coordinates (u, v) of table-frame 3-D ``points`` (N, 3), for scoring and tests."""
    eye = spec.eye
    fwd = np.asarray(spec.target, float) - eye
    fwd /= np.linalg.norm(fwd)
    up = spec.up
    right = np.cross(fwd, up)
    right /= np.linalg.norm(right)
    down = np.cross(fwd, right)
    rel = np.asarray(points, float) - eye
    xc, yc, zc = rel @ right, rel @ down, rel @ fwd
    k = spec.intrinsics()
    return np.stack([k.fx * xc / zc + k.cx, k.fy * yc / zc + k.cy], axis=1)

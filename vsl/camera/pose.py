"""The camera above the table: its pose from a calibration, heights from depth, parallax.

The symbols are those of :mod:`vsl.camera.calibration`: ``H`` maps image -> table,
``G = H^-1``, ``K`` are the intrinsics and ``X_cam = R X_table + t``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from vsl.errors import CalibrationError
from vsl.records import Intrinsics

if TYPE_CHECKING:
    from vsl.camera.calibration import Calibration


@dataclass(frozen=True, eq=False)
class CameraPose:
    """Camera pose: ``X_cam = rotation @ X_table + translation`` (table -> camera)."""

    rotation: np.ndarray
    translation: np.ndarray

    def __post_init__(self) -> None:
        rotation = np.array(self.rotation, dtype=float)
        translation = np.array(self.translation, dtype=float).reshape(-1)
        if rotation.shape != (3, 3) or translation.shape != (3,):
            raise ValueError(f"a camera pose needs a 3x3 rotation and a 3-vector translation, "
                             f"got {rotation.shape} and {translation.shape}")
        for name, arr in (("rotation", rotation), ("translation", translation)):
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)

    @property
    def centre(self) -> np.ndarray:
        """Camera centre in the table frame, ``-R^T t`` (metres)."""
        return -self.rotation.T @ self.translation

    @property
    def nadir(self) -> np.ndarray:
        """The table point straight below the camera centre, (x, y)."""
        return self.centre[:2].copy()

    @property
    def height(self) -> float:
        """Height of the camera centre above the table (metres)."""
        return float(self.centre[2])


def pose_from_homography(inverse: np.ndarray, intrinsics: Intrinsics, table_points: np.ndarray) -> CameraPose:
    """The camera pose from ``G = H^-1 = K [r1 r2 t]`` up to scale (Zhang's method).

    With ``a_i = K^-1 g_i`` for the columns ``g_i`` of ``G``: ``lambda = 1/|a_1|``
    (here the mean of ``|a_1|`` and ``|a_2|``, equal without noise),
    ``r1 = lambda a_1``, ``r2 = lambda a_2``, ``t = lambda a_3``, ``r3 = r1 x r2``;
    ``R`` is made orthonormal by SVD. The sign of ``lambda`` puts the table in
    front of the camera: the centroid of ``table_points`` (N, 2), the calibration's
    points on the table, gets a positive depth. ``inverse`` is ``G``.
    """
    k_inv = np.linalg.inv(intrinsics.matrix())
    a = k_inv @ inverse
    scale = 2.0 / (np.linalg.norm(a[:, 0]) + np.linalg.norm(a[:, 1]))
    centroid = np.append(table_points.mean(axis=0), 1.0)
    if (a @ centroid)[2] < 0:  # depth of the table points must be positive
        scale = -scale
    r1, r2, t = scale * a[:, 0], scale * a[:, 1], scale * a[:, 2]
    u, _, vt = np.linalg.svd(np.column_stack([r1, r2, np.cross(r1, r2)]))
    rotation = u @ np.diag([1.0, 1.0, np.linalg.det(u @ vt)]) @ vt
    pose = CameraPose(rotation, t)
    if pose.height <= 0:
        raise CalibrationError(
            "the calibration puts the camera below the table; the table points look mirrored "
            "(x and y swapped, or one axis flipped)")
    return pose


def height_map(depth: np.ndarray, calibration: Calibration) -> np.ndarray:
    """Height above the table (metres, float32, image-sized) of the point seen at each pixel.

    ``depth`` is (H, W) metric distance along the optical axis; 0, NaN, negative or
    infinite values are unknown and give NaN. Each pixel is back-projected,
    ``X_cam = d K^-1 [u, v, 1]``, and moved to the table frame, ``X = R^T (X_cam - t)``;
    its ``z`` is returned. Needs ``calibration.intrinsics``.
    """
    if calibration.intrinsics is None:
        raise CalibrationError("intrinsics are needed to turn depth into height; this calibration has none")
    depth = np.asarray(depth)
    k = calibration.intrinsics
    if depth.ndim != 2:
        raise CalibrationError(f"depth must be a single-channel (H, W) image, got shape {depth.shape}")
    if depth.shape != (k.height, k.width):
        raise CalibrationError(
            f"depth image is {depth.shape[1]}x{depth.shape[0]} but the intrinsics are for {k.width}x{k.height}")
    pose = calibration.camera_pose()
    r = pose.rotation
    # z = d * (R[0,2] (u - cx)/fx + R[1,2] (v - cy)/fy + R[2,2]) + camera height
    columns = (r[0, 2] * (np.arange(k.width) - k.cx) / k.fx).astype(np.float32)
    rows = (r[1, 2] * (np.arange(k.height) - k.cy) / k.fy + r[2, 2]).astype(np.float32)
    d = depth.astype(np.float32, copy=False)
    with np.errstate(invalid="ignore"):
        z = d * (rows[:, None] + columns[None, :])
        z += np.float32(pose.height)
        z[~(d > 0) | ~np.isfinite(d)] = np.nan
    return z


def correct_parallax(xy_on_plane: Any, height: Any, camera_pose: CameraPose) -> np.ndarray:
    """True (x, y) of a point at ``height`` seen where its ray meets the table at ``xy_on_plane``.

    With ``N`` the nadir and ``H`` the camera height: ``N + (p - N) (H - h) / H``.
    ``xy_on_plane`` is (2,) or (N, 2); ``height`` a number or one per point.
    """
    p = np.asarray(xy_on_plane, dtype=float)
    if p.shape != (2,) and (p.ndim != 2 or p.shape[1] != 2):
        raise ValueError(f"xy_on_plane must be (2,) or (N, 2), got shape {p.shape}")
    h = np.asarray(height, dtype=float)
    cam_h = camera_pose.height
    if np.any(h >= cam_h):
        raise CalibrationError(f"a height of {float(np.max(h)):.3f} m is not below the camera ({cam_h:.3f} m)")
    if p.ndim == 2 and h.ndim == 1:
        h = h[:, None]
    nadir = camera_pose.nadir
    return nadir + (p - nadir) * (cam_h - h) / cam_h

"""Lens distortion: a camera's images are undistorted before anything else sees them.

The model is OpenCV's (Brown-Conrady) with coefficients ``(k1, k2, p1, p2[, k3])``. A
point at normalised undistorted coordinates ``x = (u - cx) / fx``, ``y = (v - cy) / fy``,
``r^2 = x^2 + y^2``, is seen by the lens at::

    x_d = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2)
    y_d = y (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y^2) + 2 p2 x y

that is at the raw pixel ``(fx x_d + cx, fy y_d + cy)``.

An undistorted image keeps the camera matrix ``K`` of the intrinsics (the new camera
matrix is ``K`` itself): it is what an ideal pinhole camera with those intrinsics would
take, so the calibration's homography, the camera pose from it and depth's
back-projection all hold for it unchanged. What the raw image shows outside that view
is cut off; where the view sees past the raw image (pincushion lenses, at the
corners) it is black, and depth is unknown there. Colour is resampled bilinearly,
depth by the nearest raw pixel (a depth between two surfaces is neither). Pixel
coordinates measured in the raw images (a calibration's clicked points) are
undistorted with :meth:`Lens.undistort_points`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from vsl.camera.calibration import Calibration, intrinsics_from_dict, is_finite_number, pairs_from_dict
from vsl.errors import CalibrationError, DemonstrationError, VslError
from vsl.records import Intrinsics

COEFFICIENTS = ("k1", "k2", "p1", "p2", "k3")
#: the distorted radius of a point on the undistorted image's border may be this many
#: times smaller or larger than its radius; beyond, the coefficients are no real lens's
MAX_RADIAL_SCALE = 2.0
#: a raw point whose undistortion, distorted again, lands this far (px) away is not invertible
MAX_ROUND_TRIP_PX = 0.05
_POINT_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-9)


@dataclass(frozen=True)
class Lens:
    """A camera's intrinsics and its lens's distortion coefficients ``(k1, k2, p1, p2[, k3])``."""

    intrinsics: Intrinsics
    coefficients: tuple[float, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "coefficients", tuple(float(c) for c in self.coefficients))

    @property
    def size(self) -> tuple[int, int]:
        return self.intrinsics.width, self.intrinsics.height

    def _k(self) -> np.ndarray:
        return self.intrinsics.matrix()

    def _d(self) -> np.ndarray:
        return np.array(self.coefficients, dtype=float)

    def undistort_rgb(self, rgb: np.ndarray, where: str = "image") -> np.ndarray:
        """The colour image as the ideal pinhole camera would take it (bilinear)."""
        return cv2.remap(rgb, *self._maps(rgb, where), cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0)

    def undistort_depth(self, depth: np.ndarray, where: str = "depth") -> np.ndarray:
        """The depth image undistorted by the nearest raw pixel; 0 (unknown) where nothing is seen.

        A depth is the distance along the optical axis, which the lens does not change: only
        where each value lies in the image moves."""
        return cv2.remap(depth, *self._maps(depth, where), cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT,
                         borderValue=0)

    def _maps(self, image: np.ndarray, where: str) -> tuple[np.ndarray, np.ndarray]:
        if (image.shape[1], image.shape[0]) != self.size:
            raise VslError(f"{where}: {image.shape[1]}x{image.shape[0]}, but the lens's camera takes "
                           f"{self.size[0]}x{self.size[1]} images")
        k = self.intrinsics
        return _undistort_maps(k.fx, k.fy, k.cx, k.cy, k.width, k.height, self.coefficients)

    def undistort_points(self, points: Any) -> np.ndarray:
        """Undistorted pixels of (N, 2) pixels measured in the raw image (iterated to convergence)."""
        p = np.asarray(points, dtype=float).reshape(-1, 1, 2)
        if not len(p):
            return np.zeros((0, 2))
        k = self._k()
        return cv2.undistortPoints(p, k, self._d(), P=k, criteria=_POINT_CRITERIA).reshape(-1, 2)

    def distort_points(self, points: Any) -> np.ndarray:
        """Raw pixels at which the lens shows (N, 2) undistorted pixels (the model above, exactly)."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        k = self.intrinsics
        k1, k2, p1, p2, k3 = (tuple(self.coefficients) + (0.0,))[:5]
        x, y = (p[:, 0] - k.cx) / k.fx, (p[:, 1] - k.cy) / k.fy
        r2 = x * x + y * y
        radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
        xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        return np.column_stack([k.fx * xd + k.cx, k.fy * yd + k.cy])

    def distort_image(self, image: np.ndarray, interpolation: int = cv2.INTER_LINEAR) -> np.ndarray:
        """What this lens would show of a pinhole image (the inverse of undistortion): each raw
        pixel takes the pinhole image's value at its undistorted position. For synthetic
        demonstrations and tests; use ``cv2.INTER_NEAREST`` for depth."""
        mx, my = _distort_maps(self, (image.shape[1], image.shape[0]))
        return cv2.remap(image, mx, my, interpolation, borderMode=cv2.BORDER_CONSTANT, borderValue=0)


@lru_cache(maxsize=4)
def _undistort_maps(fx: float, fy: float, cx: float, cy: float, width: int, height: int,
                    coefficients: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    """For each undistorted pixel, where the raw image shows it (computed once per camera)."""
    k = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
    mx, my = cv2.initUndistortRectifyMap(k, np.array(coefficients, dtype=float), None, k, (width, height),
                                         cv2.CV_32FC1)
    mx.flags.writeable = False
    my.flags.writeable = False
    return mx, my


@lru_cache(maxsize=2)
def _distort_maps(lens: Lens, size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """For each raw pixel, where the pinhole image shows it (the iterated inverse of the model)."""
    w, h = size
    grid = np.stack(np.meshgrid(np.arange(w, dtype=float), np.arange(h, dtype=float)), axis=-1)
    src = lens.undistort_points(grid.reshape(-1, 2)).reshape(h, w, 2).astype(np.float32)
    mx, my = np.ascontiguousarray(src[..., 0]), np.ascontiguousarray(src[..., 1])
    mx.flags.writeable = False
    my.flags.writeable = False
    return mx, my


# ------------------------------------------------------------------------- reading

def _coefficients(value: Any, where: str) -> tuple[float, ...]:
    if isinstance(value, dict):
        unknown = sorted(set(value) - set(COEFFICIENTS))
        if unknown:
            raise CalibrationError(f"{where}.{unknown[0]}: unknown key (expected {', '.join(COEFFICIENTS)})")
        for key in COEFFICIENTS[:4]:
            if key not in value:
                raise CalibrationError(f"{where}.{key}: missing (k1, k2, p1 and p2 are needed; k3 is optional)")
        value = [value[key] for key in COEFFICIENTS if key in value]
    if not isinstance(value, list) or len(value) not in (4, 5):
        got = f"{len(value)} values" if isinstance(value, list) else repr(value)
        raise CalibrationError(f"{where}: expected OpenCV's [k1, k2, p1, p2] or [k1, k2, p1, p2, k3], got {got}")
    for name, c in zip(COEFFICIENTS, value):
        if not is_finite_number(c):
            raise CalibrationError(f"{where}: {name} must be a finite number, got {c!r}")
    return tuple(float(c) for c in value)


def _check_camera(k: Intrinsics, where: str) -> None:
    """A camera matrix that undistortion can work with: the principal point inside the image
    and focal lengths of a field of view between about 1 and 170 degrees."""
    for name, centre, side in (("cx", k.cx, k.width), ("cy", k.cy, k.height)):
        if not 0 <= centre <= side:
            raise CalibrationError(f"{where}.{name}: {centre:g} px is outside the {side} px image; the principal "
                                   "point of a camera that distortion coefficients describe lies inside it")
    for name, f in (("fx", k.fx), ("fy", k.fy)):
        if not 0.05 * k.width <= f <= 100 * k.width:
            raise CalibrationError(f"{where}.{name}: {f:g} px is no focal length for a {k.width} px wide image")


def _check_invertible(lens: Lens, where: str) -> None:
    """The distortion maps the undistorted image's border outward-monotonically and by a sane
    factor, so that undistortion is one-to-one over the image."""
    k = lens.intrinsics
    corners = np.array([[0, 0], [k.width - 1, 0], [0, k.height - 1], [k.width - 1, k.height - 1]], dtype=float)
    r_max = float(np.max(np.hypot((corners[:, 0] - k.cx) / k.fx, (corners[:, 1] - k.cy) / k.fy)))
    k1, k2, _, _, k3 = (tuple(lens.coefficients) + (0.0,))[:5]
    r2 = np.linspace(0.0, r_max, 200) ** 2
    slope = 1 + 3 * k1 * r2 + 5 * k2 * r2 ** 2 + 7 * k3 * r2 ** 3  # d r_d / d r of the radial part
    scale = 1 + k1 * r2 + k2 * r2 ** 2 + k3 * r2 ** 3
    if (slope <= 0).any():
        r = math.sqrt(float(r2[int(np.argmax(slope <= 0))]))
        raise CalibrationError(f"{where}: the radial distortion folds the image over {r * k.fx:.0f} px from its "
                               "centre, so it cannot be undone (mistyped coefficients?)")
    worst = float(scale[np.argmax(np.abs(np.log(np.maximum(scale, 1e-12))))])
    if not 1 / MAX_RADIAL_SCALE <= worst <= MAX_RADIAL_SCALE:
        raise CalibrationError(f"{where}: the distortion scales the image corners by {worst:.2f}, beyond what "
                               "this lens model describes (mistyped coefficients, or a fisheye lens?)")


def lens_from_intrinsics(intrinsics: Intrinsics, value: Any, where: str) -> Lens | None:
    """The lens of ``value`` (a list or mapping of coefficients) on a camera of ``intrinsics``,
    validated; None for all-zero coefficients (no distortion to undo)."""
    coefficients = _coefficients(value, where)
    if not any(coefficients):
        return None
    _check_camera(intrinsics, where.rsplit(".", 1)[0])
    lens = Lens(intrinsics, coefficients)
    _check_invertible(lens, where)
    return lens


def read_calibration(d: Any, source: str) -> tuple[Calibration, Lens | None]:
    """A demonstration's ``calibration`` entry: the calibration of undistorted images, and the
    lens its ``intrinsics.distortion`` describes (None without one). ``image_points`` are
    pixels of the raw images, and are undistorted before the homography is fitted."""
    intr = d.get("intrinsics") if isinstance(d, dict) else None
    if not isinstance(intr, dict) or "distortion" not in intr:
        return Calibration.from_dict(d, source), None
    where = f"{source}.intrinsics"
    plain = {**d, "intrinsics": {k: v for k, v in intr.items() if k != "distortion"}}
    lens = lens_from_intrinsics(intrinsics_from_dict(plain["intrinsics"], where), intr["distortion"],
                                f"{where}.distortion")
    if lens is None:
        return Calibration.from_dict(plain, source), None
    raw = pairs_from_dict(d, "image_points", "[u, v]", source)
    points = lens.undistort_points(raw)
    miss = np.linalg.norm(lens.distort_points(points) - raw, axis=1)
    if not (miss <= MAX_ROUND_TRIP_PX).all():
        i = int(np.argmax(~(miss <= MAX_ROUND_TRIP_PX)))
        raise CalibrationError(f"{source}.image_points[{i}]: {raw[i].tolist()} cannot be undistorted with "
                               "intrinsics.distortion (the model has no undistorted point there)")
    return Calibration.from_dict({**plain, "image_points": points.tolist()}, source), lens


def read_calibration_entry(d: Any, source: str, folder: str | os.PathLike | None = None):
    """A demonstration's ``calibration`` entry as a calibrator (a callable giving each image's
    calibration) of its undistorted images, and its lens (None without one): a
    :class:`~vsl.camera.calibrators.FixedCalibrator` of clicked point pairs
    (:func:`read_calibration`), or, where it names a printed marker layout, a
    :class:`~vsl.camera.markers.MarkerCalibrator` that calibrates every image from the markers
    it shows (:func:`~vsl.camera.markers.read_marker_entry`; a layout file is read from ``folder``)."""
    from vsl.camera.calibrators import FixedCalibrator
    from vsl.camera.markers import MarkerCalibrator, read_marker_entry

    if not (isinstance(d, dict) and "markers" in d):
        calibration, lens = read_calibration(d, source)
        return FixedCalibrator(calibration), lens
    layout, intrinsics, workspace = read_marker_entry(d, source, folder)
    lens = None
    intr = d.get("intrinsics")
    if intrinsics is not None and isinstance(intr, dict) and "distortion" in intr:
        lens = lens_from_intrinsics(intrinsics, intr["distortion"], f"{source}.intrinsics.distortion")
    return MarkerCalibrator(layout, intrinsics, workspace), lens


def folder_lens(folder: str | os.PathLike) -> Lens | None:
    """The lens a demonstration folder's ``demo.json`` gives, None if it gives none (or if
    ``folder`` holds no demonstration, as a folder of what was learned)."""
    from vsl.paths import read_json

    manifest = Path(folder) / "demo.json"
    if not manifest.is_file():
        return None
    try:
        data = read_json(manifest, "demonstration manifest")
    except VslError as e:
        raise DemonstrationError(str(e)) from None
    calibration = data.get("calibration") if isinstance(data, dict) else None
    return read_calibration_entry(calibration, f"{manifest}: calibration", folder)[1]


def read_world(folder: str | os.PathLike, rgb_path: str | os.PathLike,
               depth_path: str | os.PathLike | None = None, lens: Lens | None = None
               ) -> tuple[np.ndarray, np.ndarray | None]:
    """A world image (and its depth in metres, 0 = unknown) taken by the camera of the
    demonstration in ``folder``, undistorted with ``lens`` (by default, that demonstration's
    lens) if there is one."""
    from vsl.io import read_depth_mm, read_rgb

    rgb = read_rgb(rgb_path)
    depth = read_depth_mm(depth_path) if depth_path is not None else None
    if depth is not None and depth.shape != rgb.shape[:2]:
        raise VslError(f"{depth_path}: depth and image sizes differ")
    lens = lens if lens is not None else folder_lens(folder)
    if lens is None:
        return rgb, depth
    rgb = lens.undistort_rgb(rgb, str(rgb_path))
    return rgb, None if depth is None else lens.undistort_depth(depth, str(depth_path))

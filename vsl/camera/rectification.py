"""Rectification: the canvas (a metric pixel grid over the table) and camera images warped onto it."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from vsl.camera.calibration import Calibration, is_finite_number, map_points
from vsl.errors import CalibrationError


@dataclass(frozen=True)
class Canvas:
    """The rectified image grid over the table rectangle ``[xmin, xmax] x [ymin, ymax]`` (metres).

    ``resolution`` is metres per pixel. Columns grow with ``x``, rows grow with
    decreasing ``y``, so the rectified image shows the table from above with +y up.
    Pixel (0, 0) has its centre at ``(xmin + res/2, ymax - res/2)``.
    """

    xmin: float
    ymin: float
    xmax: float
    ymax: float
    resolution: float = 0.001

    def __post_init__(self) -> None:
        values = (self.xmin, self.ymin, self.xmax, self.ymax, self.resolution)
        if not all(is_finite_number(v) for v in values):
            raise CalibrationError(f"canvas bounds and resolution must be finite numbers, got {values}")
        if self.xmax <= self.xmin or self.ymax <= self.ymin:
            raise CalibrationError(
                f"canvas is empty: x from {self.xmin} to {self.xmax}, y from {self.ymin} to {self.ymax}")
        if self.resolution <= 0:
            raise CalibrationError(f"canvas resolution must be positive, got {self.resolution}")

    @property
    def width(self) -> int:
        """Number of columns."""
        return math.ceil((self.xmax - self.xmin) / self.resolution - 1e-9)

    @property
    def height(self) -> int:
        """Number of rows."""
        return math.ceil((self.ymax - self.ymin) / self.resolution - 1e-9)

    def affine(self) -> np.ndarray:
        """3x3 matrix table (x, y) -> canvas (col, row)."""
        r = self.resolution
        return np.array([[1.0 / r, 0.0, -self.xmin / r - 0.5],
                         [0.0, -1.0 / r, self.ymax / r - 0.5],
                         [0.0, 0.0, 1.0]])

    def table_to_canvas(self, points: Any) -> np.ndarray:
        """Fractional canvas pixel (col, row) of table points (x, y); (2,) or (N, 2)."""
        return map_points(self.affine(), points)

    def canvas_to_table(self, pixels: Any) -> np.ndarray:
        """Table (x, y) of canvas pixels (col, row); (2,) or (N, 2)."""
        return map_points(np.linalg.inv(self.affine()), pixels)

    def to_dict(self) -> dict:
        return {"xmin": self.xmin, "ymin": self.ymin, "xmax": self.xmax, "ymax": self.ymax,
                "resolution": self.resolution}

    @classmethod
    def from_dict(cls, d: Any, source: str = "canvas") -> "Canvas":
        """Inverse of :meth:`to_dict` (``resolution`` optional); errors name ``source`` and the key."""
        if not isinstance(d, dict):
            raise CalibrationError(f"{source}: expected a mapping, got {type(d).__name__}")
        values = {}
        for key in ("xmin", "ymin", "xmax", "ymax", "resolution"):
            if key not in d:
                if key == "resolution":
                    continue
                raise CalibrationError(f"{source}.{key}: missing")
            if not is_finite_number(d[key]):
                raise CalibrationError(f"{source}.{key}: expected a finite number, got {d[key]!r}")
            values[key] = float(d[key])
        try:
            return cls(**values)
        except CalibrationError as e:
            raise CalibrationError(f"{source}: {e}") from None


def rectification_matrix(calibration: Calibration, canvas: Canvas) -> np.ndarray:
    """3x3 matrix image (u, v) -> canvas (col, row): ``canvas.affine() @ calibration.homography``."""
    return canvas.affine() @ calibration.homography


def rectify(image: np.ndarray, calibration: Calibration, canvas: Canvas,
            interpolation: int = cv2.INTER_LINEAR, border_value: float = 0) -> np.ndarray:
    """Warp a camera image onto the canvas: the table seen from straight above.

    ``image`` is RGB uint8 (H, W, 3), grey (H, W), or a float map such as a height
    map. Canvas pixels outside the camera image get ``border_value`` (pass
    ``np.nan`` for float maps). A boolean mask comes back boolean. Bilinear interpolation would spread each NaN of a
    float map into its neighbours, so float images containing NaN are always
    warped with ``cv2.INTER_NEAREST``.
    """
    image = np.asarray(image)
    if image.ndim not in (2, 3) or image.size == 0:
        raise CalibrationError(f"rectify needs an (H, W) or (H, W, C) image, got shape {image.shape}")
    if image.dtype.kind == "f" and interpolation != cv2.INTER_NEAREST and np.isnan(image).any():
        interpolation = cv2.INTER_NEAREST
    is_mask = image.dtype == np.bool_
    if is_mask:
        image = image.astype(np.uint8)
    border = (float(border_value),) * 4
    out = cv2.warpPerspective(image, rectification_matrix(calibration, canvas), (canvas.width, canvas.height),
                              flags=interpolation, borderMode=cv2.BORDER_CONSTANT, borderValue=border)
    return out.astype(bool) if is_mask else out

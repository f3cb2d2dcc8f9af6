"""Local features phi of a top view: what they are (:class:`Features`, true table positions and
SIFT descriptors) and how they are computed (:class:`SiftExtractor`, positions corrected for each
feature's height, as :mod:`vsl.perception.view` describes)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import cv2
import numpy as np

if TYPE_CHECKING:
    from vsl.perception.view import TopView


@dataclass(frozen=True)
class Features:
    """Local features φ: true table positions (N, 2) in metres, descriptors (N, D) float32."""

    xy: np.ndarray
    descriptors: np.ndarray
    size: np.ndarray  # keypoint diameter in metres
    height: np.ndarray  # height above the table of each feature (m)
    angle: np.ndarray  # keypoint orientation in the table frame (radians, counter-clockwise)

    def __len__(self) -> int:
        return len(self.xy)

    def subset(self, keep: np.ndarray) -> "Features":
        return Features(self.xy[keep], self.descriptors[keep], self.size[keep], self.height[keep], self.angle[keep])

    def within(self, centre: np.ndarray, half: float) -> "Features":
        """The features inside the square of half-side ``half`` around ``centre`` (a frame)."""
        d = np.abs(self.xy - np.asarray(centre)[None, :])
        return self.subset(np.all(d <= half, axis=1))

    @staticmethod
    def concatenate(parts: list["Features"]) -> "Features":
        if not parts:
            return Features(np.zeros((0, 2)), np.zeros((0, 128), np.float32), np.zeros(0), np.zeros(0), np.zeros(0))
        return Features(*(np.concatenate([getattr(p, f) for p in parts])
                          for f in ("xy", "descriptors", "size", "height", "angle")))


class FeatureExtractor:
    """Computes local features φ of a :class:`TopView`; subclasses name themselves."""

    name = "base"

    def extract(self, view: TopView, mask: np.ndarray | None = None, offset: tuple[int, int] = (0, 0),
                crop: tuple[int, int, int, int] | None = None) -> Features:  # pragma: no cover
        raise NotImplementedError


class SiftExtractor(FeatureExtractor):
    """SIFT (Lowe 2004) on the rectified grey image; positions corrected for height."""

    name = "sift"

    def __init__(self, contrast_threshold: float = 0.03, edge_threshold: float = 10.0):
        self.contrast_threshold = contrast_threshold
        self.edge_threshold = edge_threshold

    def extract(self, view: TopView, mask: np.ndarray | None = None, offset: tuple[int, int] = (0, 0),
                crop: tuple[int, int, int, int] | None = None) -> Features:
        """SIFT of the view, or of the canvas rectangle ``crop`` = (c0, r0, c1, r1) only."""
        sift = cv2.SIFT_create(contrastThreshold=self.contrast_threshold,  # type: ignore[attr-defined]
                               edgeThreshold=self.edge_threshold)
        gray = view.gray
        if crop is not None:
            c0, r0, c1, r1 = crop
            gray = gray[r0:r1, c0:c1]
            offset = (c0, r0)
        m = None if mask is None else mask.astype(np.uint8) * 255
        kps, desc = sift.detectAndCompute(gray, m)
        if not kps:
            return Features.concatenate([])
        pix = np.array([k.pt for k in kps], float) + np.asarray(offset, float)
        heights = view.heights_at_pixels(pix)
        xy = view.true_xy(view.to_table(pix), heights)
        size = np.array([k.size for k in kps]) * view.canvas.resolution
        # OpenCV measures keypoint angles in the image (rows down); the canvas has +y up
        angle = -np.radians(np.array([k.angle for k in kps]))
        return Features(xy, desc.astype(np.float32), size, heights, angle)


__all__ = ["FeatureExtractor", "Features", "SiftExtractor"]

"""``detectLandmarks`` (Algorithm 4.7, line 1): what the tutor never moved, found in the images.

A landmark is a part of the table that is not bare table in the first and in the last
demonstration image and that no operation changed: bases, bins, lines, labels. It is
found in the images, never read from a task file. Each landmark keeps its footprint
and its appearance (features and colour) so that reproduction can find it again: a
static landmark where it was, a dynamic one wherever the tutor moved it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from vsl.learning.task import LearnedTask, Observation
from vsl.perception.footprints import features_in
from vsl.perception.view import TopView


@dataclass(frozen=True)
class LandmarkParams:
    colour_distance: float = 18.0  # CIELAB distance from the table colour
    min_height: float = 0.002  # anything this high above the table is not bare table (m)
    min_area: float = 6e-4  # m^2
    fiducial_clearance: float = 0.045  # regions this close to a calibration point are the fiducials (m)
    sheet_margin: float = 0.005  # a printed marker sheet, and this much around it, holds no landmark (m)
    min_solidity: float = 0.35  # an outline filling less of its hull than this (an L, a ring) is kept as it is
    raised: float = 0.006  # a landmark's part this much above what surrounds it is its top (m)
    frame_margin: float = 1.05  # a landmark's observation frame is its length times this
    piece_gap: float = 0.006  # pieces of what is not bare table this close are one landmark (m)


@dataclass(frozen=True, eq=False)
class Landmark:
    """A landmark seen in the demonstration: footprint (true table metres), pose and appearance."""

    index: int
    polygon: np.ndarray  # (N, 2) outline
    centre: np.ndarray  # (2,)
    yaw: float  # long-axis angle, radians
    size: tuple[float, float]  # length, width (m)
    top: float  # height of its surface (m)
    observation: Observation  # for finding it again

    @property
    def area(self) -> float:
        return float(cv2.contourArea(self.polygon.astype(np.float32)))


def table_colour(view: TopView) -> np.ndarray:
    """The bare table's colour: the median CIELAB colour of the view's valid pixels."""
    return median_colour(cv2.cvtColor(view.rgb, cv2.COLOR_RGB2LAB), view.valid)


def median_colour(image: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Each channel's median over the pixels of ``mask`` of a uint8 image (H, W, 3), as float32:
    ``np.median(image[mask], axis=0)`` (the mean of the two middle values where their number is
    even), counted from each channel's histogram instead of sorted, a sixth of the time."""
    n = int(np.count_nonzero(mask))
    if n == 0:
        return np.full(image.shape[2], np.nan, np.float32)
    flag = mask.reshape(-1).astype(np.intp) << 8  # the masked pixels' values in bins 256-511
    out = np.empty(image.shape[2])
    for k in range(image.shape[2]):
        below = np.cumsum(np.bincount(flag + image[:, :, k].reshape(-1), minlength=512)[256:])
        middle = np.searchsorted(below, [(n - 1) // 2, n // 2], side="right")
        out[k] = (middle[0] + middle[1]) / 2
    return out.astype(np.float32)


def not_table(view: TopView, params: LandmarkParams, table: np.ndarray | None = None) -> np.ndarray:
    table = table_colour(view) if table is None else table
    lab = cv2.cvtColor(view.rgb, cv2.COLOR_RGB2LAB).astype(np.float32)
    mask = np.linalg.norm(lab - table[None, None, :], axis=2) > params.colour_distance
    if view.height is not None:
        with np.errstate(invalid="ignore"):
            mask |= view.height > params.min_height
    return mask & view.valid


def detect_landmarks(learned: LearnedTask, fiducial_points: np.ndarray | None = None,
                     params: LandmarkParams | None = None) -> list[Landmark]:
    """The landmarks of a learned demonstration, largest first."""
    params = params or LandmarkParams()
    first, last = learned.views[0], learned.views[-1]
    table = table_colour(first)
    static = not_table(first, params, table) & not_table(last, params, table)
    touched = np.zeros(static.shape, bool)
    for op in learned.operations:
        touched |= op.change.mask
    k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (9, 9))
    touched = cv2.dilate(touched.astype(np.uint8), k) > 0
    static &= ~touched
    static &= ~_sheet_mask(learned, params)
    static = cv2.morphologyEx(static.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    res = first.canvas.resolution
    # without depth a landmark printed partly in the table's colour (a checker's light squares) is
    # seen in pieces: pieces this close are one landmark
    reach = 2 * int(round(params.piece_gap / (2 * res))) + 1
    joined = cv2.dilate(static, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (reach, reach)))
    n, labels = cv2.connectedComponents(joined, connectivity=8)
    found = []
    for i in range(1, n):
        comp = ((labels == i) & (static > 0)).astype(np.uint8)
        if comp.sum() * res * res < params.min_area:
            continue
        contours, _ = cv2.findContours(comp, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        contour = max(contours, key=cv2.contourArea).reshape(-1, 2)
        # a landmark partly covered by objects is seen as a ring, one seen in pieces as pieces: its
        # outline is the hull of what shows
        hull = cv2.convexHull(np.vstack(contours).reshape(-1, 2).astype(np.float32)).reshape(-1, 2)
        solid = cv2.contourArea(contour.astype(np.float32)) / max(cv2.contourArea(hull), 1.0)
        pieces = len(contours) > 1
        outline_px = hull if solid > params.min_solidity or pieces or _ring(comp) else contour.astype(np.float32)
        outline = first.to_table(outline_px.astype(float))
        centre = outline.mean(0)
        if fiducial_points is not None and len(fiducial_points):
            if np.min(np.linalg.norm(fiducial_points - centre, axis=1)) < params.fiducial_clearance:
                continue
        fill = np.zeros_like(comp)
        cv2.fillPoly(fill, [outline_px.astype(np.int32)], 1)
        region = fill.astype(bool)

        def covered(v: TopView) -> np.ndarray:
            """What stands on the landmark in view ``v`` (by depth, else by what the tutor touched)."""
            if v.height is None:
                return touched & region
            ring = v.height[region & ~touched]
            base = float(np.nanmedian(ring)) if np.isfinite(ring).any() else 0.0
            with np.errstate(invalid="ignore"):
                return region & (v.height > base + params.raised)

        # keep the landmark's look from the image in which the least of it is covered
        view = min((first, last), key=lambda v: int(covered(v).sum()))
        hidden = cv2.dilate(covered(view).astype(np.uint8), k) > 0
        heights = view.height[region & ~hidden] if view.height is not None else np.zeros(1)
        top = float(np.nanmedian(heights)) if np.isfinite(heights).any() else 0.0
        rect = cv2.minAreaRect((outline * 1000).astype(np.float32))
        (w, h), ang = rect[1], rect[2]
        yaw = math.radians(ang if w >= h else ang + 90.0)
        yaw = (yaw + math.pi / 2) % math.pi - math.pi / 2
        size = (max(w, h) / 1000.0, min(w, h) / 1000.0)
        core = features_in(view, region & ~hidden)
        # the landmark is compared on what does not come and go: not where something stood on it,
        # nor, around it, where the tutor picked or placed
        obs = Observation(0, "pre", view, np.array(rect[0], float) / 1000.0, top, max(size), max(size) * params.frame_margin,
                          core, exclude=hidden | (touched & ~region))
        found.append(Landmark(0, outline, np.array(rect[0], float) / 1000.0, yaw, size, top, obs))
    found.sort(key=lambda lm: -lm.area)
    return [Landmark(k + 1, lm.polygon, lm.centre, lm.yaw, lm.size, lm.top, lm.observation)
            for k, lm in enumerate(found)]


def _sheet_mask(learned: LearnedTask, params: LandmarkParams) -> np.ndarray:
    """The canvas pixels of the printed marker sheet the calibration came from (and a margin):
    it is the robot's, not the task's."""
    canvas = learned.canvas
    mask = np.zeros((canvas.height, canvas.width), np.uint8)
    sheet = learned.fiducials.sheet if learned.fiducials is not None else None
    if sheet is None:
        return mask.astype(bool)
    cv2.fillPoly(mask, [np.round(canvas.table_to_canvas(sheet.polygon())).astype(np.int32)], 1)
    r = max(1, round(params.sheet_margin / canvas.resolution))
    return cv2.dilate(mask, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))) > 0


def _ring(mask: np.ndarray) -> bool:
    """Whether a region encloses a hole (a landmark with something standing on it)."""
    contours, hierarchy = cv2.findContours(mask, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_SIMPLE)
    return hierarchy is not None and bool((hierarchy[0][:, 3] >= 0).any())


"""What shows of an object in a rectified view: its top face, its footprint (centre, long-axis
angle, size, height), and the features inside a mask."""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from vsl.perception.view import Features, TopView

MIN_HEIGHT_PIXELS = 10  # a region with fewer pixels of known height has no top face to speak of
SIDE_BAND_PX = 3.0  # an outline's point farther than this from its rectangle's side is not on the side
MAX_REFINE_DEG = 5.0  # the sides' fit turns the smallest rectangle by at most this much
RECT_FILL = 0.9  # a face filling this share of its smallest rectangle has four sides (a hexagon fills 0.75)


@dataclass(frozen=True)
class Footprint:
    """The perceived top face of an object: centre, long-axis angle, size, height of its top."""

    centre: np.ndarray  # true (x, y), metres
    yaw: float  # long-axis angle, radians in (-pi/2, pi/2]
    size: tuple[float, float]  # length (long side), width (m)
    top: float  # height of the top face above the table (m)
    polygon: np.ndarray  # (4, 2) corners, true table metres
    sided: bool = True  # the face fills its rectangle as a four-sided thing does (else ``yaw`` lies along one side at best)

    def to_dict(self) -> dict:
        return {"x": float(self.centre[0]), "y": float(self.centre[1]), "theta_deg": math.degrees(self.yaw),
                "length": self.size[0], "width": self.size[1], "top": self.top}


def _rect_yaw(rect) -> tuple[float, tuple[float, float]]:
    (_, _), (w, h), ang = rect
    if w >= h:
        yaw, size = math.radians(ang), (w, h)
    else:
        yaw, size = math.radians(ang + 90.0), (h, w)
    yaw = (yaw + math.pi / 2) % math.pi - math.pi / 2  # long axis, modulo 180 degrees
    return yaw, size


def _sides_angle(q: np.ndarray, theta: float, step: float) -> float | None:
    """The common direction of the four straight sides that outline points ``q`` (about their
    rectangle's centre, at angle ``theta``) lie on: each side's points (not its corners, nor
    points off it) about their mean, those of the sides across ``theta`` turned a quarter, the
    principal axis of all of them; None where that turns the rectangle implausibly far."""
    u, v = np.array([math.cos(theta), math.sin(theta)]), np.array([-math.sin(theta), math.cos(theta)])
    a, b = q @ u, q @ v
    a, b = a - (a.max() + a.min()) / 2, b - (b.max() + b.min()) / 2
    ha, hb = np.abs(a).max(), np.abs(b).max()
    off_a, off_b = ha - np.abs(a), hb - np.abs(b)  # how far inside the sides across u (a = +-ha), along u (b = +-hb)
    across = (off_a < off_b) & (off_a <= SIDE_BAND_PX * step) & (np.abs(b) < hb - 2 * step - 0.1 * hb)
    along = (off_b <= off_a) & (off_b <= SIDE_BAND_PX * step) & (np.abs(a) < ha - 2 * step - 0.1 * ha)
    spread = []
    for side, sign, turned in ((across, a > 0, True), (across, a < 0, True), (along, b > 0, False), (along, b < 0, False)):
        pick = side & sign
        if pick.sum() < 3:
            continue
        d = q[pick] - q[pick].mean(axis=0)
        spread.append(np.column_stack([d[:, 1], -d[:, 0]]) if turned else d)  # a side along v, turned onto u
    if not spread:
        return None
    d = np.concatenate(spread)
    _, vecs = np.linalg.eigh(d.T @ d)
    turn = math.remainder(math.atan2(vecs[1, -1], vecs[0, -1]) - theta, math.pi)
    return theta + turn if abs(turn) <= math.radians(MAX_REFINE_DEG) else None


def outline_rectangle(points: np.ndarray, step: float, sides: bool = True,
                      ) -> tuple[tuple[float, float], tuple[float, float], float]:
    """The rectangle of an outline's points (as ``cv2.minAreaRect``: ``(centre, (w, h), degrees)``,
    holding them all), turned to a least-squares fit of its four sides (``sides``: the outline is
    a rectangle's; else the smallest rectangle, whose side lies along one of a polygon's); ``step``
    is a pixel.
    The smallest rectangle of pixels is drawn to the pixel grid: a rectangle turned by less than
    about a pixel over its side is staircased by one step, and its smallest rectangle is the
    unturned one (a card 80 pixels long turned by 0.8 degrees is seen at 0). The sides' fit is
    as good as the staircase allows, half a pixel over a side (0.4 degrees over 80 pixels)."""
    pts = np.asarray(points, np.float64).reshape(-1, 2)
    (cx, cy), (w, h), deg = cv2.minAreaRect(pts.astype(np.float32))
    rect = (float(cx), float(cy)), (float(w), float(h)), float(deg)
    if not sides or len(pts) < 12:
        return rect
    centre = np.array(rect[0], float)
    theta = _sides_angle(pts - centre, math.radians(rect[2]), step)
    if theta is None:
        return rect
    u, v = np.array([math.cos(theta), math.sin(theta)]), np.array([-math.sin(theta), math.cos(theta)])
    a, b = (pts - centre) @ u, (pts - centre) @ v
    mid = centre + u * (a.max() + a.min()) / 2 + v * (b.max() + b.min()) / 2
    return (float(mid[0]), float(mid[1])), (float(a.max() - a.min()), float(b.max() - b.min())), math.degrees(theta)


def _box(mask: np.ndarray, pad: int) -> tuple[slice, slice]:
    """The rows and columns of ``mask``'s bounding box grown by ``pad`` (all of it if empty): work
    on a region of the canvas costs what the region holds, not what the canvas does."""
    x, y, w, h = cv2.boundingRect(mask.astype(np.uint8))
    if w == 0 or h == 0:
        return slice(0, mask.shape[0]), slice(0, mask.shape[1])
    return (slice(max(0, y - pad), min(mask.shape[0], y + h + pad)),
            slice(max(0, x - pad), min(mask.shape[1], x + w + pad)))


def top_face(view: TopView, region_mask: np.ndarray, band: float, top_percentile: float = 97.0,
             ) -> tuple[np.ndarray, float]:
    """The part of a region that is the top face of what stands there (within ``band`` of its
    highest point, the ``top_percentile`` of its heights, which a few stray pixels do not
    move), and its height."""
    if view.height is None:
        return region_mask, 0.0
    box = _box(region_mask, 2)
    region, height = region_mask[box], view.height[box]
    h = height[region]
    h = h[np.isfinite(h)]
    if len(h) < MIN_HEIGHT_PIXELS:
        return region_mask, 0.0
    top = float(np.percentile(h, top_percentile))
    with np.errstate(invalid="ignore"):
        face = region & (height >= top - band)
    face8 = cv2.morphologyEx(face.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    n, labels, stats, _ = cv2.connectedComponentsWithStats(face8, connectivity=8)
    if n <= 1:
        return region_mask, top
    biggest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    out = np.zeros_like(region_mask, dtype=bool)
    out[box] = labels == biggest
    face_h = height[labels == biggest]
    return out, float(np.median(face_h[np.isfinite(face_h)]))


def footprint(view: TopView, region_mask: np.ndarray, band: float, top_percentile: float = 97.0) -> Footprint:
    """The footprint of the top face of what stands in ``region_mask``: its smallest rectangle."""
    face, top = top_face(view, region_mask, band, top_percentile)
    return face_footprint(view, face, top)


def face_footprint(view: TopView, face: np.ndarray, top: float) -> Footprint:
    """The footprint of a top face (a canvas mask) seen at height ``top``: its smallest rectangle,
    turned to its four sides where it fills that rectangle as a rectangle does (:func:`outline_rectangle`)."""
    rows, cols = _box(face, 1)
    contours, _ = cv2.findContours(face[rows, cols].astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE,
                                   offset=(cols.start, rows.start))
    pts = np.concatenate([c.reshape(-1, 2) for c in contours]).astype(float)
    # pixel edges, not centres: the contour runs through boundary pixel centres
    true = view.true_xy(view.to_table(pts), np.full(len(pts), top))
    res_mm = view.canvas.resolution * 1000.0
    (_, _), (w, h), _ = cv2.minAreaRect(pts.astype(np.float32))  # (through boundary pixels' centres)
    filled = float(face[rows, cols].sum()) / ((w + 1.0) * (h + 1.0))
    rect = outline_rectangle(true * 1000.0, res_mm, sides=filled >= RECT_FILL)
    yaw, (length, width) = _rect_yaw(rect)
    corners = cv2.boxPoints(rect) / 1000.0
    centre = np.array(rect[0], float) / 1000.0
    return Footprint(centre, yaw, ((length + res_mm) / 1000.0, (width + res_mm) / 1000.0), top, corners,
                     sided=filled >= RECT_FILL)


def rect_footprint(corners: np.ndarray, top: float) -> Footprint:
    """The footprint of a rectangle's four corners (true table metres, in order round it) seen at
    height ``top``."""
    rect = cv2.minAreaRect((np.asarray(corners, float).reshape(4, 2) * 1000.0).astype(np.float32))
    yaw, (length, width) = _rect_yaw(rect)
    return Footprint(np.asarray(corners, float).reshape(4, 2).mean(axis=0), yaw, (length / 1000.0, width / 1000.0),
                     top, cv2.boxPoints(rect) / 1000.0)


def dilate(mask: np.ndarray, px: int) -> np.ndarray:
    """``mask`` grown by ``px`` pixels."""
    k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * px + 1, 2 * px + 1))
    box = _box(mask, px + 1)
    out = np.zeros(mask.shape, bool)
    out[box] = cv2.dilate(mask[box].astype(np.uint8), k) > 0
    return out


def features_in(view: TopView, mask: np.ndarray) -> Features:
    """The view's features seen inside the canvas ``mask``."""
    x, y, w, h = cv2.boundingRect(mask.astype(np.uint8))
    if w == 0 or h == 0:
        return Features.concatenate([])
    f = view.features_in_pixels(x, y, x + w, y + h)
    return f.subset(features_mask(view, f, mask)) if len(f) else f


def features_mask(view: TopView, feats: Features, mask: np.ndarray) -> np.ndarray:
    """Which features are seen inside the canvas ``mask``."""
    pix = np.round(view.to_pixels(view.plane_xy(feats.xy, feats.height))).astype(int)
    h, w = mask.shape
    ok = (pix[:, 0] >= 0) & (pix[:, 0] < w) & (pix[:, 1] >= 0) & (pix[:, 1] < h)
    out = np.zeros(len(feats), bool)
    out[ok] = mask[pix[ok, 1], pix[ok, 0]]
    return out


def inside_grown(polygon: np.ndarray, xy: np.ndarray, margin: float) -> np.ndarray:
    """Which points lie inside a convex-ish polygon grown by ``margin`` (vectorised)."""
    hull = cv2.convexHull(polygon.astype(np.float32)).reshape(-1, 2)
    centre = hull.mean(0)
    grown = hull + margin * (hull - centre) / (np.linalg.norm(hull - centre, axis=1, keepdims=True) + 1e-9)
    out = np.ones(len(xy), bool)
    for a, b in zip(grown, np.roll(grown, -1, axis=0)):
        e = b - a
        out &= (e[0] * (xy[:, 1] - a[1]) - e[1] * (xy[:, 0] - a[0])) >= 0
    return out


__all__ = ["Footprint", "dilate", "outline_rectangle", "face_footprint", "rect_footprint", "features_in", "features_mask", "footprint", "inside_grown", "top_face"]

"""How alike two top faces look: the whole face, not merely some of its features.

Feature matches say that two things share some local patterns; two cards of one size
with one black frame share its corners whatever is printed inside. :func:`face_likeness`
asks more of a look-alike: that the features all over face A match face B distinctly
(Lowe's ratio test) where the transform between the two puts them, and those of B match A
the same way back (mutual matching with one transform), and that the mean colours of the two faces
(CIELAB a*, b*, looked up at the height of their tops) agree.

What counts as alike is relative: the same measure between an object and itself, seen
before and after the tutor moved it, says how alike one thing looks to itself under this
camera, light and noise; another thing is a look-alike when it comes close to that.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from vsl.perception.candidates import correlation
from vsl.perception.heights import at_height
from vsl.perception.homography import apply
from vsl.perception.view import Features, TopView


@dataclass(frozen=True)
class FaceLikeness:
    share: float  # of both faces' features, the share that match the other face distinctly where the transform puts them
    features: int  # features on the face with fewer
    chroma: float  # distance of the faces' mean (a*, b*) colours (CIELAB units)
    ncc: float  # grey-level correlation over the whole face (for the record)

    def to_dict(self) -> dict:
        return {"share": round(self.share, 3), "features": self.features, "chroma": round(self.chroma, 1),
                "ncc": round(self.ncc, 3)}


def face_features(view: TopView, polygon: np.ndarray, height: float = 0.0) -> Features:
    """The view's features whose true table positions lie inside ``polygon``; without depth the
    features are taken to lie on the face, at ``height`` (the top's), where the view sees it."""
    polygon = np.asarray(polygon, float)
    seen = polygon if view.height is not None else view.plane_xy(polygon, np.full(len(polygon), float(height)))
    px = view.to_pixels(seen)
    lo, hi = np.floor(px.min(0)).astype(int) - 4, np.ceil(px.max(0)).astype(int) + 4
    f = at_height(view, view.features_in_pixels(int(lo[0]), int(lo[1]), int(hi[0]) + 1, int(hi[1]) + 1), height)
    return f.subset(inside(polygon, f.xy)) if len(f) else f


def inside(polygon: np.ndarray, xy: np.ndarray, inset: float = 0.0) -> np.ndarray:
    """Which points lie inside ``polygon``, at least ``inset`` from its outline."""
    contour = np.asarray(polygon, np.float32).reshape(-1, 1, 2)
    return np.array([cv2.pointPolygonTest(contour, (float(x), float(y)), True) >= inset for x, y in xy], bool)


def _hits(a: Features, b: Features, transform: np.ndarray, radius: float, ratio: float = 0.8) -> int:
    """How many of ``a``'s features match one of ``b``'s distinctly (Lowe's ratio test: its nearest
    descriptor clearly nearer than the next) within ``radius`` of where ``transform`` puts them."""
    if len(a) < 2 or len(b) < 2:
        return 0
    pairs = cv2.BFMatcher(cv2.NORM_L2).knnMatch(a.descriptors.astype(np.float32), b.descriptors.astype(np.float32), k=2)
    good = [(m.queryIdx, m.trainIdx) for m, n in (p for p in pairs if len(p) == 2) if m.distance < ratio * n.distance]
    if not good:
        return 0
    qa, tb = np.array(good).T
    return int((np.linalg.norm(b.xy[tb] - apply(transform, a.xy[qa]), axis=1) < radius).sum())


def feature_share(a: Features, b: Features, transform: np.ndarray, radius: float = 0.003) -> tuple[float, int]:
    """Mutual matching with one transform: of the features of both faces, the share that match
    the other face distinctly where ``transform`` (A to B) or its inverse puts them; and the
    features on the face with fewer. Give each face's features where the other face lies
    too (see :func:`face_likeness`)."""
    n = min(len(a), len(b))
    if n == 0:
        return 0.0, 0
    hits = _hits(a, b, transform, radius) + _hits(b, a, np.linalg.inv(transform), radius)
    return hits / (len(a) + len(b)), n


def _lookup(view: TopView, true_xy: np.ndarray, height: float, shape: tuple[int, int],
            level: float) -> tuple[np.ndarray, np.ndarray]:
    """The view's RGB at true table points (seen at ``height``) as an image of ``shape``, and where
    it saw them on the top (with depth: where the surface is within ``level`` of ``height``, not
    a side face or the table beside a face that is not a rectangle)."""
    px = view.to_pixels(view.plane_xy(true_xy, np.full(len(true_xy), height))).astype(np.float32)
    mx, my = px[:, 0].reshape(shape), px[:, 1].reshape(shape)
    rgb = cv2.remap(view.rgb, mx, my, cv2.INTER_LINEAR, borderValue=(0, 0, 0))
    seen = cv2.remap(view.valid.astype(np.uint8), mx, my, cv2.INTER_NEAREST, borderValue=0) > 0
    if view.height is not None:
        h = cv2.remap(np.nan_to_num(view.height, nan=-1.0).astype(np.float32), mx, my, cv2.INTER_NEAREST,
                      borderValue=-1.0)
        seen &= np.abs(h - height) < level
    return rgb, seen


def _colours(a: TopView, polygon_a: np.ndarray, a_height: float, b: TopView, transform: np.ndarray,
             b_height: float, level: float) -> tuple[float, float]:
    """(chroma distance, grey correlation) of face A and what B shows where ``transform`` puts it."""
    res = a.canvas.resolution
    lo, hi = polygon_a.min(0), polygon_a.max(0)
    gx, gy = np.meshgrid(np.arange(lo[0], hi[0] + res / 2, res), np.arange(hi[1], lo[1] - res / 2, -res))
    if gx.shape[0] < 4 or gx.shape[1] < 4:
        return float("inf"), 0.0
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    inside = np.zeros(gx.shape, np.uint8)
    cv2.fillPoly(inside, [np.round((polygon_a - [lo[0], hi[1]]) / [res, -res]).astype(np.int32)], 1)
    a_rgb, a_seen = _lookup(a, pts, a_height, gx.shape, level)
    b_rgb, b_seen = _lookup(b, apply(transform, pts), b_height, gx.shape, level)
    valid = (inside > 0) & a_seen & b_seen
    if valid.sum() < 16:
        return float("inf"), 0.0
    la = cv2.cvtColor(a_rgb, cv2.COLOR_RGB2LAB)[valid][:, 1:].astype(np.float32).mean(0)
    lb = cv2.cvtColor(b_rgb, cv2.COLOR_RGB2LAB)[valid][:, 1:].astype(np.float32).mean(0)
    ga = cv2.cvtColor(a_rgb, cv2.COLOR_RGB2GRAY)[valid].astype(np.float32)
    gb = cv2.cvtColor(b_rgb, cv2.COLOR_RGB2GRAY)[valid].astype(np.float32)
    return float(np.linalg.norm(la - lb)), correlation(ga, gb)


def face_likeness(a: TopView, polygon_a: np.ndarray, a_height: float, b: TopView, polygon_b: np.ndarray,
                  transform: np.ndarray, b_height: float, radius: float = 0.003, level: float = 0.004) -> FaceLikeness:
    """How alike face A (``polygon_a`` in view ``a``, true table metres, top at ``a_height``) and
    face B (``polygon_b`` in view ``b``, top at ``b_height``) are, ``transform`` (3x3) taking
    A's table positions to B's: see the module docstring. ``radius`` is how far from where
    the transform puts it a feature's match may lie; ``level`` how far from a top's height
    the surface may be and still count as that top (with depth)."""
    # the features well inside both faces: not at an edge, nor where the other face does not reach
    fa, fb = face_features(a, polygon_a, a_height), face_features(b, polygon_b, b_height)
    inset = 2 * radius
    if len(fa):
        fa = fa.subset(inside(polygon_a, fa.xy, inset) & inside(polygon_b, apply(transform, fa.xy), inset))
    if len(fb):
        fb = fb.subset(inside(polygon_b, fb.xy, inset) & inside(polygon_a, apply(np.linalg.inv(transform), fb.xy), inset))
    share, n = feature_share(fa, fb, transform, radius)
    chroma, ncc = _colours(a, np.asarray(polygon_a, float), a_height, b, transform, b_height, level)
    return FaceLikeness(share, n, chroma, ncc)


def moved(pick_centre: np.ndarray, place_centre: np.ndarray, rotation: float) -> np.ndarray:
    """3x3 table transform of a pick and place: turn by ``rotation`` about the pick, then move to the place."""
    c, s = np.cos(rotation), np.sin(rotation)
    R = np.array([[c, -s], [s, c]])
    t = np.asarray(place_centre, float) - R @ np.asarray(pick_centre, float)
    return np.array([[c, -s, t[0]], [s, c, t[1]], [0.0, 0.0, 1.0]])


__all__ = ["FaceLikeness", "face_features", "face_likeness", "feature_share", "inside", "moved"]

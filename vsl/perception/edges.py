"""A flat thing's footprint from its edges, not from where the pre/post difference passes a
threshold (without depth).

The changed region's boundary is where the difference passes
:attr:`vsl.perception.change.ChangeParams.colour_threshold`. That is not where the thing's edge
is: a border printed near the table's colour falls short of the threshold, and a shadow cast
beside the thing passes it. Both move the region's rectangle by a pixel or more, and not by the
same on every side: a printed card 75 mm long was found 70.6 mm long and 2.3 mm off centre.

Here each side of the region's rectangle is looked for again, along profiles across it, in the
two views' difference beyond brightness (:func:`vsl.perception.shadows.beyond_brightness`): a shadow darkens the table and
leaves its colour, so the shadow's table differs from the table by nothing, and a thing does not
(a thing that differs from the table by its brightness alone cannot be told from a shadow, and
keeps its region). The edge is where a profile crosses halfway up its first step, the first step
above the table's level (a border printed round the thing is the first step, its print within
the second). That halfway point does not move when the edge is blurred, whatever its contrast
(:func:`vsl.camera.markers.refine_corners` finds a marker's edges the same way). A side whose
profiles have too little contrast keeps its line; the rectangle is kept as it was where a corner
would move farther than the profiles reach.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from vsl.perception.footprints import Footprint, rect_footprint
from vsl.perception.shadows import beyond_brightness
from vsl.perception.view import TopView


@dataclass(frozen=True)
class EdgeParams:
    reach_px: float = 8.0  # each side is looked for this far (canvas pixels) beyond the region's ...
    depth_px: float = 8.0  # ... and this far within (where a shadow the region took in may end)
    samples: int = 11  # profiles across each side, between its ends' fifths
    min_contrast: float = 20.0  # grey levels above a profile's outside where the thing begins ...
    step_samples: int = 6  # ... and its edge's level the highest within this many samples (1.5 px) on
    min_profiles: int = 6  # a side with fewer profiles that cross keeps its old line
    same_step: float = 0.5  # sides whose steps are lower than this share of another's see another edge


def _profiles(pre: TopView, post: TopView, pts: np.ndarray) -> np.ndarray:
    """The two views' colour difference beyond brightness (:func:`beyond_brightness`) at canvas points
    ``pts`` (..., 2)."""
    x, y = pts[..., 0].astype(np.float32), pts[..., 1].astype(np.float32)
    a, b = (cv2.remap(v.rgb, x, y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE).astype(np.float32)
            for v in (pre, post))
    return beyond_brightness(a, b)


def _crossings(pre: TopView, post: TopView, a: np.ndarray, b: np.ndarray, n: np.ndarray,
               params: EdgeParams, contrast: float) -> tuple[np.ndarray, float]:
    """Where profiles across side ``a``-``b`` (``n`` its outward normal), from outside in, cross
    halfway up the first step that rises ``contrast`` above their outside: (k, 2) canvas
    points, one per profile that has such a step, and the steps' median height. The first step
    is the thing's own edge: a border printed round the thing is a step before its print's."""
    t = np.linspace(0.2, 0.8, params.samples)
    s = np.arange(params.reach_px, -params.depth_px - 1e-9, -0.25)  # from outside in
    base = a[None, :] + t[:, None] * (b - a)[None, :]
    prof = _profiles(pre, post, base[:, None, :] + s[None, :, None] * n[None, None, :])
    k = 4  # a pixel's samples
    outside = prof[:, :k].mean(axis=1)
    found, heights = [], []
    for j in range(len(t)):
        rise = np.nonzero(prof[j] >= outside[j] + contrast)[0]
        if not len(rise) or rise[0] == 0:
            continue
        top = float(prof[j, rise[0]:rise[0] + params.step_samples].max())  # the outermost step's own level
        half = (outside[j] + top) / 2
        q = int(np.nonzero(prof[j] >= half)[0][0])
        if q == 0:
            continue
        f = (half - prof[j, q - 1]) / max(prof[j, q] - prof[j, q - 1], 1e-6)
        found.append(base[j] + (s[q - 1] + f * (s[q] - s[q - 1])) * n)
        heights.append(top - outside[j])
    return np.array(found).reshape(-1, 2), float(np.median(heights)) if heights else 0.0


def _turn(points: np.ndarray, d: np.ndarray) -> tuple[float, float]:
    """How far (radians) the line through ``points`` is turned from direction ``d``, the points
    farthest from a first fit left out of the second, and how far (px, the root mean square)
    the points kept lie from it."""
    for _ in range(2):
        mean = points.mean(axis=0)
        _, _, vt = np.linalg.svd(points - mean)
        off = np.abs((points - mean) @ np.array([-vt[0][1], vt[0][0]]))
        keep = off <= max(0.5, float(np.median(off)) * 3)
        if keep.all() or keep.sum() < 3:
            break
        points = points[keep]
    u = vt[0] if np.dot(vt[0], d) >= 0 else -vt[0]
    return float(np.arctan2(d[0] * u[1] - d[1] * u[0], np.dot(d, u))), float(np.sqrt(np.mean(off[keep] ** 2)))


def edge_footprint(f: Footprint, view: TopView, pre: TopView, post: TopView, params: EdgeParams | None = None
                   ) -> Footprint:
    """``f``, a flat thing's rectangle seen in ``view`` (``pre`` or ``post``, the operation's two
    views), with each side moved to where the thing's edge crosses halfway in the two views'
    difference beyond brightness; see the module docstring.

    The rectangle turns by the sides' turns (their weighted median: each side's weighed by its
    crossings, its length squared, and how straight its crossings lie; a side crossed now at a
    border's edge and now at the print's within it is not straight), and each side then lies at
    the median of its crossings: a few profiles that meet the thing's print, or what lies beside
    it, move neither."""
    params = params or EdgeParams()
    tops = np.full(4, f.top)
    corners = view.to_pixels(view.plane_xy(np.asarray(f.polygon, float), tops))
    centre = corners.mean(axis=0)
    frames = []
    for i in range(4):
        a, b = corners[i], corners[(i + 1) % 4]
        d = (b - a) / np.linalg.norm(b - a)
        n = np.array([d[1], -d[0]])
        frames.append((a, b, d, n if np.dot((a + b) / 2 - centre, n) > 0 else -n))  # n outward
    contrast = params.min_contrast
    for _ in range(2):
        seen = [_crossings(pre, post, a, b, n, params, contrast) for a, b, _, n in frames]
        steps = [h for c, h in seen if len(c) >= params.min_profiles]
        # a faint border that some sides see and others do not is not the edge all round: the
        # step all of them see (the print's) is
        if not steps or min(steps) >= params.same_step * max(steps) or len(steps) < len(seen):
            break
        contrast = (min(steps) + max(steps)) / 2
    sides = [(*fr, c) for fr, (c, _) in zip(frames, seen)]
    measured = [(len(c) * float(np.linalg.norm(b - a)) ** 2, *_turn(c, d)) for a, b, d, n, c in sides
                if len(c) >= params.min_profiles]
    if not measured:
        return f
    order = sorted(measured, key=lambda m: m[1])  # by turn; weighed by how much of a side and how straight
    weights = np.cumsum([w / (spread ** 2 + 0.1) for w, _, spread in order])
    turn = order[int(np.searchsorted(weights, weights[-1] / 2))][1]
    c, s = np.cos(turn), np.sin(turn)
    rot = np.array([[c, -s], [s, c]])
    offsets, normals = [], []
    for a, b, _, n, crossed in sides:
        n = rot @ n
        offsets.append(float(np.median((crossed - centre) @ n)) if len(crossed) >= params.min_profiles
                       else float(np.dot((a + b) / 2 - centre, n)))
        normals.append(n)
    out = []
    for i in range(4):  # corner i is where side i-1 meets side i: x . n_j = offset_j for both
        m = np.array([normals[i - 1], normals[i]])
        if abs(np.linalg.det(m)) < 1e-6:
            return f
        out.append(centre + np.linalg.solve(m, [offsets[i - 1], offsets[i]]))
    refined = np.array(out)
    if np.linalg.norm(refined - corners, axis=1).max() > 1.5 * max(params.reach_px, params.depth_px):
        return f
    # (the sides share one turn, and the canvas and the parallax keep angles: a rectangle)
    true = view.true_xy(view.to_table(refined), tops)
    return rect_footprint(true, f.top)


__all__ = ["EdgeParams", "edge_footprint"]

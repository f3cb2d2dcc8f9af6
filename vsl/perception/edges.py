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
keeps its region). The edge is where a profile crosses halfway up its first step: the first that
rises above the table's level by six times the difference's noise there (a border printed near
the table's colour is faint, and a fixed contrast finds it on some sides and not others), and a
border printed round the thing is the first step, its print within the second. That halfway point does not move when the edge is blurred, whatever its contrast
(:func:`vsl.camera.markers.refine_corners` finds a marker's edges the same way). A side whose
profiles have too little contrast keeps its line; the rectangle is kept as it was where a corner
would move farther than the profiles reach.

The rectangle found is the thing's outline: the top's sides that face away from the nadir, the
base's that face it. :func:`flat_thickness` says how thick a flat thing is from its outlines at
the pick and the place (what the side scan and the outline fit cannot tell apart from flat is a
few millimetres, and a few millimetres move a top far from the nadir by as many pixels), and
:meth:`RectangleSeen.top_corners` where its top is.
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
    min_contrast: float = 8.0  # grey levels above a profile's outside where the thing begins, at least ...
    noise_sigmas: float = 6.0  # ... and so many times the noise of the difference outside the thing ...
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


PIXEL = 4  # samples of a profile to a pixel (they are a quarter pixel apart)


def _outward_sides(corners: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """Each side of a rectangle's corners (4, 2; in order round it): its ends ``a``, ``b``, its
    direction ``d`` and its outward normal ``n``."""
    centre = corners.mean(axis=0)
    out = []
    for i in range(4):
        a, b = corners[i], corners[(i + 1) % 4]
        d = (b - a) / np.linalg.norm(b - a)
        n = np.array([d[1], -d[0]])
        out.append((a, b, d, n if np.dot((a + b) / 2 - centre, n) > 0 else -n))
    return out


def _sampled(pre: TopView, post: TopView, a: np.ndarray, b: np.ndarray, n: np.ndarray, params: EdgeParams
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Profiles across side ``a``-``b`` (``n`` its outward normal), from outside in: their
    points on the side (k, 2), the offsets sampled along ``n`` (m,), and the two views'
    difference beyond brightness there (k, m)."""
    t = np.linspace(0.2, 0.8, params.samples)
    s = np.arange(params.reach_px, -params.depth_px - 1e-9, -1.0 / PIXEL)  # from outside in
    base = a[None, :] + t[:, None] * (b - a)[None, :]
    return base, s, _profiles(pre, post, base[:, None, :] + s[None, :, None] * n[None, None, :])


def _crossings(base: np.ndarray, s: np.ndarray, prof: np.ndarray, n: np.ndarray, params: EdgeParams,
               contrast: float) -> tuple[np.ndarray, float]:
    """Where profiles (:func:`_sampled`) across a side (``n`` its outward normal) cross halfway up
    the first step that rises ``contrast`` above their outside: (k, 2) canvas points, one per
    profile that has such a step, and the steps' median height. The first step is the thing's
    own edge: a border printed round the thing is a step before its print's."""
    outside = prof[:, :PIXEL].mean(axis=1)
    found, heights = [], []
    for j in range(len(base)):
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


def _outside_noise(profiles: list[np.ndarray]) -> float:
    """How much the difference beyond brightness varies (a robust standard deviation) along the
    profiles' outermost pixel, round all four sides: the camera's noise, and what is left of the
    table's texture where the two views do not lie exactly on one another."""
    rows = [prof[:, :PIXEL] - prof[:, :PIXEL].mean(axis=1, keepdims=True) for prof in profiles]
    dev = np.concatenate([r.ravel() for r in rows])
    return float(1.4826 * np.median(np.abs(dev - np.median(dev))))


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


def edge_rectangle(f: Footprint, view: TopView, pre: TopView, post: TopView, params: EdgeParams | None = None
                   ) -> np.ndarray | None:
    """The corners (4, 2; canvas pixels, in order round it) of ``f``, a flat thing's rectangle
    seen in ``view`` (``pre`` or ``post``, the operation's two views), with each side moved to
    where the thing's edge crosses halfway in the two views' difference beyond brightness (see
    the module docstring); None where the region's rectangle is kept.

    The rectangle turns by the sides' turns (their weighted median: each side's weighed by its
    crossings, its length squared, and how straight its crossings lie; a side crossed now at a
    border's edge and now at the print's within it is not straight), and each side then lies at
    the median of its crossings: a few profiles that meet the thing's print, or what lies beside
    it, move neither."""
    params = params or EdgeParams()
    tops = np.full(4, f.top)
    corners = view.to_pixels(view.plane_xy(np.asarray(f.polygon, float), tops))
    centre = corners.mean(axis=0)
    frames = _outward_sides(corners)
    sampled = [_sampled(pre, post, a, b, n, params) for a, b, _, n in frames]
    contrast = max(params.min_contrast, params.noise_sigmas * _outside_noise([prof for *_, prof in sampled]))
    for _ in range(2):
        seen = [_crossings(*samples, n, params, contrast) for samples, (*_, n) in zip(sampled, frames)]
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
        return None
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
    refined = _meet(centre, normals, offsets)
    if refined is None or np.linalg.norm(refined - corners, axis=1).max() > 1.5 * max(params.reach_px, params.depth_px):
        return None
    return refined


def _meet(centre: np.ndarray, normals: list[np.ndarray], offsets: list[float]) -> np.ndarray | None:
    """The corners where consecutive sides ``x . n_i = offset_i`` (``x`` from ``centre``) meet:
    corner i where side i-1 meets side i; None where two are parallel."""
    out = []
    for i in range(4):
        m = np.array([normals[i - 1], normals[i]])
        if abs(np.linalg.det(m)) < 1e-6:
            return None
        out.append(centre + np.linalg.solve(m, [offsets[i - 1], offsets[i]]))
    return np.array(out)


def edge_footprint(f: Footprint, view: TopView, pre: TopView, post: TopView, params: EdgeParams | None = None
                   ) -> Footprint:
    """``f`` with its sides where :func:`edge_rectangle` finds them, its top where ``f``'s is (``f``
    where that keeps the region's rectangle)."""
    corners = edge_rectangle(f, view, pre, post, params)
    return f if corners is None else footprint_at(view, corners, f.top)


def footprint_at(view: TopView, corners: np.ndarray, top: float) -> Footprint:
    """The footprint of a rectangle's corners (canvas pixels of ``view``) seen at height ``top``."""
    # (the sides share one turn, and the canvas and the parallax keep angles: a rectangle)
    return rect_footprint(view.true_xy(view.to_table(corners), np.full(4, top)), top)


@dataclass(frozen=True)
class RectangleSeen:
    """A flat thing's outline in one view: its rectangle's corners (4, 2; canvas pixels, in
    order round it), the nadir's pixel and the camera's height (m) in that view, and how high
    the thing's base lies (m)."""

    corners: np.ndarray
    nadir: np.ndarray
    height: float
    support: float = 0.0

    @classmethod
    def of(cls, view: TopView, corners: np.ndarray, support: float = 0.0) -> "RectangleSeen | None":
        """In ``view``; None without the camera's pose."""
        if view.camera is None:
            return None
        return cls(np.asarray(corners, float), view.to_pixels(view.camera.nadir.reshape(1, 2))[0],
                   float(view.camera.height), support)

    def _sides(self) -> list[tuple[np.ndarray, float]]:
        """Each side's outward normal ``m`` and offset ``o`` (``x . m = o``)."""
        return [(n, float(np.dot(n, (a + b) / 2))) for a, b, _, n in _outward_sides(self.corners)]

    def top_sides(self, thickness: float) -> list[tuple[np.ndarray, float]]:
        """The sides of the top face of a thing this thick whose outline this is. Seen on the
        table plane, the top is the base scaled about the nadir by ``(H - s) / (H - s - t)``;
        the outline runs along the top's sides that face away from the nadir and the base's
        that face it (between those and the top lies the side face the camera sees)."""
        k = (self.height - self.support) / max(self.height - self.support - thickness, 1e-6)
        out = []
        for m, o in self._sides():
            e = o - float(np.dot(m, self.nadir))  # how far beyond the nadir the side lies
            out.append((m, float(np.dot(m, self.nadir)) + (e if e > 0 else k * e)))
        return out

    def top_corners(self, thickness: float) -> np.ndarray:
        """The corners of :meth:`top_sides` (canvas pixels)."""
        centre = self.corners.mean(axis=0)
        sides = self.top_sides(thickness)
        met = _meet(centre, [m for m, _ in sides], [o - float(np.dot(m, centre)) for m, o in sides])
        return self.corners if met is None else met


def flat_thickness(pick: RectangleSeen, place: RectangleSeen, motion: np.ndarray, max_thickness: float,
                   step: float = 0.00025, slack_px: float = 0.1, slack_share: float = 0.25) -> float | None:
    """How thick a flat thing is, from its outlines at the pick and the place and how its
    features moved (``motion``, the (2, 3) similarity from pick to place, canvas pixels): the
    thickness whose top faces (:meth:`RectangleSeen.top_sides`) the motion takes one onto the
    other best, side by side (the root mean square of how far each moved side misses the place's
    at its middle), from 0 to ``max_thickness`` by ``step``; of those that do so as well, to
    ``slack_px`` or ``slack_share`` of the best's miss where that is more, the thinnest (a thing
    flat explains as well is flat: where the pick and the place lie alike about the nadir, the
    misses hardly change with the thickness, and the best is noise). None where the best is the
    thickest tried: not a flat thing's outline."""
    r, d = motion[:, :2], motion[:, 2]
    scale = float(np.sqrt(abs(np.linalg.det(r))))
    centre = place.corners.mean(axis=0)
    ts = np.arange(0.0, max_thickness + 1e-9, step)
    misses = []
    for t in ts:
        there = place.top_sides(float(t))
        miss = []
        for m, o in pick.top_sides(float(t)):
            m2 = r @ m / scale
            o2 = scale * o + float(np.dot(m2, d))  # the side x . m = o, moved
            mq, oq = max(there, key=lambda side: float(np.dot(side[0], m2)))
            middle = centre + (oq - float(np.dot(mq, centre))) * mq  # the place's side where it meets its normal
            miss.append(float(np.dot(m2, middle)) - o2)
        misses.append(float(np.sqrt(np.mean(np.square(miss)))))
    best = int(np.argmin(misses))
    if best == len(ts) - 1:
        return None
    level = misses[best] + max(slack_px, slack_share * misses[best])
    return float(ts[next(i for i, m in enumerate(misses) if m <= level)])


__all__ = ["EdgeParams", "RectangleSeen", "edge_footprint", "edge_rectangle", "flat_thickness", "footprint_at"]

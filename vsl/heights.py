"""Heights without depth: how tall things are, and how high their tops lie, from colour images
and the demonstration's own sequence.

A camera without depth still sees height in two ways:

* **The side facing the camera.** Seen on the table plane, a thing of height ``t`` standing
  on a surface at ``s`` shows its base edge where the base is and its top edge farther from
  the nadir ``n`` (the point of the table under the camera), scaled about ``n`` by
  ``k = (H - s) / (H - s - t)`` (``H`` the camera's height). Between the two lies the side
  face. It scans the changed region's near boundary (the part that faces the
  nadir) outwards along the rays from ``n`` and finds the base edge and, after the side
  face, the next edge of the image: the top's. Its ratio of distances from ``n`` is ``k``
  (:func:`side_seen`). A pattern inside the top (a frame) shows such an edge too; a side's
  grows with the distance from ``n``, a pattern's does not, and the far side, where the top
  hides the side, shows the pattern but no side.
  Near the nadir the side is too short to see (a few pixels): then there is no answer.
* **The top's scale.** A flat top at height ``h`` is seen on the table plane scaled about
  ``n`` by ``H / (H - h)``; moved from a top at ``h1`` to one at ``h2`` its features are
  scaled by ``(H - h1) / (H - h2)`` (:func:`similarity_scale`).

:func:`resolve_heights` goes through the demonstration in order and keeps a ledger of the
tops it knows: a thing put somewhere rests on the highest known top there (else the table);
a thing picked where one was put is that one; a thing picked from where none was put is
as high as its features' scale says, and what it leaves behind (its support) is known from
then on. That is how a stack's order comes from the demonstration's operations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import cv2
import numpy as np

from vsl.footprints import Footprint, face_footprint
from vsl.geometry import wrap_angle
from vsl.view import Features, TopView

if TYPE_CHECKING:
    from vsl.learning import LearnParams, OperationParts


@dataclass(frozen=True)
class HeightParams:
    scan_from: float = -0.012  # the near boundary is scanned from this far inside the table ... (m of height)
    scan_to: float = 0.25  # ... up to a side this tall (m)
    scan_step: float = 0.001
    min_side_px: float = 3.0  # a side face shorter than this on the canvas is not seen
    valley: float = 0.45  # past the base edge the edge strength falls below this share of it ...
    rise: float = 0.3  # ... and the top edge is the first local maximum above this share
    near_cos: float = 0.6  # boundary points whose outward normal faces the nadir this squarely
    min_points: int = 8  # so many near boundary points are needed
    texture: float = 0.85  # ... and an edge this strong as far inside the far side is the top's pattern
    tell_px: float = 2.5  # two views tell a side from a pattern where the two differ by this many pixels
    side_colour: float = 50.0  # a side differs from the top by this much colour (RGB distance) ...
    min_pairs: int = 6  # so many matched features say the top's scale
    table_colour: float = 40.0  # a pixel this close (RGB distance) to the view's commonest colour is the table's ...
    table_share: float = 0.6  # ... and a picked thing left the table where this share of its region is
    overlap: float = 0.3  # a region covering this share of a known top's region rests on it
    min_support: float = 0.012  # a thing picked this high above the table (and half its thickness) rested on something (m)


def _sample(img: np.ndarray, pts: np.ndarray) -> np.ndarray:
    return cv2.remap(img, pts[:, 0].astype(np.float32)[None], pts[:, 1].astype(np.float32)[None],
                     cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)[0]


def _near_boundary(mask: np.ndarray, nadir: np.ndarray, params: HeightParams) -> tuple[np.ndarray, ...]:
    """The region's boundary points whose outward normal faces the nadir and those normals, and
    the same of those facing away from it."""
    cnts, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    empty = np.zeros((0, 2))
    if not cnts:
        return empty, empty, empty, empty
    c = max(cnts, key=len).reshape(-1, 2).astype(float)
    if len(c) < 8:
        return empty, empty, empty, empty
    tang = np.roll(c, -3, 0) - np.roll(c, 3, 0)
    nrm = np.stack([tang[:, 1], -tang[:, 0]], 1)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True) + 1e-9
    if np.mean(np.sum(nrm * (c - c.mean(0)), 1)) < 0:
        nrm = -nrm
    u = c - nadir
    u /= np.linalg.norm(u, axis=1, keepdims=True) + 1e-9
    facing = np.sum(nrm * u, 1)
    near, far = facing < -params.near_cos, facing > params.near_cos
    return c[near], nrm[near], c[far], nrm[far]


@dataclass(frozen=True)
class SideSeen:
    """What the near side of a region shows: ``ratio`` (``k``, the distances from the nadir of
    the top's edge over the base's), how far inside
    the top's edge lies and how far the region is from the nadir (canvas pixels), and how
    strong an edge is as far inside the far side, against the top's edge (``far``): where the
    top hides the side, an edge there is the top's own pattern, such as a frame."""

    ratio: float
    inset: float
    distance: float
    far: float
    band: float = 0.0


def side_seen(view: TopView, mask: np.ndarray, params: HeightParams | None = None) -> SideSeen | None:
    """What a region's near side shows (see the module docstring and :class:`SideSeen`); None
    where no side could be seen (too near the nadir)."""
    params = params or HeightParams()
    if view.camera is None or not mask.any():
        return None
    rr, cc = np.nonzero(mask)
    pad = 8 + int(params.scan_to / params.scan_step)
    r0, c0 = max(rr.min() - pad, 0), max(cc.min() - pad, 0)
    r1, c1 = min(rr.max() + pad, mask.shape[0]), min(cc.max() + pad, mask.shape[1])
    nadir = view.to_pixels(view.camera.nadir[None])[0] - [c0, r0]
    b, nrm, bf, nf = _near_boundary(mask[r0:r1, c0:c1], nadir, params)
    if len(b) < params.min_points:
        return None
    rgb = cv2.GaussianBlur(view.rgb[r0:r1, c0:c1].astype(np.float32), (0, 0), 1.0)
    grads = [(cv2.Sobel(rgb[..., i], cv2.CV_32F, 1, 0, ksize=3), cv2.Sobel(rgb[..., i], cv2.CV_32F, 0, 1, ksize=3))
             for i in range(3)]
    H = view.camera.height
    hs = np.arange(params.scan_from, min(params.scan_to, 0.8 * H), params.scan_step)
    ks = H / (H - hs)
    dist = np.linalg.norm(b - nadir, axis=1)
    def edge(q: np.ndarray, n: np.ndarray) -> float:
        return float(np.mean(np.sqrt(sum((_sample(gx, q) * n[:, 0] + _sample(gy, q) * n[:, 1]) ** 2
                                         for gx, gy in grads))))

    score = np.array([edge(nadir + k * (b - nadir), nrm) for k in ks])
    base = int(np.argmax(np.where(np.abs(hs) <= 4 * params.scan_step + 1e-9, score, -1.0)))
    # past the base edge: the side face (flat), then the top's edge
    after = np.flatnonzero((np.arange(len(hs)) > base) & (score < params.valley * score[base]))
    if not len(after):
        return None
    j = int(after[0])
    while j + 1 < len(hs) and score[j + 1] <= score[j]:  # down to the side face's least edge
        j += 1
    while j + 1 < len(hs) and score[j + 1] >= score[j]:  # up to the next edge: the top's
        j += 1
    r = float(np.median(dist))
    if j >= len(hs) - 1 or score[j] < params.rise * score[base]:
        return None
    ratio = _peak_k(hs, score, j, H) / _peak_k(hs, score, base, H)
    inset = float(np.median((ratio - 1) * dist))
    if inset < params.min_side_px:
        return None
    far = max((edge(bf - d * nf, nf) for d in inset + np.arange(-1.0, 1.5, 0.5) if d >= 2.5), default=0.0) \
        if len(bf) >= params.min_points else 0.0
    # the side's own colour, against the top's as far inside the far side
    mid = np.linspace(0.3, 0.7, 5)
    near_px = np.concatenate([nadir + (1 + f * (ratio - 1)) * (b - nadir) for f in mid])
    far_px = np.concatenate([bf - f * inset * nf for f in mid]) if len(bf) else near_px
    colour = lambda q: np.stack([_sample(rgb[..., i].copy(), q) for i in range(3)], 1).mean(0)
    band = float(np.linalg.norm(colour(near_px) - colour(far_px)))
    return SideSeen(float(ratio), inset, r, far / score[j], band)


def shows_table(view: TopView, mask: np.ndarray, params: HeightParams) -> bool:
    """Whether a view shows the table inside ``mask`` (what was under a picked thing): most of
    its pixels have the colour of most of the view."""
    rgb = view.rgb[view.valid]
    table = np.median(rgb[:: max(1, len(rgb) // 20000)], axis=0)
    inner = cv2.erode(mask.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    inside = view.rgb[inner & view.valid].astype(float)
    if not len(inside):
        return True
    return float(np.mean(np.linalg.norm(inside - table, axis=1) < params.table_colour)) >= params.table_share


def _peak_k(hs: np.ndarray, score: np.ndarray, j: int, H: float) -> float:
    """The scale about the nadir of an edge whose strength peaks at sample ``j``, placed between
    samples by the parabola through it and its neighbours."""
    h = hs[j]
    if 0 < j < len(hs) - 1:
        a, b, c = score[j - 1], score[j], score[j + 1]
        den = a - 2 * b + c
        if den < 0:
            h = hs[j] + 0.5 * (a - c) / den * (hs[1] - hs[0])
    return H / (H - h)


def similarity_scale(a: np.ndarray, b: np.ndarray) -> float:
    """The scale of the least-squares similarity taking points ``a`` to ``b`` (Umeyama)."""
    a0, b0 = a - a.mean(0), b - b.mean(0)
    d = np.linalg.svd(b0.T @ a0 / len(a), compute_uv=False)
    var = float((a0 ** 2).sum(1).mean())
    return float(d.sum() / var) if var > 0 else 1.0


def similarity_turn(a: np.ndarray, b: np.ndarray) -> float:
    """The angle of the least-squares similarity taking points ``a`` to ``b`` (radians)."""
    a0, b0 = a - a.mean(0), b - b.mean(0)
    return math.atan2(float(np.sum(a0[:, 0] * b0[:, 1] - a0[:, 1] * b0[:, 0])), float(np.sum(a0 * b0)))


def top_face_mask(view: TopView, mask: np.ndarray, ratio: float) -> np.ndarray:
    """The part of a changed region that is the top face, for a side of ``ratio``: the region
    and the region scaled about the nadir by ``ratio`` (where the top's near edge lies) overlap
    there."""
    if view.camera is None or ratio <= 1.0:
        return mask
    n = view.to_pixels(view.camera.nadir[None])[0]
    m = np.array([[ratio, 0, n[0] * (1 - ratio)], [0, ratio, n[1] * (1 - ratio)]], np.float32)
    scaled = cv2.warpAffine(mask.astype(np.uint8), m, (mask.shape[1], mask.shape[0]), flags=cv2.INTER_NEAREST) > 0
    face = mask & scaled
    return face if face.sum() >= 0.2 * mask.sum() else mask


def at_height(view: TopView, feats: Features, height: float) -> Features:
    """Features of a view without depth taken to lie in the plane z = ``height``: where they
    truly are then (with depth, each already is where its own height puts it)."""
    if view.height is not None or view.camera is None or not len(feats) or height == 0.0:
        return feats
    at = np.full(len(feats), float(height))
    return Features(view.true_xy(feats.xy, at), feats.descriptors, feats.size, at, feats.angle)


@dataclass(frozen=True, eq=False)
class OperationImages:
    """What :func:`resolve_heights` needs of one demonstrated operation."""

    pre: TopView
    post: TopView
    pick_mask: np.ndarray
    place_mask: np.ndarray
    matches: tuple[np.ndarray, np.ndarray]  # the object's features at the pick and at the place (table plane)


@dataclass(frozen=True)
class OperationHeights:
    thickness: float
    pick_top: float
    place_top: float

    def ratio(self, camera_height: float, top: float) -> float:
        """The side's ratio of a thing of this thickness with its top at ``top``."""
        return (camera_height - top + self.thickness) / (camera_height - top)


def _overlap(a: np.ndarray, b: np.ndarray) -> float:
    """The share of the smaller of two masks that the other covers."""
    inter = np.count_nonzero(a & b)
    return inter / max(1, min(np.count_nonzero(a), np.count_nonzero(b)))


def _objects(ops: list[OperationImages], params: HeightParams) -> list[int]:
    """Which operations move the same thing: an operation picking where an earlier one put a
    thing (not moved since) moves that thing. Returns one object number per operation."""
    obj: list[int] = []
    where: dict[int, np.ndarray] = {}  # object -> the mask of where it was put last
    for i, op in enumerate(ops):
        same = [o for o, m in where.items() if _overlap(op.pick_mask, m) >= params.overlap]
        o = same[-1] if same else i
        obj.append(o)
        where.pop(o, None)
        where[o] = op.place_mask
    return obj


@dataclass(eq=False)
class _Top:
    """A top the demonstration has shown: where (a canvas mask), how high, whose (None: a
    thing under one that was picked), and on what height it rests."""

    mask: np.ndarray
    top: float
    who: int | None
    support: float


def _side(seen: list[SideSeen], params: HeightParams) -> float | None:
    """A thing's thickness over its support's distance below the camera (``1 - 1 / k``) from
    what its views' sides show; 0 for a flat thing; None if the views cannot tell.

    An edge inside the top is a side's only if it lies farther in the farther the view is from
    the nadir (a side's length grows so; a pattern's stays), as two views far enough apart can
    tell, and if the views' side has a colour of its own and the far side, where the top hides
    the side, shows no such edge (:class:`SideSeen`). Views that show an edge that is not a
    side's say the thing is flat (a frame printed on a card); one view alone does not."""
    if not seen:
        return None
    # a pair of views tells if a side's inset and a pattern's differ by enough pixels there
    votes = [abs(b.inset - a.inset * b.distance / a.distance) < abs(b.inset - a.inset)
             for a in seen for b in seen if a.inset * (b.distance / a.distance - 1) >= params.tell_px]
    pattern = bool(votes) and 2 * sum(votes) <= len(votes)
    if not pattern and float(np.median([s.band for s in seen])) >= params.side_colour \
            and float(np.median([s.far for s in seen])) < params.texture:
        # the first edge past the side is the top's; a later one (texture) only makes it taller
        return min(1.0 - 1.0 / s.ratio for s in seen)
    return 0.0 if pattern or len(seen) >= 2 else None


def _thicknesses(ops: list[OperationImages], obj: list[int], H: float, default: float,
                 params: HeightParams) -> dict[int, float]:
    seen: dict[int, list[SideSeen]] = {o: [] for o in obj}
    for op, o in zip(ops, obj):
        for view, mask in ((op.pre, op.pick_mask), (op.post, op.place_mask)):
            s = side_seen(view, mask, params)
            if s is not None:
                seen[o].append(s)
    share = {o: _side(v, params) for o, v in seen.items()}
    thick = {o: H * v for o, v in share.items() if v is not None}  # 0: flat, its top is its support's
    # a thing no view tells of (under the camera) is taken to be like the others
    fallback = float(np.median(list(thick.values()))) if thick else default
    return {o: thick.get(o, fallback) for o in obj}


def resolve_heights(ops: list[OperationImages], camera_height: float, default_thickness: float,
                    params: HeightParams | None = None) -> list[OperationHeights]:
    """Each operation's object thickness and its top's height at the pick and at the place,
    from side faces, the top's scale and the demonstration's order (the module docstring)."""
    params = params or HeightParams()
    H = camera_height
    obj = _objects(ops, params)
    thick = _thicknesses(ops, obj, H, default_thickness, params)
    ledger: list[_Top] = []
    record: list[tuple[int, _Top | None, float | None, _Top]] = []
    for op, o in zip(ops, obj):
        t = thick[o]
        under = [e for e in ledger if e.who != o and _overlap(op.place_mask, e.mask) >= params.overlap]
        base = max(under, key=lambda e: e.top, default=None)
        support = base.top if base is not None else 0.0
        own = [e for e in ledger if e.who == o]
        revealed = [e for e in ledger if e.who is None and _overlap(op.pick_mask, e.mask) >= params.overlap]
        scale = similarity_scale(*op.matches) if len(op.matches[0]) >= params.min_pairs else None
        # (H - pick) / (H - place) is the scale of its top from the pick to the place
        picked: _Top | None = None  # the known top it was picked from
        if own:
            picked = own[-1]
            pick_top = picked.top
            ledger.remove(picked)
        elif revealed:
            picked = revealed[-1]
            pick_top = picked.top
        elif scale is not None and base is not None:
            # put on a thing whose top was taken from its side: the scale from a pick on the
            # table says how high that top really is
            pick_top = None
            top = H - (H - t) / scale - t
            if abs(top - base.top) > params.min_support and top - base.support >= 0.5 * t:
                if base.who is not None:
                    thick[base.who] = top - base.support
                base.top = support = top
        elif scale is not None:
            pick_top = max(t, H - scale * (H - (support + t)))
            if pick_top - t < max(params.min_support, 0.5 * t) or shows_table(op.post, op.pick_mask, params):
                pick_top = None
            else:  # it stood on something: what it left is known from now on
                ledger.append(_Top(op.pick_mask, pick_top - t, None, 0.0))
        else:
            pick_top = None  # on the table
        if not own:  # what was known to show there was this thing's top
            rest = (pick_top if pick_top is not None else t) - t
            ledger = [e for e in ledger if e not in revealed or e.top < rest + params.min_support / 2]
        placed = _Top(op.place_mask, support + t, o, support)
        ledger.append(placed)
        record.append((o, picked, pick_top, placed))
    # a top corrected later (by a scale) holds for every operation that saw it
    return [OperationHeights(float(thick[o]), float(picked.top if picked is not None else
                                                    thick[o] if pick_top is None else pick_top), float(placed.top))
            for o, picked, pick_top, placed in record]


def _axis_near(f: Footprint, yaw: float, params: LearnParams) -> Footprint:
    period = math.pi / 2 if f.size[0] < params.square_aspect * f.size[1] else math.pi  # a square's, or a bar's
    return replace(f, yaw=wrap_angle(f.yaw + period * round((yaw - f.yaw) / period)))


def heights_without_depth(parts: list[OperationParts], pairs: list[tuple[TopView, TopView]],
                          params: LearnParams) -> list[OperationParts]:
    """Learning's operations (:class:`vsl.learning.OperationParts`) without depth: their thickness
    and tops from :func:`resolve_heights`, their footprints those of the top faces, and the
    place's axis (known modulo its symmetry) the closest to how the features turned."""
    H = pairs[0][0].camera.height
    images = [OperationImages(pre, post, p.pick_region.mask, p.place_region.mask, p.pairs)
              for p, (pre, post) in zip(parts, pairs)]
    out = []
    for p, (pre, post), h in zip(parts, pairs, resolve_heights(images, H, params.default_thickness, params.heights)):
        pick = face_footprint(pre, top_face_mask(pre, p.pick_region.mask, h.ratio(H, h.pick_top)), h.pick_top)
        place = face_footprint(post, top_face_mask(post, p.place_region.mask, h.ratio(H, h.place_top)), h.place_top)
        if len(p.pairs[0]) >= params.min_turn_inliers:
            place = _axis_near(place, pick.yaw + similarity_turn(*p.pairs), params)
        out.append(replace(p, pick=pick, place=place, rotation=wrap_angle(place.yaw - pick.yaw),
                           thickness=max(params.min_thickness, h.thickness)))
    return out


__all__ = ["HeightParams", "OperationHeights", "OperationImages", "SideSeen", "at_height", "heights_without_depth",
           "resolve_heights", "side_seen", "similarity_scale", "similarity_turn", "top_face_mask"]

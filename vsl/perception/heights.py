"""Heights without depth: how tall things are, and how high their tops lie, from colour images
and the demonstration's own sequence.

A camera without depth still sees height in two ways:

* **The side facing the camera** (:mod:`vsl.perception.sides`): between the base's edge and the top's,
  farther from the nadir ``n`` (the point of the table under the camera) by a ratio that says
  how tall the thing is.
* **The top's scale.** A flat top at height ``h`` is seen on the table plane scaled about
  ``n`` by ``H / (H - h)``; moved from a top at ``h1`` to one at ``h2`` its features are
  scaled by ``(H - h1) / (H - h2)`` (:func:`similarity_scale`).

:func:`resolve_heights` goes through the demonstration in order and keeps a ledger of the
tops it knows: a thing put somewhere rests on the highest known top there (else the table);
a thing picked where one was put is that one; a thing picked from where none was put is
as high as its features' scale says, and what it leaves behind (its support) is known from
then on, as is what a thing picked from such a known top leaves. That is how a stack's order
comes from the demonstration's operations. A top the ledger sums from thicknesses and one a
scale says are weighed by how well each is known (a sum's errors add up level by level).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from vsl.perception.sides import SideParams, SideSeen, side_seen, side_share
from vsl.perception.view import Features, TopView


@dataclass(frozen=True)
class HeightParams:
    sides: SideParams = field(default_factory=SideParams)
    min_pairs: int = 6  # so many matched features say the top's scale
    table_colour: float = 40.0  # a pixel this close (RGB distance) to the view's commonest colour is the table's ...
    table_share: float = 0.6  # ... and a picked thing left the table where this share of its region is
    overlap: float = 0.3  # a region covering this share of a known top's region rests on it
    min_support: float = 0.012  # picked this high above the table (and half its thickness), it rested on something (m)
    side_sigma: float = 0.006  # a thickness from a side is known to this (m; a pixel 200 px from the nadir: 5 mm)
    guess_sigma: float = 0.05  # a thickness taken for flat, or like the others', is known to this (m)
    scale_sigma: float = 0.008  # a top from its features' scale is known to this (m), and to the scale's own error
    scale_gate: float = 3.0  # a scale's top this many of their sigmas from the ledger's is not the same top's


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


def matched_level(view: TopView, pairs: tuple[np.ndarray, np.ndarray], plane: float,
                  min_pairs: int = 6) -> float | None:
    """Without depth: how high a top matched in the plane z = ``plane`` really is, by the scale of
    its features (demonstration positions, world positions in that plane): a top at ``h`` is
    seen in that plane scaled about the nadir by ``(H - plane) / (H - h)``. None with few pairs."""
    if view.camera is None or len(pairs[0]) < min_pairs:
        return None
    H = view.camera.height
    return float(H - (H - plane) / similarity_scale(*pairs))


def similarity_scale(a: np.ndarray, b: np.ndarray) -> float:
    """The scale of the least-squares similarity taking points ``a`` to ``b`` (Umeyama)."""
    a0, b0 = a - a.mean(0), b - b.mean(0)
    d = np.linalg.svd(b0.T @ a0 / len(a), compute_uv=False)
    var = float((a0 ** 2).sum(1).mean())
    return float(d.sum() / var) if var > 0 else 1.0


def similarity_scale_error(a: np.ndarray, b: np.ndarray) -> float:
    """The standard error of :func:`similarity_scale`, from how far the points miss the fitted
    similarity (few pairs, close together, or matched loosely: a large error)."""
    n = len(a)
    a0, b0 = a - a.mean(0), b - b.mean(0)
    var = float((a0 ** 2).sum())
    if n <= 2 or var <= 0:
        return float("inf")
    s, turn = similarity_scale(a, b), similarity_turn(a, b)
    c, si = math.cos(turn), math.sin(turn)
    fitted = s * a0 @ np.array([[c, si], [-si, c]])
    sigma2 = float(((b0 - fitted) ** 2).sum()) / (2 * n - 4)  # per coordinate; four numbers were fitted
    return math.sqrt(sigma2 / var)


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
    inter = int(np.count_nonzero(a & b))
    return inter / max(1, min(int(np.count_nonzero(a)), int(np.count_nonzero(b))))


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
    var: float = 0.0  # how well the top is known (m^2)


def _thicknesses(ops: list[OperationImages], obj: list[int], H: float, default: float,
                 params: HeightParams) -> tuple[dict[int, float], dict[int, float]]:
    """Each thing's thickness from its views' sides, and how well it is known (a variance, m^2):
    a side measured, to ``side_sigma``; taken for flat or for like the others, to ``guess_sigma``."""
    seen: dict[int, list[SideSeen]] = {o: [] for o in obj}
    for op, o in zip(ops, obj):
        for view, mask in ((op.pre, op.pick_mask), (op.post, op.place_mask)):
            s = side_seen(view, mask, params.sides)
            if s is not None:
                seen[o].append(s)
    share = {o: side_share(v, params.sides) for o, v in seen.items()}
    thick = {o: H * v.share for o, v in share.items() if v.share is not None}  # 0: flat, its top is its support's
    # a thing no view tells of (under the camera) is taken to be like the others
    fallback = float(np.median(list(thick.values()))) if thick else default
    var = {o: (params.side_sigma if share[o].measured else params.guess_sigma) ** 2 for o in obj}
    return {o: thick.get(o, fallback) for o in obj}, var


def resolve_heights(ops: list[OperationImages], camera_height: float, default_thickness: float,
                    params: HeightParams | None = None) -> list[OperationHeights]:
    """Each operation's object thickness and its top's height at the pick and at the place,
    from side faces, the top's scale and the demonstration's order (the module docstring)."""
    params = params or HeightParams()
    H = camera_height
    obj = _objects(ops, params)
    thick, thick_var = _thicknesses(ops, obj, H, default_thickness, params)
    ledger: list[_Top] = []
    record: list[tuple[int, _Top | None, float | None, _Top]] = []
    for op, o in zip(ops, obj):
        t = thick[o]
        under = [e for e in ledger if e.who != o and _overlap(op.place_mask, e.mask) >= params.overlap]
        # (of tops as high, the one put there last: a thing taken for flat lies on what it was put on)
        base = max(reversed(under), key=lambda e: e.top, default=None)
        support = base.top if base is not None else 0.0
        own = [e for e in ledger if e.who == o]
        revealed = [e for e in ledger if e.who is None and _overlap(op.pick_mask, e.mask) >= params.overlap]
        scale = similarity_scale(*op.matches) if len(op.matches[0]) >= params.min_pairs else None
        # how well a top from that scale is known: the scale's own error, at the camera's height, and more
        var_s = params.scale_sigma ** 2 + (H * similarity_scale_error(*op.matches)) ** 2 if scale is not None else 0.0
        # (H - pick) / (H - place) is the scale of its top from the pick to the place
        picked: _Top | None = None  # the known top it was picked from
        if own:
            picked = own[-1]
            pick_top = picked.top
            ledger.remove(picked)
        elif revealed:
            picked = revealed[-1]
            pick_top = picked.top
            if pick_top - t >= max(params.min_support, 0.5 * t):  # it stood on something: that is known now
                ledger.append(_Top(op.pick_mask, pick_top - t, None, 0.0, picked.var + thick_var[o]))
        elif scale is not None and base is not None:
            # put on a thing whose top was taken from its side: the scale from a pick on the
            # table says how high that top is too; the two are weighed by how well each is known
            pick_top = None
            top = H - (H - t) / scale - t
            if top - base.support >= 0.5 * params.min_support and \
                    abs(top - base.top) <= params.scale_gate * math.sqrt(base.var + var_s):
                w = base.var / (base.var + var_s)
                base.top = support = base.top + w * (top - base.top)
                base.var = base.var * var_s / (base.var + var_s)
                if base.who is not None:
                    thick[base.who] = base.top - base.support
        elif scale is not None:
            pick_top = max(t, H - scale * (H - (support + t)))
            if pick_top - t < max(params.min_support, 0.5 * t) or shows_table(op.post, op.pick_mask, params):
                pick_top = None
            else:  # it stood on something: what it left is known from now on
                ledger.append(_Top(op.pick_mask, pick_top - t, None, 0.0, var_s))
        else:
            pick_top = None  # on the table
        if not own:  # what was known to show there was this thing's top
            rest = (pick_top if pick_top is not None else t) - t
            ledger = [e for e in ledger if e not in revealed or e.top < rest + params.min_support / 2]
        placed = _Top(op.place_mask, support + t, o, support, (base.var if base is not None else 0.0)
                      + thick_var[o])
        ledger.append(placed)
        record.append((o, picked, pick_top, placed))
    # a top corrected later (by a scale) holds for every operation that saw it
    return [OperationHeights(float(thick[o]), float(picked.top if picked is not None else
                                                    thick[o] if pick_top is None else pick_top), float(placed.top))
            for o, picked, pick_top, placed in record]


__all__ = ["HeightParams", "OperationHeights", "OperationImages", "at_height",
           "matched_level", "resolve_heights", "similarity_scale", "similarity_turn", "top_face_mask"]

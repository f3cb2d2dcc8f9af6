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

from vsl.perception.outline import OutlineFit, OutlineParams, outline_thickness
from vsl.perception.sides import SideParams, SideSeen, side_seen, side_share
from vsl.perception.similarity import similarity_scale, similarity_scale_error, similarity_turn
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
    guess_sigma: float = 0.05  # a thickness no view tells of (taken for flat, or like the others') is known to this (m)
    scale_sigma: float = 0.008  # a top from its features' scale is known to this (m), and to the scale's own error
    scale_gate: float = 3.0  # a scale's top this many of their sigmas from the ledger's is not the same top's
    outline: OutlineParams = field(default_factory=OutlineParams)
    outline_gate: float = 1.0  # a side and an outline farther apart than this many of both sigmas disagree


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
    thickness_sigma: float = 0.0  # how well the thickness is known (m)
    evidence: str = "nothing"  # what says so (a key of EVIDENCE)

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


@dataclass(frozen=True)
class Thickness:
    """How thick a thing is (``value``, m), how well that is known (``sigma``, a standard
    deviation, m) and what says so (``evidence``, a key of :data:`EVIDENCE`)."""

    value: float
    sigma: float
    evidence: str


EVIDENCE = {
    "depth": "the depth image",
    "side": "its side, seen",
    "outline": "how its outline changed between pick and place",
    "side and outline": "its side, seen, and how its outline changed between pick and place",
    "stack": "the scale of its top on a stack",
    "printed edge": "flat: what looked like a side is printed on it",
    "no side": "flat: its views show no side, where a thing as thick as its outline says would show one",
    "like the others": "nothing seen of its side: taken to be like the things that were seen",
    "nothing": "nothing seen of its side: taken for flat",
    "guess": "a guess: without the camera's intrinsics nothing says how thick",
}


def _outline(ops: list[OperationImages], obj: list[int], params: HeightParams) -> dict[int, Thickness]:
    """Each thing's thickness from how its outline changed between its picks and places
    (:func:`vsl.perception.outline.outline_thickness`), the operations that tell weighed by
    how well each does."""
    fits: dict[int, list[OutlineFit]] = {}
    for op, o in zip(ops, obj):
        fit = outline_thickness(op.pre, op.post, op.pick_mask, op.place_mask, op.matches, params.sides.scan_to,
                                params.outline)
        if fit is not None:
            fits.setdefault(o, []).append(fit)
    out = {}
    for o, fs in fits.items():
        w = np.array([1.0 / max(f.sigma, params.outline.fine_step) ** 2 for f in fs])
        # (a fit that flat explains as well as its best says flat)
        value = np.sum(w * [f.thickness if f.low > 0 else 0.0 for f in fs]) / w.sum()
        out[o] = Thickness(float(value), float(1.0 / math.sqrt(w.sum())), "outline")
    return out


def _thicknesses(ops: list[OperationImages], obj: list[int], H: float, params: HeightParams) -> dict[int, Thickness]:
    """Each thing's thickness, from evidence only: a side its views show (to ``side_sigma``; views
    that show none where one would show say flat as well as that), how its outline changed
    between pick and place, both where they agree (where they do not, the better known of the
    two); flat where that is no farther from flat than it is known to; a thing no view tells of
    is taken to be like those that were seen, or flat, known to ``guess_sigma``."""
    seen: dict[int, list[SideSeen]] = {o: [] for o in obj}
    for op, o in zip(ops, obj):
        for view, mask in ((op.pre, op.pick_mask), (op.post, op.place_mask)):
            s = side_seen(view, mask, params.sides)
            if s is not None:
                seen[o].append(s)
    outline = _outline(ops, obj, params)
    out: dict[int, Thickness] = {}
    for o, views in seen.items():
        share = side_share(views, params.sides)
        side = Thickness(H * share.share, params.side_sigma, "side") if share.measured and share.share else None
        line = outline.get(o)
        if share.blank and line is not None:  # (a blank share is 0, and not measured: no side above)
            # views that show nothing of a side's colour where one would show say flat, as well as a
            # side says a height: weighed against the outline like one (a shadow's rim passes for a side
            # there). A pattern seen where a side would be does not: a checker's squares along a box's
            # edge are one, and a side of the box's colour shows beside them
            side = Thickness(0.0, params.side_sigma, "no side")
        if side is not None and line is not None:
            if abs(side.value - line.value) <= params.outline_gate * (side.sigma + line.sigma):
                w = line.sigma ** 2 / (side.sigma ** 2 + line.sigma ** 2)
                out[o] = Thickness(line.value + w * (side.value - line.value),
                                   side.sigma * line.sigma / math.hypot(side.sigma, line.sigma),
                                   "side and outline" if side.evidence == "side" else "outline")
            else:  # they disagree: the better known says (a side a printed border, or an outline cut short)
                out[o] = line if line.sigma < side.sigma else side
        elif side is not None or line is not None:
            out[o] = side if side is not None else line  # type: ignore[assignment]
        elif share.share == 0.0:
            out[o] = Thickness(0.0, params.guess_sigma, "printed edge")
        if o in out and out[o].value <= out[o].sigma:  # what cannot be told from flat is flat
            out[o] = Thickness(0.0, out[o].sigma, out[o].evidence)
    # a thing no view tells of (under the camera, or moved where it was) is taken to be like the others
    told = [t.value for t in out.values()]
    other = Thickness(float(np.median(told)), params.guess_sigma, "like the others") if told else \
        Thickness(0.0, params.guess_sigma, "nothing")
    return {o: out.get(o, other) for o in obj}


def resolve_heights(ops: list[OperationImages], camera_height: float,
                    params: HeightParams | None = None) -> list[OperationHeights]:
    """Each operation's object thickness and its top's height at the pick and at the place,
    from side faces, the top's scale and the demonstration's order (the module docstring)."""
    params = params or HeightParams()
    H = camera_height
    obj = _objects(ops, params)
    known = _thicknesses(ops, obj, H, params)
    thick = {o: k.value for o, k in known.items()}
    thick_var = {o: k.sigma ** 2 for o, k in known.items()}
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
                    known[base.who] = Thickness(thick[base.who], math.sqrt(base.var), "stack")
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
                                                    thick[o] if pick_top is None else pick_top), float(placed.top),
                             known[o].sigma, known[o].evidence)
            for o, picked, pick_top, placed in record]


__all__ = ["EVIDENCE", "HeightParams", "OperationHeights", "OperationImages", "Thickness", "at_height",
           "matched_level", "resolve_heights", "similarity_scale", "similarity_turn", "top_face_mask"]

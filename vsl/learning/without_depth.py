"""Learning's operations without depth: their thickness and tops from the colour images and the
demonstration's order (:func:`vsl.perception.heights.resolve_heights`), their footprints the top
faces' (a flat thing's from its edges, :func:`flat_footprints`), and how it turned from
those faces (:func:`vsl.learning.turns.object_turn`).
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from vsl.geometry import wrap_angle
from vsl.learning.turns import object_turn
from vsl.perception.edges import RectangleSeen, edge_rectangle, flat_thickness, footprint_at
from vsl.perception.footprints import Footprint, face_footprint
from vsl.perception.heights import OperationHeights, OperationImages, resolve_heights, top_face_mask
from vsl.perception.similarity import similarity_transform, similarity_turn
from vsl.perception.view import TopView

if TYPE_CHECKING:
    from vsl.learning.task.task import LearnParams, OperationParts


def flat_footprints(pick: Footprint, place: Footprint, h: OperationHeights, pre: TopView, post: TopView,
                    pairs: tuple[np.ndarray, np.ndarray], params: LearnParams) -> tuple[Footprint, Footprint]:
    """A flat thing's footprints at the pick and the place from its edges
    (:func:`vsl.perception.edges.edge_rectangle`; the region's where they are not found), their
    tops from how thick the two outlines say it is (:func:`vsl.perception.edges.flat_thickness`)
    where its features say how it moved, else ``h``'s. (Seen far from the nadir, a card's
    millimetre of thickness moves where its top is found by as much.)"""
    corners = [edge_rectangle(f, view, pre, post, params.edges) for f, view in ((pick, pre), (place, post))]
    bases = (h.pick_top - h.thickness, h.place_top - h.thickness)
    seen = [RectangleSeen.of(view, c, base) if c is not None else None
            for view, c, base in zip((pre, post), corners, bases)]
    t = None
    if seen[0] is not None and seen[1] is not None and len(pairs[0]) >= params.min_turn_inliers:
        motion, _ = similarity_transform(pre.to_pixels(pairs[0]), post.to_pixels(pairs[1]))
        t = flat_thickness(seen[0], seen[1], motion, 2 * params.min_thickness)
    out = []
    for view, f, c, rect, base in zip((pre, post), (pick, place), corners, seen, bases):
        if c is None:
            out.append(f)
            continue
        top = f.top if t is None or rect is None else base + t
        top_corners = c if t is None or rect is None else rect.top_corners(t)
        out.append(footprint_at(view, top_corners, top))
    return out[0], out[1]


def heights_without_depth(parts: list[OperationParts], pairs: list[tuple[TopView, TopView]],
                          params: LearnParams) -> list[OperationParts]:
    """Learning's operations (:class:`vsl.learning.task.OperationParts`) without depth: their thickness
    and tops from :func:`resolve_heights`, their footprints those of the top faces, and the
    place's axis (known modulo its symmetry) the closest to how the features turned."""
    H = pairs[0][0].pose.height
    images = [OperationImages(pre, post, p.pick_region.mask, p.place_region.mask, p.pairs)
              for p, (pre, post) in zip(parts, pairs)]
    out = []
    for p, (pre, post), h in zip(parts, pairs, resolve_heights(images, H, params.heights)):
        pick_face = top_face_mask(pre, p.pick_region.mask, h.ratio(H, h.pick_top))
        place_face = top_face_mask(post, p.place_region.mask, h.ratio(H, h.place_top))
        pick, place = face_footprint(pre, pick_face, h.pick_top), face_footprint(post, place_face, h.place_top)
        if h.thickness <= params.min_thickness:  # a flat thing: its region is its face, and its edges are its own
            pick, place = flat_footprints(pick, place, h, pre, post, p.pairs, params)
        feature_turn = similarity_turn(*p.pairs) if len(p.pairs[0]) >= params.min_turn_inliers else None
        place, _ = object_turn(pre, post, (p.pick_region.mask, p.place_region.mask), (pick_face, place_face),
                               (pick, place), feature_turn, params)
        out.append(replace(p, pick=pick, place=place, rotation=wrap_angle(place.yaw - pick.yaw),
                           thickness=max(params.min_thickness, h.thickness), thickness_sd=h.thickness_sigma,
                           thickness_from=h.evidence))
    return out


__all__ = ["flat_footprints", "heights_without_depth"]

"""Which changed region of an operation is the pick and which the place, and how the object's
features moved from one to the other (the rigid transform of its matched features)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from vsl.errors import VslError
from vsl.perception.candidates import one_point_consensus, putative_matches
from vsl.perception.change import Change, Region
from vsl.perception.footprints import dilate, features_in
from vsl.perception.moved import moved_look
from vsl.perception.view import TopView

if TYPE_CHECKING:
    from vsl.learning.task import LearnParams


class LearningError(VslError):
    """An operation cannot be learned (nothing moved, several objects moved, ...)."""

    def __init__(self, message: str, operation: int | None = None, pre: TopView | None = None,
                 post: TopView | None = None, change: Change | None = None):
        super().__init__(message)
        self.operation = operation
        self.pre, self.post, self.change = pre, post, change  # what shows why, for a picture


def object_transform(pre: TopView, post: TopView, pick_mask: np.ndarray, place_mask: np.ndarray,
                      params: LearnParams) -> tuple[np.ndarray | None, int, tuple[np.ndarray, np.ndarray]]:
    """How the object's features moved from the pick region to the place region: the rigid
    transform, its number of agreeing features, and their (pick, place) positions."""
    a = features_in(pre, dilate(pick_mask, params.region_margin_px))
    b = features_in(post, dilate(place_mask, params.region_margin_px))
    ia, ib = putative_matches(a, b, k=params.match_neighbours)
    if len(ia) < 3:
        return None, 0, (np.zeros((0, 2)), np.zeros((0, 2)))
    t, inl = one_point_consensus(a.xy[ia], a.angle[ia], b.xy[ib], b.angle[ib], params.match_radius,
                                 math.radians(params.match_angle_deg))
    if t is None:
        return None, 0, (np.zeros((0, 2)), np.zeros((0, 2)))
    return t, int(inl.sum()), (a.xy[ia][inl], b.xy[ib][inl])


def split_regions(i: int, pre: TopView, post: TopView, change: Change, params: LearnParams,
                  ) -> tuple[Region, Region]:
    """The pick region and the place region of operation ``i``'s change: with depth, the one that
    got lower and the one that got higher; without, the one the object's features left and the
    one they went to. Nothing changed, or more than one object moved, is a :class:`LearningError`."""
    regions = change.regions
    name = f"operation {i}"
    if not regions:
        raise LearningError(f"{name}: nothing moved (no changed region between the pre- and post-action images)",
                            i, pre, post, change)
    if len(regions) >= 3 and regions[2].area >= params.min_region_ratio * regions[1].area:
        raise LearningError(f"{name}: more than one object moved ({len(regions)} changed regions); "
                            "demonstrate one object per operation", i, pre, post, change)
    if len(regions) == 1:
        return regions[0], regions[0]
    r1, r2 = regions[0], regions[1]
    if pre.height is not None and post.height is not None and abs(r1.height_change) + abs(r2.height_change) > params.depth_change:
        if r1.height_change < 0 < r2.height_change:
            return r1, r2
        if r2.height_change < 0 < r1.height_change:
            return r2, r1
        raise LearningError(f"{name}: more than one object moved (both changed regions got "
                            f"{'lower' if r1.height_change < 0 else 'higher'})", i, pre, post, change)
    # without depth: the object's features moved from the pick region to the place region; where
    # too few agree either way (a small top of weak texture), its pixels did
    _, n12, _ = object_transform(pre, post, r1.mask, r2.mask, params)
    _, n21, _ = object_transform(pre, post, r2.mask, r1.mask, params)
    if max(n12, n21) < params.min_turn_inliers:
        s12, s21 = moved_look(pre, post, r1.mask, r2.mask)[0], moved_look(pre, post, r2.mask, r1.mask)[0]
        if abs(s12 - s21) >= params.look_margin:
            return (r1, r2) if s12 > s21 else (r2, r1)
    return (r1, r2) if n12 >= n21 else (r2, r1)


__all__ = ["LearningError", "object_transform", "split_regions"]

"""How a demonstrated object turned between its pick and its place, from all that says it: its
features where enough of them agree, its top face's outline, and its pixels.

An outline says which turns are possible: an L or a trapezoid fits its place at one turn, a
bar at two, a square at four, a hexagon at six (:func:`vsl.perception.moved.outline_fit`). A
few features that agree by chance, or pixels that look alike at another turn (a print of
blobs, a small top), must fit it too; among the turns it allows the pixels decide where the
features do not (:func:`vsl.perception.moved.moved_look`)."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from vsl.geometry import wrap_angle
from vsl.perception.footprints import Footprint
from vsl.perception.moved import moved_look, outline_fit, outline_noise
from vsl.perception.view import TopView

if TYPE_CHECKING:
    from vsl.learning.task import LearnParams


def axis_near(place: Footprint, pick: Footprint, turn: float, params: LearnParams) -> Footprint:
    """``place`` turned to its axis (known modulo its shape's symmetry) nearest ``pick.yaw + turn``,
    where the object's features (or pixels) say it turned by ``turn``; to ``pick.yaw + turn``
    itself where no axis is within ``params.match_angle_deg`` of it (the outline is then not the
    top's own: a side seen with it makes a square a bar). Where either outline is not four-sided
    the axis must be within ``params.outline_angle_deg``: the smallest rectangle of a triangle or
    a trapezoid lies along one of its sides, but a hexagon's ties between sides 30 degrees apart
    and may lie between them as its corner pixels fall (7 degrees from how its features turned)."""
    yaw = wrap_angle(pick.yaw + turn)
    period = math.pi / 2 if place.size[0] < params.square_aspect * place.size[1] else math.pi  # a square's, or a bar's
    axis = wrap_angle(place.yaw + period * round((yaw - place.yaw) / period))
    within = params.match_angle_deg if place.sided and pick.sided else params.outline_angle_deg
    close = abs(wrap_angle(axis - yaw)) <= math.radians(within)
    return replace(place, yaw=axis if close else yaw)


def _best_nearby(fit: np.ndarray, allowed: np.ndarray, at: int) -> int:
    """The degree ``fit`` is greatest at in the stretch of ``allowed`` degrees (round the circle)
    that holds degree ``at``."""
    stretch = [at]
    for step in (1, -1):
        d = (at + step) % 360
        while allowed[d] and d not in stretch:
            stretch.append(d)
            d = (d + step) % 360
    return max(stretch, key=lambda d: fit[d])


def object_turn(pre: TopView, post: TopView, regions: tuple[np.ndarray, np.ndarray],
                faces: tuple[np.ndarray, np.ndarray], footprints: tuple[Footprint, Footprint],
                feature_turn: float | None, params: "LearnParams") -> tuple[Footprint, bool]:
    """The place's footprint turned as the object turned, and whether its pixels said so.

    ``regions`` and ``faces`` are the (pick, place) changed regions and top faces (canvas
    masks), ``footprints`` their footprints, ``feature_turn`` how the object's features say it
    turned (radians; None where too few agree). The features' turn stands where the outline
    allows it (one that fits at no turn as well as ``params.outline_min_fit`` allows all);
    else, where the pixels look alike enough (``params.turn_min_look``) at one of the turns the
    outline allows, the turn the outline fits best near it; else the turn it fits best."""
    pick, place = footprints
    fit = outline_fit(*faces)
    # the turns that fit within the margin of the best, or within what the smaller face's pixels
    # make its fit uncertain by (a small hexagon's fit is as high half its sides round as at its own
    # turn); two outlines that fit nowhere well are not the same face seen twice (a side or a shadow shows)
    margin = max(params.outline_fit_margin, min(outline_noise(f) for f in faces))
    allowed = fit >= fit.max() - margin if fit.max() >= params.outline_min_fit else None
    if allowed is not None and allowed.all():  # (a hexagon's, or a disc's: it fits every turn about as well)
        allowed = None

    def fits(turn: float) -> bool:
        return allowed is None or bool(allowed[int(round(math.degrees(turn))) % 360])

    if feature_turn is not None and fits(feature_turn):
        return axis_near(place, pick, feature_turn, params), False
    look, turn = moved_look(pre, post, regions[0], regions[1], allowed=allowed)
    if look >= params.turn_min_look:
        if allowed is not None:  # the pixels say which of the turns; the outline fits it the more closely
            turn = math.radians(_best_nearby(fit, allowed, int(round(math.degrees(turn))) % 360))
        return axis_near(place, pick, turn, params), True
    if allowed is None:
        return (place, False) if feature_turn is None else (axis_near(place, pick, feature_turn, params), False)
    return axis_near(place, pick, math.radians(float(np.argmax(fit))), params), False


__all__ = ["axis_near", "object_turn"]

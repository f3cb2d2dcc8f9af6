"""How thick a thing is, from how its outline changes between the pick and the place, without depth.

Seen on the table plane, a thing of thickness ``t`` resting on the table shows its top face
scaled about the nadir ``n`` (the point of the table under the camera) by ``k = H / (H - t)``
(``H`` the camera's height), and between the top's near edge and the base's the side that
faces the camera: along every ray from ``n`` its region runs from where the base starts to
where the top ends, ``[a, k b]`` if the top covers ``[k a, k b]``. The object's features
(on its top) say how the top moved from the pick to the place (a rigid motion, both tops
at one height). Moved, the side faces the camera from another edge of the thing or is
longer or shorter (it grows with the distance from ``n``); a flat thing's outline is the same
at both ends. :func:`outline_thickness` takes the top out of the pick's region for each
thickness (``[k a, k b]`` of ``[a, k b]`` is the region and the region scaled by ``k``,
where both hold), moves it to the place, grows it back into a region for that thickness,
and compares with the place's region (and the other way round): the thickness whose
regions agree best is the thing's, and the thicknesses that explain the regions nearly as
well say how well it is known.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from vsl.perception.similarity import similarity_scale_error, similarity_transform
from vsl.perception.view import TopView


@dataclass(frozen=True)
class OutlineParams:
    coarse_step: float = 0.008  # thicknesses tried first (m) ...
    fine_step: float = 0.001  # ... then this finely around the best
    slack_px: float = 0.5  # regions within this (mean pixels along the outline) of the best agree as well ...
    slack_share: float = 0.25  # ... or within this share of the best's disagreement, where that is more
    scale_sigmas: float = 1.0  # the features' scale, to so many standard errors, moves the outline a pixel at most
    max_mismatch_px: float = 3.0  # regions that disagree by more than this at best are not one thing's moved
    min_pairs: int = 6  # so many matched features say how the top moved
    max_overlap: float = 0.05  # regions sharing more than this share of the smaller are not compared
    give_up_px: float = 8.0  # thicker ones are not tried once the regions disagree by this much more than at the best


@dataclass(frozen=True)
class OutlineFit:
    """The thickness whose outlines agree best (``thickness``, m), the range that agrees as well
    to within the slack (``low``, ``high``; between the thicknesses tried, where the
    disagreement passes that level), and how far the regions disagree at best (``mismatch``:
    the pixels they do not share over the outline's length, both ways)."""

    thickness: float
    low: float
    high: float
    mismatch: float

    @property
    def sigma(self) -> float:
        """How well the thickness is known (m): half the range that agrees as well."""
        return max(0.5 * (self.high - self.low), 1e-4)


def _scaled(mask: np.ndarray, centre: np.ndarray, s: float) -> np.ndarray:
    m = np.array([[s, 0, centre[0] * (1 - s)], [0, s, centre[1] * (1 - s)]], np.float32)
    return cv2.warpAffine(mask, m, (mask.shape[1], mask.shape[0]), flags=cv2.INTER_NEAREST)


@dataclass(frozen=True, eq=False)
class _End:
    """One end (the pick or the place) cropped: its region, the nadir and the crop's corner."""

    mask: np.ndarray  # uint8
    nadir: np.ndarray
    corner: np.ndarray
    length: float  # the outline's length (pixels)

    @classmethod
    def of(cls, view: TopView, mask: np.ndarray, k: float) -> "_End":
        """The end's crop, with room for the side of a thing of ratio up to ``k``."""
        if view.camera is None:
            raise ValueError("an outline's end needs the camera's pose (its intrinsics)")
        x, y, w, h = cv2.boundingRect(mask.astype(np.uint8))
        n = view.to_pixels(view.camera.nadir[None])[0]
        far = max(float(np.linalg.norm(np.array(c, float) - n)) for c in ((x, y), (x + w, y), (x, y + h), (x + w, y + h)))
        pad = int(math.ceil((k - 1.0) * far)) + 4
        x0, y0 = max(0, x - pad), max(0, y - pad)
        x1, y1 = min(mask.shape[1], x + w + pad), min(mask.shape[0], y + h + pad)
        crop = mask[y0:y1, x0:x1].astype(np.uint8)
        corner = np.array([x0, y0], float)
        cnts, _ = cv2.findContours(crop, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        length = sum(cv2.arcLength(c, True) for c in cnts)
        return cls(crop, n - corner, corner, max(length, 1.0))

    def top(self, k: float) -> np.ndarray:
        """The top face if the thing's ratio is ``k``: the region where the region scaled by ``k`` is too."""
        return self.mask if k <= 1.0 else self.mask & _scaled(self.mask, self.nadir, k)

    def grown(self, top: np.ndarray, k: float) -> np.ndarray:
        """The region a top face ``top`` (this end's crop) shows with its side, for ratio ``k``:
        the top scaled about the nadir by every factor from ``1 / k`` to 1, a copy for every
        pixel of the longest side the crop can show, built by doubling: the copies scaled by
        ``q^j`` for ``j < 2^m`` from those for ``j < 2^(m-1)``, then the last ones at once."""
        if k <= 1.0:
            return top
        h, w = top.shape
        far = max(float(np.linalg.norm(np.array(c, float) - self.nadir)) for c in ((0, 0), (w, 0), (0, h), (w, h)))
        copies = max(2, int(math.ceil((k - 1.0) * far)) + 1)
        q = k ** (-1.0 / (copies - 1))
        out, span = top.copy(), 1  # the copies scaled by q^j for j < span
        while 2 * span <= copies:
            out |= _scaled(out, self.nadir, q ** span)
            span *= 2
        if span < copies:  # j < span and copies - span <= j < copies
            out |= _scaled(out, self.nadir, q ** (copies - span))
        return out


def _moved(top: np.ndarray, m: np.ndarray, src: _End, dst: _End) -> np.ndarray:
    """``top`` (in ``src``'s crop) moved by ``m`` (canvas pixels) into ``dst``'s crop."""
    full = np.vstack([m, [0, 0, 1]])
    shift_in = np.array([[1, 0, src.corner[0]], [0, 1, src.corner[1]], [0, 0, 1]])
    shift_out = np.array([[1, 0, -dst.corner[0]], [0, 1, -dst.corner[1]], [0, 0, 1]])
    local = (shift_out @ full @ shift_in)[:2].astype(np.float32)
    return cv2.warpAffine(top, local, (dst.mask.shape[1], dst.mask.shape[0]), flags=cv2.INTER_NEAREST)


def _mismatch(pick: _End, place: _End, forth: np.ndarray, back: np.ndarray, k_pick: float, k_place: float) -> float:
    one = np.count_nonzero(place.grown(_moved(pick.top(k_pick), forth, pick, place), k_place) != place.mask)
    two = np.count_nonzero(pick.grown(_moved(place.top(k_place), back, place, pick), k_pick) != pick.mask)
    return float(one / place.length + two / pick.length)


def _ratios(t: float, scale: float, H: float) -> tuple[float, float] | None:
    """The side's ratio at the pick and at the place of a thing ``t`` thick whose top's features
    were scaled by ``scale`` from the pick to the place (``(H - pick top) / (H - place top)``),
    the lower of the two on the table (a support's height changes the ratio little); None if
    the higher top would be above the camera's reach."""
    low, high = t, H - (H - t) / max(scale, 1.0 / scale)
    pick, place = (low, high) if scale >= 1.0 else (high, low)
    if high > 0.8 * H:
        return None
    return (H - pick + t) / (H - pick), (H - place + t) / (H - place)


def outline_thickness(pre: TopView, post: TopView, pick_mask: np.ndarray, place_mask: np.ndarray,
                      pairs: tuple[np.ndarray, np.ndarray], max_thickness: float,
                      params: OutlineParams | None = None) -> OutlineFit | None:
    """The thickness that explains how a thing's region changed from the pick (``pick_mask`` in
    ``pre``) to the place (``place_mask`` in ``post``), its features having moved as ``pairs``
    (table-plane positions at the pick and the place): see the module docstring. None where
    the two cannot be compared (no camera, too few features, regions that overlap, features
    whose scale is known too loosely to move the top's outline to a pixel) or no
    thickness explains how the region changed."""
    params = params or OutlineParams()
    if pre.camera is None or post.camera is None or len(pairs[0]) < params.min_pairs:
        return None
    if not pick_mask.any() or not place_mask.any():
        return None
    shared = np.count_nonzero(pick_mask & place_mask)
    if shared > params.max_overlap * min(np.count_nonzero(pick_mask), np.count_nonzero(place_mask)):
        return None
    a, b = pre.to_pixels(pairs[0]), post.to_pixels(pairs[1])
    forth, scale = similarity_transform(a, b)
    back, _ = similarity_transform(b, a)
    _, _, w, h = cv2.boundingRect(pick_mask.astype(np.uint8))
    if params.scale_sigmas * similarity_scale_error(a, b) * 0.5 * max(w, h) > 1.0:
        return None  # the top's motion is not known to a pixel at its outline
    H = pre.camera.height
    max_thickness = min(max_thickness, 0.5 * H)
    while max_thickness > 0 and _ratios(max_thickness, scale, H) is None:
        max_thickness -= params.coarse_step
    k_pick, k_place = _ratios(max(max_thickness, 0.0), scale, H) or (1.0, 1.0)
    pick, place = _End.of(pre, pick_mask, k_pick), _End.of(post, place_mask, k_place)
    tried: dict[float, float] = {}

    def at(t: float) -> float:
        t = round(t, 6)
        if t not in tried:
            ks = _ratios(t, scale, H)
            tried[t] = _mismatch(pick, place, forth, back, *ks) if ks is not None else math.inf
        return tried[t]

    step = params.coarse_step
    for t in np.arange(0.0, max_thickness + 1e-9, step):
        if at(float(t)) > min(tried.values()) + params.give_up_px:
            break  # (the regions disagree the more, the farther the thickness is from theirs)
    while step > params.fine_step + 1e-9:  # finer round the best, down to the fine step
        best, step = min(tried, key=lambda t: tried[t]), max(params.fine_step, step / 2)
        for t in np.arange(best - 2 * step, best + 2 * step + 1e-9, step):
            if 0.0 <= t <= max_thickness:
                at(float(t))
    ts = np.array(sorted(tried))
    ms = np.array([tried[t] for t in ts])
    i = int(np.argmin(ms))
    if ms[i] > params.max_mismatch_px:  # (something else changed with it, or a region was cut off)
        return None
    level = ms[i] + max(params.slack_px, params.slack_share * ms[i])
    lo = i
    while lo > 0 and ms[lo - 1] <= level:
        lo -= 1
    hi = i
    while hi < len(ts) - 1 and ms[hi + 1] <= level:
        hi += 1

    def crossing(j: int, k: int) -> float:  # where the mismatch passes the level between samples j and k
        return float(ts[j] + (ts[k] - ts[j]) * (level - ms[j]) / max(ms[k] - ms[j], 1e-9))

    low = crossing(lo, lo - 1) if lo > 0 else float(ts[0])
    high = crossing(hi, hi + 1) if hi < len(ts) - 1 else float(ts[-1])
    return OutlineFit(float(ts[i]), low, high, float(ms[i]))


__all__ = ["OutlineFit", "OutlineParams", "outline_thickness"]

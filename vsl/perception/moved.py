"""Which way a thing moved between two changed regions, from its pixels: without depth, where
too few of its features agree to say it (a small top of weak texture), the region it left is
the one whose pixels before reappear, turned, in the other region after.

The other pairing compares what lay under the place before with what lies under the pick
after: the table, a pad or a thing below, not the object, and the table shows no texture.

Which turns a top's outline allows (:func:`outline_fit`) keeps that search to the turns its
shape fits: pixels that look alike a quarter turn off do not turn an L or a bar.
"""

from __future__ import annotations

import cv2
import numpy as np

from vsl.perception.candidates import masked_ncc
from vsl.perception.view import TopView

MIN_SPREAD = 4.0  # grey levels: a patch flatter than this has no pattern to find again


def _box(mask: np.ndarray, pad: int = 0) -> tuple[slice, slice]:
    ys, xs = np.nonzero(mask)
    h, w = mask.shape
    return (slice(max(0, ys.min() - pad), min(h, ys.max() + 1 + pad)),
            slice(max(0, xs.min() - pad), min(w, xs.max() + 1 + pad)))


def outline_fit(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """How well face ``source`` (a canvas mask), turned about its centroid by each whole degree
    counter-clockwise on the table, covers face ``target`` about its own: the intersection over
    union at 0, 1, ... 359 degrees (all 0 where either is empty). An L or a trapezoid fits one
    turn; a bar two, half a turn apart; a square four; a hexagon six."""
    if not source.any() or not target.any():
        return np.zeros(360)
    rows, cols = _box(source, 1)
    a = source[rows, cols].astype(np.uint8)
    ys, xs = np.nonzero(a)
    ca = (float(xs.mean()), float(ys.mean()))
    yt, xt = np.nonzero(target)
    half = int(np.ceil(0.75 * max(np.ptp(ys), np.ptp(xs), np.ptp(yt), np.ptp(xt)))) + 2
    side = 2 * half + 1
    dy, dx = half - int(round(yt.mean())), half - int(round(xt.mean()))
    b = np.zeros((side, side), bool)
    keep = (yt + dy >= 0) & (yt + dy < side) & (xt + dx >= 0) & (xt + dx < side)
    b[yt[keep] + dy, xt[keep] + dx] = True
    cb = (float(xt.mean()) + dx, float(yt.mean()) + dy)
    out = np.zeros(360)
    for angle in range(360):
        # about the source's centroid, onto the target's (to a fraction of a pixel)
        turn = cv2.getRotationMatrix2D(ca, float(angle), 1.0)
        turn[:, 2] += np.array(cb) - np.array(ca)
        turned = cv2.warpAffine(a, turn, (side, side), flags=cv2.INTER_NEAREST) > 0
        out[angle] = (turned & b).sum() / max(1, (turned | b).sum())
    return out


def outline_noise(face: np.ndarray) -> float:
    """How much a face's outline fit (:func:`outline_fit`) may fall short by its pixels alone: its
    outline seen a pixel off all round, in one image or the other, changes the overlap by about
    its perimeter over its area (0.08 for a 5 cm square at a millimetre a pixel, 0.2 for a 2.5 cm
    hexagon)."""
    mask = face.astype(np.uint8)
    area = int(mask.sum())
    if area == 0:
        return 1.0
    edge = int((mask > cv2.erode(mask, np.ones((3, 3), np.uint8))).sum())
    return edge / area


def moved_look(pre: TopView, post: TopView, source: np.ndarray, target: np.ndarray, step_deg: float = 5.0,
               allowed: np.ndarray | None = None) -> tuple[float, float]:
    """How well what ``pre`` shows in region ``source`` reappears, turned, in what ``post`` shows
    around region ``target`` (canvas masks): the best normalised correlation (0 where the source
    shows no pattern) and the turn (radians, counter-clockwise on the table) at which it does.
    ``allowed`` (360 booleans, one per whole degree) keeps the search to the turns an outline
    allows (:func:`outline_fit`): the pixels then say which of those it was."""
    if not source.any() or not target.any():
        return 0.0, 0.0
    rows, cols = _box(source)
    patch = pre.gray[rows, cols].astype(np.float32)
    shown = pre.valid[rows, cols].astype(np.uint8)
    if patch.size < 16 or float(patch.std()) < MIN_SPREAD:
        return 0.0, 0.0
    side = int(np.ceil(np.hypot(*patch.shape))) + 2
    trows, tcols = _box(target, pad=side // 2)
    area = np.asarray(cv2.copyMakeBorder(post.gray[trows, tcols].astype(np.float32), side, side, side, side,
                                         cv2.BORDER_REPLICATE), np.float32)
    seen = cv2.copyMakeBorder(post.valid[trows, tcols].astype(np.uint8), side, side, side, side,
                              cv2.BORDER_REPLICATE) > 0  # (what the post image does not show is not compared)
    h, w = patch.shape
    # the patch's inscribed square keeps only its own pixels at every turn
    inner = max(4, int(min(h, w) / np.sqrt(2)))
    y0, x0 = (h - inner) // 2, (w - inner) // 2

    def score(angle: float) -> float:
        # the canvas shows the table with y up: a turn counter-clockwise on it is one on the table
        turn = cv2.getRotationMatrix2D((w / 2.0, h / 2.0), float(angle), 1.0)
        turned = cv2.warpAffine(patch, turn, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        template = turned[y0:y0 + inner, x0:x0 + inner]
        shown_turned = cv2.warpAffine(shown, turn, (w, h), flags=cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE)
        kept = shown_turned[y0:y0 + inner, x0:x0 + inner] > 0
        if kept.sum() < 16 or float(template[kept].std()) < MIN_SPREAD:
            return 0.0
        found = masked_ncc(area, seen, template, kept)
        return float(np.max(np.clip(found, -1.0, 1.0)))

    def kept(angle: float) -> bool:
        return allowed is None or bool(allowed[int(round(angle)) % 360])

    if allowed is not None and allowed.sum() <= 360.0 / step_deg:  # few turns: each whole degree of them
        turns = [float(a) for a in np.flatnonzero(allowed)]
    else:
        turns = [a for a in np.arange(0.0, 360.0, step_deg) if kept(a)]
    if not turns:
        return 0.0, 0.0
    coarse = max((score(a), a) for a in turns)
    best = max([coarse] + [(score(coarse[1] + d), coarse[1] + d) for d in np.arange(-step_deg, step_deg, 1.0)
                           if kept(coarse[1] + d)])
    return best[0], float(np.radians(best[1]))


__all__ = ["moved_look", "outline_fit", "outline_noise"]

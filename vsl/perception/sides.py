"""The side of a thing that faces the camera, seen on the table plane: how tall the thing is,
without depth.

Seen on the table plane, a thing of height ``t`` standing on a surface at ``s`` shows its
base's edge where the base is and its top's edge farther from the nadir ``n`` (the point of
the table under the camera), scaled about ``n`` by ``k = (H - s) / (H - s - t)`` (``H`` the
camera's height); between the two lies the side. :func:`side_seen` scans a changed region's
near boundary (the part that faces the nadir) outwards along the rays from ``n`` and finds
the base's edge and, after the side, the next edge of the image: the top's. Its ratio of
distances from ``n`` is ``k``. A pattern inside the top (a printed frame) shows such an edge
too; :func:`side_share` tells them apart: a side's inset grows with the distance from ``n``
and a pattern's does not, a side has a colour of its own, and the far side, where the top
hides the side, shows the pattern but no side.
The top's edge can be weak (a frame of nearly the side's colour around the top) where the
top's pattern beyond it is strong: the side ends where its own colour does, if that is
nearer. Near the nadir the side is too short to see (a few pixels): then there is no answer;
a little farther the side is seen but a pixel of it is much of a thickness: it is not measured.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from vsl.perception.view import TopView


@dataclass(frozen=True)
class SideParams:
    scan_from: float = -0.012  # the near boundary is scanned from this far inside the table ... (m of height)
    scan_to: float = 0.25  # ... up to a side this tall (m)
    scan_step: float = 0.001
    min_side_px: float = 3.0  # a side face shorter than this on the canvas is not seen
    valley: float = 0.45  # past the base edge the edge strength falls below this share of it ...
    rise: float = 0.3  # ... and the top edge is the first local maximum above this share
    near_cos: float = 0.6  # boundary points whose outward normal faces the nadir this squarely
    min_points: int = 8  # so many near boundary points are needed
    texture: float = 0.85  # an edge this strong as far inside the far side is the top's pattern
    tell_px: float = 2.5  # two views tell a side from a pattern where the two differ by this many pixels
    side_colour: float = 50.0  # a side differs from the top by this much colour (RGB distance)
    pixel_share: float = 0.013  # a side measures a thickness where a pixel of it is this share of H at most
    side_ref: float = 0.5  # a side's own colour is taken this share of its length past the base's edge ...
    side_end: float = 25.0  # ... and the side ends where the colour differs from it by this much (RGB distance)
    min_ref_px: float = 2.0  # ... where that is this far past it at least
    end_blur: float = 0.7  # the colours are looked at through this blur (px)
    end_slack_px: float = 1.0  # an edge found this much farther out than the side's colour ends lies in the top


def _sample(img: np.ndarray, pts: np.ndarray) -> np.ndarray:
    return cv2.remap(img, pts[:, 0].astype(np.float32)[None], pts[:, 1].astype(np.float32)[None],
                     cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)[0]


def _near_boundary(mask: np.ndarray, nadir: np.ndarray, params: SideParams) -> tuple[np.ndarray, ...]:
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


def side_seen(view: TopView, mask: np.ndarray, params: SideParams | None = None) -> SideSeen | None:
    """What a region's near side shows (see the module docstring and :class:`SideSeen`); None
    where no side could be seen (too near the nadir)."""
    params = params or SideParams()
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
    dist = np.linalg.norm(b - nadir, axis=1)
    # the top's near edge lies inside the region, short of its far side: no taller side is looked for
    inside = float(np.median(_chords(mask[r0:r1, c0:c1], b, b - nadir))) - params.min_side_px
    tallest = H * (1.0 - 1.0 / (1.0 + max(inside, 0.0) / max(float(np.median(dist)), 1.0)))
    hs = np.arange(params.scan_from, min(params.scan_to, 0.8 * H, tallest + params.scan_step), params.scan_step)
    if len(hs) < 3:
        return None
    ks = H / (H - hs)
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
    kb = _peak_k(hs, score, base, H)
    ratio = _peak_k(hs, score, j, H) / kb
    inset = float(np.median((ratio - 1) * dist))
    end = _colour_end(view.rgb[r0:r1, c0:c1], b, b - nadir, inset, params)
    if end is not None and end < inset - params.end_slack_px:
        # a top edge weak against a frame of the side's colour, and its pattern's edges beyond
        ratio, inset = 1.0 + end / (kb * float(np.median(dist))), end
    if inset < params.min_side_px:
        return None
    far = max((edge(bf - d * nf, nf) for d in inset + np.arange(-1.0, 1.5, 0.5) if d >= 2.5), default=0.0) \
        if len(bf) >= params.min_points else 0.0
    # the side's own colour, against the top's as far inside the far side
    mid = np.linspace(0.3, 0.7, 5)
    near_px = np.concatenate([nadir + (1 + f * (ratio - 1)) * (b - nadir) for f in mid])
    far_px = np.concatenate([bf - f * inset * nf for f in mid]) if len(bf) else near_px
    # (pixel by pixel: a top of two colours, a checker, averages to anything, a side's shade too)
    side = np.median(_sample(rgb, near_px), axis=0)
    band = float(np.median(np.linalg.norm(_sample(rgb, far_px) - side, axis=1)))
    return SideSeen(float(ratio), inset, r, far / score[j], band)


def _chords(mask: np.ndarray, start: np.ndarray, out: np.ndarray) -> np.ndarray:
    """How far (pixels) each ray from a point ``start`` along ``out`` runs inside ``mask``."""
    u = out / (np.linalg.norm(out, axis=1, keepdims=True) + 1e-9)
    steps = np.arange(0.0, float(np.hypot(*mask.shape)), 0.5)
    pts = start[None, :, :] + steps[:, None, None] * u[None, :, :]  # (steps, rays, 2)
    col = np.clip(np.round(pts[..., 0]).astype(int), 0, mask.shape[1] - 1)
    row = np.clip(np.round(pts[..., 1]).astype(int), 0, mask.shape[0] - 1)
    inside = mask[row, col].astype(bool)
    inside[0] = True  # (the boundary point itself)
    gone = np.argmax(~inside, axis=0)  # the first step out
    return np.where(inside.all(axis=0), steps[-1], steps[np.maximum(gone - 1, 0)])


def _colour_end(rgb: np.ndarray, base: np.ndarray, out: np.ndarray, inset: float,
                params: SideParams) -> float | None:
    """How far past the base's edge (``base``, points, outwards along ``out``) the side's own
    colour ends: along each ray the first change of colour by ``side_end`` from the colour a
    share ``side_ref`` of ``inset`` past the base, placed where the colour is half-way to what it
    changes to (a blurred step's middle, as the edge scan places an edge); the median over the
    rays (pixels), None if the side is too short to tell."""
    if inset * params.side_ref < params.min_ref_px:
        return None
    rgb = cv2.GaussianBlur(rgb.astype(np.float32), (0, 0), params.end_blur)
    u = out / (np.linalg.norm(out, axis=1, keepdims=True) + 1e-9)
    step = 0.25
    ref = int(round(1.0 / step))  # the samples start a pixel before the reference
    steps = np.arange(params.side_ref * inset - 1.0, inset + 1.0, step)
    col = np.stack([_sample(rgb, base + x * u) for x in steps])  # (steps, rays, 3)
    off = np.linalg.norm(col[ref:] - col[ref][None], axis=2)  # (steps, rays) from the colour at the reference
    flat = np.linalg.norm(col[ref] - col[0], axis=1) <= params.side_end / 2  # a side's colour is flat there
    steps = steps[ref:]
    ends = []
    for d, level in zip(off.T, flat):
        i = int(np.argmax(d > params.side_end))
        if not level or d[i] <= params.side_end:
            ends.append(steps[-1])
            continue
        while i + 1 < len(d) and d[i + 1] > d[i]:  # up to what the colour changes to
            i += 1
        k = int(np.argmax(d >= d[i] / 2))  # and back to the step's middle (k >= 1: d[0] is 0)
        ends.append(float(steps[k - 1] + (d[i] / 2 - d[k - 1]) / max(d[k] - d[k - 1], 1e-6) * (steps[1] - steps[0])))
    return float(np.median(ends))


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


@dataclass(frozen=True)
class SideShare:
    """What :func:`side_share` makes of a thing's views: its thickness over its support's
    distance below the camera (``1 - 1 / k``; 0 for flat; None if the views cannot tell),
    whether that was measured on a side (``measured``) rather than taken for flat, and whether
    the views show nothing of a side's own colour where a side would be (``blank``: taken for
    flat because no side shows, not because what shows there is a pattern)."""

    share: float | None
    measured: bool = False
    blank: bool = False


def side_share(seen: list[SideSeen], params: SideParams) -> SideShare:
    """A thing's thickness over its support's distance below the camera from what its views'
    sides show (:class:`SideShare`).

    An edge inside the top is a side's if it lies farther in the farther the view is from
    the nadir (a side's length grows so; a pattern's stays), as two views far enough apart can
    tell where one of the two explains them to a few pixels, clearly the better; else if the
    views' side has a colour of its own and the far side, where the top hides the side, shows
    no such edge (:class:`SideSeen`). Views that show an edge that is not a side's say the
    thing is flat (a frame printed on a card); one view alone does not."""
    if not seen:
        return SideShare(None)
    # Near the nadir a pixel of side is much of a thickness (at 40 px from the nadir, 1/40 of
    # the camera's height), and the two edges blur into one there: such a view says there is a
    # side, not how tall it is, and it does not vote.
    measured = [s for s in seen if s.distance * params.pixel_share >= 1.0]
    # A pair of views votes where a side's inset and a pattern's differ by enough pixels there
    # (from the view with the longer inset, the one measured the better), one of the two is
    # where the other view saw its edge, to ``tell_px``, and the other is farther by half that
    # (a view that ran past its top into a pattern, or a pair both explain, tells nothing).
    votes = []
    for a in measured:
        for b in measured:
            if a is b or a.inset < b.inset or a.inset * abs(b.distance / a.distance - 1) < params.tell_px:
                continue
            off_side, off_pattern = abs(b.inset - a.inset * b.distance / a.distance), abs(b.inset - a.inset)
            if min(off_side, off_pattern) <= params.tell_px and abs(off_side - off_pattern) >= params.tell_px / 2:
                votes.append(off_side < off_pattern)
    pattern = bool(votes) and 2 * sum(votes) <= len(votes)
    side = bool(votes) and not pattern
    coloured = float(np.median([s.band for s in seen])) >= params.side_colour
    if side or (not pattern and coloured and float(np.median([s.far for s in seen])) < params.texture):
        # the first edge past the side is the top's; a later one (texture) only makes it taller
        return SideShare(min(1.0 - 1.0 / s.ratio for s in measured), True) if measured else SideShare(None)
    flat = pattern or len(seen) >= 2
    return SideShare(0.0 if flat else None, blank=flat and not coloured)


__all__ = ["SideParams", "SideSeen", "SideShare", "side_seen", "side_share"]

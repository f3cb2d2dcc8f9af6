"""Pictures of what was learned and matched, to look at instead of reading numbers.

- :func:`operation_overlay`: one learned operation in three panels, the pre-action
  view with the pick (region, top-face footprint, pick point, long-axis yaw, pre-pick
  frame), the post-action view with the place (footprint, place point, pre-place
  frame), and the change mask with the pick region tinted red and the place region
  blue (Fig. 4.3, right); the object's matched features are joined across the first
  two panels like a drawing of SIFT matches.
- :func:`match_overlay`: an observation's frame next to the world view it was found
  in, the matched feature pairs joined, the frame mapped into the world by the match's
  transform, the match point and the other candidates (Fig. 4.3, left).
- :func:`failure_overlay`: the two views and the change mask of an operation that
  could not be learned, every changed region outlined and numbered, with the reason.
- :func:`strip`: images scaled to one height and set side by side with captions.

Everything is drawn with OpenCV on RGB ``uint8`` images and is deterministic. Table
positions are in metres; a point on an object is drawn where the camera *sees* it,
i.e. its true position moved back onto the table plane at its height
(:func:`seen_pixels`), so marks sit on the object in the rectified image even on top
of a tall stack. Frames are squares of table positions around an anchor at the
anchor's height. Hershey fonts have only ASCII; :func:`put_text` also draws ``°`` and
``θ``.
"""

from __future__ import annotations

import math
from typing import Sequence

import cv2
import numpy as np

from vsl.change import Change, Region
from vsl.homography import apply
from vsl.learning import Footprint, LearnedOperation, LearnedTask
from vsl.matching import Match, ObservationLike
from vsl.view import Features, TopView

Colour = tuple[int, int, int]

PICK_COLOUR: Colour = (255, 0, 0)  # pick point, pick footprint, pick region tint
PLACE_COLOUR: Colour = (0, 90, 255)  # place point, place footprint, place region tint
REGION_COLOUR: Colour = (255, 200, 0)  # outline of a changed region in a view
FRAME_COLOUR: Colour = (20, 20, 20)  # dashed observation frames
YAW_COLOUR: Colour = (255, 140, 0)  # long-axis arrow
MATCH_COLOUR: Colour = (0, 200, 0)  # a match's frame mapped into the world
CANDIDATE_COLOUR: Colour = (150, 150, 150)  # other candidates' anchors
OUTLINE_COLOUR: Colour = (0, 0, 0)  # dark edge under marks, for contrast
CAPTION_BG: Colour = (32, 32, 32)
CAPTION_FG: Colour = (240, 240, 240)
TITLE_BG: Colour = (12, 12, 12)
SEPARATOR_COLOUR: Colour = (255, 255, 255)
# line colours of feature matches (cycled); bright, and distinct from the mark colours
LINE_PALETTE: tuple[Colour, ...] = (
    (0, 230, 230), (255, 0, 255), (255, 255, 0), (0, 255, 120), (255, 150, 200),
    (150, 255, 0), (0, 170, 255), (255, 120, 60), (190, 120, 255), (255, 230, 140),
)
# colours of numbered regions in failure pictures
REGION_PALETTE: tuple[Colour, ...] = (
    (255, 60, 60), (60, 140, 255), (255, 200, 0), (0, 210, 120), (220, 80, 255),
    (255, 130, 0), (0, 220, 230), (255, 100, 180),
)

FONT = cv2.FONT_HERSHEY_SIMPLEX
_SHIFT = 4  # sub-pixel bits for OpenCV drawing
_ONE = 1 << _SHIFT
_CAP = 22.0  # cap height in pixels of FONT at scale 1 (thickness 2)


# ============================================================================ coordinates

def seen_pixels(view: TopView, xy: np.ndarray, heights: float | np.ndarray | None = None) -> np.ndarray:
    """Canvas pixels (col, row) where true table points ``xy`` at ``heights`` are seen.

    A point on top of an object is seen where its camera ray meets the table, away
    from the camera's nadir; ``heights`` (metres above the table, one for all points
    or one per point) default to the view's surface height at each point.
    Shape follows ``xy``: (2,) or (N, 2).
    """
    p = np.asarray(xy, float)
    single = p.ndim == 1
    p = np.atleast_2d(p)
    if heights is None:
        h = np.array([view.height_at(q) for q in p]) if view.height is not None else np.zeros(len(p))
    else:
        h = np.broadcast_to(np.asarray(heights, float), (len(p),)).copy()
    pix = view.to_pixels(view.plane_xy(p, h)) if len(p) else np.zeros((0, 2))
    return pix[0] if single else pix


def feature_heights(view: TopView, xy: np.ndarray, features: Features | None = None,
                    tolerance: float = 1e-7) -> np.ndarray:
    """Heights of features at the true positions ``xy`` (N, 2).

    Positions that come from a feature set (``features``, else the view's own) get
    that feature's height; any other position gets the view's surface height there.
    """
    p = np.atleast_2d(np.asarray(xy, float))
    out = np.zeros(len(p))
    if len(p) == 0:
        return out
    sets = [f for f in (features, view.features()) if f is not None and len(f)]
    found = np.zeros(len(p), bool)
    for f in sets:
        todo = np.flatnonzero(~found)
        if not len(todo):
            break
        d = np.linalg.norm(p[todo, None, :] - f.xy[None, :, :], axis=2)
        j = np.argmin(d, axis=1)
        ok = d[np.arange(len(todo)), j] <= tolerance
        out[todo[ok]] = f.height[j[ok]]
        found[todo[ok]] = True
    for i in np.flatnonzero(~found):
        out[i] = view.height_at(p[i])
    return out


def frame_corners(anchor: np.ndarray, side: float) -> np.ndarray:
    """The (4, 2) table corners of the square frame of ``side`` around ``anchor``."""
    a, h = np.asarray(anchor, float), side / 2
    return a + np.array([[-h, -h], [h, -h], [h, h], [-h, h]])


# ============================================================================== drawing

def _fix(p: np.ndarray) -> tuple[int, int]:
    """A float pixel as an OpenCV fixed-point point (``shift=_SHIFT``)."""
    return int(round(float(p[0]) * _ONE)), int(round(float(p[1]) * _ONE))


def line_width(image_or_height: np.ndarray | int) -> int:
    """A line thickness that reads at the image's size (2 px for a 520-row canvas)."""
    h = image_or_height if isinstance(image_or_height, (int, np.integer)) else min(image_or_height.shape[:2])
    return max(1, int(round(h / 260)))


def font_px(image_or_height: np.ndarray | int, fraction: float = 0.036) -> int:
    """A caption's cap height in pixels for an image of this height (at least 11 px)."""
    h = image_or_height if isinstance(image_or_height, (int, np.integer)) else image_or_height.shape[0]
    return max(11, int(round(h * fraction)))


def _font(px: int) -> tuple[float, int]:
    scale = px / _CAP
    return scale, max(1, int(round(scale * 1.8)))


def _runs(text: str) -> list[str]:
    """``text`` split into plain ASCII runs and the specially drawn ``°`` and ``θ``."""
    out: list[str] = []
    buf = ""
    for ch in text:
        if ch in "°θ":
            if buf:
                out.append(buf)
                buf = ""
            out.append(ch)
        else:
            buf += ch if 32 <= ord(ch) < 127 else "?"
    if buf:
        out.append(buf)
    return out


def text_width(text: str, px: int) -> int:
    """Width in pixels of ``text`` drawn by :func:`put_text` at cap height ``px``."""
    scale, thick = _font(px)
    w = 0
    for run in _runs(text):
        if run == "°":
            w += _degree_size(px)
        elif run == "θ":
            w += cv2.getTextSize("0", FONT, scale, thick)[0][0]
        else:
            w += cv2.getTextSize(run, FONT, scale, thick)[0][0]
    return w


def _degree_size(px: int) -> int:
    r = max(2, int(round(px * 0.18)))
    return 2 * r + max(2, px // 6)


def put_text(image: np.ndarray, text: str, org: tuple[int, int], px: int, colour: Colour) -> int:
    """Draw ``text`` with its baseline starting at ``org`` and cap height ``px``; returns the end x."""
    scale, thick = _font(px)
    x, y = int(org[0]), int(org[1])
    for run in _runs(text):
        if run == "°":
            r = max(2, int(round(px * 0.18)))
            cv2.circle(image, (x + r + 1, y - px + r), r, colour, max(1, thick - 1 if thick > 2 else thick),
                       cv2.LINE_AA)
            x += _degree_size(px)
        elif run == "θ":
            # drawn, not taken from the font: some versions' "0" is slashed and would not read as theta
            w = cv2.getTextSize("0", FONT, scale, thick)[0][0]
            cx, cy = x + w / 2, y - px / 2
            ax, ay = max(1.0, w / 2 - thick), max(1.0, px / 2)
            cv2.ellipse(image, _fix((cx, cy)), (int(round(ax * _ONE)), int(round(ay * _ONE))), 0, 0, 360, colour,
                        thick, cv2.LINE_AA, _SHIFT)
            cv2.line(image, _fix((cx - ax, cy)), _fix((cx + ax, cy)), colour, thick, cv2.LINE_AA, _SHIFT)
            x += w
        else:
            cv2.putText(image, run, (x, y), FONT, scale, colour, thick, cv2.LINE_AA)
            x += cv2.getTextSize(run, FONT, scale, thick)[0][0]
    return x


def wrap_text(text: str, px: int, width: int) -> list[str]:
    """``text`` broken at spaces into lines no wider than ``width`` pixels (long words stay whole)."""
    lines: list[str] = []
    for para in text.splitlines() or [""]:
        line = ""
        for word in para.split(" "):
            trial = word if not line else f"{line} {word}"
            if line and text_width(trial, px) > width:
                lines.append(line)
                line = word
            else:
                line = trial
        lines.append(line)
    return lines


def caption_bar(width: int, text: str | Sequence[str], px: int, bg: Colour = CAPTION_BG,
                fg: Colour = CAPTION_FG, wrap: bool = True) -> np.ndarray:
    """A bar ``width`` wide with ``text`` (wrapped, or one entry per line) at cap height ``px``."""
    pad = max(3, px // 2)
    lines: list[str] = []
    for t in ([text] if isinstance(text, str) else list(text)):
        lines += wrap_text(t, px, width - 2 * pad) if wrap else [t]
    step = int(round(px * 1.75))
    bar = np.empty((2 * pad + step * len(lines) - (step - px) + px // 3, width, 3), np.uint8)
    bar[:] = bg
    for i, line in enumerate(lines):
        put_text(bar, line, (pad, pad + px + i * step), px, fg)
    return bar


def draw_cross(image: np.ndarray, centre: np.ndarray, colour: Colour, size: int | None = None,
               thickness: int | None = None) -> None:
    """A diagonal cross centred on ``centre`` (pixels) with a dark edge; the centre pixel gets ``colour``."""
    lw = thickness or max(2, line_width(image))
    s = size or 5 * lw + 2
    c = np.asarray(centre, float)
    ends = [(c + [-s, -s], c + [s, s]), (c + [-s, s], c + [s, -s])]
    for a, b in ends:
        cv2.line(image, _fix(a), _fix(b), OUTLINE_COLOUR, lw + 2, cv2.LINE_AA, _SHIFT)
    for a, b in ends:
        cv2.line(image, _fix(a), _fix(b), colour, lw, cv2.LINE_8, _SHIFT)
    ci = (int(round(c[0])), int(round(c[1])))
    if 0 <= ci[1] < image.shape[0] and 0 <= ci[0] < image.shape[1]:
        image[max(0, ci[1] - lw // 2):ci[1] + lw // 2 + 1, max(0, ci[0] - lw // 2):ci[0] + lw // 2 + 1] = colour


def draw_arrow(image: np.ndarray, start: np.ndarray, end: np.ndarray, colour: Colour,
               thickness: int | None = None) -> None:
    """An arrow from ``start`` to ``end`` (pixels) with a dark edge."""
    lw = thickness or max(2, line_width(image))
    length = float(np.linalg.norm(np.asarray(end, float) - np.asarray(start, float)))
    tip = min(0.4, 10.0 * lw / max(length, 1e-6))
    cv2.arrowedLine(image, _fix(start), _fix(end), OUTLINE_COLOUR, lw + 2, cv2.LINE_AA, _SHIFT, tip)
    cv2.arrowedLine(image, _fix(start), _fix(end), colour, lw, cv2.LINE_AA, _SHIFT, tip)


def draw_polygon(image: np.ndarray, points: np.ndarray, colour: Colour, thickness: int | None = None,
                 closed: bool = True, edge: bool = False) -> None:
    """A solid polygon outline through ``points`` (N, 2) pixels, optionally with a dark edge."""
    lw = thickness or line_width(image)
    pts = np.round(np.asarray(points, float) * _ONE).astype(np.int32).reshape(-1, 1, 2)
    if edge:
        cv2.polylines(image, [pts], closed, OUTLINE_COLOUR, lw + 2, cv2.LINE_AA, _SHIFT)
    cv2.polylines(image, [pts], closed, colour, lw, cv2.LINE_AA, _SHIFT)


def draw_dashed_polygon(image: np.ndarray, points: np.ndarray, colour: Colour, thickness: int | None = None,
                        dash: float | None = None, gap: float | None = None, closed: bool = True) -> None:
    """A dashed outline through ``points`` (N, 2) pixels; dashes run on across corners."""
    lw = thickness or line_width(image)
    dash = dash or 6.0 * lw + 2
    gap = gap or 0.6 * dash
    pts = np.asarray(points, float)
    if closed:
        pts = np.vstack([pts, pts[:1]])
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(cum[-1])
    period = dash + gap

    def at(d: float) -> np.ndarray:
        i = int(min(np.searchsorted(cum, d, side="right") - 1, len(seg) - 1))
        return pts[i] + (pts[i + 1] - pts[i]) * ((d - cum[i]) / seg[i] if seg[i] > 0 else 0.0)

    for k in range(int(math.ceil(total / period)) if total > 0 else 0):
        d0, d1 = k * period, min(k * period + dash, total)
        # a dash is a polyline: it runs on around any corner between d0 and d1
        inner = [float(c) for c in cum[1:-1] if d0 < c < d1]
        stops = np.array([at(d) for d in [d0, *inner, d1]])
        poly = np.round(stops * _ONE).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(image, [poly], False, colour, lw, cv2.LINE_AA, _SHIFT)


def draw_dashed_rect(image: np.ndarray, top_left: np.ndarray, bottom_right: np.ndarray, colour: Colour,
                     thickness: int | None = None) -> None:
    """A dashed axis-aligned rectangle between two corners (pixels)."""
    (x0, y0), (x1, y1) = top_left, bottom_right
    draw_dashed_polygon(image, np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], float), colour, thickness)


def draw_label(image: np.ndarray, text: str, at: np.ndarray, px: int, colour: Colour) -> None:
    """``text`` centred on ``at`` (pixels) on a dark box, kept inside the image."""
    w = text_width(text, px)
    pad = max(2, px // 4)
    x = int(round(at[0] - w / 2))
    y = int(round(at[1] + px / 2))
    x = min(max(pad, x), image.shape[1] - w - pad)
    y = min(max(px + pad, y), image.shape[0] - pad)
    cv2.rectangle(image, (x - pad, y - px - pad), (x + w + pad, y + pad), OUTLINE_COLOUR, -1)
    put_text(image, text, (x, y), px, colour)


def draw_region_outline(image: np.ndarray, mask: np.ndarray, colour: Colour, thickness: int | None = None,
                        grow: int = 0) -> None:
    """The outer contours of a region mask (canvas pixels), grown by ``grow`` pixels first."""
    m = mask.astype(np.uint8)
    if grow > 0:
        m = cv2.dilate(m, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * grow + 1, 2 * grow + 1)))
    contours, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    cv2.drawContours(image, contours, -1, colour, thickness or line_width(image), cv2.LINE_AA)


def draw_match_lines(image: np.ndarray, a: np.ndarray, b: np.ndarray, thickness: int = 1,
                     opacity: float = 0.75) -> None:
    """Thin lines joining pixel pairs ``a[i]``-``b[i]`` with a small circle at each end, blended
    at ``opacity`` so that what lies under many lines still shows."""
    r = max(2, line_width(image) + 1)
    drawn = image.copy()
    for i, (p, q) in enumerate(zip(np.asarray(a, float), np.asarray(b, float))):
        c = LINE_PALETTE[i % len(LINE_PALETTE)]
        cv2.line(drawn, _fix(p), _fix(q), c, thickness, cv2.LINE_AA, _SHIFT)
        cv2.circle(drawn, _fix(p), r * _ONE, c, 1, cv2.LINE_AA, _SHIFT)
        cv2.circle(drawn, _fix(q), r * _ONE, c, 1, cv2.LINE_AA, _SHIFT)
    cv2.addWeighted(drawn, opacity, image, 1.0 - opacity, 0.0, dst=image)


def _tint(image: np.ndarray, mask: np.ndarray, colour: Colour, alpha: float) -> None:
    image[mask] = (image[mask] * (1 - alpha) + np.array(colour, float) * alpha).round().astype(np.uint8)


def _rgb(image: np.ndarray) -> np.ndarray:
    if image.ndim == 2:
        if image.dtype == bool:
            image = image.astype(np.uint8) * 255
        return cv2.cvtColor(image.astype(np.uint8), cv2.COLOR_GRAY2RGB)
    if image.shape[2] == 4:
        return np.ascontiguousarray(image[:, :, :3]).astype(np.uint8)
    return np.ascontiguousarray(image).astype(np.uint8)


def _with_caption(panel: np.ndarray, text: str, px: int) -> np.ndarray:
    return np.vstack([caption_bar(panel.shape[1], text, px), panel])


def _hstack(panels: Sequence[np.ndarray], gap: int, colour: Colour = SEPARATOR_COLOUR) -> np.ndarray:
    """Panels side by side, top-aligned, ``gap`` pixels apart; short panels padded at the bottom."""
    h = max(p.shape[0] for p in panels)
    parts: list[np.ndarray] = []
    for i, p in enumerate(panels):
        if i:
            sep = np.empty((h, gap, 3), np.uint8)
            sep[:] = colour
            parts.append(sep)
        if p.shape[0] < h:
            pad = np.empty((h - p.shape[0], p.shape[1], 3), np.uint8)
            pad[:] = colour
            p = np.vstack([p, pad])
        parts.append(p)
    return np.hstack(parts)


def _gap(height: int) -> int:
    return max(3, int(round(height / 130)))


def _fmt_mm(v: float) -> str:
    return f"{v * 1000.0:.1f}"


def _fmt_deg(rad: float) -> str:
    d = math.degrees(rad)
    return f"{0.0 if abs(d) < 0.05 else d:.1f}°"


# ====================================================================== operation pictures

def post_view(task: LearnedTask, op: LearnedOperation) -> TopView:
    """The post-action view of ``op`` in ``task``: the demonstration view after its pre-action view."""
    pre = op.pre_observation.view
    for i, v in enumerate(task.views[:-1]):
        if v is pre:
            return task.views[i + 1]
    raise ValueError(f"{op.name}: its pre-action view is not one of the task's views")


def _draw_footprint(img: np.ndarray, view: TopView, fp: Footprint, colour: Colour, arrow: bool) -> np.ndarray:
    """Footprint polygon (and long-axis arrow) at the object's top; returns the centre pixel."""
    lw = max(2, line_width(img))
    draw_polygon(img, seen_pixels(view, fp.polygon, fp.top), colour, lw, edge=True)
    centre = seen_pixels(view, fp.centre, fp.top)
    if arrow:
        reach = max(0.75 * fp.size[0], 25 * view.canvas.resolution)
        tip = fp.centre + reach * np.array([math.cos(fp.yaw), math.sin(fp.yaw)])
        draw_arrow(img, centre, seen_pixels(view, tip, fp.top), YAW_COLOUR, lw)
    return centre


def _draw_frame(img: np.ndarray, view: TopView, anchor: np.ndarray, side: float, height: float) -> None:
    corners = seen_pixels(view, frame_corners(anchor, side), height)
    draw_dashed_polygon(img, corners, (255, 255, 255), max(2, line_width(img)) + 2)
    draw_dashed_polygon(img, corners, FRAME_COLOUR, max(2, line_width(img)))


def change_panel(change: Change, pick: Region | None = None, place: Region | None = None,
                 alpha: float = 0.45) -> np.ndarray:
    """The change mask white on black; around the pick region the background is tinted red and
    outlined, around the place region blue (the mask's own pixels stay white)."""
    img = _rgb(change.mask)
    grow = max(4, int(round(min(img.shape[:2]) / 60)))
    k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * grow + 1, 2 * grow + 1))
    for region, colour in ((pick, PICK_COLOUR), (place, PLACE_COLOUR)):
        if region is None:
            continue
        hull = np.zeros(img.shape[:2], np.uint8)
        contours, _ = cv2.findContours(region.mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        cv2.fillPoly(hull, [cv2.convexHull(np.vstack(contours))], 1)
        hull = cv2.dilate(hull, k) > 0
        _tint(img, hull & ~change.mask, colour, alpha)
        draw_region_outline(img, hull, colour, max(2, line_width(img)), grow=1)
    return img


def operation_overlay(op: LearnedOperation, post: TopView | None = None) -> np.ndarray:
    """One learned operation as a picture (RGB ``uint8``); see the module docstring.

    ``post`` is the operation's post-action view (:func:`post_view` finds it in the
    learned task); a :class:`LearnedOperation` keeps only its pre-action view, so
    without ``post`` the place is drawn on the pre-action view, which is where its
    pre-place observation was taken from, and the caption says so.
    """
    pre = op.pre_observation.view
    after = post if post is not None else pre
    h, w = pre.rgb.shape[:2]
    px = font_px(h)
    gap = _gap(h)

    a = pre.rgb.copy()
    draw_region_outline(a, op.pick_region.mask, REGION_COLOUR)
    _draw_frame(a, pre, op.pre_observation.anchor, op.pre_observation.frame, op.pick.top)
    pick_px = _draw_footprint(a, pre, op.pick, PICK_COLOUR, arrow=True)

    b = after.rgb.copy()
    draw_region_outline(b, op.place_region.mask, REGION_COLOUR)
    place_top = op.place.top if post is not None else op.place.top - op.thickness
    _draw_frame(b, after, op.post_observation.anchor, op.post_observation.frame, place_top)
    place_px = _draw_footprint(b, after, Footprint(op.place.centre, op.place.yaw, op.place.size, place_top,
                                                   op.place.polygon), PLACE_COLOUR, arrow=True)

    c = change_panel(op.change, op.pick_region, op.place_region)

    n_matches = len(op.object_matches[0])
    cap_a = (f"(a) pre-action: pick region, top face, long axis; pre-pick frame "
             f"{op.pre_observation.frame * 1000:.0f} mm")
    cap_b = (f"(b) post-action: place, pre-place frame {op.post_observation.frame * 1000:.0f} mm; "
             f"{n_matches} object feature matches" if post is not None else
             f"(b) place on the pre-action view (post-action view not given); pre-place frame "
             f"{op.post_observation.frame * 1000:.0f} mm")
    cap_c = "(c) change mask: pick region red, place region blue"
    panels = [_with_caption(p, t, px) for p, t in ((a, cap_a), (b, cap_b), (c, cap_c))]
    top = max(p.shape[0] for p in panels) - h  # caption heights differ only when wrapped differently
    panels = [np.vstack([np.full((top - (p.shape[0] - h), w, 3), CAPTION_BG, np.uint8), p]) for p in panels]
    body = _hstack(panels, gap)

    if post is not None and n_matches:
        pa = seen_pixels(pre, op.object_matches[0], op.pick.top) + [0, top]
        pb = seen_pixels(post, op.object_matches[1], op.place.top) + [w + gap, top]
        draw_match_lines(body, pa, pb)
    # the crosses go on last, over the match lines
    draw_cross(body, pick_px + [0, top], PICK_COLOUR)
    draw_cross(body, place_px + [w + gap, top], PLACE_COLOUR)

    title = (f"operation {op.index}: pick ({_fmt_mm(op.pick.centre[0])}, {_fmt_mm(op.pick.centre[1])} mm, "
             f"{_fmt_deg(op.pick.yaw)}) -> place ({_fmt_mm(op.place.centre[0])}, {_fmt_mm(op.place.centre[1])} mm, "
             f"{_fmt_deg(op.place.yaw)})")
    bar = caption_bar(body.shape[1], title, font_px(h, 0.05), TITLE_BG)
    return np.vstack([bar, body])


def operation_panel_origin(op: LearnedOperation, image: np.ndarray, panel: int) -> tuple[int, int]:
    """The (x, y) of the top-left canvas pixel of panel 0, 1 or 2 of :func:`operation_overlay`'s ``image``."""
    h, w = op.pre_observation.view.rgb.shape[:2]
    gap = _gap(h)
    return panel * (w + gap), image.shape[0] - h


# ========================================================================= match picture

def _observation_patch(observation: ObservationLike, side: float, target: int,
                       ) -> tuple[np.ndarray, np.ndarray, float]:
    """The frame of ``side`` around the observation's anchor, cut from its view at the anchor's
    height and scaled to about ``target`` pixels; returns (patch, 2x3 canvas->patch map, height)."""
    view = observation.view
    height = view.height_at(observation.anchor)
    corners = seen_pixels(view, frame_corners(observation.anchor, side), height)
    lo, hi = corners.min(0), corners.max(0)
    span = float(max(hi - lo))
    scale = target / max(span, 1.0)  # enlarged, or shrunk for a frame as big as the world
    n = int(round(span * scale))
    m = np.array([[scale, 0.0, -scale * (lo[0] - 0.5) - 0.5], [0.0, scale, -scale * (lo[1] - 0.5) - 0.5]])
    patch = cv2.warpAffine(view.rgb, m, (n, n), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                           borderValue=(0, 0, 0))
    return patch, m, height


def match_overlay(observation: ObservationLike, world: TopView, match: Match, title: str = "") -> np.ndarray:
    """An observation's frame (left) and the world view it was matched in (right), RGB ``uint8``.

    The frame patch is cut from the observation's view around its anchor at the match's
    final frame size and shown enlarged; thin lines join the matched feature pairs; in
    the world, the frame mapped by the match's transform (green), a cross at the match
    point and small grey circles at the other candidates' anchors. The world view
    fills the bottom-right corner of the picture.
    """
    h, w = world.rgb.shape[:2]
    px = font_px(h)
    gap = _gap(h)
    kind = getattr(observation, "kind", "pre")
    mark = PICK_COLOUR if kind == "pre" else PLACE_COLOUR
    patch, m, anchor_h = _observation_patch(observation, match.frame, int(round(0.55 * h)))
    margin = max(4, px)
    left_w = max(patch.shape[1] + 2 * margin, int(round(0.3 * w)))
    left = np.zeros((h, left_w, 3), np.uint8)
    left[:] = CAPTION_BG
    ox, oy = (left_w - patch.shape[1]) // 2, (h - patch.shape[0]) // 2
    left[oy:oy + patch.shape[0], ox:ox + patch.shape[1]] = patch
    cv2.rectangle(left, (ox, oy), (ox + patch.shape[1] - 1, oy + patch.shape[0] - 1), MATCH_COLOUR,
                  max(1, line_width(h)))
    put_text(left, f"frame {match.frame * 1000:.0f} mm", (ox, max(px + 2, oy - px // 2)), px, CAPTION_FG)

    right = world.rgb.copy()
    t = match.candidate.transform
    point_h = world.height_at(match.point)
    corners_w = seen_pixels(world, apply(t, frame_corners(observation.anchor, match.frame)), point_h)
    draw_polygon(right, corners_w, MATCH_COLOUR, max(2, line_width(right)), edge=True)
    for c in match.candidates:
        if c is match.candidate:
            continue
        q = seen_pixels(world, apply(c.transform, observation.anchor))
        cv2.circle(right, _fix(q), max(4, 3 * line_width(right)) * _ONE, OUTLINE_COLOUR,
                   max(2, line_width(right)) + 2, cv2.LINE_AA, _SHIFT)
        cv2.circle(right, _fix(q), max(4, 3 * line_width(right)) * _ONE, CANDIDATE_COLOUR,
                   max(2, line_width(right)), cv2.LINE_AA, _SHIFT)

    body = _hstack([left, right], gap)
    demo_xy, world_xy = match.candidate.pairs
    if len(demo_xy):
        dv = observation.view
        dpix = seen_pixels(dv, demo_xy, feature_heights(dv, demo_xy, getattr(observation, "core", None)))
        ppix = dpix @ m[:, :2].T + m[:, 2] + [ox, oy]
        wpix = seen_pixels(world, world_xy, feature_heights(world, world_xy)) + [left_w + gap, 0]
        draw_match_lines(body, ppix, wpix)
    anchor_patch = seen_pixels(observation.view, observation.anchor, anchor_h) @ m[:, :2].T + m[:, 2] + [ox, oy]
    draw_cross(body, anchor_patch, mark)
    draw_cross(body, seen_pixels(world, match.point, point_h) + [left_w + gap, 0], mark)

    n_other = len(match.candidates) - 1 if match.candidate in match.candidates else len(match.candidates)
    support = (f"{match.inliers} inliers" if match.candidate.method != "template" or match.inliers
               else f"score {match.candidate.score:.2f}")
    stats = (f"θ {math.degrees(match.theta):+.1f}°, {support}, frame {match.frame * 1000:.0f} mm, "
             f"{n_other} other candidate{'s' if n_other != 1 else ''} ({match.candidate.method})")
    lines = [title, stats] if title else [stats]
    return np.vstack([caption_bar(body.shape[1], lines, px), body])


def match_world_origin(world: TopView, image: np.ndarray) -> tuple[int, int]:
    """The (x, y) of the world view's top-left canvas pixel in a :func:`match_overlay` image."""
    h, w = world.rgb.shape[:2]
    return image.shape[1] - w, image.shape[0] - h


# ======================================================================= failure picture

def failure_overlay(pre: TopView, post: TopView, change: Change | None, message: str) -> np.ndarray:
    """Why an operation could not be learned: pre view, post view and change mask, every changed
    region outlined and numbered (1 = largest) in all three, and ``message`` as the caption."""
    h, w = pre.rgb.shape[:2]
    px = font_px(h)
    gap = _gap(h)
    a, b = pre.rgb.copy(), post.rgb.copy()
    c = _rgb(change.mask) if change is not None else np.zeros((h, w, 3), np.uint8)
    regions = change.regions if change is not None else ()
    lw = max(2, line_width(h))
    for img in (a, b, c):
        for i, r in enumerate(regions):
            colour = REGION_PALETTE[i % len(REGION_PALETTE)]
            draw_region_outline(img, r.mask, OUTLINE_COLOUR, lw + 2, grow=2)
            draw_region_outline(img, r.mask, colour, lw, grow=2)
        for i, r in enumerate(regions):
            x0, y0, x1, y1 = r.bbox
            colour = REGION_PALETTE[i % len(REGION_PALETTE)]
            draw_label(img, str(i + 1), np.array([(x0 + x1) / 2, y0 - px]), px, colour)
    if not regions:
        draw_label(c, "no changed region", np.array([w / 2, h / 2]), px, CAPTION_FG)
    areas = ", ".join(f"{i + 1}: {r.area * 1e4:.1f} cm2" for i, r in enumerate(regions))
    caps = ("pre-action view", "post-action view",
            f"change mask, {len(regions)} region{'s' if len(regions) != 1 else ''}" + (f" ({areas})" if areas else ""))
    panels = [_with_caption(p, t, px) for p, t in zip((a, b, c), caps)]
    top = max(p.shape[0] for p in panels)
    panels = [np.vstack([np.full((top - p.shape[0], w, 3), CAPTION_BG, np.uint8), p]) for p in panels]
    body = _hstack(panels, gap)
    bar = caption_bar(body.shape[1], message, font_px(h, 0.05), TITLE_BG, (255, 120, 120))
    return np.vstack([bar, body])


# ================================================================================ strips

def strip(images: list[np.ndarray], height: int = 240, captions: list[str] | None = None,
          gap: int = 4) -> np.ndarray:
    """``images`` (RGB or grey) scaled to ``height`` rows and set side by side, ``gap`` pixels apart.

    With ``captions`` (one per image) each image gets a caption bar under it; the bars
    are as tall as the tallest. The width is the sum of the scaled widths plus the gaps.
    """
    if not images:
        raise ValueError("strip needs at least one image")
    if captions is not None and len(captions) != len(images):
        raise ValueError(f"strip: {len(images)} images but {len(captions)} captions")
    if height < 1:
        raise ValueError(f"strip height must be positive, got {height}")
    scaled = []
    for im in images:
        im = _rgb(im)
        sw = max(1, int(round(im.shape[1] * height / im.shape[0])))
        interp = cv2.INTER_AREA if height < im.shape[0] else cv2.INTER_LINEAR
        scaled.append(cv2.resize(im, (sw, height), interpolation=interp))
    if captions is not None:
        px = font_px(height, 0.055)
        bars = [caption_bar(s.shape[1], t, px) for s, t in zip(scaled, captions)]
        bh = max(bar.shape[0] for bar in bars)
        scaled = [np.vstack([s, bar, np.full((bh - bar.shape[0], s.shape[1], 3), CAPTION_BG, np.uint8)])
                  for s, bar in zip(scaled, bars)]
    return _hstack(scaled, gap)


__all__ = [
    "operation_overlay", "match_overlay", "failure_overlay", "strip", "post_view", "change_panel",
    "seen_pixels", "feature_heights", "frame_corners", "operation_panel_origin", "match_world_origin",
    "draw_cross", "draw_arrow", "draw_polygon", "draw_dashed_polygon", "draw_dashed_rect", "draw_label",
    "draw_region_outline", "draw_match_lines", "put_text", "text_width", "wrap_text", "caption_bar",
    "font_px", "line_width", "PICK_COLOUR", "PLACE_COLOUR",
]


def not_found_overlay(observation: ObservationLike, world: TopView, message: str) -> np.ndarray:
    """What the robot looked for (the observation's frame) beside the world it could not find it in."""
    side = max(observation.frame, observation.min_frame)
    patch, _, _ = _observation_patch(observation, side, world.rgb.shape[0] // 2)
    return strip([patch, world.rgb], height=world.rgb.shape[0],
                 captions=[f"looked for ({1000 * side:.0f} mm frame)", message])

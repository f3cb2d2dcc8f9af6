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
- :func:`not_found_overlay`: what the robot looked for beside the world it could not
  find it in.

Everything is drawn with OpenCV on RGB ``uint8`` images, with the kit of
:mod:`vsl.pictures.drawing`, and is deterministic. Table positions are in metres; a point on an object is drawn where the camera *sees* it,
i.e. its true position moved back onto the table plane at its height
(:func:`seen_pixels`), so marks sit on the object in the rectified image even on top
of a tall stack. Frames are squares of table positions around an anchor at the
anchor's height.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from vsl.learning.task import LearnedOperation, LearnedTask
from vsl.perception.candidates import ObservationLike
from vsl.perception.change import Change, Region
from vsl.perception.footprints import Footprint
from vsl.perception.homography import apply
from vsl.perception.matching import Match
from vsl.perception.view import Features, TopView
from vsl.pictures.drawing import (
    CAPTION_BG,
    CAPTION_FG,
    OUTLINE_COLOUR,
    TITLE_BG,
    Colour,
    as_rgb,
    caption_bar,
    draw_arrow,
    draw_cross,
    draw_dashed_polygon,
    draw_label,
    draw_match_lines,
    draw_polygon,
    draw_region_outline,
    draw_ring,
    font_px,
    hstack,
    line_width,
    panel_gap,
    put_text,
    strip,
    tint,
    with_caption,
)

PICK_COLOUR: Colour = (255, 0, 0)  # pick point, pick footprint, pick region tint
PLACE_COLOUR: Colour = (0, 90, 255)  # place point, place footprint, place region tint
REGION_COLOUR: Colour = (255, 200, 0)  # outline of a changed region in a view
FRAME_COLOUR: Colour = (20, 20, 20)  # dashed observation frames
YAW_COLOUR: Colour = (255, 140, 0)  # long-axis arrow
MATCH_COLOUR: Colour = (0, 200, 0)  # a match's frame mapped into the world
CANDIDATE_COLOUR: Colour = (150, 150, 150)  # other candidates' anchors
# colours of numbered regions in failure pictures
REGION_PALETTE: tuple[Colour, ...] = (
    (255, 60, 60), (60, 140, 255), (255, 200, 0), (0, 210, 120), (220, 80, 255),
    (255, 130, 0), (0, 220, 230), (255, 100, 180),
)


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


# ============================================================================ formatting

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
    img = as_rgb(change.mask)
    grow = max(4, int(round(min(img.shape[:2]) / 60)))
    k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * grow + 1, 2 * grow + 1))
    for region, colour in ((pick, PICK_COLOUR), (place, PLACE_COLOUR)):
        if region is None:
            continue
        hull = np.zeros(img.shape[:2], np.uint8)
        contours, _ = cv2.findContours(region.mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        cv2.fillPoly(hull, [cv2.convexHull(np.vstack(contours))], 1)
        grown = cv2.dilate(hull, k) > 0
        tint(img, grown & ~change.mask, colour, alpha)
        draw_region_outline(img, grown, colour, max(2, line_width(img)), grow=1)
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
    gap = panel_gap(h)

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
    panels = [with_caption(p, t, px) for p, t in ((a, cap_a), (b, cap_b), (c, cap_c))]
    top = max(p.shape[0] for p in panels) - h  # caption heights differ only when wrapped differently
    panels = [np.vstack([np.full((top - (p.shape[0] - h), w, 3), CAPTION_BG, np.uint8), p]) for p in panels]
    body = hstack(panels, gap)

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
    gap = panel_gap(h)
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
    gap = panel_gap(h)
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
        draw_ring(right, q, max(4, 3 * line_width(right)), CANDIDATE_COLOUR, max(2, line_width(right)))

    body = hstack([left, right], gap)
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
    gap = panel_gap(h)
    a, b = pre.rgb.copy(), post.rgb.copy()
    c = as_rgb(change.mask) if change is not None else np.zeros((h, w, 3), np.uint8)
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
    panels = [with_caption(p, t, px) for p, t in zip((a, b, c), caps)]
    top = max(p.shape[0] for p in panels)
    panels = [np.vstack([np.full((top - p.shape[0], w, 3), CAPTION_BG, np.uint8), p]) for p in panels]
    body = hstack(panels, gap)
    bar = caption_bar(body.shape[1], message, font_px(h, 0.05), TITLE_BG, (255, 120, 120))
    return np.vstack([bar, body])


def not_found_overlay(observation: ObservationLike, world: TopView, message: str) -> np.ndarray:
    """What the robot looked for (the observation's frame) beside the world it could not find it in."""
    side = max(observation.frame, observation.min_frame)
    patch, _, _ = _observation_patch(observation, side, world.rgb.shape[0] // 2)
    return strip([patch, world.rgb], height=world.rgb.shape[0],
                 captions=[f"looked for ({1000 * side:.0f} mm frame)", message])


__all__ = [
    "operation_overlay", "match_overlay", "failure_overlay", "post_view", "change_panel",
    "seen_pixels", "feature_heights", "frame_corners", "operation_panel_origin", "match_world_origin",
    "PICK_COLOUR", "PLACE_COLOUR",
]

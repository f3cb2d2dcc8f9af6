"""A generic drawing kit on RGB ``uint8`` images: text, caption bars, marks, outlines, strips.

- :func:`put_text`, :func:`text_width`, :func:`wrap_text`, :func:`caption_bar`: text
  at a cap height in pixels; Hershey fonts have only ASCII, :func:`put_text` also
  draws ``°`` and ``θ``.
- :func:`draw_cross`, :func:`draw_arrow`, :func:`draw_ring`, :func:`draw_polygon`,
  :func:`draw_dashed_polygon`, :func:`draw_dashed_rect`, :func:`draw_label`,
  :func:`draw_region_outline`, :func:`draw_match_lines`: marks at sub-pixel positions,
  most with a dark edge for contrast.
- :func:`strip`: images scaled to one height and set side by side with captions;
  :func:`hstack` and :func:`with_caption` lay out panels.

Everything is drawn with OpenCV and is deterministic; positions are canvas pixels
(col, row). Line widths and font sizes follow the image's size (:func:`line_width`,
:func:`font_px`).
"""

from __future__ import annotations

import math
from typing import Sequence

import cv2
import numpy as np

Colour = tuple[int, int, int]

OUTLINE_COLOUR: Colour = (0, 0, 0)  # dark edge under marks, for contrast
CAPTION_BG: Colour = (32, 32, 32)
CAPTION_FG: Colour = (240, 240, 240)
TITLE_BG: Colour = (12, 12, 12)
SEPARATOR_COLOUR: Colour = (255, 255, 255)
# line colours of feature matches (cycled); bright, and distinct from the mark colours of vsl.pictures.overlay
LINE_PALETTE: tuple[Colour, ...] = (
    (0, 230, 230), (255, 0, 255), (255, 255, 0), (0, 255, 120), (255, 150, 200),
    (150, 255, 0), (0, 170, 255), (255, 120, 60), (190, 120, 255), (255, 230, 140),
)

FONT = cv2.FONT_HERSHEY_SIMPLEX
_SHIFT = 4  # sub-pixel bits for OpenCV drawing
_ONE = 1 << _SHIFT
_CAP = 22.0  # cap height in pixels of FONT at scale 1 (thickness 2)


def _fix(p: "np.ndarray | tuple[float, float]") -> tuple[int, int]:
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


def draw_ring(image: np.ndarray, centre: np.ndarray, radius: int, colour: Colour, thickness: int) -> None:
    """A circle of ``radius`` pixels around ``centre`` (pixels) with a dark edge."""
    cv2.circle(image, _fix(centre), radius * _ONE, OUTLINE_COLOUR, thickness + 2, cv2.LINE_AA, _SHIFT)
    cv2.circle(image, _fix(centre), radius * _ONE, colour, thickness, cv2.LINE_AA, _SHIFT)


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
        i = min(int(np.searchsorted(cum, d, side="right")) - 1, len(seg) - 1)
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
    m: np.ndarray = mask.astype(np.uint8)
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


# ================================================================================ layout

def tint(image: np.ndarray, mask: np.ndarray, colour: Colour, alpha: float) -> None:
    """Blend ``colour`` at ``alpha`` into the pixels of ``image`` under ``mask``, in place."""
    image[mask] = (image[mask] * (1 - alpha) + np.array(colour, float) * alpha).round().astype(np.uint8)


def as_rgb(image: np.ndarray) -> np.ndarray:
    """``image`` (grey, boolean mask, RGB or RGBA) as a contiguous RGB ``uint8`` image."""
    if image.ndim == 2:
        if image.dtype == bool:
            image = image.astype(np.uint8) * 255
        return cv2.cvtColor(image.astype(np.uint8), cv2.COLOR_GRAY2RGB)
    if image.shape[2] == 4:
        return np.ascontiguousarray(image[:, :, :3]).astype(np.uint8)
    return np.ascontiguousarray(image).astype(np.uint8)


def with_caption(panel: np.ndarray, text: str, px: int) -> np.ndarray:
    """``panel`` under a :func:`caption_bar` of its width."""
    return np.vstack([caption_bar(panel.shape[1], text, px), panel])


def hstack(panels: Sequence[np.ndarray], gap: int, colour: Colour = SEPARATOR_COLOUR) -> np.ndarray:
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


def panel_gap(height: int) -> int:
    """The width in pixels of the separator between panels of this height."""
    return max(3, int(round(height / 130)))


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
        im = as_rgb(im)
        sw = max(1, int(round(im.shape[1] * height / im.shape[0])))
        interp = cv2.INTER_AREA if height < im.shape[0] else cv2.INTER_LINEAR
        scaled.append(cv2.resize(im, (sw, height), interpolation=interp))
    if captions is not None:
        px = font_px(height, 0.055)
        bars = [caption_bar(s.shape[1], t, px) for s, t in zip(scaled, captions)]
        bh = max(bar.shape[0] for bar in bars)
        scaled = [np.vstack([s, bar, np.full((bh - bar.shape[0], s.shape[1], 3), CAPTION_BG, np.uint8)])
                  for s, bar in zip(scaled, bars)]
    return hstack(scaled, gap)


__all__ = [
    "Colour", "OUTLINE_COLOUR", "CAPTION_BG", "CAPTION_FG", "TITLE_BG", "SEPARATOR_COLOUR", "LINE_PALETTE",
    "FONT", "line_width", "font_px", "text_width", "put_text", "wrap_text", "caption_bar",
    "draw_cross", "draw_arrow", "draw_ring", "draw_polygon", "draw_dashed_polygon", "draw_dashed_rect",
    "draw_label", "draw_region_outline", "draw_match_lines", "tint", "as_rgb", "with_caption", "hstack",
    "panel_gap", "strip",
]

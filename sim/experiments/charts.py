"""The study's charts: success rate by task, variant and mode with 95 % intervals, and the
trajectory of one pick-and-place cycle (like Fig. 4.4), drawn with OpenCV as RGB ``uint8``
with the text helpers of :mod:`vsl.drawing`."""

from __future__ import annotations

import math
from typing import Sequence

import cv2
import numpy as np

from vsl.geometry import Pose
from vsl.drawing import put_text, text_width


def _distinct(values) -> list:
    return list(dict.fromkeys(values))


# ============================================================================ plot kit

WHITE, BLACK = (255, 255, 255), (0, 0, 0)
GRID, AXIS, MUTED = (225, 225, 225), (60, 60, 60), (110, 110, 110)
MODE_COLOURS = {"symbolic": (40, 100, 190), "direct": (230, 130, 30)}
PALETTE = ((40, 100, 190), (230, 130, 30), (50, 160, 80), (200, 60, 60), (130, 90, 180), (120, 120, 120))


def _fit_px(text: str, px: int, width: int, smallest: int = 9) -> int:
    """The largest cap height up to ``px`` at which ``text`` is at most ``width`` pixels wide."""
    while px > smallest and text_width(text, px) > width:
        px -= 1
    return px


def _text(img: np.ndarray, text: str, x: float, y: float, px: int, colour=BLACK, align: str = "left",
          width: int | None = None) -> None:
    """``text`` with its baseline at ``y``; ``align`` left, centre or right of ``x``; shrunk to ``width``."""
    if width is not None:
        px = _fit_px(text, px, width)
    w = text_width(text, px)
    x0 = x - w / 2 if align == "centre" else x - w if align == "right" else x
    put_text(img, text, (int(round(x0)), int(round(y))), px, colour)


def _nice_ticks(lo: float, hi: float, n: int = 5) -> list[float]:
    if hi <= lo:
        hi = lo + 1.0
    raw = (hi - lo) / n
    mag = 10 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1, 2, 2.5, 5, 10) if m * mag >= raw)
    first = math.ceil(lo / step - 1e-9) * step
    return [first + k * step for k in range(int(math.floor((hi - first) / step + 1e-9)) + 1)]


class _Axes:
    """A data rectangle ``box`` = (x0, y0, x1, y1) pixels showing ``xlim`` by ``ylim``."""

    def __init__(self, img: np.ndarray, box: tuple[int, int, int, int], xlim: tuple[float, float],
                 ylim: tuple[float, float]):
        self.img, self.box, self.xlim, self.ylim = img, box, xlim, ylim

    def px(self, x, y) -> np.ndarray:
        x0, y0, x1, y1 = self.box
        u = x0 + (np.asarray(x, float) - self.xlim[0]) / (self.xlim[1] - self.xlim[0]) * (x1 - x0)
        v = y1 - (np.asarray(y, float) - self.ylim[0]) / (self.ylim[1] - self.ylim[0]) * (y1 - y0)
        return np.stack([u, v], axis=-1)

    def frame(self, yticks: Sequence[float], fmt, px: int, xticks: Sequence[float] = (), xfmt=None) -> None:
        x0, y0, x1, y1 = self.box
        for t in yticks:
            v = int(round(self.px(self.xlim[0], t)[1]))
            cv2.line(self.img, (x0, v), (x1, v), GRID, 1, cv2.LINE_AA)
            _text(self.img, fmt(t), x0 - 8, v + px / 2, px, AXIS, "right")
        for t in xticks:
            u = int(round(self.px(t, self.ylim[0])[0]))
            cv2.line(self.img, (u, y0), (u, y1), GRID, 1, cv2.LINE_AA)
            _text(self.img, xfmt(t), u, y1 + px + 8, px, AXIS, "centre")
        cv2.line(self.img, (x0, y0), (x0, y1), AXIS, 1, cv2.LINE_AA)
        cv2.line(self.img, (x0, y1), (x1, y1), AXIS, 1, cv2.LINE_AA)

    def line(self, x, y, colour, thickness: int = 2) -> None:
        pts = np.round(self.px(x, y) * 16).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(self.img, [pts], False, colour, thickness, cv2.LINE_AA, 4)


def _legend(img: np.ndarray, items: Sequence[tuple[str, tuple]], right: int, baseline: int, px: int) -> None:
    """Coloured swatches with labels, ending at x = ``right``."""
    widths = [px + 6 + text_width(label, px) + 16 for label, _ in items]
    x = right - sum(widths)
    for (label, colour), w in zip(items, widths):
        cv2.rectangle(img, (x, baseline - px), (x + px, baseline), colour, -1)
        put_text(img, label, (x + px + 6, baseline), px, BLACK)
        x += w


# ============================================================================ bar chart

CHART_HEIGHT = 560
CHART_MIN_WIDTH = 720
CHART_LEFT, CHART_RIGHT = 90, 30
BAR_WIDTH, BAR_GAP, GROUP_PAD, GROUP_MIN = 56, 8, 28, 200


def chart_size(n_groups: int, n_modes: int) -> tuple[int, int]:
    """(width, height) of :func:`success_chart` for ``n_groups`` (task, variant) groups of ``n_modes`` bars."""
    group = max(GROUP_MIN, n_modes * BAR_WIDTH + (n_modes - 1) * BAR_GAP + 2 * GROUP_PAD)
    return max(CHART_MIN_WIDTH, CHART_LEFT + CHART_RIGHT + n_groups * group), CHART_HEIGHT


def success_chart(rows: Sequence[dict], title: str = "") -> np.ndarray:
    """Success rate by task and variant (groups) and mode (bars) with the 95 % intervals as error bars."""
    groups = _distinct((r["task"], r["variant"]) for r in rows)
    modes = _distinct(r["mode"] for r in rows)
    by = {(r["task"], r["variant"], r["mode"]): r for r in rows}
    width, height = chart_size(len(groups), len(modes))
    group_w = (width - CHART_LEFT - CHART_RIGHT) / max(1, len(groups))
    img = np.full((height, width, 3), WHITE, np.uint8)
    px = 14
    top, bottom = 78, height - 96
    _text(img, title or "Success rate by task, mode and variant (95 % Wilson intervals)", CHART_LEFT, 30, 17,
          BLACK, width=width - CHART_LEFT - CHART_RIGHT)
    colours = {m: MODE_COLOURS.get(m, PALETTE[i % len(PALETTE)]) for i, m in enumerate(modes)}
    _legend(img, [(m, colours[m]) for m in modes], width - CHART_RIGHT, 58, px)
    # 0..100 % over the plot height, with head room above 100 % for the value labels
    ax = _Axes(img, (CHART_LEFT, top, width - CHART_RIGHT, bottom), (0.0, float(len(groups) or 1)), (0.0, 1.12))
    ax.frame([0.0, 0.25, 0.5, 0.75, 1.0], lambda t: f"{100 * t:.0f} %", px)
    _text(img, "success", CHART_LEFT - 8, top - 10, px, AXIS, "right")
    span = len(modes) * BAR_WIDTH + (len(modes) - 1) * BAR_GAP
    y_zero = ax.px(0, 0.0)[1]
    for g, (task, variant) in enumerate(groups):
        left = CHART_LEFT + g * group_w + (group_w - span) / 2
        n = 0
        for k, mode in enumerate(modes):
            r = by.get((task, variant, mode))
            if r is None:
                continue
            n = max(n, r["episodes"])
            x0 = left + k * (BAR_WIDTH + BAR_GAP)
            xc = x0 + BAR_WIDTH / 2
            y_rate = ax.px(0, r["success_rate"])[1]
            cv2.rectangle(img, (int(round(x0)), int(round(y_rate))), (int(round(x0 + BAR_WIDTH)), int(round(y_zero))),
                          colours[mode], -1)
            lo, hi = (ax.px(0, v)[1] for v in r["ci95"])
            cap = BAR_WIDTH / 4
            for a, b in (((xc, lo), (xc, hi)), ((xc - cap, lo), (xc + cap, lo)), ((xc - cap, hi), (xc + cap, hi))):
                cv2.line(img, (int(round(a[0])), int(round(a[1]))), (int(round(b[0])), int(round(b[1]))), BLACK, 2,
                         cv2.LINE_AA)
            _text(img, f"{100 * r['success_rate']:.0f} %", xc, hi - 10, 13, BLACK, "centre", width=BAR_WIDTH + BAR_GAP)
        xc = CHART_LEFT + (g + 0.5) * group_w
        _text(img, task, xc, bottom + 26, 15, BLACK, "centre", width=int(group_w) - 8)
        _text(img, variant, xc, bottom + 50, 13, MUTED, "centre", width=int(group_w) - 8)
        _text(img, f"n = {n} per mode", xc, bottom + 72, 12, MUTED, "centre", width=int(group_w) - 8)
    return img


# ============================================================================ trajectory

EXAMPLE_PICK = Pose(-0.20, 0.02, 0.03, math.radians(10.0))
EXAMPLE_PLACE = Pose(0.0, 0.02, 0.05, math.radians(95.0))


def _rest_pose() -> Pose:
    from sim.arm import ArmConfig

    return Pose(*ArmConfig().rest_position, 0.0)


def representative_pick_place(episodes: Sequence[dict]) -> tuple[Pose, Pose, str]:
    """Pick and place poses of the first succeeded operation that has them (successful episodes
    first), else a fixed example; with a caption saying where they come from."""
    ordered = [e for e in episodes if e.get("success")] + [e for e in episodes if not e.get("success")]
    for e in ordered:
        for k, op in enumerate(e.get("operations") or [], 1):
            command = op.get("command")
            if op.get("succeeded") and isinstance(command, dict):
                return (Pose.from_dict(command["pick"]), Pose.from_dict(command["place"]),
                        f"{e['task']} {e['mode']} seed {e['seed']} ({e['variant']}), step {k}")
    return EXAMPLE_PICK, EXAMPLE_PLACE, "a fixed example"


def trajectory_plot(pick: Pose, place: Pose, rest: Pose | None = None, source: str = "",
                    size: tuple[int, int] = (1000, 720)) -> np.ndarray:
    """One pick-and-place cycle of :func:`vsl.trajectory.pick_and_place_trajectory` over time:
    x, y, z (top) and the hand's yaw with its trapezoidal velocity profile (bottom)."""
    from vsl.trajectory import pick_and_place_trajectory

    rest = rest if rest is not None else _rest_pose()
    traj = pick_and_place_trajectory(rest, pick, place)
    arr = traj.as_array()
    t = arr[:, 0]
    width, height = size
    img = np.full((height, width, 3), WHITE, np.uint8)
    left, right = 90, width - 30
    _text(img, "Pick-and-place trajectory: position and yaw over time", left, 30, 17, BLACK, width=right - left)
    sub = (f"rest -> pick ({1000 * pick.x:.0f}, {1000 * pick.y:.0f}, {1000 * pick.z:.0f}) mm "
           f"{pick.yaw_deg:.0f}° -> place ({1000 * place.x:.0f}, {1000 * place.y:.0f}, {1000 * place.z:.0f}) mm "
           f"{place.yaw_deg:.0f}° -> rest; {traj.duration:.1f} s"
           + (f"; from {source}" if source else ""))
    _text(img, sub, left, 54, 12, MUTED, width=right - left)
    split = int(round(0.58 * height))
    boxes = [(left, 96, right, split - 30), (left, split + 16, right, height - 56)]
    tmax = float(t[-1])
    xticks = _nice_ticks(0.0, tmax, 8)
    xticks = [v for v in xticks if v <= tmax + 1e-9]
    # top: x, y, z in metres
    pos = arr[:, 1:4]
    lo, hi = float(pos.min()), float(pos.max())
    pad = 0.08 * (hi - lo or 1.0)
    ax = _Axes(img, boxes[0], (0.0, tmax), (lo - pad, hi + pad))
    ax.frame(_nice_ticks(lo - pad, hi + pad, 6), lambda v: f"{v:.2f}", 12, xticks, lambda v: f"{v:g}")
    names = ("x", "y", "z")
    for i, name in enumerate(names):
        ax.line(t, pos[:, i], PALETTE[i])
    _legend(img, [(f"{n} (m)", PALETTE[i]) for i, n in enumerate(names)], right, boxes[0][1] - 10, 13)
    _text(img, "position (m)", left, boxes[0][1] - 10, 13, AXIS)
    # bottom: yaw in degrees
    yaw = np.degrees(arr[:, 4])
    ylo, yhi = float(yaw.min()), float(yaw.max())
    ypad = 0.1 * (yhi - ylo or 10.0)
    bx = _Axes(img, boxes[1], (0.0, tmax), (ylo - ypad, yhi + ypad))
    bx.frame(_nice_ticks(ylo - ypad, yhi + ypad, 5), lambda v: f"{v:.0f}°", 12, xticks, lambda v: f"{v:g}")
    bx.line(t, yaw, PALETTE[3])
    _text(img, "yaw (°), trapezoidal velocity profile", left, boxes[1][1] - 10, 13, AXIS)
    _text(img, "time (s)", (left + right) / 2, height - 12, 13, AXIS, "centre")
    # segment boundaries, labelled in the top panel
    start = 0.0
    for seg in traj.segments:
        end = start + seg.duration
        for a in (ax, bx):
            u = int(round(a.px(end, 0)[0]))
            if end < tmax - 1e-9:
                for v in range(a.box[1], a.box[3], 8):
                    cv2.line(img, (u, v), (u, min(v + 4, a.box[3])), MUTED, 1)
        mid = ax.px((start + end) / 2, 0)[0]
        _text(img, seg.name.replace("_", " "), mid, boxes[0][1] + 16, 12, MUTED, "centre")
        start = end
    return img


__all__ = ["chart_size", "representative_pick_place", "success_chart", "trajectory_plot"]

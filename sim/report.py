"""The files of a study (``vsl compare --out DIR``): tables, the capability matrix, pictures.

:func:`write_report` writes into a folder

- ``results.md``, ``results.csv``: one row per task, mode and variant (episodes,
  successes, success rate with its 95 % Wilson interval, failed operations out of all,
  mean operations executed, mean planning and wall time), and in ``results.md`` symbolic
  minus direct success rate per task and variant, in percentage points;
- ``capabilities.md``, ``capabilities.csv``: Table 4.1 of the paper regenerated from the
  runs (:func:`capability_matrix`), with a line per task saying whether its column
  matches the paper's (:data:`paper_table_4_1`);
- ``episodes.json``: every episode dict;
- ``success_by_mode.png`` (:func:`success_chart`), ``trajectory.png``
  (:func:`trajectory_plot`, like Fig. 4.4) and, per task, ``TASK-before_after.png`` and
  ``TASK-match.png`` from one episode re-run in this process for its images
  (:func:`episode_pictures`, the pictures of ``vsl run --pictures``).

Pictures are drawn with OpenCV, RGB ``uint8``, with the text helpers of :mod:`vsl.overlay`.
"""

from __future__ import annotations

import csv
import io
import math
import re
import sys
from pathlib import Path
from typing import Iterable, Sequence, TextIO

import cv2
import numpy as np

from sim.study import differences, format_table
from sim.taskspec import CAPABILITIES
from vsl.errors import VslError
from vsl.geometry import Pose
from vsl.io import atomic_write_json, atomic_write_text, write_png
from vsl.overlay import put_text, text_width

TICK, NONE, CROSS = "✓", "−", "✗"  # succeeded / not exercised / exercised, never succeeded

#: Table 4.1 of the paper: which capability each of its tasks shows (True: ticked).
paper_table_4_1: dict[str, dict[str, bool]] = {
    task: dict(zip(CAPABILITIES, ticks)) for task, ticks in {
        #                     relative absolute classification turn-taking user-intervention
        "animal-puzzle":       (True,  False, False, False, False),
        "alphabet-ordering":   (True,  True,  False, False, False),
        "tower-of-hanoi":      (True,  True,  False, True,  True),
        "animals-vs-machines": (False, False, True,  True,  True),
        "domino":              (True,  False, False, True,  True),
    }.items()}

CSV_COLUMNS = ("task", "mode", "variant", "episodes", "successes", "success_rate", "ci95_low", "ci95_high",
               "operations_failed", "operations_total", "mean_operations", "planning_s", "wall_s", "broken")


# ================================================================================ tables

def _in_order(values: Iterable) -> list:
    return list(dict.fromkeys(values))


def results_csv(rows: Sequence[dict]) -> str:
    """The summary rows as CSV, columns :data:`CSV_COLUMNS`."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for r in rows:
        w.writerow([r["task"], r["mode"], r["variant"], r["episodes"], r["successes"], f"{r['success_rate']:.4f}",
                    f"{r['ci95'][0]:.4f}", f"{r['ci95'][1]:.4f}", r["operations_failed"], r["operations_total"],
                    f"{r['mean_operations']:.2f}", f"{r['planning_s']:.3f}", f"{r['wall_s']:.2f}",
                    r.get("broken", 0)])
    return buf.getvalue()


def comparison_table(rows: Sequence[dict]) -> str:
    """Symbolic minus direct success rate per task and variant (Markdown); empty without both modes."""
    diffs = differences(list(rows))
    if not diffs:
        return ""
    lines = ["| task | variant | symbolic | direct | symbolic − direct |", "|---|---|---|---|---|"]
    for d in diffs:
        lines.append(f"| {d['task']} | {d['variant']} | {100 * d['symbolic']:.0f} % | {100 * d['direct']:.0f} % | "
                     f"{d['difference_pp']:+.0f} pp |")
    return "\n".join(lines)


def _seeds(n: int) -> str:
    return "seed 0 (1 per task, mode and variant)" if n == 1 else f"seeds 0-{n - 1} ({n} per task, mode and variant)"


def results_markdown(study: dict) -> str:
    rows = study["summary"]
    episodes = study["episodes"]
    tasks = _in_order(e["task"] for e in episodes)
    parts = ["# vsl compare: results", "",
             f"Tasks: {', '.join(tasks)}; modes: {', '.join(study.get('modes') or _in_order(r['mode'] for r in rows))}; "
             f"variants: {', '.join(study.get('variants') or _in_order(r['variant'] for r in rows))}; "
             + _seeds(study["seeds"]) if study.get("seeds") else f"Tasks: {', '.join(tasks)}", "",
             "Success is the ground-truth end state; the interval is the 95 % Wilson score interval; "
             "failed ops counts executed operations (steps) that failed, out of all executed.", "",
             format_table(rows), ""]
    comparison = comparison_table(rows)
    if comparison:
        parts += ["## Symbolic against direct", "",
                  "Success rate of symbolic minus that of direct reproduction on the same seeds, "
                  "in percentage points.", "", comparison, ""]
    broken = [e for e in episodes if "error" in e]
    if broken:
        parts += ["## Episodes that broke (counted as failures)", ""]
        parts += [f"- {e['task']} {e['mode']} seed {e['seed']} ({e['variant']}): {e['error']}" for e in broken]
        parts.append("")
    return "\n".join(parts)


def exercised(episode: dict, capabilities: dict[str, Sequence[str]] | None = None) -> list[str]:
    """The capabilities an episode exercised: its ``exercised`` list, else its task file's."""
    if episode.get("exercised") is not None:
        return list(episode["exercised"])
    caps = (capabilities or {}).get(episode["task"])
    if caps is None:
        try:
            from sim.taskspec import load_task

            caps = load_task(episode["task"]).capabilities
        except VslError:
            caps = ()
    return list(caps)


def capability_matrix(episodes: Sequence[dict], capabilities: dict[str, Sequence[str]] | None = None,
                      tasks: Sequence[str] | None = None) -> dict[str, dict[str, str]]:
    """Table 4.1 from runs: ``matrix[capability][task]`` is ✓ if an episode of the task that
    exercised the capability succeeded, ✗ if some exercised it and none succeeded, − if none
    exercised it. Rows are :data:`sim.taskspec.CAPABILITIES`; columns ``tasks`` (default: the
    episodes' tasks in order). ``capabilities`` (task name: the task file's list) stands in
    for episodes without an ``exercised`` list."""
    tasks = list(tasks) if tasks is not None else _in_order(e["task"] for e in episodes)
    matrix = {c: {t: NONE for t in tasks} for c in CAPABILITIES}
    for e in episodes:
        if e["task"] not in tasks:
            continue
        for c in exercised(e, capabilities):
            if c not in matrix:
                continue
            if e.get("success"):
                matrix[c][e["task"]] = TICK
            elif matrix[c][e["task"]] == NONE:
                matrix[c][e["task"]] = CROSS
    return matrix


def paper_column(task: str) -> dict[str, str] | None:
    col = paper_table_4_1.get(task)
    return None if col is None else {c: TICK if col[c] else NONE for c in CAPABILITIES}


def paper_lines(matrix: dict[str, dict[str, str]]) -> list[str]:
    """Per task of the matrix: whether its column matches the paper's Table 4.1."""
    tasks = list(next(iter(matrix.values()))) if matrix else []
    lines = []
    for t in tasks:
        paper = paper_column(t)
        if paper is None:
            lines.append(f"{t}: not in the paper's Table 4.1")
            continue
        diff = [f"{c} {matrix[c][t]} here, {paper[c]} in the paper" for c in CAPABILITIES if matrix[c][t] != paper[c]]
        lines.append(f"{t}: matches the paper's Table 4.1" if not diff
                     else f"{t}: differs from the paper's Table 4.1: " + "; ".join(diff))
    return lines


def capabilities_markdown(matrix: dict[str, dict[str, str]], n_episodes: dict[str, int] | None = None) -> str:
    tasks = list(next(iter(matrix.values()))) if matrix else []
    head = "| capability | " + " | ".join(tasks) + " |"
    lines = ["# Capabilities (Table 4.1 of the paper, regenerated from the runs)", "", head,
             "|" + "---|" * (len(tasks) + 1)]
    for c in CAPABILITIES:
        lines.append(f"| {c} | " + " | ".join(matrix[c][t] for t in tasks) + " |")
    lines += ["", f"{TICK}: at least one episode that exercised the capability on the task succeeded; "
              f"{CROSS}: episodes exercised it and none succeeded; {NONE}: no episode exercised it."]
    if n_episodes:
        lines.append("Episodes per task: " + ", ".join(f"{t} {n_episodes.get(t, 0)}" for t in tasks) + ".")
    lines += ["", "## Against the paper", ""] + [f"- {line}" for line in paper_lines(matrix)] + [""]
    return "\n".join(lines)


def capabilities_csv(matrix: dict[str, dict[str, str]]) -> str:
    tasks = list(next(iter(matrix.values()))) if matrix else []
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["capability", *tasks])
    for c in CAPABILITIES:
        w.writerow([c, *(matrix[c][t] for t in tasks)])
    return buf.getvalue()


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
    groups = _in_order((r["task"], r["variant"]) for r in rows)
    modes = _in_order(r["mode"] for r in rows)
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
    from sim.robot import ArmConfig

    return Pose(*ArmConfig().rest_position, 0.0)


def representative_pick_place(episodes: Sequence[dict]) -> tuple[Pose, Pose, str]:
    """Pick and place poses of the first succeeded operation that has them (successful episodes
    first), else a fixed example; with a caption saying where they come from."""
    ordered = [e for e in episodes if e.get("success")] + [e for e in episodes if not e.get("success")]
    for e in ordered:
        for k, op in enumerate(e.get("operations") or [], 1):
            if op.get("succeeded") and isinstance(op.get("pick"), dict) and isinstance(op.get("place"), dict):
                return (Pose.from_dict(op["pick"]), Pose.from_dict(op["place"]),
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


# ============================================================================ episode pictures

def episode_pictures(keep: dict) -> dict[str, np.ndarray]:
    """The pictures of ``vsl run --pictures`` from a ``keep`` of :func:`sim.episode.run_episode`, by
    file name: per direct step the pick and place matches in what the robot saw
    (``stepNN_pick.png``, ``stepNN_place.png``) or why nothing matched (``stepNN_not_found.png``);
    for symbolic steps a strip of what the robot saw after each (``steps.png``); and the
    before/after strip (``before_after.png``)."""
    from vsl.overlay import match_overlay, not_found_overlay, strip

    out: dict[str, np.ndarray] = {}
    learned = keep["learned"]
    by_index = {op.index: op for op in learned.operations}
    steps = keep["result"].steps
    if steps and not hasattr(steps[0], "operation"):  # symbolic steps: what the robot saw after each
        views = [st.view.rgb for st in steps if st.view is not None]
        if views:
            out["steps.png"] = strip(views, height=240, captions=[f"{st.index}: {st.action}" for st in steps
                                                                  if st.view is not None])
        steps = ()
    for k, step in enumerate(steps, 1):
        op = by_index[step.operation]
        if step.grounded is not None and step.view is not None:
            g = step.grounded
            out[f"step{k:02d}_pick.png"] = match_overlay(op.pre_observation, step.view, g.pick_match,
                                                         f"step {k}: pick of operation {op.index}")
            out[f"step{k:02d}_place.png"] = match_overlay(op.post_observation, step.view, g.place_match,
                                                          f"step {k}: place of operation {op.index}")
        elif step.view is not None and step.missing is not None:
            out[f"step{k:02d}_not_found.png"] = not_found_overlay(step.missing, step.view, step.reason)
    first = keep.get("first_view")
    if first is None and keep["result"].steps:
        first = keep["result"].steps[0].view
    if first is not None:
        views = [learned.views[0].rgb, learned.views[-1].rgb, first.rgb, keep["final_view"].rgb]
        out["before_after.png"] = strip(views, height=360, captions=["demonstration: start", "demonstration: end",
                                                                     "reproduction: start", "reproduction: end"])
    return out


def match_picture(keep: dict, pictures: dict[str, np.ndarray] | None = None) -> np.ndarray | None:
    """One match overlay of an episode: its first pick match (direct), or, where the steps keep
    no match (symbolic), the first learned operation's object found in the first view."""
    pictures = pictures if pictures is not None else episode_pictures(keep)
    for name in sorted(pictures):
        if name.endswith("_pick.png"):
            return pictures[name]
    view = keep.get("first_view")
    learned = keep.get("learned")
    if view is None or learned is None or not learned.operations:
        return None
    from vsl.matching import find_best_match
    from vsl.overlay import match_overlay

    op = learned.operations[0]
    try:
        m = find_best_match(view, op.pre_observation, what=f"{op.name}: the object to pick")
    except VslError:
        return None
    return match_overlay(op.pre_observation, view, m,
                         f"operation {op.index}'s object in what the robot saw first (symbolic reproduction)")


def picture_episode(episodes: Sequence[dict], task: str) -> dict | None:
    """The episode of ``task`` to draw: the first successful symbolic one, else the first one."""
    mine = [e for e in episodes if e["task"] == task]
    return next((e for e in mine if e["mode"] == "symbolic" and e.get("success")), mine[0] if mine else None)


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("_") or "task"


def rerun_pictures(task: str, episode: dict) -> dict[str, np.ndarray]:
    """Re-run ``episode`` in this process (the study's workers return no images) and draw it."""
    from sim.episode import EpisodeConfig, run_episode
    from sim.taskspec import load_task

    keep: dict = {}
    run_episode(load_task(task), EpisodeConfig(mode=episode["mode"], seed=episode["seed"],
                                               variant=episode["variant"]), keep=keep)
    pictures = episode_pictures(keep)
    out = {}
    for name in ("before_after.png", "steps.png"):  # steps: what the robot saw after each operation
        if name in pictures:
            out[name] = pictures[name]
    match = match_picture(keep, pictures)
    if match is not None:
        out["match.png"] = match
    return out


# ============================================================================ the folder

def write_tables(out: Path, study: dict) -> list[Path]:
    """results.md/.csv, capabilities.md/.csv and episodes.json in ``out`` (created)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    episodes = study["episodes"]
    tasks = list(study.get("tasks") or _in_order(e["task"] for e in episodes))
    matrix = capability_matrix(episodes, study.get("tasks"), tasks)
    counts = {t: sum(e["task"] == t for e in episodes) for t in tasks}
    files = {"results.md": results_markdown(study), "results.csv": results_csv(study["summary"]),
             "capabilities.md": capabilities_markdown(matrix, counts), "capabilities.csv": capabilities_csv(matrix)}
    written = []
    for name, text in files.items():
        atomic_write_text(out / name, text)
        written.append(out / name)
    atomic_write_json(out / "episodes.json", episodes)
    written.append(out / "episodes.json")
    return written


def write_charts(out: Path, study: dict) -> list[Path]:
    """success_by_mode.png and trajectory.png in ``out``."""
    out = Path(out)
    write_png(out / "success_by_mode.png", success_chart(study["summary"]))
    pick, place, source = representative_pick_place(study["episodes"])
    write_png(out / "trajectory.png", trajectory_plot(pick, place, source=source))
    return [out / "success_by_mode.png", out / "trajectory.png"]


def write_episode_pictures(out: Path, study: dict, log: TextIO | None = None) -> list[Path]:
    """Per task, TASK-before_after.png and TASK-match.png of one episode, re-run here."""
    log = log if log is not None else sys.stderr
    out = Path(out)
    sources = study.get("task_sources") or {}
    written = []
    for task in _in_order(e["task"] for e in study["episodes"]):
        e = picture_episode(study["episodes"], task)
        print(f"pictures: re-running {task} {e['mode']} seed {e['seed']} ({e['variant']})", file=log, flush=True)
        try:
            pictures = rerun_pictures(sources.get(task, task), e)
        except Exception as err:  # a picture that cannot be made does not spoil the study's files
            print(f"pictures: {task}: {type(err).__name__}: {err}", file=log, flush=True)
            continue
        for name, image in pictures.items():
            path = out / f"{_slug(task)}-{name}"
            write_png(path, image)
            written.append(path)
    return written


def write_report(out: Path, study: dict, pictures: bool = True, log: TextIO | None = None) -> list[Path]:
    """Everything of the module docstring in ``out``; ``pictures=False`` leaves out the episode
    re-runs (tables and charts only). Returns the files written."""
    written = write_tables(out, study) + write_charts(out, study)
    if pictures:
        written += write_episode_pictures(out, study, log)
    return written


__all__ = ["paper_table_4_1", "capability_matrix", "paper_lines", "results_csv", "results_markdown",
           "capabilities_markdown", "capabilities_csv", "comparison_table", "success_chart", "chart_size",
           "trajectory_plot", "representative_pick_place", "episode_pictures", "match_picture",
           "picture_episode", "write_report", "write_tables", "write_charts", "write_episode_pictures"]

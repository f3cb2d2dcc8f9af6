"""The study's charts, drawn with matplotlib (the optional ``plots`` extra): the success rate
by task, variant and mode with its 95 % intervals, and one pick-and-place cycle over time
(like Fig. 4.4 of the paper). Each is written as PNG and SVG.

Without matplotlib, :func:`plots_missing` says why and the study leaves the charts out.
Figures are made with :class:`matplotlib.figure.Figure` directly (no pyplot, no global
state), so drawing is safe in any process.
"""

from __future__ import annotations

import importlib.util
import io
import math
from pathlib import Path
from typing import Sequence

from sim.experiments.records import EpisodeRecord, records
from vsl.geometry import Pose
from vsl.io import atomic_write_bytes

MODE_COLOURS = {"symbolic": "#2c6fbb", "direct": "#e07b24"}
PALETTE = ("#2c6fbb", "#e07b24", "#3a9a4a", "#b8403a", "#7d5ba6", "#8c6d31")


def plots_missing() -> str | None:
    """Why the charts cannot be drawn here (None: they can)."""
    if importlib.util.find_spec("matplotlib") is None:
        return "matplotlib is not installed (pip install -e '.[plots]')"
    return None


def _figure(width_in: float, height_in: float):
    from matplotlib.figure import Figure

    return Figure(figsize=(width_in, height_in), dpi=100, layout="constrained")


def save_figure(fig, path: Path) -> list[Path]:
    """``fig`` as ``path`` (PNG) and beside it as SVG, each written whole or not at all."""
    written = []
    for suffix in (".png", ".svg"):
        buf = io.BytesIO()
        fig.savefig(buf, format=suffix[1:], metadata={"Software": None} if suffix == ".png" else {"Date": None})
        target = Path(path).with_suffix(suffix)
        atomic_write_bytes(target, buf.getvalue())
        written.append(target)
    return written


def _distinct(values) -> list:
    return list(dict.fromkeys(values))


def success_chart(rows: Sequence[dict], title: str = ""):
    """Success rate by task and variant (groups) and mode or planner (bars), with the 95 %
    Wilson intervals as error bars; a matplotlib Figure."""
    from sim.experiments.summary import arm_of

    groups = _distinct((r["task"], r["variant"]) for r in rows)
    arms = _distinct(arm_of(r) for r in rows)
    by = {(r["task"], r["variant"], arm_of(r)): r for r in rows}
    fig = _figure(max(7.2, 1.2 + 0.55 * len(groups) * max(2, len(arms))), 4.8)
    ax = fig.add_subplot()
    width = min(0.8 / max(1, len(arms)), 0.3)
    for k, arm in enumerate(arms):
        xs, ys, lo, hi = [], [], [], []
        for g, key in enumerate(groups):
            r = by.get((*key, arm))
            if r is None:
                continue
            xs.append(g + width * (k + 0.5 - len(arms) / 2))
            ys.append(100 * r["success_rate"])
            # the Wilson interval holds the rate; at 0 or 1 rounding can put it a hair outside
            lo.append(max(0.0, 100 * (r["success_rate"] - r["ci95"][0])))
            hi.append(max(0.0, 100 * (r["ci95"][1] - r["success_rate"])))
        colour = MODE_COLOURS.get(arm, PALETTE[k % len(PALETTE)])
        bars = ax.bar(xs, ys, width * 0.92, yerr=[lo, hi], capsize=4, color=colour, label=arm,
                      error_kw={"elinewidth": 1.2, "ecolor": "black"})
        ax.bar_label(bars, labels=[f"{y:.0f} %" for y in ys], padding=14, fontsize=8)
    n = {key: max((by[(*key, a)]["episodes"] for a in arms if (*key, a) in by), default=0) for key in groups}
    ax.set_xticks(range(len(groups)), [f"{t}\n{v}\nn = {n[(t, v)]}" for t, v in groups], fontsize=8)
    ax.set_ylim(0, 118)
    ax.set_xlim(-0.6, len(groups) - 0.4)
    ax.set_yticks([0, 25, 50, 75, 100], [f"{v} %" for v in (0, 25, 50, 75, 100)])
    ax.set_ylabel("success rate")
    ax.set_title(title or "Success rate by task, variant and mode (95 % Wilson intervals)", fontsize=11, loc="left",
                 pad=22)
    ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncols=len(arms), fontsize=8, frameon=False)
    ax.spines[["top", "right"]].set_visible(False)
    return fig


# ============================================================================ trajectory

EXAMPLE_PICK = Pose(-0.20, 0.02, 0.03, math.radians(10.0))
EXAMPLE_PLACE = Pose(0.0, 0.02, 0.05, math.radians(95.0))


def _rest_pose() -> Pose:
    from sim.arm import ArmConfig

    return Pose(*ArmConfig().rest_position, 0.0)


def representative_pick_place(episodes: Sequence[EpisodeRecord | dict]) -> tuple[Pose, Pose, str]:
    """Pick and place poses of the first succeeded operation that has them (successful episodes
    first), else a fixed example; with a caption saying where they come from."""
    recs = records(episodes)
    ordered = [e for e in recs if e.success] + [e for e in recs if not e.success]
    for e in ordered:
        for k, step in enumerate(e.steps, 1):
            if step.succeeded and step.command is not None and "pick" in step.command and "place" in step.command:
                return (Pose.from_dict(step.command["pick"]), Pose.from_dict(step.command["place"]),
                        f"{e.task} {e.mode} seed {e.seed} ({e.variant}), step {k}")
    return EXAMPLE_PICK, EXAMPLE_PLACE, "a fixed example"


def trajectory_plot(pick: Pose, place: Pose, rest: Pose | None = None, source: str = ""):
    """One pick-and-place cycle of :func:`vsl.execution.trajectory.pick_and_place_trajectory` over time:
    x, y, z (top) and the hand's yaw with its trapezoidal velocity profile (bottom), the
    segments marked; a matplotlib Figure."""
    import numpy as np

    from vsl.execution.trajectory import pick_and_place_trajectory

    rest = rest if rest is not None else _rest_pose()
    traj = pick_and_place_trajectory(rest, pick, place)
    arr = traj.as_array()
    t = arr[:, 0]
    fig = _figure(10.0, 7.2)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=[3, 2])
    for i, name in enumerate(("x", "y", "z")):
        top.plot(t, arr[:, 1 + i], color=PALETTE[i], label=f"{name} (m)")
    top.set_ylabel("position (m)")
    top.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False)
    bottom.plot(t, np.degrees(arr[:, 4]), color=PALETTE[3])
    bottom.set_ylabel("yaw (°)")
    bottom.set_xlabel("time (s)")
    start = 0.0
    for seg in traj.segments:
        end = start + seg.duration
        for a in (top, bottom):
            if end < t[-1] - 1e-9:
                a.axvline(end, color="0.6", linestyle=":", linewidth=0.8)
        top.annotate(seg.name.replace("_", " "), ((start + end) / 2, 1.0), xycoords=("data", "axes fraction"),
                     ha="center", va="bottom", fontsize=7, color="0.35")
        start = end
    fig.suptitle("Pick-and-place trajectory: position and yaw over time (trapezoidal rotation)", fontsize=11)
    top.set_title(f"rest → pick ({1000 * pick.x:.0f}, {1000 * pick.y:.0f}, {1000 * pick.z:.0f}) mm "
                  f"{pick.yaw_deg:.0f}° → place ({1000 * place.x:.0f}, {1000 * place.y:.0f}, "
                  f"{1000 * place.z:.0f}) mm {place.yaw_deg:.0f}° → rest; {traj.duration:.1f} s"
                  + (f"; from {source}" if source else ""), fontsize=8, color="0.35", pad=14)
    for a in (top, bottom):
        a.spines[["top", "right"]].set_visible(False)
    return fig


__all__ = ["plots_missing", "representative_pick_place", "save_figure", "success_chart", "trajectory_plot"]

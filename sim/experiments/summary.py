"""The numbers of a study: one row per task, mode, planner and variant, success rates with
their 95 % Wilson intervals, symbolic minus direct, and the tables in Markdown."""

from __future__ import annotations

import math
import statistics
from typing import Iterable

from sim.experiments.records import EpisodeRecord, records


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a success rate."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


def _in_order(values) -> list:
    """The distinct values in the order they first appear."""
    return list(dict.fromkeys(values))


def planner_of(episode: EpisodeRecord | dict) -> str:
    """The planner of a symbolic episode (its own field, else its settings); "" for direct replay."""
    return (episode if isinstance(episode, EpisodeRecord) else EpisodeRecord.from_dict(episode)).planner


def arm_of(row: dict) -> str:
    """What a summary row's reproduction was: ``direct``, ``symbolic``, or ``symbolic (PLANNER)``
    in a study that compares planners."""
    if row.get("planners_compared") and row.get("planner"):
        return f"{row['mode']} ({row['planner']})"
    return row["mode"]


def _row(task: str, mode: str, planner: str, variant: str, es: list[EpisodeRecord]) -> dict:
    wins = sum(e.success for e in es)
    ops = [len(e.steps) for e in es]
    steps = [s for e in es for s in e.steps]
    failed = sum(not s.succeeded for s in steps)
    # the robot's belief against ground truth: it believed a step that failed, or doubted one that held
    believed_failed = sum(s.believed and not s.succeeded for s in steps)
    doubted_held = sum(not s.believed and s.succeeded for s in steps)
    planning = [e.planning_s for e in es]
    wall = [e.wall_s for e in es if e.error is None]
    lo, hi = wilson(wins, len(es))
    return {"task": task, "mode": mode, "planner": planner, "variant": variant, "episodes": len(es),
            "successes": wins, "success_rate": wins / len(es), "ci95": [lo, hi], "operations_failed": failed,
            "believed_but_failed": believed_failed, "doubted_but_held": doubted_held,
            "operations_total": sum(ops), "mean_operations": statistics.mean(ops) if ops else 0.0,
            "planning_s": statistics.mean(planning) if planning else 0.0,
            "wall_s": statistics.mean(wall) if wall else 0.0, "broken": sum(e.error is not None for e in es)}


def summarise(episodes: Iterable[EpisodeRecord | dict]) -> list[dict]:
    """One row per task, mode, planner and variant: tasks, then variants, then modes and
    planners in the order the episodes first show them (the order they were asked for). With
    more than one planner, each row says ``planners_compared``."""
    episodes = records(episodes)
    tasks = _in_order(e.task for e in episodes)
    variants = _in_order(e.variant for e in episodes)
    arms = _in_order((e.mode, e.planner) for e in episodes)
    groups: dict[tuple[str, str, str, str], list[EpisodeRecord]] = {}
    for e in episodes:
        groups.setdefault((e.task, e.mode, e.planner, e.variant), []).append(e)
    keys = sorted(groups, key=lambda k: (tasks.index(k[0]), variants.index(k[3]), arms.index((k[1], k[2]))))
    several = len({p for m, p in arms if m == "symbolic"}) > 1
    rows = [_row(*key, groups[key]) for key in keys]
    for r in rows:
        r["planners_compared"] = several
    return rows


def differences(rows: list[dict], a: str = "symbolic", b: str = "direct") -> list[dict]:
    """Per task, variant (and planner of mode ``a``, with several) with both modes: mode
    ``a``'s success rate minus mode ``b``'s, in percentage points."""
    out = []
    for r in rows:
        if r["mode"] != a:
            continue
        rb = next((x for x in rows if x["mode"] == b and x["task"] == r["task"] and x["variant"] == r["variant"]), None)
        if rb is None:
            continue
        out.append({"task": r["task"], "variant": r["variant"], "planner": r.get("planner", ""),
                    "planners_compared": r.get("planners_compared", False), a: r["success_rate"],
                    b: rb["success_rate"], "difference_pp": 100.0 * (r["success_rate"] - rb["success_rate"])})
    return out


def format_table(rows: list[dict]) -> str:
    head = ("| task | mode | variant | success | 95 % interval | failed ops | belief ≠ truth | mean ops | "
            "planning s | wall s |")
    lines = [head, "|" + "---|" * 10]
    for r in rows:
        lines.append(f"| {r['task']} | {arm_of(r)} | {r['variant']} | {r['successes']}/{r['episodes']} | "
                     f"{100 * r['ci95'][0]:.0f}-{100 * r['ci95'][1]:.0f} % | "
                     f"{r['operations_failed']}/{r['operations_total']} | "
                     f"{r.get('believed_but_failed', 0)} + {r.get('doubted_but_held', 0)} | {r['mean_operations']:.1f} | "
                     f"{r['planning_s']:.2f} | {r['wall_s']:.1f} |")
    return "\n".join(lines)


def pivot_table(rows: list[dict]) -> str:
    """Successes per task (rows) against every variant and mode or planner (columns), in
    Markdown; empty for a study with a single column."""
    columns = _in_order((r["variant"], arm_of(r)) for r in rows)
    if len(columns) < 2:
        return ""
    cell = {(r["task"], r["variant"], arm_of(r)): f"{r['successes']}/{r['episodes']}" for r in rows}
    lines = ["| task | " + " | ".join(f"{arm} · {variant}" for variant, arm in columns) + " |",
             "|---|" + "---|" * len(columns)]
    for task in _in_order(r["task"] for r in rows):
        lines.append(f"| {task} | " + " | ".join(cell.get((task, v, a), "") for v, a in columns) + " |")
    return "\n".join(lines)


__all__ = ["wilson", "summarise", "differences", "format_table", "pivot_table", "planner_of", "arm_of"]

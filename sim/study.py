"""Symbolic against direct reproduction on the same seeds: the episodes and the summary table."""

from __future__ import annotations

import math
import os
import statistics
from concurrent.futures import ProcessPoolExecutor
from typing import Callable

from sim.episode import EpisodeConfig, run_episode
from sim.taskspec import load_task

MODES = ("symbolic", "direct")


def _episode(job: tuple[str, str, int, str]) -> dict:
    task, mode, seed, variant = job
    try:
        r = run_episode(load_task(task), EpisodeConfig(mode=mode, seed=seed, variant=variant))
    except Exception as e:  # an episode that breaks is a failed episode, not a failed study
        return {"task": task, "mode": mode, "seed": seed, "variant": variant, "success": False,
                "error": f"{type(e).__name__}: {e}", "operations": [], "timings": {}, "reproduction": {}}
    r.pop("learned", None)
    return r


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a success rate."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


def summarise(episodes: list[dict]) -> list[dict]:
    rows = []
    keys = sorted({(e["task"], e["mode"], e["variant"]) for e in episodes})
    for task, mode, variant in keys:
        es = [e for e in episodes if (e["task"], e["mode"], e["variant"]) == (task, mode, variant)]
        wins = sum(bool(e["success"]) for e in es)
        ops = [len(e["operations"]) for e in es]
        failed = sum(not o.get("succeeded", False) for e in es for o in e["operations"])
        planning = [e["reproduction"].get("planning_s", 0.0) for e in es]
        wall = [e["timings"].get("wall_s", 0.0) for e in es if e["timings"]]
        lo, hi = wilson(wins, len(es))
        rows.append({"task": task, "mode": mode, "variant": variant, "episodes": len(es), "successes": wins,
                     "success_rate": wins / len(es), "ci95": [lo, hi], "operations_failed": failed,
                     "operations_total": sum(ops), "mean_operations": statistics.mean(ops) if ops else 0.0,
                     "planning_s": statistics.mean(planning) if planning else 0.0,
                     "wall_s": statistics.mean(wall) if wall else 0.0})
    return rows


def format_table(rows: list[dict]) -> str:
    head = "| task | mode | variant | success | 95 % interval | failed ops | mean ops | planning s | wall s |"
    lines = [head, "|" + "---|" * 9]
    for r in rows:
        lines.append(f"| {r['task']} | {r['mode']} | {r['variant']} | {r['successes']}/{r['episodes']} | "
                     f"{100 * r['ci95'][0]:.0f}-{100 * r['ci95'][1]:.0f} % | "
                     f"{r['operations_failed']}/{r['operations_total']} | {r['mean_operations']:.1f} | "
                     f"{r['planning_s']:.2f} | {r['wall_s']:.1f} |")
    return "\n".join(lines)


def compare(task: str, seeds: int, variants: tuple[str, ...] = ("standard",), workers: int = 0,
            progress: Callable[[int, int], None] | None = None, modes: tuple[str, ...] = MODES) -> dict:
    load_task(task)  # fail early on a bad name
    jobs = [(task, mode, seed, variant) for variant in variants for seed in range(seeds) for mode in modes]
    workers = workers or os.cpu_count() or 1
    episodes = []
    with ProcessPoolExecutor(max_workers=workers) as pool:
        for k, r in enumerate(pool.map(_episode, jobs), 1):
            episodes.append(r)
            if progress is not None:
                progress(k, len(jobs))
    return {"summary": summarise(episodes), "episodes": episodes}

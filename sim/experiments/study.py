"""Symbolic against direct reproduction on the same seeds: the episodes and the summary table.

:func:`compare` runs every (task, mode, seed, variant) episode in one process pool;
:func:`summarise` turns the episodes into one row per task, mode and variant and
:func:`format_table` into Markdown. Files and pictures of a study are in :mod:`sim.experiments.report`.
"""

from __future__ import annotations

import math
import os
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Callable, NamedTuple, Sequence, TextIO

from sim.experiments.episode import MODES, EpisodeConfig, run_episode
from sim.taskfile import load_task
from sim.taskspec import TaskSpec
from sim.experiments.variants import VARIANTS
from vsl.errors import VslError

class Job(NamedTuple):
    """One episode of a study."""

    task: str  # a built-in task's name or a task file's path
    mode: str
    seed: int
    variant: str


def _episode(job: Job) -> dict:
    job = Job(*job)
    name = job.task
    try:
        spec = load_task(job.task)
        name = spec.name
        config = EpisodeConfig(mode=job.mode, seed=job.seed, variant=job.variant)
        return run_episode(spec, config).to_dict(with_learned=False)
    except Exception as e:  # an episode that breaks is a failed episode, not a failed study
        return _broken(job, name, e)


def _broken(job: Job, name: str, error: BaseException) -> dict:
    return {"task": name, "mode": job.mode, "seed": job.seed, "variant": job.variant, "success": False,
            "error": f"{type(error).__name__}: {error}", "operations": [], "timings": {}, "reproduction": {}}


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


def summarise(episodes: list[dict]) -> list[dict]:
    """One row per task, mode and variant: tasks, then variants, then modes in the order the
    episodes first show them (the order they were asked for)."""
    rows = []
    tasks = _in_order(e["task"] for e in episodes)
    variants = _in_order(e["variant"] for e in episodes)
    modes = _in_order(e["mode"] for e in episodes)
    groups: dict[tuple[str, str, str], list[dict]] = {}
    for e in episodes:
        groups.setdefault((e["task"], e["mode"], e["variant"]), []).append(e)
    keys = sorted(groups, key=lambda k: (tasks.index(k[0]), variants.index(k[2]), modes.index(k[1])))
    for task, mode, variant in keys:
        es = groups[(task, mode, variant)]
        wins = sum(bool(e["success"]) for e in es)
        ops = [len(e.get("operations") or []) for e in es]
        steps = [o for e in es for o in e.get("operations") or []]
        failed = sum(not o.get("succeeded", False) for o in steps)
        # the robot's belief against ground truth: it believed a step that failed, or doubted one that held
        believed_failed = sum(bool(o.get("believed")) and not o.get("succeeded", False) for o in steps)
        doubted_held = sum(not o.get("believed") and bool(o.get("succeeded", False)) for o in steps)
        planning = [(e.get("reproduction") or {}).get("planning_s", 0.0) for e in es]
        wall = [e["timings"].get("wall_s", 0.0) for e in es if e.get("timings")]
        lo, hi = wilson(wins, len(es))
        rows.append({"task": task, "mode": mode, "variant": variant, "episodes": len(es), "successes": wins,
                     "success_rate": wins / len(es), "ci95": [lo, hi], "operations_failed": failed,
                     "believed_but_failed": believed_failed, "doubted_but_held": doubted_held,
                     "operations_total": sum(ops), "mean_operations": statistics.mean(ops) if ops else 0.0,
                     "planning_s": statistics.mean(planning) if planning else 0.0,
                     "wall_s": statistics.mean(wall) if wall else 0.0,
                     "broken": sum("error" in e for e in es)})
    return rows


def differences(rows: list[dict], a: str = "symbolic", b: str = "direct") -> list[dict]:
    """Per task and variant with both modes: mode ``a``'s success rate minus mode ``b``'s, in
    percentage points."""
    by = {(r["task"], r["variant"], r["mode"]): r for r in rows}
    out = []
    for task, variant in _in_order((r["task"], r["variant"]) for r in rows):
        ra, rb = by.get((task, variant, a)), by.get((task, variant, b))
        if ra is None or rb is None:
            continue
        out.append({"task": task, "variant": variant, a: ra["success_rate"], b: rb["success_rate"],
                    "difference_pp": 100.0 * (ra["success_rate"] - rb["success_rate"])})
    return out


def format_table(rows: list[dict]) -> str:
    head = ("| task | mode | variant | success | 95 % interval | failed ops | belief ≠ truth | mean ops | "
            "planning s | wall s |")
    lines = [head, "|" + "---|" * 10]
    for r in rows:
        lines.append(f"| {r['task']} | {r['mode']} | {r['variant']} | {r['successes']}/{r['episodes']} | "
                     f"{100 * r['ci95'][0]:.0f}-{100 * r['ci95'][1]:.0f} % | "
                     f"{r['operations_failed']}/{r['operations_total']} | "
                     f"{r.get('believed_but_failed', 0)} + {r.get('doubted_but_held', 0)} | {r['mean_operations']:.1f} | "
                     f"{r['planning_s']:.2f} | {r['wall_s']:.1f} |")
    return "\n".join(lines)


def _format_seconds(s: float) -> str:
    s = int(round(s))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


class ProgressBar:
    """A text bar on ``stream``: ``label [#####     ] 12/40  30 %  elapsed 1:02  ETA 2:25``.

    On a terminal it is redrawn in place (``\\r``) at every call; otherwise (a log, a pipe)
    a line is written each time another tenth of the jobs is done, and at the end.
    """

    def __init__(self, label: str, stream: TextIO | None = None, width: int = 24,
                 clock: Callable[[], float] = time.monotonic, tty: bool | None = None):
        self.label, self.width, self.clock = label, width, clock
        self.stream = stream if stream is not None else sys.stderr
        self.tty = tty if tty is not None else bool(getattr(self.stream, "isatty", lambda: False)())
        self.start = clock()
        self.tenths = 0  # tenths already reported (not on a terminal)

    def line(self, done: int, total: int) -> str:
        elapsed = self.clock() - self.start
        frac = done / total if total else 1.0
        eta = _format_seconds(elapsed * (total - done) / done) if done else "?"
        bar = "#" * int(self.width * frac)
        return (f"{self.label} [{bar:<{self.width}}] {done}/{total} {100 * frac:3.0f} %  "
                f"elapsed {_format_seconds(elapsed)}  ETA {eta}")

    def __call__(self, done: int, total: int) -> None:
        if self.tty:
            end = "\n" if done >= total else ""
            print("\r" + self.line(done, total), end=end, file=self.stream, flush=True)
            return
        tenths = 10 * done // total if total else 10
        if tenths > self.tenths or done >= total:
            self.tenths = tenths
            print(self.line(done, total), file=self.stream, flush=True)


def knows_variant(spec: TaskSpec, name: str) -> bool:
    """Whether ``name`` is a variant of every task (:data:`sim.experiments.variants.VARIANTS`) or one the
    task file defines."""
    own = getattr(spec, "variant", None)  # task files may define variants of their own
    return name in VARIANTS or (own is not None and own(name) is not None)


def jobs_for(tasks: Sequence[str], seeds: int, variants: Sequence[str], modes: Sequence[str],
             specs: Sequence[TaskSpec] | None = None) -> list[Job]:
    """Every episode of a study, task by task, then variant, seed and mode (so that the two
    modes of one seed run side by side); with ``specs`` a task runs only the variants it knows."""
    specs = list(specs) if specs is not None else [None] * len(tasks)
    return [Job(task, mode, seed, variant) for task, spec in zip(tasks, specs) for variant in variants
            if spec is None or knows_variant(spec, variant) for seed in range(seeds) for mode in modes]


def check_study(tasks: Sequence[str], seeds: int, variants: Sequence[str], modes: Sequence[str]) -> list[TaskSpec]:
    """Fail early, before anything runs, on a bad task, variant, mode or count; returns the
    tasks' specifications. A variant must be known to at least one of the tasks (a variant
    that a task file defines runs on that task only)."""
    if not tasks:
        raise VslError("no task to compare (name one or more tasks, or --all)")
    if seeds < 1:
        raise VslError(f"--seeds must be at least 1, got {seeds}")
    if not modes:
        raise VslError("no mode to run (symbolic, direct)")
    for m in modes:
        if m not in MODES:
            raise VslError(f"unknown mode {m!r} (known: {', '.join(MODES)})")
    if not variants:
        raise VslError("no variant to run")
    specs = [load_task(t) for t in tasks]
    named: dict[str, str] = {}
    for t, spec in zip(tasks, specs):
        if spec.name in named:
            raise VslError(f"{t} and {named[spec.name]} are both named {spec.name!r}; a study tells tasks apart "
                           "by name (rename one)")
        named[spec.name] = t
    for v in variants:
        if not any(knows_variant(spec, v) for spec in specs):
            own = [tv.name for spec in specs for tv in getattr(spec, "variants", ())]
            raise VslError(f"unknown variant {v!r} (known: {', '.join(dict.fromkeys([*VARIANTS, *own]))})")
    return specs


def compare(task: str | Sequence[str], seeds: int, variants: Sequence[str] = ("standard",), workers: int = 0,
            progress: Callable[[int, int], None] | None = None, modes: Sequence[str] = MODES) -> dict:
    """Run ``modes`` on seeds ``0 .. seeds-1`` and ``variants`` of one task or several, in one
    pool of ``workers`` processes (0: all cores). Returns the summary rows, the episodes in
    job order, the study's tasks (name: capabilities from the task file; name: what was
    given, a name or a path), seeds, variants, modes and wall time."""
    t0 = time.perf_counter()
    tasks = [task] if isinstance(task, str) else _in_order(task)
    variants, modes = tuple(_in_order(variants)), tuple(_in_order(modes))
    specs = check_study(tasks, seeds, variants, modes)
    name_of = {t: spec.name for t, spec in zip(tasks, specs)}
    name_of_source = {spec.name: t for t, spec in zip(tasks, specs)}  # to load a task again by its name
    jobs = jobs_for(tasks, seeds, variants, modes, specs)
    workers = max(1, min(workers or os.cpu_count() or 1, len(jobs)))
    episodes: list[dict | None] = [None] * len(jobs)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(_episode, job): k for k, job in enumerate(jobs)}
        for done, future in enumerate(as_completed(futures), 1):
            k = futures[future]
            try:
                episodes[k] = future.result()
            except Exception as e:  # the worker process itself died (BrokenProcessPool): still a failed episode
                episodes[k] = _broken(jobs[k], name_of[jobs[k].task], e)
            if progress is not None:
                progress(done, len(jobs))
    return {"summary": summarise(episodes), "episodes": episodes,
            "tasks": {spec.name: list(spec.capabilities) for spec in specs}, "task_sources": name_of_source,
            "seeds": seeds, "variants": list(variants), "modes": list(modes), "wall_s": time.perf_counter() - t0}

"""Planning benchmark: Tower of Hanoi with 3 to 8 disks, from PDDL files on disk to a validated plan.

``vsl bench planning`` prints, per number of disks, the time to emit the
PDDL text, and per planner the wall time of :func:`symbolic.planning.plan` on the two
files (reading them into the model records, planning, and replaying the plan on the
problem as read) with the plan length next to the optimum 2^n - 1 (the median of 3 runs
when a run takes under 2 s). Planners are warmed up once on 3 disks
first, so the numbers do not include the first call's imports (reported
separately as "cold"). Pyperplan gets its own, shorter timeout.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from symbolic.model import Domain, Predicate, Problem, Schema
from symbolic.pddl import domain_text, problem_text, write_pddl
from symbolic.planning import PlanResult, PlanStatus, plan

Say = Callable[[str], None]

BASES = ("base1", "base2", "base3")
PLANNERS = ("fast-downward", "fast-downward-opt", "pyperplan")


def hanoi_model(disks: int) -> tuple[Domain, Problem]:
    """Hanoi with ``disks`` disks ``d1`` (smallest) .. ``dn`` on base1, to be moved to base3."""
    domain = Domain(
        "hanoi",
        (("place", None), ("disk", "place"), ("base", "place")),
        (
            Predicate("on", (("?x", "disk"), ("?y", "place"))),
            Predicate("clear", (("?x", "place"),)),
            Predicate("smaller", (("?x", "disk"), ("?y", "place"))),
        ),
        (
            Schema(
                "move",
                (("?d", "disk"), ("?from", "place"), ("?to", "place")),
                frozenset({("on", "?d", "?from"), ("clear", "?d"), ("clear", "?to"), ("smaller", "?d", "?to")}),
                frozenset({("on", "?d", "?to"), ("clear", "?from")}),
                frozenset({("on", "?d", "?from"), ("clear", "?to")}),
            ),
        ),
    )
    names = [f"d{i}" for i in range(1, disks + 1)]

    def tower(base: str) -> set[tuple[str, ...]]:
        below = [base, *reversed(names)]
        return {("on", disk, under) for under, disk in zip(below, below[1:])}

    smaller = {("smaller", d, b) for d in names for b in BASES}
    smaller |= {("smaller", d, e) for i, d in enumerate(names) for e in names[i + 1 :]}
    init = tower("base1") | smaller | {("clear", names[0]), ("clear", "base2"), ("clear", "base3")}
    problem = Problem(
        f"hanoi-{disks}",
        "hanoi",
        tuple((d, "disk") for d in names) + tuple((b, "base") for b in BASES),
        frozenset(init),
        frozenset(tower("base3")),
    )
    return domain, problem


@dataclass(frozen=True)
class Row:
    disks: int
    emit_seconds: float  # median time to make the domain and problem text
    results: tuple[PlanResult, ...]  # one per planner, in the order asked for


def _median_seconds(job: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        job()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


WIDTH = 17


def _cell(result: PlanResult) -> str:
    if result.status is PlanStatus.SOLVED:
        return f"{result.seconds:10.3f} s {result.length:4d}"
    if result.status is PlanStatus.TIMEOUT:
        return f"{'timeout':>{WIDTH}}"
    return f"{result.status.value:>{WIDTH}}"


def _timed_plan(paths: tuple[Path, Path], planner: str, timeout: float, repeats: int) -> PlanResult:
    """The run with the median time among up to ``repeats`` (one only if it took over 2 s)."""
    results = [plan(paths, planner, timeout=timeout)]
    if results[0].status is PlanStatus.SOLVED and results[0].seconds < 2.0:
        results += [plan(paths, planner, timeout=timeout) for _ in range(repeats - 1)]
    results.sort(key=lambda r: r.seconds)
    return results[len(results) // 2]


def run(
    sizes: Sequence[int] = range(3, 9),
    planners: Sequence[str] = PLANNERS,
    timeout: float = 30.0,
    pyperplan_timeout: float = 8.0,
    repeats: int = 3,
    say: Say = print,
) -> list[Row]:
    """Benchmark ``planners`` on Hanoi of each size in ``sizes``; print a table and return the rows."""
    rows: list[Row] = []
    with tempfile.TemporaryDirectory(prefix="vsl-bench-planning-") as scratch:
        warm = write_pddl(Path(scratch) / "warm", *hanoi_model(3))
        for name in planners:
            start = time.perf_counter()
            plan(warm, name, timeout=timeout)
            say(f"cold start of {name} (imports, engine set-up) on 3 disks: {time.perf_counter() - start:.3f} s")
        say("")
        say("time from the PDDL files to a validated plan, and its length (optimum 2^n - 1)")
        say(f"{'disks':>5} {'emit PDDL':>10} {'optimum':>8} " + " ".join(f"{n:>{WIDTH}}" for n in planners))
        for disks in sizes:
            domain, problem = hanoi_model(disks)
            emit = _median_seconds(lambda: (domain_text(domain), problem_text(problem)), 5)
            paths = write_pddl(Path(scratch) / f"hanoi-{disks}", domain, problem)
            results = tuple(
                _timed_plan(paths, name, pyperplan_timeout if name.startswith("pyperplan") else timeout, repeats)
                for name in planners
            )
            rows.append(Row(disks, emit, results))
            say(
                f"{disks:5d} {emit * 1000:7.2f} ms {2**disks - 1:8d} " + " ".join(_cell(r) for r in results)
            )
    for row in rows:
        for result in row.results:
            if result.status not in (PlanStatus.SOLVED, PlanStatus.TIMEOUT):
                say(f"{row.disks} disks, {result.planner}: {result.message}")
    return rows

"""A benchmark of ``vsl plan``'s library path on STRIPS problems of the planning competitions.

``vsl bench strips [--folder FOLDER]`` (default ``tests/data/ipc``) plans every problem of
every domain folder in FOLDER with :func:`symbolic.planning.plan` (what ``vsl plan DOMAIN PROBLEM``
calls) and prints the table domains x problems: solved or not, plan length, the wall time of the
whole call (reading the files, planning, replaying the plan on the problem as read), and each
validation on its own, done again by :func:`symbolic.planning.validate` (unified-planning's plan
validator, then :func:`symbolic.core.check_plan` on the model records). An optimal planner (``--optimal``,
default ``fast-downward-opt``; ``none`` to skip) adds its plan length per problem, compared with
the optimum where a closed form gives it (:func:`known_optimum`); elsewhere its length is the
optimum as computed, not as recorded anywhere.

A folder holds ``domain.pddl`` and problems ``p01.pddl``, ``p02.pddl``, ... or, for a domain with
one domain file per problem, ``domain01.pddl`` beside ``p01.pddl``. A problem whose files use PDDL
this project does not read is listed as refused, with the one-line reason.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from symbolic.model import PddlError
from symbolic.pddl import read_model
from symbolic.planning import PlanResult, Verdicts, plan, validate

Say = Callable[[str], None]
DEFAULT_FOLDER = Path(__file__).resolve().parents[1] / "tests" / "data" / "ipc"


@dataclass(frozen=True)
class BenchProblem:
    """One problem of the benchmark: its domain folder's name, its own name and both files."""

    domain: str
    name: str
    domain_path: Path
    problem_path: Path


@dataclass(frozen=True)
class Row:
    """What one problem gave; ``refused`` is the reader's one line when the files were refused."""

    problem: BenchProblem
    result: PlanResult | None
    verdicts: Verdicts | None
    optimal: PlanResult | None
    optimum: tuple[int, str] | None
    refused: str = ""

    @property
    def validated(self) -> bool:
        """Solved, and the plan accepted by both validators when checked again."""
        return self.result is not None and self.result.solved and self.verdicts is not None and not self.verdicts.problems


def problems(folder: str | Path = DEFAULT_FOLDER) -> list[BenchProblem]:
    """The problems ``pNN.pddl`` of each domain folder of ``folder``, sorted, each with its domain file."""
    found: list[BenchProblem] = []
    for sub in sorted(p for p in Path(folder).iterdir() if p.is_dir()):
        for problem in sorted(sub.glob("p[0-9]*.pddl")):
            own = sub / f"domain{problem.stem[1:]}.pddl"
            found.append(BenchProblem(sub.name, problem.stem, own if own.is_file() else sub / "domain.pddl", problem))
    return found


def known_optimum(problem: BenchProblem) -> tuple[int, str] | None:
    """The optimal plan length where a closed form gives it, with the form; else ``None``.

    Gripper (two grippers, all n balls from one room to the other): every ball is picked and
    dropped once, and the robot crosses ceil(n/2) times with balls and ceil(n/2) - 1 times back,
    so 2n + 2 ceil(n/2) - 1 steps, which is 3n - 1 for even n (11 for the 4 balls of the first problem).
    """
    if problem.domain != "gripper":
        return None
    _, model = read_model(problem.domain_path, problem.problem_path)
    balls = sum(1 for atom in model.init if atom[0] == "ball")
    return 2 * balls + 2 * math.ceil(balls / 2) - 1, f"2n+2ceil(n/2)-1, n={balls}"


def bench_one(problem: BenchProblem, planner: str, optimal: str | None, timeout: float) -> Row:
    """Plan ``problem`` with ``planner`` (and ``optimal``), check the plan again with both validators."""
    try:
        result = plan((problem.domain_path, problem.problem_path), planner, timeout)
    except PddlError as exc:
        return Row(problem, None, None, None, None, refused=str(exc))
    verdicts = validate((problem.domain_path, problem.problem_path), result.actions) if result.solved else None
    best = plan((problem.domain_path, problem.problem_path), optimal, timeout) if optimal else None
    return Row(problem, result, verdicts, best, known_optimum(problem))


HEADER = (f"{'domain':<12} {'problem':<8} {'solved':<8} {'length':>6} {'seconds':>8}  {'up-validator':<13} "
          f"{'replayed':<11} {'optimal':>7}  known optimum")


def row_text(row: Row) -> str:
    """One line of the table."""
    p = row.problem
    if row.result is None:
        return f"{p.domain:<12} {p.name:<8} refused: {row.refused}"
    r = row.result
    solved = "yes" if r.solved else r.status.value
    up = own = "-"
    if row.verdicts is not None:
        up = "valid" if row.verdicts.unified_planning is None else "REJECTED"
        own = "valid" if row.verdicts.check_plan.valid else "REJECTED"
    best = "-" if row.optimal is None else str(row.optimal.length) if row.optimal.solved else row.optimal.status.value
    if row.optimum is None:
        known = "none recorded" if row.optimal is None else "none recorded (optimal length computed)"
    else:
        verdict = "" if row.optimal is None or not row.optimal.solved else (
            ": equal" if row.optimal.length == row.optimum[0] else ": DIFFERENT")
        known = f"{row.optimum[0]} ({row.optimum[1]}){verdict}"
    length = r.length if r.solved else "-"
    return f"{p.domain:<12} {p.name:<8} {solved:<8} {length:>6} {r.seconds:>8.2f}  {up:<13} {own:<11} {best:>7}  {known}"


def summary(rows: Sequence[Row], planner: str, optimal: str | None, timeout: float) -> str:
    """The closing lines: how many solved and validated, and how the optima compare."""
    domains = len({r.problem.domain for r in rows})
    refused = sum(1 for r in rows if r.result is None)
    lines = [
        f"{planner}: {sum(1 for r in rows if r.result is not None and r.result.solved)}/{len(rows)} problems of "
        f"{domains} domains solved within {timeout:g} s, {sum(1 for r in rows if r.validated)}/{len(rows)} plans accepted "
        f"again by both unified-planning's validator and a replay on the problem as read; {refused} refused",
    ]
    if optimal:
        solved = [r for r in rows if r.optimal is not None and r.optimal.solved]
        known = [r for r in solved if r.optimum is not None]
        equal = sum(1 for r in known if r.optimal is not None and r.optimum is not None
                    and r.optimal.length == r.optimum[0])
        lines.append(f"{optimal}: {len(solved)}/{len(rows)} solved; its lengths against {len(known)} known optima: "
                     f"{equal} equal; the other {len(solved) - len(known)} optimal lengths are computed, not recorded")
    return "\n".join(lines)


def run(
    folder: str | Path = DEFAULT_FOLDER,
    planner: str = "fast-downward",
    optimal: str | None = "fast-downward-opt",
    timeout: float = 60.0,
    say: Say = print,
    only: Sequence[str] = (),
) -> list[Row]:
    """Run the benchmark on ``folder`` (only the domains named in ``only``, if any), printing the table with ``say``."""
    chosen = [p for p in problems(folder) if not only or p.domain in only]
    if not chosen:
        raise PddlError(f"{folder}: no domain folder with problems pNN.pddl" + (f" among {', '.join(only)}" if only else ""))
    try:  # warm up (importing unified-planning and the planner) so that the first time measured is not the import's
        plan((chosen[0].domain_path, chosen[0].problem_path), planner, timeout)
    except PddlError:
        pass  # its row says why
    say(HEADER)
    rows: list[Row] = []
    for problem in chosen:
        rows.append(bench_one(problem, planner, optimal, timeout))
        say(row_text(rows[-1]))
    say(summary(rows, planner, optimal, timeout))
    return rows

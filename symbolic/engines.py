"""The planners, each started on its own: nothing else is loaded for the one asked for.

* ``fast-downward`` and ``fast-downward-opt``: Fast Downward's driver (the one the
  ``up-fast-downward`` package ships) in a subprocess of its own session, in a folder of its own,
  killed with everything it started at the timeout; its exit code says solved, unsolvable
  (proven or not), out of time or memory, or failed.
* ``pyperplan`` and ``pyperplan-opt``: pyperplan's search in a forked child process, killed at
  the timeout (it has no timeout of its own).
* ``bfs``: :func:`symbolic.core.solve`, in this process.

unified-planning is not used: its environment starts every installed engine and imports scipy
(through ConfigSpace), seconds before the first plan. Every planner is given the files
:func:`planner_files` writes: the records as read, with what no planner needs and some cannot
take left out (actions that change nothing, which Fast Downward's translator may reject).
"""

from __future__ import annotations

import dataclasses
import enum
import importlib.util
import multiprocessing
import os
import signal
import subprocess
import sys
import tempfile
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from types import MappingProxyType
from typing import Any

from symbolic import core
from symbolic.model import EQUALS, Domain, PlanningError, PlanningTimeout, Problem, check_problem
from symbolic.pddl import domain_text, problem_text

PlanStep = tuple[str, tuple[str, ...]]


class PlanStatus(enum.Enum):
    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"
    TIMEOUT = "timeout"
    ERROR = "error"


@dataclass(frozen=True)
class PlanningTask:
    """What a planner is given: the problem as model records (and unified-planning's problem
    of it, where one was at hand: only its validator uses it)."""

    domain: Domain
    problem: Problem
    up_problem: Any = None


@dataclass(frozen=True)
class PlannerOutcome:
    """A planner's raw answer, before validation.

    For ``UNSOLVABLE``, ``proven`` says whether the planner's search was complete.
    """

    status: PlanStatus
    steps: tuple[PlanStep, ...] = ()
    proven: bool = True
    message: str = ""


Planner = Callable[[PlanningTask, float], PlannerOutcome]


def changes_nothing(schema: Any) -> bool:
    """Whether applying the action never changes a state: it deletes nothing and adds only what
    its precondition already holds."""
    return not schema.delete and schema.add <= schema.pre


def for_planners(domain: Domain) -> Domain:
    """``domain`` without the actions that change nothing (no plan needs one)."""
    kept = tuple(s for s in domain.schemas if not changes_nothing(s))
    return domain if len(kept) == len(domain.schemas) else dataclasses.replace(domain, schemas=kept)


def planner_files(task: PlanningTask, folder: str | os.PathLike[str]) -> tuple[Path, Path]:
    """Write the task for a planner into the fresh ``folder`` (see :func:`for_planners`); return both paths."""
    domain = for_planners(task.domain)
    check_problem(domain, task.problem)
    paths = (Path(folder) / "domain.pddl", Path(folder) / "problem.pddl")
    paths[0].write_text(domain_text(domain, negative_goals=bool(task.problem.neg_goal)), encoding="utf-8")
    paths[1].write_text(problem_text(task.problem, domain=domain), encoding="utf-8")
    return paths


def _unsupported(engine: str, task: PlanningTask) -> None:
    """One line, before planning, when pyperplan is asked for what it cannot read (negations, equality)."""
    schemas = task.domain.schemas
    missing = []
    if any(a[0] == EQUALS for s in schemas for a in s.pre | s.neg):
        missing.append("equalities")
    if any(a[0] != EQUALS for s in schemas for a in s.neg) or task.problem.neg_goal:
        missing.append("negative conditions")
    if missing:
        others = ", ".join(n for n in PLANNERS if n.split("-")[0] != engine.split("-")[0])
        raise PlanningError(f"{engine} cannot plan for this problem: it does not support {', '.join(missing)} "
                            f"(try {others})")


# -- Fast Downward ---------------------------------------------------------------------

FAST_DOWNWARD_SEARCH = {"fast-downward": ["--alias", "lama-first"], "fast-downward-opt": ["--search", "astar(lmcut())"]}
_FD_UNSOLVABLE = {10: True, 11: True, 12: False}  # exit code -> the search was complete
_FD_OUT_OF = {20: "memory", 21: "time", 22: "memory", 23: "time", 24: "memory"}


def fast_downward_driver() -> Path | None:
    """Fast Downward's driver script as installed with ``up-fast-downward`` (found, not imported)."""
    spec = importlib.util.find_spec("up_fast_downward")
    for folder in (spec.submodule_search_locations or []) if spec is not None else []:
        driver = Path(folder) / "downward" / "fast-downward.py"
        if driver.is_file():
            return driver
    return None


def _plan_steps(text: str) -> tuple[PlanStep, ...]:
    """The steps of a plan file: ``(name arg ...)`` a line, ``;`` comments left out."""
    steps = []
    for line in text.splitlines():
        line = line.split(";", 1)[0].strip()
        if line:
            name, *args = line.strip("()").lower().split()
            steps.append((name, tuple(args)))
    return tuple(steps)


def _last_lines(text: str, count: int = 3) -> str:
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    return " | ".join(lines[-count:])


def _run_killable(cmd: list[str], cwd: str, timeout: float) -> tuple[int | None, str]:
    """Run ``cmd`` in a session of its own; at ``timeout`` kill it and all it started (``None``)."""
    proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=max(timeout, 0.001))
        return proc.returncode, out
    except subprocess.TimeoutExpired:
        return None, ""
    finally:
        if proc.poll() is None:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.communicate()


def run_fast_downward(variant: str, task: PlanningTask, timeout: float) -> PlannerOutcome:
    """Fast Downward (``variant``: a key of :data:`FAST_DOWNWARD_SEARCH`) on the task, in a folder of its own."""
    driver = fast_downward_driver()
    if driver is None:
        raise PlanningError(f"{variant} is not installed (pip install up-fast-downward)")
    with tempfile.TemporaryDirectory(prefix="vsl-fd-") as folder:
        domain, problem = planner_files(task, folder)
        plan_file = Path(folder) / "sas_plan"
        cmd = [sys.executable, str(driver), "--plan-file", str(plan_file), "--log-level", "warning"]
        search = FAST_DOWNWARD_SEARCH[variant]
        cmd += search + [str(domain), str(problem)] if search[0] == "--alias" else [str(domain), str(problem)] + search
        code, out = _run_killable(cmd, folder, timeout)
        if code is None or code in (21, 23):
            return PlannerOutcome(PlanStatus.TIMEOUT)
        if code in _FD_UNSOLVABLE:
            return PlannerOutcome(PlanStatus.UNSOLVABLE, proven=_FD_UNSOLVABLE[code])
        if code in (0, 1, 2, 3) and plan_file.is_file():
            return PlannerOutcome(PlanStatus.SOLVED, _plan_steps(plan_file.read_text()))
        why = f"out of {_FD_OUT_OF[code]}" if code in _FD_OUT_OF else f"exit code {code}"
        detail = _last_lines(out)
        return PlannerOutcome(PlanStatus.ERROR, message=f"{why}{': ' + detail if detail else ''}")


# -- pyperplan -------------------------------------------------------------------------

PYPERPLAN_SEARCH = {"pyperplan": ("wastar", "hadd"), "pyperplan-opt": ("astar", "lmcut")}


def _pyperplan_child(variant: str, domain: str, problem: str, conn: Any) -> None:
    try:
        import logging

        logging.disable(logging.CRITICAL)
        from pyperplan.planner import HEURISTICS, SEARCHES, search_plan

        search, heuristic = PYPERPLAN_SEARCH[variant]
        solution = search_plan(domain, problem, SEARCHES[search], HEURISTICS[heuristic])
        if solution is None:  # both searches are complete
            outcome = PlannerOutcome(PlanStatus.UNSOLVABLE, proven=True)
        else:
            outcome = PlannerOutcome(PlanStatus.SOLVED, _plan_steps("\n".join(op.name for op in solution)))
    except BaseException as exc:  # everything must reach the parent as a message
        outcome = PlannerOutcome(PlanStatus.ERROR, message=f"{type(exc).__name__}: {' '.join(str(exc).split())}")
    conn.send(outcome)
    conn.close()


def run_pyperplan(variant: str, task: PlanningTask, timeout: float) -> PlannerOutcome:
    """pyperplan (``variant``: a key of :data:`PYPERPLAN_SEARCH`) in a forked child killed at ``timeout``."""
    if importlib.util.find_spec("pyperplan") is None:
        raise PlanningError(f"{variant} is not installed (pip install pyperplan)")
    _unsupported(variant, task)
    ctx = multiprocessing.get_context("fork")
    with tempfile.TemporaryDirectory(prefix="vsl-pyperplan-") as folder:
        domain, problem = planner_files(task, folder)
        receive, send = ctx.Pipe(duplex=False)
        child = ctx.Process(target=_pyperplan_child, args=(variant, str(domain), str(problem), send), daemon=True)
        child.start()
        send.close()
        try:
            if receive.poll(max(timeout, 0.0)):
                try:
                    return receive.recv()
                except EOFError:
                    return PlannerOutcome(PlanStatus.ERROR, message=f"{variant} exited without an answer")
            return PlannerOutcome(PlanStatus.TIMEOUT)
        finally:
            receive.close()
            if child.is_alive():
                child.kill()
            child.join()


# -- breadth-first search ----------------------------------------------------------------


def run_bfs(task: PlanningTask, timeout: float) -> PlannerOutcome:
    try:
        steps = core.solve(task.domain, task.problem, timeout=timeout)
    except PlanningTimeout:
        return PlannerOutcome(PlanStatus.TIMEOUT)
    except PlanningError as exc:
        return PlannerOutcome(PlanStatus.ERROR, message=str(exc))
    if steps is None:
        return PlannerOutcome(PlanStatus.UNSOLVABLE, proven=True)
    return PlannerOutcome(PlanStatus.SOLVED, tuple(steps))


PLANNERS: Mapping[str, Planner] = MappingProxyType(
    {
        "fast-downward": partial(run_fast_downward, "fast-downward"),
        "fast-downward-opt": partial(run_fast_downward, "fast-downward-opt"),
        "pyperplan": partial(run_pyperplan, "pyperplan"),
        "pyperplan-opt": partial(run_pyperplan, "pyperplan-opt"),
        "bfs": run_bfs,
    }
)
"""Planner name -> runner. ``fast-downward`` is satisficing (lama-first); the ``-opt``
variants (A* with LM-cut) and ``bfs`` return shortest plans."""


def available_planners(planners: Mapping[str, Planner] = PLANNERS) -> tuple[str, ...]:
    """The names in ``planners`` whose planner is installed (``bfs`` and planners of one's own always are)."""
    present = {run_fast_downward: fast_downward_driver() is not None,
               run_pyperplan: importlib.util.find_spec("pyperplan") is not None}
    return tuple(n for n, p in planners.items() if not isinstance(p, partial) or present.get(p.func, True))

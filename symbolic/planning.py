"""Planning: the planner asked for, and every plan checked before it is returned.

:func:`plan` takes a pair of PDDL file paths (read with the project's own reader,
:func:`symbolic.pddl.read_model`), a ``(Domain, Problem)`` pair or a unified-planning
problem, runs the planner named in :data:`PLANNERS` (:mod:`symbolic.engines`: only that one
is started) and returns a :class:`PlanResult`. A plan is ``SOLVED`` only if it is replayed
step by step on the problem as read (:func:`symbolic.core.check_plan`: every precondition
holds, the goal at the end) and, with ``unified_planning=True``, accepted by
unified-planning's sequential plan validator as well; otherwise the result is ``ERROR``
with the verdicts in the message. Timeouts and unsolvable problems are results, not
exceptions (:meth:`PlanResult.require` turns them into errors); an unknown planner name is a
:class:`PlanningError`.

``timeout`` bounds the whole call: reading, planning, and explaining an unsolvable problem
(which goal facts can never be reached) get what is left of it.
"""

from __future__ import annotations

import os
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from symbolic import core
from symbolic.engines import PLANNERS, Planner, PlannerOutcome, PlanningTask, PlanStatus, available_planners
from symbolic.model import Domain, PlanningError, PlanningTimeout, Problem, Unsolvable, atom_text
from symbolic.pddl import read_model, read_pddl, to_model, write_pddl

PlanStep = tuple[str, tuple[str, ...]]

__all__ = ["PLANNERS", "PlanResult", "PlanStatus", "Planner", "PlannerOutcome", "PlanningTask", "Verdicts",
           "available_planners", "plan", "unreachable_goals", "validate"]


@dataclass(frozen=True)
class PlanResult:
    """What a planner run gave: a validated plan, or why there is none.

    ``actions`` are ``(action name, (object, ...))``, names in lower case as PDDL reads them;
    ``seconds`` is the wall time of the whole :func:`plan` call,
    validation included.
    """

    status: PlanStatus
    planner: str
    actions: tuple[PlanStep, ...]
    seconds: float
    message: str

    @property
    def labels(self) -> tuple[str, ...]:
        """``("(move small base1 base2)", ...)``."""
        return tuple("(" + " ".join((name, *args)) + ")" for name, args in self.actions)

    @property
    def length(self) -> int:
        return len(self.actions)

    @property
    def solved(self) -> bool:
        return self.status is PlanStatus.SOLVED

    def require(self) -> PlanResult:
        """Return ``self`` if solved; else raise :class:`PlanningTimeout`, :class:`Unsolvable` or :class:`PlanningError`."""
        if self.status is PlanStatus.SOLVED:
            return self
        error = {PlanStatus.TIMEOUT: PlanningTimeout, PlanStatus.UNSOLVABLE: Unsolvable}.get(self.status, PlanningError)
        raise error(self.message)


# -- validation and explanations -----------------------------------------------------


def _up_problem(task: PlanningTask) -> Any:
    """unified-planning's problem of the task: the one given, else built from the records as its
    reader would read their files (:mod:`symbolic.up_build`), else read from the files written."""
    if task.up_problem is not None:
        return task.up_problem
    from symbolic.up_build import buildable, up_problem

    if buildable(task.domain, task.problem):
        return up_problem(task.domain, task.problem)
    with tempfile.TemporaryDirectory(prefix="vsl-validate-") as scratch:
        return read_pddl(*write_pddl(scratch, task.domain, task.problem))


def _up_verdict(up_problem: Any, steps: Sequence[PlanStep]) -> str | None:
    """``None`` if unified-planning's sequential validator accepts ``steps``, else why not."""
    from unified_planning.engines import ValidationResultStatus
    from unified_planning.plans import ActionInstance, PlanKind, SequentialPlan
    from unified_planning.shortcuts import PlanValidator, get_environment

    try:
        get_environment().credits_stream = None
        up_problem.environment.credits_stream = None
        em = up_problem.environment.expression_manager
        up_plan = SequentialPlan(
            [
                ActionInstance(up_problem.action(name), tuple(em.ObjectExp(up_problem.object(a)) for a in args))
                for name, args in steps
            ],
            up_problem.environment,
        )
        with PlanValidator(problem_kind=up_problem.kind, plan_kind=PlanKind.SEQUENTIAL_PLAN) as validator:
            verdict = validator.validate(up_problem, up_plan)
    except Exception as exc:  # unknown action or object, wrong arity: the plan does not fit the problem
        return f"unified-planning cannot read the plan: {' '.join(str(exc).split())}"
    if verdict.status is ValidationResultStatus.VALID:
        return None
    why = verdict.reason.name.lower().replace("_", " ") if verdict.reason is not None else verdict.status.name
    if verdict.inapplicable_action is not None:
        why += f" {verdict.inapplicable_action}"
    return f"unified-planning's validator rejects the plan: {why}"


@dataclass(frozen=True)
class Verdicts:
    """The checks of one plan: its replay on the model records (``check_plan``) and, where it was
    asked for (``up_checked``), unified-planning's validator (``unified_planning``: ``None`` if it
    accepts the plan, else why not)."""

    unified_planning: str | None
    check_plan: core.PlanCheck
    up_checked: bool = True

    @property
    def problems(self) -> list[str]:
        """What is wrong with the plan, one entry per check that rejects it (empty if all accept it)."""
        own = [] if self.check_plan.valid else [f"the plan does not hold on the problem as read: "
                                                f"{self.check_plan.reason}"]
        return ([self.unified_planning] if self.unified_planning is not None else []) + own


def _verdicts(task: PlanningTask, steps: Sequence[PlanStep], unified_planning: bool) -> Verdicts:
    own = core.check_plan(task.domain, task.problem, steps)
    if not unified_planning:
        return Verdicts(None, own, up_checked=False)
    return Verdicts(_up_verdict(_up_problem(task), steps), own)


def validate(source: Source, steps: Sequence[PlanStep], *, unified_planning: bool = True) -> Verdicts:
    """Check ``steps`` against ``source`` (as for :func:`plan`), independently of any planner: replayed on
    the records and (``unified_planning``) by unified-planning's validator."""
    return _verdicts(_task_of(source), tuple((name, tuple(args)) for name, args in steps), unified_planning)


def unreachable_goals(domain: Domain, problem: Problem, deadline: float | None = None) -> frozenset[tuple[str, ...]]:
    """Goal facts not reachable even with delete lists ignored (they can never become true);
    past ``deadline`` (a ``time.perf_counter()`` value), :class:`PlanningTimeout`."""
    reachable = core.relaxed_reachable(problem.init, core.ground(domain, problem, deadline))
    return problem.goal - reachable


def _unsolvable_message(name: str, task: PlanningTask, proven: bool, deadline: float) -> str:
    how = "proved that no plan reaches" if proven else "found no plan (its search is incomplete) reaching"
    try:
        never = unreachable_goals(task.domain, task.problem, deadline)
    except PlanningTimeout:
        return f"unsolvable: {name} {how} the goal (no time was left to say which goal facts are out of reach)"
    if never:
        return "unsolvable: goal facts never reachable: " + ", ".join(atom_text(a) for a in sorted(never))
    return f"unsolvable: every goal fact is reachable on its own, but {name} {how} them all together"


# -- the entry point -----------------------------------------------------------------

Source = Any  # (domain path, problem path), (Domain, Problem), a PlanningTask or a unified-planning Problem


def _task_of(source: Source) -> PlanningTask:
    if isinstance(source, PlanningTask):
        return source
    if isinstance(source, (tuple, list)) and len(source) == 2:
        first, second = source
        if isinstance(first, Domain) and isinstance(second, Problem):
            return PlanningTask(first, second)
        if isinstance(first, (str, os.PathLike)) and isinstance(second, (str, os.PathLike)):
            return PlanningTask(*read_model(first, second))
    if hasattr(source, "actions") and hasattr(source, "initial_values"):
        domain, problem = to_model(source)
        return PlanningTask(domain, problem, source)
    raise PlanningError(
        f"cannot plan for {type(source).__name__}: give (domain path, problem path), (Domain, Problem) "
        "or a unified-planning Problem"
    )


def plan(
    source: Source,
    planner: str = "fast-downward",
    timeout: float = 10.0,
    *,
    planners: Mapping[str, Planner] = PLANNERS,
    unified_planning: bool = False,
) -> PlanResult:
    """Plan with ``planner`` and check the plan (see the module docstring), within ``timeout``
    seconds for the whole call. ``planners`` defaults to :data:`PLANNERS`; pass another mapping
    to add a planner. ``unified_planning`` adds unified-planning's validator to the checks (its
    environment takes a second or more to start, once a process)."""
    if planner not in planners:
        raise PlanningError(f"unknown planner {planner!r}; known planners: {', '.join(planners)}")
    start = time.perf_counter()
    deadline = start + timeout

    def result(status: PlanStatus, message: str, steps: tuple[PlanStep, ...] = ()) -> PlanResult:
        return PlanResult(status, planner, steps, time.perf_counter() - start, message)

    task = _task_of(source)
    left = deadline - time.perf_counter()  # reading the files counts against the limit
    if left <= 0:
        return result(PlanStatus.TIMEOUT, f"{planner} found no plan within {timeout:g} s (reading the problem took all of it)")
    outcome = planners[planner](task, left)
    if outcome.status is PlanStatus.TIMEOUT:
        return result(PlanStatus.TIMEOUT, f"{planner} found no plan within {timeout:g} s")
    if outcome.status is PlanStatus.UNSOLVABLE:
        return result(PlanStatus.UNSOLVABLE, _unsolvable_message(planner, task, outcome.proven, deadline))
    if outcome.status is PlanStatus.ERROR:
        return result(PlanStatus.ERROR, f"{planner} failed: {outcome.message or 'no details'}")
    steps = outcome.steps
    problems = _verdicts(task, steps, unified_planning).problems
    if problems:
        # the rejected plan is not returned: only its diagnosis
        return result(PlanStatus.ERROR, f"{planner} returned an invalid plan: " + "; ".join(problems))
    checks = "replayed on the problem as read" + (" and accepted by unified-planning's validator"
                                                   if unified_planning else "")
    return result(PlanStatus.SOLVED, f"{planner}: {len(steps)} step(s), {checks}", steps)

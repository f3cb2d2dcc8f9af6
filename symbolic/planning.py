"""Planning through unified-planning, with every plan validated twice.

:func:`plan` takes a unified-planning problem, a pair of PDDL file paths (read with
:func:`symbolic.pddl.read_pddl`, so what is on disk is what is planned) or a
``(Domain, Problem)`` pair, runs the planner named in :data:`PLANNERS` and returns a
:class:`PlanResult`. A plan is ``SOLVED`` only if unified-planning's sequential plan
validator *and* :func:`symbolic.core.check_plan` both accept it; otherwise the result
is ``ERROR`` with both verdicts in the message. Timeouts and unsolvable problems are
results, not exceptions (:meth:`PlanResult.require` turns them into errors); an
unknown planner name is a :class:`PlanningError`.

Planners are imported only when used. Fast Downward runs as a subprocess that
unified-planning kills at the timeout; pyperplan runs in-process in
unified-planning and ignores timeouts, so it is run in a forked child process that is
killed at the timeout.
"""

from __future__ import annotations

import enum
import multiprocessing
import os
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from types import MappingProxyType
from typing import Any

from symbolic import core
from symbolic.model import Domain, PlanningError, PlanningTimeout, Problem, Unsolvable, atom_text
from symbolic.pddl import read_pddl, read_task, to_model, write_pddl
from symbolic.up_build import buildable, up_problem
from symbolic.workdir import own_folder

PlanStep = tuple[str, tuple[str, ...]]


class PlanStatus(enum.Enum):
    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"
    TIMEOUT = "timeout"
    ERROR = "error"


@dataclass(frozen=True)
class PlanResult:
    """What a planner run gave: a validated plan, or why there is none.

    ``actions`` are ``(action name, (object, ...))`` with unified-planning's names
    (lower case); ``seconds`` is the wall time of the whole :func:`plan` call,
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


@dataclass(frozen=True)
class PlanningTask:
    """What a planner is given: the unified-planning problem and the same problem as model records."""

    up_problem: Any
    domain: Domain
    problem: Problem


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


# -- planners ------------------------------------------------------------------------


def _silence_credits(up_problem: Any) -> None:
    from unified_planning.shortcuts import get_environment

    get_environment().credits_stream = None
    up_problem.environment.credits_stream = None


def _oneshot(engine: str, up_problem: Any) -> Any:
    from unified_planning.exceptions import UPNoRequestedEngineAvailableException
    from unified_planning.shortcuts import OneshotPlanner, get_environment

    _silence_credits(up_problem)
    env = up_problem.environment
    try:
        if env is get_environment():
            return OneshotPlanner(name=engine)
        return env.factory.OneshotPlanner(name=engine)
    except UPNoRequestedEngineAvailableException as exc:
        installed = ", ".join(env.factory.engines)
        raise PlanningError(
            f"the unified-planning engine {engine!r} is not installed (installed engines: {installed})"
        ) from exc


def _check_supported(engine: str, planner: Any, up_problem: Any) -> None:
    """One line, before planning, when ``engine`` cannot take this kind of problem (pyperplan and
    negative preconditions or equality), instead of the engine's page-long complaint."""
    try:
        missing = sorted(set(up_problem.kind.features) - set(planner.supported_kind().features))
    except AttributeError:  # an engine without a declared kind: let it try
        return
    if missing:
        others = ", ".join(n for n in PLANNERS if n.split("-")[0] != engine.split("-")[0])
        raise PlanningError(f"{engine} cannot plan for this problem: it does not support "
                            f"{', '.join(m.lower().replace('_', ' ') for m in missing)} (try {others})")


def _steps_of(up_plan: Any) -> tuple[PlanStep, ...]:
    if up_plan is None:
        return ()
    return tuple(
        (ai.action.name, tuple(str(p.object().name) for p in ai.actual_parameters)) for ai in up_plan.actions
    )


def _last_lines(result: Any, count: int = 3) -> str:
    text = " ".join(str(m.message) for m in (result.log_messages or []) if str(m.message).strip())
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    return " | ".join(lines[-count:])


def _outcome_of(result: Any) -> PlannerOutcome:
    from unified_planning.engines import PlanGenerationResultStatus as S

    status = result.status
    if status in (S.SOLVED_SATISFICING, S.SOLVED_OPTIMALLY):
        return PlannerOutcome(PlanStatus.SOLVED, _steps_of(result.plan))
    if status in (S.UNSOLVABLE_PROVEN, S.UNSOLVABLE_INCOMPLETELY):
        return PlannerOutcome(PlanStatus.UNSOLVABLE, proven=status is S.UNSOLVABLE_PROVEN)
    if status is S.TIMEOUT:
        return PlannerOutcome(PlanStatus.TIMEOUT)
    detail = _last_lines(result)
    return PlannerOutcome(PlanStatus.ERROR, message=f"{status.name}{': ' + detail if detail else ''}")


def _run_engine(engine: str, task: PlanningTask, timeout: float) -> PlannerOutcome:
    """A unified-planning engine that honours ``timeout`` itself (Fast Downward: a killed subprocess)."""
    with _oneshot(engine, task.up_problem) as planner, own_folder():
        _check_supported(engine, planner, task.up_problem)
        return _outcome_of(planner.solve(task.up_problem, timeout=timeout))


def _child(engine: str, up_problem: Any, conn: Any) -> None:
    try:
        import warnings

        warnings.simplefilter("ignore")
        with _oneshot(engine, up_problem) as planner:
            outcome = _outcome_of(planner.solve(up_problem))
    except BaseException as exc:  # everything must reach the parent as a message
        outcome = PlannerOutcome(PlanStatus.ERROR, message=f"{type(exc).__name__}: {exc}")
    conn.send(outcome)
    conn.close()


def _run_engine_in_child(engine: str, task: PlanningTask, timeout: float) -> PlannerOutcome:
    """An in-process engine that ignores timeouts (pyperplan), run in a forked child killed at ``timeout``."""
    with _oneshot(engine, task.up_problem) as planner:  # fail here, in the parent, if it is not installed
        _check_supported(engine, planner, task.up_problem)  # ... or cannot take this problem
    ctx = multiprocessing.get_context("fork")
    receive, send = ctx.Pipe(duplex=False)
    child = ctx.Process(target=_child, args=(engine, task.up_problem, send), daemon=True)
    child.start()
    send.close()
    try:
        if receive.poll(timeout):
            try:
                return receive.recv()
            except EOFError:
                return PlannerOutcome(PlanStatus.ERROR, message=f"{engine} exited without an answer")
        return PlannerOutcome(PlanStatus.TIMEOUT)
    finally:
        receive.close()
        if child.is_alive():
            child.terminate()
            child.join(1.0)
            if child.is_alive():
                child.kill()
        child.join()


def _run_bfs(task: PlanningTask, timeout: float) -> PlannerOutcome:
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
        "fast-downward": partial(_run_engine, "fast-downward"),
        "fast-downward-opt": partial(_run_engine, "fast-downward-opt"),
        "pyperplan": partial(_run_engine_in_child, "pyperplan"),
        "pyperplan-opt": partial(_run_engine_in_child, "pyperplan-opt"),
        "bfs": _run_bfs,
    }
)
"""Planner name -> runner. ``fast-downward`` is satisficing (lama-first); the ``-opt``
variants and ``bfs`` return shortest plans."""


def available_planners(planners: Mapping[str, Planner] = PLANNERS) -> tuple[str, ...]:
    """The names in ``planners`` whose unified-planning engine is installed (``bfs`` always is)."""
    from unified_planning.shortcuts import get_environment

    engines = set(get_environment().factory.engines)
    return tuple(n for n, p in planners.items() if not isinstance(p, partial) or p.args[0] in engines)


# -- validation and explanations -----------------------------------------------------


def _up_verdict(up_problem: Any, steps: Sequence[PlanStep]) -> str | None:
    """``None`` if unified-planning's sequential validator accepts ``steps``, else why not."""
    from unified_planning.engines import ValidationResultStatus
    from unified_planning.plans import ActionInstance, PlanKind, SequentialPlan
    from unified_planning.shortcuts import PlanValidator

    try:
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
    """Both checks of one plan: unified-planning's validator (``None``: it accepts the plan, else
    why not) and :func:`symbolic.core.check_plan` on the model records."""

    unified_planning: str | None
    check_plan: core.PlanCheck

    @property
    def problems(self) -> list[str]:
        """What is wrong with the plan, one entry per check that rejects it (empty if both accept it)."""
        own = [] if self.check_plan.valid else [f"check_plan rejects the plan: {self.check_plan.reason}"]
        return ([self.unified_planning] if self.unified_planning is not None else []) + own


def _verdicts(task: PlanningTask, steps: Sequence[PlanStep]) -> Verdicts:
    return Verdicts(_up_verdict(task.up_problem, steps), core.check_plan(task.domain, task.problem, steps))


def validate(source: Source, steps: Sequence[PlanStep]) -> Verdicts:
    """Check ``steps`` against ``source`` (as for :func:`plan`) with both validators, independently of any planner."""
    with tempfile.TemporaryDirectory(prefix="vsl-validate-") as scratch:
        return _verdicts(_task_of(source, scratch), tuple((name, tuple(args)) for name, args in steps))


def unreachable_goals(domain: Domain, problem: Problem) -> frozenset[tuple[str, ...]]:
    """Goal facts not reachable even with delete lists ignored (they can never become true)."""
    reachable = core.relaxed_reachable(problem.init, core.ground(domain, problem))
    return problem.goal - reachable


def _unsolvable_message(name: str, task: PlanningTask, proven: bool) -> str:
    never = unreachable_goals(task.domain, task.problem)
    if never:
        return "unsolvable: goal facts never reachable: " + ", ".join(atom_text(a) for a in sorted(never))
    how = "proved that no plan reaches" if proven else "found no plan (its search is incomplete) reaching"
    return f"unsolvable: every goal fact is reachable on its own, but {name} {how} them all together"


# -- the entry point -----------------------------------------------------------------

Source = Any  # a unified-planning Problem, (domain path, problem path), (Domain, Problem) or a PlanningTask


def _task_of(source: Source, scratch: str) -> PlanningTask:
    if isinstance(source, PlanningTask):  # files already read (see symbolic.policy): not read again
        return source
    if isinstance(source, (tuple, list)) and len(source) == 2:
        first, second = source
        if isinstance(first, Domain) and isinstance(second, Problem):
            if buildable(first, second):  # what reading the files would give, without parsing them
                return PlanningTask(up_problem(first, second), first, second)
            paths = write_pddl(scratch, first, second)
            return PlanningTask(read_pddl(*paths), first, second)
        if isinstance(first, (str, os.PathLike)) and isinstance(second, (str, os.PathLike)):
            return PlanningTask(*read_task(first, second))
    if hasattr(source, "actions") and hasattr(source, "initial_values"):
        domain, problem = to_model(source)
        return PlanningTask(source, domain, problem)
    raise PlanningError(
        f"cannot plan for {type(source).__name__}: give a unified-planning Problem, "
        "(domain path, problem path) or (Domain, Problem)"
    )


def plan(
    source: Source,
    planner: str = "fast-downward",
    timeout: float = 10.0,
    *,
    planners: Mapping[str, Planner] = PLANNERS,
) -> PlanResult:
    """Plan with ``planner`` and validate the plan twice, within ``timeout`` seconds for reading,
    grounding and search together (the search gets what reading the problem left of it).

    ``planners`` defaults to :data:`PLANNERS`; pass another mapping to add a planner.
    """
    if planner not in planners:
        raise PlanningError(f"unknown planner {planner!r}; known planners: {', '.join(planners)}")
    start = time.perf_counter()

    def result(status: PlanStatus, message: str, steps: tuple[PlanStep, ...] = ()) -> PlanResult:
        return PlanResult(status, planner, steps, time.perf_counter() - start, message)

    with tempfile.TemporaryDirectory(prefix="vsl-plan-") as scratch:
        task = _task_of(source, scratch)
        # reading the files counts against the limit: the search gets what is left of it
        left = timeout - (time.perf_counter() - start)
        if left <= 0:
            return result(PlanStatus.TIMEOUT, f"{planner} found no plan within {timeout:g} s (reading the problem took all of it)")
        outcome = planners[planner](task, left)

    if outcome.status is PlanStatus.TIMEOUT:
        return result(PlanStatus.TIMEOUT, f"{planner} found no plan within {timeout:g} s")
    if outcome.status is PlanStatus.UNSOLVABLE:
        return result(PlanStatus.UNSOLVABLE, _unsolvable_message(planner, task, outcome.proven))
    if outcome.status is PlanStatus.ERROR:
        return result(PlanStatus.ERROR, f"{planner} failed: {outcome.message or 'no details'}")
    steps = outcome.steps
    problems = _verdicts(task, steps).problems
    if problems:
        # the rejected plan is not returned: only its diagnosis
        return result(PlanStatus.ERROR, f"{planner} returned an invalid plan: " + "; ".join(problems))
    return result(
        PlanStatus.SOLVED,
        f"{planner}: {len(steps)} step(s), accepted by unified-planning's validator and check_plan",
        steps,
    )

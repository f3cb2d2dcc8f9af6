"""Planning as a policy of the one executive (:func:`vsl.reproduce`): plan, monitor, replan.

In each view the robot perceives the symbolic state (:mod:`symbolic.perceive`), writes the
learned domain and the perceived problem as PDDL, reads the *files* back and plans on what
was read (so what is on disk is what was planned), and checks the plan twice: replayed on
what was read, and by unified-planning's validator (:mod:`symbolic.planning`). Each plan step is grounded to poses in the current view
(:func:`symbolic.bridge.ground_step`). After every step it looks again; if the step's
effects do not hold (a slipped grasp, a person moving something) it replans from what it
sees, a bounded number of times.

Taking turns (``alternate``), it plans at each of its turns for the part of the goal that
is in view and takes the plan's first action. When a person goes first (``tutor-first``)
and moves an object as the demonstration did but onto another landmark, the goal follows
the person (:func:`symbolic.bridge.intervention_roles`).
"""

from __future__ import annotations

import logging
import tempfile
from dataclasses import replace
from pathlib import Path

from symbolic import core
from symbolic.bridge import ground_step, intervention_roles, placement, problem_for, user_goal, visible_goal
from symbolic.learn import SymbolicModel, domain_for
from symbolic.model import Domain, Problem
from symbolic.pddl import read_model, write_pddl
from symbolic.perceive import Perceived, perceive, world_goal
from symbolic.planning import PlanningTask, PlanResult, PlanStatus, plan
from symbolic.things import TABLE, Atom, Thing, relation_of
from vsl.errors import VslError
from vsl.execution.executive import Act, Decision, Done, Idle, Intent, Stuck, xy
from vsl.perception.matching import NotFoundError
from vsl.perception.view import TopView
from vsl.records import ExecutionReport
from vsl.settings import Settings

log = logging.getLogger(__name__)

class PlannedPolicy:
    """Reproduce a learned :class:`SymbolicModel` by planning (see the module docstring).

    ``planner`` names the planner (else ``settings.planning.planner``); ``folder`` receives the
    PDDL files (a temporary folder, removed at the end, if None); ``problem_file`` is a problem a
    person edited, whose goal replaces the learned one.
    """

    mode = "symbolic"

    def __init__(self, model: SymbolicModel, planner: str | None = None, *, settings: Settings | None = None,
                 folder: str | Path | None = None, problem_file: str | Path | None = None):
        self.model = model
        self.settings = settings or Settings()
        self.params = self.settings.planning
        if planner is not None:
            self.params = replace(self.params, planner=planner)
        self.grasp = self.settings.grasp
        self.canvas = model.canvas
        self._scratch = tempfile.TemporaryDirectory(prefix="vsl-pddl-") if folder is None else None
        self.folder = Path(folder if folder is not None else self._scratch.name)  # type: ignore[union-attr]
        self._user_goal: frozenset[Atom] | None = (user_goal(model, self.folder, Path(problem_file))
                                                   if problem_file is not None else None)
        self._reset("none")

    @property
    def user_goal(self) -> frozenset[Atom] | None:
        """The goal of the edited problem file, over the model's symbols (None without one)."""
        return self._user_goal

    def _reset(self, turns: str) -> None:
        """Forget everything of an earlier run."""
        self._goal = self._user_goal
        self._turns = turns
        self._previous: Perceived | None = None
        self._moving: dict[str, Thing] = {}  # what the step being taken moves, as it means to leave it
        self._plans: list[PlanResult] = []
        self._actions: list[core.GroundAction] | None = None  # the current plan, None before the first
        self._next = 0
        self._deviated = False
        self._replans = 0
        self._pddl: tuple[Path, Path] | None = None
        self._message = ""

    # -- perception ---------------------------------------------------------------------------
    def _perceive(self, view: TopView) -> Perceived:
        """What ``view`` shows, given what was seen before (a thing now hidden under others is
        kept where it was) and what the robot has just moved (looked for where it put it)."""
        if self._previous is None or self._previous.view is not view:
            self._previous = perceive(view, self.model, self._previous, self.settings, self._moving)
            self._moving = {}
        return self._previous

    # -- the policy -------------------------------------------------------------------------
    def start(self, view: TopView, turns: str) -> None:
        self._reset(turns)
        if self._scratch is not None and not self.folder.is_dir():  # an earlier run removed its PDDL folder
            self._scratch = tempfile.TemporaryDirectory(prefix="vsl-pddl-")
            self.folder = Path(self._scratch.name)
        self._perceive(view)

    def turn(self, before: TopView, after: TopView) -> None:
        was = self._perceive(before)
        now = self._perceive(after)
        if self._turns == "tutor-first" and self._goal is None and not self._plans:
            sub = intervention_roles(self.model, was, now, self.settings.tolerances)
            if sub:
                self._goal = frozenset((a[0], *(sub.get(x, x) for x in a[1:])) for a in world_goal(self.model, now))

    def decide(self, view: TopView) -> Decision:
        perceived = self._perceive(view)
        if self._turns == "alternate":
            return self._take_turn(perceived)
        if self._actions is None or self._deviated or self._next >= len(self._actions):
            again = self._actions is not None
            if again and self._goal is not None and core.goal_reached(perceived.atoms, self._goal):
                return Done(True)
            if again:
                self._replans += 1
                if self._replans > self.params.max_replans:
                    self._replans -= 1
                    return Done(False, f"gave up after {self.params.max_replans} replans")
            outcome = self._replan(perceived, first=not again)
            if outcome is not None:
                return outcome
        return self._step(perceived, replanned=self._next == 0 and self._replans > 0)

    def _replan(self, perceived: Perceived, first: bool) -> Decision | None:
        """Plan from ``perceived``; a decision if that ends the run (or the goal already holds)."""
        # the run goes on as a failed one (the episode ran; its steps and why it stopped are kept)
        try:
            problem = problem_for(self.model, perceived, self._goal)
        except VslError as e:
            return Done(False, f"cannot {'plan' if first else 'replan'}: {e}")
        result, domain, read_problem = self._plan(problem)
        if self._goal is None:
            self._goal = read_problem.goal
        if result.status is not PlanStatus.SOLVED:
            return Done(False, f"{'planning' if first else 'replanning'} failed: {result.message}")
        steps = self._in_demonstrated_order(domain, read_problem, result.actions)
        self._actions = [core.instantiate(domain.schema(name), args) for name, args in steps]
        self._next, self._deviated = 0, False
        if not self._actions:
            if core.goal_reached(perceived.atoms, self._goal):
                return Done(True)
            return Done(False, "the plan is empty but the goal does not hold in what the robot sees")
        return None

    def _take_turn(self, perceived: Perceived) -> Decision:
        goal = visible_goal(self.model, perceived)
        if core.goal_reached(perceived.atoms, goal):
            return Idle("nothing for the robot to do this turn")
        result, domain, problem = self._plan(problem_for(self.model, perceived, goal))
        if result.status is not PlanStatus.SOLVED or not result.actions:
            self._message = f"no plan at turn {len(self._plans)}: {result.message}"
            return Idle(self._message)
        first = self._in_demonstrated_order(domain, problem, result.actions)[0]
        self._actions = [core.instantiate(domain.schema(first[0]), first[1])]
        self._next, self._message = 0, ""
        return self._step(perceived, replanned=False)

    def _in_demonstrated_order(self, domain: Domain, problem: Problem, steps) -> list[tuple[str, tuple[str, ...]]]:
        """The plan's steps in the order the demonstration took them, where the plan leaves the order
        free: a planner picks any of the orders of steps that do not depend on each other, but the
        tutor's order carries what the symbols do not say (a body put down before the neck that abuts
        it; the person taking turns in that order)."""
        shown = {step: k for k, step in enumerate(self.model.demo_plan)}
        return core.in_order_of(domain, problem, steps, shown)

    def _plan(self, problem: Problem) -> tuple[PlanResult, Domain, Problem]:
        """Write the files, read them back and plan on what they say; the plan is checked on the
        records read and by unified-planning's validator."""
        paths = write_pddl(self.folder, domain_for(self.model.domain, problem), problem)
        task = PlanningTask(*read_model(*paths))
        result = plan(task, self.params.planner, self.params.timeout, unified_planning=True)
        log.info("%s: %s in %.2f s (%d objects, %d facts): %s", result.planner, result.status.value, result.seconds,
                 len(problem.objects), len(problem.init), " ".join(result.labels) or result.message)
        self._pddl = self._pddl or paths
        self._plans.append(result)
        return result, task.domain, task.problem

    def _step(self, perceived: Perceived, replanned: bool) -> Decision:
        assert self._actions is not None  # (a plan was made before any step)
        action = self._actions[self._next]
        try:
            command = ground_step(self.model, perceived, action, self.grasp)
            obj, goal = placement(self.model, perceived, action)
        except NotFoundError as e:  # what the plan names is not in view now: look again, replan
            self._deviated = True
            return Stuck(action.label, str(e), final=False)
        self._moving = {obj.name: goal}
        return Act(action.label, command, self._intent(perceived, action), replanned=replanned,
                   details={"action": action.label}, grounding=action)

    def _intent(self, perceived: Perceived, action: core.GroundAction) -> Intent:
        schema = self.model.domain.schema(action.name)
        args = dict(zip((v for v, _ in schema.params), action.args))
        obj, ref = args["?o"], args.get("?to", TABLE)
        kind = relation_of(action.name)
        known = {i.name: i for i in self.model.instances}
        ops = known[obj].operations if obj in known else ()
        shown = next((k + 1 for k, step in enumerate(self.model.demo_plan) if step == (action.name, action.args)), 0)
        seen = perceived.things.get(ref)
        ref_xy = xy(seen.centre) if seen is not None else None
        ref_kind = "table" if ref == TABLE else seen.kind if seen is not None else "landmark"
        ref_ops = tuple(known[ref].operations) if ref in known else ()
        return Intent(obj, xy(perceived.things[obj].centre), kind, ref, ref_xy, tuple(ops), shown, ref_kind, ref_ops)

    def believe(self, act: Act, report: ExecutionReport, view: TopView) -> tuple[bool, str]:
        action: core.GroundAction = act.grounding
        perceived = self._perceive(view)
        self._next += 1
        # perception never says the table is clear: something may always be put on it
        missing = sorted(a for a in action.add if a not in perceived.atoms and a != ("clear", TABLE))
        lingering = sorted(a for a in action.delete if a in perceived.atoms)
        ok = report.ok and not missing and not lingering
        if not ok:
            self._deviated = True
        act.details["seen"] = [" ".join(a) for a in sorted(perceived.atoms)
                               if a[0] in ("on", "clear") or a[0].startswith("at")]
        if ok or report.reason:
            return ok, report.reason
        if missing:
            return False, "expected " + ", ".join(f"({' '.join(a)})" for a in missing[:3])
        return False, "still " + ", ".join(f"({' '.join(a)})" for a in lingering[:3])

    def concluded(self, view: TopView) -> tuple[bool, str]:
        final = self._perceive(view)
        if self._turns == "alternate":
            reached = not final.missing and core.goal_reached(final.atoms, world_goal(self.model, final))
            message = "" if reached else self._message or "the robot stopped waiting with the goal not reached" + (
                f" ({', '.join(final.missing)} never seen)" if final.missing else "")
        else:
            goal = self._goal if self._goal is not None else world_goal(self.model, final)
            reached, message = core.goal_reached(final.atoms, goal), ""
        if self._scratch is not None:
            self._scratch.cleanup()
            self._pddl = None
        return reached, message

    def remaining(self) -> int:
        return len(self._actions) - self._next if self._actions else 0

    def record(self) -> dict:
        return {"planner": self.params.planner, "replans": self._replans,
                "planning_s": sum(p.seconds for p in self._plans),
                "plans": [{"planner": p.planner, "status": p.status.name, "length": p.length, "seconds": p.seconds,
                           "actions": list(p.labels)} for p in self._plans],
                "pddl": [str(p) for p in self._pddl] if self._pddl else None}


__all__ = ["PlannedPolicy"]

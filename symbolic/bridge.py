"""Plan, ground, execute, monitor and replan: symbolic reproduction of a learned task.

The robot perceives the world's symbolic state (:mod:`symbolic.perceive`), writes the
learned domain and the perceived problem as PDDL, reads the *files* back and plans on
what was read (so what is on disk is what was planned), and checks the plan twice
(:mod:`symbolic.planning`). Each plan step is grounded to poses in the current image:
the object where it was perceived, the place from the learned relation to its
reference, found in the same image. After every step the robot looks again; if the
step's effects do not hold (a slipped grasp, a person moving something) it replans
from what it sees, a bounded number of times.
"""

from __future__ import annotations

import math
import time

import numpy as np
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable


from symbolic import core
from symbolic.learn import SymbolicModel
from symbolic.model import Domain, PlanningError, Problem
from symbolic.pddl import read_model, write_pddl
from symbolic.perceive import Perceived, perceive, world_goal
from symbolic.planning import PlanResult, PlanStatus, plan
from symbolic.things import TABLE, Atom
from vsl.calibration import Canvas
from vsl.errors import VslError
from vsl.geometry import PickPlace, Pose, wrap_angle
from vsl.interaction import WaitParams, wait_for_change
from vsl.interaction import look as look_at
from vsl.matching import MatchParams, NotFoundError
from vsl.reproduction import Calibrator, GraspParams, pick_place_command
from vsl.view import TopView
from vsl.world import ExecutionReport, World

Progress = Callable[[int, int, str], None]


@dataclass(frozen=True)
class BridgeParams:
    planner: str = "fast-downward-opt"
    timeout: float = 20.0
    max_replans: int = 3
    max_steps: int = 80


def problem_for(model: SymbolicModel, perceived: Perceived, goal: frozenset[Atom] | None = None,
                name: str = "reproduction") -> Problem:
    objects = [(TABLE, "surface")] + [(t.name, t.type) for t in perceived.things.values()]
    known = {n for n, _ in objects}
    init = frozenset(a for a in perceived.atoms if all(x in known for x in a[1:]))
    goal = world_goal(model, perceived) if goal is None else goal
    unknown = sorted({x for a in goal for x in a[1:] if x not in known})
    if unknown:
        raise VslError(f"the goal names {', '.join(unknown)}, which the robot cannot see in the world")
    return Problem(name, model.domain.name, tuple(objects), init, goal)


@dataclass(frozen=True)
class SymbolicStep:
    index: int
    action: str
    ok: bool
    reason: str
    command: PickPlace | None
    report: ExecutionReport | None
    perception_s: float
    execution_s: float
    replanned: bool = False
    view: TopView | None = field(default=None, repr=False, compare=False)
    seen: frozenset[Atom] = frozenset()  # what the robot saw holding after the step

    def to_dict(self) -> dict:
        d = {"step": self.index, "action": self.action, "ok": self.ok, "reason": self.reason,
             "perception_s": self.perception_s, "execution_s": self.execution_s, "replanned_after": self.replanned}
        if self.command is not None:
            d["pick"] = self.command.pick.to_dict()
            d["place"] = self.command.place.to_dict()
        d["seen"] = [" ".join(a) for a in sorted(self.seen) if a[0] in ("on", "clear") or a[0].startswith("at")]
        return d


@dataclass(frozen=True)
class SymbolicResult:
    steps: tuple[SymbolicStep, ...]
    plans: tuple[PlanResult, ...]
    replans: int
    goal_reached: bool
    seconds: float
    pddl: tuple[Path, Path] | None
    message: str = ""
    first_view: TopView | None = field(default=None, repr=False, compare=False)  # what the robot saw first
    waits: int = 0  # turns the robot waited for (and saw) a change in the world

    @property
    def planning_s(self) -> float:
        return sum(p.seconds for p in self.plans)

    def to_dict(self) -> dict:
        return {"mode": "symbolic", "goal_reached": self.goal_reached, "replans": self.replans,
                "planning_s": self.planning_s, "seconds": self.seconds, "message": self.message,
                "waits": self.waits,
                "plans": [{"planner": p.planner, "status": p.status.name, "length": p.length, "seconds": p.seconds,
                           "actions": list(p.labels)} for p in self.plans],
                "pddl": [str(p) for p in self.pddl] if self.pddl else None,
                "steps": [s.to_dict() for s in self.steps]}


def ground_step(model: SymbolicModel, perceived: Perceived, action: core.GroundAction,
                grasp: GraspParams | None = None) -> PickPlace:
    """Poses for one plan step: the object as perceived, the place from the learned relation."""
    schema = model.domain.schema(action.name)
    args = dict(zip((v for v, _ in schema.params), action.args))
    gone = [a for a in action.args if a != TABLE and a not in perceived.things]
    if gone:
        raise NotFoundError(f"{action.label}: {', '.join(gone)} not in view")
    obj = perceived.things[args["?o"]]
    ref_name = args.get("?to")
    view = perceived.view
    if action.name == "put-on":
        ref = perceived.things[ref_name]
        centre, yaw = ref.to_world(model.offset_on(obj.name, ref.name))
        # "on" says nothing of which way round: turn the object the shorter way
        yaw = yaw + math.pi * round(wrap_angle(obj.yaw - yaw) / math.pi)
        top = ref.top + obj.thickness
    else:
        kind = next(k for k in model.kinds if f"put-{k.name}" == action.name)
        ref = perceived.things[ref_name]
        centre, yaw = kind.slot(ref)
        top = view.height_at(centre) + obj.thickness
    return pick_place_command(view, Pose(float(obj.centre[0]), float(obj.centre[1]), obj.top, obj.yaw),
                              Pose(float(centre[0]), float(centre[1]), top, wrap_angle(yaw)), obj.size, obj.thickness,
                              grasp)


def _plan(model: SymbolicModel, problem: Problem, folder: Path, params: BridgeParams,
          ) -> tuple[PlanResult, Domain, Problem, tuple[Path, Path]]:
    """Write the files, read them back, and plan on what was read."""
    paths = write_pddl(folder, model.domain, problem)
    domain, read_problem = read_model(*paths)
    result = plan(paths, params.planner, params.timeout)
    return result, domain, read_problem, paths


def user_goal(model: SymbolicModel, folder: Path, problem_file: Path) -> frozenset[Atom]:
    """The goal of a problem file a person edited, read against the learned domain."""
    problem_file = Path(problem_file)
    if not problem_file.is_file():
        raise VslError(f"{problem_file}: no such problem file")
    domain_path = folder / "domain.pddl"
    if not domain_path.is_file():
        from symbolic.pddl import domain_text
        from vsl.io import atomic_write_text

        atomic_write_text(domain_path, domain_text(model.domain))
    return read_model(domain_path, problem_file)[1].goal


def intervention_roles(model: SymbolicModel, before: Perceived, after: Perceived) -> dict[str, str]:
    """What a person's move means for the goal: if they moved an object as the demonstration's
    first move of it did, but onto another landmark, the two landmarks swap roles (the
    paper's user intervention: the smallest disk put on the third base moves the whole tower
    there). Returns the substitution of landmark names, empty if the move changes nothing."""
    sub: dict[str, str] = {}
    for name, now in after.things.items():
        was = before.things.get(name)
        if now.kind != "object" or was is None or float(np.linalg.norm(now.centre - was.centre)) < 0.015:
            continue
        support = next((a[-1] for a in after.atoms if a[0] == "on" and a[1] == name), None)
        shown = next((args[-1] for _, args in model.demo_plan if args and args[0] == name), None)
        if support is None or shown is None or support == shown or support in sub or shown in sub:
            continue
        kinds = {model.instance(n).kind for n in (support, shown) if n != TABLE}
        if kinds == {"landmark"} and TABLE not in (support, shown):
            sub.update({shown: support, support: shown})
    return sub


def visible_goal(model: SymbolicModel, perceived: Perceived) -> frozenset[Atom]:
    """The demonstrated goal restricted to what is in view: when objects come one at a time,
    the robot does its part for those it can see."""
    return frozenset(a for a in world_goal(model, perceived)
                     if all(x == TABLE or x in perceived.things for x in a[1:]))


def _take_turns(world: World, model: SymbolicModel, calibrator: Calibrator, canvas: Canvas, folder: Path,
                params: BridgeParams, match: MatchParams | None, grasp: GraspParams | None,
                wait: WaitParams | None, progress: Progress | None) -> SymbolicResult:
    """Turn-taking: wait until the world changes, perceive, plan for what is in view, take
    the plan's first action, and wait again; stop when nothing changes any more."""
    t0 = time.perf_counter()
    reference = look_at(world, calibrator, canvas)
    first_view = reference
    previous: Perceived | None = None
    steps: list[SymbolicStep] = []
    plans: list[PlanResult] = []
    pddl_paths = None
    waits = 0
    message = ""
    while len(steps) < params.max_steps:
        turn = wait_for_change(world, calibrator, canvas, reference, wait)
        if turn is None:
            break
        waits += 1
        s0 = time.perf_counter()
        perceived = perceive(turn.view, model, previous, match)
        previous = perceived
        goal = visible_goal(model, perceived)
        if core.goal_reached(perceived.atoms, goal):
            reference = turn.view  # nothing for the robot to do this turn
            continue
        result, domain, read_problem, paths = _plan(model, problem_for(model, perceived, goal), folder, params)
        pddl_paths = pddl_paths or paths
        plans.append(result)
        if result.status is not PlanStatus.SOLVED or not result.actions:
            message = f"no plan at turn {waits}: {result.message}"
            reference = turn.view
            continue
        action = core.instantiate(domain.schema(result.actions[0][0]), result.actions[0][1])
        command = ground_step(model, perceived, action, grasp)
        perception = time.perf_counter() - s0
        e0 = time.perf_counter()
        report = world.execute(command)
        exec_s = time.perf_counter() - e0
        reference = look_at(world, calibrator, canvas)
        perceived = perceive(reference, model, previous, match)
        previous = perceived
        missing = sorted(a for a in action.add if a not in perceived.atoms)
        ok = report.ok and not missing
        why = report.reason or ("expected " + ", ".join(f"({' '.join(a)})" for a in missing[:3]) if missing else "")
        steps.append(SymbolicStep(len(steps) + 1, action.label, ok, why, command, report, perception, exec_s,
                                  False, perceived.view, perceived.atoms))
        if progress is not None:
            progress(len(steps), len(steps), action.label)
    final = perceive(look_at(world, calibrator, canvas), model, previous, match)
    reached = not final.missing and core.goal_reached(final.atoms, world_goal(model, final))
    if not reached and not message:
        message = "the robot stopped waiting with the goal not reached" + (
            f" ({', '.join(final.missing)} never seen)" if final.missing else "")
    return SymbolicResult(tuple(steps), tuple(plans), 0, reached, time.perf_counter() - t0, pddl_paths, message,
                          first_view=first_view, waits=waits)


def reproduce_symbolic(world: World, model: SymbolicModel, calibrator: Calibrator, canvas: Canvas,
                       folder: Path, params: BridgeParams | None = None, match: MatchParams | None = None,
                       grasp: GraspParams | None = None, user_problem: Path | None = None,
                       progress: Progress | None = None, turns: str = "none",
                       wait: WaitParams | None = None) -> SymbolicResult:
    """Perceive, plan, and execute with monitoring and replanning (see the module docstring).

    With ``turns`` "alternate" the robot takes turns with a person (:func:`_take_turns`);
    with "tutor-first" it waits until the person has acted, then carries on alone.
    """
    params = params or BridgeParams()
    if turns == "alternate":
        return _take_turns(world, model, calibrator, canvas, folder, params, match, grasp, wait, progress)
    t0 = time.perf_counter()
    waits = 0
    substitution: dict[str, str] = {}
    if turns == "tutor-first":
        start = look_at(world, calibrator, canvas)
        turn = wait_for_change(world, calibrator, canvas, start, wait)
        if turn is not None:
            waits = 1
            before = perceive(start, model, None, match)
            substitution = intervention_roles(model, before, perceive(turn.view, model, before, match))

    def look() -> tuple[Perceived, float]:
        snap = world.observe()
        s = time.perf_counter()
        view = TopView.from_snapshot(snap, calibrator(snap), canvas)
        return perceive(view, model, previous, match), time.perf_counter() - s

    previous = None
    perceived, perception = look()
    previous = perceived
    first_view = perceived.view
    plans: list[PlanResult] = []
    steps: list[SymbolicStep] = []
    replans = 0
    goal: frozenset[Atom] | None = user_goal(model, folder, user_problem) if user_problem is not None else None
    if goal is None and substitution:
        goal = frozenset((a[0], *(substitution.get(x, x) for x in a[1:])) for a in world_goal(model, perceived))
    pddl_paths = None
    replanned = False
    while True:
        try:
            problem = problem_for(model, perceived, goal)
        except VslError as e:
            if not steps:
                raise
            return SymbolicResult(tuple(steps), tuple(plans), replans, False, time.perf_counter() - t0, pddl_paths,
                                  f"cannot replan: {e}", first_view=first_view, waits=waits)
        result, domain, read_problem, paths = _plan(model, problem, folder, params)
        pddl_paths = pddl_paths or paths
        plans.append(result)
        goal = read_problem.goal if goal is None else goal
        if result.status is not PlanStatus.SOLVED:
            if not steps:
                raise PlanningError(result.message)
            return SymbolicResult(tuple(steps), tuple(plans), replans, False, time.perf_counter() - t0, pddl_paths,
                                  f"replanning failed: {result.message}", first_view=first_view)
        actions = [core.instantiate(domain.schema(name), args) for name, args in result.actions]
        state = read_problem.init
        deviated = False
        for k, action in enumerate(actions):
            if len(steps) >= params.max_steps:
                return SymbolicResult(tuple(steps), tuple(plans), replans, False, time.perf_counter() - t0,
                                      pddl_paths, f"stopped after {params.max_steps} steps", first_view=first_view)
            s0 = time.perf_counter()
            try:
                command = ground_step(model, perceived, action, grasp)
            except NotFoundError as e:  # what the plan names is not in view now: look again, replan
                steps.append(SymbolicStep(len(steps) + 1, action.label, False, str(e), None, None,
                                          perception, 0.0, replanned, perceived.view, perceived.atoms))
                deviated = True
                break
            perception += time.perf_counter() - s0
            e0 = time.perf_counter()
            report = world.execute(command)
            exec_s = time.perf_counter() - e0
            expected = core.apply(state, action)
            perceived, look_s = look()
            previous = perceived
            missing = sorted(a for a in action.add if a not in perceived.atoms)
            lingering = sorted(a for a in action.delete if a in perceived.atoms)
            ok = report.ok and not missing and not lingering
            why = report.reason
            if not ok and not why:
                why = "expected " + ", ".join(f"({' '.join(a)})" for a in missing[:3]) if missing else \
                    "still " + ", ".join(f"({' '.join(a)})" for a in lingering[:3])
            steps.append(SymbolicStep(len(steps) + 1, action.label, ok, why, command, report, perception, exec_s,
                                      replanned, perceived.view, perceived.atoms))
            replanned = False
            perception = look_s
            if progress is not None:
                progress(len(steps), len(steps) + len(actions) - k - 1, action.label)
            state = expected
            if not ok:
                deviated = True
                break
        if core.goal_reached(perceived.atoms, goal):
            return SymbolicResult(tuple(steps), tuple(plans), replans, True, time.perf_counter() - t0, pddl_paths,
                                  first_view=first_view, waits=waits)
        if not deviated and not actions:
            return SymbolicResult(tuple(steps), tuple(plans), replans, False, time.perf_counter() - t0, pddl_paths,
                                  "the plan is empty but the goal does not hold in what the robot sees",
                                  first_view=first_view)
        replans += 1
        replanned = True
        if replans > params.max_replans:
            return SymbolicResult(tuple(steps), tuple(plans), replans - 1, False, time.perf_counter() - t0,
                                  pddl_paths, f"gave up after {params.max_replans} replans", first_view=first_view)


__all__ = ["BridgeParams", "SymbolicResult", "SymbolicStep", "ground_step", "problem_for", "reproduce_symbolic"]

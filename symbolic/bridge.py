"""Between the symbolic model and the world: the problem for what is seen, the goal, and the
poses of one plan step.

:func:`problem_for` turns a perceived state into a planning problem; :func:`ground_step`
grounds a plan step to poses in the current image (the object where it was perceived, the
place from the learned relation to its reference, found in the same image);
:func:`intervention_roles`, :func:`visible_goal` and :func:`user_goal` say what the goal
is when a person moved something, when objects come one at a time, or when a person
edited the problem. The planning policy that uses them is :mod:`symbolic.policy`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from symbolic import core
from symbolic.learn import SymbolicModel, domain_for
from symbolic.model import Domain, Problem
from symbolic.pddl import read_model
from symbolic.perceive import Perceived, world_goal
from symbolic.things import TABLE, UNSEEN, Atom, Thing, relation_of
from vsl.errors import VslError
from vsl.execution.grounding import GraspParams, pick_place_command
from vsl.geometry import PickPlace, Pose, wrap_angle
from vsl.perception.matching import NotFoundError
from vsl.tolerances import DEFAULT, Tolerances


def problem_for(model: SymbolicModel, perceived: Perceived, goal: frozenset[Atom] | None = None,
                name: str | None = None) -> Problem:
    """The problem of the perceived world: its things, the relations seen, ``goal`` (the
    demonstrated one by default); named ``name``, by default after the task (``TASK-reproduction``)."""
    objects = [(TABLE, "surface")] + [(t.name, t.type) for t in perceived.things.values()]
    known = {n for n, _ in objects}
    init = frozenset(a for a in perceived.atoms if all(x in known for x in a[1:]))
    goal = world_goal(model, perceived) if goal is None else goal
    unknown = sorted({x for a in goal for x in a[1:] if x not in known})
    if unknown:
        raise VslError(f"the goal names {', '.join(unknown)}, which the robot cannot see in the world")
    return Problem(name or f"{model.domain.name}-reproduction", model.domain.name, tuple(objects), init, goal)


def placement(model: SymbolicModel, perceived: Perceived, action: core.GroundAction) -> tuple[Thing, Thing]:
    """The object of one plan step as perceived, and as the step means to leave it: at the
    place the learned relation gives in the current view."""
    schema = model.domain.schema(action.name)
    args = dict(zip((v for v, _ in schema.params), action.args))
    gone = [a for a in action.args if a != TABLE and a not in perceived.things]
    if gone:
        raise NotFoundError(f"{action.label}: {', '.join(gone)} not in view")
    obj = perceived.things[args["?o"]]
    to = args.get("?to")
    if to is None or to not in perceived.things:
        raise NotFoundError(f"{action.label}: the demonstration showed no place on {to} to put {args['?o']}")
    ref = perceived.things[to]
    relation = relation_of(action.name)
    if relation == "on":
        centre, yaw = ref.to_world(model.offset_on(obj.name, ref.name))
        # "on" says nothing of which way round: turn the object the shorter way
        yaw = yaw + math.pi * round(wrap_angle(obj.yaw - yaw) / math.pi)
        top = ref.top + obj.thickness
    else:
        kind = next(k for k in model.kinds if k.name == relation)
        centre, yaw = kind.slot(ref)
        top = perceived.view.height_at(centre) + obj.thickness
    return obj, obj.moved_to(np.asarray(centre, float), wrap_angle(yaw), float(top))


def ground_step(model: SymbolicModel, perceived: Perceived, action: core.GroundAction,
                grasp: GraspParams | None = None) -> PickPlace:
    """Poses for one plan step: the object as perceived, the place from the learned relation."""
    obj, goal = placement(model, perceived, action)
    known = [(t.polygon, t.top) for t in perceived.things.values() if t.kind == "object" and t.name != obj.name]
    return pick_place_command(perceived.view, Pose(float(obj.centre[0]), float(obj.centre[1]), obj.top, obj.yaw),
                              Pose(float(goal.centre[0]), float(goal.centre[1]), goal.top, goal.yaw), obj.size,
                              obj.thickness, grasp, known)


def with_unseen(model: SymbolicModel) -> Domain:
    """The learned domain with the type of things the demonstration never showed (a problem a
    person wrote may name them)."""
    return domain_for(model.domain, Problem("any", model.domain.name, (("x", UNSEEN),), frozenset(), frozenset()))


def user_goal(model: SymbolicModel, folder: Path, problem_file: Path) -> frozenset[Atom]:
    """The goal of a problem file a person edited, read against the learned domain."""
    problem_file = Path(problem_file)
    if not problem_file.is_file():
        raise VslError(f"{problem_file}: no such problem file")
    domain_path = folder / "domain.pddl"
    if not domain_path.is_file():
        from symbolic.pddl import domain_text
        from vsl.io import atomic_write_text

        atomic_write_text(domain_path, domain_text(with_unseen(model)))
    return read_model(domain_path, problem_file)[1].goal


def intervention_roles(model: SymbolicModel, before: Perceived, after: Perceived,
                       tol: Tolerances = DEFAULT) -> dict[str, str]:
    """What a person's move means for the goal: if they moved an object as the demonstration's
    first move of it did, but onto another landmark, the two landmarks swap roles (the
    paper's user intervention: the smallest disk put on the third base moves the whole tower
    there). Returns the substitution of landmark names, empty if the move changes nothing."""
    sub: dict[str, str] = {}
    for name, now in after.things.items():
        was = before.things.get(name)
        if now.kind != "object" or was is None or float(np.linalg.norm(now.centre - was.centre)) < tol.same_place:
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


__all__ = ["ground_step", "intervention_roles", "placement", "problem_for", "user_goal", "visible_goal"]

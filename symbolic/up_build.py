"""The bridge's own model records as a unified-planning problem, built without parsing.

Reading the written PDDL files back with unified-planning's ``PDDLReader`` costs about as much
as planning a small problem (its grammar is pyparsing's: 0.2-0.3 s a read), and the robot
plans again at every replan. :func:`up_problem` builds the same problem from the records: the
same types, predicates, actions, objects, facts and goal, in the order the files list them
(:mod:`symbolic.pddl` sorts every conjunction and groups objects by type), so that a planner
is given word for word the PDDL it would be given from the files (tests/test_up_build.py checks
this through unified-planning's ``PDDLWriter`` and by comparing the two problems).

It covers typed STRIPS, which is what the bridge writes with the default templates; anything
beyond it (constants, equalities, negations, as a template of one's own may have) is read from
the files, as before.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Any

from symbolic.model import EQUALS, ROOT_TYPE, Atom, Domain, Problem, check_problem


def _root_named(domain: Domain) -> bool:
    """Whether a predicate's or an action's parameter is of the root type ``object``."""
    return any(t == ROOT_TYPE for params in [*(p.params for p in domain.predicates), *(s.params for s in domain.schemas)]
               for _, t in params)


def buildable(domain: Domain, problem: Problem) -> bool:
    """Whether :func:`up_problem` builds this pair: typed STRIPS, with no constants, negations,
    equalities or objects of the root type."""
    return (not domain.constants and not problem.neg_goal
            and not any(s.neg for s in domain.schemas)
            and not any(a[0] == EQUALS for s in domain.schemas for a in s.pre)
            and (_root_named(domain) or all(t != ROOT_TYPE for _, t in problem.objects)))


def up_problem(domain: Domain, problem: Problem, environment: Any = None) -> Any:
    """``problem`` of ``domain`` as unified-planning's ``Problem``, as ``PDDLReader`` would read
    the files :func:`symbolic.pddl.write_pddl` writes for them (see :func:`buildable`)."""
    import unified_planning.model as up_model
    from unified_planning.shortcuts import get_environment

    check_problem(domain, problem)
    env = get_environment(environment)
    tm, em = env.type_manager, env.expression_manager
    up = up_model.Problem(problem.name, env)
    # as the reader does: the root type exists only where a parameter names it, and every
    # declared type is declared in the problem, used or not
    types: dict[str, Any] = {}
    if _root_named(domain):
        types[ROOT_TYPE] = tm.UserType(ROOT_TYPE, None)
    for name, parent in domain.types:
        types[name] = tm.UserType(name, types[parent] if parent else types.get(ROOT_TYPE))
        up._add_user_type(types[name])  # (unified-planning's reader declares them so)

    def typed(params: tuple[tuple[str, str], ...]) -> OrderedDict:
        return OrderedDict((v.lstrip("?"), types[t]) for v, t in params)

    fluents = {}
    for pred in domain.predicates:
        fluents[pred.name] = up_model.Fluent(pred.name, tm.BoolType(), typed(pred.params), env)
        up.add_fluent(fluents[pred.name], default_initial_value=False)
    objects = {}
    for name, kind in problem.objects:  # (the file's runs of one type keep this order)
        objects[name] = up_model.Object(name, types[kind], env)
        up.add_object(objects[name])
    for schema in domain.schemas:
        action = up_model.InstantaneousAction(schema.name, typed(schema.params), env)
        args = {v: action.parameter(v.lstrip("?")) for v, _ in schema.params}

        def exp(atom: Atom, args: dict = args) -> Any:
            return em.FluentExp(fluents[atom[0]], tuple(args[a] for a in atom[1:]))
        action.add_precondition(em.And(*(exp(a) for a in sorted(schema.pre))))
        for atom in sorted(schema.add):
            action.add_effect(exp(atom), True)
        for atom in sorted(schema.delete):
            action.add_effect(exp(atom), False)
        up.add_action(action)

    def fact(atom: Atom) -> Any:
        return em.FluentExp(fluents[atom[0]], tuple(objects[a] for a in atom[1:]))
    for atom in sorted(problem.init):
        up.set_initial_value(fact(atom), True)
    up.add_goal(em.And(*(fact(a) for a in sorted(problem.goal))))
    return up

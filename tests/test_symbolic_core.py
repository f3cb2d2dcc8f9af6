"""Model records and the ground STRIPS core, on a hand-written typed Tower of Hanoi.

``hanoi`` is imported by the PDDL and planning tests as well.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import pytest

from symbolic import core
from symbolic.model import (
    Domain,
    ModelError,
    PlanningError,
    Predicate,
    Problem,
    Schema,
    check_problem,
    pddl_name,
)
from vsl.errors import VslError

BASES = ("base1", "base2", "base3")
DISKS3 = ("small", "medium", "large")

MOVE = Schema(
    "move",
    (("?d", "disk"), ("?from", "place"), ("?to", "place")),
    pre=frozenset({("on", "?d", "?from"), ("clear", "?d"), ("clear", "?to"), ("smaller", "?d", "?to")}),
    add=frozenset({("on", "?d", "?to"), ("clear", "?from")}),
    delete=frozenset({("on", "?d", "?from"), ("clear", "?to")}),
)

HANOI = Domain(
    "hanoi",
    types=(("place", None), ("disk", "place"), ("base", "place")),
    predicates=(
        Predicate("on", (("?x", "disk"), ("?y", "place"))),
        Predicate("clear", (("?x", "place"),)),
        Predicate("smaller", (("?x", "disk"), ("?y", "place"))),
    ),
    schemas=(MOVE,),
)


def tower(disks: Sequence[str], base: str) -> set[tuple[str, ...]]:
    """``on`` facts of ``disks`` (smallest first) stacked on ``base``."""
    below = base
    facts = set()
    for disk in reversed(disks):
        facts.add(("on", disk, below))
        below = disk
    return facts


def hanoi(disks: Sequence[str] = DISKS3) -> tuple[Domain, Problem]:
    """All disks (smallest first) on base1, to be moved to base3."""
    smaller = {("smaller", d, b) for d in disks for b in BASES}
    smaller |= {("smaller", d, e) for i, d in enumerate(disks) for e in disks[i + 1 :]}
    init = tower(disks, "base1") | smaller | {("clear", disks[0]), ("clear", "base2"), ("clear", "base3")}
    problem = Problem(
        f"hanoi-{len(disks)}",
        "hanoi",
        tuple((d, "disk") for d in disks) + tuple((b, "base") for b in BASES),
        frozenset(init),
        frozenset(tower(disks, "base3")),
    )
    return HANOI, problem


OPTIMAL3 = [
    ("move", ("small", "medium", "base3")),
    ("move", ("medium", "large", "base2")),
    ("move", ("small", "base3", "medium")),
    ("move", ("large", "base1", "base3")),
    ("move", ("small", "medium", "base1")),
    ("move", ("medium", "base2", "large")),
    ("move", ("small", "base1", "medium")),
]


# -- names and validation ------------------------------------------------------------


@pytest.mark.parametrize(
    "text, name",
    [
        ("Small Disk #1", "small-disk-1"),
        ("base_2", "base_2"),
        ("3 cups", "x-3-cups"),
        ("  Ärger  ", "rger"),
        ("and", "and-x"),
        ("object", "object-x"),
    ],
)
def test_pddl_name(text, name):
    assert pddl_name(text) == name


def test_pddl_name_needs_a_letter_or_digit():
    with pytest.raises(ModelError, match="no letter or digit"):
        pddl_name(" !? ")


def test_errors_are_vsl_errors():
    assert issubclass(ModelError, VslError) and issubclass(PlanningError, VslError)


def test_unsafe_names_are_refused_with_a_suggestion():
    with pytest.raises(ModelError, match=r"predicate 'On Top'.*pddl_name gives 'on-top'"):
        Predicate("On Top", ())
    with pytest.raises(ModelError, match="PDDL keyword"):
        Predicate("and", ())


def test_unknown_predicate():
    bad = dataclasses.replace(MOVE, pre=MOVE.pre | {("above", "?d", "?to")})
    with pytest.raises(ModelError, match=r"\(above \?d \?to\) uses unknown predicate 'above'"):
        dataclasses.replace(HANOI, schemas=(bad,))


def test_wrong_arity():
    bad = dataclasses.replace(MOVE, add=MOVE.add | {("clear", "?d", "?to")})
    with pytest.raises(ModelError, match=r"action move: add: \(clear \?d \?to\) has 2 argument\(s\), predicate clear takes 1"):
        dataclasses.replace(HANOI, schemas=(bad,))


def test_variable_not_a_parameter():
    with pytest.raises(ModelError, match=r"variable \?x in pre atom \(clear \?x\) is not a parameter"):
        dataclasses.replace(MOVE, pre=MOVE.pre | {("clear", "?x")})


def test_argument_of_wrong_type():
    # a base is a place, but smaller wants a disk first
    bad = dataclasses.replace(MOVE, pre=MOVE.pre | {("smaller", "?to", "?d")})
    with pytest.raises(ModelError, match=r"\?to is a place, but smaller wants a disk for \?x"):
        dataclasses.replace(HANOI, schemas=(bad,))


def test_parent_type_must_be_declared_first():
    with pytest.raises(ModelError, match="type disk has parent 'place', which is not declared before it"):
        dataclasses.replace(HANOI, types=(("disk", "place"), ("place", None)))


def test_names_must_be_distinct():
    with pytest.raises(ModelError, match="predicate 'disk' has the same name as a type"):
        dataclasses.replace(HANOI, predicates=HANOI.predicates + (Predicate("disk", ()),))


def test_object_of_unknown_type():
    _, problem = hanoi()
    bad = dataclasses.replace(problem, objects=problem.objects + (("peg", "stick"),))
    with pytest.raises(ModelError, match=r"object peg has unknown type 'stick' \(types: place, disk, base\)"):
        check_problem(HANOI, bad)


def test_problem_atom_over_undeclared_object():
    _, problem = hanoi()
    with pytest.raises(ModelError, match=r"goal atom \(on small base9\) names 'base9'"):
        dataclasses.replace(problem, goal=frozenset({("on", "small", "base9")}))


def test_problem_atom_with_wrong_type():
    _, problem = hanoi()
    bad = dataclasses.replace(problem, goal=frozenset({("on", "base1", "small")}))
    with pytest.raises(ModelError, match=r"base1 is a base, but on wants a disk"):
        check_problem(HANOI, bad)


def test_subtypes():
    assert HANOI.is_subtype("disk", "place") and HANOI.is_subtype("base", "object")
    assert not HANOI.is_subtype("place", "disk") and not HANOI.is_subtype("base", "disk")
    assert HANOI.static_predicates == frozenset({"smaller"})


# -- grounding -----------------------------------------------------------------------


def test_ground_respects_types_and_static_preconditions():
    domain, problem = hanoi()
    actions = core.ground(domain, problem)
    places = 6
    # a disk may go onto anything it is smaller than: small 5 places, medium 4, large 3
    assert len(actions) == places * (5 + 4 + 3)
    assert len({a.label for a in actions}) == len(actions)
    for action in actions:
        disk, source, target = action.args
        assert disk in DISKS3  # never a base
        assert ("smaller", disk, target) in problem.init
    labels = {a.label for a in actions}
    assert "(move small base1 base2)" in labels
    assert "(move large base1 small)" not in labels
    # "from" ranges over every place, disks included, as the hierarchy says
    assert "(move small medium base3)" in labels


def test_apply_deletes_then_adds():
    domain, problem = hanoi()
    action = core.instantiate(MOVE, ("small", "medium", "base3"))
    assert action.label == "(move small medium base3)"
    assert core.applicable(problem.init, action)
    after = core.apply(problem.init, action)
    assert ("on", "small", "base3") in after and ("on", "small", "medium") not in after
    assert ("clear", "medium") in after and ("clear", "base3") not in after
    assert not core.applicable(after, core.instantiate(MOVE, ("small", "medium", "base3")))
    both = core.GroundAction("x", (), frozenset(), frozenset({("p",)}), frozenset({("p",)}))
    assert ("p",) in core.apply(frozenset(), both)


def test_goal_reached():
    _, problem = hanoi()
    assert not core.goal_reached(problem.init, problem.goal)
    assert core.goal_reached(problem.goal | problem.init, problem.goal)
    assert core.goal_reached(problem.init, frozenset())


# -- plan checking -------------------------------------------------------------------


def test_optimal_plan_checks():
    domain, problem = hanoi()
    check = core.check_plan(domain, problem, OPTIMAL3)
    assert check.valid and check.failed_step is None
    assert problem.goal <= check.final_state


def test_swapped_steps_are_rejected_at_the_first_bad_step():
    domain, problem = hanoi()
    plan = list(OPTIMAL3)
    plan[2], plan[3] = plan[3], plan[2]  # large moves before small gets off base3
    check = core.check_plan(domain, problem, plan)
    assert not check.valid
    assert check.failed_step == 2
    assert check.reason == "step 3 (move large base1 base3): precondition (clear base3) is false"
    # final state is the one before the failing step
    assert check.final_state == core.check_plan(domain, problem, plan[:2]).final_state


def test_precondition_on_a_static_fact():
    domain, problem = hanoi()
    plan = [("move", ("small", "medium", "base3")), ("move", ("medium", "large", "base2")),
            ("move", ("large", "base1", "small"))]
    check = core.check_plan(domain, problem, plan)
    assert check.failed_step == 2
    assert check.reason == "step 3 (move large base1 small): precondition (smaller large small) is false"
    # straight away, large is not clear either: every false precondition is named
    check = core.check_plan(domain, problem, plan[2:])
    assert check.failed_step == 0
    assert check.reason == (
        "step 1 (move large base1 small): preconditions (clear large), (smaller large small) are false"
    )


@pytest.mark.parametrize(
    "step, why",
    [
        (("fly", ("small",)), "unknown action 'fly' (actions: move)"),
        (("move", ("small", "medium")), "move takes 3 argument(s), got 2"),
        (("move", ("small", "medium", "base7")), "'base7' is not an object of problem hanoi-3"),
        (("move", ("base2", "medium", "base3")), "base2 is a base, but ?d must be a disk"),
    ],
)
def test_malformed_steps(step, why):
    domain, problem = hanoi()
    check = core.check_plan(domain, problem, [step])
    assert not check.valid and check.failed_step == 0
    assert check.reason.endswith(why)
    assert check.final_state == problem.init


def test_plan_that_stops_short_of_the_goal():
    domain, problem = hanoi()
    check = core.check_plan(domain, problem, OPTIMAL3[:6])
    assert not check.valid and check.failed_step is None
    assert check.reason == "after 6 step(s) goal fact(s) (on small medium) are false"


# -- search and reachability ---------------------------------------------------------


def test_bfs_finds_the_optimal_plan():
    domain, problem = hanoi()
    plan = core.solve(domain, problem)
    assert plan is not None and len(plan) == 7
    assert core.check_plan(domain, problem, plan).valid


def test_bfs_from_the_goal_and_from_half_way():
    domain, problem = hanoi()
    done = dataclasses.replace(problem, init=core.check_plan(domain, problem, OPTIMAL3).final_state)
    assert core.solve(domain, done) == []
    half = dataclasses.replace(problem, init=core.check_plan(domain, problem, OPTIMAL3[:3]).final_state)
    assert len(core.solve(domain, half)) == 4


def test_bfs_proves_unsolvable_and_respects_its_limits():
    domain, problem = hanoi()
    impossible = dataclasses.replace(problem, goal=frozenset({("on", "large", "small")}))
    assert core.solve(domain, impossible) is None
    with pytest.raises(PlanningError, match="bfs gave up after 5 states"):
        core.solve(domain, problem, max_states=5)


def test_relaxed_reachability():
    domain, problem = hanoi()
    reachable = core.relaxed_reachable(problem.init, core.ground(domain, problem))
    assert problem.goal <= reachable
    assert ("on", "small", "base2") in reachable
    assert ("on", "large", "small") not in reachable  # smaller large small never holds
    assert ("on", "medium", "small") not in reachable

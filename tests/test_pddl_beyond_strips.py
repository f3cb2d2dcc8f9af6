"""What ``vsl plan`` reads beyond the bridge's own typed STRIPS: constants in schemas, equality
``(= ?a ?b)`` / ``(not (= ?a ?b))`` and negative preconditions and goals ``(not (p ...))``.

Each is followed through reading (unified-planning's reader to the model records), the frozenset
core (grounding, ``check_plan``, the ``bfs`` planner) and writing back (a PDDL round trip); the
constructs still refused give one line naming the construct, the file and the line.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest

from symbolic import core, pddl
from symbolic.model import Domain, ModelError, PddlError, Predicate, Problem, Schema
from symbolic.planning import PlanStatus, plan, validate

DOMAIN = """(define (domain rooms)
 (:requirements :strips :typing :negative-preconditions :equality)
 (:types room ball - object)
 (:constants hall - room)
 (:predicates (at ?b - ball ?r - room) (locked ?r - room) (visited ?r - room))
 (:action move
   :parameters (?b - ball ?from ?to - room)
   :precondition (and (at ?b ?from) (not (= ?from ?to)) (not (locked ?to)))
   :effect (and (at ?b ?to) (not (at ?b ?from)) (visited ?to)))
 (:action unlock-from-hall
   :parameters (?b - ball ?r - room)
   :precondition (and (at ?b hall) (locked ?r) (not (= ?r hall)))
   :effect (not (locked ?r)))
 (:action stay
   :parameters (?b - ball ?r - room ?s - room)
   :precondition (and (at ?b ?r) (= ?r ?s))
   :effect (visited ?s)))
"""

PROBLEM = """(define (problem two-rooms) (:domain rooms)
 (:objects b1 - ball kitchen cellar - room)
 (:init (at b1 kitchen) (locked cellar))
 (:goal (and (at b1 cellar) (not (visited hall)))))
"""


@pytest.fixture()
def files(tmp_path):
    domain, problem = tmp_path / "domain.pddl", tmp_path / "problem.pddl"
    domain.write_text(DOMAIN)
    problem.write_text(PROBLEM)
    return domain, problem


def test_reading_keeps_constants_equalities_and_negations(files):
    domain, problem = pddl.read_model(*files)
    assert domain.constants == (("hall", "room"),)
    move = domain.schema("move")
    assert ("=", "?from", "?to") in move.neg and ("locked", "?to") in move.neg
    assert ("=", "?r", "?s") in domain.schema("stay").pre
    unlock = domain.schema("unlock-from-hall")
    assert ("at", "?b", "hall") in unlock.pre and ("=", "?r", "hall") in unlock.neg
    assert ("hall", "room") in problem.objects  # a constant is an object of every problem of the domain
    assert problem.goal == {("at", "b1", "cellar")} and problem.neg_goal == {("visited", "hall")}


def test_the_round_trip_through_pddl_gives_the_same_records(files, tmp_path):
    domain, problem = pddl.read_model(*files)
    written = pddl.write_pddl(tmp_path / "again", domain, problem)
    text = written[0].read_text()
    assert "(:constants\n    hall - room)" in text
    assert "(:requirements :strips :typing :negative-preconditions :equality)" in text
    assert "(not (= ?from ?to))" in text and "(= ?r ?s)" in text
    assert "hall" not in written[1].read_text().split("(:init")[0]  # the domain declares it, the problem does not
    assert "(not (visited hall))" in written[1].read_text()
    assert pddl.read_model(*written) == (domain, problem)


def test_the_bridge_output_is_unchanged_by_the_new_fields():
    from test_symbolic_core import HANOI

    text = pddl.domain_text(HANOI)
    assert ":constants" not in text and "(:requirements :strips :typing)" in text and "(not (=" not in text


def test_grounding_decides_equalities_and_static_negations(files):
    domain, problem = pddl.read_model(*files)
    labels = {a.label for a in core.ground(domain, problem)}
    assert "(move b1 kitchen kitchen)" not in labels and "(move b1 kitchen cellar)" in labels
    assert "(stay b1 kitchen kitchen)" in labels and "(stay b1 kitchen cellar)" not in labels
    assert "(unlock-from-hall b1 hall)" not in labels and "(unlock-from-hall b1 cellar)" in labels
    move = core.instantiate(domain.schema("move"), ("b1", "kitchen", "cellar"))
    assert move.neg == {("locked", "cellar")}  # locked is not static (unlock deletes it): checked when applied
    assert not core.applicable(problem.init, move)


def test_check_plan_names_each_kind_of_false_precondition(files):
    domain, problem = pddl.read_model(*files)
    same = core.check_plan(domain, problem, [("move", ("b1", "kitchen", "kitchen"))])
    assert not same.valid and same.reason == "step 1 (move b1 kitchen kitchen): precondition (not (= kitchen kitchen)) is false"
    locked = core.check_plan(domain, problem, [("move", ("b1", "kitchen", "cellar"))])
    assert locked.reason == "step 1 (move b1 kitchen cellar): precondition (not (locked cellar)) is false"
    unequal = core.check_plan(domain, problem, [("stay", ("b1", "kitchen", "cellar"))])
    assert unequal.reason == "step 1 (stay b1 kitchen cellar): precondition (= kitchen cellar) is false"
    plan_ = [("move", ("b1", "kitchen", "hall")), ("unlock-from-hall", ("b1", "cellar")), ("move", ("b1", "hall", "cellar"))]
    visited = core.check_plan(domain, problem, plan_)
    assert not visited.valid and visited.failed_step is None
    assert visited.reason == "after 3 step(s) goal fact(s) (not (visited hall)) are false"


def test_both_validators_agree_on_negations(files):
    bad = validate(files, [("move", ("b1", "kitchen", "kitchen"))])
    assert bad.unified_planning is not None and not bad.check_plan.valid and len(bad.problems) == 2


def test_no_plan_exists_and_bfs_proves_it(files):
    """Reaching the cellar needs the hall's unlock action, which marks the hall visited: the negative goal forbids it."""
    result = plan(files, "bfs", timeout=30)
    assert result.status is PlanStatus.UNSOLVABLE, result.message


@pytest.mark.parametrize("planner", ["bfs", "fast-downward", "fast-downward-opt"])
def test_planners_solve_with_negations_and_validate_twice(files, planner):
    domain, problem = files
    problem.write_text(PROBLEM.replace("(not (visited hall))", "(not (locked cellar))"))
    result = plan(files, planner, timeout=60)
    assert result.status is PlanStatus.SOLVED, result.message
    assert result.labels == ("(move b1 kitchen hall)", "(unlock-from-hall b1 cellar)", "(move b1 hall cellar)")
    verdicts = validate(files, result.actions)
    assert verdicts.unified_planning is None and verdicts.check_plan.valid


def test_a_constant_of_the_records_must_be_among_the_problem_objects(files):
    domain, problem = pddl.read_model(*files)
    without = dataclasses.replace(problem, objects=tuple(o for o in problem.objects if o[0] != "hall"), neg_goal=frozenset())
    with pytest.raises(ModelError, match="constant hall - room of domain rooms is not among its objects"):
        core.check_plan(domain, without, [])


def test_an_equality_is_no_effect_and_variables_must_still_be_parameters():
    with pytest.raises(ModelError, match="an equality cannot be an effect"):
        Schema("a", (("?x", "object"),), frozenset(), frozenset({("=", "?x", "?x")}), frozenset())
    with pytest.raises(ModelError, match=r"variable \?y in neg atom"):
        Schema("a", (("?x", "object"),), frozenset(), frozenset(), frozenset(), neg=frozenset({("p", "?y")}))
    with pytest.raises(ModelError, match="unknown argument 'somewhere'"):
        Domain("d", (), (Predicate("p", (("?x", "object"),)),),
               (Schema("a", (), frozenset({("p", "somewhere")}), frozenset(), frozenset()),))


def test_a_record_level_refusal_names_file_and_line(tmp_path):
    (tmp_path / "d.pddl").write_text("(define (domain d)\n (:predicates (p ?x))\n"
                                     " (:action act :parameters (?x) :precondition (p ?x) :effect (not (p ?x))))\n")
    (tmp_path / "p.pddl").write_text("(define (problem q) (:domain d)\n (:objects a\n   forall)\n"
                                     " (:init (p a)) (:goal (and (not (p a)))))\n")
    with pytest.raises(PddlError, match=r"p\.pddl:3: problem q: object 'forall' is a PDDL keyword"):
        plan((tmp_path / "d.pddl", tmp_path / "p.pddl"), "fast-downward", timeout=10)


# -- what is still refused: one line, naming the construct, the file and the line ---------------------

REFUSED = [
    ("(:predicates (p) (q))\n (:action a :parameters () :precondition (p) :effect (when (p) (q))))", "conditional effects"),
    ("(:predicates (p))\n (:functions (fuel))", "numeric fluents"),
    ("(:predicates (p))\n (:action a :parameters () :precondition (p) :effect (increase (fuel) 1)))", "numeric effects"),
    ("(:predicates (p))\n (:durative-action a :parameters () :duration (= ?duration 1))", "durative actions"),
    ("(:predicates (p) (q))\n (:derived (q) (p))", "derived predicates"),
    ("(:predicates (p ?x))\n (:action a :parameters () :precondition (forall (?x) (p ?x)) :effect (p)))",
     r"quantified conditions \('forall', 'exists'\)"),
    ("(:predicates (p) (q))\n (:action a :parameters () :precondition (or (p) (q)) :effect (p)))", "disjunctive conditions"),
    ("(:predicates (p) (q))\n (:action a :parameters () :precondition (not (and (p) (q))) :effect (p)))",
     "negated compound conditions"),
    ("(:predicates (p))\n (:constraints (always (p)))", "constraints and preferences"),
]


@pytest.mark.parametrize("construct,says", REFUSED, ids=[says.split()[0].strip("'\\(") for _, says in REFUSED])
def test_each_refused_construct_is_one_line_naming_it_the_file_and_the_line(tmp_path, construct, says):
    domain = tmp_path / "d.pddl"
    domain.write_text("(define (domain d)\n (:requirements :strips)\n " + construct + ")\n")  # the construct: line 4
    problem = tmp_path / "p.pddl"
    problem.write_text("(define (problem p) (:domain d) (:init) (:goal (and)))\n")
    with pytest.raises(PddlError) as info:
        plan((domain, problem), "fast-downward", timeout=10)
    message = str(info.value)
    assert "\n" not in message
    assert re.match(rf"{domain}:4: {says}.* are not supported \(only STRIPS", message), message


def test_equality_in_a_goal_is_refused_in_the_problem_file(files):
    domain, problem = files
    problem.write_text(PROBLEM.replace("(not (visited hall))", "\n   (not (= b1 b1))"))
    with pytest.raises(PddlError, match=rf"^{problem}:5: equalities in a problem"):
        plan(files, "fast-downward", timeout=10)


def test_names_with_hyphens_are_not_taken_for_keywords(tmp_path):
    """``(not (not-made p))`` is a negative literal, ``(when-ready)`` and ``(or-gate)`` are predicates."""
    domain = tmp_path / "d.pddl"
    domain.write_text("(define (domain d)\n (:requirements :strips :negative-preconditions)\n"
                      " (:predicates (not-made) (when-ready) (or-gate) (either-way))\n"
                      " (:action a :parameters () :precondition (and (when-ready) (not (not-made)))\n"
                      "   :effect (and (or-gate) (either-way))))\n")
    problem = tmp_path / "p.pddl"
    problem.write_text("(define (problem p) (:domain d) (:init (when-ready)) (:goal (and (or-gate) (either-way))))\n")
    result = plan((domain, problem), "fast-downward", timeout=60)
    assert result.status is PlanStatus.SOLVED and result.labels == ("(a)",), result.message


def test_the_ipc_domains_with_constants_round_trip(tmp_path):
    data = Path(__file__).parent / "data" / "ipc"
    for folder, domain_file in (("openstacks", "domain01.pddl"), ("woodworking", "domain.pddl")):
        domain, problem = pddl.read_model(data / folder / domain_file, data / folder / "p01.pddl")
        assert domain.constants, folder
        assert pddl.read_model(*pddl.write_pddl(tmp_path / folder, domain, problem)) == (domain, problem)
    assert isinstance(problem, Problem)


@pytest.mark.parametrize("planner", ["pyperplan", "pyperplan-opt"])
def test_a_planner_that_cannot_take_negative_preconditions_says_so_in_one_line(files, planner):
    from symbolic.model import PlanningError

    with pytest.raises(PlanningError) as e:
        plan(files, planner, 30.0)
    assert "\n" not in str(e.value)
    assert str(e.value) == (f"{planner} cannot plan for this problem: it does not support equalities, negative "
                            "conditions (try fast-downward, fast-downward-opt, bfs)")

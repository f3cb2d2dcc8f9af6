"""The bridge's records built straight into unified-planning give the planner, word for word,
what reading the written PDDL files back gives (so the robot need not parse its own files)."""

from __future__ import annotations

from pathlib import Path

import pytest

from sim.experiments.bench_planning import hanoi_model
from symbolic import pddl
from symbolic.model import Domain, Predicate, Problem, Schema
from symbolic.planning import PlanStatus, plan
from symbolic.up_build import buildable, up_problem

IPC = Path(__file__).parent / "data" / "ipc"


def same_as_read(tmp_path: Path, domain: Domain, problem: Problem) -> None:
    from unified_planning.io import PDDLWriter

    read = pddl.read_pddl(*pddl.write_pddl(tmp_path, domain, problem))
    built = up_problem(domain, problem)
    assert PDDLWriter(built).get_domain() == PDDLWriter(read).get_domain()
    assert PDDLWriter(built).get_problem() == PDDLWriter(read).get_problem()
    assert built == read


LIGHTS = Domain(  # a parameter of the root type, a type no object has, an action without precondition
    "lights",
    (("lamp", None), ("switch", None), ("spare", "lamp")),
    (Predicate("on", (("?x", "object"),)), Predicate("wired", (("?s", "switch"), ("?l", "lamp")))),
    (
        Schema("flip", (("?s", "switch"), ("?l", "lamp")), frozenset({("wired", "?s", "?l")}),
               frozenset({("on", "?l"), ("on", "?s")}), frozenset()),
        Schema("reset", (("?l", "lamp"),), frozenset(), frozenset(), frozenset({("on", "?l")})),
    ),
)
ROOM = Problem("room", "lights", (("lamp2", "lamp"), ("lamp1", "lamp"), ("s1", "switch")),
               frozenset({("wired", "s1", "lamp1"), ("wired", "s1", "lamp2")}), frozenset({("on", "lamp1")}))


@pytest.mark.parametrize("disks", [1, 3, 5])
def test_hanoi_is_built_as_its_files_read(tmp_path, disks):
    same_as_read(tmp_path, *hanoi_model(disks))


def test_root_typed_parameters_unused_types_and_empty_preconditions_are_built_as_read(tmp_path):
    same_as_read(tmp_path, LIGHTS, ROOM)


def test_an_empty_goal_is_built_as_read(tmp_path):
    same_as_read(tmp_path, LIGHTS, Problem("lit", "lights", ROOM.objects, ROOM.init, frozenset()))


@pytest.mark.parametrize("name", ["gripper", "depot", "zenotravel"])
def test_competition_domains_that_are_typed_strips_are_built_as_read(tmp_path, name):
    domain, problem = pddl.read_model(IPC / name / "domain.pddl", IPC / name / "p01.pddl")
    if not buildable(domain, problem):
        pytest.skip(f"{name} is beyond typed STRIPS: read from its files")
    same_as_read(tmp_path, domain, problem)


def test_constants_negations_and_equalities_are_left_to_the_reader():
    neg = Schema("go", (("?a", "lamp"), ("?b", "lamp")), frozenset(), frozenset(), frozenset(),
                 neg=frozenset({("=", "?a", "?b")}))
    domain = Domain("d", (("lamp", None),), (), (neg,))
    assert not buildable(domain, Problem("p", "d", (("l", "lamp"),), frozenset(), frozenset()))
    plain = Domain("d", (("lamp", None),), (Predicate("on", (("?x", "lamp"),)),), ())
    assert buildable(plain, Problem("p", "d", (("l", "lamp"),), frozenset(), frozenset({("on", "l")})))
    assert not buildable(plain, Problem("p", "d", (("l", "lamp"),), frozenset(), frozenset(),
                                        neg_goal=frozenset({("on", "l")})))


def test_planning_on_records_plans_the_built_problem_optimally():
    result = plan(hanoi_model(3), "fast-downward-opt")
    assert result.status is PlanStatus.SOLVED and len(result.actions) == 7

"""Planning on the hand-written Tower of Hanoi: each planner started on its own, every plan checked."""

from __future__ import annotations

import dataclasses

import pytest

from symbolic import core, pddl
from symbolic.model import PlanningError, PlanningTimeout, Unsolvable
from symbolic.planning import (
    PLANNERS,
    PlannerOutcome,
    PlanResult,
    PlanStatus,
    available_planners,
    plan,
    unreachable_goals,
)
from test_symbolic_core import OPTIMAL3, hanoi


@pytest.fixture(scope="module")
def hanoi_files(tmp_path_factory):
    domain, problem = hanoi()
    return pddl.write_pddl(tmp_path_factory.mktemp("hanoi3"), domain, problem)


@pytest.mark.parametrize("planner", ["fast-downward", "pyperplan"])
def test_three_disks(planner, hanoi_files, capfd):
    result = plan(hanoi_files, planner, timeout=60)
    assert result.status is PlanStatus.SOLVED, result.message
    assert result.planner == planner
    assert result.length == 7 == len(result.labels)
    assert result.labels[0].startswith("(move small ")
    domain, problem = pddl.read_model(*hanoi_files)
    assert core.check_plan(domain, problem, list(result.actions)).valid
    assert "replayed on the problem as read" in result.message and "check_plan" not in result.message
    assert result.seconds > 0
    out, err = capfd.readouterr()
    assert "credits" not in (out + err).lower() and "NOTE: To disable printing" not in out + err


def test_sources_up_problem_paths_and_model_agree(hanoi_files):
    from_paths = plan(hanoi_files, "bfs")
    from_up = plan(pddl.read_pddl(*hanoi_files), "bfs")
    from_model = plan(hanoi(), "bfs")
    assert from_paths.actions == from_up.actions == from_model.actions == tuple(
        (n, tuple(a)) for n, a in OPTIMAL3
    )


def test_goal_state_needs_no_action():
    domain, problem = hanoi()
    done = dataclasses.replace(problem, init=core.check_plan(domain, problem, OPTIMAL3).final_state)
    for planner in ("fast-downward", "bfs"):
        result = plan((domain, done), planner)
        assert result.status is PlanStatus.SOLVED and result.length == 0 and result.actions == ()


def test_optimal_remaining_length_from_half_way():
    """After the first 3 optimal moves, 4 remain.

    Uses Fast Downward's optimal configuration (A* with LM-cut) when its engine is
    installed, else breadth-first search; both are optimal for unit-cost plans.
    """
    domain, problem = hanoi()
    half = dataclasses.replace(problem, init=core.check_plan(domain, problem, OPTIMAL3[:3]).final_state)
    planner = "fast-downward-opt" if "fast-downward-opt" in available_planners() else "bfs"
    result = plan((domain, half), planner)
    assert result.status is PlanStatus.SOLVED, result.message
    assert result.length == 4
    assert result.actions[0] == ("move", ("large", "base1", "base3"))


def test_unreachable_goal_fact_is_named():
    domain, problem = hanoi()
    impossible = dataclasses.replace(problem, goal=frozenset({("on", "large", "small"), ("on", "small", "base2")}))
    assert unreachable_goals(domain, impossible) == {("on", "large", "small")}
    for planner in ("fast-downward", "bfs"):
        result = plan((domain, impossible), planner)
        assert result.status is PlanStatus.UNSOLVABLE
        assert result.message == "unsolvable: goal facts never reachable: (on large small)"
        assert result.actions == ()
        with pytest.raises(Unsolvable, match=r"\(on large small\)"):
            result.require()


def test_goal_facts_reachable_one_by_one_but_not_together():
    domain, problem = hanoi()
    # only one disk can lie directly on base3
    clash = dataclasses.replace(problem, goal=frozenset({("on", "small", "base3"), ("on", "medium", "base3")}))
    assert unreachable_goals(domain, clash) == frozenset()
    result = plan((domain, clash), "fast-downward")
    assert result.status is PlanStatus.UNSOLVABLE
    assert result.message.startswith("unsolvable: every goal fact is reachable on its own, but fast-downward")


def test_tiny_timeout_on_ten_disks_is_a_clean_result():
    domain, problem = hanoi(tuple(f"d{i}" for i in range(1, 11)))
    result = plan((domain, problem), "fast-downward", timeout=0.05)
    assert isinstance(result, PlanResult)
    # a machine fast enough to solve 10 disks in 50 ms may do so, but must say it cleanly
    assert result.status in (PlanStatus.TIMEOUT, PlanStatus.SOLVED), result.message
    if result.status is PlanStatus.TIMEOUT:
        assert result.message.startswith("fast-downward found no plan within 0.05 s")
        assert result.actions == ()
        with pytest.raises(PlanningTimeout):
            result.require()
    else:
        assert core.check_plan(domain, problem, list(result.actions)).valid


def test_pyperplan_is_stopped_at_the_timeout():
    domain, problem = hanoi(tuple(f"d{i}" for i in range(1, 11)))
    result = plan((domain, problem), "pyperplan", timeout=0.5)
    assert result.status in (PlanStatus.TIMEOUT, PlanStatus.SOLVED), result.message
    if result.status is PlanStatus.TIMEOUT:
        assert result.seconds < 5  # the child process was killed, not waited for
        # (on a loaded machine reading the problem may take the whole 0.5 s, and the message says so)
        assert result.message.startswith("pyperplan found no plan within 0.5 s"), result.message


def test_unknown_planner_lists_the_known_ones(hanoi_files):
    with pytest.raises(PlanningError, match=r"unknown planner 'lama'; known planners: fast-downward, .*pyperplan.*bfs"):
        plan(hanoi_files, "lama")


def test_a_bad_plan_is_never_returned_as_solved(hanoi_files):
    swapped = list(OPTIMAL3)
    swapped[2], swapped[3] = swapped[3], swapped[2]

    def liar(task, timeout):
        return PlannerOutcome(PlanStatus.SOLVED, tuple(swapped))

    own = "the plan does not hold on the problem as read: step 3 (move large base1 base3): precondition (clear base3) is false"
    result = plan(hanoi_files, "liar", planners={**PLANNERS, "liar": liar})
    assert result.status is PlanStatus.ERROR
    assert result.actions == ()
    assert result.message == f"liar returned an invalid plan: {own}"
    with pytest.raises(PlanningError):
        result.require()
    both = plan(hanoi_files, "liar", planners={"liar": liar}, unified_planning=True)
    assert both.status is PlanStatus.ERROR and both.actions == ()
    assert "unified-planning's validator rejects the plan: inapplicable action" in both.message
    assert own in both.message


def test_a_plan_naming_unknown_things_is_an_error(hanoi_files):
    def confused(task, timeout):
        return PlannerOutcome(PlanStatus.SOLVED, (("jump", ("small",)),))

    result = plan(hanoi_files, "confused", planners={"confused": confused}, unified_planning=True)
    assert result.status is PlanStatus.ERROR
    assert "unified-planning cannot read the plan" in result.message
    assert "unknown action 'jump'" in result.message
    alone = plan(hanoi_files, "confused", planners={"confused": confused})
    assert alone.status is PlanStatus.ERROR and "unknown action 'jump'" in alone.message


def test_registry_is_read_only():
    with pytest.raises(TypeError):
        PLANNERS["mine"] = PLANNERS["bfs"]  # type: ignore[index]
    assert {"fast-downward", "pyperplan", "bfs"} <= set(available_planners())


def test_result_helpers():
    result = PlanResult(PlanStatus.SOLVED, "bfs", (("move", ("small", "base1", "base2")),), 0.1, "ok")
    assert result.labels == ("(move small base1 base2)",) and result.length == 1
    assert result.require() is result


def test_benchmark_model_is_the_hand_written_one_and_runs():
    from sim.experiments.bench_planning import hanoi_model, run

    assert hanoi_model(4) == hanoi(("d1", "d2", "d3", "d4"))
    lines: list[str] = []
    rows = run(sizes=[3], planners=["bfs"], say=lines.append)
    assert [(r.disks, r.results[0].status, r.results[0].length) for r in rows] == [(3, PlanStatus.SOLVED, 7)]
    assert any(line.split()[:3] == ["3", f"{rows[0].emit_seconds * 1000:.2f}", "ms"] for line in lines)


def test_an_untyped_domain_with_an_at_predicate_plans_and_validates_twice():
    """STRIPS as the benchmark sets write it: no types (objects are of type object) and the
    predicate name ``at``, which the bridge itself never emits (pddl_name keeps clear of it)."""
    from pathlib import Path

    from symbolic.model import pddl_name

    data = Path(__file__).parent / "data"
    result = plan((data / "gripper-untyped-domain.pddl", data / "gripper-untyped-problem.pddl"), "fast-downward-opt",
                  timeout=60)
    assert result.status is PlanStatus.SOLVED, result.message
    assert result.length == 5 and "replayed on the problem as read" in result.message
    assert pddl_name("at") == "at-x" and pddl_name("and") == "and-x"


@pytest.mark.parametrize("construct,line,says", [
    ("(:predicates (p) (q))\n (:action a :parameters () :precondition (or (p) (q)) :effect (p)))", 4,
     "disjunctive conditions"),
    ("(:predicates (p) (q))\n (:action a :parameters () :precondition (p) :effect (when (p) (q))))", 4,
     "conditional effects"),
    ("(:predicates (p))\n (:functions (fuel))", 4, "numeric fluents"),
    ("(:predicates (p))\n (:durative-action a :parameters () :duration (= ?duration 1))", 4, "durative actions"),
])
def test_constructs_beyond_strips_are_one_line_naming_file_and_line(tmp_path, construct, line, says):
    domain = tmp_path / "d.pddl"
    domain.write_text("(define (domain d)\n (:requirements :strips)\n " + construct + ")\n")  # construct: lines 3-4
    problem = tmp_path / "p.pddl"
    problem.write_text("(define (problem p) (:domain d) (:init) (:goal (and)))\n")
    from symbolic.model import PddlError

    with pytest.raises(PddlError, match=rf"d\.pddl:{line}: {says}"):
        plan((domain, problem), "fast-downward", timeout=10)

"""``vsl plan``'s library path on STRIPS problems of the International Planning Competitions
(tests/data/ipc, README.md there says where each file comes from): each problem solved by
``fast-downward`` within 60 s, its plan accepted by unified-planning's validator and replayed on
the problem as read (``check_plan``); the optimal planner's lengths equal to the optima a closed form gives.

The first problem of each domain is in the default run; ``python -m pytest -m slow tests/test_ipc.py``
runs the other twenty.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest

from symbolic.bench_strips import DEFAULT_FOLDER, HEADER, known_optimum, problems, run
from symbolic.planning import PlanStatus, plan, validate

PROBLEMS = problems()


def _id(problem) -> str:
    return f"{problem.domain}-{problem.name}"


def test_the_set_has_the_first_three_problems_of_at_least_ten_domains():
    per_domain = Counter(p.domain for p in PROBLEMS)
    assert len(per_domain) >= 10 and min(per_domain.values()) >= 3, per_domain
    assert all({"p01", "p02", "p03"} <= {p.name for p in PROBLEMS if p.domain == d} for d in per_domain)
    assert all(p.domain_path.is_file() for p in PROBLEMS)


# p01 of every domain in the default run; the others with -m slow (all 30 take about a minute here)
EACH = [pytest.param(p, id=_id(p), marks=() if p.name == "p01" else pytest.mark.slow) for p in PROBLEMS]


@pytest.mark.parametrize("problem", EACH)
def test_fast_downward_solves_it_within_a_minute_and_both_validators_accept_the_plan(problem):
    files = (problem.domain_path, problem.problem_path)
    result = plan(files, "fast-downward", timeout=60, unified_planning=True)
    assert result.status is PlanStatus.SOLVED, result.message
    assert result.seconds < 60 and result.length > 0
    assert "replayed on the problem as read and accepted by unified-planning's validator" in result.message
    again = validate(files, result.actions)  # each validator on its own, from the files again
    assert again.unified_planning is None
    assert again.check_plan.valid, again.check_plan.reason


@pytest.mark.parametrize("problem", [p for p in PROBLEMS if p.domain == "gripper"], ids=_id)
def test_the_optimal_planner_finds_the_known_optimum(problem):
    optimum, form = known_optimum(problem)
    assert optimum == {"p01": 11, "p02": 17, "p03": 23}[problem.name]  # 4, 6 and 8 balls: 3n - 1
    result = plan((problem.domain_path, problem.problem_path), "fast-downward-opt", timeout=60)
    assert result.status is PlanStatus.SOLVED, result.message
    assert result.length == optimum, form


def test_the_benchmark_prints_the_table_and_its_summary():
    lines: list[str] = []
    rows = run(only=["zenotravel"], optimal=None, say=lines.append)
    assert lines[0] == HEADER and len(rows) == 3 and all(r.validated for r in rows)
    assert [ln.split()[:3] for ln in lines[1:4]] == [["zenotravel", f"p0{i}", "yes"] for i in (1, 2, 3)]
    assert all("valid         valid" in ln for ln in lines[1:4])
    assert lines[4].startswith("fast-downward: 3/3 problems of 1 domains solved within 60 s, 3/3 plans accepted again")


def test_a_problem_the_reader_refuses_is_a_row_of_the_table(tmp_path):
    folder = tmp_path / "zeno-fuel"
    folder.mkdir()
    (folder / "domain.pddl").write_text(
        "(define (domain zeno)\n (:requirements :typing)\n (:types person aircraft city - object)\n"
        " (:functions (fuel ?a - aircraft)))\n")
    (folder / "p01.pddl").write_text("(define (problem z) (:domain zeno) (:objects c - city) (:init) (:goal (and)))\n")
    lines: list[str] = []
    rows = run(tmp_path, optimal=None, say=lines.append)
    assert rows[0].refused and not rows[0].validated
    assert lines[1] == (f"zeno-fuel    p01      refused: {folder / 'domain.pddl'}:4: numeric fluents (':functions') are "
                        "not supported (only STRIPS, typed or untyped, with constants, 'either' types, equality and "
                        "negative preconditions)")


def test_the_readme_says_where_every_domain_comes_from():
    readme = (DEFAULT_FOLDER / "README.md").read_text()
    for domain in sorted({p.domain for p in PROBLEMS}):
        assert f"`{domain}/`" in readme, domain
    assert "licen" in readme.lower()
    assert Path(DEFAULT_FOLDER).name == "ipc"

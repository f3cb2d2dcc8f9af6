"""The PDDL of learned tasks, read by every tool: unified-planning, Fast Downward, the AI-Planning
``pddl`` library and, where it is installed, VAL; the files round-trip, and the slot problem.

Each of three tasks is demonstrated in the simulator, learned, and written for the world of its
demonstration's first image, as ``vsl pddl`` writes it.
"""

from __future__ import annotations

import dataclasses
import re
import shutil
import subprocess

import pytest
from test_pddl import _translator_command

from sim.experiments.episode import EpisodeConfig, demonstrate
from sim.taskfile import load_task
from symbolic import core, pddl
from symbolic.api import pddl_for_image
from symbolic.learn import build_model
from symbolic.model import Problem
from symbolic.planning import PlanStatus, plan

TASKS = ("tower-of-hanoi", "roof-placement", "alphabet-ordering")


@pytest.fixture(scope="module")
def learned(tmp_path_factory, hanoi_demo):
    """For each task: its symbolic model and the two files written for its demonstration's first
    image, as ``vsl pddl DEMO --world DEMO/op01_pre.png --world-depth ...`` writes them."""
    import vsl
    from vsl.camera.lens import read_world
    from vsl.learning.demonstration import save_demonstration

    out = {}
    for name in TASKS:
        if name == "tower-of-hanoi":
            folder = hanoi_demo  # the session's recorded demonstration
        else:
            folder = save_demonstration(tmp_path_factory.mktemp(f"{name}-demo"),
                                        demonstrate(load_task(name), EpisodeConfig(seed=0)))
        model = build_model(vsl.learn_folder(folder), name=name)
        rgb, depth = read_world(folder, folder / "op01_pre.png", folder / "op01_pre_depth.png")
        out[name] = (model, pddl_for_image(model, rgb, depth).write(tmp_path_factory.mktemp(name)))
    return out


@pytest.mark.parametrize("task", TASKS)
def test_the_files_are_plain_pddl_named_after_the_task(learned, task):
    _, (domain_path, problem_path) = learned[task]
    domain_text, problem_text = domain_path.read_text(), problem_path.read_text()
    assert domain_text.startswith(f"(define (domain {task})")
    assert problem_text.startswith(f"(define (problem {task}-reproduction)\n  (:domain {task})")
    for text in (domain_text, problem_text):
        assert ";" not in text and "{" not in text and "placeholder" not in text
    domain, problem = pddl.read_model(domain_path, problem_path)
    used = {t for _, t in problem.objects} | {t for p in domain.predicates for _, t in p.params} | {
        t for s in domain.schemas for _, t in s.params}
    parents = dict(domain.types)
    needed = set()
    for t in used:  # a type is needed where something has it, or a type below it
        while t is not None and t != "object":
            needed.add(t)
            t = parents.get(t)
    assert {t for t, _ in domain.types} == needed, "a declared type that nothing has"
    assert "unseen" not in domain_text  # nothing unseen in these worlds


@pytest.mark.parametrize("task", TASKS)
def test_unified_planning_reads_the_files_as_the_project_does(learned, task):
    _, paths = learned[task]
    assert pddl.read_model_up(*paths) == pddl.read_model(*paths)


@pytest.mark.parametrize("task", TASKS)
def test_fast_downward_translates_and_solves_them(learned, task, tmp_path):
    _, paths = learned[task]
    sas = tmp_path / "output.sas"
    cmd = _translator_command(*paths, sas)
    if cmd is None:
        pytest.skip("Fast Downward's translator is not installed")
    run = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    assert sas.read_text().startswith("begin_version")
    result = plan(paths, "fast-downward-opt", 60)
    assert result.status is PlanStatus.SOLVED and result.length > 0, result.message


@pytest.mark.parametrize("task", TASKS)
def test_the_ai_planning_pddl_library_reads_them(learned, task):
    pddl_library = pytest.importorskip("pddl")
    _, (domain_path, problem_path) = learned[task]
    domain, problem = pddl.read_model(domain_path, problem_path)
    theirs = pddl_library.parse_domain(domain_path)
    assert theirs.name == domain.name
    assert sorted(a.name for a in theirs.actions) == sorted(s.name for s in domain.schemas)
    assert sorted(p.name for p in theirs.predicates) == sorted(p.name for p in domain.predicates)
    read = pddl_library.parse_problem(problem_path)
    assert read.name == problem.name and read.domain_name == domain.name
    assert len(read.init) == len(problem.init) and len(read.objects) == len(problem.objects)


def _val() -> str | None:
    return shutil.which("Validate") or shutil.which("validate")


@pytest.mark.parametrize("task", TASKS)
def test_val_reads_them_and_accepts_the_plan(learned, task, tmp_path):
    val = _val()
    if val is None:
        pytest.skip("VAL (its Validate program) is not installed")
    _, paths = learned[task]
    result = plan(paths, "fast-downward", 60)
    plan_file = tmp_path / "plan.txt"
    plan_file.write_text("".join(f"{label}\n" for label in result.labels))
    run = subprocess.run([val, *map(str, paths), str(plan_file)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0 and "Plan valid" in run.stdout, run.stdout[-2000:]


@pytest.mark.parametrize("task", TASKS)
def test_the_files_round_trip(learned, task, tmp_path):
    """Written, read, written again: the same records and the same text."""
    _, (domain_path, problem_path) = learned[task]
    domain, problem = pddl.read_model(domain_path, problem_path)
    again = pddl.write_pddl(tmp_path, domain, problem)
    assert pddl.read_model(*again) == (domain, problem)
    assert again[0].read_text() == domain_path.read_text() and again[1].read_text() == problem_path.read_text()


# -- the slot problem ------------------------------------------------------------------


def _without_taking_the_place(domain):
    """The domain as put-atN was learned before: it fills a place without taking it."""
    schemas = tuple(dataclasses.replace(s, delete=frozenset(a for a in s.delete if not a[0].startswith("free-")))
                    for s in domain.schemas)
    return dataclasses.replace(domain, schemas=schemas)


def test_put_at_takes_the_place_it_fills(learned):
    model, _ = learned["roof-placement"]
    for schema in model.domain.schemas:
        if schema.name.startswith("put-at"):
            relation = schema.name[len("put-"):]
            assert (f"free-{relation}", "?to") in schema.pre and (f"free-{relation}", "?to") in schema.delete
            assert (relation, "?o", "?to") in schema.add


def test_two_roofs_cannot_be_put_above_one_body(learned):
    """A person asks for two roofs in the one place above a body: with the old effects a planner
    puts both there; with the place taken by the first, no plan exists."""
    model, paths = learned["roof-placement"]
    domain, seen = pddl.read_model(*paths)
    above = max(model.kinds, key=lambda k: k.offset[1]).name  # the place above a body
    roofs = sorted(o for o, t in seen.objects if t == model.instance(next(a[1] for a in model.goal)).type)
    body = next(a[2] for a in model.goal if a[0] == above)
    both = Problem("two-roofs-one-place", domain.name, seen.objects, seen.init,
                   frozenset({(above, roofs[0], body), (above, roofs[1], body)}))
    old = plan((_without_taking_the_place(domain), both), "fast-downward-opt", 60)
    assert old.status is PlanStatus.SOLVED and old.length == 2, old.message  # one place filled twice
    assert {args[-1] for _, args in old.actions} == {body} and all(n == f"put-{above}" for n, _ in old.actions)
    new = plan((domain, both), "fast-downward-opt", 60)
    assert new.status is PlanStatus.UNSOLVABLE, new.message
    assert new.message.startswith("unsolvable: every goal fact is reachable on its own")
    # the demonstrated goal, one roof a place, is still planned
    assert plan((domain, dataclasses.replace(both, goal=model.goal)), "fast-downward-opt", 60).solved


def test_a_thing_at_a_place_takes_it_and_one_nearly_there_leaves_it_free():
    import numpy as np

    from symbolic.things import PlacementKind, Thing, relations

    def square(name, kind, x, y, side=0.04):
        h = side / 2
        poly = np.array([[x - h, y - h], [x + h, y - h], [x + h, y + h], [x - h, y + h]])
        return Thing(name, "box", kind, np.array([x, y]), 0.0, (side, side), 0.03, 0.03, poly)

    right = PlacementKind("at1", (0.1, 0.0, 0.0), (0.04, 0.04))
    mark = square("mark", "landmark", 0.0, 0.0, 0.06)
    at = relations({"mark": mark, "a": square("a", "object", 0.1, 0.0)}, (right,))
    assert ("at1", "a", "mark") in at and ("free-at1", "mark") not in at
    near = relations({"mark": mark, "a": square("a", "object", 0.1 + 0.03, 0.0)}, (right,))  # xy_tol is 0.02
    assert ("at1", "a", "mark") not in near and ("free-at1", "mark") in near  # the same action puts it right
    away = relations({"mark": mark, "a": square("a", "object", 0.3, 0.0)}, (right,))
    assert ("free-at1", "mark") in away


# -- what other people's domains hold ----------------------------------------------------

EITHER_DOMAIN = """(define (domain zeno)
  (:requirements :strips :typing)
  (:types person aircraft - mobile city - object truck - object)
  (:predicates (at ?x - (either person aircraft) ?c - city) (in ?p - person ?a - aircraft)
               (parked ?x - (either aircraft truck) ?c - city))
  (:action fly :parameters (?a - aircraft ?from ?to - city)
    :precondition (and (at ?a ?from) (parked ?a ?from)) :effect (and (at ?a ?to) (not (at ?a ?from))))
  (:action board :parameters (?p - person ?a - aircraft ?c - city)
    :precondition (and (at ?p ?c) (at ?a ?c)) :effect (and (in ?p ?a) (not (at ?p ?c))))
  (:action drop :parameters (?p - person ?a - aircraft ?c - city)
    :precondition (and (in ?p ?a) (at ?a ?c)) :effect (and (at ?p ?c) (not (in ?p ?a))))
  (:action tow :parameters (?x - (either aircraft truck) ?c - city)
    :precondition (and (parked ?x ?c)) :effect (and (not (parked ?x ?c)))))
"""
EITHER_PROBLEM = """(define (problem fly-one) (:domain zeno)
  (:objects ann - person plane - aircraft lorry - truck here there - city)
  (:init (at ann here) (at plane here) (parked plane here) (parked lorry here))
  (:goal (and (at ann there))))
"""


def test_either_types_compile_away_and_plan(tmp_path):
    domain_path, problem_path = tmp_path / "d.pddl", tmp_path / "p.pddl"
    domain_path.write_text(EITHER_DOMAIN)
    problem_path.write_text(EITHER_PROBLEM)
    domain, problem = pddl.read_model(domain_path, problem_path)
    parents = dict(domain.types)
    # person and aircraft share a parent: their union is a type between it and them
    assert parents["either-aircraft-person"] == "mobile"
    assert parents["person"] == parents["aircraft"] == "either-aircraft-person"
    # aircraft and truck do not: a static predicate true of each of them, on their common type
    assert domain.predicate("either-aircraft-truck").params == (("?x", "object"),)
    assert ("either-aircraft-truck", "?x") in domain.schema("tow").pre
    assert {("either-aircraft-truck", "plane"), ("either-aircraft-truck", "lorry")} <= problem.init
    assert ("either-aircraft-truck", "ann") not in problem.init
    for planner in ("fast-downward", "pyperplan", "bfs"):
        result = plan((domain_path, problem_path), planner, 60)
        assert result.status is PlanStatus.SOLVED and result.length == 3, result.message
    written = pddl.write_pddl(tmp_path / "plain", domain, problem)
    assert "either " not in written[0].read_text()
    assert pddl.read_model_up(*written) == (domain, problem)  # unified-planning reads what is written


NO_OP = """(define (domain lamp)
  (:requirements :strips :typing)
  (:types lamp)
  (:predicates (on ?l - lamp) (off ?l - lamp))
  (:action look :parameters (?l - lamp) :precondition (and (on ?l)) :effect (and))
  (:action admire :parameters (?l - lamp) :precondition (and (on ?l)) :effect (and (on ?l)))
  (:action switch :parameters (?l - lamp) :precondition (and (off ?l)) :effect (and (on ?l) (not (off ?l)))))
"""


@pytest.mark.parametrize("planner", ["fast-downward", "fast-downward-opt", "pyperplan", "bfs"])
def test_an_action_that_changes_nothing_is_left_out_and_the_rest_plans(tmp_path, planner):
    (tmp_path / "d.pddl").write_text(NO_OP)
    (tmp_path / "p.pddl").write_text("(define (problem p) (:domain lamp) (:objects a - lamp) (:init (off a))"
                                     " (:goal (and (on a))))\n")
    result = plan((tmp_path / "d.pddl", tmp_path / "p.pddl"), planner, 60)
    assert result.status is PlanStatus.SOLVED and result.labels == ("(switch a)",), result.message


def _wide(tmp_path, arity=20, objects=3, changing=False):
    """A predicate of ``arity`` places and an action of as many parameters over ``objects`` objects;
    ``changing``: another action makes the predicate true of any tuple (it is no longer static)."""
    vs = " ".join(f"?a{i}" for i in range(arity))
    make = f" (:action make :parameters ({vs} - thing) :precondition (and) :effect (and (p {vs})))\n" if changing else ""
    (tmp_path / "d.pddl").write_text(
        f"(define (domain wide) (:requirements :strips :typing) (:types thing)\n"
        f" (:predicates (p {vs} - thing) (done))\n{make}"
        f" (:action go :parameters ({vs} - thing) :precondition (and (p {vs})) :effect (and (done))))\n")
    names = [f"o{i}" for i in range(objects)]
    fact = " ".join(names[i * objects // arity] for i in range(arity))
    (tmp_path / "p.pddl").write_text(f"(define (problem p) (:domain wide) (:objects {' '.join(names)} - thing)"
                                     f" (:init (p {fact})) (:goal (and (done))))\n")
    return tmp_path / "d.pddl", tmp_path / "p.pddl"


@pytest.mark.parametrize("planner", ["fast-downward", "pyperplan", "bfs"])
def test_a_twenty_place_predicate_plans(tmp_path, planner):
    files = _wide(tmp_path)
    result = plan(files, planner, 30)
    assert result.status is PlanStatus.SOLVED and result.length == 1, result.message
    assert core.check_plan(*pddl.read_model(*files), result.actions).valid


@pytest.mark.parametrize("planner", ["fast-downward", "bfs"])
def test_a_twenty_place_predicate_that_any_tuple_can_reach_stops_at_the_timeout(tmp_path, planner):
    """'make' applies to every one of the 3^20 tuples: grounding it takes longer than any timeout."""
    files = _wide(tmp_path, changing=True)
    slow = plan(files, planner, 2.0)
    assert slow.status is PlanStatus.TIMEOUT and slow.seconds < 4, slow.message
    assert re.fullmatch(rf"{planner} found no plan within 2 s", slow.message), slow.message


def test_vsl_plan_starts_no_unified_planning(tmp_path):
    """What made ``vsl plan`` take seconds: unified-planning's environment and scipy; and what the
    command line loaded for other verbs (OpenCV and numpy, the simulator). None of them is imported
    to plan and check a plan (unless --unified-planning asks for its validator)."""
    import sys

    files = _wide(tmp_path, arity=2, objects=2)
    code = ("import sys; from vsl.cli.main import main; status = main(sys.argv[1:]); "
            "loaded = [m for m in ('unified_planning', 'scipy', 'ConfigSpace', 'cv2', 'numpy', 'sim') "
            "if m in sys.modules]; "
            "print('loaded:', loaded, file=sys.stderr); sys.exit(status)")
    run = subprocess.run([sys.executable, "-c", code, "plan", *map(str, files)], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.splitlines() == ["(go o0 o1)"]
    assert "loaded: []" in run.stderr
    assert "check_plan" not in run.stderr


def test_put_at_off_a_stack_stands_the_object_on_the_table():
    """Demonstrated taken off another object into a place next to a landmark: it no longer stands on
    what it stood on, stands on the table (a constant of the domain), and takes the place."""
    from symbolic.learn import _domain, _schema
    from symbolic.things import PlacementKind

    pre = frozenset({("on", "cup", "box"), ("on", "box", "table"), ("clear", "cup"), ("free-at1", "tray"),
                     ("smaller", "cup", "box")})
    post = frozenset({("on", "cup", "table"), ("on", "box", "table"), ("clear", "cup"), ("clear", "box"),
                      ("at1", "cup", "tray"), ("smaller", "cup", "box")})
    types = {"cup": "cups", "box": "boxes", "tray": "trays", "table": "surface"}
    schema = _schema("at1", [("cup", "box", "tray", pre, post)], types, {})
    assert ("on", "?o", "?from") in schema.delete and ("free-at1", "?to") in schema.delete
    assert {("on", "?o", "table"), ("clear", "?from"), ("at1", "?o", "?to")} <= schema.add
    class _Inst:  # what the domain reads of an instance
        def __init__(self, type_, kind):
            self.type, self.kind = type_, kind

    domain = _domain({"cup": _Inst("cups", "object"), "box": _Inst("boxes", "object"),
                      "tray": _Inst("trays", "landmark")}, [PlacementKind("at1", (0.1, 0, 0), (0.04, 0.04))],
                     [schema], "cups-on-trays")
    assert domain.constants == (("table", "surface"),)
    objects = (("table", "surface"), ("cup", "cups"), ("box", "boxes"), ("tray", "trays"))
    problem = Problem("p", domain.name, objects, pre, frozenset({("at1", "cup", "tray"), ("clear", "box")}))
    result = plan((domain, problem), "fast-downward", 60)
    assert result.status is PlanStatus.SOLVED and result.labels == ("(put-at1 cup box tray)",), result.message
    assert core.check_plan(domain, problem, result.actions).final_state >= {("on", "cup", "table"), ("clear", "box")}


def test_each_verb_is_registered_by_the_family_the_command_line_names():
    """``vsl VERB`` registers only VERB's family: the map must say which family registers each verb."""
    import importlib

    from vsl.cli import checks as check
    from vsl.cli.main import FAMILIES, FAMILY_OF, build_parser

    for family in FAMILIES:
        sub = check.Parser(prog="vsl").add_subparsers()
        importlib.import_module(f"vsl.cli.{family}").register(sub)
        assert {v for v, f in FAMILY_OF.items() if f == family} == set(sub.choices), family
    everything = build_parser()._subparsers._group_actions[0].choices  # no command line: every verb
    assert set(everything) == set(FAMILY_OF)
    one = build_parser(["-q", "plan", "d.pddl", "p.pddl"])._subparsers._group_actions[0].choices
    assert set(one) == {"pddl", "plan"}


def test_steps_a_plan_leaves_free_follow_the_order_asked_for_and_forced_ones_stay(tmp_path):
    from test_symbolic_core import OPTIMAL3, hanoi

    domain, problem = hanoi()
    steps = [(n, tuple(a)) for n, a in OPTIMAL3]
    backwards = {s: len(steps) - i for i, s in enumerate(steps)}
    assert core.in_order_of(domain, problem, steps, backwards) == steps  # every Hanoi move needs the one before
    (tmp_path / "d.pddl").write_text(NO_OP)
    (tmp_path / "p.pddl").write_text("(define (problem p) (:domain lamp) (:objects a b c - lamp)"
                                     " (:init (off a) (off b) (off c)) (:goal (and (on a) (on b))))\n")
    lamps, both = pddl.read_model(tmp_path / "d.pddl", tmp_path / "p.pddl")
    planned = [("switch", ("a",)), ("switch", ("b",))]
    assert core.in_order_of(lamps, both, planned, {("switch", ("b",)): 0}) == planned[::-1]  # either order plans
    assert core.in_order_of(lamps, both, planned, {}) == planned  # no rank: the plan's order


def test_the_reader_takes_types_in_any_order_and_refuses_cycles_and_depth_in_one_line(tmp_path):
    """A parent named before it is declared keeps its own parent (as unified-planning reads it); a chain
    of 3000 types is read without recursion; a cycle and forms nested too deep are one line each."""
    from symbolic.model import PddlError

    def files(types: str, body: str = "(:predicates (p ?x - t0))", objects: str = "o - t0"):
        (tmp_path / "d.pddl").write_text(f"(define (domain d) (:requirements :typing) (:types {types}) {body})\n")
        (tmp_path / "p.pddl").write_text(f"(define (problem q) (:domain d) (:objects {objects}) (:init) (:goal (and)))\n")
        return tmp_path / "d.pddl", tmp_path / "p.pddl"

    forward = files("t0 - t1 t2 - object t1 - t2")
    assert pddl.read_model(*forward)[0].types == (("t2", None), ("t1", "t2"), ("t0", "t1"))
    assert pddl.read_model(*forward) == pddl.read_model_up(*forward)
    chain = files(" ".join(f"t{i} - t{i + 1}" for i in range(3000)))
    domain, _ = pddl.read_model(*chain)
    assert len(domain.types) == 3001 and domain.is_subtype("t0", "t3000")
    with pytest.raises(PddlError, match=r"d\.pddl:1: type t\d is its own ancestor"):
        pddl.read_model(*files("t0 - t1 t1 - t0"))
    with pytest.raises(PddlError, match=r"d\.pddl:1: type t0 is declared with two parents, t1 and t2"):
        pddl.read_model(*files("t0 - t1 t0 - t2"))
    deep = files("t0", "(:predicates (p)) (:action a :parameters () :precondition " + "(and " * 500 + "(p)"
                 + ")" * 500 + " :effect (p))")
    with pytest.raises(PddlError, match=r"d\.pddl:1: forms nested deeper than 100 levels"):
        pddl.read_model(*deep)

"""The symbolic model learned from a demonstration's images: objects, types, schemas, goal, PDDL."""

import numpy as np
import pytest

from sim.experiments.episode import EpisodeConfig, demonstrate
from sim.taskfile import load_task
from symbolic import core
from symbolic.learn import build_model
from symbolic.model import Problem
from symbolic.pddl import read_model, write_pddl
from symbolic.planning import PlanStatus, plan
from vsl.learning.task import learn


@pytest.fixture(scope="module")
def hanoi_model():
    demo = demonstrate(load_task("tower-of-hanoi"), EpisodeConfig(seed=0))
    return build_model(learn(demo))


@pytest.fixture(scope="module")
def roof_model():
    demo = demonstrate(load_task("roof-placement"), EpisodeConfig(seed=0))
    return build_model(learn(demo))


def _problem(model, k):
    """The problem of reproducing from the state before demonstrated operation ``k``."""
    objects = (("table", "surface"),) + tuple((i.name, i.type) for i in model.instances)
    return Problem("p", model.domain.name, objects, model.demo_states[k], model.goal)


def test_hanoi_objects_landmarks_and_one_lifted_schema(hanoi_model):
    m = hanoi_model
    objects = [i for i in m.instances if i.kind == "object"]
    landmarks = [i for i in m.instances if i.kind == "landmark"]
    assert len(objects) == 3 and len(landmarks) == 3
    assert len({i.type for i in m.instances}) == 6  # every disk and base looks different
    assert sorted(len(i.operations) for i in objects) == [1, 2, 4]  # the small disk moves four times
    assert [s.name for s in m.domain.schemas] == ["put-on"]
    schema = m.domain.schemas[0]
    assert [t for _, t in schema.params] == ["movable", "thing", "thing"]  # typed, not per operation
    # what held in every demonstrated move, and the size order that makes it the tower of Hanoi
    assert {("clear", "?o"), ("clear", "?to"), ("on", "?o", "?from"), ("smaller", "?o", "?to")} <= schema.pre
    assert schema.add == {("on", "?o", "?to"), ("clear", "?from")}
    assert schema.delete == {("on", "?o", "?from"), ("clear", "?to")}


def test_hanoi_goal_is_a_size_ordered_tower_on_the_second_base(hanoi_model):
    m = hanoi_model
    big, mid, small = sorted((i for i in m.instances if i.kind == "object"), key=lambda i: -i.size[0])
    on = {a[1]: a[2] for a in m.goal if a[0] == "on"}
    assert on[small.name] == mid.name and on[mid.name] == big.name
    assert m.instance(on[big.name]).kind == "landmark"
    assert len(m.goal) == 3


def test_each_demonstrated_stack_keeps_its_own_offset(hanoi_model):
    # each thing's yaw is in its own frame: how one type sits on another is what the demonstration showed of that pair
    m = hanoi_model
    big, mid, small = sorted((i for i in m.instances if i.kind == "object"), key=lambda i: -i.size[0])
    pairs = {(o, sup): off for o, sup, off in m.stack_offsets}
    assert set(pairs) == {(mid.type, big.type), (small.type, mid.type)}
    assert m.offset_on(small.name, mid.name) == pairs[(small.type, mid.type)]
    assert m.offset_on(mid.name, big.name) == pairs[(mid.type, big.type)]
    assert m.offset_on(small.name, big.name) == m.on_offset  # a pair never stacked: the one offset of all stacks


def test_demonstrated_operations_form_a_valid_plan(hanoi_model):
    m = hanoi_model
    check = core.check_plan(m.domain, _problem(m, 0), list(m.demo_plan))
    assert check.valid, check.reason


def test_planner_finds_the_optimal_remaining_plan_from_each_demonstrated_state(hanoi_model, tmp_path):
    m = hanoi_model
    for k in (0, 3, 7):
        paths = write_pddl(tmp_path / str(k), m.domain, _problem(m, k))
        result = plan(paths, "fast-downward-opt", 20)
        assert result.status is PlanStatus.SOLVED
        assert result.length == 7 - k


def test_learned_pddl_round_trips_through_the_files(hanoi_model, tmp_path):
    m = hanoi_model
    problem = _problem(m, 0)
    paths = write_pddl(tmp_path, m.domain, problem)
    domain, read = read_model(*paths)
    assert domain == m.domain
    assert read.init == problem.init and read.goal == problem.goal
    assert set(read.objects) == set(problem.objects)


def test_roofs_and_bodies_share_types_and_the_third_roof_goes_below(roof_model):
    m = roof_model
    types = {}
    for i in m.instances:
        types.setdefault(i.type, []).append(i.name)
    assert sorted(len(v) for v in types.values()) == [3, 3]  # three look-alike bodies, three look-alike roofs
    assert len(m.kinds) == 2  # above a body, and below one
    above, below = sorted(m.kinds, key=lambda k: -k.offset[1])
    assert above.offset[1] > 0.05 and below.offset[1] < -0.05
    assert abs(below.offset[2]) < 0.2  # the same way round as its body
    assert sorted(a[0] for a in m.goal) == [above.name, above.name, below.name]


def test_scene_graph_orders_references_before_what_rests_on_them(hanoi_model):
    from symbolic.perceive import perceive
    from symbolic.scene_graph import draw_scene_graph, placement_order, scene_graph

    first = hanoi_model.instances[0].observation.view  # any demonstration view
    demo_start = next(i for i in hanoi_model.instances if i.kind == "object").observation.view
    seen = perceive(demo_start, hanoi_model)
    g = scene_graph(seen.things, seen.atoms)
    stack = sorted((i for i in hanoi_model.instances if i.kind == "object"), key=lambda i: -i.size[0])
    order = placement_order(g)
    edges = {(u, v) for u, v, d in g.edges(data=True) if d["relation"] == "on"}
    # whatever the demonstration view, each disk rests on something, and comes after it in the order
    for u, v in edges:
        assert order.index(v) < order.index(u)
    assert all(any(u == s.name for u, _ in edges) for s in stack)
    picture = draw_scene_graph(g, first, "scene")
    assert picture.ndim == 3 and picture.shape[1] > first.rgb.shape[1]


def test_a_placement_that_changes_no_seen_relation_is_a_clear_error():
    import pytest

    from symbolic.learn import _schema
    from symbolic.model import ModelError

    same = frozenset({("on", "cup", "table"), ("clear", "cup")})
    with pytest.raises(ModelError, match="'at1' of cup changes no relation the robot can see"):
        _schema("at1", [("cup", "table", "tray", same, same)], {"cup": "cups", "table": "surface", "tray": "trays"}, {})

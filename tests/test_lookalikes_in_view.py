"""Look-alikes in view: every member of a type is found, landmarks among them, with depth and
without, in the symbolic perception of a world image and in direct replay's search for the
next object to pick.

The scene is rendered in the simulator: two pads that look alike, two small striped cubes
that look alike (a small, finely striped top keeps few SIFT features: one twin may keep six,
its twin three to five) and one other box. The demonstration puts each cube on a pad and
the box beside the first; the world image is a new start with everything in view.
"""

from pathlib import Path

import numpy as np
import pytest

from sim.taskfile import parse_task
from sim.tutor import record_demonstration
from sim.world import SimWorld
from symbolic.learn import build_model
from symbolic.perceive import perceive
from vsl.learning.task import learn
from vsl.perception.homography import apply
from vsl.perception.matching import find_all, find_best_match
from vsl.perception.view import TopView
from vsl.records import Snapshot
from vsl.settings import Settings

TASK = """name = "look-alikes"
description = "two cubes that look alike onto two pads that look alike, a box beside the first"
capabilities = ["relative-positioning"]
interchangeable = [["pad1", "pad2"], ["cube1", "cube2"]]

[[landmarks]]
name = "pad1"
shape = { box = [0.11, 0.09, 0.004] }
look = { pattern = "checker", color = "#b8c8a0", seed = 61 }
pose = [-0.2, 0.1, 8]

[[landmarks]]
name = "pad2"
shape = { box = [0.11, 0.09, 0.004] }
look = { pattern = "checker", color = "#b8c8a0", seed = 61 }
pose = [-0.15, -0.08, -12]

[[objects]]
name = "cube1"
shape = { box = [0.026, 0.026, 0.022] }
look = { pattern = "stripes", color = "#3f8fd0", seed = 62 }
symmetry_deg = 90

[[objects]]
name = "cube2"
shape = { box = [0.026, 0.026, 0.022] }
look = { pattern = "stripes", color = "#3f8fd0", seed = 62 }
symmetry_deg = 90

[[objects]]
name = "box"
shape = { box = [0.06, 0.04, 0.02] }
look = { pattern = "blobs", color = "#d08040", seed = 63 }
symmetry_deg = 180

[demonstration]
start = [ { object = "cube1", at = [0.1, 0.12, 20] }, { object = "cube2", at = [0.2, -0.05, -30] },
          { object = "box", at = [0.12, -0.1, 10] } ]
operations = [ { object = "cube1", on = "pad1" }, { object = "cube2", on = "pad2" },
               { object = "box", near = "pad1", offset = [0, -0.085, 0] } ]

[reproduction]
start = [ { object = "pad1", at = [-0.12, 0.12, 30] }, { object = "pad2", at = [-0.22, -0.06, -20] },
          { object = "cube1", at = [0.06, 0.1, -35] }, { object = "cube2", at = [0.2, 0.02, 50] },
          { object = "box", at = [0.12, -0.1, 60] } ]

[[success]]
relation = "on"
object = "cube1"
support = "pad1"

[[success]]
relation = "on"
object = "cube2"
support = "pad2"

[[success]]
relation = "near"
object = "box"
ref = "pad1"
offset = [0, -0.085, 0]
"""


#: A generated task (``vsl tasks --generate``, family mixed, seed 1, task 55): two small L-shapes
#: printed with one checker that look alike; in the new start SIFT finds one of them (seven
#: agreeing features), the other only window search; and two trapezoids that look alike.
GENERATED = (Path(__file__).parent / "data" / "mixed-1-055.toml").read_text()


def _scene(text: str):
    """The task's demonstration (seed 0) and its reproduction start's image, with where each body
    truly is there and what it looks like."""
    task = parse_task(text, "look-alikes")
    with SimWorld.create(task, with_robot=False) as world:
        world.lay_out_demonstration(np.random.default_rng([0, 1]))
        demo = record_demonstration(world.scene, task)
        world.scene.lay_out(task.repro_start, np.random.default_rng([0, 2]))
        image = world.scene.observe()
        truth = {n: np.array([world.scene.pose(n).x, world.scene.pose(n).y]) for n in [*(b.name for b in task.landmarks), *(o.name for o in task.objects)]}
    looks = {b.name: (b.look, tuple(np.round(b.shape.polygon, 4).ravel())) for b in [*task.landmarks, *task.objects]}
    return demo, image, truth, looks


@pytest.fixture(scope="module")
def scenes():
    return {"made": _scene(TASK), "generated": _scene(GENERATED)}


@pytest.fixture(scope="module")
def scene(scenes):
    return scenes["made"]


def _without_depth(demo):
    from dataclasses import replace

    ops = tuple(replace(op, pre=Snapshot(op.pre.rgb, None, op.pre.intrinsics),
                        post=Snapshot(op.post.rgb, None, op.post.intrinsics)) for op in demo.operations)
    return replace(demo, operations=ops)


def perceived(demo, image, depth: bool):
    """The symbolic model learned from ``demo`` and what it perceives in ``image``, both with
    depth or both without."""
    learned = learn(demo if depth else _without_depth(demo))
    model = build_model(learned, Settings())
    view = TopView.from_snapshot(Snapshot(image.rgb, image.depth if depth else None, image.intrinsics),
                                 learned.calibration, model.canvas)
    return model, perceive(view, model)


@pytest.mark.parametrize("which", ["made", "generated"])
@pytest.mark.parametrize("depth", [True, False], ids=["depth", "colour-only"])
def test_every_member_of_a_type_is_found_landmarks_included(scenes, which, depth):
    demo, image, truth, looks = scenes[which]
    model, seen = perceived(demo, image, depth)
    assert not seen.missing, seen.missing
    assert not seen.inferred, seen.inferred  # seen, not guessed
    body_of = {}
    for inst in model.instances:
        centre = seen.things[inst.name].centre
        body = min(truth, key=lambda n: np.linalg.norm(truth[n] - centre))
        assert np.linalg.norm(truth[body] - centre) < 0.012, (inst.name, centre, body, truth[body])
        body_of[inst.name] = body
    assert len(set(body_of.values())) == len(body_of), body_of  # one member a body
    types = {}
    for inst in model.instances:
        types.setdefault(inst.type, []).append(body_of[inst.name])
    for bodies in types.values():  # the members of a type are bodies that look alike
        assert len({looks[b] for b in bodies}) == 1, bodies
    lookalike_kinds = {model.instance(ns[0]).kind for ns in
                       ([i.name for i in model.instances if i.type == t] for t in types) if len(ns) > 1}
    if which == "made":
        assert "landmark" in lookalike_kinds  # the two pads are one type, and both are found
    else:
        assert "object" in lookalike_kinds


@pytest.mark.parametrize("depth", [True, False], ids=["depth", "colour-only"])
def test_direct_replay_finds_the_twin_of_the_cube_it_put(scene, depth):
    """Direct replay: once one cube is put in place, the next search for a cube finds the other."""
    demo, image, truth, _ = scene
    demo = demo if depth else _without_depth(demo)
    learned = learn(demo)
    view = TopView.from_snapshot(Snapshot(image.rgb, image.depth if depth else None, image.intrinsics),
                                 learned.calibration, learned.canvas)
    obs = learned.operations[0].pre_observation
    cubes = [truth["cube1"], truth["cube2"]]
    for put, other in ((cubes[0], cubes[1]), (cubes[1], cubes[0])):
        m = find_best_match(view, obs, Settings().match, avoid=(put,))
        assert np.linalg.norm(m.point - other) < 0.012
    found = [apply(c.transform, obs.anchor) for c in find_all(view, obs, Settings().match, few=True, want=2)]
    for cube in cubes:
        assert min(np.linalg.norm(f - cube) for f in found) < 0.012


def test_a_lookalike_just_put_is_named_after_where_it_was_put():
    """Twins A (on a pad) and B (at its start): the robot puts B in a slot 8 cm from the pad, and
    then sees A 9 cm off where it lay (under another thing, seen a little off without depth). B is
    named after where it was put, A after where it lay: before, B took A's name, the nearer."""
    from symbolic.perceive import name_lookalikes
    from symbolic.things import Thing

    def thing(name, x, y):
        poly = np.array([[x - 0.02, y - 0.01], [x + 0.02, y - 0.01], [x + 0.02, y + 0.01], [x - 0.02, y + 0.01]])
        return Thing(name, "bars", "object", np.array([x, y]), 0.0, (0.04, 0.02), 0.02, 0.02, poly)

    before = {"bar1": thing("bar1", 0.0, 0.0), "bar2": thing("bar2", 0.3, 0.0)}
    moved = {"bar2": thing("bar2", 0.08, 0.0)}
    found = [thing("", 0.0, 0.09), thing("", 0.08, 0.001)]
    named = name_lookalikes(found, ["bar1", "bar2"], before, moved)
    assert np.allclose(named["bar2"].centre, [0.08, 0.001]) and np.allclose(named["bar1"].centre, [0.0, 0.09])
    assert named["bar1"].name == "bar1"
    # nothing moved: each after the nearest where it was seen
    named = name_lookalikes([thing("", 0.29, 0.0), thing("", 0.01, 0.0)], ["bar1", "bar2"], before, {})
    assert np.allclose(named["bar1"].centre, [0.01, 0.0])


def test_of_two_lookalikes_stacked_the_upper_is_the_one_put_on_the_other():
    from symbolic.perceive import name_lookalikes
    from symbolic.things import Thing

    def thing(name, x, top):
        poly = np.array([[x - 0.02, -0.01], [x + 0.02, -0.01], [x + 0.02, 0.01], [x - 0.02, 0.01]])
        return Thing(name, "blocks", "object", np.array([x, 0.0]), 0.0, (0.04, 0.02), top, 0.02, poly)

    before = {"block1": thing("block1", 0.0, 0.024), "block2": thing("block2", 0.3, 0.02)}
    moved = {"block2": thing("block2", 0.0, 0.044)}  # put on block1
    # the lower seen 2 mm off, the upper right where both were: by xy alone the upper is nearer block1
    for found in ([thing("", 0.002, 0.024), thing("", 0.0, 0.044)], [thing("", 0.0, 0.044), thing("", 0.002, 0.024)]):
        named = name_lookalikes(found, ["block1", "block2"], before, moved)
        assert named["block2"].top == 0.044 and named["block1"].top == 0.024

"""Small things of weak texture without depth: which changed region the object left.

A 25 mm cube printed with blobs keeps too few features at the canvas' resolution to say, by
features alone, which of an operation's two changed regions it was picked from. Its pixels
say it: they reappear, turned, where it was put; the table it left shows no pattern.
"""

from dataclasses import replace

import numpy as np
import pytest

from pathlib import Path

from sim.taskfile import load_task, parse_task
from sim.tutor import record_demonstration
from sim.world import SimWorld
from vsl.learning.task import learn
from vsl.records import Snapshot

TASK = """name = "small-cubes"
description = "a 25 mm cube onto a pad, another onto it"
capabilities = ["relative-positioning"]

[[landmarks]]
name = "pad1"
shape = { box = [0.1129, 0.0884, 0.004] }
look = { pattern = "checker", color = "#84b56b", seed = 145488275 }
pose = [-0.1846, -0.086, -0.6]

[[objects]]
name = "box1"
shape = { box = [0.0253, 0.0242, 0.0192] }
look = { pattern = "blobs", color = "#2ba8a3", seed = 981832827 }
symmetry_deg = 90

[[objects]]
name = "box2"
shape = { box = [0.0248, 0.0247, 0.0228] }
look = { pattern = "stripes", color = "#1cb899", seed = 260072089 }
symmetry_deg = 90

[demonstration]
start = [ { sample = ["box1", "box2"], region = [0.03, -0.15, 0.27, 0.21], yaw = [-45, 45], gap = 0.03 } ]
operations = [ { object = "box1", on = "pad1" }, { object = "box2", on = "box1" } ]

[reproduction]
start = [ { sample = ["box1", "box2"], region = [0.03, -0.15, 0.27, 0.21], yaw = [-80, 80], gap = 0.03 } ]

[[success]]
relation = "on"
object = "box1"
support = "pad1"

[[success]]
relation = "on"
object = "box2"
support = "box1"
"""


@pytest.mark.parametrize("seed", [0])
def test_without_depth_a_small_cube_is_picked_where_it_lay_and_placed_where_it_went(seed):
    task = parse_task(TASK, "small-cubes")
    truth = []
    with SimWorld.create(task, with_robot=False) as world:
        world.lay_out_demonstration(np.random.default_rng([seed, 1]))
        demo = record_demonstration(world.scene, task, truth=truth)
    colour = tuple(replace(op, pre=Snapshot(op.pre.rgb, None, op.pre.intrinsics),
                           post=Snapshot(op.post.rgb, None, op.post.intrinsics)) for op in demo.operations)
    learned = learn(replace(demo, operations=colour))
    for op, t in zip(learned.operations, truth):
        # without depth a top is seen a little off its true place (its height is a guess): within 2 cm
        assert np.linalg.norm(op.pick.centre - [t["pre"].x, t["pre"].y]) < 0.02, (op.index, op.pick.centre, t["pre"])
        assert np.linalg.norm(op.place.centre - [t["post"].x, t["post"].y]) < 0.02, (op.index, op.place.centre,
                                                                                      t["post"])


@pytest.mark.parametrize("depth", [True, False], ids=["depth", "colour-only"])
@pytest.mark.parametrize("name", ["mixed-1-007", "shapes-1-017"])
def test_every_object_turns_as_it_did_a_small_hexagon_too(name, depth):
    """Generated tasks. mixed-1-007: two trapezoids, a box, two hexagons. Of the 25 mm hexagon
    printed with a checker, two features agree between pick and place, and its outline's axis
    says nothing of how it turned: it was learned 49 degrees off (modulo its 60-degree
    symmetry, 11). Its pixels say it. shapes-1-017: two trapezoids and a 43 mm hexagon put
    beside a pad; its features agree, but the yaw of its smallest rectangle (not four-sided,
    so not its axis) was taken for the place's: 7 degrees off."""
    import math

    task = load_task(str(Path(__file__).parent / "data" / "generated" / f"{name}.toml"))
    truth = []
    with SimWorld.create(task, with_robot=False) as world:
        world.lay_out_demonstration(np.random.default_rng([0, 1]))
        demo = record_demonstration(world.scene, task, truth=truth)
    if not depth:
        demo = replace(demo, operations=tuple(replace(op, pre=Snapshot(op.pre.rgb, None, op.pre.intrinsics),
                                                      post=Snapshot(op.post.rgb, None, op.post.intrinsics))
                                              for op in demo.operations))
    for op, t in zip(learn(demo).operations, truth):
        period = math.degrees(t["symmetry"])
        turned = math.degrees(t["post"].yaw - t["pre"].yaw)
        off = (math.degrees(op.rotation) - turned + period / 2) % period - period / 2
        assert abs(off) < 3.0, (t["object"], math.degrees(op.rotation), turned)

"""Look-alikes found in their own frames: a type is looked for by one member's appearance, and a
twin found by it is seen in that member's frame; what was learned of the twin (where it goes,
turned how) is in its own. Two L-shapes whose footprints' smallest rectangles are squares get
frames a quarter turn apart from where each lay, and two labelled pads, whose rectangles say
their axis only to half a turn, frames half a turn apart: each found thing's yaw must be in the
frame of the member it is named, with depth and without.

The scene is rendered in the simulator; ground truth says how each body truly turned between
where its observation was taken and the world image.
"""

import math

import numpy as np
import pytest
from test_lookalikes_in_view import perceived

from sim.taskfile import parse_task
from sim.tutor import record_demonstration
from sim.world import SimWorld

L = "[[-0.02, -0.02], [0.027, -0.02], [0.027, 0.005], [0.005, 0.005], [0.005, 0.027], [-0.02, 0.027]]"
TASK = f"""name = "lookalike-frames"
description = "two L-shapes that look alike beside two pads that look alike"
capabilities = ["relative-positioning"]
interchangeable = [["pad1", "pad2"], ["l1", "l2"]]

[[landmarks]]
name = "pad1"
shape = {{ box = [0.11, 0.08, 0.004] }}
look = {{ pattern = "label", color = "#a2e0db", seed = 71, text = "BAY" }}
pose = [-0.2, 0.12, 8]

[[landmarks]]
name = "pad2"
shape = {{ box = [0.11, 0.08, 0.004] }}
look = {{ pattern = "label", color = "#a2e0db", seed = 71, text = "BAY" }}
pose = [-0.17, -0.1, 175]

[[objects]]
name = "l1"
shape = {{ polygon = {L}, height = 0.024 }}
look = {{ pattern = "blobs", color = "#5977da", seed = 72 }}

[[objects]]
name = "l2"
shape = {{ polygon = {L}, height = 0.024 }}
look = {{ pattern = "blobs", color = "#5977da", seed = 72 }}

[demonstration]
start = [ {{ object = "l1", at = [0.12, 0.1, 20] }}, {{ object = "l2", at = [0.15, -0.1, 75] }} ]
operations = [ {{ object = "l1", near = "pad1", offset = [0.1, 0.0, 30] }},
               {{ object = "l2", near = "pad2", offset = [0.1, 0.0, -40] }} ]

[reproduction]
start = [ {{ object = "pad1", at = [-0.12, 0.1, 40] }}, {{ object = "pad2", at = [-0.2, -0.08, -150] }},
          {{ object = "l1", at = [0.1, 0.12, -60] }}, {{ object = "l2", at = [0.16, -0.06, 130] }} ]

[[success]]
relation = "near"
object = "l1"
ref = "pad1"
offset = [0.1, 0.0, 30]

[[success]]
relation = "near"
object = "l2"
ref = "pad2"
offset = [0.1, 0.0, -40]
"""


def _yaws(scene, names):
    return {n: (np.array([scene.pose(n).x, scene.pose(n).y]), scene.pose(n).yaw) for n in names}


@pytest.fixture(scope="module")
def scene():
    """The demonstration, the world image, and where each body lay (xy, yaw) at the
    demonstration's start, where every observation of this task is taken, and in the image."""
    task = parse_task(TASK, "lookalike-frames")
    names = ["pad1", "pad2", "l1", "l2"]
    with SimWorld.create(task, with_robot=False) as world:
        world.lay_out_demonstration(np.random.default_rng([0, 1]))
        start = _yaws(world.scene, names)
        demo = record_demonstration(world.scene, task)
        world.scene.lay_out(task.repro_start, np.random.default_rng([0, 2]))
        image = world.scene.observe()
        now = _yaws(world.scene, names)
    return demo, image, start, now


def _off_deg(a: float) -> float:
    return abs(math.degrees(math.atan2(math.sin(a), math.cos(a))))


@pytest.mark.parametrize("depth", [True, False], ids=["depth", "colour-only"])
def test_each_lookalike_is_seen_in_its_own_frame(scene, depth):
    demo, image, start, now = scene
    model, seen = perceived(demo, image, depth)
    assert not seen.missing, seen.missing
    types: dict[str, list] = {}
    for inst in model.instances:
        types.setdefault(inst.type, []).append(inst)
    twins = [members for members in types.values() if len(members) == 2]
    assert len(twins) == 2, [[i.name for i in m] for m in types.values()]  # the pads and the L-shapes
    frames_apart = []
    for members in twins:
        own = {}  # each member's frame less its body's true yaw where its observation was taken
        for inst in members:
            body = min(start, key=lambda n: np.linalg.norm(start[n][0] - inst.polygon.mean(0)))
            own[inst.name] = inst.observation_yaw - start[body][1]
            thing = seen.things[inst.name]
            found = min(now, key=lambda n: np.linalg.norm(now[n][0] - thing.centre))
            assert np.linalg.norm(now[found][0] - thing.centre) < 0.012
            # the body it is, turned as it truly turned since, in the member's own frame
            assert _off_deg(thing.yaw - (now[found][1] + own[inst.name])) < 3.0, (inst.name, math.degrees(thing.yaw))
        a, b = own.values()
        frames_apart.append(_off_deg(a - b))
    # the case this is about: frames a quarter and a half turn apart (the scene would not show it else)
    assert max(frames_apart) > 45.0, frames_apart

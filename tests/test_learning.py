"""Learning from images alone, checked against the simulator's ground truth (which only the test reads)."""

import json
import math
import shutil

import numpy as np
import pytest

from sim.taskfile import load_task
from sim.tutor import record_demonstration
from sim.world import SimWorld
from vsl.learning.demonstration import load_demonstration, save_demonstration
from vsl.learning.regions import LearningError
from vsl.learning.task import learn


def recorded(task_name, seed=0):
    task = load_task(task_name)
    truth = []
    with SimWorld.create(task, with_robot=False) as world:
        world.lay_out_demonstration(np.random.default_rng([seed, 1]))
        demo = record_demonstration(world.scene, task, truth=truth)
    return demo, truth


def angle_error(a, b, period):
    return abs((a - b + period / 2) % period - period / 2)


@pytest.mark.parametrize("task_name", ["tower-of-hanoi", "alphabet-ordering"])
def test_learned_poses_match_ground_truth(task_name):
    demo, truth = recorded(task_name)
    learned = learn(demo)
    assert len(learned.operations) == len(truth)
    worst = [0.0, 0.0]
    for op, t in zip(learned.operations, truth):
        # the footprint's long axis is seen modulo the shape's symmetry: 90 deg for a square, 180 for a bar
        period = math.pi / 2 if op.pick.size[0] < 1.15 * op.pick.size[1] else math.pi
        for seen, true in ((op.pick, t["pre"]), (op.place, t["post"])):
            err_mm = 1000 * math.hypot(seen.centre[0] - true.x, seen.centre[1] - true.y)
            err_deg = math.degrees(angle_error(seen.yaw, true.yaw, period))
            worst = [max(worst[0], err_mm), max(worst[1], err_deg)]
            assert err_mm <= 5.0, f"operation {op.index}: {err_mm:.1f} mm"
            assert err_deg <= 3.0, f"operation {op.index}: {err_deg:.1f} deg"
        # the turn between pick and place is known exactly, not modulo any symmetry
        true_turn = (t["post"].yaw - t["pre"].yaw + math.pi) % (2 * math.pi) - math.pi
        assert math.degrees(angle_error(op.rotation, true_turn, 2 * math.pi)) <= 3.0
        assert abs(op.pick.top - t["pre_top"]) <= 0.003
        assert abs(op.place.top - t["post_top"]) <= 0.003
    print(f"{task_name}: worst position error {worst[0]:.2f} mm, worst angle error {worst[1]:.2f} deg")


def _rewire(folder, op_index, pre=None, post=None):
    """Point operation ``op_index`` (1-based) at other images of the same folder."""
    m = json.loads((folder / "demo.json").read_text())
    entry = m["operations"][op_index - 1]
    for key, src in (("pre", pre), ("post", post)):
        if src is not None:
            entry[key] = src
            entry[f"{key}_depth"] = src.replace(".png", "_depth.png")
    (folder / "demo.json").write_text(json.dumps(m))


def test_an_operation_that_moved_nothing_is_reported(hanoi_demo, tmp_path):
    folder = tmp_path / "d"
    shutil.copytree(hanoi_demo, folder)
    _rewire(folder, 3, post="op03_pre.png")
    with pytest.raises(LearningError, match="operation 3: nothing moved") as e:
        learn(load_demonstration(folder))
    assert e.value.operation == 3


def test_an_operation_that_moved_two_objects_is_reported(hanoi_demo, tmp_path):
    folder = tmp_path / "d"
    shutil.copytree(hanoi_demo, folder)
    # operation 2's "post" taken after operation 3: the small and the medium disk both moved
    _rewire(folder, 2, post="op03_post.png")
    with pytest.raises(LearningError, match="operation 2: more than one object moved"):
        learn(load_demonstration(folder))


def test_demo_round_trip_learns_the_same(hanoi_demo, tmp_path):
    a = learn(load_demonstration(hanoi_demo)).to_dict()
    b = learn(load_demonstration(save_demonstration(tmp_path / "copy", load_demonstration(hanoi_demo)))).to_dict()
    for x, y in zip(a["operations"], b["operations"]):
        assert x["pick"] == pytest.approx(y["pick"]) and x["place"] == pytest.approx(y["place"])

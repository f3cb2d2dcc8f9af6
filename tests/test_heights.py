"""Heights without depth (vsl.heights): a colour-only demonstration learns how tall things are
and how high their tops lie from the sides the camera sees and the order of the operations,
checked against the simulator's ground truth; flat things with a printed frame stay flat."""

import math
from dataclasses import replace

import numpy as np
import pytest

from sim.taskfile import load_task
from sim.tutor import record_demonstration
from sim.world import SimWorld
from vsl.learning import learn


def colour_only(demo):
    """The same demonstration as a camera without depth would have given it."""
    ops = tuple(replace(op, pre=replace(op.pre, depth=None), post=replace(op.post, depth=None))
                for op in demo.operations)
    return replace(demo, operations=ops)


def recorded(task_name, seed):
    task = load_task(task_name)
    truth = []
    with SimWorld.create(task, with_robot=False) as world:
        world.lay_out_demonstration(np.random.default_rng([seed, 1]))
        demo = record_demonstration(world.scene, task, truth=truth)
    return colour_only(demo), truth


# (task, seed): stacks of three disks (2 cm), of five cubes (4.5 cm, up to 23 cm high), cubes on the table
@pytest.mark.parametrize("task_name,seed", [("tower-of-hanoi", 0), ("tall-tower", 1), ("alphabet-ordering", 2)])
def test_colour_only_learning_finds_heights_and_poses(task_name, seed):
    demo, truth = recorded(task_name, seed)
    learned = learn(demo)
    assert all(v.height is None for v in learned.views)
    worst_mm, worst_top = 0.0, 0.0
    for op, t in zip(learned.operations, truth):
        for seen, true, top in ((op.pick, t["pre"], t["pre_top"]), (op.place, t["post"], t["post_top"])):
            worst_mm = max(worst_mm, 1000 * math.hypot(seen.centre[0] - true.x, seen.centre[1] - true.y))
            worst_top = max(worst_top, 1000 * abs(seen.top - top))
    print(f"{task_name} seed {seed}: worst position {worst_mm:.1f} mm, worst top {worst_top:.1f} mm")
    assert worst_mm <= 6.0
    assert worst_top <= 12.0


@pytest.mark.parametrize("task_name,mode,seed", [("tower-of-hanoi", "symbolic", 0), ("tall-tower", "direct", 2)])
def test_a_colour_only_camera_reproduces_a_stack(task_name, mode, seed):
    """Demonstrated, learned and reproduced without depth; judged on the simulator's ground truth."""
    from sim.experiments.episode import EpisodeConfig, run_episode

    r = run_episode(load_task(task_name), EpisodeConfig(mode=mode, seed=seed, variant="colour-only")).to_dict()
    assert r["success"], r["score"]
    assert all(o["succeeded"] for o in r["operations"])
    assert all(rel["holds"] for rel in r["score"]["relations"])
    if mode == "symbolic":
        assert [p["length"] for p in r["reproduction"]["plans"]] == [7]

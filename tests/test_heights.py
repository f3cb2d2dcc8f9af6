"""Heights without depth (vsl.perception.heights): a colour-only demonstration learns how tall things are
and how high their tops lie from the sides the camera sees and the order of the operations,
checked against the simulator's ground truth; flat things with a printed frame stay flat."""

import math
from dataclasses import replace

import numpy as np
import pytest

from sim.taskfile import load_task
from sim.tutor import record_demonstration
from sim.world import SimWorld
from vsl.learning.task import learn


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


# (task, seed): stacks of three disks (2 cm), of five cubes (4.5 cm, up to 23 cm high), cubes on the
# table, two stacks of three things of six sizes (a checker plate, a block taller than wide)
@pytest.mark.parametrize("task_name,seed", [("tower-of-hanoi", 0), ("tall-tower", 1), ("alphabet-ordering", 2),
                                            ("two-stacks", 1)])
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


def _seen(inset, distance, far=0.3, band=120.0):
    from vsl.perception.sides import SideSeen

    return SideSeen(ratio=1.0 + inset / distance, inset=inset, distance=distance, far=far, band=band)


def test_two_views_tell_a_side_from_a_printed_frame_by_parallax():
    from vsl.perception.sides import SideParams, side_share

    params = SideParams()
    # a side: its inset grows with the distance from the nadir, whatever its colour says
    side = side_share([_seen(5.0, 100.0, far=1.4, band=20.0), _seen(20.0, 400.0, far=1.4, band=20.0)], params)
    assert side.measured and side.share == pytest.approx(1 - 1 / 1.05)
    # a printed frame: the same inset at both distances, the same colour inside and out
    frame = side_share([_seen(6.0, 150.0, far=1.0, band=10.0), _seen(6.2, 420.0, far=1.0, band=10.0)], params)
    assert frame.share == 0.0 and not frame.measured


def test_views_that_cannot_tell_leave_it_to_the_side_colour():
    from vsl.perception.sides import SideParams, side_share

    params = SideParams()
    # side (1.8 px off) and pattern (1.2 px off) explain this pair about as well: no vote, and
    # the side's own colour and the far side without an edge say side (the animals' 3 cm pieces)
    pair = [_seen(13.2, 345.0), _seen(14.4, 436.0)]
    assert side_share(pair, params).measured
    # a view 64 px from the nadir does not measure a side, nor does it outvote one that does
    # (it saw the top's letter 8 px in, as far in as the good view 438 px away saw its top)
    cap = [_seen(8.0, 64.0, far=1.5, band=15.0), _seen(8.0, 438.0, far=0.1, band=170.0)]
    share = side_share(cap, params)
    assert share.measured and share.share == pytest.approx(1 - 438.0 / 446.0)


def test_a_scale_from_few_loose_pairs_is_known_less_well():
    from vsl.perception.similarity import similarity_scale, similarity_scale_error

    rng = np.random.default_rng(3)
    a = rng.uniform(-20, 20, (40, 2))
    turn = np.array([[math.cos(0.3), -math.sin(0.3)], [math.sin(0.3), math.cos(0.3)]])
    b = 1.02 * a @ turn.T + [4.0, -2.0]
    assert similarity_scale(a, b) == pytest.approx(1.02)
    assert similarity_scale_error(a, b) < 1e-9
    tight = similarity_scale_error(a, b + rng.normal(0, 0.3, b.shape))
    loose = similarity_scale_error(a[:9] * 0.5, (b[:9] - [4.0, -2.0]) * 0.5 + rng.normal(0, 1.0, (9, 2)))
    # the standard error is about sigma / sqrt(sum |a - mean|^2): 0.3 px over 40 points spread 12 px
    assert tight == pytest.approx(0.3 / math.sqrt(((a - a.mean(0)) ** 2).sum()), rel=0.35)
    assert loose > 5 * tight


def _footprint(size_mm, yaw_deg, sided=True):
    from vsl.perception.footprints import Footprint
    return Footprint(np.zeros(2), math.radians(yaw_deg), (size_mm[0] / 1000, size_mm[1] / 1000), 0.06, np.zeros((4, 2)),
                     sided=sided)


@pytest.mark.parametrize("size,axis,features,sided,want", [
    ((30.5, 30.0), 14.0, -74.7, True, -76.0),   # a square: the axis a quarter-turn round, nearest the features
    ((75.0, 30.0), 15.1, 15.0, True, 15.1),     # a bar whose axis agrees: the axis, the more precise
    ((75.0, 30.0), 15.1, -162.0, True, -164.9),  # ... or its other end
    ((51.0, 33.5), 14.0, -74.7, True, -74.7),   # a square seen with its side, a bar 90 deg off: the features
    ((44.6, 38.7), 9.5, 2.9, False, 2.9),       # a hexagon whose rectangle lies between its sides: the features
    ((69.7, 32.8), 20.0, 18.2, False, 20.0),    # a triangle's rectangle, along its side: the axis
])
def test_the_place_turns_to_the_axis_nearest_the_features_unless_none_is_near(size, axis, features, sided, want):
    """Learning's place yaw: the outline's axis (modulo its shape's symmetry) nearest to how the
    features say the object turned, and the features' answer where no axis is near it (a post
    30 mm square whose outline took in its side, without depth, was learned a quarter-turn off)
    or, for an outline not four-sided, where it is more than 3 degrees from them (a hexagon 43 mm
    across, whose smallest rectangle lay 7 degrees from where its features turned, ended 8.6
    degrees off beside a pad; a triangle's rectangle lies along a side)."""
    from vsl.learning.turns import axis_near
    from vsl.learning.task import LearnParams

    pick = _footprint(size, 0.0, sided)
    got = axis_near(_footprint(size, axis, sided), pick, math.radians(features), LearnParams())
    assert math.degrees(math.remainder(got.yaw - math.radians(want), 2 * math.pi)) == pytest.approx(0.0, abs=0.05)


def test_a_ray_runs_inside_a_region_as_far_as_the_region_goes():
    """The side scan looks for a top's edge no farther than the region reaches along each ray (a
    72 x 30 mm box beside a pad, without depth, had its 'top edge' found 91 px out, past its far
    side, and was learned 180 mm tall)."""
    from vsl.perception.sides import _chords

    mask = np.zeros((60, 80), bool)
    mask[20:40, 10:50] = True  # 40 px across, 20 px high
    starts = np.array([[10.0, 30.0], [10.0, 25.0], [30.0, 20.0]])
    out = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    assert _chords(mask, starts, out) == pytest.approx([39.5, 39.5, 19.5], abs=0.51)

"""The arm's planner does the same work for less: the IK batched over many targets gives each
row bit for bit what one solve gives; the lifts of all yaw candidates planned together are
those planned one by one; the kept forward kinematics and hand rotations are the ones asked
for; and a planned command reaches its target."""

import math
import os

import numpy as np
import pybullet_data
import pytest

from sim.arm import ArmConfig, _hand_rotation, hand_rotation
from sim.command_planner import CommandPlanner
from sim.kinematics import PandaKinematics
from sim.motion import MotionPlanner, reversed_plan
from vsl.geometry import Pose
from vsl.execution.trajectory import TrajectoryParams

BASE = Pose(0.0, -0.42, 0.0, math.pi / 2)


@pytest.fixture(scope="module")
def planner():
    kin = PandaKinematics(os.path.join(pybullet_data.getDataPath(), "franka_panda", "panda.urdf"), BASE)
    config = ArmConfig(half_turn_symmetric=False)
    motion = MotionPlanner(kin, config, 1.0 / 240.0)
    return CommandPlanner(kin, config, BASE, motion)


def test_batched_ik_rows_are_single_solves_bit_for_bit(planner):
    kin = planner.kinematics
    rng = np.random.default_rng(0)
    for trial in range(60):
        n = int(rng.integers(1, 7))
        q0 = rng.uniform(kin.lower, kin.upper, size=(n, kin.dof))
        pos = np.column_stack([rng.uniform(-0.3, 0.3, n), rng.uniform(-0.2, 0.2, n), rng.uniform(0.0, 0.3, n)])
        rot = np.stack([hand_rotation(y) for y in rng.uniform(-3, 3, n)])
        iterations = int(rng.integers(0, 7))
        postures = [None, q0.copy(), q0 + rng.normal(0, 0.3, q0.shape)][trial % 3]
        q, position_error, rotation_error = kin.solve_batch(pos, rot, q0, iterations, 0.01, postures)
        for i in range(n):
            alone = kin.solve(pos[i], rot[i], q0[i], iterations, 0.01, None if postures is None else postures[i])
            assert np.array_equal(alone.q, q[i])
            assert (alone.position_error, alone.rotation_error) == (position_error[i], rotation_error[i])


def _lifts_one_by_one(cp: CommandPlanner, low: Pose, z_up: float, prefer):
    """The lifts as planned before batching: every configuration on its own."""
    up = low.with_z(z_up)
    lows = cp.key_configurations(low, prefer)
    ups = cp.key_configurations(up, prefer if not lows else lows[0])
    plans = []
    for q in lows:
        goal = min(ups, key=lambda v: float(np.sum((v - q) ** 2))) if ups else None
        for target in (None, goal):
            try:
                plans.append(cp.motion.plan_vertical("lift", low, z_up, q, target))
                break
            except Exception:
                continue
    if not plans:
        for q in ups:
            try:
                plans.append(reversed_plan(cp.motion.plan_vertical("descent", up, low.z, q, None), "lift", up))
            except Exception:
                continue
    return plans


@pytest.mark.parametrize("x, y, z, yaw", [(-0.13, 0.0, 0.05, 1.8), (0.08, 0.07, 0.015, 1.27),
                                          (0.0, -0.19, 0.02, 0.3), (0.28, 0.2, 0.07, -2.9)])
def test_lifts_planned_together_are_the_lifts_planned_one_by_one(planner, x, y, z, yaw):
    prefer = planner.key_configuration(Pose(0.0, -0.32, 0.45, 0.0))
    lows = [Pose(x, y, z, yaw + k * math.pi) for k in range(-2, 3) if abs(yaw + k * math.pi) <= math.pi + 0.5]
    together = planner.vertical_plans_many(lows, z + 0.08, prefer)
    for low, plans in zip(lows, together):
        alone = _lifts_one_by_one(planner, low, z + 0.08, prefer)
        assert len(plans) == len(alone)
        for a, b in zip(plans, alone):
            assert a.name == b.name and a.end == b.end
            assert np.array_equal(a.start, b.start) and np.array_equal(a.q, b.q)


def test_kept_kinematics_answer_for_the_joints_asked(planner):
    kin = planner.kinematics
    rng = np.random.default_rng(1)
    qs = rng.uniform(kin.lower, kin.upper, size=(5, kin.dof))
    for q in list(qs) + [qs[0]]:
        fresh = PandaKinematics.__new__(PandaKinematics)
        fresh.__dict__.update(kin.__dict__, _last_chain=None, _last_chain_many=None)
        assert all(np.array_equal(a, b) for a, b in zip(kin._chain(q), fresh._chain(q)))
        assert all(np.array_equal(a[0], b) for a, b in zip(kin._chain_many(q[None]), fresh._chain(q)))
    uncached = _hand_rotation.__wrapped__
    for yaw in (0.7, 0.7, 0.0, -0.0, -2.5):
        kept = hand_rotation(yaw)
        assert not kept.flags.writeable
        fresh = uncached(yaw, math.copysign(1.0, yaw))
        assert np.array_equal(kept, fresh) and np.array_equal(np.signbit(kept), np.signbit(fresh))


def test_a_planned_command_reaches_its_target(planner):
    rest = planner.key_configuration(Pose(0.0, -0.32, 0.45, 0.0))
    rest_pose = planner.kinematics.pose(rest)
    pick, place = Pose(-0.12, 0.02, 0.03, 1.2), Pose(0.1, 0.06, 0.04, -0.4)
    choice = planner.plan_command(pick, place, TrajectoryParams(), rest, tuple(rest), rest_pose)
    for plan, target in ((choice.descend, choice.traj.pick), (choice.lower, choice.traj.place)):
        reached = planner.kinematics.pose(plan.q[-1])
        assert math.dist((reached.x, reached.y, reached.z), (target.x, target.y, target.z)) < 1e-3
        assert abs(math.remainder(reached.yaw - target.yaw, 2 * math.pi)) < math.radians(0.5)
    assert np.max(np.abs(choice.to_rest.q[-1] - rest)) < 1e-9


@pytest.mark.parametrize("start, end", [(Pose(-0.15, 0.0, 0.11, 1.2), Pose(0.12, 0.08, 0.12, -0.4)),
                                        (Pose(0.2, -0.1, 0.09, 0.0), Pose(-0.05, 0.15, 0.1, 1.0))])
def test_a_transfer_keeps_the_hand_on_its_path_between_the_knots(planner, start, end):
    """The IK is solved every ``transfer_ik_stride`` control steps mid-air and the joints are
    interpolated between: at every control step the hand stays within a millimetre and a
    degree of the segment's pose at that time, and ends on the segment's end pose."""
    from vsl.execution.trajectory import segment

    kin, motion = planner.kinematics, planner.motion
    assert planner.config.transfer_ik_stride > planner.config.ik_stride
    q0 = planner.key_configuration(start)
    seg = segment(start, end, TrajectoryParams(), name="to_place")
    plan = motion.plan_segment(seg, q0, None)
    steps = len(plan.q)
    assert steps == math.ceil(seg.duration / motion.dt)  # (not slowed down: step k is at time k dt)
    worst, worst_yaw = 0.0, 0.0
    for k, q in enumerate(plan.q, start=1):
        at, want = kin.pose(q), seg.at(min(k * motion.dt, seg.duration))
        worst = max(worst, math.dist((at.x, at.y, at.z), (want.x, want.y, want.z)))
        worst_yaw = max(worst_yaw, abs(math.remainder(at.yaw - want.yaw, 2 * math.pi)))
    assert worst < 1e-3 and worst_yaw < math.radians(1.0), (worst, math.degrees(worst_yaw))
    last = kin.pose(plan.q[-1])
    assert math.dist((last.x, last.y, last.z), (end.x, end.y, end.z)) < planner.config.plan_tolerance

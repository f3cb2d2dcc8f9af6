"""The simulated Panda against PyBullet ground truth: kinematics, grasping, placing, failures."""

from __future__ import annotations

import math
import time

import numpy as np
import pybullet as p
import pytest

from sim.arm import (
    ARM_JOINTS,
    FINGER_JOINTS,
    GRASP_LINK,
    gripper_yaw_for_box,
    hand_rotation,
)
from sim.robot import Panda
from vsl.geometry import PickPlace, Pose, angle_difference
from vsl.records import ExecutionReport


def _box(client: int, size, position, yaw: float, mass: float = 0.1, friction: float = 1.0) -> int:
    half = [s / 2 for s in size]
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
    body = p.createMultiBody(mass, col, vis, list(position), p.getQuaternionFromEuler([0, 0, yaw]),
                             physicsClientId=client)
    p.changeDynamics(body, -1, lateralFriction=friction, spinningFriction=0.002, physicsClientId=client)
    return body


def _pose(client: int, body: int) -> tuple[np.ndarray, float]:
    pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=client)
    return np.array(pos), p.getEulerFromQuaternion(orn)[2]


@pytest.fixture
def world():
    """A fresh DIRECT client with a 1.0 x 0.8 m table whose top is z = 0, and the arm."""
    client = p.connect(p.DIRECT)
    p.setGravity(0, 0, -9.81, physicsClientId=client)
    p.setTimeStep(1.0 / 240.0, physicsClientId=client)
    _box(client, (1.0, 0.8, 0.05), (0.0, 0.0, -0.025), 0.0, mass=0.0)
    robot = Panda(client)
    yield client, robot
    p.disconnect(client)


def _command(obj_pos, obj_yaw: float, size, target_xy, target_yaw: float, target_z: float) -> PickPlace:
    grip = gripper_yaw_for_box(obj_yaw, size[0], size[1])
    return PickPlace(Pose(float(obj_pos[0]), float(obj_pos[1]), float(obj_pos[2]), grip),
                     Pose(target_xy[0], target_xy[1], target_z, grip + (target_yaw - obj_yaw)))


def test_kinematics_match_pybullet(world):
    client, robot = world
    rng = np.random.default_rng(3)
    kin = robot.kinematics
    for _ in range(5):
        q = rng.uniform(kin.lower, kin.upper)
        for j, v in zip(ARM_JOINTS, q):
            p.resetJointState(robot.body, j, v, physicsClientId=client)  # test only
        state = p.getLinkState(robot.body, GRASP_LINK, computeForwardKinematics=True, physicsClientId=client)
        pos, rot = kin.fk(q)
        np.testing.assert_allclose(pos, state[4], atol=1e-6)
        np.testing.assert_allclose(rot, np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3), atol=1e-6)


def test_ik_solution_reaches_pose(world):
    _, robot = world
    target = Pose(0.12, 0.05, 0.03, 0.7)
    q = robot.configuration_for(target)
    assert q is not None and len(q) == 7
    got = robot.kinematics.pose(q)
    assert math.dist((got.x, got.y, got.z), (target.x, target.y, target.z)) < 1e-5
    assert abs(angle_difference(got.yaw, target.yaw)) < 1e-5


def test_gripper_yaw_convention_fingers_close_along_yaw_direction(world):
    client, robot = world
    for yaw in (0.0, math.pi / 2, 0.6):
        q = robot.configuration_for(Pose(0.05, 0.0, 0.2, yaw))
        for j, v in zip(ARM_JOINTS, q):
            p.resetJointState(robot.body, j, v, physicsClientId=client)  # test only
        left = np.array(p.getLinkState(robot.body, FINGER_JOINTS[0], computeForwardKinematics=True,
                                       physicsClientId=client)[4])
        right = np.array(p.getLinkState(robot.body, FINGER_JOINTS[1], computeForwardKinematics=True,
                                        physicsClientId=client)[4])
        d = (left - right)[:2] / np.linalg.norm((left - right)[:2])
        # The fingers' separation (their closing axis) is along (cos yaw, sin yaw), up to sign.
        assert abs(abs(d @ np.array([math.cos(yaw), math.sin(yaw)])) - 1.0) < 1e-6
        assert robot.hand_pose().yaw == pytest.approx(yaw, abs=1e-5)
        np.testing.assert_allclose(hand_rotation(yaw)[:, 2], [0, 0, -1], atol=1e-12)


def test_rest_pose_keeps_the_hand_out_of_the_workspace(world):
    client, robot = world
    rest = robot.rest_pose
    hand = robot.hand_pose()
    assert math.dist((rest.x, rest.y, rest.z), (hand.x, hand.y, hand.z)) < 1e-4
    assert rest.yaw == pytest.approx(0.0, abs=1e-6)
    assert robot.finger_opening() == pytest.approx(0.08, abs=1e-4)
    # The whole hand (palm and fingers) lies outside x in [-0.38, 0.38], y in [-0.28, 0.28] below z = 0.6.
    for link in (8, 9, 10):
        lo, hi = p.getAABB(robot.body, link, physicsClientId=client)
        assert hi[1] < -0.28 or lo[2] > 0.6, (link, lo, hi)
    assert hand.z < 0.6


def test_step_advances_the_simulation(world):
    client, robot = world
    body = _box(client, (0.05, 0.04, 0.02), (0.0, 0.1, 0.2), 0.0)
    robot.step(60)
    assert _pose(client, body)[0][2] < 0.2 - 0.05


def test_pick_and_place_a_bar_with_rotation(world):
    client, robot = world
    size = (0.08, 0.04, 0.02)
    bar = _box(client, size, (0.1, 0.05, 0.0105), math.radians(30))
    others = [_box(client, (0.06, 0.04, 0.03), (-0.2, -0.1, 0.0155), 0.3),
              _box(client, (0.05, 0.04, 0.02), (0.22, 0.15, 0.0105), -0.7)]
    robot.step(60)
    before = [_pose(client, b)[0] for b in others]
    pos, yaw = _pose(client, bar)
    command = _command(pos, yaw, size, (-0.15, 0.1), math.radians(-45), size[2] / 2 + 0.0005)
    t0 = time.perf_counter()
    report = robot.execute(command)
    wall = time.perf_counter() - t0
    print(f"\npick-and-place: {wall:.2f} s wall, {report.duration_s:.2f} s simulated")
    assert isinstance(report, ExecutionReport)
    assert report.ok, report.reason
    assert report.grasp_force >= robot.config.grasp_force_threshold
    robot.step(60)
    pos, yaw = _pose(client, bar)
    assert math.hypot(pos[0] + 0.15, pos[1] - 0.1) < 0.005
    assert abs(math.degrees(angle_difference(yaw, math.radians(-45), math.pi))) < 3.0
    assert pos[2] == pytest.approx(0.01, abs=0.002)
    for b, was in zip(others, before):
        np.testing.assert_allclose(_pose(client, b)[0], was, atol=1e-3)
    # Back at rest with the fingers open.
    hand = robot.hand_pose()
    assert math.dist((hand.x, hand.y, hand.z), (robot.rest_pose.x, robot.rest_pose.y, robot.rest_pose.z)) < 0.002
    assert robot.finger_opening() > 0.075
    np.testing.assert_allclose(robot.joint_positions(), robot.rest_joints, atol=0.01)
    assert wall < 10.0


def test_stack_a_small_bar_on_a_larger_one(world):
    client, robot = world
    big_size, small_size = (0.10, 0.045, 0.03), (0.06, 0.04, 0.02)
    big = _box(client, big_size, (-0.05, 0.12, big_size[2] / 2 + 0.0005), 0.4, mass=0.15)
    small = _box(client, small_size, (0.18, -0.05, small_size[2] / 2 + 0.0005), -1.1)
    robot.step(60)
    pos, yaw = _pose(client, small)
    big_pos, big_yaw = _pose(client, big)
    top = big_pos[2] + big_size[2] / 2
    command = _command(pos, yaw, small_size, (float(big_pos[0]), float(big_pos[1])), big_yaw,
                       top + small_size[2] / 2 + 0.0005)
    report = robot.execute(command)
    assert report.ok, report.reason
    robot.step(120)
    pos, yaw = _pose(client, small)
    assert pos[2] == pytest.approx(top + small_size[2] / 2, abs=0.002)  # rests on top
    assert math.hypot(pos[0] - big_pos[0], pos[1] - big_pos[1]) < 0.005
    assert abs(math.degrees(angle_difference(yaw, big_yaw, math.pi))) < 3.0
    np.testing.assert_allclose(_pose(client, big)[0], big_pos, atol=1e-3)


def test_a_top_lower_than_believed_is_grasped_again_lower_and_set_down(world):
    """A 10 mm thick card believed 40 mm thick (without depth a height is known only so well):
    the fingers close above it on nothing; allowed to reach lower, the arm grasps it again low
    and sets it down on a box, not dropped from 30 mm up. Not allowed, it reports no grasp."""
    client, robot = world
    card_size, box_size = (0.06, 0.035, 0.01), (0.09, 0.06, 0.02)
    card = _box(client, card_size, (0.18, -0.05, card_size[2] / 2 + 0.0005), -0.6)
    box = _box(client, box_size, (-0.08, 0.12, box_size[2] / 2 + 0.0005), 0.3, mass=0.2)
    robot.step(60)
    pos, yaw = _pose(client, card)
    box_pos, box_yaw = _pose(client, box)
    top = box_pos[2] + box_size[2] / 2
    believed, grip = 0.04, 0.013  # the believed thickness, and the grasp that far below its believed top
    command = _command((pos[0], pos[1], believed - grip), yaw, card_size, (float(box_pos[0]), float(box_pos[1])),
                       box_yaw, top + believed - grip + 0.002)
    report = robot.execute(command)
    assert not report.ok and report.reason.startswith("no grasp")
    np.testing.assert_allclose(_pose(client, card)[0], pos, atol=1e-3)
    report = robot.execute(PickPlace(command.pick, command.place, command.opening, reach_below=believed - grip))
    assert report.ok, report.reason
    assert report.details.get("grasped_again_lower")
    # it hung lower by as much: the hand let go lower than asked, where the card touched the box
    assert report.details["release_height_offset"] < -0.015
    robot.step(120)
    got, got_yaw = _pose(client, card)
    assert got[2] == pytest.approx(top + card_size[2] / 2, abs=0.002)  # rests on the box
    assert math.hypot(got[0] - box_pos[0], got[1] - box_pos[1]) < 0.005
    assert abs(math.degrees(angle_difference(got_yaw, box_yaw, math.pi))) < 3.0


def test_grasping_nothing_reports_no_grasp_and_returns_to_rest(world):
    client, robot = world
    bar = _box(client, (0.08, 0.04, 0.02), (0.1, 0.05, 0.0105), 0.5)
    robot.step(30)
    before = _pose(client, bar)[0]
    report = robot.execute(PickPlace(Pose(0.1, -0.05, 0.01, 0.5 + math.pi / 2), Pose(-0.1, 0.1, 0.01, 0.0)))
    assert not report.ok
    assert report.reason.startswith("no grasp")
    np.testing.assert_allclose(_pose(client, bar)[0], before, atol=1e-3)
    hand = robot.hand_pose()
    assert math.dist((hand.x, hand.y, hand.z), (robot.rest_pose.x, robot.rest_pose.y, robot.rest_pose.z)) < 0.002
    assert robot.finger_opening() > 0.075


def test_unreachable_command_fails_without_moving(world):
    _, robot = world
    before = robot.joint_positions()
    report = robot.execute(PickPlace(Pose(0.95, 0.4, 0.01, 0.0), Pose(0.0, 0.0, 0.01, 0.0)))
    assert not report.ok
    assert "IK did not reach" in report.reason
    assert report.duration_s == 0.0
    np.testing.assert_allclose(robot.joint_positions(), before, atol=1e-6)


def test_gripper_yaw_for_box_grasps_across_the_narrow_side():
    assert gripper_yaw_for_box(0.3, 0.08, 0.04) == pytest.approx(0.3 + math.pi / 2)
    assert gripper_yaw_for_box(0.3, 0.04, 0.08) == pytest.approx(0.3)


def test_two_commands_in_a_row_and_after_a_restored_state(world):
    client, robot = world
    size = (0.06, 0.04, 0.025)
    bar = _box(client, size, (-0.1, 0.0, 0.013), 0.2)
    robot.step(30)
    state = p.saveState(physicsClientId=client)
    for target, target_yaw in (((0.15, -0.05), -0.6), ((-0.2, 0.15), 1.0)):
        pos, yaw = _pose(client, bar)
        report = robot.execute(_command(pos, yaw, size, target, target_yaw, size[2] / 2 + 0.0005))
        assert report.ok, report.reason
        robot.step(30)
        pos, yaw = _pose(client, bar)
        assert math.hypot(pos[0] - target[0], pos[1] - target[1]) < 0.005
        assert abs(math.degrees(angle_difference(yaw, target_yaw, math.pi))) < 3.0
        np.testing.assert_allclose(robot.joint_positions(), robot.rest_joints, atol=0.01)
    # The scene may restore a saved state (the arm then was wherever it was saved);
    # the next command starts from the measured joints.
    p.restoreState(state, physicsClientId=client)
    for j, v in zip(ARM_JOINTS, (0.3, 0.2, 0.0, -2.0, 0.0, 2.2, 0.8)):
        p.resetJointState(robot.body, j, v, physicsClientId=client)  # test only: an arm left elsewhere
    pos, yaw = _pose(client, bar)
    report = robot.execute(_command(pos, yaw, size, (0.0, 0.12), 0.0, size[2] / 2 + 0.0005))
    assert report.ok, report.reason
    robot.step(30)
    pos, _ = _pose(client, bar)
    assert math.hypot(pos[0], pos[1] - 0.12) < 0.005


def test_arm_config_is_validated():
    from sim.arm import ArmConfig
    from vsl.errors import VslError

    with pytest.raises(VslError):
        ArmConfig(grasp_force_threshold=30.0, grip_force=25.0)
    with pytest.raises(VslError):
        ArmConfig(arm_max_forces=(87.0, 87.0))

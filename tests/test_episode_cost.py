"""What makes an episode cheaper must not change it: driving a planned motion in one go sends the
motors what stepping it row by row sent, and the process keeps its memory settings."""

from __future__ import annotations

import numpy as np
import pybullet as p

from sim.arm import ARM_JOINTS
from sim.motion import Plan
from sim.robot import Panda


def _drive_rows(run_whole: bool) -> tuple[list, list, float]:
    client = p.connect(p.DIRECT)
    try:
        p.setGravity(0, 0, -9.81, physicsClientId=client)
        robot = Panda(client)
        arm = robot._arm
        rest = np.array(robot.rest_joints)
        rows = rest + np.linspace(0.0, 0.2, 60)[:, None] * np.array([1.0, -0.5, 0.3, 0.4, -0.2, 0.6, 0.1])
        rows = np.vstack([rows, rows[-1:], rows[-1:]])  # ends holding still: the same command twice
        arm.trail = [arm.q_cmd.copy()]
        if run_whole:
            arm.run(Plan("test", rest, rows, robot.kinematics.pose(rows[-1])))
        else:  # row by row, and the settling at the end as run() does it
            for q in rows:
                arm.drive(q)
            end = robot.kinematics.pose(rows[-1])
            for _ in range(int(np.ceil(robot.config.settle_time / arm.dt))):
                err, yaw_err = arm.errors(end)
                if err < robot.config.settle_tolerance and yaw_err < robot.config.yaw_tolerance / 2:
                    break
                arm.drive(arm.q_cmd)
        states = p.getJointStates(robot.body, list(range(p.getNumJoints(robot.body, physicsClientId=client))),
                                  physicsClientId=client)
        return [s[:2] for s in states], [q.tolist() for q in arm.trail], arm.sim_time
    finally:
        p.disconnect(client)


def test_running_a_plan_in_one_go_is_driving_it_row_by_row():
    whole, by_row = _drive_rows(True), _drive_rows(False)
    assert whole[0] == by_row[0]  # every joint's position and velocity, bit for bit
    assert whole[1] == by_row[1] and whole[2] == by_row[2]
    assert len(whole[1]) == 60  # where it started and the 59 rows that moved (the first is the start)


def test_a_held_command_is_not_sent_again_but_a_reset_sends_it():
    client = p.connect(p.DIRECT)
    try:
        robot = Panda(client)
        arm = robot._arm
        sent = []
        original = p.setJointMotorControlArray
        p.setJointMotorControlArray = lambda *a, **k: (sent.append(k["targetPositions"]), original(*a, **k))
        try:
            arm.hold(0.05)
            assert len(sent) == 0  # reset_to_rest already commanded the rest joints, still
            robot.reset_to_rest()
            assert len(sent) == 1 and len(sent[0]) == len(ARM_JOINTS)
        finally:
            p.setJointMotorControlArray = original
    finally:
        p.disconnect(client)


def test_numpy_is_left_small_pages_in_a_tuned_process():
    from numpy._core import multiarray

    from sim.process import KEEP_FREED, tune_for_episodes

    tune_for_episodes()
    assert KEEP_FREED
    assert multiarray._get_madvise_hugepage() is False

"""Things at rest sleep while the arm works: what sleeps does not move, what is near the hand,
moving, held or touching any of these stays awake, a sleeper is woken by what lands on it, and
after the command everything is simulated again."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

from sim.resting import Resting
from sim.taskfile import load_task
from sim.world import SimWorld
from vsl.geometry import PickPlace, Pose


@pytest.fixture
def client():
    c = p.connect(p.DIRECT)
    p.setGravity(0, 0, -9.81, physicsClientId=c)
    p.setTimeStep(1.0 / 240.0, physicsClientId=c)
    table = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.6, 0.5, 0.025], physicsClientId=c)
    p.createMultiBody(0, table, -1, [0, 0, -0.025], physicsClientId=c)
    yield c
    p.disconnect(c)


def _box(c: int, x: float, y: float, z: float, half: float = 0.02) -> int:
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[half, half, half], physicsClientId=c)
    return p.createMultiBody(0.05, shape, -1, [x, y, z], physicsClientId=c)


def _steps(c: int, n: int) -> None:
    for _ in range(n):
        p.stepSimulation(physicsClientId=c)


def _pose(c: int, body: int) -> tuple:
    pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=c)
    return tuple(pos) + tuple(orn)


def test_what_rests_away_from_the_hand_sleeps_and_what_touches_the_near_stays_awake(client):
    c = client
    far = _box(c, 0.4, 0.3, 0.02)
    near = _box(c, 0.0, 0.0, 0.02)
    on_near = _box(c, 0.0, 0.0, 0.06)  # a stack: it touches the near one
    beside = _box(c, 0.3, 0.0, 0.02)  # out of reach of the radius, but touching nothing awake
    _steps(c, 240)
    bodies = [far, near, on_near, beside]
    rest = Resting(c, lambda: bodies, robot=-2, radius=0.1, reach=0.06)
    rest.update(Pose(0.0, -0.3, 0.4, 0.0), Pose(0.0, 0.0, 0.06, 0.0))  # down to the stack's top
    assert rest.sleeping == {far, beside}
    _steps(c, 2)  # (a body sent to sleep is integrated once more)
    before = {b: _pose(c, b) for b in bodies}
    _steps(c, 240)
    assert _pose(c, far) == before[far] and _pose(c, beside) == before[beside]  # asleep: not simulated
    assert _pose(c, near) != before[near]  # awake: simulated (its resting contact moves it by a hair)
    rest.wake()
    assert rest.sleeping == set()
    _steps(c, 10)
    assert _pose(c, far) != before[far]  # simulated again


def test_a_motion_high_above_everything_lets_all_sleep_but_what_it_holds_and_what_that_touches(client):
    c = client
    a, b, on_b = _box(c, 0.0, 0.0, 0.02), _box(c, 0.3, 0.0, 0.02), _box(c, 0.3, 0.0, 0.06)
    _steps(c, 240)
    rest = Resting(c, lambda: [a, b, on_b], robot=on_b, radius=0.1, reach=0.06)  # (on_b stands for the arm)
    rest.update(Pose(0.0, 0.0, 0.2, 0.0), Pose(0.3, 0.0, 0.2, 0.0))  # at hover height, 0.14 above the tops
    assert rest.sleeping == {a}  # b touches on_b, "held"


def test_a_moving_body_stays_awake(client):
    c = client
    falling = _box(c, 0.4, 0.3, 0.3)
    _steps(c, 20)
    rest = Resting(c, lambda: [falling], robot=-2, radius=0.1)
    rest.update(Pose(0.0, 0.0, 0.3, 0.0), Pose(0.0, 0.0, 0.3, 0.0))
    assert rest.sleeping == set()
    _steps(c, 240)
    assert p.getBasePositionAndOrientation(falling, physicsClientId=c)[0][2] == pytest.approx(0.02, abs=1e-3)


def test_a_sleeper_is_woken_by_what_lands_on_it_and_holds_it_up(client):
    c = client
    bottom = _box(c, 0.4, 0.3, 0.02)
    _steps(c, 240)
    rest = Resting(c, lambda: [bottom], robot=-2, radius=0.1)
    rest.update(Pose(0.0, 0.0, 0.3, 0.0), Pose(0.0, 0.0, 0.3, 0.0))
    assert rest.sleeping == {bottom}
    dropped = _box(c, 0.4, 0.3, 0.1)  # awake, falls onto the sleeper
    _steps(c, 480)
    z = p.getBasePositionAndOrientation(dropped, physicsClientId=c)[0][2]
    assert z == pytest.approx(0.06, abs=2e-3)  # it rests on the bottom box, not through it


def test_an_arm_command_ends_as_without_sleep_and_what_it_left_creeps_no_more():
    """One Hanoi move with and without resting objects asleep: the moved bar ends where it ends
    without sleep (within 0.2 mm and 0.1 degree: the solver's contacts differ a little); the bars left in place move no farther than
    they creep without sleep (a few tenths of a millimetre while the arm works); and the others
    sleep for part of the command."""
    task = load_task("tower-of-hanoi")
    names = ("small", "medium", "large")
    starts, ends, slept = [], [], []
    for sleep in (True, False):
        with SimWorld.create(task) as world:
            world.lay_out_reproduction(np.random.default_rng(3))
            counted: list[int] = []
            hook = world.robot.before_motion
            if sleep:
                def counting(start, end, hook=hook):
                    hook(start, end)
                    counted.append(len(world._resting.sleeping))
                world.robot.before_motion = counting
            else:
                world.robot.before_motion = None
            starts.append({n: world.scene.pose(n) for n in names})
            small, base = world.scene.pose("small"), world.scene.pose("base3")
            pick = Pose(small.x, small.y, world.scene.top_z("small") - 0.01, small.yaw + math.pi / 2)
            place = Pose(base.x, base.y, world.scene.top_z("base3") + 0.01, base.yaw + math.pi / 2)
            report = world.execute(PickPlace(pick, place))
            assert report.ok, report.reason
            assert world._resting.sleeping == set()  # all awake after the command
            ends.append({n: world.scene.pose(n) for n in names})
            slept.append(counted)

    def moved(k: int, name: str) -> float:
        a, b = starts[k][name], ends[k][name]
        return math.dist((a.x, a.y, a.z), (b.x, b.y, b.z))
    a, b = ends[0]["small"], ends[1]["small"]
    assert math.dist((a.x, a.y, a.z), (b.x, b.y, b.z)) < 2e-4
    assert abs(math.degrees(math.remainder(a.yaw - b.yaw, 2 * math.pi))) < 0.1
    for name in ("medium", "large"):
        assert moved(0, name) <= moved(1, name) + 1e-5, name
        assert moved(1, name) < 1e-3, name  # (what creep is, without sleep)
    assert max(slept[0]) >= 1  # something slept while the arm worked

"""A task's simulated world: the scene, the arm, and the :class:`vsl.execution.world.World` protocol."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pybullet as p

from sim.camera import CameraSpec
from sim.resting import Resting
from sim.scene import Scene
from sim.scoring import moved_object, snapshot_poses, support_of
from sim.taskspec import Sample, TaskSpec
from vsl.geometry import PickPlace, Pose
from vsl.errors import VslError
from vsl.records import ExecutionReport, Snapshot

if TYPE_CHECKING:
    from sim.tutor import FilmParams


@dataclass
class SimWorld:
    """Owns one PyBullet client; close it (or use ``with``) when done."""

    client: int
    scene: Scene
    task: TaskSpec
    robot: object | None = None
    truth_log: list = field(default_factory=list)  # per executed command: ground truth, for scoring only
    noise_sigma: float = 0.0  # grey levels of sensor noise added to every image
    undo_after: int = 0  # the tutor puts back what the arm moved in this step (1-based; 0: never)
    rng: np.random.Generator | None = None  # draws the sensor noise
    tutor: list = field(default_factory=list)  # TutorMove: what the tutor still does during reproduction
    tutor_delay: int = 2  # the tutor acts on the robot's this-many-th look once its move is due
    tutor_log: list = field(default_factory=list)  # what the tutor did, when (ground truth, for scoring)
    tutor_rng: np.random.Generator | None = None  # where the tutor's sampled moves put things
    film: "FilmParams | None" = None  # the tutor's moves filmed: a hand seen doing them, a frame a look
    _motion: object | None = None  # the filmed move under way (a generator of its frames)
    _hand: object | None = None
    _looks: int = 0
    _hidden: set = field(default_factory=set)
    _resting: Resting = field(init=False)

    def __post_init__(self) -> None:
        self._resting = Resting(self.client, self._loose_bodies, getattr(self.robot, "body", -2))

    def _loose_bodies(self) -> list[int]:
        """The objects on the table (not those in the tutor's hands, which are held still)."""
        return [b.id for name, b in self.scene.bodies.items() if b.kind == "object" and name not in self._hidden]

    @classmethod
    def create(cls, task: TaskSpec, camera: CameraSpec | None = None, with_robot: bool = True) -> "SimWorld":
        client = p.connect(p.DIRECT)
        try:
            scene = Scene.for_task(client, task, camera)
        except BaseException:
            p.disconnect(client)
            raise
        robot = None
        if with_robot:
            from sim.arm import ArmConfig
            from sim.robot import Panda
            # objects with a unique look must not come out turned by half a turn
            robot = Panda(client, config=ArmConfig(half_turn_symmetric=False))
        world = cls(client, scene, task, robot)
        if robot is not None:
            robot.before_motion = world._resting.update  # what rests sleeps while the arm works
        return world

    def lay_out_demonstration(self, rng: np.random.Generator) -> None:
        self.scene.lay_out(self.task.demo_start, rng)

    def lay_out_reproduction(self, rng: np.random.Generator, hidden: tuple[str, ...] = ()) -> None:
        self.scene.lay_out(self.task.repro_start, rng)
        for k, name in enumerate(hidden):
            self.hide(name, k)
        if hidden:
            self.scene.settle()

    def add_distractors(self, n: int, rng: np.random.Generator,
                        region: tuple[float, float, float, float] = (-0.27, -0.15, 0.27, 0.22)) -> list[str]:
        """Lay ``n`` objects the task does not know (striped boxes of random colours) on the free
        table; as many as fit, without touching what is there."""
        from sim.taskspec import ObjectSpec, Sample, Shape
        from sim.meshes import rectangle
        from sim.textures import Look

        names = []
        for k in range(n):
            colour = tuple(int(c) for c in rng.integers(40, 230, 3))
            spec = ObjectSpec(f"distractor{k + 1}", Shape(rectangle(0.045, 0.035), 0.03, True),
                              Look("stripes", colour, int(rng.integers(1 << 30))), 0.1, math.pi)
            self.scene.add_object(spec)
            try:
                self.scene.sample(Sample((spec.name,), region, (-math.pi, math.pi), 0.035), rng)
            except VslError:
                self.hide(spec.name, k)  # no room left: it stays off the table
                continue
            names.append(spec.name)
        return names

    def hide(self, name: str, slot: int = 0) -> None:
        """Put an object off the table, out of the camera's view (in the tutor's hands): held
        still there, so that it neither falls nor counts as moved."""
        bid = self.scene.bodies[name].id
        self.scene.set_pose(name, Pose(-0.4 + 0.15 * slot, 0.55, self.scene.bodies[name].shape.height / 2, 0.0))
        p.changeDynamics(bid, -1, mass=0.0, physicsClientId=self.client)
        self._hidden.add(name)

    def unhide(self, name: str) -> None:
        if name in self._hidden:
            p.changeDynamics(self.scene.bodies[name].id, -1, mass=self.task.object(name).mass,
                             physicsClientId=self.client)
            self._hidden.discard(name)

    def _tutor_acts(self) -> None:
        """The tutor's move that is due (the robot has taken enough turns) happens while the
        robot looks: not on the first look after the robot's turn, so that the robot sees an
        unchanged world first and has to wait for the change. Filmed, the move takes a frame
        of the tutor's hand and arm at each look until the hand has left."""
        if self._motion is not None:
            if next(self._motion, "done") == "done":
                self._motion = None
            return
        turns = len(self.truth_log)
        due = [m for m in self.tutor if m.after <= turns]
        if not due:
            return
        self._looks += 1
        if self._looks <= self.tutor_delay:
            return
        move = due[0]
        self.tutor.remove(move)
        self._looks = 0
        if self.film is not None:
            self._motion = self._filmed(move.placement, turns)
            next(self._motion)
            return
        step = move.placement
        for name in (step.names if isinstance(step, Sample) else (step.object,)):
            self.unhide(name)
        if isinstance(step, Sample):
            self.scene.sample(step, self.tutor_rng if self.tutor_rng is not None else np.random.default_rng(0))
            moved = step.names
        else:
            self.scene.apply(step)
            moved = (step.object,)
        for name in moved:
            self.tutor_log.append({"after": turns, "object": name, "support": support_of(self.scene, name)})

    def _filmed(self, step, turns: int):
        """The tutor's move ``step`` done by a hand in view, one frame a step (:func:`sim.tutor.filmed_move`):
        an object off the table is handed over from outside the view."""
        from sim.hand import TutorHand
        from sim.tutor import filmed_move

        if self._hand is None:
            self._hand = TutorHand(self.client)
        rng = self.tutor_rng if self.tutor_rng is not None else np.random.default_rng(0)
        names = step.names if isinstance(step, Sample) else (step.object,)
        for name in names:
            held = name in self._hidden
            if isinstance(step, Sample):  # where the sample puts it, found before the hand takes it there
                before = self.scene.pose(name)
                self.scene.sample(Sample((name,), step.region, step.yaw, step.gap), rng)
                target = self.scene.pose(name)
                self.scene.set_pose(name, before)
            else:
                target = self.scene.target_pose(step)

            def release(name=name, target=target):
                self.unhide(name)
                self.scene.set_pose(name, target)
                self.scene.settle()
            yield from filmed_move(self.scene, self._hand, name, target, release, rng, self.film, held=held)
            self.tutor_log.append({"after": turns, "object": name, "support": support_of(self.scene, name)})

    # -- vsl.execution.world.World ------------------------------------------------------------
    def observe(self) -> Snapshot:
        self._tutor_acts()
        snap = self.scene.observe()
        if self.noise_sigma > 0:
            rng = self.rng if self.rng is not None else np.random.default_rng(0)
            noisy = snap.rgb.astype(np.float32) + rng.normal(0.0, self.noise_sigma, snap.rgb.shape)
            snap = Snapshot(np.clip(noisy, 0, 255).astype(np.uint8), snap.depth, snap.intrinsics)
        return snap

    def execute(self, command: PickPlace) -> ExecutionReport:
        if self.robot is None:
            return ExecutionReport(False, "this world has no arm")
        before = snapshot_poses(self.scene)
        try:
            report = self.robot.execute(command)  # type: ignore[attr-defined]
        finally:
            self._resting.wake()
        self._looks = 0
        self.scene.settle()
        after = snapshot_poses(self.scene)
        name, dist = moved_object(before, after)
        self.truth_log.append({"moved": name, "distance": dist,
                               "support": support_of(self.scene, name) if name else None,
                               "pose": after[name] if name else None})
        if name and len(self.truth_log) == self.undo_after:
            # a person intervenes: the object goes back where it was (the tutor's hand is not seen)
            self.scene.set_pose(name, before[name])
            self.scene.settle()
            self.truth_log[-1]["undone_by_tutor"] = True
        return report

    def close(self) -> None:
        self.scene.close()
        if p.isConnected(self.client):
            p.disconnect(self.client)

    def __enter__(self) -> "SimWorld":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

"""A task's simulated world: the scene, the arm, and the :class:`vsl.world.World` protocol."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pybullet as p

from sim.camera import CameraSpec
from sim.scene import Scene
from sim.scoring import moved_object, snapshot_poses, support_of
from sim.taskspec import TaskSpec
from vsl.geometry import PickPlace
from vsl.world import ExecutionReport, Snapshot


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

    @classmethod
    def create(cls, task: TaskSpec, camera: CameraSpec | None = None, with_robot: bool = True) -> "SimWorld":
        client = p.connect(p.DIRECT)
        scene = Scene.for_task(client, task, camera)
        robot = None
        if with_robot:
            from sim.robot import ArmConfig, Panda
            # objects with a unique look must not come out turned by half a turn
            robot = Panda(client, config=ArmConfig(half_turn_symmetric=False))
        return cls(client, scene, task, robot)

    def lay_out_demonstration(self, rng: np.random.Generator) -> None:
        self.scene.lay_out(self.task.demo_start, rng)

    def lay_out_reproduction(self, rng: np.random.Generator) -> None:
        self.scene.lay_out(self.task.repro_start, rng)

    # -- vsl.world.World ------------------------------------------------------------
    def observe(self) -> Snapshot:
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
        report = self.robot.execute(command)  # type: ignore[attr-defined]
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

"""The simulated tutor: performs the task's demonstrated operations while the camera watches.

As in the paper's simulated experiments the tutor's hand is not seen: before each pick
the camera captures the pre-action image, the object is carried to its new place, and
after the place the camera captures the post-action image. The recording holds images
(and the calibration the robot computed from the fiducials it found in the first
image), never poses.
"""

from __future__ import annotations

from typing import Callable

from sim.scene import Scene
from sim.taskspec import TaskSpec
from vsl.learning.demonstration import Demonstration, Operation
from vsl.camera.fiducials import calibrate

Progress = Callable[[int, int], None]


def record_demonstration(scene: Scene, task: TaskSpec, progress: Progress | None = None,
                         truth: list | None = None) -> Demonstration:
    """Run the tutor's operations in ``scene`` (already laid out at the demonstration start).

    ``truth``, if given, receives the ground-truth poses of each moved object before and
    after its operation, for tests and scoring; it is never part of the demonstration.
    """
    first = scene.observe()
    calibration = calibrate(first.rgb, scene.fiducials, first.intrinsics)
    ops = []
    pre = first
    n = len(task.demo_operations)
    for i, placement in enumerate(task.demo_operations):
        before = scene.pose(placement.object)
        scene.apply(placement)
        post = scene.observe()
        if truth is not None:
            truth.append({"object": placement.object, "pre": before, "post": scene.pose(placement.object),
                          "pre_top": before.z + scene.bodies[placement.object].shape.height / 2,
                          "post_top": scene.top_z(placement.object),
                          "symmetry": scene.bodies[placement.object].symmetry})
        ops.append(Operation(pre, post))
        pre = post
        if progress is not None:
            progress(i + 1, n)
    source = {"task": task.name, "camera": {"tilt_deg": scene.camera.tilt_deg, "distance": scene.camera.distance,
                                            "width": scene.camera.width, "height": scene.camera.height}}
    return Demonstration(calibration, tuple(ops), source)

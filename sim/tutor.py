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
from vsl.demonstration import Demonstration, Operation
from vsl.fiducials import calibrate

Progress = Callable[[int, int], None]


def record_demonstration(scene: Scene, task: TaskSpec, progress: Progress | None = None) -> Demonstration:
    """Run the tutor's operations in ``scene`` (already laid out at the demonstration start)."""
    first = scene.observe()
    calibration = calibrate(first.rgb, scene.fiducials, first.intrinsics)
    ops = []
    pre = first
    n = len(task.demo_operations)
    for i, placement in enumerate(task.demo_operations):
        scene.apply(placement)
        post = scene.observe()
        ops.append(Operation(pre, post))
        pre = post
        if progress is not None:
            progress(i + 1, n)
    source = {"task": task.name, "camera": {"tilt_deg": scene.camera.tilt_deg, "distance": scene.camera.distance,
                                            "width": scene.camera.width, "height": scene.camera.height}}
    return Demonstration(calibration, tuple(ops), source)

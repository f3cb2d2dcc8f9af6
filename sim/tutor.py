"""The simulated tutor: performs the task's demonstrated operations while the camera watches.

Stills (:func:`record_demonstration`): as in the paper's simulated experiments the tutor's
hand is not seen: before each pick the camera captures the pre-action image, the object is
carried to its new place, and after the place the camera captures the post-action image.

A film (:func:`film_demonstration`): the tutor's hand and arm (:mod:`sim.hand`) are seen. The
camera films at about 10 frames a second, with sensor noise and a flicker of the light; for
each operation the arm reaches in from beyond the table's far edge, the hand pauses at the
grasp, carries the object, lets go, pauses and leaves (:func:`filmed_move`, which the world
also uses for the tutor's moves during a reproduction). The frames come one at a time.

Either way the recording holds images (and the calibration the robot computed from the
fiducials it found in them), never poses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Iterator

import cv2
import numpy as np

from sim.hand import HandPose, TutorHand
from sim.scene import Scene
from sim.taskspec import TaskSpec
from vsl.camera.recording import Frame
from vsl.geometry import Pose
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


# ============================================================================ the filmed tutor

@dataclass(frozen=True)
class FilmParams:
    """How the simulated camera films the tutor: its frame rate, noise and flicker, and how long
    (in frames, drawn between the two numbers) each part of a motion takes."""

    fps: float = 10.0
    noise_sigma: float = 2.0  # grey levels
    flicker: float = 0.015  # the light's gain varies this much from frame to frame
    reach: tuple[int, int] = (5, 7)  # from outside the view down to the object
    pause: tuple[int, int] = (4, 5)  # at the grasp and at the release
    carry: tuple[int, int] = (5, 7)
    leave: tuple[int, int] = (4, 6)
    still: tuple[int, int] = (4, 5)  # the table still between motions
    lower: int = 2  # up from the grasp, down to the place


class FilmCamera:
    """The scene's camera as a video camera: each frame with its own sensor noise (a window at a
    random place in a larger bank of noise, for speed) and a flicker of the light."""

    MARGIN = 64

    def __init__(self, scene: Scene, rng: np.random.Generator, params: FilmParams):
        self.scene, self.rng, self.params = scene, rng, params
        h, w, m = scene.camera.height, scene.camera.width, self.MARGIN
        bank = params.noise_sigma * rng.standard_normal((h + m, w + m, 3), dtype=np.float32)
        self.noise = np.clip(np.round(bank), -127, 127).astype(np.int8)
        self.count = 0

    def frame(self) -> Frame:
        snap = self.scene.observe()
        h, w = snap.rgb.shape[:2]
        dy, dx = (int(v) for v in self.rng.integers(0, self.MARGIN, 2))
        noisy = snap.rgb.astype(np.int16)
        noisy += self.noise[dy:dy + h, dx:dx + w]
        np.maximum(noisy, 0, out=noisy)
        gain = 1.0 + self.params.flicker * float(self.rng.uniform(-1, 1))
        rgb = cv2.convertScaleAbs(noisy, alpha=gain)  # gain, rounded, at most 255
        k, self.count = self.count, self.count + 1
        return Frame(k, k / self.params.fps, rgb, snap.depth)


def _span(rng: np.random.Generator, bounds: tuple[int, int]) -> int:
    return int(rng.integers(bounds[0], bounds[1] + 1))


def _short_way(start: float, end: float) -> float:
    """``end`` moved by whole turns to within half a turn of ``start``."""
    return end + 2 * math.pi * round((start - end) / (2 * math.pi))


def filmed_move(scene: Scene, hand: TutorHand, name: str, target: Pose, release: Callable[[], None],
                rng: np.random.Generator, params: FilmParams, held: bool = False) -> Iterator[None]:
    """The tutor's hand moves ``name`` to ``target``, one frame a step: it reaches in from outside
    the view, pauses at the grasp, lifts and carries the object (turning it), lowers it, lets go
    (``release`` puts the object down for good), pauses and leaves; with ``held``, the object is
    in the hand from the start (handed over from outside the view). Yields after each pose of
    the hand and the object, for a frame to be taken."""
    if held:  # in the hand, outside the view, on the way to the target
        out = hand.outside(target.x, target.y)
        scene.set_pose(name, Pose(out.x, out.y, out.z - 0.016 - scene.bodies[name].shape.height / 2, target.yaw))
        hand.put(out)
    start = scene.pose(name)
    half = scene.bodies[name].shape.height / 2
    grip = 0.016  # the palm's centre above the object's top
    top = start.z + half
    carry_top = max(top, target.z + half) + 0.05
    yaw1 = _short_way(start.yaw, target.yaw)

    def glide(a: HandPose, b: HandPose, n: int, carrying: bool = False) -> Iterator[None]:
        for t in 0.5 - 0.5 * np.cos(math.pi * np.linspace(0, 1, n + 1)[1:]):
            pose = HandPose(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.z + t * (b.z - a.z),
                            hand.heading_to(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)))
            hand.put(pose)
            if carrying:
                s = float(np.hypot(pose.x - start.x, pose.y - start.y) / max(np.hypot(target.x - start.x,
                                                                                       target.y - start.y), 1e-6))
                yaw = start.yaw + min(1.0, s) * (yaw1 - start.yaw)
                scene.set_pose(name, Pose(pose.x, pose.y, pose.z - grip - half, yaw))
            yield

    def at(x: float, y: float, z: float) -> HandPose:
        return HandPose(x, y, z, hand.heading_to(x, y))

    def hold(n: int) -> Iterator[None]:
        for _ in range(n):  # held quite still: to the camera, a still spell with the hand in view
            yield

    if not held:
        yield from glide(hand.outside(start.x, start.y), at(start.x, start.y, top + grip), _span(rng, params.reach))
        yield from hold(_span(rng, params.pause))
        yield from glide(hand.pose, at(start.x, start.y, carry_top + grip), params.lower, carrying=True)
    yield from glide(hand.pose, at(target.x, target.y, carry_top + grip), _span(rng, params.carry), carrying=True)
    yield from glide(hand.pose, at(target.x, target.y, target.z + half + grip + 0.002), params.lower, carrying=True)
    release()
    yield from hold(_span(rng, params.pause))
    yield from glide(hand.pose, hand.outside(target.x, target.y), _span(rng, params.leave))
    hand.park()
    yield


def film_demonstration(scene: Scene, task: TaskSpec, rng: np.random.Generator, params: FilmParams | None = None,
                       truth: list | None = None) -> Iterator[Frame]:
    """The tutor performs the task's demonstrated operations with a visible hand and arm while the
    camera films at ``params.fps``: the frames, one at a time (none is kept here). ``truth``, if
    given, receives each moved object's ground-truth poses, as :func:`record_demonstration`'s."""
    params = params or FilmParams()
    camera = FilmCamera(scene, rng, params)
    hand = TutorHand(scene.client)
    for _ in range(_span(rng, params.still)):
        yield camera.frame()
    for placement in task.demo_operations:
        before = scene.pose(placement.object)
        target = scene.target_pose(placement)
        for _ in filmed_move(scene, hand, placement.object, target, lambda p=placement: scene.apply(p), rng, params):
            yield camera.frame()
        if truth is not None:
            truth.append({"object": placement.object, "pre": before, "post": scene.pose(placement.object),
                          "symmetry": scene.bodies[placement.object].symmetry})
        for _ in range(_span(rng, params.still)):
            yield camera.frame()

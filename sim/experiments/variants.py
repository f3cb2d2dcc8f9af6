"""Named perturbations of a reproduction, usable from ``vsl run --variant NAME``.

A variant changes what the robot meets in reproduction, never what it was shown:
the camera moved (and recalibrated from the fiducials), other lighting, sensor noise.
One changes the sensor itself: ``colour-only``, a camera without depth (as the paper's),
for the demonstration as for the reproduction.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from sim.camera import CameraSpec
from vsl.errors import UsageError


@dataclass(frozen=True)
class Variant:
    name: str
    description: str
    camera_shift: tuple[float, float] = (0.0, 0.0)  # metres, target moved in x, y
    camera_turn_deg: tuple[float, float] = (0.0, 0.0)  # extra tilt, roll about the optical axis
    light_direction: tuple[float, float, float] | None = None
    ambient: float | None = None
    diffuse: float | None = None
    noise_sigma: float = 0.0  # grey levels of Gaussian noise added to every RGB image
    hide_first_object: bool = False  # the first operation's object is not on the table
    solved_operations: int = 0  # the tutor first performs this many demonstrated operations (-1: all, -2: half)
    undo_after: int = 0  # after the robot's step with this number the tutor puts the moved object back
    distractors: int = 0  # objects the task does not know, laid out at random on the free table
    depth: bool = True  # False: the camera gives colour only, in the demonstration and in reproduction

    def camera(self, base: CameraSpec) -> CameraSpec:
        cam = base
        if self.camera_shift != (0.0, 0.0) or self.camera_turn_deg != (0.0, 0.0):
            cam = cam.moved(dx=self.camera_shift[0], dy=self.camera_shift[1],
                            dtilt_deg=self.camera_turn_deg[0], droll_deg=self.camera_turn_deg[1])
        if self.light_direction is not None:
            cam = replace(cam, light_direction=self.light_direction)
        if self.ambient is not None:
            cam = replace(cam, ambient=self.ambient)
        if self.diffuse is not None:
            cam = replace(cam, diffuse=self.diffuse)
        return cam


VARIANTS: dict[str, Variant] = {v.name: v for v in (
    Variant("standard", "the task file's reproduction start"),
    Variant("camera-moved", "camera moved by 5 cm and turned by 5 degrees between demonstration and reproduction",
            camera_shift=(0.04, -0.03), camera_turn_deg=(2.0, 5.0)),
    Variant("lighting", "light from another direction, dimmer ambient and stronger diffuse light",
            light_direction=(-0.6, 0.5, 0.6), ambient=0.55, diffuse=0.6),
    Variant("noise", "Gaussian noise of 6 grey levels on every reproduction image", noise_sigma=6.0),
    Variant("midway", "a partly solved start: the tutor has already done the first half of the operations",
            solved_operations=-2),
    Variant("solved", "the start is already the goal", solved_operations=-1),
    Variant("intervention", "after the robot's first step the tutor puts the object it moved back where it was",
            undo_after=1),
    Variant("distractors", "three objects the demonstration never had lie about the table", distractors=3),
    Variant("object-missing", "the object of the first operation is not in the world (bad input)",
            hide_first_object=True),
    Variant("colour-only", "a colour camera without depth, in the demonstration and in reproduction", depth=False),
)}


def get_variant(name: str, task=None) -> Variant:
    """A named perturbation; ``task`` (a TaskSpec) adds the variants its file defines to the error."""
    try:
        return VARIANTS[name]
    except KeyError:
        own = [v.name for v in getattr(task, "variants", ())]
        raise UsageError(f"unknown variant {name!r} (known: {', '.join([*VARIANTS, *own])})") from None

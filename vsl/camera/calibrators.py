"""How the robot gets the calibration of an image: from fiducials it sees, from the printed
marker sheet every image shows (:class:`~vsl.camera.markers.MarkerCalibrator`), or a fixed one.

:func:`calibrator_for` is the one choice between them that every path makes: the
demonstration's images, a world photo for ``vsl pddl``, and reproduction's views."""

from __future__ import annotations

from dataclasses import dataclass, field

from vsl.camera.calibration import Calibration
from vsl.camera.fiducials import FiducialLayout, calibrate
from vsl.camera.markers import MarkerCalibrator
from vsl.errors import VslError
from vsl.records import Snapshot


@dataclass
class FiducialCalibrator:
    """Calibrates from the layout's markers in the first image (or in every image with ``every_view``)."""

    layout: FiducialLayout
    every_view: bool = False
    _current: Calibration | None = field(default=None, repr=False)

    def __call__(self, snapshot: Snapshot) -> Calibration:
        if self._current is None or self.every_view:
            self._current = calibrate(snapshot.rgb, self.layout, snapshot.intrinsics)
        return self._current


@dataclass(frozen=True)
class FixedCalibrator:
    """The camera does not move: use one calibration throughout."""

    calibration: Calibration

    def __call__(self, snapshot: Snapshot) -> Calibration:
        return self.calibration


def calibrator_for(layout: FiducialLayout | None, calibration: Calibration | None):
    """How to calibrate a new image of a task learned with ``calibration`` (its first image's)
    from markers ``layout``: from every image's markers, for a printed sheet (the camera may
    be held in a hand); from the fiducials of the first image, for the simulator's table; with
    ``calibration`` itself, without a layout."""
    intrinsics = calibration.intrinsics if calibration is not None else None
    if layout is not None and layout.sheet is not None:
        return MarkerCalibrator(layout, intrinsics)
    if layout is not None:
        return FiducialCalibrator(layout)
    if calibration is None:
        raise VslError("the learned task holds no calibration to reproduce with")
    return FixedCalibrator(calibration)

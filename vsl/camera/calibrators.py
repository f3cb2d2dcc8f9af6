"""How the robot gets its calibration during reproduction: from fiducials it sees, or a fixed one."""

from __future__ import annotations

from dataclasses import dataclass, field

from vsl.camera.calibration import Calibration
from vsl.camera.fiducials import FiducialLayout, calibrate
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

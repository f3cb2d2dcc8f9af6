"""The records every layer shares: what a camera frame holds and what the arm reports.

Below the camera layer, so that calibration, perception, learning and execution all speak
of one :class:`Snapshot` and one :class:`Intrinsics`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics of the camera, in pixels."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def to_dict(self) -> dict:
        return {"fx": self.fx, "fy": self.fy, "cx": self.cx, "cy": self.cy,
                "width": self.width, "height": self.height}

    @classmethod
    def from_dict(cls, d: dict) -> "Intrinsics":
        return cls(float(d["fx"]), float(d["fy"]), float(d["cx"]), float(d["cy"]),
                   int(d["width"]), int(d["height"]))


@dataclass(frozen=True)
class Snapshot:
    """One camera frame: RGB (H, W, 3) uint8 and, where the sensor has it, depth in metres."""

    rgb: np.ndarray
    depth: np.ndarray | None = None
    intrinsics: Intrinsics | None = None


class SnapshotLike(Protocol):
    """What reading a frame needs of it: a :class:`Snapshot`, or one read from files when asked
    for (:class:`vsl.learning.demonstration.StoredSnapshot`)."""

    @property
    def rgb(self) -> np.ndarray: ...

    @property
    def depth(self) -> np.ndarray | None: ...

    @property
    def intrinsics(self) -> Intrinsics | None: ...


@dataclass(frozen=True)
class ExecutionReport:
    """What the arm reports after a pick-and-place: success and, if not, why."""

    ok: bool
    reason: str = ""
    grasp_force: float = 0.0
    duration_s: float = 0.0
    details: dict = field(default_factory=dict)


__all__ = ["ExecutionReport", "Intrinsics", "Snapshot", "SnapshotLike"]

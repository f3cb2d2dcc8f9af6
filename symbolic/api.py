"""From a world image to PDDL in one call: :func:`pddl_for_image`."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from symbolic.bridge import problem_for
from symbolic.learn import SymbolicModel, domain_for
from symbolic.model import Problem
from symbolic.pddl import domain_text, problem_text, write_pddl
from symbolic.perceive import Perceived, perceive
from vsl.camera.calibration import Calibration
from vsl.camera.fiducials import calibrate
from vsl.camera.markers import calibrate_from_markers
from vsl.errors import VslError
from vsl.perception.view import TopView
from vsl.records import Snapshot
from vsl.settings import Settings


@dataclass(frozen=True, eq=False)
class PddlTexts:
    """The learned domain and the problem perceived in one image, as PDDL text."""

    domain: str
    problem: str
    perceived: Perceived  # what the robot saw: things, relations, what it missed or inferred
    model: SymbolicModel
    problem_record: Problem

    def write(self, folder: str | os.PathLike) -> tuple[Path, Path]:
        """Write ``domain.pddl`` and ``problem.pddl`` into ``folder`` (each atomically)."""
        return write_pddl(folder, domain_for(self.model.domain, self.problem_record), self.problem_record)


def calibration_for(model: SymbolicModel, rgb: np.ndarray, name: str = "the world image") -> Calibration:
    """The calibration of a new image: from the printed sheet's markers it shows (at least 4,
    else an error naming ``name``), or from the fiducials it shows, else the demonstration's."""
    base = model.calibration
    if model.fiducials is not None and model.fiducials.sheet is not None:
        return calibrate_from_markers(rgb, model.fiducials, intrinsics=base.intrinsics if base is not None else None,
                                      name=name)
    if model.fiducials is not None:
        try:  # the camera may have moved: recalibrate from the fiducials in the image
            return calibrate(rgb, model.fiducials, base.intrinsics if base is not None else None)
        except VslError:
            pass
    if base is None:
        raise VslError("the model holds no calibration and the image shows no known fiducials")
    return base


def pddl_for_image(model: SymbolicModel, rgb: np.ndarray, depth: np.ndarray | None = None,
                   calibration: Calibration | None = None, settings: Settings | None = None,
                   name: str = "the world image") -> PddlTexts:
    """The learned domain and the problem of the world in ``rgb`` (and, if given, ``depth`` in
    metres): what the robot perceives there is the initial state, the demonstrated goal
    (over the things seen) the goal. ``name`` names the image in a calibration error."""
    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise VslError(f"expected an RGB image (H, W, 3) of uint8, got {rgb.shape} {rgb.dtype}")
    if depth is not None and np.asarray(depth).shape != rgb.shape[:2]:
        raise VslError(f"depth {np.asarray(depth).shape} and image {rgb.shape[:2]} sizes differ")
    calibration = calibration or calibration_for(model, rgb, name)
    if model.canvas is None:
        raise VslError("the model holds no table canvas to perceive a world on (it was not learned from images)")
    view = TopView.from_snapshot(Snapshot(rgb, depth, calibration.intrinsics), calibration, model.canvas)
    seen = perceive(view, model, settings=settings)
    problem = problem_for(model, seen)
    domain = domain_for(model.domain, problem)
    return PddlTexts(domain_text(domain), problem_text(problem, domain=domain), seen, model, problem)


__all__ = ["PddlTexts", "calibration_for", "pddl_for_image"]

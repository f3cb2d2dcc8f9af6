"""Taking turns with a person: wait until the world changes, seen by image subtraction.

The robot is never told that the tutor has acted. It keeps looking, compares each new
view with the one it took after its own last action (:func:`vsl.perception.change.detect_changes`,
the same subtraction and thresholding that segments the demonstration), and takes its
turn once something changed and the world is still again. If nothing changes for
``max_looks`` looks, the tutor is taken to be done.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

from vsl.camera.calibration import Calibration
from vsl.camera.rectification import Canvas
from vsl.execution.world import World
from vsl.perception.change import Change, ChangeParams, detect_changes
from vsl.perception.view import TopView
from vsl.records import Snapshot

Calibrator = Callable[[Snapshot], Calibration]


@dataclass(frozen=True)
class WaitParams:
    max_looks: int = 12  # looks without a change before the robot stops waiting
    interval_s: float = 0.0  # pause between looks (a real camera and person need one)
    change: ChangeParams = field(default_factory=lambda: ChangeParams(min_area=6e-4))


@dataclass(frozen=True, eq=False)
class Turn:
    """What the robot saw when it was its turn: the view and what changed since its reference."""

    view: TopView
    change: Change
    looks: int  # how many looks it took
    seconds: float


def look(world: World, calibrator: Calibrator, canvas: Canvas) -> TopView:
    snap = world.observe()
    return TopView.from_snapshot(snap, calibrator(snap), canvas)


def wait_for_change(world: World, calibrator: Calibrator, canvas: Canvas, reference: TopView,
                    params: WaitParams | None = None) -> Turn | None:
    """Look until the world differs from ``reference`` and has stopped changing; None if
    nothing changed in ``params.max_looks`` looks."""
    params = params or WaitParams()
    t0 = time.perf_counter()
    for k in range(1, params.max_looks + 1):
        view = look(world, calibrator, canvas)
        change = detect_changes(reference, view, params.change)
        if change.regions:
            # the person may still be at it: take the turn once two looks agree
            while True:
                again = look(world, calibrator, canvas)
                if not detect_changes(view, again, params.change).regions:
                    break
                view = again
                k += 1
                if k > params.max_looks:
                    break
            return Turn(view, detect_changes(reference, view, params.change), k, time.perf_counter() - t0)
        if params.interval_s > 0:
            time.sleep(params.interval_s)
    return None


__all__ = ["Turn", "WaitParams", "look", "wait_for_change"]

"""Taking turns with a person: wait until the world changes, seen by image subtraction.

The robot is never told that the tutor has acted. It keeps looking, compares each new
view with the one it took after its own last action (:func:`vsl.perception.change.detect_changes`,
the same subtraction and thresholding that segments the demonstration), and takes its
turn once something changed and the world is still again. If nothing changes for
``max_looks`` looks, the tutor is taken to be done.

While the person's hand is in view the robot waits, however still the hand is: a look whose
camera frame differs from the reference's where it touches the image's border is the
tutor's hand and arm reaching in (:func:`vsl.camera.cutting.compare`, the same test that cuts
a filmed demonstration), and such looks do not count towards ``max_looks`` (up to
``max_tutor_looks`` of them).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Callable

from vsl.camera.calibration import Calibration
from vsl.camera.cutting import compare, glance
from vsl.camera.rectification import Canvas
from vsl.execution.world import World
from vsl.perception.change import Change, ChangeParams, detect_changes
from vsl.perception.view import TopView
from vsl.records import Snapshot

Calibrator = Callable[[Snapshot], Calibration]


@dataclass(frozen=True)
class WaitParams:
    max_looks: int = 12  # looks without a change before the robot stops waiting
    max_tutor_looks: int = 600  # looks with the person's hand in view before it stops waiting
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
    return replace(TopView.from_snapshot(snap, calibrator(snap), canvas), glance=glance(snap.rgb))


def tutor_in_view(reference: TopView, view: TopView) -> bool:
    """Whether ``view``'s camera frame shows, against ``reference``'s, something reaching in from
    the image's border (a person's hand and arm); False where either has no frame kept."""
    if reference.glance is None or view.glance is None or reference.glance.shape != view.glance.shape:
        return False
    return compare(reference.glance, view.glance).tutor


def wait_for_change(world: World, calibrator: Calibrator, canvas: Canvas, reference: TopView,
                    params: WaitParams | None = None) -> Turn | None:
    """Look until the world differs from ``reference``, no hand is in view and it has stopped
    changing; None if nothing changed in ``params.max_looks`` looks."""
    params = params or WaitParams()
    t0 = time.perf_counter()
    k = tutor = 0
    while k < params.max_looks and tutor <= params.max_tutor_looks:
        view = look(world, calibrator, canvas)
        if tutor_in_view(reference, view):
            tutor += 1
            continue
        k += 1
        change = detect_changes(reference, view, params.change)
        if change.regions:
            # the person may still be at it: take the turn once two looks agree, without a hand
            while k <= params.max_looks and tutor <= params.max_tutor_looks:
                again = look(world, calibrator, canvas)
                if tutor_in_view(reference, again):
                    tutor += 1
                elif not detect_changes(view, again, params.change).regions:
                    break
                else:
                    k += 1
                view = again
            if tutor_in_view(reference, view):
                return None
            return Turn(view, detect_changes(reference, view, params.change), k + tutor, time.perf_counter() - t0)
        if params.interval_s > 0:
            time.sleep(params.interval_s)
    return None


__all__ = ["Turn", "WaitParams", "look", "tutor_in_view", "wait_for_change"]

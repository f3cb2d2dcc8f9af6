"""Direct replay, Part II of Algorithm 4.7, as a policy of the one executive (:mod:`vsl.execution.executive`).

For each learned operation, in the demonstrated order (or, in classification mode, the
operation whose pre-pick observation matches the world best), the policy grounds the
operation in the current view (:func:`vsl.execution.grounding.ground`) and asks for its arm command.
Replay is open loop, as in the paper: it stops when the arm reports a failure or an
observation is not found, and otherwise goes on. After each step it still looks whether
the object now lies where it was meant to (the robot's belief, recorded beside the
ground truth).

The robot remembers where it has put things. An operation that in the demonstration took
an object no earlier operation had touched does not pick one of those (a roof already on
its house looks like any other roof); one that moved an object again may.

When taking turns, operations whose object the robot finds at its place after the
person's turn were done by the person and are skipped. The place is then looked for
without its own footprint (:func:`occupied`): the demonstration showed it empty, and
where the person has played the object covers it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable, Iterable, Protocol

import numpy as np

from vsl.execution.executive import Act, Decision, Done, Intent, Stuck, xy
from vsl.execution.grounding import GraspParams, GroundedAction, ground
from vsl.learning.task import LearnedOperation, LearnedTask, Observation
from vsl.perception.candidates import Candidate
from vsl.perception.footprints import dilate
from vsl.perception.homography import apply
from vsl.perception.matching import (
    Match,
    MatchParams,
    NotFoundError,
    candidate_height,
    find_all,
    find_best_match,
    frame_centre,
)
from vsl.perception.view import TopView
from vsl.records import ExecutionReport
from vsl.tolerances import Tolerances


class ReplaySettings(Protocol):
    """What replay takes of :class:`vsl.settings.Settings` (which satisfies it)."""

    @property
    def match(self) -> MatchParams: ...

    @property
    def grasp(self) -> GraspParams: ...

    @property
    def tolerances(self) -> Tolerances: ...


@dataclass(frozen=True)
class _Defaults:
    match: MatchParams = field(default_factory=MatchParams)
    grasp: GraspParams = field(default_factory=GraspParams)
    tolerances: Tolerances = field(default_factory=Tolerances)


@dataclass
class DirectReplay:
    """Replay ``learned`` operation by operation (see the module docstring)."""

    learned: LearnedTask
    settings: ReplaySettings = field(default_factory=_Defaults)
    classify: bool = False  # take the pending operation whose object the view shows best, not the next one
    mode: str = "direct"

    def __post_init__(self) -> None:
        self.canvas = self.learned.canvas
        self.match, self.grasp, self.tolerances = self.settings.match, self.settings.grasp, self.settings.tolerances
        self.start(None, "none")

    # -- the policy -------------------------------------------------------------------------
    def start(self, view: TopView | None, turns: str) -> None:
        """A new run: every learned operation pending again."""
        self._pending: list[LearnedOperation] = list(self.learned.operations)
        self._placed: dict[int, np.ndarray] = {}  # operation -> where the robot put its object (x, y, top)
        self._tutor_ops: list[int] = []
        self._stopped = ""
        self._turns = turns

    def turn(self, before: TopView, after: TopView) -> None:
        after.features()
        for op in [o for o in self._pending if self._done_already(o, after)]:
            self._pending.remove(op)
            self._tutor_ops.append(op.index)

    def decide(self, view: TopView) -> Decision:
        if self._stopped:
            return Done(False, self._stopped)
        if not self._pending:
            return Done(True)
        view.features()
        placed = tuple(self._placed.values())
        pick: Match | None = None
        if self.classify:
            try:
                op, pick = self._classify(view, placed)
            except NotFoundError as e:
                return Stuck("classification", str(e), final=self._turns != "alternate")
        else:
            op = self._pending[0]
        self._pending.remove(op)
        again = self.learned.picked_from(op, self.tolerances)
        if again is not None:
            self._placed.pop(again, None)
        try:
            g = ground(op, view, self.match, self.grasp, pick_match=pick, placed=tuple(self._placed.values()),
                       consistent=company(op, self.learned, self._placed) if self.match.adaptive else None)
        except NotFoundError as e:
            self._pending.insert(0, op)  # not done: the run ends with it pending
            self._stopped = str(e)
            return Stuck(op.name, str(e), final=True, operation=op.index, missing=e.observation)
        intent = Intent(f"the object of operation {op.index}", xy(g.pick_match.point), "place", "table",
                        xy(g.place_match.point), (op.index,), op.index)
        return Act(op.name, g.command, intent, details=g.to_dict(), grounding=g)

    def believe(self, act: Act, report: ExecutionReport, view: TopView) -> tuple[bool, str]:
        g: GroundedAction = act.grounding
        if not report.ok:
            self._stopped = f"stopped: {act.label} failed ({report.reason})"
            return False, report.reason
        target = np.array([g.target_pose.x, g.target_pose.y, g.target_pose.z])
        self._placed[g.operation] = target
        op = self.learned.operations[g.operation - 1]
        if self._seen_at(view, op, target):
            return True, ""
        return False, f"the object of {op.name} is not seen at its place"

    def concluded(self, view: TopView) -> tuple[bool, str]:
        if self._pending:
            return False, self._stopped or f"{len(self._pending)} operation(s) not done"
        return not self._stopped, self._stopped

    def remaining(self) -> int:
        return len(self._pending)

    def record(self) -> dict:
        return {"tutor_operations": list(self._tutor_ops)}

    # -- looking ------------------------------------------------------------------------------
    def _seen_at(self, view: TopView, op: LearnedOperation, target: np.ndarray) -> bool:
        """Whether something that looks like ``op``'s object lies at ``target`` (x, y, top) in ``view``."""
        tol = self.tolerances
        seen = op.pre_observation
        if view.height is None:  # without depth the object's top is looked for where it was put
            seen = replace(seen, world_plane=float(target[2]))
        for c in find_all(view, seen, self.match, self.tolerances, few=True):
            if np.linalg.norm(apply(c.transform, op.pre_observation.anchor) - target[:2]) >= tol.same_place:
                continue
            if view.height is None or abs(candidate_height(view, c, op.pre_observation.anchor) - target[2]) \
                    < tol.same_height:
                return True
        return False

    def _done_already(self, op: LearnedOperation, view: TopView) -> bool:
        """Whether ``op``'s object is already at its place in ``view`` (someone else did it)."""
        try:
            obj = find_best_match(view, op.pre_observation, self.match, what=f"{op.name}: the object",
                                  avoid=tuple(self._placed.values()), tol=self.tolerances)
            place = find_best_match(view, occupied(op, self.match.occupied_margin_px), self.match,
                                    what=f"{op.name}: the place", tol=self.tolerances)
        except NotFoundError:
            return False
        return bool(np.linalg.norm(obj.point - place.point) < self.tolerances.same_place)

    def _classify(self, view: TopView, placed: Iterable[np.ndarray]) -> tuple[LearnedOperation, Match]:
        """The pending operation whose object the view shows best (section 4.5.2, animals versus machines)."""
        best: tuple[float, LearnedOperation, Match] | None = None
        for op in self._pending:
            try:
                m = find_best_match(view, op.pre_observation, self.match, what=f"{op.name}: the object to pick",
                                    avoid=tuple(placed), tol=self.tolerances)
            except NotFoundError:
                continue
            if best is None or m.candidate.score > best[0]:
                best = (m.candidate.score, op, m)
        if best is None:
            raise NotFoundError("classification: none of the learned objects is in view")
        return best[1], best[2]


COMPANY_REACH = 0.75  # a placement this many smallest frames from a place's reference is beside it ...
COMPANY_FAR = 1.5  # ... and one this many times farther is not; between the two, nothing is said


def company(op: LearnedOperation, learned: LearnedTask, placed: dict[int, np.ndarray]
            ) -> Callable[[Candidate], bool] | None:
    """Which of the things the robot has put in place lie beside a candidate for ``op``'s place
    reference must be those that lay beside the reference when the tutor put ``op``'s object:
    replay repeats the demonstration's order, so each of the robot's placements (operation ->
    (x, y, top), ``placed``) stands for the tutor's. A reference that had no roof beside it in the
    demonstration is not the look-alike that holds the roof the robot has just put down, however
    alike the two look in frames that take in unrelated things. A placement beside the reference
    in one and far from it in the other (beyond :data:`COMPANY_FAR` reaches) disagrees; in between
    nothing is said, so that a small shift at the edge of the reach does not. None where nothing
    can be said (no reference features, nothing placed yet). Direct replay asks it only with the
    adaptive frame on: without (``--fixed-frame``) it is the paper's fixed search frame, alone."""
    obs = op.post_observation
    if not len(obs.core) or not placed:
        return None
    centre = frame_centre(obs)  # the middle of the reference's features
    reach = COMPANY_REACH * obs.min_frame
    there = {o.index: float(np.linalg.norm(o.place.centre - centre)) for o in learned.operations if o.index in placed}

    def agrees(c: Candidate) -> bool:
        here = apply(c.transform, centre)
        for j, demo in there.items():
            world = float(np.linalg.norm(np.asarray(placed[j][:2]) - here))
            if min(demo, world) < reach and max(demo, world) > COMPANY_FAR * reach:
                return False
        return True
    return agrees


def occupied(op: LearnedOperation, margin_px: int) -> Observation:
    """``op``'s place observation for a world in which the place may already hold the object: the
    place itself (where the object lay after the operation in the demonstration, grown by
    ``margin_px``) is left out of the comparison. The demonstration showed it empty; a world where
    someone has done the operation shows the object there, and a place compared with what is on it
    looks more like any empty spot beside a look-alike reference than like itself."""
    obs = op.post_observation
    there = dilate(op.place_region.mask, margin_px)
    return replace(obs, exclude=there if obs.exclude is None else obs.exclude | there)


__all__ = ["DirectReplay", "occupied"]

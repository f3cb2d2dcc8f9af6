"""Typed records of finished episodes, as a study keeps them (one JSON object a line in
``episodes.jsonl``) and as its tables, charts and pictures read them.

An episode is written once, by :meth:`sim.experiments.episode.Episode.to_dict`; everything that
reads one back (the summary, the report, the charts, the pictures, ``vsl run``'s lines) reads an
:class:`EpisodeRecord` made by :meth:`EpisodeRecord.from_dict`, with named, typed fields, not the
dict's string keys. The JSON stays as it was written (:attr:`EpisodeRecord.data`), so a record
read and written again loses nothing, and a field an older study lacks reads as its default.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping


def _f(d: Mapping, key: str, default: float = 0.0) -> float:
    v = d.get(key, default)
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else default


def _i(d: Mapping, key: str, default: int = 0) -> int:
    v = d.get(key, default)
    return int(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else default


def _s(d: Mapping, key: str, default: str = "") -> str:
    v = d.get(key, default)
    return v if isinstance(v, str) else default


def _m(d: Mapping, key: str) -> Mapping:
    v = d.get(key)
    return v if isinstance(v, Mapping) else {}


def _l(d: Mapping, key: str) -> list:
    v = d.get(key)
    return v if isinstance(v, list) else []


@dataclass(frozen=True)
class StepRecord:
    """One robot step: what it did, what it believed, and what ground truth says of it."""

    index: int
    label: str
    operation: int
    executed: bool
    believed: bool
    succeeded: bool  # on ground truth
    reason: str = ""  # the robot's own, if it doubted or failed
    truth_reason: str = ""  # ground truth's, if the step failed
    replanned_after: bool = False
    moved: str | None = None  # the body that moved (ground truth)
    support: str | None = None  # what it ended on
    position_error_mm: float | None = None
    yaw_error_deg: float | None = None
    perception_s: float = 0.0
    execution_s: float = 0.0
    command: Mapping | None = None  # the pick and place poses (:meth:`vsl.geometry.Pose.to_dict`), if executed

    @property
    def why(self) -> str:
        return self.truth_reason or self.reason

    @classmethod
    def from_dict(cls, d: Mapping) -> "StepRecord":
        truth = _m(d, "truth")
        err = truth.get("position_error_mm")
        yaw = truth.get("yaw_error_deg")
        command = d.get("command")
        return cls(_i(d, "step"), _s(d, "label"), _i(d, "operation"), bool(d.get("executed")),
                   bool(d.get("believed")), bool(d.get("succeeded")), _s(d, "reason"), _s(d, "truth_reason"),
                   bool(d.get("replanned_after")), truth.get("moved"), truth.get("support"),
                   float(err) if isinstance(err, (int, float)) else None,
                   float(yaw) if isinstance(yaw, (int, float)) else None,
                   _f(d, "perception_s"), _f(d, "execution_s"), command if isinstance(command, Mapping) else None)


@dataclass(frozen=True)
class RelationRecord:
    """One success relation of the task, on ground truth at the end."""

    relation: str
    object: str
    reference: str
    holds: bool
    why: str = ""

    @classmethod
    def from_dict(cls, d: Mapping) -> "RelationRecord":
        return cls(_s(d, "relation"), _s(d, "object"), _s(d, "reference"), bool(d.get("holds")), _s(d, "why"))


@dataclass(frozen=True)
class GoalFactRecord:
    """One fact of an edited goal: holds on ground truth, fails, or (None) is left to the belief."""

    fact: tuple[str, ...]
    holds: bool | None
    why: str = ""

    @classmethod
    def from_dict(cls, d: Mapping) -> "GoalFactRecord":
        holds = d.get("holds")
        return cls(tuple(str(x) for x in _l(d, "fact")), holds if isinstance(holds, bool) else None, _s(d, "why"))


@dataclass(frozen=True)
class PlanRecord:
    planner: str
    status: str
    length: int
    seconds: float
    actions: tuple[str, ...]

    @classmethod
    def from_dict(cls, d: Mapping) -> "PlanRecord":
        return cls(_s(d, "planner"), _s(d, "status"), _i(d, "length"), _f(d, "seconds"),
                   tuple(str(a) for a in _l(d, "actions")))


@dataclass(frozen=True)
class TutorMoveRecord:
    after: int
    object: str
    support: str

    @classmethod
    def from_dict(cls, d: Mapping) -> "TutorMoveRecord":
        return cls(_i(d, "after"), _s(d, "object"), _s(d, "support"))


@dataclass(frozen=True)
class EpisodeRecord:
    """One finished episode (or one that broke: ``error``), as a study keeps it."""

    task: str
    mode: str
    seed: int
    variant: str
    planner: str  # the symbolic planner; "" for direct replay
    success: bool  # on ground truth
    steps: tuple[StepRecord, ...] = ()
    relations: tuple[RelationRecord, ...] = ()
    exercised: tuple[str, ...] | None = None  # the capabilities of Table 4.1 it put to the test
    tutor: tuple[TutorMoveRecord, ...] = ()  # what the tutor did during reproduction
    believed_done: bool = False
    message: str = ""  # why the robot stopped, if it did
    plans: tuple[PlanRecord, ...] = ()
    replans: int | None = None  # symbolic mode
    planning_s: float = 0.0
    waits: int = 0
    tutor_operations: tuple[int, ...] = ()  # operations the robot saw the tutor do
    pddl: tuple[str, ...] = ()
    wall_s: float = 0.0
    learning_s: float = 0.0
    reproduction_s: float = 0.0
    edited_goal: tuple[GoalFactRecord, ...] | None = None
    error: str | None = None  # the episode broke: why
    key: str = ""
    settings: Mapping | None = None
    versions: Mapping | None = None
    data: Mapping = field(default_factory=dict, repr=False, compare=False)  # the JSON as written

    @property
    def steps_succeeded(self) -> int:
        return sum(s.succeeded for s in self.steps)

    @classmethod
    def from_dict(cls, d: Mapping) -> "EpisodeRecord":
        """The record of an episode's JSON (:meth:`sim.experiments.episode.Episode.to_dict`, or a
        broken one's); keys an older study lacks read as their defaults."""
        rep, timings = _m(d, "reproduction"), _m(d, "timings")
        mode = _s(d, "mode")
        planner = _s(d, "planner") or _s(_m(_m(d, "settings"), "planning"), "planner")
        replans = rep.get("replans")
        edited = d.get("edited_goal")
        exercised = d.get("exercised")
        return cls(
            task=_s(d, "task"), mode=mode, seed=_i(d, "seed"), variant=_s(d, "variant", "standard"),
            planner=planner if mode == "symbolic" else "", success=bool(d.get("success")),
            steps=tuple(StepRecord.from_dict(s) for s in _l(d, "operations") if isinstance(s, Mapping)),
            relations=tuple(RelationRecord.from_dict(r) for r in _l(_m(d, "score"), "relations")
                            if isinstance(r, Mapping)),
            exercised=tuple(exercised) if isinstance(exercised, list) else None,
            tutor=tuple(TutorMoveRecord.from_dict(t) for t in _l(d, "tutor") if isinstance(t, Mapping)),
            believed_done=bool(rep.get("believed_done")), message=_s(rep, "message"),
            plans=tuple(PlanRecord.from_dict(p) for p in _l(rep, "plans") if isinstance(p, Mapping)),
            replans=int(replans) if isinstance(replans, int) else None, planning_s=_f(rep, "planning_s"),
            waits=_i(rep, "waits"), tutor_operations=tuple(int(x) for x in _l(rep, "tutor_operations")),
            pddl=tuple(str(x) for x in _l(rep, "pddl")),
            wall_s=_f(timings, "wall_s"), learning_s=_f(timings, "learning_s"),
            reproduction_s=_f(timings, "reproduction_s"),
            edited_goal=(tuple(GoalFactRecord.from_dict(c) for c in edited if isinstance(c, Mapping))
                         if isinstance(edited, list) else None),
            error=d["error"] if isinstance(d.get("error"), str) else None, key=_s(d, "key"),
            settings=d.get("settings") if isinstance(d.get("settings"), Mapping) else None,
            versions=d.get("versions") if isinstance(d.get("versions"), Mapping) else None,
            data=d)

    def to_dict(self) -> dict[str, Any]:
        """The episode's JSON, as it was written."""
        return dict(self.data)


def records(episodes) -> list[EpisodeRecord]:
    """Records of episodes given as records or as their JSON."""
    return [e if isinstance(e, EpisodeRecord) else EpisodeRecord.from_dict(e) for e in episodes]


__all__ = ["EpisodeRecord", "GoalFactRecord", "PlanRecord", "RelationRecord", "StepRecord", "TutorMoveRecord",
           "records"]

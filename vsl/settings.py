"""Every setting of a run in one record: :class:`Settings`.

An episode carries one :class:`Settings`; each part goes to the piece of the pipeline it
tunes (matching, learning, grasping, waiting for a turn, the executive, planning, the
symbolic relations) and the shared :class:`~vsl.tolerances.Tolerances` are named once.
Settings are plain numbers and names, written to and read from JSON by
:meth:`Settings.to_dict` and :meth:`Settings.from_dict` (unknown keys are refused).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from vsl.errors import VslError
from vsl.execution.executive import ExecutiveParams
from vsl.execution.grounding import GraspParams
from vsl.execution.interaction import WaitParams
from vsl.learning.landmarks import LandmarkParams
from vsl.learning.task import LearnParams
from vsl.perception.change import ChangeParams
from vsl.perception.matching import MatchParams
from vsl.tolerances import Tolerances


@dataclass(frozen=True)
class PlanningParams:
    """How the symbolic policy plans: which planner, for how long, how often it may replan."""

    planner: str = "fast-downward-opt"
    timeout: float = 20.0  # seconds for one planner call
    max_replans: int = 3


@dataclass(frozen=True)
class RelationParams:
    """When perceived things stand in a relation (``on``, a learned placement) in the symbolic model."""

    z_tol: float = 0.008  # a thing rests on another if its bottom is this close to the other's top (m)
    xy_tol: float = 0.02  # ... and its centre this close to where the relation puts it (m)
    yaw_tol: float = math.radians(15.0)  # ... and turned this close to it
    size_margin: float = 0.9  # a support must be at least this share of its load's size
    support_below: float = 0.003  # a support's top is at least this far below its load's top (m)
    support_margin: float = 0.005  # a load's centre lies within its support's outline grown by this (m)
    slot_overlap: float = 0.01  # something overlapping a slot by more than this takes it (m)


@dataclass(frozen=True)
class TypingParams:
    """How learned objects and landmarks get their types and names (:mod:`symbolic.instances`)."""

    object_size_tol: float = 0.008  # two objects of one type differ in length and width by at most this (m)
    landmark_size_tol: float = 0.015  # ... two landmarks of one type
    pad_length: float = 0.11  # a landmark at least this long is a "pad", else a "marker" (m)
    bar_aspect: float = 1.35  # an object this many times longer than wide is a "bar", else a "block"
    face_ratio: float = 0.6  # two moved objects are look-alikes if the features of their faces match each other in
    #                          place at least this share as often as each face's match itself after it was moved
    face_features: int = 8  # faces with fewer features than this are too plain to tell apart by pattern


@dataclass(frozen=True)
class PerceptionParams:
    """How the symbolic state is perceived in a view (:mod:`symbolic.perceive`, :mod:`symbolic.unseen`)."""

    duplicate_ratio: float = 0.6  # two finds of one type closer than this share of its width are one thing
    known_length_tol: float = 0.012  # what shows under others is a learned object this close in length (m) ...
    known_width_tol: float = 0.01  # ... and in width (m)
    max_rounds: int = 12  # at most this many things found under others, one a round
    unseen_min_area: float = 1.2e-4  # unexplained surface smaller than this is noise (m^2)
    unseen_level_tol: float = 0.003  # points this close in height are one level (m)
    level_step: float = 0.002  # levels are looked at in steps of this (m)
    explained_margin: float = 0.004  # a perceived thing explains the surface this far beyond its outline and top (m)
    piece_ratio: float = 0.15  # pieces smaller than this share of the noise area are dropped
    longest_factor: float = 1.3  # an unseen object is at most this many times the longest learned one
    min_width: float = 0.02  # ... and at least this wide (m)
    resting_gap: float = 0.005  # a thing whose bottom is this close to a level rests on it (m)
    cover_ratio: float = 0.2  # ... if at least this share of the level's points lie under it
    next_level_radius: float = 0.02  # one object seen at the next level down lies this close (m)
    unseen_size_tol: float = 0.01  # an unseen object keeps its name from before if this close in size (m)
    family_width_tol: float = 0.008  # an unseen object joins a stack of members this close in width (m)
    flat_landmark: float = 0.0015  # a landmark at least this high can be inferred under what rests on it (m)
    vacated_ratio: float = 0.25  # a thing seen before has left its place if this share of it is seen below its top


@dataclass(frozen=True)
class Settings:
    match: MatchParams = field(default_factory=MatchParams)
    learn: LearnParams = field(default_factory=LearnParams)
    landmarks: LandmarkParams = field(default_factory=LandmarkParams)
    grasp: GraspParams = field(default_factory=GraspParams)
    wait: WaitParams = field(default_factory=WaitParams)
    executive: ExecutiveParams = field(default_factory=ExecutiveParams)
    planning: PlanningParams = field(default_factory=PlanningParams)
    relations: RelationParams = field(default_factory=RelationParams)
    typing: TypingParams = field(default_factory=TypingParams)
    perception: PerceptionParams = field(default_factory=PerceptionParams)
    tolerances: Tolerances = field(default_factory=Tolerances)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Any, where: str = "settings") -> "Settings":
        """Settings from (part of) :meth:`to_dict`'s output; what is left out keeps its default."""
        return _build(cls, data, where)

    def replace(self, **parts: Any) -> "Settings":
        return dataclasses.replace(self, **parts)


def _build(kind: type, data: Any, where: str):
    if not isinstance(data, dict):
        raise VslError(f"{where}: expected a mapping, got {type(data).__name__}")
    fields = {f.name: f for f in dataclasses.fields(kind)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise VslError(f"{where}: unknown setting(s) {', '.join(unknown)} (known: {', '.join(fields)})")
    values = {}
    defaults = kind()
    for name, value in data.items():
        current = getattr(defaults, name)
        here = f"{where}.{name}"
        if dataclasses.is_dataclass(current):
            values[name] = _build(type(current), value, here)
        elif isinstance(current, bool):
            if not isinstance(value, bool):
                raise VslError(f"{here}: expected true or false, got {value!r}")
            values[name] = value
        elif isinstance(current, int):
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise VslError(f"{here}: expected a whole number of at least 0, got {value!r}")
            values[name] = value
        elif isinstance(current, float):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise VslError(f"{here}: expected a finite number, got {value!r}")
            values[name] = float(value)
        elif isinstance(current, str):
            if not isinstance(value, str):
                raise VslError(f"{here}: expected a name, got {value!r}")
            values[name] = value
        else:
            values[name] = value
    return kind(**values)


__all__ = ["ChangeParams", "ExecutiveParams", "GraspParams", "LandmarkParams", "LearnParams", "MatchParams", "PerceptionParams", "PlanningParams",
           "RelationParams", "Settings", "Tolerances", "TypingParams", "WaitParams"]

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

from vsl.change import ChangeParams
from vsl.errors import VslError
from vsl.executive import ExecutiveParams
from vsl.grounding import GraspParams
from vsl.interaction import WaitParams
from vsl.learning import LearnParams
from vsl.matching import MatchParams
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


@dataclass(frozen=True)
class Settings:
    match: MatchParams = field(default_factory=MatchParams)
    learn: LearnParams = field(default_factory=LearnParams)
    grasp: GraspParams = field(default_factory=GraspParams)
    wait: WaitParams = field(default_factory=WaitParams)
    executive: ExecutiveParams = field(default_factory=ExecutiveParams)
    planning: PlanningParams = field(default_factory=PlanningParams)
    relations: RelationParams = field(default_factory=RelationParams)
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
        elif isinstance(current, (int, float)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise VslError(f"{here}: expected a finite number, got {value!r}")
            values[name] = type(current)(value) if isinstance(current, float) or float(value).is_integer() else value
        elif isinstance(current, str):
            if not isinstance(value, str):
                raise VslError(f"{here}: expected a name, got {value!r}")
            values[name] = value
        else:
            values[name] = value
    return kind(**values)


__all__ = ["ChangeParams", "ExecutiveParams", "GraspParams", "LearnParams", "MatchParams", "PlanningParams",
           "RelationParams", "Settings", "Tolerances", "WaitParams"]

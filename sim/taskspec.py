"""The typed records of a task: shapes, bodies, placements, samples, the tutor's part,
variants, success relations and scoring tolerances.

:class:`TaskSpec` holds one task; :mod:`sim.taskfile` reads it from a TOML task file.
Lengths are in metres and angles in radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.textures import Look

TABLE_SIZE = (1.4, 1.1)  # the table's length (x) and width (y), metres; its centre is the origin
CAPABILITIES = ("relative-positioning", "absolute-positioning", "classification",
                "turn-taking", "user-intervention")
RELATIONS = ("on", "near")


@dataclass(frozen=True)
class Shape:
    polygon: np.ndarray  # (N, 2) counter-clockwise footprint in the body frame
    height: float
    is_box: bool

    @property
    def extent(self) -> tuple[float, float]:
        span = self.polygon.max(0) - self.polygon.min(0)
        return float(span[0]), float(span[1])


@dataclass(frozen=True)
class LandmarkSpec:
    name: str
    shape: Shape
    look: Look
    pose: tuple[float, float, float]  # x, y, yaw (rad)
    solid: bool
    dynamic: bool


@dataclass(frozen=True)
class ObjectSpec:
    name: str
    shape: Shape
    look: Look
    mass: float
    symmetry: float  # yaw period in radians


@dataclass(frozen=True)
class Placement:
    """Put ``object`` on ``on``, near ``near`` with ``offset``, or at an absolute pose ``at``."""

    object: str
    on: str | None = None
    near: str | None = None
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)  # dx, dy (m), dyaw (rad) in the reference frame
    at: tuple[float, float, float] | None = None  # x, y, yaw (rad)


@dataclass(frozen=True)
class Sample:
    """Draw poses for ``names`` uniformly in ``region`` without overlap."""

    names: tuple[str, ...]
    region: tuple[float, float, float, float]
    yaw: tuple[float, float]  # radians
    gap: float


TURNS = ("none", "tutor-first", "alternate")


@dataclass(frozen=True)
class TutorMove:
    """What the tutor does during reproduction: ``placement``, once the robot has taken
    ``after`` turns (0: before the robot's first). The robot is not told; it sees it."""

    after: int
    placement: "Placement | Sample"  # a sample puts the objects at random poses in its region


@dataclass(frozen=True)
class Interaction:
    """How the tutor takes part in a reproduction.

    ``turns``: "none" (the robot works alone), "tutor-first" (the robot waits until the
    tutor has acted, then carries on alone) or "alternate" (before each of its turns the
    robot waits until the world changes, then takes one action). ``hidden`` objects are
    off the table at the start; a tutor move brings them in.
    """

    turns: str = "none"
    tutor: tuple[TutorMove, ...] = ()
    hidden: tuple[str, ...] = ()
    classify: bool = False  # the robot classifies what it sees instead of following the demonstrated order


@dataclass(frozen=True)
class TaskVariant:
    """A variant defined by the task file: another interaction, and the success it is judged by."""

    name: str
    description: str
    interaction: Interaction
    success: tuple["SuccessRelation", ...] = ()  # empty: the task's own
    start: tuple["Placement | Sample", ...] = ()  # empty: the task's reproduction start


@dataclass(frozen=True)
class SuccessRelation:
    relation: str
    object: str
    reference: str
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Scoring:
    xy_tol: float = 0.015
    yaw_tol: float = math.radians(8.0)
    z_tol: float = 0.006


@dataclass(frozen=True)
class TaskSpec:
    """One task, as its task file says (:mod:`sim.taskfile`; docs/task-files.md): the scene
    (landmarks and objects with their shapes and looks), the tutor's demonstration (its start and
    operations), how a reproduction start is drawn, the success relations that ground truth
    judges, the look-alike groups, what the tutor does during reproduction, and the task's own
    variants. Lengths in metres, angles in radians (the file's degrees converted)."""

    name: str
    description: str
    capabilities: tuple[str, ...]
    landmarks: tuple[LandmarkSpec, ...]
    objects: tuple[ObjectSpec, ...]
    demo_start: tuple[Placement | Sample, ...]
    demo_operations: tuple[Placement, ...]
    repro_start: tuple[Placement | Sample, ...]
    success: tuple[SuccessRelation, ...]
    scoring: Scoring
    source: str
    interchangeable: tuple[tuple[str, ...], ...] = ()  # groups of look-alike bodies, any of which will do
    interaction: Interaction = Interaction()
    variants: tuple[TaskVariant, ...] = ()

    def variant(self, name: str) -> TaskVariant | None:
        return next((v for v in self.variants if v.name == name), None)

    def group_of(self, name: str) -> tuple[str, ...]:
        for g in self.interchangeable:
            if name in g:
                return g
        return (name,)

    def body_names(self) -> list[str]:
        return [b.name for b in self.landmarks] + [o.name for o in self.objects]

    def object(self, name: str) -> ObjectSpec:
        for o in self.objects:
            if o.name == name:
                return o
        raise KeyError(name)

    def landmark(self, name: str) -> LandmarkSpec:
        for b in self.landmarks:
            if b.name == name:
                return b
        raise KeyError(name)

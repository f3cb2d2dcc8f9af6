"""A task file tried in the simulator (``vsl check --demonstrate``): the tutor performs the
demonstration as episode seed N lays it out, ground truth judges whether it ends in the task's
own success, and every reproduction start (the task's, and each variant's own) is laid out
as that seed lays it out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.experiments.episode import EpisodeConfig, demonstrated_score, resolve
from sim.scoring import TaskScore
from sim.taskspec import TaskSpec
from sim.world import SimWorld
from vsl.errors import VslError


@dataclass(frozen=True)
class TaskTrial:
    """What the simulator made of a task file for one seed."""

    seed: int
    score: TaskScore | None  # the tutor's demonstration judged by the task's success; None if it could not be laid out
    problems: tuple[str, ...]  # each in one line, naming the part of the file

    @property
    def ok(self) -> bool:
        return not self.problems


def _reproduction_layouts(task: TaskSpec, seed: int) -> list[str]:
    """Lay out the reproduction start of the task and of each variant that has its own."""
    problems = []
    named = [("standard", "reproduction.start")] + [(v.name, f"variants[{k}].start")
                                                    for k, v in enumerate(task.variants) if v.start]
    for variant, where in named:
        judged, _, interaction = resolve(task, variant)
        with SimWorld.create(judged, with_robot=False) as world:
            try:  # as reproduce() draws it for this seed
                world.lay_out_reproduction(np.random.default_rng([seed, 2]), interaction.hidden)
            except VslError as e:
                problems.append(f"{where}: {e}")
    return problems


def try_task(task: TaskSpec, seed: int = 0) -> TaskTrial:
    """The tutor's demonstration and the reproduction starts of ``task`` for ``seed``."""
    try:
        score = demonstrated_score(task, EpisodeConfig(seed=seed))
    except VslError as e:
        return TaskTrial(seed, None, (f"demonstration: {e}",))
    problems = []
    if not score.success:
        failed = [c for c in score.checks if not c.holds]
        problems.append("the tutor's demonstration does not reach the task's success: " + "; ".join(
            f"{c.relation} {c.object} {c.reference}: {c.why}" for c in failed))
    return TaskTrial(seed, score, tuple(problems + _reproduction_layouts(task, seed)))


def score_words(score: TaskScore) -> str:
    """``3 of 3 relations hold, the farthest 0.4 mm and 0.2 deg off``."""
    held = sum(c.holds for c in score.checks)
    worst_xy = max(c.xy_error for c in score.checks)
    worst_yaw = max(c.yaw_error for c in score.checks)
    return (f"{held} of {len(score.checks)} relations hold, the farthest {1000 * worst_xy:.1f} mm and "
            f"{math.degrees(worst_yaw):.1f} deg off")


__all__ = ["TaskTrial", "score_words", "try_task"]

"""A task file tried in the simulator (``vsl check --demonstrate``), as episode seed N lays it out.

The demonstration is the generator's check of one (:func:`sim.generator_check.check_demonstration`):
the tutor performs the operations, each place clear of all but what it rests on (a landmark
painted on the table may lie under it), each pick and place within the arm's reach, each object
staying where it is put, and ground truth judges the task's own success at the end. Then every
reproduction start, the task's and each variant's own, is laid out as that seed lays it out.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from sim.generator_check import check_demonstration
from sim.taskspec import TaskSpec
from sim.world import SimWorld
from vsl.errors import VslError


@dataclass(frozen=True)
class TaskTrial:
    """What the simulator made of a task file for one seed."""

    seed: int
    demonstration: tuple[str, ...]  # the demonstration's problems, each one line
    layouts: tuple[str, ...]  # the reproduction starts that could not be laid out

    @property
    def ok(self) -> bool:
        return not self.demonstration and not self.layouts


def reproduction_layouts(task: TaskSpec, seed: int) -> list[str]:
    """Lay out the reproduction start of the task and of each variant that has its own, the
    objects hidden that its tutor hands over; what could not be laid out, one line each."""
    problems = []
    starts = [("reproduction.start", task.repro_start, task.interaction.hidden)]
    starts += [(f"variants[{k}].start", v.start, v.interaction.hidden) for k, v in enumerate(task.variants) if v.start]
    for where, start, hidden in starts:
        with SimWorld.create(replace(task, repro_start=start), with_robot=False) as world:
            try:  # as an episode of this seed draws it
                world.lay_out_reproduction(np.random.default_rng([seed, 2]), hidden)
            except VslError as e:
                problems.append(f"{where}: {e}")
    return problems


def try_task(task: TaskSpec, seed: int = 0) -> TaskTrial:
    """The tutor's demonstration and the reproduction starts of ``task`` for ``seed``."""
    return TaskTrial(seed, tuple(check_demonstration(task, seed, over_paint=True)),
                     tuple(reproduction_layouts(task, seed)))


__all__ = ["TaskTrial", "reproduction_layouts", "try_task"]

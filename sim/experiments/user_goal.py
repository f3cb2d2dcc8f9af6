"""An edited goal (``vsl run --problem FILE``) judged on ground truth where it can be.

The goal of a problem a person edited names the robot's own symbols (``blue-bar1``,
``orange-pad``), not the task file's bodies. The bench knows which body the tutor moved in
each demonstrated operation, and where each landmark lay during the demonstration, so it
can tell which body each symbol stands for: a moved object is the body of the first
operation it was learned from; a landmark is the task's landmark nearest its learned
footprint. An ``on`` fact whose two symbols both stand for bodies is then judged by what
the body rests on at the end. Facts of a learned placement (``at1``, ...) have no relation
in the task file: they are left to the robot's own belief, and the summary says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sim.scene import Scene
from sim.scoring import support_of
from sim.taskspec import TaskSpec

#: a landmark's learned footprint lies this close (m) to the body it stands for
LANDMARK_MATCH = 0.03


@dataclass(frozen=True)
class GoalCheck:
    """One fact of an edited goal: holds on ground truth (True, False), or cannot be told (None)."""

    fact: tuple[str, ...]
    holds: bool | None
    why: str

    @property
    def text(self) -> str:
        return f"({' '.join(self.fact)})"

    def to_dict(self) -> dict:
        return {"fact": list(self.fact), "holds": self.holds, "why": self.why}


def bodies_of_symbols(instances, task: TaskSpec, landmark_xy: dict[str, tuple[float, float]]) -> dict[str, str]:
    """Which task body each symbol of the model stands for (``table`` for the table)."""
    names = {"table": "table"}
    for inst in instances:
        if inst.kind == "object" and inst.operations and inst.operations[0] <= len(task.demo_operations):
            names[inst.name] = task.demo_operations[inst.operations[0] - 1].object
        elif inst.kind == "landmark" and inst.polygon is not None and landmark_xy:
            cx, cy = (float(v) for v in inst.polygon.mean(axis=0))
            body, (x, y) = min(landmark_xy.items(), key=lambda kv: math.hypot(kv[1][0] - cx, kv[1][1] - cy))
            if math.hypot(x - cx, y - cy) <= LANDMARK_MATCH:
                names[inst.name] = body
    return names


def judge_goal(scene: Scene, goal, names: dict[str, str]) -> tuple[GoalCheck, ...]:
    """Each fact of ``goal`` (tuples ``(predicate, arg, ...)``) on ground truth, in a stable order."""
    out = []
    for fact in sorted(tuple(a) for a in goal):
        pred, args = fact[0], fact[1:]
        if pred != "on" or len(args) != 2:
            out.append(GoalCheck(fact, None, "a learned relation the task file has no ground truth for; "
                                             "judged by the robot's belief"))
            continue
        obj, support = (names.get(a) for a in args)
        if obj is None or support is None:
            unknown = args[0] if obj is None else args[1]
            out.append(GoalCheck(fact, None, f"{unknown} stands for no body of the task; judged by the robot's "
                                             "belief"))
            continue
        under = support_of(scene, obj)
        out.append(GoalCheck(fact, under == support, "" if under == support else f"{obj} rests on {under}"))
    return tuple(out)


__all__ = ["GoalCheck", "LANDMARK_MATCH", "bodies_of_symbols", "judge_goal"]

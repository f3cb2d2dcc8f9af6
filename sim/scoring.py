"""Ground-truth scoring of an episode: the only place that judges success, from simulator state.

A relation ``on(object, support)`` holds when the object lies centred on its support
(within ``xy_tol``, plus the placement's offset in the support's frame), turned as
its support plus the offset's yaw (modulo the object's symmetry, within
``yaw_tol``), resting on the support's top (within ``z_tol``) and flat. A support's own
yaw is judged modulo its symmetry, so its frame is known only that far: the relation
holds in any of the frames the support's symmetry gives (a box's two ends; the final shapes
are the same either way), and a letter tile on a box may face either end. ``near(object,
ref, offset)`` is the same with the object resting on the table at the offset from
``ref``. An absolute placement ``at`` is checked against its table pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


from sim.scene import Scene
from sim.taskspec import Placement, Scoring, SuccessRelation, TaskSpec
from vsl.geometry import Pose, angle_difference

MAX_TILT = math.radians(6.0)


@dataclass(frozen=True)
class RelationCheck:
    relation: str
    object: str
    reference: str
    holds: bool
    xy_error: float  # m
    yaw_error: float  # rad, modulo the object's symmetry
    z_error: float  # m
    why: str

    def to_dict(self) -> dict:
        return {"relation": self.relation, "object": self.object, "reference": self.reference, "holds": self.holds,
                "xy_error_mm": 1000 * self.xy_error, "yaw_error_deg": math.degrees(self.yaw_error),
                "z_error_mm": 1000 * self.z_error, "why": self.why}


def expected_pose(scene: Scene, relation: str, reference: str, offset: tuple[float, float, float],
                  object_name: str, turn: float = 0.0) -> Pose:
    """Where ``object_name`` belongs, in the frame of ``reference`` turned by ``turn`` (rad)."""
    ref = scene.pose(reference)
    ref = Pose(ref.x, ref.y, ref.z, ref.yaw + turn)
    dx, dy, dyaw = offset
    c, s = math.cos(ref.yaw), math.sin(ref.yaw)
    half = scene.bodies[object_name].shape.height / 2
    base = scene.top_z(reference) if relation == "on" else 0.0
    return Pose(ref.x + c * dx - s * dy, ref.y + s * dx + c * dy, base + half, ref.yaw + dyaw)


def check_pose(scene: Scene, name: str, target: Pose, scoring: Scoring, relation: str, reference: str,
               ) -> RelationCheck:
    body = scene.bodies[name]
    now = scene.pose(name)
    xy = now.distance_xy(target)
    yaw = abs(angle_difference(now.yaw, target.yaw, body.symmetry))
    z = abs(now.z - target.z)
    tilt = scene.tilt(name)
    why = []
    if xy > scoring.xy_tol:
        why.append(f"{1000 * xy:.1f} mm off")
    if yaw > scoring.yaw_tol:
        why.append(f"turned {math.degrees(yaw):.1f} deg off")
    if z > scoring.z_tol:
        why.append(f"{1000 * (now.z - target.z):+.1f} mm in height")
    if tilt > MAX_TILT:
        why.append(f"tilted {math.degrees(tilt):.0f} deg")
    return RelationCheck(relation, name, reference, not why, xy, yaw, z, ", ".join(why))


def symmetric_frames(symmetry: float) -> int:
    """How many frames a yaw period gives (1 unless it divides the full turn)."""
    if symmetry <= 0.0:
        return 1
    n = round(2 * math.pi / symmetry)
    return n if n >= 1 and abs(n * symmetry - 2 * math.pi) < 1e-6 else 1


def check_relation(scene: Scene, rel: SuccessRelation, scoring: Scoring) -> RelationCheck:
    """The relation checked in each of the reference's symmetric frames: the first that holds, else the nearest."""
    ref = scene.bodies.get(rel.reference)
    frames = symmetric_frames(ref.symmetry) if ref is not None else 1
    checks = [check_pose(scene, rel.object, expected_pose(scene, rel.relation, rel.reference, rel.offset, rel.object,
                                                          2 * math.pi * k / frames),
                         scoring, rel.relation, rel.reference) for k in range(frames)]
    return next((c for c in checks if c.holds), min(checks, key=lambda c: (c.xy_error, c.yaw_error)))


def placement_relation(placement: Placement) -> SuccessRelation | None:
    """The relation a demonstrated placement establishes (None for an absolute pose)."""
    if placement.on is not None:
        return SuccessRelation("on", placement.object, placement.on, placement.offset)
    if placement.near is not None:
        return SuccessRelation("near", placement.object, placement.near, placement.offset)
    return None


def check_placement(scene: Scene, placement: Placement, scoring: Scoring, task: TaskSpec | None = None,
                    moved: str | None = None) -> RelationCheck:
    """Whether a demonstrated placement was reproduced; with ``task``, look-alikes count (the
    ``moved`` object in place of the demonstrated one, any look-alike reference)."""
    rel = placement_relation(placement)
    if rel is not None:
        if task is None:
            return check_relation(scene, rel, scoring)
        objects = [moved] if moved in task.group_of(rel.object) else [rel.object]
        best = None
        for obj in objects:
            for ref in task.group_of(rel.reference):
                if ref == obj:
                    continue
                c = check_relation(scene, SuccessRelation(rel.relation, obj, ref, rel.offset), scoring)
                if c.holds:
                    return c
                best = best or c
        return best
    x, y, yaw = placement.at  # type: ignore[misc]
    half = scene.bodies[placement.object].shape.height / 2
    return check_pose(scene, placement.object, Pose(x, y, half, yaw), scoring, "at", "table")


@dataclass(frozen=True)
class TaskScore:
    success: bool
    checks: tuple[RelationCheck, ...]

    def to_dict(self) -> dict:
        return {"success": self.success, "relations": [c.to_dict() for c in self.checks]}


def _assignments(task: TaskSpec):
    """Every renaming of the look-alike groups (the identity first)."""
    from itertools import permutations, product

    groups = [g for g in task.interchangeable]
    for perms in product(*(permutations(g) for g in groups)):
        mapping = {}
        for g, perm in zip(groups, perms):
            mapping.update(dict(zip(g, perm)))
        yield mapping


def score_task(scene: Scene, task: TaskSpec) -> TaskScore:
    """Whether the success relations hold, up to swapping look-alike bodies."""
    best: TaskScore | None = None
    for mapping in _assignments(task):
        rels = [SuccessRelation(r.relation, mapping.get(r.object, r.object), mapping.get(r.reference, r.reference),
                                r.offset) for r in task.success]
        checks = tuple(check_relation(scene, r, task.scoring) for r in rels)
        score = TaskScore(all(c.holds for c in checks), checks)
        if score.success:
            return score
        if best is None:
            best = score
    assert best is not None
    return best


def support_of(scene: Scene, name: str) -> str:
    """What ``name`` rests on (ground truth): the body under its centre whose top meets its bottom."""
    me = scene.pose(name)
    bottom = me.z - scene.bodies[name].shape.height / 2
    best, best_gap = "table", abs(bottom)
    for other, body in scene.bodies.items():
        if other == name or body.kind == "fiducial":
            continue
        q = scene.pose(other)
        c, s = math.cos(-q.yaw), math.sin(-q.yaw)
        lx = c * (me.x - q.x) - s * (me.y - q.y)
        ly = s * (me.x - q.x) + c * (me.y - q.y)
        lo, hi = body.shape.polygon.min(0), body.shape.polygon.max(0)
        if not (lo[0] <= lx <= hi[0] and lo[1] <= ly <= hi[1]):
            continue
        gap = abs(bottom - scene.top_z(other))
        if gap < best_gap:
            best, best_gap = other, gap
    return best


def snapshot_poses(scene: Scene) -> dict[str, Pose]:
    return {n: scene.pose(n) for n, b in scene.bodies.items() if b.kind == "object"}


def moved_object(before: dict[str, Pose], after: dict[str, Pose]) -> tuple[str | None, float]:
    """The object that moved farthest between two ground-truth snapshots, and how far (m)."""
    best, dist = None, 0.0
    for name, p0 in before.items():
        d = p0.distance_xy(after[name]) + abs(p0.z - after[name].z)
        if d > dist:
            best, dist = name, d
    return (best, dist) if dist > 0.005 else (None, dist)


def pose_dict(p: Pose) -> dict:
    return {"x": p.x, "y": p.y, "z": p.z, "theta_deg": math.degrees(p.yaw)}


__all__ = ["RelationCheck", "TaskScore", "check_placement", "check_relation", "moved_object",
           "placement_relation", "score_task", "snapshot_poses", "support_of"]

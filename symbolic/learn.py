"""From a learned demonstration to a lifted symbolic model (Algorithm 4.7, lines 7–9).

- **Symbolic objects B.** The moved objects and the landmarks, typed and named by
  appearance (:mod:`symbolic.instances`).
- **Placement kinds.** An object put on something is ``on`` it, where and turned as the
  demonstration showed of that pair of types (each thing's yaw is in its own frame); an object put on the
  table is placed relative to a reference, the nearest landmark if there is one
  (absolute positioning) or else the nearest object (relative positioning), at an
  offset in the reference's frame; equal offsets are one kind.
- **C_pre, C_post and schemas.** Each kind is one action schema over typed parameters
  (the object, what it stood on, the reference). Its precondition is what held among
  its parameters before every demonstrated use, its effects what changed in every use.
- **Goal.** The relations the moved objects are in at the end of the demonstration.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from symbolic.instances import Instance, Track, track, typed_instances
from symbolic.model import Domain, ModelError, Predicate, Problem, Schema, pddl_name
from symbolic.things import TABLE, UNSEEN, Atom, PlacementKind, Thing, relations, schema_name
from vsl.camera.calibration import Calibration
from vsl.camera.fiducials import FiducialLayout
from vsl.camera.rectification import Canvas
from vsl.learning.landmarks import Landmark, detect_landmarks
from vsl.learning.task import LearnedTask
from vsl.perception.footprints import Footprint
from vsl.settings import RelationParams, Settings


@dataclass(frozen=True, eq=False)
class SymbolicModel:
    """A learned task lifted into symbols: the PDDL domain and goal, and what grounds them again.

    ``domain`` holds the typed predicates and lifted action schemas (preconditions: what held in
    every demonstrated use; effects: what changed); ``instances`` are the symbolic objects B
    (moved things and landmarks, typed by appearance, each with the observation that finds it in
    a new image); ``kinds`` are the learned placements beside something (``at1``, ...); ``goal``
    is the demonstration's final configuration over the instances' names. The offsets, canvas,
    calibration and fiducials turn a planned action back into poses (:mod:`symbolic.bridge`).
    Made by :func:`build_model`; a planner reads it through :mod:`symbolic.pddl`.
    """

    domain: Domain
    instances: tuple[Instance, ...]
    kinds: tuple[PlacementKind, ...]
    goal: frozenset[Atom]  # over demonstration instance names
    demo_states: tuple[frozenset[Atom], ...]  # the perceived state before each operation and at the end
    demo_plan: tuple[tuple[str, tuple[str, ...]], ...]  # each demonstrated operation as a ground action
    relation_params: RelationParams = field(default_factory=RelationParams)
    landmarks: tuple[Landmark, ...] = ()
    on_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)  # where a stacked object sits in its support's frame
    # ... for each (object type, support type) the demonstration stacked: frames are each thing's own
    stack_offsets: tuple[tuple[str, str, tuple[float, float, float]], ...] = ()
    # where each object was put on a flat landmark (several share one, as sorted into a bin)
    pad_offsets: tuple[tuple[str, str, tuple[float, float, float]], ...] = ()
    canvas: Canvas | None = None  # the table canvas the model's observations (and every view) are drawn on
    calibration: Calibration | None = None  # the demonstration's calibration ...
    fiducials: FiducialLayout | None = None  # ... and the markers to recalibrate a new image from

    def offset_on(self, obj: str, support: str) -> tuple[float, float, float]:
        for o, sup, off in self.pad_offsets:
            if o == obj and sup == support:
                return off
        types = {i.name: i.type for i in self.instances}
        for o, sup, off in self.stack_offsets:
            if types.get(obj) == o and types.get(support) == sup:
                return off
        return self.on_offset

    def instance(self, name: str) -> Instance:
        for i in self.instances:
            if i.name == name:
                return i
        raise KeyError(name)

    def types_of(self, type_name: str) -> list[Instance]:
        return [i for i in self.instances if i.type == type_name]


def _snapshots(learned: LearnedTask, instances: list[Instance], landmarks: list[Landmark],
               tracks: list[Track]) -> tuple[list[dict[str, Thing]], dict[int, str]]:
    """The things before each demonstrated operation and at the end, and which instance each operation moved."""
    things: dict[str, Thing] = {}
    for lm, inst in zip(landmarks, instances):
        things[inst.name] = Thing(inst.name, inst.type, "landmark", lm.centre, lm.yaw, lm.size, lm.top, lm.top,
                                  lm.polygon)
    mover: dict[int, tuple[str, Footprint]] = {}
    for t, inst in zip(tracks, instances[len(landmarks):]):
        fp = t.poses[0]
        things[inst.name] = Thing(inst.name, inst.type, "object", fp.centre, fp.yaw, fp.size, fp.top, inst.thickness,
                                  fp.polygon)
        for j, o in enumerate(t.operations):
            mover[o.index] = (inst.name, t.poses[j + 1])
    snapshots = [dict(things)]
    for op in learned.operations:
        name, fp = mover[op.index]
        snapshots.append({**snapshots[-1], name: snapshots[-1][name].moved_to(fp.centre, fp.yaw, fp.top)})
    return snapshots, {k: name for k, (name, _) in mover.items()}


@dataclass
class _Placements:
    """How each demonstrated operation placed its object: the relation, from where, onto or next to what."""

    kinds: list[PlacementKind] = field(default_factory=list)
    of_operation: dict[int, tuple[str, str, str]] = field(default_factory=dict)  # op -> (relation, from, reference)
    on_offsets: list[tuple[str, str, tuple[float, float, float]]] = field(default_factory=list)  # object, support, offset
    pads: list[tuple[str, str, tuple[float, float, float]]] = field(default_factory=list)  # object, flat landmark, offset


def _placements(learned: LearnedTask, snapshots: list[dict[str, Thing]], mover: dict[int, str],
                params: RelationParams) -> _Placements:
    out = _Placements()
    for op, before, after in zip(learned.operations, snapshots[:-1], snapshots[1:]):
        name = mover[op.index]
        support = next(a[2] for a in relations(after, (), params) if a[0] == "on" and a[1] == name)
        prev = next(a[2] for a in relations(before, (), params) if a[0] == "on" and a[1] == name)
        if support != TABLE:
            out.of_operation[op.index] = ("on", prev, support)
            lx, ly, lyaw = (float(v) for v in after[support].to_local(after[name].centre, after[name].yaw))
            local = (lx, ly, lyaw)
            if after[support].kind == "landmark":
                out.pads.append((name, support, local))
            else:
                out.on_offsets.append((name, support, local))
            continue
        x = after[name]
        marks = [t for t in after.values() if t.kind == "landmark"]
        pool = marks or [t for t in after.values() if t.name != name]
        ref = min(pool, key=lambda t: float(np.linalg.norm(t.centre - x.centre)) if t.kind == "object"
                  else _distance_to_polygon(x.centre, t.polygon))
        offset = ref.to_local(x.centre, x.yaw)
        for k in out.kinds:
            if math.hypot(k.offset[0] - offset[0], k.offset[1] - offset[1]) < params.xy_tol and \
                    abs(math.remainder(k.offset[2] - offset[2], 2 * math.pi)) < params.yaw_tol:
                break
        else:
            k = PlacementKind(f"at{len(out.kinds) + 1}", offset, x.size)
            out.kinds.append(k)
        out.of_operation[op.index] = (k.name, prev, ref.name)
    return out


def _schema(relation: str, uses: list, types: dict[str, str], instances: dict[str, Instance]) -> Schema:
    """The lifted schema of one relation from its demonstrated uses (object, from, reference, before, after)."""
    binding_types: list[set[str]] = [set(), set(), set()]
    pre_sets, add_sets, del_sets = [], [], []
    for name, frm, ref, pre, post in uses:
        sub = {name: "?o", frm: "?from", ref: "?to"} if frm != ref else {name: "?o", frm: "?from"}
        for slot, obj in zip(binding_types, (name, frm, ref)):
            slot.add(types[obj])
        pre_sets.append(_lift(pre, sub))
        add_sets.append(_lift(post - pre, sub))
        del_sets.append(_lift(pre - post, sub))

    def travels(a: Atom) -> bool:
        # the free places next to the moved object (or to where it came from) travel with it or
        # stay behind; they are no condition for moving it, nor its effect
        return a[0].startswith("free-") and a[1] in ("?o", "?from")

    # of the free places it needs only the one it fills: the others of its reference are other actions' business
    pre_l = frozenset(a for a in frozenset.intersection(*pre_sets)
                      if not (travels(a) or (a[0].startswith("free-") and a[0] != f"free-{relation}")))
    add_l = frozenset(a for a in frozenset.intersection(*add_sets) if not travels(a))
    del_l = frozenset(a for a in frozenset.intersection(*del_sets) if not travels(a))
    if relation != "on":
        # what is put into a place next to ?to takes that place: no second object may be put there
        # (however the demonstration's views showed the place once it was filled)
        place: Atom = (f"free-{relation}", "?to")
        if place in pre_l:
            del_l = del_l | {place}
        if ("on", "?o", "?from") in del_l:  # taken off what it stood on, it now stands on the table
            add_l = add_l | {("on", "?o", TABLE), ("clear", "?from")}
    if not add_l and not del_l:
        moved = ", ".join(sorted({name for name, *_ in uses}))
        raise ModelError(f"the demonstrated placement {relation!r} of {moved} changes no relation the robot can "
                         "see (was its reference out of view, or hidden under what was put there?)")
    schema_params = tuple((v, _common_type(ts, instances)) for v, ts in zip(("?o", "?from", "?to"), binding_types)
                          if any(v in a for a in pre_l | add_l | del_l))
    return Schema(schema_name(relation), schema_params, pre_l, add_l, del_l)


ROOT = "thing"  # what every thing on the table is: a parameter that takes any of them is of this type
DEFAULT_NAME = "vsl-learned"  # the domain's name when the task's is not known


def _domain(instances: dict[str, Instance], kinds: list[PlacementKind], schemas: list[Schema], name: str) -> Domain:
    type_tree = [(ROOT, None), ("movable", ROOT), ("landmark", ROOT), ("surface", ROOT)]
    for inst in instances.values():
        parent = "movable" if inst.kind == "object" else "landmark"
        if (inst.type, parent) not in type_tree:
            type_tree.append((inst.type, parent))
    predicates = [Predicate("on", (("?x", "movable"), ("?y", ROOT))),
                  Predicate("clear", (("?y", ROOT),)),
                  Predicate("smaller", (("?x", "movable"), ("?y", ROOT)))]
    for k in kinds:
        predicates.append(Predicate(k.name, (("?x", "movable"), ("?y", ROOT))))
        predicates.append(Predicate(f"free-{k.name}", (("?y", ROOT),)))
    # the table is a constant where a schema names it (an object taken off a stack onto the table)
    named = any(TABLE in a[1:] for s in schemas for a in s.pre | s.add | s.delete)
    return Domain(name, tuple(type_tree), tuple(predicates), tuple(schemas), ((TABLE, "surface"),) if named else ())


def domain_for(domain: Domain, problem: Problem) -> Domain:
    """``domain`` with the type of the objects the demonstration never showed (``unseen``) declared
    when ``problem`` has such objects, and only then (a type nothing has is no part of the files)."""
    declared = {t for t, _ in domain.types}
    if UNSEEN in declared or not any(t == UNSEEN for _, t in problem.objects):
        return domain
    return dataclasses.replace(domain, types=domain.types + ((UNSEEN, "movable"),))


def task_name(text: str | None) -> str:
    """The PDDL name of the domain of the task called ``text`` (free text): :data:`DEFAULT_NAME` for none."""
    if not text or not any(ch.isalnum() for ch in text):
        return DEFAULT_NAME
    return pddl_name(text)


def build_model(learned: LearnedTask, settings: Settings | None = None, name: str | None = None) -> SymbolicModel:
    """Lift a learned demonstration into a typed domain, a goal and the demonstrated states
    (what it needs of the calibration, where the fiducials lie, travels in ``learned``).

    The domain is named after the task called ``name`` (free text, made a PDDL name), or
    ``vsl-learned`` when the task's name is not known.
    """
    settings = settings or Settings()
    params = settings.relations
    landmarks = detect_landmarks(learned, learned.fiducial_points, settings.landmarks)
    tracks = track(learned, settings.tolerances)
    ordered = typed_instances(landmarks, tracks, settings.match, settings.typing, settings.tolerances)
    instances = {i.name: i for i in ordered}
    snapshots, mover = _snapshots(learned, ordered, landmarks, tracks)
    placed = _placements(learned, snapshots, mover, params)
    states = tuple(relations(s, tuple(placed.kinds), params) for s in snapshots)
    uses: dict[str, list] = {}
    for op, pre, post in zip(learned.operations, states[:-1], states[1:]):
        relation, frm, ref = placed.of_operation[op.index]
        uses.setdefault(relation, []).append((mover[op.index], frm, ref, pre, post))
    types = {TABLE: "surface", **{n: i.type for n, i in instances.items()}}
    schemas = [_schema(relation, us, types, instances) for relation, us in uses.items()]
    # the goal: where each moved object was put by its last operation, as long as that still
    # holds at the end; relations that merely happen to hold between pieces are not part of it
    last = {mover[op.index]: (placed.of_operation[op.index][0], mover[op.index], placed.of_operation[op.index][2])
            for op in learned.operations}
    goal = frozenset(a for a in last.values() if a in states[-1])
    by_name = {s.name: s for s in schemas}
    demo_plan = []
    for op in learned.operations:
        relation, frm, ref = placed.of_operation[op.index]
        schema = by_name[schema_name(relation)]
        args = {"?o": mover[op.index], "?from": frm, "?to": ref}
        demo_plan.append((schema.name, tuple(args[v] for v, _ in schema.params)))
    stacked = [(types[o], types[sup], off) for o, sup, off in placed.on_offsets]
    on_offset = _offset([off for *_, off in stacked] or [p[2] for p in placed.pads])
    # a thing's yaw is its own frame's (a square's footprint gives it a quarter-turn off its pattern):
    # how one type sits on another is what the demonstration showed of that pair
    pairs = dict.fromkeys((o, sup) for o, sup, _ in stacked)
    stack_offsets = tuple((o, sup, _offset([off for a, b, off in stacked if (a, b) == (o, sup)])) for o, sup in pairs)
    return SymbolicModel(_domain(instances, placed.kinds, schemas, task_name(name)), tuple(ordered), tuple(placed.kinds), goal, states,
                         tuple(demo_plan), params, tuple(landmarks), on_offset, stack_offsets, tuple(placed.pads),
                         learned.canvas, learned.calibration, learned.fiducials)


def _offset(offsets: list[tuple[float, float, float]]) -> tuple[float, float, float]:
    """One offset for several demonstrated ones: the median place, the first one's yaw."""
    if not offsets:
        return (0.0, 0.0, 0.0)
    o = np.array(offsets)
    return (float(np.median(o[:, 0])), float(np.median(o[:, 1])), float(o[0, 2]))


def _common_type(types: set[str], instances: dict[str, Instance]) -> str:
    if len(types) == 1:
        return next(iter(types))
    kinds = {("surface" if t == "surface" else "landmark" if any(i.type == t and i.kind == "landmark"
                                                                   for i in instances.values()) else "movable")
             for t in types}
    return kinds.pop() if len(kinds) == 1 else ROOT


def _lift(atoms: frozenset[Atom], sub: dict[str, str]) -> frozenset[Atom]:
    """The atoms over only the substituted objects, with variables in their place."""
    out = set()
    for a in atoms:
        if all(arg in sub for arg in a[1:]):
            out.add((a[0], *(sub[arg] for arg in a[1:])))
    return frozenset(out)


def _distance_to_polygon(p: np.ndarray, poly: np.ndarray) -> float:
    return abs(cv2.pointPolygonTest(poly.astype(np.float32).reshape(-1, 1, 2), (float(p[0]), float(p[1])), True))

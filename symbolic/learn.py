"""From a learned demonstration to a lifted symbolic model (Algorithm 4.7, lines 7–9).

- **Symbolic objects B.** Operations are chained into object instances: an operation
  that picks where an earlier one placed moves the same object. Instances (and the
  landmarks of :func:`vsl.landmarks.detect_landmarks`) are typed by appearance: two that
  match each other's features and colour and have the same size share a type, as the
  three roofs do; distinct ones get their own.
- **Placement kinds.** An object put on something is ``on`` it; an object put on the
  table is placed relative to a reference, the nearest landmark if there is one
  (absolute positioning) or else the nearest object (relative positioning), at an
  offset in the reference's frame; equal offsets are one kind.
- **C_pre, C_post and schemas.** Each kind is one action schema over typed parameters
  (the object, what it stood on, the reference). Its precondition is what held among
  its parameters before every demonstrated use, its effects what changed in every use.
- **Goal.** The relations the moved objects are in at the end of the demonstration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from symbolic.model import Domain, Predicate, Schema
from symbolic.things import TABLE, Atom, PlacementKind, RelationParams, Thing, relations
from vsl.calibration import Calibration, Canvas
from vsl.fiducials import FiducialLayout
from vsl.landmarks import Landmark, detect_landmarks
from vsl.learning import Footprint, LearnedOperation, LearnedTask, Observation
from vsl.matching import MatchParams, find_all
from vsl.view import TopView

COLOURS = (("red", 0), ("orange", 20), ("yellow", 35), ("green", 70), ("teal", 90), ("blue", 112),
           ("purple", 145), ("pink", 165), ("red", 180))


@dataclass(frozen=True, eq=False)
class Instance:
    """One symbolic object B: a thing the tutor moved (or a landmark), and how it looks."""

    name: str
    type: str
    kind: str  # "object" or "landmark"
    observation: Observation  # its appearance, for finding it in a new world
    size: tuple[float, float]
    thickness: float
    operations: tuple[int, ...] = ()
    observation_yaw: float = 0.0  # its frame angle where its observation was taken
    polygon: np.ndarray | None = None  # its footprint there (table metres)
    top: float = 0.0  # the height of its top there


@dataclass(frozen=True, eq=False)
class SymbolicModel:
    domain: Domain
    instances: tuple[Instance, ...]
    kinds: tuple[PlacementKind, ...]
    goal: frozenset[Atom]  # over demonstration instance names
    demo_states: tuple[frozenset[Atom], ...]  # the perceived state before each operation and at the end
    demo_plan: tuple[tuple[str, tuple[str, ...]], ...]  # each demonstrated operation as a ground action
    relation_params: RelationParams = field(default_factory=RelationParams)
    landmarks: tuple[Landmark, ...] = ()
    on_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)  # where a stacked object sits in its support's frame
    # where each object was put on a flat landmark (several share one, as sorted into a bin)
    pad_offsets: tuple[tuple[str, str, tuple[float, float, float]], ...] = ()
    canvas: Canvas | None = None  # the table canvas the model's observations (and every view) are drawn on
    calibration: Calibration | None = None  # the demonstration's calibration ...
    fiducials: FiducialLayout | None = None  # ... and the markers to recalibrate a new image from

    def offset_on(self, obj: str, support: str) -> tuple[float, float, float]:
        for o, sup, off in self.pad_offsets:
            if o == obj and sup == support:
                return off
        return self.on_offset

    def instance(self, name: str) -> Instance:
        for i in self.instances:
            if i.name == name:
                return i
        raise KeyError(name)

    def types_of(self, type_name: str) -> list[Instance]:
        return [i for i in self.instances if i.type == type_name]


def colour_name(view: TopView, polygon_xy: np.ndarray) -> str:
    import cv2

    mask = np.zeros(view.gray.shape, np.uint8)
    cv2.fillPoly(mask, [np.round(view.to_pixels(polygon_xy)).astype(np.int32)], 1)
    hsv = cv2.cvtColor(view.rgb, cv2.COLOR_RGB2HSV)[mask.astype(bool)]
    if len(hsv) == 0:
        return "plain"
    sat, val = np.median(hsv[:, 1]), np.median(hsv[:, 2])
    if val < 70:
        return "dark"
    if sat < 50:
        return "grey" if val < 180 else "white"
    hue = float(np.median(hsv[:, 0]))
    return min(COLOURS, key=lambda c: abs(c[1] - hue))[0]


def _same_look(a: Observation, b: Observation, size_a, size_b, match: MatchParams, tol: float) -> bool:
    """Whether ``a`` is found in ``b``'s view right where ``b`` is, and both have one size."""
    from vsl.homography import apply

    if abs(size_a[0] - size_b[0]) > tol or abs(size_a[1] - size_b[1]) > tol:
        return False
    return any(np.linalg.norm(apply(c.transform, a.anchor) - b.anchor) < 0.015 for c in find_all(b.view, a, match))


def _track(learned: LearnedTask) -> list[dict]:
    """Chain operations into moved instances: who was where, and when."""
    tracks: list[dict] = []
    for op in learned.operations:
        here = None
        for t in tracks:
            last = t["poses"][-1]
            if np.linalg.norm(last.centre - op.pick.centre) < 0.015 and abs(last.top - op.pick.top) < 0.006:
                here = t
        if here is None:
            here = {"first": op, "poses": [op.pick], "ops": []}
            tracks.append(here)
        yaw = here["poses"][-1].yaw if len(here["poses"]) > 1 else op.pick.yaw
        place_yaw = yaw + op.rotation
        here["poses"].append(Footprint(op.place.centre, place_yaw, op.place.size, op.place.top, op.place.polygon))
        here["ops"].append(op)
    return tracks


def _common_type(types: set[str], instances: dict[str, Instance]) -> str:
    if len(types) == 1:
        return next(iter(types))
    kinds = {("surface" if t == "surface" else "landmark" if any(i.type == t and i.kind == "landmark"
                                                                   for i in instances.values()) else "movable")
             for t in types}
    return kinds.pop() if len(kinds) == 1 else "object"


def build_model(learned: LearnedTask, match: MatchParams | None = None,
                params: RelationParams | None = None) -> SymbolicModel:
    """Lift a learned demonstration into a typed domain, a goal and the demonstrated states
    (what it needs of the calibration, where the fiducials lie, travels in ``learned``)."""
    match = match or MatchParams()
    params = params or RelationParams()
    landmarks = detect_landmarks(learned, learned.fiducial_points)
    tracks = _track(learned)
    first_view = learned.views[0]

    # --- types by appearance -------------------------------------------------------------
    entries = []  # (kind, observation, size, thickness, colour, yaw, ops, polygon, top)
    for lm in landmarks:
        entries.append(("landmark", lm.observation, lm.size, max(lm.top, 0.001),
                        colour_name(lm.observation.view, lm.polygon), lm.yaw, (), lm.polygon, lm.top))
    for t in tracks:
        op: LearnedOperation = t["first"]
        entries.append(("object", op.pre_observation, op.pick.size, op.thickness,
                        colour_name(op.pre_observation.view, op.pick.polygon), op.pick.yaw,
                        tuple(o.index for o in t["ops"]), op.pick.polygon, op.pick.top))
    type_of: list[int] = []
    reps: list[int] = []
    for k, e in enumerate(entries):
        for r in reps:
            f = entries[r]
            tol = 0.008 if e[0] == "object" else 0.015
            if f[0] == e[0] and (_same_look(e[1], f[1], e[2], f[2], match, tol) or
                                 _same_look(f[1], e[1], f[2], e[2], match, tol)):
                type_of.append(type_of[r])
                break
        else:
            type_of.append(len(reps))
            reps.append(k)
    type_names: dict[int, str] = {}
    used: set[str] = set()
    for t, r in enumerate(reps):
        kind, size, colour = entries[r][0], entries[r][2], entries[r][4]
        shape = ("pad" if size[0] > 0.11 else "marker") if kind == "landmark" else (
            "bar" if size[0] > 1.35 * size[1] else "block")
        base = f"{colour}-{shape}"
        name, n = base, 2
        while name in used:
            name, n = f"{base}-{n}", n + 1
        used.add(name)
        type_names[t] = name + "s"  # a type is plural: the blue-bar is one of the blue-bars
    counts: dict[str, int] = {}
    instances: dict[str, Instance] = {}
    for k, e in enumerate(entries):
        tname = type_names[type_of[k]]
        counts[tname] = counts.get(tname, 0) + 1
    seen: dict[str, int] = {}
    names: list[str] = []
    for k, e in enumerate(entries):
        tname = type_names[type_of[k]]
        seen[tname] = seen.get(tname, 0) + 1
        name = tname[:-1] if counts[tname] == 1 else f"{tname[:-1]}{seen[tname]}"
        names.append(name)
        instances[name] = Instance(name, tname, e[0], e[1], e[2], e[3], e[6], observation_yaw=e[5], polygon=e[7],
                                   top=e[8])

    # --- demonstrated states ---------------------------------------------------------------
    things: dict[str, Thing] = {}
    for lm, name in zip(landmarks, names[:len(landmarks)]):
        inst = instances[name]
        things[name] = Thing(name, inst.type, "landmark", lm.centre, lm.yaw, lm.size, lm.top, lm.top, lm.polygon)
    for t, name in zip(tracks, names[len(landmarks):]):
        fp: Footprint = t["poses"][0]
        inst = instances[name]
        things[name] = Thing(name, inst.type, "object", fp.centre, fp.yaw, fp.size, fp.top, inst.thickness,
                             fp.polygon)
    mover = {}
    for t, name in zip(tracks, names[len(landmarks):]):
        for j, o in enumerate(t["ops"]):
            mover[o.index] = (name, t["poses"][j + 1])
    snapshots = [dict(things)]
    for op in learned.operations:
        name, fp = mover[op.index]
        cur = snapshots[-1][name]
        moved = cur.moved_to(fp.centre, fp.yaw, fp.top)
        snapshots.append({**snapshots[-1], name: moved})

    # --- placement kinds ----------------------------------------------------------------------
    kinds: list[PlacementKind] = []
    op_kind: dict[int, tuple[str, str, str]] = {}  # op -> (kind, from, reference)
    on_offsets = []
    pads: list[tuple[str, str, tuple[float, float, float]]] = []
    for op, before, after in zip(learned.operations, snapshots[:-1], snapshots[1:]):
        name, _ = mover[op.index]
        base_atoms = relations(after, (), params)
        support = next(a[2] for a in base_atoms if a[0] == "on" and a[1] == name)
        prev = next(a[2] for a in relations(before, (), params) if a[0] == "on" and a[1] == name)
        if support != TABLE:
            op_kind[op.index] = ("on", prev, support)
            local = after[support].to_local(after[name].centre, after[name].yaw)
            if after[support].kind == "landmark":
                pads.append((name, support, tuple(float(v) for v in local)))
            else:
                on_offsets.append(local)
            continue
        x = after[name]
        marks = [t for t in after.values() if t.kind == "landmark"]
        pool = marks or [t for t in after.values() if t.name != name]
        ref = min(pool, key=lambda t: float(np.linalg.norm(t.centre - x.centre)) if t.kind == "object"
                  else _distance_to_polygon(x.centre, t.polygon))
        offset = ref.to_local(x.centre, x.yaw)
        for k in kinds:
            if math.hypot(k.offset[0] - offset[0], k.offset[1] - offset[1]) < params.xy_tol and \
                    abs(math.remainder(k.offset[2] - offset[2], 2 * math.pi)) < params.yaw_tol:
                break
        else:
            k = PlacementKind(f"at{len(kinds) + 1}", offset, x.size)
            kinds.append(k)
        op_kind[op.index] = (k.name, prev, ref.name)

    states = tuple(relations(s, tuple(kinds), params) for s in snapshots)

    # --- lifted schemas ---------------------------------------------------------------------------
    uses: dict[str, list] = {}
    for op, pre, post in zip(learned.operations, states[:-1], states[1:]):
        name, _ = mover[op.index]
        kind, frm, ref = op_kind[op.index]
        uses.setdefault(kind, []).append((name, frm, ref, pre, post))
    # "unseen": objects the demonstration never showed, found in a new world by their shape
    type_tree = [("movable", None), ("landmark", None), ("surface", None), ("unseen", "movable")]
    for inst in instances.values():
        parent = "movable" if inst.kind == "object" else "landmark"
        if (inst.type, parent) not in type_tree:
            type_tree.append((inst.type, parent))
    all_types = {TABLE: "surface", **{n: i.type for n, i in instances.items()}}
    schemas = []
    for kind, us in uses.items():
        binding_types = [set(), set(), set()]
        pre_sets, add_sets, del_sets = [], [], []
        for name, frm, ref, pre, post in us:
            sub = {name: "?o", frm: "?from", ref: "?to"} if frm != ref else {name: "?o", frm: "?from"}
            for slot, obj in zip(binding_types, (name, frm, ref)):
                slot.add(all_types[obj])
            pre_sets.append(_lift(pre, sub))
            add_sets.append(_lift(post - pre, sub))
            del_sets.append(_lift(pre - post, sub))
        # the free places next to the moved object (or to where it came from) travel with it or stay
        # behind; they are no condition for moving it
        # of the free places it needs only the one it fills: the others of its reference are
        # other actions' business
        pre_l = frozenset(a for a in frozenset.intersection(*pre_sets)
                          if not (a[0].startswith("free-") and (a[1] in ("?o", "?from") or a[0] != f"free-{kind}")))
        add_l = frozenset(a for a in frozenset.intersection(*add_sets)
                          if not (a[0].startswith("free-") and a[1] in ("?o", "?from")))
        del_l = frozenset(a for a in frozenset.intersection(*del_sets)
                          if not (a[0].startswith("free-") and a[1] in ("?o", "?from")))
        # a relation the action makes true must not already have to be true, and vice versa
        schema_params = tuple((v, _common_type(ts, instances)) for v, ts in zip(("?o", "?from", "?to"), binding_types)
                              if any(v in a for a in pre_l | add_l | del_l))
        schemas.append(Schema(f"put-{kind}" if kind != "on" else "put-on", schema_params, pre_l, add_l, del_l))
    kind_names = [k.name for k in kinds]
    predicates = [Predicate("on", (("?x", "movable"), ("?y", "object"))),
                  Predicate("clear", (("?y", "object"),)),
                  Predicate("smaller", (("?x", "movable"), ("?y", "object")))]
    for k in kind_names:
        predicates.append(Predicate(k, (("?x", "movable"), ("?y", "object"))))
        predicates.append(Predicate(f"free-{k}", (("?y", "object"),)))
    domain = Domain("vsl-learned", tuple(type_tree), tuple(predicates), tuple(schemas))

    # the goal: where each moved object was put by its last operation, as long as that still
    # holds at the end; relations that merely happen to hold between pieces are not part of it
    final = states[-1]
    last: dict[str, Atom] = {}
    for op in learned.operations:
        name, _ = mover[op.index]
        kind, _, ref = op_kind[op.index]
        last[name] = (kind, name, ref)
    goal = frozenset(a for a in last.values() if a in final)
    demo_plan = []
    for op in learned.operations:
        name, _ = mover[op.index]
        kind, frm, ref = op_kind[op.index]
        schema = next(s for s in schemas if s.name == ("put-on" if kind == "on" else f"put-{kind}"))
        args = {"?o": name, "?from": frm, "?to": ref}
        demo_plan.append((schema.name, tuple(args[v] for v, _ in schema.params)))
    on_offset = (0.0, 0.0, 0.0)
    if pads and not on_offsets:
        on_offsets = [p[2] for p in pads]
    if on_offsets:
        o = np.array(on_offsets)
        on_offset = (float(np.median(o[:, 0])), float(np.median(o[:, 1])), float(o[0, 2]))
    return SymbolicModel(domain, tuple(instances.values()), tuple(kinds), goal, states, tuple(demo_plan), params,
                         tuple(landmarks), on_offset, tuple(pads), learned.canvas,
                         learned.calibration, learned.fiducials)


def _lift(atoms: frozenset[Atom], sub: dict[str, str]) -> frozenset[Atom]:
    """The atoms over only the substituted objects, with variables in their place."""
    out = set()
    for a in atoms:
        if all(arg in sub for arg in a[1:]):
            out.add((a[0], *(sub[arg] for arg in a[1:])))
    return frozenset(out)


def _distance_to_polygon(p: np.ndarray, poly: np.ndarray) -> float:
    import cv2

    return abs(cv2.pointPolygonTest(poly.astype(np.float32).reshape(-1, 1, 2), (float(p[0]), float(p[1])), True))


__all__ = ["Instance", "SymbolicModel", "build_model", "colour_name"]


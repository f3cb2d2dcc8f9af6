"""The tutor's placements of a generated task (:mod:`sim.generator`) and its task file's text.

Each object in turn is put onto a pad, onto an object already put (a stack, up to the
family's levels), beside a pad or beside an object already put (a slot, at a random side
and distance, turned or not). A place is kept only where it is clear of everything else
in both layouts of the pads (:mod:`sim.generator_draw`), and a slot beside a pad only where
it is clearly nearer that pad than any other (:meth:`Layout.says_its_pad`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.generator_draw import (CLEARANCE, GOAL_REGION, MAX_STACK_HEIGHT, START_REGION, Body, TaskDraw, compose,
                                draw_objects, draw_pads, inside, pad_poses, placed, separated)

Pose3 = tuple[float, float, float]


@dataclass(frozen=True)
class Put:
    """One operation: ``body`` put ``relation`` ("on" or "near") ``reference`` at ``offset`` (dx, dy, dyaw)."""

    body: Body
    relation: str
    reference: str
    offset: Pose3


class Layout:
    """What is placed so far, in the demonstration's layout of the pads and the reproduction's."""

    def __init__(self, pads: list[Body], demo: list[Pose3], repro: list[Pose3]):
        self.bodies = {p.name: p for p in pads}
        self.poses: dict[str, list[Pose3]] = {p.name: [d, r] for p, d, r in zip(pads, demo, repro)}
        self.top = {p.name: p.height for p in pads}
        self.level = {p.name: 0 for p in pads}
        self.below: dict[str, set[str]] = {p.name: set() for p in pads}  # what each rests on, down to the table
        self.free = {p.name for p in pads}  # nothing on it yet
        self.pads = [p.name for p in pads]

    def fits(self, body: Body, poses: list[Pose3], under: set[str]) -> bool:
        """Whether ``body`` at ``poses`` stays in the goal region, clear of all but what it rests on."""
        for k, pose in enumerate(poses):
            poly = placed(body.hull, pose)
            if not inside(poly, GOAL_REGION):
                return False
            for name, other in self.bodies.items():
                if name in under:
                    continue
                if not separated(poly, placed(other.hull, self.poses[name][k]), CLEARANCE):
                    return False
        return True

    def says_its_pad(self, put: Put, poses: list[Pose3]) -> bool:
        """Whether a slot beside a pad is nearer that pad than any other, by a clear margin
        (``NEARER``), in both layouts: seen once, a thing put as near one pad as another does not
        say which of the two it was put beside (the learner takes the nearest, from the thing's
        centre to each pad's outline)."""
        if put.relation != "near" or put.reference not in self.pads:
            return True
        for k, pose in enumerate(poses):
            centre = np.array(pose[:2])
            ref = _to_outline(centre, placed(self.bodies[put.reference].hull, self.poses[put.reference][k]))
            others = [_to_outline(centre, placed(self.bodies[p].hull, self.poses[p][k]))
                      for p in self.pads if p != put.reference]
            if others and ref > NEARER * min(others):
                return False
        return True

    def add(self, put: Put, poses: list[Pose3]) -> None:
        b, ref = put.body, put.reference
        self.bodies[b.name], self.poses[b.name] = b, poses
        if put.relation == "on":
            self.free.discard(ref)
            self.top[b.name] = self.top[ref] + b.height
            self.level[b.name] = self.level[ref] + 1
            self.below[b.name] = {ref} | self.below[ref]
        else:
            self.top[b.name], self.level[b.name], self.below[b.name] = b.height, 1, set()
        self.free.add(b.name)


NEARER = 0.75  # a slot beside a pad is at most this share of its distance to any other pad from its own


def _to_outline(point: np.ndarray, polygon: np.ndarray) -> float:
    """The distance from ``point`` to the outline of a convex ``polygon`` (0 inside it)."""
    a, b = polygon, np.roll(polygon, -1, axis=0)
    ab = b - a
    t = np.clip(((point - a) * ab).sum(1) / np.maximum((ab * ab).sum(1), 1e-12), 0.0, 1.0)
    d = float(np.min(np.linalg.norm(a + t[:, None] * ab - point, axis=1)))
    cross = ab[:, 0] * (point[1] - a[:, 1]) - ab[:, 1] * (point[0] - a[:, 0])
    return 0.0 if bool(np.all(cross >= 0) or np.all(cross <= 0)) else d


def _turn(knobs, rng: np.random.Generator) -> float:
    if knobs.slot_turn <= 0 or rng.random() < 0.4:
        return 0.0
    return math.radians(float(rng.uniform(-knobs.slot_turn, knobs.slot_turn)))


def _beside(ref: Body, body: Body, turn: float, rng: np.random.Generator) -> Pose3:
    """An offset in ``ref``'s frame that puts ``body`` (turned by ``turn``) beside one of its sides."""
    side = int(rng.integers(4))
    axis = np.array([(1, 0), (0, 1), (-1, 0), (0, -1)][side], float)
    own = placed(body.hull, (0.0, 0.0, turn))
    reach_ref = float(np.max(ref.hull @ axis))
    reach_own = float(np.max(own @ -axis))
    distance = reach_ref + reach_own + float(rng.uniform(0.012, 0.03))
    across = np.array([-axis[1], axis[0]])
    spread = float(np.max(np.abs(ref.hull @ across)))
    shift = float(rng.uniform(-0.5, 0.5)) * spread
    dx, dy = distance * axis + shift * across
    return float(dx), float(dy), turn


def _candidate(relation: str, body: Body, layout: Layout, knobs, rng: np.random.Generator
               ) -> tuple[Put, set[str]] | None:
    """A random place of kind ``relation`` for ``body``, and what it would rest on (None: no reference)."""
    turn = _turn(knobs, rng)
    if relation == "on-pad":
        refs = [p for p in layout.pads if p in layout.free]
        ok = [r for r in refs if body.radius <= min(layout.bodies[r].extent) / 2 + 0.012]
    elif relation == "on-object":
        ok = [r for r in layout.free if r not in layout.pads and layout.bodies[r].supports
              and layout.level[r] < knobs.towers and layout.top[r] + body.height <= MAX_STACK_HEIGHT
              and min(layout.bodies[r].extent) >= 0.6 * min(body.extent)
              and body.radius <= 1.5 * layout.bodies[r].radius]
    elif relation == "beside-pad":
        ok = list(layout.pads)
    else:
        ok = [r for r in layout.bodies if r not in layout.pads and not layout.below[r] - set(layout.pads)]
    if not ok:
        return None
    ref = str(rng.choice(ok))
    if relation.startswith("on"):
        return Put(body, "on", ref, (0.0, 0.0, turn)), {ref} | layout.below[ref]
    return Put(body, "near", ref, _beside(layout.bodies[ref], body, turn, rng)), set()


def plan_puts(objects: list[Body], layout: Layout, knobs, rng: np.random.Generator,
              tries: int = 60) -> list[Put] | None:
    """A place for every object in turn (None: one found no room)."""
    puts = []
    for body in objects:
        for _ in range(tries):
            relation = str(rng.choice(knobs.relations))
            found = _candidate(relation, body, layout, knobs, rng)
            if found is None:
                continue
            put, under = found
            poses = [compose(layout.poses[put.reference][k], put.offset) for k in range(2)]
            if layout.fits(body, poses, under) and layout.says_its_pad(put, poses):
                layout.add(put, poses)
                puts.append(put)
                break
        else:
            return None
    return puts


# ------------------------------------------------------------------ the task file's text

def _num(v: float, digits: int = 4) -> str:
    text = f"{v:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _look_text(look: dict) -> str:
    parts = [f'pattern = "{look["pattern"]}"', f'color = "{look["color"]}"', f'seed = {look["seed"]}']
    if "text" in look:
        parts.append(f'text = "{look["text"]}"')
    return "{ " + ", ".join(parts) + " }"


def _shape_text(body: Body) -> str:
    if body.shape == "box":
        l, w = body.extent
        return f"{{ box = [{_num(l)}, {_num(w)}, {_num(body.height)}] }}"
    pts = ", ".join(f"[{_num(x)}, {_num(y)}]" for x, y in body.polygon)
    return f"{{ polygon = [{pts}], height = {_num(body.height)} }}"


def _pose_text(pose: Pose3) -> str:
    return f"[{_num(pose[0])}, {_num(pose[1])}, {_num(math.degrees(pose[2]), 1)}]"


def _put_text(put: Put) -> str:
    key = "on" if put.relation == "on" else "near"
    dx, dy, dyaw = put.offset
    if put.relation == "on" and dyaw == 0.0:
        return f'{{ object = "{put.body.name}", on = "{put.reference}" }}'
    return (f'{{ object = "{put.body.name}", {key} = "{put.reference}", '
            f"offset = [{_num(dx)}, {_num(dy)}, {_num(math.degrees(dyaw), 1)}] }}")


def _success_text(put: Put) -> str:
    dx, dy, dyaw = put.offset
    ref = "support" if put.relation == "on" else "ref"
    return (f'[[success]]\nrelation = "{put.relation}"\nobject = "{put.body.name}"\n{ref} = "{put.reference}"\n'
            f"offset = [{_num(dx)}, {_num(dy)}, {_num(math.degrees(dyaw), 1)}]\n")


def _describe(puts: list[Put], pads: list[Body]) -> str:
    said = []
    for put in puts:
        turn = f" turned {abs(math.degrees(put.offset[2])):.0f} deg" if put.offset[2] else ""
        said.append(f"{put.body.name} {'onto' if put.relation == 'on' else 'beside'} {put.reference}{turn}")
    return f"{len(puts)} objects, {len(pads)} pad{'s' if len(pads) > 1 else ''}: " + ", ".join(said)


def task_text(name: str, family: str, seed: int, pads: list[Body], demo: list[Pose3], repro: list[Pose3],
              objects: list[Body], puts: list[Put], groups: list[list[str]]) -> str:
    moved = any(d != r for d, r in zip(demo, repro))
    names = ", ".join(f'"{o.name}"' for o in objects)
    lines = [f'name = "{name}"',
             f'description = "Generated ({family}, seed {seed}): {_describe(puts, pads)}'
             f'{"; the pads are moved in reproduction" if moved else ""}."',
             'capabilities = ["relative-positioning"]']
    if groups:
        lines.append("interchangeable = [" + ", ".join("[" + ", ".join(f'"{n}"' for n in g) + "]"
                                                     for g in groups) + "]")
    for pad, pose in zip(pads, demo):
        lines += ["", "[[landmarks]]", f'name = "{pad.name}"', f"shape = {_shape_text(pad)}",
                  f"look = {_look_text(pad.look)}", f"pose = {_pose_text(pose)}"]
        if moved:
            lines.append("dynamic = true")
    for o in objects:
        lines += ["", "[[objects]]", f'name = "{o.name}"', f"shape = {_shape_text(o)}", f"look = {_look_text(o.look)}",
                  f"symmetry_deg = {_num(o.symmetry_deg, 1)}"]
    region = ", ".join(_num(v) for v in START_REGION)
    lines += ["", "[demonstration]", "start = [",
              f"  {{ sample = [{names}], region = [{region}], yaw = [-45, 45], gap = 0.03 }},", "]",
              "operations = [", *(f"  {_put_text(p)}," for p in puts), "]", "", "[reproduction]", "start = ["]
    if moved:
        lines += [f'  {{ object = "{pad.name}", at = {_pose_text(pose)} }},' for pad, pose in zip(pads, repro)]
    lines += [f"  {{ sample = [{names}], region = [{region}], yaw = [-80, 80], gap = 0.03 }},", "]", ""]
    return "\n".join(lines) + "\n" + "\n".join(_success_text(p) for p in puts)


def draw_task(name: str, family: str, knobs, rng: np.random.Generator, seed: int) -> TaskDraw | None:
    """One task of ``family`` with ``knobs`` drawn from ``rng`` (None: no room for its places)."""
    used_text: set[str] = set()
    pads, pad_groups = draw_pads(knobs, rng, used_text)
    objects, groups = draw_objects(knobs, rng, used_text)
    demo = pad_poses(pads, rng, knobs.pad_turn)
    if demo is None:
        return None
    repro = demo
    if rng.random() < knobs.moved:
        repro = pad_poses(pads, rng, knobs.moved_turn)
        if repro is None:
            return None
    layout = Layout(pads, demo, repro)
    puts = plan_puts(objects, layout, knobs, rng)
    if puts is None:
        return None
    text = task_text(name, family, seed, pads, demo, repro, objects, puts, groups + pad_groups)
    return TaskDraw(name, family, text)

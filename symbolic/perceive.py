"""Perceive the symbolic state of a world image: where every learned object and landmark is,
and which relations hold.

Every type's appearance is looked for in the view (:func:`vsl.matching.find_all`); a
type with look-alike instances may be found several times. Instances keep the names of
the demonstration when their type has one instance; look-alikes are named in order
(and, when a previous perception is given, after the nearest thing of the same type
that was seen there before). An object that is not seen but must be there, because
something seen rests above the table with nothing under it, is inferred: the missing
instance that is the smallest one larger than what rests on it.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from symbolic.learn import Instance, SymbolicModel
from symbolic.things import TABLE, Atom, Thing, inside, relations, support_of
from vsl.homography import apply
from vsl.matching import MatchParams, candidate_height, find_all
from vsl.view import TopView


@dataclass(frozen=True, eq=False)
class Perceived:
    things: dict[str, Thing]
    atoms: frozenset[Atom]
    missing: tuple[str, ...]  # instances not found (nor inferred)
    inferred: tuple[str, ...]  # instances placed by inference, not seen
    view: TopView

    def thing(self, name: str) -> Thing:
        return self.things[name]


def _thing(inst: Instance, name: str, view: TopView, transform: np.ndarray, theta: float, height: float) -> Thing:
    centre = apply(transform, inst.observation.anchor)
    polygon = apply(transform, inst.polygon) if inst.polygon is not None else np.repeat(centre[None], 4, 0)
    top = height if inst.kind == "object" else inst.top
    return Thing(name, inst.type, inst.kind, centre, inst.observation_yaw + theta, inst.size, top,
                 inst.thickness if inst.kind == "object" else inst.top, polygon)


def perceive(view: TopView, model: SymbolicModel, previous: Perceived | None = None,
             match: MatchParams | None = None) -> Perceived:
    match = match or MatchParams()
    things: dict[str, Thing] = {}
    missing: list[str] = []
    by_type: dict[str, list[Instance]] = {}
    for inst in model.instances:
        by_type.setdefault(inst.type, []).append(inst)
    for tname, members in by_type.items():
        rep = members[0]
        found: list[Thing] = []
        for c in find_all(view, rep.observation, match):
            th = _thing(rep, "", view, c.transform, c.theta, candidate_height(view, c, rep.observation.anchor))
            if all(np.linalg.norm(th.centre - f.centre) > 0.6 * min(rep.size) for f in found):
                found.append(th)
        found = found[:max(len(members), len(found))]
        if len(members) == 1:
            if found:
                things[rep.name] = _renamed(found[0], rep.name)
            else:
                missing.append(rep.name)
            continue
        names = [m.name for m in members]
        found = found[:len(names)]
        if previous is not None:
            olds = [previous.things[n] for n in names if n in previous.things]
            order = _assign(found, olds)
            free = [n for n in names if n not in {o.name for o in olds}]
            for th, o in zip(found, order):
                nm = o.name if o is not None else free.pop(0)
                things[nm] = _renamed(th, nm)
        else:
            for th, nm in zip(sorted(found, key=lambda t: (round(t.centre[0], 2), t.centre[1])), names):
                things[nm] = _renamed(th, nm)
        missing += [n for n in names if n not in things]
    inferred: list[str] = []
    unseen: list[Thing] = []
    if size_chain(model) is not None:
        # what shows of things under others (their ends): a learned object of that size, or one
        # the demonstration never showed; the highest first, as a stack is seen from its top
        for _ in range(12):
            blobs = unseen_objects(view, things, model)
            if not blobs:
                break
            b = max(blobs, key=lambda t: t.top)
            known = [model.instance(m) for m in missing if m not in inferred and model.instance(m).kind == "object"
                     and abs(model.instance(m).size[0] - b.size[0]) < 0.012
                     and abs(model.instance(m).size[1] - b.size[1]) < 0.01]
            if known:
                inst = min(known, key=lambda i: abs(i.size[0] - b.size[0]))
                things[inst.name] = Thing(inst.name, inst.type, "object", b.centre, b.yaw, inst.size, b.top,
                                          inst.thickness, _footprint(inst, b.centre, b.yaw))
                inferred.append(inst.name)
            else:
                t = _renamed(b, f"{UNSEEN}-{len(unseen) + 1}")
                things[t.name] = t
                unseen.append(t)
    missing = [m for m in missing if m not in inferred]
    more = _infer_hidden(things, missing, model)
    inferred += more
    missing = [m for m in missing if m not in more]
    if unseen:
        for t in unseen:
            del things[t.name]
        # named by size, largest first, and as before for one seen before (the same length)
        olds = [t for t in previous.things.values() if t.type == UNSEEN] if previous is not None else []
        taken: set[str] = set()
        named: dict[int, str] = {}
        for k, t in sorted(enumerate(unseen), key=lambda kt: -kt[1].area):
            same = [o for o in olds if o.name not in taken and abs(o.size[0] - t.size[0]) < 0.01
                    and abs(o.size[1] - t.size[1]) < 0.01]
            if same:
                named[k] = min(same, key=lambda o: abs(o.size[0] - t.size[0])).name
                taken.add(named[k])
        n = 1
        for k, t in sorted(enumerate(unseen), key=lambda kt: -kt[1].area):
            if k not in named:
                while f"{UNSEEN}{n}" in taken:
                    n += 1
                named[k] = f"{UNSEEN}{n}"
                taken.add(named[k])
            things[named[k]] = _renamed(t, named[k])
    atoms = relations(things, model.kinds, model.relation_params)
    return Perceived(things, atoms, tuple(missing), tuple(inferred), view)


UNSEEN = "unseen"  # the type of objects that were not in the demonstration


def unseen_objects(view: TopView, things: dict[str, Thing], model: SymbolicModel,
                   min_area: float = 1.2e-4, level_tol: float = 0.003) -> list[Thing]:
    """Objects in the world that the demonstration never showed, found in the height map.

    Every surface above the table that no perceived thing explains (inside its footprint at
    or below its top) is grouped by the level of its top; the pieces at one level within an
    object's length of each other are one object, its footprint their smallest enclosing
    rectangle (an object under a smaller one shows only its ends). Named ``unseen1``,
    ``unseen2``, ... by size, largest first; of type :data:`UNSEEN`.
    """
    if view.height is None or view.camera is None:
        return []
    import cv2

    h = np.nan_to_num(view.height, nan=0.0)
    rows, cols = np.nonzero((h > 0.006) & view.valid)
    if len(rows) == 0:
        return []
    heights = h[rows, cols]
    xy = view.true_xy(view.to_table(np.stack([cols, rows], 1).astype(float)), heights)
    explained = np.zeros(len(xy), bool)
    for t in things.values():
        poly = t.polygon.astype(np.float32).reshape(-1, 1, 2)
        covered = np.array([cv2.pointPolygonTest(poly, (float(x), float(y)), True) > -0.004 for x, y in xy]) \
            if len(xy) < 4000 else _inside(t.polygon, xy, 0.004)
        explained |= covered & (heights <= t.top + 0.004)
    xy, heights = xy[~explained], heights[~explained]
    res = view.canvas.resolution
    if len(xy) * res * res < min_area:
        return []
    objects = [t for t in things.values() if t.kind == "object"]
    longest = max((max(i.size) for i in model.instances if i.kind == "object"), default=0.1) * 1.3
    found = []
    levels = np.round(heights / 0.002) * 0.002
    for level in sorted(set(levels.tolist()), reverse=True):
        sel = np.abs(heights - level) < level_tol
        if sel.sum() * res * res < min_area:
            continue
        pts = xy[sel]
        # pieces of one object: cluster the points within an object's length
        grid = np.round((pts - pts.min(0)) / res).astype(int)
        img = np.zeros(grid.max(0)[::-1] + 1, np.uint8)
        img[grid[:, 1], grid[:, 0]] = 1
        img = cv2.morphologyEx(img, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
        n, labels, stats, _ = cv2.connectedComponentsWithStats(img, connectivity=8)
        pieces = [np.argwhere(labels == i)[:, ::-1] * res + pts.min(0) for i in range(1, n)
                  if stats[i, cv2.CC_STAT_AREA] * res * res >= 0.15 * min_area]
        while pieces:
            group = [pieces.pop(0)]
            near = [i for i, q in enumerate(pieces) if np.linalg.norm(q.mean(0) - group[0].mean(0)) < longest]
            group += [pieces[i] for i in near]
            pieces = [q for i, q in enumerate(pieces) if i not in near]
            allpts = np.concatenate(group).astype(np.float32)
            if len(allpts) * res * res < min_area:
                continue
            (cx, cy), (w, l), ang = cv2.minAreaRect(allpts)
            # under something that rests on it, only parts show (the camera may see one end
            # only): such an object lies centred under what rests on it
            above = [t for t in things.values() if t.kind == "object" and abs(t.bottom - level) < 0.005
                     and _inside(t.polygon, allpts, 0.015).mean() > 0.2]
            if above:
                t = min(above, key=lambda t: np.linalg.norm(t.centre - allpts.mean(0)))
                d = np.array([np.cos(t.yaw), np.sin(t.yaw)])
                rel = allpts - t.centre
                half_l = float(np.abs(rel @ d).max())
                half_w = float(np.abs(rel @ np.array([-d[1], d[0]])).max())
                if half_l > max(t.size) / 2:
                    (cx, cy), (w, l), ang = (float(t.centre[0]), float(t.centre[1])), (2 * half_l, 2 * half_w), \
                        float(np.degrees(t.yaw))
            if min(w, l) < 0.02 or max(w, l) > longest:
                continue
            if any(abs(f[0] - level) < 2 * level_tol and np.linalg.norm(np.subtract(f[2], (cx, cy))) < 0.02
                   for f in found):
                continue  # the same object, seen at the next level
            found.append((level, allpts, (cx, cy), (w, l), ang))
    out = []
    chain = size_chain(model)
    for k, (level, pts, (cx, cy), (w, l), ang) in enumerate(sorted(found, key=lambda f: -f[3][0] * f[3][1])):
        yaw = np.radians(ang) if w >= l else np.radians(ang + 90)
        centre = np.array([cx, cy])
        below = [t.top for t in things.values() if t.top < level - 0.005 and inside(centre, t.polygon)]
        thickness = level - max(below, default=0.0)
        if chain is not None:
            # what lies under it may not be perceived yet: take the stack's members' thickness
            thickness = float(np.median([model.instance(n).thickness for n in chain[1:]]))
        c, s = np.cos(yaw), np.sin(yaw)
        half = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * np.array([max(w, l), min(w, l)]) / 2
        poly = half @ np.array([[c, s], [-s, c]]) + centre
        name = f"{UNSEEN}{k + 1}"
        out.append(Thing(name, UNSEEN, "object", centre, float(yaw), (float(max(w, l)), float(min(w, l))),
                         float(level), float(thickness), poly))
    return out


def _inside(polygon: np.ndarray, xy: np.ndarray, margin: float) -> np.ndarray:
    """Which points lie inside a convex-ish polygon grown by ``margin`` (vectorised)."""
    import cv2

    hull = cv2.convexHull(polygon.astype(np.float32)).reshape(-1, 2)
    centre = hull.mean(0)
    grown = hull + margin * (hull - centre) / (np.linalg.norm(hull - centre, axis=1, keepdims=True) + 1e-9)
    inside = np.ones(len(xy), bool)
    for a, b in zip(grown, np.roll(grown, -1, axis=0)):
        e = b - a
        inside &= (e[0] * (xy[:, 1] - a[1]) - e[1] * (xy[:, 0] - a[0])) >= 0
    return inside


def _footprint(inst: Instance, centre: np.ndarray, yaw: float) -> np.ndarray:
    """An instance's learned footprint polygon moved to ``centre`` and turned to ``yaw``."""
    if inst.polygon is None:
        return np.repeat(np.asarray(centre, float)[None], 4, 0)
    poly0 = inst.polygon - inst.polygon.mean(0)
    c, s = np.cos(yaw - inst.observation_yaw), np.sin(yaw - inst.observation_yaw)
    return poly0 @ np.array([[c, s], [-s, c]]) + centre


def _renamed(t: Thing, name: str) -> Thing:
    return Thing(name, t.type, t.kind, t.centre, t.yaw, t.size, t.top, t.thickness, t.polygon)


def _assign(found: list[Thing], olds: list[Thing]) -> list[Thing | None]:
    """For each found thing, the previously seen thing it most likely is (nearest, one each)."""
    out: list[Thing | None] = [None] * len(found)
    pairs = sorted(((float(np.linalg.norm(f.centre - o.centre)), i, j) for i, f in enumerate(found)
                    for j, o in enumerate(olds)))
    used_f, used_o = set(), set()
    for _, i, j in pairs:
        if i not in used_f and j not in used_o:
            out[i] = olds[j]
            used_f.add(i)
            used_o.add(j)
    return out


def _infer_hidden(things: dict[str, Thing], missing: list[str], model: SymbolicModel) -> list[str]:
    """Place missing instances under things that rest above the table on nothing seen."""
    inferred = []
    params = model.relation_params
    for _ in range(len(missing)):
        pending = [m for m in missing if m not in inferred]
        if not pending:
            break
        floating = [t for t in things.values() if t.kind == "object" and t.bottom > params.z_tol
                    and support_of(t, things, params) == TABLE]
        cands = [model.instance(m) for m in pending if model.instance(m).kind == "object"]
        # what rests on a hidden thing is smaller than it (the tower of Hanoi's rule); a thing
        # resting on something smaller than any missing one rests on something never shown
        options = [(x, [c for c in cands if c.size[0] * c.size[1] > x.area]) for x in floating]
        options = [(x, bigger) for x, bigger in options if bigger]
        if not options:
            break
        x, bigger = min(options, key=lambda o: o[0].bottom)
        pick = min(bigger, key=lambda c: c.size[0] * c.size[1])
        things[pick.name] = Thing(pick.name, pick.type, "object", x.centre.copy(), x.yaw, pick.size, x.bottom,
                                  pick.thickness, _footprint(pick, x.centre, x.yaw))
        inferred.append(pick.name)
    # a flat landmark hidden under what stands on it: something rests at the landmark's height
    for name in [m for m in missing if m not in inferred]:
        inst = model.instance(name)
        if inst.kind != "landmark" or inst.top < 0.0015 or inst.polygon is None:
            continue
        resting = [t for t in things.values() if t.kind == "object" and abs(t.bottom - inst.top) < 0.003
                   and support_of(t, things, params) == TABLE]
        if not resting:
            continue
        x = min(resting, key=lambda t: t.bottom)
        things[name] = Thing(name, inst.type, "landmark", x.centre.copy(), x.yaw,
                             inst.size, inst.top, inst.top, _footprint(inst, x.centre, x.yaw))
        inferred.append(name)
    return inferred


def size_chain(model: SymbolicModel) -> list[str] | None:
    """The goal's stack, bottom first, if the goal is one stack of objects each on a larger one
    on a landmark (the tower of Hanoi); None otherwise."""
    on = {a[1]: a[2] for a in model.goal if a[0] == "on"}
    if len(on) < 2 or len(on) != len(model.goal):
        return None
    bottoms = [x for x, y in on.items() if y not in on]
    if len(bottoms) != 1 or model.instance(on[bottoms[0]]).kind != "landmark":
        return None
    chain = [bottoms[0]]
    above = {y: x for x, y in on.items()}
    while chain[-1] in above:
        chain.append(above[chain[-1]])
    if len(chain) != len(on):
        return None
    area = [model.instance(n).size[0] * model.instance(n).size[1] for n in chain]
    if any(a <= b for a, b in zip(area, area[1:])):
        return None
    return [on[bottoms[0]], *chain]


def _family(model: SymbolicModel, chain: list[str], t: Thing, perceived: "Perceived") -> bool:
    """Whether an unseen thing is of the stack's kind: as wide as its members, and its top as
    high above what it rests on as they are thick."""
    members = [model.instance(n) for n in chain[1:]]
    thick = np.median([m.thickness for m in members])
    width = np.median([m.size[1] for m in members])
    under = next((a[2] for a in perceived.atoms if a[0] == "on" and a[1] == t.name), TABLE)
    base = 0.0 if under == TABLE or under not in perceived.things else perceived.things[under].top
    return abs((t.top - base) - thick) < 0.006 and abs(t.size[1] - width) < 0.008


def world_goal(model: SymbolicModel, perceived: Perceived) -> frozenset[Atom]:
    """The demonstrated goal over the world's names: look-alikes are matched so that as many goal
    facts as possible already hold. A goal that stacks objects in size order takes in the
    unseen objects of the same kind: all of them in one stack, in size order."""
    chain = size_chain(model)
    extra = [t for t in perceived.things.values() if t.type == UNSEEN and chain and _family(model, chain, t, perceived)]
    if chain is not None and extra:
        members = [perceived.things[n] for n in chain[1:] if n in perceived.things] + extra
        order = sorted(members, key=lambda t: -t.area)
        below = [chain[0]] + [t.name for t in order[:-1]]
        return frozenset(("on", t.name, b) for t, b in zip(order, below))
    groups = {}
    for inst in model.instances:
        groups.setdefault(inst.type, []).append(inst.name)
    groups = {t: ns for t, ns in groups.items() if len(ns) > 1}
    if not groups:
        return model.goal
    best, best_score = model.goal, -1
    perms = [list(itertools.permutations(ns)) for ns in groups.values()]
    for choice in itertools.product(*perms):
        mapping = {}
        for ns, perm in zip(groups.values(), choice):
            mapping.update(dict(zip(ns, perm)))
        goal = frozenset(tuple([a[0], *(mapping.get(x, x) for x in a[1:])]) for a in model.goal)
        score = len(goal & perceived.atoms)
        if score > best_score:
            best, best_score = goal, score
    return best

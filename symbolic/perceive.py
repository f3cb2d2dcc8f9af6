"""Perceive the symbolic state of a world image: where every learned object and landmark is,
and which relations hold.

Every type's appearance is looked for in the view (:func:`vsl.perception.matching.find_all`); a
type with look-alike instances may be found several times. Instances keep the names of
the demonstration when their type has one instance; look-alikes are named in order
(and, when a previous perception is given, after the nearest thing of the same type
that was seen there before). What the view shows but no match explains (objects under
others, objects the demonstration never had) is found in the height map, and instances
that must be there are inferred (:mod:`symbolic.unseen`). Given the perception before, what
went out of sight under others is kept where it was, and what the robot has just moved is
looked for where it put it (:mod:`symbolic.belief`).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from symbolic.belief import keep_hidden, keep_placed, name_found, overlaps
from symbolic.instances import Instance
from symbolic.learn import SymbolicModel
from symbolic.things import TABLE, Atom, Thing, inside, relations, support_of
from symbolic.unseen import UNSEEN, footprint_at, infer_hidden, renamed, unseen_objects
from vsl.errors import VslError
from vsl.geometry import wrap_angle
from vsl.perception.heights import matched_level
from vsl.perception.homography import apply
from vsl.perception.matching import MatchParams, candidate_height, find_all
from vsl.perception.view import TopView
from vsl.settings import PerceptionParams, Settings
from vsl.tolerances import Tolerances

LEVEL_GAP = 0.006  # without depth, tops closer than this (m) are looked for at one level
KNOWN_LEVEL = 0.02  # ... and where one was seen or put at a level, there unless its scale says 2 cm more (m)


@dataclass(frozen=True, eq=False)
class Perceived:
    things: dict[str, Thing]
    atoms: frozenset[Atom]
    missing: tuple[str, ...]  # instances not found (nor inferred)
    inferred: tuple[str, ...]  # instances placed by inference, not seen
    view: TopView
    kept: tuple[str, ...] = ()  # things not found now, kept where they were seen before or put
    memory: dict[str, Thing] = field(default_factory=dict)  # every thing perceived so far, as last perceived

    def thing(self, name: str) -> Thing:
        return self.things[name]


def _thing(inst: Instance, name: str, view: TopView, transform: np.ndarray, theta: float, height: float) -> Thing:
    centre = apply(transform, inst.observation.anchor)
    polygon = apply(transform, inst.polygon) if inst.polygon is not None else np.repeat(centre[None], 4, 0)
    top = height if inst.kind == "object" else inst.top
    return Thing(name, inst.type, inst.kind, centre, inst.observation_yaw + theta, inst.size, top,
                 inst.thickness if inst.kind == "object" else inst.top, polygon)


def _seen_at(view: TopView, t: Thing, planes: list[float]) -> np.ndarray:
    """Where the view sees a thing's top centre on the table plane, when it was matched at
    several ``planes``; else where it is."""
    return view.plane_xy(t.centre[None], np.array([t.top]))[0] if planes else t.centre


def _found(view: TopView, rep: Instance, match: MatchParams, p: PerceptionParams,
           expected: list[Thing], want: int = 1) -> list[Thing]:
    """Every place the type of ``rep`` is seen, one per thing (two finds closer than a share of
    its width are one), best first. Without depth an object is looked for at the levels where
    things of its type were seen before or put (``expected``) and on the table, and a thing
    matched at several is taken at the level its features' scale agrees with best; where it was
    seen or put at that level, there it most likely still is (the scale says a height to about
    a centimetre)."""
    obs = rep.observation
    planes: list[float] = []
    if view.height is None and view.camera is not None and rep.kind == "object":
        for x in [obs.height, *(t.top for t in expected), rep.thickness]:  # those a few mm apart are one
            if all(abs(x - y) > LEVEL_GAP for y in planes):
                planes.append(float(x))
    finds: list[tuple[float, float, float | None, Thing]] = []  # (score, disagreement of the scale, plane, thing)
    near = p.duplicate_ratio * min(rep.size)
    tries: list[float | None] = [*planes] or [None]  # None: the observation's own plane
    for h in tries:
        for c in find_all(view, obs if h is None else replace(obs, world_plane=h), match, few=True, want=want):
            if h is None:
                finds.append((c.score, 0.0, h, _thing(rep, "", view, c.transform, c.theta,
                                                      candidate_height(view, c, obs.anchor))))
            else:
                seen = matched_level(view, c.pairs, h)
                th = _thing(rep, "", view, c.transform, c.theta, h)
                known = any(abs(e.top - h) <= LEVEL_GAP and np.linalg.norm(e.centre - th.centre) <= near
                            for e in expected)
                finds.append((c.score, (abs(seen - h) if seen is not None else 1.0) - (KNOWN_LEVEL if known else 0.0),
                              h, th))
    if not finds and want == 1:
        # its features found it nowhere: a print they cannot hold (fine stripes) is searched by window,
        # in the plane of its own top
        for c in find_all(view, obs, match, few=True, want=want, search=True):
            finds.append((c.score, 0.0, None, _thing(rep, "", view, c.transform, c.theta,
                                                     candidate_height(view, c, obs.anchor))))
    found: list[tuple[float, float | None, Thing]] = []
    for _, off, h, th in (sorted(finds, key=lambda f: -f[0]) if len(planes) > 1 else finds):
        # without depth one thing matched at two levels is seen at one place, which they put apart
        same = [k for k, (_, _, f) in enumerate(found)
                if np.linalg.norm(_seen_at(view, th, planes) - _seen_at(view, f, planes)) <= near]
        if not same:
            found.append((off, h, th))
        elif found[same[0]][1] != h and off < found[same[0]][0]:  # the same thing at another level
            found[same[0]] = (off, h, th)
    return [th for _, _, th in found]


def _seen(view: TopView, model: SymbolicModel, previous: Perceived | None, match: MatchParams,
          p: PerceptionParams, moved: dict[str, Thing]) -> tuple[dict[str, Thing], list[str]]:
    """The instances found by appearance, named (look-alikes in order, or after the nearest thing
    of their type seen before), and those not found."""
    things: dict[str, Thing] = {}
    missing: list[str] = []
    by_type: dict[str, list[Instance]] = {}
    for inst in model.instances:
        by_type.setdefault(inst.type, []).append(inst)
    for members in by_type.values():
        names = [m.name for m in members]
        # where things of the type were seen or put are where they may be now
        expected = [t for t in [*(previous.memory.values() if previous else ()), *moved.values()]
                    if t.type == members[0].type]
        rep = _representative(view, members)
        found = _found(view, rep, match, p, expected, len(names))[:len(names)]
        named = name_lookalikes(found, names, previous.things if previous is not None else None, moved)
        # each found in the representative's frame, and seen in its own (what was learned of it is)
        turn = {m.name: m.frame_turn - rep.frame_turn for m in members}
        things.update({n: replace(t, yaw=wrap_angle(t.yaw + turn[n])) if turn[n] else t for n, t in named.items()})
        missing += [n for n in names if n not in things]
    return things, missing


def name_lookalikes(found: list[Thing], names: list[str], before: dict[str, Thing] | None,
                    moved: dict[str, Thing]) -> dict[str, Thing]:
    """The things of one type found, named: one member by its name; look-alikes in order, or, given
    what was perceived ``before``, each after the nearest member where it was seen then or has been
    put since (``moved``: the one the robot just put is named after where it put it, not after where
    it lay before, which a twin seen a little off may be nearer)."""
    if before is not None and len(names) > 1:
        olds = [moved[n] if n in moved else before[n] for n in names if n in before or n in moved]
        free = [n for n in names if n not in {o.name for o in olds}]
        return {(nm := o.name if o is not None else free.pop(0)): renamed(th, nm)
                for th, o in zip(found, _assign(found, olds))}
    ordered = found if len(names) == 1 else sorted(found, key=lambda t: (round(t.centre[0], 2), t.centre[1]))
    return {nm: renamed(th, nm) for th, nm in zip(ordered, names)}


def _representative(view: TopView, members: list[Instance]) -> Instance:
    """The look-alike whose appearance is looked for: the first; without depth, where heights are
    estimates (one look-alike's side face seen wrong makes it flat), the one of median thickness."""
    if view.height is not None or len(members) < 3:
        return members[0]
    return sorted(members, key=lambda m: m.thickness)[len(members) // 2]


def _under_others(view: TopView, things: dict[str, Thing], missing: list[str], model: SymbolicModel,
                  p: PerceptionParams, tol: Tolerances) -> tuple[list[str], list[Thing]]:
    """What shows of things under others (their ends), highest first, as a stack is seen from its
    top: a missing learned object of that size (added to ``things``), or one the demonstration
    never showed; what takes up the room of a thing already there is that thing. Returns the
    learned ones' names and the never-shown things."""
    chain = size_chain(model)
    inferred: list[str] = []
    unseen: list[Thing] = []
    if chain is None:
        return inferred, unseen
    for _ in range(p.max_rounds):
        # what shows of a thing already there (its top seen a little off) is no other thing
        blobs = [b for b in unseen_objects(view, things, model, chain, p, tol)
                 if not any(overlaps(b, t, model.relation_params) for t in things.values())]
        if not blobs:
            break
        b = max(blobs, key=lambda t: t.top)
        known = [model.instance(m) for m in missing if m not in inferred and model.instance(m).kind == "object"
                 and abs(model.instance(m).size[0] - b.size[0]) < p.known_length_tol
                 and abs(model.instance(m).size[1] - b.size[1]) < p.known_width_tol]
        if known:
            inst = min(known, key=lambda i: abs(i.size[0] - b.size[0]))
            things[inst.name] = Thing(inst.name, inst.type, "object", b.centre, b.yaw, inst.size, b.top,
                                      inst.thickness, footprint_at(inst, b.centre, b.yaw))
            inferred.append(inst.name)
        else:
            t = renamed(b, f"{UNSEEN}-{len(unseen) + 1}")
            things[t.name] = t
            unseen.append(t)
    for t in unseen:
        del things[t.name]
    return inferred, unseen


def perceive(view: TopView, model: SymbolicModel, previous: Perceived | None = None,
             settings: Settings | None = None, moved: dict[str, Thing] | None = None) -> Perceived:
    """The symbolic state of ``view`` (see the module docstring); ``previous``, the perception
    before, keeps look-alikes' names where they were and what is hidden now where it was;
    ``moved`` is what the robot has just moved, as it meant to leave it."""
    settings = settings or Settings()
    p, tol, rel = settings.perception, settings.tolerances, model.relation_params
    moved = moved or {}
    things, missing = _seen(view, model, previous, settings.match, p, moved)
    if view.height is None:  # without depth a thing under a smaller one shows only its ends: its level is unsure
        _under_smaller(view, things, model, rel, lambda t, h: _at_level(view, model, t, h, settings.match))
    kept = keep_hidden(view, things, previous.things, moved, rel, p, tol) if previous is not None else []
    missing = [m for m in missing if m not in things]
    inferred, unseen = _under_others(view, things, missing, model, p, tol)
    memory = previous.memory if previous is not None else {}
    expected = [moved.get(n, t) for n, t in memory.items() if t.type == UNSEEN and n not in things]
    for t in name_found(unseen, expected, set(things), UNSEEN, p):
        things[t.name] = t
    missing = [m for m in missing if m not in inferred]
    more = infer_hidden(things, missing, model, p)
    if view.height is None:  # without depth a flat landmark under a thing cannot be seen to be there
        more += _landmarks_under(things, [m for m in missing if m not in more], model, p)
    inferred += more
    kept += keep_placed(view, things, moved, rel, p, tol)
    missing = [m for m in missing if m not in things]
    atoms = relations(things, model.kinds, model.relation_params)
    return Perceived(things, atoms, tuple(missing), tuple(inferred), view, tuple(kept), {**memory, **things})


def _under_smaller(view: TopView, things: dict[str, Thing], model: SymbolicModel, rel,
                   at_level: Callable[[Thing, float], Thing]) -> None:
    """Without depth: a found object larger than another found one whose centre lies over it
    shows only its ends around the smaller one, and its level from them is unsure. The smaller
    one rests on the smallest such (the evidence that places a missing instance under what
    floats, :func:`symbolic.unseen.infer_hidden`): that one's top is the smaller one's bottom,
    and it is where the view shows it at that level (``at_level``); from the highest down, so that a stack
    settles level by level. For a model learned with depth, two found objects over each
    other's centres, neither larger, at levels that do not stack them: which lies on which
    cannot be told from the image (a :class:`VslError`)."""
    objects = [n for n, t in things.items() if t.kind == "object"]
    larger = 1.0 / rel.size_margin

    def rests(a: Thing, b: Thing) -> bool:  # a's bottom is at b's top
        return abs(b.top - a.bottom) < rel.z_tol

    for _ in range(len(objects)):
        for upper in sorted((things[n] for n in objects), key=lambda t: -t.top):
            under = [things[n] for n in objects if n != upper.name and inside(upper.centre, things[n].polygon,
                                                                           rel.support_margin)]
            bigger = [t for t in under if t.area > larger * upper.area]
            if not bigger or any(rests(upper, t) for t in under):
                continue
            lower = min(bigger, key=lambda t: t.area)
            things[lower.name] = at_level(lower, upper.bottom)
            break
        else:
            break
    if not any(i.observation.view.height is not None for i in model.instances):
        return
    for a, b in itertools.combinations([things[n] for n in objects], 2):
        alike = a.area <= larger * b.area and b.area <= larger * a.area
        if alike and overlaps(a, b, rel) and not rests(a, b) and not rests(b, a):
            raise VslError(f"without depth, {a.name} and {b.name} are seen in one place, neither smaller, at levels "
                           "that do not stack them: the model was learned with depth, and which lies on which "
                           "cannot be told from this image without it")


def _at_level(view: TopView, model: SymbolicModel, t: Thing, level: float, match: MatchParams) -> Thing:
    """``t`` found again with its top at ``level``: the match of its appearance in that plane
    nearest where it was found (else where it was, seen from that level)."""
    inst = model.instance(t.name)
    near = [(float(np.linalg.norm(x.centre - t.centre)), x) for c in
            find_all(view, replace(inst.observation, world_plane=level), match, few=True)
            for x in [_thing(inst, t.name, view, c.transform, c.theta, level)]]
    near = [(d, x) for d, x in near if d <= max(t.size) / 2]
    if near:
        return min(near, key=lambda dx: dx[0])[1]
    shift = view.true_xy(view.plane_xy(t.centre[None], np.array([t.top])), np.array([level]))[0] - t.centre
    return Thing(t.name, t.type, t.kind, t.centre + shift, t.yaw, t.size, level, t.thickness, t.polygon + shift)


def _landmarks_under(things: dict[str, Thing], missing: list[str], model: SymbolicModel,
                     p: PerceptionParams) -> list[str]:
    """Without depth: a landmark not seen, on which the demonstration started with a thing that
    is seen now resting on the table, is under that thing (the learned objects are all still
    there unless seen elsewhere). Adds them to ``things``; returns their names."""
    start = model.demo_states[0] if model.demo_states else frozenset()
    out = []
    for name in missing:
        inst = model.instance(name)
        if inst.kind != "landmark" or inst.polygon is None:
            continue
        on_it = [a[1] for a in start if a[0] == "on" and a[2] == name and a[1] in things]
        resting = [things[n] for n in on_it if things[n].kind == "object"
                   and support_of(things[n], things, model.relation_params) == TABLE
                   and abs(things[n].bottom - inst.top) < p.unseen_level_tol]
        if resting:
            x = resting[0]
            things[name] = Thing(name, inst.type, "landmark", x.centre.copy(), x.yaw, inst.size, inst.top, inst.top,
                                 footprint_at(inst, x.centre, x.yaw))
            out.append(name)
    return out


def _assign(found: list[Thing], olds: list[Thing]) -> list[Thing | None]:
    """For each found thing, the previously seen thing it most likely is (nearest, one each; by the
    heights of their tops too: of two look-alikes stacked, the upper is the one put on the other)."""
    out: list[Thing | None] = [None] * len(found)
    pairs = sorted(((float(np.linalg.norm([*(f.centre - o.centre), f.top - o.top])), i, j)
                    for i, f in enumerate(found) for j, o in enumerate(olds)))
    used_f, used_o = set(), set()
    for _, i, j in pairs:
        if i not in used_f and j not in used_o:
            out[i] = olds[j]
            used_f.add(i)
            used_o.add(j)
    return out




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


def _family(model: SymbolicModel, chain: list[str], t: Thing, perceived: "Perceived", p: PerceptionParams,
            tol: Tolerances) -> bool:
    """Whether an unseen thing is of the stack's kind: as wide as its members, and its top as
    high above what it rests on as they are thick."""
    members = [model.instance(n) for n in chain[1:]]
    thick = np.median([m.thickness for m in members])
    width = np.median([m.size[1] for m in members])
    under = next((a[2] for a in perceived.atoms if a[0] == "on" and a[1] == t.name), TABLE)
    base = 0.0 if under == TABLE or under not in perceived.things else perceived.things[under].top
    return abs((t.top - base) - thick) < tol.same_height and abs(t.size[1] - width) < p.family_width_tol


def world_goal(model: SymbolicModel, perceived: Perceived, settings: Settings | None = None) -> frozenset[Atom]:
    """The demonstrated goal over the world's names: look-alikes are matched so that as many goal
    facts as possible already hold. A goal that stacks objects in size order takes in the
    unseen objects of the same kind: all of them in one stack, in size order."""
    settings = settings or Settings()
    chain = size_chain(model)
    extra = [t for t in perceived.things.values() if t.type == UNSEEN and chain
             and _family(model, chain, t, perceived, settings.perception, settings.tolerances)]
    if chain is not None and extra:
        members = [perceived.things[n] for n in chain[1:] if n in perceived.things] + extra
        order = sorted(members, key=lambda t: -t.area)
        below = [chain[0]] + [t.name for t in order[:-1]]
        return frozenset(("on", t.name, b) for t, b in zip(order, below))
    groups: dict[str, list] = {}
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

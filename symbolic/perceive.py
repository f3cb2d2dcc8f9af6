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
from symbolic.things import TABLE, Atom, Thing, relations, support_of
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
    inferred = _infer_hidden(things, missing, model)
    missing = [m for m in missing if m not in inferred]
    atoms = relations(things, model.kinds, model.relation_params)
    return Perceived(things, atoms, tuple(missing), tuple(inferred), view)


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
        if not floating:
            break
        x = min(floating, key=lambda t: t.bottom)
        area = x.area
        cands = [model.instance(m) for m in pending]
        bigger = [c for c in cands if c.size[0] * c.size[1] > area]
        pick = min(bigger or cands, key=lambda c: c.size[0] * c.size[1])
        poly0 = pick.polygon - pick.polygon.mean(0) if pick.polygon is not None else np.zeros((4, 2))
        c, s = np.cos(x.yaw - pick.observation_yaw), np.sin(x.yaw - pick.observation_yaw)
        poly = poly0 @ np.array([[c, s], [-s, c]]) + x.centre
        things[pick.name] = Thing(pick.name, pick.type, "object", x.centre.copy(), x.yaw, pick.size, x.bottom,
                                  pick.thickness, poly)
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
        poly0 = inst.polygon - inst.polygon.mean(0)
        c, s = np.cos(x.yaw - inst.observation_yaw), np.sin(x.yaw - inst.observation_yaw)
        things[name] = Thing(name, inst.type, "landmark", x.centre.copy(), inst.observation_yaw + (x.yaw - inst.observation_yaw),
                             inst.size, inst.top, inst.top, poly0 @ np.array([[c, s], [-s, c]]) + x.centre)
        inferred.append(name)
    return inferred


def world_goal(model: SymbolicModel, perceived: Perceived) -> frozenset[Atom]:
    """The demonstrated goal over the world's names: look-alikes are matched so that as many goal
    facts as possible already hold."""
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

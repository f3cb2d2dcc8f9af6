"""What the view shows but no match explains: objects under others, and objects the
demonstration never had, found in the height map; and missing instances inferred under
what rests on them.

* :func:`unseen_objects`: every surface above the table that no perceived thing explains
  (inside its footprint at or below its top) is grouped by the level of its top; the pieces
  at one level within an object's length of each other are one object, its footprint their
  smallest enclosing rectangle (an object under a smaller one shows only its ends, and lies
  centred under it).
* such objects are named ``unseen1``, ``unseen2``, ... by size, largest first; given what was
  seen before, after the one expected there (:func:`symbolic.belief.name_found`).
* :func:`infer_hidden`: an instance that is not seen but must be there, because something
  rests above the table on nothing seen, is the missing instance that is the smallest one
  larger than what rests on it; a flat landmark hidden under what stands on it likewise.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from symbolic.instances import Instance
from symbolic.learn import SymbolicModel
from symbolic.things import TABLE, UNSEEN, Thing, inside, rectangle, support_of
from vsl.perception.footprints import inside_grown
from vsl.perception.view import TopView
from vsl.settings import PerceptionParams
from vsl.tolerances import Tolerances


def footprint_at(inst: Instance, centre: np.ndarray, yaw: float) -> np.ndarray:
    """An instance's learned footprint polygon moved to ``centre`` and turned to ``yaw``."""
    if inst.polygon is None:
        return np.repeat(np.asarray(centre, float)[None], 4, 0)
    poly0 = inst.polygon - inst.polygon.mean(0)
    c, s = np.cos(yaw - inst.observation_yaw), np.sin(yaw - inst.observation_yaw)
    return poly0 @ np.array([[c, s], [-s, c]]) + centre


def renamed(t: Thing, name: str) -> Thing:
    return Thing(name, t.type, t.kind, t.centre, t.yaw, t.size, t.top, t.thickness, t.polygon)


def _unexplained(view: TopView, things: dict[str, Thing], p: PerceptionParams,
                 tol: Tolerances) -> tuple[np.ndarray, np.ndarray]:
    """True table positions and heights of the surface above the table that no thing explains."""
    if view.height is None:
        return np.zeros((0, 2)), np.zeros(0)
    h = np.nan_to_num(view.height, nan=0.0)
    rows, cols = np.nonzero((h > tol.same_height) & view.valid)
    heights = h[rows, cols]
    xy = view.true_xy(view.to_table(np.stack([cols, rows], 1).astype(float)), heights)
    explained = np.zeros(len(xy), bool)
    m = p.explained_margin
    for t in things.values():
        poly = t.polygon.astype(np.float32).reshape(-1, 1, 2)
        covered = np.array([cv2.pointPolygonTest(poly, (float(x), float(y)), True) > -m for x, y in xy]) \
            if len(xy) < 4000 else inside_grown(t.polygon, xy, m)
        explained |= covered & (heights <= t.top + m)
    return xy[~explained], heights[~explained]


def _pieces(pts: np.ndarray, res: float, p: PerceptionParams) -> list[np.ndarray]:
    """The connected pieces of one level's points (table metres)."""
    grid = np.round((pts - pts.min(0)) / res).astype(int)
    img = np.zeros(grid.max(0)[::-1] + 1, np.uint8)
    img[grid[:, 1], grid[:, 0]] = 1
    img = cv2.morphologyEx(img, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    n, labels, stats, _ = cv2.connectedComponentsWithStats(img, connectivity=8)
    return [np.argwhere(labels == i)[:, ::-1] * res + pts.min(0) for i in range(1, n)
            if stats[i, cv2.CC_STAT_AREA] * res * res >= p.piece_ratio * p.unseen_min_area]


def _rectangle(allpts: np.ndarray, level: float, things: dict[str, Thing], p: PerceptionParams, tol: Tolerances):
    """The footprint of one object's points: their smallest rectangle, or, under something that
    rests on it (only parts show, the camera may see one end only), centred under that."""
    (cx, cy), (w, h), ang = cv2.minAreaRect(allpts)
    above = [t for t in things.values() if t.kind == "object" and abs(t.bottom - level) < p.resting_gap
             and inside_grown(t.polygon, allpts, tol.same_place).mean() > p.cover_ratio]
    if above:
        t = min(above, key=lambda t: np.linalg.norm(t.centre - allpts.mean(0)))
        d = np.array([np.cos(t.yaw), np.sin(t.yaw)])
        rel = allpts - t.centre
        half_l = float(np.abs(rel @ d).max())
        half_w = float(np.abs(rel @ np.array([-d[1], d[0]])).max())
        if half_l > max(t.size) / 2:
            return (float(t.centre[0]), float(t.centre[1])), (2 * half_l, 2 * half_w), float(np.degrees(t.yaw))
    return (cx, cy), (w, h), ang


@dataclass(frozen=True, eq=False)
class _Blob:
    """An object found in the height map: the level of its top, its points and its rectangle."""

    level: float
    points: np.ndarray
    centre: tuple[float, float]
    size: tuple[float, float]  # the rectangle's sides, as cv2.minAreaRect gives them
    angle_deg: float


def _level_objects(xy: np.ndarray, heights: np.ndarray, view: TopView, things: dict[str, Thing], longest: float,
                   p: PerceptionParams, tol: Tolerances) -> list[_Blob]:
    """Each object found level by level, highest first."""
    res = view.canvas.resolution
    found: list[_Blob] = []
    levels = np.round(heights / p.level_step) * p.level_step
    for level in sorted(set(levels.tolist()), reverse=True):
        sel = np.abs(heights - level) < p.unseen_level_tol
        if sel.sum() * res * res < p.unseen_min_area:
            continue
        pieces = _pieces(xy[sel], res, p)
        while pieces:
            group = [pieces.pop(0)]
            near = [i for i, q in enumerate(pieces) if np.linalg.norm(q.mean(0) - group[0].mean(0)) < longest]
            group += [pieces[i] for i in near]
            pieces = [q for i, q in enumerate(pieces) if i not in near]
            allpts = np.concatenate(group).astype(np.float32)
            if len(allpts) * res * res < p.unseen_min_area:
                continue
            (cx, cy), (w, h), ang = _rectangle(allpts, level, things, p, tol)
            if min(w, h) < p.min_width or max(w, h) > longest:
                continue
            if any(abs(f.level - level) < 2 * p.unseen_level_tol and
                   np.linalg.norm(np.subtract(f.centre, (cx, cy))) < p.next_level_radius for f in found):
                continue  # the same object, seen at the next level
            found.append(_Blob(level, allpts, (cx, cy), (w, h), ang))
    return found


def unseen_objects(view: TopView, things: dict[str, Thing], model: SymbolicModel, chain: list[str] | None,
                   p: PerceptionParams | None = None, tol: Tolerances | None = None) -> list[Thing]:
    """Objects in the world that no perceived thing explains, found in the height map (see the
    module docstring); of type :data:`UNSEEN`. ``chain`` is the goal's size-ordered stack, if any,
    whose members' thickness an object under others is taken to have."""
    p, tol = p or PerceptionParams(), tol or Tolerances()
    if view.height is None or view.camera is None:
        return []
    xy, heights = _unexplained(view, things, p, tol)
    res = view.canvas.resolution
    if len(xy) * res * res < p.unseen_min_area:
        return []
    longest = max((max(i.size) for i in model.instances if i.kind == "object"), default=0.1) * p.longest_factor
    found = _level_objects(xy, heights, view, things, longest, p, tol)
    out = []
    for k, blob in enumerate(sorted(found, key=lambda f: -f.size[0] * f.size[1])):
        level, (w, h), ang = blob.level, blob.size, blob.angle_deg
        yaw = np.radians(ang) if w >= h else np.radians(ang + 90)
        centre = np.array(blob.centre)
        below = [t.top for t in things.values() if t.top < level - p.resting_gap and inside(centre, t.polygon)]
        thickness = level - max(below, default=0.0)
        if chain is not None:
            # what lies under it may not be perceived yet: take the stack's members' thickness
            thickness = float(np.median([model.instance(n).thickness for n in chain[1:]]))
        poly = rectangle(centre, float(yaw), (max(w, h) / 2, min(w, h) / 2))
        out.append(Thing(f"{UNSEEN}{k + 1}", UNSEEN, "object", centre, float(yaw), (float(max(w, h)), float(min(w, h))),
                         float(level), float(thickness), poly))
    return out


def infer_hidden(things: dict[str, Thing], missing: list[str], model: SymbolicModel,
                 p: PerceptionParams | None = None) -> list[str]:
    """Place missing instances under things that rest above the table on nothing seen (adds them
    to ``things``); returns their names."""
    p = p or PerceptionParams()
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
                                  pick.thickness, footprint_at(pick, x.centre, x.yaw))
        inferred.append(pick.name)
    # a flat landmark hidden under what stands on it: something rests at the landmark's height
    for name in [m for m in missing if m not in inferred]:
        inst = model.instance(name)
        if inst.kind != "landmark" or inst.top < p.flat_landmark or inst.polygon is None:
            continue
        resting = [t for t in things.values() if t.kind == "object" and abs(t.bottom - inst.top) < p.unseen_level_tol
                   and support_of(t, things, params) == TABLE]
        if not resting:
            continue
        x = min(resting, key=lambda t: t.bottom)
        things[name] = Thing(name, inst.type, "landmark", x.centre.copy(), x.yaw,
                             inst.size, inst.top, inst.top, footprint_at(inst, x.centre, x.yaw))
        inferred.append(name)
    return inferred


__all__ = ["UNSEEN", "footprint_at", "infer_hidden", "renamed", "unseen_objects"]

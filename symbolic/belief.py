"""What the robot keeps in mind from one look to the next: a thing that went out of sight
under others is still where it was last seen, and a thing it has just put down is where it
put it.

Perception (:func:`symbolic.perceive.perceive`) finds what shows in one view; with the
perception of the look before, a thing seen then and not found now is kept where it was
(:func:`keep_hidden`) as long as the view agrees that it can still be there:

* inside its footprint the camera sees nothing well below its top: where a thing's top is,
  no lower surface can be seen, so a lower one there means it has gone;
* nothing found now takes up its room: no footprint overlapping its own with heights that
  overlap its own (a look-alike seen there now is that thing, not another one under it).

The robot knows what it moved (``moved``: the thing as the plan step meant to leave it): that
thing is not kept at its old place but looked for where it was put. Things are taken from the
highest down, so that those kept count as taking up room for the ones under them.

Objects of types the demonstration never showed have no appearance to tell them apart; a new
find is named (:func:`name_found`) after the thing expected nearest to it, of a like size: the
one the robot has just put there, or one seen there before; then after one of its size; else
anew. What the robot put down and is not found at all is kept where it was put, if the view
agrees (:func:`keep_placed`).
"""

from __future__ import annotations

import cv2
import numpy as np

from symbolic.things import Thing
from vsl.perception.view import TopView
from vsl.settings import PerceptionParams, RelationParams
from vsl.tolerances import Tolerances


def surface_inside(view: TopView, polygon: np.ndarray, shrink: float) -> np.ndarray:
    """The heights of the surface the view sees at true table positions inside ``polygon``
    (shrunk by ``shrink`` metres); empty without a height map or where nothing is seen."""
    if view.height is None or view.camera is None:
        return np.zeros(0)
    finite = np.isfinite(view.height)
    if not finite.any():
        return np.zeros(0)
    top = float(np.max(view.height[finite]))
    # what lies inside the footprint at any height up to the highest in view is seen in this window
    ends = np.concatenate([polygon, view.plane_xy(polygon, np.full(len(polygon), max(top, 0.0)))])
    px = view.to_pixels(ends)
    rows, cols = view.height.shape
    c0, r0 = np.maximum(np.floor(px.min(0)).astype(int) - 2, 0)
    c1, r1 = np.minimum(np.ceil(px.max(0)).astype(int) + 2, [cols - 1, rows - 1])
    if c1 <= c0 or r1 <= r0:
        return np.zeros(0)
    window = view.height[r0:r1 + 1, c0:c1 + 1]
    rr, cc = np.nonzero(np.isfinite(window) & view.valid[r0:r1 + 1, c0:c1 + 1])
    heights = window[rr, cc]
    true = view.true_xy(view.to_table(np.stack([cc + c0, rr + r0], 1).astype(float)), heights)
    mask = np.zeros(window.shape, np.uint8)
    cv2.fillPoly(mask, [np.round(view.to_pixels(polygon) - [c0, r0]).astype(np.int32)], 1)
    k = int(round(shrink / view.canvas.resolution))
    if k > 0:
        mask = np.asarray(cv2.erode(mask, np.ones((2 * k + 1, 2 * k + 1), np.uint8)), np.uint8)
    at = np.round(view.to_pixels(true) - [c0, r0]).astype(int)
    ok = (at[:, 0] >= 0) & (at[:, 1] >= 0) & (at[:, 0] < window.shape[1]) & (at[:, 1] < window.shape[0])
    inside = np.zeros(len(at), bool)
    inside[ok] = mask[at[ok, 1], at[ok, 0]] > 0
    return heights[inside]


def vacated(view: TopView, t: Thing, p: PerceptionParams, tol: Tolerances) -> bool:
    """Whether the view shows that ``t`` is not where it was: a share of its footprint is seen
    well below its top. A footprint of which nothing is seen (hidden behind something tall)
    says nothing."""
    h = surface_inside(view, t.polygon, p.explained_margin)
    if len(h) * view.canvas.resolution ** 2 < p.piece_ratio * p.unseen_min_area:
        return False
    return float(np.mean(h < t.top - tol.same_height)) > p.vacated_ratio


def overlaps(a: Thing, b: Thing, params: RelationParams) -> bool:
    """Whether two things would take up the same room: their heights overlap by more than the
    resting tolerance and their footprints by a share of the smaller one."""
    if min(a.top, b.top) - max(a.bottom, b.bottom) <= params.z_tol:
        return False
    pa = cv2.convexHull(a.polygon.astype(np.float32))
    pb = cv2.convexHull(b.polygon.astype(np.float32))
    common, _ = cv2.intersectConvexConvex(pa, pb)
    return common > 0.25 * min(a.area, b.area)


def _fits(view: TopView, t: Thing, things: dict[str, Thing], params: RelationParams, p: PerceptionParams,
          tol: Tolerances) -> bool:
    return not vacated(view, t, p, tol) and not any(
        overlaps(t, o, params) for o in things.values() if o.name != t.name)


def keep_hidden(view: TopView, things: dict[str, Thing], previous: dict[str, Thing], moved: dict[str, Thing],
                params: RelationParams, p: PerceptionParams, tol: Tolerances) -> list[str]:
    """Keep in ``things`` what was perceived before (``previous``), is not found now, and can
    still be where it was (see the module docstring); the robot's own move (``moved``) is not
    kept at its old place. Returns the names kept."""
    kept = []
    for old in sorted(previous.values(), key=lambda t: -t.top):
        if old.name in things or old.name in moved:
            continue
        if _fits(view, old, things, params, p, tol):
            things[old.name] = old
            kept.append(old.name)
    return kept


def keep_placed(view: TopView, things: dict[str, Thing], moved: dict[str, Thing], params: RelationParams,
                p: PerceptionParams, tol: Tolerances) -> list[str]:
    """Keep what the robot put down and is not found at all where it was put, if the view agrees."""
    kept = []
    for name, t in moved.items():
        if name not in things and _fits(view, t, things, params, p, tol):
            things[name] = t
            kept.append(name)
    return kept


def _renamed(t: Thing, name: str) -> Thing:
    return Thing(name, t.type, t.kind, t.centre, t.yaw, t.size, t.top, t.thickness, t.polygon)


def name_found(found: list[Thing], expected: list[Thing], taken: set[str], prefix: str,
               p: PerceptionParams) -> list[Thing]:
    """Name things that no appearance tells apart (see the module docstring): ``expected`` are
    the things they may be, where each should be now; ``taken`` the names in use."""
    def alike(a: Thing, b: Thing, scale: float) -> bool:
        return abs(a.size[0] - b.size[0]) < scale * p.unseen_size_tol and \
            abs(a.size[1] - b.size[1]) < scale * p.unseen_size_tol

    names: dict[int, str] = {}
    free = [e for e in expected if e.name not in taken]
    pairs = sorted((float(np.linalg.norm(f.centre - e.centre)), i, j) for i, f in enumerate(found)
                   for j, e in enumerate(free) if alike(f, e, 2.0))
    used: set[int] = set()
    for d, i, j in pairs:  # first the one expected there
        if i not in names and j not in used and d < 0.5 * max(free[j].size):
            names[i] = free[j].name
            used.add(j)
    for i, f in sorted(enumerate(found), key=lambda it: -it[1].area):  # then one of its size
        rest = [j for j, e in enumerate(free) if j not in used and alike(f, e, 1.0)]
        if i not in names and rest:
            j = min(rest, key=lambda j: abs(free[j].size[0] - f.size[0]))
            names[i] = free[j].name
            used.add(j)
    busy = set(taken) | set(names.values()) | {e.name for e in free}
    n, out = 1, []
    for i, f in sorted(enumerate(found), key=lambda it: -it[1].area):
        if i not in names:
            while f"{prefix}{n}" in busy:
                n += 1
            names[i] = f"{prefix}{n}"
            busy.add(names[i])
        out.append(_renamed(f, names[i]))
    return out


__all__ = ["keep_hidden", "keep_placed", "name_found", "overlaps", "surface_inside", "vacated"]

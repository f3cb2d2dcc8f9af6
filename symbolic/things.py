"""Perceived things and the relations between them, computed by spatial reasoning.

A :class:`Thing` is an object or a landmark as the robot perceives it: its footprint
on the table, the height of its top, its frame (centre and yaw). Relations:

- ``on x y``: ``x`` rests on ``y`` (its bottom at ``y``'s top, its centre over ``y``), or
  on the ``table`` constant when it rests on the bare table;
- ``clear y``: nothing rests on ``y``;
- ``smaller x y``: ``x``'s footprint is smaller than ``y``'s (a size order, static);
- ``<kind> x y`` for each learned placement relation: ``x`` lies at that kind's offset in
  ``y``'s frame, e.g. to the right of ``y`` or at a slot along a baseline;
- ``free-<kind> y``: that place next to ``y`` is empty: nothing is at it, and nothing else
  reaches into it (something nearly at it, that the same action puts right, leaves it free).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from vsl.geometry import wrap_angle
from vsl.settings import RelationParams

Atom = tuple[str, ...]
TABLE = "table"
UNSEEN = "unseen"  # the type of objects that were not in the demonstration


@dataclass(frozen=True, eq=False)
class Thing:
    name: str
    type: str
    kind: str  # "object" or "landmark"
    centre: np.ndarray  # true table (x, y), metres
    yaw: float  # frame angle (radians)
    size: tuple[float, float]  # footprint length, width (m)
    top: float  # height of the top surface (m)
    thickness: float  # height of the thing itself (m)
    polygon: np.ndarray  # footprint outline, table metres

    @property
    def bottom(self) -> float:
        return self.top - self.thickness

    @property
    def area(self) -> float:
        return float(abs(cv2.contourArea(self.polygon.astype(np.float32))))

    def to_local(self, xy: np.ndarray, yaw: float) -> tuple[float, float, float]:
        """A pose (xy, yaw) expressed in this thing's frame: (dx, dy, dyaw)."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        d = np.asarray(xy) - self.centre
        return float(c * d[0] + s * d[1]), float(-s * d[0] + c * d[1]), wrap_angle(yaw - self.yaw)

    def to_world(self, offset: tuple[float, float, float]) -> tuple[np.ndarray, float]:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx, dy, dyaw = offset
        return self.centre + np.array([c * dx - s * dy, s * dx + c * dy]), wrap_angle(self.yaw + dyaw)

    def moved_to(self, centre: np.ndarray, yaw: float, top: float) -> "Thing":
        c, s = math.cos(yaw - self.yaw), math.sin(yaw - self.yaw)
        rot = np.array([[c, -s], [s, c]])
        poly = (self.polygon - self.centre) @ rot.T + centre
        return Thing(self.name, self.type, self.kind, np.asarray(centre, float), yaw, self.size, top,
                     self.thickness, poly)


@dataclass(frozen=True)
class PlacementKind:
    """A learned way of placing an object next to a reference: an offset in the reference's frame."""

    name: str
    offset: tuple[float, float, float]  # dx, dy (m), dyaw (rad)
    size: tuple[float, float]  # footprint of what was placed there

    def slot(self, ref: Thing) -> tuple[np.ndarray, float]:
        return ref.to_world(self.offset)


def schema_name(relation: str) -> str:
    """The action schema that makes ``relation`` (``on``, or a learned placement such as ``at1``)."""
    return f"put-{relation}"


def relation_of(schema: str) -> str:
    """The relation an action schema named by :func:`schema_name` makes."""
    if not schema.startswith("put-"):
        raise ValueError(f"{schema!r} is not a learned placement schema")
    return schema[len("put-"):]


def inside(point: np.ndarray, polygon: np.ndarray, margin: float = 0.0) -> bool:
    return cv2.pointPolygonTest(polygon.astype(np.float32).reshape(-1, 1, 2),
                                (float(point[0]), float(point[1])), True) >= -margin


def support_of(x: Thing, things: dict[str, Thing], params: RelationParams) -> str:
    best, best_top = TABLE, -1.0
    for y in things.values():
        if y.name == x.name or y.top > x.top - params.support_below:
            continue
        if abs(x.bottom - y.top) < params.z_tol and inside(x.centre, y.polygon, params.support_margin) \
                and y.top > best_top:
            best, best_top = y.name, y.top
    return best


def relations(things: dict[str, Thing], kinds: tuple[PlacementKind, ...] = (),
              params: RelationParams | None = None) -> frozenset[Atom]:
    """Every relation that holds among ``things`` (see the module docstring)."""
    params = params or RelationParams()
    atoms: set[Atom] = set()
    objects = [t for t in things.values() if t.kind == "object"]
    supported = set()
    for x in objects:
        under = support_of(x, things, params)
        atoms.add(("on", x.name, under))
        supported.add(under)
    for x in objects:
        atoms.add(("smaller", x.name, TABLE))  # the table is larger than anything on it
    for y in things.values():
        if y.name not in supported:
            atoms.add(("clear", y.name))
        for x in objects:
            if x.name != y.name and x.area < params.size_margin * y.area:
                atoms.add(("smaller", x.name, y.name))
    for k in kinds:
        for ref in things.values():
            slot, slot_yaw = k.slot(ref)
            occupied = False
            for x in objects:
                if x.name == ref.name:
                    continue
                dist = float(np.linalg.norm(x.centre - slot))
                if dist < params.xy_tol and abs(wrap_angle(x.yaw - slot_yaw)) < params.yaw_tol:
                    atoms.add((k.name, x.name, ref.name))
                    occupied = True  # what is at the place takes it
                # something well inside the slot but not quite at it can be put right by the same
                # action; anything else whose footprint reaches into the slot takes it
                elif 2 * params.xy_tol <= dist and _reaches_into(_outline(x), slot, slot_yaw, k.size,
                                                                 params.slot_overlap):
                    occupied = True
            if not occupied:
                atoms.add((f"free-{k.name}", ref.name))
    return frozenset(atoms)


def _outline(x: Thing) -> np.ndarray:
    """``x``'s footprint outline; its rectangle (centre, yaw, size) where the outline has no area
    (a thing known only by its centre)."""
    if x.area > 1e-8:
        return x.polygon
    return rectangle(x.centre, x.yaw, (x.size[0] / 2, x.size[1] / 2))


def rectangle(centre: np.ndarray, yaw: float, half: tuple[float, float]) -> np.ndarray:
    """The corners of the rectangle of half-length and half-width ``half`` (length along ``yaw``) at ``centre``."""
    c, s = math.cos(yaw), math.sin(yaw)
    hl, hw = half
    return np.array([[-hl, -hw], [hl, -hw], [hl, hw], [-hl, hw]]) @ np.array([[c, s], [-s, c]]) + centre


def _reaches_into(polygon: np.ndarray, centre: np.ndarray, yaw: float, size: tuple[float, float],
                  depth: float) -> bool:
    """Whether a footprint reaches more than ``depth`` into the rectangle of ``size`` (length along
    ``yaw``) at ``centre``: it meets the rectangle shrunk by ``depth`` on every side."""
    corners = rectangle(centre, yaw, (max(size[0] / 2 - depth, 1e-4), max(size[1] / 2 - depth, 1e-4)))
    hull = cv2.convexHull(np.asarray(polygon, np.float32))
    common, _ = cv2.intersectConvexConvex(hull, corners.astype(np.float32))
    return common > 0.0

"""Drawing one generated task (:mod:`sim.generator`): its pads, objects, looks and the tutor's
placements, laid out on paper (no simulator) and written as a task file's TOML text.

The pads and every goal lie in :data:`GOAL_REGION` (the left of the table), the objects
start in :data:`START_REGION` (its right), so no start can stand where a goal goes, in
the demonstration or in reproduction, whatever the seed of the episode. A place is drawn
again until its footprint is clear of every other (pads, objects at table level, what
overhangs its support) by :data:`CLEARANCE`, in both the demonstration's layout of the pads
and the reproduction's.
"""

from __future__ import annotations

import colorsys
import math
from dataclasses import dataclass, field

import numpy as np

from sim.scene import separated  # the one test of two footprints apart, as the scene lays out starts

GOAL_REGION = (-0.28, -0.15, -0.01, 0.20)  # x0, y0, x1, y1 (m): pads and goals
START_REGION = (0.03, -0.15, 0.27, 0.21)  # where the objects lie at the starts
CLEARANCE = 0.01  # m between the footprints of a goal and of anything else
PAD_GAP = 0.075  # m between pads: room for slots
MAX_STACK_HEIGHT = 0.12  # m, the top of a tower above the table
WORDS = ("HOME", "DOCK", "BASE", "SPOT", "GOAL", "NEST", "PORT", "BAY")


@dataclass
class Body:
    name: str
    polygon: np.ndarray  # (N, 2) counter-clockwise, centred on its centroid
    height: float
    shape: str  # "box" or a polygon's name
    look: dict
    symmetry_deg: float = 360.0
    supports: bool = False  # something may be stacked on it (a box)
    hull: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.hull = convex_hull(self.polygon)

    @property
    def radius(self) -> float:
        return float(np.max(np.linalg.norm(self.polygon, axis=1)))

    @property
    def extent(self) -> tuple[float, float]:
        span = self.polygon.max(0) - self.polygon.min(0)
        return float(span[0]), float(span[1])


@dataclass(frozen=True)
class TaskDraw:
    name: str
    family: str
    text: str


def convex_hull(points: np.ndarray) -> np.ndarray:
    """The counter-clockwise convex hull of 2-D ``points`` (monotone chain)."""
    pts = sorted(map(tuple, np.asarray(points, float)))
    if len(pts) < 3:
        return np.array(pts)

    def half(seq):
        out: list = []
        for p in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1])


def placed(polygon: np.ndarray, pose: tuple[float, float, float]) -> np.ndarray:
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    return polygon @ np.array([[c, s], [-s, c]]) + np.array([x, y])


def inside(poly: np.ndarray, region: tuple[float, float, float, float]) -> bool:
    x0, y0, x1, y1 = region
    return bool(poly[:, 0].min() >= x0 and poly[:, 0].max() <= x1 and poly[:, 1].min() >= y0
                and poly[:, 1].max() <= y1)


def compose(ref: tuple[float, float, float], offset: tuple[float, float, float]) -> tuple[float, float, float]:
    """The pose ``offset`` (dx, dy, dyaw) in the frame of pose ``ref``."""
    x, y, yaw = ref
    dx, dy, dyaw = offset
    c, s = math.cos(yaw), math.sin(yaw)
    return x + c * dx - s * dy, y + s * dx + c * dy, yaw + dyaw


# ------------------------------------------------------------------ shapes and looks

def _rectangle(l: float, w: float) -> np.ndarray:
    return np.array([[-l / 2, -w / 2], [l / 2, -w / 2], [l / 2, w / 2], [-l / 2, w / 2]])


def _centred(poly: np.ndarray) -> np.ndarray:
    x, y = poly[:, 0], poly[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cross = x * y1 - x1 * y
    area = cross.sum() / 2
    centre = np.array([((x + x1) * cross).sum(), ((y + y1) * cross).sum()]) / (6 * area)
    return poly - centre


def _footprint(shape: str, size: str, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """A footprint polygon and a height for a shape of a size class."""
    scale = 0.62 if size == "small" else 1.0
    height = {"normal": (0.015, 0.032), "small": (0.018, 0.025), "thin": (0.010, 0.010),
              "tall": (0.022, 0.045)}[size]
    h = float(rng.uniform(*height))
    if shape == "box":
        if size == "small":
            l = w = float(rng.uniform(0.024, 0.027))
            w = l if rng.random() < 0.5 else float(rng.uniform(0.024, l))
        else:
            l = float(rng.uniform(0.035, 0.072 if size != "tall" else 0.06))
            w = float(rng.uniform(0.03, min(l, 0.05)))
        return _rectangle(l, w), h
    if shape == "hexagon":
        r = scale * float(rng.uniform(0.0185, 0.025))
        a = np.radians(np.arange(6) * 60.0)
        return np.stack([r * np.cos(a), r * np.sin(a)], 1), h
    if shape == "trapezoid":
        a, b = scale * float(rng.uniform(0.028, 0.038)), scale * float(rng.uniform(0.015, 0.022))
        d = scale * float(rng.uniform(0.015, 0.02))
        return _centred(np.array([[-a, -d], [a, -d], [b, d], [-b, d]])), h
    side = scale * float(rng.uniform(0.045, 0.055))
    notch = side * float(rng.uniform(0.4, 0.5))
    hs = side / 2
    poly = np.array([[-hs, -hs], [hs, -hs], [hs, hs - notch], [hs - notch, hs - notch], [hs - notch, hs], [-hs, hs]])
    return _centred(poly), h


def _colour(rng: np.random.Generator, light: bool = False) -> str:
    h = float(rng.random())
    s = float(rng.uniform(0.2, 0.45)) if light else float(rng.uniform(0.45, 0.9))
    v = float(rng.uniform(0.7, 0.9)) if light else float(rng.uniform(0.4, 0.9))
    r, g, b = colorsys.hsv_to_rgb(h, s, v)
    return f"#{int(255 * r):02x}{int(255 * g):02x}{int(255 * b):02x}"


def _look(pattern: str, rng: np.random.Generator, used_text: set[str], light: bool = False) -> dict:
    look = {"pattern": pattern, "color": _colour(rng, light), "seed": int(rng.integers(1, 1 << 30))}
    if pattern == "letter":
        letters = [c for c in "ABCDEFGHJKLMNPQRSTUVWXYZ" if c not in used_text]
        look["text"] = str(rng.choice(letters))
        used_text.add(look["text"])
    elif pattern == "label":
        words = [w for w in WORDS if w not in used_text] or list(WORDS)
        look["text"] = str(rng.choice(words))
        used_text.add(look["text"])
    return look


def _symmetry(shape: str, polygon: np.ndarray) -> float:
    if shape == "hexagon":
        return 60.0
    if shape == "box":
        l, w = polygon.max(0) - polygon.min(0)
        return 90.0 if abs(l - w) < 0.002 else 180.0
    return 360.0


def draw_objects(knobs, rng: np.random.Generator, used_text: set[str]) -> tuple[list[Body], list[list[str]]]:
    """The objects of a task and its groups of look-alike twins."""
    n = int(rng.integers(knobs.objects[0], knobs.objects[1] + 1))
    bodies: list[Body] = []
    twins: list[list[str]] = []
    while len(bodies) < n:
        shape = str(rng.choice(knobs.shapes))
        size = str(rng.choice(knobs.sizes))
        poly, h = _footprint(shape, size, rng)
        look = _look(str(rng.choice(knobs.looks)), rng, used_text)
        name = f"{shape.lower()}{len(bodies) + 1}"
        first = Body(name, poly, h, shape, look, _symmetry(shape, poly), supports=shape == "box")
        bodies.append(first)
        if len(bodies) < n and rng.random() < knobs.twins:
            bodies.append(Body(f"{shape.lower()}{len(bodies) + 1}", poly, h, shape, dict(look), first.symmetry_deg,
                               first.supports))
            twins.append([first.name, bodies[-1].name])
    return bodies, twins


def draw_pads(knobs, rng: np.random.Generator, used_text: set[str]) -> tuple[list[Body], list[list[str]]]:
    """The pads of a task (flat solid boxes) and their group of look-alikes, if any."""
    n = int(rng.integers(knobs.pads[0], knobs.pads[1] + 1))
    pads: list[Body] = []
    for k in range(n):
        if k == 1 and rng.random() < knobs.pad_twins:
            first = pads[0]
            pads.append(Body(f"pad{k + 1}", first.polygon, first.height, "box", dict(first.look), 180.0, True))
            continue
        l, w = float(rng.uniform(0.10, 0.13)), float(rng.uniform(0.08, 0.10))
        look = _look(str(rng.choice(knobs.pad_looks)), rng, used_text, light=True)
        pads.append(Body(f"pad{k + 1}", _rectangle(l, w), 0.004, "box", look, 180.0, True))
    twins = [["pad1", "pad2"]] if n >= 2 and pads[1].look == pads[0].look else []
    return pads, twins


def pad_poses(pads: list[Body], rng: np.random.Generator, turn_deg: float, tries: int = 200,
              restarts: int = 20) -> list[tuple[float, float, float]] | None:
    """Poses for ``pads`` inside the goal region, :data:`PAD_GAP` apart (None: no room found)."""
    x0, y0, x1, y1 = GOAL_REGION
    margin = 0.015
    for _ in range(restarts):
        poses: list[tuple[float, float, float]] = []
        for pad in pads:
            for _ in range(tries):
                pose = (float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1)),
                        math.radians(float(rng.uniform(-turn_deg, turn_deg))))
                poly = placed(pad.polygon, pose)
                if inside(poly, (x0 + margin, y0 + margin, x1 - margin, y1 - margin)) and all(
                        separated(poly, placed(q.polygon, p), PAD_GAP) for q, p in zip(pads, poses)):
                    poses.append(pose)
                    break
            else:
                break
        if len(poses) == len(pads):
            return poses
    return None

"""Tasks are data: one TOML file per task, validated into typed records.

A malformed file raises :class:`vsl.errors.TaskFileError` whose message names the
file, the key and what is wrong, e.g.
``tower-of-hanoi.toml: objects[1].shape.box: expected 3 positive numbers (metres), got [0.1, 0.04]``.

File layout (all lengths in metres, angles in degrees)::

    name = "tower-of-hanoi"
    description = "one line"
    capabilities = ["relative-positioning", ...]

    [[landmarks]]                     # seen, never moved by the robot
    name = "base1"
    shape = { box = [0.12, 0.09, 0.004] }        # or { polygon = [[x, y], ...], height = h }
    look = { pattern = "label", color = "#d8c8a0", text = "1", seed = 1 }
    pose = [x, y, yaw]
    solid = true                      # false: paint on the table, no collision
    dynamic = false                   # true: the tutor may move it before reproduction

    [[objects]]                       # what the tutor (and then the robot) moves
    name = "small"
    shape = { box = [0.06, 0.04, 0.02] }
    look = { pattern = "blobs", color = "#3070c0", seed = 11 }
    mass = 0.1
    symmetry_deg = 180                # the yaw period of the shape for scoring

    [demonstration]
    start = [ {object = "large", on = "base1"}, ... ]      # placements, in order
    operations = [ {object = "small", on = "base2"}, ... ] # what the tutor does

    [reproduction]
    start = [ {sample = ["base1", "base2"], region = [x0, y0, x1, y1], yaw = [-15, 15], gap = 0.03},
              {object = "large", on = "base1"}, ... ]

    [[success]]
    relation = "on"                   # or "near" with ref and offset = [dx, dy, dyaw]
    object = "small"
    support = "medium"

    interchangeable = [["roof1", "roof2"]]   # look-alikes: success up to swapping them

    [reproduction]                    # the tutor during reproduction (all optional)
    turns = "alternate"               # "none", "tutor-first" or "alternate" (turn-taking)
    hidden = ["cat"]                  # off the table at the start
    tutor = [ {after = 0, object = "cat", at = [0.1, 0.15, 0]}, ... ]  # after the robot's n-th turn
    classify = true                   # the robot classifies what it sees (animals versus machines)

    [[variants]]                      # named variants of this task, as `vsl run --variant NAME`
    name = "user-intervention"
    description = "..."
    turns = "tutor-first"
    tutor = [ {after = 0, object = "small", on = "base3"} ]
    success = [ {relation = "on", object = "large", support = "base3"}, ... ]  # judged by these instead

A placement is ``{object, on}`` (stacked on a support, centred unless ``offset``),
``{object, near, offset}`` (a pose in the frame of ``near``, resting on the table) or
``{object, at = [x, y, yaw]}`` (an absolute table pose).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from sim.meshes import rectangle
from sim.textures import PATTERNS, Look
from vsl.errors import TaskFileError

CAPABILITIES = ("relative-positioning", "absolute-positioning", "classification",
                "turn-taking", "user-intervention")
RELATIONS = ("on", "near")


@dataclass(frozen=True)
class Shape:
    polygon: np.ndarray  # (N, 2) counter-clockwise footprint in the body frame
    height: float
    is_box: bool

    @property
    def footprint_radius(self) -> float:
        return float(np.max(np.linalg.norm(self.polygon, axis=1)))

    @property
    def extent(self) -> tuple[float, float]:
        span = self.polygon.max(0) - self.polygon.min(0)
        return float(span[0]), float(span[1])


@dataclass(frozen=True)
class LandmarkSpec:
    name: str
    shape: Shape
    look: Look
    pose: tuple[float, float, float]  # x, y, yaw (rad)
    solid: bool
    dynamic: bool


@dataclass(frozen=True)
class ObjectSpec:
    name: str
    shape: Shape
    look: Look
    mass: float
    symmetry: float  # yaw period in radians


@dataclass(frozen=True)
class Placement:
    """Put ``object`` on ``on``, near ``near`` with ``offset``, or at an absolute pose ``at``."""

    object: str
    on: str | None = None
    near: str | None = None
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)  # dx, dy (m), dyaw (rad) in the reference frame
    at: tuple[float, float, float] | None = None  # x, y, yaw (rad)


@dataclass(frozen=True)
class Sample:
    """Draw poses for ``names`` uniformly in ``region`` without overlap."""

    names: tuple[str, ...]
    region: tuple[float, float, float, float]
    yaw: tuple[float, float]  # radians
    gap: float


TURNS = ("none", "tutor-first", "alternate")


@dataclass(frozen=True)
class TutorMove:
    """What the tutor does during reproduction: ``placement``, once the robot has taken
    ``after`` turns (0: before the robot's first). The robot is not told; it sees it."""

    after: int
    placement: "Placement | Sample"  # a sample puts the objects at random poses in its region


@dataclass(frozen=True)
class Interaction:
    """How the tutor takes part in a reproduction.

    ``turns``: "none" (the robot works alone), "tutor-first" (the robot waits until the
    tutor has acted, then carries on alone) or "alternate" (before each of its turns the
    robot waits until the world changes, then takes one action). ``hidden`` objects are
    off the table at the start; a tutor move brings them in.
    """

    turns: str = "none"
    tutor: tuple[TutorMove, ...] = ()
    hidden: tuple[str, ...] = ()
    classify: bool = False  # the robot classifies what it sees instead of following the demonstrated order


@dataclass(frozen=True)
class TaskVariant:
    """A variant defined by the task file: another interaction, and the success it is judged by."""

    name: str
    description: str
    interaction: Interaction
    success: tuple["SuccessRelation", ...] = ()  # empty: the task's own
    start: tuple["Placement | Sample", ...] = ()  # empty: the task's reproduction start


@dataclass(frozen=True)
class SuccessRelation:
    relation: str
    object: str
    reference: str
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Scoring:
    xy_tol: float = 0.015
    yaw_tol: float = math.radians(8.0)
    z_tol: float = 0.006


@dataclass(frozen=True)
class TaskSpec:
    name: str
    description: str
    capabilities: tuple[str, ...]
    landmarks: tuple[LandmarkSpec, ...]
    objects: tuple[ObjectSpec, ...]
    demo_start: tuple[Placement | Sample, ...]
    demo_operations: tuple[Placement, ...]
    repro_start: tuple[Placement | Sample, ...]
    success: tuple[SuccessRelation, ...]
    scoring: Scoring
    source: str
    interchangeable: tuple[tuple[str, ...], ...] = ()  # groups of look-alike bodies, any of which will do
    interaction: Interaction = Interaction()
    variants: tuple[TaskVariant, ...] = ()

    def variant(self, name: str) -> TaskVariant | None:
        return next((v for v in self.variants if v.name == name), None)

    def group_of(self, name: str) -> tuple[str, ...]:
        for g in self.interchangeable:
            if name in g:
                return g
        return (name,)

    def body_names(self) -> list[str]:
        return [b.name for b in self.landmarks] + [o.name for o in self.objects]

    def object(self, name: str) -> ObjectSpec:
        for o in self.objects:
            if o.name == name:
                return o
        raise KeyError(name)

    def landmark(self, name: str) -> LandmarkSpec:
        for b in self.landmarks:
            if b.name == name:
                return b
        raise KeyError(name)


class _Reader:
    """Walks a parsed TOML tree, naming the file and key path in every complaint."""

    def __init__(self, source: str, data: Any, path: str = ""):
        self.source, self.data, self.path = source, data, path

    def fail(self, what: str, key: str | None = None) -> TaskFileError:
        where = self._key(key) if key is not None else self.path
        return TaskFileError(f"{self.source}: {where or '(top level)'}: {what}")

    def _key(self, key: str | int) -> str:
        if isinstance(key, int):
            return f"{self.path}[{key}]"
        return f"{self.path}.{key}" if self.path else key

    def has(self, key: str) -> bool:
        return isinstance(self.data, dict) and key in self.data

    def sub(self, key: str | int) -> "_Reader":
        if isinstance(key, int):
            return _Reader(self.source, self.data[key], self._key(key))
        if not isinstance(self.data, dict) or key not in self.data:
            raise self.fail("missing", key)
        return _Reader(self.source, self.data[key], self._key(key))

    def get(self, key: str, kind: type | tuple, default: Any = ...) -> Any:
        if not isinstance(self.data, dict):
            raise self.fail("expected a table")
        if key not in self.data:
            if default is ...:
                raise self.fail("missing", key)
            return default
        value = self.data[key]
        kinds = kind if isinstance(kind, tuple) else (kind,)
        if float in kinds and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, kinds) or isinstance(value, bool) and bool not in kinds:
            names = " or ".join(k.__name__ for k in kinds)
            raise self.fail(f"expected {names}, got {value!r}", key)
        return value

    def numbers(self, key: str, n: int | None = None, positive: bool = False, default: Any = ...,
                unit: str = "") -> tuple[float, ...]:
        value = self.get(key, list, default)
        if value is default and default is not ...:
            return default
        ok = all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
        if ok and positive:
            ok = all(v > 0 for v in value)
        if not ok or (n is not None and len(value) != n):
            count = f"{n} " if n is not None else ""
            sign = "positive " if positive else ""
            raise self.fail(f"expected {count}{sign}numbers{f' ({unit})' if unit else ''}, got {value!r}", key)
        return tuple(float(v) for v in value)

    def items(self, key: str, default: Any = ...) -> list["_Reader"]:
        value = self.get(key, list, default)
        if value is default and default is not ...:
            return []
        return [_Reader(self.source, v, self._key(key) + f"[{i}]") for i, v in enumerate(value)]

    def unknown_keys(self, allowed: set[str]) -> None:
        if isinstance(self.data, dict):
            extra = sorted(set(self.data) - allowed)
            if extra:
                raise self.fail(f"unknown key {extra[0]!r} (allowed: {', '.join(sorted(allowed))})", extra[0])


def _color(r: _Reader, key: str, default: tuple[int, int, int]) -> tuple[int, int, int]:
    if not r.has(key):
        return default
    v = r.data[key]
    if isinstance(v, str) and len(v) == 7 and v.startswith("#"):
        try:
            return (int(v[1:3], 16), int(v[3:5], 16), int(v[5:7], 16))
        except ValueError:
            pass
    elif isinstance(v, list) and len(v) == 3 and all(isinstance(c, int) and 0 <= c <= 255 for c in v):
        return tuple(v)  # type: ignore[return-value]
    raise r.fail(f"expected a colour '#rrggbb' or [r, g, b], got {v!r}", key)


def _look(r: _Reader) -> Look:
    r.unknown_keys({"pattern", "color", "seed", "text", "side_color"})
    pattern = r.get("pattern", str, "solid")
    if pattern not in PATTERNS:
        raise r.fail(f"unknown pattern {pattern!r} (one of {', '.join(PATTERNS)})", "pattern")
    side = _color(r, "side_color", (0, 0, 0)) if r.has("side_color") else None
    return Look(pattern, _color(r, "color", (200, 200, 200)), r.get("seed", int, 0), r.get("text", str, ""), side)


def _shape(r: _Reader) -> Shape:
    r.unknown_keys({"box", "polygon", "height"})
    if r.has("box"):
        l, w, h = r.numbers("box", 3, positive=True, unit="metres")
        return Shape(rectangle(l, w), h, True)
    if r.has("polygon"):
        pts = r.get("polygon", list)
        try:
            poly = np.array(pts, float)
        except (TypeError, ValueError):
            raise r.fail("expected a list of [x, y] points", "polygon") from None
        if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3 or not np.all(np.isfinite(poly)):
            raise r.fail("expected at least 3 [x, y] points", "polygon")
        (h,) = (r.get("height", float),)
        if h <= 0:
            raise r.fail("expected a positive height (metres)", "height")
        return Shape(poly, h, False)
    raise r.fail("expected 'box = [l, w, h]' or 'polygon = [[x, y], ...]' with 'height'")


def _pose(r: _Reader, key: str) -> tuple[float, float, float]:
    x, y, yaw = r.numbers(key, 3, unit="x, y metres, yaw degrees")
    return x, y, math.radians(yaw)


def _placement(r: _Reader, names: set[str], movable: set[str]) -> Placement | Sample:
    if not isinstance(r.data, dict):
        raise r.fail("expected a table such as {object = \"a\", on = \"b\"}")
    if r.has("sample"):
        r.unknown_keys({"sample", "region", "yaw", "gap"})
        listed = r.get("sample", list)
        for n in listed:
            if n not in names:
                raise r.fail(f"unknown body {n!r}", "sample")
        region = r.numbers("region", 4, unit="x0, y0, x1, y1 metres")
        if region[2] <= region[0] or region[3] <= region[1]:
            raise r.fail("region must be [x0, y0, x1, y1] with x1 > x0 and y1 > y0", "region")
        yaw = r.numbers("yaw", 2, default=(0.0, 0.0), unit="degrees")
        return Sample(tuple(listed), region, (math.radians(yaw[0]), math.radians(yaw[1])), r.get("gap", float, 0.02))
    r.unknown_keys({"object", "on", "near", "offset", "at"})
    obj = r.get("object", str)
    if obj not in names:
        raise r.fail(f"unknown body {obj!r}", "object")
    offset = (0.0, 0.0, 0.0)
    if r.has("offset"):
        dx, dy, dyaw = r.numbers("offset", 3, unit="dx, dy metres, dyaw degrees")
        offset = (dx, dy, math.radians(dyaw))
    modes = [k for k in ("on", "near", "at") if r.has(k)]
    if len(modes) != 1:
        raise r.fail("a placement needs exactly one of 'on', 'near' or 'at'")
    mode = modes[0]
    if mode == "at":
        return Placement(obj, at=_pose(r, "at"))
    ref = r.get(mode, str)
    if ref not in names:
        raise r.fail(f"unknown body {ref!r}", mode)
    if ref == obj:
        raise r.fail("a body cannot be placed relative to itself", mode)
    return Placement(obj, **{mode: ref}, offset=offset)


def parse_task(text: str, source: str) -> TaskSpec:
    """Parse and validate the TOML ``text`` of a task; ``source`` names it in errors."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise TaskFileError(f"{source}: not valid TOML: {e}") from None
    r = _Reader(source, data)
    r.unknown_keys({"name", "description", "capabilities", "landmarks", "objects",
                    "demonstration", "reproduction", "success", "scoring", "interchangeable", "variants"})
    name = r.get("name", str)
    caps = r.get("capabilities", list, [])
    for c in caps:
        if c not in CAPABILITIES:
            raise r.fail(f"unknown capability {c!r} (one of {', '.join(CAPABILITIES)})", "capabilities")

    landmarks = []
    for lr in r.items("landmarks", []):
        lr.unknown_keys({"name", "shape", "look", "pose", "solid", "dynamic"})
        landmarks.append(LandmarkSpec(lr.get("name", str), _shape(lr.sub("shape")), _look(lr.sub("look")),
                                      _pose(lr, "pose"), lr.get("solid", bool, True), lr.get("dynamic", bool, False)))
    objects = []
    for orr in r.items("objects"):
        orr.unknown_keys({"name", "shape", "look", "mass", "symmetry_deg"})
        mass = orr.get("mass", float, 0.1)
        if mass <= 0:
            raise orr.fail("expected a positive mass (kg)", "mass")
        sym = orr.get("symmetry_deg", float, 360.0)
        if sym <= 0 or sym > 360:
            raise orr.fail("expected a yaw period in (0, 360] degrees", "symmetry_deg")
        objects.append(ObjectSpec(orr.get("name", str), _shape(orr.sub("shape")), _look(orr.sub("look")),
                                  mass, math.radians(sym)))
    if not objects:
        raise r.fail("a task needs at least one object", "objects")
    all_names = [b.name for b in landmarks] + [o.name for o in objects]
    dupes = sorted({n for n in all_names if all_names.count(n) > 1})
    if dupes:
        raise r.fail(f"duplicate body name {dupes[0]!r}")
    names, movable = set(all_names), {o.name for o in objects}

    demo = r.sub("demonstration")
    demo.unknown_keys({"start", "operations"})
    demo_start = tuple(_placement(p, names, movable) for p in demo.items("start", []))
    ops = []
    for p in demo.items("operations"):
        op = _placement(p, names, movable)
        if isinstance(op, Sample) or op.object not in movable:
            raise p.fail("an operation moves one object with 'on', 'near' or 'at'")
        ops.append(op)
    if not ops:
        raise demo.fail("a demonstration needs at least one operation", "operations")
    repro = r.sub("reproduction") if r.has("reproduction") else _Reader(source, {}, "reproduction")
    repro.unknown_keys({"start", "turns", "tutor", "hidden", "classify"})
    repro_start = tuple(_placement(p, names, movable) for p in repro.items("start", []))
    interaction = _interaction(repro, names, movable)
    success = _success(r.items("success"), names, movable)
    if not success:
        raise r.fail("a task needs at least one success relation", "success")
    variants = []
    for vr in r.items("variants", []):
        vr.unknown_keys({"name", "description", "turns", "tutor", "hidden", "classify", "success", "start"})
        variants.append(TaskVariant(vr.get("name", str), vr.get("description", str, ""),
                                    _interaction(vr, names, movable),
                                    tuple(_success(vr.items("success", []), names, movable)),
                                    tuple(_placement(p, names, movable) for p in vr.items("start", []))))
    sc = r.sub("scoring") if r.has("scoring") else _Reader(source, {}, "scoring")
    sc.unknown_keys({"xy_tol", "yaw_tol_deg", "z_tol"})
    scoring = Scoring(sc.get("xy_tol", float, 0.015), math.radians(sc.get("yaw_tol_deg", float, 8.0)),
                      sc.get("z_tol", float, 0.006))
    groups = []
    for k, g in enumerate(r.get("interchangeable", list, [])):
        if not isinstance(g, list) or len(g) < 2 or not all(isinstance(n, str) for n in g):
            raise r.fail("expected a list of at least two body names", f"interchangeable[{k}]")
        for n in g:
            if n not in names:
                raise r.fail(f"unknown body {n!r}", f"interchangeable[{k}]")
            if any(n in other for other in groups):
                raise r.fail(f"{n!r} is in two groups", f"interchangeable[{k}]")
        groups.append(tuple(g))
    return TaskSpec(name, r.get("description", str), tuple(caps), tuple(landmarks), tuple(objects),
                    demo_start, tuple(ops), repro_start, tuple(success), scoring, source, tuple(groups),
                    interaction, tuple(variants))


def _interaction(r: _Reader, names: set[str], movable: set[str]) -> Interaction:
    turns = r.get("turns", str, "none")
    if turns not in TURNS:
        raise r.fail(f"unknown turns {turns!r} (one of {', '.join(TURNS)})", "turns")
    moves = []
    for tr in r.items("tutor", []):
        if not isinstance(tr.data, dict):
            raise tr.fail("expected a table such as {after = 0, object = \"a\", on = \"b\"}")
        after = tr.data.get("after", 0)
        if not isinstance(after, int) or isinstance(after, bool) or after < 0:
            raise tr.fail(f"expected a turn count >= 0, got {after!r}", "after")
        body = _Reader(tr.source, {k: v for k, v in tr.data.items() if k != "after"}, tr.path)
        placement = _placement(body, names, movable)
        if (placement.names if isinstance(placement, Sample) else (placement.object,)) and not all(
                n in movable for n in (placement.names if isinstance(placement, Sample) else (placement.object,))):
            raise tr.fail("a tutor move puts objects (with 'on', 'near', 'at', or 'sample' in a region)")
        moves.append(TutorMove(after, placement))
    hidden = r.get("hidden", list, [])
    for n in hidden:
        if n not in movable:
            raise r.fail(f"unknown object {n!r}", "hidden")
    return Interaction(turns, tuple(moves), tuple(hidden), r.get("classify", bool, False))


def _success(items: list["_Reader"], names: set[str], movable: set[str]) -> list[SuccessRelation]:
    success = []
    for sr in items:
        sr.unknown_keys({"relation", "object", "support", "ref", "offset"})
        rel = sr.get("relation", str)
        if rel not in RELATIONS:
            raise sr.fail(f"unknown relation {rel!r} (one of {', '.join(RELATIONS)})", "relation")
        obj = sr.get("object", str)
        if obj not in movable:
            raise sr.fail(f"unknown object {obj!r}", "object")
        ref = sr.get("support" if rel == "on" else "ref", str)
        if ref not in names:
            raise sr.fail(f"unknown body {ref!r}", "support" if rel == "on" else "ref")
        off = (0.0, 0.0, 0.0)
        if sr.has("offset"):
            dx, dy, dyaw = sr.numbers("offset", 3)
            off = (dx, dy, math.radians(dyaw))
        success.append(SuccessRelation(rel, obj, ref, off))
    return success


def load_task_file(path: str | Path) -> TaskSpec:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise TaskFileError(f"{path}: cannot read task file: {e.strerror}") from None
    return parse_task(text, str(path))


def catalogue() -> dict[str, str]:
    """Built-in task names and their one-line descriptions, from the packaged task files."""
    out = {}
    for entry in sorted(resources.files("sim.tasks").iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            spec = parse_task(entry.read_text(encoding="utf-8"), entry.name)
            out[spec.name] = spec.description
    return out


def load_task(name_or_path: str) -> TaskSpec:
    """Load a built-in task by name, or a task file by path."""
    if name_or_path.endswith(".toml") or "/" in name_or_path:
        return load_task_file(name_or_path)
    entry = resources.files("sim.tasks").joinpath(f"{name_or_path}.toml")
    if not entry.is_file():
        known = ", ".join(catalogue())
        raise TaskFileError(f"unknown task {name_or_path!r} (built-in tasks: {known})")
    return parse_task(entry.read_text(encoding="utf-8"), entry.name)

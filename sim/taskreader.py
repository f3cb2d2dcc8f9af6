"""Reading a parsed TOML task file: a reader that names the file and key path in every
complaint, and readers of the values task files are made of (colours, looks, shapes,
poses and placements).

Every number is finite and in its range: lengths and poses fit the table
(:data:`~sim.taskspec.TABLE_SIZE`), seeds are whole numbers from 0 to 2**32 - 1, gaps are
not negative, a range is written low to high. A footprint polygon is simple (no edge
crosses another: a bow tie has no inside), of at most :data:`MAX_POLYGON_VERTICES` corners.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from sim.meshes import rectangle
from sim.taskspec import TABLE_SIZE, Placement, Sample, Shape
from sim.textures import PATTERNS, Look
from vsl.camera.calibration import is_finite_number
from vsl.errors import TaskFileError

#: The most corners a footprint polygon may have (a circle of 64 is smooth at a table's scale);
#: more is refused at once rather than triangulated for minutes.
MAX_POLYGON_VERTICES = 256
MAX_TEXT = 64  # characters of a label's text
HALF = (TABLE_SIZE[0] / 2, TABLE_SIZE[1] / 2)
REACH = math.hypot(*TABLE_SIZE)  # the farthest two points of the table are apart


class TaskReader:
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

    def sub(self, key: str | int) -> "TaskReader":
        if isinstance(key, int):
            return TaskReader(self.source, self.data[key], self._key(key))
        if not isinstance(self.data, dict) or key not in self.data:
            raise self.fail("missing", key)
        return TaskReader(self.source, self.data[key], self._key(key))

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
            try:
                value = float(value)
            except OverflowError:
                raise self.fail(f"the number {str(value)[:12]}... is too large", key) from None
        if isinstance(value, float) and not math.isfinite(value):
            raise self.fail(f"expected a finite number, got {value!r}", key)
        if not isinstance(value, kinds) or isinstance(value, bool) and bool not in kinds:
            names = " or ".join(k.__name__ for k in kinds)
            raise self.fail(f"expected {names}, got {value!r}", key)
        return value

    def numbers(self, key: str, n: int | None = None, positive: bool = False, default: Any = ...,
                unit: str = "") -> tuple[float, ...]:
        value = self.get(key, list, default)
        if value is default and default is not ...:
            return default
        ok = all(is_finite_number(v) for v in value)
        if ok and positive:
            ok = all(v > 0 for v in value)
        if not ok or (n is not None and len(value) != n):
            count = f"{n} " if n is not None else ""
            sign = "positive " if positive else ""
            raise self.fail(f"expected {count}{sign}numbers{f' ({unit})' if unit else ''}, got {value!r}", key)
        return tuple(float(v) for v in value)

    def within(self, key: str, value: float, low: float, high: float, what: str) -> float:
        """``value`` of ``key`` if ``low <= value <= high``."""
        if not low <= value <= high:
            raise self.fail(f"{what} must be from {low:g} to {high:g}, got {value:g}", key)
        return value

    def whole(self, key: str, default: int, low: int = 0, high: int = 2 ** 32 - 1) -> int:
        """A whole number from ``low`` to ``high`` (a seed, a count)."""
        value = self.get(key, int, default)
        if not low <= value <= high:
            raise self.fail(f"expected a whole number from {low} to {high}, got {value}", key)
        return value

    def span(self, key: str, default: tuple[float, float], low: float, high: float, unit: str) -> tuple[float, float]:
        """A range ``[low, high]`` of numbers written low to high, within ``low``..``high``."""
        a, b = self.numbers(key, 2, default=default, unit=unit)
        if a > b:
            raise self.fail(f"a range is written low to high, got [{a:g}, {b:g}]", key)
        self.within(key, a, low, high, "the range")
        self.within(key, b, low, high, "the range")
        return a, b

    def items(self, key: str, default: Any = ...) -> list["TaskReader"]:
        value = self.get(key, list, default)
        if value is default and default is not ...:
            return []
        return [TaskReader(self.source, v, self._key(key) + f"[{i}]") for i, v in enumerate(value)]

    def unknown_keys(self, allowed: set[str]) -> None:
        if isinstance(self.data, dict):
            extra = sorted(set(self.data) - allowed)
            if extra:
                raise self.fail(f"unknown key {extra[0]!r} (allowed: {', '.join(sorted(allowed))})", extra[0])


def _color(r: TaskReader, key: str, default: tuple[int, int, int]) -> tuple[int, int, int]:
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


def read_look(r: TaskReader) -> Look:
    r.unknown_keys({"pattern", "color", "seed", "text", "side_color"})
    pattern = r.get("pattern", str, "solid")
    if pattern not in PATTERNS:
        raise r.fail(f"unknown pattern {pattern!r} (one of {', '.join(PATTERNS)})", "pattern")
    side = _color(r, "side_color", (0, 0, 0)) if r.has("side_color") else None
    text = r.get("text", str, "")
    if len(text) > MAX_TEXT:
        raise r.fail(f"a label's text is at most {MAX_TEXT} characters, got {len(text)}", "text")
    return Look(pattern, _color(r, "color", (200, 200, 200)), r.whole("seed", 0), text, side)


def _crossing(poly: np.ndarray) -> tuple[int, int] | None:
    """Two edges of the closed polygon that meet other than at their shared corner, or None
    (every pair at once: 256 corners are 32,640 pairs)."""
    n = len(poly)
    a, b = poly, np.roll(poly, -1, axis=0)
    i, j = np.triu_indices(n, 1)
    keep = ~((j == i + 1) | ((i == 0) & (j == n - 1)))  # neighbours share a corner
    i, j = i[keep], j[keep]

    def side(p, q, r):
        return np.sign((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0]))

    d1, d2 = side(a[i], b[i], a[j]), side(a[i], b[i], b[j])
    d3, d4 = side(a[j], b[j], a[i]), side(a[j], b[j], b[i])
    proper = (d1 * d2 < 0) & (d3 * d4 < 0)

    def on(p, q, r, d):  # r on segment pq, given it is collinear
        return (d == 0) & (np.minimum(p[..., 0], q[..., 0]) <= r[..., 0]) & (r[..., 0] <= np.maximum(p[..., 0], q[..., 0])) \
            & (np.minimum(p[..., 1], q[..., 1]) <= r[..., 1]) & (r[..., 1] <= np.maximum(p[..., 1], q[..., 1]))

    touch = on(a[i], b[i], a[j], d1) | on(a[i], b[i], b[j], d2) | on(a[j], b[j], a[i], d3) | on(a[j], b[j], b[i], d4)
    bad = np.flatnonzero(proper | touch)
    return None if not len(bad) else (int(i[bad[0]]), int(j[bad[0]]))


def _polygon(r: TaskReader) -> np.ndarray:
    pts = r.get("polygon", list)
    if len(pts) > MAX_POLYGON_VERTICES:
        raise r.fail(f"a footprint polygon has at most {MAX_POLYGON_VERTICES} corners, got {len(pts)}", "polygon")
    try:
        poly = np.array(pts, float)
    except (TypeError, ValueError, OverflowError):
        raise r.fail("expected a list of [x, y] points", "polygon") from None
    if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3 or not np.all(np.isfinite(poly)):
        raise r.fail("expected at least 3 [x, y] points", "polygon")
    span = poly.max(0) - poly.min(0)
    if span[0] > TABLE_SIZE[0] or span[1] > TABLE_SIZE[1]:
        raise r.fail(f"a footprint of {span[0]:g} x {span[1]:g} m is larger than the table "
                     f"({TABLE_SIZE[0]:g} x {TABLE_SIZE[1]:g} m)", "polygon")
    if np.any(np.all(poly == np.roll(poly, -1, axis=0), axis=1)):
        raise r.fail("a corner is given twice in a row", "polygon")
    crossing = _crossing(poly)
    if crossing is not None:
        k, m = crossing
        raise r.fail(f"edges {k} and {m} cross or touch: a footprint is a simple polygon (no bow tie)", "polygon")
    x, y = poly[:, 0], poly[:, 1]
    if abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))) < 1e-10:
        raise r.fail("the polygon has no area", "polygon")
    return poly


def read_shape(r: TaskReader) -> Shape:
    r.unknown_keys({"box", "polygon", "height"})
    if r.has("box"):
        l, w, h = r.numbers("box", 3, positive=True, unit="metres")
        if l > TABLE_SIZE[0] or w > TABLE_SIZE[1] or h > 1.0:
            raise r.fail(f"a box of {l:g} x {w:g} x {h:g} m does not fit the table ({TABLE_SIZE[0]:g} x "
                         f"{TABLE_SIZE[1]:g} m, at most 1 m high)", "box")
        return Shape(rectangle(l, w), h, True)
    if r.has("polygon"):
        poly = _polygon(r)
        h = r.get("height", float)
        if not 0 < h <= 1.0:
            raise r.fail(f"expected a height above 0 and at most 1 m, got {h:g}", "height")
        return Shape(poly, h, False)
    raise r.fail("expected 'box = [l, w, h]' or 'polygon = [[x, y], ...]' with 'height'")


def read_pose(r: TaskReader, key: str) -> tuple[float, float, float]:
    """A pose on the table: x, y (m) within its edges, yaw (degrees)."""
    x, y, yaw = r.numbers(key, 3, unit="x, y metres, yaw degrees")
    if abs(x) > HALF[0] or abs(y) > HALF[1]:
        raise r.fail(f"({x:g}, {y:g}) is off the table (x within {HALF[0]:g}, y within {HALF[1]:g} of its "
                     "centre)", key)
    r.within(key, yaw, -3600, 3600, "a yaw (degrees)")
    return x, y, math.radians(yaw)


def read_offset(r: TaskReader, key: str = "offset") -> tuple[float, float, float]:
    """An offset in a reference's frame: dx, dy (m) within the table's reach, dyaw (degrees)."""
    dx, dy, dyaw = r.numbers(key, 3, unit="dx, dy metres, dyaw degrees")
    if math.hypot(dx, dy) > REACH or abs(dyaw) > 3600:
        raise r.fail(f"an offset of ({dx:g}, {dy:g}) m, {dyaw:g} degrees is beyond the table", key)
    return dx, dy, math.radians(dyaw)


def read_placement(r: TaskReader, names: set[str], movable: set[str]) -> Placement | Sample:
    if not isinstance(r.data, dict):
        raise r.fail("expected a table such as {object = \"a\", on = \"b\"}")
    if r.has("sample"):
        r.unknown_keys({"sample", "region", "yaw", "gap"})
        listed = r.get("sample", list)
        for n in listed:
            if not isinstance(n, str):
                raise r.fail(f"expected body names, got {n!r}", "sample")
            if n not in names:
                raise r.fail(f"unknown body {n!r}", "sample")
        if len(set(listed)) != len(listed):
            raise r.fail("a body is sampled twice", "sample")
        region = r.numbers("region", 4, unit="x0, y0, x1, y1 metres")
        if region[2] <= region[0] or region[3] <= region[1]:
            raise r.fail("region must be [x0, y0, x1, y1] with x1 > x0 and y1 > y0", "region")
        if max(abs(region[0]), abs(region[2])) > HALF[0] or max(abs(region[1]), abs(region[3])) > HALF[1]:
            raise r.fail(f"the region reaches off the table (x within {HALF[0]:g}, y within {HALF[1]:g} of its "
                         "centre)", "region")
        yaw = r.span("yaw", (0.0, 0.0), -360.0, 360.0, "degrees")
        gap = r.within("gap", r.get("gap", float, 0.02), 0.0, REACH, "a gap (metres)")
        return Sample(tuple(listed), region, (math.radians(yaw[0]), math.radians(yaw[1])), gap)
    r.unknown_keys({"object", "on", "near", "offset", "at"})
    obj = r.get("object", str)
    if obj not in names:
        raise r.fail(f"unknown body {obj!r}", "object")
    offset = (0.0, 0.0, 0.0)
    if r.has("offset"):
        offset = read_offset(r)
    modes = [k for k in ("on", "near", "at") if r.has(k)]
    if len(modes) != 1:
        raise r.fail("a placement needs exactly one of 'on', 'near' or 'at'")
    mode = modes[0]
    if mode == "at":
        if r.has("offset"):
            raise r.fail("an offset goes with 'on' or 'near'; 'at' is a pose on the table", "offset")
        return Placement(obj, at=read_pose(r, "at"))
    ref = r.get(mode, str)
    if ref not in names:
        raise r.fail(f"unknown body {ref!r}", mode)
    if ref == obj:
        raise r.fail("a body cannot be placed relative to itself", mode)
    return Placement(obj, **{mode: ref}, offset=offset)

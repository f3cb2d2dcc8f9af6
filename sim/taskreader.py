"""Reading a parsed TOML task file: a reader that names the file and key path in every
complaint, and readers of the values task files are made of (colours, looks, shapes,
poses and placements).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from sim.meshes import rectangle
from sim.taskspec import Placement, Sample, Shape
from sim.textures import PATTERNS, Look
from vsl.camera.calibration import is_finite_number
from vsl.errors import TaskFileError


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
    return Look(pattern, _color(r, "color", (200, 200, 200)), r.get("seed", int, 0), r.get("text", str, ""), side)


def read_shape(r: TaskReader) -> Shape:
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


def read_pose(r: TaskReader, key: str) -> tuple[float, float, float]:
    x, y, yaw = r.numbers(key, 3, unit="x, y metres, yaw degrees")
    return x, y, math.radians(yaw)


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
        if r.has("offset"):
            raise r.fail("an offset goes with 'on' or 'near'; 'at' is a pose on the table", "offset")
        return Placement(obj, at=read_pose(r, "at"))
    ref = r.get(mode, str)
    if ref not in names:
        raise r.fail(f"unknown body {ref!r}", mode)
    if ref == obj:
        raise r.fail("a body cannot be placed relative to itself", mode)
    return Placement(obj, **{mode: ref}, offset=offset)

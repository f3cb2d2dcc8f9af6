"""What was learned, on disk: a folder that :meth:`LearnedTask.save` writes and
:meth:`LearnedTask.load` reads back, equal in every number (format ``vsl-learned/2``).

The folder holds

- ``learned.json``: the format, the calibration, every view's canvas and camera pose, and
  per operation its footprints, rotation and thickness, its two observations (anchor,
  heights, frame sizes) and its changed regions, each array named by a key of ...
- ``arrays.npz``: every array (height maps, masks, features φ), read without pickle;
- ``viewNN.png``: the rectified demonstration views, which a person can look at too.

The whole folder is written next to its place and renamed into it, so a crash never
leaves half of one; an existing learned folder there is replaced, any other non-empty
folder is left alone and reported.
"""

from __future__ import annotations

import io
import json
import math
import os
import zipfile
import zlib
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from vsl.camera.calibration import Calibration
from vsl.camera.fiducials import FiducialLayout
from vsl.camera.pose import CameraPose
from vsl.camera.rectification import Canvas
from vsl.errors import VslError
from vsl.io import atomic_write_bytes, atomic_write_json, folder_in_place, read_rgb, write_png
from vsl.learning.task import LearnedOperation, LearnedTask, Observation
from vsl.paths import MAX_INFLATED, read_bytes, read_json, require
from vsl.perception.change import Change, Region
from vsl.perception.footprints import Footprint
from vsl.perception.view import Features, TopView

FORMAT = "vsl-learned/2"
MANIFEST = "learned.json"
ARRAYS = "arrays.npz"
_FEATURE_FIELDS = ("xy", "descriptors", "size", "height", "angle")
#: What a saved learned task must hold (``views`` and ``operations`` not empty).
REQUIRED = ("format", "biggest_object", "seconds", "views", "operations")


def read_arrays(path: Path) -> dict[str, np.ndarray]:
    """Every array of an ``arrays.npz``, read without pickle: a file cut short, not a zip, with
    an object array (a pickle's payload, never run) or inflating beyond :data:`vsl.paths.MAX_INFLATED`
    is one line."""
    data = read_bytes(path, "learned arrays")
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as z:
            inflated = sum(i.file_size for i in z.infolist())
            if inflated > MAX_INFLATED:
                raise VslError(f"{path}: its arrays would take {inflated >> 20} MB, more than {MAX_INFLATED >> 20} MB")
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            return {k: npz[k] for k in npz.files}
    except VslError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, KeyError) as e:
        raise VslError(f"{path}: cannot be read ({type(e).__name__}: {str(e)[:120]}); save the learned task "
                       "again") from None


class _Writer:
    """Collects arrays under unique keys while the manifest is built."""

    def __init__(self) -> None:
        self.arrays: dict[str, np.ndarray] = {}

    def put(self, key: str, array: np.ndarray | None) -> str | None:
        if array is None:
            return None
        self.arrays[key] = np.asarray(array)
        return key

    def features(self, key: str, f: Features) -> str:
        for name in _FEATURE_FIELDS:
            self.put(f"{key}.{name}", getattr(f, name))
        return key

    def region(self, key: str, r: Region) -> dict:
        return {"mask": self.put(f"{key}.mask", r.mask), "area": r.area, "centroid": r.centroid.tolist(),
                "height_change": r.height_change}


def _footprint(f: Footprint) -> dict:
    return {"centre": f.centre.tolist(), "yaw": f.yaw, "size": list(f.size), "top": f.top,
            "polygon": f.polygon.tolist()}


def _check_replaceable(folder: Path) -> None:
    """Only a folder that holds a saved learned task may be replaced by one (not a demonstration
    folder, whose summary ``vsl learn`` also calls learned.json)."""
    if not (folder / MANIFEST).is_file():
        return
    if (folder / "demo.json").exists():
        raise VslError(f"{folder}: a demonstration folder; save what was learned in a folder of its own")
    try:
        found = read_json(folder / MANIFEST, "learned manifest").get("format")
    except (VslError, AttributeError):
        found = None
    if found != FORMAT:
        raise VslError(f"{folder}: its {MANIFEST} is not a saved learned task ({FORMAT}); not overwriting it")


def save_learned(learned: LearnedTask, folder: str | os.PathLike) -> Path:
    """Write ``learned`` to ``folder`` (see the module docstring)."""
    folder = Path(folder)
    _check_replaceable(folder)
    w = _Writer()
    view_index = {id(v): k for k, v in enumerate(learned.views)}
    views = []
    with folder_in_place(folder, MANIFEST) as tmp:
        for k, v in enumerate(learned.views):
            write_png(tmp / f"view{k:02d}.png", v.rgb)
            views.append({"rgb": f"view{k:02d}.png", "height": w.put(f"view{k}.height", v.height),
                          "canvas": v.canvas.to_dict(),
                          "camera": None if v.camera is None else {"rotation": v.camera.rotation.tolist(),
                                                                   "translation": v.camera.translation.tolist()}})
        ops = []
        for op in learned.operations:
            key = f"op{op.index}"

            def observation(o: Observation, name: str) -> dict:
                if id(o.view) not in view_index:
                    raise VslError(f"{op.name}: its {name} observation is of a view the task does not hold")
                return {"kind": o.kind, "view": view_index[id(o.view)], "anchor": o.anchor.tolist(),
                        "height": o.height, "frame": o.frame, "min_frame": o.min_frame,
                        "core": w.features(f"{key}.{name}.core", o.core),
                        "exclude": w.put(f"{key}.{name}.exclude", o.exclude)}

            regions = [w.region(f"{key}.change.region{j}", r) for j, r in enumerate(op.change.regions)]
            ops.append({"index": op.index, "pick": _footprint(op.pick), "place": _footprint(op.place),
                        "rotation": op.rotation, "thickness": op.thickness, "thickness_sd": op.thickness_sd,
                        "thickness_from": op.thickness_from, "seconds": op.seconds,
                        "pre": observation(op.pre_observation, "pre"), "post": observation(op.post_observation, "post"),
                        "change": {"mask": w.put(f"{key}.change.mask", op.change.mask),
                                   "difference": w.put(f"{key}.change.difference", op.change.difference),
                                   "regions": regions},
                        "pick_region": w.region(f"{key}.pick_region", op.pick_region),
                        "place_region": w.region(f"{key}.place_region", op.place_region),
                        "object_matches": [w.put(f"{key}.matches.pre", op.object_matches[0]),
                                           w.put(f"{key}.matches.post", op.object_matches[1])]})
        buf = io.BytesIO()
        np.savez_compressed(buf, **w.arrays)  # type: ignore[arg-type]
        atomic_write_bytes(tmp / ARRAYS, buf.getvalue())
        manifest = {"format": FORMAT, "biggest_object": learned.biggest_object, "seconds": learned.seconds,
                    "calibration": learned.calibration.to_dict() if learned.calibration is not None else None,
                    "fiducials": learned.fiducials.to_dict() if learned.fiducials is not None else None,
                    "warnings": list(learned.warnings),
                    "lens": None if learned.lens is None else {"intrinsics": learned.lens.intrinsics.to_dict(),
                                                               "distortion": list(learned.lens.coefficients)},
                    "views": views, "operations": ops, "summary": learned.to_dict()}
        atomic_write_json(tmp / MANIFEST, manifest)
    return folder


class _Reader:
    """Reads the manifest's values and arrays, naming the file and key in every complaint."""

    def __init__(self, folder: Path, arrays: Any):
        self.folder, self.arrays = folder, arrays

    def fail(self, where: str, what: str) -> VslError:
        return VslError(f"{self.folder / MANIFEST}: {where}: {what}")

    def mapping(self, d: Any, where: str) -> dict:
        if not isinstance(d, dict):
            raise self.fail(where, f"expected a mapping, got {json.dumps(d)[:40]}")
        return d

    def items(self, d: dict, key: str, where: str) -> list:
        value = d.get(key)
        if not isinstance(value, list):
            raise self.fail(f"{where}.{key}", f"expected a list, got {json.dumps(value)[:40]}")
        return value

    def array(self, key: Any, where: str) -> np.ndarray:
        if not isinstance(key, str) or key not in self.arrays:
            raise self.fail(where, f"no array {key!r} in {ARRAYS}")
        return self.arrays[key]

    def optional_array(self, key: Any, where: str) -> np.ndarray | None:
        if key is None:
            return None
        if not isinstance(key, str) or key not in self.arrays:
            raise self.fail(where, f"no array {key!r} in {ARRAYS}")
        return self.arrays[key]

    def number(self, d: dict, key: str, where: str) -> float:
        value = d.get(key) if isinstance(d, dict) else None
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.fail(f"{where}.{key}", f"expected a finite number, got {value!r}")
        return float(value)

    def vector(self, d: dict, key: str, where: str, shape: tuple[int, ...]) -> np.ndarray:
        try:
            a = np.array(d[key], dtype=float)
        except (KeyError, TypeError, ValueError):
            raise self.fail(f"{where}.{key}", "missing or not a list of numbers") from None
        if a.shape != shape or not np.isfinite(a).all():
            raise self.fail(f"{where}.{key}", f"expected finite numbers of shape {shape}, got {a.shape}")
        return a

    def footprint(self, d: Any, where: str) -> Footprint:
        d = self.mapping(d, where)
        size = self.vector(d, "size", where, (2,))
        return Footprint(self.vector(d, "centre", where, (2,)), self.number(d, "yaw", where), (size[0], size[1]),
                         self.number(d, "top", where), self.vector(d, "polygon", where, (4, 2)))

    def features(self, key: Any, where: str) -> Features:
        return Features(*(self.array(f"{key}.{name}", f"{where}.core") for name in _FEATURE_FIELDS))

    def region(self, d: dict, where: str) -> Region:
        d = self.mapping(d, where)
        return Region(self.array(d.get("mask"), f"{where}.mask").astype(bool), self.number(d, "area", where),
                      self.vector(d, "centroid", where, (2,)), self.number(d, "height_change", where))


def _views(r: _Reader, m: dict, manifest_path: Path) -> list[TopView]:
    views = []
    for k, v in enumerate(r.items(m, "views", "learned")):
        where = f"views[{k}]"
        if not isinstance(v, dict) or not isinstance(v.get("rgb"), str) or Path(v["rgb"]).name != v["rgb"]:
            raise r.fail(where, "expected a view with an image file name inside the folder")
        cam = v.get("camera")
        camera = None if cam is None else CameraPose(r.vector(cam, "rotation", f"{where}.camera", (3, 3)),
                                                     r.vector(cam, "translation", f"{where}.camera", (3,)))
        views.append(TopView(read_rgb(r.folder / v["rgb"]), r.optional_array(v.get("height"), f"{where}.height"),
                             Canvas.from_dict(v.get("canvas"), f"{manifest_path}: {where}.canvas"), camera))
    return views


def _operation(r: _Reader, d: Any, where: str, views: list[TopView]) -> LearnedOperation:
    d = r.mapping(d, where)
    index = int(r.number(d, "index", where))

    def observation(name: str) -> Observation:
        here = f"{where}.{name}"
        o = r.mapping(d.get(name), here)
        view = int(r.number(o, "view", here))
        if not 0 <= view < len(views):
            raise r.fail(f"{here}.view", f"no view {view}")
        if o.get("kind") not in ("pre", "post"):
            raise r.fail(f"{here}.kind", f"expected 'pre' or 'post', got {o.get('kind')!r}")
        exclude = r.optional_array(o.get("exclude"), f"{here}.exclude")
        return Observation(index, o["kind"], views[view], r.vector(o, "anchor", here, (2,)),
                           r.number(o, "height", here), r.number(o, "frame", here), r.number(o, "min_frame", here),
                           r.features(o.get("core"), here), None if exclude is None else exclude.astype(bool))

    ch = r.mapping(d.get("change"), f"{where}.change")
    change = Change(r.array(ch.get("mask"), f"{where}.change.mask"),
                    r.array(ch.get("difference"), f"{where}.change.difference"),
                    tuple(r.region(x, f"{where}.change.regions[{j}]")
                          for j, x in enumerate(r.items(ch, "regions", f"{where}.change"))))
    matches = r.items(d, "object_matches", where)
    if len(matches) != 2:
        raise r.fail(f"{where}.object_matches", f"expected the pre and post matches, got {len(matches)}")
    pick = r.footprint(d.get("pick"), f"{where}.pick")
    return LearnedOperation(index, pick, r.footprint(d.get("place"), f"{where}.place"), r.number(d, "rotation", where),
                            r.number(d, "thickness", where), replace(observation("pre"), face=pick.polygon),
                            observation("post"), change, r.region(d.get("pick_region"), f"{where}.pick_region"),
                            r.region(d.get("place_region"), f"{where}.place_region"),
                            (r.array(matches[0], f"{where}.object_matches"),
                             r.array(matches[1], f"{where}.object_matches")), r.number(d, "seconds", where),
                            None if d.get("thickness_sd") is None else r.number(d, "thickness_sd", where),
                            _evidence(d.get("thickness_from", "depth"), f"{where}.thickness_from", r))


def _evidence(value: Any, where: str, r: _Reader) -> str:
    """What a saved operation says its thickness came from: one of the words learning writes."""
    from vsl.perception.heights import EVIDENCE

    if not isinstance(value, str) or value not in EVIDENCE:
        raise r.fail(where, f"expected one of {', '.join(sorted(EVIDENCE))}, got {value!r}")
    return str(value)


def load_learned(folder: str | os.PathLike) -> LearnedTask:
    """Read a folder that :func:`save_learned` wrote; every problem names the file and key."""
    folder = Path(folder)
    manifest_path = folder / MANIFEST
    if not manifest_path.exists():
        raise VslError(f"{folder}: not a learned task (no {MANIFEST})")
    m = read_json(manifest_path, "learned manifest")
    if not isinstance(m, dict) or m.get("format") != FORMAT:
        found = m.get("format") if isinstance(m, dict) else None
        raise VslError(f"{manifest_path}: format {found!r} is not {FORMAT!r}")
    require(m, REQUIRED, str(manifest_path), non_empty=("views", "operations"))
    r = _Reader(folder, read_arrays(folder / ARRAYS))
    views = _views(r, m, manifest_path)
    ops = [_operation(r, d, f"operations[{k}]", views) for k, d in enumerate(r.items(m, "operations", "learned"))]
    warnings = r.items(m, "warnings", "learned") if m.get("warnings") is not None else []
    if not all(isinstance(w, str) for w in warnings):
        raise r.fail("warnings", "expected a list of sentences")
    calibration, fiducials = m.get("calibration"), m.get("fiducials")
    return LearnedTask(tuple(ops), r.number(m, "biggest_object", "learned"), tuple(views),
                       r.number(m, "seconds", "learned"),
                       None if calibration is None else Calibration.from_dict(calibration, f"{manifest_path}: calibration"),
                       None if fiducials is None else FiducialLayout.from_dict(fiducials, f"{manifest_path}: fiducials"),
                       tuple(warnings), _lens(m.get("lens"), f"{manifest_path}: lens"))


def _lens(value, where: str):
    """The lens saved with what was learned (the camera's, for new images of it), or None."""
    if value is None:
        return None
    from vsl.camera.calibration import intrinsics_from_dict
    from vsl.camera.lens import lens_from_intrinsics

    if not isinstance(value, dict) or "intrinsics" not in value or "distortion" not in value:
        raise VslError(f"{where}: expected a mapping with intrinsics and distortion")
    return lens_from_intrinsics(intrinsics_from_dict(value["intrinsics"], f"{where}.intrinsics"),
                                value["distortion"], f"{where}.distortion")


__all__ = ["FORMAT", "load_learned", "save_learned"]

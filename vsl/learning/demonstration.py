"""A demonstration on disk: a folder of PNG images and one ``demo.json``.

Layout::

    demo/
      demo.json
      op01_pre.png   op01_pre_depth.png   op01_post.png   op01_post_depth.png
      ...

``demo.json``::

    {"format": "vsl-demonstration/1",
     "calibration": {"image_points": [[u, v], ...], "table_points": [[x, y], ...],
                     "intrinsics": {"fx": ..., "fy": ..., "cx": ..., "cy": ..., "width": W, "height": H,
                                    "distortion": [k1, k2, p1, p2, k3]}},
     "depth_unit": "mm",
     "operations": [{"pre": "op01_pre.png", "post": "op01_post.png",
                     "pre_depth": "op01_pre_depth.png", "post_depth": "op01_post_depth.png"}, ...],
     "source": {...}}

Instead of clicked ``image_points`` and ``table_points``, ``calibration`` may name the layout
of a printed marker sheet, ``{"markers": "markers.json", "intrinsics": {...}}`` (a file in the
folder, as ``vsl markers`` writes it, or its contents inline; :mod:`vsl.camera.markers`):
every image is then calibrated from the markers it shows, and the table frame is the
sheet's. ``demo.calibration`` is then the first image's calibration, and
:meth:`Demonstration.calibration_of` gives each image's.

Images are RGB PNGs; depth (optional) is a 16-bit PNG in millimetres, 0 = unknown.
Table points are metres on the table plane. ``intrinsics``, depth and ``source`` are
optional, so a folder of photographs from a real camera with hand-clicked point pairs
loads the same way. ``distortion`` (optional, needs ``intrinsics``) are the lens's
coefficients in OpenCV's model, ``[k1, k2, p1, p2]`` or ``[k1, k2, p1, p2, k3]`` (or a
mapping with those keys): every image is then undistorted as it is read, keeping the
camera matrix (:mod:`vsl.camera.lens`), and ``image_points``, which are pixels of the images as
stored, are undistorted likewise. A loaded demonstration is of undistorted images; saved
again, it is written as one, without ``distortion``. The whole folder is written into a temporary sibling folder and
renamed into place, so a crash never leaves half a demonstration.

A filmed demonstration's ``demo.json`` names a recording (``"video": "tutor.mp4"`` or
``"frames/"``) instead of ``operations``; :mod:`vsl.learning.filmed` cuts it into operations and
writes them into the folder, which then loads as above.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from vsl.camera.calibration import Calibration
from vsl.camera.lens import Lens, read_calibration_entry
from vsl.camera.markers import MarkerCalibrator
from vsl.errors import CalibrationError, DemonstrationError, VslError
from vsl.io import atomic_write_json, depth_to_mm_png, folder_in_place, image_size, read_depth_mm, read_rgb, write_png
from vsl.paths import os_error, read_json
from vsl.records import Intrinsics, Snapshot

FORMAT = "vsl-demonstration/1"
MANIFEST = "demo.json"
READ_AS = "demonstration manifest"  # its size bound (vsl.paths.LIMITS)


@dataclass(frozen=True, eq=False)
class StoredSnapshot:
    """A camera frame of a demonstration folder, read from its files each time it is asked for
    and not kept, so that a long demonstration never sits in memory whole; with a ``lens``,
    undistorted as it is read, before anything else sees it."""

    rgb_path: Path
    depth_path: Path | None
    intrinsics: Intrinsics | None
    size: tuple[int, int]  # width, height, as checked when the folder was loaded
    lens: Lens | None = None

    @property
    def rgb(self) -> np.ndarray:
        rgb = read_rgb(self.rgb_path)
        if (rgb.shape[1], rgb.shape[0]) != self.size:
            raise DemonstrationError(f"{self.rgb_path}: {rgb.shape[1]}x{rgb.shape[0]}, its header said "
                                     f"{self.size[0]}x{self.size[1]}")
        return rgb if self.lens is None else self.lens.undistort_rgb(rgb, str(self.rgb_path))

    @property
    def depth(self) -> np.ndarray | None:
        if self.depth_path is None:
            return None
        depth = read_depth_mm(self.depth_path)
        if (depth.shape[1], depth.shape[0]) != self.size:
            raise DemonstrationError(f"{self.depth_path}: depth is {depth.shape[1]}x{depth.shape[0]}, "
                                     f"image is {self.size[0]}x{self.size[1]}")
        if self.lens is not None:
            depth = self.lens.undistort_depth(depth, str(self.depth_path))
        depth[depth == 0] = np.nan
        return depth


@dataclass(frozen=True)
class Operation:
    """The pre-action and post-action images of one demonstrated operation."""

    pre: Snapshot | StoredSnapshot
    post: Snapshot | StoredSnapshot
    pre_file: str = ""
    post_file: str = ""


@dataclass(frozen=True)
class Demonstration:
    calibration: Calibration  # of its first image (of every image, without a calibrator)
    operations: tuple[Operation, ...]
    source: dict = field(default_factory=dict)
    root: Path | None = None
    lens: Lens | None = None  # the lens its images were undistorted for (as read, they are undistorted)
    calibrator: Callable[[Any], Calibration] | None = None  # each image's calibration, where each has its own

    def __len__(self) -> int:
        return len(self.operations)

    def calibration_of(self, snapshot: Snapshot | StoredSnapshot) -> Calibration:
        """The calibration of one of its images: from the markers it shows, with a marker layout."""
        return self.calibration if self.calibrator is None else self.calibrator(snapshot)

    @property
    def markers(self):
        """The printed marker layout every image is calibrated from, or None."""
        return self.calibrator.layout if isinstance(self.calibrator, MarkerCalibrator) else None


def _op_names(i: int) -> dict[str, str]:
    stem = f"op{i + 1:02d}"
    return {"pre": f"{stem}_pre.png", "post": f"{stem}_post.png",
            "pre_depth": f"{stem}_pre_depth.png", "post_depth": f"{stem}_post_depth.png"}


def _write_files(tmp: Path, demo: Demonstration) -> set[str]:
    """The demonstration's images and manifest in ``tmp``; returns the images' names."""
    ops: list[dict] = []
    names_written: set[str] = set()
    for i, op in enumerate(demo.operations):
        names = _op_names(i)
        entry = {"pre": names["pre"], "post": names["post"]}
        write_png(tmp / names["pre"], op.pre.rgb)
        write_png(tmp / names["post"], op.post.rgb)
        for key, snap in (("pre_depth", op.pre), ("post_depth", op.post)):
            if snap.depth is not None:
                write_png(tmp / names[key], depth_to_mm_png(snap.depth))
                entry[key] = names[key]
        ops.append(entry)
        names_written.update(v for k, v in entry.items())
    calibration = demo.calibrator.to_dict() if isinstance(demo.calibrator, MarkerCalibrator) \
        else demo.calibration.to_dict()
    manifest = {"format": FORMAT, "calibration": calibration, "depth_unit": "mm",
                "operations": ops, "source": demo.source}
    atomic_write_json(tmp / MANIFEST, manifest)
    return names_written


def listed_images(folder: Path) -> set[str]:
    """The image names an existing manifest lists (none if it cannot be read)."""
    try:
        manifest = read_json(folder / MANIFEST, READ_AS)
        return {v for op in manifest["operations"] for k, v in op.items()
                if k in ("pre", "post", "pre_depth", "post_depth") and isinstance(v, str) and Path(v).name == v}
    except (VslError, KeyError, TypeError, AttributeError):
        return set()


def save_demonstration(folder: str | os.PathLike, demo: Demonstration) -> Path:
    """Write ``demo`` to ``folder``; an existing demonstration there is replaced.

    A new folder is written whole and renamed into place. In an existing demonstration
    folder only the demonstration's own files are replaced (images first, the manifest
    last): what else is there (what was learned, overlays, a user's notes) is kept. A
    non-empty ``folder`` that is not a demonstration is left alone and reported.
    """
    folder = Path(folder)
    if not (folder / MANIFEST).is_file():
        with folder_in_place(folder, MANIFEST, DemonstrationError) as tmp:
            _write_files(tmp, demo)
        return folder
    stale = listed_images(folder)
    try:
        tmp = Path(tempfile.mkdtemp(prefix=".vsl-demo.", dir=folder))
    except OSError as e:
        raise os_error(folder, e, "write in") from None
    try:
        written = _write_files(tmp, demo)  # every file whole before any is put in place
        for name in sorted(written):
            os.replace(tmp / name, folder / name)
        for name in stale - written:
            (folder / name).unlink(missing_ok=True)
        os.replace(tmp / MANIFEST, folder / MANIFEST)
    except OSError as e:
        raise os_error(folder, e, "write in") from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return folder


def _image_name(entry: dict, key: str, where: str, folder: Path, required: bool) -> Path | None:
    if key not in entry:
        if required:
            raise DemonstrationError(f"{folder / MANIFEST}: {where}: missing {key!r}")
        return None
    name = entry[key]
    if not isinstance(name, str) or not name or os.path.isabs(name) or ".." in Path(name).parts:
        raise DemonstrationError(f"{folder / MANIFEST}: {where}.{key}: expected a file name inside the folder, got {name!r}")
    path = folder / name
    if path.is_symlink() and not path.resolve().is_relative_to(folder.resolve()):
        raise DemonstrationError(f"{path}: a link to {path.resolve()}, outside the demonstration folder")
    return path


def read_manifest(folder: Path) -> dict:
    """``folder``'s ``demo.json`` as a mapping, read as every manifest is (bounded in size and
    depth, a byte-order mark taken); not yet validated."""
    manifest = folder / MANIFEST
    if not manifest.exists():
        raise DemonstrationError(f"{manifest}: missing (not a demonstration folder)")
    try:
        data = read_json(manifest, READ_AS)
    except DemonstrationError:
        raise
    except VslError as e:
        raise DemonstrationError(str(e)) from None
    if not isinstance(data, dict):
        raise DemonstrationError(f"{manifest}: expected a JSON object at the top level")
    return data


def load_demonstration(folder: str | os.PathLike) -> Demonstration:
    """Read and validate a demonstration folder; every problem names the file or key."""
    folder = Path(folder)
    manifest = folder / MANIFEST
    if not folder.is_dir():
        raise DemonstrationError(f"{folder}: no such demonstration folder")
    data = read_manifest(folder)
    fmt = data.get("format")
    if fmt != FORMAT:
        raise DemonstrationError(f"{manifest}: format is {fmt!r}, this version reads {FORMAT!r}")
    if "calibration" not in data:
        raise DemonstrationError(f"{manifest}: missing 'calibration'")
    try:
        calibrator, lens = read_calibration_entry(data["calibration"], f"{manifest}: calibration", folder)
    except CalibrationError as e:
        raise DemonstrationError(str(e)) from None
    calibration = getattr(calibrator, "calibration", None)  # clicked points: one for all images
    intrinsics = calibration.intrinsics if calibration is not None else calibrator.intrinsics
    unit = data.get("depth_unit", "mm")
    if unit != "mm":
        raise DemonstrationError(f"{manifest}: depth_unit: only 'mm' is supported, got {unit!r}")
    entries = data.get("operations")
    if entries is None and "video" in data:
        raise DemonstrationError(f"{manifest}: names a recording ({data['video']!r}) but no operations yet; "
                                 f"vsl learn {folder} cuts it into operations")
    if not isinstance(entries, list) or not entries:
        raise DemonstrationError(f"{manifest}: operations: expected a non-empty list")
    ops: list[Operation] = []
    first: tuple[int, int] | None = None  # the first operation's image size
    for i, entry in enumerate(entries):
        where = f"operations[{i}]"
        if not isinstance(entry, dict):
            raise DemonstrationError(f"{manifest}: {where}: expected an object with 'pre' and 'post'")
        snaps: list[StoredSnapshot] = []
        for key in ("pre", "post"):
            rgb_path = _image_name(entry, key, where, folder, True)
            assert rgb_path is not None  # (required)
            depth_path = _image_name(entry, f"{key}_depth", where, folder, False)
            size = image_size(rgb_path)
            if depth_path is not None:
                if intrinsics is None:
                    raise DemonstrationError(f"{manifest}: {where}.{key}_depth: depth needs the camera's intrinsics "
                                             "(calibration.intrinsics) to become heights; give them or leave depth out")
                depth_size = image_size(depth_path, "depth")
                if depth_size != size:
                    raise DemonstrationError(f"{depth_path}: depth is {depth_size[0]}x{depth_size[1]}, "
                                             f"image is {size[0]}x{size[1]}")
            snaps.append(StoredSnapshot(rgb_path, depth_path, intrinsics, size, lens))
        if snaps[0].size != snaps[1].size:
            raise DemonstrationError(f"{manifest}: {where}: pre and post images differ in size")
        size = snaps[0].size
        first = first or size
        if size != first:
            raise DemonstrationError(f"{folder / entry['pre']}: {size[0]}x{size[1]}, but the first operation's images "
                                     f"are {first[0]}x{first[1]}; one camera takes them all")
        k = intrinsics
        if k is not None and size != (k.width, k.height):
            raise DemonstrationError(f"{folder / entry['pre']}: {size[0]}x{size[1]}, but the calibration's camera "
                                     f"takes {k.width}x{k.height} images")
        ops.append(Operation(snaps[0], snaps[1], entry["pre"], entry["post"]))
    source = data.get("source", {})
    if calibration is None:  # a marker layout: every image calibrated from its markers, the first one now
        calibration = calibrator(ops[0].pre)
        return Demonstration(calibration, tuple(ops), source if isinstance(source, dict) else {}, folder, lens,
                             calibrator)
    return Demonstration(calibration, tuple(ops), source if isinstance(source, dict) else {}, folder, lens)

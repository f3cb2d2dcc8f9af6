"""A demonstration filmed rather than photographed: ``demo.json`` names a recording.

``demo.json`` may give ``"video"`` instead of ``operations``: a video file OpenCV reads
(``"tutor.mp4"``) or a folder of numbered frames (``"frames/"``) inside the demonstration
folder, with ``"fps"`` where the recording does not say its rate (a folder's is 10 unless
given). The calibration is the same as for stills (clicked points or markers, intrinsics and
distortion) and applies to every frame.

:func:`cut_demonstration` reads the recording as a stream and cuts it into operations
(:class:`vsl.camera.cutting.Cutter`), writes the frames it chose (``op01_pre.png``,
``op01_post.png``, ..., their depth beside them where the frames have it) and lists them in
``operations`` with their times (``pre_time``, ``post_time`` in seconds, ``pre_frame``,
``post_frame``) and, under ``"cut"``, what it saw and the recording it cut (its size and
frames). The folder is then an ordinary demonstration folder that every verb reads;
:func:`prepare_demonstration` cuts it again only when the recording is not the one it cut.
The images are written first and the manifest last, each atomically: a crash leaves the
folder as it was.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from vsl.camera.cutting import CutParams, Cutter
from vsl.camera.recording import Frame, Recording, open_recording, read_frames
from vsl.errors import DemonstrationError
from vsl.io import atomic_write_json, depth_to_mm_png, write_png
from vsl.learning.demonstration import MANIFEST, Demonstration, listed_images, load_demonstration, read_manifest

Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class CutReport:
    """What cutting a filmed demonstration found: its operations' times and what else it saw."""

    recording: Path
    frames: int  # read
    seconds: float  # the recording's length
    operations: tuple[dict, ...]  # the manifest's entries, with their times
    spells: tuple[dict, ...] = ()
    warnings: tuple[str, ...] = field(default_factory=tuple)
    cpu_seconds: float = 0.0


def recording_of(folder: str | os.PathLike, data: dict | None = None) -> Recording | None:
    """The recording ``demo.json`` names (None for a demonstration of stills)."""
    folder = Path(folder)
    data = read_manifest(folder) if data is None else data
    name = data.get("video")
    if name is None:
        return None
    where = folder / MANIFEST
    if not isinstance(name, str) or not name or os.path.isabs(name) or ".." in Path(name).parts:
        raise DemonstrationError(f"{where}: video: expected a file or folder name inside the folder, got {name!r}")
    path = folder / name
    if path.is_symlink() and not path.resolve().is_relative_to(folder.resolve()):
        raise DemonstrationError(f"{path}: a link to {path.resolve()}, outside the demonstration folder")
    fps = data.get("fps")
    if fps is not None and (isinstance(fps, bool) or not isinstance(fps, (int, float))):
        raise DemonstrationError(f"{where}: fps: expected a number of frames a second, got {fps!r}")
    return open_recording(path, fps)


def needs_cut(folder: str | os.PathLike) -> bool:
    """Whether the folder names a recording whose operations are not (or no longer) written."""
    folder = Path(folder)
    try:
        data = read_manifest(folder)
    except DemonstrationError:  # loading the folder says what is wrong with it
        return False
    recording = recording_of(folder, data)
    if recording is None:
        return False
    if not data.get("operations"):
        return True
    done = data.get("cut")
    if not isinstance(done, dict):  # operations a person listed beside the recording: theirs
        return False
    return done.get("recording") != recording.signature()


def _write_frame(tmp: Path, name: str, frame: Frame, entry: dict, key: str) -> None:
    write_png(tmp / name, frame.rgb)
    entry[key] = name
    entry[f"{key}_time"] = round(frame.time, 3)
    entry[f"{key}_frame"] = frame.index
    if frame.depth is not None:
        depth_name = name.replace(".png", "_depth.png")
        write_png(tmp / depth_name, depth_to_mm_png(frame.depth))
        entry[f"{key}_depth"] = depth_name


def cut_demonstration(folder: str | os.PathLike, params: CutParams | None = None,
                      progress: Progress | None = None) -> CutReport:
    """Cut the recording ``folder``'s ``demo.json`` names into operations and write them into the
    folder (see the module docstring). A recording in which no operation is found is refused."""
    folder = Path(folder)
    data = read_manifest(folder)
    recording = recording_of(folder, data)
    if recording is None:
        raise DemonstrationError(f"{folder / MANIFEST}: names no recording (\"video\")")
    t0 = time.process_time()
    cutter = Cutter(params or CutParams(), str(recording.path))
    stale = listed_images(folder)
    tmp = Path(tempfile.mkdtemp(prefix=".vsl-cut.", dir=folder))
    try:
        entries = []
        for k, found in enumerate(cutter.run(read_frames(recording), progress, recording.frames)):
            entry: dict = {}
            _write_frame(tmp, f"op{k + 1:02d}_pre.png", found.pre, entry, "pre")
            _write_frame(tmp, f"op{k + 1:02d}_post.png", found.post, entry, "post")
            entries.append(entry)
        last = cutter.last_frame
        if last is None:
            raise DemonstrationError(f"{recording.path}: no frame could be read")
        if not entries:
            raise DemonstrationError(f"{recording.path}: no operation found: the table was the same at every still "
                                     f"moment of the {last.time:.1f} s recording")
        data = {**data, "operations": entries,
                "cut": {"recording": recording.signature(), "frames": last.index + 1,
                        "spells": [s.to_dict() for s in cutter.spells], "warnings": cutter.warnings}}
        written = {v for e in entries for k, v in e.items() if isinstance(v, str)}
        for name in sorted(written):
            os.replace(tmp / name, folder / name)
        for name in stale - written:
            (folder / name).unlink(missing_ok=True)
        atomic_write_json(folder / MANIFEST, data)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return CutReport(recording.path, last.index + 1, last.time, tuple(entries),
                     tuple(s.to_dict() for s in cutter.spells), tuple(cutter.warnings), time.process_time() - t0)


def prepare_demonstration(folder: str | os.PathLike, params: CutParams | None = None,
                          progress: Progress | None = None) -> tuple[Demonstration, CutReport | None]:
    """The demonstration in ``folder``, its recording cut first where it has not been (the cut's
    report, or None)."""
    report = cut_demonstration(folder, params, progress) if needs_cut(folder) else None
    return load_demonstration(folder), report


__all__ = ["CutReport", "cut_demonstration", "needs_cut", "prepare_demonstration", "recording_of"]

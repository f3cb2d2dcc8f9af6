"""Recordings: a film of the tutor at work, read as a stream of frames.

A recording is a video file that OpenCV reads or a folder of numbered images (``000001.png``
..., in the order of their numbers, each with its depth beside it where the camera gives depth:
``000001_depth.png``, 16-bit millimetres). :func:`open_recording` checks it and reads what it
says of itself; :func:`read_frames` gives its frames one at a time, never all at once, so a long
film never sits in memory. :mod:`vsl.camera.cutting` cuts them into operations.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import cv2
import numpy as np

from vsl.errors import DemonstrationError
from vsl.io import read_depth_mm, read_rgb

VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".webm", ".m4v", ".mpg", ".mpeg", ".wmv")
FRAME_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")
DEPTH_SUFFIX = "_depth.png"  # a frame's depth beside it: 000012.png and 000012_depth.png
DEFAULT_FPS = 10.0  # a folder of frames that does not say its rate


class RecordingError(DemonstrationError):
    """A recording cannot be read or cut into operations."""


@dataclass(frozen=True, eq=False)
class Frame:
    """One frame of a recording: its number, its time in seconds from the start, RGB (H, W, 3)
    uint8 and, where the recording has it, depth in metres (NaN unknown)."""

    index: int
    time: float
    rgb: np.ndarray
    depth: np.ndarray | None = None


# ------------------------------------------------------------------------ reading

def _frame_number(name: str) -> int | None:
    digits = re.findall(r"\d+", Path(name).stem)
    return int(digits[-1]) if digits else None


def frame_files(folder: Path) -> list[Path]:
    """A folder's numbered images in the order of their numbers (depth images beside them left out)."""
    found = []
    for entry in os.scandir(folder):
        name = entry.name
        if name.startswith(".") or name.endswith(DEPTH_SUFFIX) or not name.lower().endswith(FRAME_SUFFIXES):
            continue
        number = _frame_number(name)
        if number is not None and entry.is_file():
            found.append((number, name))
    found.sort()
    for (a, na), (b, nb) in zip(found, found[1:]):
        if a == b:
            raise RecordingError(f"{folder}: {na} and {nb} have one frame number ({a})")
    return [folder / name for _, name in found]


@dataclass(frozen=True)
class Recording:
    """Where a recording is and what is known of it before reading it: a video file or a folder
    of numbered frames, its frame rate and its number of frames (as the file says; a video's
    count may be a guess)."""

    path: Path
    fps: float
    frames: int

    @property
    def is_folder(self) -> bool:
        return self.path.is_dir()

    def signature(self) -> dict:
        """What tells this recording from another one put in its place: its size on disk and frames."""
        if self.is_folder:
            files = frame_files(self.path)
            size = sum(f.stat().st_size for f in files)
        else:
            size = self.path.stat().st_size
        return {"bytes": size, "frames": self.frames}


def open_recording(path: str | os.PathLike, fps: float | None = None) -> Recording:
    """Check that ``path`` is a recording and read what it says of itself; ``fps`` overrides
    its rate (a folder's rate is ``fps``, else :data:`DEFAULT_FPS`)."""
    path = Path(path)
    if fps is not None and not (isinstance(fps, (int, float)) and math.isfinite(fps) and fps > 0):
        raise RecordingError(f"{path}: fps must be a positive number of frames a second, got {fps!r}")
    if path.is_dir():
        files = frame_files(path)
        if not files:
            raise RecordingError(f"{path}: no numbered images ({', '.join(FRAME_SUFFIXES)}) in the folder")
        return Recording(path, float(fps or DEFAULT_FPS), len(files))
    if not path.exists():
        raise RecordingError(f"{path}: recording is missing")
    if not path.is_file():
        raise RecordingError(f"{path}: not a regular file (a pipe or device?)")
    capture = cv2.VideoCapture(str(path))
    try:
        if not capture.isOpened():
            raise RecordingError(f"{path}: not a video OpenCV can read")
        rate = capture.get(cv2.CAP_PROP_FPS)
        count = int(capture.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
    finally:
        capture.release()
    if fps is None:
        if not (math.isfinite(rate) and rate > 0):
            raise RecordingError(f"{path}: the video does not say its frame rate; give \"fps\" in demo.json")
        fps = rate
    return Recording(path, float(fps), max(count, 0))


def read_frames(recording: Recording, depth: bool = True) -> Iterator[Frame]:
    """The recording's frames, one at a time, in order (a folder's with their depth images)."""
    if recording.is_folder:
        for k, path in enumerate(frame_files(recording.path)):
            rgb = read_rgb(path)
            d = None
            depth_path = path.with_name(path.stem + DEPTH_SUFFIX)
            if depth and depth_path.is_file():
                d = read_depth_mm(depth_path)
                if d.shape != rgb.shape[:2]:
                    raise RecordingError(f"{depth_path}: depth is {d.shape[1]}x{d.shape[0]}, "
                                         f"image is {rgb.shape[1]}x{rgb.shape[0]}")
                d[d == 0] = np.nan
            yield Frame(k, k / recording.fps, rgb, d)
        return
    capture = cv2.VideoCapture(str(recording.path))
    try:
        k = 0
        while True:
            ok, bgr = capture.read()
            if not ok:
                break
            yield Frame(k, k / recording.fps, cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
            k += 1
    finally:
        capture.release()
    if k == 0:
        raise RecordingError(f"{recording.path}: no frame could be decoded")


__all__ = ["DEFAULT_FPS", "DEPTH_SUFFIX", "Frame", "Recording", "RecordingError", "frame_files", "open_recording",
           "read_frames"]

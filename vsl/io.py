"""Atomic writes and image reading.

A write goes to a temporary file in the destination folder, which is then renamed
over the target, so a crash never leaves half a file; a write that fails (a full disk, a
file-size limit, a read-only file system) removes its temporary file and is one
:class:`~vsl.errors.VslError` naming the file. Images are read as bytes (bounded,
:mod:`vsl.paths`) and decoded in memory, and encoded in memory and written as bytes: OpenCV
is never handed a file name (a name whose bytes are not UTF-8 crashed it).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

import cv2
import numpy as np

from vsl.errors import VslError
from vsl.paths import DiskError, name_max, os_error, read_bytes, regular_file


def _umask() -> int:
    """The process's umask (read by setting it, then putting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _prefix(path: Path, extra: int) -> str:
    """A hidden temporary name's prefix for ``path``: its name, cut so that the temporary name
    (``extra`` bytes more) still fits the file system."""
    room = name_max(path.parent) - extra - 2
    name = os.fsencode(path.name)[:max(room, 1)]
    return "." + os.fsdecode(name) + "."


def make_folder(folder: Path) -> list[Path]:
    """``folder`` and its parents, or one line saying why not; returns the folders it made,
    outermost first."""
    made = []
    probe = Path(folder)
    while not probe.exists() and probe != probe.parent:
        made.append(probe)
        probe = probe.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise VslError(f"{folder}: a file is in the way of this folder") from None
    except OSError as e:
        raise os_error(e.filename or folder, e, "make the folder") from None
    return made[::-1]


def _unmake(made: list[Path]) -> None:
    """Remove the folders :func:`make_folder` made, innermost first, where they are still empty."""
    for folder in reversed(made):
        try:
            folder.rmdir()
        except OSError:
            return


def _stage(path: Path, data: bytes) -> str:
    """``data`` in a complete temporary file beside ``path`` (with an ordinary write's permissions);
    on failure nothing is left, not even the folders made for it."""
    made = make_folder(path.parent)
    try:
        fd, tmp = tempfile.mkstemp(prefix=_prefix(path, 14), suffix=".tmp", dir=path.parent)
    except OSError as e:
        _unmake(made)
        raise os_error(path, e, "write") from None
    try:
        os.fchmod(fd, 0o666 & ~_umask())  # what an ordinary write would give, not mkstemp's 0600
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
    except BaseException as e:
        Path(tmp).unlink(missing_ok=True)
        _unmake(made)
        if isinstance(e, OSError):
            raise os_error(path, e, "write") from None
        raise
    return tmp


def _replace(tmp: str | Path, path: Path) -> None:
    """Rename the finished ``tmp`` over ``path``; on failure ``tmp`` is removed."""
    try:
        os.replace(tmp, path)
    except BaseException as e:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(e, IsADirectoryError):
            raise VslError(f"{path}: is a folder, not a file that can be replaced") from None
        if isinstance(e, OSError):
            raise os_error(path, e, "write") from None
        raise


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file renamed over it."""
    path = Path(path)
    _replace(_stage(path, data), path)


def atomic_write_texts(texts: dict[Path, str]) -> None:
    """Write several text files so that they change together: every one is written to a
    temporary file first, and only when all are complete are they renamed into place."""
    staged: list[tuple[str, Path]] = []
    try:
        for path, text in texts.items():
            staged.append((_stage(Path(path), text.encode("utf-8")), Path(path)))
        for tmp, path in staged:
            _replace(tmp, path)
    except BaseException:
        for tmp, _ in staged:
            Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: str | os.PathLike, obj: Any) -> None:
    atomic_write_text(path, json.dumps(obj, indent=2) + "\n")


@contextmanager
def folder_in_place(folder: str | os.PathLike, manifest: str, error: type[VslError] = VslError) -> Iterator[Path]:
    """Write a whole folder at once: yields a new sibling folder to fill, which then takes
    ``folder``'s place (:func:`replace_folder`); on any failure it is removed and ``folder`` is
    as it was. A ``folder`` that exists, is not empty and holds no ``manifest`` is not ours to
    replace: ``error`` says so before anything is written."""
    folder = Path(folder)
    if folder.exists():
        if not folder.is_dir():
            raise error(f"{folder}: exists and is not a folder")
        if any(folder.iterdir()) and not (folder / manifest).is_file():
            raise error(f"{folder}: exists, is not empty and holds no {manifest}; not overwriting it")
    made = make_folder(folder.parent)
    try:
        tmp = Path(tempfile.mkdtemp(prefix=_prefix(folder, 8), dir=folder.parent))
        os.chmod(tmp, 0o777 & ~_umask())  # what an ordinary mkdir would give, not mkdtemp's 0700
    except OSError as e:
        _unmake(made)
        raise os_error(folder, e, "write") from None
    try:
        yield tmp
        replace_folder(tmp, folder)
    except BaseException as e:
        shutil.rmtree(tmp, ignore_errors=True)
        _unmake(made)
        if isinstance(e, DiskError):  # named by the folder, not by its temporary sibling
            raise DiskError(f"{folder}: cannot write it: {e.why}", e.why) from None
        raise


def replace_folder(new: str | os.PathLike, folder: str | os.PathLike) -> None:
    """Put the finished folder ``new`` (a sibling of ``folder``) in ``folder``'s place by renames;
    what was at ``folder`` before is removed only once the new folder is in place."""
    new, folder = Path(new), Path(folder)
    try:
        if folder.exists():
            old = Path(tempfile.mkdtemp(prefix=_prefix(folder, 12) + "old.", dir=folder.parent))
            os.replace(folder, old / "d")
            try:
                os.replace(new, folder)
            except BaseException:
                os.replace(old / "d", folder)  # what was there is put back
                raise
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(new, folder)
    except OSError as e:
        raise os_error(folder, e, "write") from None


def encode_png(image: np.ndarray) -> bytes:
    """PNG bytes of an RGB (H, W, 3) uint8, a grey (H, W) uint8 or a (H, W) uint16 image."""
    if image.ndim == 3:
        image = cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
    ok, buf = cv2.imencode(".png", image)
    if not ok:
        raise VslError("could not encode an image as PNG")
    return buf.tobytes()


def write_png(path: str | os.PathLike, image: np.ndarray) -> None:
    """Write an RGB or grey or 16-bit image as PNG, atomically."""
    atomic_write_bytes(path, encode_png(image))


MAX_IMAGE_PIXELS = 100_000_000  # an image larger than this is not a camera frame


def _png_size(head: bytes) -> tuple[int, int] | None:
    """Width and height from a PNG file's first 24 bytes, before anything is decoded (None if not a PNG)."""
    if len(head) < 24 or head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        return None
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def _kind(kind: str) -> str:
    return "image" if kind == "image" else "depth"


def _check_size(path: Path, size: tuple[int, int] | None) -> tuple[int, int] | None:
    if size is not None and size[0] * size[1] > MAX_IMAGE_PIXELS:
        raise VslError(f"{path}: a PNG of {size[0]}x{size[1]} pixels is beyond what this reads "
                       f"({MAX_IMAGE_PIXELS // 1_000_000} megapixels)")
    return size


def _head(path: Path, kind: str) -> bytes:
    """The first bytes of an image file that :func:`vsl.paths.regular_file` takes."""
    regular_file(path, _kind(kind))
    try:
        with open(path, "rb") as f:
            return f.read(24)
    except OSError as e:
        raise os_error(path, e) from None


def image_size(path: str | os.PathLike, kind: str = "image") -> tuple[int, int]:
    """Width and height of the image at ``path``: from a PNG's header without decoding it, else by
    decoding it; what cannot be read is a :class:`VslError`."""
    path = Path(path)
    size = _check_size(path, _png_size(_head(path, kind)))
    if size is not None:
        return size
    # a colour photo as read_rgb reads it: turned as its EXIF orientation says (a phone's JPEG)
    img = _imread(path, cv2.IMREAD_COLOR if kind == "image" else cv2.IMREAD_UNCHANGED, kind)[1]
    return img.shape[1], img.shape[0]


def _imread(path: str | os.PathLike, flags: int, kind: str) -> tuple[Path, np.ndarray]:
    """The image at ``path``; ``kind`` ("image", "depth") names it in the errors. The file is read
    here and decoded in memory (OpenCV never sees its name)."""
    path = Path(path)
    data = read_bytes(path, _kind(kind))
    _check_size(path, _png_size(data[:24]))
    img = cv2.imdecode(np.frombuffer(data, np.uint8), flags) if data else None
    if img is None:
        image = "image" if kind == "image" else f"{kind} image"
        raise VslError(f"{path}: not a readable {image} (corrupt or unsupported format)")
    return path, img


def read_rgb(path: str | os.PathLike) -> np.ndarray:
    """Read a colour image as RGB uint8; a missing or unreadable file is a :class:`VslError`."""
    _, img = _imread(path, cv2.IMREAD_COLOR, "image")
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def read_depth_mm(path: str | os.PathLike) -> np.ndarray:
    """Read a 16-bit depth PNG in millimetres and return depth in metres (float32, 0 = unknown)."""
    path, img = _imread(path, cv2.IMREAD_UNCHANGED, "depth")
    if img.dtype != np.uint16 or img.ndim != 2:
        raise VslError(f"{path}: depth must be a single-channel 16-bit PNG in millimetres")
    return img.astype(np.float32) / 1000.0


def depth_to_mm_png(depth_m: np.ndarray) -> np.ndarray:
    """Depth in metres to uint16 millimetres (0 where unknown or out of range)."""
    mm = np.round(np.nan_to_num(depth_m, nan=0.0) * 1000.0)
    mm[(mm < 0) | (mm > 65535)] = 0
    return mm.astype(np.uint16)

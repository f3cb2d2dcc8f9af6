"""The one gate every path the project reads goes through, and what tells outputs from inputs.

Reading: :func:`read_bytes` takes a regular file only (not a folder, a device, a pipe or a
socket: answered before anything is read, so ``/dev/zero`` is refused by what it is, and a
pipe never blocks), and at most the bound :data:`LIMITS` states for its kind (a file larger
than that is refused by its size). :func:`read_text` is UTF-8, with or without a byte-order
mark (what Windows editors write); :func:`read_json` and :func:`check_nesting` bound how
deeply a file may nest (so that a thousand-fold nesting is one line, not a ``RecursionError``
in a parser). Every failure is one :class:`~vsl.errors.VslError` that names the file.

Names: :func:`check_name` answers a name longer than the file system takes, or with a NUL, in
one line. Names whose bytes are not UTF-8 are taken (Python keeps them as surrogate escapes);
native code is never handed such a name as text (images are read as bytes and decoded in
memory, :mod:`vsl.io`).

What a command's outputs must not write over is :mod:`vsl.overlap`'s.
"""

from __future__ import annotations

import errno
import json
import os
import re
import stat
from pathlib import Path
from typing import Any, Iterable

from vsl.errors import VslError

MB = 1 << 20
#: The most a file of each kind may hold, in bytes (a larger one is refused by its size).
LIMITS: dict[str, int] = {"task": 1 * MB, "demonstration manifest": 16 * MB, "learned manifest": 64 * MB,
                          "learned arrays": 2048 * MB, "study manifest": 64 * MB, "episode line": 16 * MB,
                          "PDDL": 64 * MB, "image": 512 * MB, "depth": 512 * MB, "text": 64 * MB,
                          "marker layout": 1 * MB}
#: How deeply a JSON or TOML file may nest its lists and tables (the project's own nest 10 or less).
MAX_NESTING = 64
#: How deeply a PDDL file may nest its parentheses.
MAX_PDDL_NESTING = 256
#: Bytes of a zip's members once inflated (arrays.npz), against a small file that inflates to terabytes.
MAX_INFLATED = 8192 * MB

UTF8_BOM = b"\xef\xbb\xbf"


def _megabytes(n: int) -> str:
    return f"{n / MB:.0f} MB" if n >= MB else f"{n} bytes"


class DiskError(VslError):
    """What the system said when a file could not be read or written; ``why`` in words."""

    def __init__(self, message: str, why: str):
        super().__init__(message)
        self.why = why


def os_error(path: Path | str, e: OSError, doing: str = "read") -> DiskError:
    """One line for what the system said about ``path``."""
    reasons = {errno.ENOENT: "no such file or folder", errno.EACCES: "permission denied",
               errno.EPERM: "permission denied", errno.ENAMETOOLONG: "the name is longer than the file system allows",
               errno.ELOOP: "a loop of links", errno.ENOTDIR: "a part of the path is not a folder",
               errno.EISDIR: "is a folder, not a file", errno.ENOSPC: "no space left on the disk",
               errno.EFBIG: "the file would be larger than this process may write (a file-size limit)",
               errno.EDQUOT: "the disk quota is used up", errno.EROFS: "the file system is read-only",
               errno.EIO: "an input/output error of the disk"}
    why = reasons.get(e.errno, e.strerror or str(e)) if e.errno is not None else e.strerror or str(e)
    return DiskError(f"{path}: cannot {doing} it: {why}", why)


def system_error(e: OSError) -> str:
    """One line for an error of the system that no reader or writer named (a library's temporary
    folder on a full disk, a limit reached in a planner's files)."""
    if e.filename is not None:
        return str(os_error(os.fsdecode(e.filename), e, "use"))
    if e.errno is not None and e.strerror and e.strerror != os.strerror(e.errno):
        return e.strerror  # what the library said, as "No usable temporary directory found in [...]"
    return os_error("", e).why if e.errno is not None else f"the system refused: {e}"


def name_max(folder: Path) -> int:
    """The longest file name (in bytes) the file system of ``folder`` (or of its nearest
    existing ancestor) takes."""
    probe = folder
    while not exists(probe) and probe != probe.parent:
        probe = probe.parent
    try:
        return int(os.pathconf(probe, "PC_NAME_MAX"))
    except (OSError, ValueError):
        return 255


def exists(path: Path) -> bool:
    """Whether ``path`` names something (False, not an error, for a name the system cannot take)."""
    try:
        os.stat(path)
        return True
    except (OSError, ValueError):
        return False


def check_name(path: Path, what: str = "") -> None:
    """A name the system can take: no NUL, no component longer than the file system allows,
    the whole shorter than ``PATH_MAX``."""
    label = f"{what} {path}" if what else str(path)
    raw = os.fsencode(path)
    if b"\x00" in raw:
        raise VslError(f"{label!r}: a file name cannot hold a NUL byte")
    if len(raw) >= 4096:
        raise VslError(f"{label[:80]}...: a path of {len(raw)} bytes is longer than the system allows (4095)")
    limit = name_max(Path(os.path.abspath(path)).parent)
    for part in Path(path).parts:
        if len(os.fsencode(part)) > limit:
            raise VslError(f"{what + ' ' if what else ''}{part[:40]}...: a name of {len(os.fsencode(part))} bytes is "
                           f"longer than the file system allows ({limit})")


def native(path: str | os.PathLike, library: str) -> str:
    """``path`` as text that native code (``library``: OpenCV, PyBullet) can take: UTF-8 without
    escapes. A name whose bytes are not UTF-8 crashed OpenCV (SIGSEGV); here it is one line."""
    text = os.fspath(path)
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        raise VslError(f"{text!r}: the name holds bytes that are not UTF-8, which {library} cannot open") from None
    return text


def kind_of(mode: int) -> str:
    """What a file of ``mode`` is, in words."""
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a pipe"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def _a(kind: str) -> str:
    return f"an {kind}" if kind[:1] in "aeiou" else f"a {kind}"


def regular_file(path: Path, kind: str) -> os.stat_result:
    """The status of ``path`` if it is a regular file of at most ``LIMITS[kind]`` bytes."""
    check_name(path)
    try:
        st = os.stat(path)
    except OSError as e:
        if e.errno == errno.ENOENT:
            raise VslError(f"{path}: no such {kind} file") from None
        raise os_error(path, e) from None
    if stat.S_ISDIR(st.st_mode):
        raise VslError(f"{path}: is a folder, not {_a(kind)} file")
    if not stat.S_ISREG(st.st_mode):
        raise VslError(f"{path}: {kind_of(st.st_mode)}, not {_a(kind)} file")
    limit = LIMITS.get(kind, LIMITS["text"])
    if st.st_size > limit:
        raise VslError(f"{path}: {_megabytes(st.st_size)}, more than {_a(kind)} file may be ({_megabytes(limit)})")
    return st


def read_bytes(path: str | os.PathLike, kind: str) -> bytes:
    """The bytes of a regular file of at most ``LIMITS[kind]`` bytes (see the module docstring)."""
    path = Path(path)
    regular_file(path, kind)
    limit = LIMITS.get(kind, LIMITS["text"])
    try:  # opened without blocking and checked again, in case it changed since the check
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as e:
        raise os_error(path, e) from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise VslError(f"{path}: {kind_of(st.st_mode)}, not {_a(kind)} file")
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(limit + 1 - size, 1 << 24))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as e:
        raise os_error(path, e) from None
    finally:
        os.close(fd)
    if size > limit:
        raise VslError(f"{path}: more than {_a(kind)} file may be ({_megabytes(limit)})")
    return b"".join(chunks)


def decode_text(data: bytes, source: str, kind: str) -> str:
    """UTF-8 ``data`` as text, a leading byte-order mark taken; anything else is one line."""
    if data.startswith(UTF8_BOM):
        data = data[len(UTF8_BOM):]
    elif data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise VslError(f"{source}: UTF-16 text; save the {kind} file as UTF-8")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise VslError(f"{source}: not UTF-8 text (byte {e.start}: {data[e.start:e.start + 1]!r}); "
                       f"save the {kind} file as UTF-8") from None


def read_text(path: str | os.PathLike, kind: str) -> str:
    """A UTF-8 text file (byte-order mark taken) of at most ``LIMITS[kind]`` bytes."""
    return decode_text(read_bytes(path, kind), str(path), kind)


_TOKENS = {  # what a bracket may hide in: strings and comments, skipped whole
    "json": (re.compile(r'"(?:[^"\\]|\\.)*"|[\[\]{}]'), "[{", MAX_NESTING),
    "toml": (re.compile(r'"""[\s\S]*?"""|\'\'\'[\s\S]*?\'\'\'|"(?:[^"\\\n]|\\.)*"|\'[^\'\n]*\'|#[^\n]*|[\[\]{}]'),
             "[{", MAX_NESTING),
    "pddl": (re.compile(r";[^\n]*|[()]"), "(", MAX_PDDL_NESTING),
}


def nesting(text: str, syntax: str) -> int:
    """How deeply ``text`` nests its brackets outside strings and comments (``syntax``: "json",
    "toml" or "pddl")."""
    pattern, opening, _ = _TOKENS[syntax]
    depth = deepest = 0
    for m in pattern.finditer(text):
        token = m.group()
        if len(token) != 1:
            continue
        if token in opening:
            depth += 1
            if depth > deepest:
                deepest = depth
        else:
            depth -= 1
    return deepest


def check_nesting(text: str, source: str, syntax: str) -> None:
    """Refuse a ``syntax`` ("json", "toml", "pddl") text nested deeper than the bound."""
    limit = _TOKENS[syntax][2]
    found = nesting(text, syntax)
    if found > limit:
        raise VslError(f"{source}: nested {found} levels deep, more than a {syntax.upper()} file here may be ({limit})")


def depth_of(value: Any) -> int:
    """How deeply a parsed value nests its lists and mappings (without recursion)."""
    deepest, stack = 0, [(value, 1)]
    while stack:
        v, d = stack.pop()
        deepest = max(deepest, d)
        if d > MAX_NESTING:
            return d
        if isinstance(v, dict):
            stack.extend((w, d + 1) for w in v.values())
        elif isinstance(v, list):
            stack.extend((w, d + 1) for w in v)
    return deepest


def parse_json(text: str, source: str) -> Any:
    """JSON ``text`` within the nesting bound; anything else is one line naming ``source``."""
    check_nesting(text, source, "json")
    try:
        return json.loads(text)
    except (ValueError, RecursionError) as e:
        raise VslError(f"{source}: not valid JSON ({e})") from None


def read_json(path: str | os.PathLike, kind: str) -> Any:
    """A JSON file of at most ``LIMITS[kind]`` bytes and :data:`MAX_NESTING` levels."""
    return parse_json(read_text(path, kind), str(path))


def require(data: Any, keys: Iterable[str], source: str, non_empty: Iterable[str] = ()) -> dict:
    """``data`` as a mapping holding every one of ``keys``; those of ``non_empty`` must not be empty."""
    if not isinstance(data, dict):
        raise VslError(f"{source}: expected a JSON object at the top level")
    for key in keys:
        if key not in data:
            raise VslError(f"{source}: missing {key!r}")
    for key in non_empty:
        value = data.get(key)
        if not isinstance(value, (list, dict)) or not value:
            raise VslError(f"{source}: {key}: expected a non-empty list, got {json.dumps(value)[:40]}")
    return data


__all__ = ["DiskError", "LIMITS", "MAX_NESTING", "MAX_PDDL_NESTING", "check_name", "check_nesting", "decode_text",
           "depth_of", "exists", "name_max", "native", "nesting", "os_error", "parse_json", "read_bytes", "read_json",
           "read_text", "regular_file", "require", "system_error"]

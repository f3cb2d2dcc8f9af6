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

Outputs against inputs: a :class:`Use` is one path a command reads or writes; :func:`clash`
says, before any work, whether an output would write over an input, over a file of a folder
being read, over a folder an input is in, or over another output of the same command.
"""

from __future__ import annotations

import errno
import fnmatch
import json
import os
import re
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

from vsl.errors import VslError

MB = 1 << 20
#: The most a file of each kind may hold, in bytes (a larger one is refused by its size).
LIMITS: dict[str, int] = {"task": 1 * MB, "demonstration manifest": 16 * MB, "learned manifest": 64 * MB,
                          "learned arrays": 2048 * MB, "study manifest": 64 * MB, "episode line": 16 * MB,
                          "PDDL": 64 * MB, "image": 512 * MB, "depth": 512 * MB, "text": 64 * MB}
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


def folder_members(folder: Path, fixed: Iterable[str], manifest: str, kind: str) -> tuple[Path, ...]:
    """The files a folder is read from: ``fixed`` names, and every file of the folder that a string
    of its ``manifest`` (a JSON file, read as ``kind``) names. A manifest that cannot be read
    names none (its reader refuses it later)."""
    folder = Path(folder)
    names = {n for n in fixed if exists(folder / n)} | {manifest}
    try:
        data = read_json(folder / manifest, kind)
    except VslError:
        data = None
    stack = [data]
    while stack:
        v = stack.pop()
        if isinstance(v, dict):
            stack.extend(v.values())
        elif isinstance(v, list):
            stack.extend(v)
        elif isinstance(v, str) and 0 < len(v) < 4096 and "\x00" not in v and not os.path.isabs(v):
            try:
                if (folder / v).is_file():
                    names.add(v)
            except (OSError, ValueError):
                pass
    return tuple(folder / n for n in sorted(names))


# ============================================================================ outputs against inputs

@dataclass(frozen=True)
class Use:
    """One path a command reads (``role`` "in"), writes ("out") or both ("inout": a folder it
    reads ``members`` of and writes ``files`` in).

    ``form`` is "file" or "folder"; ``what`` names it in messages (an option, ``DEMO``).
    A folder written ``whole`` replaces everything in it; otherwise it writes only the names
    that ``files`` (shell patterns) match, and keeps the rest."""

    path: Path
    role: str
    form: str
    what: str
    members: tuple[Path, ...] = ()
    files: tuple[str, ...] = ()
    whole: bool = False
    real: Path = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "real", Path(os.path.realpath(self.path)))

    @property
    def reads(self) -> bool:
        return self.role in ("in", "inout")

    @property
    def writes(self) -> bool:
        return self.role in ("out", "inout")

    def read_paths(self) -> list[Path]:
        """What it reads: the file, or the folder's members."""
        if self.form == "file":
            return [self.real]
        return [Path(os.path.realpath(m)) for m in self.members]

    def overwrites(self, target: Path) -> bool:
        """Whether writing this output could replace ``target`` (a resolved path)."""
        if self.form == "file":
            return _same(self.real, target)
        if _same(self.real, target) or self.real in target.parents:
            if self.whole:
                return True
            return target.parent == self.real and any(fnmatch.fnmatchcase(target.name, p) for p in self.files)
        return False


def _same(a: Path, b: Path) -> bool:
    """Two resolved paths that name one file (the same name, or two links of one file)."""
    if a == b:
        return True
    try:
        return os.path.samefile(a, b)
    except (OSError, ValueError):
        return False


def clash(uses: Iterable[Use]) -> str | None:
    """Why these uses cannot go together (an output over an input or over another output), or None."""
    uses = list(uses)
    outs = [u for u in uses if u.writes]
    for o in outs:
        for i in uses:
            if not i.reads or o is i:  # a folder that reads some of its files and writes others
                continue
            if o is not i and o.form == "folder" and o.whole and (_same(o.real, i.real) or o.real in i.real.parents):
                return f"{o.what} {o.path}: replacing it whole would lose {i.what} {i.path} (give another folder)"
            for target in i.read_paths():
                if o.overwrites(target):
                    own = "" if i.form == "file" else f", a file of {i.what} {i.path}"
                    if o is i:
                        return f"{o.what} {o.path}: writing it would replace {target}, which it reads"
                    return f"{o.what} {o.path}: would write over {target}{own}, which this command reads"
    for k, a in enumerate(outs):  # (what a command writes into a folder it also writes whole is its own doing)
        for b in outs[k + 1:]:
            if a.form == "file" and b.form == "file" and _same(a.real, b.real):
                return f"{a.what} and {b.what} both name {a.path}"
            for x, y in ((a, b), (b, a)):
                if x.form == "file" and y.form == "folder" and not y.whole and y.overwrites(x.real):
                    return f"{x.what} {x.path}: {y.what} {y.path} writes that file too"
    return None


__all__ = ["DiskError", "LIMITS", "MAX_NESTING", "MAX_PDDL_NESTING", "Use", "check_name", "check_nesting", "clash",
           "decode_text", "depth_of", "exists", "folder_members", "name_max", "nesting", "os_error", "parse_json", "read_bytes", "read_json",
           "read_text", "regular_file", "require"]

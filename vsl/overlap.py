"""Outputs against inputs: a :class:`Use` is one path a command reads or writes; :func:`clash`
says, before any work, whether an output would write over an input, over a file of a folder
being read, over a folder that holds an input and is written whole, or over another output of the
same command. Paths are compared resolved (links followed) and by the file they name (two hard
links of one file are one file).
"""

from __future__ import annotations

import fnmatch
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

from vsl.errors import VslError
from vsl.paths import exists, read_json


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


__all__ = ["Use", "clash", "folder_members"]

"""The command line's one gate for paths: every path option says what it is (its type, a
:class:`PathArg`: read or written, a file or a folder, of what kind), and before a verb does any
work :func:`open_gate` checks every path the parser gave it, then every pair of them
(:func:`vsl.paths.clash`): an output that names an input, a file of a folder being read, a
folder that holds an input, or another output, is refused in one line.

A verb that writes somewhere it works out itself (``vsl learn``'s overlays beside its JSON)
hands that path to the same gate (:meth:`Gate.output`) before it starts. A new verb or option
gets all of this by declaring its path options with these types; ``tests/test_sweep.py`` walks
the parser and refuses a path option without one.
"""

from __future__ import annotations

import argparse
import errno
import os
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from vsl.errors import VslError
from vsl.paths import (
    Use,
    check_name,
    check_nesting,
    clash,
    exists,
    folder_members,
    kind_of,
    os_error,
    read_text,
    regular_file,
)

STDOUT = Path("-")  # an output path of "-" is standard output


#: Per kind of folder read: the files it always holds, its manifest and what the manifest is read as.
FOLDERS: dict[str, tuple[tuple[str, ...], str, str]] = {
    "demonstration": ((), "demo.json", "demonstration manifest"),
    "learned task": (("arrays.npz",), "learned.json", "learned manifest"),
    "study": (("episodes.jsonl",), "study.json", "study manifest"),
}


def _members(kind: str, folder: Path) -> tuple[Path, ...]:
    """The files a folder of ``kind`` is read from (its manifest and what the manifest names)."""
    found: list[Path] = []
    for name in kind.split(" or "):  # "demonstration or learned task": either
        if name in FOLDERS:
            fixed, manifest, reading = FOLDERS[name]
            found += folder_members(folder, fixed, manifest, reading)
    return tuple(dict.fromkeys(found))


def is_task_path(name: str) -> bool:
    """Whether a task given by name is a task file's path (else a built-in task's name)."""
    from sim.taskfile import is_task_path as path

    return path(name)


@dataclass(frozen=True)
class PathArg:
    """The type of a path option (argparse calls it on the text given): ``role`` "in", "out" or
    "inout"; ``form`` "file" or "folder"; ``kind`` what it holds (what a file is read as, see
    :data:`vsl.paths.LIMITS`); an output folder writes the names ``files`` match, or is replaced
    ``whole``; ``stdout``: "-" is standard output."""

    role: str
    form: str
    kind: str
    files: tuple[str, ...] = ()
    whole: bool = False
    stdout: bool = False
    is_path: Callable[[str], bool] | None = field(default=None, compare=False)

    @property
    def __name__(self) -> str:  # what argparse calls the type in its messages
        return f"{self.kind} {self.form}"

    def __call__(self, text: str) -> Any:
        if self.stdout and text == "-":
            return STDOUT
        if not text:
            raise argparse.ArgumentTypeError("expected a path, got an empty name")
        return text if self.is_path is not None else Path(text)

    def use(self, value: Any, what: str) -> Use | None:
        """The :class:`~vsl.paths.Use` of one value given (None for standard output or a built-in task)."""
        if value is None or value == STDOUT or (self.is_path is not None and not self.is_path(str(value))):
            return None
        path = Path(value)
        members = _members(self.kind, path) if self.form == "folder" and self.role != "out" and exists(path) else ()
        return Use(path, self.role, self.form, what, members, self.files, self.whole)


@dataclass(frozen=True)
class TasksArg(PathArg):
    """A task given by a built-in task's name, a task file's path, or a folder of task files (each
    ``*.toml`` in it, what ``vsl tasks --generate`` writes)."""

    def use(self, value: Any, what: str) -> Use | None:
        if value is not None and value != STDOUT and _is_folder(Path(str(value))):
            path = Path(value)
            return Use(path, "in", "folder", what, tuple(sorted(path.glob("*.toml"))), (), False)
        return super().use(value, what)


def _is_folder(path: Path) -> bool:
    """Whether ``path`` is a folder; a name the file system refuses (too long) is none, and the
    gate's own check says why."""
    try:
        return path.is_dir()
    except OSError:
        return False


#: The path types of the verbs.
task = PathArg("in", "file", "task", is_path=is_task_path)
tasks = TasksArg("in", "file", "task", is_path=is_task_path)
task_files_out = PathArg("out", "folder", "task files", files=("*.toml",))
demonstration = PathArg("in", "folder", "demonstration")
demonstration_or_learned = PathArg("in", "folder", "demonstration or learned task")
study = PathArg("inout", "folder", "study", files=("study.json", "study.lock", "episodes.jsonl", "episodes.json",
                                                   "results.*", "capabilities.*", "*.png", "*.svg"))
study_out = PathArg("out", "folder", "study", files=study.files)
pddl = PathArg("in", "file", "PDDL")
image = PathArg("in", "file", "image")
depth = PathArg("in", "file", "depth")
checkout = PathArg("in", "folder", "checkout")
domains = PathArg("in", "folder", "PDDL domains")
json_out = PathArg("out", "file", "json", stdout=True)
plan_out = PathArg("out", "file", "plan")
page_out = PathArg("out", "file", "page")
sheet_out = PathArg("out", "folder", "sheet", files=("markers.png", "markers.pdf", "markers.json", "charuco.png",
                                                    "charuco.pdf", "charuco.json"))
pddl_out = PathArg("out", "folder", "PDDL", files=("domain.pddl", "problem.pddl", "scene_graph.png"))
pictures_out = PathArg("out", "folder", "pictures", files=("*.png",))
demonstration_out = PathArg("out", "folder", "demonstration", files=("demo.json", "op*.png"))
learned_out = PathArg("out", "folder", "learned task", whole=True)


def _status(path: Path, what: str) -> os.stat_result | None:
    """``path``'s status, None if nothing is there; what else the system says is one line."""
    try:
        return os.stat(path)
    except FileNotFoundError:
        return None
    except OSError as e:
        if e.errno == errno.ENOTDIR:
            return None  # (a file on the way: said of the ancestor below)
        raise os_error(f"{what} {path}", e, "look at") from None


def _writable_ancestor(path: Path, what: str) -> None:
    """The nearest folder that exists on the way to ``path`` must be a folder we may write in."""
    probe = Path(os.path.abspath(path)).parent
    while _status(probe, what) is None and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        raise VslError(f"{what} {path}: {probe} is not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise VslError(f"{what} {path}: cannot write in {probe} (permission denied)")


#: Files of these kinds are text of this syntax, checked for nesting at the gate (their readers
#: are libraries that recurse).
SYNTAX = {"PDDL": "pddl"}


def check_input(use: Use, kind: str) -> None:
    """An input that is there, of the right form, readable and (a file) within its size bound."""
    check_name(use.path, use.what)
    if use.form == "file":
        regular_file(use.path, kind)
        if not os.access(use.path, os.R_OK):
            raise VslError(f"{use.what} {use.path}: cannot read it (permission denied)")
        if kind in SYNTAX:
            check_nesting(read_text(use.path, kind), str(use.path), SYNTAX[kind])
        return
    st = _status(use.path, use.what)
    if st is None:
        raise VslError(f"{use.what} {use.path}: no such {kind} folder")
    if not stat.S_ISDIR(st.st_mode):
        raise VslError(f"{use.what} {use.path}: {kind_of(st.st_mode)}, not a folder (a {kind} is a folder)")
    if not os.access(use.path, os.R_OK | os.X_OK):
        raise VslError(f"{use.what} {use.path}: cannot read it (permission denied)")


def check_output(use: Use) -> None:
    """An output that can be written: of the right form where it exists, in a folder we may write in."""
    path, what = use.path, use.what
    check_name(path, what)
    st = _status(path, what)
    if use.form == "file":
        if st is not None and stat.S_ISDIR(st.st_mode):
            raise VslError(f"{what} {path}: is a folder; name a file")
        if st is not None and not stat.S_ISREG(st.st_mode):
            raise VslError(f"{what} {path}: {kind_of(st.st_mode)}, not a regular file; name a file"
                           + (", or - for standard output" if use.path != STDOUT and what == "--json" else ""))
        if st is not None and not os.access(path, os.W_OK):
            raise VslError(f"{what} {path}: cannot be overwritten (permission denied)")
        _writable_ancestor(path, what)
        return
    if st is not None and not stat.S_ISDIR(st.st_mode):
        raise VslError(f"{what} {path}: exists and is not a folder")
    if st is not None and not os.access(path, os.W_OK | os.X_OK):
        raise VslError(f"{what} {path}: cannot write in it (permission denied)")
    _writable_ancestor(path if st is None else path / "x", what)
    for name in use.files:
        if not any(c in name for c in "*?[") and (path / name).is_dir():
            raise VslError(f"{what} {path}: {path / name} is a folder, not a file that can be replaced")


class Gate:
    """The paths of one command, checked as they come and against each other."""

    def __init__(self) -> None:
        self.uses: list[Use] = []

    def add(self, use: Use | None, kind: str = "") -> None:
        if use is None or any(u.path == use.path and u.role == use.role and u.what == use.what for u in self.uses):
            return
        if use.reads:
            check_input(use, kind)
        if use.writes:
            check_output(use)
        why = clash([*self.uses, use])
        if why:
            raise VslError(why)
        self.uses.append(use)

    def output(self, path: Path | None, arg: PathArg, what: str) -> None:
        """An output the verb works out itself, checked as those given are."""
        self.add(arg.use(path, what), arg.kind)


_current = Gate()


def current() -> Gate:
    """The gate of the command being run."""
    return _current


def _label(action: argparse.Action) -> str:
    if action.option_strings:
        return max(action.option_strings, key=len)
    return action.metavar if isinstance(action.metavar, str) else action.dest.upper()


def verb_parser(parser: argparse.ArgumentParser, name: str) -> argparse.ArgumentParser:
    """The sub-parser of verb ``name``."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices[name]
    raise KeyError(name)


def open_gate(parser: argparse.ArgumentParser, args: argparse.Namespace) -> Gate:
    """Check every path the verb's options gave before any work, inputs first, and make the gate
    that the verb hands the paths it works out itself to."""
    global _current
    _current = gate = Gate()
    sub = verb_parser(parser, args.command)
    actions = [(a, a.type) for a in sub._actions if isinstance(a.type, PathArg)]
    for reading in (True, False):  # the inputs first, so that each output is checked against all of them
        for action, arg in actions:
            if (arg.role == "out") == reading:
                continue
            values = getattr(args, action.dest, None)
            for value in values if isinstance(values, list) else [values]:
                gate.add(arg.use(value, _label(action)), arg.kind)
    return gate


__all__ = ["Gate", "PathArg", "STDOUT", "check_input", "check_output", "current", "is_task_path", "open_gate",
           "verb_parser"]

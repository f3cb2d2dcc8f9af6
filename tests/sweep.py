"""The sweep of hostile input, as a generator of cases by class, found from the parser itself.

:func:`cases` walks ``vsl.cli.main.build_parser()``: every verb, every option and positional,
and each path option's type (:class:`vsl.cli.gate.PathArg`: read or written, file or folder,
of what kind). For each class it makes the cases of every verb and option that can meet it, so
a new verb or option is swept without writing a case:

- ``paths``: an input missing, a folder for a file or a file for a folder, a name longer than
  the file system allows, a path through a file, a loop of links, an empty name; an output over
  each input of the verb, over a file of each folder it reads, on a device;
- ``encodings``: contents in Latin-1, in UTF-16, with NUL bytes, with a byte-order mark (good);
  names whose bytes are not UTF-8 (good, and in what a refusal prints);
- ``sizes``: empty, ``/dev/zero``, a sparse file past its kind's bound, a PNG claiming 60000 x 60000;
- ``numbers``: every numeric option with values out of its range; every number in every file a
  verb reads (task files, ``demo.json``, ``learned.json``, ``study.json``) made non-finite, huge or
  of another type;
- ``structure``: files nested thousands deep, of the wrong type at the top, each key removed,
  each value of another type; PDDL with a token dropped, doubled or replaced; the library
  readers' mutation corpus of the earlier sweep;
- ``permissions``: an input that cannot be read, an output folder that cannot be written in (as
  an unprivileged user when the sweep runs as root);
- ``signals``: SIGTERM and SIGINT while each verb works;
- ``disk``: each verb with a file-size limit of 0 and on a full disk (TMPDIR too).

Each case has what must happen (``refuse``: exit 1 with one ``vsl: error:`` line; ``usage``:
exit 2; ``accept``: exit 0; ``either``: any of those, each proper) and the files that must stay
as they were, byte for byte. The outcomes: ``ok``, ``traceback``, ``crash`` (the process died),
``timeout``, ``silent accept`` (exit 0 where a refusal was due), ``wrong exit``, ``changed`` (a
user's file changed) and ``not one line``.

Cases run through :mod:`sweep_child` (the installed ``vsl``'s ``main`` in a worker process, case
after case, a new worker after a crash); signals and a full disk need processes and mounts of
their own.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import shutil
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

ROOT = Path(__file__).resolve().parents[1]
CLASSES = ("paths", "encodings", "sizes", "numbers", "structure", "permissions", "signals", "disk")
#: Per verb, the options that make its base run small (the cost only; a verb without an entry
#: runs with its required arguments alone).
SMALL = {"run": {"mode": "direct"}, "compare": {"seeds": "1", "modes": "direct", "workers": "1", "no_pictures": True},
         "bench": {"trials": "1"}}
#: For each kind of input, the verb whose run is cheapest: good input of that kind (a byte-order
#: mark, a name that is not UTF-8) is shown accepted there (every verb reads a kind through one reader).
CHEAPEST = {"task": "demo", "demonstration": "learn", "demonstration or learned task": "pddl", "study": "report",
            "PDDL": "plan", "image": "pddl", "depth": "pddl"}
FF = os.fsdecode(b"\xff")


@dataclass
class Case:
    cls: str
    verb: str
    label: str
    argv: list[str]
    expect: str  # refuse, usage, accept, done (exit 0 or 3: ran, achieved or not), either; signals: stop
    keep: tuple[str, ...] = ()  # files and folders whose files must keep their bytes
    fsize: int | None = None
    fill: bool = False  # on a full disk
    worker: str = "plain"  # plain, user (permissions), disk
    timeout: float = 180.0
    signal: str = ""
    stage: dict[str, str] = field(default_factory=dict)  # on the full disk first: name there -> what to copy
    tmpdir: str = ""  # the case's temporary folder (TMPDIR)


@dataclass
class Fixtures:
    """Valid input of every kind, and a folder for each case's own files."""

    root: Path
    values: dict[str, Any]  # kind (or an option's name) -> a valid file or folder (or a list of files)
    _n: int = field(default=0)

    def folder(self) -> Path:
        self._n += 1
        d = self.root / f"c{self._n:05d}"
        d.mkdir(parents=True)
        os.chmod(d, 0o777)
        return d

    def copy(self, kind: str, into: Path, name: str = "", link: bool = True) -> Path:
        """The valid input of ``kind`` in ``into``: its files hard links of the fixture's (a case
        that changes one replaces it, :func:`rewrite`), or copies (``link=False``)."""
        src = self.values[kind]
        src = src[0] if isinstance(src, list) else src
        dst = into / (name or src.name)
        how = os.link if link else shutil.copy2
        if src.is_dir():
            shutil.copytree(src, dst, copy_function=how)
        else:
            how(src, dst)
        return dst


def rewrite(path: Path, data: bytes) -> None:
    """``path``'s bytes replaced without touching the file it was a link of."""
    path.unlink()
    path.write_bytes(data)


# ============================================================================ the parser

def verbs() -> dict[str, argparse.ArgumentParser]:
    from vsl.cli.main import build_parser

    parser = build_parser()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    raise AssertionError("no verbs")


def path_actions(p: argparse.ArgumentParser) -> list[argparse.Action]:
    from vsl.cli.gate import PathArg

    return [a for a in p._actions if isinstance(a.type, PathArg)]


def untyped_paths(p: argparse.ArgumentParser) -> list[str]:
    """Options whose values are paths with no role declared (``type=Path``, or a FILE, DIR or PATH
    without a path type): the gate cannot see them."""
    from vsl.cli.gate import PathArg

    def named_a_path(a: argparse.Action) -> bool:
        names = {str(a.metavar).upper(), a.dest.upper()}
        return bool(names & {"FILE", "FILES", "DIR", "FOLDER", "PATH", "PATHS"})
    return [a.dest for a in p._actions if not isinstance(a.type, PathArg) and
            (a.type is Path or a.type is os.fsencode or named_a_path(a))]


def label(a: argparse.Action) -> str:
    return max(a.option_strings, key=len) if a.option_strings else a.dest


def _name_for(a: argparse.Action, stem: str) -> str:
    """A file name for action ``a``'s value (a task file's ends in .toml, so that it is a path)."""
    return stem + (".toml" if a.type.kind == "task" else "")


def argv_for(name: str, p: argparse.ArgumentParser, fx: Fixtures, here: Path, over: dict[str, Any]) -> list[str]:
    """The verb's command line: its required arguments valid, its small options, its file outputs
    into ``here``, and ``over`` (dest -> value; None leaves an option out)."""
    from vsl.cli.gate import PathArg

    values: dict[str, Any] = dict(SMALL.get(name, {}))
    for a in p._actions:
        if isinstance(a.type, PathArg):
            arg = a.type
            if arg.role == "out" and arg.form == "file":
                values.setdefault(a.dest, str(here / _name_for(a, f"{a.dest}.out")))
            elif (a.required or a.nargs in ("*", "+")) and arg.role == "out":
                values.setdefault(a.dest, str(here / f"{a.dest}-out"))
            elif a.required or a.nargs in ("*", "+") or (not a.option_strings and a.nargs is None):
                valid = fx.values.get(a.dest, fx.values[arg.kind])
                values.setdefault(a.dest, [str(v) for v in valid] if isinstance(valid, list) else str(valid))
        elif a.choices and not a.option_strings:
            values.setdefault(a.dest, next(iter(a.choices)))
    for dest, v in over.items():  # one of several (photos) made bad, the others kept
        a = next((a for a in p._actions if a.dest == dest), None)
        if a is not None and a.nargs in ("+", "*") and isinstance(values.get(dest), list) and isinstance(v, str):
            values[dest] = [v, *values[dest][1:]]
        else:
            values[dest] = v
    from vsl.cli import checks

    for a in p._actions:  # what a chosen value (a mode) would ignore is left out, unless asked for
        for key, allowed in getattr(a, "only", {}).items():
            value = values.get(key, _default(p, key))
            if (value is None if allowed is checks.WITH else value not in allowed) and a.dest not in over:
                values.pop(a.dest, None)
    argv = [name]
    for a in p._actions:
        if a.dest not in values or a.dest in ("help", "version"):
            continue
        v = values[a.dest]
        if v is None:
            continue
        if not a.option_strings:
            argv += v if isinstance(v, list) else [v]
        elif v is True:
            argv.append(label(a))
        elif v is not False:
            argv += [label(a), *(v if isinstance(v, list) else [v])]
    return [str(x) for x in argv]


def _default(p: argparse.ArgumentParser, dest: str) -> Any:
    for a in p._actions:
        if a.dest == dest:
            return a.default if a.option_strings else next(iter(a.choices or [None]))
    return None


def selectors(a: argparse.Action, p: argparse.ArgumentParser | None = None) -> dict[str, Any]:
    """The values of other options that ``a`` needs to be used (its ``only=``; for one that needs
    another given at all, a value of that one's type)."""
    from vsl.cli import checks

    def valid(key: str) -> str:
        other = next((b for b in (p._actions if p is not None else []) if b.dest == key), None)
        if other is not None and other.choices:
            return next(iter(other.choices))
        return "0" if other is not None and other.type is checks.seed else "1"
    return {key: (valid(key) if allowed is checks.WITH else allowed[0]) for key, allowed in getattr(a, "only", {}).items()}


def joint_selectors(a: argparse.Action, b: argparse.Action, p: argparse.ArgumentParser) -> dict[str, Any] | None:
    """Values of other options under which both ``a`` and ``b`` are used, None if there are none
    (``--film`` is for ``bench cutting``, ``--against`` for ``bench episode``)."""
    from vsl.cli import checks

    only_a, only_b = getattr(a, "only", {}), getattr(b, "only", {})
    out = {**selectors(a, p), **selectors(b, p)}
    for key in set(only_a) & set(only_b):
        if only_a[key] is checks.WITH or only_b[key] is checks.WITH:
            continue
        both = [v for v in only_a[key] if v in only_b[key]]
        if not both:
            return None
        out[key] = both[0]
    return out


# ============================================================================ the classes

def _paths(name, p, fx) -> Iterator[Case]:
    here = fx.folder()  # a control: the verb's command line as the sweep makes it, which its cases vary
    yield Case("paths", name, "(control) as given", argv_for(name, p, fx, here, {}), "done", timeout=600)
    acts = path_actions(p)
    for a in acts:
        arg, sel = a.type, selectors(a, p)
        writes = arg.role in ("out", "inout")
        here = fx.folder()
        afile = here / "a-file"
        afile.write_text("mine")
        (here / "a-folder").mkdir()
        os.symlink(here / "loop-b", here / _name_for(a, "loop-a"))
        os.symlink(here / _name_for(a, "loop-a"), here / "loop-b")
        bad = {"missing": here / _name_for(a, "missing"), "too long": here / _name_for(a, "n" * 300),
               "through a file": afile / _name_for(a, "x"), "a loop of links": here / _name_for(a, "loop-a")}
        if arg.form == "file":
            bad["a folder"] = here / "a-folder"
        else:
            bad["a file"] = afile
        if writes:
            bad["a device"] = Path("/dev/null")
            bad.pop("missing" if arg.form == "file" or arg.role == "out" else "", None)
        if arg.role == "out":
            bad.pop("a loop of links" if arg.form == "folder" else "", None)
        for what, value in bad.items():
            if what == "a device" and arg.form == "folder":
                continue
            yield Case("paths", name, f"{label(a)} {what}", argv_for(name, p, fx, here, {**sel, a.dest: str(value)}),
                       "refuse", keep=(str(here),))
        yield Case("paths", name, f"{label(a)} empty", argv_for(name, p, fx, here, {**sel, a.dest: ""}), "usage")
        if arg.role != "out":
            continue
        for b in acts:  # an output over each input of the verb, and over the files of the folders it reads
            if b is a or b.type.role == "out" or arg.kind == "json" and False:
                continue
            case_dir = fx.folder()
            src = fx.copy(b.dest if b.dest in fx.values else b.type.kind, case_dir)
            targets = [src]
            if b.type.form == "folder":
                targets += sorted(q for q in src.iterdir() if q.is_file())[:2]
            for t in targets:
                if arg.form == "folder" and t.is_file():
                    continue
                expect = "refuse" if arg.form == "file" or arg.whole or t != src else "either"
                joint = joint_selectors(a, b, p)
                if joint is None:  # no command line uses both
                    break
                over = {**joint, b.dest: str(src), a.dest: str(t)}
                yield Case("paths", name, f"{label(a)} over {label(b)}{'' if t == src else ' ' + t.name}",
                           argv_for(name, p, fx, case_dir, over), expect, keep=(str(src),))


def _bad_contents(kind: str) -> dict[str, bytes]:
    texts = {"task": 'name = "caf\xe9"\n', "PDDL": "(define (domain caf\xe9))"}
    base = texts.get(kind, '{"format": "caf\xe9"}')
    return {"Latin-1": base.encode("latin-1"), "UTF-16": base.encode("utf-16"), "NUL bytes": b"\0" * 64}


MANIFESTS = {"demonstration": "demo.json", "demonstration or learned task": "learned.json", "study": "study.json"}


def _with_contents(fx: Fixtures, a: argparse.Action, here: Path, data: bytes | None, name: str = "") -> Path:
    """A copy of the valid input of ``a``'s kind in ``here`` (under ``name``), with its file (or its
    folder's manifest) replaced by ``data`` (None: as it is)."""
    kind = a.type.kind
    path = fx.copy(a.dest if a.dest in fx.values else kind, here, name)
    target = path / MANIFESTS.get(kind, "") if path.is_dir() else path
    if data is not None:
        rewrite(target, data)
    return path


def _encodings(name, p, fx) -> Iterator[Case]:
    for a in path_actions(p):
        arg, sel = a.type, selectors(a, p)
        here = fx.folder()
        if arg.role == "out":
            if name == "learn" or name == "tasks":  # a name that is not UTF-8, where output is cheapest
                yield Case("encodings", name, f"{label(a)} named with byte 0xff",
                           argv_for(name, p, fx, here, {**sel, a.dest: str(here / _name_for(a, f"out-{FF}"))}),
                           "accept")
            continue
        if arg.kind not in ("checkout", "PDDL domains"):
            for what, data in _bad_contents(arg.kind).items():
                d = fx.folder()
                path = _with_contents(fx, a, d, data)
                yield Case("encodings", name, f"{label(a)} in {what}", argv_for(name, p, fx, d, {**sel, a.dest: str(path)}),
                           "refuse", keep=(str(d),))
        missing = here / _name_for(a, f"missing-{FF}")
        if a is path_actions(p)[0]:  # once per verb: a temporary folder (TMPDIR) whose name is not UTF-8
            tmp = fx.folder() / f"tmp-{FF}"
            tmp.mkdir()
            os.chmod(tmp, 0o777)
            yield Case("encodings", name, "TMPDIR named with byte 0xff", argv_for(name, p, fx, tmp.parent, {}), "done",
                       tmpdir=str(tmp), timeout=600)
        yield Case("encodings", name, f"{label(a)} missing, named with byte 0xff",
                   argv_for(name, p, fx, here, {**sel, a.dest: str(missing)}), "refuse")
        if CHEAPEST.get(arg.kind) == name:
            d = fx.folder()
            path = _with_contents(fx, a, d, None, _name_for(a, f"in-{FF}"))
            yield Case("encodings", name, f"{label(a)} named with byte 0xff",
                       argv_for(name, p, fx, d, {**sel, a.dest: str(path)}), "accept", keep=(str(path),))
            d = fx.folder()
            path = _with_contents(fx, a, d, None)
            target = path / MANIFESTS[arg.kind] if path.is_dir() else path
            if arg.kind not in ("image", "depth"):
                rewrite(target, b"\xef\xbb\xbf" + target.read_bytes())
                yield Case("encodings", name, f"{label(a)} with a byte-order mark",
                           argv_for(name, p, fx, d, {**sel, a.dest: str(path)}), "accept", keep=(str(path),))


def _sizes(name, p, fx) -> Iterator[Case]:
    from vsl.paths import LIMITS

    for a in path_actions(p):
        arg, sel = a.type, selectors(a, p)
        if arg.role == "out" or arg.kind in ("checkout", "PDDL domains"):
            continue
        cases: dict[str, Any] = {"empty": b"", "/dev/zero": "/dev/zero"}
        limit = LIMITS.get({"demonstration": "demonstration manifest", "demonstration or learned task":
                            "learned manifest", "study": "study manifest"}.get(arg.kind, arg.kind), LIMITS["text"])
        cases["past its bound"] = limit + 1
        if arg.kind in ("image", "depth"):
            import struct
            import zlib

            head = struct.pack(">IIBBBBB", 60000, 60000, 8, 2, 0, 0, 0)
            cases["a PNG of 60000 x 60000"] = b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + b"IHDR" + head + \
                struct.pack(">I", zlib.crc32(b"IHDR" + head))
        for what, data in cases.items():
            d = fx.folder()
            path = _with_contents(fx, a, d, data if isinstance(data, bytes) else None)
            target = path / MANIFESTS[arg.kind] if path.is_dir() else path
            if data == "/dev/zero":
                target.unlink()
                os.symlink("/dev/zero", target)
            elif isinstance(data, int):
                rewrite(target, b"")
                with open(target, "wb") as f:
                    f.truncate(data)
            yield Case("sizes", name, f"{label(a)} {what}", argv_for(name, p, fx, d, {**sel, a.dest: str(path)}),
                       "refuse", keep=(str(d),))


#: Known-bad values by a numeric option's type (each outside every such option's range).
BAD_NUMBERS = {"int": ["-1", "1.5", "nan", "inf", "1e400", "9" * 40, "4294967296", "", "x"],
               "seconds": ["0", "-1", "nan", "inf", "-inf", "1e400", "", "x"],
               "resolution": ["0x0", "99999x2", "axb", "640", "", "-640x480"]}


def _numeric_type(a: argparse.Action) -> str | None:
    from vsl.cli import checks

    if a.type in (checks.seed, checks.count, checks.workers, int):
        return "int"
    if a.type in (checks.seconds, float):
        return "seconds"
    if a.type is checks.resolution:
        return "resolution"
    return None


#: Parts of the files that their readers do not read (free-form records kept for people): not mutated.
UNREAD = {"demonstration": ("source",), "demonstration or learned task": ("summary",),
          "study": ("settings", "versions", "earlier_versions")}
PER_FILE = 60  # values mutated per file and kind of mutation, spread over the file


def spread(items: list, n: int = PER_FILE) -> list:
    """At most ``n`` of ``items``, evenly spread (the same ones every run)."""
    if len(items) <= n:
        return items
    return [items[round(k * (len(items) - 1) / (n - 1))] for k in range(n)]


def leaves(data: Any, where: tuple = ()) -> Iterator[tuple[tuple, Any]]:
    """Every (key path, value) of a parsed file, leaves last."""
    if isinstance(data, dict):
        for k, v in data.items():
            yield from leaves(v, (*where, k))
    elif isinstance(data, list):
        for k, v in enumerate(data):
            yield from leaves(v, (*where, k))
    yield where, data


def put(data: Any, where: tuple, value: Any) -> Any:
    out = copy.deepcopy(data)
    node = out
    for k in where[:-1]:
        node = node[k]
    if value is REMOVE:
        del node[where[-1]]
    else:
        node[where[-1]] = value
    return out


REMOVE = object()


def toml_text(data: Any) -> str:
    """A TOML document of ``data`` (inline tables and arrays; enough for mutated task files)."""
    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, float):
            return "nan" if v != v else ("inf" if v > 0 else "-inf") if v in (float("inf"), float("-inf")) else repr(v)
        if isinstance(v, int):
            return str(v)
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return "{ " + ", ".join(f"{json.dumps(k)} = {value(x)}" for k, x in v.items()) + " }"
    return "".join(f"{json.dumps(k)} = {value(v)}\n" for k, v in data.items())


def _file_kinds(p) -> list[argparse.Action]:
    return [a for a in path_actions(p) if a.type.role != "out" and a.type.kind in ("task", "demonstration",
                                                                              "demonstration or learned task", "study")]


def _parsed(fx: Fixtures, a: argparse.Action) -> tuple[Any, str]:
    kind = a.type.kind
    src = fx.values[kind]
    if kind == "task":
        return tomllib.loads(src.read_text()), "toml"
    return json.loads((src / MANIFESTS[kind]).read_text()), "json"


def _mutants(name, p, fx, cls: str, mutations) -> Iterator[Case]:
    for a in _file_kinds(p):
        data, syntax = _parsed(fx, a)
        for what, mutated, expect in mutations(data, a.type.kind):
            if expect != "refuse" and CHEAPEST.get(a.type.kind) != name:
                continue  # what may be taken runs its work: on the kind's cheapest verb (the reader is one)
            d = fx.folder()
            text_ = mutated if isinstance(mutated, str) else toml_text(mutated) if syntax == "toml" else json.dumps(mutated)
            path = _with_contents(fx, a, d, text_.encode() if isinstance(text_, str) else text_)
            yield Case(cls, name, f"{label(a)} {what}", argv_for(name, p, fx, d, {**selectors(a, p), a.dest: str(path)}),
                       expect, keep=(str(d),))


def _read(kind: str, where: tuple) -> bool:
    return not (where and where[0] in UNREAD.get(kind, ()))


def _number_mutations(data, kind) -> Iterator[tuple[str, Any, str]]:
    """Every number (spread) non-finite or of another type; in a task file also far out of its range."""
    bad = [float("nan"), float("inf"), 1e6, -1e6, "x"] if kind == "task" else [float("nan"), float("inf"), "x"]
    numbers = [w for w, v in leaves(data) if isinstance(v, (int, float)) and not isinstance(v, bool) and _read(kind, w)]
    for where in spread(numbers):
        for b in bad:
            yield f"{'.'.join(map(str, where))} = {b}", put(data, where, b), "refuse"


def _numbers(name, p, fx) -> Iterator[Case]:
    for a in p._actions:
        kind = _numeric_type(a)
        if kind is None or not a.option_strings:
            continue
        here = fx.folder()
        for v in BAD_NUMBERS[kind]:
            yield Case("numbers", name, f"{label(a)} {v[:12]!r}", argv_for(name, p, fx, here, {**selectors(a, p),
                                                                                                 a.dest: v}), "usage")
    yield from _mutants(name, p, fx, "numbers", _number_mutations)


def _structure_mutations(data, kind) -> Iterator[tuple[str, Any, str]]:
    if kind != "task":
        yield "nested 5000 deep", "[" * 5000 + "]" * 5000, "refuse"
        yield "a list at the top", [data], "refuse"
    shallow = [(w, v) for w, v in leaves(data) if w and len(w) <= 4 and _read(kind, w)]
    for where, _ in spread([(w, v) for w, v in shallow if isinstance(w[-1], str)]):
        yield f"{'.'.join(map(str, where))} removed", put(data, where, REMOVE), "either"
    for where, v in spread(shallow):
        if kind == "study" and where[0] == "tasks" and len(where) > 2:
            continue  # (a task's text is read by the task reader, swept as task files)
        yield f"{'.'.join(map(str, where))} of another type", put(data, where, "x" if not isinstance(v, str) else [1]), \
            "refuse"


def _structure(name, p, fx) -> Iterator[Case]:
    yield from _mutants(name, p, fx, "structure", _structure_mutations)
    for a in _file_kinds(p):
        if a.type.kind == "task":  # TOML nested thousands deep, as text
            d = fx.folder()
            path = _with_contents(fx, a, d, ("a = " + "[" * 5000 + "]" * 5000 + "\n").encode())
            yield Case("structure", name, f"{label(a)} nested 5000 deep", argv_for(name, p, fx, d, {a.dest: str(path)}),
                       "refuse", keep=(str(d),))
    for a in path_actions(p):
        if a.type.kind != "PDDL" or a.type.role == "out" or name != CHEAPEST["PDDL"]:
            continue
        text_ = fx.values[a.dest].read_text()
        tokens = text_.replace("(", " ( ").replace(")", " ) ").split()
        for k in range(0, len(tokens), 4):
            for change in ("drop", "double", "junk"):
                t = list(tokens)
                if change == "drop":
                    del t[k]
                elif change == "double":
                    t.insert(k, t[k])
                else:
                    t[k] = "(either"
                d = fx.folder()
                path = d / f"{a.dest}.pddl"
                path.write_text(" ".join(t))
                yield Case("structure", name, f"{label(a)} token {k} {change}",
                           argv_for(name, p, fx, d, {a.dest: str(path)}), "either", keep=(str(path),))


def _permissions(name, p, fx) -> Iterator[Case]:
    if name == "tasks":  # a control: the unprivileged user can run vsl at all
        d = fx.folder()
        yield Case("permissions", name, "(control) as the unprivileged user", argv_for(name, p, fx, d, {}), "accept",
                   worker="user")
    for a in path_actions(p):
        arg, sel = a.type, selectors(a, p)
        d = fx.folder()
        if arg.role == "out":
            locked = d / "locked"
            locked.mkdir(mode=0o555)
            yield Case("permissions", name, f"{label(a)} in a folder that cannot be written in",
                       argv_for(name, p, fx, d, {**sel, a.dest: str(locked / _name_for(a, "x"))}), "refuse",
                       worker="user")
            continue
        path = fx.copy(a.dest if a.dest in fx.values else arg.kind, d, link=False)
        target = path / MANIFESTS[arg.kind] if path.is_dir() and arg.kind in MANIFESTS else path
        os.chmod(target, 0)
        yield Case("permissions", name, f"{label(a)} that cannot be read",
                   argv_for(name, p, fx, d, {**sel, a.dest: str(path)}), "refuse", keep=(), worker="user")


def _signals(name, p, fx) -> Iterator[Case]:
    for sig in ("SIGTERM", "SIGINT"):
        d = fx.folder()
        yield Case("signals", name, f"{sig} while it works", argv_for(name, p, fx, d, {}), "stop", keep=(str(d),),
                   signal=sig, timeout=120)


def _disk(name, p, fx) -> Iterator[Case]:
    d = fx.folder()
    writes = any(a.type.role != "in" for a in path_actions(p))  # a verb that only reads may well finish
    expect = "refuse" if writes else "either"
    yield Case("disk", name, "a file-size limit of 0", argv_for(name, p, fx, d, {}), expect, fsize=0)
    stage, over = {}, {}
    for a in path_actions(p):  # a folder the verb reads and writes in goes onto the full disk too
        if a.type.role == "inout":
            stage[a.dest] = str(fx.values[a.type.kind])
            over[a.dest] = f"@DISK@/{a.dest}"
    yield Case("disk", name, "a full disk (outputs and TMPDIR)", argv_for(name, p, fx, Path("@DISK@"), over), expect,
               fill=True, worker="disk", stage=stage)


GENERATORS = {"paths": _paths, "encodings": _encodings, "sizes": _sizes, "numbers": _numbers,
              "structure": _structure, "permissions": _permissions, "signals": _signals, "disk": _disk}


def cases(fx: Fixtures, classes: tuple[str, ...] = CLASSES) -> Iterator[Case]:
    """Every case of ``classes``, verb by verb, as the parser declares them."""
    for cls in classes:
        for name, p in verbs().items():
            yield from GENERATORS[cls](name, p, fx)

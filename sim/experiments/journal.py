"""A study's folder as it runs: ``study.json`` says what the study is, ``episodes.jsonl``
holds every finished episode, one JSON object a line, appended the moment it finishes.

An appended line is written in one ``write`` and flushed to disk, so a crash or a killed
process leaves at most one partial last line, which :func:`read_episodes` skips. Each
episode carries its ``key`` (:func:`episode_key`): a hash of what decides the episode (the
task file's text, mode, variant, seed, planner and settings), so that ``--resume`` runs
only the episodes whose key is not in the file yet.

One study at a time in a folder: :class:`StudyLock` holds an exclusive ``flock`` on
``study.lock`` while the study runs; a second study on the folder is refused in one line.
The kernel lets the lock go when the process ends, however it ends, so a killed study
leaves no lock behind (the file stays, unlocked, and says which process held it last).
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import os
from pathlib import Path
from typing import Any, Iterable

from vsl.errors import VslError
from vsl.io import atomic_write_json, make_folder
from vsl.paths import LIMITS, os_error, parse_json, read_json

EPISODES = "episodes.jsonl"
MANIFEST = "study.json"
LOCK = "study.lock"
FORMAT = "vsl-study/1"


_HELD: dict[str, list] = {}  # the locks this process holds: real path -> [descriptor, depth]


class StudyLock:
    """An exclusive lock on a study folder for as long as the study runs (see the module docstring);
    taken again by the process that holds it, it is the same lock."""

    def __init__(self, folder: Path):
        self.path = Path(folder) / LOCK
        self._key = ""

    def __enter__(self) -> "StudyLock":
        make_folder(self.path.parent)
        self._key = os.path.realpath(self.path)
        if self._key in _HELD:
            _HELD[self._key][1] += 1
            return self
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o666)
        except OSError as e:
            raise os_error(self.path, e, "lock") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            holder = os.pread(fd, 200, 0).decode("utf-8", "replace").strip() or "another process"
            os.close(fd)
            if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise VslError(f"{self.path.parent}: a study is running in this folder ({holder}); wait for it to "
                               "finish, or give another --out") from None
            raise os_error(self.path, e, "lock") from None
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"pid {os.getpid()}\n".encode(), 0)
        except OSError:
            pass  # (a full disk: the lock holds all the same, it only cannot say whose it is)
        _HELD[self._key] = [fd, 1]
        return self

    def __exit__(self, *exc) -> None:
        held = _HELD.get(self._key)
        if held is not None:
            held[1] -= 1
            if held[1] == 0:
                os.close(held[0])  # the lock goes with the descriptor
                del _HELD[self._key]


def episode_key(task_text: str, mode: str, variant: str, seed: int, planner: str | None,
                settings: dict[str, Any]) -> str:
    """A short stable hash of everything that decides an episode."""
    blob = json.dumps({"task": task_text, "mode": mode, "variant": variant, "seed": seed, "planner": planner,
                       "settings": settings}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode("utf-8")).hexdigest()[:20]


class EpisodeLog:
    """Appends episodes to ``folder/episodes.jsonl``, one line each, flushed to disk at once."""

    def __init__(self, folder: Path):
        self.path = Path(folder) / EPISODES
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._repair()
        try:
            self._file = open(self.path, "ab")
        except OSError as e:
            raise os_error(self.path, e, "append to") from None

    def _repair(self) -> None:
        """An earlier crash may have left a partial last line: end it, so that the next episode
        starts a line of its own (the reader skips the partial one)."""
        try:
            if self.path.exists() and self.path.stat().st_size:
                with open(self.path, "rb") as f:
                    f.seek(-1, os.SEEK_END)
                    last = f.read(1)
                if last != b"\n":
                    with open(self.path, "ab") as f:
                        f.write(b"\n")
        except OSError as e:
            raise os_error(self.path, e, "append to") from None

    def append(self, episode: dict) -> None:
        line = (json.dumps(episode, separators=(",", ":"), allow_nan=False) + "\n").encode("utf-8")
        fd = self._file.fileno()
        size = os.fstat(fd).st_size
        view = memoryview(line)
        try:
            while view:
                view = view[os.write(fd, view):]
            os.fsync(fd)
        except OSError as e:  # (a full disk) the part that was written is taken back
            try:
                os.ftruncate(fd, size)
            except OSError:
                pass  # a partial last line, which the reader skips
            raise os_error(self.path, e, "append an episode to") from None

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> "EpisodeLog":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def read_episodes(folder: Path) -> list[dict]:
    """Every whole episode in ``folder/episodes.jsonl`` in the order written (a line that is not
    a whole JSON object, as a crash leaves, is skipped); a later episode with the same key
    replaces an earlier one."""
    path = Path(folder) / EPISODES
    if not path.exists():
        return []
    by_key: dict[str, dict] = {}
    for line in _lines(path):
        try:
            e = parse_json(line.decode("utf-8"), str(path))
        except (VslError, UnicodeDecodeError):
            continue
        if isinstance(e, dict) and isinstance(e.get("key"), str):
            by_key.pop(e["key"], None)
            by_key[e["key"]] = e
    return list(by_key.values())


def _lines(path: Path):
    """The lines of ``path``, each of at most ``LIMITS["episode line"]`` bytes (a longer one is
    skipped as broken, without holding it in memory)."""
    limit = LIMITS["episode line"]
    if not path.is_file():
        raise VslError(f"{path}: not a regular file")
    try:
        with open(path, "rb") as f:
            while True:
                line = f.readline(limit + 1)
                if not line:
                    return
                if len(line) > limit and not line.endswith(b"\n"):
                    while line and not line.endswith(b"\n"):  # the rest of the too long line
                        line = f.readline(1 << 20)
                    continue
                yield line
    except OSError as e:
        raise os_error(path, e) from None


def write_manifest(folder: Path, manifest: dict) -> None:
    atomic_write_json(Path(folder) / MANIFEST, {"format": FORMAT, **manifest})


def read_manifest(folder: Path) -> dict:
    path = Path(folder) / MANIFEST
    if not path.exists():
        raise VslError(f"{folder}: no {MANIFEST} (not the folder of a study written by vsl compare --out)")
    try:
        data = read_json(path, "study manifest")
    except VslError as e:
        raise VslError(f"{e} (not a study manifest)") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise VslError(f"{path}: not a {FORMAT} study manifest")
    for key, kind in (("tasks", dict), ("seeds", int), ("variants", list), ("modes", list)):
        if not isinstance(data.get(key), kind) or isinstance(data.get(key), bool):
            raise VslError(f"{path}: {key}: missing or not a {kind.__name__} (not a study manifest)")
    for name, t in data["tasks"].items():
        if not isinstance(t, dict) or not all(isinstance(t.get(k), want) for k, want in
                                              (("source", str), ("text", str), ("capabilities", list))):
            raise VslError(f"{path}: tasks.{name}: expected its source, text and capabilities")
    return data


def merge_manifests(old: dict, new: dict) -> dict:
    """A resumed study's manifest: the new study's, with tasks of the old one kept (its
    episodes stay in the file) and the lists of both in order."""
    def union(a: Iterable, b: Iterable) -> list:
        return list(dict.fromkeys([*a, *b]))

    tasks = {**old.get("tasks", {}), **new["tasks"]}
    earlier = list(old.get("earlier_versions", []))
    if old.get("versions") and old["versions"] != new.get("versions"):  # resumed on other code or libraries
        earlier.append(old["versions"])
    return {**new, "tasks": tasks, **({"earlier_versions": earlier} if earlier else {}), "variants": union(old.get("variants", []), new["variants"]),
            "modes": union(old.get("modes", []), new["modes"]), "planners": union(old.get("planners", []), new["planners"]),
            "seeds": max(int(old.get("seeds", 0)), int(new["seeds"]))}


__all__ = ["EPISODES", "LOCK", "MANIFEST", "EpisodeLog", "StudyLock", "episode_key", "read_episodes", "read_manifest", "write_manifest",
           "merge_manifests"]

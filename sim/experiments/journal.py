"""A study's folder as it runs: ``study.json`` says what the study is, ``episodes.jsonl``
holds every finished episode, one JSON object a line, appended the moment it finishes.

An appended line is written in one ``write`` and flushed to disk, so a crash or a killed
process leaves at most one partial last line, which :func:`read_episodes` skips. Each
episode carries its ``key`` (:func:`episode_key`): a hash of what decides the episode (the
task file's text, mode, variant, seed, planner and settings), so that ``--resume`` runs
only the episodes whose key is not in the file yet.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any, Iterable

from vsl.errors import VslError
from vsl.io import atomic_write_json

EPISODES = "episodes.jsonl"
MANIFEST = "study.json"
FORMAT = "vsl-study/1"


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
        self._file = open(self.path, "a", encoding="utf-8")

    def _repair(self) -> None:
        """An earlier crash may have left a partial last line: end it, so that the next episode
        starts a line of its own (the reader skips the partial one)."""
        if self.path.exists() and self.path.stat().st_size:
            with open(self.path, "rb") as f:
                f.seek(-1, os.SEEK_END)
                last = f.read(1)
            if last != b"\n":
                with open(self.path, "ab") as f:
                    f.write(b"\n")

    def append(self, episode: dict) -> None:
        self._file.write(json.dumps(episode, separators=(",", ":"), allow_nan=False) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())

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
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            try:
                e = json.loads(line)
            except ValueError:
                continue
            if isinstance(e, dict) and isinstance(e.get("key"), str):
                by_key.pop(e["key"], None)
                by_key[e["key"]] = e
    return list(by_key.values())


def write_manifest(folder: Path, manifest: dict) -> None:
    atomic_write_json(Path(folder) / MANIFEST, {"format": FORMAT, **manifest})


def read_manifest(folder: Path) -> dict:
    path = Path(folder) / MANIFEST
    if not path.is_file():
        raise VslError(f"{folder}: no {MANIFEST} (not the folder of a study written by vsl compare --out)")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (ValueError, UnicodeDecodeError) as e:
        raise VslError(f"{path}: not a study manifest ({e})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise VslError(f"{path}: not a {FORMAT} study manifest")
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


__all__ = ["EPISODES", "MANIFEST", "EpisodeLog", "episode_key", "read_episodes", "read_manifest", "write_manifest",
           "merge_manifests"]

"""What made a record: the vsl version, the commit of the checkout it runs from (where there is
one), and the versions of Python and of every dependency.

Every run record (``vsl run --json``, each episode of a study) and every study manifest carries
:func:`provenance`, so that a figure can be traced to the code and libraries that gave it (OpenCV
is not pinned, and a new release changes what the pictures look like).
"""

from __future__ import annotations

import functools
import platform
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

#: the distributions whose versions a record keeps (installed or not)
DEPENDENCIES = ("numpy", "opencv-python-headless", "pybullet", "networkx", "unified-planning", "up-fast-downward",
                "up-pyperplan", "matplotlib", "ray")


def _version(dist: str) -> str | None:
    try:
        return version(dist)
    except PackageNotFoundError:
        return None


def checkout_commit(start: Path | None = None) -> str | None:
    """The commit checked out where the code lies (``None`` outside a git checkout), read from
    ``.git`` without running git; a work tree's ``.git`` file is followed to its folder."""
    here = (start or Path(__file__)).resolve()
    for folder in [here, *here.parents]:
        git = folder / ".git"
        if git.is_file():  # a linked work tree: "gitdir: PATH"
            text = git.read_text(encoding="utf-8", errors="replace").strip()
            if not text.startswith("gitdir:"):
                return None
            git = (folder / text.split(":", 1)[1].strip()).resolve()
        if git.is_dir():
            return _head(git)
    return None


def _head(git: Path) -> str | None:
    try:
        head = (git / "HEAD").read_text(encoding="utf-8").strip()
    except OSError:
        return None
    if not head.startswith("ref:"):
        return head or None
    ref = head.split(":", 1)[1].strip()
    common = git
    if (git / "commondir").is_file():  # a linked work tree keeps its refs in the main repository
        common = (git / (git / "commondir").read_text(encoding="utf-8").strip()).resolve()
    for where in (git, common):
        path = where / ref
        if path.is_file():
            return path.read_text(encoding="utf-8").strip() or None
    packed = common / "packed-refs"
    if packed.is_file():
        for line in packed.read_text(encoding="utf-8", errors="replace").splitlines():
            parts = line.split()
            if len(parts) == 2 and parts[1] == ref:
                return parts[0]
    return None


@functools.lru_cache(maxsize=1)
def provenance() -> dict:
    """``{"vsl": ..., "commit": ..., "python": ..., "platform": ..., "dependencies": {name: version}}``."""
    return {"vsl": _version("vsl") or "0+unknown", "commit": checkout_commit(),
            "python": platform.python_version(), "implementation": sys.implementation.name,
            "platform": platform.platform(terse=True),
            "dependencies": {d: _version(d) for d in DEPENDENCIES}}


__all__ = ["DEPENDENCIES", "checkout_commit", "provenance"]

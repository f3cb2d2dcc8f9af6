"""vsl: Visuospatial Skill Learning.

Perception and learning work on camera images and a calibration only; nothing in
this package reads simulator state (see ``DESIGN.md``).

The public API::

    learned = vsl.learn_folder("demo/")          # a demonstration folder -> LearnedTask
    learned.save("learned/"); vsl.LearnedTask.load("learned/")
    run = vsl.reproduce(world, vsl.DirectReplay(learned), learned.calibrator())

``world`` is anything that implements :class:`vsl.World` (``observe()`` and ``execute()``).
"""

from __future__ import annotations

import os
from importlib import import_module
from typing import TYPE_CHECKING, Any

from vsl.errors import VslError

# The API is imported when first used: a verb that needs none of it (vsl plan on PDDL files,
# vsl --help) does not load OpenCV, the learning and the executive (some 0.4 s of CPU).
_WHERE = {
    "Demonstration": "vsl.learning.demonstration", "load_demonstration": "vsl.learning.demonstration",
    "Policy": "vsl.execution.executive", "Run": "vsl.execution.executive", "Step": "vsl.execution.executive",
    "reproduce": "vsl.execution.executive", "PickPlace": "vsl.geometry", "Pose": "vsl.geometry",
    "LearnedTask": "vsl.learning.task", "learn": "vsl.learning.task", "DirectReplay": "vsl.execution.replay",
    "Settings": "vsl.settings", "ExecutionReport": "vsl.records", "Intrinsics": "vsl.records",
    "Snapshot": "vsl.records", "World": "vsl.execution.world",
}

if TYPE_CHECKING:
    from vsl.execution.executive import Policy, Run, Step, reproduce
    from vsl.execution.replay import DirectReplay
    from vsl.execution.world import World
    from vsl.geometry import PickPlace, Pose
    from vsl.learning.demonstration import Demonstration, load_demonstration
    from vsl.learning.task import LearnedTask, learn
    from vsl.records import ExecutionReport, Intrinsics, Snapshot
    from vsl.settings import Settings

    __version__: str


def _version() -> str:
    """The one version, pyproject.toml's, as installed."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("vsl")
    except PackageNotFoundError:  # run from a source tree that was never installed
        return "0+unknown"


def __getattr__(name: str) -> Any:
    if name == "__version__":
        value: Any = _version()
    elif name in _WHERE:
        value = getattr(import_module(_WHERE[name]), name)
    else:
        raise AttributeError(f"module 'vsl' has no attribute {name!r}")
    globals()[name] = value
    return value


def learn_folder(path: str | os.PathLike, settings: Settings | None = None) -> LearnedTask:
    """Learn every operation of the demonstration folder at ``path`` (images and ``demo.json``)."""
    from vsl.learning.demonstration import load_demonstration
    from vsl.learning.task import learn
    from vsl.settings import Settings

    return learn(load_demonstration(path), (settings or Settings()).learn)


__all__ = ["Demonstration", "DirectReplay", "ExecutionReport", "Intrinsics", "LearnedTask", "PickPlace", "Policy",
           "Pose", "Run", "Settings", "Snapshot", "Step", "VslError", "World", "__version__", "learn", "learn_folder",
           "load_demonstration", "reproduce"]

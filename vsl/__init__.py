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

from vsl.learning.demonstration import Demonstration, load_demonstration
from vsl.errors import VslError
from vsl.execution.executive import Policy, Run, Step, reproduce
from vsl.geometry import PickPlace, Pose
from vsl.learning.task import LearnedTask, learn
from vsl.execution.replay import DirectReplay
from vsl.settings import Settings
from vsl.records import ExecutionReport, Intrinsics, Snapshot
from vsl.execution.world import World

try:  # the one version, pyproject.toml's, as installed
    from importlib.metadata import PackageNotFoundError, version as _version

    __version__ = _version("vsl")
except PackageNotFoundError:  # run from a source tree that was never installed
    __version__ = "0+unknown"


def learn_folder(path: str | os.PathLike, settings: Settings | None = None) -> LearnedTask:
    """Learn every operation of the demonstration folder at ``path`` (images and ``demo.json``);
    a recording it names is cut into operations first, where it has not been
    (:func:`vsl.learning.filmed.prepare_demonstration`)."""
    from vsl.learning.filmed import prepare_demonstration

    return learn(prepare_demonstration(path)[0], (settings or Settings()).learn)


__all__ = ["Demonstration", "DirectReplay", "ExecutionReport", "Intrinsics", "LearnedTask", "PickPlace", "Policy",
           "Pose", "Run", "Settings", "Snapshot", "Step", "VslError", "World", "__version__", "learn", "learn_folder",
           "load_demonstration", "reproduce"]

"""What the robot can do with a world: look at it and act on it.

The simulator implements this protocol in ``sim``; a real robot would too. Learning
and reproduction use nothing else, so they never see simulator state.
"""

from __future__ import annotations

from typing import Protocol

from vsl.geometry import PickPlace
from vsl.records import ExecutionReport, Snapshot


class World(Protocol):
    """A tabletop the robot sees through one camera and acts on with one arm."""

    def observe(self) -> Snapshot:
        """Capture the current camera image (and depth, if any)."""
        ...

    def execute(self, command: PickPlace) -> ExecutionReport:
        """Pick at ``command.pick`` and place at ``command.place``; report failure, never raise for it."""
        ...


__all__ = ["ExecutionReport", "Snapshot", "World"]

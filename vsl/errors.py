"""The project's one exception type.

Every error a user can hit (a bad file, a degenerate calibration, an object that
cannot be found, an unsolvable problem, a planner time-out) is a :class:`VslError`
whose message names the culprit: the file, the key, the operation or the object.
The command line prints the message on one line and exits non-zero.
"""

from __future__ import annotations


class VslError(Exception):
    """Root of every error the project raises on purpose."""


class UsageError(VslError):
    """A bad option or value for what was asked (an unknown variant, planner or mode): the command
    line says it on one line and exits 2, as for any other usage error."""


class CalibrationError(VslError):
    """The image-to-table calibration cannot be computed or is degenerate."""


class DemonstrationError(VslError):
    """A demonstration folder or its ``demo.json`` is missing, corrupt or inconsistent."""


class TaskFileError(VslError):
    """A task file is malformed: the message names the file, the key and what is wrong."""

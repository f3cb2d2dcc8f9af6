"""A working directory of one's own for a planner run."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def own_folder() -> Iterator[None]:
    """Run in a working directory of one's own, removed afterwards. Fast Downward's translator
    writes the task it hands the search to ``output.sas`` in the working directory: planners
    run side by side in one folder (a study's workers) read each other's tasks, and come back
    with another problem's plan or a proof that theirs has none. (It changes the process's
    directory while it lasts: planning here is not for threads that rely on theirs.)"""
    here = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="vsl-plan-") as folder:
        os.chdir(folder)
        try:
            yield
        finally:
            os.chdir(here)

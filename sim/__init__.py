"""The simulated tabletop: PyBullet physics, camera, arm, procedural looks, tasks, tutor and scoring.

The only package that imports ``pybullet``. It implements :class:`vsl.execution.world.World`.
Importing it changes nothing process-wide; a process that runs episodes tunes itself with
:func:`sim.process.tune_for_episodes` where it starts (the command line's simulator verbs, a
study's workers).
"""

import os as _os


def _import_pybullet_quietly() -> None:
    """Import pybullet once with its build-time banner (written to stderr by its C code) kept
    off the terminal, so that what the command line says stays what it means to say."""
    try:
        saved = _os.dup(2)
    except OSError:  # no usable stderr descriptor: import as it is
        __import__("pybullet")
        return
    try:
        with open(_os.devnull, "w") as null:
            _os.dup2(null.fileno(), 2)
            __import__("pybullet")
    finally:
        _os.dup2(saved, 2)
        _os.close(saved)


_import_pybullet_quietly()

"""The ``vsl`` command line: one package, one entry point (:func:`main`), also ``python -m vsl``.

The composition root: the only part of ``vsl`` that wires the simulator (``sim``) and the
symbolic bridge (``symbolic``) in.
"""

from __future__ import annotations

from vsl.cli.main import main

__all__ = ["main"]

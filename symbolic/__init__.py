"""The symbolic bridge: observations to PDDL, planning, grounding and replanning.

The public API: :func:`build_model` lifts a learned task into a typed symbolic model,
:func:`pddl_for_image` writes its domain and the problem perceived in an image, and
:class:`PlannedPolicy` reproduces it by planning, driven by :func:`vsl.reproduce`.

They are imported when first used, so that planning on PDDL files alone (``vsl plan``)
loads nothing of perception or learning.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

_WHERE = {"PddlTexts": "symbolic.api", "pddl_for_image": "symbolic.api", "SymbolicModel": "symbolic.learn",
          "build_model": "symbolic.learn", "PlannedPolicy": "symbolic.policy"}

__all__ = ["PddlTexts", "PlannedPolicy", "SymbolicModel", "build_model", "pddl_for_image"]

if TYPE_CHECKING:
    from symbolic.api import PddlTexts, pddl_for_image
    from symbolic.learn import SymbolicModel, build_model
    from symbolic.policy import PlannedPolicy


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module 'symbolic' has no attribute {name!r}")
    value = getattr(import_module(_WHERE[name]), name)
    globals()[name] = value
    return value

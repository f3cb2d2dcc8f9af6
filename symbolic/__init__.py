"""The symbolic bridge: observations to PDDL, planning, grounding and replanning.

The public API: :func:`build_model` lifts a learned task into a typed symbolic model,
:func:`pddl_for_image` writes its domain and the problem perceived in an image, and
:class:`PlannedPolicy` reproduces it by planning, driven by :func:`vsl.reproduce`.
"""

from symbolic.api import PddlTexts, pddl_for_image
from symbolic.learn import SymbolicModel, build_model
from symbolic.policy import PlannedPolicy

__all__ = ["PddlTexts", "PlannedPolicy", "SymbolicModel", "build_model", "pddl_for_image"]

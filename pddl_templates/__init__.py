"""PDDL skeletons that learned types, predicates and schemas are filled into.

Read them with :func:`template_text`, never by a path relative to the working directory.
"""

from importlib import resources


def template_text(name: str) -> str:
    """Return the text of the template ``name`` (e.g. ``"domain.pddl"``)."""
    return resources.files(__name__).joinpath(name).read_text(encoding="utf-8")

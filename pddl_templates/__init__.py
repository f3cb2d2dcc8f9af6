"""PDDL skeletons that learned types, predicates and schemas are filled into.

Read them with :func:`template_text` (or :func:`template_source`, which also says
where the text came from), never by a path relative to the working directory.
``domain.pddl`` has the placeholders ``{domain_name}``, ``{types}``,
``{predicates}`` and ``{actions}``; ``problem.pddl`` has ``{problem_name}``,
``{domain_name}``, ``{objects}``, ``{init}`` and ``{goal}``.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

NAMES = ("domain.pddl", "problem.pddl")


def template_text(name: str) -> str:
    """Return the text of the template ``name`` (e.g. ``"domain.pddl"``)."""
    return resources.files(__name__).joinpath(name).read_text(encoding="utf-8")


def template_source(name: str, path: str | os.PathLike[str] | None = None) -> tuple[str, str]:
    """``(text, where)`` of template ``name``, or of the file ``path`` standing in for it.

    ``where`` is the file to name in error messages. A missing ``path`` raises
    :class:`FileNotFoundError`.
    """
    if path is not None:
        p = Path(path)
        return p.read_text(encoding="utf-8"), str(p)
    return template_text(name), str(resources.files(__name__).joinpath(name))

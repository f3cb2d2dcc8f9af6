"""PDDL text from the model records (through the templates in ``pddl_templates``) and back.

:func:`domain_text` / :func:`problem_text` fill the templates; :func:`write_pddl`
writes both files atomically. Reading the files back (:func:`read_pddl`,
:func:`read_model`, :func:`to_model`, in :mod:`symbolic.pddl_read`, and importable from
here) gives the same records, so a round trip can be compared field by field.

The bridge's own models are typed STRIPS and fill the templates as they are. A model
read from someone else's PDDL may also have constants, equalities and negative
preconditions or goals: :func:`domain_text` then adds a ``(:constants ...)`` section
before ``(:predicates`` and the requirements these need to the template's
``(:requirements ...)``.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Sequence
from pathlib import Path

import pddl_templates
from symbolic.model import EQUALS, ROOT_TYPE, Atom, Domain, PddlError, Problem, Schema, check_problem
from symbolic.pddl_read import (
    UNSUPPORTED,
    blank_comments,
    domain_name_of,
    read_model,
    read_model_up,
    read_pddl,
    read_task,
    to_model,
)

__all__ = [
    "PLACEHOLDERS", "UNSUPPORTED", "check_template", "domain_name_of", "domain_text", "problem_text", "read_model",
    "read_model_up", "read_pddl", "read_task", "to_model", "write_pddl",
]

PathLike = str | os.PathLike[str]

PLACEHOLDERS: dict[str, tuple[str, ...]] = {
    "domain.pddl": ("domain_name", "types", "predicates", "actions"),
    "problem.pddl": ("problem_name", "domain_name", "objects", "init", "goal"),
}
_PLACEHOLDER = re.compile(r"\{([A-Za-z_][A-Za-z0-9_]*)\}")
_EMPTY_SECTION = re.compile(r"\(\s*:(?:types|predicates|objects)\s*\)")


# -- templates ---------------------------------------------------------------------


def check_template(name: str, text: str, where: str) -> None:
    """Raise :class:`PddlError` (naming ``where`` and the line) unless ``text`` is a usable template ``name``.

    A usable template has balanced parentheses outside comments, every placeholder
    of its kind at least once and no other, and no placeholder inside a comment.
    A placeholder filled with several lines (``{types}``, ``{init}``, ...) indents
    every line after the first like the line the placeholder is on.
    """
    wanted = PLACEHOLDERS[name]
    found: set[str] = set()
    stack: list[int] = []  # line of each open parenthesis
    closed: tuple[int, int] | None = None  # (line, line opened) where the outermost form closed
    for number, line in enumerate(text.splitlines(), start=1):
        code, _, comment = line.partition(";")
        for match in _PLACEHOLDER.finditer(comment):
            raise PddlError(f"{where}, line {number}: placeholder {{{match[1]}}} is inside a comment")
        for match in _PLACEHOLDER.finditer(code):
            key = match[1]
            if key not in wanted:
                known = ", ".join("{" + k + "}" for k in wanted)
                raise PddlError(f"{where}, line {number}: unknown placeholder {{{key}}} (this template takes {known})")
            found.add(key)
        for char in code:
            if not stack and closed is not None and not char.isspace():
                close_line, open_line = closed
                raise PddlError(
                    f"{where}, line {close_line}: ')' closes the '(' of line {open_line} too early, "
                    f"text follows on line {number} (unbalanced parentheses)"
                )
            if char == "(":
                stack.append(number)
            elif char == ")":
                if not stack:
                    raise PddlError(f"{where}, line {number}: ')' closes nothing (unbalanced parentheses)")
                opened = stack.pop()
                if not stack:
                    closed = (number, opened)
    if stack:
        raise PddlError(f"{where}, line {stack[-1]}: '(' is never closed (unbalanced parentheses)")
    missing = [k for k in wanted if k not in found]
    if missing:
        raise PddlError(
            f"{where}: placeholder(s) {', '.join('{' + k + '}' for k in missing)} missing from the template"
        )


def _fill(name: str, values: dict[str, str], template: PathLike | None) -> str:
    try:
        text, where = pddl_templates.template_source(name, template)
    except OSError as exc:
        raise PddlError(f"{template}: cannot read the {name} template: {exc.strerror or exc}") from exc
    check_template(name, text, where)
    out: list[str] = []
    for line in text.splitlines():
        code = line.split(";", 1)[0].rstrip()  # a template's comments are for its editors, not for the files
        if not code.strip():
            if not line.strip():
                out.append("")
            continue
        line = code
        indent = line[: len(line) - len(line.lstrip())]

        def replace(match: re.Match[str]) -> str:
            return values[match[1]].replace("\n", "\n" + indent)

        out.append(_PLACEHOLDER.sub(replace, line))
    # Sections PDDL allows to leave out but some readers refuse empty, e.g. "(:types )".
    text = _EMPTY_SECTION.sub("", "\n".join(out))
    return "\n".join(ln for ln in text.splitlines() if ln.strip() or not ln).strip("\n") + "\n"


# -- emission ------------------------------------------------------------------------


def _atom(atom: Atom) -> str:
    return "(" + " ".join(atom) + ")"


def _typed(params: Sequence[tuple[str, str]]) -> str:
    return " ".join(f"{v} - {t}" for v, t in params)


def _conjunction(atoms: Iterable[Atom], negated: Iterable[Atom] = ()) -> str:
    parts = [_atom(a) for a in sorted(atoms)] + [f"(not {_atom(a)})" for a in sorted(negated)]
    return "(and " + " ".join(parts) + ")" if parts else "(and)"


def _grouped(pairs: Iterable[tuple[str, str | None]]) -> str:
    """One line per run of consecutive names of the same type (parent, for types), in order: ``a b - t``."""
    lines: list[str] = []
    run: list[str] = []
    kind: str | None = None
    for name, of in pairs:
        if run and of != kind:
            lines.append(f"{' '.join(run)} - {kind or ROOT_TYPE}")
            run = []
        run.append(name)
        kind = of
    if run:
        lines.append(f"{' '.join(run)} - {kind or ROOT_TYPE}")
    return "\n".join(lines)


def _schema_text(schema: Schema) -> str:
    return "\n".join(
        (
            f"(:action {schema.name}",
            f"  :parameters ({_typed(schema.params)})",
            f"  :precondition {_conjunction(schema.pre, schema.neg)}",
            f"  :effect {_conjunction(schema.add, schema.delete)})",
        )
    )


def _beyond_the_bridge(text: str, domain: Domain, negative_goals: bool, where: str) -> str:
    """``text`` with the domain's constants and the requirements of its negations and equalities added."""
    code = blank_comments(text)  # the same offsets as text, comments blanked
    negated = [a for s in domain.schemas for a in s.neg]
    needs = [":negative-preconditions"] if negative_goals or any(a[0] != EQUALS for a in negated) else []
    needs += [":equality"] if any(a[0] == EQUALS for s in domain.schemas for a in s.pre | s.neg) else []
    found = re.search(r"\(\s*:requirements\b[^()]*\)", code)
    missing = [r for r in needs if found and r not in found[0].split()]
    if found and missing:
        text = text[: found.end() - 1].rstrip() + " " + " ".join(missing) + text[found.end() - 1 :]
        code = blank_comments(text)
    if not domain.constants:
        return text
    found = re.search(r"\(\s*:predicates\b", code)
    if found is None:
        raise PddlError(f"{where}: the domain has constants, but the template has no '(:predicates' to put them before")
    start = text.rfind("\n", 0, found.start()) + 1
    indent = text[start : found.start()]
    if indent.strip():  # text before (:predicates on its line: the constants go on a line of their own
        text, start, indent = text[: found.start()] + "\n" + text[found.start() :], found.start() + 1, ""
    block = _grouped(domain.constants).replace("\n", "\n" + indent + "  ")
    return text[:start] + f"{indent}(:constants\n{indent}  {block})\n" + text[start:]


def domain_text(domain: Domain, template: PathLike | None = None, *, negative_goals: bool = False) -> str:
    """The PDDL domain for ``domain``, filled into ``pddl_templates/domain.pddl`` (or ``template``).

    ``negative_goals`` says that a problem of the domain has negative goals (they need a requirement).
    """
    values = {
        "domain_name": domain.name,
        "types": _grouped(domain.types),
        "predicates": "\n".join(f"({p.name}{' ' if p.params else ''}{_typed(p.params)})" for p in domain.predicates),
        "actions": "\n\n".join(_schema_text(s) for s in domain.schemas),
    }
    text = _fill("domain.pddl", values, template)
    return _beyond_the_bridge(text, domain, negative_goals, str(template or "the domain template"))


def problem_text(problem: Problem, template: PathLike | None = None, domain: Domain | None = None) -> str:
    """The PDDL problem for ``problem``, filled into ``pddl_templates/problem.pddl`` (or ``template``).

    Objects are listed one per line in declaration order, leaving out ``domain``'s constants
    (the domain file declares them); atoms are sorted, negative goals after the positive ones.
    """
    constants = set(domain.constants) if domain is not None else set()
    goal = [_atom(a) for a in sorted(problem.goal)] + [f"(not {_atom(a)})" for a in sorted(problem.neg_goal)]
    values = {
        "problem_name": problem.name,
        "domain_name": problem.domain,
        "objects": "\n".join(f"{o} - {t}" for o, t in problem.objects if (o, t) not in constants),
        "init": "\n".join(_atom(a) for a in sorted(problem.init)),
        "goal": "\n".join(goal),
    }
    return _fill("problem.pddl", values, template)


def write_pddl(
    folder: PathLike,
    domain: Domain,
    problem: Problem,
    *,
    domain_template: PathLike | None = None,
    problem_template: PathLike | None = None,
) -> tuple[Path, Path]:
    """Write ``folder/domain.pddl`` and ``folder/problem.pddl`` together, atomically; return both paths."""
    check_problem(domain, problem)
    folder = Path(folder)
    texts = (domain_text(domain, domain_template, negative_goals=bool(problem.neg_goal)),
             problem_text(problem, problem_template, domain))
    paths = (folder / "domain.pddl", folder / "problem.pddl")
    from vsl.io import atomic_write_texts  # (OpenCV comes with it: not imported to read or plan)

    atomic_write_texts(dict(zip(paths, texts)))  # both or neither: never a new domain beside an old problem
    return paths

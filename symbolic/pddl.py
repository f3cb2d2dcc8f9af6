"""PDDL text from the model records (through the templates in ``pddl_templates``) and back.

:func:`domain_text` / :func:`problem_text` fill the templates; :func:`write_pddl`
writes both files atomically; :func:`read_pddl` reads the *files* with
unified-planning's PDDL reader (what is on disk is what is planned) and
:func:`to_model` turns the unified-planning problem back into :class:`Domain` and
:class:`Problem` records, so a round trip can be compared field by field.

Things to know about unified-planning's reading of PDDL: it lower-cases everything,
drops the ``?`` of variables (:func:`to_model` puts it back), forgets the domain
name (the problem keeps only the problem name; :func:`read_model` recovers the
domain name from the file) and, if any parameter is typed ``object``, declares an
explicit ``object`` type above the root types (:func:`to_model` removes it again).
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import pddl_templates
from symbolic.model import (
    ROOT_TYPE,
    Atom,
    Domain,
    ModelError,
    PddlError,
    Predicate,
    Problem,
    Schema,
    check_problem,
)
from vsl.io import atomic_write_texts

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
        indent = line[: len(line) - len(line.lstrip())]

        def replace(match: re.Match[str]) -> str:
            return values[match[1]].replace("\n", "\n" + indent)

        out.append(_PLACEHOLDER.sub(replace, line))
    # Sections PDDL allows to leave out but some readers refuse empty, e.g. "(:types )".
    text = _EMPTY_SECTION.sub("", "\n".join(out))
    return "\n".join(ln for ln in text.splitlines() if ln.strip() or not ln) + "\n"


# -- emission ------------------------------------------------------------------------


def _atom(atom: Atom) -> str:
    return "(" + " ".join(atom) + ")"


def _typed(params: Sequence[tuple[str, str]]) -> str:
    return " ".join(f"{v} - {t}" for v, t in params)


def _conjunction(atoms: Iterable[Atom], negated: Iterable[Atom] = ()) -> str:
    parts = [_atom(a) for a in sorted(atoms)] + [f"(not {_atom(a)})" for a in sorted(negated)]
    return "(and " + " ".join(parts) + ")" if parts else "(and)"


def _types_block(domain: Domain) -> str:
    """One line per run of consecutive types with the same parent, in declaration order."""
    lines: list[str] = []
    run: list[str] = []
    parent: str | None = None
    for typ, par in domain.types:
        if run and par != parent:
            lines.append(f"{' '.join(run)} - {parent or ROOT_TYPE}")
            run = []
        run.append(typ)
        parent = par
    if run:
        lines.append(f"{' '.join(run)} - {parent or ROOT_TYPE}")
    return "\n".join(lines)


def _schema_text(schema: Schema) -> str:
    return "\n".join(
        (
            f"(:action {schema.name}",
            f"  :parameters ({_typed(schema.params)})",
            f"  :precondition {_conjunction(schema.pre)}",
            f"  :effect {_conjunction(schema.add, schema.delete)})",
        )
    )


def domain_text(domain: Domain, template: PathLike | None = None) -> str:
    """The PDDL domain for ``domain``, filled into ``pddl_templates/domain.pddl`` (or ``template``)."""
    values = {
        "domain_name": domain.name,
        "types": _types_block(domain),
        "predicates": "\n".join(f"({p.name}{' ' if p.params else ''}{_typed(p.params)})" for p in domain.predicates),
        "actions": "\n\n".join(_schema_text(s) for s in domain.schemas),
    }
    return _fill("domain.pddl", values, template)


def problem_text(problem: Problem, template: PathLike | None = None) -> str:
    """The PDDL problem for ``problem``, filled into ``pddl_templates/problem.pddl`` (or ``template``).

    Objects are listed one per line in declaration order, atoms sorted.
    """
    values = {
        "problem_name": problem.name,
        "domain_name": problem.domain,
        "objects": "\n".join(f"{o} - {t}" for o, t in problem.objects),
        "init": "\n".join(_atom(a) for a in sorted(problem.init)),
        "goal": "\n".join(_atom(a) for a in sorted(problem.goal)),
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
    texts = (domain_text(domain, domain_template), problem_text(problem, problem_template))
    paths = (folder / "domain.pddl", folder / "problem.pddl")
    atomic_write_texts(dict(zip(paths, texts)))  # both or neither: never a new domain beside an old problem
    return paths


# -- reading -------------------------------------------------------------------------


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def read_pddl(domain_path: PathLike, problem_path: PathLike) -> Any:
    """Read the two PDDL files with unified-planning's ``PDDLReader``; return its ``Problem``.

    A file that is missing or that unified-planning cannot parse raises
    :class:`PddlError` naming the file and unified-planning's message on one line.
    """
    from unified_planning.io import PDDLReader

    for path in (domain_path, problem_path):
        if not Path(path).is_file():
            raise PddlError(f"{path}: PDDL file is missing")
    for path in (domain_path, problem_path):
        _refuse_unsupported(Path(path))
    named, defined = _problem_domain_of(problem_path), domain_name_of(domain_path)
    if named is not None and named != defined:
        raise PddlError(f"{problem_path}: the problem is for domain {named!r}, but {domain_path} defines {defined!r}")
    reader = PDDLReader()
    try:
        return reader.parse_problem(str(domain_path), str(problem_path))
    except Exception as exc:  # unified-planning raises pyparsing, SyntaxError, UP* and KeyError alike
        culprit = problem_path
        try:
            PDDLReader().parse_problem(str(domain_path))
        except Exception as domain_exc:
            culprit, exc = domain_path, domain_exc
        raise PddlError(f"{culprit}: unified-planning cannot read it: {_one_line(exc)}") from exc


#: PDDL beyond STRIPS with typing that this project cannot plan or check, as (pattern, what it is).
UNSUPPORTED = (
    (r"\(\s*either\b", "'either' types"),
    (r"\(\s*when\b", "conditional effects ('when')"),
    (r":functions\b", "numeric fluents (':functions')"),
    (r"\(\s*(increase|decrease|assign|scale-up|scale-down)\b", "numeric effects"),
    (r":durative-action\b", "durative actions"),
    (r":derived\b", "derived predicates"),
    (r"\(\s*(forall|exists)\b", "quantified conditions ('forall', 'exists')"),
    (r"\(\s*(or|imply)\b", "disjunctive conditions ('or', 'imply')"),
    (r":(constraints|preferences)\b", "constraints and preferences"),
)


def _refuse_unsupported(path: Path) -> None:
    """One line naming the first construct beyond typed STRIPS in ``path``, with its line."""
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError):
        return  # the reader says what is wrong with the file
    for number, line in enumerate(text.splitlines(), 1):
        code = line.split(";", 1)[0].lower()
        for pattern, what in UNSUPPORTED:
            if re.search(pattern, code):
                raise PddlError(f"{path}:{number}: {what} are not supported (only STRIPS, typed or untyped)")


def domain_name_of(domain_path: PathLike) -> str:
    """The name in ``(define (domain NAME) ...)`` of a PDDL domain file, lower-cased."""
    try:
        text = Path(domain_path).read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as e:
        raise PddlError(f"{domain_path}: not UTF-8 text (byte {e.start})") from None
    except OSError as e:
        raise PddlError(f"{domain_path}: cannot read it: {e.strerror}") from None
    text = re.sub(r";[^\n]*", "", text)
    match = re.search(r"\(\s*define\s*\(\s*domain\s+([^\s()]+)", text, re.IGNORECASE)
    if match is None:
        raise PddlError(f"{domain_path}: no '(define (domain NAME)' found")
    return match[1].lower()


def _problem_domain_of(problem_path: PathLike) -> str | None:
    """The name in a problem file's ``(:domain NAME)``, lower-cased (None if it names none)."""
    try:
        text = Path(problem_path).read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError):
        return None  # the reader says what is wrong with the file
    match = re.search(r"\(\s*:domain\s+([^\s()]+)", re.sub(r";[^\n]*", "", text), re.IGNORECASE)
    return match[1].lower() if match else None


def read_model(domain_path: PathLike, problem_path: PathLike) -> tuple[Domain, Problem]:
    """:func:`read_pddl` then :func:`to_model`, keeping the domain's name from the file."""
    return to_model(read_pddl(domain_path, problem_path), domain_name=domain_name_of(domain_path))


def _conjuncts(node: Any, where: str) -> list[Any]:
    if node.is_and():
        out: list[Any] = []
        for arg in node.args:
            out.extend(_conjuncts(arg, where))
        return out
    if node.is_true():
        return []
    if node.is_fluent_exp():
        return [node]
    raise ModelError(f"{where}: {node} is not a conjunction of atoms (only STRIPS is supported)")


def _atom_of(node: Any, where: str, *, lifted: bool) -> Atom:
    args: list[str] = []
    for arg in node.args:
        if lifted and arg.is_parameter_exp():
            args.append("?" + arg.parameter().name)
        elif not lifted and arg.is_object_exp():
            args.append(arg.object().name)
        else:
            kind = "constant" if arg.is_object_exp() else "expression"
            raise ModelError(f"{where}: {node} uses the {kind} {arg}; only parameters are supported")
    return (node.fluent().name, *args)


def _type_name(t: Any, where: str) -> str:
    if not t.is_user_type():
        raise ModelError(f"{where}: type {t} is not a PDDL object type")
    return str(t.name)


def to_model(up_problem: Any, domain_name: str | None = None) -> tuple[Domain, Problem]:
    """Convert a unified-planning STRIPS problem with typing back into model records.

    unified-planning does not keep the domain name; pass ``domain_name`` (or use
    :func:`read_model`), otherwise ``<problem name>-domain`` is used. Anything beyond
    typed STRIPS (numeric fluents, negative or disjunctive conditions, conditional
    effects, constants in actions) is a :class:`ModelError`.
    """
    from unified_planning.model import InstantaneousAction

    name = up_problem.name
    types: list[tuple[str, str | None]] = []
    for t in up_problem.user_types:
        tname = _type_name(t, f"problem {name}")
        if tname == ROOT_TYPE:
            continue
        father = t.father
        parent = None if father is None or father.name == ROOT_TYPE else str(father.name)
        types.append((tname, parent))
    predicates: list[Predicate] = []
    for fluent in up_problem.fluents:
        where = f"predicate {fluent.name}"
        if not fluent.type.is_bool_type():
            raise ModelError(f"{where}: only boolean fluents (predicates) are supported")
        params = tuple(("?" + p.name, _type_name(p.type, where)) for p in fluent.signature)
        predicates.append(Predicate(fluent.name, params))
    schemas: list[Schema] = []
    for action in up_problem.actions:
        where = f"action {action.name}"
        if not isinstance(action, InstantaneousAction):
            raise ModelError(f"{where}: only instantaneous actions are supported")
        params = tuple(("?" + p.name, _type_name(p.type, where)) for p in action.parameters)
        pre = frozenset(
            _atom_of(n, where, lifted=True) for c in action.preconditions for n in _conjuncts(c, where)
        )
        add: set[Atom] = set()
        delete: set[Atom] = set()
        for effect in action.effects:
            if effect.is_conditional() or not effect.is_assignment() or not effect.value.is_bool_constant():
                raise ModelError(f"{where}: effect {effect} is not a plain add or delete")
            atom = _atom_of(effect.fluent, where, lifted=True)
            (add if effect.value.bool_constant_value() else delete).add(atom)
        schemas.append(Schema(action.name, params, pre, frozenset(add), frozenset(delete)))
    dname = domain_name if domain_name is not None else f"{name}-domain"
    domain = Domain(dname, tuple(types), tuple(predicates), tuple(schemas))

    objects = tuple((o.name, _type_name(o.type, f"object {o.name}")) for o in up_problem.all_objects)
    init: set[Atom] = set()
    for fexp, value in up_problem.explicit_initial_values.items():
        if not value.is_bool_constant():
            raise ModelError(f"problem {name}: initial value {fexp} := {value} is not true or false")
        if value.bool_constant_value():
            init.add(_atom_of(fexp, f"problem {name}: init", lifted=False))
    goal = frozenset(
        _atom_of(n, f"problem {name}: goal", lifted=False)
        for g in up_problem.goals
        for n in _conjuncts(g, f"problem {name}: goal")
    )
    problem = Problem(name, dname, objects, frozenset(init), goal)
    check_problem(domain, problem)
    return domain, problem

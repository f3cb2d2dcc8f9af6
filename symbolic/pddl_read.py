"""Reading PDDL files: unified-planning's reader, then back into the model records.

:func:`read_pddl` reads the *files* with unified-planning's PDDL reader (what is on disk is
what is planned), after refusing in one line (``FILE:LINE: ...``) any construct beyond
STRIPS that this project cannot plan or check (:data:`UNSUPPORTED`). :func:`to_model`
turns the unified-planning problem back into :class:`Domain` and :class:`Problem`
records; :func:`read_task` does both for a pair of files and names the file of any
element the records refuse.

What is read: STRIPS, typed or untyped, with constants, equality (``(= ?a ?b)``,
``(not (= ?a ?b))``) and negative preconditions and goals (``(not (p ...))``), whatever
the names (``at`` included). Things to know about unified-planning's reading of PDDL: it
lower-cases everything, drops the ``?`` of variables (:func:`to_model` puts it back),
forgets the domain name and which objects were the domain's constants (both are read
from the domain file), and, if any parameter is typed ``object``, declares an explicit
``object`` type above the root types (:func:`to_model` removes it again).
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from symbolic.model import (
    EQUALS,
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

PathLike = str | os.PathLike[str]

_END = r"(?![\w-])"  # the end of a PDDL word: "-" belongs to names, so r"\b" would end "not" in "not-made"

#: PDDL beyond STRIPS that this project cannot plan or check, as (pattern, what it is).
UNSUPPORTED = tuple((pattern + _END, what) for pattern, what in (
    (r"\(\s*when", "conditional effects ('when')"),
    (r":functions", "numeric fluents (':functions')"),
    (r"\(\s*(increase|decrease|assign|scale-up|scale-down)", "numeric effects"),
    (r":durative-action", "durative actions"),
    (r":derived", "derived predicates"),
    (r"\(\s*not\s*\(\s*(and|or|not|imply|forall|exists|when)", "negated compound conditions ('not' around 'and', "
     "'or', ...)"),
    (r"\(\s*(forall|exists)", "quantified conditions ('forall', 'exists')"),
    (r"\(\s*(or|imply)", "disjunctive conditions ('or', 'imply')"),
    (r":(constraints|preferences)", "constraints and preferences"),
))
#: What unified-planning's reader is not given (the project's own reader compiles it away).
UP_UNSUPPORTED = UNSUPPORTED + ((r"\(\s*either" + _END, "'either' types"),)
#: Patterns that only matter in problem files.
UNSUPPORTED_IN_PROBLEMS = ((r"\(\s*=(?=[\s(])", "equalities in a problem ('=' in a goal, or numeric values)"),)


def blank_comments(text: str) -> str:
    """``text`` lower-cased with its comments blanked out (same length, same line numbers)."""
    return re.sub(r";[^\n]*", lambda m: " " * len(m[0]), text).lower()


def _refuse_unsupported(path: Path, patterns: Iterable[tuple[str, str]] = UNSUPPORTED) -> None:
    """One line naming the first construct of ``patterns`` in ``path``, with its line."""
    try:
        code = blank_comments(path.read_text(encoding="utf-8-sig"))
    except (OSError, UnicodeDecodeError):
        return  # the reader says what is wrong with the file
    found = [(m.start(), what) for pattern, what in patterns if (m := re.search(pattern, code))]
    if found:
        start, what = min(found)
        line = code.count("\n", 0, start) + 1
        raise PddlError(f"{path}:{line}: {what} are not supported (only STRIPS, typed or untyped, with constants, "
                        "'either' types, equality and negative preconditions)")


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def read_pddl(domain_path: PathLike, problem_path: PathLike) -> Any:
    """Read the two PDDL files with unified-planning's ``PDDLReader``; return its ``Problem``.

    A file that is missing, that uses a construct of :data:`UNSUPPORTED` or that
    unified-planning cannot parse raises :class:`PddlError` naming the file (and the line
    of the construct, or unified-planning's message on one line).
    """
    from unified_planning.io import PDDLReader

    for path in (domain_path, problem_path):
        if not Path(path).is_file():
            raise PddlError(f"{path}: PDDL file is missing")
    _refuse_unsupported(Path(domain_path), UP_UNSUPPORTED)
    _refuse_unsupported(Path(problem_path), UP_UNSUPPORTED + UNSUPPORTED_IN_PROBLEMS)
    named, defined = _problem_domain_of(problem_path), domain_name_of(domain_path)
    if named is not None and named != defined:
        raise PddlError(f"{problem_path}: the problem is for domain {named!r}, but {domain_path} defines {defined!r}")
    reader = PDDLReader()
    try:
        return reader.parse_problem(str(domain_path), str(problem_path))
    except Exception as problem_exc:  # unified-planning raises pyparsing, SyntaxError, UP* and KeyError alike
        culprit, exc = problem_path, problem_exc
        try:
            PDDLReader().parse_problem(str(domain_path))
        except Exception as domain_exc:
            culprit, exc = domain_path, domain_exc
        line = re.search(r"\bline:(\d+)", str(exc))  # pyparsing says where it stopped
        raise PddlError(f"{culprit}{':' + line[1] if line else ''}: unified-planning cannot read it: {_one_line(exc)}") from exc


def _text(path: PathLike) -> str:
    try:
        return Path(path).read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as e:
        raise PddlError(f"{path}: not UTF-8 text (byte {e.start})") from None
    except OSError as e:
        raise PddlError(f"{path}: cannot read it: {e.strerror}") from None


def domain_name_of(domain_path: PathLike) -> str:
    """The name in ``(define (domain NAME) ...)`` of a PDDL domain file, lower-cased."""
    match = re.search(r"\(\s*define\s*\(\s*domain\s+([^\s()]+)", blank_comments(_text(domain_path)))
    if match is None:
        raise PddlError(f"{domain_path}: no '(define (domain NAME)' found")
    return match[1]


def constants_of(domain_path: PathLike) -> tuple[str, ...]:
    """The names a domain file declares in ``(:constants ...)``, lower-cased, in order."""
    match = re.search(r"\(\s*:constants\b([^()]*)\)", blank_comments(_text(domain_path)))
    words = match[1].split() if match else []
    return tuple(w for i, w in enumerate(words) if w != "-" and (i == 0 or words[i - 1] != "-"))


def _problem_domain_of(problem_path: PathLike) -> str | None:
    """The name in a problem file's ``(:domain NAME)``, lower-cased (None if it names none)."""
    try:
        text = Path(problem_path).read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError):
        return None  # the reader says what is wrong with the file
    match = re.search(r"\(\s*:domain\s+([^\s()]+)", blank_comments(text))
    return match[1] if match else None


def _located(path: PathLike, exc: ModelError) -> PddlError:
    """``exc`` as ``FILE:LINE: message``, the line being where the element the message names first appears."""
    message, code = str(exc), blank_comments(_text(path))
    kinds = r"(action|predicate|object|constant|type|variable) ([^\s:'(),]+)"
    names = [(k == "action", n) for k, n in re.findall(kinds, message)] + [(False, n) for n in re.findall(r"'([^'\s]+)'", message)]
    for is_action, name in names:
        word = re.escape(name.lower()) + _END
        found = re.search(r":action\s+" + word if is_action else r"(?<![\w?-])" + word, code)
        if found:
            return PddlError(f"{path}:{code.count(chr(10), 0, found.start()) + 1}: {message}")
    return PddlError(f"{path}: {message}")


def read_task(domain_path: PathLike, problem_path: PathLike) -> tuple[Any, Domain, Problem]:
    """:func:`read_pddl`, then the records; what the records refuse is a :class:`PddlError` naming its file and line."""
    up_problem = read_pddl(domain_path, problem_path)
    try:
        domain = domain_model(up_problem, domain_name_of(domain_path), constants_of(domain_path))
    except ModelError as exc:
        raise _located(domain_path, exc) from exc
    try:
        problem = problem_model(up_problem, domain)
    except ModelError as exc:
        raise _located(problem_path, exc) from exc
    return up_problem, domain, problem


def read_model(domain_path: PathLike, problem_path: PathLike) -> tuple[Domain, Problem]:
    """The two files as model records, read by the project's own reader (:mod:`symbolic.pddl_parse`:
    no unified-planning, ``either`` types compiled away)."""
    from symbolic.pddl_parse import read_model as read

    return read(domain_path, problem_path)


def read_model_up(domain_path: PathLike, problem_path: PathLike) -> tuple[Domain, Problem]:
    """The two files as model records, read by unified-planning's reader (:func:`read_task`)."""
    return read_task(domain_path, problem_path)[1:]


# -- unified-planning's problem to the records -------------------------------------


def _literals(node: Any, where: str) -> list[tuple[bool, Any]]:
    """The conjuncts of ``node`` as (positive, atom node), an atom node being a fluent or an equality."""
    if node.is_and():
        return [lit for arg in node.args for lit in _literals(arg, where)]
    if node.is_true():
        return []
    inner = node.arg(0) if node.is_not() else node
    if inner.is_fluent_exp() or inner.is_equals():
        return [(not node.is_not(), inner)]
    raise ModelError(f"{where}: {node} is not a conjunction of literals (only STRIPS is supported)")


def _atom_of(node: Any, where: str, *, lifted: bool) -> Atom:
    """``node`` as an atom: in a schema (``lifted``) its arguments are parameters or constants."""
    args: list[str] = []
    for arg in node.args:
        if lifted and arg.is_parameter_exp():
            args.append("?" + arg.parameter().name)
        elif arg.is_object_exp():
            args.append(arg.object().name)
        else:
            raise ModelError(f"{where}: {node} uses the expression {arg}; only parameters and objects are supported")
    return (EQUALS if node.is_equals() else node.fluent().name, *args)


def _type_name(t: Any, where: str) -> str:
    if not t.is_user_type():
        raise ModelError(f"{where}: type {t} is not a PDDL object type")
    return str(t.name)


def _schema_of(action: Any) -> Schema:
    from unified_planning.model import InstantaneousAction

    where = f"action {action.name}"
    if not isinstance(action, InstantaneousAction):
        raise ModelError(f"{where}: only instantaneous actions are supported")
    params = tuple(("?" + p.name, _type_name(p.type, where)) for p in action.parameters)
    parts: dict[str, set[Atom]] = {"pre": set(), "neg": set(), "add": set(), "delete": set()}
    for condition in action.preconditions:
        for positive, node in _literals(condition, where):
            parts["pre" if positive else "neg"].add(_atom_of(node, where, lifted=True))
    for effect in action.effects:
        if effect.is_conditional() or not effect.is_assignment() or not effect.value.is_bool_constant():
            raise ModelError(f"{where}: effect {effect} is not a plain add or delete")
        atom = _atom_of(effect.fluent, where, lifted=True)
        parts["add" if effect.value.bool_constant_value() else "delete"].add(atom)
    return Schema(action.name, params, **{k: frozenset(v) for k, v in parts.items()})


def domain_model(up_problem: Any, domain_name: str | None = None, constants: Iterable[str] | None = None) -> Domain:
    """The :class:`Domain` of a unified-planning problem (see :func:`to_model`)."""
    types: list[tuple[str, str | None]] = []
    for t in up_problem.user_types:
        tname = _type_name(t, f"problem {up_problem.name}")
        if tname == ROOT_TYPE:
            continue
        father = t.father
        types.append((tname, None if father is None or father.name == ROOT_TYPE else str(father.name)))
    predicates: list[Predicate] = []
    for fluent in up_problem.fluents:
        where = f"predicate {fluent.name}"
        if not fluent.type.is_bool_type():
            raise ModelError(f"{where}: only boolean fluents (predicates) are supported")
        predicates.append(Predicate(fluent.name, tuple(("?" + p.name, _type_name(p.type, where))
                                                       for p in fluent.signature)))
    schemas = tuple(_schema_of(action) for action in up_problem.actions)
    if constants is None:  # the objects the schemas name
        constants = {a for s in schemas for part in (s.pre, s.neg, s.add, s.delete) for atom in part for a in atom[1:]}
    named = set(constants)
    objects = tuple((o.name, _type_name(o.type, f"object {o.name}")) for o in up_problem.all_objects)
    dname = domain_name if domain_name is not None else f"{up_problem.name}-domain"
    return Domain(dname, tuple(types), tuple(predicates), schemas, tuple(o for o in objects if o[0] in named))


def problem_model(up_problem: Any, domain: Domain) -> Problem:
    """The :class:`Problem` of a unified-planning problem, for ``domain`` (see :func:`to_model`)."""
    name = up_problem.name
    objects = tuple((o.name, _type_name(o.type, f"object {o.name}")) for o in up_problem.all_objects)
    init: set[Atom] = set()
    for fexp, value in up_problem.explicit_initial_values.items():
        if not value.is_bool_constant():
            raise ModelError(f"problem {name}: initial value {fexp} := {value} is not true or false")
        if value.bool_constant_value():
            init.add(_atom_of(fexp, f"problem {name}: init", lifted=False))
    goal: dict[bool, set[Atom]] = {True: set(), False: set()}
    for g in up_problem.goals:
        for positive, node in _literals(g, f"problem {name}: goal"):
            if node.is_equals():
                raise ModelError(f"problem {name}: goal {node}: equalities in goals are not supported")
            goal[positive].add(_atom_of(node, f"problem {name}: goal", lifted=False))
    problem = Problem(name, domain.name, objects, frozenset(init), frozenset(goal[True]), frozenset(goal[False]))
    check_problem(domain, problem)
    return problem


def to_model(up_problem: Any, domain_name: str | None = None,
             constants: Iterable[str] | None = None) -> tuple[Domain, Problem]:
    """Convert a unified-planning STRIPS problem back into model records.

    unified-planning keeps neither the domain name nor which objects are the domain's
    constants: pass ``domain_name`` and ``constants`` (or use :func:`read_model`), otherwise
    ``<problem name>-domain`` is used and the constants are the objects the schemas name.
    Anything beyond STRIPS with typing, constants, equality and negative preconditions
    (numeric fluents, disjunctive conditions, conditional effects, ...) is a :class:`ModelError`.
    """
    domain = domain_model(up_problem, domain_name, constants)
    return domain, problem_model(up_problem, domain)

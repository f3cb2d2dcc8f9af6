"""Typed, lifted STRIPS model records: types, predicates, action schemas, problems.

The records are what the rest of the symbolic bridge passes around and what
:mod:`symbolic.pddl` writes to PDDL. They check themselves when they are built, so a
model that exists is one every PDDL tool downstream can read:

* names are PDDL-safe (:func:`pddl_name` turns free text into one): lower case,
  ``[a-z0-9-_]``, starting with a letter, not a PDDL keyword;
* types, predicates, schemas and objects have distinct names (unified-planning
  refuses a problem where two elements share a name);
* a type's parent is declared before it (no cycles, and the order survives a
  round trip through PDDL files);
* every atom names a known predicate with the right number of arguments of
  compatible types.

An :data:`Atom` is a tuple: predicate name, then arguments. Inside a :class:`Schema`
the arguments are variables such as ``"?d"`` or the domain's constants; in a
:class:`Problem` they are object names. ``("=", a, b)`` is equality (in a schema's
``pre``) and, in its ``neg``, inequality. ``object`` is the implicit root type; it may
be used as a parameter type but is never declared.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from vsl.errors import VslError

Atom = tuple[str, ...]

ROOT_TYPE = "object"

_NAME = re.compile(r"^[a-z][a-z0-9_-]*$")
_VARIABLE = re.compile(r"^\?[a-z][a-z0-9_-]*$")
# Words that would change the meaning of a PDDL file if used as a name: no model may use them.
SYNTAX = frozenset({"and", "or", "not", "imply", "exists", "forall", "when", "either", "define", "domain", "problem",
                    "object"})
# Words of richer PDDL (durative actions, numbers, costs): an ordinary STRIPS file may use them
# as names (``at`` is the commonest predicate of the benchmark sets), but the names the bridge
# makes (:func:`pddl_name`) keep clear of them.
RESERVED = SYNTAX | frozenset({"increase", "decrease", "assign", "at", "over", "start", "end", "all", "total-cost"})
UNSEEN = "unseen"  # the type of objects that were not in the demonstration (a kind of movable)
EQUALS = "="  # the predicate of equality atoms ("=", a, b): PDDL's built-in, never declared


class ModelError(VslError):
    """A symbolic model (domain or problem) is inconsistent; the message names the element."""


class PddlError(VslError):
    """A PDDL template or file is malformed; the message names the file (and line when known)."""


class PlanningError(VslError):
    """Planning could not be carried out or gave no usable plan."""


class PlanningTimeout(PlanningError):
    """A planner ran out of its time budget; the problem may still be solvable."""


class Unsolvable(PlanningError):
    """The planner proved (or exhausted its search showing) that no plan reaches the goal."""


def pddl_name(text: str) -> str:
    """A PDDL-safe name for free ``text``: lower case, ``[a-z0-9-_]``, starting with a letter.

    Runs of other characters become one ``-``; a name that would start with a digit or
    ``_`` gets an ``x-`` prefix and a PDDL keyword gets an ``-x`` suffix, so
    ``pddl_name("Small Disk #1") == "small-disk-1"`` and ``pddl_name("3 cups") == "x-3-cups"``.
    Text with no letter or digit at all is a :class:`ModelError`.
    """
    name = re.sub(r"[^a-z0-9_-]+", "-", text.strip().lower()).strip("-")
    if not re.search(r"[a-z0-9]", name):
        raise ModelError(f"cannot make a PDDL name from {text!r}: it has no letter or digit")
    if not name[0].isalpha():
        name = "x-" + name
    if name in RESERVED:
        name += "-x"
    return name


def check_name(name: object, what: str) -> str:
    """Return ``name`` if it is PDDL-safe, else raise a :class:`ModelError` naming ``what``."""
    if not isinstance(name, str) or not _NAME.match(name):
        hint = f" (pddl_name gives {pddl_name(name)!r})" if isinstance(name, str) and re.search(r"[A-Za-z0-9]", name) else ""
        raise ModelError(
            f"{what} {name!r} is not a PDDL name: use lower case letters, digits, '-' or '_', "
            f"starting with a letter{hint}"
        )
    if name in SYNTAX:
        raise ModelError(f"{what} {name!r} is a PDDL keyword and cannot be used as a name")
    return name


def atom_text(atom: Atom) -> str:
    """``("on", "small", "base1")`` -> ``"(on small base1)"``."""
    return "(" + " ".join(atom) + ")"


def _unknown_arguments(atoms: object, owner: str, part: str, known, names_too: bool = False
                       ) -> Iterable[tuple[Atom, str]]:
    """Each (atom, argument) of ``atoms`` whose argument is not in ``known`` (with ``names_too``, only
    variables are looked up: other arguments are constants, checked by the domain); ``atoms`` must be a
    frozenset of atoms (tuples of strings), else a :class:`ModelError` names ``owner`` and ``part``."""
    if not isinstance(atoms, frozenset):
        raise ModelError(f"{owner}: {part} must be a frozenset of atoms")
    for atom in atoms:
        if not (isinstance(atom, tuple) and atom and all(isinstance(a, str) for a in atom)):
            raise ModelError(f"{owner}: {part} holds {atom!r}, which is not an atom")
        for arg in atom[1:]:
            if arg not in known and not (names_too and not arg.startswith("?")):
                yield atom, arg


def _check_params(params: object, owner: str, known_types: Iterable[str] | None) -> dict[str, str]:
    if not isinstance(params, tuple):
        raise ModelError(f"{owner}: parameters must be a tuple of (variable, type) pairs")
    types = None if known_types is None else set(known_types) | {ROOT_TYPE}
    seen: dict[str, str] = {}
    for item in params:
        if not (isinstance(item, tuple) and len(item) == 2):
            raise ModelError(f"{owner}: parameter {item!r} is not a (variable, type) pair")
        var, typ = item
        if not isinstance(var, str) or not _VARIABLE.match(var):
            raise ModelError(f"{owner}: parameter {var!r} is not a variable like '?x'")
        if var in seen:
            raise ModelError(f"{owner}: parameter {var} is declared twice")
        if not isinstance(typ, str) or (types is not None and typ not in types):
            raise ModelError(f"{owner}: parameter {var} has unknown type {typ!r}")
        seen[var] = typ
    return seen


@dataclass(frozen=True)
class Predicate:
    """A predicate with typed parameters, e.g. ``Predicate("on", (("?x", "disk"), ("?y", "place")))``."""

    name: str
    params: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        check_name(self.name, "predicate")
        _check_params(self.params, f"predicate {self.name}", None)

    @property
    def arity(self) -> int:
        return len(self.params)


@dataclass(frozen=True)
class Schema:
    """A lifted STRIPS action: typed parameters, precondition, add and delete lists.

    Atoms use the schema's variables (``("on", "?d", "?from")``) and the domain's constants;
    every variable must be a parameter. ``neg`` holds the atoms that must be false (negative
    preconditions); equality atoms ``("=", "?a", "?b")`` may be in ``pre`` (equal) or ``neg``
    (different). Applying an action removes ``delete`` and then adds ``add``.
    """

    name: str
    params: tuple[tuple[str, str], ...]
    pre: frozenset[Atom]
    add: frozenset[Atom]
    delete: frozenset[Atom]
    neg: frozenset[Atom] = frozenset()

    def __post_init__(self) -> None:
        check_name(self.name, "action")
        params = _check_params(self.params, f"action {self.name}", None)
        for part in ("pre", "neg", "add", "delete"):
            for atom, arg in _unknown_arguments(getattr(self, part), f"action {self.name}", part, params, True):
                raise ModelError(
                    f"action {self.name}: variable {arg} in {part} atom {atom_text(atom)} "
                    f"is not a parameter (parameters: {' '.join(params) or 'none'})"
                )
            if part in ("add", "delete") and any(a[0] == EQUALS for a in getattr(self, part)):
                raise ModelError(f"action {self.name}: an equality cannot be an effect ({part})")

    @property
    def variables(self) -> tuple[str, ...]:
        return tuple(v for v, _ in self.params)


@dataclass(frozen=True)
class Domain:
    """A typed STRIPS domain.

    ``types`` lists ``(type, parent)`` pairs, parents first; ``None`` as parent means the
    root type ``object``. ``constants`` are ``(name, type)`` pairs that schemas may name;
    they are objects of every problem of the domain (a :class:`Problem` lists them too).
    """

    name: str
    types: tuple[tuple[str, str | None], ...]
    predicates: tuple[Predicate, ...]
    schemas: tuple[Schema, ...]
    constants: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        check_name(self.name, "domain")
        names: dict[str, str] = {}

        def claim(name: str, what: str) -> None:
            if name in names:
                raise ModelError(
                    f"domain {self.name}: {what} {name!r} has the same name as a {names[name]}; "
                    "PDDL tools need distinct names"
                )
            names[name] = what

        declared: list[str] = []
        for item in self.types:
            if not (isinstance(item, tuple) and len(item) == 2):
                raise ModelError(f"domain {self.name}: type entry {item!r} is not a (type, parent) pair")
            typ, parent = item
            check_name(typ, "type")
            claim(typ, "type")
            if parent is not None and parent not in declared:
                if parent == ROOT_TYPE:
                    raise ModelError(f"domain {self.name}: type {typ}: write None as parent for the root type object")
                raise ModelError(
                    f"domain {self.name}: type {typ} has parent {parent!r}, which is not declared before it"
                )
            declared.append(typ)
        for pred in self.predicates:
            if not isinstance(pred, Predicate):
                raise ModelError(f"domain {self.name}: {pred!r} is not a Predicate")
            claim(pred.name, "predicate")
            _check_params(pred.params, f"domain {self.name}: predicate {pred.name}", declared)
        for item in self.constants:
            if not (isinstance(item, tuple) and len(item) == 2 and isinstance(item[1], str)):
                raise ModelError(f"domain {self.name}: constant entry {item!r} is not a (name, type) pair")
            claim(check_name(item[0], f"domain {self.name}: constant"), "constant")
            if item[1] != ROOT_TYPE and item[1] not in declared:
                raise ModelError(f"domain {self.name}: constant {item[0]} has unknown type {item[1]!r}")
        for schema in self.schemas:
            if not isinstance(schema, Schema):
                raise ModelError(f"domain {self.name}: {schema!r} is not a Schema")
            claim(schema.name, "action")
            _check_params(schema.params, f"domain {self.name}: action {schema.name}", declared)
            env = {**dict(self.constants), **dict(schema.params)}
            for part in ("pre", "neg", "add", "delete"):
                for atom in sorted(getattr(schema, part)):
                    self.check_atom(atom, env, f"action {schema.name}: {part}", part in ("pre", "neg"))

    # -- queries ------------------------------------------------------------------

    @property
    def parents(self) -> Mapping[str, str | None]:
        return dict(self.types)

    def is_subtype(self, typ: str, ancestor: str) -> bool:
        """True if ``typ`` is ``ancestor`` or descends from it (everything descends from ``object``)."""
        if ancestor == ROOT_TYPE:
            return True
        parents = self.parents
        current: str | None = typ
        while current is not None:
            if current == ancestor:
                return True
            current = parents.get(current)
        return False

    def predicate(self, name: str) -> Predicate:
        for pred in self.predicates:
            if pred.name == name:
                return pred
        raise ModelError(f"domain {self.name} has no predicate {name!r}")

    def schema(self, name: str) -> Schema:
        for schema in self.schemas:
            if schema.name == name:
                return schema
        known = ", ".join(s.name for s in self.schemas) or "none"
        raise ModelError(f"domain {self.name} has no action {name!r} (actions: {known})")

    def check_atom(self, atom: Atom, types_of: Mapping[str, str], where: str, equality: bool = False) -> None:
        """Raise a :class:`ModelError` unless ``atom`` fits a predicate, given each argument's type
        (with ``equality``, ``("=", a, b)`` fits too)."""
        if not atom:
            raise ModelError(f"domain {self.name}: {where}: empty atom")
        by_name = {p.name: p for p in self.predicates}
        if equality:
            by_name[EQUALS] = Predicate("equals", (("?a", ROOT_TYPE), ("?b", ROOT_TYPE)))
        pred = by_name.get(atom[0])
        if pred is None:
            known = ", ".join(by_name) or "none"
            raise ModelError(
                f"domain {self.name}: {where}: {atom_text(atom)} uses unknown predicate {atom[0]!r} "
                f"(predicates: {known})"
            )
        if len(atom) - 1 != pred.arity:
            raise ModelError(
                f"domain {self.name}: {where}: {atom_text(atom)} has {len(atom) - 1} argument(s), "
                f"predicate {pred.name} takes {pred.arity}"
            )
        for arg, (var, want) in zip(atom[1:], pred.params):
            have = types_of.get(arg)
            if have is None:
                raise ModelError(f"domain {self.name}: {where}: {atom_text(atom)}: unknown argument {arg!r}")
            if not self.is_subtype(have, want):
                raise ModelError(
                    f"domain {self.name}: {where}: {atom_text(atom)}: {arg} is a {have}, "
                    f"but {pred.name} wants a {want} for {var}"
                )

    @property
    def static_predicates(self) -> frozenset[str]:
        """Predicates that no action adds or deletes (their truth is fixed by the initial state)."""
        changed = {atom[0] for s in self.schemas for atom in s.add | s.delete}
        return frozenset(p.name for p in self.predicates if p.name not in changed)


@dataclass(frozen=True)
class Problem:
    """Objects, initial state and goal for the domain named ``domain``.

    The goal is a conjunction: the atoms of ``goal`` true, those of ``neg_goal`` false.
    ``objects`` include the domain's constants (the PDDL problem file leaves them out).
    The records check what they can on their own (names, atoms over declared objects);
    :func:`check_problem` checks the problem against its :class:`Domain`.
    """

    name: str
    domain: str
    objects: tuple[tuple[str, str], ...]
    init: frozenset[Atom]
    goal: frozenset[Atom]
    neg_goal: frozenset[Atom] = frozenset()

    def __post_init__(self) -> None:
        check_name(self.name, "problem")
        check_name(self.domain, f"problem {self.name}: domain")
        seen: set[str] = set()
        for item in self.objects:
            if not (isinstance(item, tuple) and len(item) == 2):
                raise ModelError(f"problem {self.name}: object entry {item!r} is not a (name, type) pair")
            obj, typ = item
            check_name(obj, f"problem {self.name}: object")
            if obj in seen:
                raise ModelError(f"problem {self.name}: object {obj} is declared twice")
            if not isinstance(typ, str):
                raise ModelError(f"problem {self.name}: object {obj} has type {typ!r}, not a type name")
            seen.add(obj)
        for part in ("init", "goal", "neg_goal"):
            for atom, arg in _unknown_arguments(getattr(self, part), f"problem {self.name}", part, seen):
                raise ModelError(
                    f"problem {self.name}: {part} atom {atom_text(atom)} names {arg!r}, "
                    "which is not a declared object"
                )

    @property
    def object_types(self) -> dict[str, str]:
        return dict(self.objects)


def check_problem(domain: Domain, problem: Problem) -> None:
    """Raise a :class:`ModelError` unless ``problem`` is a problem of ``domain``.

    Checks the domain name, that every object has a declared type (or the root ``object``,
    as in an untyped domain) and no name shared with a type, predicate or action, that the
    domain's constants are among the objects, and that every init and goal atom fits its predicate.
    """
    if problem.domain != domain.name:
        raise ModelError(f"problem {problem.name} is for domain {problem.domain!r}, not {domain.name!r}")
    for constant, typ in domain.constants:
        if problem.object_types.get(constant) != typ:
            raise ModelError(f"problem {problem.name}: constant {constant} - {typ} of domain {domain.name} "
                             "is not among its objects (or has another type)")
    types = dict(domain.types)
    taken = set(types) | {p.name for p in domain.predicates} | {s.name for s in domain.schemas}
    for obj, typ in problem.objects:
        if typ not in types and typ != ROOT_TYPE:  # an untyped domain's objects are of type object
            known = ", ".join(types) or "none"
            raise ModelError(f"problem {problem.name}: object {obj} has unknown type {typ!r} (types: {known})")
        if obj in taken:
            raise ModelError(
                f"problem {problem.name}: object {obj} has the same name as a type, predicate or action "
                f"of domain {domain.name}"
            )
    types_of = problem.object_types
    for part in ("init", "goal", "neg_goal"):
        for atom in sorted(getattr(problem, part)):
            domain.check_atom(atom, types_of, f"problem {problem.name}: {part}")


def domain_for(domain: "Domain", problem: "Problem") -> "Domain":
    """``domain`` with the type of the objects the demonstration never showed (:data:`UNSEEN`)
    declared when ``problem`` has such objects, and only then (a type nothing has is no part of
    the files). :func:`symbolic.pddl.write_pddl` writes every domain through it."""
    declared = {t for t, _ in domain.types}
    if UNSEEN in declared or not any(t == UNSEEN for _, t in problem.objects):
        return domain
    return dataclasses.replace(domain, types=domain.types + ((UNSEEN, "movable"),))


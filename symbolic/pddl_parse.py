"""Reading PDDL files straight into the model records: a small reader of its own for the STRIPS
this project plans, in milliseconds and with ``FILE:LINE`` in every refusal.

:func:`read_model` reads a domain file and a problem file into :class:`Domain` and
:class:`Problem`. What it reads: STRIPS, typed or untyped, with constants, equality
(``(= ?a ?b)``, ``(not (= ?a ?b))``), negative preconditions and goals, and ``either`` types,
which it compiles away:

* an ``(either t1 t2 ...)`` whose members share a parent (and are under no other union
  type: a type has one parent) becomes a new type ``either-t1-t2`` between that parent and
  the members, so the files that are written again have a plain type hierarchy;
* any other (members of different parents, or in two different unions) becomes a parameter
  of the members' closest common type and a precondition ``(either-t1-t2 ?x)`` of a new static
  predicate, true in the problem of every object of one of the member types.

Everything is lower-cased, as PDDL names are case-insensitive. Constructs beyond this
(:data:`symbolic.pddl_read.UNSUPPORTED`) are refused in one line naming the file and the line.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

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
from symbolic.pddl_forms import Form, Word, _fail, forms
from symbolic.pddl_read import (
    UNSUPPORTED,
    UNSUPPORTED_IN_PROBLEMS,
    _located,
    _refuse_unsupported,
    _text,
)

PathLike = str | os.PathLike[str]


def _header(top: Form, kind: str, path: PathLike) -> tuple[str, list]:
    """The name in ``(define (KIND NAME) ...)`` and the sections after it."""
    if len(top) < 2 or top[0] != "define" or not isinstance(top[1], Form) or len(top[1]) != 2 or top[1][0] != kind:
        raise _fail(path, top, f"expected '(define ({kind} NAME) ...)'")
    return str(top[1][1]), list(top[2:])


def _sections(body: list, path: PathLike, known: Iterable[str]) -> dict[str, Form]:
    found: dict[str, Form] = {}
    for section in body:
        if not isinstance(section, Form) or not section or not isinstance(section[0], Word):
            raise _fail(path, section, f"expected a section such as '(:{next(iter(known))} ...)'")
        key = str(section[0])
        if key not in known:
            raise _fail(path, section, f"section {key} is not supported (supported: {', '.join(known)})")
        if key == ":action":
            continue
        if key in found:
            raise _fail(path, section, f"section {key} appears twice")
        found[key] = section
    return found


@dataclass
class _Types:
    """The types as declared, the ``either`` unions met and how each is compiled away."""

    parents: dict[str, str | None] = field(default_factory=dict)  # in declaration order
    unions: dict[frozenset[str], tuple[str, bool]] = field(default_factory=dict)  # members -> (name, is a type)

    def ancestors(self, t: str) -> list[str]:
        chain: list[str] = []
        while t in self.parents and t not in chain:
            chain.append(t)
            t = self.parents[t] or ROOT_TYPE
        return chain + [ROOT_TYPE]

    def common(self, members: Iterable[str]) -> str:
        """The closest type every member descends from."""
        chains = [self.ancestors(m) for m in members]
        return next(t for t in chains[0] if all(t in c for c in chains[1:]))

    def descends(self, t: str, ancestor: str) -> bool:
        return ancestor in self.ancestors(t)


def _typed_list(items: list, path: PathLike, what: str, types: _Types | None = None,
                variables: bool = False) -> list[tuple[str, str | frozenset[str]]]:
    """``a b - t c`` as ``[(a, t), (b, t), (c, object)]``; an ``(either ...)`` type as the set of its members."""
    out: list[tuple[str, str | frozenset[str]]] = []
    pending: list[Word] = []
    i = 0
    while i < len(items):
        item = items[i]
        if item == "-":
            if i + 1 >= len(items) or not pending:
                raise _fail(path, item, f"a '-' with no type after it, or no name before it, in the {what}")
            typ = items[i + 1]
            if isinstance(typ, Form):
                if len(typ) < 2 or typ[0] != "either" or not all(isinstance(t, Word) for t in typ[1:]):
                    raise _fail(path, typ, f"expected a type or '(either TYPE ...)' in the {what}")
                kind: str | frozenset[str] = frozenset(str(t) for t in typ[1:])
            else:
                kind = str(typ)
            out += [(str(p), kind) for p in pending]
            pending = []
            i += 2
            continue
        if not isinstance(item, Word) or (variables and not item.startswith("?")):
            raise _fail(path, item, f"expected {'a variable such as ?x' if variables else 'a name'} in the {what}")
        pending.append(item)
        i += 1
    return out + [(str(p), ROOT_TYPE) for p in pending]


def _declared_types(section: Form | None, path: PathLike) -> _Types:
    types = _Types()
    if section is None:
        return types
    declared: set[str] = set()  # the types given a parent (others are only named as parents)
    for name, parent in _typed_list(section[1:], path, "types"):
        if isinstance(parent, frozenset):
            raise _fail(path, section, f"type {name}: a type declared as an 'either' of types is not supported")
        if name == ROOT_TYPE:
            continue
        kind = None if parent == ROOT_TYPE else parent
        if name in declared and types.parents[name] != kind:
            raise _fail(path, section, f"type {name} is declared with two parents, "
                                       f"{types.parents[name] or ROOT_TYPE} and {parent}")
        declared.add(name)
        types.parents[name] = kind
        if kind is not None and kind not in types.parents:
            types.parents[kind] = None
    return _ordered(types)


def _ordered(types: _Types) -> _Types:
    """The same types with every parent before its children (the records' order)."""
    done: dict[str, str | None] = {}
    for name in types.parents:
        chain: list[str] = []  # the type and its ancestors not yet placed, nearest first
        t: str | None = name
        while t is not None and t not in done:
            if t in chain:
                raise ModelError(f"type {t} is its own ancestor (a cycle in the type hierarchy)")
            chain.append(t)
            t = types.parents[t]
        for u in reversed(chain):
            done[u] = types.parents[u]
    return _Types(done, types.unions)


def _plan_unions(unions: set[frozenset[str]], types: _Types) -> None:
    """Decide for each union whether it becomes a type (see the module docstring) and name it."""
    taken = set(types.parents)
    moved: set[str] = set()  # members already put under a union type (a type has one parent)
    for members in sorted(unions, key=sorted):
        name = "either-" + "-".join(sorted(members))
        while name in taken:
            name += "-x"
        taken.add(name)
        as_type = len({types.parents.get(m) for m in members}) == 1 and not members & moved
        if as_type:
            moved |= members
        types.unions[members] = (name, as_type)


def _resolve(kind: str | frozenset[str], types: _Types) -> str | frozenset[str]:
    """A plain type; an ``either`` without members that descend from other members (one left: that one)."""
    if isinstance(kind, str):
        return kind
    if ROOT_TYPE in kind:
        return ROOT_TYPE
    kept = frozenset(m for m in kind if not any(o != m and types.descends(m, o) for o in kind))
    return next(iter(kept)) if len(kept) == 1 else kept


def _param_type(kind: str | frozenset[str], types: _Types) -> tuple[str, str | None]:
    """(the type a parameter gets, the static predicate that narrows it, if any)."""
    if isinstance(kind, str):
        return kind, None
    name, as_type = types.unions[kind]
    return (name, None) if as_type else (types.common(kind), name)


def _atom(form: object, path: PathLike, what: str) -> Atom:
    if not isinstance(form, Form) or not form or not all(isinstance(w, Word) for w in form):
        raise _fail(path, form, f"expected an atom such as '(p ?x)' in the {what}")
    return tuple(str(w) for w in form)


def _literals(form: object, path: PathLike, what: str) -> list[tuple[bool, Atom]]:
    """A conjunction of literals as (positive, atom); ``(and)`` and ``()`` are empty."""
    out: list[tuple[bool, Atom]] = []
    pending = [form]
    while pending:
        form = pending.pop()
        if isinstance(form, Form) and (not form or form[0] == "and"):
            pending.extend(reversed(form[1:]))
        elif isinstance(form, Form) and form and form[0] == "not":
            if len(form) != 2:
                raise _fail(path, form, f"'not' takes one atom in the {what}")
            out.append((False, _atom(form[1], path, what)))
        else:
            out.append((True, _atom(form, path, what)))
    return out


def _action(section: Form, types: _Types, path: PathLike) -> tuple[str, list, list, list]:
    if len(section) < 2 or not isinstance(section[1], Word):
        raise _fail(path, section, "expected '(:action NAME :parameters (...) ...)'")
    keys = {":parameters": Form(), ":precondition": Form(), ":effect": Form()}
    rest = section[2:]
    for key, value in zip(rest[::2], rest[1::2]):
        if key not in keys:
            raise _fail(path, key, f"action {section[1]}: {key} is not supported (:parameters, :precondition, :effect)")
        keys[str(key)] = value
    if len(rest) % 2:
        raise _fail(path, rest[-1], f"action {section[1]}: {rest[-1]} has no value")
    where = f"action {section[1]}"
    params = _typed_list(list(keys[":parameters"]), path, f"parameters of {where}", types, variables=True)
    return str(section[1]), params, _literals(keys[":precondition"], path, where), _literals(keys[":effect"], path, where)


def _schema(name: str, params: list, pre: list, eff: list, types: _Types) -> Schema:
    typed, narrowed = [], set()
    for var, kind in params:
        typ, static = _param_type(_resolve(kind, types), types)
        typed.append((var, typ))
        if static is not None:
            narrowed.add((static, var))
    return Schema(name, tuple(typed), frozenset({a for p, a in pre if p} | narrowed),
                  frozenset(a for p, a in eff if p), frozenset(a for p, a in eff if not p),
                  frozenset(a for p, a in pre if not p))


def _unions_in(lists: Iterable[list], types: _Types) -> set[frozenset[str]]:
    found = set()
    for items in lists:
        for _, kind in items:
            kind = _resolve(kind, types)
            if isinstance(kind, frozenset):
                found.add(kind)
    return found


@dataclass(frozen=True)
class ReadDomain:
    """A domain as read, with the static predicates its ``either`` unions became (name -> member types)."""

    domain: Domain
    narrowing: tuple[tuple[str, frozenset[str]], ...] = ()


def read_domain(path: PathLike) -> ReadDomain:
    """The domain file at ``path`` as a :class:`Domain` (see the module docstring)."""
    _refuse_unsupported(Path(path))
    name, body = _header(forms(_text(path), path), "domain", path)
    found = _sections(body, path, (":requirements", ":types", ":constants", ":predicates", ":action"))
    try:
        types = _declared_types(found.get(":types"), path)
        constants = _typed_list(found[":constants"][1:], path, "constants") if ":constants" in found else []
        predicates = [(str(p[0]), _typed_list(p[1:], path, f"predicate {p[0]}", variables=True))
                      for p in (found[":predicates"][1:] if ":predicates" in found else [])
                      if isinstance(p, Form) and p and isinstance(p[0], Word)]
        actions = [_action(s, types, path) for s in body if isinstance(s, Form) and s and s[0] == ":action"]
        unions = _unions_in([a[1] for a in actions] + [p for _, p in predicates], types)
        unknown = sorted({m for u in unions for m in u if m not in types.parents})
        if unknown:
            raise ModelError(f"type {unknown[0]!r} of an 'either' is not declared")
        _plan_unions(unions, types)
        for c, kind in constants:
            if isinstance(_resolve(kind, types), frozenset):
                raise PddlError(f"{path}: constant {c}: a constant of an 'either' type is not supported")
        parents = dict(types.parents)
        for members, (union, as_type) in types.unions.items():
            if as_type:
                parents[union] = types.parents[next(iter(members))]
                for m in members:
                    parents[m] = union
        ordered = _ordered(_Types(parents)).parents
        preds = [Predicate(n, tuple((v, _predicate_type(k, types)) for v, k in ps)) for n, ps in predicates]
        narrowing = tuple((u, m) for m, (u, as_type) in types.unions.items() if not as_type)
        preds += [Predicate(u, (("?x", types.common(m)),)) for u, m in narrowing]
        domain = Domain(str(name), tuple(ordered.items()), tuple(preds),
                        tuple(_schema(*a, types) for a in actions), tuple((c, str(k)) for c, k in constants))
    except ModelError as exc:
        raise _located(path, exc) from exc
    return ReadDomain(domain, narrowing)


def _predicate_type(kind: str | frozenset[str], types: _Types) -> str:
    kind = _resolve(kind, types)
    if isinstance(kind, str):
        return kind
    name, as_type = types.unions[kind]
    return name if as_type else types.common(kind)


def read_problem(path: PathLike, read: ReadDomain) -> Problem:
    """The problem file at ``path`` as a :class:`Problem` of the domain ``read``."""
    _refuse_unsupported(Path(path), UNSUPPORTED + UNSUPPORTED_IN_PROBLEMS)
    domain = read.domain
    name, body = _header(forms(_text(path), path), "problem", path)
    found = _sections(body, path, (":domain", ":requirements", ":objects", ":init", ":goal"))
    named = found.get(":domain")
    if named is None or len(named) != 2:
        raise _fail(path, named or body[0] if body else None, "expected '(:domain NAME)'")
    if named[1] != domain.name:
        raise _fail(path, named, f"the problem is for domain {str(named[1])!r}, but the domain file defines "
                                 f"{domain.name!r}")
    if ":goal" not in found or len(found[":goal"]) != 2:
        raise _fail(path, found.get(":goal"), "expected one '(:goal ...)'")
    try:
        objects = list(domain.constants)
        for o, t in _typed_list(found[":objects"][1:], path, "objects") if ":objects" in found else []:
            if not isinstance(t, str):
                raise PddlError(f"{path}: object {o}: an object of an 'either' type is not supported")
            if (o, t) not in domain.constants:  # a constant listed again among the objects is one object
                objects.append((o, t))
        init = {_atom(f, path, "init") for f in (found[":init"][1:] if ":init" in found else [])}
        for union, members in read.narrowing:
            init |= {(union, o) for o, t in objects if any(domain.is_subtype(t, m) for m in members)}
        goal = _literals(found[":goal"][1], path, "goal")
        if any(a[0] == EQUALS for _, a in goal):
            raise _fail(path, found[":goal"], "equalities in goals are not supported")
        problem = Problem(str(name), domain.name, tuple(objects), frozenset(init),
                          frozenset(a for p, a in goal if p), frozenset(a for p, a in goal if not p))
        check_problem(domain, problem)
    except ModelError as exc:
        raise _located(path, exc) from exc
    return problem


def read_model(domain_path: PathLike, problem_path: PathLike) -> tuple[Domain, Problem]:
    """The two files as model records; a file missing, malformed or beyond what is read is a
    :class:`PddlError` naming the file (and the line)."""
    for path in (domain_path, problem_path):
        if not Path(path).is_file():
            raise PddlError(f"{path}: PDDL file is missing")
    read = read_domain(domain_path)
    return read.domain, read_problem(problem_path, read)

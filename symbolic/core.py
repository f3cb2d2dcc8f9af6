"""Ground STRIPS on frozensets, in the style of pyperplan.

A state is a ``frozenset`` of ground atoms. :func:`ground` instantiates every action
schema with every type-correct binding of objects (pruning bindings whose equalities,
or static preconditions, positive or negative, are false in the initial state);
negative preconditions stay on the ground action (``neg``: atoms that must be false),
equalities are decided when binding. :func:`check_plan` replays a plan and
says which step fails and why; :func:`solve` is a small breadth-first planner for
tests and as a fallback; :func:`relaxed_reachable` is the delete-relaxation fixpoint
used to explain why a goal cannot be reached.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from symbolic.model import (
    EQUALS,
    Atom,
    Domain,
    ModelError,
    PlanningError,
    PlanningTimeout,
    Problem,
    Schema,
    atom_text,
    check_problem,
)

PlanStep = tuple[str, tuple[str, ...]]


@dataclass(frozen=True)
class GroundAction:
    """One action schema with its parameters bound to objects; ``neg`` must be false to apply it."""

    name: str
    args: tuple[str, ...]
    pre: frozenset[Atom]
    add: frozenset[Atom]
    delete: frozenset[Atom]
    neg: frozenset[Atom] = frozenset()

    @property
    def label(self) -> str:
        """``"(move small base1 base2)"``."""
        return "(" + " ".join((self.name, *self.args)) + ")"

    @property
    def step(self) -> PlanStep:
        return (self.name, self.args)


@dataclass(frozen=True)
class PlanCheck:
    """The outcome of replaying a plan.

    ``failed_step`` is the 0-based index into the plan of the first step that cannot
    be applied (``None`` if every step applied; a plan that applies but misses the goal
    is invalid with ``failed_step=None``). ``reason`` counts steps from 1, as people do:
    ``"step 3 (move large base1 small): precondition (smaller large small) is false"``.
    ``final_state`` is the state after the last applied step.
    """

    valid: bool
    failed_step: int | None
    reason: str
    final_state: frozenset[Atom]


def _substitute(atoms: Iterable[Atom], binding: dict[str, str]) -> frozenset[Atom]:
    """The atoms with variables bound (constants stay), equality atoms left out."""
    return frozenset((a[0], *(binding.get(v, v) for v in a[1:])) for a in atoms if a[0] != EQUALS)


def _holds(atom: Atom, positive: bool, binding: dict[str, str], state: frozenset[Atom]) -> bool:
    """Whether ``atom`` (an equality, or a fact of ``state``), bound by ``binding``, is as ``positive`` wants."""
    args = tuple(binding.get(v, v) for v in atom[1:])
    return (args[0] == args[1] if atom[0] == EQUALS else (atom[0], *args) in state) == positive


def false_equalities(schema: Schema, args: Sequence[str]) -> list[str]:
    """The equality preconditions of ``schema`` that ``args`` violate, as ground text: ``["(not (= a a))"]``."""
    binding = dict(zip(schema.variables, args))
    return [
        ("(= {} {})" if positive else "(not (= {} {}))").format(*(binding.get(v, v) for v in atom[1:]))
        for positive, atoms in ((True, schema.pre), (False, schema.neg))
        for atom in sorted(atoms)
        if atom[0] == EQUALS and not _holds(atom, positive, binding, frozenset())
    ]


def instantiate(schema: Schema, args: Sequence[str]) -> GroundAction:
    """Bind ``schema``'s parameters to ``args`` in order (no type or equality check; see
    :func:`check_plan` and :func:`false_equalities`)."""
    if len(args) != len(schema.params):
        raise ModelError(f"action {schema.name} takes {len(schema.params)} argument(s), got {len(args)}")
    binding = dict(zip(schema.variables, args))
    return GroundAction(
        schema.name,
        tuple(args),
        _substitute(schema.pre, binding),
        _substitute(schema.add, binding),
        _substitute(schema.delete, binding),
        _substitute(schema.neg, binding),
    )


def objects_by_type(domain: Domain, problem: Problem) -> dict[str, tuple[str, ...]]:
    """For each type (and ``object``), the problem's objects of that type or a subtype, in declaration order."""
    types = [t for t, _ in domain.types] + ["object"]
    return {
        t: tuple(o for o, ot in problem.objects if domain.is_subtype(ot, t))
        for t in types
    }


def ground(domain: Domain, problem: Problem, deadline: float | None = None) -> list[GroundAction]:
    """Every type-correct ground action whose equalities and static preconditions hold.

    A static predicate is one no schema adds or deletes; its atoms are true in every
    reachable state exactly when they are true initially. So the variables of a schema's
    positive static preconditions are bound by matching those atoms against the initial
    facts (a join, as a database does: a 20-place predicate with one fact gives one binding,
    not every tuple of objects), the others by going through the objects of their types;
    negative static preconditions and equalities drop a binding as soon as their variables are
    bound. The actions come in the order of going through every variable's objects in turn.
    Past ``deadline`` (a ``time.perf_counter()`` value) it stops with :class:`PlanningTimeout`.
    """
    check_problem(domain, problem)
    candidates = objects_by_type(domain, problem)
    static = domain.static_predicates | {EQUALS}
    facts: dict[str, list[Atom]] = {}
    for fact in problem.init:
        facts.setdefault(fact[0], []).append(fact)
    result: list[GroundAction] = []
    for schema in domain.schemas:
        order = {v: {o: i for i, o in enumerate(candidates[t])} for v, t in schema.params}
        found = _bindings(schema, static, facts, problem.init, order, deadline)
        found.sort(key=lambda args: tuple(order[v][a] for v, a in zip(schema.variables, args)))
        result.extend(instantiate(schema, args) for args in found)
    return result


def _bindings(schema: Schema, static: frozenset[str], facts: dict[str, list[Atom]], init: frozenset[Atom],
              order: dict[str, dict[str, int]], deadline: float | None) -> list[tuple[str, ...]]:
    """The bindings of ``schema``'s variables (as argument tuples) that :func:`ground` keeps."""
    variables = schema.variables
    joined = sorted((a for a in schema.pre if a[0] in static and a[0] != EQUALS), key=lambda a: len(facts.get(a[0], ())))
    checks = [(a, True) for a in schema.pre if a[0] == EQUALS] + [(a, False) for a in schema.neg if a[0] in static]
    binding: dict[str, str] = {}
    out: list[tuple[str, ...]] = []
    tried = [0]

    def tick() -> None:
        tried[0] += 1
        if deadline is not None and tried[0] % 4096 == 0 and time.perf_counter() > deadline:
            raise PlanningTimeout("grounding the actions took all the time there was")

    def holds() -> bool:  # the checks whose variables are all bound
        return all(_holds(a, positive, binding, init) for a, positive in checks
                   if all(v in binding for v in a[1:] if v.startswith("?")))

    def free(depth: int, rest: list[str]) -> None:
        if depth == len(rest):
            out.append(tuple(binding[v] for v in variables))
            return
        var = rest[depth]
        for obj in order[var]:
            tick()
            binding[var] = obj
            if holds():
                free(depth + 1, rest)
            del binding[var]

    def join(i: int) -> None:
        if i == len(joined):
            free(0, [v for v in variables if v not in binding])
            return
        atom = joined[i]
        for fact in facts.get(atom[0], ()):
            tick()
            new: list[str] = []
            ok = len(fact) == len(atom)
            for arg, value in zip(atom[1:], fact[1:]) if ok else ():
                if not arg.startswith("?"):
                    ok = arg == value  # a constant
                elif arg in binding:
                    ok = binding[arg] == value
                elif value in order[arg]:  # an object of the variable's type
                    binding[arg] = value
                    new.append(arg)
                else:
                    ok = False
                if not ok:
                    break
            if ok and holds():
                join(i + 1)
            for var in new:
                del binding[var]

    join(0)
    return out


def applicable(state: frozenset[Atom], action: GroundAction) -> bool:
    return action.pre <= state and state.isdisjoint(action.neg)


def apply(state: frozenset[Atom], action: GroundAction) -> frozenset[Atom]:
    """Delete, then add (an atom both deleted and added stays true)."""
    return (state - action.delete) | action.add


def goal_reached(state: frozenset[Atom], goal: frozenset[Atom], neg_goal: frozenset[Atom] = frozenset()) -> bool:
    return goal <= state and state.isdisjoint(neg_goal)


def check_plan(domain: Domain, problem: Problem, plan: Sequence[PlanStep]) -> PlanCheck:
    """Replay ``plan`` (``[(action name, (object, ...)), ...]``) from the initial state.

    Each step must name a known action with objects of the right types whose
    preconditions (positive, negative and equalities) hold; after the last step the goal must hold.
    """
    check_problem(domain, problem)
    schemas = {s.name: s for s in domain.schemas}
    types_of = problem.object_types
    state = problem.init
    for i, (name, args) in enumerate(plan):
        args = tuple(args)
        label = "(" + " ".join((name, *args)) + ")"

        def fail(why: str) -> PlanCheck:
            return PlanCheck(False, i, f"step {i + 1} {label}: {why}", state)

        schema = schemas.get(name)
        if schema is None:
            return fail(f"unknown action {name!r} (actions: {', '.join(schemas) or 'none'})")
        if len(args) != len(schema.params):
            return fail(f"{name} takes {len(schema.params)} argument(s), got {len(args)}")
        for arg, (var, want) in zip(args, schema.params):
            have = types_of.get(arg)
            if have is None:
                return fail(f"{arg!r} is not an object of problem {problem.name}")
            if not domain.is_subtype(have, want):
                return fail(f"{arg} is a {have}, but {var} must be a {want}")
        action = instantiate(schema, args)
        false = false_equalities(schema, args) + [atom_text(a) for a in sorted(action.pre - state)]
        false += [f"(not {atom_text(a)})" for a in sorted(action.neg & state)]
        if false:
            noun, verb = ("precondition", "is") if len(false) == 1 else ("preconditions", "are")
            return fail(f"{noun} {', '.join(false)} {verb} false")
        state = apply(state, action)
    false = [atom_text(a) for a in sorted(problem.goal - state)]
    false += [f"(not {atom_text(a)})" for a in sorted(problem.neg_goal & state)]
    if false:
        return PlanCheck(False, None, f"after {len(plan)} step(s) goal fact(s) {', '.join(false)} are false", state)
    return PlanCheck(True, None, f"plan of {len(plan)} step(s) reaches the goal", state)


def in_order_of(domain: Domain, problem: Problem, plan: Sequence[PlanStep], rank: dict[PlanStep, int]
                ) -> list[PlanStep]:
    """``plan`` with its steps in the order ``rank`` prefers where the plan leaves the order free.

    Step after step, of the steps left it takes the one that applies now and ranks first (steps
    without a rank after those with one, in the plan's order). The result is kept only if it still
    reaches the goal (:func:`check_plan`); otherwise, or where nothing left applies, ``plan`` as it was.
    """
    schemas = {s.name: s for s in domain.schemas}
    left = list(enumerate(plan))
    state, out = problem.init, []
    while left:
        ready = [(i, step) for i, step in left if applicable(state, instantiate(schemas[step[0]], step[1]))]
        if not ready:
            return list(plan)
        i, step = min(ready, key=lambda item: (rank.get(item[1], len(rank)), item[0]))
        left.remove((i, step))
        out.append(step)
        state = apply(state, instantiate(schemas[step[0]], step[1]))
    return out if check_plan(domain, problem, out).valid else list(plan)


def relaxed_reachable(init: frozenset[Atom], actions: Iterable[GroundAction]) -> frozenset[Atom]:
    """All atoms reachable from ``init`` when delete lists and negative preconditions are ignored.

    A goal fact outside this set can never become true, whatever the plan.
    """
    reached = set(init)
    pending = list(actions)
    changed = True
    while changed:
        changed = False
        waiting: list[GroundAction] = []
        for action in pending:
            if action.pre <= reached:
                if not action.add <= reached:
                    reached |= action.add
                    changed = True
            else:
                waiting.append(action)
        pending = waiting
    return frozenset(reached)


def solve(
    domain: Domain,
    problem: Problem,
    max_states: int = 200000,
    timeout: float | None = None,
) -> list[PlanStep] | None:
    """A shortest plan by breadth-first search, or ``None`` if the goal is unreachable.

    Raises :class:`PlanningError` if more than ``max_states`` states would be expanded
    or ``timeout`` seconds pass; the error then says so (the problem is not proven
    unsolvable).
    """
    deadline = None if timeout is None else time.perf_counter() + timeout
    check_problem(domain, problem)
    goal, neg_goal = problem.goal, problem.neg_goal
    start = problem.init
    if goal_reached(start, goal, neg_goal):
        return []
    try:
        actions = ground(domain, problem, deadline)
    except PlanningTimeout:
        raise PlanningTimeout(f"bfs found no plan within {timeout:g} s (grounding the actions took all of it)") from None
    parent: dict[frozenset[Atom], tuple[frozenset[Atom], GroundAction] | None] = {start: None}
    queue: deque[frozenset[Atom]] = deque([start])
    expanded = 0
    while queue:
        state = queue.popleft()
        expanded += 1
        if expanded > max_states:
            raise PlanningError(f"bfs gave up after {max_states} states on problem {problem.name}")
        if deadline is not None and expanded % 256 == 0 and time.perf_counter() > deadline:
            raise PlanningTimeout(f"bfs found no plan within {timeout:g} s")
        for action in actions:
            if not (action.pre <= state and state.isdisjoint(action.neg)):
                continue
            nxt = (state - action.delete) | action.add
            if nxt in parent:
                continue
            parent[nxt] = (state, action)
            if goal <= nxt and nxt.isdisjoint(neg_goal):
                steps: list[PlanStep] = []
                cur = nxt
                while (link := parent[cur]) is not None:
                    cur, act = link
                    steps.append(act.step)
                return steps[::-1]
            queue.append(nxt)
    return None

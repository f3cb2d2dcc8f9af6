"""Ground STRIPS on frozensets, in the style of pyperplan.

A state is a ``frozenset`` of ground atoms. :func:`ground` instantiates every action
schema with every type-correct binding of objects (pruning bindings whose static
preconditions are false in the initial state); :func:`check_plan` replays a plan and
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
    """One action schema with its parameters bound to objects."""

    name: str
    args: tuple[str, ...]
    pre: frozenset[Atom]
    add: frozenset[Atom]
    delete: frozenset[Atom]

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
    return frozenset((a[0], *(binding[v] for v in a[1:])) for a in atoms)


def instantiate(schema: Schema, args: Sequence[str]) -> GroundAction:
    """Bind ``schema``'s parameters to ``args`` in order (no type check; see :func:`check_plan`)."""
    if len(args) != len(schema.params):
        raise ModelError(f"action {schema.name} takes {len(schema.params)} argument(s), got {len(args)}")
    binding = dict(zip(schema.variables, args))
    return GroundAction(
        schema.name,
        tuple(args),
        _substitute(schema.pre, binding),
        _substitute(schema.add, binding),
        _substitute(schema.delete, binding),
    )


def objects_by_type(domain: Domain, problem: Problem) -> dict[str, tuple[str, ...]]:
    """For each type (and ``object``), the problem's objects of that type or a subtype, in declaration order."""
    types = [t for t, _ in domain.types] + ["object"]
    return {
        t: tuple(o for o, ot in problem.objects if domain.is_subtype(ot, t))
        for t in types
    }


def ground(domain: Domain, problem: Problem) -> list[GroundAction]:
    """Every type-correct ground action whose static preconditions hold in the initial state.

    A static predicate is one no schema adds or deletes; its atoms are true in every
    reachable state exactly when they are true initially, so bindings that violate them
    are dropped while binding (as soon as all variables of such an atom are bound).
    """
    check_problem(domain, problem)
    candidates = objects_by_type(domain, problem)
    static = domain.static_predicates
    init = problem.init
    result: list[GroundAction] = []
    for schema in domain.schemas:
        variables = schema.variables
        position = {v: i for i, v in enumerate(variables)}
        # static precondition atoms checked at the depth where their last variable is bound
        checks: list[list[Atom]] = [[] for _ in variables]
        ground_static: list[Atom] = []
        for atom in schema.pre:
            if atom[0] not in static:
                continue
            if len(atom) == 1:
                ground_static.append(atom)
            else:
                checks[max(position[v] for v in atom[1:])].append(atom)
        if any(a not in init for a in ground_static):
            continue
        domains = [candidates[t] for _, t in schema.params]
        binding: dict[str, str] = {}

        def extend(depth: int) -> None:
            if depth == len(variables):
                result.append(instantiate(schema, tuple(binding[v] for v in variables)))
                return
            var = variables[depth]
            for obj in domains[depth]:
                binding[var] = obj
                if all((a[0], *(binding[v] for v in a[1:])) in init for a in checks[depth]):
                    extend(depth + 1)
            binding.pop(var, None)

        extend(0)
    return result


def applicable(state: frozenset[Atom], action: GroundAction) -> bool:
    return action.pre <= state


def apply(state: frozenset[Atom], action: GroundAction) -> frozenset[Atom]:
    """Delete, then add (an atom both deleted and added stays true)."""
    return (state - action.delete) | action.add


def goal_reached(state: frozenset[Atom], goal: frozenset[Atom]) -> bool:
    return goal <= state


def _atoms_text(atoms: Iterable[Atom]) -> str:
    return ", ".join(atom_text(a) for a in sorted(atoms))


def check_plan(domain: Domain, problem: Problem, plan: Sequence[PlanStep]) -> PlanCheck:
    """Replay ``plan`` (``[(action name, (object, ...)), ...]``) from the initial state.

    Each step must name a known action with objects of the right types whose
    preconditions hold; after the last step the goal must hold.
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
        missing = action.pre - state
        if missing:
            noun = "precondition" if len(missing) == 1 else "preconditions"
            verb = "is" if len(missing) == 1 else "are"
            return fail(f"{noun} {_atoms_text(missing)} {verb} false")
        state = apply(state, action)
    missing = problem.goal - state
    if missing:
        return PlanCheck(
            False, None, f"after {len(plan)} step(s) goal fact(s) {_atoms_text(missing)} are false", state
        )
    return PlanCheck(True, None, f"plan of {len(plan)} step(s) reaches the goal", state)


def relaxed_reachable(init: frozenset[Atom], actions: Iterable[GroundAction]) -> frozenset[Atom]:
    """All atoms reachable from ``init`` when delete lists are ignored (a fixpoint).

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
    actions = ground(domain, problem)
    goal = problem.goal
    start = problem.init
    if goal_reached(start, goal):
        return []
    deadline = None if timeout is None else time.perf_counter() + timeout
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
            if not action.pre <= state:
                continue
            nxt = (state - action.delete) | action.add
            if nxt in parent:
                continue
            parent[nxt] = (state, action)
            if goal <= nxt:
                steps: list[PlanStep] = []
                cur = nxt
                while (link := parent[cur]) is not None:
                    cur, act = link
                    steps.append(act.step)
                return steps[::-1]
            queue.append(nxt)
    return None

"""The one executive: observe, wait for a turn, ask a policy, ground, execute, look again.

Both ways of reproducing a learned task run through :func:`reproduce`: direct replay of
the demonstrated operations (:class:`vsl.execution.replay.DirectReplay`, Part II of Algorithm 4.7)
and planning on the learned symbolic model (``symbolic.PlannedPolicy``). The executive
owns everything they share: looking at the world through the calibration, waiting for
the person's turn by image subtraction (:func:`vsl.execution.interaction.wait_for_change`),
timing, progress, the step limit and the record of what happened. A policy only decides
what to do in a view (:meth:`Policy.decide`) and what its own perception concludes
after a step (:meth:`Policy.believe`).

Every executed step becomes one :class:`Step`, in both modes alike; a :class:`Run` holds
the steps and the policy's own record (the plans, for a planner). What the robot
*believes* is recorded here; whether a step really succeeded is for whoever holds the
ground truth to say (``sim.experiments`` judges every step of both modes the same way).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol, Union

from vsl.camera.rectification import Canvas
from vsl.errors import VslError
from vsl.execution.interaction import Calibrator, WaitParams, look, wait_for_change
from vsl.execution.world import World
from vsl.geometry import PickPlace
from vsl.perception.view import TopView
from vsl.records import ExecutionReport

Progress = Callable[[int, int, str], None]
TURNS = ("none", "tutor-first", "alternate")


log = logging.getLogger(__name__)

@dataclass(frozen=True)
class Intent:
    """What a step means to do, in the robot's own terms, so that someone holding the ground
    truth can judge it: move the thing it calls ``object`` (seen at ``object_xy``; the
    demonstrated operations ``object_operations`` moved it) into ``relation`` with
    ``reference`` (seen at ``reference_xy``). ``operation`` is the demonstrated operation
    the step repeats, 0 if it repeats none (a planner's intermediate move)."""

    object: str
    object_xy: tuple[float, float]
    relation: str  # "on", a learned placement relation ("at1", ...), or "place" (direct replay)
    reference: str
    reference_xy: tuple[float, float] | None = None
    object_operations: tuple[int, ...] = ()
    operation: int = 0
    reference_kind: str = "landmark"  # what the reference is: "object", "landmark" or "table"
    reference_operations: tuple[int, ...] = ()  # for a learned object, the demonstrated operations that moved it

    def to_dict(self) -> dict:
        return {"object": self.object, "object_xy": list(self.object_xy), "relation": self.relation,
                "reference": self.reference,
                "reference_xy": list(self.reference_xy) if self.reference_xy is not None else None,
                "reference_kind": self.reference_kind, "reference_operations": list(self.reference_operations),
                "object_operations": list(self.object_operations), "operation": self.operation}


# -- what a policy can decide ---------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Act:
    """Execute ``command``; ``details`` (JSON) and ``grounding`` (for pictures) describe how it was found."""

    label: str
    command: PickPlace
    intent: Intent
    replanned: bool = False
    details: dict = field(default_factory=dict)
    grounding: Any = None


@dataclass(frozen=True, eq=False)
class Stuck:
    """The policy wanted to act but could not ground it (something is not in view). With
    ``final`` the run ends here; otherwise the robot looks again (or waits for its next turn)."""

    label: str
    reason: str
    final: bool = True
    operation: int = 0
    missing: Any = None  # the observation that was not found, for a picture of why


@dataclass(frozen=True)
class Idle:
    """Nothing to do in this view: when taking turns, wait for the next one; otherwise stop."""

    message: str = ""


@dataclass(frozen=True)
class Done:
    """The policy has finished: it believes the task done (``reached``) or gives up (``message``)."""

    reached: bool
    message: str = ""


Decision = Union[Act, Stuck, Idle, Done]


class Policy(Protocol):
    """What to do next in a view; the executive does the rest."""

    mode: str  # "direct", "symbolic", ...
    canvas: Canvas  # the table canvas its views are drawn on (the demonstration's)

    def start(self, view: TopView, turns: str) -> None:
        """The robot's first look, before anything happens."""

    def turn(self, before: TopView, after: TopView) -> None:
        """The robot saw someone change the world from ``before`` to ``after``."""

    def decide(self, view: TopView) -> Decision:
        """What to do in ``view``."""

    def believe(self, act: Act, report: ExecutionReport, view: TopView) -> tuple[bool, str]:
        """Whether, from ``view`` after the step, the robot thinks ``act`` did what it meant; and if not, why."""

    def concluded(self, view: TopView) -> tuple[bool, str]:
        """At the end: whether the robot thinks the task is done in ``view``, and a message."""

    def remaining(self) -> int:
        """How many steps the policy expects still to take (for progress)."""

    def record(self) -> dict:
        """The policy's own record of the run (plans, replans, ...), as JSON."""


# -- what happened -----------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Step:
    """One step of a run: executed (``command`` and ``report``) or not (the policy was stuck)."""

    index: int  # 1-based
    label: str
    intent: Intent | None
    command: PickPlace | None
    report: ExecutionReport | None
    believed: bool  # what the robot's own perception concluded
    reason: str
    perception_s: float
    execution_s: float
    replanned: bool = False
    details: dict = field(default_factory=dict)
    before: TopView | None = field(default=None, repr=False)  # what the robot saw when it decided
    after: TopView | None = field(default=None, repr=False)  # what it saw after the step
    grounding: Any = field(default=None, repr=False)  # how the policy found its poses (pictures)
    missing: Any = field(default=None, repr=False)  # the observation not found, if stuck

    @property
    def executed(self) -> bool:
        return self.report is not None

    @property
    def operation(self) -> int:
        return self.intent.operation if self.intent is not None else 0

    def to_dict(self) -> dict:
        d = {"step": self.index, "label": self.label, "operation": self.operation, "executed": self.executed,
             "believed": self.believed, "reason": self.reason, "replanned_after": self.replanned,
             "perception_s": self.perception_s, "execution_s": self.execution_s}
        if self.intent is not None:
            d["intent"] = self.intent.to_dict()
        if self.command is not None:
            d["command"] = {"pick": self.command.pick.to_dict(), "place": self.command.place.to_dict(),
                            "opening": self.command.opening, "reach_below": self.command.reach_below}
        if self.report is not None:
            d["arm"] = {"ok": self.report.ok, "reason": self.report.reason,
                        "grasp_force": self.report.grasp_force, "sim_time_s": self.report.duration_s}
        d.update(self.details)
        return d


@dataclass(frozen=True, eq=False)
class Run:
    """A reproduction: its steps, what the robot concluded, and the policy's own record."""

    mode: str
    steps: tuple[Step, ...]
    believed_done: bool  # the robot thinks the task is done
    message: str
    seconds: float
    waits: int  # turns the robot waited for (and saw) a change in the world
    record: dict
    first_view: TopView | None = field(default=None, repr=False)
    final_view: TopView | None = field(default=None, repr=False)

    def to_dict(self) -> dict:
        return {"mode": self.mode, "believed_done": self.believed_done, "message": self.message,
                "seconds": self.seconds, "waits": self.waits, **self.record,
                "steps": [s.to_dict() for s in self.steps]}


@dataclass(frozen=True)
class ExecutiveParams:
    max_steps: int = 80  # a run stops after this many steps, whatever the policy says


class _Session:
    """The state of one run while the executive drives it."""

    def __init__(self, world: World, policy: Policy, calibrator: Calibrator, turns: str, wait: WaitParams | None,
                 progress: Progress | None, on_step: Callable[[Step], None] | None):
        self.world, self.policy, self.calibrator, self.wait = world, policy, calibrator, wait
        self.progress, self.on_step = progress, on_step
        self.alternate = turns == "alternate"
        self.waiting = turns != "none"
        self.view = self.look()
        self.first = self.reference = self.view
        self.steps: list[Step] = []
        self.waits = 0

    def look(self) -> TopView:
        return look(self.world, self.calibrator, self.policy.canvas)

    def wait_turn(self) -> bool:
        """Wait for the person's move, if it is theirs; False if nobody acts any more."""
        if not self.waiting:
            return True
        turn = wait_for_change(self.world, self.calibrator, self.policy.canvas, self.reference, self.wait)
        if turn is None and self.alternate:
            return False
        self.waiting = self.alternate
        if turn is not None:  # (the person who was to go first did nothing: the robot goes on alone)
            self.waits += 1
            self.policy.turn(self.reference, turn.view)
            self.view = turn.view
        return True

    def next_turn(self, view: TopView) -> None:
        """Taking turns, the person plays next, compared with ``view``."""
        self.reference, self.waiting = view, True

    def record(self, step: Step) -> None:
        self.steps.append(step)
        if self.on_step is not None:
            self.on_step(step)
        if self.progress is not None:
            self.progress(len(self.steps), len(self.steps) + self.policy.remaining(), step.label)

    def stuck(self, decision: Stuck, started: float) -> Done | None:
        """Record a step the policy could not ground; a :class:`Done` if that ends the run."""
        self.record(Step(len(self.steps) + 1, decision.label, None, None, None, False, decision.reason,
                         time.perf_counter() - started, 0.0, before=self.view, missing=decision.missing,
                         details={"operation": decision.operation} if decision.operation else {}))
        if decision.final:
            return Done(False, decision.reason)
        if self.alternate:
            self.next_turn(self.view)
        else:
            self.view = self.look()
        return None

    def act(self, decision: Act, started: float) -> None:
        """Execute, look again, and record what the robot believes happened."""
        perception = time.perf_counter() - started
        e0 = time.perf_counter()
        report = self.world.execute(decision.command)
        execution = time.perf_counter() - e0
        after = self.look()
        believed, why = self.policy.believe(decision, report, after)
        self.record(Step(len(self.steps) + 1, decision.label, decision.intent, decision.command, report,
                         bool(report.ok and believed), report.reason or why, perception, execution,
                         decision.replanned, decision.details, self.view, after, decision.grounding))
        log.info("step %d: %s: %s%s (perception %.2f s, arm %.1f s)", len(self.steps), decision.label,
                 "done" if self.steps[-1].believed else "not done", f" ({self.steps[-1].reason})"
                 if self.steps[-1].reason else "", perception, execution)
        self.view = after
        if self.alternate:
            self.next_turn(after)


def reproduce(world: World, policy: Policy, calibrator: Calibrator, *, turns: str = "none",
              params: ExecutiveParams | None = None, wait: WaitParams | None = None,
              progress: Progress | None = None, on_step: Callable[[Step], None] | None = None) -> Run:
    """Run ``policy`` in ``world`` until it is done, gives up, or (taking turns) nobody acts any more.

    ``turns``: "none" (the robot works alone), "tutor-first" (it waits until it sees the person
    act once, or for a while, then works alone) or "alternate" (it waits for a change before each
    of its turns, and stops when nothing changes for a while). ``calibrator`` turns each camera
    image into a calibration (a fixed one, or one recomputed from fiducials). ``on_step`` is
    called with every step as soon as it is recorded (while the world is as the step left it).
    """
    if turns not in TURNS:
        raise VslError(f"unknown turn-taking {turns!r} (known: {', '.join(TURNS)})")
    params = params or ExecutiveParams()
    t0 = time.perf_counter()
    run = _Session(world, policy, calibrator, turns, wait, progress, on_step)
    policy.start(run.view, turns)
    done: Done | None = Done(False, f"stopped after {params.max_steps} steps")
    while len(run.steps) < params.max_steps:
        if not run.wait_turn():
            done = None  # nobody acts any more
            break
        started = time.perf_counter()
        decision = policy.decide(run.view)
        if isinstance(decision, Act):
            run.act(decision, started)
            continue
        if isinstance(decision, Stuck):
            done = run.stuck(decision, started)
            if done is None:
                continue
        elif isinstance(decision, Idle) and run.alternate:
            run.next_turn(run.view)
            continue
        elif isinstance(decision, Idle):
            done = Done(False, decision.message)
        else:
            done = decision
        break
    # the last view is the world as it is now: after the robot's last step, or a look that saw no change
    reached, message = policy.concluded(run.view)
    if done is not None and done.message and not message and not reached:
        message = done.message
    return Run(policy.mode, tuple(run.steps), reached, message, time.perf_counter() - t0, run.waits,
               policy.record(), run.first, run.view)


def xy(point) -> tuple[float, float]:
    """A point as a plain (x, y) pair of floats (for records)."""
    return (float(point[0]), float(point[1]))


__all__ = ["Act", "Decision", "Done", "ExecutiveParams", "Idle", "Intent", "Policy", "Run", "Step", "Stuck",
           "TURNS", "reproduce", "xy"]

"""One episode on the simulated bench: the tutor demonstrates, the robot learns from the
images, the world is laid out anew, the robot reproduces, ground truth judges it.

Both modes run through the one executive (:func:`vsl.execution.executive.reproduce`) with their
policy (:class:`vsl.execution.replay.DirectReplay` or :class:`symbolic.policy.PlannedPolicy`), and
every step of both is judged the same way on ground truth right after it
(:mod:`sim.experiments.judge`), with the robot's own belief beside it. Learning and
reproduction get only images, the calibration the robot computes from the fiducials, and
the arm; the ground truth used for judging stays here.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from sim.camera import CameraSpec
from sim.experiments.judge import Verdict, judge_step
from sim.experiments.user_goal import GoalCheck, bodies_of_symbols, judge_goal
from sim.experiments.variants import Variant, get_variant
from sim.scoring import TaskScore, score_task, support_of
from sim.taskspec import Interaction, TaskSpec
from sim.tutor import record_demonstration
from sim.world import SimWorld
from vsl.camera.calibrators import FiducialCalibrator
from vsl.learning.demonstration import Demonstration
from vsl.errors import VslError
from vsl.execution.executive import Progress, Run, Step, reproduce as run_policy
from vsl.learning.task import LearnedTask, learn
from vsl.execution.replay import DirectReplay
from vsl.provenance import provenance
from vsl.settings import Settings
from vsl.records import Snapshot

MODES = ("symbolic", "direct")


@dataclass(frozen=True)
class EpisodeConfig:
    mode: str = "direct"
    seed: int = 0
    camera: CameraSpec = field(default_factory=CameraSpec)
    reproduction_camera: CameraSpec | None = None  # None: the same camera
    settings: Settings = field(default_factory=Settings)
    classify: bool = False
    variant: str = "standard"
    problem_file: Path | None = None  # symbolic mode: a user-edited problem to execute instead
    out: Path | None = None  # symbolic mode: where the PDDL files go (a temporary folder if None)

    @property
    def planner(self) -> str:
        return self.settings.planning.planner


@dataclass(frozen=True, eq=False)
class Episode:
    """What happened in one episode: the run, each step's verdict on ground truth, the final score."""

    task: TaskSpec  # as judged in the variant
    config: EpisodeConfig
    exercised: tuple[str, ...]
    run: Run
    verdicts: tuple[Verdict, ...]  # one per step of ``run``
    score: TaskScore
    tutor: tuple[dict, ...]  # what the tutor did during reproduction (ground truth)
    timings: dict
    demonstration: Demonstration | None = field(default=None, repr=False)
    learned: LearnedTask | None = field(default=None, repr=False)
    model: object | None = field(default=None, repr=False)  # the symbolic model, in symbolic mode
    final_supports: dict | None = None  # with an edited problem: what each object ended on
    goal_checks: tuple[GoalCheck, ...] | None = None  # with an edited problem: its goal on ground truth

    @property
    def success(self) -> bool:
        """The ground-truth end state is the goal's. With an edited problem, whose goal the task
        file does not know: every fact of its goal that maps onto the task's bodies holds on
        ground truth, and the robot believes the rest done (:mod:`sim.experiments.user_goal`)."""
        if self.goal_checks is not None:
            return all(c.holds is not False for c in self.goal_checks) and (
                self.run.believed_done or all(c.holds for c in self.goal_checks))
        return self.score.success

    def to_dict(self, with_learned: bool = True) -> dict:
        steps = [{**s.to_dict(), **v.to_dict()} for s, v in zip(self.run.steps, self.verdicts)]
        out = {"task": self.task.name, "mode": self.config.mode, "seed": self.config.seed,
               "variant": self.config.variant, "success": self.success, "exercised": list(self.exercised),
               "tutor": list(self.tutor), "operations": steps, "score": self.score.to_dict(),
               "reproduction": {k: v for k, v in self.run.to_dict().items() if k != "steps"},
               "timings": self.timings, "settings": self.config.settings.to_dict(), "versions": provenance()}
        if self.final_supports is not None:
            out["final_supports"] = self.final_supports
        if self.goal_checks is not None:
            out["edited_goal"] = [c.to_dict() for c in self.goal_checks]
        if with_learned and self.learned is not None:
            out["learned"] = self.learned.to_dict()
        return out


def demonstrate(task: TaskSpec, config: EpisodeConfig, progress: Progress | None = None) -> Demonstration:
    """The tutor's demonstration of ``task`` for ``config.seed``, fiducials included (what
    ``vsl demo --seed N`` writes and ``vsl run --seed N`` learns from)."""
    return _demonstrate(task, config, progress).demonstration


@dataclass(frozen=True, eq=False)
class Recorded:
    """A demonstration, where each landmark lay in it, and whether the tutor's operations reached
    the task's own success (ground truth, for the bench alone)."""

    demonstration: Demonstration
    landmarks: dict[str, tuple[float, float]]
    score: TaskScore


def demonstrated_score(task: TaskSpec, config: EpisodeConfig, progress: Progress | None = None) -> TaskScore:
    """Whether the tutor's demonstration of ``task`` for ``config.seed`` ends in the task's own
    success, judged on ground truth (``vsl check --demonstrate``)."""
    return _demonstrate(task, config, progress).score


def _demonstrate(task: TaskSpec, config: EpisodeConfig, progress: Progress | None = None) -> Recorded:
    rng = np.random.default_rng([config.seed, 1])
    with SimWorld.create(task, config.camera, with_robot=False) as world:
        world.lay_out_demonstration(rng)
        landmarks = {n: (world.scene.pose(n).x, world.scene.pose(n).y)
                     for n, b in world.scene.bodies.items() if b.kind == "landmark"}
        demo = record_demonstration(world.scene, task, progress=progress)
        fiducials = world.scene.fiducials.to_dict()
        score = score_task(world.scene, task)
    if not resolve(task, config.variant)[1].depth:
        demo = replace(demo, operations=tuple(replace(op, pre=_colour(op.pre), post=_colour(op.post))
                                              for op in demo.operations))
    demo = replace(demo, source={**demo.source, "seed": config.seed, "fiducials": fiducials})
    return Recorded(demo, landmarks, score)


def _colour(snapshot: Snapshot) -> Snapshot:
    """What a colour camera gives of a frame: no depth."""
    return Snapshot(snapshot.rgb, None, snapshot.intrinsics)


def resolve(task: TaskSpec, variant_name: str) -> tuple[TaskSpec, Variant, Interaction]:
    """The task as judged in a variant, the named perturbation, and the tutor's part: a
    variant of the task file brings its own interaction and success relations."""
    own = task.variant(variant_name)
    if own is not None:
        judged = replace(task, success=own.success) if own.success else task
        if own.start:
            judged = replace(judged, repro_start=own.start)
        return judged, get_variant("standard"), own.interaction
    return task, get_variant(variant_name, task), task.interaction


def exercised(task: TaskSpec, config: EpisodeConfig) -> list[str]:
    """The capabilities of Table 4.1 an episode puts to the test: the positioning its task file
    names, and classification, turn-taking and user intervention where the robot met them."""
    _, variant, interaction = resolve(task, config.variant)
    caps = [c for c in ("relative-positioning", "absolute-positioning") if c in task.capabilities]
    if config.classify or interaction.classify:
        caps.append("classification")
    if interaction.turns != "none":
        caps.append("turn-taking")
    if interaction.tutor or variant.undo_after:
        caps.append("user-intervention")
    return caps


def _world(task: TaskSpec, config: EpisodeConfig) -> SimWorld:
    """The reproduction world of ``config``: laid out anew, with the variant's perturbations."""
    _, variant, interaction = resolve(task, config.variant)
    camera = variant.camera(config.reproduction_camera or config.camera)
    world = SimWorld.create(task, camera, with_robot=True)
    try:
        _lay_out(world, task, config, variant, interaction)
    except BaseException:  # a failed layout or an interrupt leaves nothing behind
        world.close()
        raise
    return world


def _lay_out(world: SimWorld, task: TaskSpec, config: EpisodeConfig, variant: Variant,
             interaction: Interaction) -> None:
    rng = np.random.default_rng([config.seed, 2])
    world.noise_sigma, world.rng = variant.noise_sigma, np.random.default_rng([config.seed, 3])
    world.lay_out_reproduction(rng, interaction.hidden)
    if variant.distractors:
        world.add_distractors(variant.distractors, np.random.default_rng([config.seed, 5]))
    world.tutor = list(interaction.tutor)
    world.tutor_rng = np.random.default_rng([config.seed, 4])
    if variant.hide_first_object:
        world.hide(task.demo_operations[0].object)
    n = len(task.demo_operations)
    done = {0: 0, -1: n, -2: n // 2}.get(variant.solved_operations, variant.solved_operations)
    for placement in task.demo_operations[:done]:
        world.scene.apply(placement)
    world.undo_after = variant.undo_after


class _JudgedWorld:
    """The world as the robot sees it; before each command it notes where everything is, so
    that the step can be judged on ground truth as soon as it is recorded."""

    def __init__(self, world: SimWorld, task: TaskSpec, depth: bool = True):
        self.world, self.task, self.depth = world, task, depth
        self.before: dict = {}
        self.verdicts: list[Verdict] = []
        self._logged = 0  # ground-truth log entries before the last command

    def observe(self):
        seen = self.world.observe()
        return seen if self.depth else _colour(seen)

    def execute(self, command):
        scene = self.world.scene
        self.before = {n: scene.pose(n) for n, b in scene.bodies.items() if b.kind != "fiducial"}
        self._logged = len(self.world.truth_log)
        return self.world.execute(command)

    def judge(self, step: Step) -> None:
        # the ground truth of this step's command, if the world logged one for it
        grew = step.executed and len(self.world.truth_log) > self._logged
        truth = self.world.truth_log[-1] if grew else None
        self.verdicts.append(judge_step(self.world.scene, self.task, step, truth, self.before))


def policy_for(learned: LearnedTask, config: EpisodeConfig, interaction: Interaction, folder: Path | None,
               name: str | None = None):
    """The policy of ``config.mode``, and the symbolic model it plans on (None in direct mode), whose
    PDDL is named after the task called ``name``."""
    s = config.settings
    if config.mode == "direct":
        return DirectReplay(learned, s, classify=config.classify or interaction.classify), None
    if config.mode != "symbolic":
        raise VslError(f"unknown mode {config.mode!r} (known: {', '.join(MODES)})")
    from symbolic.learn import build_model
    from symbolic.policy import PlannedPolicy

    model = build_model(learned, s, name=name)
    return PlannedPolicy(model, settings=s, folder=folder, problem_file=config.problem_file), model


def reproduce(task: TaskSpec, learned: LearnedTask, config: EpisodeConfig,
              progress: Progress | None = None, demo_landmarks: dict[str, tuple[float, float]] | None = None
              ) -> Episode:
    """Lay the world out anew, reproduce with the policy of ``config.mode``, and judge.
    ``demo_landmarks`` (where each landmark lay in the demonstration) lets an edited problem's
    goal be judged on ground truth."""
    judged, variant, interaction = resolve(task, config.variant)
    with _world(judged, config) as world:
        t0 = time.perf_counter()
        policy, model = policy_for(learned, config, interaction, config.out, task.name)
        modelling = time.perf_counter() - t0
        scored = _JudgedWorld(world, judged, variant.depth)
        run = run_policy(scored, policy, FiducialCalibrator(world.scene.fiducials), turns=interaction.turns,
                         params=config.settings.executive, wait=config.settings.wait, progress=progress,
                         on_step=scored.judge)
        score = score_task(world.scene, judged)
        supports = checks = None
        if config.problem_file is not None and model is not None:
            supports = {o.name: support_of(world.scene, o.name) for o in task.objects}
            names = bodies_of_symbols(model.instances, task, demo_landmarks or {})
            checks = judge_goal(world.scene, policy.user_goal, names)
        tutor = tuple(world.tutor_log)
    return Episode(judged, config, tuple(exercised(task, config)), run, tuple(scored.verdicts), score, tutor,
                   {"modelling_s": modelling}, learned=learned, model=model, final_supports=supports,
                   goal_checks=checks)


def run_episode(task: TaskSpec, config: EpisodeConfig, progress: Progress | None = None) -> Episode:
    """Demonstrate, learn, reproduce and judge."""
    t0 = time.perf_counter()
    judged, _, _ = resolve(task, config.variant)
    recorded = _demonstrate(judged, config)
    demo = recorded.demonstration
    t1 = time.perf_counter()
    learned = learn(demo, config.settings.learn)
    t2 = time.perf_counter()
    episode = reproduce(task, learned, config, progress, recorded.landmarks)
    t3 = time.perf_counter()
    timings = {"demonstration_s": t1 - t0, "learning_s": t2 - t1, "reproduction_s": t3 - t2, "wall_s": t3 - t0,
               **episode.timings}
    return replace(episode, demonstration=demo, timings=timings)


__all__ = ["Episode", "EpisodeConfig", "MODES", "Recorded", "demonstrate", "demonstrated_score", "exercised", "policy_for", "reproduce", "resolve",
           "run_episode"]

"""One episode on the simulated bench: the tutor demonstrates, the robot learns from the
images, the world is laid out anew, the robot reproduces, ground truth scores it.

This is the experiment bench that the command line, the tests and the benchmarks
drive. Learning and reproduction get only images, the calibration the robot computes
from the fiducials, and the arm; the ground truth used for scoring stays here.
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from sim.camera import CameraSpec
from sim.scoring import check_placement, pose_dict, score_task, support_of
from sim.taskspec import Interaction, TaskSpec
from sim.tutor import record_demonstration
from sim.variants import Variant, get_variant
from sim.world import SimWorld
from vsl.calibrators import FiducialCalibrator
from vsl.demonstration import Demonstration
from vsl.learning import LearnParams, LearnedTask, learn
from vsl.matching import MatchParams
from vsl.reproduction import ReproductionResult, reproduce_direct
from vsl.errors import VslError
from vsl.geometry import Pose
from vsl.view import TopView

Progress = Callable[[int, int, str], None]


@dataclass(frozen=True)
class EpisodeConfig:
    mode: str = "direct"
    seed: int = 0
    camera: CameraSpec = field(default_factory=CameraSpec)
    reproduction_camera: CameraSpec | None = None  # None: the same camera
    match: MatchParams = field(default_factory=MatchParams)
    learn: LearnParams = field(default_factory=LearnParams)
    classify: bool = False
    variant: str = "standard"
    planner: str = "fast-downward-opt"
    problem_file: Path | None = None  # symbolic mode: a user-edited problem to execute instead
    out: Path | None = None  # symbolic mode: where the PDDL files go (a temporary folder if None)


def demonstrate(task: TaskSpec, config: EpisodeConfig) -> Demonstration:
    rng = np.random.default_rng([config.seed, 1])
    with SimWorld.create(task, config.camera, with_robot=False) as world:
        world.lay_out_demonstration(rng)
        demo = record_demonstration(world.scene, task)
    return replace(demo, source={**demo.source, "seed": config.seed, "fiducials": world.scene.fiducials.to_dict()})


class _ScoredWorld:
    """The world as the robot sees it, with each executed step judged on ground truth right after it."""

    def __init__(self, world: SimWorld, task: TaskSpec):
        self.world, self.task = world, task
        self.step_checks: list[list] = []

    def observe(self):
        return self.world.observe()

    def execute(self, command):
        report = self.world.execute(command)
        scene = self.world.scene
        moved = self.world.truth_log[-1]["moved"]
        self.step_checks.append([check_placement(scene, op, self.task.scoring, self.task, moved)
                                 for op in self.task.demo_operations])
        return report


def reproduce(task: TaskSpec, learned: LearnedTask, config: EpisodeConfig,
              progress: Progress | None = None, keep: dict | None = None,
              fiducial_points: np.ndarray | None = None) -> dict:
    """Lay the world out anew and reproduce; ``keep`` receives the :class:`ReproductionResult`
    (with what the robot saw at each step) under ``"result"``."""
    if config.mode == "symbolic":
        return _reproduce_symbolic(task, learned, config, progress, keep, fiducial_points)
    if config.mode != "direct":
        raise VslError(f"unknown mode {config.mode!r} (direct or symbolic)")
    with _world(task, config) as world:
        scored = _ScoredWorld(world, task)
        calibrator = FiducialCalibrator(world.scene.fiducials)
        _, _, interaction = resolve(task, config.variant)
        result: ReproductionResult = reproduce_direct(scored, learned, calibrator, config.match,
                                                      classify=config.classify or interaction.classify,
                                                      progress=progress, turns=interaction.turns)
        if keep is not None:
            keep["result"] = result
            keep["final_view"] = _final_view(world, calibrator, learned.views[0].canvas)
        steps = []
        executed = 0
        for step in result.steps:
            entry = step.to_dict()
            if step.operation == 0:  # nothing it knew was in view: no operation to judge
                entry["succeeded"] = False
                steps.append(entry)
                continue
            op = task.demo_operations[step.operation - 1]
            entry["expected"] = {"object": op.object, "relation": "on" if op.on else "near" if op.near else "at",
                                 "reference": op.on or op.near or "table"}
            if step.report is not None:
                truth = world.truth_log[executed]
                check = scored.step_checks[executed][step.operation - 1]
                executed += 1
                entry["truth"] = {"moved": truth["moved"], "support": truth["support"],
                                  "pose": pose_dict(truth["pose"]) if truth["pose"] else None,
                                  "position_error_mm": 1000 * check.xy_error,
                                  "yaw_error_deg": math.degrees(check.yaw_error),
                                  "z_error_mm": 1000 * check.z_error}
                entry["succeeded"] = bool(step.ok and truth["moved"] in task.group_of(op.object) and check.holds)
                if not entry["succeeded"] and not entry["reason"]:
                    entry["reason"] = check.why or f"moved {truth['moved']} instead of {op.object}"
            else:
                entry["succeeded"] = False
            steps.append(entry)
        score = score_task(world.scene, task)
        return {"reproduction": result.to_dict(), "steps": steps, "score": score.to_dict(),
                "success": score.success, "tutor": world.tutor_log}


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


def _final_view(world: SimWorld, calibrator: FiducialCalibrator, canvas) -> TopView:
    """What the camera shows at the end, for pictures."""
    final = world.observe()
    return TopView.from_snapshot(final, calibrator(final), canvas)


def _world(task: TaskSpec, config: EpisodeConfig) -> SimWorld:
    rng = np.random.default_rng([config.seed, 2])
    _, variant, interaction = resolve(task, config.variant)
    camera = variant.camera(config.reproduction_camera or config.camera)
    world = SimWorld.create(task, camera, with_robot=True)
    world.noise_sigma, world.rng = variant.noise_sigma, np.random.default_rng([config.seed, 3])
    world.lay_out_reproduction(rng, interaction.hidden)
    if variant.distractors:
        world.add_distractors(variant.distractors, np.random.default_rng([config.seed, 5]))
    world.tutor = list(interaction.tutor)
    world.tutor_rng = np.random.default_rng([config.seed, 4])
    if variant.hide_first_object:
        name = task.demo_operations[0].object
        world.hide(name)
    n = len(task.demo_operations)
    done = {0: 0, -1: n, -2: n // 2}.get(variant.solved_operations, variant.solved_operations)
    for placement in task.demo_operations[:done]:
        world.scene.apply(placement)
    world.undo_after = variant.undo_after
    return world


def _reproduce_symbolic(task: TaskSpec, learned: LearnedTask, config: EpisodeConfig, progress: Progress | None,
                        keep: dict | None, fiducial_points: np.ndarray | None) -> dict:
    from symbolic.bridge import BridgeParams, reproduce_symbolic
    from symbolic.learn import build_model

    t0 = time.perf_counter()
    model = build_model(learned, fiducial_points, config.match)
    modelling = time.perf_counter() - t0
    with _world(task, config) as world, tempfile.TemporaryDirectory(prefix="vsl-pddl-") as scratch:
        folder = config.out or Path(scratch)
        calibrator = FiducialCalibrator(world.scene.fiducials)
        _, _, interaction = resolve(task, config.variant)
        result = reproduce_symbolic(world, model, calibrator, learned.views[0].canvas, folder,
                                    BridgeParams(planner=config.planner), config.match,
                                    user_problem=config.problem_file, progress=progress, turns=interaction.turns)
        if keep is not None:
            keep.update(result=result, model=model, first_view=result.first_view)
            keep["final_view"] = _final_view(world, calibrator, learned.views[0].canvas)
        steps = []
        executed = 0
        for step in result.steps:
            entry = step.to_dict()
            truth = None
            if step.report is not None and executed < len(world.truth_log):  # only executed steps moved anything
                truth = world.truth_log[executed]
                executed += 1
            if truth is not None:
                entry["truth"] = {"moved": truth["moved"], "support": truth["support"],
                                  "pose": pose_dict(truth["pose"]) if truth["pose"] else None}
            entry["succeeded"] = step.ok
            steps.append(entry)
        score = score_task(world.scene, task)
        out = {"reproduction": {**result.to_dict(), "modelling_s": modelling}, "steps": steps,
               "score": score.to_dict(), "success": score.success and result.goal_reached}
        out["tutor"] = world.tutor_log
        if config.problem_file is not None:
            # another goal than the task's: judged by what the robot sees, with the final ground truth beside it
            out["success"] = result.goal_reached
            out["final_supports"] = {o.name: support_of(world.scene, o.name) for o in task.objects}
        return out


def run_episode(task: TaskSpec, config: EpisodeConfig, progress: Progress | None = None,
                keep: dict | None = None) -> dict:
    """Demonstrate, learn, reproduce and score; ``keep`` receives the demonstration, what was
    learned and the reproduction result, for pictures."""
    t0 = time.perf_counter()
    spec = task
    task, _, _ = resolve(spec, config.variant)
    demo = demonstrate(task, config)
    t1 = time.perf_counter()
    learned = learn(demo, config.learn)
    t2 = time.perf_counter()
    if keep is not None:
        keep.update(demo=demo, learned=learned)
    out = reproduce(task, learned, config, progress, keep, demo.calibration.table_points)
    t3 = time.perf_counter()
    return {"task": task.name, "mode": config.mode, "seed": config.seed, "variant": config.variant,
            "success": out["success"], "exercised": exercised(spec, config),
            "tutor": out.get("tutor", []),
            "operations": out["steps"], "score": out["score"], "reproduction": out["reproduction"],
            **({"final_supports": out["final_supports"]} if "final_supports" in out else {}),
            "timings": {"demonstration_s": t1 - t0, "learning_s": t2 - t1, "reproduction_s": t3 - t2,
                        "wall_s": t3 - t0},
            "learned": learned.to_dict()}


__all__ = ["EpisodeConfig", "demonstrate", "reproduce", "run_episode"]

"""Benchmarks that anyone can rerun: ``vsl bench perception``, ``vsl bench arm`` and
``vsl bench episode`` (where one episode's time goes).

Each prints what it measured and returns it as a dict (the command line can write it
as JSON). Timings are wall-clock seconds on the machine that runs them.
"""

from __future__ import annotations

import importlib
import json
import math
import os
import statistics
import string
import subprocess
import sys
import time
from contextlib import ExitStack, contextmanager
from dataclasses import replace
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

from sim.experiments.backends import ONE_THREAD
from sim.experiments.episode import EpisodeConfig, demonstrate, reproduce
from sim.taskfile import load_task
from sim.taskspec import ObjectSpec, Sample, TaskSpec
from sim.textures import Look
from vsl.errors import VslError
from vsl.learning.task import learn

Say = Callable[[str], None]


def _with_distractors(task: TaskSpec, total: int) -> TaskSpec:
    """The alphabet task with more lettered cubes, up to ``total`` objects in the world."""
    base = task.objects[0]
    extra = []
    for k, letter in enumerate(string.ascii_uppercase[len(task.objects):total]):
        color = tuple(int(c) for c in np.random.default_rng(k).integers(80, 250, 3))
        extra.append(ObjectSpec(letter, base.shape, Look("letter", color, 0, letter), base.mass, base.symmetry))
    names = [o.name for o in extra]
    right, near = tuple(names[: len(names) // 2]), tuple(names[len(names) // 2:])
    yaw = (-math.pi / 2, math.pi / 2)
    start = task.repro_start  # the task's own four cubes, away from the baseline
    if right:
        start += (Sample(right, (0.13, -0.21, 0.30, 0.22), yaw, 0.01),)
    if near:
        start += (Sample(near, (-0.30, -0.21, 0.12, -0.075), yaw, 0.01),)
    return replace(task, objects=task.objects + tuple(extra), repro_start=start)


def perception(seeds: int = 5, counts: tuple[int, ...] = (4, 8, 12, 16, 20), say: Say = print,
               variant: str = "standard", mode: str = "direct") -> dict:
    """Learning per operation, and reproduction perception per operation at 1280x960.

    Perception is timed inside real reproductions, from each new camera image to the pick
    and place poses and angles: calibration from the fiducials, rectification, the
    world's own features, both matches and the grasp choice (in symbolic mode also the
    perceived state); nothing is precomputed. The world holds the four lettered cubes and up
    to ``max(counts)`` look-alike distractors. ``variant`` (``colour-only``: no depth) applies
    to the demonstrations and the reproductions alike.
    """
    out: dict = {"learning_s_per_op": [], "perception_s_per_op": {}, "variant": variant, "mode": mode}
    hanoi = load_task("tower-of-hanoi")
    alphabet = load_task("alphabet-ordering")
    for task in (hanoi, alphabet):
        for seed in range(seeds):
            demo = demonstrate(task, EpisodeConfig(seed=seed, variant=variant))
            learned = learn(demo)
            out["learning_s_per_op"] += [op.seconds for op in learned.operations]
    say(f"learning: median {statistics.median(out['learning_s_per_op']):.3f} s per operation "
        f"over {len(out['learning_s_per_op'])} operations (tower-of-hanoi and alphabet-ordering, {seeds} seeds each, "
        f"{variant})")
    for n in counts:
        task = _with_distractors(alphabet, n)
        times, wins = [], 0
        for seed in range(seeds):
            config = EpisodeConfig(seed=seed, variant=variant, mode=mode)
            learned = learn(demonstrate(alphabet, config))
            result = reproduce(task, learned, config).to_dict()
            times += [st["perception_s"] for st in result["operations"]]
            wins += result["success"]
            for st in result["operations"]:
                if not st["succeeded"]:
                    say(f"  {n} objects, seed {seed}: operation {st['operation']} failed: {st['reason']}")
        out["perception_s_per_op"][n] = times
        if not times:
            say(f"perception with {n:2d} objects in the world: no operation was reached ({wins}/{seeds} episodes succeeded)")
            continue
        say(f"perception with {n:2d} objects in the world: median {statistics.median(times):.3f} s per operation "
            f"(max {max(times):.3f}; {len(times)} operations; {wins}/{seeds} {mode} episodes succeeded)")
    return out


def arm(trials: int = 50, seed: int = 0, say: Say = print) -> dict:
    """The arm alone: pick each Hanoi disk and place it at random poses (rotations up to +-90
    degrees) or onto another disk, from ground-truth poses; errors against ground truth."""
    from sim.scene import separated
    from sim.scoring import support_of
    from sim.world import SimWorld
    from vsl.geometry import PickPlace, Pose, angle_difference

    task = load_task("tower-of-hanoi")
    rng = np.random.default_rng(seed)
    results = []
    with SimWorld.create(task, with_robot=True) as world:
        scene = world.scene
        scene.lay_out(task.repro_start, rng)
        disks = [o.name for o in task.objects]
        for k in range(trials):
            clear = [d for d in disks if not any(support_of(scene, e) == d for e in disks if e != d)]
            name = clear[int(rng.integers(len(clear)))]
            body = scene.bodies[name]
            now = scene.pose(name)
            length, width = body.shape.extent
            onto = [d for d in clear if d != name and scene.bodies[d].shape.extent[0] > length]
            if onto and rng.random() < 0.35:
                support = onto[int(rng.integers(len(onto)))]
                sp = scene.pose(support)
                yaw = sp.yaw + float(rng.uniform(-0.3, 0.3))
                yaw += math.pi * round((now.yaw - yaw) / math.pi)  # a bar on a bar: either way round
                target = Pose(sp.x, sp.y, scene.top_z(support) + body.shape.height / 2, yaw)
            else:
                support = "table"
                others = [n for n in scene.bodies if n != name and scene.bodies[n].kind != "fiducial"]
                for _ in range(500):
                    x, y = float(rng.uniform(-0.25, 0.25)), float(rng.uniform(-0.15, 0.2))
                    target = Pose(x, y, body.shape.height / 2,
                                  now.yaw + float(rng.uniform(-math.pi / 2, math.pi / 2)))
                    # on the bare table, clear of the bases and the other disks (and room for the fingers)
                    mine = scene.footprint(name, target)
                    if all(separated(mine, scene.footprint(n), 0.03) for n in others):
                        break
            grip = min(body.shape.height / 2, 0.015)
            top = now.z + body.shape.height / 2
            command = PickPlace(Pose(now.x, now.y, top - grip, now.yaw + math.pi / 2),
                                Pose(target.x, target.y, target.z + body.shape.height / 2 - grip + 0.002,
                                     target.yaw + math.pi / 2))
            t0 = time.perf_counter()
            report = world.execute(command)
            wall = time.perf_counter() - t0
            after = scene.pose(name)
            xy = after.distance_xy(target)
            yaw = abs(angle_difference(after.yaw, target.yaw, math.pi))
            ok = report.ok and xy <= 0.005 and yaw <= math.radians(3.0) and abs(after.z - target.z) <= 0.005
            results.append({"trial": k + 1, "object": name, "onto": support, "ok": ok, "arm_ok": report.ok,
                            "reason": report.reason, "xy_error_mm": 1000 * xy, "yaw_error_deg": math.degrees(yaw),
                            "z_error_mm": 1000 * (after.z - target.z), "wall_s": wall})
            if not ok:
                say(f"  trial {k + 1}: {name} onto {support}: {report.reason or 'placed off target'} "
                    f"({1000 * xy:.1f} mm, {math.degrees(yaw):.1f} deg)")
    good = [r for r in results if r["ok"]]
    xy = [r["xy_error_mm"] for r in results if r["arm_ok"]]
    yaw = [r["yaw_error_deg"] for r in results if r["arm_ok"]]
    walls = [r["wall_s"] for r in results]
    say(f"arm: {len(good)}/{trials} pick-and-place operations within 5 mm and 3 deg "
        f"({sum(r['onto'] != 'table' for r in results)} onto another disk); position error median "
        f"{statistics.median(xy):.2f} mm, max {max(xy):.2f} mm; angle error median {statistics.median(yaw):.2f} deg, "
        f"max {max(yaw):.2f} deg; wall time per operation median {statistics.median(walls):.2f} s")
    return {"trials": results, "successes": len(good)}


# -- where one episode's time goes ------------------------------------------------------------
#: Timed calls, by the part of an episode they belong to: (module, attribute path). Each part's
#: time is exclusive: a timed call inside another (physics inside the arm's execution, rendering
#: inside a look) counts for the inner part only. Names missing in a version are skipped.
PARTS: dict[str, tuple[tuple[str, str], ...]] = {
    "render": (("sim.scene", "Scene.observe"),),
    "physics": (("pybullet", "stepSimulation"),),
    "arm planning": (("sim.command_planner", "CommandPlanner.plan_command"),
                     ("sim.command_planner", "CommandPlanner.key_configuration"),
                     ("sim.motion", "MotionPlanner.plan_vertical"), ("sim.motion", "MotionPlanner.plan_segment"),
                     ("sim.motion", "MotionPlanner.retrace"), ("sim.motion", "MotionPlanner.shortened")),
    "arm driving": (("sim.robot", "Panda.execute"),),
    "perception": (("vsl.execution.executive", "look"), ("vsl.execution.executive", "wait_for_change"), ("sim.tutor", "calibrate"),
                   ("vsl.execution.replay", "DirectReplay.decide"), ("vsl.execution.replay", "DirectReplay.believe"),
                   ("symbolic.policy", "PlannedPolicy.start"), ("symbolic.policy", "PlannedPolicy.decide"),
                   ("symbolic.policy", "PlannedPolicy.believe")),
    "learning": (("sim.experiments.episode", "learn"), ("symbolic.learn", "build_model")),
    "symbolic planning": (("symbolic.policy", "PlannedPolicy._plan"),),
    "world setup": (("sim.world", "SimWorld.create"), ("sim.world", "SimWorld.lay_out_demonstration"),
                    ("sim.experiments.episode", "_lay_out"), ("sim.tutor", "record_demonstration")),
}
#: Calls counted, not timed: (label, module, attribute path).
COUNTED = (("camera images rendered", "pybullet", "getCameraImage"),
           ("frames observed", "sim.scene", "Scene.observe"),
           ("physics steps", "pybullet", "stepSimulation"),
           ("IK solves", "sim.kinematics", "PandaKinematics.solve"),
           ("commands planned", "sim.command_planner", "CommandPlanner.plan_command"))


class _Clock:
    """Exclusive time per part, wall and CPU: a stack of running timed calls, each subtracting
    its children's."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self.cpu_seconds: dict[str, float] = {}
        self.counts: dict[str, int] = {}
        self._stack: list[list[float]] = []  # per running call: [start, CPU start, children's wall, CPU]

    def timed(self, part: str, fn: Callable) -> Callable:
        def wrapper(*args, **kwargs):
            frame = [time.perf_counter(), time.process_time(), 0.0, 0.0]
            self._stack.append(frame)
            try:
                return fn(*args, **kwargs)
            finally:
                self._stack.pop()
                wall, cpu = time.perf_counter() - frame[0], time.process_time() - frame[1]
                self.seconds[part] = self.seconds.get(part, 0.0) + wall - frame[2]
                self.cpu_seconds[part] = self.cpu_seconds.get(part, 0.0) + cpu - frame[3]
                if self._stack:
                    self._stack[-1][2] += wall
                    self._stack[-1][3] += cpu
        return wrapper

    def counted(self, label: str, fn: Callable) -> Callable:
        def wrapper(*args, **kwargs):
            self.counts[label] = self.counts.get(label, 0) + 1
            return fn(*args, **kwargs)
        return wrapper


@contextmanager
def _patched(module: str, path: str, wrap: Callable[[Callable], Callable]) -> Iterator[None]:
    owner = importlib.import_module(module)
    *outer, name = path.split(".")
    for part in outer:
        owner = getattr(owner, part, None)
    original = owner.__dict__.get(name) if owner is not None and hasattr(owner, "__dict__") else None
    if original is None:
        yield  # not in this version of the code
        return
    kind = type(original) if isinstance(original, (classmethod, staticmethod)) else None
    setattr(owner, name, kind(wrap(original.__func__)) if kind else wrap(original))
    try:
        yield
    finally:
        setattr(owner, name, original)


def _episode_once(task_name: str, mode: str, seed: int, warm: bool = False) -> dict:
    """One episode in this process, with every part of it timed; the imports come first, untimed.
    OpenCV works on one thread, as in a study's worker (BLAS is held to one by the environment).
    With ``warm`` the same episode is run once untimed before, as a study's worker has run others
    before it: what a process builds once (the table's layer, the arm's meshes, the planners'
    environment) is then not in the figure."""
    import cv2

    from sim.experiments.episode import run_episode

    cv2.setNumThreads(1)

    t0 = time.perf_counter()
    # unified-planning's engines (scipy.stats among them: 0.7 s) are imported with its first environment
    for module in ("symbolic.policy", "symbolic.learn", "symbolic.planning", "unified_planning.io",
                   "unified_planning.engines"):
        try:
            importlib.import_module(module)
        except ImportError:
            pass
    imports = time.perf_counter() - t0
    task = load_task(task_name)
    if warm:
        run_episode(task, EpisodeConfig(mode=mode, seed=seed))
    clock = _Clock()
    with ExitStack() as stack:
        for label, module, path in COUNTED:
            stack.enter_context(_patched(module, path, lambda fn, label=label: clock.counted(label, fn)))
        for part, calls in PARTS.items():
            for module, path in calls:
                stack.enter_context(_patched(module, path, lambda fn, part=part: clock.timed(part, fn)))
        t0, c0 = time.perf_counter(), time.process_time()
        episode = run_episode(task, EpisodeConfig(mode=mode, seed=seed))
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    parts, cpu_parts = dict(clock.seconds), dict(clock.cpu_seconds)
    parts["other"] = wall - sum(parts.values())
    cpu_parts["other"] = cpu - sum(cpu_parts.values())
    return {"task": task_name, "mode": mode, "seed": seed, "success": episode.success,
            "steps": len(episode.run.steps), "wall_s": wall, "cpu_s": cpu, "imports_s": imports, "parts_s": parts,
            "parts_cpu_s": cpu_parts,
            "counts": clock.counts, "code": str(importlib.import_module("sim").__file__), "warm": warm}


def _run_once(task: str, mode: str, seed: int, code: Path | None, warm: bool = False) -> dict:
    """One timed episode in a fresh process, on this code or on the checkout at ``code``."""
    env = {**os.environ, **ONE_THREAD}  # as a study's worker runs it
    if code is None:
        cmd, cwd = [sys.executable, "-m", "sim.experiments.bench"], None
    else:  # this file's clock around the other checkout's code: both on its path first
        script = f"import runpy, sys; sys.argv[0] = {str(Path(__file__).resolve())!r}; " \
                 f"runpy.run_path(sys.argv[0], run_name='__main__')"
        cmd, cwd = [sys.executable, "-c", script], str(code)
        env["PYTHONPATH"] = os.pathsep.join(filter(None, (str(code), os.environ.get("PYTHONPATH"))))
    out = subprocess.run(cmd + ["episode-once", task, mode, str(seed)] + (["warm"] if warm else []),
                         capture_output=True, text=True,
                         cwd=cwd, env=env)
    if out.returncode:
        raise RuntimeError(f"the {mode} episode{f' on {code}' if code else ''} failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def episode(task: str = "tower-of-hanoi", seed: int = 0, modes: tuple[str, ...] = ("direct", "symbolic"),
            repeats: int = 1, against: Path | None = None, warm: bool = False, say: Say = print) -> dict:
    """One episode of ``task`` per mode, each in a fresh process (nothing cached from an
    earlier episode; imports done before the clock starts) held to one thread for OpenCV and
    BLAS as a study's worker is: wall time and where it goes. With ``warm``, each is timed
    after an untimed run of the same episode in its process, as a study's worker runs its
    later episodes.

    With ``against`` (another checkout of the code, e.g. ``git worktree add /tmp/before REV``)
    each episode is run on that code right before it is run on this one, ``repeats`` times,
    so that both see the same load on the machine; the summary gives the ratio of the medians.
    """
    codes: tuple[Path | None, ...] = (None,)
    if against is not None:
        if not Path(against).is_dir():
            raise VslError(f"--against {against}: no such folder (a checkout of the code to compare with)")
        if not (Path(against) / "sim" / "experiments" / "episode.py").is_file():
            raise VslError(f"{against} is not a checkout of this code (no sim/experiments/episode.py in it)")
        codes = (Path(against).resolve(), None)
    runs = []
    for k in range(repeats):
        for mode in modes:
            for code in codes:
                run = _run_once(task, mode, seed, code, warm)
                run["against"] = code is not None
                runs.append(run)
                parts = ", ".join(f"{name} {s:.2f}" for name, s in sorted(run["parts_cpu_s"].items(), key=lambda kv: -kv[1]))
                counts = ", ".join(f"{n} {label}" for label, n in run["counts"].items())
                say(f"{task} seed {seed} {mode}{' (against)' if code else ''}: {run['wall_s']:.2f} s, "
                    f"{run['cpu_s']:.2f} s of CPU ({'success' if run['success'] else 'failure'}, "
                    f"{run['steps']} steps); CPU s: {parts}; {counts}")
    summary = {}
    if against is not None:
        for mode in modes:
            before = statistics.median(r["wall_s"] for r in runs if r["mode"] == mode and r["against"])
            after = statistics.median(r["wall_s"] for r in runs if r["mode"] == mode and not r["against"])
            summary[mode] = {"against_s": before, "this_s": after, "speedup": before / after}
            say(f"{task} seed {seed} {mode}: median {before:.2f} s against, {after:.2f} s here "
                f"({before / after:.2f}x, {repeats} pairs{', warm' if warm else ''})")
    return {"runs": runs, "summary": summary}


if __name__ == "__main__":  # the fresh process of one timed episode (:func:`_run_once`); people use vsl bench
    if sys.argv[1:2] != ["episode-once"]:
        raise SystemExit("this module runs one timed episode for vsl bench episode; use vsl bench episode")
    from sim.process import tune_for_episodes

    tune_for_episodes()
    print(json.dumps(_episode_once(sys.argv[2], sys.argv[3], int(sys.argv[4]), sys.argv[5:6] == ["warm"])))

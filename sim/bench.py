"""Benchmarks that anyone can rerun: ``vsl bench perception`` and ``vsl bench arm``.

Each prints what it measured and returns it as a dict (the command line can write it
as JSON). Timings are wall-clock seconds on the machine that runs them.
"""

from __future__ import annotations

import math
import statistics
import string
import time
from dataclasses import replace
from typing import Callable

import numpy as np

from sim.episode import EpisodeConfig, demonstrate, reproduce
from sim.taskspec import ObjectSpec, Sample, TaskSpec, load_task
from sim.textures import Look
from vsl.learning import learn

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


def perception(seeds: int = 5, counts: tuple[int, ...] = (4, 8, 12, 16, 20), say: Say = print) -> dict:
    """Learning per operation, and reproduction perception per operation at 1280x960.

    Perception is timed inside real reproductions, from each new camera image to the pick
    and place poses and angles: calibration from the fiducials, rectification, the
    world's own features, both matches and the grasp choice; nothing is precomputed.
    The world holds the four lettered cubes and up to ``max(counts)`` look-alike distractors.
    """
    out: dict = {"learning_s_per_op": [], "perception_s_per_op": {}}
    hanoi = load_task("tower-of-hanoi")
    alphabet = load_task("alphabet-ordering")
    for task in (hanoi, alphabet):
        for seed in range(seeds):
            demo = demonstrate(task, EpisodeConfig(seed=seed))
            learned = learn(demo)
            out["learning_s_per_op"] += [op.seconds for op in learned.operations]
    say(f"learning: median {statistics.median(out['learning_s_per_op']):.3f} s per operation "
        f"over {len(out['learning_s_per_op'])} operations (tower-of-hanoi and alphabet-ordering, {seeds} seeds each)")
    for n in counts:
        task = _with_distractors(alphabet, n)
        times, wins = [], 0
        for seed in range(seeds):
            learned = learn(demonstrate(alphabet, EpisodeConfig(seed=seed)))
            result = reproduce(task, learned, EpisodeConfig(seed=seed))
            times += [st["perception_s"] for st in result["steps"]]
            wins += result["success"]
            for st in result["steps"]:
                if not st["succeeded"]:
                    say(f"  {n} objects, seed {seed}: operation {st['operation']} failed: {st['reason']}")
        out["perception_s_per_op"][n] = times
        say(f"perception with {n:2d} objects in the world: median {statistics.median(times):.3f} s per operation "
            f"(max {max(times):.3f}; {len(times)} operations; {wins}/{seeds} episodes succeeded)")
    return out

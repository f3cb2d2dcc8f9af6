"""An object found by a few features is seen at the pose its whole top's pixels fit best nearby
(vsl.perception.appearance._refined, vsl.perception.window.TemplateMatcher.refine).

Six or seven agreeing features on a top 3 cm across say its turn to what a millimetre of noise in
their places allows: a 25 mm hexagon printed with blobs was found turned 10 degrees off and a
34 mm L 11.5 degrees and 3 mm off (generated tasks mixed-5-031 and mixed-5-143, seed 0: the
object put on a pad ended off by as much). The scenes are rendered in the simulator, the truth
read off it.
"""

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from sim.taskfile import load_task
from sim.tutor import record_demonstration
from sim.world import SimWorld
from vsl.learning.task import learn
from vsl.perception.homography import apply
from vsl.perception.matching import find_best_match
from vsl.perception.view import TopView
from vsl.settings import Settings

HERE = Path(__file__).parent / "data" / "generated"


def _scene(task_name: str, name: str):
    task = load_task(str(HERE / f"{task_name}.toml"))
    with SimWorld.create(task, with_robot=False) as world:
        world.lay_out_demonstration(np.random.default_rng([0, 1]))
        before = world.scene.pose(name)
        demo = record_demonstration(world.scene, task)
        world.scene.lay_out(task.repro_start, np.random.default_rng([0, 2]))
        image = world.scene.observe()
        now = world.scene.pose(name)
    return learn(demo), image, before, now


@pytest.mark.parametrize("task_name, name, symmetry", [("mixed-5-031", "hexagon1", 60.0), ("mixed-5-143", "l1", 360.0)])
def test_a_top_with_few_features_is_found_at_its_pose(task_name, name, symmetry):
    learned, image, before, now = _scene(task_name, name)
    op = learned.operations[0]
    view = TopView.from_snapshot(image, learned.calibration, learned.canvas)
    settings = Settings()
    for refine, within in ((True, 3.0), (False, None)):
        params = settings.match if refine else replace(settings.match, refine_turn_deg=0.0)
        match = find_best_match(view, op.pre_observation, params)
        turned = math.degrees(match.theta) - math.degrees(now.yaw - before.yaw)
        off = abs((turned + symmetry / 2) % symmetry - symmetry / 2)
        if within is not None:
            assert off < within, (name, off)
            # the learned pick's centre, moved as the object truly moved, is where the match puts it
            c, s = math.cos(now.yaw - before.yaw), math.sin(now.yaw - before.yaw)
            d = op.pre_observation.anchor - np.array([before.x, before.y])
            truth = np.array([now.x, now.y]) + np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]])
            assert np.linalg.norm(apply(match.candidate.transform, op.pre_observation.anchor) - truth) < 0.002
        else:
            assert off > 6.0, (name, off)  # what the features alone said (the case this is about)

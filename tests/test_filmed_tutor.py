"""The tutor filmed: the simulator's hand and arm in view (sim/hand.py, sim/tutor.py), vsl demo --video,
and the robot waiting while a hand is in view (vsl/execution/interaction.py)."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from test_filmed import CALIBRATION
from test_recording import Film
from vsl.camera.calibration import Calibration
from vsl.cli.main import main
from vsl.execution.interaction import WaitParams, look, wait_for_change
from vsl.perception.view import table_canvas
from vsl.records import Snapshot


class Replay:
    """A world that shows the frames of a film, one a look."""

    def __init__(self, film: Film):
        self.frames, self.looks = film.frames, 0

    def observe(self) -> Snapshot:
        frame = self.frames[min(self.looks, len(self.frames) - 1)]
        self.looks += 1
        return Snapshot(frame.rgb)


def test_the_robot_waits_while_a_hand_is_in_view_however_still_it_is():
    film = Film(21).hold(3)
    to = (210, 270)
    film.operation("red", to, pause=12).hold(10)  # the hand rests 1.2 s at the grasp and at the release
    calibration = Calibration.from_dict(CALIBRATION)
    canvas = table_canvas(calibration, 0.002)
    world = Replay(film)
    reference = look(world, lambda s: calibration, canvas)
    turn = wait_for_change(world, lambda s: calibration, canvas, reference, WaitParams(max_looks=8))
    assert turn is not None
    # the turn is taken on the still table after the hand left, not while it rested on the block
    left = film.marks[0][1]
    assert world.looks - 1 >= left + 1, (world.looks, film.marks)
    assert turn.change.regions and len(turn.change.regions) == 2
    # without the test for a hand, two alike looks at the release would have been the turn
    world = Replay(film)
    reference = replace(look(world, lambda s: calibration, canvas), glance=None)  # (no camera frame: no hand test)
    early = wait_for_change(world, lambda s: calibration, canvas, reference, WaitParams(max_looks=8))
    assert early is not None and world.looks - 1 < left


def test_vsl_demo_films_the_tutor_and_vsl_learn_finds_the_operations_the_stills_show(tmp_path, capsys):
    film, stills = tmp_path / "film", tmp_path / "stills"
    args = ["alphabet-ordering", "--seed", "3", "--resolution", "640x480"]
    assert main(["demo", *args, "--out", str(film), "--video", "frames/"]) == 0
    assert main(["demo", *args, "--out", str(stills)]) == 0
    manifest = json.loads((film / "demo.json").read_text())
    assert manifest["video"] == "frames/" and "operations" not in manifest
    frames = sorted((film / "frames").glob("*.png"))
    assert len([f for f in frames if "depth" not in f.name]) == manifest["source"]["film"]["frames"] > 100
    assert main(["learn", str(film)]) == 0 and main(["learn", str(stills)]) == 0
    capsys.readouterr()
    cut = json.loads((film / "demo.json").read_text())
    assert len(cut["operations"]) == 4 and all("pre_depth" in op for op in cut["operations"])
    kinds = [s["kind"] for s in cut["cut"]["spells"]]
    assert kinds.count("operation") == 4 and kinds.count("tutor") == 8  # the hand paused in view, still, twice each
    a, b = (json.loads((f / "summary.json").read_text())["operations"] for f in (film, stills))
    for x, y in zip(a, b):
        for key in ("pick", "place"):
            assert np.hypot(x[key]["x"] - y[key]["x"], x[key]["y"] - y[key]["y"]) < 0.003, (x[key], y[key])
            assert abs((x[key]["theta_deg"] - y[key]["theta_deg"] + 90) % 180 - 90) < 2.0, (x[key], y[key])


def test_vsl_demo_video_refuses_a_name_outside_the_folder(tmp_path, capsys):
    assert main(["demo", "domino", "--out", str(tmp_path / "d"), "--video", "../x.mp4"]) == 1
    assert "--video '../x.mp4': a file name" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("task", ["domino", "animals-vs-machines"])
def test_turn_taking_with_a_filmed_tutor_on_ground_truth(task):
    from sim.experiments.episode import EpisodeConfig, run_episode
    from sim.taskfile import load_task

    episode = run_episode(load_task(task), EpisodeConfig(mode="direct", seed=0, variant="video"))
    assert episode.score.success, episode.score
    assert episode.run.waits == len(episode.tutor) >= 2
    assert episode.demonstration.source["cut"]["found"] == episode.demonstration.source["cut"]["shown"]

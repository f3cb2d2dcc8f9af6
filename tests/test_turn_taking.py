"""Turn-taking with the tutor: the robot waits for a change it sees, and takes its turn.

Unit tests feed known views to :func:`vsl.execution.interaction.wait_for_change`; the end-to-end
tests run the domino and animals-versus-machines tasks in the simulator and check the
ground-truth end state and who did what."""

from dataclasses import dataclass, field

import numpy as np
import pytest

from sim.experiments.episode import EpisodeConfig, run_episode
from sim.taskfile import load_task, parse_task
from vsl.camera.calibration import Calibration
from vsl.errors import TaskFileError
from vsl.execution.interaction import WaitParams, wait_for_change
from vsl.camera.rectification import Canvas
from vsl.records import Intrinsics, Snapshot


CANVAS = Canvas(-0.1, -0.1, 0.1, 0.1, 0.002)  # 100 x 100 pixels


@dataclass
class Scripted:
    """A world whose camera shows ``frames`` in turn (the last one from then on)."""

    frames: list
    looks: int = 0

    def observe(self) -> Snapshot:
        rgb = self.frames[min(self.looks, len(self.frames) - 1)]
        self.looks += 1
        return Snapshot(rgb)


def calibrator(snap):
    # the camera looks straight down: image pixel (col, row) is canvas pixel (col, row)
    table = np.array([[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]])
    return Calibration(CANVAS.table_to_canvas(table), table)


def frame(square=None):
    img = np.full((100, 100, 3), 200, np.uint8)
    if square is not None:
        r, c = square
        img[r:r + 20, c:c + 20] = (200, 40, 40)
    return img


def reference():
    from vsl.execution.interaction import look

    return look(Scripted([frame()]), calibrator, CANVAS)


def test_the_robot_waits_until_something_changes_and_settles():
    world = Scripted([frame(), frame(), frame((40, 40)), frame((40, 40))])
    turn = wait_for_change(world, calibrator, CANVAS, reference(), WaitParams(max_looks=10))
    assert turn is not None and turn.looks == 3
    assert world.looks == 4  # one more look to see that the world is still
    (region,) = turn.change.regions
    assert np.allclose(region.centroid, CANVAS.canvas_to_table(np.array([49.5, 49.5])), atol=0.004)


def test_a_change_still_going_on_is_waited_out():
    world = Scripted([frame((40, 40)), frame((40, 60)), frame((40, 60))])
    turn = wait_for_change(world, calibrator, CANVAS, reference(), WaitParams(max_looks=10))
    assert turn is not None
    (region,) = turn.change.regions
    assert region.centroid[0] > 0.015  # where the object came to rest, not where it passed


def test_nothing_changes_so_the_robot_stops_waiting():
    world = Scripted([frame()])
    assert wait_for_change(world, calibrator, CANVAS, reference(), WaitParams(max_looks=5)) is None
    assert world.looks == 5


def test_tutor_moves_are_read_and_checked():
    spec = load_task("domino")
    assert spec.interaction.turns == "alternate"
    assert [m.after for m in spec.interaction.tutor] == [0, 1]
    text = (load_task("domino").source and
            __import__("importlib.resources", fromlist=["files"]).files("sim.tasks").joinpath("domino.toml").read_text())
    with pytest.raises(TaskFileError, match="turns"):
        parse_task(text.replace('turns = "alternate"', 'turns = "sometimes"'), "bad.toml")
    with pytest.raises(TaskFileError, match="after"):
        parse_task(text.replace("after = 1,", "after = -1,"), "bad.toml")


@pytest.mark.parametrize("seed", [0, 12])
def test_domino_in_turns_with_the_tutor(seed):
    # (seed 12: the first tile has few features that repeat, and its place, now covered by the
    # tutor's tile, is found by window search; it is found only when what covers it is left out)
    r = run_episode(load_task("domino"), EpisodeConfig(mode="direct", seed=seed)).to_dict()
    assert r["success"], r["score"]
    # the tutor laid two tiles, the robot saw each and laid the matching next one
    assert [t["object"] for t in r["tutor"]] == ["t23", "t45"]
    assert [o["truth"]["moved"] for o in r["operations"]] == ["t34", "t56"]
    assert r["reproduction"]["tutor_operations"] == [1, 3]
    assert "turn-taking" in r["exercised"]


def test_animals_and_machines_handed_over_one_at_a_time_are_classified():
    r = run_episode(load_task("animals-vs-machines"), EpisodeConfig(mode="direct", seed=0)).to_dict()
    assert r["success"], r["score"]
    handed = [t["object"] for t in r["tutor"]]
    moved = [o["truth"]["moved"] for o in r["operations"]]
    assert moved == handed == ["robot", "frog", "car", "cat"]  # another order than demonstrated
    assert {"classification", "turn-taking"} <= set(r["exercised"])


def test_user_intervention_moves_the_tower_to_the_third_base():
    # the tutor starts differently, the smallest disk onto the third base; the robot sees it,
    # takes the third base for the second, and builds the tower there in the six moves left
    r = run_episode(load_task("tower-of-hanoi"), EpisodeConfig(mode="symbolic", seed=0, variant="user-intervention")).to_dict()
    assert r["success"], r["score"]
    assert r["tutor"] == [{"after": 0, "object": "small", "support": "base3"}]
    assert [p["length"] for p in r["reproduction"]["plans"]] == [6]
    assert {rel["reference"] for rel in r["score"]["relations"] if rel["object"] == "large"} == {"base3"}


def test_domino_in_turns_with_the_tutor_planned():
    # tiles whose mean colours are alike are told apart cell by cell, so each is its own type
    r = run_episode(load_task("domino"), EpisodeConfig(mode="symbolic", seed=0)).to_dict()
    assert r["success"], (r["score"], r["reproduction"]["message"])
    assert [o["truth"]["moved"] for o in r["operations"]] == ["t34", "t56"]
    assert r["reproduction"]["waits"] == 2

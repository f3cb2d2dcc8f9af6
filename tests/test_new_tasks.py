"""The house scene and the animal puzzle: their task files load, the catalogue lists them, and
each one is demonstrated, learned and reproduced by direct replay on seed 0."""

import pytest

from sim.experiments.episode import EpisodeConfig, run_episode
from sim.taskfile import load_task
from vsl.cli.main import main

NEW_TASKS = ("house-scene", "animal-puzzle")


@pytest.mark.parametrize("name", NEW_TASKS)
def test_the_task_file_loads_and_fits_the_gripper(name):
    task = load_task(name)
    assert task.name == name
    assert "relative-positioning" in task.capabilities
    for obj in task.objects:
        narrow = min(obj.shape.extent)
        assert 0.03 <= narrow <= 0.05, (obj.name, obj.shape.extent)
        assert 0.015 <= obj.shape.height <= 0.04, obj.name
    assert {r.object for r in task.success} == {o.name for o in task.objects}


def test_the_house_pieces_share_one_colour_and_differ_in_shape():
    task = load_task("house-scene")
    assert len(task.objects) == 7
    assert "absolute-positioning" in task.capabilities
    assert len({(o.look.pattern, o.look.color) for o in task.objects}) == 1
    assert len({o.look.seed for o in task.objects}) == 7
    footprints = {tuple(map(tuple, o.shape.polygon.round(4))) for o in task.objects}
    assert len(footprints) == 7
    (baseline,) = task.landmarks
    assert not baseline.solid and not baseline.dynamic


def test_the_animal_labels_are_moved_before_reproduction():
    task = load_task("animal-puzzle")
    assert {lm.name for lm in task.landmarks} == {"pond", "tree"}
    assert all(lm.dynamic for lm in task.landmarks)
    sampled = {n for step in task.repro_start for n in getattr(step, "names", ())}
    assert {"pond", "tree"} <= sampled


def test_vsl_tasks_lists_them(capsys):
    assert main(["tasks"]) == 0
    names = [line.split()[0] for line in capsys.readouterr().out.strip().splitlines()]
    assert set(NEW_TASKS) <= set(names)


@pytest.mark.parametrize("name", NEW_TASKS)
def test_direct_replay_on_seed_0_succeeds(name):
    r = run_episode(load_task(name), EpisodeConfig(mode="direct", seed=0)).to_dict()
    assert r["success"], r["score"]
    assert len(r["operations"]) == len(load_task(name).demo_operations)
    assert all(o["succeeded"] for o in r["operations"]), [o.get("reason") for o in r["operations"]]
